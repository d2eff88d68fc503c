"""Load stresses and self stresses under the stiffness scaling ``k -> lambda k``.

Linearity splits the bond forces of an elastic network (conventions of
:mod:`rigidity.mechanics.elastic`) into two parts (Moukarzel 1998):

* **load stresses** ``f_load``: the forces under the loads ``F`` with no
  mismatch.  They balance the loads, ``R^T f_load + F = 0``, and do not
  change when every stiffness is multiplied by ``lambda``;
* **self stresses** ``f_self``: the forces from the mismatches ``eps`` with
  no load.  They balance by themselves, ``R^T f_self = 0`` (the left null
  space of ``R``), and are proportional to ``lambda``.

So the forces at stiffness ``lambda k`` are ``f_load + lambda f_self``
exactly.  :func:`stiffness_scaling` computes the two parts by two separate
solves at ``lambda = 1`` and evaluates any ``lambda`` by that sum, which
keeps ``f_load`` to full accuracy even when ``lambda f_self`` is 10^16
times larger (a single solve at stiffness ``lambda k`` would lose it in the
rounding of the self stresses).

Since a bounded self stress must pull somewhere (a site on the envelope of an
overconstrained region is reached by bonds from one side only), some bond
with ``f_self < 0`` becomes tensile once ``lambda`` is large enough: the
critical scale at which the first compressive bond turns tensile is where a
packing of non-cohesive grains must open a contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rigidity._validation import (
    validate_elastic_decomposition,
    validate_elastic_inputs,
    validate_scale,
)
from rigidity.exceptions import ConvergenceError, InvalidNetworkError
from rigidity.pebble.decomposition import Decomposition
from rigidity.pebble.game import decompose

from ._elastic_linalg import (
    CHECK_RTOL,
    MINRES_RTOL,
    NULL_RTOL,
    _acceptable,
    _columns,
    _matrix,
    _solve_system,
    _unit_vectors,
    _unwrapped,
)
from .elastic import (
    _METHODS,
    ElasticSolution,
    _check_network,
    _ro,
    _solve,
    rigidity_matrix,
)

__all__ = ["stiffness_scaling", "StiffnessScaling"]

#: default relative tolerance below which a force counts as zero (relative
#: to the largest force of its kind), for signs in :class:`StiffnessScaling`
ZERO_RTOL = 1e-10


def _rms(x):
    if x.size == 0:
        return 0.0
    s = float(np.abs(x).max())
    if s == 0.0:
        return 0.0
    return s * float(np.sqrt(np.mean((x / s) ** 2)))


@dataclass(frozen=True, repr=False, eq=False)
class StiffnessScaling:
    """Load and self stresses of a network (result of :func:`stiffness_scaling`).

    Arrays are read-only; bond forces are positive in compression.

    Attributes
    ----------
    f_load : ndarray, shape (n_bonds,)
        Forces from the loads alone (no mismatch); independent of ``lambda``.
    f_self : ndarray, shape (n_bonds,)
        Forces from the mismatches alone (no load) at ``lambda = 1``; exactly
        zero outside ``decomposition.overconstrained``.
    critical_scale : float
        Smallest ``lambda > 0`` at which a bond that is compressive for
        smaller ``lambda`` turns tensile: the minimum of ``-f_load / f_self``
        over the bonds with ``f_self < 0`` and ``f_load > 0`` (both beyond
        the zero tolerance); ``inf`` if there is none.
    critical_bond : int
        The bond reaching it (the first one on a tie), -1 if none.
    tensile_limit : ndarray of bool, shape (n_bonds,)
        Bonds that are tensile as ``lambda -> inf``: ``f_self < 0``, or
        ``f_self`` zero (within the tolerance) and ``f_load < 0``.
    isostaticity : float
        ``I = rms_b(k_b eps_b) / rms_b(f_load_b)`` over all bonds, the
        paper's ``I = k epsilon / f_L``: ``k_b eps_b`` is the force bond
        ``b`` would carry if it were held at its present length, the scale
        of the self stresses its mismatch can cause (``f_self`` is the
        projection of ``k eps`` on the self stresses in the ``1/k``-weighted
        norm, so ``sum f_self^2 / k <= sum k eps^2``: for equal stiffnesses
        ``rms(f_self) <= rms(k eps)``), while ``rms(f_load)`` is the typical
        load stress.  ``I >> 1``: self stresses would dominate and tensile
        bonds appear (a granular packing becomes isostatic).  It scales as
        ``lambda I``.  ``inf`` without load stresses, ``nan`` when both
        are zero.
    self_stress_residual : float
        ``max |R^T f_self|`` over the free coordinates divided by
        ``max(|R|^T |f_self|)`` (0 without self stress): how exactly
        ``f_self`` balances.
    load_solution : ElasticSolution
        The load solve (its displacements, residual, method).
    zero_rtol : float
        Tolerance used for the signs: ``|f_self_b| <= zero_rtol *
        max |f_self|`` counts as zero, likewise for ``f_load``.
    decomposition : Decomposition
        The pebble-game decomposition used.
    """

    f_load: np.ndarray
    f_self: np.ndarray
    critical_scale: float
    critical_bond: int
    tensile_limit: np.ndarray
    isostaticity: float
    self_stress_residual: float
    load_solution: ElasticSolution
    zero_rtol: float
    decomposition: Decomposition

    def forces(self, scale) -> np.ndarray:
        """Bond forces at stiffness ``scale * k``: ``f_load + scale * f_self``.

        Parameters
        ----------
        scale : float or array_like of float
            Stiffness factors ``lambda >= 0`` (any shape).

        Returns
        -------
        ndarray, shape ``np.shape(scale) + (n_bonds,)``

        Raises
        ------
        InvalidNetworkError
            A scale is negative, NaN or infinite.
        """
        s = validate_scale(scale)
        return self.f_load + s[..., None] * self.f_self

    def __repr__(self):
        return (
            f"StiffnessScaling(n_bonds={self.f_load.shape[0]}, "
            f"n_overconstrained={int(self.decomposition.overconstrained.sum())}, "
            f"critical_scale={self.critical_scale:.6g}, critical_bond={self.critical_bond}, "
            f"n_tensile_limit={int(self.tensile_limit.sum())}, "
            f"isostaticity={self.isostaticity:.3g}, "
            f"self_stress_residual={self.self_stress_residual:.3g})"
        )


# ------------------------------------------------------------ self stresses
def _block_gauge(pos, pinned, block, starts, R, col_of, bond_block):
    """Columns to fix in a block-diagonal system (one block per region, its
    sites contiguous from ``starts[b]``): the rigid motions each block keeps
    after its pinned sites (none with two or more pinned sites; the rotation
    about the pinned site with one; translations and rotation with none; a
    rotation only if it is a motion, i.e. the block does not wind around a
    periodic box)."""
    nb = starts.shape[0] - 1
    npin = np.bincount(block[pinned], minlength=nb)
    fixed = []
    first = starts[:-1]
    zero = np.flatnonzero(npin == 0)
    fixed.append(2 * col_of[first[zero]])
    fixed.append(2 * col_of[first[zero]] + 1)
    # centre of each block's rotation: its first site, or its pinned site
    centre = first.copy()
    one = np.flatnonzero(npin == 1)
    if one.size:
        ps = np.flatnonzero(pinned & (npin[block] == 1))
        centre[block[ps]] = ps
    rot = npin <= 1
    d = pos - pos[centre[block]]
    t = np.stack([-d[:, 1], d[:, 0]], axis=1)
    t[pinned | ~rot[block]] = 0.0
    free = col_of >= 0
    tv = np.zeros(R.shape[1])
    tv[0::2] = t[free, 0]
    tv[1::2] = t[free, 1]
    err_b = np.abs(R @ tv)
    tmax = np.zeros(nb)
    np.maximum.at(tmax, block, np.abs(t).max(axis=1))
    err = np.zeros(nb)
    if R.shape[0]:
        np.maximum.at(err, bond_block, err_b)
    ok = rot & (tmax > 0) & (err <= NULL_RTOL * tmax)
    dist = np.hypot(d[:, 0], d[:, 1])
    dist[pinned | ~ok[block]] = -1.0
    # farthest site of each block: sort by (block, -dist), take the first
    order = np.lexsort((-dist, block))
    firsts = order[np.searchsorted(block[order], np.flatnonzero(ok))]
    comp = np.where(np.abs(t[firsts, 0]) > np.abs(t[firsts, 1]), 0, 1)
    fixed.append(2 * col_of[firsts] + comp)
    return np.concatenate(fixed).astype(np.int64)


def _self_stresses(network, k, eps, d, rtol, check_rtol):
    """f_self, solved region by region on the overconstrained bonds only."""
    m, n = network.n_bonds, network.n_sites
    f = np.zeros(m)
    region = d.bond_region
    if d.n_regions == 0:
        return f
    active = np.zeros(d.n_regions, dtype=bool)
    hot = d.overconstrained & (eps != 0)
    active[region[hot]] = True
    sel = np.flatnonzero(d.overconstrained & active[np.maximum(region, 0)])
    if sel.size == 0:
        return f
    # explode: every region gets its own copy of its sites, so that regions
    # sharing a pivot become separate blocks of one block-diagonal system
    reg = region[sel]
    ends = network.bonds[sel]
    key = reg[:, None] * np.int64(n) + ends
    ukey, inv = np.unique(key.reshape(-1), return_inverse=True)
    xbonds = inv.reshape(-1, 2).astype(np.int64)
    orig = ukey % n
    xreg = ukey // n
    # blocks numbered 0..nb-1 in the order of their (sorted) region labels
    ureg, block = np.unique(xreg, return_inverse=True)
    starts = np.searchsorted(block, np.arange(ureg.shape[0] + 1))
    pinned = network.is_pinned[orig]
    vectors = network.bond_vectors()[sel]
    col_of, free = _columns(pinned)
    R = _matrix(_unit_vectors(vectors), xbonds, col_of, free.shape[0])
    pos = _unwrapped(network.positions[orig], xbonds, vectors, network.box)
    fixed = _block_gauge(pos, pinned, block, starts, R, col_of, block[xbonds[:, 0]])
    F = np.zeros(R.shape[1])
    ks, es = k[sel], eps[sel]
    raw = None
    try:
        raw = _solve_system(R, ks, es, F, fixed, "direct", rtol, None)
    except RuntimeError:
        raw = None
    # a region that is not rigid at these positions (degenerate geometry):
    # the singular solvers of solve_elastic, shifted LU then MINRES
    if raw is None or not _acceptable(raw, check_rtol):
        raw = _solve_system(R, ks, es, F, [], "shifted", rtol, None)
    if not _acceptable(raw, check_rtol):
        raw = _solve_system(R, ks, es, F, [], "minres", rtol, None)
        if not _acceptable(raw, check_rtol):
            raise ConvergenceError(
                f"the self-stress solve failed: relative residual {raw.relative_residual:.3g} "
                f"after {raw.iterations} MINRES iterations, amplification "
                f"{raw.amplification:.3g} (degenerate or extremely ill-conditioned geometry)"
            )
    f[sel] = raw.f
    return f


def stiffness_scaling(network, stiffness, mismatch=None, loads=None, *, decomposition=None,
                      method="direct", zero_rtol=ZERO_RTOL) -> StiffnessScaling:
    """Split the bond forces into load stresses and self stresses.

    Parameters
    ----------
    network : Network
    stiffness : float or array_like, shape (n_bonds,)
        Bond stiffnesses at ``lambda = 1`` (as in :func:`~rigidity.solve_elastic`).
    mismatch : array_like, shape (n_bonds,), optional
        Rest length minus present length (default 0).
    loads : array_like, shape (n_sites, 2), optional
        External loads (default 0; loads on pinned sites go to the ground).
    decomposition : Decomposition, optional
        ``decompose(network)``, if already computed.
    method : {"direct", "minres"}, default "direct"
        Solver of the load problem (see :func:`~rigidity.solve_elastic`).
    zero_rtol : float, default 1e-10
        Relative tolerance for the signs of the forces (see
        :attr:`StiffnessScaling.zero_rtol`): well above the relative error
        of the solves for condition numbers up to about 10^5, which covers
        generic small and medium networks.

    Returns
    -------
    StiffnessScaling

    Raises
    ------
    InvalidNetworkError, InvalidNetworkTypeError
        Bad inputs (as for :func:`~rigidity.solve_elastic`).
    FloppyNetworkError
        The loads cannot be carried (see :func:`~rigidity.solve_elastic`).
    ConvergenceError
        A solve did not reach equilibrium.

    Notes
    -----
    Two solves at ``lambda = 1``, never one at large ``lambda``: the load
    solve (:func:`~rigidity.solve_elastic` with ``eps = 0``) and the
    self-stress solve.  The self stresses are computed on the overconstrained
    bonds only, region by region, and set to exactly 0 on every other bond.
    This is exact: ``f_self`` lies in the left null space of ``R`` (the
    self stresses); at generic positions the support of that space is the
    set of bonds in some circuit of the rigidity matroid, which is
    ``decomposition.overconstrained``, and it is the direct sum of the
    self stresses of the separate overconstrained regions (the matroid's
    connected components have independent row spaces).  Each region is
    rigid (redundantly rigid, in fact), so its self stress ``k (eps - R u)``
    follows from one small positive-definite solve of that region alone (its
    own copy of pivot sites shared with other regions, its rigid motions
    gauge-fixed, its pinned sites pinned); regions whose mismatches are all
    zero are skipped.  All regions are solved together as one block-diagonal
    sparse system.

    Non-generic positions (e.g. exactly collinear bonds) can carry extra
    self stresses that the pebble game does not see; they are not included.

    Examples
    --------
    A braced square (K4) with one bond too long carries a self stress with
    bonds of both signs; under a load the first compressive bond turns
    tensile at ``critical_scale``:

    >>> import numpy as np
    >>> from rigidity import Network, stiffness_scaling
    >>> sq = Network([[0, 0], [1, 0], [1, 1], [0, 1]],
    ...              [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]], pinned=[0, 1])
    >>> eps = [0, 0, 0, 0, 0.01, 0]
    >>> s = stiffness_scaling(sq, 1.0, eps, loads=[[0, 0], [0, 0], [0, -1], [0, -1]])
    >>> bool((s.f_self < 0).any() and (s.f_self > 0).any())
    True
    >>> f = s.forces([0.0, s.critical_scale])
    >>> bool(np.isclose(f[1, s.critical_bond], 0, atol=1e-12)), bool(f[0, s.critical_bond] > 0)
    (True, True)
    """
    _check_network(network)
    if method not in _METHODS:
        raise InvalidNetworkError(f"method must be one of {_METHODS}; got {method!r}")
    if not (isinstance(zero_rtol, (int, float)) and 0 <= zero_rtol < 1):
        raise InvalidNetworkError(f"zero_rtol must be a number in [0, 1); got {zero_rtol!r}")
    m, n = network.n_bonds, network.n_sites
    k, eps, F = validate_elastic_inputs(stiffness, mismatch, loads, m, n)
    if decomposition is None:
        d = decompose(network)
    else:
        validate_elastic_decomposition(decomposition, n, m, network.pinned.shape[0])
        d = decomposition
    load = _solve(network, k, np.zeros(m), F, d, method, MINRES_RTOL, CHECK_RTOL, None)
    f_load = np.array(load.forces)
    f_self = _self_stresses(network, k, eps, d, MINRES_RTOL, CHECK_RTOL)

    # how well f_self balances, on the original network
    R, _ = rigidity_matrix(network)
    if np.any(f_self):
        RT = R.T.tocsr()
        res = float(np.abs(RT @ f_self).max()) if RT.shape[0] else 0.0
        sc = float((abs(RT) @ np.abs(f_self)).max()) if RT.shape[0] else 0.0
        self_res = res / sc if sc > 0 else 0.0
    else:
        self_res = 0.0

    tol_s = zero_rtol * (float(np.abs(f_self).max()) if m else 0.0)
    tol_l = zero_rtol * (float(np.abs(f_load).max()) if m else 0.0)
    neg_s = f_self < -tol_s
    zero_s = ~neg_s & (f_self <= tol_s)
    tensile = neg_s | (zero_s & (f_load < -tol_l))
    cand = np.flatnonzero(neg_s & (f_load > tol_l))
    if cand.size:
        lam = f_load[cand] / -f_self[cand]
        i = int(np.argmin(lam))
        crit, cbond = float(lam[i]), int(cand[i])
    else:
        crit, cbond = np.inf, -1
    a, b = _rms(k * eps), _rms(f_load)
    if b > 0:
        iso = a / b
    else:
        iso = np.inf if a > 0 else np.nan
    return StiffnessScaling(
        f_load=_ro(f_load),
        f_self=_ro(f_self),
        critical_scale=crit,
        critical_bond=cbond,
        tensile_limit=_ro(tensile),
        isostaticity=float(iso),
        self_stress_residual=self_res,
        load_solution=load,
        zero_rtol=float(zero_rtol),
        decomposition=d,
    )

