"""Property tests: the pebble game against the slow oracles of ``naive.py``.

Every ``@given`` test here compares the package with an oracle that never
touches the package's kernels: exact ranks of the rigidity matrix modulo a
prime (:class:`naive.MatrixOracle`) for (2, 3), brute-force (k, l) sparsity
(:class:`naive.SparsityOracle`) for other games.
"""

from __future__ import annotations

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity import PebbleGame, decompose
from rigidity.exceptions import InvalidNetworkError
from rigidity.testing.strategies import (
    budget,
    diluted_triangular_lattices,
    gnp_graphs,
    henneberg_graphs,
    networks,
)


# ----------------------------------------------------------------- helpers
def check_structure(d, bonds=None):
    """Internal consistency of a Decomposition (no oracle needed)."""
    m, n = d.n_bonds, d.n_sites
    assert d.rank + d.n_redundant == m
    assert d.dof == d.k * (n - d.n_pinned) - d.rank
    assert d.n_floppy == d.dof - d.n_trivial
    assert int(d.independent.sum()) == d.rank
    assert np.array_equal(d.isostatic, ~d.overconstrained)
    # redundant bonds are overconstrained
    assert not np.any(~d.independent & ~d.overconstrained)
    # regions: -1 exactly off the overconstrained bonds, labels 0..n_regions-1 all used
    assert np.array_equal(d.bond_region >= 0, d.overconstrained)
    assert sorted(set(d.bond_region[d.overconstrained].tolist())) == list(range(d.n_regions))
    # clusters: labels 0..n_clusters-1 all used; -1 (a bond in no tight
    # subgraph) only when a single bond is not tight, i.e. l < 2k - 1
    assert d.bond_cluster.shape == (m,)
    labelled = d.bond_cluster >= 0
    if d.l == 2 * d.k - 1:
        assert labelled.all()
    assert sorted(set(d.bond_cluster[labelled].tolist())) == list(range(d.n_clusters))
    assert d.cluster_ptr.shape == (d.n_clusters + 1,)
    assert d.cluster_ptr[0] == 0 and d.cluster_ptr[-1] == d.cluster_sites.shape[0]
    sets = [frozenset(d.cluster_of(c).tolist()) for c in range(d.n_clusters)]
    for c, s in enumerate(sets):
        assert len(s) == len(d.cluster_of(c)), "a site listed twice in a cluster"
        assert len(s) >= 2
    if bonds is not None:
        for e, (a, b) in enumerate(np.asarray(bonds).tolist()):
            if d.bond_cluster[e] >= 0:
                assert a in sets[d.bond_cluster[e]] and b in sets[d.bond_cluster[e]]
    # two clusters share at most one site (a pivot)
    for c1 in range(len(sets)):
        for c2 in range(c1):
            assert len(sets[c1] & sets[c2]) <= 1
    # labels are numbered by first appearance in bond order
    for labels in (d.bond_cluster, d.bond_region):
        seen = [x for x in dict.fromkeys(labels.tolist()) if x >= 0]
        assert seen == list(range(len(seen)))
    # site -> clusters is the inverse of cluster -> sites
    for v in range(n):
        cs = d.clusters_of_site(v).tolist()
        assert sorted(cs) == sorted(c for c in range(d.n_clusters) if v in sets[c])
    assert np.array_equal(d.pivots, np.flatnonzero(np.diff(d.site_ptr) >= 2))
    return sets


def sum_rule(d, pinned) -> int:
    """Rank predicted by the clusters: 2 n_c - 3 per cluster, or twice the
    free sites of the ground cluster (two or more pinned sites)."""
    pin = set(np.asarray(pinned).tolist())
    total = 0
    for c in range(d.n_clusters):
        s = set(d.cluster_of(c).tolist())
        n_pin = len(s & pin)
        if n_pin >= 2:
            total += 2 * (len(s) - n_pin)
        else:
            total += 2 * len(s) - 3
    return total


