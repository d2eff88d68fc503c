"""The sweep runner: execute a scene's :class:`~granular.study.planner.Plan`,
sample by sample, reproducibly and resumably.

* **Seeds**: sample ``s`` of point ``p`` uses
  ``numpy.random.SeedSequence([seed, p, s])`` (``seed`` the scene's base
  seed), spawned into child streams (``spawn_key``): 0 for the pile, 1 for
  the choice of perturbed bonds, 5 for the polydispersity mismatches of
  ``critical_scale`` (the third child of a second ``spawn(3)``, after the
  pile's: kept so that published numbers stay reproducible) and 3 for the
  stiff pile of ``O_v_of_I`` and ``D_y_of_I`` (the same child: both see the
  same candidate pile and radii).  A sample's
  result depends on nothing else, so it is the same whatever the number of
  workers, the backend and the order of execution.
* **Storage**: each finished sample is written at once to
  ``OUT/samples/p{p:03d}_s{s:05d}.json`` (temporary file in the same
  directory, then :func:`os.replace`, so a file on disk is always complete),
  by the worker process (local pool) or by this process as the record
  arrives (dask).  ``OUT/run.log`` gets one line per sample computed;
  ``OUT/run.json`` holds the scene text, its digest (a resume of another
  scene is refused), versions, seeds and the status (``running``,
  ``interrupted``, ``failed``, ``complete``).
* **Resume** (``resume=True``): samples already on disk are skipped, after a
  check that each file parses and carries its own seed; a file that does not
  (written by something else, or damaged) is renamed ``*.bad`` and the
  sample recomputed; leftover temporary files of a killed run are removed.
* **Results**: at the end ``OUT/results.csv`` (one row per point),
  ``OUT/results.npz`` (summed P_h and stress histograms), figures under
  ``OUT/figures/`` (:mod:`granular.study.figures`) and a summary table.
* **Parallelism**: ``workers > 1`` uses a process pool that survives killed
  workers; ``client=`` a :class:`dask.distributed.Client` (see
  :mod:`granular.study._backends`).
* **Ctrl-C**: the run stops, workers are terminated, finished samples stay,
  ``run.json`` says ``interrupted``; :class:`KeyboardInterrupt` propagates.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granular.exceptions import SceneError
from granular.model.point_loads import floor_reactions, overload_forces
from granular.observables import (
    DisplacementHistogramEnsemble,
    response_identities,
    stress_distribution,
)
from granular.observables.pantograph import amplifying_motifs
from granular.observables.stiff_limit import overconstraint_sweep
from granular.observables.stiff_response import stiff_pile_responses
from rigidity import decompose, solve_elastic, stiffness_scaling

from . import _backends
from .planner import check_plan_memory, plan
from .results import legend, log_edges, summarise, table, write_results
from .samples import sample_path, sample_pile, sample_seed

__all__ = ["RunResult", "run_scene", "compute_sample", "sample_seed", "sample_path",
           "sample_pile", "write_sample"]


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
    figures : tuple of str
        PNG files written (empty when skipped).
    n_bad : int
        Files on disk that failed the resume check (renamed ``*.bad``, recomputed).
    pool_restarts : int
        Times the local pool was restarted after a worker died.
    """

    out: Path
    n_computed: int
    n_skipped: int
    rows: tuple
    figures: tuple = ()
    n_bad: int = 0
    pool_restarts: int = 0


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


def _mismatch(scene, pile, ss):
    """Bond mismatches ``eps_b = dR_i + dR_j`` of radius deviations uniform in
    ``[-p/2, p/2]``, ``p`` the polydispersity (pile sites; the floor has
    none), from child 5 of ``ss``
    (:func:`sample_pile` has spawned children 0-2 before; see the module
    docstring)."""
    N = pile.H * pile.width
    dr = np.zeros(pile.n_sites)
    dr[:N] = np.random.default_rng(ss.spawn(3)[2]).uniform(
        -scene.polydispersity / 2, scene.polydispersity / 2, N)
    b = pile.bonds()
    return dr[b[:, 0]] + dr[b[:, 1]]


