"""The locality sort and the scatter back to input order against numpy oracles."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity.pebble._cluster_kernels import to_input_order_kernel
from rigidity.pebble._ordering_kernels import bucket_order_kernel


@st.composite
def ranked_bonds(draw):
    n = draw(st.integers(2, 9))
    m = draw(st.integers(1, 30))
    b = np.array(draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)),
                               min_size=m, max_size=m)), dtype=np.int64)
    rank = np.array(draw(st.permutations(range(n))), dtype=np.int64)
    return rank, b


@settings(max_examples=200, deadline=None)
@given(ranked_bonds(), st.booleans())
def test_bucket_order_matches_stable_argsort(case, identity):
    rank, b = case
    r = np.arange(rank.size) if identity else rank
    order, out, same = bucket_order_kernel(rank, b, identity)
    expect = np.argsort(np.maximum(r[b[:, 0]], r[b[:, 1]]), kind="stable")
    assert np.array_equal(order, expect)
    assert np.array_equal(out, b[expect])
    assert same == bool(np.array_equal(expect, np.arange(b.shape[0])))


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 40), st.integers(0, 2**32 - 1))
def test_to_input_order_is_the_inverse_permutation(m, seed):
    rng = np.random.default_rng(seed)
    perm = rng.permutation(m)
    ind, over = rng.random(m) < 0.5, rng.random(m) < 0.5
    bc, rg = rng.integers(-1, 5, m).astype(np.int32), rng.integers(-1, 5, m).astype(np.int32)
    got = to_input_order_kernel(perm, ind, bc, over, rg)
    inv = np.empty(m, dtype=np.int64)
    inv[perm] = np.arange(m)
    for g, a in zip(got, (ind, bc, over, rg)):
        assert np.array_equal(g, a[inv])
