"""Eq. (1) of Moukarzel (1998) on overconstrained piles:
``sum_ov f_ov dl_ov/dl_b' = sum_i W_i dy_i/dl_b'`` (float, derived tolerance)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.observables import response_identities, response_identity
from rigidity.exceptions import RigidityError


@settings(max_examples=15, deadline=None)
@given(H=st.integers(3, 9), ov=st.sampled_from([0.05, 0.1, 0.3, 0.6]),
       seed=st.integers(0, 10**6))
def test_identity_holds_on_overconstrained_piles(H, ov, seed):
    pile = TriangularPile(H, overconstraint=ov, seed=seed)
    for r in response_identities(pile, precision="float"):
        assert r.precision == "elastic"
        assert r.holds is True, r
        assert r.relative_error <= r.tolerance
        # the left side is f_b' (the response is the influence line of f_b')
        f = pile.forces[r.bond]
        bound = r.tolerance * abs(r.force) if r.force != 0 else 0.0
        assert abs(r.force - f) <= bound + 1e-12 * max(1.0, abs(f))


def test_negative_control_isostatic_form_fails():
    """Dropping the other ov terms (the isostatic form f_b' dl_b' = sum W dy)
    misses by far more than the derived tolerance on a bond of a region."""
    pile = TriangularPile(10, overconstraint=0.3, seed=4)
    solver = pile.local_solver()
    f = pile.forces
    failed = 0
    for r in response_identities(pile, precision="float"):
        lr = solver.solve(r.bond)
        if lr.region < 0:
            continue
        iso = f[r.bond] * lr.extensions[r.bond]
        bound = r.tolerance * abs(r.force)
        if abs(iso - r.weighted_sum) > 1e3 * bound:
            failed += 1
    assert failed >= 5


def test_negative_control_wrong_forces_fail():
    """The identity with the forces of another pile fails beyond the bound."""
    a = TriangularPile(8, overconstraint=0.2, seed=1)
    b = TriangularPile(8, overconstraint=0.2, seed=2)
    r = response_identity(a, 0, precision="float")
    u = a.local_solver().solve(0)
    q = u.region_bonds
    wrong = float((b.forces[q] * u.extensions[q]).sum())
    assert abs(wrong - r.weighted_sum) > 1e3 * r.tolerance * abs(r.force)


def test_coloop_and_refusals():
    pile = TriangularPile(6, overconstraint=0.1, seed=0)
    solver = pile.local_solver()
    coloops = [b for b in pile.bottom_bonds().tolist()
               if solver.decomposition.bond_region[b] < 0]
    for b in coloops:           # isostatic bond: f_b = sum W dy
        r = response_identity(pile, b, precision="float")
        assert r.holds is True
    for prec in ("exact", "integer", "unscaled"):
        with pytest.raises(RigidityError):
            response_identity(pile, 0, precision=prec)
    assert "tolerance=" in repr(response_identity(pile, 0, precision="float"))
    assert np.isfinite(response_identity(pile, 0, precision="float").tolerance)
