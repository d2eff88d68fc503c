"""What every actual (non-lattice) geometry of :class:`granular.TriangularPile`
must satisfy, for the perturbed lattice (``geometry="generic"``) and the
polydisperse packing alike: equilibrium at the actual bond vectors, tensile
bonds reported consistently with the signs (rounding-level forces undecided),
isostaticity with the floor pinned, and the propagated response equal to a
sparse solve of ``R u = e_b`` (float, unscaled and streaming alike)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.testing import direct_response, pile_parameters
from rigidity import decompose, rigidity_matrix
from rigidity.testing.strategies import budget

AMOUNTS = {
    "generic": ("perturbation", st.one_of(st.sampled_from([0.0, 0.01, 0.1]),
                                          st.floats(0.0, 0.19))),
    "polydisperse": ("polydispersity", st.one_of(st.sampled_from([0.0, 0.05, 0.1]),
                                                 st.floats(0.0, 0.15))),
}


def build(geometry, params, a):
    key, _ = AMOUNTS[geometry]
    return TriangularPile(**params, geometry=geometry, **{key: a})


@st.composite
def piles(draw, geometry, max_H, max_width):
    params = draw(pile_parameters(max_H=max_H, max_width=max_width))
    return build(geometry, params, draw(AMOUNTS[geometry][1]))


@pytest.mark.parametrize("geometry", sorted(AMOUNTS))
@settings(max_examples=budget(30))
@given(data=st.data())
def test_equilibrium_tensile_and_isostatic(geometry, data):
    pile = data.draw(piles(geometry, 8, 10))
    net = pile.network()
    np.testing.assert_allclose(net.positions, pile.positions())
    f = pile.forces
    R, free = rigidity_matrix(net)
    resid = R.T @ f + pile.loads()[free].reshape(-1)
    assert np.abs(resid).max() <= 1e-10 * max(1.0, np.abs(f).max())
    assert np.isclose(-pile.floor_load[:, 1].sum(), pile.weight.sum(), rtol=1e-10)
    # a tensile bond is below minus its rounding tolerance; the excluded
    # negative forces are rounding-level and counted as undecided
    assert pile.tensile.dtype == bool and pile.tensile.shape == (pile.n_bonds,)
    assert not np.any(pile.tensile & ~(f < 0)) and pile.n_tensile == int(pile.tensile.sum())
    unsure = (f < 0) & ~pile.tensile
    assert np.all(np.abs(f[unsure]) <= 1e-12 * max(1.0, np.abs(f).max()))
    assert int(unsure.sum()) <= pile.n_tensile_undecided
    d = decompose(net)
    assert d.n_redundant == 0 and d.dof == 0


@pytest.mark.parametrize("geometry", sorted(AMOUNTS))
@settings(max_examples=budget(30))
@given(data=st.data())
def test_response_equals_sparse_solve(geometry, data):
    pile = data.draw(piles(geometry, 7, 8))
    b = data.draw(st.integers(0, pile.n_bonds - 1))
    r = pile.response(b)
    u = direct_response(pile, b)
    scale = max(1.0, np.abs(u).max())
    np.testing.assert_allclose(r.dy, u[:, 1], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(r.dx, u[:, 0], rtol=0, atol=1e-9 * scale)
    # scaled == unscaled: a power-of-two rescaling commutes with rounding in the normal
    # range, so they are equal bit for bit unless the unscaled run passes through
    # subnormals (tiny perturbations); each subnormal operation then rounds to an
    # absolute 2**-1075, accumulated over a few operations per layer
    un = pile.response(b, precision="unscaled").dy
    tiny = np.finfo(float).tiny
    both = np.concatenate([un, r.dy])
    subnormal = np.any((both != 0) & (np.abs(both) < tiny))
    if not subnormal and not 0 < pile.perturbation < 1e-290:
        np.testing.assert_array_equal(un, r.dy)
    else:
        sub = np.finfo(float).smallest_subnormal
        np.testing.assert_allclose(un, r.dy, rtol=0, atol=16 * (pile.H + 1) * sub)
    s = pile.response(b, streaming=True, heights=[0])
    assert s.dy is None and s.log_Dy == r.log_Dy
    assert s.histogram.total.tolist() == [pile.width]
