"""The ``D_y_of_I`` observable through the runner: the record is the stiff pile's own
responses (same pile and radii as ``O_v_of_I``), the summary row is the mean of the
records, ``--resume`` recomputes exactly what is missing and gives the same files, and
the dask backend gives the serial records."""

import csv
import json
import math

import numpy as np
import pytest

import granular.study.run as run_mod
from granular.exceptions import SceneError
from granular.observables.stiff_limit import overconstraint_sweep
from granular.observables.stiff_response import stiff_pile_responses
from granular.study.planner import plan
from granular.study.run import run_scene
from granular.study.scenes import parse_scene

SCENE = """title = "D_y(I)"
[model]
H = 6
[effects]
polydispersity = 0.2
[observables]
compute = ["D_y_of_I", "O_v_of_I"]
[sweep]
I = [0.01, 100.0, inf]
samples = 2
seed = 7
"""


def _samples(out):
    return {p.name: p.read_text() for p in sorted((out / "samples").glob("*.json"))}


def test_record_is_the_stiff_pile_response_on_the_O_v_of_I_pile():
    scene = parse_scene(SCENE)
    pp = plan(scene).points[0]
    rec = run_mod.compute_sample(scene, pp, 1)
    assert rec == run_mod.compute_sample(scene, pp, 1)          # reproducible
    st = rec["stiff_response"]
    ss = run_mod.sample_seed(scene, 0, 1)
    child = np.random.SeedSequence(ss.entropy, spawn_key=(3,))
    ref = stiff_pile_responses(6, [0.01, 100.0, math.inf], 6, 0.2, child)
    assert st["I"] == [0.01, 100.0, math.inf] and st["n_sites"] == 36
    for j, rs in enumerate(ref):
        assert st["bond"][j] == [r.bond for r in rs]
        assert st["ln_Dy"][j] == [r.ln_Dy for r in rs]
        assert st["grows"][j] == [r.grows for r in rs]
        assert st["n_redundant"][j] == rs[0].n_redundant
    # the same candidate pile as O_v_of_I: its counts at the same I, from its own
    # (warm-started) solves, are the same
    ov = overconstraint_sweep(6, [0.01, 100.0, math.inf], 6, 0.2,
                              np.random.default_rng(child))
    assert st["n_redundant"] == rec["stiff"]["n_redundant"] == [r.n_redundant for r in ov]
    assert st["n_active"] == rec["stiff"]["n_active"]
    assert st["max_contact_residual"] < 1e-9 and st["max_elastic_residual"] < 1e-8
    # every stretched contact is an active bottom contact (upper site in layer 0)
    assert all(0 <= b < 3 * 6 for bs in st["bond"] for b in bs)


def test_run_row_figure_and_resume(tmp_path):
    scene = parse_scene(SCENE)
    out = tmp_path / "run"
    res = run_scene(scene, out, quiet=True, figures=True)
    assert res.n_computed == 2
    recs = [json.loads((out / "samples" / f"p000_s{k:05d}.json").read_text())["stiff_response"]
            for k in range(2)]
    row = res.rows[0]
    for j, key in enumerate(("0.01", "100", "inf")):
        per_sample = [np.mean([x for x in r["ln_Dy"][j] if math.isfinite(x)]) for r in recs]
        assert row[f"ln_Dy(I={key})"] == pytest.approx(np.mean(per_sample), rel=1e-12)
        assert row[f"sem_ln_Dy(I={key})"] == pytest.approx(
            np.std(per_sample, ddof=1) / math.sqrt(2), rel=1e-9)
        decided = [g for r in recs for g in r["grows"][j] if g is not None]
        per = [np.mean([g for g in r["grows"][j] if g is not None]) for r in recs]
        assert (row[f"growing(I={key})"] == pytest.approx(np.mean(per))) if decided else \
            math.isnan(row[f"growing(I={key})"])
    with (out / "results.csv").open() as f:
        assert float(next(csv.DictReader(f))["ln_Dy(I=inf)"]) == row["ln_Dy(I=inf)"]
    with np.load(out / "results.npz") as npz:
        assert npz["p0_D_y_of_I_ln_Dy"].shape == (2, 3)
        assert npz["p0_D_y_of_I_n_redundant"].tolist() == [r["n_redundant"] for r in recs]
    if res.figures:                                    # matplotlib installed
        fig = json.loads((out / "figures" / "D_y_vs_I.json").read_text())
        assert fig["point 0"]["mean_ln_Dy"] == pytest.approx(
            [row["ln_Dy(I=0.01)"], row["ln_Dy(I=100)"], row["ln_Dy(I=inf)"]])
    before, csv_before = _samples(out), (out / "results.csv").read_text()
    # without --resume a used directory is refused; with it nothing is recomputed
    with pytest.raises(SceneError, match="resume"):
        run_scene(scene, out, quiet=True, figures=False)
    again = run_scene(scene, out, quiet=True, figures=False, resume=True)
    assert (again.n_computed, again.n_skipped) == (0, 2) and again.rows == res.rows
    # a lost sample is recomputed, identically
    (out / "samples" / "p000_s00001.json").unlink()
    again = run_scene(scene, out, quiet=True, figures=False, resume=True)
    assert (again.n_computed, again.n_skipped) == (1, 1)
    assert _samples(out) == before and (out / "results.csv").read_text() == csv_before


def test_dask_equals_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    scene = parse_scene(SCENE.replace("H = 6", "H = 4").replace("samples = 2", "samples = 3"))
    ref = run_scene(scene, tmp_path / "serial", quiet=True, figures=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        res = run_scene(scene, tmp_path / "dask", client=client, quiet=True, figures=False)
    assert res.n_computed == 3 and res.rows == ref.rows
    assert _samples(tmp_path / "dask") == _samples(tmp_path / "serial")
