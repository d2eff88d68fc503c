"""Linear elastic central-force networks: rigidity matrix, forces, displacements.

Conventions (used by every function here and by :mod:`rigidity.mechanics.stiffness`)
---------------------------------------------------------------------------
* **Bonds.**  Bond ``b = (i, j)`` (a row of ``network.bonds``) has the unit
  vector ``e_b`` from ``i`` to ``j``, with the minimum-image convention along
  periodic axes (:meth:`~rigidity.Network.bond_vectors`).
* **Rigidity matrix.**  ``R`` is a ``scipy.sparse`` CSR matrix of shape
  ``(m, 2 n_free)``; row ``b`` holds ``+e_b`` in the two columns of ``j`` and
  ``-e_b`` in those of ``i``.  Pinned sites have no columns (they never
  move).  Columns are ordered ``x, y`` per free site, free sites in
  increasing index: columns ``2 a, 2 a + 1`` belong to site
  ``free_sites[a]`` (the map returned by :func:`rigidity_matrix`).  The
  extension of the bonds under small displacements ``u`` is ``R u``.
* **Stiffness and mismatch.**  Each bond has a stiffness ``k_b > 0`` (a
  scalar applies to all) and a length mismatch ``eps_b = rest length -
  present length`` (for two disks in contact, ``R_i + R_j - |x_i - x_j|``:
  ``eps > 0`` is an overlap, the bond is compressed).
* **Forces**, positive in compression: ``f_b = k_b (eps_b - (R u)_b)``.  A
  compressed bond pushes ``j`` along ``+e_b`` and ``i`` along ``-e_b``, so
  the bond forces on the free sites are ``R^T f``.
* **Loads** ``F`` have shape ``(n_sites, 2)``.  Loads on pinned sites are
  accepted and carried by the ground: they do not enter the equations (the
  ground's reactions are not returned).
* **Equilibrium** at the free sites: ``R^T f + F = 0``, i.e.
  ``(R^T K R) u = F + R^T K eps`` with ``K = diag(k)``.

Which motions are free: a network with pinned sites must hold every free
site in place (or carry loads only along its rigid parts, see
:func:`solve_elastic`); a network without pinned sites moves freely as a
rigid body, so its loads must have zero net force and zero net torque, and
its displacements are returned without any rigid-body part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rigidity._validation import (
    validate_elastic_decomposition,
    validate_elastic_inputs,
)
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import (
    ConvergenceError,
    FloppyNetworkError,
    InvalidNetworkError,
    InvalidNetworkTypeError,
)
from rigidity.network import Network
from rigidity.pebble.game import decompose

# the tolerances are defined (and documented) with the solvers and
# re-exported here, where the docstrings refer to them
from ._elastic_linalg import (  # noqa: F401
    AMPLIFICATION_MAX,
    BALANCE_RTOL,
    CHECK_RTOL,
    MAX_REFINE,
    MAX_SHIFT_STEPS,
    MINRES_RTOL,
    NULL_RTOL,
    RESTART_RTOL,
    SETTLED_RTOL,
    SHIFT_RTOL,
    STALL_RATIO,
    _acceptable,
    _columns,
    _gauge,
    _matrix,
    _project_out,
    _solve_system,
    _trivial_motions,
    _unit_vectors,
    _unwrapped,
)

__all__ = ["rigidity_matrix", "solve_elastic", "ElasticSolution"]


_METHODS = ("direct", "minres")  # "shifted" is the floppy branch of "direct"


def _check_network(network):
    if not isinstance(network, Network):
        raise InvalidNetworkTypeError(
            f"network must be a rigidity.Network; got {type(network).__name__}"
        )


def rigidity_matrix(network):
    """The rigidity matrix of a network and its column map.

    Parameters
    ----------
    network : Network

    Returns
    -------
    R : scipy.sparse.csr_matrix, shape (n_bonds, 2 * n_free)
        Row ``b = (i, j)``: ``+e_b`` in the columns of ``j``, ``-e_b`` in
        those of ``i`` (``e_b`` the unit vector from ``i`` to ``j``, minimum
        image); pinned sites have no columns.  ``R @ u`` is the extension of
        the bonds under the displacements ``u`` of the free sites.
    free_sites : ndarray of int, shape (n_free,)
        Columns ``2 a`` and ``2 a + 1`` are the x and y displacement of site
        ``free_sites[a]``.

    Raises
    ------
    InvalidNetworkTypeError
        ``network`` is not a :class:`~rigidity.Network`.

    Notes
    -----
    Cost O(n_bonds) time and memory.  A bond between two pinned sites is a
    row of zeros.

    Examples
    --------
    >>> from rigidity import Network, rigidity_matrix
    >>> net = Network([[0, 0], [1, 0], [0, 1]], [[0, 1], [1, 2]], pinned=[0])
    >>> R, free = rigidity_matrix(net)
    >>> free.tolist()
    [1, 2]
    >>> R.toarray().round(3).tolist()
    [[1.0, 0.0, 0.0, 0.0], [0.707, -0.707, -0.707, 0.707]]
    """
    _check_network(network)
    col_of, free = _columns(network.is_pinned)
    unit = _unit_vectors(network.bond_vectors())
    return _matrix(unit, network.bonds, col_of, free.shape[0]), free


# ----------------------------------------------------------------- results
@dataclass(frozen=True, repr=False, eq=False)
class ElasticSolution:
    """Result of :func:`solve_elastic` (arrays are read-only).

    Attributes
    ----------
    displacements : ndarray, shape (n_sites, 2)
        Displacement of every site (zero on pinned sites).  Without pinned
        sites it has no rigid-body part (zero mean translation and, when the
        rotation is a motion of the network, zero mean rotation about the
        centroid).  In a floppy network it is one solution among many (they
        differ by floppy motions): the one of least ``sum_i w_i |u_i|^2``
        (``w_i`` the sum of the stiffnesses at site ``i``), to the solver's
        tolerance; the forces do not depend on the choice.
    forces : ndarray, shape (n_bonds,)
        Bond forces ``f = k (eps - R u)``, positive in compression.
    residual : float
        ``max |R^T f + F|`` over the free coordinates.
    relative_residual : float
        ``residual`` divided by the force scale ``max(|F| + |R|^T (k |eps|
        + |f|))``: the loads, the mismatch forces ``k eps`` and the bond
        forces meeting at a site (0 when they are all zero).  Near 1e-16
        means equilibrium to rounding; it grows with the cancellation in
        ``f = k (eps - R u)`` when the displacements are much larger than
        ``f / k`` (ill-conditioning).  Solutions above :data:`CHECK_RTOL` are
        never returned.
    method : str
        ``"direct"`` (sparse LU), ``"shifted"`` (sparse LU of the shifted
        matrix ``A + delta W`` with iterated refinement, for singular
        systems) or ``"minres"`` (iterative).
    n_floppy : int
        Floppy modes of the network (from the pebble game).
    amplification : float
        ``||A|| ||u|| / ||b||`` (max-norms) of the linear system solved,
        ``A = R^T K R`` (gauge columns removed): a lower bound on its
        condition number; 0 when nothing had to be solved.
    iterations : int
        MINRES iterations, or refinement steps for ``"direct"`` and
        ``"shifted"``.
    """

    displacements: np.ndarray
    forces: np.ndarray
    residual: float
    relative_residual: float
    method: str
    n_floppy: int
    amplification: float
    iterations: int

    def __repr__(self):
        return (
            f"ElasticSolution(n_sites={self.displacements.shape[0]}, "
            f"n_bonds={self.forces.shape[0]}, method={self.method!r}, "
            f"n_floppy={self.n_floppy}, residual={self.residual:.3g}, "
            f"relative_residual={self.relative_residual:.3g}, "
            f"amplification={self.amplification:.3g})"
        )


def _check_balance(pos, free, loads, T):
    if T.size == 0:
        return
    Ff = loads[free].reshape(-1)
    if not np.any(Ff):
        return
    tot = Ff.reshape(-1, 2).sum(axis=0)
    mag = np.abs(Ff).reshape(-1, 2).sum(axis=0)
    bad = np.abs(tot) > BALANCE_RTOL * mag.sum()
    msg_t = ""
    if T.shape[1] == 3:
        torque = float(T[:, 2] @ Ff)
        tmag = float(np.abs(T[:, 2]) @ np.abs(Ff))
        msg_t = f", torque {torque:.6g} about the centroid"
        bad_t = abs(torque) > BALANCE_RTOL * tmag
    else:
        bad_t = False
    if bad.any() or bad_t:
        raise FloppyNetworkError(
            f"loads are not balanced: net force ({tot[0]:.6g}, {tot[1]:.6g}){msg_t} "
            f"(relative tolerance {BALANCE_RTOL:g}); a network without pinned sites "
            "carries only loads with zero net force and torque"
        )


# ---------------------------------------------------------- error messages
def _floppy_message(network, d, raw, free, check_rtol, why):
    site_r = np.zeros(network.n_sites)
    site_r[free] = np.hypot(raw.r[0::2], raw.r[1::2])
    thr = max(check_rtol * float(raw.scale.max()), 1e-3 * float(site_r.max()))
    bad = np.flatnonzero(site_r > thr)
    order = bad[np.argsort(-site_r[bad], kind="stable")]
    pin = network.is_pinned
    grounded = {c for c in range(d.n_clusters) if int(pin[d.cluster_of(c)].sum()) >= 2}
    clusters, isolated, sites = [], [], []
    for v in order.tolist():
        cs = d.clusters_of_site(v).tolist()
        if not cs:
            isolated.append(v)
        if cs and all(c in grounded for c in cs):
            continue  # rigidly held by the ground: not where the imbalance lives
        sites.append(v)
        for c in cs:
            if c not in clusters and c not in grounded:
                clusters.append(c)
    if isolated or sites:
        order = np.array(isolated + sites, dtype=np.int64)
    shown = []
    for c in clusters[:3]:
        s = d.cluster_of(c)
        lst = s[:6].tolist()
        more = ", ..." if s.shape[0] > 6 else ""
        npin = int(pin[s].sum())
        shown.append(
            f"{c} (sites {str(lst)[:-1]}{more}]" + (f", {npin} pinned" if npin else "") + ")"
        )
    where = "the ground" if network.pinned.size else "each other"
    if raw.relative_residual > check_rtol:
        parts = [
            f"{why} (n_floppy={d.n_floppy}): equilibrium fails by {raw.residual:.3g} "
            f"(relative {raw.relative_residual:.3g} > {check_rtol:g}) at sites "
            f"{order[:8].tolist()}{' ...' if order.shape[0] > 8 else ''}"
        ]
    else:
        return (
            f"{why} (n_floppy={d.n_floppy}): the solve amplified its right-hand side by "
            f"{raw.amplification:.3g} > {AMPLIFICATION_MAX:g}, so the stiffness matrix is "
            "singular in float64 and the answer would be rounding noise"
        )
    if shown:
        more = f" and {len(clusters) - 3} more" if len(clusters) > 3 else ""
        parts.append(
            f"; they lie in rigid {'clusters' if len(clusters) > 1 else 'cluster'} "
            f"{', '.join(shown)}{more}, not rigidly connected to {where}"
        )
    if isolated:
        parts.append(f"; sites {isolated[:8]} have no bond")
    return "".join(parts)


# ------------------------------------------------------------------ solver
def solve_elastic(network, stiffness, mismatch=None, loads=None, *, method="direct",
                  decomposition=None, rtol=MINRES_RTOL, check_rtol=CHECK_RTOL,
                  maxiter=None) -> ElasticSolution:
    """Forces and displacements of a linear elastic central-force network.

    Solves ``(R^T K R) u = F + R^T K eps`` (see :mod:`rigidity.mechanics.elastic` for
    the conventions) and returns the displacements ``u`` and the bond forces
    ``f = k (eps - R u)`` (positive in compression).

    Parameters
    ----------
    network : Network
    stiffness : float or array_like, shape (n_bonds,)
        Bond stiffnesses, finite and > 0 (ratio max/min at most 1e16).
    mismatch : array_like, shape (n_bonds,), optional
        Rest length minus present length of each bond (default 0).
    loads : array_like, shape (n_sites, 2), optional
        External force on each site (default 0).  Loads on pinned sites are
        carried by the ground and do not enter the equations.
    method : {"direct", "minres"}, default "direct"
        ``"direct"``: sparse LU factorizations (SuperLU, symmetric mode,
        minimum-degree ordering; see Notes for floppy networks).
        ``"minres"``: MINRES only (no factorization: less memory for very
        large networks, but often far slower).
    decomposition : Decomposition, optional
        ``decompose(network)``, if already computed.
    rtol : float, default 1e-12
        Relative tolerance of MINRES.
    check_rtol : float, default 1e-8
        A solution is returned only if its :attr:`~ElasticSolution.relative_residual`
        is at most this.
    maxiter : int, optional
        MINRES iteration limit (default ``10 * 2 n_free + 100``).

    Returns
    -------
    ElasticSolution

    Raises
    ------
    InvalidNetworkError
        Bad stiffness, mismatch or loads (shape, NaN or inf, stiffness <= 0,
        magnitudes that would overflow float64), or a decomposition of
        another network.
    InvalidNetworkTypeError
        ``network`` is not a Network, or an input is not numeric.
    FloppyNetworkError
        The loads cannot be carried: unbalanced loads on a network without
        pinned sites, a load on a site without bonds, or loads with a
        component along a floppy motion (the message names the rigid
        clusters involved), or along a mechanism of a degenerate geometry
        (e.g. exactly collinear bonds).
    ConvergenceError
        MINRES reached ``maxiter`` before equilibrium was reached.

    Notes
    -----
    Three cases, decided by the pebble game (:func:`~rigidity.decompose`):

    1. Pinned sites and no floppy mode: ``R^T K R`` is symmetric positive
       definite and is factorized directly, followed by iterative
       refinement on the force-form residual ``R^T f + F`` (at most
       :data:`MAX_REFINE` steps, while the corrections contract).
    2. No pinned site, rigid (only the trivial motions): the loads must have
       zero net force and zero torque (relative tolerance
       :data:`BALANCE_RTOL`), else :class:`FloppyNetworkError`.  Three
       coordinates are fixed (x and y of the site nearest the centroid, and
       the coordinate of the farthest site that a rotation moves most), the
       system is solved directly, and the rigid motions are projected out of
       ``u``.  In a periodic box the rotation is a motion only when no cycle
       of bonds winds around the box; otherwise only the translations are
       fixed and the torque is not checked.
    3. Floppy (``n_floppy > 0``): the forces are still unique when the loads
       are orthogonal to every floppy motion (mismatches always are).  The
       singular system is shifted, ``S = A + delta W`` with ``W`` the sum of
       the stiffnesses at each site and ``delta =`` :data:`SHIFT_RTOL` ``*
       max W``, factorized once, and refined (iterated Tikhonov, each
       correction cleared of its null-space part by one more solve; at most
       :data:`MAX_SHIFT_STEPS` steps, while the corrections contract; a
       mode of stiffness ``lambda`` converges by ``delta / (lambda +
       delta)`` per step).  This converges to the least-squares solution of
       least ``sum_i w_i |u_i|^2``: for consistent loads, the solution; a
       load with a component along a floppy motion leaves that component as
       the residual (or makes the corrections stall), and
       :class:`FloppyNetworkError` names the rigid clusters that carry the
       unbalanced sites.  If the corrections shrink, but too slowly (modes
       not much stiffer than ``delta``), MINRES
       (preconditioned by ``W``, tolerance ``rtol``, one restart on the
       force-form residual) takes over from zero.  ``method="minres"`` uses
       MINRES in all three cases.

    Whatever the path, nothing is returned unless the relative residual is
    at most ``check_rtol`` and the solve amplified its right-hand side by at
    most :data:`AMPLIFICATION_MAX` (beyond that the stiffness matrix is
    singular in float64: a direct solve that fails either test is retried
    as in case 3, then refused).

    Accuracy: forces and displacements are exact to about ``kappa *
    1e-16`` relative, ``kappa`` the condition number of ``R^T K R`` (on the
    complement of its null space), and often much better: with iterative
    refinement, nearly collinear bonds at an angle ``theta`` (``kappa ~
    theta^-2``) give forces to about ``1e-16 / theta``.  The relative
    residual does not see errors along soft directions, which is why the
    amplification is reported too.  Cost: the decomposition is near-linear; the LU
    factorization of a 2D network costs about ``O(n^1.5)`` time and
    ``O(n log n)`` memory (about 0.3 s for 10^4 sites, 5 s for 10^5); a
    refinement step costs one pair of triangular solves.  Each MINRES
    iteration costs ``O(n_bonds)``, and their number grows with the square
    root of the condition number (a floppy diluted lattice of 10^4 sites
    takes about a minute).

    Examples
    --------
    A site hanging from two pinned sites under its weight:

    >>> import numpy as np
    >>> from rigidity import Network, solve_elastic
    >>> net = Network([[-1, 0], [1, 0], [0, -1]], [[0, 2], [1, 2]], pinned=[0, 1])
    >>> sol = solve_elastic(net, 1.0, loads=[[0, 0], [0, 0], [0, -1]])
    >>> np.round(sol.forces, 6).tolist()   # tensile: negative
    [-0.707107, -0.707107]
    >>> sol.method, sol.relative_residual < 1e-14
    ('direct', True)

    A bar between two pinned sites, 1% too long for its gap, pushes with
    ``k eps``:

    >>> bar = Network([[0, 0], [1, 0]], [[0, 1]], pinned=[0, 1])
    >>> solve_elastic(bar, 2.0, mismatch=[0.01]).forces.tolist()
    [0.02]
    """
    _check_network(network)
    if method not in _METHODS:
        raise InvalidNetworkError(f"method must be one of {_METHODS}; got {method!r}")
    m, n = network.n_bonds, network.n_sites
    k, eps, F_all = validate_elastic_inputs(stiffness, mismatch, loads, m, n)
    for name, v in (("rtol", rtol), ("check_rtol", check_rtol)):
        if not (isinstance(v, (int, float)) and 0 < v < 1):
            raise InvalidNetworkError(f"{name} must be a number in (0, 1); got {v!r}")
    if maxiter is not None and (not isinstance(maxiter, (int, np.integer)) or maxiter < 1):
        raise InvalidNetworkError(f"maxiter must be a positive integer or None; got {maxiter!r}")
    if decomposition is None:
        d = decompose(network)
    else:
        validate_elastic_decomposition(decomposition, n, m, network.pinned.shape[0])
        d = decomposition
    return _solve(network, k, eps, F_all, d, method, rtol, check_rtol, maxiter)


def _solve(network, k, eps, F_all, d, method, rtol, check_rtol, maxiter):
    """solve_elastic after validation."""
    n = network.n_sites
    col_of, free = _columns(network.is_pinned)
    vectors = network.bond_vectors()
    R = _matrix(_unit_vectors(vectors), network.bonds, col_of, free.shape[0])
    F = F_all[free].reshape(-1)
    freestanding = network.pinned.size == 0
    T = np.zeros((0, 0))
    pos = network.positions
    if freestanding and free.size:
        pos = _unwrapped(network.positions, network.bonds, vectors, network.box)
        T = _trivial_motions(pos, free, R)
        _check_balance(pos, free, F_all, T)
    # a load on a free site without bonds can never be carried
    deg = np.bincount(network.bonds.reshape(-1), minlength=n) if network.n_bonds else np.zeros(n)
    lonely = np.flatnonzero((deg[free] == 0) & np.any(F_all[free] != 0, axis=1))
    if lonely.size and not (freestanding and free.size == 1):
        v = int(free[lonely[0]])
        raise FloppyNetworkError(
            f"site {v} has a load {F_all[v].tolist()} but no bond (sites "
            f"{free[lonely][:8].tolist()} are loaded and free-floating)"
        )
    raw = None
    why = "loads have a component along a floppy motion"
    if method == "direct":
        if d.n_floppy == 0:
            fixed = _gauge(pos, free, T) if freestanding else []
            try:
                raw = _solve_system(R, k, eps, F, fixed, "direct", rtol, maxiter)
            except RuntimeError:  # exactly singular: degenerate positions
                raw = None
            if raw is not None and not _acceptable(raw, check_rtol):
                raw = None
            if raw is None:
                why = ("the network is generically rigid but its positions are degenerate "
                       "(e.g. collinear bonds) and the loads excite one of their mechanisms")
        if raw is None:
            raw = _solve_system(R, k, eps, F, [], "shifted", rtol, maxiter)
            if not _acceptable(raw, check_rtol):
                if raw.ratio:  # settled: the residual is a floppy component of the loads
                    raise FloppyNetworkError(
                        _floppy_message(network, d, raw, free, check_rtol, why))
                raw = None  # converging too slowly: let MINRES try
    if raw is None:
        raw = _solve_system(R, k, eps, F, [], "minres", rtol, maxiter)
        if not _acceptable(raw, check_rtol):
            if raw.info > 0 and raw.relative_residual > check_rtol:
                raise ConvergenceError(
                    f"MINRES stopped after {raw.iterations} iterations with relative "
                    f"residual {raw.relative_residual:.3g} > {check_rtol:g} (raise maxiter; "
                    f"if the network is floppy, n_floppy={d.n_floppy}, the loads may also "
                    "have a component along a floppy motion)"
                )
            raise FloppyNetworkError(_floppy_message(network, d, raw, free, check_rtol, why))
    u = raw.u
    if freestanding:
        u = _project_out(u, T)
    disp = np.zeros((n, 2))
    disp[free] = u.reshape(-1, 2)
    return ElasticSolution(
        displacements=_ro(disp),
        forces=_ro(raw.f),
        residual=raw.residual,
        relative_residual=raw.relative_residual,
        method=raw.method,
        n_floppy=int(d.n_floppy),
        amplification=float(raw.amplification),
        iterations=int(raw.iterations),
    )
