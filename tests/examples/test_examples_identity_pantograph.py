"""The paper-reproduction scripts response_identity.py, pantograph_density.py
and stiff_pile.py run (``--quick``) and write sane numbers."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
try:
    import matplotlib  # noqa: F401
    PLOT = True
except ImportError:  # pragma: no cover - matplotlib is an optional extra
    PLOT = False


def _run(script, out):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(EXAMPLES.parent) + os.pathsep + env.get("PYTHONPATH", "")
    cmd = [sys.executable, str(EXAMPLES / script), "--quick", "--out", str(out)]
    if not PLOT:
        cmd.append("--no-plot")
    subprocess.run(cmd, check=True, env=env, timeout=600, capture_output=True)
    name = script[:-3]
    if PLOT:
        assert (out / f"{name}.png").stat().st_size > 1000
    return json.loads((out / f"{name}.json").read_text())


def test_response_identity_quick(tmp_path):
    res = _run("response_identity.py", tmp_path)
    assert [r["H"] for r in res["runs"]] == [16, 32, 64]
    for r in res["runs"]:
        assert r["integer"]["n_holds"] == r["n_bonds_checked"] == r["n_bottom_bonds"]
        assert r["integer"]["max_abs_residual"] == 0 and r["zero_force_sums_exactly_zero"]
        assert len(r["per_bond_log10_cancellation"]) == r["n_bonds_checked"] - r["n_zero_force"]
    assert res["runs"][-1]["integer"]["log10_cancellation"]["max"] > 2


def test_pantograph_density_quick(tmp_path):
    res = _run("pantograph_density.py", tmp_path)
    prof = res["profile"]
    assert len(prof["mean"]) == prof["H"] and prof["overall"] > 0
    rows = res["p_S_scan"]["rows"]
    assert [r["p_S"] for r in rows] == pytest.approx([0.3, 0.5, 0.7])
    assert all(r["gamma"] is not None and r["gamma"] > 0 for r in rows)


def test_stiff_pile_quick(tmp_path):
    res = _run("stiff_pile.py", tmp_path)
    rows = res["rows"]
    assert rows[-1]["I"] == "inf" and rows[-1]["n_redundant_samples"] == [0, 0]
    assert rows[0]["O_v_mean"] > 0.5 > rows[-2]["O_v_mean"]
    assert all(r["max_relative_residual"] < 1e-9 for r in rows)
