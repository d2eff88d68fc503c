"""examples/isostatic_transition.py --quick runs and shows the isostatic transition."""

import json
import os
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "isostatic_transition.py"


def test_isostatic_transition_quick(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--no-plot", "--out",
                           str(tmp_path)], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with open(tmp_path / "isostatic_transition.json") as fh:
        res = json.load(fh)
    assert not (tmp_path / "isostatic_transition.png").exists()

    # --quick: two samples, each swept over the same I grid, and their summary
    assert len(res["samples"]) == 2 and res["summary"]["n_samples"] == 2
    sm = res["summary"]
    assert sm["I"] == [r["I"] for r in res["samples"][1]["sweep"]]
    for k, v in enumerate(sm["redundant_per_particle"]["mean"]):
        vals = [smp["sweep"][k]["redundant_per_particle"] for smp in res["samples"]]
        assert v == sum(vals) / 2 and sm["redundant_per_particle"]["min"][k] == min(vals)
    assert sm["fraction_no_redundant"][-1] == 1.0

    res = res["samples"][0]
    sweep = res["sweep"]
    assert len(sweep) >= 5
    I = [r["I"] for r in sweep]
    assert I == sorted(I) and I[0] < 1e-2 and I[-1] > 1e2
    red = [r["redundant_per_particle"] for r in sweep]
    # soft end overconstrained, stiff end isostatic (exactly no redundant contact)
    assert red[0] > 0
    assert sweep[-1]["n_redundant"] == 0 and red[-1] == 0.0
    # non-increasing in I, up to a little noise in the middle
    n_free = res["n_free"]
    for a, b in zip(red, red[1:]):
        assert b <= a + 2.0 / n_free
    assert red[0] == max(red)
    # the active contacts thin out as the grains stiffen
    assert sweep[0]["n_active"] >= sweep[-1]["n_active"]

    rl = res["rigid_limit"]
    assert rl["n_redundant"] == 0
    assert rl["n_active"] <= 2 * n_free
    assert res["eps_mean_abs"] > 0 and res["f_L_mean"] > 0
    for r in sweep + [rl]:
        assert r["relative_residual"] < 1e-8
