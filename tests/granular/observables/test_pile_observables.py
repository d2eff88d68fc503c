""":mod:`granular.observables` against independent references: numpy
histograms of the full float64 field, exact big-integer logs of the dyadic
displacements beyond float64, direct loops over responses and bonds, and exact
rationals for the response identity."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.observables import (
    DEFAULT_LOG_BINS,
    DisplacementHistogramEnsemble,
    displacement_histogram,
    exponential_tail_slope,
    response_identities,
    response_identity,
    response_statistics,
    stress_distribution,
)
from granular.testing import pile_parameters, piles
from rigidity.exceptions import (
    InvalidInputError,
    InvalidNetworkError,
    InvalidNetworkTypeError,
    RigidityError,
)
from rigidity.testing.strategies import budget

# edges chosen off the logs of small dyadic numbers, so no value sits on an edge
EDGES = np.linspace(-30.123, 80.456, 137)


def reference_counts(dy, edges):
    """np.histogram of ln|dy| for each sign, plus zeros, below and above."""
    out = {}
    for name, sel in (("positive", dy > 0), ("negative", dy < 0)):
        lg = np.log(np.abs(dy[sel]))
        out[name] = np.histogram(lg, edges)[0]
        out[name + "_below"] = int((lg < edges[0]).sum())
        out[name + "_above"] = int((lg > edges[-1]).sum())
    out["zeros"] = int((dy == 0).sum())
    return out


def check_against_reference(h, j, dy, edges):
    ref = reference_counts(dy, edges)
    assert np.array_equal(h.positive[j], ref["positive"])
    assert np.array_equal(h.negative[j], ref["negative"])
    assert h.zeros[j] == ref["zeros"]
    assert h.below[j].tolist() == [ref["positive_below"], ref["negative_below"]]
    assert h.above[j].tolist() == [ref["positive_above"], ref["negative_above"]]
    assert h.nonfinite[j] == 0


# ---------------------------------------------------------------- P_h(dy)
@settings(max_examples=budget(30))
@given(piles(max_H=12, max_width=12), st.data(), st.sampled_from(["float", "unscaled", "exact"]))
def test_histogram_counts_and_numpy_reference(pile, data, precision):
    b = data.draw(st.sampled_from(pile.bottom_bonds().tolist()))
    r = pile.response(b, precision=precision)
    heights = np.arange(pile.H)
    h = displacement_histogram(r, heights, bins=EDGES)
    assert np.array_equal(h.total, np.full(pile.H, pile.width))
    for j, k in enumerate(heights):
        check_against_reference(h, j, np.asarray(r.dy)[pile.layer == k], EDGES)
    assert h.positive.flags.writeable is False and "DisplacementHistogram(" in repr(h)


@settings(max_examples=budget(20))
@given(piles(max_H=12, max_width=12), st.data())
def test_add_field_equals_add_response(pile, data):
    """A float response's dy given as a plain array bins exactly as the response."""
    b = data.draw(st.sampled_from(pile.bottom_bonds().tolist()))
    r = pile.response(b, precision="unscaled")
    heights = np.arange(pile.H)
    a = DisplacementHistogramEnsemble(heights, EDGES).add(r).histogram
    f = DisplacementHistogramEnsemble(heights, EDGES).add_field(np.asarray(r.dy), pile.width)
    assert f.histogram.equal_counts(a)
    for j, k in enumerate(heights):
        check_against_reference(f.histogram, j, np.asarray(r.dy)[pile.layer == k], EDGES)


def test_add_field_validation():
    ens = DisplacementHistogramEnsemble([0, 2], EDGES)
    with pytest.raises(InvalidInputError):
        ens.add_field(np.zeros(6), 0)
    with pytest.raises(InvalidInputError):
        ens.add_field(np.zeros(7), 2)
    with pytest.raises(InvalidInputError):
        ens.add_field(np.zeros(4), 2)       # 2 layers: height 2 is beyond
    with pytest.raises(InvalidNetworkTypeError):
        ens.add_field(np.zeros((3, 2)), 2)
    with pytest.raises(InvalidNetworkTypeError):
        ens.add_field(np.array(["a"] * 6), 2)
    assert ens.n_samples == 0


def test_histogram_default_bins_medium_pile():
    pile = TriangularPile(300, seed=5)
    r = next(r for r in (pile.response(int(b)) for b in pile.bottom_bonds()) if r.grows)
    heights = [0, 10, 100, 299]
    h = displacement_histogram(r, heights)
    assert h.edges is DEFAULT_LOG_BINS or np.array_equal(h.edges, DEFAULT_LOG_BINS)
    assert np.array_equal(h.total, np.full(4, pile.width))
    for j, k in enumerate(heights):
        check_against_reference(h, j, np.asarray(r.dy)[pile.layer == k], DEFAULT_LOG_BINS)