def _stiff(scene, pp, ss):
    """``O_v_of_I`` of one sample: :func:`granular.observables.stiff_limit.overconstraint_sweep`
    at every ``I`` of the scene, seeded by the sample's fourth child stream
    (``spawn_key + (3,)``, whatever else was spawned)."""
    res = overconstraint_sweep(pp.H, list(scene.I), pp.width, scene.dR,
                               np.random.default_rng(_stiff_child(ss)))
    return {k: [getattr(r, k) for r in res]
            for k in ("I", "scale", "n_active", "n_redundant", "n_floppy", "O_v", "excess",
                      "relative_residual", "method")} | {"n_sites": res[0].n_sites,
                                                          "n_candidates": res[0].n_candidates,
                                                          "dR": scene.dR}


def _stiff_child(ss):
    """Child 3 of the sample's seed (``spawn_key + (3,)``): the stiff pile."""
    return np.random.SeedSequence(ss.entropy, spawn_key=tuple(ss.spawn_key) + (3,))


def _stiff_response(scene, pp, ss):
    """``D_y_of_I`` of one sample: :func:`granular.observables.stiff_response.stiff_pile_responses`
    at every ``I`` of the scene, every active bottom contact stretched by 1,
    on the candidate pile of child 3 (the pile and radii of ``O_v_of_I``)."""
    res = stiff_pile_responses(pp.H, list(scene.I), pp.width, scene.dR, _stiff_child(ss),
                               bonds="all")
    per_I = {k: [[getattr(r, k) for r in rs] for rs in res]
             for k in ("bond", "ln_Dy", "ln_Dy_rigid", "max_dy_top", "grows")}
    first = [rs[0] for rs in res]      # every I has an active bottom contact (the floor holds)
    return per_I | {k: [getattr(r, k) for r in first]
                    for k in ("n_active", "n_redundant", "n_floppy", "n_unheld",
                              "contact_method")} | {
        "I": list(scene.I), "dR": scene.dR, "n_sites": first[0].n_sites,
        "max_contact_residual": max(r.contact_residual for rs in res for r in rs),
        "max_elastic_residual": max(r.elastic_residual for rs in res for r in rs)}


