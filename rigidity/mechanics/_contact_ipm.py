"""Interior-point start for unilateral contacts and the rigid limit (private).

The force QP of :func:`rigidity.solve_unilateral` (and its ``scale ->
infinity`` limit, the LP of :func:`rigidity.rigid_limit`) is solved by the
interior-point method Clarabel to moderate accuracy; its output only
*identifies* the closed contacts.  The answer is then made exact on that
set by the existing machinery: the sub-network solve and KKT test of the
block method (soft contacts), or a square basis solve with its KKT test
(rigid limit).  Arrays in, arrays out.

Formulation (forces ``x = f``, Clarabel's ``min 1/2 x'Px + q'x`` s.t. ``Ax
+ s = b``, ``s`` in a cone)::

    P = diag(1 / ks)  (0 in the rigid limit),   q = -eps,
    [ R^T ] f + s = [ -F ],   s[:N] = 0 (equilibrium),  s[N:] >= 0 (f >= 0).
    [ -I  ]         [  0 ]

Clarabel's dual variables are then ``z[:N] = u`` (displacements) and ``z[N:]
= lam = (R u)_b - eps_b + f_b / ks_b`` (minus the gap ``h`` left once a
contact's own compliance is removed): at the solution ``f_b lam_b = 0``
with ``f_b > 0`` on the closed contacts and ``lam_b > 0`` on the open ones.
(The equivalent displacement form ``x = [u, s]``, ``min 1/2 sum ks s^2 - F
. u`` s.t. ``s >= eps - R u``, ``s >= 0``, has ``m`` more variables and is no
faster (``docs/contact_solver_scale.md``); ``benchmarks/bench_contacts.py``
times it as the plain Clarabel reference.)  The rigid-limit LP is the exception: in
its displacement form ``x = u``, ``min -F . u`` s.t. ``R u >= eps``
(:func:`clarabel_lp`) it has ``N`` variables and ``m`` constraints, a KKT
system ``m`` rows smaller than the force form's, and is the form used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from . import _lp_ipm, _qp_ipm
from ._contact_block import _block_phase, block_active_set
from ._contact_linalg import GAP_RTOL, STEP_RTOL, BasisLU, spanning_working_set

#: a contact is *ambiguous* (its state not told by the interior point)
#: when both ``f_b / f_scale`` and ``lam_b / l_scale`` are below ``BAND_FACTOR
#: * sqrt(accuracy)``, ``accuracy`` the largest of Clarabel's reported
#: relative primal and dual residuals and duality gap (each complementary
#: product ``f_b lam_b`` is of the order of that accuracy at the end)
BAND_FACTOR = 10.0
#: Clarabel's stopping tolerances (relative duality gap, feasibility)
IPM_TOL = 1e-8
#: ... and, when ``WARM_MAXITER`` block iterations from its verdict do not
#: converge, once more at this tolerance (a sharper verdict)
RETRY_IPM_TOL = 1e-12
#: with ``initial=`` the block method first runs at most this many
#: iterations from that working set (a sweep's warm start) before the
#: interior point is called
WARM_MAXITER = 5
#: equilibrium polish: at most this many refinement steps per factorisation ...
POLISH_STEPS = 3
#: ... and the relative diagonal shift of ``H_A`` when it is singular (floppy)
POLISH_SHIFT = 1e-10
#: the relative equilibrium residual a rigid-limit basis solve must reach
VERTEX_RTOL = 1e-12
#: Clarabel's tolerances for the rigid-limit LP: tighter, as its verdict must
#: give a feasible basis (1e-8 does not suffice on 10^4-disk piles)
RIGID_IPM_TOL = 1e-11
#: at most this many primal simplex pivots from the interior point's basis
VERTEX_PIVOTS = 50
#: Clarabel's iterative refinement of each KKT solve: off.  Its output only
#: identifies the closed contacts (the exact solve and KKT test that follow
#: decide), and refinement adds about 40 % to the LP's time at the same
#: iteration count (``docs/contact_solver_scale.md``)
IPM_REFINEMENT = False
#: Clarabel's sparse LDL for the rigid-limit LP, by the size ``N + m`` of its
#: KKT system: QDLDL up to ``RIGID_QDLDL_MAX`` rows, faer (supernodal) above,
#: with ``RIGID_THREADS`` threads: QDLDL is the faster of the two below about
#: 10^5 KKT rows, faer above (measurements in ``docs/contact_solver_scale.md``).
#: Clarabel's own ``"auto"`` takes faer on all threads already at 10^4 disks,
#: which costs several times the CPU time when the cores are shared
RIGID_QDLDL_MAX = 100_000
RIGID_THREADS = 1
#: the rigid limit's interior point: first Mehrotra's method on the normal
#: equations with CHOLMOD (:mod:`rigidity.mechanics._lp_ipm`, when ``cvxopt``
#: imports and, unless ``NORMAL_IPM_MAX`` is None, ``N + m <= NORMAL_IPM_MAX``),
#: Clarabel after it only if it gives no vertex.  On the piles of
#: ``benchmarks/bench_contacts.py`` it gave the vertex at 3025, 10^4 and 10^5
#: disks (``N + m = 5e5``; there after at most two simplex pivots), at 0.45
#: (10^4) to 0.6 (10^5) of Clarabel's CPU time (``docs/contact_solver_scale.md``)
RIGID_NORMAL_IPM = True
NORMAL_IPM_MAX = None


#: soft contacts: first Mehrotra's method on the normal equations with CHOLMOD
#: (:mod:`rigidity.mechanics._qp_ipm`, when ``cvxopt`` imports) to the relative
#: tolerance ``QP_NORMAL_TOL``; Clarabel (``IPM_TOL``, then ``RETRY_IPM_TOL``)
#: after it only if it stops without a point or the block iterations from its
#: verdict do not reach the KKT point
QP_NORMAL_IPM = True
QP_NORMAL_TOL = 1e-8


class IpmFailed(Exception):
    """Clarabel stopped without ``Solved``; ``status`` names how.  ``point``:
    its last iterate where the status is ``AlmostSolved`` (the reduced
    tolerances met), else None."""

    def __init__(self, status, iterations, point=None):
        super().__init__(status)
        self.status = status
        self.iterations = iterations
        self.point = point


@dataclass(frozen=True)
class IpmPoint:
    """Clarabel's (approximate) solution: forces, displacements, ``lam``,
    iterations and the accuracy it reports."""

    f: np.ndarray
    u: np.ndarray
    lam: np.ndarray
    iterations: int
    accuracy: float


def clarabel_forces(R, ks_inv, eps, F, tol=None):
    """The force QP (``ks_inv = 1 / ks``) or, with ``ks_inv = 0``, the LP, by
    Clarabel with its default tolerances (1e-8).  Returns an
    :class:`IpmPoint`; raises :class:`IpmFailed` unless the status is
    ``Solved``."""
    import clarabel

    m, N = R.shape
    P = sp.diags(np.asarray(ks_inv, dtype=np.float64)).tocsc() if np.any(ks_inv) \
        else sp.csc_matrix((m, m))
    A = sp.vstack([R.T, -sp.identity(m, format="csr")]).tocsc()
    b = np.concatenate([-F, np.zeros(m)])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    tol = IPM_TOL if tol is None else tol
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
    settings.tol_ktratio = min(settings.tol_ktratio, tol)
    settings.iterative_refinement_enable = IPM_REFINEMENT
    cones = [clarabel.ZeroConeT(N), clarabel.NonnegativeConeT(m)]
    sol = clarabel.DefaultSolver(P, -eps, A, b, cones, settings).solve()
    status = str(sol.status)
    if status != "Solved":
        raise IpmFailed(status, int(sol.iterations))
    x = np.asarray(sol.x, dtype=np.float64)
    z = np.asarray(sol.z, dtype=np.float64)
    gap = abs(sol.obj_val - sol.obj_val_dual) / max(1.0, abs(sol.obj_val))
    acc = max(float(sol.r_prim), float(sol.r_dual), float(gap), np.finfo(float).eps)
    return IpmPoint(f=x, u=z[:N], lam=z[N:], iterations=int(sol.iterations), accuracy=acc)


def clarabel_lp(R, eps, F, tol=RIGID_IPM_TOL):
    """The rigid-limit LP by Clarabel in its displacement form: ``x = u``,
    ``min -F . u`` s.t. ``-R u + s = -eps``, ``s >= 0`` (no overlap).  The
    cone's dual variables are the forces (``z = f``, ``R^T f = -F``) and
    its slacks ``s = R u - eps`` are ``lam``, the same pair as in the force
    form of :func:`clarabel_forces` with ``ks_inv = 0``.  Its KKT system has
    ``N + m`` rows against ``N + 2 m`` (same Schur complement ``R^T W
    R``), which makes it the cheaper form of the two for the LP
    (``benchmarks/profile_contact_ipm.py --parts forms``; same iteration
    count).  The sparse LDL of each iteration: see ``RIGID_QDLDL_MAX``;
    iterative refinement off (``IPM_REFINEMENT``).  Returns an
    :class:`IpmPoint`; raises :class:`IpmFailed` unless the status is
    ``Solved`` (an infeasible load is ``DualInfeasible`` here, an unbounded
    force LP ``PrimalInfeasible``)."""
    import clarabel

    m, N = R.shape
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
    settings.tol_ktratio = min(settings.tol_ktratio, tol)
    settings.iterative_refinement_enable = IPM_REFINEMENT
    settings.direct_solve_method = "qdldl" if N + m <= RIGID_QDLDL_MAX else "faer"
    settings.max_threads = RIGID_THREADS
    sol = clarabel.DefaultSolver(sp.csc_matrix((N, N)), -np.asarray(F, dtype=np.float64),
                                 (-R).tocsc(), -np.asarray(eps, dtype=np.float64),
                                 [clarabel.NonnegativeConeT(m)], settings).solve()
    status = str(sol.status)
    gap = abs(sol.obj_val - sol.obj_val_dual) / max(1.0, abs(sol.obj_val))
    acc = max(float(sol.r_prim), float(sol.r_dual), float(gap), np.finfo(float).eps)
    pt = IpmPoint(f=np.asarray(sol.z, dtype=np.float64), u=np.asarray(sol.x, dtype=np.float64),
                  lam=np.asarray(sol.s, dtype=np.float64), iterations=int(sol.iterations),
                  accuracy=acc)
    if status != "Solved":
        raise IpmFailed(status, int(sol.iterations),
                        pt if status == "AlmostSolved" else None)
    return pt


def _scales(R, eps, F, pt):
    fscale = max(float(np.abs(F).max()) if F.size else 0.0,
                 float(np.abs(pt.f).max()) if pt.f.size else 0.0)
    lscale = (float(np.abs(eps).max()) if eps.size else 0.0) + \
        (float(np.abs(R @ pt.u).max()) if eps.size else 0.0)
    return fscale or 1.0, lscale or 1.0


def closed_contacts(R, eps, F, pt):
    """The closed contacts told by the interior point ``pt``: ``f_b / f_scale
    >= lam_b / l_scale`` (the larger member of the complementary pair), and
    every *ambiguous* contact (both below ``BAND_FACTOR *
    sqrt(pt.accuracy)``).  Returns ``(closed, ambiguous)``, bool arrays.

    This is a start, not a decision: the KKT test of the exact solve that
    follows accepts or corrects it, so no contact's state is decided by
    the interior point's rounding."""
    fscale, lscale = _scales(R, eps, F, pt)
    a = np.maximum(pt.f, 0.0) / fscale
    c = np.maximum(pt.lam, 0.0) / lscale
    band = BAND_FACTOR * np.sqrt(pt.accuracy)
    ambiguous = np.maximum(a, c) <= band
    return a >= c, ambiguous


