"""The example scripts in ``examples/`` run and give sane physics."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rigidity

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
RP_SCRIPT = EXAMPLES / "rigidity_percolation.py"


def _load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def rp():
    return _load(RP_SCRIPT, "_example_rigidity_percolation")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """Run ``rigidity_percolation.py --quick`` once in a subprocess."""
    out = tmp_path_factory.mktemp("rigidity_percolation")
    try:
        import matplotlib  # noqa: F401

        plot = True
    except ImportError:  # pragma: no cover - matplotlib is an optional extra
        plot = False
    cmd = [sys.executable, str(RP_SCRIPT), "--quick", "--out", str(out)]
    if not plot:
        cmd.append("--no-plot")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with open(out / "rigidity_percolation.json") as fh:
        res = json.load(fh)
    return out, plot, proc.stdout, res


def test_quick_floppy_modes(quick_run):
    _, _, stdout, res = quick_run
    fp = res["floppy"]
    p, f = np.array(fp["p_grid"]), np.array(fp["f_mean"])
    n_sites = fp["L"] ** 2
    # Maxwell counting far below p_c, 3 trivial motions only at p = 1
    assert f[np.isclose(p, 0.0)][0] == pytest.approx(2.0)
    assert abs(f[np.isclose(p, 0.5)][0] - 0.5) < 0.02
    assert f[np.isclose(p, 1.0)][0] == pytest.approx(3 / n_sites)
    # F never increases as bonds are added, and never drops below the Maxwell
    # count 2N - n_bonds (n_bonds = round(3 p N), hence the 1/N slack)
    assert np.all(np.diff(f) <= 1e-12)
    assert np.all(f >= 2 - 3 * p - 1.0 / n_sites)
    assert {row["p"] for row in fp["table"]} == {0.5, 0.6, 0.64, 0.66, 0.68, 0.7, 0.8}
    assert "reference" in stdout


def test_quick_spanning_threshold(quick_run):
    _, _, _, res = quick_run
    sp = res["p_span"]
    assert sp["sizes"] == [16, 24, 32]
    for row in sp["per_size"]:
        assert len(row["samples"]) == row["n_samples"] == 8
        assert 0.55 < row["mean"] < 0.8
        assert all(0.5 < x < 0.9 for x in row["samples"])
        assert row["sem"] > 0
        assert row["sweeps"] >= row["n_samples"]  # one sweep per sample, two if outside the window
    for fit in sp["fits"]:
        assert fit["nu"] in (1.21, 1.17)
        assert 0.55 < fit["p_c"] < 0.8
        assert np.isfinite(fit["p_c_err"]) and fit["p_c_err"] > 0


def test_quick_sweep_curves(quick_run):
    _, _, _, res = quick_run
    cv = res["p_span"]["curves"]
    p = np.array(cv["p_grid"])
    assert [row["L"] for row in cv["per_size"]] == [16, 24, 32]
    for row in cv["per_size"]:
        L = row["L"]
        n_sites, m = L * L, 3 * L * L - 4 * L + 1
        f, over = np.array(row["f_mean"]), np.array(row["overconstrained_mean"])
        big = np.array(row["largest_cluster_mean"])
        # open lattice: F = 2N at p = 0, the 3 trivial motions at p = 1; Maxwell bound
        assert f[0] == pytest.approx(2.0) and f[-1] == pytest.approx(3 / n_sites)
        assert np.all(np.diff(f) <= 1e-12) and np.all(f >= 2 - 3 * p * m / n_sites - 1 / n_sites)
        # no bond is overconstrained far below p_c; the full lattice's count (all
        # bonds but those at the two acute corners) in every sample
        full = rigidity.decompose((n_sites, rigidity.triangular_lattice_bonds(L, periodic=False)))
        assert np.all(over[p <= 0.3] == 0)
        assert over[-1] == pytest.approx(np.count_nonzero(full.overconstrained) / m)
        assert np.all(np.diff(over) >= -1e-12)  # self-stressed regions only grow
        assert big[-1] == pytest.approx(1.0) and np.all(np.diff(big) >= -1e-12)
    # periodic lattice: density of overconstrained bonds from the same sweeps as f(p)
    fo = np.array(res["floppy"]["overconstrained_mean"])
    assert fo[0] == 0 and fo[-1] == pytest.approx(1.0) and np.all(np.diff(fo) >= -1e-12)


def test_quick_spanning_fraction(quick_run):
    out, plot, _, res = quick_run
    pi = res["p_inf"]
    curves = np.array(pi["curves"])
    assert curves.shape == (2, len(pi["p_grid"]))
    assert np.all((curves >= 0) & (curves <= 1))
    # rigid clusters only grow as bonds are added
    assert np.all(np.diff(curves, axis=1) >= 0)
    assert curves[:, -1].min() > 0.5  # p = 0.75 is well above p_c
    if plot:
        for name in ("floppy", "pinf", "pspan", "sweep", "pwrap"):
            assert (out / f"rigidity_percolation_{name}.png").stat().st_size > 1000


def test_quick_wrapping_threshold(quick_run):
    _, _, _, res = quick_run
    wp = res["p_wrap"]
    assert wp["sizes"] == [8, 12, 16]
    for row in wp["per_size"]:
        assert row["sweeps"] >= row["n_samples"] == 6
        x, y = (np.array(row[k]["samples"]) for k in ("x", "y"))
        assert np.array_equal(row["either"]["samples"], np.minimum(x, y))
        assert np.array_equal(row["both"]["samples"], np.maximum(x, y))
        assert all(0.4 < v < 0.9 for v in row["both"]["samples"])
    for kind in ("either", "both"):
        assert all(np.isfinite(f["p_c"]) and f["p_c_err"] > 0 for f in wp["fits"][kind])


@pytest.mark.parametrize("L, sample", [(6, 0), (8, 1)])
def test_first_wrapping_matches_linear_scan(rp, L, sample):
    """The sweep's bisection against one torus count per bond count."""
    from rigidity.pebble.torus import decompose_torus

    lat = rigidity.triangular_lattice(L, 1.0, periodic=True)
    order = rp.random_order(L, True, 5, rp._PART_WRAP, sample)
    first = [None, None]
    for n in range(order.shape[0] + 1):
        d = decompose_torus(rigidity.Network(lat.positions, order[:n], box=lat.box))
        for ax, w in enumerate((d.wraps_x.any(), d.wraps_y.any())):
            if w and first[ax] is None:
                first[ax] = n
        if None not in first:
            break
    nx, ny, counts, sweeps = rp.first_wrapping(L, 5, sample)
    assert (nx, ny) == tuple(first) and counts > 0 and sweeps >= 1


