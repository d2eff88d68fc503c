""":func:`rigidity.solve_unilateral` ``method="block"`` (primal-dual active set
with its single-pivot safeguard) against independent references:

* the brute-force enumeration of :mod:`test_contacts` on tiny networks;
* the force QP solved on its own by ``scipy.optimize.minimize(method=
  "SLSQP")`` (Kraft's sequential least-squares QP code, dense, shares
  nothing with the package's solvers);
* the single-pivot ``method="active-set"`` on random small packings;
* the KKT conditions (``check_contact_law``) on every result.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from naive import brute_force_forces, dense_R, free_loads
from scipy.optimize import minimize
from test_contacts import check_contact_law, make_small, small_problems

import rigidity.mechanics._contact_block as block
from rigidity import FloppyNetworkError, Network, solve_unilateral
from rigidity.exceptions import InvalidNetworkError
from rigidity.testing.strategies import budget, layered_packing, packings


@settings(max_examples=budget(40))
@given(small_problems)
def test_block_matches_brute_force(case):
    n_free, seed, s = case
    net, k, eps, F = make_small(n_free, seed)
    ref = brute_force_forces(net, s * k, eps, F)
    if ref is None:
        with pytest.raises(FloppyNetworkError):
            solve_unilateral(net, k, eps, F, scale=s, method="block")
        return
    st_ = solve_unilateral(net, k, eps, F, scale=s, method="block")
    assert st_.method.startswith("primal-dual-active-set")
    check_contact_law(st_, net, eps, F, ks=s * k)
    fs = max(float(np.abs(F).max()), float(ref.max()))
    np.testing.assert_allclose(st_.forces, ref, rtol=0, atol=1e-8 * fs)


def qp_reference(net, ks, eps, F):
    """min sum f^2 / (2 ks) - eps . f s.t. R^T f = -F, f >= 0, by SLSQP."""
    R = dense_R(net)
    Ff = free_loads(net, F)
    m = R.shape[0]
    res = minimize(lambda f: float(np.sum(f * f / (2 * ks)) - eps @ f), np.full(m, 0.1),
                   jac=lambda f: f / ks - eps, method="SLSQP",
                   constraints=[dict(type="eq", fun=lambda f: R.T @ f + Ff, jac=lambda f: R.T)],
                   bounds=[(0, None)] * m, options=dict(ftol=1e-16, maxiter=1000))
    assert res.success, res.message
    return res.x


@pytest.mark.parametrize("seed,scale", [(0, 0.3), (1, 3.0), (2, 30.0)])
def test_block_matches_slsqp(seed, scale):
    p = layered_packing(1, 4, seed=seed, periodic=False, gapped=True)
    net, eps, F = p.network, p.mismatch, p.loads
    ks = scale * np.ones(net.n_bonds)
    st_ = solve_unilateral(net, 1.0, eps, F, scale=scale)
    check_contact_law(st_, net, eps, F, ks=ks)
    ref = qp_reference(net, ks, eps, F)
    # SLSQP (ftol 1e-16) on these 7 variables agrees to ~3e-15 of the force
    # scale (measured); 1e-10 leaves room for other platforms' rounding
    np.testing.assert_allclose(st_.forces, ref, rtol=0, atol=1e-10 * float(ref.max()))


@settings(max_examples=budget(20))
@given(packings(max_layers=3, max_cols=5), st.sampled_from([1e-2, 1.0, 30.0, 1e3]))
def test_block_agrees_with_single_pivot(p, s):
    net, eps, F = p.network, p.mismatch, p.loads
    new = solve_unilateral(net, 1.0, eps, F, scale=s, method="block")
    old = solve_unilateral(net, 1.0, eps, F, scale=s, method="active-set")
    assert old.method == "active-set" and new.method.startswith("primal-dual")
    ks = s * np.ones(net.n_bonds)
    check_contact_law(new, net, eps, F, ks=ks)
    fs = float(old.forces.max())
    np.testing.assert_allclose(new.forces, old.forces, rtol=0, atol=1e-9 * fs)
    # the block phase plays no pebble game; its safeguard plays one (the spanning start)
    assert new.pebble_games == (1 if new.method.endswith("+active-set") else 0)
    assert old.pebble_games == 1


def test_warm_start_sweep_and_safeguard(monkeypatch):
    p = layered_packing(4, 8, seed=3, periodic=False, gapped=True)
    net, eps, F = p.network, p.mismatch, p.loads
    prev, warm_iters = None, []
    for s in (0.01, 0.1, 1.0):
        cold = solve_unilateral(net, 1.0, eps, F, scale=s, method="block")
        warm = solve_unilateral(net, 1.0, eps, F, scale=s, initial=prev, method="block")
        check_contact_law(warm, net, eps, F, ks=s * np.ones(net.n_bonds))
        np.testing.assert_allclose(warm.forces, cold.forces, rtol=0,
                                   atol=1e-9 * float(cold.forces.max()))
        if prev is not None:
            warm_iters.append(warm.iterations)
        prev = warm
    assert min(warm_iters) < 20
    # the safeguard: one block iteration only, then the single-pivot method
    monkeypatch.setattr(block, "phase_length", lambda m: 1)
    forced = solve_unilateral(net, 1.0, eps, F, scale=1.0, method="block")
    assert forced.method == "primal-dual-active-set+active-set" and forced.used_lp
    check_contact_law(forced, net, eps, F, ks=np.ones(net.n_bonds))
    np.testing.assert_allclose(forced.forces, prev.forces, rtol=0,
                               atol=1e-9 * float(prev.forces.max()))


def test_block_options_and_infeasible():
    net = Network([[0, 0], [2.2, 0], [0, 1]], [[0, 2], [1, 2]], pinned=[0, 1])
    F = [[0, 0], [0, 0], [0, -1]]
    st_ = solve_unilateral(net, 1.0, [0.01, -0.2], F)
    with pytest.raises(InvalidNetworkError, match="method"):
        solve_unilateral(net, 1.0, [0.01, -0.2], F, method="newton")
    with pytest.raises(InvalidNetworkError, match="initial"):
        solve_unilateral(net, 1.0, [0.01, -0.2], F, initial=np.ones(3, dtype=bool))
    with pytest.raises(InvalidNetworkError, match="initial"):
        solve_unilateral(net, 1.0, [0.01, -0.2], F, initial=st_, method="active-set")
    # pulled upward: no push can hold it (the safeguard's LP says so)
    with pytest.raises(FloppyNetworkError):
        solve_unilateral(net, 1.0, [0.01, -0.2], [[0, 0], [0, 0], [0, 1]])
    assert "factorizations" in repr(st_.__dataclass_fields__) and st_.factorizations >= 1


@settings(max_examples=budget(50))
@given(st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_exact_line_search(m, seed):
    """The breakpoint line search against scipy's bounded scalar minimiser
    of phi(t) = 1/2 sum c max(0, g - t s)^2 - t F.d (written out)."""
    from scipy.optimize import minimize_scalar

    rng = np.random.default_rng(seed)
    g, s = rng.normal(size=m), rng.normal(size=m)
    c = rng.uniform(0.5, 2.0, m)
    Fd = -float(np.sum(c * s * np.maximum(g, 0.0))) + abs(rng.normal()) + 1e-3  # phi'(0) < 0

    def phi(t):
        return 0.5 * float(np.sum(c * np.maximum(g - t * s, 0.0) ** 2)) - t * Fd

    t = block._line_search(g, s, c, Fd)
    # phi'(t) -> -Fd - sum c s max(0, g - t s): unbounded iff no s < 0 can close
    if not np.isfinite(t):
        assert not np.any(s < 0) or phi(1e6) < phi(1e3) < phi(1.0)
        return
    ref = minimize_scalar(phi, bounds=(0.0, 10 * t + 10), method="bounded",
                          options=dict(xatol=1e-12))
    assert phi(t) <= ref.fun + 1e-9 * (1 + abs(ref.fun))
    dphi = -Fd - float(np.sum(c * s * np.maximum(g - t * s, 0.0)))
    assert abs(dphi) <= 1e-9 * (1 + abs(Fd) + float(np.sum(c * np.abs(s * g))))


def test_continuation_from_softer_grains(monkeypatch):
    """A layered pile at I ~ 1 where the cold block phase stalls: the
    continuation phases (scale / 10, / 100) give a warm start that converges;
    the forces are those of the single-pivot method and of the solve with
    continuation switched off (safeguard path)."""
    p = layered_packing(18, 19, seed=0, periodic=False, gapped=True, margin=0.3)  # 306 disks
    net, eps, F = p.network, p.mismatch, p.loads
    from rigidity import rigid_limit
    rl = rigid_limit(net, eps, F)
    lam = float(np.mean(rl.forces[rl.active])) / float(np.abs(eps).mean())  # I = 1
    cont = solve_unilateral(net, 1.0, eps, F, scale=lam, method="block")
    assert cont.method == "primal-dual-active-set+continuation"
    check_contact_law(cont, net, eps, F, ks=lam * np.ones(net.n_bonds))
    single = solve_unilateral(net, 1.0, eps, F, scale=lam, method="active-set")
    monkeypatch.setattr(block, "CONTINUATION_DEPTH", 0)
    off = solve_unilateral(net, 1.0, eps, F, scale=lam, method="block")
    assert "+continuation" not in off.method
    fs = float(single.forces.max())
    for st_ in (cont, off):
        np.testing.assert_allclose(st_.forces, single.forces, rtol=0, atol=1e-9 * fs)
        assert np.array_equal(st_.active, single.active)
