"""Bond orders change speed and the basis flagged independent, nothing else."""

import numpy as np
import pytest

import rigidity
from rigidity.pebble.ordering import bond_order


def _canonical(d):
    """Order-free view of a decomposition."""
    clusters = {frozenset(d.cluster_of(c).tolist()) for c in range(d.n_clusters)}
    regions = {
        frozenset(np.flatnonzero(d.bond_region == r).tolist()) for r in range(d.n_regions)
    }
    return (d.rank, d.dof, d.n_floppy, d.n_clusters, d.n_regions, frozenset(clusters),
            frozenset(regions), d.overconstrained.tobytes(), d.bond_cluster.tobytes(),
            d.bond_region.tobytes())


@pytest.mark.parametrize("p", [0.5, 0.66, 0.8, 1.0])
def test_every_order_gives_the_same_decomposition(p):
    net = rigidity.triangular_lattice(16, p, seed=7)
    rng = np.random.default_rng(1)
    perm = rng.permutation(net.n_sites)
    scrambled = rigidity.Network(net.positions[np.argsort(perm)], perm[net.bonds],
                                 box=net.box)
    ref = _canonical(rigidity.decompose(net, order="given"))
    for order in ("auto", "spatial", "labels", "rcm"):
        assert _canonical(rigidity.decompose(net, order=order)) == ref
    # scrambled site labels: the same counts and partitions, relabelled
    d2 = rigidity.decompose(scrambled, order="auto")
    d3 = rigidity.decompose((scrambled.n_sites, scrambled.bonds), order="rcm")
    for d in (d2, d3):
        assert (d.rank, d.dof, d.n_clusters, d.n_regions) == ref[:2] + ref[3:5]
        assert d.bond_cluster.tobytes() == ref[8]
        assert d.bond_region.tobytes() == ref[9]


def test_independent_flags_are_a_basis_in_the_processing_order():
    net = rigidity.triangular_lattice(12, 0.9, seed=3)
    d_given = rigidity.decompose(net, order="given")
    game = rigidity.PebbleGame(net.n_sites)
    assert np.array_equal(game.add_bonds(net.bonds), d_given.independent)
    d_auto = rigidity.decompose(net, order="auto")
    assert d_auto.independent.sum() == d_given.independent.sum() == d_given.rank
    # the auto basis is the greedy basis of the auto order
    perm = bond_order(net.n_sites, net.bonds, positions=net.positions)
    game2 = rigidity.PebbleGame(net.n_sites)
    assert np.array_equal(game2.add_bonds(net.bonds[perm]), d_auto.independent[perm])


def test_pebble_game_decompose_replay_matches_own_state():
    net = rigidity.triangular_lattice(12, 0.7, seed=5)
    bonds = net.bonds[np.random.default_rng(0).permutation(net.n_bonds)]
    game = rigidity.PebbleGame(net.n_sites)
    game.add_bonds(bonds)
    a = game.decompose()               # replayed in a locality order
    b = game.decompose(order="given")  # burnt on the game's own state
    assert _canonical(a) == _canonical(b)
    assert np.array_equal(a.independent, b.independent)


def test_bad_order_is_rejected():
    with pytest.raises(rigidity.InvalidNetworkError, match="order must be one of"):
        rigidity.decompose((3, [(0, 1)]), order="random")
    with pytest.raises(rigidity.InvalidNetworkError, match="needs site positions"):
        rigidity.decompose((3, [(0, 1), (1, 2)]), order="spatial")


@pytest.mark.parametrize("dtype", [np.int32, np.int64, np.uint16, np.intp])
def test_index_dtypes_give_identical_results(dtype):
    net = rigidity.triangular_lattice(8, 0.75, seed=2)
    ref = _canonical(rigidity.decompose((net.n_sites, net.bonds)))
    d = rigidity.decompose((net.n_sites, net.bonds.astype(dtype)),
                           pinned=np.array([], dtype=dtype))
    assert _canonical(d) == ref
    game = rigidity.PebbleGame(net.n_sites, pinned=np.array([0, 5], dtype=dtype))
    game.add_bonds(net.bonds.astype(dtype))
    assert game.rank == rigidity.decompose((net.n_sites, net.bonds), pinned=[0, 5]).rank
