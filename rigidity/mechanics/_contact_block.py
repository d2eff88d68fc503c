"""Block active-set method for soft unilateral contacts (private).

A semismooth Newton method (equivalently the primal-dual active-set method
of Hintermüller, Ito & Kunisch, SIAM J. Optim. 13, 865, 2002) for the
contact law of :func:`rigidity.solve_unilateral`, globalised by an exact
line search on the convex energy ``E(u)``, with a safeguard that falls back
to the monotone active-set method of
:func:`rigidity.mechanics._contact_linalg.active_set`.  Arrays in, arrays out.
"""

from __future__ import annotations

import math

import numpy as np

from ._contact_linalg import (
    GAP_RTOL,
    STEP_RTOL,
    _Failed,
    active_set,
    sub_network_qp,
)

#: at least this many block (semismooth Newton) iterations per phase (see
#: :func:`phase_length`)
BLOCK_MAXITER = 60
#: ... and the block phase also stops when the number of violated contact
#: conditions has not reached a new minimum for this many iterations
BLOCK_STALL = 6
#: continuation when the block phase stalls: the scale is divided by
#: ``CONTINUATION_FACTOR`` up to ``CONTINUATION_DEPTH`` times (0: off)
CONTINUATION_FACTOR = 10.0
CONTINUATION_DEPTH = 2
#: regularisation of the Newton matrix when the closed contacts cannot
#: carry the loads: ``H + MU_RTOL max(w) W`` (``w``: stiffness sum per site)
MU_RTOL = 1e-2


def fast_equality_qp(R, ks, eps, F, B, n_sites, bonds, pinned, count):
    """:func:`rigidity.mechanics._contact_linalg.sub_network_qp` of the sub-network ``B``
    without a pebble game and without MINRES: the direct LU unless a free
    site has fewer than two contacts in ``B`` (then it is floppy for sure)
    or no site is pinned, else the shifted least-norm solve.  Returns ``(u,
    f_B)``, or ``None`` when no solve is acceptable."""
    deg = np.bincount(bonds[B].reshape(-1), minlength=n_sites)
    free = np.ones(n_sites, dtype=bool)
    free[pinned] = False
    direct = bool(pinned.size) and not bool(np.any(deg[free] < 2))
    sol = sub_network_qp(R, ks, eps, F, B, [], direct, count, polish=False)
    return None if sol is None else sol[:2]


def _objective(f, ks, eps):
    return float(np.sum(f * f / (2.0 * ks)) - eps @ f)


def _energy_terms(R, ks, eps, F, u):
    gaps = eps - R @ u
    f = ks * np.maximum(gaps, 0.0)
    return gaps, f


