"""Stalls of the contact solver on stiff piles at I >= 1e5 (issue 17).

There the interior point's closed set was right, but the active network is
floppy (disks on a single vertical contact) and its sub-network solve, the
shifted least-norm solve of ``R_B^T K R_B`` (condition ``~ 1e10``), stalled
at a relative residual of 4e-8 (IPM at 1e-12) to 5e-4 (at 1e-8), above the
acceptance ``CHECK_RTOL = 1e-8``: every IPM-started block phase failed, and
the single-pivot fallback ran for minutes.  The saddle-point solve
(:func:`augmented_qp`) reaches 1e-16 on the same sets in two refinement
steps.
"""

from __future__ import annotations

import numpy as np
import pytest

import rigidity.mechanics._contact_ipm as ipm
from rigidity import Network, solve_unilateral
from rigidity.mechanics._contact_linalg import (
    AUG_SHIFT,
    EQP_RTOL,
    GAP_RTOL,
    WorkCounter,
    augmented_qp,
    sub_network_qp,
)
from rigidity.mechanics._contact_state import _setup

EPS = np.finfo(float).eps


def stiff(H, seed, I, dR=0.1):
    from granular.observables.stiff_limit import stiff_pile_problem

    pile, _, eps, F = stiff_pile_problem(H, H, dR, seed)
    return pile.network(), eps, F, I * H / dR


def reduced(net, eps, F_all):
    _, F2, free, R = _setup(net, eps, F_all)
    return R, F2[free].reshape(-1), free


def kkt_violation(net, eps, F_all, st, lam):
    """The KKT conditions checked from scratch: equilibrium (relative),
    ``f >= 0``, no overlap of inactive contacts and the contact law on the
    active ones in displacement units (both relative to ``max |eps| + max |R
    u|``)."""
    R, F, free = reduced(net, eps, F_all)
    f = np.asarray(st.forces)
    u = np.asarray(st.displacements)[free].reshape(-1)
    Ru = R @ u
    gaps = eps - Ru
    lscale = float(np.abs(eps).max()) + float(np.abs(Ru).max())
    r = R.T @ f + F
    equil = float(np.abs(r).max()) / float((abs(R.T) @ np.abs(f) + np.abs(F)).max())
    A = f > 0
    return (equil, float(-f.min()), float(gaps[~A].max()) / lscale,
            float(np.abs(f[A] / lam - gaps[A]).max()) / lscale)


def test_augmented_qp_one_disk_on_a_vertical_contact():
    """A disk on one vertical stiff contact: its horizontal motion is
    floppy.  The force is the weight, the vertical displacement is exact, and
    the floppy component is the reference's (the solve is for the correction)."""
    net = Network([[0.0, 0.0], [0.0, 1.0]], [[0, 1]], pinned=[0])
    eps = np.array([1e-3])
    F_all = np.array([[0.0, 0.0], [0.0, -1.0]])
    R, F, _ = reduced(net, eps, F_all)
    k = np.array([1e12])
    uref = np.array([0.3, 0.0])
    u, f, equil, law = augmented_qp(R, k, eps - R @ uref, F)
    u = uref + u
    assert f[0] == pytest.approx(1.0, rel=4 * EPS)
    assert equil <= EQP_RTOL and law <= EQP_RTOL
    assert u[0] == pytest.approx(0.3, abs=1e-15)
    # (R u)_0 = eps - f / k: the elongation rate of the bond is u_y of site 1
    assert (R @ u)[0] == pytest.approx(1e-3 - 1e-12, rel=1e-13)


@pytest.mark.parametrize("H, seed, I", [(8, [0, 8, 2], 1e6), (16, [0, 16, 3], 1e5)])
def test_augmented_qp_on_the_ipm_sets_of_stiff_piles(H, seed, I):
    """On the IPM's closed set (floppy, no self stress) the forces are fixed by
    equilibrium alone: the dense least-squares solution of ``R_B^T f = -F``.
    The saddle-point solve matches it, and its correction is orthogonal to
    the floppy motions of ``R_B`` (to rounding / gamma)."""
    net, eps, F_all, lam = stiff(H, seed, I)
    R, F, _ = reduced(net, eps, F_all)
    ks = np.full(net.n_bonds, lam)
    pt = ipm.clarabel_forces(R, 1.0 / ks, eps, F, tol=1e-12)
    B, _ = ipm.closed_contacts(R, eps, F, pt)
    RB = R[B].toarray()
    _, s, Vt = np.linalg.svd(RB)
    rank = int(np.sum(s > 1e-10 * s[0]))
    assert rank == int(B.sum()) < R.shape[1]  # independent contacts, floppy network
    f_dense = np.linalg.lstsq(RB.T, -F, rcond=None)[0]
    d, f, equil, law = augmented_qp(R[B], ks[B], eps[B] - R[B] @ pt.u, F)
    assert equil <= EQP_RTOL and law <= EQP_RTOL
    np.testing.assert_allclose(f, f_dense, rtol=0, atol=1e-12 * np.abs(f_dense).max())
    # floppy motions of the closed set: only the rounding of the equilibrium rows
    # divided by gamma (a few ulps of the force scale / gamma)
    null = Vt[rank:]
    gamma = AUG_SHIFT * lam
    fscale = max(np.abs(F).max(), np.abs(f).max())
    assert np.abs(null @ d).max() <= 64 * EPS * fscale / gamma


