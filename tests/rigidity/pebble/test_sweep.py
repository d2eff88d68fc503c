"""percolation_sweep against decompose of every prefix and the naive oracle."""

from __future__ import annotations

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity import (
    InvalidNetworkError,
    InvalidNetworkTypeError,
    Network,
    decompose,
    percolation_sweep,
    triangular_lattice,
    triangular_lattice_bonds,
)
from rigidity.pebble.torus import bond_windings, decompose_torus
from rigidity.testing.strategies import budget, gnp_graphs, henneberg_graphs, networks

FIELDS = (
    "dof",
    "n_redundant",
    "n_clusters",
    "largest_cluster_sites",
    "largest_cluster_bonds",
    "n_overconstrained",
    "spanning",
)


def by_decompose(n, bonds, at, bottom, top):
    """The sweep's rows from one decompose per prefix (bonds in the given order)."""
    rows = {f: [] for f in FIELDS}
    bottom, top = set(np.asarray(bottom).tolist()), set(np.asarray(top).tolist())
    for k in np.asarray(at).tolist():
        d = decompose((n, bonds[:k]), order="given")
        sets = [set(d.cluster_of(c).tolist()) for c in range(d.n_clusters)]
        rows["dof"].append(d.dof)
        rows["n_redundant"].append(d.n_redundant)
        rows["n_clusters"].append(d.n_clusters)
        rows["largest_cluster_sites"].append(int(d.cluster_n_sites.max()) if sets else 0)
        rows["largest_cluster_bonds"].append(int(d.cluster_n_bonds.max()) if sets else 0)
        rows["n_overconstrained"].append(int(d.overconstrained.sum()))
        rows["spanning"].append(any(s & bottom and s & top for s in sets))
    return rows


def as_rows(r):
    return {f: getattr(r, f).tolist() for f in FIELDS}


@st.composite
def sweeps(draw, graphs):
    """A graph with its bonds shuffled, checkpoints and two site sets."""
    n, bonds, _ = draw(graphs)
    m = bonds.shape[0]
    perm = draw(st.permutations(range(m))) if m else []
    bonds = bonds[np.asarray(perm, dtype=np.int64)] if m else bonds
    at = sorted(draw(st.lists(st.integers(0, m), max_size=8)))
    sites = st.lists(st.integers(0, max(n - 1, 0)), max_size=3) if n else st.just([])
    return n, bonds, at, draw(sites), draw(sites)


@settings(max_examples=budget(300))
@given(sweeps(networks(max_sites=14, pinned="never", max_pinned=0)))
def test_sweep_equals_decompose_of_prefixes(case):
    n, bonds, at, bottom, top = case
    r = percolation_sweep((n, bonds), at, spanning=(bottom, top))
    assert as_rows(r) == by_decompose(n, bonds, at, bottom, top)
    assert r.at.tolist() == at and len(r) == len(at)


@settings(max_examples=budget(60))
@given(sweeps(st.one_of(gnp_graphs(0, 8), henneberg_graphs(2, 8, 4))))
def test_sweep_equals_naive_oracle(case):
    n, bonds, at, bottom, top = case
    r = percolation_sweep((n, bonds), at, spanning=(bottom, top))
    assert as_rows(r) == naive.sweep(n, bonds, at, bottom, top)


@pytest.mark.parametrize("L, seed", [(12, 0), (16, 1), (20, 2)])
def test_open_lattice_every_prefix(L, seed):
    """Every prefix of a shuffled open lattice, spanning bottom to top row."""
    bonds = triangular_lattice_bonds(L, periodic=False)
    bonds = bonds[np.random.default_rng(seed).permutation(len(bonds))]
    at = np.arange(0, len(bonds) + 1, 7)
    bottom, top = np.arange(L), np.arange(L * L - L, L * L)
    r = percolation_sweep((L * L, bonds), at, spanning=(bottom, top))
    assert as_rows(r) == by_decompose(L * L, bonds, at, bottom, top)
    assert r.spanning[-1] and not r.spanning[0]


@pytest.mark.parametrize("reset", [1, 5, 40])
def test_search_stamp_reset(monkeypatch, reset):
    """The int32 search stamps are cleared when the counter reaches
    ``STAMP_RESET``: with a tiny threshold (a reset before almost every bond)
    the rows are still those of decompose."""
    from rigidity.pebble import _game_kernels as K

    L = 12
    bonds = triangular_lattice_bonds(L, periodic=False)
    bonds = bonds[np.random.default_rng(3).permutation(len(bonds))]
    at = np.arange(0, len(bonds) + 1, 11)
    bottom, top = np.arange(L), np.arange(L * L - L, L * L)
    monkeypatch.setattr(K, "STAMP_RESET", reset)
    r = percolation_sweep((L * L, bonds), at, spanning=(bottom, top))
    assert as_rows(r) == by_decompose(L * L, bonds, at, bottom, top)


def test_network_input_and_result():
    net = triangular_lattice(6, 1.0, periodic=True)
    r = percolation_sweep(net, [0, net.n_bonds])
    assert r.dof.tolist() == [2 * net.n_sites, 3]
    assert r.spanning is None
    assert "SweepResult(n_sites=36" in repr(r)
    with pytest.raises(ValueError):
        r.dof[0] = 1