def _brute_first_spanning(rp, order, L):
    game = rigidity.PebbleGame(L * L)
    for n in range(1, order.shape[0] + 1):
        game.add_bonds(order[n - 1 : n])
        if rp.spanning_clusters(game.decompose(), L).size:
            return n
    raise AssertionError("the full lattice must span")


@pytest.mark.parametrize("L", [2, 5, 8])
def test_first_spanning_matches_linear_scan(rp, L):
    rng = np.random.default_rng(L)
    bonds = rigidity.triangular_lattice_bonds(L, periodic=False)
    for _ in range(3):
        order = bonds[rng.permutation(bonds.shape[0])]
        expected = _brute_first_spanning(rp, order, L)
        # the window changes the cost (one sweep or two), never the answer
        for window in [(None, None), rp.search_bracket(L), (0.0, 0.05), (0.95, 1.0), (0.5, 0.5)]:
            n_b, sweeps, _ = rp.first_spanning(order, L, *window)
            assert n_b == expected, window
        assert rp.spans(order, expected, L) and not rp.spans(order, expected - 1, L)


def test_first_spanning_second_sweep(rp):
    """More bonds than the 1001-point grid: a window missing p_span costs a
    second sweep, with the same exact answer (checked by decompositions)."""
    L = 40
    order = rp.random_order(L, False, 5, rp._PART_SPAN, 0)
    assert order.shape[0] > 1001
    n_b, sweeps, _ = rp.first_spanning(order, L)  # every bond count recorded
    assert sweeps == 1
    assert rp.spans(order, n_b, L) and not rp.spans(order, n_b - 1, L)
    for window in [(0.0, 0.05), (0.95, 1.0)]:
        assert rp.first_spanning(order, L, *window)[:2] == (n_b, 2), window
    assert rp.first_spanning(order, L, *rp.search_bracket(L))[:2] == (n_b, 1)


def test_sweep_sample_matches_decompose(rp):
    """The curves of one sweep equal decompositions of the same prefixes."""
    L, seed, sample = 12, 3, 1
    p_grid = np.array([0.0, 0.4, 0.62, 0.66, 0.7, 0.9, 1.0])
    ps, _, f, over, big = rp.sweep_sample(L, seed, sample, p_grid)
    order = rp.random_order(L, False, seed, rp._PART_SPAN, sample)
    m, n_sites = order.shape[0], L * L
    n_b = _brute_first_spanning(rp, order, L)
    assert ps == n_b / m
    for q, fk, ok, bk in zip(p_grid, f, over, big):
        n = int(round(q * m))
        d = rigidity.decompose((n_sites, order[:n]), order="given")
        assert fk == d.dof / n_sites
        assert ok == int(np.count_nonzero(d.overconstrained)) / m
        assert bk == (int(d.cluster_n_sites.max()) if n else 0) / n_sites


def test_fit_recovers_exact_scaling(rp):
    sizes = [16, 32, 64, 128]
    nu = 1.21
    rng = np.random.default_rng(0)
    samples = [0.66 + 0.4 * L ** (-1 / nu) + 1e-4 * rng.standard_normal(10) for L in sizes]
    fit = rp.bootstrap_fit(sizes, samples, nu, 200, np.random.default_rng(1))
    assert fit["p_c"] == pytest.approx(0.66, abs=5e-4)
    assert fit["a"] == pytest.approx(0.4, abs=0.02)
    assert 0 < fit["p_c_err"] < 1e-3