def test_the_shifted_solve_stalled_on_those_sets():
    """The failure that made the solver stall (H = 32, sample 3, I = 1e6,
    scaled down to H = 16, sample 3, I = 1e5, where the same happens): the
    block phase's sub-network solve without the saddle-point solve is
    refused (or above EQP_RTOL), with it it reaches EQP_RTOL."""
    from rigidity.mechanics import _contact_linalg as cl

    net, eps, F_all, lam = stiff(16, [0, 16, 3], 1e5)
    R, F, _ = reduced(net, eps, F_all)
    ks = np.full(net.n_bonds, lam)
    pt = ipm.clarabel_forces(R, 1.0 / ks, eps, F)
    B, _ = ipm.closed_contacts(R, eps, F, pt)
    e = eps - R @ pt.u
    raw = cl._solve_system(R[B], ks[B], e[B], F, [], "shifted", cl.MINRES_RTOL, None)
    sol = sub_network_qp(R, ks, e, F, B, [], False, WorkCounter(), polish=False)
    assert sol is not None
    fB = sol[1]
    r = R[B].T @ fB + F
    rel = np.abs(r).max() / (abs(R[B].T) @ np.abs(fB) + np.abs(F)).max()
    assert rel <= EQP_RTOL < raw.relative_residual


def sweep(net, eps, F, H, Is, dR=0.1, **kw):
    prev, out = None, []
    for I in Is:
        st = solve_unilateral(net, 1.0, eps, F, I * H / dR, initial=prev,
                              maxiter=50 + 20 * net.n_bonds, **kw)
        prev = np.asarray(st.active).copy()
        out.append(st)
    return out


def test_H8_sample2_warm_sweep_to_large_I_matches_the_oracles():
    """H = 8, sample 2 (``examples/overconstraint_of_I.py``): the solve at
    I = 1e5, warm-started from 1e4, stalled (> 60 s CPU).  Now every point of
    the warm sweep 1e3 ... 1e6 returns without the single-pivot fallback,
    KKT-exact, with the forces and active sets of the ``"active-set"`` and
    ``"block"`` oracles (cold)."""
    H = 8
    Is = [1e3, 1e4, 1e5, 1e6]
    net, eps, F, _ = stiff(H, [0, 8, 2], 1.0)
    for I, st in zip(Is, sweep(net, eps, F, H, Is)):
        lam = I * H / 0.1
        assert "active-set" not in st.method, (I, st.method)
        equil, neg, overlap, law = kkt_violation(net, eps, F, st, lam)
        assert equil <= 1e-12 and neg <= 0 and overlap <= GAP_RTOL and law <= GAP_RTOL
        for method in ("active-set", "block"):
            old = solve_unilateral(net, 1.0, eps, F, lam, method=method,
                                   maxiter=50 + 20 * net.n_bonds)
            Ru = eps - np.asarray(old.gaps)
            tol = 64 * EPS * lam * (np.abs(eps).max() + np.abs(Ru).max()) \
                + 1e-12 * float(old.forces.max())
            np.testing.assert_allclose(st.forces, old.forces, rtol=0, atol=tol)
            assert np.array_equal(st.active, old.active), (I, method)


def test_H16_sample3_cold_at_1e6_without_fallback():
    """H = 16, sample 3 (a sample whose sweep fell back at I >= 1e3 before):
    cold at I = 1e6 it returns from the interior point and the block phase
    (the sub-network solve on its floppy set is the saddle-point one),
    KKT-exact, equal to the single-pivot oracle."""
    H, I = 16, 1e6
    net, eps, F, lam = stiff(H, [0, 16, 3], I)
    st = solve_unilateral(net, 1.0, eps, F, lam)
    assert st.method in ("ipm+normal+polish", "ipm+normal+block", "ipm+polish", "ipm+block"), \
        st.method
    assert st.decomposition.n_floppy > 0
    equil, neg, overlap, law = kkt_violation(net, eps, F, st, lam)
    assert equil <= 1e-12 and neg <= 0 and overlap <= GAP_RTOL and law <= GAP_RTOL
    assert st.n_ties == 0
    old = solve_unilateral(net, 1.0, eps, F, lam, method="active-set",
                           maxiter=50 + 20 * net.n_bonds)
    Ru = eps - np.asarray(old.gaps)
    tol = 64 * EPS * lam * (np.abs(eps).max() + np.abs(Ru).max()) + 1e-12 * old.forces.max()
    np.testing.assert_allclose(st.forces, old.forces, rtol=0, atol=tol)
    differ = np.flatnonzero(st.active != old.active)
    assert np.all(np.maximum(st.forces[differ], old.forces[differ]) <= tol)


def test_ties_flag_contacts_at_the_threshold():
    """A disk on three pinned disks (below, below right, below left), the
    weight exactly ``k eps_0`` of the vertical contact and the two diagonal
    ones touching (gap 0): the answer is the vertical contact alone, with ``u
    = 0`` the only optimal displacement (any sideways motion overlaps a
    diagonal contact), so both diagonal contacts have force 0 *and* gap 0.
    Their state is a tie, reported; the vertical contact is not one."""
    net = Network([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]],
                  [[0, 2], [1, 2], [3, 2]], pinned=[0, 1, 3])
    eps = np.array([1e-3, 0.0, 0.0])
    F_all = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, -1.0], [0.0, 0.0]])
    st = solve_unilateral(net, 1e3, eps, F_all)
    assert st.active.tolist() == [True, False, False]
    assert st.forces[0] == pytest.approx(1.0, rel=1e-12)
    assert st.ties.tolist() == [False, True, True] and st.n_ties == 2
    clear = solve_unilateral(net, 1e3, [1e-3, -0.01, -0.01], F_all)  # clearly open
    assert clear.n_ties == 0 and "n_ties=0" in repr(clear)
