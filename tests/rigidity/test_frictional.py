"""Frictional disk packings: rigidity.FrictionalNetwork, decompose_frictional,
plain_33_count, against the oracles of the frictional section of naive.py
(SVD of the unit-vector frictional matrix with a checked gap; the count rule
of issue 16 by brute force)."""

from __future__ import annotations

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity import (
    FrictionalNetwork,
    InvalidNetworkError,
    InvalidNetworkTypeError,
    decompose,
    decompose_frictional,
    plain_33_count,
)
from rigidity.testing.strategies import budget

H = np.sqrt(3.0)
TRIANGLE = ([[0.0, 0.0], [2.0, 0.0], [1.0, H]], [1.0, 1.0, 1.0], [[0, 1], [1, 2], [2, 0]])


def soddy_k4():
    """Three unit disks in mutual contact and the inner Soddy disk (K4)."""
    pos, rad, _ = TRIANGLE
    centre = np.mean(pos, axis=0)
    r_in = 2.0 / H - 1.0
    pos = np.vstack([pos, centre])
    rad = np.array(rad + [r_in])
    return pos, rad, naive.touching_contacts(pos, rad)


def ring(m, seed=0, anchored=True):
    pos, rad, pin = naive.build_ring(m, seed, anchored=anchored)
    c = naive.touching_contacts(pos, rad)
    in_ring = (c[:, 0] < m) & (c[:, 1] < m)
    return pos, rad, c, ~in_ring, pin


def packing(kind, seed, n, p_slide, three):
    if kind == "free":
        pos, rad, pin = naive.build_growth(n, seed, three=three)
    elif kind == "pinned-floor":
        pos, rad, pin = naive.build_growth(n, seed, floor=4, three=three)
    elif kind == "free-floor":
        pos, rad, pin = naive.build_growth(n, seed, floor=4, pin_floor=False, three=three)
    else:  # a ring (parity from n) with disks grown on it
        m = 3 + n % 6
        pos, rad, pin = naive.build_ring(m, seed)
        c = naive.touching_contacts(pos, rad)
        sl = ~((c[:, 0] < m) & (c[:, 1] < m))
        return pos, rad, c, sl, pin
    c = naive.touching_contacts(pos, rad)
    return pos, rad, c, naive.random_sliding(c, seed, p_slide), pin


packings = st.builds(
    packing,
    st.sampled_from(["free", "pinned-floor", "free-floor", "ring"]),
    st.integers(0, 10**6),
    st.integers(3, 18),
    st.sampled_from([0.0, 0.2, 0.5, 0.8, 1.0]),
    st.sampled_from([0.0, 0.3, 0.7]),
)


def check_against_svd(pos, rad, c, sl, pin):
    fn = FrictionalNetwork(pos, rad, c, sliding=sl, pinned=pin)
    d = decompose_frictional(fn)
    rank, *_ = naive.fr_svd(pos, rad, c, sl, pin)
    assert d.rank == rank
    n_free = len(rad) - len(pin)
    assert d.dof == 3 * n_free - rank
    assert d.n_redundant == fn.n_constraints - rank
    assert int(d.normal_independent.sum() + d.tangent_independent.sum()) == rank
    assert not d.tangent_independent[fn.sliding].any()
    assert naive.partition(d.disk_cluster) == naive.fr_clusters(pos, rad, c, sl, pin)
    assert (d.overconstrained == naive.fr_overconstrained(pos, rad, c, sl, pin)).all()
    return fn, d


# ------------------------------------------------------------- properties
@settings(max_examples=budget(40))
@given(packings)
def test_matches_svd_oracle(pk):
    """Rank, dof, rigid clusters and overconstrained contacts equal those of
    the SVD of the unit-vector frictional matrix, on touching packings."""
    check_against_svd(*pk)


@settings(max_examples=budget(25))
@given(packings, st.integers(0, 2**31))
def test_relabelling_and_seed_do_not_change_answers(pk, seed):
    pos, rad, c, sl, pin = pk
    rng = np.random.default_rng(seed)
    perm = rng.permutation(len(rad))  # new index of old disk
    cperm = rng.permutation(len(c))
    c2 = perm[c][cperm][:, ::-1]
    pos2 = np.empty_like(pos)
    pos2[perm] = pos
    rad2 = np.empty_like(rad)
    rad2[perm] = rad
    d1 = decompose_frictional(FrictionalNetwork(pos, rad, c, sliding=sl, pinned=pin))
    d2 = decompose_frictional(FrictionalNetwork(pos2, rad2, c2, sliding=sl[cperm],
                                                pinned=perm[pin]), seed=seed)
    assert (d1.rank, d1.dof, d1.n_redundant) == (d2.rank, d2.dof, d2.n_redundant)
    assert naive.partition(d1.disk_cluster[np.argsort(perm)]) == naive.partition(d2.disk_cluster)
    assert (d1.overconstrained[cperm] == d2.overconstrained).all()


