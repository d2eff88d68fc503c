"""Numerics behind :mod:`rigidity.contacts` (private).

The linear program of the rigid limit and the primal active-set method for
the (strictly convex) force QP of soft unilateral contacts.  Arrays in,
arrays out; the constants are documented here and re-exported by
:mod:`rigidity.contacts`.
"""

from __future__ import annotations

import numpy as np

from ._elastic_linalg import CHECK_RTOL, MINRES_RTOL, _acceptable, _solve_system
from .decomposition import decompose

#: the active-set step ``p`` counts as zero when ``max |p| <= STEP_RTOL *
#: max(f)`` (the working set is then optimal for its equality QP)
STEP_RTOL = 1e-12
#: a contact gap ``eps - R u`` counts as closed-or-open (multiplier ``>= 0``)
#: down to ``-GAP_RTOL * (max |eps| + max |R u|)`` (rounding of ``R u``)
GAP_RTOL = 1e-11


#: LP methods of :func:`rigidity.rigid_limit` (``scipy.optimize.linprog``)
LP_METHODS = ("highs-ipm", "highs-ds")


def lp_forces(R, eps, F, method="highs-ipm"):
    """``min -eps . f`` s.t. ``R^T f = -F``, ``f >= 0`` by HiGHS; returns
    ``(linprog result, method that ran)``.

    ``"highs-ipm"``: interior point then crossover (HiGHS default), so the
    answer is a basic solution; should the result have more positive forces
    than equality rows (not a vertex: crossover off or failed), the dual
    simplex ``"highs-ds"`` is run instead."""
    from scipy.optimize import linprog

    A = R.T.tocsr()
    res = linprog(-eps, A_eq=A, b_eq=-F, bounds=(0, None), method=method)
    if method == "highs-ipm" and res.status == 0 and int((res.x > 0).sum()) > A.shape[0]:
        method = "highs-ds"
        res = linprog(-eps, A_eq=A, b_eq=-F, bounds=(0, None), method=method)
    return res, method


class _Failed(Exception):
    def __init__(self, why, iterations):
        super().__init__(why)
        self.why = why
        self.iterations = iterations


def _equality_qp(R, ks, eps, F, B, n_sites, bonds, pinned, count=None):
    """The forces and displacements of the elastic sub-network ``B``: the
    minimiser of ``sum_B f^2 / (2 ks) - eps_B . f_B`` s.t. ``R_B^T f_B = -F``
    (``f_B = ks (eps_B - R_B u)``, ``u`` its multiplier)."""
    RB = R[B]
    dec = decompose((n_sites, bonds[B]), pinned=pinned)
    raw = None
    if count is not None:
        count.pebble_games += 1
        count.factorizations += 1
    if pinned.size and dec.n_floppy == 0:
        try:
            raw = _solve_system(RB, ks[B], eps[B], F, [], "direct", MINRES_RTOL, None)
        except RuntimeError:
            raw = None
        if raw is not None and not _acceptable(raw, CHECK_RTOL):
            raw = None
    if raw is None:
        if count is not None and pinned.size and dec.n_floppy == 0:
            count.factorizations += 1
        raw = _solve_system(RB, ks[B], eps[B], F, [], "shifted", MINRES_RTOL, None)
        if not _acceptable(raw, CHECK_RTOL):
            if count is not None:
                count.factorizations += 1
            raw = _solve_system(RB, ks[B], eps[B], F, [], "minres", MINRES_RTOL, None)
            if not _acceptable(raw, CHECK_RTOL):
                return None
    return raw.u, raw.f


def active_set(R, ks, eps, F, f0, n_sites, bonds, pinned, maxiter, solve=None, count=None):
    """Primal active-set method for ``min sum f^2 / (2 ks) - eps . f`` s.t.
    ``R^T f = -F``, ``f >= 0``, from the feasible ``f0``; each equality QP
    by ``solve(R, ks, eps, F, B, n_sites, bonds, pinned)`` (default: the
    pebble game then the matching sparse solve, :func:`_equality_qp`).
    At a zero step the most overlapping open contact closes (closing all
    of them at once cycled on a degenerate stiff pile).

    Returns ``(f, u, iterations)``; raises :class:`_Failed`."""
    if solve is None:
        def solve(*a):
            return _equality_qp(*a, count=count)
    m = R.shape[0]
    f = np.where(f0 > 0, f0, 0.0)
    B = f > 0
    escale = float(np.abs(eps).max()) if m else 0.0
    for it in range(maxiter + 1):
        sol = solve(R, ks, eps, F, B, n_sites, bonds, pinned)
        if sol is None:
            raise _Failed("an equality-constrained step could not be solved", it)
        u, fB = sol
        p = fB - f[B]
        top = max(float(f.max()) if m else 0.0, float(np.abs(fB).max()) if fB.size else 0.0)
        if not float(np.abs(p).max() if p.size else 0.0) > STEP_RTOL * top:
            Ru = R @ u
            lam = Ru - eps  # bound multipliers on the working set: minus the gaps
            tol = GAP_RTOL * (escale + float(np.abs(Ru).max() if m else 0.0))
            lam[B] = np.inf
            j = int(np.argmin(lam)) if m else -1
            if m == 0 or lam[j] >= -tol:
                f[B] = np.maximum(fB, 0.0)
                return f, u, it
            if it == maxiter:
                raise _Failed(f"maxiter={maxiter} reached", it)
            B[j] = True  # release the most violated bound: contact j closes
            continue
        if it == maxiter:
            raise _Failed(f"maxiter={maxiter} reached", it)
        idx = np.flatnonzero(B)
        neg = p < 0
        alpha, block = 1.0, -1
        if neg.any():
            ratios = -f[idx[neg]] / p[neg]
            k = int(np.argmin(ratios))
            if ratios[k] < 1.0:
                alpha, block = max(float(ratios[k]), 0.0), int(idx[neg][k])
        f[idx] = np.maximum(f[idx] + alpha * p, 0.0)
        if block >= 0:
            f[block] = 0.0
            B[block] = False  # contact `block` opens
    raise AssertionError("unreachable")  # pragma: no cover
