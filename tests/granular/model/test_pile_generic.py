""":class:`granular.TriangularPile` with ``geometry="generic"`` (perturbed
lattice), checked against independent references: the rigidity matrix of
the actual network (equilibrium), :func:`rigidity.solve_elastic` (forces and
mismatch response) and a sparse solve of ``R u = e_b`` (propagation).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.testing import pile_parameters
from rigidity import solve_elastic
from rigidity.exceptions import InvalidNetworkError, RigidityError
from rigidity.testing.strategies import budget

amplitudes = st.one_of(st.sampled_from([0.0, 0.01, 0.1]), st.floats(0.0, 0.19))


def generic(params, a):
    return TriangularPile(**params, geometry="generic", perturbation=a)


@settings(max_examples=budget(25))
@given(pile_parameters(max_H=6, max_width=8), amplitudes)
def test_forces_equal_elastic_solution(params, a):
    pile = generic(params, a)
    sol = solve_elastic(pile.network(), 1.0, loads=pile.loads())
    np.testing.assert_allclose(pile.forces, sol.forces, rtol=0,
                               atol=1e-8 * max(1.0, np.abs(sol.forces).max()))


@settings(max_examples=budget(30))
@given(pile_parameters(max_H=10, max_width=10), st.data())
def test_zero_perturbation_reproduces_lattice(params, data):
    lat = TriangularPile(**params)
    gen = generic(params, 0.0)
    np.testing.assert_array_equal(gen.config, lat.config)
    np.testing.assert_array_equal(gen.forces, lat.forces)
    np.testing.assert_array_equal(gen.floor_load, lat.floor_load)
    np.testing.assert_array_equal(gen.positions(), lat.positions())
    assert gen.n_tensile == lat.n_tensile == 0
    b = int(data.draw(st.sampled_from(lat.bottom_bonds().tolist())))
    rg, rl = gen.response(b), lat.response(b)
    np.testing.assert_array_equal(rg.dy, rl.dy)
    np.testing.assert_array_equal(rg.dx, rl.dx)
    assert rg.log_Dy == rl.log_Dy and rg.grows == rl.grows


def test_tensile_bonds_appear_and_lattice_draws_unchanged():
    lat = TriangularPile(16, seed=7)
    counts = []
    for a in (0.0, 0.01, 0.05, 0.15):
        p = TriangularPile(16, seed=7, geometry="generic", perturbation=a)
        counts.append(p.n_tensile)
        assert p.n_tensile == int((p.forces < 0).sum()) == int(p.tensile.sum())
        # same S/R/L uniforms (spawned position stream): S iff u < p_S, so the
        # S sites coincide; R/L may differ where the load's sign changed
        assert np.array_equal(p.config == 0, lat.config == 0)
    assert counts[0] == 0 and counts[-1] > 0
    # positions depend on the seed (a separate, spawned stream)
    p1 = TriangularPile(4, seed=1, geometry="generic")
    p2 = TriangularPile(4, seed=2, geometry="generic")
    assert not np.array_equal(p1.positions(), p2.positions())
    assert np.array_equal(p1.positions(),
                          TriangularPile(4, seed=1, geometry="generic").positions())
    assert p1.perturbation == 0.01
    assert "geometry='generic'" in repr(p1)


def test_overconstrained_generic_local_equals_full():
    p = TriangularPile(6, seed=3, overconstraint=0.3, geometry="generic", perturbation=0.05)
    b = int(p.bottom_bonds()[0])
    np.testing.assert_allclose(p.response(b).dy, p.response(b, method="full").dy,
                               rtol=0, atol=1e-9)


def test_errors():
    p = TriangularPile(4, seed=0, geometry="generic")
    with pytest.raises(RigidityError, match="perfect lattice"):
        p.response(0, precision="exact")
    with pytest.raises(RigidityError, match="perfect lattice"):
        p.exact_forces()
    with pytest.raises(InvalidNetworkError, match="perturbation"):
        TriangularPile(4, perturbation=0.01)
    for bad in (-0.1, 0.2, float("nan"), "x", True):
        with pytest.raises(InvalidNetworkError, match="perturbation"):
            TriangularPile(4, geometry="generic", perturbation=bad)


def test_rounding_level_forces_are_not_called_tensile():
    """Regression: at a perturbation of 1e-300 the top-down force of a bond
    that is exactly 0 on the lattice comes out as -1.6e-300; its sign is
    rounding, so it is counted as undecided, not as tensile."""
    pile = TriangularPile(1, width=4, p_S=0.0, seed=0, geometry="generic", perturbation=1e-300)
    f = pile.choice_forces
    assert (f < 0).sum() >= 1 and np.abs(f[f < 0]).max() < 1e-290
    assert pile.n_tensile == 0 and not pile.tensile.any()
    assert pile.n_tensile_undecided == int((f < 0).sum())
    lattice = TriangularPile(1, width=4, p_S=0.0, seed=0)
    assert lattice.n_tensile_undecided == 0 and lattice.n_choice_ties == 0
