""":mod:`rigidity.mechanics.stiffness`: load stresses, self stresses and ``k -> lambda k``.

References are the 50-digit mpmath solves of :class:`naive.MPElastic`.
Tolerances are ``C * kappa * eps`` relative to the largest exact value
(``kappa`` the condition number of the stiffness matrix ``R^T K R`` on the
complement of its null space, ``eps`` the float64 machine epsilon,
``C = 100``), as justified in ``test_elastic.py``.
"""

from __future__ import annotations

import naive
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from naive import rel_err

from rigidity import (
    Network,
    StiffnessScaling,
    decompose,
    rigidity_matrix,
    solve_elastic,
    stiffness_scaling,
)
from rigidity.exceptions import InvalidNetworkError
from rigidity.lattices import triangular_lattice
from rigidity.testing.strategies import budget, elastic_problems

EPS = np.finfo(np.float64).eps
C = 100.0



def mode_of(net):
    return {0: "free", 1: "floppy"}.get(net.pinned.size, "pinned")


def oracle(net, k, eps=None, F=None, mode=None):
    return naive.MPElastic(net.positions, net.bonds, net.pinned, k, eps, F, box=net.box,
                           mode=mode or mode_of(net))


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


# A braced square (K4) on a pinned base (its bond 0-1 joins the two pinned
# sites), with two more sites attached isostatically (sites 4 and 5)
POS = [[0, 0], [1, 0], [1.1, 0.95], [-0.05, 1.0], [2.0, 1.4], [2.2, 0.5]]
BONDS = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3], [2, 4], [4, 5], [5, 1], [5, 2]]


def braced(pinned=(0, 1)):
    return Network(POS, BONDS, pinned=list(pinned))


EPS_B = np.array([0.004, 0.01, -0.003, 0.0, 0.006, -0.002, 0.02, -0.01, 0.03, 0.005])
K_B = np.array([1.0, 1.2, 0.8, 1.5, 2.0, 0.9, 1.1, 1.3, 0.7, 1.0])
LOADS = np.zeros((6, 2))
LOADS[[2, 3, 4, 5]] = [[0.0, -1.0], [0.2, -1.0], [0.0, -0.5], [-0.1, -0.5]]


# ------------------------------------------------------------ known cases
def test_self_stress_only_on_overconstrained_bonds():
    net = braced()
    s = stiffness_scaling(net, K_B, EPS_B, LOADS)
    over = s.decomposition.overconstrained
    assert over[:6].all() and not over[6:].any()
    assert np.all(s.f_self[~over] == 0.0)  # exactly
    o = oracle(net, K_B, EPS_B)
    assert rel_err(s.f_self, o.f) <= C * o.kappa * EPS
    # bond 0 joins the two pinned sites: it carries k eps, into the ground
    assert s.f_self[0] == K_B[0] * EPS_B[0]
    oL = oracle(net, K_B, None, LOADS)
    assert rel_err(s.f_load, oL.f) <= C * oL.kappa * EPS
    assert s.self_stress_residual <= C * o.kappa * EPS


def test_critical_scale_and_bond():
    net = braced()
    s = stiffness_scaling(net, K_B, EPS_B, LOADS)
    # independent evaluation of the definition
    cand = [(-fl / fs, b) for b, (fl, fs) in enumerate(zip(s.f_load, s.f_self))
            if fs < 0 and fl > 0]
    lam, bond = min(cand)
    assert s.critical_scale == lam and s.critical_bond == bond
    f = s.forces(np.array([0.0, lam * (1 - 1e-9), lam, lam * (1 + 1e-6)]))
    compressed = f[0] > 0
    assert np.all(f[1][compressed] > 0)  # nothing has turned yet
    assert abs(f[2, bond]) <= 1e-12 * np.abs(f[0]).max()
    assert f[3, bond] < 0
    # a fresh solve at that stiffness agrees that the bond just goes slack
    fresh = solve_elastic(net, lam * K_B, EPS_B, LOADS).forces
    assert abs(fresh[bond]) <= C * oracle(net, K_B).kappa * EPS * np.abs(fresh).max()