def _line_search(gaps, s, ks, Fd):
    """Exact minimiser ``t > 0`` of ``phi(t) = E(u + t d)``, a convex
    piecewise quadratic: ``phi'(t) = -sum_b ks_b s_b max(0, g_b - t s_b) - F.d``
    (``g = gaps``, ``s = R d``) is piecewise linear and non-decreasing.
    ``inf`` when it stays negative (no contact ever stops the motion)."""
    # contribution of b: c s^2 t - c s g while g - t s > 0
    c = ks
    on0 = (gaps > 0) & (s != 0)
    a0 = float(np.sum(-c[on0] * s[on0] * gaps[on0])) - Fd  # phi'(t) = a + b t
    b0 = float(np.sum(c[on0] * s[on0] ** 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        tb = np.where(s != 0, gaps / s, np.inf)
    # events t_b > 0: s > 0 and g > 0 -> b leaves; s < 0 and g <= 0 -> b enters
    leave = (s > 0) & (gaps > 0) & (tb > 0)
    enter = (s < 0) & (gaps <= 0) & (tb >= 0)
    ev = np.flatnonzero(leave | enter)
    te = tb[ev]
    sign = np.where(leave[ev], -1.0, 1.0)
    da = sign * (-c[ev] * s[ev] * gaps[ev])
    db = sign * (c[ev] * s[ev] ** 2)
    order = np.argsort(te, kind="stable")
    te, da, db = te[order], da[order], db[order]
    # phi' just before each event, with the coefficients in force up to it
    A = a0 + np.concatenate([[0.0], np.cumsum(da)])
    Bc = b0 + np.concatenate([[0.0], np.cumsum(db)])
    ends = np.concatenate([te, [np.inf]])
    starts = np.concatenate([[0.0], te])
    for i in range(ends.size):  # first interval where phi' reaches 0
        a, b = A[i], Bc[i]
        if b > 0:
            t = -a / b
            if t <= ends[i]:
                return max(t, starts[i])
        elif a >= 0:
            return starts[i]
    return np.inf


def _regularised_step(R, ks, u, gaps, F, closed):
    """``(H + mu W) d = F + R^T f`` on the closed contacts (one LU)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    RA = R[closed]
    kA = ks[closed]
    H = (RA.T @ sp.diags(kA) @ RA).tocsc()
    w = np.asarray(abs(R).T @ ks).ravel()
    w = np.repeat(0.5 * (w[0::2] + w[1::2]), 2)
    w = np.where(w > 0, w, w.max() if w.size and w.max() > 0 else 1.0)
    mu = MU_RTOL * float(w.max())
    rhs = F + RA.T @ (kA * gaps[closed])
    return spla.splu((H + sp.diags(mu * w)).tocsc()).solve(rhs)


def phase_length(n_contacts):
    """Iterations of one block phase: ``max(BLOCK_MAXITER, ceil(sqrt(m)))``
    for ``m`` candidate contacts.  Grains that start in the air fall onto
    their contacts over about one layer per iteration, so a phase must grow
    with the height of a pile: the 10^4-disk layered pile (~100 layers)
    converges cold in 104 iterations and stalled at a fixed 60."""
    return max(BLOCK_MAXITER, int(math.ceil(math.sqrt(n_contacts))))


def _block_phase(R, ks, eps, F, B0, n_sites, bonds, pinned, count, cap=None, u0=None):
    """At most :func:`phase_length` (or ``cap``) semismooth Newton iterations from the working
    set ``B0`` (see :func:`block_active_set`).  Returns ``(True, f, u)`` at a
    KKT point, else ``(False, why, x, qx, unbounded)``: the reason, the best
    feasible forces met (``None`` if none) and their objective.

    ``u0`` (an interior point's displacements): every sub-network solve is
    then taken relative to the current ``u`` (``u0`` at the start), i.e. it
    solves for the correction ``d`` with the mismatch ``eps - R u``.  The
    forces are the same, but where the working set is floppy (stiff piles at
    large ``I``: e.g. a layer free to slide, its position fixed only by
    open contacts) the floppy components of ``u`` stay those of ``u0``
    instead of the least-norm solve's, which made open contacts overlap by
    ``~1e9`` times the gap tolerance (so the KKT test failed on the right
    set).  Without ``u0`` the first solve is absolute, as before."""
    m = R.shape[0]
    escale = float(np.abs(eps).max()) if m else 0.0
    Fscale = float(np.abs(F).max()) if F.size else 0.0
    x = qx = None  # best feasible forces so far and their objective
    cap = phase_length(R.shape[0]) if cap is None else cap
    why = f"{cap} block iterations"
    A = np.asarray(B0, dtype=bool).copy()
    relative = u0 is not None
    u = None
    ref = None if u0 is None else np.asarray(u0, dtype=np.float64)
    best, since = np.inf, 0
    for _ in range(cap):
        if ref is None:
            sol = fast_equality_qp(R, ks, eps, F, A, n_sites, bonds, pinned, count)
        else:  # the correction d from ref (same forces; floppy components of u kept)
            sol = fast_equality_qp(R, ks, eps - R @ ref, F, A, n_sites, bonds, pinned, count)
            if sol is not None:
                sol = (ref + sol[0], sol[1])
        count.block += 1
        if sol is not None:
            uA, fA = sol
            Ru = R @ uA
            gA = eps - Ru
            gtol = GAP_RTOL * (escale + (float(np.abs(Ru).max()) if m else 0.0))
            ftol = STEP_RTOL * max(Fscale, float(np.abs(fA).max()) if fA.size else 0.0)
            f = np.zeros(m)
            f[A] = fA
            neg = A & (f < -ftol)
            viol = int(neg.sum() + np.sum(~A & (gA > gtol)))
            if viol == 0:  # KKT
                return True, np.maximum(f, 0.0), uA
            if viol < best:
                best, since = viol, 0
            else:
                since += 1
                if since >= BLOCK_STALL:
                    why = f"{BLOCK_STALL} block iterations without progress"
                    break
            if not neg.any():
                y = np.maximum(f, 0.0)
                qy = _objective(y, ks, eps)
                if x is None or qy < qx:
                    x, qx = y, qy
            if u is None:  # the first iterate: start from the sub-network's u
                u = uA
                A = eps - R @ u > 0
                if relative:
                    ref = u
                continue
            d = uA - u
        else:
            if u is None:
                u = np.zeros(R.shape[1]) if ref is None else ref
            gaps, _ = _energy_terms(R, ks, eps, F, u)
            count.factorizations += 1
            d = _regularised_step(R, ks, u, gaps, F, gaps > 0)
        gaps, _ = _energy_terms(R, ks, eps, F, u)
        t = _line_search(gaps, R @ d, ks, float(F @ d))
        if not np.isfinite(t):
            return False, "an unbounded descent direction (the loads may not be supportable)", \
                x, qx, True
        if t <= 0:
            why = "no descent along the Newton direction"
            break
        u = u + t * d
        A = eps - R @ u > 0
        if relative:
            ref = u
    return False, why, x, qx, False


def _continuation(R, ks, eps, F, B0, n_sites, bonds, pinned, count):
    """A warm start for the scale of ``ks`` from softer grains: the block
    phase at ``ks / CONTINUATION_FACTOR**CONTINUATION_DEPTH`` from ``B0``
    (where a cold start usually converges), then back up one factor at a
    time, each phase warm-started from the last.  Returns the closed
    contacts at ``ks / CONTINUATION_FACTOR`` (the start for ``ks``), or None
    if the softest phase or a step back up stalled (at ``I >> 1`` it gives
    up after one phase: stiff grains stall even 100 times softer)."""
    res = None
    for i in range(CONTINUATION_DEPTH, 0, -1):
        res = _block_phase(R, ks / CONTINUATION_FACTOR ** i, eps, F,
                           B0 if res is None else res[1] > 0, n_sites, bonds, pinned, count)
        if not res[0]:
            return None
    return None if res is None else res[1] > 0


def block_active_set(R, ks, eps, F, B0, n_sites, bonds, pinned, maxiter, feasible, count,
                     gauge=()):
    """Semismooth Newton with exact line search from the working set ``B0``
    (closed contacts); if it stalls, continuation from softer grains; then,
    if neither converged, the active-set method from the best feasible
    forces met (or from ``feasible()``, the rigid-limit LP vertex).

    Each iteration: ``A`` = the closed contacts at ``u`` (``B0`` at the
    start); the equality QP on ``A`` (the elastic solve of that
    sub-network) gives ``u_A``; if its forces are ``>= 0`` and the other
    contacts do not overlap at ``u_A``, that is the KKT point; else move
    ``u <- u + t (u_A - u)`` with the exact minimiser ``t`` of ``E`` on the
    line (the direction is a descent direction of ``E``: ``u_A`` minimises
    the convex quadratic model that touches ``E`` to first order at ``u``).
    When ``A`` cannot carry the loads the direction is the regularised
    Newton step ``(H_A + mu W) d = -grad E`` instead.  ``E`` never
    increases.

    Continuation (:func:`_continuation`): when the phase stalls (not on an
    unbounded direction), the same problem with stiffness ``ks / 100``, then
    ``ks / 10``, is solved and the closed contacts start a second phase at
    ``ks``: the block method converges quickly from the state of a nearby
    scale, and soft grains are where it converges cold (timings:
    ``benchmarks/bench_contacts.py`` and the mechanics page of the docs).

    Returns ``(f, u, iterations)``; raises :class:`_Failed`."""
    res = _block_phase(R, ks, eps, F, B0, n_sites, bonds, pinned, count)
    if res[0]:
        return res[1], res[2], count.block
    _, why, x, qx, unbounded = res
    if not unbounded and CONTINUATION_DEPTH > 0:
        start = _continuation(R, ks, eps, F, B0, n_sites, bonds, pinned, count)
        if start is not None:
            count.continuation = True
            res = _block_phase(R, ks, eps, F, start, n_sites, bonds, pinned, count)
            if res[0]:
                return res[1], res[2], count.block
            if res[2] is not None and (x is None or res[3] < qx):
                x, qx = res[2], res[3]
            why = res[1] + " (after continuation)"
    # safeguard: the monotone active-set method from a feasible point
    count.fallback = why
    f0 = feasible()  # the LP vertex: the better start when the scale is large
    count.lp = True
    if x is None or _objective(f0, ks, eps) <= qx:
        x = f0

    try:
        # one contact closes per zero step (Nocedal & Wright, Alg. 16.3): closing every
        # overlapping contact at once cycled on a degenerate H = 16 stiff pile
        # (granular.observables.stiff_limit, seed [0, 3], I = 30: > 15 000 steps; single pivot: 289)
        f, u, piv = active_set(R, ks, eps, F, x, n_sites, bonds, pinned,
                               max(1, maxiter - count.block), gauge=gauge, count=count)
    except _Failed as exc:
        raise _Failed(exc.why, exc.iterations + count.block) from None
    count.pivots = piv
    return f, u, count.block + piv
