"""``examples/ph_wide_piles.py --quick`` and ``examples/saturation_2d.py --quick``: they run,
and their JSON is internally consistent (counts vs sites, fits recomputed from the stored
numbers, the full-lattice symmetry shortcut against every bottom bond)."""

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _run(script, tmp_path_factory):
    out = tmp_path_factory.mktemp(script)
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(EXAMPLES / f"{script}.py"), "--quick", "--out",
                           str(out), "--cache", str(out / "cache")],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    if importlib.util.find_spec("matplotlib") is not None:
        assert (out / f"{script}.png").stat().st_size > 0
    return json.loads((out / f"{script}.json").read_text())


@pytest.fixture(scope="module")
def ph(tmp_path_factory):
    return _run("ph_wide_piles", tmp_path_factory)


@pytest.fixture(scope="module")
def sat(tmp_path_factory):
    return _run("saturation_2d", tmp_path_factory)


def test_ph_counts_cover_every_site(ph):
    for r in ph["runs"]:
        C = np.asarray(r["counts_per_response"])
        # nonzero sites per response + zero sites per response = W
        assert np.allclose(C.sum(axis=1) + np.asarray(r["zero_fraction"]) * r["W"], r["W"])
        assert r["n_responses"] == r["n_piles"] * r["bonds_per_pile"]
        assert 0 < r["fraction_growing"] < 1


def test_ph_theta_recomputed(ph):
    c = np.asarray(ph["bin_centres"])
    dl = ph["bin_width"]
    a = ph["args"]
    for r in ph["runs"]:
        C = np.asarray(r["counts_per_response"])
        for i, cut in enumerate(r["cutoff"]):
            if r["theta_h"][i] is None:
                continue
            win = (c >= a["lmin"]) & (c <= a["frac"] * cut) & (C[i] > 0)
            # weighted by sqrt(count) (the scale of the weights does not matter)
            s = np.polyfit(c[win], np.log(C[i][win] / dl), 1, w=np.sqrt(C[i][win]))[0]
            assert 1 - s == pytest.approx(r["theta_h"][i], abs=1e-9)
    # the wide run's cone always fits, the narrow one's does not at the top
    assert all(ph["runs"][-1]["cone_fits"]) and not ph["runs"][0]["cone_fits"][-1]


def test_saturation_statistics_recomputed(sat):
    for s in sat["series"]:
        for r in s["rows"]:
            logs = np.array([-np.inf if x is None else x
                             for p in r["samples"] for x in p["log_Dy"]])
            fin = np.isfinite(logs) & (logs >= -40)
            top = logs[fin].max()
            lm = top + math.log(np.mean(np.exp(logs[fin] - top)))
            assert r["values"]["log_mean"] == pytest.approx(lm, abs=1e-12)
    by = {(s["O_v"], r["H"]): r["values"]["log_mean"] for s in sat["series"] for r in s["rows"]}
    for s in sat["saturation"]:
        Hs = sorted(H for (ov, H) in by if ov == s["O_v"])
        vals = [by[(s["O_v"], H)] for H in Hs]
        assert s["ln_D_peak"] == max(vals) and s["H_peak_grid"] == Hs[int(np.argmax(vals))]
        assert s["ln_D_last"] == vals[-1]
        if s["peak_interior"]:
            k = Hs.index(s["H_peak_grid"])
            assert Hs[k - 1] <= s["H_peak"] <= Hs[k + 1]
        if s["H_departure"] is not None:     # e^-1 below the isostatic curve there
            d = [v - by[(0.0, H)] for H, v in zip(Hs, vals)]
            k = next(i for i in range(1, len(d)) if d[i] < -1 <= d[i - 1])
            assert Hs[k - 1] <= s["H_departure"] <= Hs[k]
    f = sat["fits"]["ln_D_peak"]
    if "power" in f:
        pk = {s["O_v"]: s["ln_D_peak"] for s in sat["saturation"]}
        ov = np.array(f["O_v_used"])
        slope, icpt = np.polyfit(-np.log(ov), [pk[o] for o in f["O_v_used"]], 1)
        assert (f["power"]["slope"], f["power"]["a"]) == pytest.approx((slope, icpt), abs=1e-9)


def test_full_lattice_shortcut_is_exact(sat):
    rows = sat["full_lattice_rows"]
    checked = [r for r in rows if "check_all_bonds_mean_Dy" in r]
    assert checked
    for r in checked:
        # six bonds (3 directions x 2 column parities) give the average over all bottom bonds,
        # and the full lattice does not depend on the seed
        assert r["mean_Dy"] == pytest.approx(r["check_all_bonds_mean_Dy"], rel=1e-12)
        assert r["check_other_seed_max_abs_diff"] <= 1e-12
    D = sat["full_lattice"]["mean_Dy"]
    assert D == sorted(D)   # <D_y> rises with H on the full lattice (H = 8, 12, 16)