def unilateral(R, ks, eps, F, B0, n_sites, bonds, pinned, maxiter, feasible, count, gauge,
               infeasible):
    """Soft contacts: ``(f, u, iterations, name)``.

    With a warm start ``B0``: at most ``WARM_MAXITER`` block iterations
    from it (``"warm+block"`` when they reach the KKT point).  Otherwise (or
    if they do not), with ``QP_NORMAL_IPM``, pinned sites and ``cvxopt``
    importable: :func:`rigidity.mechanics._qp_ipm.normal_qp` (Mehrotra on
    the normal equations, CHOLMOD) to ``QP_NORMAL_TOL``, then at most
    ``WARM_MAXITER`` block iterations from its closed contacts: the first
    is the exact solve on that set and its KKT test
    (``"ipm+normal+polish"`` when it passes), later ones correct the set
    (``"ipm+normal+block"``).  If it raises (no convergence, a failed
    factorisation, a diverging iterate: e.g. an infeasible load) or its
    block iterations do not converge, the same with Clarabel's point at
    ``IPM_TOL`` (``"ipm+polish"`` / ``"ipm+block"``), then at
    ``RETRY_IPM_TOL``; then
    :func:`rigidity.mechanics._contact_block.block_active_set` from
    Clarabel's last set (``"ipm+block"`` with ``"+continuation"`` /
    ``"+active-set"`` when those ran).  ``count.ipm`` counts the iterations
    of every interior point that ran.  ``infeasible()`` is called when
    Clarabel reports the loads infeasible (it raises the diagnosis); any
    other status of Clarabel but ``Solved`` raises :class:`IpmFailed`."""
    args = (n_sites, bonds, pinned)
    if B0 is not None:
        res = _block_phase(R, ks, eps, F, B0, *args, count, cap=WARM_MAXITER)
        if res[0]:
            return res[1], res[2], count.block, "warm+block"
    if QP_NORMAL_IPM and pinned.size and _lp_ipm.available():
        try:
            f, u, lam, it, acc = _qp_ipm.normal_qp(R, ks, eps, F, IpmFailed, tol=QP_NORMAL_TOL)
        except IpmFailed as exc:  # Clarabel decides (an infeasible load, too)
            count.ipm += exc.iterations
        else:
            count.ipm += it
            pt = IpmPoint(f=f, u=u, lam=lam, iterations=it, accuracy=acc)
            done, _ = _from_point(R, ks, eps, F, pt, args, count, "ipm+normal+")
            if done is not None:
                return done
    for tol in (IPM_TOL, RETRY_IPM_TOL):
        try:
            pt = clarabel_forces(R, 1.0 / ks, eps, F, tol=tol)
        except IpmFailed as exc:
            if "Infeasible" in exc.status:
                infeasible()
            raise
        count.ipm += pt.iterations
        done, closed = _from_point(R, ks, eps, F, pt, args, count, "ipm+")
        if done is not None:
            return done
    # a nearly right set on which the block iterations stall (stiff grains): the full
    # block method (continuation, then its single-pivot safeguard)
    f, u, iters = block_active_set(R, ks, eps, F, closed, *args, maxiter, feasible,
                                   count, gauge=gauge)
    name = ("ipm+block" + ("+continuation" if count.continuation else "")
            + ("+active-set" if count.fallback else ""))
    return f, u, iters, name


