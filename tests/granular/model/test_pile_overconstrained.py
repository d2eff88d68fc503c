"""Local (decomposition-driven) responses of overconstrained piles
(granular.model.elastic_response) against the whole-network sparse solve
(rigidity.solve_elastic with the mismatch on the stretched bond)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granular import TriangularPile
from granular.model.elastic_response import LocalSolver
from rigidity import Network, decompose, solve_elastic
from rigidity.exceptions import InvalidNetworkError, RigidityError
from rigidity.testing.strategies import budget


def reference(network, b, dl=1.0, k=1.0):
    eps = np.zeros(network.n_bonds)
    eps[b] = dl
    return solve_elastic(network, k, mismatch=eps)


def assert_matches(r, ref, region_mask):
    scale = max(1.0, float(np.abs(ref.displacements).max()))
    np.testing.assert_allclose(r.displacements, ref.displacements, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(r.forces, ref.forces, rtol=0, atol=1e-9)
    # the theory: no force outside b's region, in our solve (exactly) and in
    # the independent whole-network solve (to rounding)
    assert np.all(r.forces[~region_mask] == 0)
    assert np.abs(ref.forces[~region_mask]).max(initial=0) <= 1e-9
    # and bonds outside the region keep their length (b excepted)
    ext = r.extensions.copy()
    assert np.abs(np.delete(ext, r.region_bonds)).max(initial=0) <= 1e-9 * scale


@st.composite
def overconstrained_piles(draw, max_H=10):
    H = draw(st.integers(1, max_H))
    width = draw(st.sampled_from([None, 4, 6, 8, 10]))
    ov = draw(st.sampled_from([0.02, 0.1, 0.3]))
    seed = draw(st.integers(0, 2**16))
    return TriangularPile(H, width=width, overconstraint=ov, seed=seed)


@settings(max_examples=budget(40))
@given(overconstrained_piles(), st.data())
def test_local_equals_whole_network_solve(pile, data):
    bottom = pile.bottom_bonds().tolist()
    bonds = {int(data.draw(st.sampled_from(bottom))),
             int(data.draw(st.integers(0, pile.n_bonds - 1)))}
    dl = data.draw(st.sampled_from([1.0, -0.5]))
    solver = pile.local_solver()
    reg = solver.decomposition.bond_region
    for b in bonds:
        r = solver.solve(b, dl)
        ref = reference(pile.network(), b, dl)
        mask = np.zeros(pile.n_bonds, dtype=bool)
        mask[r.region_bonds] = True
        if reg[b] < 0:
            assert r.region == -1 and r.region_bonds.tolist() == [b]
            assert np.all(r.forces == 0)
        else:
            assert np.array_equal(mask, reg == reg[b])
        assert_matches(r, ref, mask)
        # through the pile's API: local (default) and full agree
        rl, rf = pile.response(b, dl=dl), pile.response(b, dl=dl, method="full")
        np.testing.assert_array_equal(rl.dy, r.displacements[:, 1])
        scale = max(1.0, float(np.abs(rf.dy).max()))
        np.testing.assert_allclose(rl.dy, rf.dy, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(rl.dx, rf.dx, rtol=0, atol=1e-9 * scale)
        assert rl.grows == rf.grows and rl.precision == "elastic"
        if rf.log_Dy > -np.inf and rf.log_Dy > np.log(1e-12):
            assert abs(rl.log_Dy - rf.log_Dy) < 1e-6


def test_both_kinds_of_bond_are_covered():
    """Isostatic (coloop) and overconstrained stretched bonds, at O_v = 0.02."""
    seen = {"coloop": 0, "region": 0}
    for seed in range(6):
        pile = TriangularPile(10, overconstraint=0.02, seed=seed)
        solver = pile.local_solver()
        reg = solver.decomposition.bond_region
        for kind, cand in (("coloop", np.flatnonzero(reg < 0)),
                           ("region", np.flatnonzero(reg >= 0))):
            for b in cand[:: max(1, cand.size // 3)][:3]:
                r = solver.solve(int(b))
                mask = np.zeros(pile.n_bonds, dtype=bool)
                mask[r.region_bonds] = True
                assert_matches(r, reference(pile.network(), int(b)), mask)
                seen[kind] += 1
    assert seen["coloop"] >= 6 and seen["region"] >= 6


def test_isostatic_bonds_are_an_isostatic_basis():
    pile = TriangularPile(9, overconstraint=0.3, seed=4)
    keep = pile.isostatic_bonds()
    assert keep.size == 2 * 9 * pile.width
    net = pile.network()
    d = decompose((net.n_sites, net.bonds[keep]), pinned=net.pinned)
    assert d.is_isostatic
    # every dropped bond is the third (extra) bond of an extra site
    dropped = np.setdiff1d(np.arange(pile.n_bonds), keep)
    assert np.array_equal(np.sort(pile.bonds()[dropped, 0]), np.flatnonzero(pile.extra))


def test_freestanding_region_falls_back_to_solve_elastic():
    """A K4 (one self-stress, no pinned site) hung on the ground by three
    coloops: the region is not held by the floor."""
    pos = [[0, 0], [1, 0.1], [0.2, 1], [1.1, 1.2], [-1, -1], [2, -1], [0.5, -2]]
    bonds = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3], [0, 4], [1, 5], [2, 6]]
    net = Network(pos, bonds, pinned=[4, 5, 6])
    k = np.array([1.0, 2.0, 0.5, 1.5, 1.0, 3.0, 1.0, 2.0, 1.0])
    solver = LocalSolver(net, [0, 1, 2, 3, 4, 6, 7, 8], k)
    assert solver.decomposition.n_regions == 1
    for b in range(9):
        r = solver.solve(b, 0.3)
        mask = np.zeros(9, dtype=bool)
        mask[r.region_bonds] = True
        assert_matches(r, reference(net, b, 0.3, k), mask)
        assert (r.region == -1) == (b >= 6)
    assert solver._region_system(0)[3] is None  # the fallback was taken


def test_errors():
    pile = TriangularPile(4, overconstraint=0.3, seed=1)
    with pytest.raises(InvalidNetworkError):
        pile.response(0, method="nope")
    with pytest.raises(RigidityError):
        pile.response(0, streaming=True)
    net = pile.network()
    with pytest.raises(InvalidNetworkError):
        LocalSolver(net, pile.isostatic_bonds()[:-1])
    with pytest.raises(InvalidNetworkError):
        pile.local_solver().solve(pile.n_bonds)
    tri = Network([[0, 0], [1, 0], [0, 1], [3, 3]], [[0, 1], [1, 2], [0, 2], [2, 3]],
                  pinned=[0, 1])
    with pytest.raises(InvalidNetworkError):   # floppy: site 3 swings
        LocalSolver(tri, [1, 2])
    k4 = Network([[0, 0], [1, 0], [0, 1], [1, 1]],
                 [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]], pinned=[0, 1])
    with pytest.raises(RigidityError):         # row 0 (pinned-pinned) is zero
        LocalSolver(k4, [0, 1, 2, 3])


def test_isostatic_pile_ignores_method():
    pile = TriangularPile(6, seed=2)
    a, b = pile.response(0), pile.response(0, method="full")
    np.testing.assert_array_equal(a.dy, b.dy)


def test_pebble_game_runs_once(monkeypatch):
    """Setup and responses of a pile play one pebble game: the regions'
    rigidity comes from the pile's decomposition, not from a second game."""
    import granular.model.elastic_response as oc
    import rigidity
    import rigidity.pebble.game

    calls = []

    def counting(*args, **kwargs):
        calls.append(args)
        return decompose(*args, **kwargs)

    for mod in (rigidity, rigidity.pebble.game, oc):
        monkeypatch.setattr(mod, "decompose", counting)
    pile = TriangularPile(12, overconstraint=0.1, seed=3)
    solver = pile.local_solver()
    reg = solver.decomposition.bond_region
    bonds = [int(b) for b in pile.bottom_bonds()[::5]] + [int(np.flatnonzero(reg >= 0)[-1])]
    for b in bonds:
        pile.response(b)
    assert (reg[bonds] >= 0).any() and solver._region_cache   # a region was solved
    assert len(calls) == 1


