""":mod:`rigidity.mechanics._qp_ipm`, the normal-equation interior point of
:func:`rigidity.solve_unilateral`: its normal matrix against the explicit
product, its point against the exact answer (block and single-pivot
methods), and ``solve_unilateral`` with it alone (Clarabel disabled) and
without it (it made to fail): the same active contacts and forces.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from test_contacts import check_contact_law

import rigidity.mechanics._contact_ipm as ipm
from rigidity import FloppyNetworkError, Network, solve_unilateral
from rigidity.exceptions import ConvergenceError
from rigidity.mechanics._contact_state import _setup
from rigidity.testing.strategies import budget, layered_packing, packings

pytest.importorskip("cvxopt")
import rigidity.mechanics._qp_ipm as qp  # noqa: E402

RES = 1e-12
walled = packings(max_layers=4, max_cols=6, periodic=False)


def same_answer(a, b, fs):
    assert np.array_equal(a.active, b.active)
    np.testing.assert_allclose(a.forces, b.forces, rtol=0, atol=1e-9 * fs)


@settings(max_examples=budget(25), deadline=None)
@given(walled, st.integers(0, 2**32 - 1))
def test_normal_pattern_is_the_lower_triangle_of_the_normal_matrix(p, seed):
    _, _, _, R = _setup(p.network, p.mismatch, p.loads)
    d = np.random.default_rng(seed).uniform(0.0, 10.0, R.shape[0])
    P, rows, cols, diag = qp.normal_pattern(R)
    got = sp.csr_matrix((P @ d, (rows, cols)), shape=(R.shape[1],) * 2).toarray()
    ref = np.tril((R.T @ sp.diags(d) @ R).toarray())
    np.testing.assert_allclose(got, ref, rtol=1e-14, atol=1e-14 * max(1.0, np.abs(ref).max()))
    assert np.all(rows[diag] == np.arange(R.shape[1])) and np.all(cols[diag] == rows[diag])


@settings(max_examples=budget(25), deadline=None)
@given(walled, st.sampled_from([1e-2, 1.0, 30.0, 1e3, 1e5]))
def test_normal_qp_point_is_feasible_and_optimal(p, s):
    """Its point meets its tolerances (primal and dual residual,
    complementarity) and its objective is the exact optimum (the KKT-tested
    result of ``solve_unilateral``) to them."""
    net, eps, F = p.network, p.mismatch, p.loads
    e, Fa, free, R = _setup(net, eps, F)
    Ff = Fa[free].reshape(-1)
    ks = np.full(net.n_bonds, s)
    ref = solve_unilateral(net, 1.0, eps, F, scale=s)  # KKT-tested (exact to 1e-12)
    tol = 1e-8
    try:
        f, u, lam, it, acc = qp.normal_qp(R, ks, e, Ff, ipm.IpmFailed, tol=tol)
    except ipm.IpmFailed as exc:  # allowed (Clarabel then runs), but it must say why
        assert exc.status in ("MaxIterations", "Diverged", "NotPositiveDefinite")
        return
    assert it <= qp.QP_MAXITER and f.min() > 0 and lam.min() > 0 and acc <= tol
    nb, nc = 1.0 + float(np.abs(Ff).max()), 1.0 + float(np.abs(e).max())
    assert np.abs(R.T @ f + Ff).max() <= tol * nb
    assert np.abs(R @ u - e + f / ks - lam).max() <= tol * nc

    def obj(x):
        return 0.5 * float(x @ (x / ks)) - float(e @ x)

    opt = obj(np.asarray(ref.forces))
    # weak duality: |objective - optimum| <= complementarity + residuals times the sizes
    slack = tol * (max(1.0, abs(opt)) + nb * float(np.abs(u).max(initial=0.0))
                   + nc * float(np.abs(f).sum()))
    assert abs(obj(f) - opt) <= 2 * slack + 1e-12 * max(1.0, abs(opt))


@settings(max_examples=budget(20), deadline=None)
@given(walled, st.sampled_from([1e-2, 1.0, 30.0, 1e3]))
def test_solve_unilateral_by_the_normal_qp_alone(p, s):
    """With Clarabel disabled, the result (when the normal-equation point
    leads to the KKT point within the block iterations) is the block and
    single-pivot methods': the same active contacts and forces."""
    def no_clarabel(*a, **kw):
        raise ipm.IpmFailed("NotCalled", 0)

    net, eps, F = p.network, p.mismatch, p.loads
    old = solve_unilateral(net, 1.0, eps, F, scale=s, method="active-set")
    blk = solve_unilateral(net, 1.0, eps, F, scale=s, method="block")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(ipm, "clarabel_forces", no_clarabel)
        try:
            new = solve_unilateral(net, 1.0, eps, F, scale=s)
        except Exception as exc:  # the normal point did not suffice: Clarabel was asked
            assert "NotCalled" in str(exc)
            return
    assert new.method in ("ipm+normal+polish", "ipm+normal+block") and new.ipm_iterations > 0
    check_contact_law(new, net, eps, F, ks=s * np.ones(net.n_bonds))
    assert new.relative_residual <= RES
    same_answer(new, old, float(old.forces.max()))
    same_answer(new, blk, float(old.forces.max()))
    assert new.n_redundant == old.n_redundant


