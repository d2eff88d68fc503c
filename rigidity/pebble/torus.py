"""Rigidity of periodic networks on the fixed torus.

A periodic :class:`~rigidity.Network` (one with a ``box``) is a framework on
the *fixed torus*: the periods are held fixed, as in a simulation box.  Its
trivial motions are the 2 translations (a rotation would change the
periods), and a set of bonds is independent iff every subset on sites V'
has at most 2|V'| - 3 bonds when it is *balanced* (every cycle has zero net
winding around the box) and at most 2|V'| - 2 otherwise (Ross 2015; see
Berardi, Heeringa, Malestein & Theran, CCCG 2011).  Each bond's winding is
that of its minimum image, as for :meth:`Network.bond_vectors`.

:func:`decompose_torus` counts (rank, degrees of freedom, redundant bonds)
and finds the overconstrained bonds and regions with a (2, 2) pebble game on
the gain graph (:mod:`rigidity.pebble._torus_kernels`), then the rigid clusters and
whether each wraps around the box with a burn on the final pebble state
(:mod:`rigidity.pebble._torus_cluster_kernels`); ``rigidity.decompose(net,
torus=True)`` calls it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.network import Network

from . import _torus_cluster_kernels as C
from . import _torus_kernels as T
from ._cluster_kernels import adjacency_kernel, canonical_labels_kernel, region_labels_kernel
from .decomposition import ClusterLists
from .ordering import bond_order

__all__ = ["TorusDecomposition", "decompose_torus", "bond_windings", "check_torus_call"]

#: regions with at least this many sites are triangularized
TRIANGULARIZE_MIN_SITES = 4
#: pebble targets, elements, gains and search work arrays are int32 (as in
#: :class:`~rigidity.PebbleGame`): slots and element ids must stay below this
MAX_INDEX = 2**31 - 1


@dataclass(frozen=True, repr=False, eq=False)
class TorusDecomposition(ClusterLists):
    """Result of :func:`decompose_torus` (arrays are read-only).

    Attributes
    ----------
    n_sites, n_bonds, n_pinned : int
    windings : ndarray of int, shape (n_bonds, 2)
        Winding (gain) of each bond: ``bond vector = x_j - x_i + g * box``.
    independent : ndarray of bool, shape (n_bonds,)
        Whether each bond was independent when the game reached it.
    rank, n_redundant : int
        Rank of the periodic rigidity matrix and ``n_bonds - rank``.
    dof : int
        ``2 n_free - rank`` (``n_free``: sites not pinned), trivial motions
        included.
    n_trivial, n_floppy : int
        The 2 translations without pinned sites (0 with, 0 for no site) and
        ``dof - n_trivial``.
    bond_cluster : ndarray of int, shape (n_bonds,)
        Rigid cluster of each bond, ``0 .. n_clusters - 1`` by first
        appearance.  A cluster is *torus-rigid* (it can only translate: a
        (2, 2)-tight, unbalanced set; torus-rigid clusters share no site) or
        *balanced* (a rigid body that can also rotate; all its cycles have
        zero net winding).  Clusters share at most one site; with two or more
        pinned sites the cluster holding the ground lists every pinned site.
    cluster_ptr, cluster_sites : ndarray of int
        Sites of cluster ``c``: ``cluster_sites[cluster_ptr[c]:cluster_ptr[c+1]]``.
    cluster_torus : ndarray of bool, shape (n_clusters,)
        Whether each cluster is torus-rigid.
    wraps_x, wraps_y : ndarray of bool, shape (n_clusters,)
        Whether the bonds of each cluster hold a cycle of nonzero net winding
        along x (y): the cluster wraps around the box (only torus-rigid
        clusters can).
    overconstrained : ndarray of bool, shape (n_bonds,)
        Bonds in some circuit (that can carry a periodic self-stress).
    bond_region : ndarray of int, shape (n_bonds,)
        Overconstrained region (connected component of the matroid) of each
        overconstrained bond, ``-1`` for the others, numbered by first
        appearance.
    """

    n_sites: int
    n_bonds: int
    n_pinned: int
    windings: np.ndarray
    independent: np.ndarray
    rank: int
    n_redundant: int
    dof: int
    n_trivial: int
    n_floppy: int
    bond_cluster: np.ndarray
    n_clusters: int
    cluster_ptr: np.ndarray
    cluster_sites: np.ndarray
    cluster_torus: np.ndarray
    wraps_x: np.ndarray
    wraps_y: np.ndarray
    overconstrained: np.ndarray
    bond_region: np.ndarray
    n_regions: int
    work: dict

    @property
    def wraps(self) -> np.ndarray:
        """Clusters that wrap along x or y."""
        return self.wraps_x | self.wraps_y

    @property
    def is_rigid(self) -> bool:
        """No floppy mode (only the 2 translations, or nothing when pinned)."""
        return self.n_floppy == 0

    @property
    def isostatic(self) -> np.ndarray:
        """Bonds in no overconstrained region."""
        return _ro(~self.overconstrained)

    def __repr__(self):
        return (
            f"TorusDecomposition(n_sites={self.n_sites}, n_bonds={self.n_bonds}, "
            f"rank={self.rank}, n_redundant={self.n_redundant}, dof={self.dof}, "
            f"n_floppy={self.n_floppy}, n_clusters={self.n_clusters}, "
            f"n_wrapping={int(self.wraps.sum())}, n_regions={self.n_regions}, "
            f"is_rigid={self.is_rigid})"
        )


def bond_windings(network) -> np.ndarray:
    """Winding of each bond's minimum image, shape (n_bonds, 2) int64.

    ``g`` such that ``x_j - x_i + g * box`` is the minimum-image bond vector
    (0 along an open axis).

    Examples
    --------
    >>> from rigidity import Network
    >>> net = Network([[0.5, 0.0], [9.5, 0.0]], [[0, 1]], box=(10.0, None))
    >>> bond_windings(net).tolist()
    [[-1, 0]]
    """
    box = np.asarray(network.box, dtype=np.float64)
    return C.bond_windings_kernel(network.positions, network.bonds, box)


def check_torus_call(network, k, l, pinned):  # noqa: E741
    """Validate ``decompose(network, k, l, pinned=..., torus=True)``."""
    if (k, l) != (2, 3):
        raise InvalidNetworkError(
            f"torus=True is the 2D bar-joint count on the fixed torus; k, l cannot be "
            f"changed (got k={k}, l={l})"
        )
    if pinned is not None:
        raise InvalidNetworkError(
            "pinned= is only for the (n_sites, bonds) form; a Network carries its own"
        )
    _check(network)


def _check(network):
    if isinstance(network, tuple):
        raise InvalidNetworkError(
            "the torus count needs a rigidity.Network with a periodic box (positions give "
            "each bond's winding); got an (n_sites, bonds) tuple"
        )
    if not isinstance(network, Network):
        raise InvalidNetworkTypeError(
            "the torus count needs a rigidity.Network with a periodic box; got "
            f"{type(network).__name__}"
        )
    if network.box is None:
        raise InvalidNetworkError(
            "the torus count needs a periodic network: this Network has no box "
            "(pass box=(Lx, Ly) to Network)"
        )
    n, m = network.n_sites, network.bonds.shape[0]
    if 2 * max(n, 1) > MAX_INDEX or 2 * m + 2 > MAX_INDEX:
        raise InvalidNetworkError(
            f"{n} sites and {m} bonds are more than the torus game's int32 arrays hold"
        )


def decompose_torus(network, *, order="auto", triangularize=True) -> TorusDecomposition:
    """Count a periodic network on the fixed torus.

    Parameters
    ----------
    network : Network
        With a ``box`` (periodic along one or both axes).  Pinned sites are
        fixed in the box (columns deleted from the periodic rigidity matrix).
    order : {"auto", "spatial", "labels", "rcm", "given"}, default "auto"
        Order in which the game meets the bonds (speed and ``independent``
        only, see :func:`rigidity.decompose`).
    triangularize : bool, default True
        Replace regions whose edges all lie in one circuit by stars (speed
        only).

    Returns
    -------
    TorusDecomposition

    Raises
    ------
    InvalidNetworkTypeError
        Not a Network.
    InvalidNetworkError
        No periodic box.

    Notes
    -----
    Method: the (2, 2) pebble game carrying each bond's winding; a bond whose
    region (the pebble-graph closure of its ends) has room for exactly one
    more edge is redundant iff the region is balanced and the bond's winding
    agrees with it; a (2, 2)-circuit is checked for a balanced circuit inside
    it by re-testing the bond without each edge of one unbalanced cycle
    (see :mod:`rigidity.pebble._torus_kernels`; skipped when an end of the
    bond has 2 edges in the region and the rest of it is one overconstrained
    region, which forces the answer).  All decisions are exact integer
    operations on the graph and its windings (generic positions, fixed
    periods): no tolerance.  Overconstrained regions: union-find over the
    exact circuits.  Rigid clusters: one burn per cluster on the final
    pebble state, balanced clusters also checked for consistent windings
    (see :mod:`rigidity.pebble._torus_cluster_kernels`); wrapping from the net
    windings of the cycles of each cluster's bonds.  Memory O(n + m); time
    near-linear on lattices (see ``benchmarks/bench_torus.py``), but a
    (2, 2)-circuit costs (length of an unbalanced cycle) x (region size) in
    the worst case, and regions that mix overconstrained and isostatic bonds
    are not triangularized (searches through them stay long).

    Examples
    --------
    The full periodic triangular lattice: dof 2 (the translations) and
    L^2 + 2 redundant bonds on the torus.

    >>> from rigidity import triangular_lattice
    >>> d = decompose_torus(triangular_lattice(6))
    >>> d.dof, d.n_redundant, d.n_trivial
    (2, 38, 2)
    """
    _check(network)
    n, ends, pin = network.n_sites, network.bonds, network.pinned
    gains = bond_windings(network)
    m = ends.shape[0]
    perm = None
    if order != "given":
        perm = bond_order(n, ends, positions=network.positions, method=order,
                          lengths=network.bond_lengths())
    if perm is not None:
        ends_p = np.ascontiguousarray(ends[perm])
        gains_p = np.ascontiguousarray(gains[perm])
    else:
        ends_p = np.ascontiguousarray(ends, dtype=np.int64)
        gains_p = gains
    g = _play(n, ends_p, gains_p, pin, triangularize)
    nreg, region = region_labels_kernel(m, g["uf"], g["uf_flag"], False)
    over = region >= 0
    bond_cluster, ncl, cl_ptr, cl_sites, cl_torus = _burn(g, n, ends_p, gains_p, pin)
    independent = g["independent"]
    if perm is not None:
        inv = np.empty(m, dtype=np.int64)
        inv[perm] = np.arange(m, dtype=np.int64)
        independent = independent[inv]
        over = over[inv]
        region = region[inv]
        bond_cluster = bond_cluster[inv]
    region, _ = canonical_labels_kernel(region, nreg, region)
    bond_cluster, old_of_new = canonical_labels_kernel(bond_cluster, ncl, bond_cluster)
    sizes = np.diff(cl_ptr)[old_of_new]
    new_ptr = np.zeros(ncl + 1, dtype=np.int32)
    np.cumsum(sizes, out=new_ptr[1:])
    src = np.repeat(cl_ptr[old_of_new] - new_ptr[:-1], sizes) + np.arange(new_ptr[-1])
    cl_sites = cl_sites[src]
    cl_torus = cl_torus[old_of_new]
    wx, wy = C.cluster_windings_kernel(n, ends, gains, bond_cluster, cl_torus)
    n_pin = int(pin.shape[0])
    rank = int(2 * n - g["free"] - g["n_virtual"])
    dof = 2 * (n - n_pin) - rank
    n_trivial = 0 if (n_pin or n == 0) else 2
    return TorusDecomposition(
        n_sites=n, n_bonds=m, n_pinned=n_pin, windings=_ro(gains),
        independent=_ro(independent), rank=rank, n_redundant=m - rank, dof=dof,
        n_trivial=n_trivial, n_floppy=dof - n_trivial, bond_cluster=_ro(bond_cluster),
        n_clusters=int(ncl), cluster_ptr=_ro(new_ptr), cluster_sites=_ro(cl_sites),
        cluster_torus=_ro(cl_torus), wraps_x=_ro(wx), wraps_y=_ro(wy),
        overconstrained=_ro(over),
        bond_region=_ro(region), n_regions=int(nreg), work=g["work"],
    )


def _gain_dtype(n, gains):
    """int32 for the gains of pebble-graph edges unless a potential difference
    (a path of at most n bonds) could leave its range."""
    gmax = int(np.abs(gains).max()) if gains.size else 0
    return np.int32 if (n + 1) * (gmax + 1) < MAX_INDEX else np.int64


def _play(n, ends, gains, pin, triangularize):
    """Allocate the game state, play all bonds, return the final state."""
    m = ends.shape[0]
    nn = max(n, 1)
    slot_site = np.full(2 * nn, -1, dtype=np.int32)
    slot_elem = np.full(2 * nn, -1, dtype=np.int32)
    slot_g = np.zeros((2 * nn, 2), dtype=_gain_dtype(n, gains))
    is_ground = np.zeros(nn, dtype=np.bool_)
    state = np.array([0, 0, 2 * n, 0, 0, 0, 0], dtype=np.int64)
    n_virtual = 0
    if pin.shape[0] >= 2:
        is_ground[pin] = True
        n_virtual = int(T.init_ground_kernel(pin, slot_site, slot_elem, slot_g, state))
    uf = np.arange(2 * m + 2, dtype=np.int32)
    uf_flag = np.zeros(2 * m + 2, dtype=np.uint8)
    stamp, wpar, wst, loc = (np.zeros(nn, dtype=np.int64) for _ in range(4))
    par, pslot, queue = (np.zeros(nn, dtype=np.int32) for _ in range(3))
    woff = np.zeros((nn, 2), dtype=np.int64)
    ptr = np.zeros(nn + 1, dtype=np.int64)
    adj = np.zeros(4 * nn, dtype=np.int64)
    bfs, bpar, depth = (np.zeros(nn, dtype=np.int64) for _ in range(3))
    pot = np.zeros((nn, 2), dtype=np.int64)
    cyc = np.zeros(nn + 1, dtype=np.int64)
    # a cycle's edges, then a region's slots (circuit tests; pages touched lazily)
    cyc_e = np.zeros((3 * nn + 1, 5), dtype=np.int64)
    r2buf = np.zeros(nn, dtype=np.int64)
    independent = np.zeros(m, dtype=np.bool_)
    tri_min = TRIANGULARIZE_MIN_SITES if triangularize else 0
    T.torus_game_kernel(ends, gains, slot_site, slot_elem, slot_g, is_ground, uf, uf_flag,
                        tri_min, stamp, par, pslot, queue, wpar, woff, wst, loc, ptr, adj, bfs,
                        bpar, depth, pot, cyc, cyc_e, r2buf, state, independent)
    if state[6] != 0:  # pragma: no cover - internal consistency check
        raise RuntimeError(f"torus pebble game failed with status {int(state[6])} (a bug)")
    return {
        "independent": independent, "uf": uf, "uf_flag": uf_flag, "free": int(state[2]),
        "n_virtual": n_virtual, "slot_site": slot_site, "slot_elem": slot_elem,
        "slot_g": slot_g, "is_ground": is_ground,
        "work": {"search": int(state[3]), "regions": int(state[4]), "tests": int(state[5])},
    }


def _burn(g, n, ends, gains, pin):
    """Rigid clusters on the final game state."""
    nn = max(n, 1)
    indptr, nbr, nbr_bond = adjacency_kernel(n, ends)
    stamp, wpar, wst = (np.zeros(nn, dtype=np.int64) for _ in range(3))
    par, pslot, queue = (np.zeros(nn, dtype=np.int32) for _ in range(3))
    woff = np.zeros((nn, 2), dtype=np.int64)
    state = np.zeros(7, dtype=np.int64)
    state[0] = 1
    status, ncl, bond_cluster, cl_ptr, cl_sites, cl_torus = C.torus_clusters_kernel(
        ends, gains, g["slot_site"], g["slot_elem"], g["slot_g"], g["is_ground"], pin,
        indptr, nbr, nbr_bond, stamp, par, pslot, queue, wpar, woff, wst, state, True,
    )
    if status != 0:  # pragma: no cover - internal consistency check
        raise RuntimeError(f"torus rigid-cluster burn failed with status {status} (a bug)")
    g["work"]["burn"] = int(state[5])
    return bond_cluster, int(ncl), cl_ptr, cl_sites, cl_torus
