"""``examples/mean_displacement.py --quick``: runs, and its JSON is internally consistent
(totals vs per-pile records, the response identity, certification, fits recomputed, and one
pile's sums recomputed independently with rational arithmetic)."""

import importlib.util
import json
import math
import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from granular import TriangularPile

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCRIPT = EXAMPLES / "mean_displacement.py"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("mean_displacement")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(out)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    if importlib.util.find_spec("matplotlib") is not None:   # the figure needs it
        assert (out / "mean_displacement.png").stat().st_size > 0
    return json.loads((out / "mean_displacement.json").read_text())


def test_totals_match_records(quick):
    assert [r["H"] for r in quick["heights"]] == [8, 16, 32]
    for r in quick["heights"]:
        N = r["n_sites"]
        assert N == r["H"] * r["width"]
        sums = [s for p in r["per_pile"] for s in p["sums_dy"]]
        forces = [f for p in r["per_pile"] for f in p["forces"]]
        assert len(sums) == r["n_responses"] == 4 * 8
        assert sum(sums) == r["total_sum_dy"]
        # the identity f_b = sum_i dy_i (unit weights), exactly, bond by bond
        assert r["identity_holds_all"] and sums == forces
        assert r["fsum_mismatches"] == 0 and r["n_certified"] == r["n_responses"]
        v, e, c = r["values"], r["errors"], r["counts"]
        assert v["mean_dy"] == pytest.approx(sum(sums) / (len(sums) * N), rel=1e-12)
        # D_y = 0 exactly (ln = -inf) is stored as null
        logs = np.array([-np.inf if x is None else x for p in r["per_pile"] for x in p["log_Dy"]])
        top = logs.max()
        l2 = top + math.log(np.mean(np.exp(logs - top))) - math.log(N)
        assert v["log_mean_dy2"] == pytest.approx(l2, rel=1e-12)
        assert c["n_pos"] + c["n_neg"] + c["n_zero"] == r["n_certified"] * N
        assert v["frac_pos"] == pytest.approx(c["n_pos"] / (c["n_pos"] + c["n_neg"]))
        assert c["n_pos_large"] <= c["n_pos"] and c["n_neg_large"] <= c["n_neg"]
        assert c["n_neg"] > 0 and c["n_pos"] > 0          # both signs occur
        assert -1 <= v["mean_sum_over_abs_sum"] <= 1
        for k in ("mean_dy", "log_mean_dy2", "frac_pos"):
            assert e[k] is not None and e[k] > 0


def test_fits_recomputed(quick):
    rows = quick["heights"]
    H = np.array([r["H"] for r in rows], float)
    md = np.array([r["values"]["mean_dy"] for r in rows])
    l2 = np.array([r["values"]["log_mean_dy2"] for r in rows])
    a = np.polyfit(np.log(H), np.log(md), 1)[0]
    c = np.polyfit(H, l2, 1)[0]
    assert quick["fit_mean_dy"]["slope"] == pytest.approx(a, rel=1e-10)
    assert quick["fit_log_mean_dy2"]["slope"] == pytest.approx(c, rel=1e-10)
    assert quick["fit_mean_dy"]["slope_err"] > 0
    assert "mean_displacement.py" in quick["meta"]["command"]


def test_one_pile_recomputed_exactly(quick):
    """Pile 0 at H = 8 rebuilt from its seed; sum dy from the rational response."""
    sys.path.insert(0, str(EXAMPLES))
    try:
        import _figure_helpers as pa
    finally:
        sys.path.remove(str(EXAMPLES))
    row = quick["heights"][0]
    rec = row["per_pile"][0]
    prng, _ = pa.pile_seeds(quick["meta"]["args"]["seed"], 13, row["H"], 0)
    pile = TriangularPile(row["H"], seed=prng)
    N = row["n_sites"]
    for b, s in zip(rec["bonds"], rec["sums_dy"]):
        _, Y = pile.response(b, precision="exact").exact
        assert sum(Y[:N], Fraction(0)) == s


def test_identity_series(quick):
    ser = quick["identity_series"]
    rows = ser["rows"]
    assert [r["H"] for r in rows] == [8, 16, 32, 64]
    H = np.array([r["H"] for r in rows], float)
    m = np.array([r["mean_dy"] for r in rows])
    assert np.all(m > 0) and all(r["mean_dy_err"] > 0 for r in rows)
    assert ser["fits"]["all"]["slope"] == pytest.approx(np.polyfit(np.log(H), np.log(m), 1)[0],
                                                        rel=1e-10)
    # row H = 8 recomputed from the piles' seeds (tag 13 + 100) and their forces
    sys.path.insert(0, str(EXAMPLES))
    try:
        import _figure_helpers as pa
    finally:
        sys.path.remove(str(EXAMPLES))
    per = []
    for j in range(rows[0]["n_piles"]):
        prng, _ = pa.pile_seeds(quick["meta"]["args"]["seed"], 113, 8, j)
        pile = TriangularPile(8, seed=prng)
        per.append(np.asarray(pile.forces)[pile.bottom_bonds()].mean() / 64)
    assert rows[0]["mean_dy"] == pytest.approx(np.mean(per), rel=1e-12)
