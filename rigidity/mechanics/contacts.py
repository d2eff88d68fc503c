"""Unilateral (push-only) contacts and their rigid limit.

Every bond of the network is a *candidate contact* between two grains: it
can push but never pull.  The conventions are those of
:mod:`rigidity.mechanics.elastic` (rigidity matrix ``R``, mismatch ``eps = rest -
present length``, for disks ``R_i + R_j - |x_i - x_j|`` so ``eps > 0`` is an
overlap; forces positive in compression; equilibrium ``R^T f + F = 0`` at the
free sites).  Two problems:

* :func:`solve_unilateral`, soft grains of stiffness ``scale * k``:
  ``f_b = scale k_b max(0, eps_b - (R u)_b)``;
* :func:`rigid_limit`, ``scale -> infinity``: no interpenetration, forces
  from a linear program.

Both return a :class:`ContactState`.  By Moukarzel's argument (Phys. Rev. Lett. 81, 1634 (1998),
1998) the contact network of the rigid limit carries no self stress: for
generic gaps it has no redundant contact (``n_redundant == 0``).
:func:`disk_contacts` lists the candidate contacts of a disk packing.
"""

from __future__ import annotations

import numpy as np

from rigidity._validation import (
    check_elastic_range,
    validate_contact_options,
    validate_lp_method,
    validate_stiffness,
    validate_unilateral_scale,
    validate_unilateral_start,
)
from rigidity.exceptions import ConvergenceError, InvalidNetworkError

from . import _contact_ipm as _ipm
from ._contact_block import (  # noqa: F401  (constants re-exported)
    BLOCK_MAXITER,
    BLOCK_STALL,
    CONTINUATION_DEPTH,
    CONTINUATION_FACTOR,
    MU_RTOL,
    block_active_set,
    phase_length,
)
from ._contact_linalg import (  # noqa: F401  (constants re-exported)
    EQP_RTOL,
    GAP_RTOL,
    LP_METHODS,
    STEP_RTOL,
    WorkCounter,
    _Failed,
    active_set,
)
from ._contact_state import (  # noqa: F401  (ContactState, ACTIVE_RTOL public here)
    ACTIVE_RTOL,
    ContactState,
    _check_pinned_overlap,
    _lp,
    _setup,
    _state,
)
from ._disk_contacts import disk_contacts  # noqa: F401  (public here)
from ._elastic_linalg import _gauge, _project_out, _trivial_motions, _unwrapped

__all__ = ["ContactState", "solve_unilateral", "rigid_limit", "disk_contacts"]