def check_against_matrix(g, triangularize):
    """Everything the package says about a (2, 3) network vs the matrix oracle."""
    n, bonds, pinned = g
    d = decompose((n, bonds), pinned=pinned, triangularize=triangularize)
    o = naive.MatrixOracle(n, bonds, pinned)
    sets = check_structure(d, bonds)
    # counts
    assert d.rank == o.rank
    assert d.dof == o.dof
    assert d.n_redundant == o.n_redundant
    assert d.n_trivial == o.n_trivial
    assert d.n_floppy == o.n_floppy
    assert d.is_rigid == (o.n_floppy == 0)
    # decompose may reorder the bonds internally: its independent bonds are
    # *a* basis; the game's own flags are the greedy basis in the given order
    assert o.is_basis(d.independent)
    game = PebbleGame(n, pinned=pinned, triangularize=triangularize)
    assert np.array_equal(game.add_bonds(bonds), o.independent)
    # overconstrained bonds (coloop test) and regions (fundamental circuits)
    over = o.overconstrained()
    assert np.array_equal(d.overconstrained, over)
    assert naive.partition(d.bond_region, d.overconstrained) == naive.partition(
        o.region_labels(), over
    )
    # rigid clusters: the bond partition and each cluster's sites
    assert naive.partition(d.bond_cluster) == o.cluster_partition()
    want = o.bond_cluster_sites()
    for e in range(bonds.shape[0]):
        assert sets[d.bond_cluster[e]] == want[e], f"sites of the cluster of bond {e}"
    # ground cluster lists every pinned site
    pin = set(pinned.tolist())
    for s in sets:
        if len(s & pin) >= 2:
            assert pin <= s
    # sum rule
    assert sum_rule(d, pinned) == d.rank
    return d


# --------------------------------------------------- (2, 3) vs the matrix
@settings(max_examples=budget(800))
@given(gnp_graphs(0, 12, pinned="never"), st.booleans())
def test_random_graphs_vs_matrix(g, tri):
    check_against_matrix(g, tri)


@settings(max_examples=budget(800))
@given(gnp_graphs(0, 12, pinned="always"), st.booleans())
def test_random_graphs_pinned_vs_matrix(g, tri):
    check_against_matrix(g, tri)


@settings(max_examples=budget(400))
@given(henneberg_graphs(2, 14, pinned="maybe"), st.booleans())
def test_laman_graphs_vs_matrix(g, tri):
    d = check_against_matrix(g, tri)
    if g.pinned.size == 0:
        # Henneberg moves build isostatic (minimally rigid) graphs
        assert d.is_isostatic and d.n_clusters == 1 and not d.overconstrained.any()


@settings(max_examples=budget(600))
@given(henneberg_graphs(2, 13, max_extra=6, pinned="maybe"), st.booleans())
def test_overconstrained_laman_vs_matrix(g, tri):
    d = check_against_matrix(g, tri)
    if g.pinned.size == 0:
        assert d.is_rigid and d.n_clusters == 1


@settings(max_examples=budget(200))
@given(diluted_triangular_lattices(5, pinned="maybe"), st.booleans())
def test_lattices_vs_matrix(g, tri):
    check_against_matrix(g, tri)


# ------------------------------------------------- relabelling invariance
def _canonical(d, site_map, bond_map):
    """Everything invariant, expressed in the original labels."""
    # original bond e sits at position bond_map[e]; new site s is old inv_site[s]
    over = d.overconstrained[bond_map]
    region = d.bond_region[bond_map]
    cl = d.bond_cluster[bond_map]
    inv_site = np.argsort(site_map)
    clusters = {
        frozenset(inv_site[d.cluster_of(c)].tolist()) for c in range(d.n_clusters)
    }
    return (
        d.rank, d.dof, d.n_redundant, d.n_floppy, d.n_clusters, d.n_regions,
        tuple(over.tolist()), naive.partition(region, over), naive.partition(cl),
        frozenset(clusters),
    )


@settings(max_examples=budget(200))
@given(
    networks(max_sites=12, pinned="maybe", scramble=False),
    st.randoms(use_true_random=False),
    st.booleans(),
)
def test_invariant_under_relabelling(g, rnd, tri):
    n, bonds, pinned = g
    d0 = decompose((n, bonds), pinned=pinned, triangularize=tri)
    site_map = np.arange(n)
    rnd.shuffle(site_map)  # site v -> site_map[v]
    bond_map = np.arange(bonds.shape[0])
    rnd.shuffle(bond_map)  # bond e -> position bond_map[e]
    new_bonds = np.empty_like(bonds)
    new_bonds[bond_map] = site_map[bonds] if bonds.size else bonds
    flip = np.array([rnd.random() < 0.5 for _ in range(bonds.shape[0])], dtype=bool)
    new_bonds[flip] = new_bonds[flip][:, ::-1]
    d1 = decompose((n, new_bonds), pinned=site_map[pinned], triangularize=tri)
    assert _canonical(d1, site_map, bond_map) == _canonical(
        d0, np.arange(n), np.arange(bonds.shape[0])
    )


