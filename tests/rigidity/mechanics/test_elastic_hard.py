"""Numerically hard elastic problems against the 50-digit mpmath oracle.

Tolerances are of the form ``C * kappa * EPS`` (``kappa`` the condition
number of ``A = R^T K R`` from the oracle, ``EPS`` float64 epsilon, ``C =
100`` the slack for the O(n) accumulation of roundings in a sparse LU),
the standard forward-error bound of a backward-stable solve, or, where a
better bound holds, the measured-and-explained one stated in the test.
"""

from __future__ import annotations

import naive
import numpy as np
import pytest
from naive import rel_err

from rigidity import Network, rigidity_matrix, solve_elastic, stiffness_scaling
from rigidity._validation import STIFFNESS_RATIO_MAX
from rigidity.exceptions import InvalidNetworkError
from rigidity.lattices import triangular_lattice

EPS = np.finfo(np.float64).eps
C = 100.0


def pinned_lattice(L, seed, jitter=0.05):
    """L x L open triangular lattice, bottom row pinned, jittered (generic)."""
    lat = triangular_lattice(L, periodic=False)
    rng = np.random.default_rng(seed)
    pos = lat.positions + jitter * rng.standard_normal(lat.positions.shape)
    return Network(pos, lat.bonds, pinned=np.arange(L))


def gravity(net):
    F = np.zeros((net.n_sites, 2))
    F[~net.is_pinned, 1] = -1.0
    return F


def oracle(net, k, eps=None, F=None):
    return naive.MPElastic(net.positions, net.bonds, net.pinned, k, eps, F, mode="pinned")


# ------------------------------------------------------------ lambda range
def test_scaled_forces_from_1e_minus12_to_1e16():
    """forces(lambda) = f_load + lambda f_self against the 50-digit
    f_L + lambda f_S: each part is a lambda = 1 solve, so its error is the
    backward-stable bound C kappa EPS times its own scale, whatever lambda;
    the sum then has error <= err(f_L) + lambda err(f_S) + one rounding."""
    net = pinned_lattice(4, seed=3)
    rng = np.random.default_rng(3)
    k = 10.0 ** rng.uniform(-1, 1, net.n_bonds)
    eps = 0.05 * rng.standard_normal(net.n_bonds)
    F = gravity(net)
    oL, oS = oracle(net, k, None, F), oracle(net, k, eps, None)
    s = stiffness_scaling(net, k, eps, F)
    tol = C * oL.kappa * EPS
    assert rel_err(s.f_load, oL.f) <= tol
    assert rel_err(s.f_self, oS.f) <= tol
    mL, mS = np.abs(oL.f).max(), np.abs(oS.f).max()
    for lam in np.logspace(-12, 16, 15):
        exact = oL.f_mp
        got = s.forces(lam)
        err = max(abs(oL.mp.mpf(float(g)) - (a + oL.mp.mpf(float(lam)) * b))
                  for g, a, b in zip(got, exact, oS.f_mp))
        assert float(err) <= tol * (mL + lam * mS) + EPS * (mL + lam * mS)


def test_single_solve_at_large_lambda_loses_the_load_stresses():
    """The naive solve at stiffness 1e16 k: its forces are right to rounding
    of lambda f_S, so the load part f(lambda) - lambda f_S is lost to
    about EPS * lambda max|f_S| / max|f_L| >> 1e-3, while the split's f_load
    stays at C kappa EPS."""
    net = pinned_lattice(4, seed=4)
    rng = np.random.default_rng(4)
    k = 10.0 ** rng.uniform(-1, 1, net.n_bonds)
    eps = 0.1 * rng.standard_normal(net.n_bonds)
    F = gravity(net)
    oL, oS = oracle(net, k, None, F), oracle(net, k, eps, None)
    lam = 1e16
    naive_f = solve_elastic(net, lam * k, eps, F).forces
    mp = oL.mp
    load_part = max(abs(mp.mpf(float(x)) - mp.mpf(lam) * b - a)
                    for x, a, b in zip(naive_f, oL.f_mp, oS.f_mp))
    lost = float(load_part) / np.abs(oL.f).max()
    assert lost > 1e-3
    s = stiffness_scaling(net, k, eps, F)
    assert rel_err(s.f_load, oL.f) <= C * oL.kappa * EPS < 1e-3 * lost


