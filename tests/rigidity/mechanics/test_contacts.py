""":mod:`rigidity.mechanics.contacts`: push-only contacts and the rigid limit.

References are independent of the solvers under test:

* soft contacts: brute force over every subset of closed contacts of a tiny
  network (dense numpy ``lstsq``), keeping the subset whose elastic solution
  satisfies the contact law (the forces are unique, being the minimiser of a
  strictly convex QP);
* rigid limit: the dual LP ``max F . u`` s.t. ``eps - R u <= 0`` solved on
  its own with the dense rigidity matrix of :mod:`naive`; equal objectives
  (strong duality) certify optimality of the forces;
* contact lists: an O(n^2) double loop.
"""

from __future__ import annotations

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from rigidity import (
    ContactState,
    FloppyNetworkError,
    Network,
    disk_contacts,
    rigid_limit,
    solve_unilateral,
)
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.testing.strategies import budget, layered_packing, packings

TOL = 1e-9


def check_contact_law(st, net, eps, F, ks=None):
    """f >= 0, equilibrium, and complementarity (soft: f = ks max(0, gap))."""
    R = naive.dense_R(net)
    f = st.forces
    fs = max(float(np.abs(F).max()), float(f.max()))
    assert f.min() >= 0
    assert np.array_equal(st.active, f > 0)
    assert np.abs(R.T @ f + naive.free_loads(net, F)).max() <= TOL * fs
    u = st.displacements[~net.is_pinned].reshape(-1)
    gaps = st.gaps
    np.testing.assert_allclose(gaps, eps - R @ u, atol=1e-12, rtol=0)
    lscale = float(np.abs(gaps).max()) + 1e-300
    if ks is None:  # rigid: no overlap, closed where pushing
        assert gaps.max() <= TOL * lscale
        assert np.abs(gaps[st.active]).max(initial=0) <= TOL * lscale
    else:
        np.testing.assert_allclose(f, ks * np.maximum(gaps, 0), rtol=1e-9, atol=TOL * fs)
    assert st.n_redundant == st.decomposition.n_redundant


small_problems = st.tuples(
    st.integers(2, 4),                    # free sites
    st.integers(0, 2**32 - 1),            # seed
    st.sampled_from([0.1, 1.0, 100.0]),   # scale
)


def make_small(n_free, seed):
    """Free sites above three pinned ones, random candidate contacts (<= 8)."""
    rng = np.random.default_rng(seed)
    pin = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    pos = np.vstack([pin, rng.uniform([0, 0.5], [2, 2], (n_free, 2))])
    n = pos.shape[0]
    pairs = [(i, j) for i in range(n) for j in range(max(i + 1, 3), n)]
    rng.shuffle(pairs)
    bonds = np.array(sorted(pairs[:8]))
    net = Network(pos, bonds, pinned=[0, 1, 2])
    eps = 0.05 * rng.standard_normal(bonds.shape[0])
    k = rng.uniform(0.5, 2.0, bonds.shape[0])
    F = np.zeros((n, 2))
    F[3:] = rng.normal([0, -1], 0.5, (n_free, 2))
    return net, k, eps, F


@settings(max_examples=budget(40))
@given(small_problems)
def test_unilateral_matches_brute_force(case):
    n_free, seed, s = case
    net, k, eps, F = make_small(n_free, seed)
    ref = naive.brute_force_forces(net, s * k, eps, F)
    if ref is None:
        with pytest.raises(FloppyNetworkError):
            solve_unilateral(net, k, eps, F, scale=s)
        return
    st_ = solve_unilateral(net, k, eps, F, scale=s)
    check_contact_law(st_, net, eps, F, ks=s * k)
    fs = max(float(np.abs(F).max()), float(ref.max()))
    np.testing.assert_allclose(st_.forces, ref, rtol=0, atol=1e-8 * fs)
    assert st_.iterations <= 50 + 4 * net.n_bonds + 4 * 60