@settings(max_examples=budget(30))
@given(packings, st.integers(1, 8))
def test_dissection_order_is_a_permutation(pk, leaf):
    """The nested-dissection order is a permutation of the disks, however
    deep the recursion (parts cut down to ``leaf`` disks)."""
    from rigidity.frictional._linalg import dissection_order

    pos, rad, c, sl, pin = pk
    fn = FrictionalNetwork(pos, rad, c, sliding=sl, pinned=pin)
    order = dissection_order(fn, leaf)
    assert sorted(order.tolist()) == list(range(len(rad)))


@settings(max_examples=budget(30))
@given(packings)
def test_matches_svd_oracle_with_a_deep_dissection(pk):
    """The rank and the self-stresses come from an elimination in
    nested-dissection order; cut down to parts of 2 disks (the default leaf
    of 64 leaves the small packings of the other tests uncut), the answers
    still equal the SVD's."""
    from rigidity.frictional import _linalg

    saved = _linalg.ND_LEAF
    _linalg.ND_LEAF = 2
    try:
        check_against_svd(*pk)
    finally:
        _linalg.ND_LEAF = saved


@settings(max_examples=budget(20))
@given(packings, st.floats(3.0, 9.0))
def test_periodic_image_equals_unwrapped(pk, shift):
    """Moving disks by a box length across a periodic side changes nothing."""
    pos, rad, c, sl, pin = pk
    L = float(np.ptp(pos[:, 0]) + 2 * rad.max() + shift)
    moved = pos.copy()
    half = pos[:, 0] > np.median(pos[:, 0])
    moved[half, 0] -= L
    d1 = decompose_frictional(FrictionalNetwork(pos, rad, c, sliding=sl, pinned=pin))
    d2 = decompose_frictional(FrictionalNetwork(moved, rad, c, sliding=sl, pinned=pin,
                                                box=[L, None]))
    assert (d1.rank, d1.dof) == (d2.rank, d2.dof)
    assert naive.partition(d1.disk_cluster) == naive.partition(d2.disk_cluster)
    assert (d1.overconstrained == d2.overconstrained).all()


@settings(max_examples=budget(25))
@given(st.integers(0, 10**6), st.integers(3, 6), st.sampled_from([0.0, 0.3, 0.6, 1.0]),
       st.sampled_from([0, 3]))
def test_count_rule_of_issue_16_matches_svd(seed, n, p_slide, floor):
    """The lead of issue 16 (|F[X]| <= 3|X| - 3 - beta_F(X)), by brute force,
    with pinned floors through the contracted ground of naive.fr_count_rank:
    a verification of the rule (not a proof), and of the SVD oracle."""
    pos, rad, pin = naive.build_growth(n, seed, floor=floor, three=0.4)
    c = naive.touching_contacts(pos, rad)
    sl = naive.random_sliding(c, seed, p_slide)
    rank, *_ = naive.fr_svd(pos, rad, c, sl, pin)
    assert naive.fr_count_rank(len(rad), c, sl, pin) == rank


@settings(max_examples=budget(25))
@given(st.integers(0, 10**6), st.integers(3, 6), st.sampled_from([0.0, 0.5, 1.0]))
def test_plain_33_count_is_the_multigraph_count(seed, n, p_slide):
    """plain_33_count implements the (3, 3) multigraph count it documents,
    which is never below the true rank."""
    pos, rad, pin = naive.build_growth(n, seed, floor=3, three=0.4)
    c = naive.touching_contacts(pos, rad)
    sl = naive.random_sliding(c, seed, p_slide)
    fn = FrictionalNetwork(pos, rad, c, sliding=sl, pinned=pin)
    r33 = plain_33_count(fn)["rank"]
    assert r33 == naive.fr_plain33_rank(len(rad), c, sl, pin)
    assert r33 >= decompose_frictional(fn).rank


