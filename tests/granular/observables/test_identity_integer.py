"""The exact integer check of the response identity (precision="integer")
against the Fraction mode, the float forces and its own overflow guard."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.observables import _identity_kernels as K
from granular.observables.identity import _identity_integer, response_identities, response_identity
from granular.testing import pile_parameters
from rigidity.exceptions import InvalidNetworkError, RigidityError


@settings(max_examples=25, deadline=None)
@given(pile_parameters(max_H=10, max_width=12), st.data())
def test_integer_equals_fraction_mode(params, data):
    pile = TriangularPile(**params)
    bonds = pile.bottom_bonds().tolist()
    bonds += data.draw(st.lists(st.integers(0, pile.n_bonds - 1), max_size=4))
    ex = response_identities(pile, bonds, precision="exact")
    it = response_identities(pile, bonds, precision="integer")
    # tiny limbs (3 bits, start with 1 limb): carries and the overflow retry
    small = _identity_integer(pile, bonds, limbs=1, bits=3)
    for a, b, c in zip(ex, it, small):
        assert a.force == b.force == c.force
        assert a.weighted_sum == b.weighted_sum == c.weighted_sum
        assert b.holds and c.holds and b.relative_error == 0.0
        if a.force != 0:
            assert b.cancellation == pytest.approx(float(a.cancellation), rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(pile_parameters(max_H=12, max_width=12))
def test_integer_forces_equal_pile_forces(params):
    pile = TriangularPile(**params)
    H, W = pile.H, pile.width
    f = np.empty(2 * H * W, dtype=np.int64)
    neg = K.int_forces_kernel(H, W, np.ascontiguousarray(pile._config),
                              np.ones(1, np.int64), f)
    assert neg == 0
    assert np.array_equal(f.astype(float), pile.forces)
    ef = pile.exact_forces()[0]
    assert all(int(a) == b for a, b in zip(f, ef))


def test_overflow_is_detected_not_wrapped():
    pile = TriangularPile(24, seed=3)
    b = next(b for b in pile.bottom_bonds().tolist() if pile.response(b).log_max_dy > 3)
    site, d = pile.bond_site_direction(b)
    total, stats = np.empty(1, np.int64), np.empty(3)
    assert K.identity_kernel(24, 24, np.ascontiguousarray(pile._config), site, d, 1, 4,
                             total, stats) == -1
    r = _identity_integer(pile, [b], limbs=1, bits=4)[0]
    assert r.holds and r.force == response_identity(pile, b, "exact").force


def test_large_cancellation_checked_exactly():
    pile = TriangularPile(128, seed=2)
    rs = response_identities(pile, pile.bottom_bonds()[:40], precision="integer")
    assert all(r.holds for r in rs)
    assert max(r.log_cancellation for r in rs if r.force) > np.log(1e4)
    # the sum of another bond's response is not this bond's force
    a, b = rs[0], next(r for r in rs if r.force != rs[0].force)
    assert a.weighted_sum != b.force


def test_limbs_to_int_signed():
    bits, n = 5, 3
    for v in (-1, -37, 0, 1, 1000, -1000):
        limbs = [(v >> (bits * k)) & 31 for k in range(n - 1)] + [v >> (bits * (n - 1))]
        assert K.limbs_to_int(np.array(limbs), bits) == v


def test_integer_mode_refuses():
    with pytest.raises(RigidityError):
        response_identities(TriangularPile(4, geometry="generic", seed=1), precision="integer")
    with pytest.raises(InvalidNetworkError):
        response_identities(TriangularPile(4, weight=2.0, seed=1), precision="integer")
    with pytest.raises(RigidityError):
        response_identities(TriangularPile(4, overconstraint=0.5, seed=1), precision="integer")