def _from_point(R, ks, eps, F, pt, args, count, prefix):
    """The block phase from the contacts that the interior point ``pt``
    closes (at most ``WARM_MAXITER`` iterations, its ``u`` as the start):
    ``((f, u, block iterations, method), closed)`` when it ends at the KKT
    point, else ``(None, closed)``; the method is ``prefix`` + ``"polish"``
    (the closed set passed at once) or ``"block"``."""
    closed, _ = closed_contacts(R, eps, F, pt)
    start = count.block
    res = _block_phase(R, ks, eps, F, closed, *args, count, cap=WARM_MAXITER, u0=pt.u)
    if not res[0]:
        return None, closed
    return (res[1], res[2], count.block,
            prefix + ("polish" if count.block - start == 1 else "block")), closed


def equilibrium_polish(R, ks, F, f, u, count):
    """Remove the rounding of ``f = ks (eps - R u)`` from the equilibrium.

    For stiff contacts ``eps - R u`` cancels (the gaps are ``~1/I`` of
    ``eps``), so ``R^T f + F`` is ``ks`` times the rounding of ``u``: a
    relative residual of ``~1e-16 I H / dR`` on stiff piles (1e-8 at ``I =
    1e6``, ``H = 8``).  While it exceeds ``VERTEX_RTOL / 10`` (at most
    ``POLISH_STEPS`` steps): solve ``H_A du = -(R^T f + F)`` with ``H_A =
    R_A^T K_A R_A`` on the active contacts (one sparse LU) and update ``u +=
    du``, ``f_A += K_A R_A du`` (the update, not a new difference, so the
    cancellation is not repeated).  When ``H_A`` is singular (a floppy
    active network: at large ``I`` a stiff pile's active contacts leave
    e.g. a layer free to slide, the loads having no component along it) or
    its steps do not lower the residual, the same with ``H_A + mu D``
    (``D = diag(H_A)``, its zeros, sites without active contact, replaced
    by its maximum; ``mu = POLISH_SHIFT``): the force update ``K_A R_A
    du`` does not see the floppy components of ``du`` (which the shift
    leaves at ``~ rounding / mu``), so then only ``f`` is updated and ``u``
    kept (its own rounding is what is being removed).  A step is taken only
    if it lowers the residual and keeps ``f_A >= 0``.  Returns ``(f, u)``."""
    import scipy.sparse.linalg as spla

    def rel(f):
        r = R.T @ f + F
        s = float((abs(R.T) @ np.abs(f) + np.abs(F)).max()) if r.size else 0.0
        return (float(np.abs(r).max()) / s if s > 0 else 0.0), r

    A = f > 0
    res, r = rel(f)
    if res <= VERTEX_RTOL / 10 or not A.any():
        return f, u
    RA = R[A]
    HA = (RA.T @ sp.diags(ks[A]) @ RA).tocsc()
    D = HA.diagonal()
    D = np.where(D > 0, D, D.max())  # (a site without active contact: no load on it)
    for shift in (0.0, POLISH_SHIFT):
        M = HA if shift == 0.0 else (HA + sp.diags(shift * D)).tocsc()
        count.factorizations += 1
        try:
            lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})
        except RuntimeError:
            continue
        for _ in range(POLISH_STEPS):
            du = lu.solve(-r)
            if not np.all(np.isfinite(du)):
                break
            g = f.copy()
            g[A] += ks[A] * (RA @ du)
            new, r_new = rel(g)
            if not new < res or g[A].min() < 0:
                break
            f, res, r = g, new, r_new
            if shift == 0.0:
                u = u + du
            if res <= VERTEX_RTOL / 10:
                return f, u
    return f, u