@pytest.mark.parametrize("periodic, L", [(False, 7), (True, 8)])
def test_random_order_is_the_permutation_of_the_bonds(rp, periodic, L):
    """In-place int32 shuffle = ``bonds[rng.permutation(M)]`` (the stored runs' orders)."""
    order = rp.random_order(L, periodic, 2025, rp._PART_SPAN, 3)
    bonds = rigidity.triangular_lattice_bonds(L, periodic=periodic)
    rng = np.random.default_rng([2025, rp._PART_SPAN, L, 3])
    assert order.dtype == np.int32
    assert np.array_equal(order, bonds[rng.permutation(bonds.shape[0])])


def test_span_store_resumes(rp, tmp_path, monkeypatch):
    """Stored samples are reused (nothing recomputed), a cut last line is
    ignored, and the values equal a run without the store."""
    grid = np.array([0.0, 0.5, 0.66, 1.0])
    plain = rp.p_span_samples(12, 3, 4, grid)
    stored = rp.p_span_samples(12, 2, 4, grid, store=str(tmp_path))
    path = tmp_path / "span_seed4_L12.jsonl"
    with open(path, "a") as fh:
        fh.write('{"sample": 2, "conf')  # a run killed while writing
    calls = []
    orig = rp.sweep_sample

    def counted(*a):
        calls.append(a[2])
        return orig(*a)

    monkeypatch.setattr(rp, "sweep_sample", counted)
    again = rp.p_span_samples(12, 3, 4, grid, store=str(tmp_path))
    assert calls == [2]
    calls.clear()
    assert np.array_equal(rp.p_span_samples(12, 3, 4, grid, store=str(tmp_path))[0], plain[0])
    assert calls == []  # the sample written after the cut line is read back
    for x, y in zip(plain, again):
        assert np.array_equal(np.asarray(x), np.asarray(y))
    assert np.array_equal(stored[0], plain[0][:2])
    with pytest.raises(ValueError, match="another store"):
        rp.p_span_samples(12, 1, 4, grid[:2], store=str(tmp_path))


def test_cpu_budget(rp):
    """The budget's allocation reaches the target exactly (Var = V / C), it
    scales as 1 / target^2, and no allocation on a grid beats it."""
    sizes = [64, 128, 256, 512]
    stds = [0.4 * L ** (-1 / 1.21) for L in sizes]
    cpus = [1e-4 * L**2 for L in sizes]
    for corr in (False, True):
        b = rp.cpu_budget(sizes, stds, cpus, 1.21, 1e-4, corr)
        L = np.array(sizes, dtype=float)
        cols = [np.ones_like(L), L ** (-1 / 1.21)] + ([1 / L] if corr else [])
        A = np.stack(cols, axis=1)
        w = np.array(b["samples"]) / np.array(stds) ** 2
        assert np.linalg.inv(A.T @ (A * w[:, None]))[0, 0] == pytest.approx(1e-8, rel=1e-6)
        b2 = rp.cpu_budget(sizes, stds, cpus, 1.21, 2e-4, corr)
        assert b2["cpu_s"] == pytest.approx(b["cpu_s"] / 4, rel=1e-9)
        rng = np.random.default_rng(0)
        for _ in range(200):
            x = rng.dirichlet(np.ones(len(sizes)))
            wx = x / np.array(cpus) / np.array(stds) ** 2
            assert np.linalg.inv(A.T @ (A * wx[:, None]))[0, 0] / 1e-8 >= b["cpu_s"] * (1 - 1e-3)


def test_combine_pools_runs_and_checks_streams():
    comb = _load(EXAMPLES / "rigidity_percolation_combine.py", "_example_rp_combine")
    rng = np.random.default_rng(3)

    def row(L, n):
        s = (0.66 + 0.3 * L ** (-1 / 1.21) + 0.3 * L ** (-0.8) * rng.standard_normal(n))
        return {"L": L, "samples": s.tolist(), "cpu_per_sample_s": 1e-5 * L**2}

    base = [row(L, 20) for L in (16, 32, 64, 128)]
    extra = [dict(base[3], samples=base[3]["samples"][:5]), row(256, 6)]
    out = comb.combine(base, extra, n_boot=50)
    assert out["sizes"] == [16, 32, 64, 128, 256] and out["n_samples"] == [20, 20, 20, 20, 6]
    assert all(np.isfinite(f["p_c"]) and f["p_c_err"] > 0 for f in out["fits"])
    assert {b["correction"] for b in out["cpu_budget_1e-4"]} == {None, "b / L"}
    bad = [dict(base[3], samples=[0.5] + base[3]["samples"][1:])]
    with pytest.raises(SystemExit, match="do not share"):
        comb.combine(base, bad, n_boot=10)
