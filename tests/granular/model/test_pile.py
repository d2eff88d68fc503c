""":mod:`granular.model.pile`: the triangular pile, checked against independent references.

References: the pebble game (counts), the rigidity matrix (equilibrium of the
top-down forces), a sparse solve of ``R u = e_b`` (the propagation), the
pure-Python rational implementation in :mod:`granular.model._rational` (written on
``(t, c)`` coordinates), and :func:`rigidity.solve_elastic`.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import Response, TriangularPile
from granular.testing import direct_response, pile_parameters, piles
from rigidity import decompose, rigidity_matrix, solve_elastic
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError, RigidityError
from rigidity.testing.strategies import budget

SQ = math.sqrt(3) / 2


# ------------------------------------------------------------------ structure
@settings(max_examples=budget(40))
@given(piles())
def test_geometry_and_layout(pile):
    net = pile.network()
    H, W = pile.H, pile.width
    assert net.n_sites == (H + 1) * W and pile.n_bonds == 2 * H * W
    np.testing.assert_allclose(net.bond_lengths(), 1.0, rtol=0, atol=1e-12)
    ends = pile.bonds()
    # upper ends: every pile site exactly twice; lower ends one row below
    assert np.array_equal(np.bincount(ends[:, 0], minlength=pile.n_sites)[: H * W],
                          np.full(H * W, 2))
    vec = net.bond_vectors()
    assert np.all(vec[:, 1] < 0)
    pos = net.positions
    assert np.all(pos[net.pinned, 1] < 0) and np.all(pos[: H * W, 1] >= 0)
    assert set(pile.bottom_bonds().tolist()) == set(
        np.flatnonzero(pile.layer[ends[:, 0]] == 0).tolist())
    for b in range(pile.n_bonds):
        i, d = pile.bond_site_direction(b)
        assert i == ends[b, 0]
        expect = {0: (0.0, -1.0), 1: (-SQ, -0.5), 2: (SQ, -0.5)}[d]
        np.testing.assert_allclose(vec[b], expect, atol=1e-12)
    cfg = pile.config[: H * W]
    support = {0: (1, 2), 1: (0, 2), 2: (0, 1)}
    for i in range(H * W):
        got = tuple(pile.bond_site_direction(b)[1] for b in (2 * i, 2 * i + 1))
        assert got == support[int(cfg[i])]
    assert np.all(pile.config[H * W:] == -1) and np.all(pile.layer[H * W:] == -1)


@settings(max_examples=budget(40))
@given(piles())
def test_isostatic_pebble_game(pile):
    d = decompose(pile.network())
    assert d.n_redundant == 0 and d.dof == 0


@settings(max_examples=budget(25))
@given(pile_parameters(overconstraint=True))
def test_overconstrained_pebble_game(params):
    pile = TriangularPile(**params)
    n_extra = int(pile.extra.sum())
    assert pile.n_bonds == 2 * pile.H * pile.width + n_extra
    d = decompose(pile.network())
    # a rigid isostatic pile plus n_extra bonds: exactly n_extra redundant
    assert d.dof == 0 and d.n_redundant == n_extra
    assert int(d.overconstrained.sum()) >= (3 if n_extra else 0) * min(n_extra, 1)


# -------------------------------------------------------------------- forces
@settings(max_examples=budget(40))
@given(piles())
def test_forces_compressive_and_in_equilibrium(pile):
    f = pile.forces
    assert pile.n_tensile == 0 and np.all(f >= 0)
    R, free = rigidity_matrix(pile.network())
    F = pile.loads()[free].reshape(-1)
    resid = R.T @ f + F
    assert np.abs(resid).max() <= 1e-12 * max(1.0, np.abs(f).max())
    # the floor carries the total weight
    assert math.isclose(-pile.floor_load[:, 1].sum(), pile.weight.sum(), rel_tol=1e-12)


@settings(max_examples=budget(30))
@given(piles(max_H=6, max_width=8))
def test_forces_equal_elastic_solution(pile):
    sol = solve_elastic(pile.network(), 1.0, loads=pile.loads())
    np.testing.assert_allclose(pile.forces, sol.forces, rtol=0,
                               atol=1e-9 * max(1.0, np.abs(sol.forces).max()))


@settings(max_examples=budget(30))
@given(pile_parameters(max_H=10, max_width=10), st.booleans(),
       st.sampled_from(["coin", "R", "L", "S"]))
def test_forces_exact_and_rule(params, integer_weights, tie):
    if integer_weights:
        rng = np.random.default_rng(params["seed"])
        params["weight"] = rng.integers(1, 5, params["H"] * params["width"]).astype(float)
    pile = TriangularPile(**params, tie=tie)
    exact, gx = pile.exact_forces()
    # float64 is exact on the lattice at these sizes (dyadic arithmetic)
    assert [Fraction(x) for x in pile.forces.tolist()] == list(exact)
    u = np.random.default_rng(params["seed"]).random(pile.H * pile.width)
    for i, g in enumerate(gx):
        c = pile.config[i]
        if u[i] < pile.p_S:
            assert c == 0
        elif g > 0:
            assert c == 1
        elif g < 0:
            assert c == 2
        elif tie == "coin":
            assert c == (1 if u[i] < pile.p_S + (1 - pile.p_S) / 2 else 2)
        else:
            assert c == "SRL".index(tie)


def test_tie_default_is_the_coin():
    """The default build is the coin rule, bit for bit (the rule itself is
    checked against exact loads in test_forces_exact_and_rule)."""
    for kw in (dict(H=33, seed=4), dict(H=20, width=8, overconstraint=0.1, seed=2)):
        a, b = TriangularPile(**kw), TriangularPile(**kw, tie="coin")
        assert a.tie == "coin"
        for name in ("config", "choice_forces", "floor_load", "extra"):
            assert np.array_equal(getattr(a, name), getattr(b, name))


def test_tie_rules_differ_only_through_ties():
    # the sites of the top half-level (odd columns of layer H - 1) carry no
    # load from above: all ties, so R/L/S fix their choice
    H, W = 12, 12
    top = slice((H - 1) * W + 1, H * W, 2)
    u = np.random.default_rng(7).random(H * W)[top]
    for tie, code in (("R", 1), ("L", 2), ("S", 0)):
        cfg = TriangularPile(H, width=W, seed=7, tie=tie).config[top]
        assert np.array_equal(cfg, np.where(u < 0.5, 0, code))
    # on the perfect lattice, "S" keeps every load vertical: an all-S pile
    assert np.all(TriangularPile(H, seed=7, tie="S").config[: H * H] == 0)


@settings(max_examples=budget(15))
@given(pile_parameters(max_H=5, max_width=8, overconstraint=True))
def test_overconstrained_forces_elastic(params):
    pile = TriangularPile(**params)
    R, free = rigidity_matrix(pile.network())
    resid = R.T @ pile.forces + pile.loads()[free].reshape(-1)
    assert np.abs(resid).max() <= 1e-9 * max(1.0, np.abs(pile.forces).max())
    assert np.all(pile.choice_forces >= 0)
    r = pile.response(int(pile.bottom_bonds()[0]))
    assert r.precision == "elastic" and r.dy.shape == (pile.n_sites,)
    with pytest.raises(RigidityError):
        pile.response(0, precision="exact")


# ----------------------------------------------------------------- response
@settings(max_examples=budget(40))
@given(piles(max_H=7, max_width=8), st.data())
def test_propagation_equals_sparse_solve(pile, data):
    b = data.draw(st.integers(0, pile.n_bonds - 1))
    r = pile.response(b)
    u = direct_response(pile, b)
    scale = max(1.0, np.abs(u).max())
    np.testing.assert_allclose(r.dy, u[:, 1], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(r.dx, u[:, 0], rtol=0, atol=1e-10 * scale)
    # and elastic.py's convention: stretching = mismatch +1, no force anywhere
    eps = np.zeros(pile.n_bonds)
    eps[b] = 1.0
    sol = solve_elastic(pile.network(), 1.0, mismatch=eps)
    np.testing.assert_allclose(sol.displacements[:, 1], r.dy, rtol=0, atol=1e-8 * scale)


@settings(max_examples=budget(30))
@given(piles(max_H=10, max_width=10), st.data())
def test_exact_float_unscaled_streaming_agree(pile, data):
    b = int(data.draw(st.sampled_from(pile.bottom_bonds().tolist())))
    rf = pile.response(b)
    re = pile.response(b, precision="exact")
    ru = pile.response(b, precision="unscaled")
    rs = pile.response(b, streaming=True)
    X, Y = re.exact
    # float64 is exact here: every value equals the rational one
    assert [Fraction(v) for v in rf.dy.tolist()] == list(Y)
    assert np.array_equal(rf.dy, ru.dy) and np.array_equal(rf.dx, ru.dx)
    assert rs.dy is None and rs.dx is None
    for r in (ru, rs, re):
        assert r.grows == rf.grows
        for name in ("log_Dy", "log_D", "log_max_dy"):
            a, e = getattr(r, name), getattr(rf, name)
            assert (a == e == -math.inf) or math.isclose(a, e, rel_tol=1e-12, abs_tol=1e-12)
    direct = float(np.sum(rf.dy ** 2))
    assert (direct == 0 and rf.log_Dy == -math.inf) or math.isclose(
        rf.log_Dy, math.log(direct), rel_tol=1e-12, abs_tol=1e-12)
    direct_d = float(np.sum(rf.dx ** 2 + rf.dy ** 2))
    assert (direct_d == 0 and rf.log_D == -math.inf) or math.isclose(
        rf.log_D, math.log(direct_d), rel_tol=1e-12, abs_tol=1e-12)
    top = np.abs(rf.dy[pile.layer == pile.H - 1]).max()
    assert rf.grows == (top > 0.5)


@settings(max_examples=budget(20))
@given(pile_parameters(max_H=10, max_width=8), st.booleans())
def test_response_identity_exact(params, integer_weights):
    if integer_weights:
        rng = np.random.default_rng(params["seed"] + 1)
        params["weight"] = rng.integers(1, 9, params["H"] * params["width"]).astype(float)
    pile = TriangularPile(**params)
    exact, _ = pile.exact_forces()
    w = [Fraction(x) for x in pile.weight.tolist()]
    for b in pile.bottom_bonds().tolist():
        _, Y = pile.response(b, precision="exact").exact
        assert exact[b] == sum((wi * y for wi, y in zip(w, Y)), Fraction(0))
    # float64 at small H
    b = int(pile.bottom_bonds()[0])
    dy = pile.response(b).dy
    s = float(np.dot(pile.weight, dy))
    assert math.isclose(s, pile.forces[b], rel_tol=1e-9,
                        abs_tol=1e-9 * float(np.dot(pile.weight, np.abs(dy))))


def test_scaled_beyond_float64_range():
    """Scaled propagation past the float64 range: plain float64 overflows
    (inf) near layer 5000 of this pile, the scaled one does not and agrees
    with it layer by layer wherever the latter is finite."""
    pile = TriangularPile(6000, width=32, seed=7)
    grows = [b for b in pile.bottom_bonds().tolist()
             if pile.response(b, streaming=True).grows]
    assert grows, "no growing response among the bottom bonds"
    b = grows[0]
    rs = pile.response(b, streaming=True)
    ru = pile.response(b, precision="unscaled", streaming=True)
    log_max = math.log(np.finfo(float).max)
    assert math.isfinite(rs.log_Dy) and rs.log_Dy > log_max
    assert not np.all(np.isfinite(ru.layer_log_Dy))  # the reference did overflow
    ok = np.isfinite(ru.layer_log_Dy) & (ru.layer_log_max_dy < log_max - 10)
    assert ok.sum() > 1000
    np.testing.assert_allclose(rs.layer_log_Dy[ok], ru.layer_log_Dy[ok], rtol=1e-12)
    full = pile.response(b)
    assert full.log_Dy == rs.log_Dy
    assert np.array_equal(full.layer_log_Dy, rs.layer_log_Dy)
    HW = pile.H * pile.width
    mant = full.dy_mantissa[:HW]
    assert np.all(np.abs(mant) < 1.0)
    e = np.repeat(full.exponent, pile.width)
    assert np.array_equal(full.dy[:HW], np.ldexp(mant, e))
    assert math.isclose(full.log_max_dy, math.log(np.abs(full.dy).max()), rel_tol=1e-12)


def test_streaming_very_tall_narrow_pile():
    pile = TriangularPile(10000, width=4, seed=3)
    r = pile.response(int(pile.bottom_bonds()[0]), streaming=True)
    assert r.dy is None and r.layer_log_Dy.shape == (10000,)
    assert not math.isnan(r.log_Dy)


@settings(max_examples=budget(20))
@given(piles(max_H=6, max_width=8), st.data())
def test_response_linear_in_dl(pile, data):
    b = data.draw(st.integers(0, pile.n_bonds - 1))
    r1 = pile.response(b)
    r2 = pile.response(b, dl=2.0)
    assert np.array_equal(2 * r1.dy, r2.dy)
    if r1.log_Dy > -math.inf:
        assert math.isclose(r2.log_Dy, r1.log_Dy + 2 * math.log(2), rel_tol=1e-12)


@settings(max_examples=budget(30))
@given(piles(max_H=8, max_width=8), st.data())
def test_growth_does_not_depend_on_the_scale_of_dl(pile, data):
    """``grows`` is a property of ``max |dy| / |dl|``: the same at ``dl = +-2**e``,
    including ``e`` where ``grow_threshold * |dl|`` is subnormal (the scaled
    propagation is still exact there, its mantissas those of ``dl = 1``); at
    ``dl = 2**-1074`` (the threshold underflows to 0; the first layer's halvings
    round) a decision, not a math domain error."""
    b = data.draw(st.integers(0, pile.n_bonds - 1))
    e = data.draw(st.sampled_from([-1074, -1070, -1060, -1023, -1000, 0, 1000]))
    sign = data.draw(st.sampled_from([1.0, -1.0]))
    r1, r2 = pile.response(b), pile.response(b, dl=sign * math.ldexp(1.0, e))
    if e == -1074:
        assert isinstance(r2.grows, bool)
        return
    assert np.array_equal(sign * r1.dy_mantissa, r2.dy_mantissa)
    assert r2.grows == r1.grows


# -------------------------------------------------------------- conventions
def test_seed_reproducible_and_fraction_of_dying():
    a, b = TriangularPile(40, seed=11), TriangularPile(40, seed=11)
    assert np.array_equal(a.config, b.config) and np.array_equal(a.forces, b.forces)
    grows = [a.response(x, streaming=True).grows for x in a.bottom_bonds().tolist()]
    frac = np.mean(grows)
    assert 0.25 < frac < 0.75  # pile-model.md: about half die out


def test_p_S_extremes():
    assert np.all(TriangularPile(6, p_S=1.0, seed=0).config[:36] == 0)
    cfg = TriangularPile(6, p_S=0.0, seed=0).config[:36]
    assert not np.any(cfg == 0)


def test_repr_and_frozen():
    pile = TriangularPile(4, seed=0)
    r = pile.response(0)
    assert isinstance(r, Response) and "log_Dy" in repr(r) and "TriangularPile(H=4" in repr(pile)
    with pytest.raises(AttributeError):
        r.grows = True
    with pytest.raises(ValueError):
        r.dy[0] = 1.0
    with pytest.raises(ValueError):
        pile.forces[0] = 1.0


@pytest.mark.parametrize("kwargs, exc", [
    (dict(H=0), InvalidNetworkError),
    (dict(H=2.5), InvalidNetworkError),
    (dict(H=4, width=5), InvalidNetworkError),
    (dict(H=4, width=2), InvalidNetworkError),
    (dict(H=4, width=4.0), InvalidNetworkTypeError),
    (dict(H=4, p_S=1.5), InvalidNetworkError),
    (dict(H=4, overconstraint=-0.1), InvalidNetworkError),
    (dict(H=4, weight=-1.0), InvalidNetworkError),
    (dict(H=4, weight=np.ones(3)), InvalidNetworkError),
    (dict(H=4, geometry="generic", perturbation=0.5), RigidityError),
    (dict(H=4, geometry="square"), InvalidNetworkError),
    (dict(H=4, tie="coin flip"), InvalidNetworkError),
    (dict(H=4, tie="R", geometry="generic"), InvalidNetworkError),
])
def test_validation(kwargs, exc):
    with pytest.raises(exc):
        TriangularPile(**kwargs)


def test_response_validation():
    pile = TriangularPile(4, seed=0)
    with pytest.raises(InvalidNetworkError):
        pile.response(pile.n_bonds)
    with pytest.raises(InvalidNetworkTypeError):
        pile.response(1.0)
    with pytest.raises(InvalidNetworkError):
        pile.response(0, precision="double")
    with pytest.raises(InvalidNetworkError):
        pile.response(0, precision="exact", streaming=True)


def test_package_exports():
    """Everything in ``granular.__all__`` is importable from the package and
    is the object of its home module (the scene runner loaded on first use)."""
    import importlib

    import granular
    homes = {"TriangularPile": "model.pile", "Response": "model.response",
             "LeanPile": "model.lean", "DisplacementHistogram": "model.histogram",
             "DisplacementHistogramEnsemble": "model.histogram",
             "displacement_histogram": "model.histogram",
             "stress_distribution": "observables.stress",
             "exponential_tail_slope": "observables.stress",
             "response_identity": "observables.identity", "run_scene": "study.run",
             "SceneError": "exceptions", "SweepError": "exceptions"}
    errors = {"InvalidInputError", "MemoryLimitError"}      # rigidity's, re-exported
    assert set(granular.__all__) == set(homes) | {"observables"} | errors
    for name, home in homes.items():
        assert getattr(granular, name) is getattr(importlib.import_module(f"granular.{home}"),
                                                  name)
    namespace = {}
    exec("from granular import *", namespace)
    assert set(granular.__all__) <= set(namespace) and set(granular.__all__) <= set(dir(granular))
    with pytest.raises(AttributeError):
        _ = granular.no_such_name


def test_float_growth_ties_are_decided_exactly_on_the_lattice():
    """A float top-layer max equal to the threshold is re-decided in exact
    arithmetic (strictly above: False), and agrees with precision="exact"."""
    from granular.model.response import classify_growth
    pile = TriangularPile(12, seed=3)
    checked = 0
    for b in pile.bottom_bonds().tolist():
        r = pile.response(b)
        top = float(np.abs(r.dy[: pile.H * pile.width].reshape(pile.H, -1)[-1]).max())
        if top == 0:
            continue
        for thr in (top, top * (1 - 1e-15), top * (1 + 1e-15)):
            got = pile.response(b, grow_threshold=thr).grows
            exact = pile.response(b, grow_threshold=thr, precision="exact").grows
            assert got is exact and got is (top > thr)
            # the raw float test would be a guess: the window calls it a tie
            assert classify_growth(top, thr, 1e-12 * thr) is None
        checked += 1
    assert checked > 0