# ------------------------------------------------------- stiffness ratios
@pytest.mark.parametrize("seed", [5, 8])
@pytest.mark.parametrize("ratio", [1e6, 1e10, 1e15, 1e16])
def test_stiffness_ratio_up_to_the_cap(ratio, seed):
    """Stiffnesses log-uniform over [1, ratio] (ratio itself attained) in one
    network.  kappa(A) grows with the ratio (up to ~1e17 here), so the
    generic C kappa EPS bound says nothing at 1e15; the forces are much
    better than kappa suggests because stiff bonds carry what they carry at
    their own scale (the error is relative to max |f|).  The tolerance
    below, C * sqrt(ratio) * EPS, is the measured behaviour with a factor
    >= 10 to spare (see the report); the relative residual is at rounding."""
    net = pinned_lattice(4, seed=seed)
    rng = np.random.default_rng(seed)
    k = 10.0 ** rng.uniform(0, np.log10(ratio), net.n_bonds)
    k[0], k[1] = 1.0, ratio
    eps = 0.01 * rng.standard_normal(net.n_bonds)
    F = gravity(net)
    o = oracle(net, k, eps, F)
    sol = solve_elastic(net, k, eps, F)
    assert sol.relative_residual <= C * EPS
    assert rel_err(sol.forces, o.f) <= C * np.sqrt(ratio) * EPS
    soft = k < 1e3  # the soft bonds keep full relative accuracy at their own scale
    assert np.abs(sol.forces - o.f)[soft].max() <= C * EPS * np.abs(o.f[soft]).max()


def test_stiffness_ratio_above_the_cap_is_refused():
    net = pinned_lattice(3, seed=6)
    k = np.ones(net.n_bonds)
    k[0] = 10 * STIFFNESS_RATIO_MAX
    with pytest.raises(InvalidNetworkError, match="stiffness ratio"):
        solve_elastic(net, k, loads=gravity(net))
    with pytest.raises(InvalidNetworkError, match="stiffness_scaling"):
        stiffness_scaling(net, k, loads=gravity(net))


# ------------------------------------------------------ nearly floppy
@pytest.mark.parametrize("theta", [1e-3, 1e-5, 1e-7])
def test_nearly_collinear_overconstrained_site(theta):
    """A free site held by three nearly collinear bars (at angles of order
    theta from the x axis; an overconstrained site: one self stress), so its
    vertical stiffness is ~ theta^2: kappa ~ 1/theta^2 (1e6 .. 1e14).
    The load and self stresses are compared with the oracle; the bound is
    C sqrt(kappa) EPS (the bar forces are of order F / theta, and the
    near-null direction is resolved to EPS / theta by refinement)."""
    pos = np.array([[0, 0], [1, theta], [2.3, 0], [-0.7, -0.5 * theta]])
    net = Network(pos, [[0, 1], [1, 2], [1, 3]], pinned=[0, 2, 3])
    k = np.array([1.0, 2.0, 0.5])
    eps = np.array([1e-3, -2e-3, 5e-4])
    F = np.zeros((4, 2))
    F[1] = [0.3, -1.0]
    oL, oS = oracle(net, k, None, F), oracle(net, k, eps, None)
    assert 0.5 / theta**2 < oL.kappa < 5 / theta**2
    s = stiffness_scaling(net, k, eps, F)
    tol = C * np.sqrt(oL.kappa) * EPS
    assert rel_err(s.f_load, oL.f) <= tol
    assert rel_err(s.f_self, oS.f) <= tol
    assert rel_err(s.forces(1e8), oL.f + 1e8 * oS.f) <= tol


# ---------------------------------------------------------- 10^5 bonds
def test_1e5_bond_lattice_equilibrium():
    """L = 185 open triangular lattice (~1.0e5 bonds), bottom row pinned,
    random k in [0.1, 10], mismatches and gravity.  No oracle at this size:
    the equilibrium residual R^T f + F is recomputed here and must be at
    rounding level relative to the force scale, and the forces must equal
    f_load + f_self of the split (linearity) to the solves' accuracy."""
    L = 185
    net = pinned_lattice(L, seed=7, jitter=0.02)
    assert net.n_bonds >= 1e5
    rng = np.random.default_rng(7)
    k = 10.0 ** rng.uniform(-1, 1, net.n_bonds)
    eps = 0.01 * rng.standard_normal(net.n_bonds)
    F = gravity(net)
    sol = solve_elastic(net, k, eps, F)
    R, free = rigidity_matrix(net)
    r = R.T @ sol.forces + F[free].reshape(-1)
    scale = (abs(R.T) @ (k * np.abs(eps) + np.abs(sol.forces)) + np.abs(F[free].reshape(-1)))
    assert np.abs(r).max() / scale.max() <= 1e-13
    ext = R @ sol.displacements[free].reshape(-1)
    assert np.allclose(sol.forces, k * (eps - ext), rtol=0, atol=1e-12 * np.abs(sol.forces).max())
    s = stiffness_scaling(net, k, eps, F)
    assert rel_err(s.forces(1.0), sol.forces) <= 1e-10
