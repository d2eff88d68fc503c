"""The 2D analogue of the 1D model: saturated D_y(O_v) and the crossover height H*(O_v).

Issue 13, item 3.  ``D_y = sum_i dy_i^2`` (all ``H x W`` sites, ``W = H``) of
the response to one bottom bond stretched by 1 on S/R/L triangular piles
with a density ``O_v`` of overconstraints (:class:`granular.TriangularPile`;
isostatic piles by the O(N) propagation, ``O_v > 0`` by the local elastic
solver, whose residual is checked on every bond), as in
``examples/fig2a_Dy_vs_H.py``.

* **Samples** at each ``(O_v, H)``: ``--piles`` piles, ``--bonds`` random
  bottom bonds each.  Pile ``j`` at height ``H`` has the same seed for every
  ``O_v`` (common random numbers: the curves of different ``O_v`` are
  correlated, their differences less noisy).  Statistics as in Fig. 2a:
  ``ln <D_y>`` (the mean of ``D_y``, what the paper plots), ``<ln D_y>``
  (zeros, ``ln D_y < -40``, left out) and the fraction growing, errors by
  bootstrap over piles.
* **Saturation**: ``D_sat(O_v)`` = the statistic at the largest ``H`` of that
  ``O_v``; it is called saturated when the OLS slope over the last three
  heights (vs ``ln H``) is within 2 bootstrap errors of 0 (reported).
* **Crossover** ``H*(O_v)``: where the isostatic growth line ``a0 + lambda0
  H`` (OLS of the same statistic at ``O_v = 0`` over ``H >= --fit-min0``)
  reaches ``ln D_sat``: ``H* = (ln D_sat - a0) / lambda0``.
* **Forms** for ``D_sat(O_v)`` (OLS in ``ln D_sat``, over the saturated
  ``O_v`` only): power ``ln D_sat = a - gamma ln O_v`` (the 1D model has
  ``gamma = 1/2``), exponential ``ln D_sat = a + c / O_v`` (directed isostatic
  networks, Moukarzel EPL 2012), stretched ``ln D_sat = a + c / sqrt(O_v)``;
  residual rms and bootstrap errors of the parameters; and ``H* ~ O_v^-beta``.
* **O_v = 1** (the full triangular lattice): no disorder, and the sides are
  periodic, so a bottom bond's ``D_y`` depends only on its direction and on
  the parity of its column: the six bonds of sites 0 and 1 give the exact
  average over all bottom bonds (checked against all of them at ``H <=
  --check-H``).  ``<D_y>(H)`` is fitted by ``a + b ln H`` (2D elasticity: the
  far field of a force next to a clamped floor is a dipole, ``|u| ~ 1/r``, so
  ``sum u^2 ~ ln H``) and by ``D_inf - c H^-alpha``; the increments per
  doubling of ``H`` tell them apart (constant vs geometric decay).

Resumable: each ``(O_v, H)`` point goes to ``--cache`` and is reused.
Writes ``saturation_2d.png`` and ``saturation_2d.json`` in ``--out``::

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 nice -n 10 python examples/saturation_2d.py
    python examples/saturation_2d.py --quick --out /tmp/sat2d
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

from granular import TriangularPile  # noqa: E402

TAG = 13
ZERO_FLOOR = -40.0


def point(ov, H, args):
    """Per-pile ``(logs, grows)`` at ``(O_v, H)`` (cached)."""
    path = os.path.join(args.cache, f"ov{ov:g}_H{H}_p{args.piles}_b{args.bonds}_s{args.seed}"
                        ".json")
    if os.path.exists(path):
        with open(path) as fh:
            d = json.load(fh)
        return [(np.array([-np.inf if x is None else x for x in p["log_Dy"]]),
                 np.array(p["grows"], bool)) for p in d["piles"]], d["seconds"]
    t = time.time()
    pp = pa.study_piles(TAG, H, args.piles, args.seed, args.bonds, overconstraint=ov)
    sec = round(time.time() - t, 2)
    os.makedirs(args.cache, exist_ok=True)
    with open(path, "w") as fh:
        json.dump(pa.jsonable({"O_v": ov, "H": H, "seconds": sec,
                               "piles": [{"bonds": p[2], "log_Dy": p[0], "grows": p[1]}
                                         for p in pp]}), fh)
    pa.log(f"O_v={ov:<6g} H={H:<4} {args.piles}x{args.bonds} responses ({sec:.1f} s)")
    return [(p[0], p[1]) for p in pp], sec


def full_lattice(H, check):
    """``<D_y>`` over the bottom bonds of the full triangular lattice (O_v = 1)."""
    t = time.time()
    pile = TriangularPile(H, seed=1, overconstraint=1.0)
    W = pile.width
    bb = pile.bottom_bonds()
    six = [int(b) for b in bb if pile.bond_site_direction(int(b))[0] in (0, 1)]
    logs = np.array([pile.response(b).log_Dy for b in six])
    out = {"H": H, "W": W, "bonds": six, "log_Dy": logs, "mean_Dy": float(np.mean(np.exp(logs))),
           "seconds": round(time.time() - t, 2)}
    if check:
        all_logs = np.array([pile.response(int(b)).log_Dy for b in bb])
        other = TriangularPile(H, seed=7, overconstraint=1.0)
        out["check_all_bonds_mean_Dy"] = float(np.mean(np.exp(all_logs)))
        out["check_other_seed_max_abs_diff"] = float(np.max(np.abs(
            np.array([other.response(b).log_Dy for b in six]) - logs)))
    pa.log(f"O_v=1 H={H}: <D_y> = {out['mean_Dy']:.6f} ({out['seconds']:.1f} s)")
    return out


def _ols(X, y):
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    return coef, float(np.sqrt(np.mean((X @ coef - y) ** 2)))


def forms(ovs, lnD):
    """The three forms of ln D_sat(O_v): parameters and residual rms."""
    ovs, lnD = np.asarray(ovs, float), np.asarray(lnD, float)
    one = np.ones_like(ovs)
    out = {}
    for name, x in (("power", -np.log(ovs)), ("exponential", 1 / ovs),
                    ("stretched_sqrt", 1 / np.sqrt(ovs))):
        coef, rms = _ols(np.column_stack([one, x]), lnD)
        out[name] = {"a": float(coef[0]), "slope": float(coef[1]), "rms": rms}
    return out


def analyse(data, args):
    brng = np.random.default_rng([args.seed, 1313])
    series = {}
    for ov, rows in data.items():
        ser = []
        for H, (pp, sec) in rows.items():
            vals, errs, reps = pa.per_height_statistics(pp, args.boot, brng, ZERO_FLOOR)
            logs = np.concatenate([p[0] for p in pp])
            ser.append({"H": H, "values": vals, "errors": errs, "_reps": reps,
                        "samples": [{"log_Dy": p[0], "grows": p[1]} for p in pp],
                        "n_samples": int(logs.size), "seconds": sec,
                        "n_zero": int((~np.isfinite(logs) | (logs < ZERO_FLOOR)).sum())})
        series[ov] = ser
    stat = args.stat
    zero = series[0.0]
    sel0 = [r for r in zero if r["H"] >= args.fit_min0]
    g0 = pa.fit_slope([r["H"] for r in sel0], [r["values"][stat] for r in sel0],
                      np.column_stack([r["_reps"][stat] for r in sel0]))
    R0 = np.column_stack([r["_reps"][stat] for r in sel0])
    x0 = np.array([r["H"] for r in sel0], float)
    line_reps = np.array([np.polyfit(x0, row, 1) for row in R0])   # (slope, icpt)
    sat = []
    for ov, ser in series.items():
        if ov == 0:
            continue
        last = ser[-3:]
        tail = pa.fit_slope(np.log([r["H"] for r in last]), [r["values"][stat] for r in last],
                            np.column_stack([r["_reps"][stat] for r in last]))
        top = ser[-1]
        lnD, lnD_reps = top["values"][stat], top["_reps"][stat]
        Hs = (lnD - g0["intercept"]) / g0["slope"]
        Hs_reps = (lnD_reps - line_reps[:, 1]) / line_reps[:, 0]
        sat.append({"O_v": ov, "H_max": top["H"], "ln_D_sat": lnD,
                    "ln_D_sat_err": top["errors"][stat], "tail_slope_vs_lnH": tail["slope"],
                    "tail_slope_err": tail.get("slope_err", math.nan),
                    "saturated": bool(abs(tail["slope"]) <= 2 * tail.get("slope_err", math.inf)),
                    "H_star": float(Hs), "H_star_err": float(np.nanstd(Hs_reps, ddof=1)),
                    "_reps": lnD_reps, "_Hs_reps": Hs_reps})
    ok = [s for s in sat if s["saturated"]] if args.saturated_only else sat
    fit = {"O_v_used": [s["O_v"] for s in ok]}
    if len(ok) >= 3:
        ovs = np.array([s["O_v"] for s in ok])
        f = forms(ovs, [s["ln_D_sat"] for s in ok])
        R = np.array([forms(ovs, [s["_reps"][k] for s in ok]) for k in range(args.boot)])
        for name in f:
            for p in ("a", "slope", "rms"):
                f[name][p + "_err"] = float(np.std([r[name][p] for r in R], ddof=1))
        fit["ln_D_sat"] = f
        hs = np.array([s["H_star"] for s in ok])
        good = hs > 0
        if good.sum() >= 3:
            b = np.polyfit(np.log(ovs[good]), np.log(hs[good]), 1)
            HR = np.array([[s["_Hs_reps"][k] for s in ok] for k in range(args.boot)])[:, good]
            br = [np.polyfit(np.log(ovs[good]), np.log(row), 1)[0] for row in HR
                  if np.all(row > 0)]
            fit["H_star_power"] = {"beta": float(-b[0]), "beta_err": float(np.std(br, ddof=1)),
                                   "prefactor": float(math.exp(b[1])), "n_boot_used": len(br)}
    for ser in series.values():
        for r in ser:
            del r["_reps"]
    for s in sat:
        del s["_reps"], s["_Hs_reps"]
    return {"series": [{"O_v": ov, "rows": ser} for ov, ser in series.items()],
            "isostatic_line": g0, "saturation": sat, "fits": fit}


def full_lattice_fits(fl):
    H = np.array([r["H"] for r in fl], float)
    D = np.array([r["mean_Dy"] for r in fl])
    out = {"H": H, "mean_Dy": D, "increment_per_doubling": np.diff(D).tolist()}
    if H.size >= 3:
        coef, rms = _ols(np.column_stack([np.ones_like(H), np.log(H)]), D)
        out["log_form"] = {"a": float(coef[0]), "b": float(coef[1]), "rms": rms}
        best = None
        for alpha in np.linspace(0.05, 3.0, 296):
            c, r = _ols(np.column_stack([np.ones_like(H), -H ** -alpha]), D)
            if best is None or r < best[2]:
                best = (alpha, c, r)
        out["finite_form"] = {"D_inf": float(best[1][0]), "c": float(best[1][1]),
                              "alpha": float(best[0]), "rms": best[2],
                              "note": "alpha by grid search (0.05..3, step 0.01), D_inf and c "
                                      "by OLS at each alpha"}
        for k in (3, 4):
            if H.size >= k + 1:
                c, r = _ols(np.column_stack([np.ones(k), np.log(H[-k:])]), D[-k:])
                out[f"log_form_last{k}"] = {"a": float(c[0]), "b": float(c[1]), "rms": r}
    return out


def plot(res, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(14, 4.2))
    stat = res["args"]["stat"]
    cmap = plt.get_cmap("plasma")
    ser = res["series"]
    for k, s in enumerate(ser):
        H = [r["H"] for r in s["rows"]]
        v = np.array([r["values"][stat] for r in s["rows"]], float)
        e = np.array([r["errors"][stat] for r in s["rows"]], float)
        a.errorbar(H, v, e, marker="o", ms=3, capsize=2, lw=0.8,
                   color="k" if s["O_v"] == 0 else cmap(k / len(ser)), label=f"O_v = {s['O_v']:g}")
    g = res["isostatic_line"]
    xx = np.array([8, max(r["H"] for s in ser for r in s["rows"])])
    a.plot(xx, g["intercept"] + g["slope"] * xx, "k:", lw=0.8, label="isostatic fit")
    a.set_xscale("log", base=2)
    a.set_ylim(0, None)
    a.set_xlabel("H (layers; W = H)")
    a.set_ylabel(r"$\ln\langle D_y\rangle$" if stat == "log_mean" else r"$\langle\ln D_y\rangle$")
    a.set_title("D_y vs H (dotted: O_v = 0 line, linear in H)")
    a.legend(fontsize=6, ncol=2)
    sat = res["saturation"]
    ov = np.array([s["O_v"] for s in sat])
    b.errorbar(ov, [s["ln_D_sat"] for s in sat], [s["ln_D_sat_err"] for s in sat], marker="o",
               ls="none", capsize=2, label="ln D_sat (largest H)")
    f = res["fits"].get("ln_D_sat", {})
    xs = np.geomspace(ov.min(), ov.max(), 100)
    for name, fx, ls in (("power", lambda x: -np.log(x), "-"), ("exponential", lambda x: 1 / x,
                                                                "--"),
                         ("stretched_sqrt", lambda x: 1 / np.sqrt(x), ":")):
        if name in f:
            b.plot(xs, f[name]["a"] + f[name]["slope"] * fx(xs), ls, lw=0.8,
                   label=f"{name}: rms {f[name]['rms']:.2f}")
    open_ = [s for s in sat if not s["saturated"]]
    if open_:
        b.plot([s["O_v"] for s in open_], [s["ln_D_sat"] for s in open_], "rx",
               label="not saturated at H_max")
    b.set_xscale("log")
    b.set_xlabel("O_v")
    b.set_ylabel("ln D_sat")
    b.set_title("saturated D_y")
    b.legend(fontsize=6)
    fl = res["full_lattice"]
    c.plot(fl["H"], fl["mean_Dy"], "ko", label="O_v = 1 (exact bond average)")
    Hs = np.geomspace(min(fl["H"]), max(fl["H"]), 100)
    if "log_form" in fl:
        lf, ff = fl["log_form"], fl["finite_form"]
        c.plot(Hs, lf["a"] + lf["b"] * np.log(Hs), "-", lw=0.8,
               label=f"a + b ln H: b = {lf['b']:.3f}, rms {lf['rms']:.3f}")
        c.plot(Hs, ff["D_inf"] - ff["c"] * Hs ** -ff["alpha"], "--", lw=0.8,
               label=f"D_inf - c H^-{ff['alpha']:.2f}: D_inf = {ff['D_inf']:.3f}, "
                     f"rms {ff['rms']:.4f}")
    c.set_xscale("log", base=2)
    c.set_xlabel("H (W = H)")
    c.set_ylabel(r"$\langle D_y\rangle$")
    c.set_title("full triangular lattice")
    c.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ov", type=float, nargs="+",
                    default=[0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001])
    ap.add_argument("--H", type=int, nargs="+", default=[8, 16, 32, 64, 128, 256])
    ap.add_argument("--H-extra", dest="H_extra", type=int, nargs="*", default=[],
                    help="extra heights for the smallest --extra-ov values")
    ap.add_argument("--extra-ov", dest="extra_ov", type=float, nargs="*", default=[])
    ap.add_argument("--H-full", dest="H_full", type=int, nargs="+",
                    default=[8, 16, 32, 64, 128, 256, 512])
    ap.add_argument("--check-H", dest="check_H", type=int, default=32)
    ap.add_argument("--piles", type=int, default=6)
    ap.add_argument("--bonds", type=int, default=8)
    ap.add_argument("--stat", choices=("log_mean", "mean_all"), default="log_mean")
    ap.add_argument("--fit-min0", dest="fit_min0", type=int, default=32)
    ap.add_argument("--all-ov", dest="saturated_only", action="store_false",
                    help="fit the forms over every O_v, not only the saturated ones")
    ap.add_argument("--boot", type=int, default=300)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--cache", default=os.path.join("/tmp", "saturation_2d_cache"))
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.ov, args.H, args.H_full, args.check_H = [0.2, 0.1, 0.05], [8, 12, 16], [8, 12, 16], 8
        args.piles, args.bonds, args.boot, args.fit_min0 = 3, 4, 20, 8
    t0 = time.time()
    data = {}
    for ov in [0.0] + sorted(args.ov, reverse=True):
        Hs = list(args.H) + (list(args.H_extra) if ov == 0 or ov in args.extra_ov else [])
        data[ov] = {H: point(ov, H, args) for H in Hs}
    res = analyse(data, args)
    fl = [full_lattice(H, H <= args.check_H) for H in args.H_full]
    res["full_lattice_rows"] = fl
    res["full_lattice"] = full_lattice_fits(fl)
    res = {"item": "issue 13 item 3", "statistic": args.stat, **res, **pa.meta(args, t0)}
    for s in res["saturation"]:
        tail = pa.fmt_pm(s["tail_slope_vs_lnH"], s["tail_slope_err"], 3)
        pa.log(f"O_v={s['O_v']:<6g} ln D_sat = {pa.fmt_pm(s['ln_D_sat'], s['ln_D_sat_err'], 3)}"
               f" (H={s['H_max']}, tail slope {tail}"
               f"{'' if s['saturated'] else ', NOT saturated'}), H* = "
               f"{pa.fmt_pm(s['H_star'], s['H_star_err'], 1)}")
    pa.log(json.dumps(pa.jsonable(res["fits"]), indent=1))
    pa.log(json.dumps(pa.jsonable({k: v for k, v in res["full_lattice"].items()}), indent=1))
    pa.ensure_out(args.out)
    path = os.path.join(args.out, "saturation_2d.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, separators=(",", ":"))
    pa.log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, "saturation_2d.png")
        plot(pa.jsonable(res), png)
        pa.log(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
