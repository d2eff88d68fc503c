"""Fixed-torus counts (``decompose(net, torus=True)``) against the periodic
rigidity-matrix oracle of ``naive.py`` (:class:`naive.TorusOracle`)."""

from __future__ import annotations

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity import InvalidNetworkError, Network, decompose, triangular_lattice
from rigidity.exceptions import InvalidNetworkTypeError
from rigidity.lattices import triangular_lattice_bonds
from rigidity.pebble.torus import TorusDecomposition, bond_windings, decompose_torus
from rigidity.testing.strategies import budget


# ------------------------------------------------------------ strategies
@st.composite
def periodic_networks(draw, max_sites=8, pinned="maybe"):
    """Sites at distinct points of a 16 x 16 grid in a box (periodic along
    both axes or x only; small boxes give windings of +-1 often), random
    bonds, optional pinned sites, bonds in a drawn order."""
    n = draw(st.integers(1, max_sites))
    pts = draw(st.lists(st.tuples(st.integers(0, 15), st.integers(0, 15)), min_size=n,
                        max_size=n, unique=True))
    lx = draw(st.sampled_from([1.0, 2.0, 3.0]))
    box = draw(st.sampled_from([(lx, lx), (lx, None), (lx, 0.5 * lx)]))
    ly = box[1] if box[1] is not None else lx
    pos = np.array(pts, dtype=float) / 16.0 * np.array([lx, ly])
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    keep = draw(st.lists(st.booleans(), min_size=len(pairs), max_size=len(pairs)))
    bonds = [pq for pq, k in zip(pairs, keep, strict=True) if k]
    if bonds:
        order = draw(st.permutations(range(len(bonds))))
        bonds = [bonds[i][::-1] if i % 3 == 0 else bonds[i] for i in order]
    pin = None
    if pinned == "always" or (pinned == "maybe" and draw(st.booleans())):
        pin = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=min(n, 4),
                            unique=True))
    return Network(pos, np.array(bonds, dtype=np.int64).reshape(-1, 2), pinned=pin, box=box)


@st.composite
def diluted_periodic_lattices(draw, pinned="maybe"):
    """The periodic L = 4 or 6 triangular lattice, bonds kept with a drawn
    probability, in a drawn order, optionally with pinned sites."""
    L = draw(st.sampled_from([4, 4, 6]))
    net = triangular_lattice(L)
    pct = draw(st.integers(30, 100))
    keep = np.array(draw(st.lists(st.integers(0, 99), min_size=net.n_bonds,
                                  max_size=net.n_bonds))) < pct
    bonds = net.bonds[keep]
    if bonds.shape[0] > 1:
        perm = np.array(draw(st.permutations(range(bonds.shape[0]))))
        bonds = bonds[perm]
    pin = None
    if pinned == "always" or (pinned == "maybe" and draw(st.booleans())):
        pin = draw(st.lists(st.integers(0, L * L - 1), min_size=1, max_size=4, unique=True))
    return Network(net.positions, bonds, pinned=pin, box=net.box)


# --------------------------------------------------------------- checks
def check_against_oracle(net, order="given"):
    d = decompose(net, torus=True, order=order)
    assert isinstance(d, TorusDecomposition)
    o = naive.TorusOracle(net.n_sites, net.bonds, bond_windings(net), net.pinned)
    # counts
    assert d.rank == o.rank
    assert d.dof == o.dof
    assert d.n_redundant == o.n_redundant
    assert d.n_trivial == o.n_trivial
    assert d.n_floppy == d.dof - d.n_trivial
    assert o.is_basis(d.independent)
    # overconstrained bonds and regions
    over = o.overconstrained()
    assert np.array_equal(d.overconstrained, over)
    assert np.array_equal(d.bond_region >= 0, over)
    assert naive.partition(d.bond_region, over) == naive.partition(o.region_labels(), over)
    # rigid clusters: sites, kind, wrapping
    want = o.bond_cluster_sites()
    tr = o.torus_rigid_pairs()
    sets = [frozenset(d.cluster_of(c).tolist()) for c in range(d.n_clusters)]
    for e in range(net.n_bonds):
        c = d.bond_cluster[e]
        assert sets[c] == want[e], f"sites of the cluster of bond {e}"
        a = int(net.bonds[e, 0])
        torus = all(tr[a, w] for w in sets[c])
        assert bool(d.cluster_torus[c]) == torus
        wx, wy = o._wraps(sets[c]) if torus else (False, False)
        assert (bool(d.wraps_x[c]), bool(d.wraps_y[c])) == (wx, wy)
    # structure: torus-rigid clusters are disjoint, any two share <= 1 site
    for c1 in range(d.n_clusters):
        for c2 in range(c1):
            common = len(sets[c1] & sets[c2])
            assert common <= (0 if d.cluster_torus[c1] and d.cluster_torus[c2] else 1)
    # sum rule: the clusters' ranks add up to the rank
    pin = set(net.pinned.tolist())
    total = 0
    for c, s in enumerate(sets):
        k = len(s & pin)
        total += 2 * (len(s) - k) if (d.cluster_torus[c] and k) else (
            2 * len(s) - (2 if d.cluster_torus[c] else 3))
    assert total == d.rank
    return d


@settings(max_examples=budget(300))
@given(periodic_networks(pinned="never"))
def test_random_periodic_vs_oracle(net):
    check_against_oracle(net)


