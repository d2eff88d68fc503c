"""Fig. 2a of Moukarzel (Phys. Rev. Lett. 81, 1634 (1998)): the susceptibility D_y vs H.

``D_y = sum_i dy_i^2`` over the ``H x W`` sites (``W = H``, the paper's
``H x H`` packing) of the response to one bottom bond stretched by 1, on
triangular piles with a density ``O_v`` of overconstraints
(:class:`granular.TriangularPile`, conventions of
``shared/reference/pile-model.md``).

* **Samples**: at each ``(O_v, H)``, ``--piles`` independent piles and on each
  a random subset of ``--bonds`` of its bottom bonds (bonds whose upper site
  is in layer 0), drawn without replacement (all of them if fewer).
  Isostatic piles (``O_v = 0``): the O(N) propagation in float64 with a
  power-of-two scale per layer (streaming; exact rescaling).  ``O_v > 0``:
  the elastic response (unit stiffness) from the local solver
  (:mod:`granular.model.elastic_response`; its residual is checked on every bond).
* **Averages**: on the perfect lattice about half of the responses die out
  (pile-model.md), so three averages are reported and none drops a
  sample: ``<ln D_y>`` over all samples (the figure; responses with
  ``D_y = 0`` exactly -- a stretched inclined bond of an R/L site whose
  vertical bond keeps it at its height, and nothing above moves vertically --
  have ``ln D_y = -inf``; the elastic solves (``O_v > 0``) leave roundoff
  ``|dy| ~ 1e-15`` (``ln D_y ~ -70``) where the response is 0, so ``ln D_y <
  --zero-floor`` (-40) counts as zero too; zeros are counted in ``n_zero``
  and left out of the means of ``ln D_y``, not of the fraction growing;
  nothing lies between -40 and -3 in the default run), the fraction growing
  (``Response.grows``), ``<ln D_y>`` over the growing ones, and
  ``ln <D_y>``.  Error bars: bootstrap over piles (``--boot`` replicas; bonds
  of one pile are correlated).
* **Fit**: ``O_v = 0``: OLS slope of each average vs ``H`` for
  ``H >= --fit-min``; error = std of the slopes refitted on the bootstrap
  replicas (regression error also stored).  ``O_v > 0``: the same slope over
  ``H >= --fit-min-ov`` (saturation: consistent with 0).

Writes ``fig2a_Dy_vs_H.png`` and ``fig2a_Dy_vs_H.json`` (every per-sample
``ln D_y``, seeds, versions, command) in ``--out``.  Run from the repository
root::

    nice python examples/fig2a_Dy_vs_H.py    # 29 min wall on 2 heavily shared cores
    python examples/fig2a_Dy_vs_H.py --quick --out /tmp/f2a
    python examples/fig2a_Dy_vs_H.py --reanalyse examples/figures/fig2a_Dy_vs_H.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _figure_helpers as pa  # noqa: E402


def sample(args):
    """Every response: per O_v a list of rows (one per H) of per-pile samples."""
    raw = []
    for ov in args.ov:
        Hs = args.H0 if ov == 0 else args.Hov
        piles = args.piles0 if ov == 0 else args.piles_ov
        nb = args.bonds0 if ov == 0 else args.bonds_ov
        rows = []
        for H in Hs:
            t = time.time()
            pp = pa.study_piles("fig2a", H, piles, args.seed, nb, overconstraint=ov)
            rows.append({"H": H, "n_piles": piles,
                         "samples": [{"bonds": p[2], "log_Dy": p[0], "grows": p[1]}
                                     for p in pp],
                         "seconds": round(time.time() - t, 2)})
            pa.log(f"O_v={ov:<5} H={H:<5} {sum(p[0].size for p in pp)} responses "
                   f"({time.time() - t:.1f} s)")
        raw.append({"O_v": ov, "rows": rows})
    return raw


def _logs(smp):
    return np.array([-np.inf if x is None else x for x in smp["log_Dy"]], dtype=float)


def analyse(raw, args):
    """Statistics per (O_v, H) and the slope fits, from the samples."""
    brng = np.random.default_rng([args.seed, 99])
    series = []
    for s in raw:
        ov, rows = s["O_v"], []
        for r in s["rows"]:
            pp = [(_logs(m), np.asarray(m["grows"], dtype=bool)) for m in r["samples"]]
            vals, errs, reps = pa.per_height_statistics(pp, args.boot, brng, args.zero_floor)
            logs = np.concatenate([p[0] for p in pp])
            rows.append({**r, "n_samples": int(logs.size), "values": vals, "errors": errs,
                         "_reps": reps, "n_exact_zero": int(np.isneginf(logs).sum()),
                         "n_zero": int((np.isneginf(logs) | (logs < args.zero_floor)).sum()),
                         "n_nonfinite": int((np.isnan(logs) | np.isposinf(logs)).sum())})
            pa.log(f"O_v={ov:<5} H={r['H']:<5} n={logs.size:<4} <lnDy>={vals['mean_all']:9.3f} "
                   f"± {errs['mean_all']:.3f}  growing {vals['fraction_growing']:.3f}  "
                   f"<lnDy>_grow={vals['mean_growing']:9.3f}  zero: {rows[-1]['n_zero']} "
                   f"(exact {rows[-1]['n_exact_zero']})")
        fmin = args.fit_min if ov == 0 else args.fit_min_ov
        fits = {}
        sel = [r for r in rows if r["H"] >= fmin]
        for k in ("mean_all", "mean_growing", "log_mean"):
            if len(sel) >= 2:
                x = [r["H"] for r in sel]
                fits[k] = pa.fit_slope(x, [r["values"][k] for r in sel],
                                       np.column_stack([r["_reps"][k] for r in sel]))
        for r in rows:
            del r["_reps"]
        series.append({"O_v": ov, "rows": rows, "fit_min": fmin, "fits": fits})
    return series


def run(args):
    t0 = time.time()
    extra = {}
    if args.reanalyse:
        with open(args.reanalyse) as fh:
            old = json.load(fh)
        raw = [{"O_v": s["O_v"], "rows": [{k: r[k] for k in ("H", "n_piles", "samples",
                                                              "seconds")} for r in s["rows"]]}
               for s in old["series"]]
        for k in ("ov", "H0", "Hov", "piles0", "bonds0", "piles_ov", "bonds_ov", "seed"):
            setattr(args, k, old["args"][k])
        extra = {"sampled_by": old.get("sampled_by", old["command"]),
                 "sampling_runtime_s": old.get("sampling_runtime_s", old["runtime_s"])}
    else:
        raw = sample(args)
    series = analyse(raw, args)
    return {"figure": "Fig. 2a", "series": series, "zero_floor": args.zero_floor,
            "bond_choice": ("per pile a random subset (without replacement) of --bonds "
                            "bottom bonds; errors: bootstrap over piles"),
            **pa.meta(args, t0), **extra}


MARKERS = {0.0: ("o", "none"), 0.01: ("s", None), 0.02: ("D", None), 0.05: ("^", None),
           1.0: ("o", None)}


def _series_panel(ax, res, h_max=None):
    """<ln D_y> (all samples) vs linear H for every O_v, rows with H <= h_max."""
    for s in res["series"]:
        rows = [r for r in s["rows"] if h_max is None or r["H"] <= h_max]
        if not rows:
            continue
        H = np.array([r["H"] for r in rows])
        y = np.array([r["values"]["mean_all"] for r in rows])
        e = np.array([r["errors"]["mean_all"] for r in rows])
        m, fc = MARKERS.get(s["O_v"], ("x", None))
        kw = {"mfc": fc} if fc else {}
        ax.errorbar(H, y, e, marker=m, ls="-", lw=0.8, ms=4, capsize=2,
                    label=f"$O_v$ = {s['O_v']:g}", **kw)
    ax.set_xlabel("H (layers; W = H)")
    ax.set_ylabel(r"$\langle \ln D_y \rangle$,  $D_y = \sum_i \delta y_i^2$")


def plot(res, png):
    """Three panels, all against linear H: (a) <ln D_y> of every O_v over the
    whole range (ln D_y linear in H = the exponential growth of the paper's
    D_y), (b) the same for H <= the largest O_v > 0 height (the saturation at
    O_v > 0 next to the start of the O_v = 0 growth), (c) O_v = 0: the three
    averages and their fitted slopes.  Nothing is clipped."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, z, b) = plt.subplots(1, 3, figsize=(14, 4.4))
    _series_panel(a, res)
    a.set_title(r"(a) Fig. 2a: $\langle\ln D_y\rangle$ vs H (all samples)", fontsize=10)
    a.legend(fontsize=8)
    hov = [r["H"] for s in res["series"] if s["O_v"] > 0 for r in s["rows"]]
    if hov:
        _series_panel(z, res, max(hov))
        z.set_title(f"(b) zoom: H <= {max(hov)}", fontsize=10)
        z.legend(fontsize=8)
    else:
        z.set_visible(False)
    for s in res["series"]:
        if s["O_v"] != 0:
            continue
        H = np.array([r["H"] for r in s["rows"]])
        for k, lab, c in (("mean_all", r"$\langle\ln D_y\rangle$ all", "C0"),
                          ("mean_growing", r"$\langle\ln D_y\rangle$ growing", "C3"),
                          ("log_mean", r"$\ln\langle D_y\rangle$", "C2")):
            yy = np.array([r["values"][k] for r in s["rows"]])
            ee = np.array([r["errors"][k] for r in s["rows"]])
            b.errorbar(H, yy, ee, marker="o", ms=3, ls="none", color=c, capsize=2, label=lab)
            f = s["fits"].get(k)
            if f and math.isfinite(f["slope"]):
                xx = np.array([f["x_min"], f["x_max"]])
                b.plot(xx, f["slope"] * xx + f["intercept"], color=c, lw=0.8,
                       label=f"fit: slope {f['slope']:.4f} ± {f.get('slope_err', math.nan):.4f}")
    b.set_xlabel("H (layers; W = H)")
    b.set_ylabel(r"$\ln D_y$ (three averages)")
    b.set_title(r"(c) $O_v = 0$: averages and OLS fits", fontsize=10)
    b.legend(fontsize=7)
    fig.text(0.5, 0.005, "ln of the paper's D_y (one bottom bond stretched by 1); "
             "error bars: bootstrap over piles; a straight line in H is D_y ~ e^{cH}",
             ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(png, dpi=90)
    plt.close(fig)


def summary(res):
    for s in res["series"]:
        for k, f in s["fits"].items():
            pa.log(f"O_v={s['O_v']}: slope of {k} per layer (H >= {s['fit_min']}) = "
                   f"{pa.fmt_pm(f['slope'], f.get('slope_err', math.nan), 5)}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ov", type=float, nargs="+", default=[0.0, 0.01, 0.02, 0.05, 1.0])
    ap.add_argument("--H0", type=int, nargs="+",
                    default=[16, 32, 64, 128, 256, 512, 1000, 1500, 2000],
                    help="heights at O_v = 0")
    ap.add_argument("--Hov", type=int, nargs="+", default=[8, 16, 32, 64, 128, 256],
                    help="heights at O_v > 0")
    ap.add_argument("--piles0", type=int, default=24)
    ap.add_argument("--bonds0", type=int, default=32)
    ap.add_argument("--piles-ov", dest="piles_ov", type=int, default=10)
    ap.add_argument("--bonds-ov", dest="bonds_ov", type=int, default=48)
    ap.add_argument("--fit-min", dest="fit_min", type=int, default=128)
    ap.add_argument("--fit-min-ov", dest="fit_min_ov", type=int, default=64)
    ap.add_argument("--boot", type=int, default=400)
    ap.add_argument("--zero-floor", dest="zero_floor", type=float, default=-40.0,
                    help="ln D_y below this counts as a zero response (default -40: the "
                         "elastic solves leave ~1e-15 roundoff, ln D_y ~ -70, where the "
                         "exact response is 0)")
    ap.add_argument("--reanalyse", default=None, metavar="JSON",
                    help="recompute statistics, fits and figure from the samples stored in "
                         "a previous fig2a_Dy_vs_H.json (no new responses)")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true", help="tiny run (seconds)")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.H0, args.Hov = [8, 16, 24, 32], [8, 16, 24]
        args.ov = [0.0, 0.05, 1.0]
        args.piles0, args.bonds0, args.piles_ov, args.bonds_ov = 4, 6, 3, 4
        args.fit_min, args.fit_min_ov, args.boot = 16, 8, 30
    pa.ensure_out(args.out)
    res = run(args)
    path = os.path.join(args.out, "fig2a_Dy_vs_H.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, indent=None, separators=(",", ":"))
    pa.log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, "fig2a_Dy_vs_H.png")
        plot(res, png)
        pa.log(f"wrote {png}")
    summary(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