# ------------------------------------------ (k, l) games vs brute force
KL_GAMES = [(1, 1), (1, 0), (2, 0), (2, 1), (2, 2), (2, 3), (3, 1), (3, 3), (3, 4), (3, 5)]


@settings(max_examples=budget(600))
@given(gnp_graphs(0, 7, pinned="maybe"), st.sampled_from(KL_GAMES), st.booleans())
def test_kl_rank_vs_brute_force(g, kl, tri):
    n, bonds, pinned = g
    k, l = kl
    game = PebbleGame(n, k, l, pinned=pinned, triangularize=tri)
    independent = game.add_bonds(bonds)
    s = naive.SparsityOracle(n, bonds, k, l, pinned)
    assert game.rank == s.rank
    assert np.array_equal(independent, s.independent)
    assert game.dof == s.dof
    assert game.n_floppy == s.dof - s.n_trivial
    if pinned.size == 0:
        assert naive.is_sparse(n, bonds[independent], k, l)


@pytest.mark.parametrize("kl", KL_GAMES, ids=lambda kl: f"k{kl[0]}l{kl[1]}")
@settings(max_examples=budget(60))
@given(g=gnp_graphs(0, 7, pinned="maybe"), tri=st.booleans())
def test_kl_decompose_vs_brute_force(kl, g, tri):
    n, bonds, pinned = g
    k, l = kl
    if pinned.size and kl != (2, 3):
        with pytest.raises(InvalidNetworkError, match="pinned sites are defined for the"):
            decompose((n, bonds), k, l, pinned=pinned, triangularize=tri)
        return
    d = decompose((n, bonds), k, l, pinned=pinned, triangularize=tri)
    s = naive.SparsityOracle(n, bonds, k, l, pinned)
    check_structure(d, bonds)
    assert d.rank == s.rank
    over = s.overconstrained()
    assert np.array_equal(d.overconstrained, over)
    assert naive.partition(d.bond_region, d.overconstrained) == naive.partition(
        s.region_labels(), over
    )
    if pinned.size == 0:
        # clusters: maximal spanned (tight-rank) site sets
        want = s.bond_cluster_sites()
        assert [w is None for w in want] == (d.bond_cluster < 0).tolist()
        got = [
            frozenset(d.cluster_of(c).tolist()) if c >= 0 else None
            for c in d.bond_cluster.tolist()
        ]
        assert got == want


@settings(max_examples=budget(100))
@given(gnp_graphs(0, 10, pinned="never"))
def test_forests_rank(g):
    """(1, 1): the graphic matroid, rank = n - number of components."""
    n, bonds, _ = g
    game = PebbleGame(n, 1, 1)
    game.add_bonds(bonds)
    assert game.rank == n - naive.n_components(n, bonds)


@pytest.mark.parametrize(
    "kl, n, bonds, rank",
    [
        ((1, 0), 3, [(0, 1), (1, 2), (2, 0)], 3),       # a pseudoforest: one cycle allowed
        ((1, 0), 4, [(0, 1), (1, 2), (2, 0), (2, 3)], 4),
        ((2, 2), 4, [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)], 6),  # K4: 2 trees
        ((2, 2), 5, [(a, b) for a in range(5) for b in range(a + 1, 5)], 8),
        ((3, 3), 4, [(a, b) for a in range(4) for b in range(a + 1, 4)], 6),
        ((3, 6 - 1), 5, [(a, b) for a in range(5) for b in range(a + 1, 5)], 10),
        ((2, 1), 3, [(0, 1), (1, 2), (2, 0)], 3),
    ],
)
def test_kl_known_ranks(kl, n, bonds, rank):
    k, l = kl
    game = PebbleGame(n, k, l)
    game.add_bonds(bonds)
    assert game.rank == rank == naive.SparsityOracle(n, bonds, k, l).rank
