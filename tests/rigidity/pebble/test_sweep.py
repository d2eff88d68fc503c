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
from rigidity.testing.strategies import budget, gnp_graphs, henneberg_graphs, networks

FIELDS = ("dof", "n_redundant", "n_clusters", "largest_cluster_sites", "largest_cluster_bonds",
          "n_overconstrained", "spanning")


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


def test_network_input_and_result():
    net = triangular_lattice(6, 1.0, periodic=True)
    r = percolation_sweep(net, [0, net.n_bonds])
    assert r.dof.tolist() == [2 * net.n_sites, 3]
    assert r.spanning is None
    assert "SweepResult(n_sites=36" in repr(r)
    with pytest.raises(ValueError):
        r.dof[0] = 1


@pytest.mark.parametrize("at, match", [([3, 1], "sorted"), ([-1], "0..3"), ([4], "0..3"),
                                       ([[1]], "1-D"), ([0.5], "integer")])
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