# ------------------------------------------------------ the two mechanisms
def test_four_mutually_touching_sliding_disks():
    """K4 of sliding contacts: rank 5 (4 free rotations, 1 redundant
    contact); the (3, 3) count says rank 6 with no redundancy."""
    pos, rad, c = soddy_k4()
    sl = np.ones(len(c), bool)
    fn, d = check_against_svd(pos, rad, c, sl, [])
    assert (d.rank, d.n_redundant, d.n_floppy) == (5, 1, 4)
    assert d.overconstrained.all() and d.n_clusters == 4
    assert plain_33_count(fn)["rank"] == 6


@pytest.mark.parametrize("m", range(3, 10))
def test_gear_rings_parity(m):
    """A ring of sticking contacts with held centres: one gear mode for an
    even ring, rigid for an odd one; (3, 3) sees no difference."""
    pos, rad, c, sl, pin = ring(m, seed=m)
    fn, d = check_against_svd(pos, rad, c, sl, pin)
    assert d.n_floppy == (1 if m % 2 == 0 else 0)
    if m % 2 == 0:  # each ring disk rotates on its own (the gear mode)
        assert d.n_clusters == m + 1
    else:  # the whole packing is one body with the ground
        assert d.n_clusters == 1
    assert plain_33_count(fn)["dof"] == 0


def test_decompose_dispatches():
    pos, rad, c = TRIANGLE
    fn = FrictionalNetwork(pos, rad, c, sliding=[True, False, True])
    a, b = decompose(fn), decompose_frictional(fn)
    assert repr(a) == repr(b) and (a.disk_cluster == b.disk_cluster).all()


def test_empty_and_single():
    d = decompose_frictional(FrictionalNetwork(np.zeros((0, 2)), [], np.zeros((0, 2), int)))
    assert (d.rank, d.dof, d.n_trivial, d.n_clusters) == (0, 0, 0, 0)
    d = decompose_frictional(FrictionalNetwork([[0, 0]], [1.0], np.zeros((0, 2), int)))
    assert (d.rank, d.dof, d.n_trivial, d.n_floppy, d.n_clusters) == (0, 3, 3, 0, 1)
    pos, rad, c = TRIANGLE
    d = decompose_frictional(FrictionalNetwork(pos, rad, c, pinned=[0, 1, 2]))
    assert (d.rank, d.dof, d.n_redundant, d.n_clusters) == (0, 0, 6, 1)


# -------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"positions": [[0, 0], [2, np.nan]]}, "finite"),
        ({"positions": [[0, 0, 0], [2, 0, 0]]}, "shape"),
        ({"radii": [1.0]}, "radii must have shape"),
        ({"radii": [1.0, -1.0]}, "radii"),
        ({"contacts": [[0, 2]]}, "out of range"),
        ({"contacts": [[0, 0]]}, "self-loop"),
        ({"contacts": [[0, 1], [1, 0]], "sliding": [True, True]}, "duplicate"),
        ({"positions": [[0, 0], [2.1, 0]]}, "does not touch"),
        ({"positions": [[0, 0], [1.5, 0]]}, "does not touch"),
        ({"sliding": [True, False]}, "sliding must have shape"),
        ({"pinned": [5]}, "out of range"),
        ({"box": [-1.0, None]}, "positive"),
    ],
)
def test_invalid_input_raises(kwargs, match):
    args = {"positions": [[0, 0], [2, 0]], "radii": [1.0, 1.0], "contacts": [[0, 1]]}
    args.update(kwargs)
    with pytest.raises(InvalidNetworkError, match=match):
        FrictionalNetwork(**args)


def test_invalid_types_raise():
    with pytest.raises(InvalidNetworkTypeError, match="sliding"):
        FrictionalNetwork([[0, 0], [2, 0]], [1, 1], [[0, 1]], sliding=[1])
    with pytest.raises(InvalidNetworkTypeError, match="FrictionalNetwork"):
        decompose_frictional((2, [[0, 1]]))
    with pytest.raises(InvalidNetworkTypeError, match="FrictionalNetwork"):
        plain_33_count(None)


def test_touch_tolerance_is_stated_and_used():
    pos = [[0, 0], [2 + 1e-7, 0]]
    FrictionalNetwork(pos, [1, 1], [[0, 1]])  # within 1e-6 * (r_i + r_j)
    with pytest.raises(InvalidNetworkError, match="touch_rtol"):
        FrictionalNetwork(pos, [1, 1], [[0, 1]], touch_rtol=1e-8)


def test_arrays_are_read_only():
    pos, rad, c = TRIANGLE
    fn = FrictionalNetwork(pos, rad, c)
    d = decompose_frictional(fn)
    for a in (fn.positions, fn.radii, fn.contacts, fn.sliding, d.disk_cluster,
              d.overconstrained, d.normal_independent):
        with pytest.raises(ValueError):
            a[0] = a[0]


