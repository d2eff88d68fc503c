"""``granular plan`` / ``granular run`` (``python -m granular``): output files,
seeds independent of the number of workers, and resume without recomputing."""

import csv
import json
import subprocess
import sys

import pytest

from granular.exceptions import SceneError
from granular.study.planner import plan
from granular.study.run import run_scene, sample_path
from granular.study.scenes import load_scene

TINY = """title = "tiny"
[model]
width = 6
[observables]
compute = ["D_y", "growth_statistics", "P_h"]
heights = [0, 3]
log_bins = [-20.0, 30.0, 1.0]
bonds = 4
[sweep]
H = [5, 7]
samples = 3
seed = 11
"""


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "granular", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def scene_file(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return p


def _samples(out):
    return {p.name: p.read_text() for p in sorted((out / "samples").glob("*.json"))}


def test_cli_plan_and_errors(scene_file, tmp_path):
    r = _cli("plan", scene_file)
    assert r.returncode == 0, r.stderr
    steps = plan(load_scene(scene_file)).points[0].steps
    for st in steps:
        assert st in r.stdout
    assert "skipped:" in r.stdout and "decompose" in r.stdout.split("skipped:")[1]
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("bonds = 4", "bonds = 4\ncolour = 1"))
    r = _cli("plan", bad)
    line = TINY.replace("bonds = 4", "bonds = 4\ncolour = 1").splitlines().index("colour = 1") + 1
    assert r.returncode == 2
    assert f"bad.toml:{line}: observables.colour: unknown key" in r.stderr
    r = _cli("run", bad, "--out", tmp_path / "never")
    assert r.returncode == 2 and not (tmp_path / "never").exists()


def test_cli_run_workers_equal(scene_file, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    r1 = _cli("run", scene_file, "--out", a)
    r2 = _cli("run", scene_file, "--out", b, "--workers", "2")
    assert r1.returncode == 0, r1.stderr
    assert r2.returncode == 0, r2.stderr
    scene = load_scene(scene_file)
    n = len(scene.points) * scene.samples
    sa, sb = _samples(a), _samples(b)
    assert len(sa) == n and sa == sb
    assert (a / "results.csv").read_text() == (b / "results.csv").read_text()
    with (a / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["H"]) for r in rows] == list(scene.H)
    assert "mean_log_Dy" in rows[0] and "fraction_growing" in rows[0]
    assert "mean_log_Dy" in r1.stdout          # the summary table
    meta = json.loads((a / "run.json").read_text())
    assert meta["scene"] == TINY and meta["status"] == "complete"
    assert meta["base_seed"] == scene.seed and "numpy" in meta["versions"]
    seeds = {tuple(json.loads(t)["seed"]) for t in sa.values()}
    assert len(seeds) == n                     # one seed per sample
    assert (a / "results.npz").exists()


def test_resume_after_interruption(scene_file, tmp_path):
    scene = load_scene(scene_file)
    n = len(scene.points) * scene.samples
    ref = tmp_path / "ref"
    full = run_scene(scene, ref, quiet=True)
    assert full.n_computed == n

    out, k = tmp_path / "out", 4

    class Stop(Exception):
        pass

    count = [0]

    def stop_after(point, sample):
        count[0] += 1
        if count[0] == k:
            raise Stop

    with pytest.raises(Stop):
        run_scene(scene, out, on_sample=stop_after, quiet=True)
    assert len(_samples(out)) == k
    with pytest.raises(SceneError, match="--resume"):
        run_scene(scene, out, quiet=True)
    seen = []
    res = run_scene(scene, out, resume=True, quiet=True,
                    on_sample=lambda p, s: seen.append((p, s)))
    assert res.n_computed == len(seen) == n - k and res.n_skipped == k
    assert _samples(out) == _samples(ref)
    assert (out / "results.csv").read_text() == (ref / "results.csv").read_text()

    # delete two samples: only those are recomputed
    gone = [sample_path(out, 1, 0), sample_path(out, 0, 2)]
    for p in gone:
        p.unlink()
    seen.clear()
    res = run_scene(scene, out, resume=True, quiet=True,
                    on_sample=lambda p, s: seen.append((p, s)))
    assert sorted(seen) == [(0, 2), (1, 0)] and res.n_computed == 2
    assert _samples(out) == _samples(ref)
    assert not list((out / "samples").glob("*.tmp"))


def test_resume_refuses_another_scene(scene_file, tmp_path):
    out = tmp_path / "out"
    run_scene(load_scene(scene_file), out, quiet=True)
    other = tmp_path / "other.toml"
    other.write_text(TINY.replace("seed = 11", "seed = 12"))
    with pytest.raises(SceneError, match="another scene"):
        run_scene(load_scene(other), out, resume=True, quiet=True)


def test_cli_resume_and_scheduler(scene_file, tmp_path):
    out = tmp_path / "o"
    assert _cli("run", scene_file, "--out", out, "--quiet").returncode == 0
    before = _samples(out)
    r = _cli("run", scene_file, "--out", out, "--resume")
    assert r.returncode == 0 and "0 sample(s) computed" in r.stdout
    assert _samples(out) == before
    r = _cli("run", scene_file, "--out", tmp_path / "d", "--scheduler", "tcp://x:1",
             "--workers", "2")
    assert r.returncode == 2 and "not both" in r.stderr and not (tmp_path / "d").exists()


def test_default_scene_without_arguments(tmp_path, monkeypatch, capsys):
    """`python -m granular` with no arguments runs the packaged default scene
    into ./granular-output (in-process here: the same main()), then resumes it."""
    from granular.study.cli import DEFAULT_OUT, DEFAULT_SCENE, main
    monkeypatch.chdir(tmp_path)
    assert main([]) == 0
    text = capsys.readouterr().out
    scene = load_scene(DEFAULT_SCENE)
    out = tmp_path / DEFAULT_OUT
    assert "after the sweep:" in text and "mean_log_Dy" in text        # plan and table
    assert "decompose" in text and "mean_n_redundant" in text          # pebble game ran
    assert "fraction_isostatic: " in text and "sem_X:" in text          # the column legend
    assert len(_samples(out)) == len(scene.points) * scene.samples
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    logs = [float(r["mean_log_Dy"]) for r in rows]
    assert logs == sorted(logs) and logs[-1] > logs[0] + 2     # D_y grows with H
    # the pebble game finds every pile of the S/R/L construction isostatic
    assert {(r["mean_n_redundant"], r["fraction_isostatic"]) for r in rows} == {("0.0", "1.0")}
    before = _samples(out)
    assert main([]) == 0                                    # again: resumes, computes nothing
    assert "0 sample(s) computed" in capsys.readouterr().out
    assert _samples(out) == before


def test_cli_default_plan_and_scene_list(capsys):
    from granular.study.cli import DEFAULT_SCENE, main
    assert main(["plan"]) == 0
    text = capsys.readouterr().out
    assert str(DEFAULT_SCENE) in text and "network_picture" in text
    assert main(["scenes"]) == 0
    text = capsys.readouterr().out
    for name in ("default", "fig2a_Dy_vs_H", "point_overload", "critical_scale",
                 "stiff_limit"):
        assert f"{name}.toml" in text
