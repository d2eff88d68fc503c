"""The compiled field of a full-field response (``field_from_mantissas``,
``scaled_value``) against the exact rational oracle ``tests.naive.ldexp_exact``
and against ``numpy.ldexp`` (what it replaced), bit for bit, over mantissas
in every range (normal, subnormal, signed zeros) and exponents far beyond the
float range in both directions."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from granular.model import _lattice_response as K
from tests.naive import ldexp_exact

HALF_SQRT3 = math.sqrt(3.0) / 2.0
mantissas = st.one_of(
    st.floats(min_value=-1.0, max_value=1.0, allow_nan=False, width=64),
    st.floats(min_value=-1e-300, max_value=1e-300, allow_nan=False),   # subnormals
    st.sampled_from([0.0, -0.0, 0.5, -0.75, 5e-324, -5e-324, 2.0**-1022]))
exponents = st.one_of(st.integers(-1100, 1100), st.integers(-4000, 4000),
                      st.sampled_from([-1075, -1074, -1023, -1022, 1023, 1024, 2046, 2047]))


def _same(a, b):
    a, b = float(a), float(b)
    return (a == b and math.copysign(1, a) == math.copysign(1, b)) or (a != a and b != b)


@settings(max_examples=400, deadline=None)
@given(mantissas, exponents)
def test_scaled_value_is_the_correctly_rounded_product(m, e):
    got = K.scaled_value(m, e)
    assert _same(got, ldexp_exact(m, e)), (m, e, got)
    with np.errstate(over="ignore"):
        assert _same(got, np.ldexp(m, e))


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 5), st.sampled_from([4, 6]), st.data())
def test_field_matches_numpy_ldexp(H, W, data):
    n = (H + 1) * W
    MX = np.array(data.draw(st.lists(mantissas, min_size=n, max_size=n)))
    MY = np.array(data.draw(st.lists(mantissas, min_size=n, max_size=n)))
    expo = np.array(data.draw(st.lists(exponents, min_size=H, max_size=H)), dtype=np.int64)
    dx = np.full(n, 7.0)
    dy = np.full(n, 7.0)
    K.field_from_mantissas(H, W, MX, MY, expo, dx, dy, HALF_SQRT3)
    HW = H * W
    with np.errstate(over="ignore"):
        ry = np.ldexp(MY[:HW].reshape(H, W), expo[:, None]).ravel()
        rx = np.ldexp(MX[:HW].reshape(H, W), expo[:, None]).ravel() / HALF_SQRT3
    assert all(_same(a, b) for a, b in zip(dy[:HW], ry))
    assert all(_same(a, b) for a, b in zip(dx[:HW], rx))
    assert np.all(dx[HW:] == 7.0) and np.all(dy[HW:] == 7.0)     # floor untouched
    k = np.repeat(expo, W)
    assert all(_same(dy[i], ldexp_exact(MY[i], k[i])) for i in range(HW))