def compute_sample(scene, point_plan, sample) -> dict:
    """Run the steps of ``point_plan`` for one sample; returns its record
    (JSON-ready; nothing depends on time or on the worker).

    Keys beyond the bond responses (``log_Dy``, ``log_D``, ``grows``, ``P_h``,
    ``stress``, ``identity``, ``decomposition``):

    ``critical`` (``critical_scale``)
        ``critical_scale`` lambda* and ``critical_bond`` of
        :func:`rigidity.stiffness_scaling` (mismatches ``eps_b = dR_i + dR_j``,
        gravity loads; ``inf`` if no bond turns tensile), ``isostaticity`` I,
        ``n_tensile_limit`` (bonds tensile as lambda -> inf),
        ``self_stress_residual``.  Float64, direct sparse solves.
    ``overload`` (``overload_response``)
        ``site``, ``force``; ``n_loaded_bonds`` (``|df| > 1e-12 max|df|``),
        ``max_force`` (``max|df| / force``), ``floor_total`` (= 1 up to
        rounding), ``floor_participation`` ``(sum|r|)^2 / sum r^2`` of the
        floor reactions ``r`` (how many floor sites carry it), ``floor_pull``
        (the floor's pulling reactions over ``force``: isostatic piles
        spread a point load with both signs), ``n_opened`` (contacts
        compressive under gravity and tensile with the overload), ``log_Dy``
        and ``log_D`` of the elastic displacements (stiffness ``stiffness``),
        ``relative_residual`` of that solve and ``force_check``
        (``max|f_elastic - df| / max|df|``: the elastic solve against the
        exact top-down forces on isostatic points; NaN on overconstrained
        ones, where that solve is the only one).
    ``stiff`` (``O_v_of_I``)
        Lists over the scene's ``I`` (same order) of the
        :class:`~granular.observables.stiff_limit.StiffPileResult` fields ``I``, ``scale``
        (lambda), ``n_active``, ``n_redundant``, ``n_floppy``, ``O_v``,
        ``excess``, ``relative_residual``, ``method``; and ``n_sites``,
        ``n_candidates``, ``dR`` (the polydispersity).  One candidate
        pile per sample (all ``I`` on the same radii), exact counts.
    ``stiff_response`` (``D_y_of_I``)
        Lists over the scene's ``I`` of lists over the stretched contacts
        (every active bottom contact, in index order) of the
        :class:`~granular.observables.stiff_response.StiffResponse` fields
        ``bond``, ``ln_Dy`` (least-norm gauge), ``ln_Dy_rigid`` (the sites
        rigid with the floor), ``max_dy_top``, ``grows``; per ``I``
        ``n_active``, ``n_redundant``, ``n_floppy``, ``n_unheld``,
        ``contact_method``; ``I``, ``dR``, ``n_sites``, and the largest
        relative residuals of the contact and the elastic solves.
    ``identity`` (``response_identity``)
        ``precision`` (the scene's resolved ``identity_precision``),
        ``relative_error``, ``log_cancellation`` and ``holds`` per bond.
    ``pantograph`` (``pantograph_density``)
        ``density`` (motifs per layer) and ``count`` of
        :func:`granular.observables.pantograph.amplifying_motifs`.

    Examples
    --------
    >>> from granular.study.scenes import parse_scene
    >>> from granular.study.planner import plan
    >>> s = parse_scene('[model]\\nH = 6\\n[observables]\\ncompute = ["D_y"]')
    >>> rec = compute_sample(s, plan(s).points[0], 0)
    >>> len(rec["log_Dy"]), rec["seed"]
    (12, [0, 0, 0])
    """
    pp, steps = point_plan, set(point_plan.steps)
    rec = {"point": pp.index, "sample": sample, "H": pp.H, "width": pp.width,
           "overconstraint": pp.overconstraint}
    if "build_pile" in steps:
        pile, ss, bonds = sample_pile(scene, pp, sample)
        rec.update(n_bonds=pile.n_bonds, n_tensile=pile.n_tensile)
        if scene.perturbation == "bond_stretch":
            rec["bonds"] = bonds
    else:
        ss = sample_seed(scene, pp.index, sample)
    rec["seed"] = [int(x) for x in ss.entropy]
    if "stiff_pile" in steps:
        rec["stiff"] = _stiff(scene, pp, ss)
    if "stiff_response" in steps:
        rec["stiff_response"] = _stiff_response(scene, pp, ss)
    dec = None
    if "decompose" in steps:
        dec = (pile.local_solver().decomposition if "local_solver" in steps
               else decompose(pile.network()))
        if "decomposition_summary" in steps:
            rec["decomposition"] = {
                "n_redundant": dec.n_redundant, "dof": dec.dof, "n_floppy": dec.n_floppy,
                "n_clusters": dec.n_clusters, "n_regions": dec.n_regions,
                "overconstrained_bonds": int(dec.overconstrained.sum()),
                "is_isostatic": dec.is_isostatic}
    if "stiffness_scaling" in steps:
        sc = stiffness_scaling(pile.network(), scene.stiffness, _mismatch(scene, pile, ss),
                               loads=pile.loads(), decomposition=dec)
        rec["critical"] = {"critical_scale": sc.critical_scale,
                           "critical_bond": sc.critical_bond,
                           "isostaticity": sc.isostaticity,
                           "n_tensile_limit": int(sc.tensile_limit.sum()),
                           "self_stress_residual": sc.self_stress_residual}
    if "overload_forces" in steps:
        site = scene.overload_site_of(pp.H)
        F = np.zeros((pile.n_sites, 2))
        F[site, 1] = -scene.overload
        sol = solve_elastic(pile.network(), scene.stiffness, loads=F)
        if pp.overconstraint > 0:        # the elastic solve is the overload's forces
            df = np.asarray(sol.forces)
            floor = floor_reactions(pile, df)
        else:                            # exact top-down propagation
            df, floor = overload_forces(pile, site, scene.overload)
        u = np.asarray(sol.displacements)
        f0 = np.asarray(pile.forces)     # gravity forces (an elastic solve if O_v > 0)
        scale = float(np.abs(df).max())
        with np.errstate(divide="ignore"):
            rec["overload"] = {
                "site": site, "force": scene.overload,
                "n_loaded_bonds": int((np.abs(df) > 1e-12 * scale).sum()),
                "max_force": scale / scene.overload,
                "floor_total": float(floor.sum()),
                "floor_participation": float(np.abs(floor).sum() ** 2 / (floor ** 2).sum()),
                "floor_pull": float(-floor[floor < 0].sum() / scene.overload),
                "n_opened": int(((f0 >= 0) & (f0 + df < 0)).sum()),
                "log_Dy": float(np.log(np.sum(u[:, 1] ** 2))),
                "log_D": float(np.log(np.sum(u ** 2))),
                "relative_residual": sol.relative_residual,
                "force_check": (float(np.abs(np.asarray(sol.forces) - df).max() / scale)
                                if pp.overconstraint == 0 else float("nan"))}
    streaming = "response_streaming" in steps
    if streaming or "response_field" in steps:
        ens, hist = None, {}
        if "P_h_histogram" in steps:
            ens = DisplacementHistogramEnsemble(np.asarray(scene.heights, dtype=np.int64),
                                                log_edges(*scene.log_bins))
            if streaming:            # binned inside the propagation (the bottom bonds:
                hist = {"heights": ens.heights, "bins": ens.edges}   # base layer 0)
        logs, logd, grows = [], [], []
        for b in bonds.tolist():
            r = pile.response(b, precision=scene.precision, streaming=streaming,
                              method=scene.method, **hist)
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
        ids = response_identities(pile, bonds, precision=scene.identity_precision)
        rec["identity"] = {"precision": scene.identity_precision,
                           "relative_error": [i.relative_error for i in ids],
                           "log_cancellation": [i.log_cancellation for i in ids],
                           "holds": [i.holds for i in ids]}
    if "pantograph_motifs" in steps:
        m = amplifying_motifs(pile)
        rec["pantograph"] = {"density": m.density, "count": int(m.per_layer.sum())}
    return _clean(rec)


