"""Rigidity percolation in one pass: :func:`percolation_sweep`.

Bonds are added one at a time in the given order (as in a Newman-Ziff
sweep); after chosen bond counts the degrees of freedom, redundant bonds,
rigid clusters, overconstrained bonds and a spanning flag are recorded.  Each
row equals what :func:`rigidity.decompose` gives for that prefix of the bonds,
but the whole sweep costs about one game, not one decomposition per point.
For a periodic network, whether a rigid cluster wraps around the box on the
fixed torus can be recorded too (from :func:`~rigidity.pebble.torus.decompose_torus`
of a few prefixes, by bisection: wrapping is monotone in the bonds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rigidity._validation import validate_bonds, validate_n_sites
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.network import Network

from . import _game_kernels as K
from . import _sweep_kernels as S
from .torus import decompose_torus

__all__ = ["SweepResult", "percolation_sweep"]


@dataclass(frozen=True, repr=False, eq=False)
class SweepResult:
    """Result of :func:`percolation_sweep`: one entry per checkpoint (read-only
    int64 arrays unless said otherwise).

    Attributes
    ----------
    n_sites, n_bonds : int
        Size of the network swept (all its bonds).
    at : ndarray
        The checkpoints: number of bonds added, nondecreasing.
    dof : ndarray
        Degrees of freedom ``2 n - rank`` (3 trivial motions included).
    n_redundant : ndarray
        Redundant bonds, ``at - rank``.
    n_clusters : ndarray
        Rigid clusters (every bond is in exactly one; a lone bond is one).
    largest_cluster_sites, largest_cluster_bonds : ndarray
        Most sites of a rigid cluster, most bonds of a rigid cluster (the
        maxima of ``Decomposition.cluster_n_sites`` and ``cluster_n_bonds``;
        both grow with the bonds, since clusters only merge); 0 with no bond.
    n_overconstrained : ndarray
        Bonds in overconstrained (self-stressed) regions.
    spanning : ndarray of bool or None
        Whether one rigid cluster holds a site of each of the two site sets
        given as ``spanning=``; None when none were given.
    wraps_x, wraps_y : ndarray of bool or None
        With ``wrapping=True``: whether, counted on the fixed torus
        (:func:`~rigidity.pebble.torus.decompose_torus` of the prefix), some
        rigid cluster wraps around the box along x (y); None otherwise.
    n_torus_counts : int
        How many prefixes were counted on the torus for ``wraps_x`` and
        ``wraps_y`` (0 without ``wrapping``).
    """

    n_sites: int
    n_bonds: int
    at: np.ndarray
    dof: np.ndarray
    n_redundant: np.ndarray
    n_clusters: np.ndarray
    largest_cluster_sites: np.ndarray
    largest_cluster_bonds: np.ndarray
    n_overconstrained: np.ndarray
    spanning: np.ndarray | None
    wraps_x: np.ndarray | None = None
    wraps_y: np.ndarray | None = None
    n_torus_counts: int = 0

    @property
    def wraps(self) -> np.ndarray | None:
        """Some rigid cluster wraps along x or y (None without ``wrapping``)."""
        return None if self.wraps_x is None else _ro(self.wraps_x | self.wraps_y)

    def __len__(self):
        return int(self.at.shape[0])

    def __repr__(self):
        span = "" if self.spanning is None else f", spanning from {self._first(self.spanning)}"
        wrap = "" if self.wraps_x is None else f", wrapping from {self._first(self.wraps)}"
        return (
            f"SweepResult(n_sites={self.n_sites}, n_bonds={self.n_bonds}, "
            f"checkpoints={len(self)}{span}{wrap})"
        )

    def _first(self, flags):
        hit = np.flatnonzero(flags)
        return f"at={int(self.at[hit[0]])}" if hit.size else "never"


def _site_set(sites, n, name):
    arr = np.asarray(sites)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise InvalidNetworkError(f"{name}: a boolean mask needs shape ({n},); got {arr.shape}")
        return arr
    if arr.ndim != 1 or (arr.size and arr.dtype.kind not in "iu"):
        raise InvalidNetworkError(f"{name}: expected a 1-D array of site indices or a mask")
    arr = arr.astype(np.int64)
    bad = (arr < 0) | (arr >= n)
    if bad.any():
        raise InvalidNetworkError(
            f"{name}: site index {int(arr[bad][0])} is out of range 0..{n - 1}"
        )
    mask = np.zeros(n, dtype=bool)
    mask[arr] = True
    return mask


def _checkpoints(at, m):
    arr = np.asarray(at)
    if arr.ndim != 1 or (arr.size and arr.dtype.kind not in "iu"):
        raise InvalidNetworkError("at: expected a 1-D array of integer bond counts")
    arr = arr.astype(np.int64)
    if arr.size:
        if arr[0] < 0 or arr[-1] > m:
            raise InvalidNetworkError(
                f"at: bond counts must lie in 0..{m}; got {int(arr.min())}..{int(arr.max())}"
            )
        if np.any(np.diff(arr) < 0):
            i = int(np.flatnonzero(np.diff(arr) < 0)[0])
            raise InvalidNetworkError(
                f"at: must be sorted; at[{i}] = {int(arr[i])} > at[{i + 1}] = {int(arr[i + 1])}"
            )
    return arr


def _torus_wrapping(network, chk):
    """``wraps_x``, ``wraps_y`` at the checkpoints ``chk`` and the number of
    torus counts made: for each axis, a bisection over the checkpoints for the
    first prefix in which some torus cluster wraps (wrapping is monotone:
    rigid clusters only grow and merge as bonds are added, and a cluster
    keeps the cycles of its bonds)."""
    pos, bonds, box = network.positions, network.bonds, network.box
    box = tuple(None if np.isnan(x) else float(x) for x in box)
    seen = {}

    def wraps(k):
        k = int(k)
        if k not in seen:
            d = decompose_torus(Network(pos, bonds[:k], box=box))
            seen[k] = (bool(d.wraps_x.any()), bool(d.wraps_y.any()))
        return seen[k]

    out = np.zeros((chk.shape[0], 2), dtype=bool)
    for ax in range(2):
        lo, hi = 0, chk.shape[0]  # the first wrapping checkpoint lies in lo..hi
        while lo < hi:
            mid = (lo + hi) // 2
            if wraps(chk[mid])[ax]:
                hi = mid
            else:
                lo = mid + 1
        out[lo:, ax] = True
    return out[:, 0].copy(), out[:, 1].copy(), len(seen)


def percolation_sweep(graph, at, *, spanning=None, wrapping=False) -> SweepResult:
    """Rigidity of every prefix ``bonds[:at[c]]`` in one pass over the bonds.

    Parameters
    ----------
    graph : Network or tuple ``(n_sites, bonds)``
        Bonds are added in their given order (shuffle them first for a
        random-percolation sweep).  Pinned sites are not supported.
    at : array_like of int
        Checkpoints: bond counts, sorted, in ``0 .. n_bonds``.
    spanning : pair of site sets, optional
        ``(bottom, top)``, each an index array or a boolean mask: record
        whether a rigid cluster holds a site of each (e.g. the bottom and top
        rows of an open lattice).
    wrapping : bool, default False
        For a periodic ``Network`` (one with a ``box``): record whether some
        rigid cluster wraps around the box, counted on the fixed torus as
        :func:`rigidity.decompose` with ``torus=True`` counts it (the periodic
        analogue of spanning).

    Returns
    -------
    SweepResult

    Raises
    ------
    InvalidNetworkError
        Malformed bonds (out of range, self-loop, duplicate), pinned sites,
        bad checkpoints (not sorted, out of range) or bad site sets;
        ``wrapping=True`` without a periodic Network; ``2**29`` or more
        sites or bonds (the work arrays are int32).
    InvalidNetworkTypeError
        ``graph`` is neither a Network nor an ``(n_sites, bonds)`` pair.

    Notes
    -----
    Method: the (2, 3) pebble game with triangularization (as in
    :class:`~rigidity.PebbleGame`), bond by bond.  Overconstrained bonds are
    counted from the game's union-find of fundamental circuits, with bond
    counts kept at its roots.  Rigid clusters are kept current: after an
    independent bond (a, b) the one new cluster (that of (a, b)) is grown
    over old clusters, each decided by one pebble test with the three
    pebbles of (a, b) held, and only the sites of the smaller clusters that
    merge are visited; a redundant bond joins the cluster of its ends.
    Integer-exact, generic rigidity, no tolerance.  Cost: the game plus, per
    independent bond, pebble tests on the clusters around its ends and
    small-into-large merging.  Memory: int32 work arrays for the sites and
    the independent bonds only (at most ``2 n``), about 80 bytes per site on
    a lattice; an ``(n_sites, bonds)`` pair with C-contiguous int32 bonds is
    read in place (no copy; build them with
    ``triangular_lattice_bonds(..., dtype=np.int32)`` and shuffle in place),
    other bonds are copied to int32 (8 bytes per bond); validation needs
    about 20 bytes per bond for a while before the sweep.

    Wrapping is not kept bond by bond: the torus clusters are those of the
    (2, 2) game on the gain graph, not of this (2, 3) game.  It is found by
    bisection over the checkpoints, one :func:`decompose_torus` of a prefix
    per step and axis: at most ``2 ceil(log2(len(at) + 1))`` torus counts
    (``n_torus_counts``), each about 2-4 times a decomposition of the prefix;
    exact, as those counts are.

    Examples
    --------
    A triangle, bond by bond:

    >>> from rigidity import percolation_sweep
    >>> r = percolation_sweep((3, [(0, 1), (1, 2), (2, 0)]), [0, 1, 2, 3])
    >>> r.dof.tolist(), r.n_clusters.tolist(), r.largest_cluster_sites.tolist()
    ([6, 5, 4, 3], [0, 1, 2, 1], [0, 2, 2, 3])

    The full periodic 4 x 4 lattice is one torus-rigid cluster wrapping both
    ways; with no bond nothing wraps:

    >>> from rigidity import triangular_lattice
    >>> net = triangular_lattice(4)
    >>> percolation_sweep(net, [0, net.n_bonds], wrapping=True).wraps.tolist()
    [False, True]
    """
    if wrapping and not (isinstance(graph, Network) and graph.box is not None):
        raise InvalidNetworkError(
            "wrapping=True needs a periodic rigidity.Network (one with a box): the windings "
            "of its bonds say which cycles wrap"
        )
    if isinstance(graph, Network):
        if graph.pinned.shape[0]:
            raise InvalidNetworkError("percolation_sweep does not support pinned sites")
        n, ends = graph.n_sites, graph.bonds
    elif isinstance(graph, tuple) and len(graph) == 2:
        n = validate_n_sites(graph[0])
        ends = validate_bonds(graph[1], n, keep_int32=True)
    else:
        raise InvalidNetworkTypeError(
            "percolation_sweep needs a rigidity.Network or an (n_sites, bonds) tuple; got "
            f"{type(graph).__name__}"
        )
    m = ends.shape[0]
    if max(n, m) >= 2**29:
        raise InvalidNetworkError(f"{n} sites / {m} bonds: too many for the int32 work arrays")
    chk = _checkpoints(at, m)
    bits = np.zeros(n, dtype=np.uint8)
    if spanning is not None:
        if not (isinstance(spanning, (tuple, list)) and len(spanning) == 2):
            raise InvalidNetworkError("spanning: expected a pair (bottom, top) of site sets")
        bits[_site_set(spanning[0], n, "spanning[0]")] |= 1
        bits[_site_set(spanning[1], n, "spanning[1]")] |= 2
    # int32 bonds are used as given (no copy); others are copied to int32
    ends = np.ascontiguousarray(ends, dtype=np.int32)
    out = np.zeros((chk.shape[0], 7), dtype=np.int64)
    state = np.array([0, 0, 2 * n, 0, 0, 0], dtype=np.int64)
    # cluster records (clusters of two or more bonds; the pool grows if needed)
    status = S.sweep_kernel(n, ends, chk, bits, state, out, K.stamp_reset(n, 3),
                             n // 2 + 16)
    if status != 0:  # pragma: no cover - internal consistency check
        raise RuntimeError(f"percolation sweep failed with status {status} (a bug)")
    wx = wy = None
    n_torus = 0
    if wrapping:
        wx, wy, n_torus = _torus_wrapping(graph, chk)
        wx, wy = _ro(wx), _ro(wy)
    return SweepResult(
        n_sites=n,
        n_bonds=m,
        at=_ro(chk),
        dof=_ro(out[:, 0].copy()),
        n_redundant=_ro(out[:, 1].copy()),
        n_clusters=_ro(out[:, 2].copy()),
        largest_cluster_sites=_ro(out[:, 3].copy()),
        largest_cluster_bonds=_ro(out[:, 4].copy()),
        n_overconstrained=_ro(out[:, 5].copy()),
        spanning=None if spanning is None else _ro(out[:, 6].astype(bool)),
        wraps_x=wx,
        wraps_y=wy,
        n_torus_counts=n_torus,
    )
