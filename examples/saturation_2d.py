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
* **Shape**: for small ``O_v`` the curve follows the isostatic one, leaves it,
  peaks and falls to a lower large-H value.  Per ``O_v``: the **departure
  height** ``H*`` where ``ln D_y(O_v) - ln D_y(0)`` first drops below
  ``-(--departure)`` (default 1; linear interpolation in ``ln H``); the **peak**
  (largest value over the heights; its height refined by the vertex of the
  parabola in ``ln H`` through the three points around it, clipped to them);
  ``plateau`` (past the peak, the last two heights within 2 combined errors: a
  weak test, reported only); the **large-H value** ``ln D_y`` at ``H =
  --late-H`` (128) for ``O_v >= --late-ov-min`` (0.01).
* **Forms** (OLS in ``ln D``) of the peak values and of the large-H values vs
  ``O_v``: power ``ln D = a - gamma ln O_v`` (the 1D model has ``gamma =
  1/2``), exponential ``ln D = a + c / O_v`` (directed isostatic networks,
  Moukarzel EPL 2012), stretched ``ln D = a + c / sqrt(O_v)``; residual rms and
  bootstrap errors of the parameters; ``H*`` and ``H_peak ~ O_v^-beta``.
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


def full_lattice(H, check, cache):
    """``<D_y>`` over the bottom bonds of the full triangular lattice (O_v = 1; cached)."""
    path = os.path.join(cache, f"full_H{H}_check{int(check)}.json")
    if os.path.exists(path):
        with open(path) as fh:
            return json.load(fh)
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
    os.makedirs(cache, exist_ok=True)
    with open(path, "w") as fh:
        json.dump(pa.jsonable(out), fh)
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
    z_by_H = {r["H"]: r for r in zero}
    sel0 = [r for r in zero if r["H"] >= args.fit_min0]
    g0 = pa.fit_slope([r["H"] for r in sel0], [r["values"][stat] for r in sel0],
                      np.column_stack([r["_reps"][stat] for r in sel0]))
    sat = []
    for ov, ser in series.items():
        if ov == 0:
            continue
        H = np.array([r["H"] for r in ser], float)
        v = np.array([r["values"][stat] for r in ser])
        e = np.array([r["errors"][stat] for r in ser])
        R = np.column_stack([r["_reps"][stat] for r in ser])          # (boot, n_H)
        R0 = np.column_stack([z_by_H[int(h)]["_reps"][stat] for h in H])
        v0 = np.array([z_by_H[int(h)]["values"][stat] for h in H])
        k = int(np.argmax(v))
        interior = 0 < k < H.size - 1
        # the peak (crossover amplitude) and its height (vertex of the parabola in ln H)
        hp, hp_reps = math.nan, []
        if interior:
            hp = _vertex(np.log(H[k - 1:k + 2]), v[k - 1:k + 2])
            hp_reps = [_vertex(np.log(H[k - 1:k + 2]), row[k - 1:k + 2]) for row in R]
        # departure: first height where the curve is e^-1 below the isostatic one
        dep = _departure(np.log(H), v - v0, args.departure)
        dep_reps = [_departure(np.log(H), a - b, args.departure) for a, b in zip(R, R0)]
        # plateau: past the peak, the last two heights agree within 2 combined errors
        plateau = bool(k < H.size - 1 and abs(v[-1] - v[-2]) <= 2 * math.hypot(e[-1], e[-2]))
        sat.append({"O_v": ov, "H_max": int(H[-1]), "ln_D_last": float(v[-1]),
                    "ln_D_last_err": float(e[-1]), "plateau": plateau,
                    "peak_interior": bool(interior), "ln_D_peak": float(v[k]),
                    "ln_D_peak_err": float(e[k]), "H_peak_grid": int(H[k]),
                    "H_peak": float(math.exp(hp)) if interior else math.nan,
                    "H_peak_err": _lnstd_to_err(hp, hp_reps),
                    "H_departure": float(math.exp(dep)), "H_departure_err":
                        _lnstd_to_err(dep, dep_reps),
                    "_last": R[:, -1], "_peak": R[:, k], "_hp": np.array(hp_reps, float),
                    "_dep": np.array(dep_reps, float)})
    fit = {}
    for key, sel, lab in (("ln_D_peak", [s for s in sat if s["peak_interior"]], "_peak"),
                          ("ln_D_plateau", [s for s in sat if s["plateau"]], "_last")):
        val = "ln_D_peak" if key == "ln_D_peak" else "ln_D_last"
        fit[key] = {"O_v_used": [s["O_v"] for s in sel]}
        if len(sel) >= 3:
            ovs = np.array([s["O_v"] for s in sel])
            f = forms(ovs, [s[val] for s in sel])
            reps = [forms(ovs, [s[lab][b] for s in sel]) for b in range(args.boot)]
            for name in f:
                for p in ("a", "slope", "rms"):
                    f[name][p + "_err"] = float(np.std([r[name][p] for r in reps], ddof=1))
            fit[key].update(f)
    # the large-H values: ln D_y at H = --late-H for O_v >= --late-ov-min (past the peak)
    late = [(ov, r) for ov, ser in series.items() if ov >= args.late_ov_min
            for r in ser if r["H"] == args.late_H]
    fit["ln_D_late"] = {"H": args.late_H, "O_v_used": [ov for ov, _ in late]}
    if len(late) >= 3:
        ovs = np.array([ov for ov, _ in late])
        f = forms(ovs, [r["values"][stat] for _, r in late])
        reps = [forms(ovs, [r["_reps"][stat][b] for _, r in late]) for b in range(args.boot)]
        for name in f:
            for p in ("a", "slope", "rms"):
                f[name][p + "_err"] = float(np.std([q[name][p] for q in reps], ddof=1))
        fit["ln_D_late"].update(f)
        fit["ln_D_late"]["values"] = [r["values"][stat] for _, r in late]
        fit["ln_D_late"]["errors"] = [r["errors"][stat] for _, r in late]
    for key, lab in (("H_peak", "_hp"), ("H_departure", "_dep")):
        sel = [s for s in sat if math.isfinite(s[key]) and s[key] > 0]
        fit[key + "_power"] = {"O_v_used": [s["O_v"] for s in sel]}
        if len(sel) >= 3:
            x = np.log([s["O_v"] for s in sel])
            b = np.polyfit(x, np.log([s[key] for s in sel]), 1)
            rows = np.column_stack([s[lab] for s in sel])        # ln H replicas
            br = [np.polyfit(x, row, 1)[0] for row in rows if np.all(np.isfinite(row))]
            fit[key + "_power"].update({"beta": float(-b[0]),
                                        "beta_err": float(np.std(br, ddof=1)),
                                        "prefactor": float(math.exp(b[1])),
                                        "n_boot_used": len(br)})
    for ser in series.values():
        for r in ser:
            del r["_reps"]
    for s in sat:
        for k in ("_last", "_peak", "_hp", "_dep"):
            del s[k]
    return {"series": [{"O_v": ov, "rows": ser} for ov, ser in series.items()],
            "isostatic_line": g0, "saturation": sat, "fits": fit}