def test_exact_on_exactly_representable_special_geometry():
    """Centres given exactly in floats are taken exactly, special or not:
    a free disk between two pinned ones on a straight line, sliding
    contacts, keeps its transverse first-order motion (rank 1, not the
    generic 2)."""
    pos, rad = [[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], [1.0, 1.0, 1.0]
    c, sl, pin = [[0, 1], [1, 2]], np.array([True, True]), [0, 2]
    _, d = check_against_svd(pos, rad, c, sl, pin)
    assert (d.rank, d.dof, d.n_redundant) == (1, 2, 1)
    assert d.overconstrained.all()


# ---------------------------------------------------------------- kernels
@settings(max_examples=budget(40))
@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False), min_size=1,
                max_size=20) | st.lists(st.floats(-1e-30, 1e-30), min_size=1, max_size=5))
def test_dyadic_residues_kernel_matches_fractions(values):
    from rigidity.frictional._linalg import residues as _residues

    got = _residues(np.array(values), naive.P)
    assert got.tolist() == [naive.fr_residue(v) for v in values]


@settings(max_examples=budget(30))
@given(packings)
def test_assembly_and_elimination_kernels_match_dense_mod_p(pk):
    """Kernel matrix (as dense) = the Fraction-built polynomial matrix; the
    echelon kernel's independence flags = greedy prefix ranks; kernel
    vectors are null vectors."""
    from rigidity.frictional import _kernels as K
    from rigidity.frictional._linalg import system as _system

    pos, rad, c, sl, pin = pk
    if len(rad) > 14:
        pos, rad, pin = pos[:14], rad[:14], pin[pin < 14]
        c = c[(c < 14).all(axis=1)]
        sl = naive.random_sliding(c, 1, 0.4)
    fn = FrictionalNetwork(pos, rad, c, sliding=sl, pinned=pin)
    p = naive.P
    ptr, cols, vals, owner, ncols, colbase, _, _ = _system(fn, p)
    dense = np.zeros((ptr.size - 1, ncols), dtype=np.int64)
    for r in range(ptr.size - 1):
        for q in range(ptr[r], ptr[r + 1]):
            dense[r, cols[q]] = (dense[r, cols[q]] + vals[q]) % p
    ref = naive.fr_poly_matrix_mod(pos, rad, c, sl, pin)
    # the kernel orders rows by contact and columns by disk differently
    ref_rows = []
    for e in range(len(c)):
        ref_rows += [e] if sl[e] else [e, e]
    ref_rows = np.array(ref_rows, dtype=np.int64)
    row_map = np.concatenate([np.flatnonzero(ref_rows == e) for e in owner[
        np.r_[True, owner[1:] != owner[:-1]]]])
    free = np.setdiff1d(np.arange(len(rad)), pin)
    col_map = np.concatenate([[colbase[v], colbase[v] + 1, colbase[v] + 2] for v in free]
                             ).astype(np.int64) if free.size else np.zeros(0, np.int64)
    assert (dense[:, col_map] == ref[row_map]).all()
    indep, ls, ll, pc, pv, _ = K.echelon_kernel(ptr, cols, vals, ncols, p)
    assert (indep == naive.fr_greedy_independent(dense)).all()
    x = K.kernel_vector_kernel(ls, ll, pc, pv, np.arange(ncols, dtype=np.int64) * 7919 % p, p)
    prod = dense.astype(object) @ x.astype(object)  # Python ints: no overflow
    assert all(int(v) % p == 0 for v in prod)


@settings(max_examples=budget(10))
@given(packings, st.integers(1, 3))
def test_number_of_primes_does_not_change_answers(pk, n_primes):
    pos, rad, c, sl, pin = pk
    fn = FrictionalNetwork(pos, rad, c, sliding=sl, pinned=pin)
    a, b = decompose_frictional(fn), decompose_frictional(fn, n_primes=n_primes, seed=5)
    assert (a.rank, a.dof) == (b.rank, b.dof)
    assert naive.partition(a.disk_cluster) == naive.partition(b.disk_cluster)
    assert (a.overconstrained == b.overconstrained).all()
    with pytest.raises(InvalidNetworkError, match="n_primes"):
        decompose_frictional(fn, n_primes=0)


def test_decompose_rejects_options_for_frictional():
    pos, rad, c = TRIANGLE
    with pytest.raises(InvalidNetworkError, match="decompose_frictional"):
        decompose(FrictionalNetwork(pos, rad, c), k=3, l=3)
