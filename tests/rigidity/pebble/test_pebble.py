"""The incremental :class:`rigidity.PebbleGame`: one bond at a time, batches,
decompositions mid-way, the properties."""

from __future__ import annotations

import itertools

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity import PebbleGame, decompose
from rigidity.exceptions import InvalidNetworkError
from rigidity.testing.strategies import budget, networks


def summary(d):
    """Order-free content of a Decomposition (partitions, not labels)."""
    return (
        d.rank, d.dof, d.n_redundant, d.n_floppy, d.n_trivial, d.n_clusters, d.n_regions,
        tuple(d.overconstrained.tolist()),
        naive.partition(d.bond_region, d.overconstrained),
        naive.partition(d.bond_cluster),
        frozenset(frozenset(d.cluster_of(c).tolist()) for c in range(d.n_clusters)),
    )


def test_docstring_example():
    game = PebbleGame(4)
    assert game.add_bonds([(0, 1), (1, 2), (2, 0), (0, 3), (1, 3)]).tolist() == [True] * 5
    assert game.add_bond(2, 3) is False
    assert (game.rank, game.dof, game.n_redundant, game.n_floppy) == (5, 3, 1, 0)
    assert game.n_bonds == 6 and game.independent.tolist() == [True] * 5 + [False]
    assert game.bonds.tolist() == [[0, 1], [1, 2], [2, 0], [0, 3], [1, 3], [2, 3]]
    assert "rank=5" in repr(game)


def test_properties_of_a_fresh_game():
    game = PebbleGame(5, k=3, l=4, pinned=[4, 1])
    assert (game.n_sites, game.k, game.l, game.n_bonds) == (5, 3, 4, 0)
    assert game.pinned.tolist() == [1, 4]
    assert (game.rank, game.dof, game.n_trivial) == (0, 9, 0)
    g = PebbleGame(5)
    assert (g.dof, g.n_trivial, g.n_floppy) == (10, 3, 7)


def test_returned_arrays_are_copies():
    game = PebbleGame(3)
    game.add_bonds([(0, 1), (1, 2)])
    game.bonds[0] = [2, 2]
    game.independent[:] = False
    assert game.bonds.tolist() == [[0, 1], [1, 2]]
    assert game.independent.tolist() == [True, True]
    with pytest.raises(ValueError, match="read-only"):
        game.pinned[...] = 0


@pytest.mark.parametrize(
    "bad, match",
    [
        ([(0, 1)], "already in the game"),
        ([(1, 0)], "already in the game"),
        ([(2, 3), (3, 2)], "duplicate bond"),
        ([(2, 3), (0, 1)], "already in the game"),
        ([(0, 9)], "out of range"),
        ([(2, 2)], "self-loop"),
    ],
)
def test_rejected_batches_add_nothing(bad, match):
    game = PebbleGame(4)
    game.add_bond(0, 1)
    with pytest.raises(InvalidNetworkError, match=match):
        game.add_bonds(bad)
    assert game.n_bonds == 1 and game.rank == 1
    # the game goes on normally after a rejected batch
    assert game.add_bonds([(2, 3), (1, 2)]).tolist() == [True, True]


def test_duplicate_detected_after_many_single_bonds():
    # single bonds are remembered in a pending set, merged later: test both paths
    game = PebbleGame(60)
    for i in range(59):
        game.add_bond(i, i + 1)
    game.add_bonds([(i, i + 2) for i in range(20)])
    for bond in [(5, 6), (6, 5), (3, 1), (58, 59)]:
        with pytest.raises(InvalidNetworkError, match="already in the game"):
            game.add_bond(*bond)
    assert game.n_bonds == 79


