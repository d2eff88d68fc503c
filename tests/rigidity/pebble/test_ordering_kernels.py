"""The locality sort, the scatter back to input order and the assembly of a
decomposition's per-bond results and cluster lists against oracles."""

import naive
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity.pebble._cluster_kernels import (
    bond_results_kernel,
    cluster_lists_kernel,
    region_labels_kernel,
    scatter_kernel,
)
from rigidity.pebble._ordering_kernels import bucket_order_kernel, checked_label_order_kernel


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
def test_scatter_is_the_inverse_permutation(m, seed):
    rng = np.random.default_rng(seed)
    perm = rng.permutation(m)
    bc = rng.integers(-1, 5, m).astype(np.int32)
    inv = np.empty(m, dtype=np.int64)
    inv[perm] = np.arange(m)
    got = scatter_kernel(perm, bc)
    assert got.dtype == bc.dtype and np.array_equal(got, bc[inv])


@st.composite
def union_find(draw):
    """A union-find forest over 2m elements (parents of lower id), flags."""
    m = draw(st.integers(1, 25))
    uf = np.arange(2 * m, dtype=np.int32)
    for x in range(1, 2 * m):
        if draw(st.booleans()):
            uf[x] = draw(st.integers(0, x - 1))
    flag = np.array(draw(st.lists(st.booleans(), min_size=2 * m, max_size=2 * m)), np.uint8)
    ind = np.array(draw(st.lists(st.booleans(), min_size=m, max_size=m)), dtype=bool)
    perm = draw(st.one_of(st.none(), st.permutations(range(m))))
    return m, uf, flag, ind, None if perm is None else np.array(perm, dtype=np.int32)


@settings(max_examples=200, deadline=None)
@given(union_find(), st.booleans())
def test_region_labels_match_oracle(case, in_place):
    m, uf, flag, _, _ = case
    expect = naive.region_labels(m, uf.copy(), flag.copy())
    got = region_labels_kernel(m, uf.copy(), flag.copy(), in_place)
    assert got[0] == expect[0]
    assert got[1].dtype == expect[1].dtype and np.array_equal(got[1], expect[1])


@settings(max_examples=200, deadline=None)
@given(union_find())
def test_bond_results_match_oracle(case):
    m, uf, flag, ind, perm = case
    nreg, region = naive.region_labels(m, uf, flag)
    expect = naive.bond_results(perm, ind, region)
    got = bond_results_kernel(perm, ind, region.copy(), nreg)
    assert got[0] == expect[0]
    for g, e in zip(got[1:], expect[1:]):
        assert g.dtype == e.dtype and np.array_equal(g, e)


@st.composite
def cluster_case(draw):
    """Clusters as site lists, bonds labelled by cluster in any order."""
    n = draw(st.integers(1, 8))
    ncl = draw(st.integers(0, 6))
    lists = [draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n, unique=True))
             for _ in range(ncl)]
    ptr = np.zeros(ncl + 1, dtype=np.int32)
    ptr[1:] = np.cumsum([len(x) for x in lists])
    sites = np.array([v for x in lists for v in x], dtype=np.int32)
    labels = list(range(ncl)) + draw(st.lists(st.integers(-1, max(ncl - 1, -1)), max_size=12))
    labels = draw(st.permutations(labels))
    return np.array(labels, dtype=np.int32), ncl, ptr, sites, n


@settings(max_examples=200, deadline=None)
@given(cluster_case())
def test_cluster_lists_match_oracle(case):
    bc, ncl, ptr, sites, n = case
    expect = naive.cluster_lists(bc, ptr, sites, n)
    got = cluster_lists_kernel(bc, ncl, ptr, sites, n)
    for g, e in zip(got, expect):
        assert g.dtype == e.dtype and np.array_equal(g, e)


@st.composite
def raw_bonds(draw):
    """Bond lists that may hold out-of-range ends, self-loops and copies: on a
    few sites, or on a few labels spread over many sites (more than the
    2048 coarse buckets of the two-level sort, so its second level sorts)."""
    m = draw(st.integers(1, 30))
    if draw(st.booleans()):
        n = draw(st.integers(1, 9))
        label = st.integers(-1, n)
    else:
        n = draw(st.integers(2049, 20000))
        pool = draw(st.lists(st.integers(-1, n), min_size=1, max_size=8))
        label = st.sampled_from(pool)
    b = draw(st.lists(st.tuples(label, label), min_size=m, max_size=m))
    return n, np.array(b, dtype=np.int64)


@settings(max_examples=300, deadline=None)
@given(raw_bonds())
def test_checked_label_order_matches_bond_check_and_argsort(case):
    n, b = case
    ok, order, out, same = checked_label_order_kernel(b, n)
    assert ok == (naive.bond_check(b, n)[0] == 0)
    if ok:
        expect = np.argsort(np.maximum(b[:, 0], b[:, 1]), kind="stable")
        assert np.array_equal(order, expect)
        assert np.array_equal(out, b[expect])
        assert same == bool(np.array_equal(expect, np.arange(b.shape[0])))
