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
    round-trips); its histogram is stored apart (:func:`_pack_histogram`)."""
    d = {f.name: getattr(r, f.name) for f in dataclasses.fields(r) if f.name != "histogram"}
    return {k: (repr(float(v)) if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in d.items()}


#: Edges in ln|dy| of the stored P_h (values outside are counted as below / above).
PH_EDGES = np.arange(-40.0, 20.0 + 0.125, 0.25)


def ph_heights(H):
    """The layers where P_h is binned: 0, H/8, 2H/8, ..., 7H/8 and the top, H - 1."""
    return sorted({0, H - 1, *(k * H // 8 for k in range(1, 8))})


def _pack_histogram(rs):
    """The P_h of all responses of one (sample, I), summed, with sparse counts."""
    hs = [r.histogram for r in rs]
    if not hs or any(h is None for h in hs):
        return None
    tot = hs[0]
    for h in hs[1:]:
        tot = tot + h

    def sparse(a):
        nz = np.flatnonzero(a)
        return [[int(i), int(a[i])] for i in nz]

    return {"heights": tot.heights.tolist(), "edges": [float(PH_EDGES[0]), float(PH_EDGES[-1]),
                                                       float(PH_EDGES[1] - PH_EDGES[0])],
            "n_responses": int(tot.n_samples),
            "positive": [sparse(row) for row in tot.positive],
            "negative": [sparse(row) for row in tot.negative],
            "zeros": tot.zeros.tolist(), "below": tot.below.tolist(),
            "above": tot.above.tolist(), "nonfinite": tot.nonfinite.tolist()}


def _dense_counts(ph, j):
    """``(zeros + below, counts per bin of |dy| (both signs), above)`` of height ``j``."""
    nb = PH_EDGES.size - 1
    c = np.zeros(nb, np.int64)
    for key in ("positive", "negative"):
        for i, n in ph[key][j]:
            c[i] += n
    return ph["zeros"][j] + sum(ph["below"][j]), c, sum(ph["above"][j]) + ph["nonfinite"][j]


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


#: Fields of a response that name the route (solver methods) or its roundoff (residuals):
#: not compared when a stored ``I`` is solved again.
_ROUTE_FIELDS = ("contact_method", "elastic_method", "contact_residual", "elastic_residual")
#: Tolerance of that comparison on the floats (``ln_Dy``, ``ln_Dy_rigid``: absolute;
#: ``max_dy_top``, ``scale``: relative).  The elastic solves are accepted at relative
#: residuals <= 1e-13 and differ between runs of other library builds by a few ulps
#: (2e-15 in ln D_y at H = 128); 1e-10 is far above that and far below any digit reported.
REPRODUCE_TOL = 1e-10


def _same_responses(a, b, tol=REPRODUCE_TOL):
    """Whether two stored entries of one (sample, I) hold the same responses: every
    discrete field equal, the floats within ``tol`` (:data:`REPRODUCE_TOL`), the
    :data:`_ROUTE_FIELDS` not compared."""
    ra, rb = _unpack(a), _unpack(b)
    if len(ra) != len(rb):
        return False
    for x, y in zip(ra, rb):
        dx, dy = vars(x), vars(y)
        if set(dx) != set(dy):
            return False
        for k, u in dx.items():
            v = dy[k]
            if k in _ROUTE_FIELDS:
                continue
            if isinstance(u, float) and isinstance(v, float):
                if not (math.isfinite(u) and math.isfinite(v)):
                    if not (u == v or (math.isnan(u) and math.isnan(v))):
                        return False
                elif not math.isclose(u, v, rel_tol=tol, abs_tol=tol if k.startswith("ln_")
                                      else 0.0):
                    return False
            elif u != v:
                return False
    return True


def _unpack(entry):
    return [_decode({**entry["shared"], **d}) for d in entry["responses"]]


def sample_responses(H, Is, dR, seed, store=None, heights=None):
    """Responses of one sample at each ``I`` of ``Is`` (list per ``I``); see
    :func:`sample_study`."""
    return sample_study(H, Is, dR, seed, store, heights)[0]


def sample_study(H, Is, dR, seed, store=None, heights=None):
    """Responses of one sample at each ``I`` of ``Is`` (list per ``I``), one
    :func:`stiff_pile_responses` call per ``I`` (each a cold contact solve), and with
    ``heights`` the summed P_h per ``I`` (:func:`_pack_histogram`; else None).  With
    ``store`` (a file path) every finished ``I`` is written at once and reused on the
    next call with the same sample.  A stored ``I`` without P_h, asked with ``heights``,
    is solved again, and its responses must equal the stored ones (else SystemExit)."""
    key = {"H": H, "dR": dR, "seed": list(seed)}
    doc = {"key": key, "I": {}}
    if store and os.path.exists(store):
        with open(store) as fh:
            doc = json.load(fh)
        if doc["key"] != key:
            raise SystemExit(f"{store} holds another sample {doc['key']}; delete it")
    want = None if heights is None else list(heights)
    out, hists = [], []
    for I in Is:
        name = "inf" if math.isinf(I) else repr(float(I))
        old = doc["I"].get(name)
        stale = old is not None and want is not None and \
            (old.get("histogram") or {}).get("heights") != want
        if old is None or stale:
            (rs,) = stiff_pile_responses(H, [I], polydispersity=dR, seed=list(seed),
                                         heights=want, bins=PH_EDGES)
            entry = _pack(rs)
            if stale and not _same_responses(old, entry):
                raise SystemExit(f"{store}, I = {name}: the responses solved again differ "
                                 "from the stored ones")
            entry["histogram"] = _pack_histogram(rs)
            doc["I"][name] = entry
            if store:
                tmp = store + ".tmp"
                with open(tmp, "w") as fh:
                    json.dump(doc, fh)
                os.replace(tmp, store)
        out.append(_unpack(doc["I"][name]))
        hists.append(doc["I"][name].get("histogram"))
    return out, hists


def ph_summary(hists, q=0.99):
    """P_h over the samples of one (H, I): per height the pooled ``q``-quantile of
    ``ln|dy|`` over all sites (zeros, i.e. ``|dy|`` inside the solve's accuracy,
    included as -inf; the upper edge of the bin where the quantile falls), its
    standard error over samples, and the fraction of zeros; ``samples`` counts the
    samples that hold P_h (a stored sample without it is left out)."""
    hists = [h for h in hists if h is not None]
    if not hists:
        return None
    heights = hists[0]["heights"]

    def quantile(lo, c, hi):
        total = lo + int(c.sum()) + hi
        k = q * total
        if lo >= k:
            return -math.inf
        cum = lo + np.cumsum(c)
        i = int(np.searchsorted(cum, k))
        return float(PH_EDGES[i + 1]) if i < c.size else math.inf

    cut, se, zero = [], [], []
    for j in range(len(heights)):
        parts = [_dense_counts(h, j) for h in hists]
        lo = sum(p[0] for p in parts)
        c = sum(p[1] for p in parts)
        hi = sum(p[2] for p in parts)
        cut.append(quantile(lo, c, hi))
        per = [quantile(*p) for p in parts]
        se.append(_mean_se(per)[1])
        zero.append(sum(h["zeros"][j] for h in hists) / (lo + int(c.sum()) + hi))
    lo, c, hi = (sum(x) for x in zip(*[_dense_counts(h, len(heights) - 1) for h in hists]))
    top = {"zeros_below": int(lo), "above": int(hi),
           "counts": [[int(i), int(c[i])] for i in np.flatnonzero(c)]}
    return {"heights": heights, "samples": len(hists), "cutoff_ln_dy": cut, "cutoff_se": se,
            "zero_fraction": zero, "quantile": q, "top_pooled": top}


def cutoff_slope(ph, H):
    """Least-squares growth per layer of the P_h cutoff over the heights ``h >= H/8``."""
    if ph is None:
        return math.nan
    h = np.array(ph["heights"], float)
    c = np.array(ph["cutoff_ln_dy"], float)
    ok = (h >= H / 8) & np.isfinite(c)
    return float(np.polyfit(h[ok], c[ok], 1)[0]) if ok.sum() >= 2 else math.nan


def study(Hs, Is, samples, dR, seed, max_I_large, max_I_huge=1.0, samples_huge=None,
          store=None, ph=True):
    """``samples`` per ``H < 64``; at ``H >= 64`` ``samples_huge``: one number, or one per
    ``H >= 64`` in the order of ``Hs`` (the last one repeats).  ``ph``: P_h at
    :func:`ph_heights` too."""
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
        per_ph = {I: [] for I in I_H}
        for j in range(n_samples):
            t = time.time()
            path = None if store is None else os.path.join(store, f"H{H}_s{j}_seed{seed}.json")
            res, hs = sample_study(H, I_H, dR, [seed, H, j], path,
                                   ph_heights(H) if ph else None)
            for I, rs, h in zip(I_H, res, hs):
                per[I].append(rs)
                per_ph[I].append(h)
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
                contact_methods=sorted({rs[0].contact_method for rs in runs}),
                P_h=ph_summary(per_ph[I])))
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
    has_ph = any(r.get("P_h") for r in rows)
    fig, axes = plt.subplots(1, 4 if has_ph else 2, figsize=(20 if has_ph else 10, 4))
    a, b = axes[:2]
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
    b.set_xscale("log", base=2)
    b.set_xlabel("H (log scale: a power of H is a straight line)")
    b.set_ylabel("<ln D_y>")
    b.legend(fontsize=8)
    if has_ph:
        c, d = axes[2:]
        Hmax = max(r["H"] for r in rows if r.get("P_h"))
        width = PH_EDGES[1] - PH_EDGES[0]
        for r in rows:
            ph = r.get("P_h")
            if r["H"] != Hmax or not ph:
                continue
            lab = f"I = {r['I']:g}"
            c.plot(ph["heights"], ph["cutoff_ln_dy"], marker="o", label=lab)
            top = ph["top_pooled"]
            n = top["zeros_below"] + top["above"] + sum(k for _, k in top["counts"])
            i = np.array([k for k, _ in top["counts"]], int)
            k = np.array([v for _, v in top["counts"]], float)
            mid = PH_EDGES[i] + width / 2
            # density per unit ln|dy| of all top-layer sites (zeros included in the norm)
            d.plot(mid / math.log(10), np.log10(k / (n * width)), marker=".", label=lab)
        c.set_xlabel(f"height h (H = {Hmax})")
        c.set_ylabel("ln cutoff of |dy| (0.99 quantile)")
        c.legend(fontsize=8)
        d.set_xlabel(f"log10 |dy|, top layer h = {Hmax - 1}")
        d.set_ylabel("log10 P per unit ln|dy|")
        d.legend(fontsize=8)
    fig.suptitle("stiff piles: D_y and P_h of the active contact network")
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
    p.add_argument("--no-ph", action="store_true",
                   help="skip P_h (stored samples without it are then reused as they are)")
    p.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "figures"))
    args = p.parse_args(argv)
    if args.quick:
        args.H, args.samples, args.I = [4, 8], 2, [1e-2, 1.0]
    t0 = time.time()
    Is = list(args.I) + [math.inf]
    out = ensure_out(args.out)
    name = "stiff_pile_response" + (".quick" if args.quick else "")
    rows = study(args.H, Is, args.samples, args.dR, args.seed, args.max_I_large, args.max_I_huge,
                 args.samples_huge, store=ensure_out(os.path.join(out, name)),
                 ph=not args.no_ph)
    s_all, s_gr = slopes(rows, "ln_Dy"), slopes(rows, "ln_Dy_growing")
    p_all, p_gr = slopes(rows, "ln_Dy", True), slopes(rows, "ln_Dy_growing", True)
    def keyed(d):
        return {("inf" if math.isinf(k) else k): {"slope": v[0], "error": v[1]}
                for k, v in d.items()}
    cut = {f"H{r['H']}": {} for r in rows}
    for r in rows:
        cut[f"H{r['H']}"]["inf" if math.isinf(r["I"]) else r["I"]] = cutoff_slope(
            r.get("P_h"), r["H"])
    doc = {"meta": meta(args, t0), "rows": rows, "cutoff_growth_per_layer": cut,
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
    if any(r.get("P_h") for r in rows):
        log("| H | I | samples | P_h cutoff ln δ_M(h) at h = 0 … H-1 | growth per layer "
            "(h >= H/8) | zero fraction at the top |")
        log("|---|---|---|---|---|---|")
        for r in rows:
            ph = r.get("P_h")
            if ph:
                log(f"| {r['H']} | {r['I']:g} | {ph['samples']} | "
                    + " ".join(f"{v:.2f}" for v in ph["cutoff_ln_dy"])
                    + f" | {cutoff_slope(ph, r['H']):.4f} | {ph['zero_fraction'][-1]:.2f} |")
    log("slope of <ln D_y> vs H per I: " + fmt(s_all))
    log("slope, growing only: " + fmt(s_gr))
    log("slope against ln H: " + fmt(p_all))
    log("slope against ln H, growing only: " + fmt(p_gr))
    log(f"total {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
