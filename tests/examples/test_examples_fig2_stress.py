"""The paper scripts ``examples/fig2a_Dy_vs_H.py``, ``fig2a_conventions.py``,
``fig2b_Ph.py`` and ``stress_tails.py``: each runs in ``--quick`` mode in a
subprocess, and its JSON is checked for internal consistency (recomputed
from its own per-sample numbers, or from a rebuilt pile), not against stored
values."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granular import TriangularPile

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _has_matplotlib():
    try:
        import matplotlib  # noqa: F401
    except ImportError:  # pragma: no cover - optional extra
        return False
    return True


def _run(script, tmp_path_factory, *extra):
    out = tmp_path_factory.mktemp(script.replace(".py", ""))
    cmd = [sys.executable, str(EXAMPLES / script), "--quick", "--out", str(out), *extra]
    plot = _has_matplotlib()
    if not plot:  # pragma: no cover
        cmd.append("--no-plot")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    stem = script.replace(".py", "") + ("_top" if "top" in extra else "")
    with open(out / f"{stem}.json") as fh:
        res = json.load(fh)
    if plot:
        assert (out / f"{stem}.png").stat().st_size > 1000
    assert res["command"].endswith(" ".join(cmd[2:]))  # the arguments, --no-plot included
    assert "numpy" in res["versions"]
    return res, proc.stdout


@pytest.fixture(scope="module")
def fig2a(tmp_path_factory):
    return _run("fig2a_Dy_vs_H.py", tmp_path_factory)


@pytest.fixture(scope="module")
def conv(tmp_path_factory):
    return _run("fig2a_conventions.py", tmp_path_factory)


@pytest.fixture(scope="module")
def fig2b(tmp_path_factory):
    return _run("fig2b_Ph.py", tmp_path_factory)


@pytest.fixture(scope="module")
def fig2b_top(tmp_path_factory):
    return _run("fig2b_Ph.py", tmp_path_factory, "--mode", "top")


@pytest.fixture(scope="module")
def stress(tmp_path_factory):
    return _run("stress_tails.py", tmp_path_factory)


def _logmeanexp(a):
    a = np.asarray(a, float)
    return a.max() + math.log(np.mean(np.exp(a - a.max())))


def test_fig2a_statistics_from_its_samples(fig2a):
    res, stdout = fig2a
    assert {s["O_v"] for s in res["series"]} == set(res["args"]["ov"])
    for s in res["series"]:
        for r in s["rows"]:
            logs = np.concatenate([[-np.inf if x is None else x for x in p["log_Dy"]]
                                   for p in r["samples"]])
            grows = np.concatenate([p["grows"] for p in r["samples"]]).astype(bool)
            W = max(4, r["H"] + r["H"] % 2)
            per = res["args"]["bonds0" if s["O_v"] == 0 else "bonds_ov"]
            assert logs.size == r["n_samples"] == r["n_piles"] * min(per, 2 * W)
            assert all(len(set(p["bonds"])) == len(p["bonds"]) for p in r["samples"])
            v = r["values"]
            # D_y = 0 (exactly, or roundoff below the floor): counted, not averaged
            zero = np.isneginf(logs) | (logs < res["zero_floor"])
            assert r["n_zero"] == zero.sum() and r["n_nonfinite"] == 0
            assert r["n_exact_zero"] == np.isneginf(logs).sum()
            assert not np.any(grows & zero)
            fin, grows = logs[~zero], grows[~zero]
            assert v["mean_all"] == pytest.approx(fin.mean(), rel=1e-12)
            assert v["fraction_growing"] == pytest.approx(grows.sum() / logs.size)
            assert v["log_mean"] == pytest.approx(_logmeanexp(fin), rel=1e-9)
            assert v["log_mean"] >= v["mean_all"]   # Jensen
            if grows.any():
                assert v["mean_growing"] == pytest.approx(fin[grows].mean(), rel=1e-12)
            assert r["errors"]["mean_all"] > 0
        for k, f in s["fits"].items():
            sel = [r for r in s["rows"] if r["H"] >= s["fit_min"]]
            y = [r["values"][k] for r in sel]
            if None in y:
                continue
            assert f["slope"] == pytest.approx(np.polyfit([r["H"] for r in sel], y, 1)[0])
    s0 = next(s for s in res["series"] if s["O_v"] == 0)
    assert s0["fits"]["mean_growing"]["slope"] > 0   # exponential growth at O_v = 0
    assert "slope of mean_all" in stdout


def test_fig2a_reanalyse_reproduces(fig2a, tmp_path):
    """--reanalyse recomputes the same statistics from the stored samples."""
    res, _ = fig2a
    src = tmp_path / "in.json"
    src.write_text(json.dumps(res))
    out = tmp_path / "re"
    cmd = [sys.executable, str(EXAMPLES / "fig2a_Dy_vs_H.py"), "--reanalyse", str(src),
           "--boot", str(res["args"]["boot"]), "--fit-min", str(res["args"]["fit_min"]),
           "--fit-min-ov", str(res["args"]["fit_min_ov"]), "--out", str(out), "--no-plot"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    again = json.loads((out / "fig2a_Dy_vs_H.json").read_text())
    assert again["sampled_by"] == res["command"]
    for a, b in zip(res["series"], again["series"]):
        assert a["fits"] == b["fits"]
        assert [r["values"] for r in a["rows"]] == [r["values"] for r in b["rows"]]


def test_fig2a_samples_reproducible_from_seeds(fig2a):
    """A stored sample is the response of the pile rebuilt from its seed."""
    sys.path.insert(0, str(EXAMPLES))
    try:
        import _figure_helpers as pa
    finally:
        sys.path.remove(str(EXAMPLES))
    res, _ = fig2a
    s = next(s for s in res["series"] if s["O_v"] == 0)
    r = s["rows"][-1]
    prng, _ = pa.pile_seeds(res["args"]["seed"], "fig2a", r["H"], 1)
    pile = TriangularPile(r["H"], seed=prng)
    smp = r["samples"][1]
    for b, ld in zip(smp["bonds"], smp["log_Dy"]):
        got = pile.response(b, streaming=True).log_Dy
        assert got == -np.inf if ld is None else got == pytest.approx(ld, rel=1e-12)


def test_conventions_table(conv):
    res, stdout = conv
    names = [r["convention"] for r in res["table"]]
    assert names[0] == "default" and {"tie=R", "tie=L", "tie=S", "generic 0.01",
                                      "vertical bonds", "inclined bonds", "layer L"} <= set(names)
    for row in res["table"]:
        for r in row["rows"]:
            assert r["values"]["log_mean"] >= r["values"]["mean_all"]
            assert 0 <= r["values"]["fraction_growing"] <= 1
        for k in ("mean_all", "mean_growing", "log_mean"):
            f = row["fits"][k]
            assert f["n_points"] == sum(r["H"] >= res["fit_min"] for r in row["rows"])
    d = res["table"][0]["fits"]["mean_all"]
    assert res["half_level_units"]["mean_all"]["slope_per_half_level"] == pytest.approx(
        d["slope"] / 2)
    # all-S pile: no tie left to break, every response reaches the top
    s = next(r for r in res["table"] if r["convention"] == "tie=S")
    assert s["fraction_growing_top"] == 1.0


def test_fig2b_counts_and_cutoff(fig2b):
    res, _ = fig2b
    W = res["H_pile"] + res["H_pile"] % 2
    tot = np.asarray(res["hist_total"])
    assert np.all(tot == np.asarray(res["n_responses"]) * W)
    assert np.all(np.asarray(res["positive"]) + res["negative"] + np.asarray(res["zeros"]) == tot)
    assert res["out_of_range_fine_bins"] == 0
    assert all(0 <= a <= 1 for a in res["fraction_alive"])
    f = res["fits"]
    assert f["quantile_cutoff_per_layer"]["slope"] > 0
    assert f["quantile_cutoff_per_layer"]["slope_err"] > 0
    # the same growth counted per half-level: about half the rate per layer
    ratio = f["quantile_cutoff_per_half_level"]["slope"] / f["quantile_cutoff_per_layer"]["slope"]
    assert 0.25 < ratio < 0.75


def test_fig2b_top_layers(fig2b_top):
    """--mode top: its own piles of H = h + 1 layers per height, P at the top."""
    res, _ = fig2b_top
    hs = np.asarray(res["heights"])
    assert res["H_pile"] == (hs + 1).tolist()
    W = np.asarray(res["widths"])
    assert np.all(W == np.maximum(4, hs + 1 + (hs + 1) % 2))
    assert np.all(np.asarray(res["hist_total"]) == np.asarray(res["n_responses"]) * W)
    assert res["fits"]["quantile_cutoff_per_layer"]["slope"] > 0


def test_stress_tails_counts(stress):
    res, stdout = stress
    C = np.asarray(res["counts"])
    assert np.all(C.sum(axis=1) + np.asarray(res["above_last_edge"])
                  + res["below_first_edge"] == res["n_bonds"])
    assert res["n_tensile"] == 0   # perfect lattice
    for key in ("rate_lsq", "rate_mle"):
        assert all(x is not None and x > 0 for x in res[key])
    assert "tail rate" in stdout


def test_fig2b_says_what_it_plots_and_replots(fig2b, tmp_path):
    """The JSON names the density normalisation and the exact zeros (drawn
    nowhere); --replot redraws from the JSON without new responses."""
    res, _ = fig2b
    assert "zeros included" in res["plotted"] and "dy < 0" in res["plotted"]
    assert np.allclose(res["zero_fraction"], np.asarray(res["zeros"]) / res["hist_total"])
    src = tmp_path / "in.json"
    src.write_text(json.dumps(res))
    out = tmp_path / "re"
    cmd = [sys.executable, str(EXAMPLES / "fig2b_Ph.py"), "--replot", str(src), "--out", str(out)]
    if not _has_matplotlib():  # pragma: no cover
        cmd.append("--no-plot")
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    again = json.loads((out / "fig2b_Ph.json").read_text())
    assert again["hist_positive"] == res["hist_positive"] and again["plotted"] == res["plotted"]
    if _has_matplotlib():
        assert (out / "fig2b_Ph.png").stat().st_size > 1000
