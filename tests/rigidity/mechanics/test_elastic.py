""":mod:`rigidity.mechanics.elastic`: rigidity matrix and linear elastic solves, checked
against the 50-digit mpmath oracle :class:`naive.MPElastic`.

Tolerances.  A backward-stable solve of ``A u = b`` (``A = R^T K R``) has a
relative forward error of at most about ``kappa(A) * eps`` (``eps`` the
float64 machine epsilon, ``kappa`` the condition number of ``A`` on the
complement of its null space, computed by the oracle).  Forces and
displacements are compared in the max-norm relative to the largest exact
value with ``C * kappa * eps`` and ``C = 100`` (on random small networks the
observed errors stay below ``5 kappa eps``).  The nearly collinear case is
held to the tighter ``C * sqrt(kappa) * eps``: the condition number of
``R`` itself, which iterative refinement reaches.
"""

from __future__ import annotations

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from naive import rel_err

from rigidity import (
    ElasticSolution,
    FloppyNetworkError,
    Network,
    decompose,
    rigidity_matrix,
    solve_elastic,
)
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.lattices import triangular_lattice
from rigidity.testing.strategies import budget, elastic_problems

EPS = np.finfo(np.float64).eps
C = 100.0


def oracle(net, k, eps=None, F=None, mode="auto"):
    return naive.MPElastic(net.positions, net.bonds, net.pinned, k, eps, F, box=net.box, mode=mode)


def check_against(sol, o, c=C, displacements=True):
    tol = c * o.kappa * EPS
    assert rel_err(sol.forces, o.f) <= tol
    if displacements:
        # every site pinned: the exact displacements vanish, and so must ours (the
        # floor `tiny` leaves the relative error of a nonzero u unchanged)
        assert rel_err(sol.displacements, o.u, floor=np.finfo(float).tiny) <= tol


def extension(net, u):
    R, free = rigidity_matrix(net)
    return R @ u[free].reshape(-1)


def equilibrium(net, f, F):
    R, free = rigidity_matrix(net)
    return R.T @ f + F[free].reshape(-1)


# -------------------------------------------------------------- the matrix
def test_rigidity_matrix_matches_naive_convention():
    """Our row b is the naive row (x_i - x_j in i's columns) divided by |d_b|."""
    rng = np.random.default_rng(0)
    pos = rng.random((6, 2))
    bonds = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3], [2, 5]])
    net = Network(pos, bonds, pinned=[1, 4])
    R, free = rigidity_matrix(net)
    assert free.tolist() == [0, 2, 3, 5]
    assert R.format == "csr" and R.shape == (8, 8)
    ref = naive.rigidity_matrix(6, bonds, pos, pinned=[1, 4])
    lengths = net.bond_lengths()
    np.testing.assert_allclose(R.toarray(), ref / lengths[:, None], rtol=0, atol=1e-15)


def test_rigidity_matrix_extension_and_minimum_image():
    # a bond across the periodic side: its vector is the short one
    net = Network([[0.1, 0.0], [3.9, 0.0]], [[0, 1]], box=4.0)
    R, _ = rigidity_matrix(net)
    assert R.toarray().tolist() == [[1.0, 0.0, -1.0, 0.0]]
    # moving site 1 away from site 0 (along -x through the side) stretches it
    u = np.array([0.0, 0.0, -0.01, 0.0])
    assert (R @ u)[0] > 0
    # a rigid translation does not
    assert np.abs(R @ np.tile([0.3, -0.2], 2)).max() == 0.0


def test_rigidity_matrix_pinned_pinned_bond_is_zero_row():
    net = Network([[0, 0], [1, 0], [0.5, 1]], [[0, 1], [1, 2]], pinned=[0, 1])
    R, free = rigidity_matrix(net)
    assert free.tolist() == [2]
    assert R.toarray()[0].tolist() == [0.0, 0.0]


