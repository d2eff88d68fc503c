"""The core of examples/overconstraint_of_I.py: depth-resolved redundancy, the resumable sweep,
the tail fit."""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from granular.observables.stiff_limit import overconstraint_sweep, stiff_pile_problem
from rigidity.exceptions import InvalidNetworkError

_EX = Path(__file__).resolve().parents[2] / "examples" / "overconstraint_of_I.py"
_SPEC = importlib.util.spec_from_file_location("overconstraint_of_I", _EX)
ex = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(ex)


@pytest.mark.parametrize("H", [3, 6])
def test_layer_redundancy_all_candidates(H):
    # every site holds V, LL and LR on a rigid base: its third bond is redundant, W per layer
    pile, *_ = stiff_pile_problem(H, dR=0.1, seed=1)
    red = ex.layer_redundancy(pile, np.ones(pile.n_bonds, bool))
    assert red.tolist() == [pile.width] * H


def test_layer_redundancy_isostatic_choice():
    # two bonds per site (the S/R/L choice of an O_v = 0 pile): nothing redundant
    from granular import TriangularPile
    pile = TriangularPile(5, 6, overconstraint=0.0, seed=3)
    full, *_ = stiff_pile_problem(5, 6, 0.1, seed=3)
    # map the isostatic bonds onto the candidate list of the full pile (same site order)
    cand = {tuple(b): k for k, b in enumerate(np.asarray(full.bonds()).tolist())}
    act = np.zeros(full.n_bonds, bool)
    act[[cand[tuple(b)] for b in np.asarray(pile.bonds()).tolist()]] = True
    assert ex.layer_redundancy(full, act).sum() == 0


def test_sweep_matches_overconstraint_sweep_and_resumes(tmp_path):
    Is = [0.01, 1.0, 30.0, math.inf]
    key = {"test": 1}
    path = str(tmp_path / "s.json")
    es = ex.sweep_sample(6, Is, 0.1, [0, 6, 0], path=path, key=key)
    ref = overconstraint_sweep(6, Is, 6, 0.1, [0, 6, 0])
    assert [e["n_redundant"] for e in es] == [r.n_redundant for r in ref]
    assert all(sum(e["redundant_per_layer"]) == e["n_redundant"] for e in es)
    assert es[0]["mean_overlap"] > es[2]["mean_overlap"] > 0 == es[3]["mean_overlap"]
    # cut the file after the second I: the rerun continues from its warm start, same answer
    doc = json.loads(Path(path).read_text())
    doc["entries"], doc["complete"] = doc["entries"][:2], False
    Path(path).write_text(json.dumps(doc))
    again = ex.sweep_sample(6, Is, 0.1, [0, 6, 0], path=path, key=key)
    assert [e["redundant_per_layer"] for e in again] == [e["redundant_per_layer"] for e in es]
    with pytest.raises(SystemExit):
        ex.sweep_sample(6, Is, 0.1, [0, 6, 0], path=path, key={"other": 2})


def test_sweep_rejects_bad_I():
    with pytest.raises(InvalidNetworkError):
        ex.sweep_sample(4, [1.0, 0.1], 0.1, 0)
    with pytest.raises(InvalidNetworkError):
        ex.sweep_sample(4, [-1.0], 0.1, 0)


def test_tail_fit_recovers_power_law():
    I = np.array([1.0, 3.0, 10.0, 30.0, 100.0])
    rng = np.random.default_rng(0)
    amp = rng.uniform(0.5, 1.5, (6, 1))          # sample-to-sample amplitude only
    f = ex.tail_fit(I, amp * I ** -0.8, 1.0, 100.0, n_boot=200)
    assert abs(f["alpha"] - 0.8) < 1e-12 and f["alpha_err"] < 1e-12
    noisy = amp * I ** -0.8 * rng.lognormal(0, 0.3, (6, 5))
    g = ex.tail_fit(I, noisy, 1.0, 100.0, n_boot=200)
    assert abs(g["alpha"] - 0.8) < 4 * g["alpha_err"] + 0.05 and g["alpha_err"] > 0


def test_grid_bracket():
    e = [{"I": I, "n_redundant": n} for I, n in ((1.0, 5), (10.0, 1), (100.0, 0), (1e3, 0))]
    assert ex.grid_bracket(e + [{"I": "inf", "n_redundant": 0}]) == (10.0, 100.0)
    # a redundancy that comes back at 1e3 moves the bracket up
    e[3]["n_redundant"] = 2
    assert ex.grid_bracket(e) is None              # still redundant at the largest finite I
    assert ex.grid_bracket(e + [{"I": 1e4, "n_redundant": 0}]) == (1e3, 1e4)
    assert ex.grid_bracket([{"I": 1.0, "n_redundant": 0}]) is None


def test_bisection_brackets_the_last_redundant_contact():
    Is = [0.1, 1.0, 10.0, 100.0, 1e3, 1e4]
    es = ex.sweep_sample(6, Is, 0.1, [0, 6, 1])
    lo0, hi0 = ex.grid_bracket(es)
    saved = []
    r = ex.bisect_last_redundant(6, es, 3, 0.1, [0, 6, 1], save=lambda m: saved.append(len(m)))
    assert saved == [1, 2, 3] and len(r["steps"]) == 3
    assert lo0 <= r["I_lo"] < r["I_hi"] <= hi0
    assert math.isclose(r["I_hi"] / r["I_lo"], (hi0 / lo0) ** (1 / 8), rel_tol=1e-12)
    # the ends, solved independently by the package's own sweep (warm-started from the lower)
    at = overconstraint_sweep(6, [r["I_lo"], r["I_hi"]], 6, 0.1, [0, 6, 1])
    assert at[0].n_redundant > 0 and at[1].n_redundant == 0
    # resuming replays the stored steps without solving
    again = ex.bisect_last_redundant(6, es, 3, 0.1, [0, 6, 1], done=r["steps"],
                                     save=lambda m: pytest.fail("solved again"))
    assert (again["I_lo"], again["I_hi"]) == (r["I_lo"], r["I_hi"])
