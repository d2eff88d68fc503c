"""examples/isostatic_transition_sizes.py: the stored, resumable sweep, its control parameters,
infeasible piles, the report."""

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from rigidity import rigid_limit, solve_unilateral

_DIR = Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(_DIR))
_SPEC = importlib.util.spec_from_file_location("isostatic_transition_sizes",
                                               _DIR / "isostatic_transition_sizes.py")
ex = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(ex)


def test_sweep_definitions_and_resume(tmp_path):
    Is = [0.01, 1.0, 100.0]
    path = str(tmp_path / "s.json")
    key = {"t": 1}
    doc = ex.sweep_sample(40, 3, Is, path=path, key=key, log=lambda m: None)
    assert doc["complete"] and len(doc["sweep"]) == 3
    # the control parameters, recomputed from the pile
    net, eps, F, _, _ = ex.layered_pile(40, 3, 0.05, 0.02, 0.3)
    rl = rigid_limit(net, eps, F)
    act = np.asarray(rl.active)
    sc = doc["scales"]
    assert math.isclose(sc["f_L"], np.asarray(rl.forces)[act].mean(), rel_tol=1e-9)
    assert math.isclose(sc["eps_act"], np.abs(eps[act]).mean(), rel_tol=1e-12)
    for I, p in zip(Is, doc["sweep"]):
        assert math.isclose(p["I_act"], I, rel_tol=1e-12)
        assert math.isclose(p["I_cand"], I * sc["eps_cand"] / sc["eps_act"], rel_tol=1e-12)
    # the middle point against a cold solve at the same scale
    lam = doc["sweep"][1]["scale"]
    st = solve_unilateral(net, 1.0, eps, F, lam)
    assert doc["sweep"][1]["n_redundant"] == st.n_redundant
    f = np.asarray(st.forces)[np.asarray(st.active)]
    assert math.isclose(doc["sweep"][1]["mean_overlap"], f.mean() / lam, rel_tol=1e-9)
    assert doc["rigid_limit"]["n_redundant"] == 0
    assert doc["complete"] and doc["last_active"] is None  # no warm start kept once complete
    # cut after the first point: the rerun continues and gives the same numbers
    cut = json.loads(Path(path).read_text())
    cut["sweep"], cut["complete"] = cut["sweep"][:1], False
    cut["last_active"] = None
    Path(path).write_text(json.dumps(cut))
    again = ex.sweep_sample(40, 3, Is, path=path, key=key, log=lambda m: None)
    assert [p["n_redundant"] for p in again["sweep"]] == [p["n_redundant"] for p in doc["sweep"]]
    with pytest.raises(SystemExit):
        ex.sweep_sample(40, 3, Is, path=path, key={"other": 1}, log=lambda m: None)
    with pytest.raises(ValueError):
        ex.sweep_sample(40, 3, [1.0, 0.1], log=lambda m: None)


def test_infeasible_pile_is_stored_and_counted(tmp_path):
    # margin 0.05: some grain has no candidate contacts that can hold it
    a = ex.main(["--n", "40", "--samples", "1", "--margin", "0.05", "--I", "1", "--no-plot",
                 "--out", str(tmp_path)])
    docs = [json.loads(p.read_text())
            for p in (tmp_path / "isostatic_transition_sizes").glob("*.json")]
    assert len(docs) == 1 and "infeasible" in docs[0] and docs[0]["complete"]
    assert a["rows"] == [{"n": 40, "margin": 0.05, "polydispersity": 0.05, "I_act": None,
                          "n_samples": 0, "n_infeasible": 1}]


def test_tail_fit_recovers_a_known_exponent():
    Is = (1.0, 3.0, 10.0, 100.0, 1e4)
    rng = np.random.default_rng(1)

    def doc(c):
        return {"sweep": [{"redundant_per_particle": c * I ** -0.7} for I in Is]}

    runs = {(300, 0.3, 0.05, Is): [doc(c) for c in rng.uniform(0.5, 1.5, 6)]}
    (fit,) = ex.tail_fits(runs)
    assert fit["I_fit"] == [3.0, 10.0, 100.0, 1e4] and fit["n_samples"] == 6
    assert math.isclose(fit["alpha"], 0.7, rel_tol=1e-12)
    assert fit["alpha_err"] < 1e-9          # a common exponent: every resampling has it
    # a zero mean drops its point; one sample has no error
    zero = {(300, 0.3, 0.05, Is): [{"sweep": [{"redundant_per_particle": v}
                                              for v in (0.5, 0.2, 0.1, 0.01, 0.0)]}]}
    (fit,) = ex.tail_fits(zero)
    assert fit["alpha_err"] is None
    assert math.isclose(fit["alpha"], -np.polyfit(np.log([3, 10, 100]),
                                                  np.log([0.2, 0.1, 0.01]), 1)[0])