def write_sample(out, point, sample, rec):
    """Write one sample record atomically (temporary file, then rename)."""
    _backends.write_atomic(sample_path(out, point, sample), json.dumps(rec, sort_keys=True))


def _task(scene, point_plan, sample, out):
    write_sample(out, point_plan.index, sample, compute_sample(scene, point_plan, sample))
    return point_plan.index, sample


def run_scene(scene, out, *, workers=1, resume=False, on_sample=None, quiet=False,
              client=None, figures=True, memory_limit=None):
    """Run every sample of ``scene`` into directory ``out``.

    Parameters
    ----------
    scene : Scene
    out : path
    workers : int, default 1
        ``1``: in this process; more: a process pool of that size (restarted,
        up to 3 times, when a worker process dies).
    resume : bool, default False
        Skip the samples already on disk (after checking each file).  Without
        it, a directory that already holds samples is refused.
    on_sample : callable, optional
        Called as ``on_sample(point, sample)`` after each sample is written
        (an exception from it stops the run; finished samples stay on disk).
    quiet : bool, default False
        No progress bar and no summary table.
    client : dask.distributed.Client, optional
        Run the samples as futures on this client's cluster (``workers`` is
        then ignored); records are written here as they arrive.
    figures : bool, default True
        Draw the scene's figures (:mod:`granular.study.figures`) into
        ``out/figures`` when matplotlib is installed (else a message).
    memory_limit : int, float or str, optional
        Bytes (or ``"64GiB"``, ``"none"``) one sample may need; default
        :func:`rigidity.memory.memory_limit`.  Checked for every point before
        anything is computed or written.

    Returns
    -------
    RunResult

    Raises
    ------
    SceneError
        Bad ``workers``/``client``, ``out`` holding another scene's run, or
        samples on disk without ``resume``.
    SweepError
        The local pool kept losing its workers.
    MemoryLimitError
        A point's estimated memory (:attr:`PointPlan.memory`) exceeds the limit.

    Examples
    --------
    >>> import tempfile
    >>> from granular.study.scenes import parse_scene
    >>> s = parse_scene('[model]\\nH = 4\\n[observables]\\ncompute = ["D_y"]\\n'
    ...                 '[sweep]\\nsamples = 2')
    >>> r = run_scene(s, tempfile.mkdtemp(), quiet=True)
    >>> r.n_computed, r.rows[0]["samples"]
    (2, 2)
    """
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise SceneError(f"workers must be an integer >= 1; got {workers!r}")
    if client is not None and not callable(getattr(client, "submit", None)):
        raise SceneError(f"client must be a dask.distributed.Client; got {type(client).__name__}")
    p = plan(scene)
    check_plan_memory(p, memory_limit)
    out = Path(out)
    (out / "samples").mkdir(parents=True, exist_ok=True)
    meta_path = out / "run.json"
    if meta_path.exists():
        old = json.loads(meta_path.read_text(encoding="utf-8"))
        if old.get("scene_digest") != scene.digest:
            raise SceneError(f"{out} holds a run of another scene "
                             f"({old.get('scene_source')}); use a fresh --out directory")
    todo = [(pp, s) for pp in p.points for s in range(scene.samples)]
    present = [t for t in todo if sample_path(out, t[0].index, t[1]).exists()]
    if present and not resume:
        raise SceneError(f"{out} already holds {len(present)} sample(s): pass resume=True "
                         "(--resume) to continue that run, or use a fresh directory")
    for tmp in (out / "samples").glob("*.tmp"):      # half-written files of a killed run
        tmp.unlink()
    n_bad = 0
    for pp, s in present:
        path = sample_path(out, pp.index, s)
        if not _backends.valid_sample(scene, path, pp.index, s):
            os.replace(path, path.with_suffix(".json.bad"))
            n_bad += 1
    todo = [t for t in todo if not sample_path(out, t[0].index, t[1]).exists()]
    n_skipped = scene.samples * len(p.points) - len(todo)
    backend = "dask" if client is not None else "pool" if workers > 1 else "serial"
    meta = {"scene_source": scene.source, "scene_digest": scene.digest, "scene": scene.text,
            "versions": _backends.versions(), "seed_rule": "SeedSequence([seed, point, sample])",
            "base_seed": scene.seed, "samples_per_point": scene.samples,
            "points": [{"index": pp.index, "H": pp.H, "width": pp.width,
                        "overconstraint": pp.overconstraint, "steps": list(pp.steps)}
                       for pp in p.points],
            "after": list(p.after_steps), "backend": backend,
            "workers": workers if backend == "pool" else 1, "status": "running"}
    _backends.write_atomic(meta_path, json.dumps(meta, indent=1))
    if not quiet:
        print(f"{len(todo)} sample(s) to compute, {n_skipped} on disk"
              + (f" ({n_bad} damaged file(s) renamed *.bad, recomputed)" if n_bad else "")
              + f"; backend {backend}" + (f" ({workers} workers)" if backend == "pool" else ""),
              flush=True)
    t0 = time.perf_counter()
    bar = _backends.progress(len(todo), quiet)
    n = 0
    restarts = []

    def is_done(point, sample):
        return sample_path(out, point, sample).exists()

    if client is not None:
        it = _backends.dask(compute_sample, lambda pt, sm, rec: write_sample(out, pt, sm, rec),
                            scene, todo, client)
    elif workers > 1:
        it = _backends.pool(_task, scene, todo, out, is_done, workers,
                            on_restart=restarts.append)
    else:
        it = _backends.serial(_task, scene, todo, out, is_done)
    status = "failed"
    try:
        with open(out / "run.log", "a", encoding="utf-8") as log:
            log.write(f"# run {time.strftime('%Y-%m-%dT%H:%M:%S')} backend={backend} "
                      f"to_compute={len(todo)} on_disk={n_skipped}\n")
            log.flush()
            for point, sample in it:
                n += 1
                log.write(f"computed p{point} s{sample}\n")
                log.flush()
                if bar is not None:
                    bar.update(1)
                if on_sample is not None:
                    on_sample(point, sample)
        status = "complete"
    except KeyboardInterrupt:
        status = "interrupted"
        raise
    finally:
        if hasattr(it, "close"):
            it.close()
        if bar is not None:
            bar.close()
        if status != "complete":
            meta.update(status=status, computed_this_call=n, skipped=n_skipped,
                        pool_restarts=len(restarts))
            _backends.write_atomic(meta_path, json.dumps(meta, indent=1))
    rows, arrays = [], {}
    for pp in p.points:
        recs = [json.loads(sample_path(out, pp.index, s).read_text(encoding="utf-8"))
                for s in range(scene.samples)]
        rows.append(summarise(scene, pp, recs, arrays))
    write_results(out, rows, arrays)
    figs, fig_note = (), "figures: off"
    if figures and p.after:
        from .figures import draw_figures
        figs, fig_note = draw_figures(scene, p, rows, arrays, out / "figures")
    meta.update(status="complete", computed_this_call=n, skipped=n_skipped, bad_files=n_bad,
                pool_restarts=len(restarts), figures=[str(f) for f in figs],
                seconds_this_call=round(time.perf_counter() - t0, 3))
    _backends.write_atomic(meta_path, json.dumps(meta, indent=1))
    if not quiet:
        print(table(rows))
        if legend(rows):
            print(legend(rows))
        print(f"{n} sample(s) computed, {n_skipped} found on disk; results in {out}")
        if p.after:
            print(fig_note)
    return RunResult(out, n, n_skipped, tuple(rows), tuple(str(f) for f in figs), n_bad,
                     len(restarts))
