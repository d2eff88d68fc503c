"""The rigid limit's normal-equation interior point (``_lp_ipm``) and the
vertex repair of :func:`rigidity.mechanics._contact_ipm._vertex` against the
HiGHS dual simplex as the oracle:

* the diagonal shift of the normal matrix grows only when CHOLMOD's
  Cholesky fails (``NORMAL_SHIFTS``), and the point is still optimal;
* from the optimal basis of other loads (dual feasible, primal infeasible
  for these loads) the dual simplex pivots reach the dual simplex's vertex;
* the normal-equation path and the Clarabel path give the same vertex.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

import rigidity.mechanics._contact_ipm as ipm
from rigidity import FloppyNetworkError, Network, rigid_limit
from rigidity.mechanics._contact_linalg import GAP_RTOL, spanning_working_set
from rigidity.mechanics._contact_state import _setup
from rigidity.testing.strategies import budget, layered_packing, packings

RES = 1e-12


def _problem(net, eps, F):
    e, Fa, free, R = _setup(net, eps, F)
    return R.tocsr(), e, Fa[free].reshape(-1)


def _active(f, F):
    top = max(float(np.abs(F).max()), float(f.max()))
    return f > 1e-9 * top


def test_normal_lp_shift_grows_only_when_the_cholesky_fails(monkeypatch):
    """A free disk without contacts: a zero column of ``R``, so the
    unshifted normal matrix is singular.  With ``NORMAL_SHIFTS = (0,)``
    the method fails; with ``(0, 1e-20)`` it takes the second shift, and its
    point is feasible to its tolerances and optimal (the dual simplex's
    objective)."""
    pytest.importorskip("cvxopt")
    import rigidity.mechanics._lp_ipm as lp

    net = Network([[-1, 0], [1, 0], [0, 1.7], [5, 5]], [[0, 2], [1, 2]], pinned=[0, 1])
    eps, F = np.array([0.01, 0.02]), np.array([[0, 0], [0, 0], [0.1, -1], [0, 0]])
    ref = rigid_limit(net, eps, F, lp_method="highs-ds")
    R, e, Ff = _problem(net, eps, F)
    monkeypatch.setattr(lp, "NORMAL_SHIFTS", (0.0,))
    with pytest.raises(ipm.IpmFailed, match="NotPositiveDefinite"):
        lp.normal_lp(R, e, Ff, ipm.IpmFailed)
    monkeypatch.setattr(lp, "NORMAL_SHIFTS", (0.0, 1e-20))
    f, u, lam, it, acc = lp.normal_lp(R, e, Ff, ipm.IpmFailed)
    assert f.min() > 0 and lam.min() > 0
    assert np.abs(R.T @ f + Ff).max() <= lp.LP_PRIMAL_TOL * (1.0 + float(np.abs(Ff).max()))
    opt = float(e @ ref.forces)
    assert abs(float(e @ f) - opt) <= 1e-6 * max(1.0, abs(opt))


def _repair_case(net, eps, F, F2):
    """The dual simplex's vertex for ``F``, and ``_vertex`` started from the
    optimal basis for the loads ``F2``; None when that basis is not a basis
    (a degenerate vertex whose completion is floppy or not square)."""
    try:
        ref = rigid_limit(net, eps, F, lp_method="highs-ds")
        other = rigid_limit(net, eps, F2, lp_method="highs-ds")
    except FloppyNetworkError:
        return None
    R, e, Ff = _problem(net, eps, F)
    _, _, Ff2 = _problem(net, eps, F2)
    N = R.shape[1]
    B, floppy = spanning_working_set(other.forces > 0, -np.abs(other.gaps), net.n_sites,
                                     net.bonds, net.pinned)
    if floppy or int(B.sum()) != N or N == 0:
        return None
    import scipy.sparse.linalg as spla
    try:
        lu = spla.splu(R[B].tocsc(), permc_spec="COLAMD")
    except RuntimeError:
        return None
    u = lu.solve(e[B])
    Ru = R @ u
    gaps = e - Ru
    gaps[B] = -np.inf
    dual_feasible = float(gaps.max()) <= GAP_RTOL * (float(np.abs(e).max()) +
                                                      float(np.abs(Ru).max()))
    fB = lu.solve(-Ff, trans="T")
    fscale = max(float(np.abs(Ff).max()), float(ref.forces.max()))
    out = ipm._vertex(R, e, Ff, B, fscale)
    return ref, out, dual_feasible, float(fB.min()) / fscale, (R, Ff)


@settings(max_examples=budget(30), deadline=None)
@given(packings(max_layers=3, max_cols=5), st.integers(0, 2**31 - 1))
def test_dual_simplex_pivots_from_a_dual_feasible_basis(p, seed):
    """The optimal basis of other loads is dual feasible (the reduced costs,
    the gaps, do not depend on the loads); when it is not primal feasible for
    these loads the dual simplex pivots of ``_vertex`` must reach the
    oracle's vertex: same active contacts and forces, KKT-checked."""
    net, eps, F = p.network, p.mismatch, np.asarray(p.loads, dtype=float)
    rng = np.random.default_rng(seed)
    F2 = F * rng.uniform(0.5, 2.0, size=(F.shape[0], 1))
    F2[:, 0] += 0.3 * rng.normal(size=F.shape[0]) * np.abs(F[:, 1])
    case = _repair_case(net, eps, F, F2)
    assume(case is not None and case[2])
    ref, out, _, fmin, (R, Ff) = case
    event("dual pivots ran" if fmin < 0 else "optimal start")
    assert out is not None
    f, u = out
    fs = max(float(np.abs(Ff).max()), float(ref.forces.max()))
    assert np.array_equal(_active(f, Ff), ref.active)
    np.testing.assert_allclose(f, ref.forces, rtol=0, atol=1e-9 * fs)
    r = R.T @ f + Ff
    assert float(np.abs(r).max()) <= RES * float((abs(R.T) @ f + np.abs(Ff)).max())