def _vertex(x, y):
    """x of the vertex of the parabola through three points, clipped to ``[x0, x2]``
    (``x1`` if the parabola has no maximum)."""
    a, b, _ = np.polyfit(x, y, 2)
    return float(np.clip(-b / (2 * a), x[0], x[2])) if a < 0 else float(x[1])


def _departure(lnH, d, level):
    """ln H where ``d`` first drops below ``-level`` (linear in ln H; NaN if never)."""
    for k in range(1, d.size):
        if d[k] < -level <= d[k - 1]:
            return float(lnH[k - 1] + (-level - d[k - 1]) / (d[k] - d[k - 1])
                         * (lnH[k] - lnH[k - 1]))
    return math.nan


def _lnstd_to_err(x, reps):
    """Error of exp(x) from replicas of x (std of exp over the finite replicas)."""
    r = np.asarray(reps, float)
    r = r[np.isfinite(r)]
    return float(np.std(np.exp(r), ddof=1)) if math.isfinite(x) and r.size > 1 else math.nan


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


def _f(x):
    return np.array(x, dtype=float)   # None (JSON null) -> NaN


def plot(res, png):
    plt = pa.pyplot()
    if plt is None:
        return False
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

    def _pts(key, cond):
        ss = [s for s in sat if cond(s)]
        return ([s["O_v"] for s in ss], _f([s[key] for s in ss]),
                _f([s[key + "_err"] for s in ss]))

    x, y, ee = _pts("ln_D_peak", lambda s: s["peak_interior"])
    b.errorbar(x, y, ee, marker="o", ls="none", capsize=2, color="C0", label="ln D_peak")
    lo = res["args"]["late_ov_min"]
    x3, y3, _ = _pts("ln_D_last", lambda s: s["O_v"] < lo)
    if x3:
        b.plot(x3, y3, "rx", label=f"O_v < {lo:g}: largest H (still changing)")
    lt = res["fits"].get("ln_D_late", {})
    if "values" in lt:
        b.errorbar(lt["O_v_used"], lt["values"], lt["errors"], marker="^", ls="none",
                   capsize=2, color="C2", label=f"ln D at H = {lt['H']}")
    for key, col in (("ln_D_peak", "C0"), ("ln_D_late", "C2")):
        f = res["fits"].get(key, {})
        if "power" not in f:
            continue
        xs = np.geomspace(min(f["O_v_used"]), max(f["O_v_used"]), 100)
        for name, fx, ls in (("power", lambda q: -np.log(q), "-"),
                             ("exponential", lambda q: 1 / q, "--"),
                             ("stretched_sqrt", lambda q: 1 / np.sqrt(q), ":")):
            b.plot(xs, f[name]["a"] + f[name]["slope"] * fx(xs), ls, color=col, lw=0.7,
                   label=f"{key[5:]} {name}: rms {f[name]['rms']:.2f}")
    b.set_xscale("log")
    b.set_xlabel("O_v")
    b.set_ylabel(r"$\ln\langle D_y\rangle$")
    b.set_title("peak and large-H value (- power, -- e^(c/O_v), : e^(c/sqrt O_v))")
    b.legend(fontsize=5)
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
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ov", type=float, nargs="+",
                    default=[0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001])
    ap.add_argument("--H", type=int, nargs="+", default=[8, 16, 32, 64, 128])
    ap.add_argument("--H-extra", dest="H_extra", type=int, nargs="*", default=[256],
                    help="extra heights for O_v = 0 and the --extra-ov values")
    ap.add_argument("--extra-ov", dest="extra_ov", type=float, nargs="*",
                    default=[0.01, 0.005, 0.002, 0.001])
    ap.add_argument("--H-full", dest="H_full", type=int, nargs="+",
                    default=[8, 16, 32, 64, 128, 256, 512])
    ap.add_argument("--check-H", dest="check_H", type=int, default=32)
    ap.add_argument("--piles", type=int, default=6)
    ap.add_argument("--bonds", type=int, default=8)
    ap.add_argument("--stat", choices=("log_mean", "mean_all"), default="log_mean")
    ap.add_argument("--fit-min0", dest="fit_min0", type=int, default=32)
    ap.add_argument("--late-H", dest="late_H", type=int, default=128,
                    help="height of the large-H values whose O_v dependence is fitted")
    ap.add_argument("--late-ov-min", dest="late_ov_min", type=float, default=0.01)
    ap.add_argument("--departure", type=float, default=1.0,
                    help="H*: where ln D_y(O_v) falls this far below ln D_y(0)")
    ap.add_argument("--boot", type=int, default=300)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--cache", default=os.path.join("/tmp", "saturation_2d_cache"))
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.ov, args.H, args.H_full, args.check_H = [0.2, 0.1, 0.05], [8, 12, 16], [8, 12, 16], 8
        args.H_extra, args.extra_ov = [], []
        args.piles, args.bonds, args.boot, args.fit_min0, args.late_H = 3, 4, 20, 8, 16
    t0 = time.time()
    data = {}
    for ov in [0.0] + sorted(args.ov, reverse=True):
        Hs = list(args.H) + (list(args.H_extra) if ov == 0 or ov in args.extra_ov else [])
        data[ov] = {H: point(ov, H, args) for H in Hs}
    res = analyse(data, args)
    fl = [full_lattice(H, H <= args.check_H, args.cache) for H in args.H_full]
    res["full_lattice_rows"] = fl
    res["full_lattice"] = full_lattice_fits(fl)
    res = {"item": "issue 13 item 3", "statistic": args.stat, **res, **pa.meta(args, t0)}
    for s in res["saturation"]:
        pa.log(f"O_v={s['O_v']:<6g} peak ln D = {pa.fmt_pm(s['ln_D_peak'], s['ln_D_peak_err'], 2)}"
               f" at H = {pa.fmt_pm(s['H_peak'], s['H_peak_err'], 1)} (grid {s['H_peak_grid']}); "
               f"H={s['H_max']}: {pa.fmt_pm(s['ln_D_last'], s['ln_D_last_err'], 2)}"
               f"{' (plateau)' if s['plateau'] else ''}; departure H* = "
               f"{pa.fmt_pm(s['H_departure'], s['H_departure_err'], 1)}")
    pa.log(json.dumps(pa.jsonable(res["fits"]), indent=1))
    pa.log(json.dumps(pa.jsonable({k: v for k, v in res["full_lattice"].items()}), indent=1))
    pa.ensure_out(args.out)
    path = os.path.join(args.out, "saturation_2d.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, separators=(",", ":"))
    pa.log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, "saturation_2d.png")
        if plot(pa.jsonable(res), png):
            pa.log(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
