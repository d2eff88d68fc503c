""":class:`granular.lean.LeanPile` (codes only, streamed responses) against
the full :class:`granular.TriangularPile`: same codes for the same seed,
identical response summaries, independent of the block size."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.lean import LeanPile
from granular.testing import pile_parameters
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.testing.strategies import budget


def lean_of(params, **kw):
    return LeanPile(params["H"], params["width"], p_S=params["p_S"], seed=params["seed"], **kw)


@settings(max_examples=budget(40))
@given(pile_parameters(max_H=12, max_width=12), st.integers(1, 64), st.data())
def test_codes_and_responses_equal_full_build(params, block, data):
    full = TriangularPile(**params)
    lean = lean_of(params, block_sites=block)
    HW = full.H * full.width
    assert lean.config.dtype == np.int8 and lean.config.shape == (HW,)
    np.testing.assert_array_equal(lean.config, full.config[:HW])
    np.testing.assert_array_equal(lean.floor_load, full.floor_load)
    assert lean.n_tensile == full.n_tensile == 0
    np.testing.assert_array_equal(lean.bottom_bonds(), full.bottom_bonds())
    b = int(data.draw(st.sampled_from(full.bottom_bonds().tolist())))
    assert lean.bond_site_direction(b) == full.bond_site_direction(b)
    prec = data.draw(st.sampled_from(["float", "unscaled"]))
    rl, rf = lean.response(b, prec), full.response(b, prec)
    assert rl.streaming and rl.dy is None
    assert rl.log_Dy == rf.log_Dy and rl.log_D == rf.log_D and rl.grows == rf.grows
    np.testing.assert_array_equal(rl.layer_log_Dy, rf.layer_log_Dy)
    np.testing.assert_array_equal(rl.exponent, rf.exponent)


def test_tall_pile_matches_full_and_does_not_overflow():
    full = TriangularPile(3000, width=8, seed=11)
    lean = LeanPile(3000, 8, seed=11, block_sites=1000)
    np.testing.assert_array_equal(lean.config, full.config[: 3000 * 8])
    for b in full.bottom_bonds().tolist():
        rl, rf = lean.response(b), full.response(b, streaming=True)
        assert rl.log_Dy == rf.log_Dy and rl.grows == rf.grows


def test_weight_and_p_S_and_seed_none():
    full = TriangularPile(10, width=6, p_S=0.3, weight=2.5, seed=4)
    lean = LeanPile(10, 6, p_S=0.3, weight=2.5, seed=4)
    np.testing.assert_array_equal(lean.config, full.config[:60])
    np.testing.assert_array_equal(lean.floor_load, full.floor_load)
    p = LeanPile(6, seed=None)
    q = TriangularPile(6, seed=p.seed)
    np.testing.assert_array_equal(p.config, q.config[:36])
    assert "LeanPile(H=6" in repr(p)


@pytest.mark.parametrize("kwargs, exc", [
    (dict(H=0), InvalidNetworkError),
    (dict(H=4, width=5), InvalidNetworkError),
    (dict(H=4, width=4.0), InvalidNetworkTypeError),
    (dict(H=4, p_S=2.0), InvalidNetworkError),
    (dict(H=4, weight=0.0), InvalidNetworkError),
    (dict(H=4, seed=-1), InvalidNetworkTypeError),
    (dict(H=4, seed=np.random.default_rng(0)), InvalidNetworkTypeError),
    (dict(H=4, block_sites=0), InvalidNetworkError),
])
def test_validation(kwargs, exc):
    with pytest.raises(exc):
        LeanPile(**kwargs)


def test_response_validation():
    p = LeanPile(4, seed=0)
    with pytest.raises(InvalidNetworkError):
        p.response(0, precision="exact")
    with pytest.raises(InvalidNetworkError):
        p.response(p.n_bonds)
    with pytest.raises(InvalidNetworkTypeError):
        p.response(1.0)
    with pytest.raises(InvalidNetworkError):
        p.response(0, dl=float("inf"))
    with pytest.raises(InvalidNetworkError):
        p.response(0, grow_threshold=0)
