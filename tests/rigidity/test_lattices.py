"""The built-in bond-diluted triangular lattice."""

from __future__ import annotations

import naive
import numpy as np
import pytest

from rigidity import decompose, triangular_lattice, triangular_lattice_bonds
from rigidity.exceptions import InvalidNetworkError


@pytest.mark.parametrize("L", [4, 6, 8])
def test_periodic_bonds(L):
    b = triangular_lattice_bonds(L)
    assert b.shape == (3 * L * L, 2) and b.dtype == np.int64
    # every site has 6 neighbours, no self-loop, no duplicate
    assert np.array_equal(np.bincount(b.ravel(), minlength=L * L), np.full(L * L, 6))
    assert not np.any(b[:, 0] == b[:, 1])
    keys = {frozenset(e) for e in b.tolist()}
    assert len(keys) == b.shape[0]
    # sorted lexicographically
    assert np.array_equal(b[np.lexsort((b[:, 1], b[:, 0]))], b)


@pytest.mark.parametrize("L", [1, 2, 3, 5])
def test_open_bonds(L):
    b = triangular_lattice_bonds(L, periodic=False)
    assert b.shape == ((L - 1) * L + (L - 1) * (2 * L - 1), 2)
    assert len({frozenset(e) for e in b.tolist()}) == b.shape[0]
    assert b.size == 0 or (b.min() >= 0 and b.max() < L * L)


def test_open_lattice_examples():
    assert triangular_lattice_bonds(3, periodic=False).shape == (16, 2)
    assert triangular_lattice_bonds(2, periodic=False).tolist() == [
        [0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]


@pytest.mark.parametrize("periodic, L", [(True, 4), (True, 6), (False, 2), (False, 5)])
def test_all_bonds_have_unit_length(periodic, L):
    net = triangular_lattice(L, periodic=periodic)
    np.testing.assert_allclose(net.bond_lengths(), 1.0, atol=1e-12)
    assert net.n_sites == L * L
    assert (net.box is not None) == periodic
    if periodic:
        np.testing.assert_allclose(net.box, [L, L * np.sqrt(3) / 2])
        assert net.wraps().sum() > 0


def test_dilution_is_reproducible_and_in_range():
    a = triangular_lattice(8, p=0.6, seed=3)
    b = triangular_lattice(8, p=0.6, seed=3)
    c = triangular_lattice(8, p=0.6, seed=4)
    assert np.array_equal(a.bonds, b.bonds)
    assert not np.array_equal(a.bonds, c.bonds)
    full = {tuple(e) for e in triangular_lattice_bonds(8).tolist()}
    assert {tuple(e) for e in a.bonds.tolist()} <= full
    assert 0.4 < a.n_bonds / len(full) < 0.8
    assert triangular_lattice(4, p=0.0).n_bonds == 0
    assert triangular_lattice(4, p=1.0).n_bonds == 48
    rng = np.random.default_rng(1)
    assert triangular_lattice(4, p=0.5, seed=rng).n_bonds <= 48


def test_full_lattices_are_rigid():
    # periodic L = 4 as a finite framework: rank 2N - 3, many redundant bonds
    d = decompose(triangular_lattice(4))
    assert (d.rank, d.n_floppy, d.n_redundant, d.n_clusters) == (29, 0, 19, 1)
    assert d.overconstrained.all() and d.n_regions == 1
    # open L = 3: 9 sites, 16 bonds, one redundant
    d = decompose(triangular_lattice(3, periodic=False))
    assert (d.rank, d.n_floppy, d.n_redundant, d.n_clusters) == (15, 0, 1, 1)
    o = naive.MatrixOracle(9, triangular_lattice_bonds(3, periodic=False))
    assert np.array_equal(d.overconstrained, o.overconstrained())


def test_maxwell_counting_far_from_threshold():
    """Below p = 1/2 almost every bond is independent; F = 2N - rank."""
    net = triangular_lattice(32, p=0.3, seed=0)
    d = decompose(net)
    assert d.dof == 2 * net.n_sites - d.rank
    assert d.n_redundant < 0.05 * net.n_bonds


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(L=3), "even L >= 4"),
        (dict(L=2), "even L >= 4"),
        (dict(L=0, periodic=False), "positive integer"),
        (dict(L=2.0, periodic=False), "positive integer"),
        (dict(L=True, periodic=False), "positive integer"),
    ],
)
def test_bad_L(kwargs, match):
    with pytest.raises(InvalidNetworkError, match=match):
        triangular_lattice_bonds(**kwargs)
    with pytest.raises(InvalidNetworkError, match=match):
        triangular_lattice(**kwargs)


@pytest.mark.parametrize("p", [-0.1, 1.5])
def test_bad_p(p):
    with pytest.raises(InvalidNetworkError, match=r"p must be in \[0, 1\]"):
        triangular_lattice(4, p=p)
