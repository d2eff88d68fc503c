"""``examples/one_dimensional_model.py --quick``: runs, and its JSON is self-consistent."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from granular.observables.chain1d import analytic_susceptibility, fit_exponent

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "one_dimensional_model.py"


def test_quick_json_consistent(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--out", str(tmp_path)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    if importlib.util.find_spec("matplotlib") is not None:   # the figure needs it
        assert (tmp_path / "one_dimensional_model.png").stat().st_size > 0
    res = json.loads((tmp_path / "one_dimensional_model.json").read_text())
    assert "one_dimensional_model.py" in res["meta"]["command"]
    for key in ("weak", "strong_finite_kappa", "pinned"):
        r = res[key]
        O, m, e = (np.array(r[k]) for k in ("O_v", "D_mean", "D_stderr"))
        assert O.size == m.size == e.size == 6
        assert np.all(e > 0) and np.all(m > 0)
        # the stored fit is the fit of the stored points
        s, se = fit_exponent(O, m, e)
        assert np.isclose(s, r["fit"]["slope"]) and np.isclose(se, r["fit"]["slope_stderr"])
    w = res["weak"]
    assert np.allclose(w["D_mean_field"], analytic_susceptibility(np.array(w["O_v"]), w["kappa"]))
    # the two regimes are told apart even by the quick run
    assert res["weak"]["fit"]["slope"] > res["pinned"]["fit"]["slope"] + 0.2