def test_tensile_limit():
    net = braced()
    s = stiffness_scaling(net, K_B, EPS_B, LOADS)
    big = s.forces(1e100)
    assert np.array_equal(s.tensile_limit, big < 0)
    # isostatic bonds keep their load stress for ever
    assert np.array_equal(s.tensile_limit[6:], s.f_load[6:] < 0)


def test_zero_self_stress_within_tolerance_uses_load_sign():
    net = braced()
    eps = EPS_B.copy()
    eps[:6] = 0.0  # no mismatch in the overconstrained region
    s = stiffness_scaling(net, K_B, eps, LOADS)
    assert np.all(s.f_self == 0.0)
    assert s.critical_scale == np.inf and s.critical_bond == -1
    assert np.array_equal(s.tensile_limit, s.f_load < 0)
    assert s.self_stress_residual == 0.0


def test_isostaticity_definition():
    net = braced()
    s = stiffness_scaling(net, K_B, EPS_B, LOADS)
    assert s.isostaticity == pytest.approx(rms(K_B * EPS_B) / rms(s.f_load), rel=1e-12)
    # I scales as lambda (the load stresses do not change)
    s2 = stiffness_scaling(net, 8.0 * K_B, EPS_B, LOADS)
    assert s2.isostaticity == pytest.approx(8.0 * s.isostaticity, rel=1e-12)
    # for equal stiffnesses rms(f_self) <= rms(k eps)
    s3 = stiffness_scaling(net, 1.0, EPS_B, LOADS)
    assert rms(s3.f_self) <= rms(EPS_B)


def test_isostaticity_limits():
    net = braced()
    assert stiffness_scaling(net, 1.0, EPS_B).isostaticity == np.inf
    assert stiffness_scaling(net, 1.0, None, LOADS).isostaticity == 0.0
    assert np.isnan(stiffness_scaling(net, 1.0).isostaticity)


def test_forces_vectorised():
    s = stiffness_scaling(braced(), K_B, EPS_B, LOADS)
    lam = np.array([[1e-12, 1.0], [3.5, 1e16]])
    f = s.forces(lam)
    assert f.shape == (2, 2, len(BONDS))
    for idx in np.ndindex(lam.shape):
        assert np.array_equal(f[idx], s.forces(lam[idx]))
        assert np.array_equal(f[idx], s.f_load + lam[idx] * s.f_self)
    assert s.forces(0.0).tolist() == s.f_load.tolist()


def test_regions_sharing_a_pivot_and_floppy_hinge():
    """Two K4s sharing site 2: two regions, a hinge (one floppy mode); the
    full mismatch-only solve (MINRES) agrees with the region solves."""
    P = [[0, 0], [1, 0], [1.1, 1], [0, 1.2], [2, 0.3], [2.2, 1.4], [1.5, 2]]
    B = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3], [2, 4], [4, 5], [5, 6], [6, 2],
         [2, 5], [4, 6]]
    net = Network(P, B, pinned=[0, 1])
    d = decompose(net)
    assert d.n_regions == 3 and d.n_floppy == 1  # the pinned-pinned bond is one
    rng = np.random.default_rng(3)
    eps = 0.01 * rng.standard_normal(len(B))
    s = stiffness_scaling(net, 1.0, eps, decomposition=d)
    o = oracle(net, 1.0, eps, mode="floppy")
    assert rel_err(s.f_self, o.f) <= C * o.kappa * EPS
    full = solve_elastic(net, 1.0, eps)
    assert full.method == "shifted"
    assert rel_err(s.f_self, full.forces) <= C * o.kappa * EPS


def test_region_with_one_pinned_site():
    net = Network(POS[:4], BONDS[:6], pinned=[3])
    s = stiffness_scaling(net, K_B[:6], EPS_B[:6])
    o = oracle(net, K_B[:6], EPS_B[:6], mode="floppy")
    assert rel_err(s.f_self, o.f) <= C * o.kappa * EPS