# ------------------------------------------------------------ rigid limit
def dual_lp_value(net, eps, F):
    """max F . u s.t. eps - R u <= 0 (dense, solved independently)."""
    R = naive.dense_R(net)
    lp = linprog(-naive.free_loads(net, F), A_ub=-R, b_ub=-eps, bounds=(None, None), method="highs")
    assert lp.status == 0
    return -lp.fun


@settings(max_examples=budget(25))
@given(packings(max_layers=3, max_cols=5))
def test_rigid_limit_is_isostatic_and_optimal(p):
    net, eps, F = p.network, p.mismatch, p.loads
    st_ = rigid_limit(net, eps, F)
    check_contact_law(st_, net, eps, F)
    # a vertex: independent active rows (no self stress), so at most 2 n_free
    RA = naive.dense_R(net)[st_.active]
    assert np.linalg.matrix_rank(RA) == RA.shape[0]
    if net.box is None:  # the pebble game's count holds for open networks
        assert st_.n_redundant == 0
    # strong duality certifies optimality: -eps . f == max F . u
    primal = float(-eps @ st_.forces)
    dual = float(naive.free_loads(net, F) @ st_.displacements[~net.is_pinned].reshape(-1))
    ref = dual_lp_value(net, eps, F)
    scale = float(np.abs(eps).max() * st_.forces.sum())
    assert abs(primal - ref) <= 1e-9 * scale
    assert abs(dual - ref) <= 1e-9 * scale


@settings(max_examples=budget(15))
@given(packings(max_layers=2, max_cols=4), st.sampled_from([1.0, 30.0, 1e3]))
def test_unilateral_on_packings(p, s):
    net, eps, F = p.network, p.mismatch, p.loads
    st_ = solve_unilateral(net, 1.0, eps, F, scale=s)
    check_contact_law(st_, net, eps, F, ks=s * np.ones(net.n_bonds))


def test_soft_forces_converge_to_rigid_limit():
    """f(s) -> f_rigid, and in finitely many decades: once s exceeds a
    finite s_c the active set is that of the rigid limit, which is isostatic,
    so statics alone fixes the forces and they agree to rounding (``1e-14 s``
    relative); below s_c the soft packing has more (redundant) contacts."""
    p = layered_packing(3, 5, seed=7)
    net, eps, F = p.network, p.mismatch, p.loads
    rig = rigid_limit(net, eps, F)
    fs = float(rig.forces.max())
    scales = [10.0 ** e for e in range(0, 9)]
    errs, same = [], []
    for s in scales:
        st_ = solve_unilateral(net, 1.0, eps, F, scale=s)
        errs.append(float(np.abs(st_.forces - rig.forces).max()) / fs)
        same.append(bool(np.array_equal(st_.active, rig.active)))
        # the soft overlaps vanish like 1 / s: at most f / (s k)
        assert st_.gaps.max() <= st_.forces.max() / s * (1 + 1e-9)
    assert errs[0] > 1e-2  # the soft packing is really different
    # once the active sets agree (from some s_c on) the forces agree to rounding
    first = same.index(True)
    assert all(same[first:]) and first < len(scales) - 2
    for s, e in zip(scales[first:], errs[first:]):
        assert e <= 1e-14 * max(1.0, s) + 1e-12
    # the rounding in f = s k (eps - R u) grows like s: the tolerance above


def test_rigid_limit_example_and_repr():
    pos = [[-1, 0], [0, -1.1], [1, 0.05], [0, 1]]
    net = Network(pos, [[0, 3], [1, 3], [2, 3]], pinned=[0, 1, 2])
    F = [[0, 0]] * 3 + [[0, -1]]
    st_ = rigid_limit(net, [0.01, -0.02, 0.005], F)
    assert isinstance(st_, ContactState)
    assert "ContactState(" in repr(st_) and "n_active=2" in repr(st_)
    assert st_.scale == np.inf and st_.method == "ipm+vertex"
    for a in (st_.forces, st_.gaps, st_.active, st_.displacements):
        with pytest.raises(ValueError):
            a[0] = 0
    # two closed contacts at unit vectors e0, e2 balance the weight: check by hand
    R = naive.dense_R(net)
    f = np.linalg.solve(R[[0, 2]].T, np.array([0.0, 1.0]))
    np.testing.assert_allclose(st_.forces[[0, 2]], f, rtol=1e-12)