# ------------------------------------------------------------ known cases
def test_pinned_triangle_under_load():
    net = Network([[0, 0], [1.2, 0], [0.4, 0.9]], [[0, 1], [1, 2], [2, 0]], pinned=[0, 1])
    F = np.array([[5.0, 5.0], [0.0, 0.0], [0.3, -1.0]])  # the load on site 0 goes to the ground
    k = np.array([1.0, 2.0, 0.5])
    sol = solve_elastic(net, k, loads=F)
    assert isinstance(sol, ElasticSolution)
    assert sol.method == "direct" and sol.n_floppy == 0
    o = oracle(net, k, None, F)
    check_against(sol, o)
    assert sol.forces[0] == 0.0  # between two pinned sites, no mismatch
    assert np.abs(equilibrium(net, sol.forces, F)).max() <= 10 * EPS
    assert sol.displacements[:2].tolist() == [[0.0, 0.0], [0.0, 0.0]]
    # the load pushes the apex down: both legs compressed
    assert np.all(sol.forces[1:] > 0)


def test_bar_between_pinned_sites_carries_k_eps():
    net = Network([[0, 0], [1, 0.5]], [[0, 1]], pinned=[0, 1])
    k, eps = 3.0, np.array([0.0125])
    sol = solve_elastic(net, k, eps)
    assert sol.forces.tolist() == [k * eps[0]]
    assert sol.displacements.tolist() == [[0.0, 0.0], [0.0, 0.0]]


FLOPPY_METHODS = [("direct", "shifted"), ("minres", "minres")]


@pytest.mark.parametrize("method, used", FLOPPY_METHODS)
def test_bar_with_a_free_end_relaxes_its_mismatch(method, used):
    # one end free: the bar takes its rest length and carries nothing
    net = Network([[0, 0], [1, 0.5]], [[0, 1]], pinned=[0])
    eps = np.array([0.02])
    sol = solve_elastic(net, 1.0, eps, method=method)
    assert sol.method == used and sol.n_floppy == 1
    assert abs(sol.forces[0]) <= 10 * EPS * eps[0]
    assert extension(net, sol.displacements)[0] == pytest.approx(eps[0], rel=1e-12)


@pytest.mark.parametrize("pinned", [None, [0, 1]])
def test_braced_square_self_stress(pinned):
    """K4 (a braced square) with mismatches: a self stress with at least one
    tensile bond (the paper's lemma), in the left null space of R."""
    pos = [[0, 0], [1, 0], [1.1, 0.9], [-0.1, 1.05]]
    bonds = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]]
    net = Network(pos, bonds, pinned=pinned)
    eps = np.array([0.01, -0.004, 0.0, 0.007, 0.002, 0.0])
    k = np.array([1.0, 1.5, 0.7, 1.0, 2.0, 1.2])
    sol = solve_elastic(net, k, eps)
    check_against(sol, oracle(net, k, eps))
    assert sol.forces.min() < 0 < sol.forces.max()
    R, _ = rigidity_matrix(net)
    assert np.abs(R.T @ sol.forces).max() <= C * EPS * np.abs(sol.forces).max()
    if pinned is None:
        # virial: sum_b f_b l_b = sum_i x_i . (R^T f)_i = 0 for a free body
        fl = sol.forces * net.bond_lengths()
        assert abs(fl.sum()) <= C * EPS * np.abs(fl).sum()


def test_free_standing_balanced_loads():
    pos = [[0, 0], [1, 0], [1.1, 0.9], [-0.1, 1.05], [0.5, 1.7]]
    bonds = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [2, 4], [3, 4]]
    net = Network(pos, bonds)
    F = np.array([[1.0, 0.0], [0.0, 0.5], [-0.5, 0.0], [0.0, 0.0], [0.0, 0.0]])
    # balance: cancel the net force with site 3, the torque with a couple on 4 and 0
    F[3] = -F.sum(axis=0)
    c = np.mean(pos, axis=0)
    d = np.asarray(pos) - c
    tau = float(np.sum(d[:, 0] * F[:, 1] - d[:, 1] * F[:, 0]))
    arm = d[4] - d[0]
    couple = -tau / float(arm @ arm) * np.array([-arm[1], arm[0]])
    F[4] += couple
    F[0] -= couple
    eps = np.array([0.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0])
    sol = solve_elastic(net, 1.0, eps, F)
    assert sol.method == "direct"
    o = oracle(net, 1.0, eps, F, mode="free")
    assert float(o.imbalance) <= 1e-15 * np.abs(F).sum()  # F balanced up to rounding
    check_against(sol, o)
    u = sol.displacements
    # no rigid part: zero mean translation and rotation
    assert np.abs(u.sum(axis=0)).max() <= C * EPS * np.abs(u).max() * len(pos)
    rot = np.sum(d[:, 0] * u[:, 1] - d[:, 1] * u[:, 0])
    assert abs(rot) <= C * EPS * np.abs(u).max() * np.abs(d).sum()


