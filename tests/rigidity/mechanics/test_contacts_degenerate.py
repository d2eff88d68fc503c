"""Degeneracy and cycling in the active-set method of
:func:`rigidity.solve_unilateral` (``rigidity.mechanics._contact_linalg``).

References: the brute-force enumeration and the KKT check of
:mod:`test_contacts`, the block method (a different algorithm: semismooth
Newton on the displacements), and, for the cycling guard, the LP
:func:`degenerate_escape` checked against the KKT conditions it claims.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from naive import brute_force_forces, dense_R, free_loads
from test_contacts import check_contact_law, make_small, small_problems

import rigidity.mechanics._contact_linalg as cl
from rigidity import FloppyNetworkError, rigid_limit, solve_unilateral
from rigidity.testing.strategies import budget, packings


def q(f, ks, eps):
    return float(np.sum(f * f / (2 * ks)) - eps @ f)


def test_lattice_stiff_pile_that_cycled_converges():
    """Regression: H = 16 stiff pile, seed [0, 2], I = 100.  With floppy
    working sets and 1e-8-accurate shifted solves, the single-pivot method
    cycled through four working sets (> 10^5 steps, ConvergenceError), and so
    did the block method's safeguard.  Both now terminate with the same
    forces, satisfying the contact law."""
    from granular.observables.stiff_limit import stiff_pile_problem

    H, dR, I = 16, 0.1, 100.0
    pile, _, eps, F = stiff_pile_problem(H, H, dR, [0, 2])
    net = pile.network()
    lam = I * H / dR
    ks = lam * np.ones(net.n_bonds)
    single = solve_unilateral(net, 1.0, eps, F, lam, method="active-set", maxiter=5000)
    block = solve_unilateral(net, 1.0, eps, F, lam, maxiter=5000)
    for s in (single, block):
        check_contact_law(s, net, eps, F, ks=ks)
        assert s.relative_residual < 1e-12
    scale = float(single.forces.max())
    assert float(np.abs(block.forces - single.forces).max()) <= 1e-9 * scale
    assert np.array_equal(block.active, single.active)
    # the stiff limit: few redundant contacts left at I = 100
    assert single.n_redundant <= rigid_limit(net, eps, F).n_redundant + 5


def _kkt_u(net, ks, eps, F, f, u, tol=1e-8):
    """The contact law holds for forces f with displacements u."""
    R = dense_R(net)
    gaps = eps - R @ u
    fs = max(float(np.abs(F).max()), float(f.max()))
    ls = float(np.abs(eps).max()) + float(np.abs(R @ u).max())
    assert np.abs(R.T @ f + free_loads(net, F)).max() <= tol * fs
    on = f > 0
    np.testing.assert_allclose(f[on], ks[on] * gaps[on], rtol=0, atol=tol * fs)
    assert gaps[~on].max(initial=-1.0) <= tol * ls


@settings(max_examples=budget(25))
@given(packings(max_layers=3, max_cols=4), st.sampled_from([1e-2, 1.0, 30.0]))
def test_escape_certifies_the_optimum(p, s):
    net, eps, F = p.network, p.mismatch, p.loads
    try:
        st_ = solve_unilateral(net, 1.0, eps, F, scale=s)
    except FloppyNetworkError:
        return
    R = dense_R(net)
    ks = s * np.ones(net.n_bonds)
    what, u = cl.degenerate_escape(sp.csr_matrix(R), ks, eps, np.array(st_.forces))
    assert what == "optimal"
    _kkt_u(net, ks, eps, F, st_.forces, u)


@settings(max_examples=budget(25))
@given(packings(max_layers=3, max_cols=4), st.sampled_from([1e-2, 1.0, 30.0]))
def test_escape_descends_or_certifies_from_the_lp_vertex(p, s):
    """From the rigid-limit vertex (feasible, usually not optimal at finite
    scale) the LP either gives a feasible point of strictly lower q, or
    certifies the vertex, which is then the soft solution too."""
    net, eps, F = p.network, p.mismatch, p.loads
    try:
        v = rigid_limit(net, eps, F)
    except FloppyNetworkError:
        return
    R = dense_R(net)
    ks = s * np.ones(net.n_bonds)
    f0 = np.array(v.forces)
    ref = solve_unilateral(net, 1.0, eps, F, scale=s)
    what, x = cl.degenerate_escape(sp.csr_matrix(R), ks, eps, f0)
    fs = max(float(np.abs(F).max()), float(f0.max()))
    if what == "optimal":
        np.testing.assert_allclose(f0, ref.forces, rtol=0, atol=1e-8 * fs)
        _kkt_u(net, ks, eps, F, f0, x)
    else:
        assert x.min() >= 0
        assert np.abs(R.T @ x + free_loads(net, F)).max() <= 1e-9 * fs
        assert q(x, ks, eps) < q(f0, ks, eps)
        assert q(x, ks, eps) >= q(np.array(ref.forces), ks, eps) - 1e-9 * abs(q(f0, ks, eps))


class _CryingWolf(cl._Visited):
    """A cycling watch that reports the second working set of a solve as met
    before (once), so the guard's LP runs on a point that is not degenerate."""

    cried = False

    def met(self, B):
        if not _CryingWolf.cried and len(self._keys) == 1:
            _CryingWolf.cried = True
            return True
        return super().met(B)


@settings(max_examples=budget(30))
@given(small_problems)
def test_cycling_guard_path_matches_brute_force(case):
    """The guard's path (LP, step, new spanning working set) on its own: with
    a watch that raises a false alarm at the second working set, the method
    still ends on the brute-force forces."""
    n_free, seed, s = case
    net, k, eps, F = make_small(n_free, seed)
    ref = brute_force_forces(net, s * k, eps, F)
    if ref is None:
        return
    mp = pytest.MonkeyPatch()
    mp.setattr(cl, "_Visited", _CryingWolf)
    _CryingWolf.cried = False
    try:
        st_ = solve_unilateral(net, k, eps, F, scale=s, method="active-set")
    finally:
        mp.undo()
    check_contact_law(st_, net, eps, F, ks=s * k)
    assert st_.degeneracy_lps == (1 if _CryingWolf.cried else 0)
    assert _CryingWolf.cried or st_.iterations == 0
    fs = max(float(np.abs(F).max()), float(ref.max()))
    np.testing.assert_allclose(st_.forces, ref, rtol=0, atol=1e-8 * fs)


def test_spanning_working_set_keeps_the_support_and_spans():
    from granular.observables.stiff_limit import stiff_pile_problem
    from rigidity import decompose

    pile, _, eps, F = stiff_pile_problem(8, 8, 0.1, 5)
    net = pile.network()
    S = np.array(rigid_limit(net, eps, F).active)
    B, floppy = cl.spanning_working_set(S, eps, net.n_sites, net.bonds, net.pinned)
    full = decompose(net)
    sub = decompose((net.n_sites, net.bonds[B]), pinned=net.pinned)
    assert B[S].all() and floppy == full.n_floppy
    assert sub.rank == full.rank and sub.n_floppy == full.n_floppy
    assert sub.n_redundant == decompose((net.n_sites, net.bonds[S]), pinned=net.pinned).n_redundant