@settings(max_examples=budget(120))
@given(networks(max_sites=12, pinned="maybe"), st.booleans(), st.data())
def test_one_at_a_time_equals_batch_equals_decompose(g, tri, data):
    n, bonds, pinned = g
    one = PebbleGame(n, pinned=pinned, triangularize=tri)
    ranks = [one.rank]
    flags = []
    for a, b in bonds.tolist():
        flags.append(one.add_bond(a, b))
        ranks.append(one.rank)
        assert one.dof == 2 * (n - pinned.size) - one.rank
        assert one.n_redundant == len(flags) - one.rank
    # rank is monotone, rising by one exactly at independent bonds
    assert np.array_equal(np.diff(ranks), np.array(flags, dtype=np.int64).reshape(-1))
    batch = PebbleGame(n, pinned=pinned, triangularize=tri)
    assert batch.add_bonds(bonds).tolist() == flags
    # batches of random sizes give the same flags
    chunks = PebbleGame(n, pinned=pinned, triangularize=tri)
    got = []
    i = 0
    while i < bonds.shape[0]:
        j = data.draw(st.integers(i + 1, bonds.shape[0]), label="chunk end")
        got += chunks.add_bonds(bonds[i:j]).tolist()
        i = j
    assert got == flags
    assert (one.rank, one.dof, one.n_floppy) == (batch.rank, batch.dof, batch.n_floppy)
    d = decompose((n, bonds), pinned=pinned, triangularize=tri)
    assert summary(one.decompose()) == summary(batch.decompose()) == summary(d)
    assert one.decompose().independent.tolist() == flags


@settings(max_examples=budget(120))
@given(networks(max_sites=12, pinned="maybe"), st.booleans(), st.data())
def test_decompose_midway_then_continue(g, tri, data):
    n, bonds, pinned = g
    m = bonds.shape[0]
    cut = data.draw(st.integers(0, m), label="cut")
    game = PebbleGame(n, pinned=pinned, triangularize=tri)
    game.add_bonds(bonds[:cut])
    mid = game.decompose()
    fresh_mid = PebbleGame(n, pinned=pinned, triangularize=tri)
    fresh_mid.add_bonds(bonds[:cut])
    assert summary(mid) == summary(fresh_mid.decompose())
    assert game.rank == mid.rank
    flags = game.add_bonds(bonds[cut:])
    fresh = PebbleGame(n, pinned=pinned, triangularize=tri)
    fresh_flags = fresh.add_bonds(bonds)
    assert flags.tolist() == fresh_flags[cut:].tolist()
    assert (game.rank, game.dof) == (fresh.rank, fresh.dof)
    assert summary(game.decompose()) == summary(fresh.decompose())
    # and a second decomposition of the same game is the same
    assert summary(game.decompose()) == summary(fresh.decompose())


@settings(max_examples=budget(80))
@given(networks(max_sites=12, pinned="maybe"), st.booleans())
def test_triangularize_changes_nothing(g, tri):
    n, bonds, pinned = g
    a = decompose((n, bonds), pinned=pinned, triangularize=True)
    b = decompose((n, bonds), pinned=pinned, triangularize=False)
    assert summary(a) == summary(b)


@pytest.mark.parametrize("k, l", [(1, 1), (2, 2), (2, 3), (3, 3), (3, 5), (1, 0), (2, 0)])
def test_kl_dof_formula(k, l):
    n = 6
    bonds = list(itertools.combinations(range(n), 2))
    for pinned in (None, [0], [1, 4], [0, 2, 5]):
        game = PebbleGame(n, k, l, pinned=pinned)
        n_free = n - (0 if pinned is None else len(pinned))
        for a, b in bonds:
            game.add_bond(a, b)
            assert game.dof == k * n_free - game.rank
        s = naive.SparsityOracle(n, bonds, k, l, pinned)
        assert game.rank == s.rank


def test_large_lattice_is_rigid():
    """The full periodic triangular lattice (a finite framework) is rigid,
    with rank 2N - 3, in one batch and bond by bond."""
    from rigidity import triangular_lattice_bonds

    L = 16
    bonds = triangular_lattice_bonds(L)
    game = PebbleGame(L * L)
    game.add_bonds(bonds)
    assert game.rank == 2 * L * L - 3 and game.n_floppy == 0
    game2 = PebbleGame(L * L, triangularize=False)
    for a, b in bonds.tolist():
        game2.add_bond(a, b)
    assert game2.rank == game.rank