def test_periodic_winding_region():
    rng = np.random.default_rng(11)
    lat = triangular_lattice(4)
    pos = lat.positions + 0.05 * rng.standard_normal(lat.positions.shape)
    net = Network(pos, lat.bonds, box=lat.box)
    eps = 0.01 * rng.standard_normal(net.n_bonds)
    s = stiffness_scaling(net, 1.0, eps)
    o = oracle(net, 1.0, eps, mode="floppy")
    assert rel_err(s.f_self, o.f) <= C * o.kappa * EPS
    # a periodic self stress need not have a tensile bond: uniform compression
    s2 = stiffness_scaling(lat, 1.0, np.full(lat.n_bonds, 0.01))
    assert np.all(s2.f_self > 0)


def test_result_is_frozen_and_read_only():
    s = stiffness_scaling(braced(), K_B, EPS_B, LOADS)
    assert isinstance(s, StiffnessScaling)
    for a in (s.f_load, s.f_self, s.tensile_limit):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 0
    with pytest.raises(AttributeError):
        s.critical_scale = 1.0
    assert repr(s).startswith("StiffnessScaling(n_bonds=10, n_overconstrained=6, critical_scale=")


# ------------------------------------------------------------- properties
@settings(max_examples=budget(50))
@given(elastic_problems(max_sites=8, max_extra=3, pinned="maybe"))
def test_self_stress_in_left_null_space(p):
    """(a) f_self balances by itself, vanishes off the overconstrained bonds
    and equals the full mismatch-only solve (mpmath)."""
    net = p.network
    s = stiffness_scaling(net, p.stiffness, p.mismatch, p.loads)
    d = s.decomposition
    assert np.all(s.f_self[~d.overconstrained] == 0.0)
    o = oracle(net, p.stiffness, p.mismatch)
    tol = C * o.kappa * EPS
    assert s.self_stress_residual <= tol
    R, _ = rigidity_matrix(net)
    assert np.abs(R.T @ s.f_self).max(initial=0) <= tol * max(np.abs(s.f_self).max(initial=0), 1)
    assert rel_err(s.f_self, o.f, np.abs(p.stiffness * p.mismatch).max()) <= tol
    if d.n_redundant == 0:
        assert np.all(s.f_self == 0.0)


@settings(max_examples=budget(60))
@given(elastic_problems(min_sites=4, max_sites=9, max_extra=4, pinned="never"))
def test_free_standing_self_stress_has_a_tensile_bond(p):
    """(b) The paper's lemma: a bounded overconstrained network with generic
    mismatches has f_self < 0 somewhere (and > 0 somewhere)."""
    net = p.network
    d = decompose(net)
    assume(d.n_redundant > 0)
    s = stiffness_scaling(net, p.stiffness, p.mismatch, decomposition=d)
    kappa = naive.stiffness_condition(net.positions, net.bonds, None, p.stiffness)
    top = np.abs(s.f_self).max()
    assert top > 0
    noise = C * kappa * EPS * top
    assert s.f_self.min() < -noise and s.f_self.max() > noise
    assert s.tensile_limit.any()
    # the virial identity behind it: sum_b f_b l_b = 0 for a free body
    fl = s.f_self * net.bond_lengths()
    assert abs(fl.sum()) <= C * kappa * EPS * np.abs(fl).sum()


@settings(max_examples=budget(50))
@given(elastic_problems(max_sites=8, max_extra=3, pinned="maybe"),
       st.floats(-3, 3).map(lambda x: 10.0 ** x), st.integers(-20, 20))
