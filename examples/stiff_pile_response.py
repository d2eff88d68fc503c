"""The susceptibility of stiff piles: <ln D_y> of the active contact network against I and H.

:func:`granular.observables.stiff_response.stiff_pile_responses` on ``--samples``
stiff piles of ``H x H`` sites (candidate contacts V, LL, LR; radii ``(1 + dR
u)/2``; unit weights; ``I = lambda k dR / (w H), w the site weight``) at each ``I`` of ``--I``
plus the rigid limit: every active bottom contact is stretched in turn by a
unit mismatch on the active network (floor pinned, least-norm gauge for the
floppy modes).  Reported per ``(H, I)``: ``<ln D_y>`` over all responses (mean of
the per-sample means, +- s.e. over samples), the fraction of growing responses
(top-layer ``|dy| > 0.5``), ``<ln D_y>`` over the growing ones, the gauge-free
``<ln D_y>`` over the sites rigid with the floor, redundant contacts and floppy
modes per site, and the sites not rigid with the floor.  Per ``I``: the slope of
``<ln D_y>`` (all, and growing) against ``H`` (least squares over the ``H``'s).

Finite ``I > --max-I-large`` can be skipped at ``H >= 32`` and ``I > --max-I-huge`` at
``H >= 64`` (default: nothing skipped) to shorten a run.

Every sample's responses are stored per ``I`` as they finish, in
``OUT/stiff_pile_response/H<H>_s<j>_seed<seed>.json``, and reused by a rerun (an
interrupted run loses at most the ``I`` in progress).  Slopes carry a bootstrap error
over samples.  Writes ``OUT/stiff_pile_response.json`` and ``.png``
(``.quick.json`` / ``.quick.png`` with ``--quick``); in the JSON rows the rigid
limit ``I = inf`` is ``null`` (strict JSON), and the slopes are keyed ``"inf"``.

Usage::

    python examples/stiff_pile_response.py --H 8 16 32 64 128   # the docs' run
    python examples/stiff_pile_response.py --quick --out /tmp/spr
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
import types

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _figure_helpers import ensure_out, jsonable, log, meta, pyplot  # noqa: E402

from granular.observables.stiff_response import stiff_pile_responses  # noqa: E402


def _mean_se(per_sample):
    a = np.array([v for v in per_sample if math.isfinite(v)])
    if a.size == 0:
        return math.nan, math.nan
    return float(a.mean()), float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else math.nan


def _fmean(x):
    x = [v for v in x if math.isfinite(v)]
    return float(np.mean(x)) if x else math.nan


def _keep(I, H, max_I_large, max_I_huge):
    return math.isinf(I) or H < 32 or I <= (max_I_large if H < 64 else max_I_huge)


def _encode(r):
    """A StiffResponse as a JSON dict (non-finite floats as strings, so that -inf
    round-trips)."""
    d = dataclasses.asdict(r)
    return {k: (repr(float(v)) if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in d.items()}


def _decode(d):
    out = {k: (float(v) if v in ("inf", "-inf", "nan") else v) for k, v in d.items()}
    return types.SimpleNamespace(**out)


def _pack(rs):
    """The responses of one sample at one ``I`` as ``{"shared": ..., "responses": [...]}``:
    the fields equal in every response (the pile, ``I``, the active network's counts)
    stored once, the rest per response."""
    ds = [_encode(r) for r in rs]
    shared = {k: v for k, v in ds[0].items() if all(d[k] == v for d in ds)} if ds else {}
    return {"shared": shared,
            "responses": [{k: v for k, v in d.items() if k not in shared} for d in ds]}


def _unpack(entry):
    return [_decode({**entry["shared"], **d}) for d in entry["responses"]]


def sample_responses(H, Is, dR, seed, store=None):
    """Responses of one sample at each ``I`` of ``Is`` (list per ``I``), one
    :func:`stiff_pile_responses` call per ``I`` (each a cold contact solve).  With
    ``store`` (a file path) every finished ``I`` is written at once and reused on the
    next call with the same sample."""
    key = {"H": H, "dR": dR, "seed": list(seed)}
    doc = {"key": key, "I": {}}
    if store and os.path.exists(store):
        with open(store) as fh:
            doc = json.load(fh)
        if doc["key"] != key:
            raise SystemExit(f"{store} holds another sample {doc['key']}; delete it")
    out = []
    for I in Is:
        name = "inf" if math.isinf(I) else repr(float(I))
        if name not in doc["I"]:
            (rs,) = stiff_pile_responses(H, [I], polydispersity=dR, seed=list(seed))
            doc["I"][name] = _pack(rs)
            if store:
                tmp = store + ".tmp"
                with open(tmp, "w") as fh:
                    json.dump(doc, fh)
                os.replace(tmp, store)
        out.append(_unpack(doc["I"][name]))
    return out


def study(Hs, Is, samples, dR, seed, max_I_large, max_I_huge=1.0, samples_huge=None,
          store=None):
    """``samples`` per ``H < 64``; at ``H >= 64`` ``samples_huge``: one number, or one per
    ``H >= 64`` in the order of ``Hs`` (the last one repeats)."""
    rows = []
    huge = [] if samples_huge is None else np.atleast_1d(samples_huge).tolist()
    big = [H for H in Hs if H >= 64]
    for H in Hs:
        if H < 64 or not huge:
            n_samples = samples
        else:
            n_samples = int(huge[min(big.index(H), len(huge) - 1)])
        I_H = [I for I in Is if _keep(I, H, max_I_large, max_I_huge)]
        per = {I: [] for I in I_H}
        for j in range(n_samples):
            t = time.time()
            path = None if store is None else os.path.join(store, f"H{H}_s{j}_seed{seed}.json")
            res = sample_responses(H, I_H, dR, [seed, H, j], path)
            for I, rs in zip(I_H, res):
                per[I].append(rs)
            log(f"H={H} sample {j}: {time.time() - t:.1f} s")
        for I in I_H:
            runs = per[I]
            N = H * H
            allr = [r for rs in runs for r in rs]
            ps = [_fmean([r.ln_Dy for r in rs]) for rs in runs]
            psg = [_fmean([r.ln_Dy for r in rs if r.grows]) for rs in runs]
            m, e = _mean_se(ps)
            mg, eg = _mean_se(psg)
            mr, er = _mean_se([_fmean([r.ln_Dy_rigid for r in rs]) for rs in runs])
            rows.append(dict(
                H=H, I=I, samples=len(runs), responses=len(allr),
                ln_Dy=m, ln_Dy_se=e, ln_Dy_growing=mg, ln_Dy_growing_se=eg,
                ln_Dy_rigid=mr, ln_Dy_rigid_se=er,
                ln_Dy_per_sample=ps, ln_Dy_growing_per_sample=psg,
                fraction_growing=float(np.mean([bool(r.grows) for r in allr])),
                n_ties=sum(r.grows is None for r in allr),
                O_v=float(np.mean([rs[0].n_redundant / N for rs in runs])),
                floppy_per_site=float(np.mean([rs[0].n_floppy / N for rs in runs])),
                unheld_fraction=float(np.mean([rs[0].n_unheld / N for rs in runs])),
                isostatic_samples=sum(bool(rs[0].isostatic) for rs in runs),
                max_elastic_residual=max(r.elastic_residual for r in allr),
                contact_methods=sorted({rs[0].contact_method for rs in runs})))
    return rows


def slopes(rows, key, log_h=False, n_boot=1000):
    """Least-squares slope of ``key`` against ``H`` (or ``ln H``) at each ``I``, with its
    bootstrap error over samples (each replica resamples the samples of every ``H``
    with replacement; ``None`` when some ``H`` has a single sample):
    ``{I: (slope, error)}``."""
    rng = np.random.default_rng(3)
    out = {}
    for I in sorted({r["I"] for r in rows}):
        rr = [r for r in rows if r["I"] == I and math.isfinite(r[key])]
        if len(rr) < 2:
            continue
        h = np.array([r["H"] for r in rr], float)
        x = np.log(h) if log_h else h
        slope = float(np.polyfit(x, [r[key] for r in rr], 1)[0])
        per = [np.array([v for v in r[key + "_per_sample"] if math.isfinite(v)])
               if key + "_per_sample" in r else np.array([]) for r in rr]
        err = None
        if all(p.size > 1 for p in per):
            reps = [np.polyfit(x, [rng.choice(p, p.size).mean() for p in per], 1)[0]
                    for _ in range(n_boot)]
            err = float(np.std(reps, ddof=1))
        out[I] = (slope, err)
    return out


def plot(rows, path):
    plt = pyplot()
    if plt is None:
        return
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    Hs = sorted({r["H"] for r in rows})
    Is = sorted({r["I"] for r in rows})
    big = 10 * max(I for I in Is if math.isfinite(I))
    for H in Hs:
        rr = [r for r in rows if r["H"] == H]
        x = [big if math.isinf(r["I"]) else r["I"] for r in rr]
        a.errorbar(x, [r["ln_Dy"] for r in rr], [r["ln_Dy_se"] for r in rr], marker="o",
                   capsize=2, label=f"H = {H}")
    a.set_xscale("log")
    a.set_xlabel(f"I   (rigid limit plotted at {big:g})")
    a.set_ylabel("<ln D_y>")
    a.legend()
    for I in Is:
        rr = [r for r in rows if r["I"] == I]
        b.errorbar([r["H"] for r in rr], [r["ln_Dy"] for r in rr], [r["ln_Dy_se"] for r in rr],
                   marker="o", capsize=2, label=f"I = {I:g}")
    b.set_xlabel("H")
    b.set_ylabel("<ln D_y>")
    b.legend(fontsize=8)
    fig.suptitle("stiff piles: D_y of the active contact network")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--H", type=int, nargs="+", default=[8, 16, 32])
    p.add_argument("--I", type=float, nargs="+", default=[1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3, 1e4])
    p.add_argument("--samples", type=int, default=4)
    p.add_argument("--samples-huge", type=int, nargs="+", default=[2],
                   help="samples at H >= 64 (one number, or one per H >= 64)")
    p.add_argument("--dR", type=float, default=0.1)
    p.add_argument("--seed", type=int, default=17)
    p.add_argument("--max-I-large", type=float, default=math.inf,
                   help="largest finite I at H >= 32")
    p.add_argument("--max-I-huge", type=float, default=math.inf, help="largest finite I at H >= 64")
    p.add_argument("--quick", action="store_true", help="H = 4, 8; 2 samples; 3 I's")
    p.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "figures"))
    args = p.parse_args(argv)
    if args.quick:
        args.H, args.samples, args.I = [4, 8], 2, [1e-2, 1.0]
    t0 = time.time()
    Is = list(args.I) + [math.inf]
    out = ensure_out(args.out)
    name = "stiff_pile_response" + (".quick" if args.quick else "")
    rows = study(args.H, Is, args.samples, args.dR, args.seed, args.max_I_large, args.max_I_huge,
                 args.samples_huge, store=ensure_out(os.path.join(out, name)))
    s_all, s_gr = slopes(rows, "ln_Dy"), slopes(rows, "ln_Dy_growing")
    p_all, p_gr = slopes(rows, "ln_Dy", True), slopes(rows, "ln_Dy_growing", True)
    def keyed(d):
        return {("inf" if math.isinf(k) else k): {"slope": v[0], "error": v[1]}
                for k, v in d.items()}
    doc = {"meta": meta(args, t0), "rows": rows,
           "slope_ln_Dy_per_layer": keyed(s_all), "slope_ln_Dy_growing_per_layer": keyed(s_gr),
           "slope_ln_Dy_per_ln_H": keyed(p_all), "slope_ln_Dy_growing_per_ln_H": keyed(p_gr)}
    with open(os.path.join(out, name + ".json"), "w") as fh:
        json.dump(jsonable(doc), fh, indent=1)
    plot(rows, os.path.join(out, name + ".png"))
    log("| H | I | resp. | <ln D_y> | growing | <ln D_y> growing | <ln D_y> rigid-with-floor "
        "| O_v | floppy/N | not held |")
    log("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        log(f"| {r['H']} | {r['I']:g} | {r['responses']} | {r['ln_Dy']:.2f} ± {r['ln_Dy_se']:.2f} "
            f"| {r['fraction_growing']:.2f} | {r['ln_Dy_growing']:.2f} | {r['ln_Dy_rigid']:.2f} "
            f"| {r['O_v']:.3f} | {r['floppy_per_site']:.3f} | {r['unheld_fraction']:.2f} |")
    def fmt(d):
        return ", ".join(f"{k:g}: {v[0]:.3f}" + (f" ± {v[1]:.3f}" if v[1] is not None else "")
                         for k, v in d.items())
    log("slope of <ln D_y> vs H per I: " + fmt(s_all))
    log("slope, growing only: " + fmt(s_gr))
    log("slope against ln H: " + fmt(p_all))
    log("slope against ln H, growing only: " + fmt(p_gr))
    log(f"total {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
