"""examples/frictional_pile.py (on the stored LAMMPS piles) and
examples/frictional_pinned_count.py run and give consistent answers."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_frictional_pile_from_data(tmp_path):
    cmd = [sys.executable, str(ROOT / "examples" / "frictional_pile.py"), "--from-data",
           str(ROOT / "tests" / "data" / "lammps_frictional"), "--rtols", "0", "1e-9", "0.1",
           "--no-plot", "--out", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    res = json.loads((tmp_path / "frictional_pile.json").read_text())
    assert len(res["piles"]) >= 2
    for pile in res["piles"]:
        ties = [r["n_ties"] for r in pile["rows"]]
        assert ties == sorted(ties)                      # the band only widens with rtol
        for r in pile["rows"]:
            lo, hi = r["sliding"], r["sticking"]
            assert lo["rank"] <= hi["rank"] <= 3 * r["n_free"]
            assert lo["plain_rank"] >= lo["rank"] and hi["plain_rank"] >= hi["rank"]
            assert lo["n_floppy"] == 3 * r["n_free"] - lo["rank"]


def test_pinned_count_check_runs(tmp_path):
    cmd = [sys.executable, str(ROOT / "examples" / "frictional_pinned_count.py"), "--cases",
           "24", "--out", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    res = json.loads((tmp_path / "frictional_pinned_count.json").read_text())
    assert sum(f["cases"] for f in res["families"].values()) == 24
    assert res["disagreements"] == []
