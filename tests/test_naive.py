"""Self-checks of the oracles in ``naive.py`` (they must be right before they
can judge the package): modular vs float arithmetic, the rigidity matrix vs
Laman's count, the coloop test vs the fundamental circuits."""

from __future__ import annotations

import itertools

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity.testing.strategies import budget, gnp_graphs, henneberg_graphs


@settings(max_examples=budget(60))
@given(
    st.integers(1, 7).flatmap(
        lambda r: st.integers(1, 7).flatmap(
            lambda c: st.lists(
                st.lists(st.integers(-3, 3), min_size=c, max_size=c), min_size=r, max_size=r
            )
        )
    )
)
def test_rref_mod_matches_float_rank_on_small_integers(rows):
    """Small integer matrices: the rank over GF(P) equals the rational rank
    (a minor would have to be a multiple of P, impossible for entries <= 3)."""
    M = np.array(rows, dtype=np.int64)
    A, piv = naive.rref_mod(M)
    assert len(piv) == np.linalg.matrix_rank(M.astype(float))
    assert naive.rank_mod(M) == len(piv)
    # RREF: pivot entries 1, pivot columns otherwise zero, rows below rank zero
    for i, c in enumerate(piv):
        col = A[:, c]
        assert col[i] == 1 and np.count_nonzero(col) == 1
    assert not A[len(piv) :].any()


def test_rref_mod_huge_entries_do_not_overflow():
    rng = np.random.default_rng(0)
    M = rng.integers(0, naive.P, size=(30, 30), dtype=np.int64)
    assert naive.rank_mod(M) == 30
    M[5] = (3 * M[2] + 7 * M[9]) % naive.P
    assert naive.rank_mod(M) == 29


@settings(max_examples=budget(60))
@given(gnp_graphs(0, 10, pinned="maybe"))
def test_modular_rank_matches_float_svd_rank(g):
    """The float cross-check: SVD rank (relative tolerance
    ``naive.FLOAT_RTOL``) at random reals equals the modular rank."""
    n, bonds, pinned = g
    assert naive.MatrixOracle(n, bonds, pinned).rank == naive.float_rank(n, bonds, pinned)


@settings(max_examples=budget(60))
@given(gnp_graphs(0, 8, pinned="maybe"))
def test_matrix_oracle_matches_laman_brute_force(g):
    """Laman's theorem (and the pinned ground as a contracted tight set):
    the rigidity matrix and brute-force (2, 3) sparsity agree."""
    n, bonds, pinned = g
    o = naive.MatrixOracle(n, bonds, pinned)
    s = naive.SparsityOracle(n, bonds, 2, 3, pinned)
    assert o.rank == s.rank
    assert o.dof == s.dof
    assert np.array_equal(o.independent, s.independent)
    assert np.array_equal(o.overconstrained(), s.overconstrained())
    assert naive.partition(o.region_labels(), o.overconstrained()) == naive.partition(
        s.region_labels(), s.overconstrained()
    )


@settings(max_examples=budget(40))
@given(henneberg_graphs(2, 10, max_extra=4, pinned="maybe"))
def test_coloop_test_matches_fundamental_circuits(g):
    """A bond is in some circuit iff it is in a fundamental circuit."""
    n, bonds, pinned = g
    o = naive.MatrixOracle(n, bonds, pinned)
    assert np.array_equal(o.overconstrained(), o.region_labels() >= 0)
    if pinned.size == 0:
        assert o.rank == 2 * n - 3


def test_oracle_known_cases():
    K4 = list(itertools.combinations(range(4), 2))
    o = naive.MatrixOracle(4, K4)
    assert (o.rank, o.n_floppy, int(o.overconstrained().sum())) == (5, 0, 6)
    assert o.clusters() == {frozenset(range(4))}
    C4 = [(0, 1), (1, 2), (2, 3), (3, 0)]
    o = naive.MatrixOracle(4, C4)
    assert (o.rank, o.n_floppy, len(o.clusters())) == (4, 1, 4)
    # bond between two pinned sites: a zero row, a loop
    o = naive.MatrixOracle(2, [(0, 1)], pinned=[0, 1])
    assert o.rank == 0 and o.overconstrained().tolist() == [True]
    assert o.region_labels().tolist() == [0]
    assert o.clusters() == {frozenset({0, 1})}


@pytest.mark.parametrize(
    "k, l, n, bonds, rank",
    [
        (1, 1, 4, [(0, 1), (1, 2), (2, 0), (2, 3)], 3),
        (1, 0, 4, [(0, 1), (1, 2), (2, 0), (2, 3)], 4),
        (2, 3, 4, list(itertools.combinations(range(4), 2)), 5),
        (2, 2, 4, list(itertools.combinations(range(4), 2)), 6),
        (2, 0, 3, [(0, 1), (1, 2), (0, 2), (0, 1)], 4),  # multigraph: parallel bond
        (2, 3, 2, [(0, 1), (0, 1)], 1),
    ],
)
def test_sparsity_oracle_known_ranks(k, l, n, bonds, rank):
    assert naive.SparsityOracle(n, bonds, k, l).rank == rank


def test_sparsity_oracle_pinned_ground_is_contracted():
    # a free site joined to 3 pinned sites in (2, 3): rank 2 (it is immobile)
    s = naive.SparsityOracle(4, [(3, 0), (3, 1), (3, 2)], 2, 3, pinned=[0, 1, 2])
    assert s.rank == 2 and s.dof == 0
    assert len(s.ground) == 2 * 3 - 3
    # (1, 1): pinned sites are one vertex, a bond between two of them a loop
    s = naive.SparsityOracle(3, [(0, 1), (1, 2)], 1, 1, pinned=[0, 1])
    assert s.rank == 1 and s.independent.tolist() == [False, True]