# ----------------------------------------------------------------- errors
def test_floppy_and_invalid_inputs():
    net = Network([[0, 0], [1, 0], [5, 5]], [[0, 1]], pinned=[0])
    F = [[0, 0], [0, 0], [0, -1]]
    with pytest.raises(FloppyNetworkError, match="no candidate contact"):
        solve_unilateral(net, 1.0, [0.1], F)
    with pytest.raises(FloppyNetworkError):
        rigid_limit(net, [0.1], F)
    # a disk on one support under a sideways load: pushes cannot hold it
    net = Network([[0, 0], [0, 1]], [[0, 1]], pinned=[0])
    with pytest.raises(FloppyNetworkError, match="infeasible"):
        solve_unilateral(net, 1.0, [0.0], [[0, 0], [1, -1]])
    # pulling a disk off its support
    with pytest.raises(FloppyNetworkError):
        rigid_limit(net, [0.0], [[0, 0], [0, 1]])
    with pytest.raises(InvalidNetworkError, match="scale"):
        solve_unilateral(net, 1.0, [0.0], None, scale=0.0)
    with pytest.raises(InvalidNetworkError, match="maxiter"):
        solve_unilateral(net, 1.0, [0.0], None, maxiter=0)
    with pytest.raises(InvalidNetworkError, match="stiffness"):
        solve_unilateral(net, -1.0, [0.0], None)
    with pytest.raises(InvalidNetworkError, match="mismatch"):
        rigid_limit(net, [0.0, 1.0], None)
    with pytest.raises(InvalidNetworkTypeError):
        rigid_limit("net", [0.0], None)
    pinned2 = Network([[0, 0], [1, 0]], [[0, 1]], pinned=[0, 1])
    with pytest.raises(InvalidNetworkError, match="two pinned sites"):
        rigid_limit(pinned2, [0.1], None)


def test_no_loads_overlaps_relax():
    """Without loads a free disk pushed by overlaps moves until every
    contact is open (forces 0) in both limits."""
    net = Network([[0, 0], [2, 0], [1, 0.2]], [[0, 2], [1, 2]], pinned=[0, 1])
    st_ = solve_unilateral(net, 1.0, [-0.5, 0.05], None)
    assert not st_.active.any() and st_.gaps.max() <= 1e-12


# -------------------------------------------------------------- contacts
def brute_contacts(pos, rad, margin, box):
    out = []
    n = len(pos)
    for i in range(n):
        for j in range(i + 1, n):
            d = pos[j] - pos[i]
            if box is not None:
                d[0] -= box[0] * np.round(d[0] / box[0])
            g = np.hypot(*d) - rad[i] - rad[j]
            if g <= margin:
                out.append((i, j, -g))
    return out


@settings(max_examples=budget(30))
@given(st.integers(0, 2**32 - 1), st.booleans(), st.sampled_from([0.0, 0.1, 0.5]))
def test_disk_contacts_matches_brute_force(seed, periodic, margin):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 25))
    pos = rng.uniform(0, 5, (n, 2))
    rad = rng.uniform(0.2, 0.8, n)
    box = (5.0, None) if periodic else None
    bonds, eps = disk_contacts(pos, rad, margin=margin, box=box)
    ref = brute_contacts(pos, rad, margin, None if box is None else (5.0,))
    assert bonds.tolist() == [[i, j] for i, j, _ in ref]
    np.testing.assert_allclose(eps, [e for *_, e in ref], rtol=0, atol=1e-12)