def test_unbalanced_force_on_free_standing_network():
    net = Network([[0, 0], [1, 0], [0.4, 0.9]], [[0, 1], [1, 2], [2, 0]])
    with pytest.raises(FloppyNetworkError, match=r"loads are not balanced: net force \(1, 0\)"):
        solve_elastic(net, 1.0, loads=[[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])


def test_unbalanced_torque_on_free_standing_network():
    net = Network([[0, 0], [1, 0], [0.4, 0.9]], [[0, 1], [1, 2], [2, 0]])
    with pytest.raises(FloppyNetworkError, match=r"not balanced: net force \(0, 0\), torque -1"):
        solve_elastic(net, 1.0, loads=[[0.0, 1.0], [0.0, -1.0], [0.0, 0.0]])


@pytest.mark.parametrize("method, used", FLOPPY_METHODS)
def test_pendulum_loaded_along_its_bond(method, used):
    """Floppy (it can swing) but the load has no component along the swing."""
    e = np.array([0.6, 0.8])
    net = Network([[0, 0], [3.0, 4.0]], [[0, 1]], pinned=[0])
    F = np.array([[0.0, 0.0], [0.75, 1.0]])  # 1.25 e, exactly parallel in binary
    sol = solve_elastic(net, 2.0, loads=F, method=method)
    assert sol.n_floppy == 1 and sol.method == used
    # equilibrium at site 1: f e + F = 0, so f = -F.e (tension)
    assert sol.forces[0] == pytest.approx(-1.25, rel=1e-12)
    assert extension(net, sol.displacements)[0] == pytest.approx(1.25 / 2.0, rel=1e-12)
    o = oracle(net, 2.0, None, F, mode="floppy")
    assert o.consistent
    check_against(sol, o, displacements=False)
    # least norm: no swing in u
    assert abs(sol.displacements[1] @ np.array([-e[1], e[0]])) <= 1e-12


@pytest.mark.parametrize("method", ["direct", "minres"])
def test_pendulum_loaded_sideways(method):
    e = np.array([0.6, 0.8])
    net = Network([[0, 0], e * 2.0], [[0, 1]], pinned=[0])
    F = np.array([[0.0, 0.0], [-0.8, 0.6]])
    assert not oracle(net, 1.0, None, F, mode="floppy").consistent
    with pytest.raises(FloppyNetworkError, match=r"floppy motion \(n_floppy=1\).*at sites \[1\]"
                       r".*rigid cluster 0 \(sites \[0, 1\], 1 pinned\).*ground"):
        solve_elastic(net, 1.0, loads=F, method=method)


@pytest.mark.parametrize("method, used", FLOPPY_METHODS)
def test_unloaded_floppy_part_is_harmless(method, used):
    # a pinned triangle (loaded) and, hanging from it, an unloaded two-bar chain
    pos = [[0, 0], [1, 0], [0.5, 0.8], [1.2, 1.5], [2.0, 1.2]]
    bonds = [[0, 1], [1, 2], [2, 0], [2, 3], [3, 4]]
    net = Network(pos, bonds, pinned=[0, 1])
    F = np.zeros((5, 2))
    F[2] = [0.2, -1.0]
    eps = np.array([0.0, 0.01, 0.0, 0.03, -0.02])
    sol = solve_elastic(net, 1.0, eps, F, method=method)
    assert sol.n_floppy == 2 and sol.method == used
    o = oracle(net, 1.0, eps, F, mode="floppy")
    assert o.consistent
    check_against(sol, o, displacements=False)
    assert np.abs(sol.forces[3:]).max() <= 1e-12  # the chain relaxes
    np.testing.assert_allclose(extension(net, sol.displacements), o.extension, rtol=0,
                               atol=C * o.kappa * EPS * np.abs(o.extension).max())


@pytest.mark.parametrize("method", ["direct", "minres"])
def test_loaded_floppy_part_is_named(method):
    pos = [[0, 0], [1, 0], [0.5, 0.8], [1.2, 1.5], [2.0, 1.2]]
    bonds = [[0, 1], [1, 2], [2, 0], [2, 3], [3, 4]]
    net = Network(pos, bonds, pinned=[0, 1])
    F = np.zeros((5, 2))
    F[4] = [0.0, -1.0]
    msg = (r"n_floppy=2.*sites \[4, 3.*clusters 2 \(sites \[3, 4\]\), 1 \(sites \[2, 3\]\), "
           r"not rigidly connected to the ground")
    with pytest.raises(FloppyNetworkError, match=msg):
        solve_elastic(net, 1.0, loads=F, method=method)


def test_loaded_site_without_bonds():
    net = Network([[0, 0], [1, 0], [3, 3]], [[0, 1]], pinned=[0, 1])
    with pytest.raises(FloppyNetworkError, match=r"site 2 has a load \[0.0, -1.0\] but no bond"):
        solve_elastic(net, 1.0, loads=[[0, 0], [0, 0], [0, -1]])


def test_loads_on_pinned_sites_go_to_the_ground():
    net = Network([[0, 0], [1.2, 0], [0.4, 0.9]], [[0, 1], [1, 2], [2, 0]], pinned=[0, 1])
    F = np.zeros((3, 2))
    F[2] = [0.1, -1.0]
    G = F.copy()
    G[:2] = [[7.0, -3.0], [1e3, 2.0]]
    a, b = solve_elastic(net, 1.0, 0.01, F), solve_elastic(net, 1.0, 0.01, G)
    assert np.array_equal(a.forces, b.forces)
    assert np.array_equal(a.displacements, b.displacements)


@pytest.mark.parametrize("rotation", [0.0, 0.7])
def test_nearly_collinear_bonds(rotation):
    """Two bonds at an angle 1e-7 rad from straight: kappa(A) ~ 1e14."""
    theta = 1e-7
    c, s = np.cos(rotation), np.sin(rotation)
    pos = np.array([[0, 0], [1, theta], [2.3, 0]]) @ np.array([[c, s], [-s, c]])
    net = Network(pos, [[0, 1], [1, 2]], pinned=[0, 2])
    F = np.array([[0, 0], [0.3, -1.0], [0, 0]])
    k, eps = [1.0, 2.0], [1e-3, -2e-3]
    sol = solve_elastic(net, k, eps, F)
    o = oracle(net, k, eps, F)
    assert 1e13 < o.kappa < 1e15
    assert sol.method == "direct"
    assert rel_err(sol.forces, o.f) <= C * np.sqrt(o.kappa) * EPS
    assert rel_err(sol.displacements, o.u) <= C * np.sqrt(o.kappa) * EPS
    assert sol.amplification == pytest.approx(o.kappa, rel=1.0)
    assert sol.relative_residual <= 1e-8


def test_exactly_collinear_bonds_loaded_sideways():
    # generically rigid (2 bonds, 1 free site) but straight: a mechanism
    net = Network([[0, 0], [1, 0], [2, 0]], [[0, 1], [1, 2]], pinned=[0, 2])
    assert decompose(net).n_floppy == 0
    with pytest.raises(FloppyNetworkError, match="degenerate"):
        solve_elastic(net, 1.0, loads=[[0, 0], [0, -1], [0, 0]])


def test_exactly_collinear_bonds_loaded_along_the_line():
    net = Network([[0, 0], [1, 0], [2, 0]], [[0, 1], [1, 2]], pinned=[0, 2])
    F = np.array([[0, 0], [1.0, 0], [0, 0]])
    k = [1.0, 3.0]
    sol = solve_elastic(net, k, loads=F)
    o = oracle(net, k, None, F, mode="floppy")
    assert o.consistent
    check_against(sol, o)
    # the stiffer bar takes three quarters, in compression
    assert sol.forces[1] == pytest.approx(0.75, rel=1e-12)


def test_minres_agrees_with_direct():
    rng = np.random.default_rng(7)
    lat = triangular_lattice(5, periodic=False)
    pos = lat.positions + 0.1 * rng.standard_normal(lat.positions.shape)
    net = Network(pos, lat.bonds, pinned=[0, 1, 2])
    k = rng.uniform(0.5, 2, net.n_bonds)
    eps = 0.01 * rng.standard_normal(net.n_bonds)
    F = rng.standard_normal((net.n_sites, 2))
    a = solve_elastic(net, k, eps, F)
    b = solve_elastic(net, k, eps, F, method="minres", maxiter=10000)
    assert (a.method, b.method) == ("direct", "minres")
    assert b.iterations > 0
    o = oracle(net, k, eps, F)
    check_against(a, o)
    check_against(b, o)


def test_periodic_lattice_winds_so_torque_is_free():
    """On a torus-winding network the rotation is not a motion: only the net
    force must vanish, and only the translations are fixed."""
    rng = np.random.default_rng(5)
    lat = triangular_lattice(4)
    pos = lat.positions + 0.05 * rng.standard_normal(lat.positions.shape)
    net = Network(pos, lat.bonds, box=lat.box)
    F = rng.integers(-8, 9, (16, 2)) / 4.0
    F[-1] = -F[:-1].sum(axis=0)  # exactly balanced in binary
    eps = 0.01 * rng.standard_normal(net.n_bonds)
    sol = solve_elastic(net, 1.0, eps, F)
    o = oracle(net, 1.0, eps, F, mode="floppy")
    assert o.consistent and o.rank == 30  # 32 coordinates, 2 translations
    check_against(sol, o, displacements=False)
    assert np.abs(sol.displacements.sum(axis=0)).max() <= 1e-13


@settings(max_examples=budget(50))
@given(elastic_problems(max_sites=8, max_extra=3, pinned="maybe", max_pinned=3))
def test_random_problems_vs_mpmath(p):
    """Rigid pinned (direct), free-standing (gauge) and pinned-at-one-site
    (one floppy mode, shifted LU) networks against the 50-digit oracle, with
    both methods."""
    net, k, eps, F = p
    npin = net.pinned.size
    o = oracle(net, k, eps, F, mode={0: "free", 1: "floppy"}.get(npin, "pinned"))
    tol = C * o.kappa * EPS
    for method in ("direct", "minres"):
        sol = solve_elastic(net, k, eps, F, method=method)
        used = "minres" if method == "minres" else ("shifted" if npin == 1 else "direct")
        assert sol.method == used
        assert sol.n_floppy == (1 if npin == 1 else 0)
        check_against(sol, o, displacements=npin != 1)
        ext = extension(net, sol.displacements)
        assert np.abs(ext - o.extension).max() <= tol * max(np.abs(o.extension).max(), 1e-300)
        assert sol.relative_residual <= tol
        assert sol.amplification <= 10 * o.kappa


def test_result_is_frozen_and_read_only():
    net = Network([[0, 0], [1, 0], [0.4, 0.9]], [[0, 1], [1, 2], [2, 0]], pinned=[0, 1])
    sol = solve_elastic(net, 1.0, 0.01)
    with pytest.raises(ValueError, match="read-only"):
        sol.forces[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        sol.displacements[2] = 1.0
    with pytest.raises(AttributeError):
        sol.method = "x"
    assert repr(sol).startswith("ElasticSolution(n_sites=3, n_bonds=3, method='direct'")


def test_decomposition_is_reused():
    net = Network([[0, 0], [1, 0], [0.4, 0.9]], [[0, 1], [1, 2], [2, 0]], pinned=[0, 1])
    d = decompose(net)
    a = solve_elastic(net, 1.0, 0.01, decomposition=d)
    b = solve_elastic(net, 1.0, 0.01)
    assert np.array_equal(a.forces, b.forces)


# ------------------------------------------------------------- validation
NET = Network([[0, 0], [1, 0], [0.4, 0.9]], [[0, 1], [1, 2], [2, 0]], pinned=[0, 1])


def test_bad_network_type():
    with pytest.raises(InvalidNetworkTypeError, match="must be a rigidity.Network"):
        solve_elastic((3, [[0, 1]]), 1.0)


def test_rigidity_matrix_bad_network_type():
    with pytest.raises(InvalidNetworkTypeError, match="must be a rigidity.Network"):
        rigidity_matrix(np.zeros((2, 2)))


def test_stiffness_wrong_shape():
    with pytest.raises(InvalidNetworkError, match=r"stiffness must be a scalar or have shape \(3"):
        solve_elastic(NET, [1.0, 1.0])


def test_stiffness_nan():
    with pytest.raises(InvalidNetworkError, match=r"stiffness must be finite; bond 1 has nan"):
        solve_elastic(NET, [1.0, np.nan, 1.0])


def test_stiffness_inf():
    with pytest.raises(InvalidNetworkError, match=r"stiffness must be finite; bond 2 has inf"):
        solve_elastic(NET, [1.0, 1.0, np.inf])


def test_stiffness_zero():
    with pytest.raises(InvalidNetworkError, match=r"stiffness must be > 0; bond 0 has 0.0"):
        solve_elastic(NET, [0.0, 1.0, 1.0])


def test_stiffness_negative():
    with pytest.raises(InvalidNetworkError, match=r"stiffness must be > 0; bond 0 has -1.0"):
        solve_elastic(NET, -1.0)


def test_stiffness_not_numeric():
    with pytest.raises(InvalidNetworkTypeError, match="stiffness must be a real numeric array"):
        solve_elastic(NET, "stiff")


def test_stiffness_ratio_too_large():
    with pytest.raises(InvalidNetworkError, match=r"stiffness ratio max/min = 1e\+17 exceeds"):
        solve_elastic(NET, [1.0, 1e17, 1.0])


def test_stiffness_too_large():
    with pytest.raises(InvalidNetworkError, match=r"stiffness must lie in"):
        solve_elastic(NET, 1e200)


def test_mismatch_wrong_shape():
    with pytest.raises(InvalidNetworkError, match=r"mismatch must be a scalar or have shape \(3"):
        solve_elastic(NET, 1.0, np.zeros(4))


def test_mismatch_nan():
    with pytest.raises(InvalidNetworkError, match=r"mismatch must be finite; bond 2 has nan"):
        solve_elastic(NET, 1.0, [0.0, 0.0, np.nan])


def test_stiffness_times_mismatch_overflows():
    with pytest.raises(InvalidNetworkError, match=r"stiffness \* mismatch reaches 1e\+160"):
        solve_elastic(NET, 1e100, [0.0, 1e60, 0.0])


def test_loads_wrong_shape():
    with pytest.raises(InvalidNetworkError, match=r"loads must have shape \(3, 2\)"):
        solve_elastic(NET, 1.0, loads=np.zeros((3, 3)))


def test_loads_inf():
    with pytest.raises(InvalidNetworkError, match=r"loads must be finite; site 2 has \[0.0, -in"):
        solve_elastic(NET, 1.0, loads=[[0, 0], [0, 0], [0, -np.inf]])


def test_loads_over_stiffness_overflow():
    with pytest.raises(InvalidNetworkError, match=r"loads / stiffness reaches"):
        solve_elastic(NET, 1e-140, loads=[[0, 0], [0, 0], [0, -1e20]])


def test_bad_method():
    with pytest.raises(InvalidNetworkError, match=r"method must be one of \('direct', 'minres'\)"):
        solve_elastic(NET, 1.0, method="cholesky")


def test_bad_rtol():
    with pytest.raises(InvalidNetworkError, match=r"rtol must be a number in \(0, 1\)"):
        solve_elastic(NET, 1.0, rtol=0.0)


def test_bad_maxiter():
    with pytest.raises(InvalidNetworkError, match="maxiter must be a positive integer"):
        solve_elastic(NET, 1.0, maxiter=0)


def test_decomposition_of_another_network():
    other = decompose(Network([[0, 0], [1, 0]], [[0, 1]]))
    with pytest.raises(InvalidNetworkError, match=r"decomposition is of a network with"):
        solve_elastic(NET, 1.0, decomposition=other)


def test_decomposition_of_another_game():
    d = decompose((NET.n_sites, NET.bonds), k=1, l=1)     # (k, l) games take no pinned sites
    with pytest.raises(InvalidNetworkError, match=r"\(2, 3\) pebble game"):
        solve_elastic(NET, 1.0, decomposition=d)


def test_decomposition_wrong_type():
    with pytest.raises(InvalidNetworkTypeError, match="must be a rigidity.Decomposition"):
        solve_elastic(NET, 1.0, decomposition="d")