@settings(max_examples=budget(300))
@given(periodic_networks(pinned="always"))
def test_random_periodic_pinned_vs_oracle(net):
    check_against_oracle(net)


@settings(max_examples=budget(40))
@given(diluted_periodic_lattices(pinned="maybe"), st.sampled_from(["given", "auto"]))
def test_diluted_lattices_vs_oracle(net, order):
    check_against_oracle(net, order)


@settings(max_examples=budget(60))
@given(diluted_periodic_lattices(pinned="never"))
def test_order_changes_only_the_basis(net):
    a = decompose_torus(net, order="given")
    b = decompose_torus(net, order="auto")
    c = decompose_torus(net, order="given", triangularize=False)
    for d in (b, c):
        assert (d.rank, d.dof, d.n_clusters, d.n_regions) == (a.rank, a.dof, a.n_clusters,
                                                               a.n_regions)
        assert np.array_equal(d.overconstrained, a.overconstrained)
        assert naive.partition(d.bond_cluster) == naive.partition(a.bond_cluster)


# ------------------------------------------------------------ exact cases
@pytest.mark.parametrize("L", [4, 6, 8, 16])
def test_full_lattice(L):
    d = decompose(triangular_lattice(L), torus=True)
    assert d.n_redundant == L * L + 2
    assert d.dof == 2 and d.n_trivial == 2 and d.is_rigid
    assert d.n_clusters == 1 and d.cluster_torus[0]
    assert d.wraps_x[0] and d.wraps_y[0]
    assert d.overconstrained.all()
    # the finite count of the same graph: 3 trivial motions, one more redundant bond
    f = decompose(triangular_lattice(L))
    assert f.n_redundant == d.n_redundant + 1 and f.dof == 3


def test_wrapping_strip():
    """Two rows of the L = 8 lattice closed around x: rigid on the torus,
    wraps along x only; cut one bond at the seam and it stops wrapping."""
    L = 8
    bonds = triangular_lattice_bonds(L)
    net = triangular_lattice(L)
    rows = net.positions[:, 1] < 1.0  # rows 0 and 1
    inner = rows[bonds[:, 0]] & rows[bonds[:, 1]]
    dy = np.abs(net.bond_vectors()[:, 1])
    strip = bonds[inner & (dy < 1.0)]
    d = decompose_torus(Network(net.positions, strip, box=net.box))
    assert d.cluster_torus.any()
    c = d.bond_cluster[0]
    assert d.cluster_torus[c] and d.wraps_x[c] and not d.wraps_y[c]
    assert d.n_floppy == 2 * L * L - 2 * 2 * L  # the other rows are free sites


def test_single_pin_keeps_the_matroid():
    net = triangular_lattice(4, 0.8, seed=5)
    free = decompose_torus(net)
    one = decompose_torus(Network(net.positions, net.bonds, pinned=[3], box=net.box))
    assert one.rank == free.rank and one.dof == free.dof - 2 and one.n_trivial == 0


# ------------------------------------------------------------- validation
def test_needs_a_box():
    net = triangular_lattice(4, periodic=False)
    with pytest.raises(InvalidNetworkError, match="no box"):
        decompose(net, torus=True)
    with pytest.raises(InvalidNetworkError, match="tuple"):
        decompose((3, [[0, 1], [1, 2]]), torus=True)
    with pytest.raises(InvalidNetworkTypeError):
        decompose_torus("not a network")


def test_rejects_other_games_and_pinned_keyword():
    net = triangular_lattice(4)
    with pytest.raises(InvalidNetworkError, match="k, l"):
        decompose(net, k=2, l=2, torus=True)
    with pytest.raises(InvalidNetworkError, match="pinned"):
        decompose(net, pinned=[0], torus=True)


def test_windings_of_minimum_images():
    net = Network([[0.2, 0.2], [2.8, 0.2], [0.2, 2.9]], [[0, 1], [1, 2], [0, 2]],
                  box=(3.0, 3.0))
    assert bond_windings(net).tolist() == [[-1, 0], [1, -1], [0, -1]]
    assert np.allclose(
        net.bond_vectors(),
        net.positions[net.bonds[:, 1]] - net.positions[net.bonds[:, 0]]
        + bond_windings(net) * 3.0,
    )


@settings(max_examples=budget(60))
@given(periodic_networks(max_sites=8, pinned="never"))
def test_windings_kernel_matches_numpy(net):
    """The compiled windings against the numpy formula of ``naive.py``; the
    16-grid puts many bonds at exactly half a box (ties round half to even)."""
    box = [None if np.isnan(x) else float(x) for x in net.box]
    assert np.array_equal(bond_windings(net), naive.bond_gains(net.positions, net.bonds, box))


def test_wrapping_body_skips_circuit_tests():
    """On the L = 512 full lattice (spatial order) nearly every redundant bond
    is a new site's third bond on a wrapping body: its region and circuit are
    settled without circuit tests (about 1.1 tests per redundant bond before),
    and the counts stay exact."""
    L = 512
    d = decompose_torus(triangular_lattice(L))
    assert d.n_redundant == L * L + 2 and d.dof == 2
    assert d.n_regions == 1 and d.overconstrained.all()
    assert d.n_clusters == 1 and d.wraps_x[0] and d.wraps_y[0]
    assert d.work["tests"] < d.n_redundant // 100
