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
    for fit in sp["fits"]:
        assert fit["nu"] in (1.21, 1.17)
        assert 0.55 < fit["p_c"] < 0.8
        assert np.isfinite(fit["p_c_err"]) and fit["p_c_err"] > 0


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
        for name in ("floppy", "pinf", "pspan"):
            assert (out / f"rigidity_percolation_{name}.png").stat().st_size > 1000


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
        # the bracket changes the cost, never the answer (even a wrong bracket)
        for bracket in [(None, None), rp.search_bracket(L), (0.0, 0.05), (0.95, 1.0), (0.5, 0.5)]:
            n_b, evals = rp.first_spanning(order, L, *bracket)
            assert n_b == expected, bracket
            assert evals >= 1
        assert rp.spans(order, expected, L) and not rp.spans(order, expected - 1, L)


def test_fit_recovers_exact_scaling(rp):
    sizes = [16, 32, 64, 128]
    nu = 1.21
    rng = np.random.default_rng(0)
    samples = [0.66 + 0.4 * L ** (-1 / nu) + 1e-4 * rng.standard_normal(10) for L in sizes]
    fit = rp.bootstrap_fit(sizes, samples, nu, 200, np.random.default_rng(1))
    assert fit["p_c"] == pytest.approx(0.66, abs=5e-4)
    assert fit["a"] == pytest.approx(0.4, abs=0.02)
    assert 0 < fit["p_c_err"] < 1e-3