def test_histogram_beyond_float64():
    """|dy| up to ~e^830: binned from mantissa/exponent, checked against the
    exact logs of the dyadic values m 2^e computed with Python integers."""
    pile = TriangularPile(12000, width=32, seed=7)
    b = next(b for b in pile.bottom_bonds().tolist() if pile.response(b, streaming=True).grows)
    r = pile.response(b)
    k_top = pile.H - 1
    assert r.layer_log_max_dy[k_top] > 710  # beyond float64
    heights = [100, 3000, 9000, k_top]
    h = displacement_histogram(r, heights)
    assert np.array_equal(h.total, np.full(4, pile.width)) and h.nonfinite.sum() == 0
    for j, k in enumerate(heights):
        m = r.dy_mantissa[k * pile.width:(k + 1) * pile.width]
        e = int(r.exponent[k])
        zero = 0
        pos = np.zeros(DEFAULT_LOG_BINS.size - 1, int)
        neg = np.zeros(DEFAULT_LOG_BINS.size - 1, int)
        for x in m.tolist():
            if x == 0:
                zero += 1
                continue
            q = Fraction(abs(x)) * Fraction(2) ** e   # exact dyadic value
            lg = math.log(q.numerator) - math.log(q.denominator)
            i = int(np.searchsorted(DEFAULT_LOG_BINS, lg, side="right") - 1)
            (pos if x > 0 else neg)[i] += 1
        assert np.array_equal(h.positive[j], pos) and np.array_equal(h.negative[j], neg)
        assert h.zeros[j] == zero
    # the largest |dy| of the top layer lands in the bin of layer_log_max_dy
    top_bin = int(np.searchsorted(DEFAULT_LOG_BINS, r.layer_log_max_dy[k_top], side="right") - 1)
    both = h.positive[3] + h.negative[3]
    assert both[top_bin] > 0 and both[top_bin + 1:].sum() == 0


def test_ensemble_equals_histogram_of_concatenation():
    pile = TriangularPile(40, width=24, seed=3)
    heights = np.array([0, 1, 7, 39])
    ens = DisplacementHistogramEnsemble(heights, EDGES)
    parts = {k: [] for k in heights.tolist()}
    single = None
    for b in pile.bottom_bonds().tolist():
        r = pile.response(b)
        ens.add(r)
        one = displacement_histogram(r, heights, EDGES)
        single = one if single is None else single + one
        for k in parts:
            parts[k].append(np.asarray(r.dy)[pile.layer == k])
    h = ens.histogram
    n = pile.bottom_bonds().size
    assert h.n_samples == n and np.array_equal(h.total, np.full(4, n * pile.width))
    for j, k in enumerate(heights.tolist()):
        check_against_reference(h, j, np.concatenate(parts[k]), EDGES)
    assert np.array_equal(single.positive, h.positive) and np.array_equal(single.zeros, h.zeros)
    assert h.zeros.sum() > 0  # dying responses are exactly zero high up: counted, not dropped


def test_histogram_nonfinite_counted_and_validation():
    pile = TriangularPile(8, seed=1)
    r = pile.response(0)
    bad = np.asarray(r.dy).copy()
    bad[8] = np.nan
    bad[9] = np.inf
    fake = type(r)(**{**{f: getattr(r, f) for f in r.__dataclass_fields__},
                      "dy": bad, "dy_mantissa": None})
    h = displacement_histogram(fake, [1])
    assert h.nonfinite.tolist() == [2] and h.total.tolist() == [8]
    with pytest.raises(RigidityError):
        displacement_histogram(pile.response(0, streaming=True), [0])
    with pytest.raises(InvalidInputError):
        displacement_histogram(r, [8])
    with pytest.raises(InvalidInputError):
        displacement_histogram(r, [0], bins=[1.0, 0.0])
    with pytest.raises(InvalidNetworkTypeError):
        displacement_histogram(r, [0.5])
    with pytest.raises(InvalidInputError):
        displacement_histogram(r, [0]) + displacement_histogram(r, [1])


