"""Known small networks: exact counts, clusters and regions of
:func:`rigidity.decompose` (Jacobs & Hendrickson 1997 style hand checks;
the first table is from shared/reference/pebble-notes.md, "Small exact
cases"), each also checked against the matrix oracle."""

from __future__ import annotations

import itertools

import naive
import numpy as np
import pytest

from rigidity import Decomposition, Network, decompose
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError


def complete(sites):
    return list(itertools.combinations(sites, 2))


def k4s_triangle():
    """Three K4s pairwise sharing one site (0, 1, 2), the shared sites
    forming a triangle of pivots."""
    bonds = []
    for s, t, u, v in [(0, 1, 3, 4), (1, 2, 5, 6), (2, 0, 7, 8)]:
        bonds += complete([s, t, u, v])
    return 9, bonds


TRIANGLE = (3, [(0, 1), (1, 2), (2, 0)])
C4 = (4, [(0, 1), (1, 2), (2, 3), (3, 0)])
C4_DIAG = (4, [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)])
K4 = (4, complete(range(4)))
TWO_TRIANGLES = (5, [(0, 1), (1, 2), (2, 0), (2, 3), (3, 4), (4, 2)])
K33 = (6, [(a, b) for a in range(3) for b in range(3, 6)])
PRISM = (6, [(0, 1), (1, 2), (2, 0), (3, 4), (4, 5), (5, 3), (0, 3), (1, 4), (2, 5)])
K5 = (5, complete(range(5)))
TWO_K4_BOND = (6, sorted(set(complete([0, 1, 2, 3]) + complete([0, 1, 4, 5]))))
W6 = (6, [(0, v) for v in range(1, 6)] + [(v, v % 5 + 1) for v in range(1, 6)])

# (name, network, independent bonds, internal floppy modes, rigid clusters,
#  overconstrained bonds) -- the table of the notes
NOTES_CASES = [
    ("triangle", TRIANGLE, 3, 0, 1, 0),
    ("square C4", C4, 4, 1, 4, 0),
    ("C4 + diagonal", C4_DIAG, 5, 0, 1, 0),
    ("K4", K4, 5, 0, 1, 6),
    ("two triangles sharing a site", TWO_TRIANGLES, 6, 1, 2, 0),
    ("K3,3", K33, 9, 0, 1, 0),
    ("triangular prism", PRISM, 9, 0, 1, 0),
    ("K5", K5, 7, 0, 1, 10),
    ("two K4 sharing a bond", TWO_K4_BOND, 9, 0, 1, 11),
    ("wheel W6", W6, 9, 0, 1, 10),
]


def _check_oracle(n, bonds, pinned=None):
    d = decompose((n, np.asarray(bonds, dtype=np.int64).reshape(-1, 2)), pinned=pinned)
    o = naive.MatrixOracle(n, bonds, pinned)
    assert (d.rank, d.dof, d.n_floppy) == (o.rank, o.dof, o.n_floppy)
    assert np.array_equal(d.overconstrained, o.overconstrained())
    assert naive.partition(d.bond_region, d.overconstrained) == naive.partition(
        o.region_labels(), o.overconstrained()
    )
    assert naive.partition(d.bond_cluster) == o.cluster_partition()
    assert {frozenset(d.cluster_of(c).tolist()) for c in range(d.n_clusters)} == o.clusters()
    return d


@pytest.mark.parametrize(
    "name, net, rank, floppy, clusters, over", NOTES_CASES, ids=[c[0] for c in NOTES_CASES]
)
def test_notes_small_exact_cases(name, net, rank, floppy, clusters, over):
    n, bonds = net
    d = decompose((n, bonds))
    assert d.rank == rank
    assert d.n_floppy == floppy == 2 * n - 3 - rank
    assert d.n_trivial == 3
    assert d.n_clusters == clusters
    assert int(d.overconstrained.sum()) == over
    assert d.n_redundant == len(bonds) - rank
    assert d.n_regions == (1 if over else 0)
    _check_oracle(n, bonds)


def test_triangle():
    d = decompose(TRIANGLE)
    assert d.is_isostatic and d.is_rigid and not d.is_overconstrained
    assert d.independent.tolist() == [True] * 3
    assert sorted(d.cluster_of(0).tolist()) == [0, 1, 2]
    assert d.pivots.tolist() == []