def test_forces_match_fresh_solves(p, lam, j):
    """(c) forces(lambda) equals a fresh solve at stiffness lambda k; load
    stresses do not change with lambda, self stresses scale linearly
    (exactly, bit for bit, for lambda a power of two)."""
    net, k, eps, F = p
    s = stiffness_scaling(net, k, eps, F)
    kappa = naive.stiffness_condition(net.positions, net.bonds, net.pinned, k)
    tol = C * kappa * EPS
    load_scale = max(np.abs(s.f_load).max(initial=0), np.abs(F).max(initial=0))
    self_scale = lam * np.abs(k * eps).max(initial=0)  # f_self may vanish
    fresh = solve_elastic(net, lam * k, eps, F).forces
    assert np.abs(s.forces(lam) - fresh).max(initial=0) <= tol * (load_scale + self_scale)
    load = solve_elastic(net, lam * k, None, F).forces
    assert np.abs(load - s.f_load).max(initial=0) <= tol * load_scale
    self_ = solve_elastic(net, lam * k, eps).forces
    assert np.abs(self_ - lam * s.f_self).max(initial=0) <= tol * self_scale
    two = 2.0 ** j
    s2 = stiffness_scaling(net, two * k, eps, F)
    assert np.array_equal(s2.f_self, two * s.f_self)
    if s.load_solution.method == "direct":
        assert np.array_equal(s2.f_load, s.f_load)
    else:
        assert np.abs(s2.f_load - s.f_load).max(initial=0) <= tol * load_scale
    if np.isfinite(s.critical_scale):
        assert s2.critical_scale == pytest.approx(s.critical_scale / two, rel=1e-12)


@settings(max_examples=budget(25))
@given(elastic_problems(min_sites=4, max_sites=8, max_extra=3, pinned="maybe",
                        mismatch_scale=0.1))
def test_split_keeps_load_stresses_at_huge_stiffness(p):
    """(d) At lambda = 1e16 the split keeps f_load to about kappa eps; a
    single solve at stiffness 1e16 k loses it in the rounding of the self
    stresses (1e16 times larger)."""
    net, k, eps, F = p
    assume(net.pinned.size != 1)
    d = decompose(net)
    assume(d.n_redundant > 0)
    oL = oracle(net, k, None, F)
    oS = oracle(net, k, eps, None)
    fl = np.abs(oL.f).max()
    assume(fl > 0 and np.abs(oS.f).max() > 1e-6 * fl)
    lam = 1e16
    s = stiffness_scaling(net, k, eps, F, decomposition=d)
    split_err = np.abs(s.f_load - oL.f).max() / fl
    assert split_err <= C * oL.kappa * EPS
    naive_f = solve_elastic(net, lam * k, eps, F, decomposition=d).forces
    mp = oS.mp  # the oracle's 50-digit context (the global one has 15 digits)
    lm = mp.mpf(lam)
    naive_err = float(max(abs(mp.mpf(float(x)) - lm * a - b)
                          for x, a, b in zip(naive_f, oS.f_mp, oL.f_mp))) / fl
    assert naive_err > 1e-8
    assert naive_err > 1e3 * max(split_err, EPS)


# ------------------------------------------------------------- validation
def test_scale_negative():
    s = stiffness_scaling(braced(), K_B, EPS_B, LOADS)
    with pytest.raises(InvalidNetworkError, match=r"scale must be finite and >= 0; got -1.0"):
        s.forces(-1.0)


def test_scale_nan():
    s = stiffness_scaling(braced(), K_B, EPS_B, LOADS)
    with pytest.raises(InvalidNetworkError, match=r"scale must be finite and >= 0; got nan"):
        s.forces([1.0, np.nan])


def test_bad_zero_rtol():
    with pytest.raises(InvalidNetworkError, match=r"zero_rtol must be a number in \[0, 1\)"):
        stiffness_scaling(braced(), 1.0, zero_rtol=2.0)


def test_bad_method():
    with pytest.raises(InvalidNetworkError, match="method must be one of"):
        stiffness_scaling(braced(), 1.0, method="lu")


def test_bad_stiffness():
    with pytest.raises(InvalidNetworkError, match=r"stiffness must be > 0; bond 3 has -2.0"):
        stiffness_scaling(braced(), [1, 1, 1, -2, 1, 1, 1, 1, 1, 1])


def test_bad_mismatch_length():
    with pytest.raises(InvalidNetworkError, match=r"mismatch must be a scalar or have shape \(10"):
        stiffness_scaling(braced(), 1.0, [0.0, 0.1])


def test_bad_decomposition():
    with pytest.raises(InvalidNetworkError, match="decomposition is of a network with"):
        stiffness_scaling(braced(), 1.0, decomposition=decompose(braced(pinned=[0])))
