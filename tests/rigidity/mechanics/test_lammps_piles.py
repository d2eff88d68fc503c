"""Piles settled by LAMMPS (stored in tests/data/lammps_piles, no LAMMPS needed):
the static contact solver on the settled geometry finds LAMMPS's contacts and forces.

The piles (90 disks: 80 free, 10 floor) were made by ``examples/lammps_piles.py --kn 1e3
1e4 1e5 1e6 --W 10 --nrow 10 --seeds 1 --store tests/data/lammps_piles`` and ``--kn 1e3 1e5
--poly 0.02`` (LAMMPS 29 Sep 2021, Debian ``lammps``), from the input ``in.settle_pile``
stored next to them.  Everything here is computed from the
dumps: the contacts and their overlaps from the geometry, the residual force imbalance
of the DEM state, and from it the tolerance ``tau``: twice the largest change of a
contact force (or of ``kn eps`` on a gap) in the linear response of the DEM's contact
network to that imbalance (a bilateral elastic solve that balances it exactly).
"""

import importlib.util
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from rigidity import Network, decompose, solve_elastic, solve_unilateral
from rigidity.io import read_network

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "tests" / "data" / "lammps_piles"
PILES = sorted(p.name[:-5] for p in DATA.glob("*.json"))


def _load_example():
    spec = importlib.util.spec_from_file_location("_example_lammps_piles",
                                                  ROOT / "examples" / "lammps_piles.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def ex():
    return _load_example()


def _atoms(path):
    """The ATOMS block of a dump, read plainly (independent of the example's parser)."""
    lines = Path(path).read_text().splitlines()
    h = max(k for k, s in enumerate(lines) if s.startswith("ITEM: ATOMS"))
    names = lines[h].split()[2:]
    data = np.array([s.split() for s in lines[h + 1:] if s.strip()], dtype=float)
    data = data[np.argsort(data[:, names.index("id")])]
    return {c: data[:, q] for q, c in enumerate(names)}


def _pairs(path):
    lines = Path(path).read_text().splitlines()
    h = max(k for k, s in enumerate(lines) if s.startswith("ITEM: ENTRIES"))
    data = np.array([s.split() for s in lines[h + 1:] if s.strip()], dtype=float)
    return data[:, 1].astype(int), data[:, 2].astype(int), data[:, 4]  # ids, ids, force


def _naive_imbalance(pos, box_x, bonds, forces, loads, pinned):
    """Net force on each free disk, one bond at a time (minimum image along x)."""
    r = [list(map(float, w)) for w in loads]
    for (i, j), f in zip(bonds.tolist(), forces.tolist(), strict=True):
        dx = pos[j][0] - pos[i][0]
        dx -= box_x * round(dx / box_x)
        dy = pos[j][1] - pos[i][1]
        d = math.hypot(dx, dy)
        r[j][0] += f * dx / d
        r[j][1] += f * dy / d
        r[i][0] -= f * dx / d
        r[i][1] -= f * dy / d
    return np.array([v for k, v in enumerate(r) if k not in set(pinned.tolist())])


def _problem(name):
    """Candidate network (gaps <= 0.1), overlaps, weights, LAMMPS forces of one pile."""
    params = json.loads((DATA / f"{name}.json").read_text())
    kn = params["kn"]
    net0 = read_network(DATA / f"{name}.dump", margin=0.1)
    at = _atoms(DATA / f"{name}.dump")
    floor = at["type"] == 2
    b = net0.bonds
    b = b[~(floor[b[:, 0]] & floor[b[:, 1]])]
    L = float(params["W"])
    assert net0.box[0] == L and math.isnan(net0.box[1])
    net = Network(net0.positions, b, pinned=np.flatnonzero(floor), box=[L, None])
    rad = at["radius"]
    eps = rad[b[:, 0]] + rad[b[:, 1]] - net.bond_lengths()
    loads = np.zeros((net.n_sites, 2))
    loads[~floor, 1] = -params["g"] * at["mass"][~floor]
    pi, pj, pf = _pairs(DATA / f"{name}.pairs.dump")
    row = {(min(i, j), max(i, j)): f for i, j, f in zip(pi - 1, pj - 1, pf, strict=True)}
    assert np.array_equal(at["id"], np.arange(1, net.n_sites + 1))
    dem = np.array([row.get((i, j), 0.0) for i, j in b.tolist()])
    # every pushing LAMMPS pair is a candidate
    assert sum(f > 0 for f in pf) == int((dem > 0).sum())
    return params, kn, net, eps, loads, dem, at


def test_data_is_small_and_complete():
    assert len(PILES) >= 3
    assert (DATA / "in.settle_pile").is_file()
    assert sum(p.stat().st_size for p in DATA.iterdir()) < 200_000
    for name in PILES:
        n = json.loads((DATA / f"{name}.json").read_text())
        assert n["halted"], f"{name}: LAMMPS did not reach its settling tolerance"


@pytest.mark.parametrize("name", PILES)
def test_static_solver_reproduces_lammps(name):
    params, kn, net, eps, loads, dem, at = _problem(name)
    free = np.flatnonzero(~net.is_pinned)
    # the DEM state at rest obeys f = kn max(0, eps) (LAMMPS's damping ~ 0)
    law = kn * np.maximum(eps, 0.0)
    assert np.array_equal(dem > 0, eps > 0)
    # residual imbalance of the settled state
    r = _naive_imbalance(net.positions, params["W"], net.bonds, law, loads, net.pinned)
    rsum = float(np.hypot(r[:, 0], r[:, 1]).sum())
    weight = float(-loads[:, 1].sum())
    assert rsum < 1e-6 * weight  # a tight equilibrium, else the test means little
    # the forces LAMMPS reports are its law to within the imbalance (rounding, damping)
    assert np.abs(dem - law).max() <= rsum
    # LAMMPS's own net forces (fx, fy: include drag and damping) agree with the residual
    fnet = np.column_stack([at["fx"], at["fy"]])[free]
    assert np.abs(fnet - r).max() <= rsum

    # the residual's effect: linear response of the DEM contact network (bilateral springs)
    on = dem > 0
    el = solve_elastic(Network(net.positions, b_on := net.bonds[on], pinned=net.pinned,
                               box=[params["W"], None]), kn, eps[on], loads)
    assert b_on.shape[0] == int(on.sum())
    u = el.displacements
    nvec = net.bond_vectors() / net.bond_lengths()[:, None]
    change = -kn * (nvec * (u[net.bonds[:, 1]] - u[net.bonds[:, 0]])).sum(axis=1)
    change[on] = el.forces - law[on]
    tau = 2.0 * float(np.abs(change).max())
    assert tau < 1e-5 * weight

    st = solve_unilateral(net, kn, eps, loads)
    assert st.relative_residual < 1e-12
    signed = np.where(dem > 0, dem, kn * eps)
    tie = np.abs(signed) <= tau
    contacts = dem > tau
    assert np.array_equal(st.active[~tie], contacts[~tie]), (
        f"{name}: {int(((st.active != contacts) & ~tie).sum())} contacts differ")
    # forces: the static solution is the DEM's corrected by the linear response
    fmax = float(dem.max())
    assert np.abs(st.forces - dem).max() <= 0.5 * tau + 1e-9 * fmax
    assert np.abs(st.forces - np.maximum(signed + change, 0.0)).max() <= 1e-8 * fmax
    # redundancy: the DEM network and the static one agree (no ties in these piles)
    assert not tie.any()
    dec = decompose((net.n_sites, net.bonds[contacts]), pinned=net.pinned)
    assert dec.n_redundant == st.n_redundant
    # sanity of the pile: every free disk is held, contacts ~ 2 per free disk
    assert 2 * free.size <= contacts.sum() <= 2.4 * free.size


@pytest.mark.parametrize("name", PILES[:1])
def test_comparison_can_fail(name):
    """Not vacuous: the same check fails when the loads are not the pile's weights."""
    params, kn, net, eps, loads, dem, _ = _problem(name)
    st = solve_unilateral(net, kn, eps, 3.0 * loads)
    assert not np.array_equal(st.active, dem > 0)
    assert np.abs(st.forces - dem).max() > 1.0


def test_example_compare_matches(ex):
    rows = [ex.compare(ex.read_settled(DATA / name)) for name in PILES]
    for name, row in zip(PILES, rows, strict=True):
        params, kn, net, eps, loads, dem, _ = _problem(name)
        assert row["same_contacts"] and row["n_differ"] == 0
        assert row["n_dem_contacts"] == int((dem > 0).sum()) == row["n_static_active"]
        assert row["n_free"] == net.n_sites - net.pinned.size
        assert row["O_v_dem"] == row["O_v_static"]
        assert row["force_error_over_tau"] <= 0.5 and row["static_vs_linear"] < 1e-8
    # the redundant contacts thin out from the softest to the stiffest pile
    for poly in {r["poly"] for r in rows}:
        ov = [r["O_v_dem"] for r in sorted(rows, key=lambda r: r["kn"]) if r["poly"] == poly]
        assert ov[0] > 0 and ov[-1] < ov[0]


def test_example_imbalance_matches_naive(ex):
    params, kn, net, eps, loads, dem, _ = _problem(PILES[0])
    rng = np.random.default_rng(0)
    f = rng.uniform(0.0, 2.0, net.n_bonds)
    free = ~net.is_pinned
    got = ex.imbalance(net, f, loads)[free]
    want = _naive_imbalance(net.positions, params["W"], net.bonds, f, loads, net.pinned)
    assert np.allclose(got, want, rtol=0, atol=1e-12)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) not installed")
def test_template_runs(tmp_path, ex):
    """With LAMMPS: a tiny pile settles and agrees (the stored data's recipe still works)."""
    ex.settle(1e3, tmp_path / "tiny", W=6, nrow=3, poly=0.1, seed=3)
    row = ex.compare(ex.read_settled(tmp_path / "tiny"))
    assert row["same_contacts"] and row["n_free"] == 12
