"""The same sweep on a dask.distributed LocalCluster (run_scene(client=...) and
`granular run --scheduler ADDRESS`) gives the serial results sample by sample."""

import subprocess
import sys

import pytest

from granular.study.run import run_scene
from granular.study.scenes import parse_scene

distributed = pytest.importorskip("distributed")

SCENE = """title = "dask"
[model]
width = 6
[observables]
compute = ["D_y", "D", "growth_statistics", "stress_distribution", "decomposition_summary"]
bonds = 5
[sweep]
H = [6, 9]
overconstraint = [0.0, 0.15]
samples = 3
seed = 21
"""


def _samples(out):
    return {p.name: p.read_text() for p in sorted((out / "samples").glob("*.json"))}


@pytest.fixture(scope="module")
def cluster():
    # threads in this process, but over TCP so that the CLI in a subprocess can connect
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as c:
        yield c


def test_dask_equals_serial(cluster, tmp_path):
    scene = parse_scene(SCENE)
    ref = run_scene(scene, tmp_path / "serial", quiet=True, figures=False)
    with distributed.Client(cluster) as client:
        seen = []
        res = run_scene(scene, tmp_path / "dask", client=client, quiet=True, figures=False,
                        on_sample=lambda p, s: seen.append((p, s)))
    n = len(scene.points) * scene.samples
    assert res.n_computed == n == len(set(seen))
    a, b = _samples(tmp_path / "serial"), _samples(tmp_path / "dask")
    assert len(a) == n and a == b                      # identical records, sample by sample
    assert (tmp_path / "serial" / "results.csv").read_text() == \
        (tmp_path / "dask" / "results.csv").read_text()
    assert res.rows == ref.rows
    assert '"backend": "dask"' in (tmp_path / "dask" / "run.json").read_text()


def test_cli_scheduler_address(cluster, tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENE)
    ref = tmp_path / "serial"
    run_scene(parse_scene(SCENE, source=str(p)), ref, quiet=True, figures=False)
    out = tmp_path / "dask"
    r = subprocess.run([sys.executable, "-m", "granular", "run", p, "--out", out,
                        "--scheduler", cluster.scheduler_address, "--no-figures"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "backend dask" in r.stdout
    assert _samples(out) == _samples(ref)
