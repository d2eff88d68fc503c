"""The incremental (k, l) pebble game.

:class:`PebbleGame` plays the pebble game of Jacobs & Hendrickson (1997) in
its general (k, l) form (Lee & Streinu 2008) on a fixed set of sites, one bond
(or one compiled batch of bonds) at a time, so the rank, the degrees of
freedom and the redundant bonds can be read after every step, as rigidity
percolation needs (Jacobs & Thorpe 1995).  :func:`rigidity.decompose` uses it
for a whole network at once.

The game is integer-exact: it sees only the graph, never coordinates, and
decides *generic* rigidity (true for almost every placement of the sites).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rigidity._validation import validate_bonds, validate_kl, validate_n_sites, validate_pinned
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.frictional.decomposition import FrictionalNetwork, decompose_frictional
from rigidity.network import Network

from . import _game_kernels as K
from .decomposition import Decomposition, burn_clusters
from .ordering import checked_label_order, ordered_bonds
from .torus import check_torus_call, decompose_torus

__all__ = ["PebbleGame", "decompose"]

#: failed-search regions with at least this many sites are triangularized
TRIANGULARIZE_MIN_SITES = 4
#: pebble targets, elements and search work arrays are int32: sites, slots and
#: element ids must stay below this
MAX_INDEX = 2**31 - 1


class PebbleGame:
    """Incremental (k, l) pebble game on ``n_sites`` sites.

    Each site holds k pebbles (its degrees of freedom).  A new bond (i, j) is
    *independent* when l + 1 pebbles can be gathered on its two ends; it is
    then covered by one of them.  Otherwise it is *redundant*, and the sites
    reached by the failed search form a rigid region whose bonds, with the new
    one, make a fundamental circuit: they can carry a self-stress.  The
    default (2, 3) is bar-joint rigidity in the plane (Laman's theorem).

    Parameters
    ----------
    n_sites : int
        Number of sites, labelled ``0 .. n_sites - 1``.
    k, l : int
        Pebble-game parameters, ``0 <= l < 2k``.  (2, 3): 2D bar-joint
        rigidity; (1, 1): spanning forests; (2, 2): 2D body-bar on a torus.
    pinned : array_like of int or bool mask, optional
        Sites fixed to a rigid ground (e.g. the floor of a pile).  All pinned
        sites form *one* rigid body that cannot move: they are joined by a
        tight set of virtual ground edges (a star on the first two pinned
        sites), so together they hold only the ground's l pebbles and pinned
        sites beyond the first two hold none; those pebbles are trivial
        motions of the ground and are never counted in :attr:`dof`.  A bond
        between two pinned sites is therefore always redundant.
    triangularize : bool, default True
        Replace the pebble graph of every large rigid region found by a failed
        search by a star on the rejected bond's ends.  This changes no answer
        (the star spans the same rigid body) but makes later searches into
        the region one step long.  Used when ``k + k // 2 >= l`` (always for
        (2, 3)); ``False`` exists for testing and timing.

    Attributes
    ----------
    rank : int
        Number of independent bonds so far (rank of the rigidity matroid of
        the bonds, with pinned sites fixed).
    dof : int
        Degrees of freedom left, ``k * n_free - rank``, where ``n_free`` is
        the number of sites that are not pinned (trivial motions included).

    Notes
    -----
    Cost: a bond test is a depth-first search in the pebble graph, O(size
    of the region searched); with triangularization the searches stay short
    and whole networks take near-linear time in practice.  Memory is O(n + m)
    integers.  There is no coordinate arithmetic, hence no tolerance.

    Examples
    --------
    >>> from rigidity import PebbleGame
    >>> game = PebbleGame(4)
    >>> game.add_bonds([(0, 1), (1, 2), (2, 0), (0, 3), (1, 3)]).tolist()
    [True, True, True, True, True]
    >>> game.add_bond(2, 3)          # K4: the sixth bond is redundant
    False
    >>> game.rank, game.dof, game.n_redundant
    (5, 3, 1)
    """

    def __init__(self, n_sites, k=2, l=3, pinned=None, *, triangularize=True):
        n = validate_n_sites(n_sites)
        self._k, self._l = validate_kl(k, l)
        self._n = n
        self._pinned = validate_pinned(pinned, n)
        self._pinned.setflags(write=False)
        k = self._k
        if max(n * k, 16) >= MAX_INDEX:
            raise InvalidNetworkError(f"{n} sites are more than this game's int32 arrays hold")
        self._slot_site = np.full(n * k, -1, dtype=np.int32)
        self._slot_elem = np.full(n * k, -1, dtype=np.int32)
        self._is_pinned = np.zeros(n, dtype=np.bool_)
        self._is_pinned[self._pinned] = True
        self._stamp = np.zeros(max(n, 1), dtype=np.int32)  # see K.stamp_reset
        self._pslot = np.zeros(max(n, 1), dtype=np.int32)  # parent slots of a search
        self._queue = np.zeros(2 * max(n, 1), dtype=np.int32)
        self._degree = np.zeros(max(n, 1), dtype=np.int32)  # bonds of each site so far
        self._state = np.array([0, 0, n * k, 0, 0, 0], dtype=np.int64)
        self._star_ok = self._k + self._k // 2 >= self._l
        self._tri_min = TRIANGULARIZE_MIN_SITES if (triangularize and self._star_ok) else 0
        self._m = 0
        self._alloc(16)
        n_pin = self._pinned.shape[0]
        n_virtual = 0
        if n_pin >= 2:
            n_virtual = int(
                K.init_ground_kernel(
                    self._pinned, self._slot_site, self._slot_elem, self._k, self._l,
                    self._is_pinned, self._star_ok, self._uf, self._uf_flag, self._stamp,
                    self._pslot, self._queue, self._state, K.stamp_reset(n, self._l),
                )
            )
        self._n_virtual = n_virtual
        #: free pebbles that belong to the fixed ground (never degrees of freedom)
        self._ground_pebbles = self._k * n_pin - n_virtual
        self._keys = np.zeros(0, dtype=np.int64)
        #: input index of each bond played, when the bonds were played in an
        #: order of their own (set by :func:`decompose`); None: input order
        self._perm = None
        self._pending: set[int] = set()

    # ------------------------------------------------------------------ storage
    def _alloc(self, cap, ends=None):
        if ends is None:
            ends = np.zeros((cap, 2), dtype=np.int64)
        indep = np.zeros(cap, dtype=np.bool_)
        if 2 * cap + 2 >= MAX_INDEX:
            raise InvalidNetworkError(f"{cap} bonds are more than this game's int32 arrays hold")
        uf = np.arange(2 * cap, dtype=np.int32)
        flag = np.zeros(2 * cap, dtype=np.uint8)
        if self._m:
            ends[: self._m] = self._ends[: self._m]
            indep[: self._m] = self._independent[: self._m]
            old = self._uf.shape[0]
            uf[:old] = self._uf
            flag[:old] = self._uf_flag
        self._ends, self._independent, self._uf, self._uf_flag = ends, indep, uf, flag

    def _release(self, names):
        """Drop the arrays ``names`` (attribute names) so their memory can be
        freed: for :func:`decompose`'s own game, once the burn and the
        per-bond results no longer need them.  The game cannot be played or
        read afterwards (its scalar counts still can)."""
        for name in names:
            setattr(self, name, None)

    def _reserve(self, extra):
        need = self._m + extra
        if need > self._ends.shape[0]:
            self._alloc(max(need, 2 * self._ends.shape[0]))

    # --------------------------------------------------------------- validation
    def _check_new(self, ends):
        """Reject bonds already in the game (ends already range/loop checked)."""
        if ends.shape[0] == 0:
            return
        n = np.int64(max(self._n, 1))
        keys = np.minimum(ends[:, 0], ends[:, 1]) * n + np.maximum(ends[:, 0], ends[:, 1])
        hit = np.zeros(keys.shape[0], dtype=bool)
        if self._keys.size:
            pos = np.searchsorted(self._keys, keys)
            pos = np.minimum(pos, self._keys.size - 1)
            hit |= self._keys[pos] == keys
        if self._pending:
            hit |= np.fromiter((int(x) in self._pending for x in keys), bool, keys.size)
        if hit.any():
            i = int(np.flatnonzero(hit)[0])
            raise InvalidNetworkError(
                f"bond {ends[i].tolist()} is already in the game (duplicate bond)"
            )
        if keys.size <= 8:
            self._pending.update(int(x) for x in keys)
            if len(self._pending) > max(1024, self._keys.size // 64):
                self._merge_keys(np.fromiter(self._pending, np.int64, len(self._pending)))
                self._pending.clear()
        else:
            self._merge_keys(keys)

    def _merge_keys(self, keys):
        merged = np.concatenate([self._keys, keys])
        merged.sort(kind="stable")
        self._keys = merged

    # ------------------------------------------------------------------- public
    def add_bond(self, i, j) -> bool:
        """Add bond (i, j); return True if it is independent, False if redundant.

        Raises
        ------
        InvalidNetworkError
            If an index is out of range, ``i == j``, or the bond is already in.
        """
        return bool(self.add_bonds(np.array([[i, j]]))[0])

    def add_bonds(self, bonds) -> np.ndarray:
        """Add many bonds, in order, in one compiled call.

        Parameters
        ----------
        bonds : array_like of int, shape (m, 2)

        Returns
        -------
        independent : ndarray of bool, shape (m,)
            For each new bond, whether it was independent when it was added.

        Raises
        ------
        InvalidNetworkError
            Out-of-range index, self-loop, or a bond listed twice (within the
            batch or already in the game); nothing is added then.
        """
        ends = validate_bonds(bonds, self._n)
        self._check_new(ends)
        return self._add_validated(ends)

    def _add_validated(self, ends, adopt=False):
        """Add validated bonds; ``adopt``: a fresh game may keep ``ends`` (an
        int64 (m, 2) array nobody else writes) as its bond store, no copy."""
        b = ends.shape[0]
        if adopt and self._m == 0 and b > self._ends.shape[0]:
            self._alloc(b, ends=ends)
        self._reserve(b)
        first = self._m
        self._ends[first : first + b] = ends
        K.add_bonds_kernel(
            ends, first, self._slot_site, self._slot_elem, self._k, self._l,
            self._is_pinned, self._uf, self._uf_flag, self._tri_min, self._stamp,
            self._pslot, self._queue, self._state, self._independent,
            self._degree, K.stamp_reset(self._n, self._l),
        )
        self._m += b
        return self._independent[first : first + b].copy()

    def decompose(self, order="auto"):
        """Rigid clusters and overconstrained regions of the bonds added so far.

        Parameters
        ----------
        order : {"auto", "spatial", "labels", "rcm", "given"}, default "auto"
            ``"given"`` burns the clusters on this game's own pebble state.
            Otherwise the bonds are replayed in a fresh game in a locality
            order (:mod:`rigidity.pebble.ordering`), which is much faster when the
            bonds were added in random order (as in rigidity percolation);
            the replay's rank is checked against this game's.

        Returns
        -------
        Decomposition
            As :func:`rigidity.decompose`; ``independent`` is always this
            game's (each bond's status when it was added).  The game can go
            on afterwards.
        """
        _check_clusters_defined(self._k, self._l, self._pinned.shape[0])
        if order == "given":
            return burn_clusters(self)
        dec = decompose((self._n, self._ends[: self._m]), k=self._k, l=self._l,
                        pinned=self._pinned, order=order,
                        triangularize=self._tri_min > 0)
        if dec.rank != self.rank:  # pragma: no cover - internal consistency check
            raise RuntimeError(
                f"replayed game has rank {dec.rank}, incremental game {self.rank} (a bug)"
            )
        indep = self._independent[: self._m].copy()
        indep.setflags(write=False)
        return dataclasses.replace(dec, independent=indep)

    # --------------------------------------------------------------- properties
    @property
    def n_sites(self) -> int:
        """Number of sites."""
        return self._n

    @property
    def k(self) -> int:
        """Pebbles per site."""
        return self._k

    @property
    def l(self) -> int:  # noqa: E743
        """Trivial motions of a rigid body (the l in (k, l))."""
        return self._l

    @property
    def pinned(self) -> np.ndarray:
        """Sorted indices of the pinned sites."""
        return self._pinned

    @property
    def n_bonds(self) -> int:
        """Number of bonds added so far."""
        return self._m

    @property
    def bonds(self) -> np.ndarray:
        """Bonds added so far, shape (n_bonds, 2) (a copy)."""
        return self._ends[: self._m].copy()

    @property
    def independent(self) -> np.ndarray:
        """Whether each bond was independent when added (a copy)."""
        return self._independent[: self._m].copy()

    @property
    def rank(self) -> int:
        """Number of independent bonds."""
        return int(self._k * self._n - self._state[2] - self._n_virtual)

    @property
    def n_redundant(self) -> int:
        """Number of redundant bonds (bonds minus rank)."""
        return self._m - self.rank

    @property
    def dof(self) -> int:
        """Degrees of freedom left: ``k * n_free - rank`` (trivial motions included)."""
        return int(self._state[2] - self._ground_pebbles)

    @property
    def n_trivial(self) -> int:
        """Trivial motions: ``min(l, k * n_sites)`` with no pinned site, else 0."""
        if self._pinned.shape[0]:
            return 0
        return min(self._l, self._k * self._n)

    @property
    def n_floppy(self) -> int:
        """Floppy (internal) modes: ``dof - n_trivial``."""
        return self.dof - self.n_trivial

    @property
    def work(self) -> dict:
        """Work counters: sites visited by pebble searches, sites in
        failed-search regions, sites visited by cluster-burn tests."""
        s = self._state
        return {"search": int(s[3]), "regions": int(s[4]), "burn": int(s[5])}

    def __repr__(self):
        return (
            f"PebbleGame(n_sites={self._n}, k={self._k}, l={self._l}, "
            f"n_pinned={self._pinned.shape[0]}, n_bonds={self._m}, rank={self.rank}, "
            f"dof={self.dof})"
        )


def _check_clusters_defined(k, l, n_pinned):
    """Rigid clusters with pinned sites are defined (and verified) for the
    (2, 3) game only: for other (k, l) a few pinned sites cannot form a rigid
    ground of simple bonds, and the burn's clusters were found inconsistent
    (a bond outside the cluster that holds both its ends)."""
    if n_pinned > 0 and (k, l) != (2, 3):
        raise InvalidNetworkError(
            f"rigid clusters with pinned sites are defined for the (2, 3) game only; got "
            f"(k, l) = ({k}, {l}) with {n_pinned} pinned site(s): use PebbleGame for the "
            "rank, dof and independent bonds")


def decompose(network, k=2, l=3, *, pinned=None, order="auto",
              triangularize=True, torus=False) -> Decomposition:
    """Decompose a network into rigid clusters and overconstrained regions.

    Parameters
    ----------
    network : Network or tuple ``(n_sites, bonds)``
        The pebble game needs only the graph, so a pair of a site count and a
        bond array (shape (m, 2)) is accepted as well as a
        :class:`~rigidity.Network`.  A :class:`~rigidity.FrictionalNetwork`
        is passed to :func:`~rigidity.decompose_frictional` (and returns its
        result).
    k, l : int, default (2, 3)
        The (k, l) pebble game; (2, 3) is generic bar-joint rigidity in 2D.
    pinned : array_like, optional
        Pinned sites, only with the ``(n_sites, bonds)`` form (a
        :class:`~rigidity.Network` carries its own).
    order : {"auto", "spatial", "labels", "rcm", "given"}, default "auto"
        Order in which the pebble game meets the bonds (see
        :mod:`rigidity.pebble.ordering`).  It changes the speed (a random order can
        be ten times slower) and which bonds are flagged ``independent`` (a
        basis of the rigidity matroid: the first bonds, in that order, that
        are independent of their predecessors), never the counts, clusters
        or regions.  ``"given"`` keeps the order of ``bonds``.
    triangularize : bool, default True
        See :class:`~rigidity.PebbleGame` (changes speed, never the result).
    torus : bool, default False
        Count a periodic Network on the fixed torus instead (2 trivial
        motions, Ross's count): returns a
        :class:`~rigidity.pebble.torus.TorusDecomposition` from
        :func:`~rigidity.pebble.torus.decompose_torus`.  Needs a Network with
        a box and the default (k, l).

    Returns
    -------
    Decomposition (TorusDecomposition with ``torus=True``)

    Raises
    ------
    InvalidNetworkError
        Malformed bonds or pinned sites (out of range, self-loops, duplicates),
        or ``pinned`` given together with a Network.
    InvalidNetworkTypeError
        ``network`` is neither a Network nor an ``(n_sites, bonds)`` pair.

    Notes
    -----
    Method: the (k, l) pebble game with depth-first searches and
    triangularization of rigid regions, then one burn per rigid cluster
    (Jacobs & Hendrickson 1997).  Every answer is an exact integer count on
    the graph: generic rigidity, independent of coordinates, no tolerance.
    Overconstrained regions come from the fundamental circuits found by the
    failed searches, merged by union-find.  Time is near-linear in practice
    (about a second for 10^6 sites, see ``benchmarks/``); memory O(n + m):
    int32 work arrays, one call's peak about 45-55 bytes per bond on a
    diluted triangular lattice (docs/pebble_speed.md), the result included.

    A bond that crosses a periodic side is an ordinary edge of the graph: the
    network is counted as a finite framework unless ``torus=True``, so a
    periodic lattice has the 3 trivial motions of a finite body.

    Examples
    --------
    Two triangles sharing a site are two rigid clusters joined by a pivot:

    >>> from rigidity import decompose
    >>> d = decompose((5, [(0, 1), (1, 2), (2, 0), (2, 3), (3, 4), (4, 2)]))
    >>> d.n_clusters, d.n_floppy, d.pivots.tolist()
    (2, 1, [2])

    K4 has one redundant bond and all six bonds are overconstrained:

    >>> d = decompose((4, [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]))
    >>> d.n_redundant, int(d.overconstrained.sum()), d.is_rigid, d.is_isostatic
    (1, 6, True, False)
    """
    if isinstance(network, FrictionalNetwork):
        if (k, l) != (2, 3) or pinned is not None or torus:
            raise InvalidNetworkError(
                "a FrictionalNetwork is decomposed by decompose_frictional; k, l, pinned= and "
                "torus= do not apply")
        return decompose_frictional(network)
    if torus:
        check_torus_call(network, k, l, pinned)
        return decompose_torus(network, order=order, triangularize=triangularize)
    positions = lengths = fused = None
    if isinstance(network, Network):
        if pinned is not None:
            raise InvalidNetworkError(
                "pinned= is only for the (n_sites, bonds) form; a Network carries its own"
            )
        n, ends, pin = network.n_sites, network.bonds, network.pinned
        positions = network.positions
        if order in ("auto", "spatial"):
            lengths = network.bond_lengths()
    elif isinstance(network, tuple) and len(network) == 2:
        n = validate_n_sites(network[0])
        # the label order of a bare graph validates the bonds in its own sort
        fused = checked_label_order(n, network[1], order)
        ends = validate_bonds(network[1], n) if fused is None else fused[0]
        pin = pinned
    else:
        raise InvalidNetworkTypeError(
            "decompose needs a rigidity.Network or an (n_sites, bonds) tuple; got "
            f"{type(network).__name__}"
        )
    if fused is not None:  # the bonds as given (int32 or int64), not copied
        _, perm, ordered = fused
        fused = None
    else:
        ends = np.ascontiguousarray(ends, dtype=np.int64)
        if order != "given":
            perm, ordered = ordered_bonds(n, ends, positions=positions, method=order,
                                          lengths=lengths)
        else:
            perm = ordered = None
    game = PebbleGame(n, k=k, l=l, pinned=pin, triangularize=triangularize)
    _check_clusters_defined(game.k, game.l, game.pinned.shape[0])
    if perm is None:  # in input order: the game keeps an int32 copy
        ordered = np.array(ends, dtype=np.int32)
    del ends  # (a validated copy is freed here)
    game._add_validated(ordered, adopt=True)
    del ordered  # held by the game, which frees it after the burn
    game._perm = perm  # so is the order, freed after the per-bond results
    del perm
    game._release(("_degree",))
    return burn_clusters(game, release=True)
