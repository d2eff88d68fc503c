"""Rigidity decomposition of a 2D network: rigid clusters, overconstrained
(self-stressed) regions, isostatic bonds, degrees of freedom.

:func:`rigidity.decompose` runs the pebble game (:class:`~rigidity.PebbleGame`)
over all bonds, then the *burn* of this module (:func:`burn_clusters`), which
grows each maximal rigid cluster and returns a :class:`Decomposition`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rigidity.arrays import readonly as _ro

from . import _cluster_kernels as C
from . import _game_kernels as K

__all__ = ["Decomposition", "burn_clusters"]


class ClusterLists:
    """Cluster accessors shared by :class:`Decomposition` and
    :class:`~rigidity.pebble.torus.TorusDecomposition`, which both hold
    ``cluster_ptr``, ``cluster_sites``, ``bond_cluster`` and ``n_clusters``."""

    def cluster_of(self, c) -> np.ndarray:
        """Sites of rigid cluster ``c``."""
        return self.cluster_sites[self.cluster_ptr[c] : self.cluster_ptr[c + 1]]

    @property
    def cluster_n_sites(self) -> np.ndarray:
        """Number of sites of each rigid cluster."""
        return np.diff(self.cluster_ptr)

    @property
    def cluster_n_bonds(self) -> np.ndarray:
        """Number of bonds of each rigid cluster."""
        return np.bincount(self.bond_cluster, minlength=self.n_clusters)


@dataclass(frozen=True, repr=False, eq=False)
class Decomposition(ClusterLists):
    """Result of :func:`decompose` (arrays are read-only; labels, pointers
    and site lists are int32, as the game's own arrays: fewer than 2**30
    sites and bonds).

    Attributes
    ----------
    n_sites, n_bonds, k, l, n_pinned : int
        Size of the network and the game played.
    independent : ndarray of bool, shape (n_bonds,)
        Whether each bond was independent when the game reached it (the
        independent bonds form a basis; which ones depends on bond order, their
        number does not).
    rank, n_redundant : int
        Number of independent bonds and ``n_bonds - rank``.
    dof : int
        Degrees of freedom left, ``k * n_free - rank`` (``n_free``: sites not
        pinned), trivial motions included.
    n_trivial, n_floppy : int
        Trivial motions (``min(l, k n)`` without pinned sites: 3 for a 2D body,
        2 for a lone site, 0 for none; 0 with pinned sites) and the internal
        floppy modes ``dof - n_trivial``.
    bond_cluster : ndarray of int, shape (n_bonds,)
        Label ``0 .. n_clusters - 1`` of the maximal rigid cluster holding each
        bond, numbered by first appearance in bond order (maximal (k, l)-tight
        subgraphs in general).  Rigid clusters partition the bonds; a bond that is rigid with
        nothing else is a cluster of its own.  (In games with l < 2k - 1, such as
        (1, 0) or (2, 2), a lone bond is not tight and a bond can lie in no
        tight subgraph; its label is then -1.)
    cluster_ptr, cluster_sites : ndarray of int
        Sites of cluster ``c``: ``cluster_sites[cluster_ptr[c]:cluster_ptr[c+1]]``.
        Clusters share at most one site (a pivot); with two or more pinned
        sites, the cluster holding the ground lists every pinned site.
    site_ptr, site_clusters : ndarray of int
        Clusters of site ``v``: ``site_clusters[site_ptr[v]:site_ptr[v+1]]``
        (empty for a site with no bond, several for a pivot).
    overconstrained : ndarray of bool, shape (n_bonds,)
        Bonds that can carry a self-stress: those in some circuit of the
        rigidity matroid (the support of the left null space of the rigidity
        matrix at generic positions, pinned sites fixed).
    bond_region : ndarray of int, shape (n_bonds,)
        Label ``0 .. n_regions - 1`` of the maximal overconstrained region of
        each overconstrained bond (the connected components of the rigidity
        matroid: two bonds share a region when some circuit holds both), -1
        for the others; numbered by first appearance in bond order.
    isostatic : ndarray of bool, shape (n_bonds,)
        Bonds that are in no overconstrained region: each is needed for the
        rigidity of its cluster (cutting it adds a floppy mode).
    """

    n_sites: int
    n_bonds: int
    k: int
    l: int  # noqa: E741
    n_pinned: int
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
    site_ptr: np.ndarray
    site_clusters: np.ndarray
    overconstrained: np.ndarray
    bond_region: np.ndarray
    n_regions: int
    isostatic: np.ndarray = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "isostatic", _ro(~self.overconstrained))

    @property
    def is_rigid(self) -> bool:
        """No floppy mode (``n_floppy == 0``)."""
        return self.n_floppy == 0

    @property
    def is_isostatic(self) -> bool:
        """Rigid with no redundant bond (minimally rigid)."""
        return self.is_rigid and self.n_redundant == 0

    @property
    def is_overconstrained(self) -> bool:
        """At least one redundant bond, i.e. a self-stress exists."""
        return self.n_redundant > 0

    def clusters_of_site(self, v) -> np.ndarray:
        """Rigid clusters that contain site ``v``."""
        return self.site_clusters[self.site_ptr[v] : self.site_ptr[v + 1]]

    @property
    def pivots(self) -> np.ndarray:
        """Sites that belong to two or more rigid clusters."""
        return np.flatnonzero(np.diff(self.site_ptr) >= 2)

    def summary(self) -> str:
        """A few lines of text describing the decomposition."""
        lines = [
            f"sites {self.n_sites} (pinned {self.n_pinned}), bonds {self.n_bonds}, "
            f"({self.k},{self.l}) pebble game",
            f"independent bonds (rank) {self.rank}, redundant {self.n_redundant}",
            f"degrees of freedom {self.dof} = {self.n_trivial} trivial + "
            f"{self.n_floppy} floppy",
        ]
        if self.n_clusters:
            sizes = self.cluster_n_sites
            lines.append(
                f"rigid clusters {self.n_clusters} (largest: {int(sizes.max())} sites, "
                f"{int(self.cluster_n_bonds.max())} bonds), pivots {self.pivots.size}"
            )
        lines.append(
            f"overconstrained regions {self.n_regions} "
            f"({int(self.overconstrained.sum())} bonds), isostatic bonds "
            f"{int(self.isostatic.sum())}"
        )
        kind = (
            "isostatic" if self.is_isostatic
            else "rigid, overconstrained" if self.is_rigid
            else "floppy"
        )
        lines.append(f"network is {kind}")
        return "\n".join(lines)

    def __repr__(self):
        return (
            f"Decomposition(n_sites={self.n_sites}, n_bonds={self.n_bonds}, "
            f"rank={self.rank}, n_redundant={self.n_redundant}, dof={self.dof}, "
            f"n_floppy={self.n_floppy}, n_clusters={self.n_clusters}, "
            f"n_regions={self.n_regions}, is_rigid={self.is_rigid}, "
            f"is_isostatic={self.is_isostatic})"
        )


def burn_clusters(game, perm=None, *, release=False) -> Decomposition:
    """Burn the clusters of a finished :class:`~rigidity.PebbleGame` and
    assemble its :class:`Decomposition`.

    ``perm[i]`` is the original index of the i-th bond the game processed
    (None: the game's own ``_perm``, which :func:`~rigidity.decompose` sets
    and a game played in input order leaves None: the identity); bond
    arrays are returned in the original order and cluster and region labels
    are numbered by first appearance in it.
    ``release``: use the game's union-find as scratch space and free it and
    the element ids on its pebbles before the burn, its pebble graph, search
    arrays and bonds after it (a lower peak; for a game nobody else holds,
    as :func:`~rigidity.decompose`'s: it cannot be used afterwards).
    """
    m = game._m
    n = game._n
    if perm is None:
        perm = game._perm
    ends = game._ends[:m]
    # overconstrained regions as labels in game order; a released game's
    # union-find is their scratch space and is freed before the burn, as are
    # the element ids on its pebbles (the burn reads only where pebbles are)
    nreg, region = C.region_labels_kernel(m, game._uf, game._uf_flag, release)
    slot_elem = game._slot_elem
    if release:
        game._release(("_uf", "_uf_flag", "_slot_elem"))
        slot_elem = np.empty(0, dtype=np.int32)
    hi_ptr, lo_ptr, inc = C.incident_bonds_kernel(n, ends)
    status, ncl, bond_cluster, cl_ptr, cl_sites = C.rigid_clusters_kernel(
        ends, game._l, game._slot_site, slot_elem, game._k, game._is_pinned,
        game._pinned, hi_ptr, lo_ptr, inc, game._stamp, game._pslot, game._queue, game._state, True,
        region, K.stamp_reset(n, game._l),
    )
    if status != 0:  # pragma: no cover - internal consistency check
        raise RuntimeError(f"rigid-cluster burn failed with status {status} (a bug)")
    del hi_ptr, lo_ptr, inc, ends, slot_elem  # freed before the results are built (lower peak)
    if release:
        game._release(("_slot_site", "_stamp", "_pslot", "_queue", "_ends"))
    if perm is not None:
        bond_cluster = C.scatter_kernel(perm, bond_cluster)
    nreg, independent, over, region = C.bond_results_kernel(
        perm, game._independent[:m], region, nreg)
    if release:
        game._release(("_independent", "_perm"))
    del perm  # (a released game's order is freed here, before the cluster lists)
    bond_cluster, cl_ptr, cl_sites, site_ptr, site_clusters = C.cluster_lists_kernel(
        bond_cluster, ncl, cl_ptr, cl_sites, n)
    return Decomposition(
        n_sites=n,
        n_bonds=m,
        k=game.k,
        l=game.l,
        n_pinned=int(game.pinned.shape[0]),
        independent=_ro(independent),
        rank=game.rank,
        n_redundant=game.n_redundant,
        dof=game.dof,
        n_trivial=game.n_trivial,
        n_floppy=game.n_floppy,
        bond_cluster=_ro(bond_cluster),
        n_clusters=int(ncl),
        cluster_ptr=_ro(cl_ptr),
        cluster_sites=_ro(cl_sites),
        site_ptr=_ro(site_ptr),
        site_clusters=_ro(site_clusters),
        overconstrained=_ro(over),
        bond_region=_ro(region),
        n_regions=int(nreg),
    )