def test_dual_simplex_pivots_repair_a_pile_basis():
    """A pile under gravity and lateral loads: the optimal basis under
    gravity alone has negative forces for these loads (so the dual pivots
    must run) and ``_vertex`` still ends at the dual simplex's vertex."""
    p = layered_packing(6, 8, seed=4, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, np.asarray(p.loads, dtype=float)
    F2 = F.copy()
    F2[:, 0] += 0.3 * np.random.default_rng(2).normal(size=F.shape[0]) * np.abs(F[:, 1])
    ref, out, dual_feasible, fmin, (R, Ff) = _repair_case(net, eps, F2, F)
    assert dual_feasible and fmin < 0
    assert out is not None
    fs = max(float(np.abs(Ff).max()), float(ref.forces.max()))
    assert np.array_equal(_active(out[0], Ff), ref.active)
    np.testing.assert_allclose(out[0], ref.forces, rtol=0, atol=1e-9 * fs)


@pytest.mark.parametrize("seed", [0, 3, 5, 11])
def test_normal_path_and_clarabel_path_give_the_same_vertex(monkeypatch, seed):
    """``rigid_limit`` by the normal-equation interior point alone (Clarabel
    made to fail) and by Clarabel alone (``RIGID_NORMAL_IPM`` off): the same
    active contacts and forces, and the dual simplex's."""
    pytest.importorskip("cvxopt")
    p = layered_packing(12, 14, seed=seed, periodic=False, gapped=True, margin=0.3)
    net, eps, F = p.network, p.mismatch, p.loads

    def no_clarabel(*a, **kw):
        raise ipm.IpmFailed("NotCalled", 0)

    with monkeypatch.context() as mp:
        mp.setattr(ipm, "clarabel_lp", no_clarabel)
        normal = rigid_limit(net, eps, F)
    monkeypatch.setattr(ipm, "RIGID_NORMAL_IPM", False)
    clar = rigid_limit(net, eps, F)
    ref = rigid_limit(net, eps, F, lp_method="highs-ds")
    assert normal.method == clar.method == "ipm+vertex"
    assert normal.relative_residual <= RES and clar.relative_residual <= RES
    fs = float(ref.forces.max())
    for st_ in (normal, ref):
        assert np.array_equal(st_.active, clar.active)
        np.testing.assert_allclose(st_.forces, clar.forces, rtol=0, atol=1e-9 * fs)


@settings(max_examples=budget(30), deadline=None)
@given(st.integers(2, 12), st.integers(0, 2**31 - 1), st.integers(1, 30))
def test_basis_lu_updates_match_dense_solves(N, seed, pivots):
    """:class:`BasisLU` after ``pivots`` row replacements (more than
    ``BASIS_UPDATES``: refactorisations too) against numpy's dense solve
    of the current basis matrix."""
    import scipy.sparse as sp

    from rigidity.mechanics._contact_linalg import BasisLU

    rng = np.random.default_rng(seed)
    m = 2 * N + 3
    R = sp.random(m, N, density=0.4, random_state=rng, format="csr") + \
        sp.vstack([sp.identity(N), sp.csr_matrix((m - N, N))]).tocsr()
    assume(np.linalg.cond(R[:N].toarray()) < 1e6)
    lu = BasisLU(R, np.arange(N))
    for _ in range(pivots):
        p, j = int(rng.integers(N)), int(rng.integers(m))
        if j in lu.basic:
            continue
        trial = lu.basic.copy()
        trial[p] = j
        if np.linalg.cond(R[trial].toarray()) > 1e6:
            continue
        lu.replace(p, j)
        A = R[lu.basic].toarray()
        h = rng.normal(size=N)
        scale = np.abs(np.linalg.solve(A, h)).max()
        np.testing.assert_allclose(lu.solve(h), np.linalg.solve(A, h), rtol=0,
                                   atol=1e-10 * scale)
        scale = np.abs(np.linalg.solve(A.T, h)).max()
        np.testing.assert_allclose(lu.solve_t(h), np.linalg.solve(A.T, h), rtol=0,
                                   atol=1e-10 * scale)