def rigid(R, eps, F, n_sites, bonds, pinned, infeasible):
    """Rigid limit: ``(f, u, ipm_iterations)`` at an exactly checked vertex,
    or ``None`` when the interior point's contacts do not give one (the
    caller then runs the HiGHS LP).

    The interior point: first (with ``RIGID_NORMAL_IPM``, ``cvxopt``
    importable and ``N + m <= NORMAL_IPM_MAX`` unless that is None)
    :func:`rigidity.mechanics._lp_ipm.normal_lp`, Mehrotra's
    method on the normal equations with CHOLMOD; if it stops without a
    point or its point gives no vertex, :func:`clarabel_lp` (the
    displacement form) at ``RIGID_IPM_TOL``, whose statuses decide an
    infeasible LP (``ipm_iterations`` then counts both); its
    ``AlmostSolved`` point is used like a solved one (so with no vertex
    from it the HiGHS LP runs); any other status propagates as
    :class:`IpmFailed`.  From a point
    (:func:`_point_vertex`): the basis ``B``, the closed contacts of
    :func:`closed_contacts` (less the ambiguous ones if they are more than
    ``N``), extended by the pebble
    game with the nearest open contacts (smallest ``lam``) until it spans
    the free coordinates; it must be a basis, ``|B| = N`` and no floppy
    mode.  Then ``R_B^T f_B = -F`` and ``R_B u = eps_B`` (one sparse LU of
    the square ``R_B``, COLAMD order, two refinement steps on each system)
    give a basic solution; while some basic force is negative (``f_B <
    -STEP_RTOL f_scale``), dual simplex pivots, and while it is feasible but
    some open contact overlaps, primal simplex pivots (:func:`_vertex`, at
    most ``VERTEX_PIVOTS`` in all).  It is
    accepted when every other gap ``eps - R u <= GAP_RTOL l_scale`` and the
    relative equilibrium residual is ``<= VERTEX_RTOL``.  Without pinned
    sites (trivial motions) ``None``."""
    m, N = R.shape
    if N == 0 or pinned.size == 0:
        return None
    iterations = 0
    if RIGID_NORMAL_IPM and (NORMAL_IPM_MAX is None or N + m <= NORMAL_IPM_MAX) \
            and _lp_ipm.available():
        try:
            f, u, lam, it, acc = _lp_ipm.normal_lp(R, eps, F, IpmFailed)
        except IpmFailed as exc:
            iterations += exc.iterations
        else:
            iterations += it
            pt = IpmPoint(f=f, u=u, lam=lam, iterations=it, accuracy=acc)
            out = _point_vertex(R, eps, F, pt, n_sites, bonds, pinned)
            if out is not None:
                return (*out, iterations)
    try:
        pt = clarabel_lp(R, eps, F, tol=RIGID_IPM_TOL)
    except IpmFailed as exc:
        if "Infeasible" in exc.status:
            infeasible()
        if exc.point is None:
            raise
        pt = exc.point  # AlmostSolved: treated as Solved; the KKT test of _vertex decides
    out = _point_vertex(R, eps, F, pt, n_sites, bonds, pinned)
    return None if out is None else (*out, iterations + pt.iterations)