def test_square_c4_has_four_clusters_and_four_pivots():
    d = decompose(C4)
    assert not d.is_rigid and d.n_floppy == 1
    assert sorted(d.cluster_n_sites.tolist()) == [2, 2, 2, 2]
    assert d.pivots.tolist() == [0, 1, 2, 3]
    assert d.isostatic.all()


def test_flexible_square_network():
    net = Network([[0, 0], [1, 0], [1, 1], [0, 1]], [[0, 1], [1, 2], [2, 3], [3, 0]])
    d = decompose(net)
    assert (d.rank, d.dof, d.n_floppy, d.n_clusters) == (4, 4, 1, 4)
    assert not d.is_rigid
    # with a diagonal it is rigid and isostatic
    net = Network(net.positions, [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]])
    d = decompose(net)
    assert d.is_isostatic and d.n_clusters == 1


def test_k4_all_bonds_overconstrained():
    d = decompose(K4)
    assert d.n_redundant == 1 and d.overconstrained.all() and d.n_regions == 1
    assert d.is_rigid and not d.is_isostatic and d.is_overconstrained
    assert d.bond_region.tolist() == [0] * 6


def test_two_triangles_share_a_pivot():
    d = decompose(TWO_TRIANGLES)
    assert d.pivots.tolist() == [2]
    assert sorted(d.clusters_of_site(2).tolist()) == [0, 1]
    assert {frozenset(d.cluster_of(c).tolist()) for c in range(2)} == {
        frozenset({0, 1, 2}), frozenset({2, 3, 4})
    }


def test_empty_network():
    d = decompose((0, np.zeros((0, 2), dtype=np.int64)))
    assert (d.rank, d.dof, d.n_trivial, d.n_floppy) == (0, 0, 0, 0)
    assert (d.n_clusters, d.n_regions, d.n_bonds) == (0, 0, 0)
    assert d.is_rigid and d.is_isostatic and not d.is_overconstrained
    assert d.cluster_ptr.tolist() == [0] and d.site_ptr.tolist() == [0]
    assert "sites 0" in d.summary()


def test_single_site():
    d = decompose((1, []))
    assert (d.rank, d.dof, d.n_trivial, d.n_floppy, d.n_clusters) == (0, 2, 2, 0, 0)
    assert d.clusters_of_site(0).tolist() == []


def test_two_sites():
    d = decompose((2, []))
    assert (d.dof, d.n_trivial, d.n_floppy) == (4, 3, 1)
    d = decompose((2, [(0, 1)]))
    assert (d.dof, d.n_trivial, d.n_floppy, d.n_clusters) == (3, 3, 0, 1)
    assert d.is_isostatic


def test_two_disjoint_k4_are_two_regions():
    n, bonds = 8, complete(range(4)) + complete(range(4, 8))
    d = _check_oracle(n, bonds)
    assert (d.rank, d.dof, d.n_floppy) == (10, 6, 3)
    assert (d.n_clusters, d.n_regions) == (2, 2)
    assert d.overconstrained.all()
    assert d.bond_region[:6].tolist() == [0] * 6 and d.bond_region[6:].tolist() == [1] * 6
    assert d.pivots.tolist() == []


def test_two_k4_sharing_a_site():
    n, bonds = 7, complete([0, 1, 2, 3]) + complete([3, 4, 5, 6])
    d = _check_oracle(n, bonds)
    assert (d.rank, d.dof, d.n_floppy) == (10, 4, 1)
    assert (d.n_clusters, d.n_regions) == (2, 2)
    assert d.pivots.tolist() == [3]


def test_three_k4s_in_a_triangle_one_cluster_three_regions():
    """Three rigid bodies pairwise sharing a pivot make one rigid cluster,
    but no circuit crosses a body: three overconstrained regions."""
    n, bonds = k4s_triangle()
    d = _check_oracle(n, bonds)
    assert (d.rank, d.n_redundant, d.dof, d.n_floppy) == (15, 3, 3, 0)
    assert d.n_clusters == 1 and sorted(d.cluster_of(0).tolist()) == list(range(9))
    assert d.overconstrained.all()
    assert d.n_regions == 3
    assert naive.partition(d.bond_region) == frozenset(
        frozenset(range(6 * i, 6 * i + 6)) for i in range(3)
    )
    assert d.pivots.tolist() == []