@pytest.mark.parametrize(
    "at, match",
    [([3, 1], "sorted"), ([-1], "0..3"), ([4], "0..3"), ([[1]], "1-D"), ([0.5], "integer")],
)
def test_bad_checkpoints(at, match):
    with pytest.raises(InvalidNetworkError, match=match):
        percolation_sweep((3, [(0, 1), (1, 2), (2, 0)]), at)


def test_bad_inputs():
    tri = (3, [(0, 1), (1, 2), (2, 0)])
    with pytest.raises(InvalidNetworkTypeError):
        percolation_sweep([(0, 1)], [1])
    with pytest.raises(InvalidNetworkError, match="duplicate"):
        percolation_sweep((3, [(0, 1), (1, 0)]), [1])
    with pytest.raises(InvalidNetworkError, match="out of range"):
        percolation_sweep(tri, [1], spanning=([0], [5]))
    with pytest.raises(InvalidNetworkError, match="pair"):
        percolation_sweep(tri, [1], spanning=[0, 1, 2])
    net = Network(np.random.default_rng(0).random((3, 2)), [(0, 1), (1, 2)], pinned=[0])
    with pytest.raises(InvalidNetworkError, match="pinned"):
        percolation_sweep(net, [1])


# ---------------------------------------------------------------- wrapping
@st.composite
def periodic_sweeps(draw, max_sites=7):
    """A small periodic network (sites on a 16 x 16 grid of a small box, so
    that windings of +-1 are common; dense, so that clusters can wrap), its
    bonds in a drawn order, and checkpoints."""
    n = draw(st.integers(1, max_sites))
    pts = draw(
        st.lists(
            st.tuples(st.integers(0, 15), st.integers(0, 15)), min_size=n, max_size=n, unique=True
        )
    )
    lx = draw(st.sampled_from([1.0, 1.5]))
    box = draw(st.sampled_from([(lx, lx), (lx, None), (lx, 0.5 * lx)]))
    ly = box[1] if box[1] is not None else lx
    pos = np.array(pts, dtype=float) / 16.0 * np.array([lx, ly])
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    pct = draw(st.integers(40, 100))
    keep = draw(st.lists(st.integers(0, 99), min_size=len(pairs), max_size=len(pairs)))
    bonds = [pq for pq, k in zip(pairs, keep, strict=True) if k < pct]
    if bonds:
        bonds = [bonds[i] for i in draw(st.permutations(range(len(bonds))))]
    net = Network(pos, np.array(bonds, dtype=np.int64).reshape(-1, 2), box=box)
    at = sorted(draw(st.lists(st.integers(0, net.n_bonds), max_size=4)) + [0, net.n_bonds])
    return net, at


def torus_wraps(net, at):
    """wraps_x, wraps_y from one decompose_torus per prefix."""
    wx, wy = [], []
    for k in at:
        d = decompose_torus(Network(net.positions, net.bonds[:k], box=net.box))
        wx.append(bool(d.wraps_x.any()))
        wy.append(bool(d.wraps_y.any()))
    return wx, wy


@settings(max_examples=budget(40), deadline=None)
@given(periodic_sweeps())
def test_wrapping_equals_naive_oracle(case):
    net, at = case
    r = percolation_sweep(net, at, wrapping=True)
    wx, wy = naive.sweep_wraps(net.n_sites, net.bonds, bond_windings(net), at)
    assert (r.wraps_x.tolist(), r.wraps_y.tolist()) == (wx, wy)
    assert r.wraps.tolist() == [x or y for x, y in zip(wx, wy, strict=True)]


@pytest.mark.parametrize("L, seed", [(6, 0), (8, 1), (8, 2)])
def test_wrapping_every_prefix_of_a_torus_lattice(L, seed):
    """Every prefix of a shuffled periodic lattice against decompose_torus."""
    net = triangular_lattice(L, 1.0, periodic=True)
    perm = np.random.default_rng(seed).permutation(net.n_bonds)
    net = Network(net.positions, net.bonds[perm], box=net.box)
    at = np.arange(net.n_bonds + 1)
    r = percolation_sweep(net, at, wrapping=True)
    assert (r.wraps_x.tolist(), r.wraps_y.tolist()) == torus_wraps(net, at.tolist())
    assert not r.wraps[0] and r.wraps[-1]
    assert r.n_torus_counts <= 2 * int(np.ceil(np.log2(len(at) + 1)))
    # the other rows do not depend on wrapping
    plain = percolation_sweep(net, at)
    assert all(np.array_equal(getattr(plain, f), getattr(r, f)) for f in FIELDS[:-1])
    assert plain.wraps is None and plain.n_torus_counts == 0


def test_wrapping_needs_a_periodic_network():
    with pytest.raises(InvalidNetworkError, match="periodic"):
        percolation_sweep((3, [(0, 1), (1, 2), (2, 0)]), [3], wrapping=True)
    net = triangular_lattice(4, 1.0, periodic=False)
    with pytest.raises(InvalidNetworkError, match="periodic"):
        percolation_sweep(net, [3], wrapping=True)