# ------------------------------------------------------------------ soft
def solve_unilateral(network, stiffness, mismatch=None, loads=None, scale=1.0, *,
                     maxiter=None, method="ipm", initial=None) -> ContactState:
    """Equilibrium of push-only elastic contacts (small displacements).

    Every bond is a candidate contact with force ``f_b = scale k_b max(0,
    eps_b - (R u)_b)``; the displacements ``u`` of the free sites satisfy
    ``R^T f + F = 0``.

    Parameters
    ----------
    network : Network
    stiffness : float or array_like, shape (n_bonds,)
        Contact stiffnesses ``k``, finite and > 0.
    mismatch : array_like, shape (n_bonds,), optional
        Overlaps ``eps`` (negative: a gap), default 0.
    loads : array_like, shape (n_sites, 2), optional
        External forces (loads on pinned sites are carried by the ground).
    scale : float, default 1.0
        Common stiffness factor ``lambda > 0`` (``k -> lambda k``).
    maxiter : int, optional
        Iteration limit, block and single-pivot steps together (default
        ``50 + 4 n_bonds`` plus the block phases: at most ``2 +
        CONTINUATION_DEPTH = 4`` phases of ``max(60, ceil(sqrt(n_bonds)))``
        iterations).
    method : {"ipm", "block", "active-set"}, default "ipm"
        ``"ipm"``: an interior point (Mehrotra's method on the normal
        equations with CHOLMOD, Clarabel after it when its point does not
        lead to the answer) identifies the closed contacts, the block method
        makes the answer exact from there (see Notes); ``"block"``: the
        primal-dual active-set method with its safeguard, from ``initial``
        or all contacts closed;
        ``"active-set"``: the single-pivot primal active-set method from the
        rigid-limit LP vertex (slowest).  The last two are kept as
        references.
    initial : ContactState or ndarray of bool, optional
        ``"ipm"`` and ``"block"``: a first working set (closed contacts),
        e.g. the state at the previous scale of a sweep (a warm start).
        ``"ipm"`` runs at most ``WARM_MAXITER = 5`` block iterations from it
        and calls the interior point only if they do not converge;
        ``"block"`` starts there (default all candidate contacts closed).
        It changes the path, not the answer.

    Returns
    -------
    ContactState
        ``method`` names what ran: ``"ipm+normal+polish"`` (the exact solve
        on the contacts of the normal-equation interior point passed the
        KKT test), ``"ipm+normal+block"`` (block iterations corrected that
        set), ``"ipm+polish"`` / ``"ipm+block"`` (the same from Clarabel's
        point: the normal-equation point did not lead there, or ``cvxopt``
        is missing, or no site is pinned), ``"warm+block"`` (converged
        from ``initial``), ``"primal-dual-active-set"``, with
        ``"+continuation"`` / ``"+active-set"`` when those phases ran, or
        ``"active-set"``; ``iterations`` the active-set steps, and
        ``ipm_iterations``, ``factorizations``, ``pebble_games``,
        ``used_lp`` the work; ``ties`` (``n_ties``) the contacts whose
        state is a roundoff tie (force and gap both within ``TIE_FACTOR =
        10`` times the KKT tolerances below; either state passes the test,
        the forces do not depend on it to that tolerance).

    Raises
    ------
    InvalidNetworkError, InvalidNetworkTypeError
        Bad stiffness, mismatch, loads, scale or options (raised before any
        solve), or an overlap between two pinned sites when ``eps > 0``
        there.
    FloppyNetworkError
        The loads cannot be carried by compressive contacts (no force ``f >=
        0`` balances them: a contact-loss mechanism, a loaded site without
        candidate contacts, or unbalanced loads without pinned sites); the
        energy would decrease without bound.
    ConvergenceError
        ``maxiter`` reached, or the interior point stopped without the
        status ``Solved`` (the message names its status).

    Notes
    -----
    The equilibria are the minimisers of the convex, continuously
    differentiable, piecewise-quadratic energy ``E(u) = 1/2 sum_b scale k_b
    max(0, eps_b - (R u)_b)^2 - F . u`` (its gradient is ``-(R^T f + F)``).
    Writing ``1/2 c max(0, x)^2 = max_{f >= 0} (f x - f^2 / (2 c))`` and
    exchanging min and max gives the dual, a strictly convex QP in the
    forces::

        minimise  q(f) = sum_b f_b^2 / (2 scale k_b) - eps . f
        subject to  R^T f + F = 0,  f >= 0,

    whose Lagrange multipliers of the equilibrium constraints are the
    displacements ``u``.  Its KKT conditions are exactly the contact law:
    ``f_b = scale k_b (eps_b - (R u)_b)`` where ``f_b > 0`` and ``eps_b - (R
    u)_b <= 0`` where ``f_b = 0``.  So the forces are unique, and a solution
    exists exactly when the constraints are feasible (some push-only forces
    balance the loads), else :class:`FloppyNetworkError`.  Both methods stop
    only on this KKT test (forces ``>= -1e-12`` times the force scale, gaps
    of open contacts ``<= GAP_RTOL = 1e-11`` times ``max |eps| + max |R
    u|``, equilibrium of the sub-network solve to ``CHECK_RTOL = 1e-8``
    relative, in practice ~1e-15), so whichever path is taken the result is
    the unique KKT point to that tolerance.

    A working set ``B`` (closed contacts) defines an equality QP, the linear
    elastic solve of the sub-network ``B`` (``f_B = scale k_B (eps_B - R_B
    u)``, ``R_B^T f_B = -F``): direct sparse LU with refinement, or the
    shifted least-norm solve of :func:`~rigidity.solve_elastic` when ``B``
    is floppy.

    Methods, in short (the full discussion, with why each terminates, is the
    "contact solver" section of the mechanics page of the documentation):

    * ``"ipm"`` (default): an interior point solves the force QP to 1e-8
      (relative residuals and complementarity): first Mehrotra's
      predictor-corrector on the ``N x N`` normal equations ``R^T D R``,
      factorised by CHOLMOD's supernodal Cholesky (``cvxopt``; pinned
      networks only), then, if it stops without a point or its point does
      not lead to the answer within 5 block iterations, Clarabel's
      (``IPM_TOL = 1e-8``); a contact is taken as closed when its force
      outweighs its complementary gap (contacts where both are below ``10
      sqrt(accuracy)`` are reported as ambiguous, not forced); the exact
      sub-network solve and KKT test on that set decide, and a set that
      fails goes to at most 5 block iterations, then once more from a
      1e-12 Clarabel point, and only then to the full block method (an
      infeasible load is diagnosed on Clarabel's status); the block
      iterations from the interior point solve relative to its
      displacements (on a floppy active network
      their floppy components stay the interior point's).  An equilibrium
      polish (up to three refinement steps on the active network, a
      diagonally shifted one where it is floppy) brings the relative
      residual to ~1e-16.
    * ``"block"``: the primal-dual active-set (semismooth Newton) method of
      Hintermüller, Ito & Kunisch (SIAM J. Optim. 13, 865, 2002), globalised
      by an exact line search on ``E``, with continuation from softer grains
      and the single-pivot method as its safeguard.
    * ``"active-set"``: the primal active-set method for convex QP from the
      rigid-limit LP vertex (Nocedal & Wright, Alg. 16.3), with spanning
      working sets, Bland's rule in degenerate runs and a cycling watch
      whose LP certifies optimality or leaves the point: finite in exact
      arithmetic; one contact per step (slow on soft packings).

    Cost: one interior-point solve (20-60 iterations of one sparse Cholesky
    of the ``N x N`` normal matrix each, ``N`` twice the free sites) plus
    one or two sub-network solves; memory about 10 kB per disk at 10^5 disks;
    the block and active-set methods cost one or two factorisations per
    iteration (``benchmarks/bench_contacts.py``).

    Examples
    --------
    A disk resting on two pinned disks, one of them too far to touch: the
    weight is carried by the overlapping contact only while the other stays
    open.

    >>> import numpy as np
    >>> from rigidity import Network, solve_unilateral
    >>> net = Network([[0, 0], [2.2, 0], [0, 1]], [[0, 2], [1, 2]], pinned=[0, 1])
    >>> st = solve_unilateral(net, 100.0, mismatch=[0.01, -0.2],
    ...                       loads=[[0, 0], [0, 0], [0, -1]])
    >>> st.active.tolist(), np.round(st.forces, 6).tolist()
    ([True, False], [1.0, 0.0])
    >>> st.method, st.iterations, st.n_redundant, bool(st.relative_residual < 1e-12)
    ('ipm+normal+polish', 1, 0, True)

    Warm start at a larger scale from that state; the single-pivot method
    agrees:

    >>> st2 = solve_unilateral(net, 100.0, [0.01, -0.2], [[0, 0], [0, 0], [0, -1]],
    ...                        scale=10.0, initial=st)
    >>> st2.method, st2.iterations, st2.used_lp
    ('warm+block', 1, False)
    >>> old = solve_unilateral(net, 100.0, [0.01, -0.2], [[0, 0], [0, 0], [0, -1]],
    ...                        scale=10.0, method="active-set")
    >>> old.method, bool(np.allclose(old.forces, st2.forces, rtol=1e-12, atol=0))
    ('active-set', True)
    """
    eps, F_all, free, R = _setup(network, mismatch, loads)
    m = network.n_bonds
    k = validate_stiffness(stiffness, m)
    s = validate_unilateral_scale(scale)
    maxiter = validate_contact_options(
        maxiter, 50 + 4 * m + (CONTINUATION_DEPTH + 2) * phase_length(m))
    B0 = validate_unilateral_start(method, initial, m)
    ks = s * k
    check_elastic_range(ks, eps, F_all)
    F = F_all[free].reshape(-1)
    _check_pinned_overlap(network, eps)
    work = WorkCounter()
    args = (network.n_sites, network.bonds, network.pinned)
    gauge = _free_gauge(network, R, free)
    try:
        if F.size == 0:  # nothing free: nothing moves
            f, u, iters, name = np.zeros(m), np.zeros(0), 0, "active-set"
        elif method == "ipm":
            f, u, iters, name = _ipm.unilateral(
                R, ks, eps, F, B0, *args, maxiter, lambda: _lp(network, R, eps, F)[0], work,
                gauge, lambda: _lp(network, R, eps, F))
            if network.pinned.size:  # (without: trivial motions, H_A singular)
                f, u = _ipm.equilibrium_polish(R, ks, F, f, u, work)
        elif method == "active-set":
            f0 = _lp(network, R, eps, F)[0]
            work.lp = True
            f, u, iters = active_set(R, ks, eps, F, f0, *args, maxiter, gauge=gauge, count=work)
            name = "active-set"
        else:
            def feasible():
                return _lp(network, R, eps, F)[0]

            start = np.ones(m, dtype=bool) if B0 is None else B0
            f, u, iters = block_active_set(R, ks, eps, F, start, *args, maxiter, feasible,
                                           work, gauge=gauge)
            name = ("primal-dual-active-set" + ("+continuation" if work.continuation else "")
                    + ("+active-set" if work.fallback else ""))
    except _Failed as exc:
        raise ConvergenceError(
            f"solve_unilateral stopped after {exc.iterations} active-set iterations: "
            f"{exc.why}") from None
    except _ipm.IpmFailed as exc:
        raise ConvergenceError(f"solve_unilateral: the interior point (Clarabel) stopped "
                               f"after {exc.iterations} iterations with status "
                               f"{exc.status!r}") from None
    if network.pinned.size == 0 and free.size:
        pos = _unwrapped(network.positions, network.bonds, network.bond_vectors(), network.box)
        u = _project_out(u, _trivial_motions(pos, free, R))
    # a force at the rounding level is a contact exactly at its threshold: 0
    top = max(float(np.abs(F).max()) if F.size else 0.0, float(f.max()) if m else 0.0)
    if m and not np.any(F):  # no loads: the overlaps set the force scale (else a
        # rounding force, e.g. of a closed set whose exact forces are 0, is its own scale)
        top = max(top, float((ks * np.maximum(eps, 0.0)).max()))
    f = np.where(f > STEP_RTOL * top, f, 0.0)
    return _state(network, R, free, eps, F_all, f, u, 1.0 / ks, iters, name, s, work,
                  ties=_ties(R, eps, f, u, ks, top))


