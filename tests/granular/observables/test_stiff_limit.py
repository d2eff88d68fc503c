"""granular.observables.stiff_limit: the overconstraint density of a stiff pile vs I."""

import math

import numpy as np
import pytest

from granular.observables.stiff_limit import (
    overconstraint_density,
    overconstraint_sweep,
    stiff_pile_problem,
)
from rigidity import rigid_limit
from rigidity.exceptions import InvalidNetworkError


def test_problem_mismatch_is_radii_minus_distance():
    pile, r, eps, F = stiff_pile_problem(5, width=6, dR=0.2, seed=3)
    net = pile.network()
    assert pile.n_bonds == 3 * 5 * 6 and pile.extra[: 30].all()
    d = np.hypot(*net.bond_vectors().T)
    b = net.bonds
    assert np.allclose(eps, r[b[:, 0]] + r[b[:, 1]] - d, atol=1e-15, rtol=0)
    assert np.allclose(d, 1.0) and r.min() >= 0.4 and r.max() <= 0.6
    assert F[:30, 1].tolist() == [-1.0] * 30 and not F[30:].any()


@pytest.mark.parametrize("seed", [0, 1])
def test_rigid_limit_isostatic_and_counts_consistent(seed):
    lo, mid, hi = overconstraint_sweep(6, [1e-3, 3.0, math.inf], dR=0.1, seed=seed)
    assert hi.n_redundant == 0 and hi.O_v == 0.0 and hi.scale == math.inf
    assert lo.O_v > 0.5 > hi.O_v and lo.O_v >= mid.O_v
    for r in (lo, mid, hi):
        N = r.n_sites
        # n_active - 2N = n_redundant - n_floppy (floor pinned: no trivial motion)
        assert r.n_active - 2 * N == r.n_redundant - r.n_floppy
        assert r.excess == pytest.approx((r.n_active - 2 * N) / N)
        assert r.relative_residual < 1e-9
    assert lo.scale == pytest.approx(1e-3 * 6 / 0.1)


def test_density_equals_sweep_and_direct_rigid_limit():
    r = overconstraint_density(6, I=math.inf, dR=0.1, seed=4)
    pile, _, eps, F = stiff_pile_problem(6, dR=0.1, seed=4)
    st = rigid_limit(pile.network(), eps, F)
    assert r.n_active == int(st.active.sum()) and r.n_redundant == st.n_redundant
    s = overconstraint_sweep(6, [2.0], dR=0.1, seed=4)[0]
    assert overconstraint_density(6, I=2.0, dR=0.1, seed=4) == s


@pytest.mark.parametrize("kw", [dict(dR=0.0), dict(dR=1.0), dict(dR=float("nan")),
                                dict(I=0.0), dict(I=-1.0), dict(I=float("nan")),
                                dict(I="1"), dict(width=5)])
def test_validation(kw):
    args = dict(I=1.0, dR=0.1, seed=0)
    args.update(kw)
    with pytest.raises(InvalidNetworkError):
        overconstraint_density(4, **args)


def test_degenerate_stiff_pile_terminates_and_matches_single_pivot():
    """Regression: on this H = 16 pile at I = 30 the block method's safeguard
    used to close every overlapping contact at once and cycled (> 15 000
    steps, ConvergenceError); one closure per zero step terminates, with the
    forces of the plain single-pivot method."""
    from granular.observables.stiff_limit import stiff_pile_problem
    from rigidity import solve_unilateral

    H, dR, I = 16, 0.1, 30.0
    pile, _, eps, F = stiff_pile_problem(H, H, dR, [0, 3])
    net = pile.network()
    lam = I * H / dR
    block = solve_unilateral(net, 1.0, eps, F, lam, maxiter=50 + 20 * pile.n_bonds)
    single = solve_unilateral(net, 1.0, eps, F, lam, method="active-set")
    scale = float(np.abs(single.forces).max())
    assert float(np.abs(block.forces - single.forces).max()) <= 1e-9 * scale
    assert block.relative_residual < 1e-12