def test_two_k4_sharing_a_bond_is_one_region():
    d = _check_oracle(*TWO_K4_BOND)
    assert d.n_regions == 1 and d.n_redundant == 2


# ------------------------------------------------------------ pinned sites
def test_pinned_chain_floppy():
    # 0 - 1 - 2 - 3 with both ends pinned: one floppy mode, three clusters
    d = _check_oracle(4, [(0, 1), (1, 2), (2, 3)], pinned=[0, 3])
    assert (d.rank, d.dof, d.n_trivial, d.n_floppy) == (3, 1, 0, 1)
    assert d.n_clusters == 3 and not d.overconstrained.any()


def test_pinned_chain_rigid():
    # 0 - 1 - 2 with both ends pinned: site 1 is held, one ground cluster
    d = _check_oracle(3, [(0, 1), (1, 2)], pinned=[0, 2])
    assert (d.rank, d.dof, d.n_floppy) == (2, 0, 0)
    assert d.is_isostatic
    assert d.n_clusters == 1 and sorted(d.cluster_of(0).tolist()) == [0, 1, 2]


def test_bond_between_two_pinned_sites_is_a_loop():
    d = _check_oracle(2, [(0, 1)], pinned=[0, 1])
    assert (d.rank, d.n_redundant, d.dof, d.n_floppy) == (0, 1, 0, 0)
    assert d.independent.tolist() == [False]
    assert d.overconstrained.tolist() == [True]
    assert d.n_regions == 1
    assert d.n_clusters == 1 and sorted(d.cluster_of(0).tolist()) == [0, 1]


def test_loop_is_its_own_region():
    # a triangle hanging on two pinned sites, plus a bond between them:
    # the pinned-pinned bond is a loop, not in the (empty) triangle circuit
    d = _check_oracle(3, [(0, 2), (1, 2), (0, 1)], pinned=[0, 1])
    assert d.overconstrained.tolist() == [False, False, True]
    assert d.n_regions == 1 and d.n_clusters == 1


def test_free_site_bonded_to_three_pinned_sites():
    d = _check_oracle(4, [(3, 0), (3, 1), (3, 2)], pinned=[0, 1, 2])
    assert (d.rank, d.n_redundant, d.dof, d.n_floppy) == (2, 1, 0, 0)
    assert d.overconstrained.all() and d.n_regions == 1
    assert d.n_clusters == 1 and sorted(d.cluster_of(0).tolist()) == [0, 1, 2, 3]


def test_ground_cluster_lists_all_pinned_sites():
    # site 4 held by pinned 0 and 1; pinned 2 and 3 touch nothing
    d = _check_oracle(6, [(0, 4), (1, 4), (4, 5)], pinned=[0, 1, 2, 3])
    ground = [c for c in range(d.n_clusters) if len(set(d.cluster_of(c).tolist()) & {0, 1}) == 2]
    assert len(ground) == 1
    assert sorted(d.cluster_of(ground[0]).tolist()) == [0, 1, 2, 3, 4]
    assert (d.dof, d.n_floppy) == (1, 1)


def test_pinned_sites_without_bonds_make_no_cluster():
    d = _check_oracle(4, [(2, 3)], pinned=[0, 1])
    assert d.n_clusters == 1 and sorted(d.cluster_of(0).tolist()) == [2, 3]
    assert (d.dof, d.n_trivial) == (3, 0)


def test_one_pinned_site_leaves_a_rotation():
    d = _check_oracle(3, TRIANGLE[1], pinned=[0])
    assert (d.rank, d.dof, d.n_trivial, d.n_floppy) == (3, 1, 0, 1)


def test_pinned_as_bool_mask_and_network():
    mask = np.array([True, False, True])
    d1 = decompose((3, [(0, 1), (1, 2)]), pinned=mask)
    net = Network([[0, 0], [1, 1], [2, 0]], [[0, 1], [1, 2]], pinned=mask)
    d2 = decompose(net)
    assert d1.n_pinned == d2.n_pinned == 2
    assert (d1.rank, d1.dof) == (d2.rank, d2.dof) == (2, 0)


# ------------------------------------------------------------ the result type
def test_decomposition_arrays_are_read_only():
    d = decompose(K4)
    assert isinstance(d, Decomposition)
    for name in ("independent", "bond_cluster", "cluster_ptr", "cluster_sites", "site_ptr",
                 "site_clusters", "overconstrained", "bond_region", "isostatic"):
        arr = getattr(d, name)
        with pytest.raises(ValueError, match="read-only"):
            arr[...] = 0


