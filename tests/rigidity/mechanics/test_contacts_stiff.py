"""The interior-point start on stiff piles at large I (issue 17).

On the stiff piles of :mod:`granular.observables.stiff_limit` at ``I >=
100`` the IPM's closed contacts were right but the block phase's first
solve failed the KKT test (the active network is floppy: its least-norm
displacements made open contacts overlap), so every solve ended in the
single-pivot fallback; and the equilibrium polish skipped floppy active
networks (relative residual ``~1e-16 I H / dR``).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_contacts import check_contact_law

import rigidity.mechanics._contact_ipm as ipm
from rigidity import solve_unilateral
from rigidity.mechanics._contact_block import _block_phase
from rigidity.mechanics._contact_linalg import GAP_RTOL, WorkCounter
from rigidity.mechanics._contact_state import _setup

EPS = np.finfo(float).eps


def stiff(H, seed, I, dR=0.1):
    from granular.observables.stiff_limit import stiff_pile_problem

    pile, _, eps, F = stiff_pile_problem(H, H, dR, seed)
    return pile.network(), eps, F, I * H / dR


def rounding(net, eps, st, lam):
    """The rounding of ``f = ks (eps - R u)``: ``ks`` times a few ulps of
    ``max |eps| + max |R u|`` (the single-pivot oracle's forces are no more
    accurate than that)."""
    Ru = eps - np.asarray(st.gaps)
    return 64 * EPS * lam * (float(np.abs(eps).max()) + float(np.abs(Ru).max()))


@pytest.mark.parametrize("seed, I", [(0, 100.0), (0, 1e4), (0, 1e6), (7, 1e3), (7, 1e5)])
def test_stiff_pile_large_I_without_fallback_and_as_single_pivot(seed, I):
    net, eps, F, lam = stiff(8, seed, I)
    new = solve_unilateral(net, 1.0, eps, F, lam)
    assert new.method in ("ipm+normal+polish", "ipm+normal+block", "ipm+polish", "ipm+block"), \
        new.method
    assert new.relative_residual <= 1e-12
    old = solve_unilateral(net, 1.0, eps, F, lam, method="active-set",
                           maxiter=50 + 20 * net.n_bonds)
    tol = rounding(net, eps, old, lam) + 1e-12 * float(old.forces.max())
    # the contact law in displacement units, to the KKT test's gap tolerance GAP_RTOL
    # (check_contact_law compares forces at rtol 1e-9: at I = 1e6 the gaps are ~1e-8 of
    # R u, so u accurate to ~1e-13 gives ks * gaps only to ~1e-6 relative)
    f = np.asarray(new.forces)
    assert f.min() >= 0 and np.array_equal(new.active, f > 0)
    lscale = float(np.abs(eps).max()) + float(np.abs(eps - np.asarray(new.gaps)).max())
    assert np.abs(f / lam - np.maximum(new.gaps, 0)).max() <= GAP_RTOL * lscale
    if I <= 1e4:
        check_contact_law(new, net, eps, F, ks=lam * np.ones(net.n_bonds))
    np.testing.assert_allclose(new.forces, old.forces, rtol=0, atol=tol)
    # the active sets agree except where the oracle's force is at its rounding level
    differ = np.flatnonzero(new.active != old.active)
    assert np.all(np.maximum(new.forces[differ], old.forces[differ]) <= tol)


def test_block_phase_from_the_ipm_keeps_its_floppy_displacements():
    """H = 8, I = 100: the IPM's closed set is the answer; solved absolutely
    its floppy active network gives overlapping open contacts (5 block
    iterations do not recover), relative to the IPM's u it passes at once."""
    net, eps, F_all, lam = stiff(8, 0, 100.0)
    _, F2, free, R = _setup(net, eps, F_all)
    F = F2[free].reshape(-1)
    ks = lam * np.ones(net.n_bonds)
    pt = ipm.clarabel_forces(R, 1.0 / ks, eps, F)
    closed, _ = ipm.closed_contacts(R, eps, F, pt)
    args = (net.n_sites, net.bonds, net.pinned)
    c0, c1 = WorkCounter(), WorkCounter()
    plain = _block_phase(R, ks, eps, F, closed, *args, c0, cap=5)
    rel = _block_phase(R, ks, eps, F, closed, *args, c1, cap=5, u0=pt.u)
    assert not plain[0]
    assert rel[0] and c1.block == 1
    assert np.array_equal(rel[1] > 0, closed)


def test_polish_on_a_floppy_active_network():
    """I = 1e6: the active network is floppy (H_A singular); rounding-level
    force errors are removed by the shifted polish to <= 1e-13."""
    net, eps, F_all, lam = stiff(8, 0, 1e6)
    st = solve_unilateral(net, 1.0, eps, F_all, lam)
    assert st.decomposition.n_floppy > 0
    _, F2, free, R = _setup(net, eps, F_all)
    F = F2[free].reshape(-1)
    ks = lam * np.ones(net.n_bonds)
    f0 = np.array(st.forces)
    A = f0 > 0
    rng = np.random.default_rng(1)
    f = f0.copy()
    f[A] += lam * 1e-16 * rng.standard_normal(int(A.sum()))  # the rounding of ks (eps - R u)

    def rel(f):
        r = R.T @ f + F
        return np.abs(r).max() / (abs(R.T) @ np.abs(f) + np.abs(F)).max()

    assert rel(f) > 1e-11
    u = st.displacements[free].reshape(-1)
    g, u2 = ipm.equilibrium_polish(R, ks, F, f, u, WorkCounter())
    assert rel(g) <= 1e-13
    np.testing.assert_array_equal(u2, u)  # floppy: only the forces move
    assert np.abs(g - f0).max() <= 1e-6 * f0.max()