@pytest.mark.parametrize("s", [1e-2, 1.0, 1e3])
def test_normal_qp_on_a_pile_and_its_fallback(monkeypatch, s):
    """On a 96-disk pile the normal point alone gives the answer (Clarabel
    not called); with it made to fail, Clarabel's path gives the same
    answer."""
    p = layered_packing(8, 12, seed=5, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads
    calls = []
    real = ipm.clarabel_forces

    def counted(*a, **kw):
        calls.append(1)
        return real(*a, **kw)

    monkeypatch.setattr(ipm, "clarabel_forces", counted)
    new = solve_unilateral(net, 1.0, eps, F, scale=s)
    assert not calls and new.method in ("ipm+normal+polish", "ipm+normal+block")
    ref = solve_unilateral(net, 1.0, eps, F, scale=s, method="block")
    same_answer(new, ref, float(ref.forces.max()))

    def failing(*a, **kw):
        raise ipm.IpmFailed("MaxIterations", 3)

    monkeypatch.setattr(qp, "normal_qp", failing)
    old = solve_unilateral(net, 1.0, eps, F, scale=s)
    assert calls and old.method in ("ipm+polish", "ipm+block") and old.relative_residual <= RES
    assert old.ipm_iterations > 3  # the failed run's iterations are counted
    same_answer(old, ref, float(ref.forces.max()))
    monkeypatch.setattr(ipm, "QP_NORMAL_IPM", False)
    assert solve_unilateral(net, 1.0, eps, F, scale=s).ipm_iterations == \
        old.ipm_iterations - 3


def test_infeasible_load_still_a_floppy_network_error():
    """No push holds a disk pulled upward: the normal-equation interior
    point does not converge, Clarabel's status decides."""
    net = Network([[0, 0], [2.2, 0], [0, 1]], [[0, 2], [1, 2]], pinned=[0, 1])
    e, Fa, free, R = _setup(net, [0.01, -0.2], [[0, 0], [0, 0], [0, 1]])
    with pytest.raises(ipm.IpmFailed):
        qp.normal_qp(R, np.ones(2), e, Fa[free].reshape(-1), ipm.IpmFailed)
    with pytest.raises(FloppyNetworkError):
        solve_unilateral(net, 1.0, [0.01, -0.2], [[0, 0], [0, 0], [0, 1]])


@settings(max_examples=budget(15), deadline=None)
@given(walled, st.sampled_from([1e-2, 1.0, 1e3]), st.sampled_from([1e-1, 1e-3]))
def test_a_loose_normal_point_still_gives_the_oracles_answer(p, s, tol):
    """Whatever the normal-equation point's quality (here stopped at a
    relative tolerance of 1e-1 or 1e-3, so its verdict is often wrong),
    the block iterations or the Clarabel fallback end at the KKT point of
    the block and single-pivot methods."""
    net, eps, F = p.network, p.mismatch, p.loads
    old = solve_unilateral(net, 1.0, eps, F, scale=s, method="active-set")
    blk = solve_unilateral(net, 1.0, eps, F, scale=s, method="block")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(ipm, "QP_NORMAL_TOL", tol)
        new = solve_unilateral(net, 1.0, eps, F, scale=s)
    assert new.method.startswith("ipm+") and new.relative_residual <= RES
    check_contact_law(new, net, eps, F, ks=s * np.ones(net.n_bonds))
    same_answer(new, old, float(old.forces.max()))
    same_answer(new, blk, float(old.forces.max()))


def _pile(s=1.0):
    p = layered_packing(8, 12, seed=5, periodic=False, gapped=True, margin=0.3)
    return p.network, p.mismatch, p.loads


def _wrong_verdicts(monkeypatch, n_wrong):
    """The first ``n_wrong`` block phases after an interior point start
    from its verdict flipped on every contact, for one exact solve: a
    verdict that fails the KKT test.  Returns the list of their results'
    flags (``False``: the verdict failed, as intended)."""
    real = ipm._block_phase
    flags = []

    def phase(R, ks, eps, F, B0, *a, cap=None, u0=None):
        if u0 is not None and len(flags) < n_wrong:
            res = real(R, ks, eps, F, ~np.asarray(B0), *a, cap=1, u0=u0)
            flags.append(res[0])
            return res
        return real(R, ks, eps, F, B0, *a, cap=cap, u0=u0)

    monkeypatch.setattr(ipm, "_block_phase", phase)
    return flags


@pytest.mark.parametrize("s", [1e-2, 1e3])
def test_normal_point_failing_its_verdict_falls_back_to_clarabel(monkeypatch, s):
    """The normal-equation point's set fails the KKT test: Clarabel's point
    runs next ("ipm+polish" / "ipm+block"), both interior points'
    iterations are counted, the answer is the block method's."""
    net, eps, F = _pile()
    ref = solve_unilateral(net, 1.0, eps, F, scale=s, method="block")
    first = solve_unilateral(net, 1.0, eps, F, scale=s)
    assert first.method.startswith("ipm+normal+")
    calls = []
    real = ipm.clarabel_forces
    monkeypatch.setattr(ipm, "clarabel_forces", lambda *a, **kw: calls.append(1) or real(*a, **kw))
    flags = _wrong_verdicts(monkeypatch, 1)
    st_ = solve_unilateral(net, 1.0, eps, F, scale=s)
    assert flags == [False] and len(calls) == 1
    assert st_.method in ("ipm+polish", "ipm+block") and st_.relative_residual <= RES
    assert st_.ipm_iterations > first.ipm_iterations  # the normal point's, then Clarabel's
    assert st_.iterations >= 2  # the failed exact solve is counted
    same_answer(st_, ref, float(ref.forces.max()))


def test_every_interior_point_failing_its_verdict_ends_in_the_block_method(monkeypatch):
    """The normal point's and both of Clarabel's sets (1e-8, 1e-12) fail:
    the full block method from Clarabel's last set gives the answer."""
    net, eps, F = _pile()
    ref = solve_unilateral(net, 1.0, eps, F, scale=30.0, method="active-set")
    flags = _wrong_verdicts(monkeypatch, 3)
    st_ = solve_unilateral(net, 1.0, eps, F, scale=30.0)
    assert flags == [False, False, False]
    assert st_.method.startswith("ipm+block") and st_.relative_residual <= RES
    same_answer(st_, ref, float(ref.forces.max()))


def test_no_interior_point_converging_is_a_convergence_error(monkeypatch):
    """The normal-equation method out of iterations, then Clarabel's: a
    ``ConvergenceError`` naming Clarabel's status."""
    import clarabel

    real = clarabel.DefaultSettings

    def one_iteration():
        s = real()
        s.max_iter = 1
        return s

    net, eps, F = _pile()
    e, Fa, free, R = _setup(net, eps, F)
    monkeypatch.setattr(qp, "QP_MAXITER", 2)
    with pytest.raises(ipm.IpmFailed, match="MaxIterations"):
        qp.normal_qp(R, np.ones(net.n_bonds), e, Fa[free].reshape(-1), ipm.IpmFailed)
    monkeypatch.setattr(clarabel, "DefaultSettings", one_iteration)
    with pytest.raises(ConvergenceError, match="MaxIterations"):
        solve_unilateral(net, 1.0, eps, F)


def test_warm_starts_and_free_standing_networks():
    """``initial=`` a nearby scale's state: block iterations only, no
    interior point; an all-open start: the normal-equation path after
    them, same answer.  Without pinned sites Clarabel's path runs."""
    net, eps, F = _pile()
    a = solve_unilateral(net, 1.0, eps, F, scale=1.0)
    b = solve_unilateral(net, 1.0, eps, F, scale=1.2, initial=a)
    assert b.method == "warm+block" and b.ipm_iterations == 0
    same_answer(b, solve_unilateral(net, 1.0, eps, F, scale=1.2, method="block"),
                float(b.forces.max()))
    bad = solve_unilateral(net, 1.0, eps, F, scale=1.0, initial=np.zeros(net.n_bonds, bool))
    assert bad.method.startswith("ipm+normal+") and bad.ipm_iterations > 0
    assert bad.iterations > ipm.WARM_MAXITER  # the failed warm iterations are counted
    same_answer(bad, a, float(a.forces.max()))
    pair = Network([[0, 0], [1.9, 0]], [[0, 1]])
    st_ = solve_unilateral(pair, 1.0, [0.1], [[1, 0], [-1, 0]])
    assert st_.method == "ipm+polish"
    np.testing.assert_allclose(st_.forces, [1.0], rtol=1e-12)