def test_summary_and_repr():
    d = decompose(TWO_TRIANGLES)
    s = d.summary()
    assert "rigid clusters 2" in s and "pivots 1" in s and "floppy" in s
    assert repr(d).startswith("Decomposition(n_sites=5, n_bonds=6, rank=6")
    assert "isostatic" in decompose(TRIANGLE).summary()
    assert "rigid, overconstrained" in decompose(K4).summary()


def test_labels_numbered_by_first_appearance():
    n, bonds = 8, complete(range(4, 8)) + complete(range(4))
    d = decompose((n, bonds))
    assert d.bond_cluster.tolist() == [0] * 6 + [1] * 6
    assert d.bond_region.tolist() == [0] * 6 + [1] * 6


def test_decompose_rejects_other_types():
    with pytest.raises(InvalidNetworkTypeError, match="Network or an"):
        decompose([(0, 1)])
    with pytest.raises(InvalidNetworkTypeError, match="Network or an"):
        decompose((3, [(0, 1)], None))


def test_decompose_rejects_pinned_with_network():
    net = Network([[0, 0], [1, 0]], [[0, 1]])
    with pytest.raises(InvalidNetworkError, match="pinned= is only for"):
        decompose(net, pinned=[0])


# ----------------------------------------------- other (k, l) games: smoke
@pytest.mark.parametrize("k, l", [(1, 0), (1, 1), (2, 0), (2, 1), (2, 2), (3, 3), (3, 4), (3, 5)])
def test_decompose_single_bond_any_kl(k, l):
    """One bond is independent in every (k, l) game; it is a (tight) cluster
    only when 2k - l = 1, otherwise it lies in no tight subgraph (label -1)."""
    d = decompose((2, [(0, 1)]), k=k, l=l)
    assert d.rank == 1 and d.dof == 2 * k - 1
    assert not d.overconstrained.any()
    if l == 2 * k - 1:
        assert d.n_clusters == 1 and d.bond_cluster.tolist() == [0]
    else:
        assert d.n_clusters == 0 and d.bond_cluster.tolist() == [-1]


def test_decompose_pseudoforest_clusters():
    """(1, 0): a component with a cycle is tight (rank = sites); a tree
    component is in no tight subgraph."""
    bonds = [(0, 1), (1, 2), (2, 0), (2, 3), (4, 5)]
    d = decompose((6, bonds), k=1, l=0)
    assert d.rank == 5 and d.dof == 1
    assert d.bond_cluster.tolist() == [0, 0, 0, 0, -1]
    assert sorted(d.cluster_of(0).tolist()) == [0, 1, 2, 3]


@pytest.mark.parametrize("reset", [1, 7, 60])
@pytest.mark.parametrize("pinned", [None, [0, 5, 17, 30]])
def test_search_stamp_reset(monkeypatch, reset, pinned):
    """The game's int32 search stamps are cleared when their counter reaches
    ``STAMP_RESET`` (before a bond, a pinned pair of the ground, a burn's
    seed): with a tiny threshold the decomposition still matches the matrix
    oracle, in both orders, with and without a ground."""
    from rigidity import triangular_lattice
    from rigidity.pebble import _game_kernels as K

    net = triangular_lattice(6, 0.8, seed=4)
    bonds = net.bonds[np.random.default_rng(5).permutation(net.n_bonds)]
    monkeypatch.setattr(K, "STAMP_RESET", reset)
    o = naive.MatrixOracle(net.n_sites, bonds.tolist(), pinned)
    for order in ("given", "auto"):
        d = decompose((net.n_sites, bonds), pinned=pinned, order=order)
        assert (d.rank, d.dof) == (o.rank, o.dof)
        assert np.array_equal(d.overconstrained, o.overconstrained())
        assert naive.partition(d.bond_cluster) == o.cluster_partition()
    # the (3, 3) game grounds four pinned sites with searches, not a star
    from rigidity import PebbleGame

    def play():
        g = PebbleGame(net.n_sites, k=3, l=3, pinned=[0, 5, 17, 30])
        return g.add_bonds(bonds), g.rank, g.dof

    got = play()
    monkeypatch.setattr(K, "STAMP_RESET", 2**30)
    expect = play()
    assert np.array_equal(got[0], expect[0]) and got[1:] == expect[1:]
