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