def _pinned_pivot_k4():
    """A K4 with one pinned site (it can turn about it) held by one coloop."""
    pos = [[0, 0], [1, 0.1], [0.2, 1], [1.1, 1.2], [2, -1]]
    bonds = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3], [1, 4]]
    return Network(pos, bonds, pinned=[0, 4]), [0, 1, 2, 3, 4, 6]


def _region_held_by_a_sub_game(solver, q):
    net = solver.network
    bonds = solver.region_bonds(q)
    sites = np.unique(net.bonds[bonds])
    sub = decompose((sites.size, np.searchsorted(sites, net.bonds[bonds])),
                    pinned=np.flatnonzero(net.is_pinned[sites]))
    return sites, sub.n_sites - sub.n_pinned, sub.n_floppy == 0 and sub.n_trivial == 0


@pytest.mark.parametrize("case", ["pivot", "piles"])
def test_held_by_floor_agrees_with_a_sub_game(case):
    """The shortcut (region rank from the whole game) against a pebble game
    played on the region alone, on regions held and not held by the floor."""
    if case == "pivot":
        net, basis = _pinned_pivot_k4()
        solvers = [LocalSolver(net, basis)]
    else:
        solvers = [TriangularPile(H, width=w, overconstraint=ov, seed=s).local_solver()
                   for H, w, ov, s in [(6, None, 0.3, 0), (10, 8, 0.05, 1), (3, 4, 0.5, 2),
                                       (12, None, 0.1, 3)]]
    seen = set()
    for solver in solvers:
        for q in range(solver.decomposition.n_regions):
            sites, n_free, held = _region_held_by_a_sub_game(solver, q)
            assert solver._held_by_floor(q, sites, n_free) == held
            seen.add(held)
    assert seen == ({False} if case == "pivot" else {True})


