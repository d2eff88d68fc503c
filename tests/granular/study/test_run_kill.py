"""Interrupted runs: `granular run` killed (SIGKILL on its process group) or
stopped with Ctrl-C (SIGINT), then `--resume`; a worker of the local pool
killed mid-run; damaged sample files.  Nothing finished is lost or computed
twice, and the final results equal those of an uninterrupted run."""

import json
import multiprocessing
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from granular.exceptions import SceneError
from granular.study.cli import main
from granular.study.run import run_scene, sample_path
from granular.study.scenes import load_scene, parse_scene

pytestmark = pytest.mark.slow    # subprocesses killed and resumed

# exact-precision responses: ~0.1 s per sample
SLOW = """title = "slow enough to interrupt"
[observables]
compute = ["D_y", "growth_statistics"]
bonds = 8
[numerics]
precision = "exact"
[sweep]
H = [14]
samples = 24
seed = 3
"""
ROOT = Path(__file__).resolve().parents[3]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _samples(out):
    return {p.name: p.read_text() for p in sorted((out / "samples").glob("*.json"))}


# The run kills itself from the on_sample hook right after its K-th sample is
# written, so the kill point is known exactly on any machine, fast or loaded.
DRIVER = """
import os, signal, sys
import granular.study.run as run_mod
from granular.study.cli import main
K, SIG = int(sys.argv[1]), getattr(signal, sys.argv[2])
run_scene, count = run_mod.run_scene, [0]

def hook(point, sample):
    count[0] += 1
    if count[0] == K:
        os.killpg(os.getpgrp(), SIG)   # the whole process group, as a terminal does

def with_hook(*args, **kwargs):
    return run_scene(*args, on_sample=hook, **kwargs)

run_mod.run_scene = with_hook
sys.exit(main(sys.argv[3:]))
"""


def _run_until(scene_file, out, k, sig, *extra):
    """``granular run`` in its own process group, killed by ``sig`` after ``k`` samples."""
    proc = subprocess.Popen(
        [sys.executable, "-c", DRIVER, str(k), sig, "run", str(scene_file), "--out", str(out),
         "--workers", "2", "--no-figures", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(),
        start_new_session=True)        # its own process group: the pool workers too
    stdout, stderr = proc.communicate(timeout=300)
    return proc, stdout, stderr


def _calls(out):
    """The samples each call of run_scene logged as computed (run.log)."""
    calls = []
    for line in (out / "run.log").read_text().splitlines():
        if line.startswith("# run"):
            calls.append([])
        elif line.startswith("computed"):
            calls[-1].append(line.split(maxsplit=1)[1])
    return calls


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("kill")
    f = d / "slow.toml"
    f.write_text(SLOW)
    ref = d / "ref"
    run_scene(load_scene(f), ref, quiet=True, figures=False)
    return f, ref


def test_sigkill_then_resume(reference, tmp_path, capsys):
    scene_file, ref = reference
    n = 24
    out = tmp_path / "out"
    proc, _, _ = _run_until(scene_file, out, 4, "SIGKILL", "--quiet")
    assert proc.returncode == -signal.SIGKILL
    kept = {p.name: (p.stat().st_mtime_ns, p.read_text())
            for p in (out / "samples").glob("*.json")}
    assert len(kept) == 4
    assert json.loads((out / "run.json").read_text())["status"] == "running"
    # refused without --resume; nothing touched
    with pytest.raises(SceneError, match="--resume"):
        run_scene(load_scene(scene_file), out, quiet=True)
    # the same command line with --resume (in this process: main() of the CLI)
    assert main(["run", str(scene_file), "--out", str(out), "--workers", "2", "--resume",
                 "--no-figures"]) == 0
    assert f"{n - len(kept)} sample(s) computed, {len(kept)} found on disk" in \
        capsys.readouterr().out
    for name, (mtime, text) in kept.items():      # not one finished sample rewritten
        p = out / "samples" / name
        assert p.stat().st_mtime_ns == mtime and p.read_text() == text
    calls = _calls(out)
    resumed = calls[-1]
    assert len(resumed) == len(set(resumed)) == n - len(kept)
    assert not {f"p0 s{int(k[6:11])}" for k in kept} & set(resumed)
    assert _samples(out) == _samples(ref)          # none lost, identical numbers
    assert (out / "results.csv").read_text() == (ref / "results.csv").read_text()
    assert not list((out / "samples").glob("*.tmp"))
    assert json.loads((out / "run.json").read_text())["status"] == "complete"


def test_ctrl_c_keeps_finished_samples(reference, tmp_path):
    scene_file, ref = reference
    out = tmp_path / "out"
    proc, stdout, stderr = _run_until(scene_file, out, 3, "SIGINT")   # what Ctrl-C does
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "--resume" in stderr
    assert "Traceback" not in stderr
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"] == "interrupted"
    got = _samples(out)
    # the signal reaches the run after its 3rd sample; the other worker may finish one more
    # sample before the run stops, and a finished sample is kept, never dropped
    assert 3 <= len(got) < 24 and not list((out / "samples").glob("*.tmp"))
    ref_s = _samples(ref)
    assert all(got[k] == ref_s[k] for k in got)    # every kept sample is complete and right
    res = run_scene(load_scene(scene_file), out, resume=True, quiet=True, figures=False)
    assert res.n_skipped == len(got) and res.n_computed == 24 - len(got)
    assert _samples(out) == ref_s


def test_killed_worker_is_replaced(tmp_path):
    scene = parse_scene(SLOW.replace("samples = 24", "samples = 6"))
    ref = run_scene(scene, tmp_path / "ref", quiet=True, figures=False)
    killed = []

    def kill_a_worker(point, sample):
        if not killed:
            victim = multiprocessing.active_children()[0]
            os.kill(victim.pid, signal.SIGKILL)
            killed.append(victim.pid)

    seen = []
    res = run_scene(scene, tmp_path / "out", workers=2, quiet=True, figures=False,
                    on_sample=lambda p, s: (seen.append(s), kill_a_worker(p, s)))
    assert killed and res.pool_restarts == 1
    assert sorted(seen) == list(range(6))         # every sample once
    assert _samples(tmp_path / "out") == _samples(tmp_path / "ref")
    assert res.rows == ref.rows


def test_damaged_sample_file_is_recomputed(tmp_path):
    scene = parse_scene(SLOW.replace("samples = 24", "samples = 3"))
    ref = tmp_path / "ref"
    run_scene(scene, ref, quiet=True, figures=False)
    out = tmp_path / "out"
    run_scene(scene, out, quiet=True, figures=False)
    sample_path(out, 0, 1).write_text('{"point": 0, "sample": 1, "log_Dy": [1')   # truncated
    sample_path(out, 0, 2).write_text(sample_path(out, 0, 0).read_text())        # wrong seed
    (out / "samples" / "p000_s00000.json.abc.tmp").write_text("{")              # left by a kill
    res = run_scene(scene, out, resume=True, quiet=True, figures=False)
    assert res.n_bad == 2 and res.n_computed == 2 and res.n_skipped == 1
    assert _samples(out) == _samples(ref)
    assert len(list((out / "samples").glob("*.bad"))) == 2
    assert not list((out / "samples").glob("*.tmp"))