#: a contact is a roundoff tie when its force and its gap are both within
#: this many times the KKT test's tolerances (``ContactState.ties``)
TIE_FACTOR = 10.0


def _ties(R, eps, f, u, ks, top):
    """Contacts whose force (``<= TIE_FACTOR STEP_RTOL top``) and gap ``h =
    eps - R u - f / ks`` (``>= -TIE_FACTOR GAP_RTOL (max |eps| + max |R u|)``)
    are both at the tolerance level (bool mask)."""
    if f.size == 0:
        return np.zeros(0, dtype=bool)
    Ru = R @ u if u.size else np.zeros(f.size)
    h = eps - Ru - f / ks
    lscale = float(np.abs(eps).max()) + float(np.abs(Ru).max())
    return (f <= TIE_FACTOR * STEP_RTOL * top) & (h >= -TIE_FACTOR * GAP_RTOL * lscale)


def _free_gauge(network, R, free):
    """Columns fixing the trivial motions of a free-standing network (none
    when sites are pinned)."""
    if network.pinned.size or free.size == 0:
        return []
    pos = _unwrapped(network.positions, network.bonds, network.bond_vectors(), network.box)
    return _gauge(pos, free, _trivial_motions(pos, free, R))


# ----------------------------------------------------------------- rigid
def rigid_limit(network, mismatch, loads=None, *, active_rtol=ACTIVE_RTOL,
                lp_method="ipm") -> ContactState:
    """Contact forces of rigid grains: the limit ``scale -> infinity`` of
    :func:`solve_unilateral`, as a linear program.

    Parameters
    ----------
    network : Network
    mismatch : array_like, shape (n_bonds,)
        Overlaps ``eps`` (``-eps`` is the gap of each candidate contact).
    loads : array_like, shape (n_sites, 2), optional
    active_rtol : float, default 1e-9
        A contact is active when its force exceeds ``active_rtol`` times the
        largest load or force; smaller LP forces are set to 0.
    lp_method : {"ipm", "highs-ipm", "highs-ds"}, default "ipm"
        ``"ipm"``: Clarabel's interior point (on the dual LP below, ``x =
        u``; its cone duals are the forces) identifies the closed contacts,
        extended by a pebble game to a basis, whose square solve gives a
        vertex accepted by an exact KKT test (``method = "ipm+vertex"``);
        when it fails (or without pinned sites) the HiGHS interior point
        runs (``"ipm+highs-ipm"``).  Else a ``scipy.optimize.linprog``
        method: HiGHS interior point followed by
        its crossover to a basic solution (also what
        :func:`solve_unilateral` uses for its LP), or the HiGHS dual simplex.
        Both return a vertex (checked: an
        interior-point result with more positive forces than equations is
        re-solved by the dual simplex, and ``method`` says so) to HiGHS'
        default feasibility tolerance 1e-7; on the layered piles of
        ``benchmarks/bench_contacts.py`` they gave the same active contacts
        and forces to 1e-11, the interior point 7x faster at 3025 disks.

    Returns
    -------
    ContactState
        ``scale = inf``, ``method`` the LP method that ran, ``iterations``
        its iterations (``"ipm+vertex"``: Clarabel's); ``displacements`` are
        the LP dual variables (one optimal choice) and ``gaps = eps - R u <= 0``.

    Raises
    ------
    InvalidNetworkError, InvalidNetworkTypeError
        Bad inputs; or overlaps that no displacement removes (a bond
        between two pinned sites with ``eps > 0``, or the LP is unbounded:
        a compressive self stress on overlapping contacts).
    FloppyNetworkError
        No compressive contact forces balance the loads (LP infeasible).

    Notes
    -----
    The problem pair.  The soft problem's forces solve the dual QP
    ``min sum_b f_b^2 / (2 scale k_b) - eps . f`` subject to ``R^T f + F =
    0``, ``f >= 0`` (see :func:`solve_unilateral`).  As ``scale -> infinity``
    the quadratic term vanishes, leaving the LP (forces, primal)::

        minimise  -eps . f   subject to  R^T f = -F,  f >= 0.

    Its Lagrangian ``-eps . f + u . (R^T f + F) = f . (R u - eps) + F . u``
    is bounded below over ``f >= 0`` only if ``eps - R u <= 0``, which gives
    the dual LP (displacements)::

        maximise  F . u      subject to  eps - R u <= 0:

    the rigid grains move (to first order) so that the loads do the most
    work without any interpenetration, i.e. they minimise the potential
    energy ``-F . u`` under the non-overlap constraints.  The optimality
    conditions are equilibrium, ``f >= 0``, no overlap and complementarity
    ``f_b (eps_b - (R u)_b) = 0``: only closed contacts push, exactly the
    ``scale -> infinity`` limit of ``f_b = scale k_b max(0, eps_b - (R
    u)_b)``.  The forces do not depend on ``k`` (when the LP solution is
    unique; otherwise the soft forces converge to the optimum of least ``sum
    f^2 / k``).

    A vertex (basic) optimum, which both LP methods return, has linearly
    independent active rows of ``R``: at most ``2 n_free`` active contacts
    and no self stress.  Independent rows at these positions imply generic
    independence, so the active network has ``n_redundant == 0`` (the
    Moukarzel isostaticity of rigid packings); for generic gaps the optimum
    is unique and non-degenerate.  The interior point alone would not do:
    without crossover its optimum of a degenerate LP is interior to the
    optimal face (every contact active, redundant); crossover moves it to a
    vertex, and so does the basis solve of ``lp_method="ipm"`` (a square,
    regular ``R_B``: at most ``N`` positive forces).  Cost: the LP
    dominates (see ``benchmarks/bench_contacts.py``).

    Examples
    --------
    A disk on three pinned disks, all three touching (overlaps 0.01, 0.02
    and 0.005): the rigid disk rests on two of them, and the active network
    is isostatic.

    >>> import numpy as np
    >>> from rigidity import Network, rigid_limit
    >>> pos = [[-1, 0], [0, -1.1], [1, 0.05], [0, 1]]
    >>> net = Network(pos, [[0, 3], [1, 3], [2, 3]], pinned=[0, 1, 2])
    >>> st = rigid_limit(net, [0.01, -0.02, 0.005], loads=[[0, 0]] * 3 + [[0, -1]])
    >>> st.active.tolist(), st.n_redundant
    ([True, False, True], 0)
    >>> bool(st.relative_residual < 1e-12), bool(st.gaps.max() < 1e-12)
    (True, True)
    >>> hi = rigid_limit(net, [0.01, -0.02, 0.005], loads=[[0, 0]] * 3 + [[0, -1]],
    ...                  lp_method="highs-ipm")
    >>> st.method, hi.method, bool(np.abs(hi.forces - st.forces).max() < 1e-9)
    ('ipm+vertex', 'highs-ipm', True)
    """
    eps, F_all, free, R = _setup(network, mismatch, loads)
    if not (isinstance(active_rtol, (int, float)) and 0 < active_rtol < 1):
        raise InvalidNetworkError(f"active_rtol must be a number in (0, 1); got {active_rtol!r}")
    lp_method = validate_lp_method(lp_method, ("ipm",) + LP_METHODS)
    check_elastic_range(np.ones(1), eps, F_all)
    F = F_all[free].reshape(-1)
    m = network.n_bonds
    out = None
    if lp_method == "ipm":
        _check_pinned_overlap(network, eps)
        try:
            out = _ipm.rigid(R, eps, F, network.n_sites, network.bonds, network.pinned,
                             lambda: _lp(network, R, eps, F))
        except _ipm.IpmFailed as exc:
            raise ConvergenceError(f"rigid_limit: the interior point (Clarabel) stopped after "
                                   f"{exc.iterations} iterations with status "
                                   f"{exc.status!r}") from None
    if out is not None:
        f, u, nit = out
        lp_method = "ipm+vertex"
    else:
        ran = lp_method == "ipm" and network.pinned.size and F.size
        f, u, nit, lp_method = _lp(network, R, eps, F,
                                   "highs-ipm" if lp_method == "ipm" else lp_method)
        lp_method = ("ipm+" if ran else "") + lp_method
    top = max(float(np.abs(F).max()) if F.size else 0.0, float(f.max()) if m else 0.0)
    f = np.where(f > active_rtol * top, f, 0.0)
    return _state(network, R, free, eps, F_all, f, u, np.zeros(m), nit, lp_method, np.inf,
                  ipm_iterations=nit if lp_method == "ipm+vertex" else 0)