def test_pinned_pivot_region_falls_back_to_solve_elastic():
    net, basis = _pinned_pivot_k4()
    solver = LocalSolver(net, basis)
    assert solver.decomposition.n_regions == 1
    for b in range(net.n_bonds):
        r = solver.solve(b, 0.7)
        mask = np.zeros(net.n_bonds, dtype=bool)
        mask[r.region_bonds] = True
        assert_matches(r, reference(net, b, 0.7), mask)
        assert (r.region == -1) == (b == 6)
    assert solver._region_system(0)[3] is None


@pytest.mark.parametrize("seed", [336, 1490])
def test_growth_tie_is_reported_not_guessed(seed):
    """Regression (hypothesis blob AEEGQQBBAUMA661BB0EAQQA=): on these lattice
    piles the top-layer max |dy| of bond 7's response is 1/2 = grow_threshold
    |dl| to rounding; the local and the whole-network solves land on opposite
    sides of it, so both must report a tie (None), not a verdict."""
    pile = TriangularPile(6, width=6, overconstraint=0.1, seed=seed)
    rl, rf = pile.response(7, dl=1.0), pile.response(7, dl=1.0, method="full")
    top = float(np.abs(rf.dy[:36].reshape(6, 6)[-1]).max())
    assert abs(top - 0.5) < 1e-12
    assert rl.grows is None and rf.grows is None
    # away from the threshold the verdicts are decided and agree
    for thr in (0.25, 1.0):
        a = pile.response(7, dl=1.0, grow_threshold=thr).grows
        b = pile.response(7, dl=1.0, grow_threshold=thr, method="full").grows
        assert a is b is (thr < 0.5)
