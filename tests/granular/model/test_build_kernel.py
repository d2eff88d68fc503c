"""The compiled build of the lattice pile and the field of its response,
bit for bit: ``draw_codes`` against ``tests.naive.srl_codes`` on the stream
of ``numpy.random.Generator.random`` (every bit generator; the generator
ends in the same state), the two loops of ``build_kernel`` (plain and
general) against each other at non-dyadic weights, and the field ``dx``,
``dy`` written inside the response kernel against ``field_from_mantissas``
and ``tests.naive.ldexp_exact``.  (The build itself is checked against exact
rational forces and the S/R/L rule in ``test_pile.py``.)"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.model import _lattice_kernels as K
from granular.model import _lattice_response as P
from granular.testing import pile_parameters
from rigidity.testing.strategies import budget
from tests.naive import ldexp_exact, srl_codes

BIT_GENERATORS = (np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937,
                  np.random.Philox, np.random.SFC64)
HALF_SQRT3 = math.sqrt(3.0) / 2.0


def _same_state(x, y):
    """Equality of two bit-generator states (nested dicts; MT19937 holds an array)."""
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(
            _same_state(x[k], y[k]) for k in x)
    if isinstance(x, np.ndarray):
        return isinstance(y, np.ndarray) and np.array_equal(x, y)
    return type(x) is type(y) and x == y


@settings(max_examples=budget(60), deadline=None)
@given(st.integers(0, 2**63), st.sampled_from(BIT_GENERATORS), st.integers(0, 300),
       st.one_of(st.sampled_from([0.0, 0.5, 1.0, 0.25, 1 - 2**-53]), st.floats(0.0, 1.0)))
def test_draw_codes_is_the_stream_of_random(seed, bitgen, n, p_S):
    a = np.random.Generator(bitgen(seed))
    b = np.random.Generator(bitgen(seed))
    codes = np.full(n + 3, 9, np.int8)
    K.draw_codes(a, n, p_S, p_S + 0.5 * (1.0 - p_S), codes)
    assert np.array_equal(codes[:n], srl_codes(b.random(n), p_S))
    assert np.all(codes[n:] == 9)
    assert _same_state(a.bit_generator.state, b.bit_generator.state)
    assert a.random() == b.random()          # and the same stream afterwards


@settings(max_examples=budget(40), deadline=None)
@given(pile_parameters(max_H=9, max_width=12), st.sampled_from([0, 1, 2, 3]),
       st.floats(0.01, 100.0), st.data())
def test_build_loops_agree(params, tie, w, data):
    """The plain loop (one weight, bonds 2i, 2i+1) and the general one (per-site
    weights, given first bonds) give the same bits, signed zeros included."""
    H, W = params["H"], params["width"]
    N = H * W
    codes = np.array(data.draw(st.lists(st.integers(0, 2), min_size=N, max_size=N)), np.int8)
    outs = []
    for weight, first in ((np.array([w]), np.zeros(0, np.int64)),
                          (np.full(N, w), 2 * np.arange(N, dtype=np.int64))):
        config, forces, floor = np.empty(N, np.int8), np.empty(2 * N), np.empty((W, 2))
        nt = K.build_kernel(H, W, codes, np.zeros(0, bool), first, weight, config, forces,
                            floor, tie)
        outs.append((config.tobytes(), forces.tobytes(), floor.tobytes(), nt))
    assert outs[0] == outs[1]
    inplace = codes.copy()               # config may be the codes array itself
    forces, floor = np.empty(2 * N), np.empty((W, 2))
    K.build_kernel(H, W, inplace, np.zeros(0, bool), np.zeros(0, np.int64), np.array([w]),
                   inplace, forces, floor, tie)
    assert (inplace.tobytes(), forces.tobytes()) == outs[0][:2]


def _bits(a):
    return np.asarray(a, dtype=np.float64).tobytes()


@settings(max_examples=budget(30), deadline=None)
@given(pile_parameters(max_H=12, max_width=10), st.sampled_from(["float", "unscaled"]),
       st.floats(-3.0, 3.0), st.data())
def test_fused_field_equals_the_field_of_the_mantissas(params, precision, dl, data):
    pile = TriangularPile(**params)
    b = data.draw(st.integers(0, pile.n_bonds - 1))
    H, W = pile.H, pile.width
    junk = [np.full((H + 1) * W, np.nan) for _ in range(8)]   # freed: np.empty may reuse it
    del junk
    r = pile.response(b, precision=precision, dl=dl)
    k0 = pile.bond_site_direction(b)[0] // W   # layers below k0 and the floor: +0.0
    for a in (r.dx_mantissa, r.dy_mantissa, r.dx, r.dy):
        assert _bits(a[:k0 * W]) == _bits(np.zeros(k0 * W))
        assert _bits(a[H * W:]) == _bits(np.zeros(W))
    dx, dy = np.full((H + 1) * W, 7.0), np.full((H + 1) * W, 7.0)
    P.field_from_mantissas(H, W, r.dx_mantissa, r.dy_mantissa, r.exponent, dx, dy, HALF_SQRT3)
    HW = H * W
    assert _bits(r.dy[:HW]) == _bits(dy[:HW]) and _bits(r.dx[:HW]) == _bits(dx[:HW])
    assert np.all(r.dy[HW:] == 0.0) and np.all(r.dx[HW:] == 0.0)
    e = np.repeat(r.exponent, W)
    assert all(math.copysign(1, r.dy[i]) == math.copysign(1, y) and r.dy[i] == y
               for i, y in enumerate(ldexp_exact(m, k) for m, k in zip(r.dy_mantissa[:HW], e)))


@pytest.mark.parametrize("dl", [1e300, 1e-310])
def test_fused_field_beyond_the_float_range(dl):
    """Responses whose layer exponents leave the float range (``dl = 1e300``:
    above 1023, dy overflows; ``dl = 1e-310``: below -1022, dy subnormal):
    the fused dx, dy are the correctly rounded products, inf where they
    overflow, signed zeros included."""
    pile = TriangularPile(1500, width=16, seed=7)
    r = next(x for x in (pile.response(b, dl=dl) for b in pile.bottom_bonds().tolist())
             if x.exponent.max() - x.exponent.min() > 100)
    H, W = pile.H, pile.width
    out = (r.exponent > 1023) | (r.exponent < -1022)
    assert out.any() and (~out).any()
    for kk in range(H):
        e = int(r.exponent[kk])
        for i in range(kk * W, kk * W + W):
            y = ldexp_exact(r.dy_mantissa[i], e)
            assert r.dy[i] == y and math.copysign(1, r.dy[i]) == math.copysign(1, y)
            x = ldexp_exact(r.dx_mantissa[i], e)
            assert r.dx[i] == (x / HALF_SQRT3 if math.isfinite(x) else x)