def _point_vertex(R, eps, F, pt, n_sites, bonds, pinned):
    """The basis that the interior point ``pt`` names, then :func:`_vertex`;
    ``(f, u)`` or None."""
    N = R.shape[1]
    fscale, lscale = _scales(R, eps, F, pt)
    closed, ambiguous = closed_contacts(R, eps, F, pt)
    if closed.sum() > N:
        closed &= ~ambiguous
    B, floppy = spanning_working_set(closed, -np.maximum(pt.lam, 0.0) / lscale, n_sites, bonds,
                                     pinned)
    if floppy or int(B.sum()) != N:
        return None
    return _vertex(R, eps, F, B, fscale)


def _vertex(R, eps, F, B, fscale):
    """From the basis ``B``: the basic solution, then at most
    ``VERTEX_PIVOTS`` simplex pivots: dual ones while a basic force is
    negative (it leaves; the dual ratio test, overlaps counted as 0, picks
    the contact that enters: from a dual feasible basis the dual simplex),
    primal ones while it is feasible but not optimal (the most overlapping
    open contact enters, the ratio test picks the one that opens).  One LU
    of ``R_B``, updated across pivots (:class:`BasisLU`).  ``(f, u)`` at a
    KKT-checked vertex, or None.  A numerically singular ``R_B`` (SuperLU
    does not always refuse it) gives huge or non-finite solves: no warning,
    the finiteness check or the KKT test turns it down."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _vertex_pivots(R, eps, F, B, fscale)


def _vertex_pivots(R, eps, F, B, fscale):
    """The body of :func:`_vertex`."""
    m, N = R.shape
    try:  # R_B^T f = g and R_B u = h: one LU of the square R_B (COLAMD)
        lu = BasisLU(R, np.flatnonzero(B))
        for it in range(VERTEX_PIVOTS + 1):
            basic = lu.basic
            fB = lu.solve_t(-F)
            uB = lu.solve(eps[basic])
            if not (np.all(np.isfinite(fB)) and np.all(np.isfinite(uB))):
                return None
            Ru = R @ uB
            gaps = eps - Ru
            gaps[basic] = -np.inf
            if fB.min(initial=0.0) < -STEP_RTOL * fscale:
                if it == VERTEX_PIVOTS:
                    return None
                # a dual simplex pivot: the most negative force leaves; f_k moves by
                # -t alpha_j as f_j grows by t (alpha_j = R_j R_B^-1 e_k), so a
                # contact with alpha_j < 0 enters, the least overlapping per unit
                # (an overlap counts as 0: the ratio test of the dual simplex)
                k = int(np.argmin(fB))
                e = np.zeros(N)
                e[k] = 1.0
                alpha = R @ lu.solve(e)
                alpha[basic] = 0.0
                cand = np.flatnonzero(alpha < -1e-14 * np.abs(alpha).max(initial=0.0))
                if cand.size == 0:
                    return None
                lu.replace(k, int(cand[np.argmin(np.maximum(-gaps[cand], 0.0) / -alpha[cand])]))
                continue
            f = np.zeros(m)
            f[basic] = np.maximum(fB, 0.0)
            lscale = float(np.abs(eps).max()) + float(np.abs(Ru).max())
            j = int(np.argmax(gaps))
            if gaps[j] <= GAP_RTOL * lscale:
                r = R.T @ f + F
                s = float((abs(R.T) @ np.abs(f) + np.abs(F)).max())
                return (f, uB) if float(np.abs(r).max()) <= VERTEX_RTOL * s else None
            if it == VERTEX_PIVOTS:
                return None
            w = lu.solve_t(R[j].toarray().ravel())  # f_B moves by -t w as f_j grows by t
            pos = np.flatnonzero(w > 1e-14 * np.abs(w).max())
            if pos.size == 0:
                return None
            lu.replace(int(pos[np.argmin(np.maximum(fB[pos], 0.0) / w[pos])]), j)
    except RuntimeError:  # singular basis (degenerate positions)
        return None
    return None  # pragma: no cover