# ----------------------------------------------------------------- stress
@settings(max_examples=budget(25))
@given(pile_parameters(max_H=10, max_width=10))
def test_stress_distribution_direct_loop(params):
    pile = TriangularPile(**params)
    edges = np.linspace(0, 4, 17)
    s = stress_distribution(pile, bins=edges)
    ends, f, W, H = pile.bonds(), pile.forces, pile.width, pile.H
    for j, d in enumerate(s.depths.tolist()):
        sel = [b for b in range(pile.n_bonds) if ends[b, 0] // W == H - 1 - d]
        x = f[sel] / np.mean(f[sel])
        assert math.isclose(s.mean[j], 1.0, rel_tol=1e-12)
        assert math.isclose(np.mean(x), 1.0, rel_tol=1e-12)
        assert np.array_equal(s.counts[j], np.histogram(x, edges)[0])
        assert s.below[j] == (x < 0).sum() and s.above[j] == (x > 4).sum()
        assert s.n_bonds[j] == len(sel)


def test_stress_distribution_overconstrained_and_tail():
    pile = TriangularPile(8, overconstraint=0.3, seed=2)
    s = stress_distribution(pile, depths=[0, 7])
    assert np.allclose(s.mean, 1.0, rtol=1e-12)
    ends = pile.bonds()
    assert s.n_bonds[1] == int((ends[:, 0] // pile.width == 0).sum())
    big = stress_distribution(TriangularPile(200, seed=0), depths=np.arange(100, 200))
    slope = exponential_tail_slope(big, x_min=1.5)
    assert math.isfinite(slope) and slope > 0  # P decays at large f/<f>
    assert np.allclose(big.mean, 1.0, rtol=1e-12) and "StressDistribution(" in repr(big)
    with pytest.raises(InvalidNetworkError):
        stress_distribution(pile, depths=[8])


# ------------------------------------------------------ response statistics
@pytest.mark.parametrize("H, width, seed", [(30, 30, 1), (25, 16, 4), (1, 4, 0)])
def test_response_statistics_direct_loop(H, width, seed):
    pile = TriangularPile(H, width=width, seed=seed)
    st_ = response_statistics(pile)
    logs, grows = [], []
    for b in pile.bottom_bonds().tolist():
        r = pile.response(b)   # full field: an independent path
        dy = np.asarray(r.dy)
        d = float(np.dot(dy, dy))
        logs.append(math.log(d) if d > 0 else -math.inf)
        grows.append(bool(np.abs(dy[pile.layer == H - 1]).max() > 0.5))
    logs, grows = np.array(logs), np.array(grows)
    fin = np.isfinite(logs)
    assert st_.n_samples == len(logs) == 2 * width
    assert st_.n_growing == grows.sum() and np.array_equal(st_.grows, grows)
    assert st_.n_zero == (~fin).sum() and st_.n_nonfinite == 0
    assert math.isclose(st_.fraction_growing, grows.mean())
    assert math.isclose(st_.mean_log_Dy, logs[fin].mean(), rel_tol=1e-12, abs_tol=1e-12)
    if grows.any():
        assert math.isclose(st_.mean_log_Dy_growing, logs[fin & grows].mean(), rel_tol=1e-12)
    else:
        assert math.isnan(st_.mean_log_Dy_growing)
    assert "n_zero=" in repr(st_)


def test_response_statistics_counts_zero_responses():
    # search small piles for a bottom bond with D_y = 0 exactly; it must be counted
    for seed in range(200):
        pile = TriangularPile(4, seed=seed, p_S=0.0)
        st_ = response_statistics(pile)
        if st_.n_zero:
            assert np.isneginf(st_.log_Dy).sum() == st_.n_zero
            assert math.isfinite(st_.mean_log_Dy) or st_.n_zero == st_.n_samples
            return
    pytest.skip("no exactly-zero response found")


# ----------------------------------------------------------- the identity
@settings(max_examples=budget(20))
@given(pile_parameters(max_H=10, max_width=8), st.booleans())
def test_identity_exact_every_bottom_bond(params, integer_weights):
    if integer_weights:
        params["weight"] = np.random.default_rng(params["seed"]).integers(
            1, 9, params["H"] * params["width"]).astype(float)
    pile = TriangularPile(**params)
    exact, _ = pile.exact_forces()
    w = [Fraction(x) for x in pile.weight.tolist()]
    for res in response_identities(pile):
        assert res.holds and res.relative_error == 0.0 and res.force == exact[res.bond]
        Y = pile.response(res.bond, precision="exact").exact[1]
        absum = sum((wi * abs(y) for wi, y in zip(w, Y)), Fraction(0))
        if res.force != 0:
            assert res.cancellation == absum / abs(res.force) >= 1
            fl = response_identity(pile, res.bond, precision="float")
            assert math.isclose(fl.log_cancellation, res.log_cancellation, rel_tol=1e-12,
                                abs_tol=1e-12)
            assert fl.relative_error < 1e-9


def test_cancellation_grows_with_H():
    """Exact at small H, then float64 logs (exact enough for Σ W|dy|) up to
    H = 256, where the paper quotes ~10^12."""
    def top(H, precision, n_bonds=None):
        pile = TriangularPile(H, seed=H)
        b = pile.bottom_bonds()[:n_bonds]
        return max(r.log_cancellation for r in response_identities(pile, b, precision)
                   if math.isfinite(r.log_cancellation))
    exact = [top(H, "exact") for H in (6, 12, 24)]
    assert exact[0] < exact[1] < exact[2]
    floats = [top(H, "float", 64) for H in (64, 128, 256)]
    assert exact[2] < floats[0] < floats[1] < floats[2]
    assert floats[2] > math.log(1e8)


def test_identity_validation():
    with pytest.raises(RigidityError):
        response_identity(TriangularPile(4, overconstraint=0.5, seed=0), 0)
    with pytest.raises(InvalidNetworkError):
        response_identity(TriangularPile(4, seed=0), 0, precision="double")
    with pytest.raises(InvalidNetworkError):
        response_identity(TriangularPile(4, seed=0), 10**6)
    r = response_identity(TriangularPile(4, seed=0), 0)
    assert "ResponseIdentity(" in repr(r)
