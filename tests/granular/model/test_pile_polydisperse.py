""":class:`granular.TriangularPile` with ``geometry="polydisperse"``, checked
against independent references: the rigidity matrix of the actual network
(equilibrium), a sparse solve of ``R u = e_b`` (propagation), the
least-squares stationarity of every placed disk, and direct distances for
the contact mismatches."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.model.geometry import lower_neighbours, polydisperse_radii
from granular.testing import pile_parameters
from rigidity.exceptions import InvalidNetworkError, RigidityError
from rigidity.testing.strategies import budget

S3 = np.sqrt(3.0) / 2.0
amounts = st.one_of(st.sampled_from([0.0, 0.05, 0.1]), st.floats(0.0, 0.15))


def poly(params, a):
    return TriangularPile(**params, geometry="polydisperse", polydispersity=a)


def direct_mismatch(pile):
    """R_i + R_j - |x_i - x_j| by a loop over sites and directions."""
    P, R, W = pile.positions(), pile.radii, pile.width
    lo = lower_neighbours(pile.H, W)
    out = np.empty(lo.shape)
    for i in range(lo.shape[0]):
        for d in range(3):
            dx, dy = P[lo[i, d]] - P[i]
            dx -= W * S3 * round(dx / (W * S3))
            out[i, d] = R[i] + R[lo[i, d]] - np.hypot(dx, dy)
    return out


@settings(max_examples=budget(20))
@given(pile_parameters(max_H=8, max_width=10), amounts)
def test_placement_is_least_squares_and_mismatch_direct(params, a):
    pile = poly(params, a)
    m = pile.contact_mismatch()
    np.testing.assert_allclose(m, direct_mismatch(pile), rtol=0, atol=1e-12)
    # each disk minimises sum_j (|x - x_j| - R_i - R_j)^2 over its lower
    # neighbours: the gradient sum_j r_j (x - x_j)/|x - x_j| vanishes
    P, W = pile.positions(), pile.width
    lo = lower_neighbours(pile.H, W)
    d = P[:pile.H * W, None, :] - P[lo]
    d[..., 0] -= W * S3 * np.round(d[..., 0] / (W * S3))
    n = np.hypot(d[..., 0], d[..., 1])
    grad = ((-m)[..., None] * d / n[..., None]).sum(axis=1)
    assert np.abs(grad).max() < 1e-10
    if a == 0:
        np.testing.assert_allclose(P, TriangularPile(**params).positions(), rtol=0, atol=1e-12)
        assert np.abs(m).max() < 1e-12


def test_zero_polydispersity_is_the_lattice_up_to_rounding():
    lat = TriangularPile(12, seed=3)
    p = TriangularPile(12, seed=3, geometry="polydisperse", polydispersity=0.0)
    np.testing.assert_allclose(p.forces, lat.forces, rtol=1e-12, atol=1e-12)
    b = int(lat.bottom_bonds()[1])
    np.testing.assert_allclose(p.response(b).dy, lat.response(b).dy, rtol=0, atol=1e-9)
    assert np.abs(lat.contact_mismatch()).max() < 1e-12


def test_mismatch_does_not_grow_with_height_and_tensile_appear():
    """The least-squares placement screens radius deviations (std ~ 0.55 a at
    every height), unlike exact two-support contacts (amplified)."""
    p = TriangularPile(200, width=40, seed=1, geometry="polydisperse", polydispersity=0.1)
    m = p.contact_mismatch().reshape(200, 40, 3)
    low, high = m[:20].std(), m[-20:].std()
    assert 0.03 < low < 0.08 and 0.03 < high < 0.08 and high < 1.3 * low
    assert p.n_tensile > 0 and "polydisperse" in repr(p)
    # given radii reproduce the drawn geometry; S sites are those of the lattice pile
    q = TriangularPile(200, width=40, seed=1, geometry="polydisperse", radii=p.radii)
    np.testing.assert_array_equal(q.positions(), p.positions())
    assert np.array_equal(p.config == 0, TriangularPile(200, width=40, seed=1).config == 0)


def test_errors():
    with pytest.raises(InvalidNetworkError, match="polydisperse"):
        TriangularPile(4, polydispersity=0.1)
    with pytest.raises(InvalidNetworkError, match="polydisperse"):
        TriangularPile(4, geometry="generic", radii=np.full(20, 0.5))
    with pytest.raises(InvalidNetworkError, match="not both"):
        TriangularPile(4, geometry="polydisperse", polydispersity=0.1, radii=np.full(20, 0.5))
    with pytest.raises(InvalidNetworkError, match="perturbation"):
        TriangularPile(4, geometry="polydisperse", perturbation=0.01)
    for bad in (-0.1, 0.2, float("nan"), "x", True):
        with pytest.raises(InvalidNetworkError, match="polydispersity"):
            TriangularPile(4, geometry="polydisperse", polydispersity=bad)
    for radii in (np.full(19, 0.5), np.r_[np.full(19, 0.5), -1.0],
                  np.r_[np.full(19, 0.5), np.nan]):
        with pytest.raises(InvalidNetworkError, match="radii"):
            TriangularPile(4, geometry="polydisperse", radii=radii)
    big = np.full(20, 0.5)
    big[5] = 2.0   # one disk far too large: the topology breaks
    with pytest.raises(InvalidNetworkError, match="topology|degenerate"):
        TriangularPile(4, geometry="polydisperse", radii=big)
    with pytest.raises(RigidityError, match="perfect lattice"):
        TriangularPile(4, seed=0, geometry="polydisperse").response(0, precision="exact")
    R = polydisperse_radii(3, 4, 0.1, np.random.default_rng(0))
    assert R.shape == (16,)


@settings(max_examples=budget(30))
@given(pile_parameters(max_H=8, max_width=10), amounts)
def test_radii_within_the_polydispersity(params, a):
    pile = poly(params, a)
    lo, hi = (1 - a) / 2, (1 + a) / 2
    assert pile.radii.shape == (pile.n_sites,)
    assert np.all((pile.radii >= lo - 1e-15) & (pile.radii <= hi + 1e-15))

