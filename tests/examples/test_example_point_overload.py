"""examples/point_overload_size.py and identity_overconstrained.py run
(``--quick``) and write sane numbers."""

import json
import os
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
try:
    import matplotlib  # noqa: F401
    PLOT = True
except ImportError:  # pragma: no cover - matplotlib is an optional extra
    PLOT = False


def _run(script, out, plot=True):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(EXAMPLES.parent) + os.pathsep + env.get("PYTHONPATH", "")
    cmd = [sys.executable, str(EXAMPLES / script), "--quick", "--out", str(out)]
    if not (PLOT and plot):
        cmd.append("--no-plot")
    subprocess.run(cmd, check=True, env=env, timeout=600, capture_output=True)
    name = script[:-3]
    if PLOT and plot:
        assert (out / f"{name}.png").stat().st_size > 1000
    return json.loads((out / f"{name}.json").read_text())


def test_point_overload_size_quick(tmp_path):
    res = _run("point_overload_size.py", tmp_path)
    rows = res["rows"]
    assert [(r["H"], r["O_v"]) for r in rows] == [(8, 0.0), (16, 0.0), (8, 0.1), (16, 0.1)]
    for r in rows:
        assert r["n"] == 3 and r["max_floor_total_error"] < 1e-9
        assert len(r["per_pile"]["floor_pull"]) == 3
        # the largest bond force is at least the overload's share on one bond
        assert r["max_force"]["median"] > 0.3
    assert set(res["isostatic_slopes_of_mean_ln_vs_H"]) == {"floor_pull", "max_tension"}


def test_identity_overconstrained_quick(tmp_path):
    res = _run("identity_overconstrained.py", tmp_path, plot=False)
    for r in res["rows"]:
        assert r["n_holds"] == r["n_bonds"] and r["n_ties"] == 0
        assert r["max_error_over_bound"] < 1
        assert r["isostatic_form"]["n_fails"] > 0
