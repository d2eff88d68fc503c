""":class:`granular.model.lean.LeanPile` (codes only, streamed responses) against
the full :class:`granular.TriangularPile`: same codes for the same seed,
identical response summaries, independent of the block size; the
checkpoint store (codes regenerated block by block) gives the same; P_h
binned inside streaming propagations equals the full-field histogram."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.model.lean import LeanPile
from granular.observables import DisplacementHistogramEnsemble, displacement_histogram
from granular.testing import pile_parameters
from rigidity.exceptions import (
    InvalidInputError,
    InvalidNetworkError,
    InvalidNetworkTypeError,
    RigidityError,
)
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


# ------------------------------------------------ checkpoints and streaming P_h
EDGES = np.linspace(-30.123, 80.456, 137)   # off the logs of small dyadic numbers


@settings(max_examples=budget(40))
@given(pile_parameters(max_H=14, max_width=10), st.integers(1, 16), st.integers(1, 40),
       st.data())
def test_checkpoints_equal_codes_and_full(params, B, block, data):
    full = TriangularPile(**params)
    H, W = full.H, full.width
    ck = lean_of(params, store="checkpoints", checkpoint_layers=B, block_sites=block)
    np.testing.assert_array_equal(ck.config, full.config[:H * W])
    np.testing.assert_array_equal(ck.floor_load, full.floor_load)
    assert ck.n_tensile == 0 and ck.stored_bytes == 16 * W * -(-H // min(B, H))
    b = int(data.draw(st.sampled_from(full.bottom_bonds().tolist())))
    assert ck.bond_site_direction(b) == full.bond_site_direction(b)
    heights = data.draw(st.lists(st.integers(0, H - 1), min_size=1, max_size=4))
    prec = data.draw(st.sampled_from(["float", "unscaled"]))
    rf = full.response(b, prec)
    ref = displacement_histogram(rf, heights, EDGES)
    for r in (ck.response(b, prec, heights=heights, bins=EDGES),
              lean_of(params).response(b, prec, heights=heights, bins=EDGES),
              full.response(b, prec, streaming=True, heights=heights, bins=EDGES),
              full.response(b, prec, heights=heights, bins=EDGES)):
        assert r.log_Dy == rf.log_Dy and r.log_D == rf.log_D and r.grows == rf.grows
        np.testing.assert_array_equal(r.layer_log_max_dy, rf.layer_log_max_dy)
        assert r.histogram.equal_counts(ref) and r.histogram_base_layer == 0
    assert np.array_equal(ref.total, np.full(len(heights), W))


@settings(max_examples=budget(25))
@given(pile_parameters(max_H=10, max_width=10), st.sampled_from(["lattice", "generic"]),
       st.data())
def test_streamed_histogram_any_bond_equals_full_field(params, geometry, data):
    """Heights count from the layer of the stretched bond's upper site."""
    kw = dict(geometry=geometry, perturbation=0.05) if geometry == "generic" else {}
    pile = TriangularPile(**params, **kw)
    b = data.draw(st.integers(0, pile.n_bonds - 1))
    k0 = pile.bond_site_direction(b)[0] // pile.width
    heights = data.draw(st.lists(st.integers(0, pile.H - 1 - k0), min_size=1, max_size=3))
    r = pile.response(b)
    ref = displacement_histogram(r, heights, EDGES, base_layer=k0)
    s = pile.response(b, streaming=True, heights=heights, bins=EDGES)
    assert s.histogram.equal_counts(ref) and s.histogram_base_layer == k0
    # and against numpy directly on the field
    for j, h in enumerate(heights):
        y = np.asarray(r.dy)[pile.layer == k0 + h]
        lg = np.log(np.abs(y[y > 0]))
        assert np.array_equal(s.histogram.positive[j], np.histogram(lg, EDGES)[0])
        assert s.histogram.zeros[j] == int((y == 0).sum())


def test_streamed_histogram_beyond_float64_and_ensemble():
    """|dy| ~ e^830 at the top (layer scale >> 2^1000): the large-exponent
    branch, streamed (TriangularPile and LeanPile checkpoints) == full field."""
    pile = TriangularPile(12000, width=32, seed=7)
    lean = LeanPile(12000, 32, seed=7, store="checkpoints", checkpoint_layers=500)
    heights = [0, 100, 3000, 9000, 11999]
    ens_full = DisplacementHistogramEnsemble(heights)
    ens_stream = DisplacementHistogramEnsemble(heights)
    n_big = 0
    for b in pile.bottom_bonds().tolist()[:8]:
        r = pile.response(b)
        n_big += r.layer_log_max_dy[-1] > 710
        ens_full.add(r)
        s = lean.response(b, heights=heights)
        assert s.histogram.equal_counts(displacement_histogram(r, heights))
        ens_stream.add(s)
    assert n_big > 0
    assert ens_stream.histogram.equal_counts(ens_full.histogram)
    assert ens_full.histogram.nonfinite.sum() == 0
    with pytest.raises(InvalidInputError):
        DisplacementHistogramEnsemble([0, 1]).add(lean.response(0, heights=[0]))
    with pytest.raises(RigidityError):
        DisplacementHistogramEnsemble([0]).add(lean.response(0))


def test_elastic_and_exact_responses_carry_histograms():
    ov = TriangularPile(6, width=6, overconstraint=0.3, seed=2)
    r = ov.response(0, heights=[0, 5], bins=EDGES)
    assert r.histogram.equal_counts(displacement_histogram(r, [0, 5], EDGES))
    ex = TriangularPile(6, seed=1).response(1, precision="exact", heights=[2])
    assert ex.histogram.equal_counts(displacement_histogram(ex, [2]))


def test_stream_options_validation():
    pile = TriangularPile(6, seed=0)
    with pytest.raises(InvalidInputError):
        pile.response(0, heights=[6])
    with pytest.raises(InvalidInputError):
        pile.response(2 * pile.width, streaming=True, heights=[5])   # layer 1 + 5 > 5
    with pytest.raises(InvalidInputError):
        pile.response(0, bins=EDGES)
    with pytest.raises(InvalidNetworkTypeError):
        pile.response(0, heights=[0.5])
    with pytest.raises(InvalidInputError):
        pile.response(0, heights=[0], bins=[1.0, 0.0])
    with pytest.raises(InvalidInputError, match="TriangularPile"):
        LeanPile(4, weight=np.ones(16))
    with pytest.raises(InvalidInputError, match="TriangularPile"):
        LeanPile(4, overconstraint=0.1)
    with pytest.raises(InvalidInputError):
        LeanPile(4, store="field")
    with pytest.raises(InvalidInputError):
        LeanPile(4, checkpoint_layers=2)
    with pytest.raises(InvalidInputError):
        LeanPile(4, store="checkpoints", checkpoint_layers=0)
    with pytest.raises(InvalidInputError):
        LeanPile(4, seed=0).response(0, heights=[4])
