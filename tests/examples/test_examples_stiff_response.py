"""examples/stiff_pile_response.py runs (``--quick``) and writes sane numbers."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_stiff_pile_response_quick(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(EXAMPLES.parent) + os.pathsep + env.get("PYTHONPATH", "")
    subprocess.run([sys.executable, str(EXAMPLES / "stiff_pile_response.py"), "--quick",
                    "--out", str(tmp_path)], check=True, env=env, timeout=600,
                   capture_output=True)
    if importlib.util.find_spec("matplotlib") is not None:   # the figure needs it
        assert (tmp_path / "stiff_pile_response.quick.png").stat().st_size > 1000
    doc = json.loads((tmp_path / "stiff_pile_response.quick.json").read_text())
    rows = doc["rows"]
    assert [r["H"] for r in rows] == [4, 4, 4, 8, 8, 8]
    assert rows[-1]["I"] is None and rows[-1]["O_v"] == 0.0   # inf -> null in strict JSON
    assert rows[0]["O_v"] > 0.5 and rows[0]["floppy_per_site"] == 0.0
    assert all(r["max_elastic_residual"] < 1e-8 for r in rows)
    # soft piles: no growing response; the rigid limit has some and a larger <ln D_y>
    assert rows[3]["fraction_growing"] == 0.0 and rows[5]["ln_Dy"] > rows[3]["ln_Dy"]
    # each sample stored per I; the slopes carry a bootstrap error over the 2 samples
    stored = sorted(p.name for p in (tmp_path / "stiff_pile_response.quick").glob("*.json"))
    assert stored == [f"H{H}_s{j}_seed17.json" for H in (4, 8) for j in (0, 1)]
    sl = doc["slope_ln_Dy_per_layer"]["inf"]
    assert set(sl) == {"slope", "error"} and sl["error"] > 0
    # P_h at every layer of these small piles, every site counted once per response
    for r in rows:
        ph = r["P_h"]
        assert ph["heights"] == list(range(r["H"])) and ph["samples"] == r["samples"]
        assert all(0.0 <= z <= 1.0 for z in ph["zero_fraction"])
        top = ph["top_pooled"]
        assert top["zeros_below"] + top["above"] + sum(n for _, n in top["counts"]) \
            == r["responses"] * r["H"]
    assert set(doc["cutoff_growth_per_layer"]) == {"H4", "H8"}


def test_stored_responses_round_trip(tmp_path):
    spec = importlib.util.spec_from_file_location("spr", EXAMPLES / "stiff_pile_response.py")
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    from granular.observables.stiff_response import stiff_pile_responses
    Is = [1.0, float("inf")]
    path = str(tmp_path / "s.json")
    got = ex.sample_responses(4, Is, 0.1, [5, 4, 0], path)
    ref = stiff_pile_responses(4, Is, polydispersity=0.1, seed=[5, 4, 0])
    again = ex.sample_responses(4, Is, 0.1, [5, 4, 0], path)      # read back, not solved
    for a, b, r in zip(got, again, ref):
        assert len(a) == len(b) == len(r) > 0
        for x, y, z in zip(a, b, r):
            assert x.ln_Dy == y.ln_Dy == z.ln_Dy and x.grows == y.grows == z.grows
            assert x.bond == z.bond and x.n_redundant == z.n_redundant
    import pytest
    with pytest.raises(SystemExit):
        ex.sample_responses(4, Is, 0.1, [6, 4, 0], path)


def test_stored_without_ph_is_solved_again_and_checked(tmp_path):
    spec = importlib.util.spec_from_file_location("spr", EXAMPLES / "stiff_pile_response.py")
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    import pytest
    Is = [1.0, float("inf")]
    path = str(tmp_path / "s.json")
    plain, hs = ex.sample_study(4, Is, 0.1, [5, 4, 0], path)            # no P_h asked
    assert hs == [None, None]
    got, hs = ex.sample_study(4, Is, 0.1, [5, 4, 0], path, heights=[0, 3])
    assert all(h["heights"] == [0, 3] and h["n_responses"] == len(rs) for h, rs in zip(hs, got))
    assert [[r.ln_Dy for r in rs] for rs in got] == [[r.ln_Dy for r in rs] for rs in plain]
    with open(path) as fh:
        doc = json.load(fh)
    doc["I"]["1.0"]["responses"][0]["ln_Dy"] += 1e-14         # roundoff of another build: kept
    del doc["I"]["1.0"]["histogram"]
    with open(path, "w") as fh:
        json.dump(doc, fh)
    again, _ = ex.sample_study(4, Is, 0.1, [5, 4, 0], path, heights=[0, 3])
    assert [[r.ln_Dy for r in rs] for rs in again] == [[r.ln_Dy for r in rs] for rs in plain]
    with open(path) as fh:
        doc = json.load(fh)
    doc["I"]["1.0"]["responses"][0]["ln_Dy"] += 1e-6          # a stored number that is wrong
    del doc["I"]["1.0"]["histogram"]
    with open(path, "w") as fh:
        json.dump(doc, fh)
    with pytest.raises(SystemExit, match="differ"):
        ex.sample_study(4, Is, 0.1, [5, 4, 0], path, heights=[0, 3])