def test_disk_contacts_validation():
    with pytest.raises(InvalidNetworkError, match="radii"):
        disk_contacts([[0, 0], [1, 0]], [1.0, -1.0])
    with pytest.raises(InvalidNetworkError, match="radii"):
        disk_contacts([[0, 0], [1, 0]], [1.0])
    with pytest.raises(InvalidNetworkError, match="margin"):
        disk_contacts([[0, 0], [1, 0]], [1.0, 1.0], margin=-1)
    b, e = disk_contacts([[0, 0]], [1.0])
    assert b.shape == (0, 2) and e.shape == (0,)


# ------------------------------------------------------- LP methods
def check_vertex(st_, net):
    """Independent active rows of R (a basic solution): no self stress."""
    RA = naive.dense_R(net)[st_.active]
    assert np.linalg.matrix_rank(RA) == RA.shape[0] <= 2 * int((~net.is_pinned).sum())
    if net.box is None:  # the pebble game's count holds for open networks
        assert st_.n_redundant == 0


@settings(max_examples=budget(20))
@given(packings(max_layers=3, max_cols=5), st.booleans())
def test_rigid_limit_lp_methods_agree(p, touching):
    """Interior point + crossover and dual simplex: both a vertex; the same
    forces for generic gaps.  ``touching``: every candidate contact just
    touches (eps = 0), so every feasible force is optimal (a degenerate LP
    whose interior-point optimum is not a vertex until crossover)."""
    net, F = p.network, p.loads
    eps = np.zeros(net.n_bonds) if touching else p.mismatch
    ds = rigid_limit(net, eps, F, lp_method="highs-ds")
    ipm = rigid_limit(net, eps, F, lp_method="highs-ipm")
    assert (ds.method, ipm.method) == ("highs-ds", "highs-ipm")  # no fallback needed
    for st_ in (ds, ipm):
        check_contact_law(st_, net, eps, F)
        check_vertex(st_, net)
    if not touching:
        assert np.array_equal(ipm.active, ds.active)
        fs = max(float(np.abs(F).max()), float(ds.forces.max()))
        np.testing.assert_allclose(ipm.forces, ds.forces, rtol=0, atol=1e-9 * fs)


def test_rigid_limit_ipm_falls_back_to_a_vertex(monkeypatch):
    """An interior-point answer that is not basic (crossover switched off
    here) is re-solved by the dual simplex, and ``method`` says so."""
    import warnings

    import scipy.optimize

    real = scipy.optimize.linprog

    def no_crossover(*a, method, **kw):
        if method != "highs-ipm":
            return real(*a, method=method, **kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.optimize.OptimizeWarning)
            return real(*a, method=method, options={"run_crossover": "off"}, **kw)

    p = layered_packing(3, 5, seed=1, periodic=False, gapped=True)
    net, F = p.network, p.loads
    eps = np.zeros(net.n_bonds)  # degenerate: the interior optimum is not a vertex
    monkeypatch.setattr(scipy.optimize, "linprog", no_crossover)
    R, Ff = naive.dense_R(net), naive.free_loads(net, F)
    raw = no_crossover(-eps, A_eq=R.T, b_eq=-Ff, bounds=(0, None), method="highs-ipm")
    assert raw.status == 0 and (raw.x > 0).sum() > R.shape[1]  # really not a vertex
    st_ = rigid_limit(net, eps, F, lp_method="highs-ipm")
    assert st_.method == "highs-ds"
    check_contact_law(st_, net, eps, F)
    check_vertex(st_, net)


def test_rigid_limit_lp_method_validation():
    net = Network([[0, 0], [0, 1]], [[0, 1]], pinned=[0])
    for bad in ("simplex", "highs", None, 1):
        with pytest.raises(InvalidNetworkError, match="lp_method"):
            rigid_limit(net, [0.0], [[0, 0], [0, -1]], lp_method=bad)
