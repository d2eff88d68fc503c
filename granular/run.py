"""The sweep runner: execute a scene's :class:`~granular.planner.Plan`,
sample by sample, reproducibly and resumably.

* **Seeds**: sample ``s`` of point ``p`` uses
  ``numpy.random.SeedSequence([seed, p, s])`` (``seed`` the scene's base
  seed), spawned into one stream for the pile and one for the choice of
  perturbed bonds.  A sample's result depends on nothing else, so it is the
  same whatever the number of workers and the order of execution.
* **Storage**: each finished sample is written at once, by the worker that
  computed it, to ``OUT/samples/p{p:03d}_s{s:05d}.json`` (temporary file, then
  :func:`os.replace`, so a file on disk is always complete).  ``resume=True``
  skips the samples already on disk; ``OUT/run.json`` holds the scene text,
  its digest (a resume of another scene is refused), versions and seeds.
* **Results**: at the end ``OUT/results.csv`` (one row per point),
  ``OUT/results.npz`` (summed P_h and stress histograms) and a summary table.
* **Parallelism**: ``workers > 1`` uses a
  :class:`concurrent.futures.ProcessPoolExecutor`.  dask is not supported yet.
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from rigidity import decompose

from .exceptions import SceneError
from .observables import (DisplacementHistogramEnsemble, exponential_tail_slope,
                          response_identities, stress_distribution)
from .pile import TriangularPile
from .planner import plan

__all__ = ["RunResult", "run_scene", "compute_sample", "sample_seed", "sample_path"]


@dataclass(frozen=True)
class RunResult:
    """Outcome of :func:`run_scene`.

    Attributes
    ----------
    out : pathlib.Path
    n_computed, n_skipped : int
        Samples computed by this call / found on disk (``resume``).
    rows : tuple of dict
        One summary row per point (the lines of ``results.csv``).
    """

    out: Path
    n_computed: int
    n_skipped: int
    rows: tuple


def sample_seed(scene, point, sample):
    """The :class:`numpy.random.SeedSequence` of one sample.

    Examples
    --------
    >>> from granular.scenes import parse_scene
    >>> s = parse_scene('[model]\\nH = 4\\n[observables]\\ncompute = ["D"]\\n[sweep]\\nseed = 7')
    >>> sample_seed(s, 0, 3).entropy
    [7, 0, 3]
    """
    return np.random.SeedSequence([scene.seed, point, sample])


def sample_path(out, point, sample):
    """Where sample ``sample`` of point ``point`` is stored under ``out``."""
    return Path(out) / "samples" / f"p{point:03d}_s{sample:05d}.json"


def _edges(lo, hi, width):
    n = max(1, int(round((hi - lo) / width)))
    return np.linspace(lo, lo + n * width, n + 1)


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_clean(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    return x


def compute_sample(scene, point_plan, sample) -> dict:
    """Run the steps of ``point_plan`` for one sample; returns its record
    (JSON-ready; nothing depends on time or on the worker).

    Examples
    --------
    >>> from granular.scenes import parse_scene
    >>> from granular.planner import plan
    >>> s = parse_scene('[model]\\nH = 6\\n[observables]\\ncompute = ["D_y"]')
    >>> rec = compute_sample(s, plan(s).points[0], 0)
    >>> len(rec["log_Dy"]), rec["seed"]
    (12, [0, 0, 0])
    """
    pp, steps = point_plan, set(point_plan.steps)
    ss = sample_seed(scene, pp.index, sample)
    pile_ss, bond_ss = ss.spawn(2)
    pile = TriangularPile(pp.H, scene.width, pp.overconstraint, scene.p_S, scene.weight,
                          seed=np.random.default_rng(pile_ss), stiffness=scene.stiffness)
    rec = {"point": pp.index, "sample": sample, "H": pp.H, "width": pile.width,
           "overconstraint": pp.overconstraint, "seed": [int(x) for x in ss.entropy],
           "n_bonds": pile.n_bonds, "n_tensile": pile.n_tensile}
    bonds = pile.bottom_bonds()
    if scene.bonds != "all":
        pick = np.random.default_rng(bond_ss).choice(bonds.size, scene.bonds, replace=False)
        bonds = bonds[np.sort(pick)]
    rec["bonds"] = bonds
    if "decompose" in steps:
        dec = (pile.local_solver().decomposition if "local_solver" in steps
               else decompose(pile.network()))
        if "decomposition_summary" in steps:
            rec["decomposition"] = {
                "n_redundant": dec.n_redundant, "dof": dec.dof, "n_floppy": dec.n_floppy,
                "n_clusters": dec.n_clusters, "n_regions": dec.n_regions,
                "overconstrained_bonds": int(dec.overconstrained.sum()),
                "is_isostatic": dec.is_isostatic}
    streaming = "response_streaming" in steps
    if streaming or "response_field" in steps:
        ens = None
        if "P_h_histogram" in steps:
            ens = DisplacementHistogramEnsemble(np.asarray(scene.heights, dtype=np.int64),
                                                _edges(*scene.log_bins))
        logs, logd, grows = [], [], []
        for b in bonds.tolist():
            r = pile.response(b, precision=scene.precision, streaming=streaming,
                              method=scene.method)
            logs.append(r.log_Dy)
            logd.append(r.log_D)
            grows.append(r.grows)
            if ens is not None:
                ens.add(r)
        rec.update(log_Dy=logs, log_D=logd, grows=grows)
        if ens is not None:
            h = ens.histogram
            rec["P_h"] = {"positive": h.positive, "negative": h.negative, "zeros": h.zeros,
                          "below": h.below, "above": h.above, "nonfinite": h.nonfinite}
    if "stress_histogram" in steps:
        lo, hi, n = scene.stress_bins
        sd = stress_distribution(pile, bins=np.linspace(lo, hi, n + 1))
        rec["stress"] = {"counts": sd.counts, "below": sd.below, "above": sd.above,
                         "n_bonds": sd.n_bonds}
    if "response_identity" in steps:
        prec = "exact" if scene.precision == "exact" else "float"
        ids = response_identities(pile, bonds, precision=prec)
        rec["identity"] = {"relative_error": [i.relative_error for i in ids],
                           "log_cancellation": [i.log_cancellation for i in ids],
                           "holds": [i.holds for i in ids]}
    return _clean(rec)


def _write_atomic(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _task(scene, point_plan, sample, out):
    rec = compute_sample(scene, point_plan, sample)
    _write_atomic(sample_path(out, point_plan.index, sample), json.dumps(rec, sort_keys=True))
    return point_plan.index, sample


def _versions():
    import numba
    import scipy
    try:
        from importlib.metadata import version
        pkg = version("isostatic")
    except Exception:  # pragma: no cover - not installed
        pkg = "unknown"
    return {"isostatic": pkg, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__}


def _finite_mean(a):
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return (float(a.mean()) if a.size else math.nan,
            float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else math.nan)


def _summarise(scene, pp, recs, arrays):
    row = {"point": pp.index, "H": pp.H, "width": pp.width,
           "overconstraint": pp.overconstraint, "samples": len(recs)}
    obs = scene.observables
    if "log_Dy" in recs[0]:
        logs = np.concatenate([np.asarray(r["log_Dy"], float) for r in recs])
        grows = np.concatenate([np.asarray(r["grows"], bool) for r in recs])
        if "D_y" in obs:
            row["mean_log_Dy"], row["sem_log_Dy"] = _finite_mean(logs)
            row["n_zero_Dy"] = int(np.isneginf(logs).sum())
        if "D" in obs:
            row["mean_log_D"], row["sem_log_D"] = _finite_mean(
                np.concatenate([np.asarray(r["log_D"], float) for r in recs]))
        if "growth_statistics" in obs:
            row["fraction_growing"] = float(grows.mean()) if grows.size else math.nan
            row["mean_log_Dy_growing"] = _finite_mean(logs[grows])[0]
    if "P_h" in obs:
        for k in ("positive", "negative", "zeros", "below", "above", "nonfinite"):
            arrays[f"p{pp.index}_P_h_{k}"] = sum(np.asarray(r["P_h"][k]) for r in recs)
        arrays[f"p{pp.index}_P_h_edges"] = _edges(*scene.log_bins)
        arrays[f"p{pp.index}_P_h_heights"] = np.asarray(scene.heights)
        row["P_h_sites"] = int(arrays[f"p{pp.index}_P_h_zeros"].sum()
                               + arrays[f"p{pp.index}_P_h_positive"].sum()
                               + arrays[f"p{pp.index}_P_h_negative"].sum())
    if "stress_distribution" in obs:
        lo, hi, n = scene.stress_bins
        counts = sum(np.asarray(r["stress"]["counts"]) for r in recs)
        edges = np.linspace(lo, hi, n + 1)
        arrays[f"p{pp.index}_stress_counts"] = counts
        arrays[f"p{pp.index}_stress_edges"] = edges
        row["stress_bonds"] = int(sum(np.sum(r["stress"]["n_bonds"]) for r in recs))
        row["stress_tail_slope"] = exponential_tail_slope(
            SimpleNamespace(counts=counts, edges=edges))
    if "response_identity" in obs:
        rel = np.concatenate([np.asarray(r["identity"]["relative_error"], float) for r in recs])
        row["identity_max_rel_error"] = float(rel.max()) if rel.size else math.nan
        h = [x for r in recs for x in r["identity"]["holds"] if x is not None]
        row["identity_fraction_exact"] = float(np.mean(h)) if h else math.nan
    if "decomposition_summary" in obs:
        for k in ("n_redundant", "n_regions", "n_clusters", "overconstrained_bonds"):
            row[f"mean_{k}"] = float(np.mean([r["decomposition"][k] for r in recs]))
        row["fraction_isostatic"] = float(np.mean([r["decomposition"]["is_isostatic"]
                                                   for r in recs]))
    return row


def _table(rows):
    keys = list(dict.fromkeys(k for r in rows for k in r))
    fmt = [[f"{r.get(k, ''):.6g}" if isinstance(r.get(k), float) else str(r.get(k, ''))
            for k in keys] for r in rows]
    w = [max(len(k), *(len(f[i]) for f in fmt)) for i, k in enumerate(keys)]
    lines = ["  ".join(k.rjust(w[i]) for i, k in enumerate(keys))]
    lines += ["  ".join(c.rjust(w[i]) for i, c in enumerate(f)) for f in fmt]
    return "\n".join(lines)


def _progress(total):
    if sys.stdout.isatty():
        try:
            from tqdm import tqdm
            return tqdm(total=total, unit="sample")
        except ImportError:
            pass
    return None


def run_scene(scene, out, *, workers=1, resume=False, on_sample=None, quiet=False):
    """Run every sample of ``scene`` into directory ``out``.

    Parameters
    ----------
    scene : Scene
    out : path
    workers : int, default 1
        ``1``: in this process; more: a process pool of that size.
    resume : bool, default False
        Skip samples already on disk.  Without it, a directory that already
        holds samples is refused (nothing is overwritten).
    on_sample : callable, optional
        Called as ``on_sample(point, sample)`` after each sample is written
        (an exception from it stops the run; finished samples stay on disk).
    quiet : bool, default False
        Do not print the summary table.

    Returns
    -------
    RunResult
    """
    if not isinstance(workers, int) or workers < 1:
        raise SceneError(f"workers must be an integer >= 1; got {workers!r}")
    p = plan(scene)
    out = Path(out)
    (out / "samples").mkdir(parents=True, exist_ok=True)
    meta_path = out / "run.json"
    if meta_path.exists():
        old = json.loads(meta_path.read_text(encoding="utf-8"))
        if old.get("scene_digest") != scene.digest:
            raise SceneError(f"{out} holds a run of another scene "
                             f"({old.get('scene_source')}); use a fresh --out directory")
    todo = [(pp, s) for pp in p.points for s in range(scene.samples)]
    done = [t for t in todo if sample_path(out, t[0].index, t[1]).exists()]
    if done and not resume:
        raise SceneError(f"{out} already holds {len(done)} sample(s): pass resume=True "
                         "(--resume) to continue that run, or use a fresh directory")
    todo = [t for t in todo if not sample_path(out, t[0].index, t[1]).exists()]
    meta = {"scene_source": scene.source, "scene_digest": scene.digest, "scene": scene.text,
            "versions": _versions(), "seed_rule": "SeedSequence([seed, point, sample])",
            "base_seed": scene.seed, "samples_per_point": scene.samples,
            "points": [{"index": pp.index, "H": pp.H, "width": pp.width,
                        "overconstraint": pp.overconstraint, "steps": list(pp.steps)}
                       for pp in p.points],
            "workers": workers, "status": "running"}
    _write_atomic(meta_path, json.dumps(meta, indent=1))
    t0 = time.perf_counter()
    bar = None if quiet else _progress(len(todo))
    n = 0

    def finished(point, sample):
        nonlocal n
        n += 1
        if bar is not None:
            bar.update(1)
        if on_sample is not None:
            on_sample(point, sample)

    try:
        if workers == 1:
            for pp, s in todo:
                finished(*_task(scene, pp, s, out))
        else:
            with ProcessPoolExecutor(max_workers=workers) as ex:
                futs = [ex.submit(_task, scene, pp, s, str(out)) for pp, s in todo]
                try:
                    for f in as_completed(futs):
                        finished(*f.result())
                except BaseException:
                    for f in futs:
                        f.cancel()
                    raise
    finally:
        if bar is not None:
            bar.close()
    rows, arrays = [], {}
    for pp in p.points:
        recs = [json.loads(sample_path(out, pp.index, s).read_text(encoding="utf-8"))
                for s in range(scene.samples)]
        rows.append(_summarise(scene, pp, recs, arrays))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    tmp = out / "results.csv.tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()}
                    for r in rows)
    os.replace(tmp, out / "results.csv")
    if arrays:
        tmp = out / "results.tmp.npz"
        np.savez(tmp, **arrays)
        os.replace(tmp, out / "results.npz")
    meta.update(status="complete", computed_this_call=n, skipped=len(done),
                seconds_this_call=round(time.perf_counter() - t0, 3))
    _write_atomic(meta_path, json.dumps(meta, indent=1))
    if not quiet:
        print(_table(rows))
        print(f"{n} sample(s) computed, {len(done)} found on disk; results in {out}")
    return RunResult(out, n, len(done), tuple(rows))
