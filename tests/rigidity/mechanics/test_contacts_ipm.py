""":func:`rigidity.solve_unilateral` and :func:`rigidity.rigid_limit` with the
interior-point default (``method="ipm"``, ``lp_method="ipm"``) against
independent references and the previous methods as oracles:

* the brute-force enumeration of :mod:`test_contacts` on tiny networks;
* the block and single-pivot methods (``method="block"``, ``"active-set"``)
  on random packings: the same active contacts and forces;
* the HiGHS dual simplex for the rigid limit;
* the KKT conditions (``check_contact_law``) and a relative residual
  ``<= 1e-12`` on every result;
* a wrong start (the interior point's set perturbed) still ends at the same
  answer: the KKT test, not the interior point, decides.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from naive import brute_force_forces
from test_contacts import check_contact_law, check_vertex, make_small, small_problems

import rigidity.mechanics._contact_ipm as ipm
from rigidity import FloppyNetworkError, Network, rigid_limit, solve_unilateral
from rigidity.exceptions import ConvergenceError, InvalidNetworkError
from rigidity.testing.strategies import budget, layered_packing, packings

RES = 1e-12


def same_answer(a, b, fs):
    assert np.array_equal(a.active, b.active)
    np.testing.assert_allclose(a.forces, b.forces, rtol=0, atol=1e-9 * fs)


@settings(max_examples=budget(40))
@given(small_problems)
def test_ipm_matches_brute_force(case):
    n_free, seed, s = case
    net, k, eps, F = make_small(n_free, seed)
    ref = brute_force_forces(net, s * k, eps, F)
    if ref is None:
        with pytest.raises(FloppyNetworkError):
            solve_unilateral(net, k, eps, F, scale=s)
        return
    st_ = solve_unilateral(net, k, eps, F, scale=s)
    assert st_.method.startswith(("ipm+", "active-set"))
    check_contact_law(st_, net, eps, F, ks=s * k)
    assert st_.relative_residual <= RES
    fs = max(float(np.abs(F).max()), float(ref.max()))
    np.testing.assert_allclose(st_.forces, ref, rtol=0, atol=1e-8 * fs)


@settings(max_examples=budget(25), deadline=None)
@given(packings(max_layers=3, max_cols=5), st.sampled_from([1e-2, 1.0, 30.0, 1e3]))
def test_ipm_agrees_with_block_and_single_pivot(p, s):
    net, eps, F = p.network, p.mismatch, p.loads
    new = solve_unilateral(net, 1.0, eps, F, scale=s)
    blk = solve_unilateral(net, 1.0, eps, F, scale=s, method="block")
    old = solve_unilateral(net, 1.0, eps, F, scale=s, method="active-set")
    assert new.method in ("ipm+normal+polish", "ipm+normal+block", "ipm+polish", "ipm+block") \
        or new.method.startswith("ipm+block+")
    assert new.ipm_iterations > 0 and new.iterations >= 1 and new.factorizations >= 1
    # "polish": the last interior point's set passed at once (the first one's: one iteration)
    assert (new.method == "ipm+normal+polish") <= (new.iterations == 1)
    assert (new.iterations == 1) <= new.method.endswith("+polish")
    check_contact_law(new, net, eps, F, ks=s * np.ones(net.n_bonds))
    assert new.relative_residual <= RES
    fs = float(old.forces.max())
    same_answer(new, old, fs)
    same_answer(new, blk, fs)
    assert new.n_redundant == old.n_redundant


@settings(max_examples=budget(25), deadline=None)
@given(packings(max_layers=3, max_cols=5), st.booleans())
def test_rigid_ipm_vertex_matches_dual_simplex(p, touching):
    net, eps, F = p.network, p.mismatch, p.loads
    """``touching``: every candidate just touches (eps = 0), every feasible
    force is optimal: the interior point ends inside the optimal face and
    the pebble game must complete a basis (or HiGHS takes over)."""
    if touching:
        eps = np.zeros(net.n_bonds)
    ref = rigid_limit(net, eps, F, lp_method="highs-ds")
    new = rigid_limit(net, eps, F)
    assert new.method in ("ipm+vertex", "ipm+highs-ipm", "ipm+highs-ds", "highs-ipm")
    check_contact_law(new, net, eps, F)
    check_vertex(new, net)
    assert new.relative_residual <= RES
    if new.method == "ipm+vertex":
        assert new.ipm_iterations == new.iterations > 0
    if not touching:
        same_answer(new, ref, max(float(np.abs(F).max()), float(ref.forces.max())))


def test_rigid_ipm_vertex_on_a_pile_is_the_simplex_vertex():
    p = layered_packing(6, 8, seed=4, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads
    new, ref = rigid_limit(net, eps, F), rigid_limit(net, eps, F, lp_method="highs-ds")
    assert new.method == "ipm+vertex"
    same_answer(new, ref, float(ref.forces.max()))
    assert new.relative_residual <= RES


def test_a_wrong_start_is_corrected_by_the_kkt_test(monkeypatch):
    """Flip the interior point's verdict on a third of the contacts: the
    polish fails its KKT test and the block iterations find the same
    answer ("ipm+block")."""
    p = layered_packing(5, 7, seed=2, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads
    ref = solve_unilateral(net, 1.0, eps, F, scale=30.0, method="active-set")
    real = ipm.closed_contacts

    def flipped(*a, **kw):
        closed, amb = real(*a, **kw)
        closed = closed.copy()
        closed[::3] = ~closed[::3]
        return closed, amb

    monkeypatch.setattr(ipm, "closed_contacts", flipped)
    st_ = solve_unilateral(net, 1.0, eps, F, scale=30.0)
    assert st_.method.startswith(("ipm+normal+block", "ipm+block")) and st_.iterations > 1
    same_answer(st_, ref, float(ref.forces.max()))


def test_ambiguous_band_is_derived_from_the_reported_accuracy():
    p = layered_packing(4, 6, seed=1, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads
    from rigidity.mechanics._contact_state import _setup
    e, Fa, free, R = _setup(net, eps, F)
    Ff = Fa[free].reshape(-1)
    ks = np.full(net.n_bonds, 10.0)
    loose = ipm.clarabel_forces(R, 1 / ks, e, Ff, tol=1e-5)
    tight = ipm.clarabel_forces(R, 1 / ks, e, Ff, tol=1e-11)
    assert tight.accuracy < loose.accuracy
    n_loose = int(ipm.closed_contacts(R, e, Ff, loose)[1].sum())
    n_tight = int(ipm.closed_contacts(R, e, Ff, tight)[1].sum())
    assert n_tight <= n_loose
    ref = solve_unilateral(net, 1.0, eps, F, scale=10.0, method="block")
    # the tight interior point tells every contact right
    assert np.array_equal(ipm.closed_contacts(R, e, Ff, tight)[0], ref.active)


def test_warm_start_sweep():
    p = layered_packing(4, 8, seed=3, periodic=False, gapped=True)
    net, eps, F = p.network, p.mismatch, p.loads
    prev = None
    for s in (0.01, 0.1, 1.0, 10.0):
        cold = solve_unilateral(net, 1.0, eps, F, scale=s)
        warm = solve_unilateral(net, 1.0, eps, F, scale=s, initial=prev)
        assert cold.method.startswith("ipm+")
        if prev is not None and warm.method == "warm+block":
            assert warm.ipm_iterations == 0 and warm.iterations <= ipm.WARM_MAXITER
        check_contact_law(warm, net, eps, F, ks=s * np.ones(net.n_bonds))
        same_answer(warm, cold, float(cold.forces.max()))
        prev = warm
    # a warm start that is all wrong (every contact open) still ends right
    bad = solve_unilateral(net, 1.0, eps, F, scale=1.0, initial=np.zeros(net.n_bonds, bool))
    same_answer(bad, solve_unilateral(net, 1.0, eps, F, scale=1.0), float(prev.forces.max()))


def test_ipm_status_other_than_solved_is_a_convergence_error(monkeypatch):
    import clarabel

    real = clarabel.DefaultSettings

    def one_iteration():
        s = real()
        s.max_iter = 1
        return s

    monkeypatch.setattr(clarabel, "DefaultSettings", one_iteration)
    monkeypatch.setattr(ipm, "RIGID_NORMAL_IPM", False)  # Clarabel first in the rigid limit
    monkeypatch.setattr(ipm, "QP_NORMAL_IPM", False)  # ... and for soft contacts
    p = layered_packing(3, 5, seed=0, periodic=False, gapped=True)
    net, eps, F = p.network, p.mismatch, p.loads
    with pytest.raises(ConvergenceError, match="MaxIterations"):
        solve_unilateral(net, 1.0, eps, F, scale=1.0)
    with pytest.raises(ConvergenceError, match="MaxIterations"):
        rigid_limit(net, eps, F)
    # the other methods do not use it
    assert solve_unilateral(net, 1.0, eps, F, scale=1.0, method="block").method.startswith(
        "primal-dual")
    assert rigid_limit(net, eps, F, lp_method="highs-ds").method == "highs-ds"


def test_infeasible_loads_and_options():
    net = Network([[0, 0], [2.2, 0], [0, 1]], [[0, 2], [1, 2]], pinned=[0, 1])
    up = [[0, 0], [0, 0], [0, 1]]  # pulled upward: no push holds it
    with pytest.raises(FloppyNetworkError):
        solve_unilateral(net, 1.0, [0.01, -0.2], up)
    with pytest.raises(FloppyNetworkError):
        rigid_limit(net, [0.01, -0.2], up)
    # a compressive self stress on overlapping contacts: no rigid limit
    pinned_pair = Network([[0, 0], [1, 0], [2, 0]], [[0, 1], [1, 2], [0, 2]], pinned=[0, 2])
    with pytest.raises(InvalidNetworkError):
        rigid_limit(pinned_pair, [0.1, 0.1, -0.5], [[0, 0], [0, 0], [0, 0]])
    with pytest.raises(InvalidNetworkError, match="method"):
        solve_unilateral(net, 1.0, [0.01, -0.2], [[0, 0], [0, 0], [0, -1]], method="clarabel")
    with pytest.raises(InvalidNetworkError, match="lp_method"):
        rigid_limit(net, [0.01, -0.2], [[0, 0], [0, 0], [0, -1]], lp_method="clarabel")


def test_stiff_pile_residual_is_polished_and_matches_single_pivot():
    """A ~1000-disk layered pile of stiff grains (I = 1e3): ``eps - R u``
    cancels, the unpolished forces had a relative residual near 1e-12; the
    equilibrium polish brings it to rounding, with the single-pivot forces."""
    p = layered_packing(31, 34, seed=0, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads
    rl = rigid_limit(net, eps, F)
    lam = 1e3 * float(rl.forces[rl.active].mean()) / float(np.abs(eps).mean())
    new = solve_unilateral(net, 1.0, eps, F, scale=lam)
    old = solve_unilateral(net, 1.0, eps, F, scale=lam, method="active-set")
    assert new.method.startswith("ipm+") and new.relative_residual <= 1e-14
    check_contact_law(new, net, eps, F, ks=lam * np.ones(net.n_bonds))
    same_answer(new, old, float(old.forces.max()))


def test_rigid_lp_displacement_form_is_the_force_form():
    """:func:`clarabel_lp` (``x = u``, forces the cone duals) and the force
    form of :func:`clarabel_forces` with ``ks_inv = 0`` solve the same LP:
    the same forces (``z``, ``f >= 0``, ``R^T f = -F``), gaps ``lam = R u -
    eps >= 0`` and closed contacts, to their tolerance."""
    p = layered_packing(5, 7, seed=6, periodic=False, gapped=True, margin=0.3)
    from rigidity.mechanics._contact_state import _setup
    e, Fa, free, R = _setup(p.network, p.mismatch, p.loads)
    Ff = Fa[free].reshape(-1)
    disp = ipm.clarabel_lp(R, e, Ff, tol=1e-11)
    force = ipm.clarabel_forces(R, np.zeros(R.shape[0]), e, Ff, tol=1e-11)
    fs = float(np.abs(force.f).max())
    assert disp.f.min() >= -1e-9 * fs and disp.lam.min() >= -1e-9
    np.testing.assert_allclose(R.T @ disp.f, -Ff, rtol=0, atol=1e-8 * fs)
    np.testing.assert_allclose(disp.lam, R @ disp.u - e, rtol=0, atol=1e-8)
    np.testing.assert_allclose(disp.f, force.f, rtol=0, atol=1e-6 * fs)
    assert np.array_equal(ipm.closed_contacts(R, e, Ff, disp)[0],
                          ipm.closed_contacts(R, e, Ff, force)[0])
    ref = rigid_limit(p.network, p.mismatch, p.loads, lp_method="highs-ds")
    assert np.array_equal(ipm.closed_contacts(R, e, Ff, disp)[0], ref.active)


@pytest.mark.parametrize("qdldl_max", [0, 10**9])
def test_rigid_lp_either_ldl_gives_the_simplex_vertex(monkeypatch, qdldl_max):
    """Both sparse LDLs of the rigid-limit LP (faer above ``RIGID_QDLDL_MAX``
    KKT rows, QDLDL below; here forced each way) lead to the dual simplex's
    vertex."""
    monkeypatch.setattr(ipm, "RIGID_QDLDL_MAX", qdldl_max)
    p = layered_packing(6, 8, seed=5, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads
    new, ref = rigid_limit(net, eps, F), rigid_limit(net, eps, F, lp_method="highs-ds")
    assert new.method == "ipm+vertex" and new.relative_residual <= RES
    same_answer(new, ref, float(ref.forces.max()))


def test_rigid_lp_infeasible_statuses():
    """In the displacement form an infeasible load (no compressive forces
    balance it) makes the LP unbounded, ``DualInfeasible``; a compressive
    self stress on overlapping contacts makes it infeasible,
    ``PrimalInfeasible``.  ``rigid_limit`` turns both into its diagnosis
    (``FloppyNetworkError``, ``InvalidNetworkError``) before any fallback."""
    from rigidity.mechanics._contact_state import _setup

    net = Network([[0, 0], [2.2, 0], [0, 1]], [[0, 2], [1, 2]], pinned=[0, 1])
    e, Fa, free, R = _setup(net, [0.01, -0.2], [[0, 0], [0, 0], [0, 1]])
    with pytest.raises(ipm.IpmFailed, match="DualInfeasible"):
        ipm.clarabel_lp(R, e, Fa[free].reshape(-1))
    with pytest.raises(FloppyNetworkError):
        rigid_limit(net, [0.01, -0.2], [[0, 0], [0, 0], [0, 1]])
    # a disk pressed between two pinned ones: no displacement removes both overlaps
    net = Network([[0, 0], [1, 0], [2, 0]], [[0, 1], [1, 2]], pinned=[0, 2])
    e, Fa, free, R = _setup(net, [0.1, 0.1], [[0, 0], [0, 0], [0, 0]])
    with pytest.raises(ipm.IpmFailed, match="PrimalInfeasible"):
        ipm.clarabel_lp(R, e, Fa[free].reshape(-1))
    with pytest.raises(InvalidNetworkError):
        rigid_limit(net, [0.1, 0.1], [[0, 0], [0, 0], [0, 0]])


@settings(max_examples=budget(25), deadline=None)
@given(packings(max_layers=3, max_cols=5))
def test_normal_lp_point_and_vertex(p):
    """Mehrotra's method on the normal equations (CHOLMOD): its point is
    feasible to its tolerances and optimal (the dual simplex's objective),
    and without Clarabel behind it ``rigid_limit`` still finds the dual
    simplex's vertex from it."""
    pytest.importorskip("cvxopt")
    import rigidity.mechanics._lp_ipm as lp
    from rigidity.mechanics._contact_state import _setup

    net, eps, F = p.network, p.mismatch, p.loads
    ref = rigid_limit(net, eps, F, lp_method="highs-ds")
    e, Fa, free, R = _setup(net, eps, F)
    Ff = Fa[free].reshape(-1)
    f, u, lam, it, acc = lp.normal_lp(R, e, Ff, ipm.IpmFailed)
    assert it <= lp.LP_MAXITER and f.min() > 0 and lam.min() > 0
    scale = 1.0 + float(np.abs(Ff).max())
    assert np.abs(R.T @ f + Ff).max() <= lp.LP_PRIMAL_TOL * scale
    assert np.abs(R @ u - e - lam).max() <= lp.LP_GAP_TOL * (1.0 + float(np.abs(e).max()))
    opt = float(e @ ref.forces)
    assert abs(float(e @ f) - opt) <= 1e-6 * max(1.0, abs(opt))


def test_rigid_limit_by_the_normal_lp_alone(monkeypatch):
    """With Clarabel made to fail, the vertex comes from the normal-equation
    interior point: the dual simplex's vertex on a pile."""
    pytest.importorskip("cvxopt")

    def no_clarabel(*a, **kw):
        raise ipm.IpmFailed("NotCalled", 0)

    monkeypatch.setattr(ipm, "clarabel_lp", no_clarabel)
    p = layered_packing(8, 10, seed=7, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads
    new, ref = rigid_limit(net, eps, F), rigid_limit(net, eps, F, lp_method="highs-ds")
    assert new.method == "ipm+vertex" and new.relative_residual <= RES
    same_answer(new, ref, float(ref.forces.max()))


def test_rigid_limit_almost_solved_falls_back_to_the_simplex():
    """A 9-disk periodic packing (force chains 50x the weights) on which Clarabel
    stops ``AlmostSolved`` and neither interior point names the vertex: the HiGHS
    LP runs (``ipm+highs-ipm``), not a ConvergenceError, and agrees with the dual
    simplex.  Found by the dev profile of test_rigid_limit_is_isostatic_and_optimal."""
    p = layered_packing(2, 3, 74822, polydispersity=0.05, periodic=True, gapped=False)
    st = rigid_limit(p.network, p.mismatch, p.loads)
    ref = rigid_limit(p.network, p.mismatch, p.loads, lp_method="highs-ds")
    assert st.method == "ipm+highs-ipm"
    np.testing.assert_allclose(st.forces, ref.forces, rtol=0, atol=1e-12 * ref.forces.max())
    assert st.relative_residual <= 1e-12
