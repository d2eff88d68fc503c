"""P_h(dy) ~ h^-rho |dy|^-theta (Fig. 2b of Moukarzel 1998) on piles much wider than h.

Issue 13, item 1.  At ``W = 2002`` (periodic sides) the earlier Fig. 2b run
(``examples/fig2b_Ph.py``) saw a power law only for ``h <= 600`` and, above
``h ~ 800``, a band of ``ln |dy|`` whose width shrinks.  The response to a
bottom bond spreads upwards in a cone of at most ``+-2 h`` columns (the
upper neighbours of column ``c`` are ``c``, ``c +- 1`` one half-level up),
so at ``W = 2002`` it wraps around the periodic width from ``h ~ 500`` on.
This script measures P_h on isostatic piles of ``H`` layers and several
widths ``W`` (default 2002, 4002 and 8000, all with ``H = 1901``), the same
seeds scheme for every width, so the only change between the runs is the
width.

* **Piles**: :class:`granular.LeanPile` (perfect lattice, periodic sides,
  one byte per site); per pile ``--bonds`` distinct bottom bonds drawn at
  random; each response is streamed and P_h is binned inside the
  propagation at ``--heights`` (bins of width 0.5 in ``ln |dy|``, both signs;
  exact zeros counted).  Dying responses (about half) are kept: they add
  zeros.
* **Normalisation**: ``n_h(l)`` = number of sites of layer ``h`` per response
  per unit ``l = ln |dy|`` (signs pooled), i.e. ``W`` times P_h per site.
  It does not depend on ``W`` while the cone fits in the width.  The density
  per unit ``dy`` is ``n_h(l) e^-l``, so ``ln n_h = a - rho ln h + (1 -
  theta) l`` is the paper's form.
* **Fits** (least squares on the bins with counts > 0, weights sqrt(count)):
  per height ``theta_h`` over the window ``--lmin <= l <= --frac * c(h)``,
  ``c(h)`` the mean over the responses alive at ``h`` of ``ln max |dy|`` of
  layer ``h``; one joint fit ``(a, rho, theta)`` over the heights
  ``--fit-hmin <= h <= --fit-hmax`` with the same windows; ``rho`` at fixed
  ``l`` (``--rho-l``: slope of ``ln n_h(l)`` vs ``ln h`` in that bin, over the
  heights whose window holds it); and the scaling test ``n_h(x h)`` at fixed
  ``x = l / h`` (``--collapse-x``).  Errors: bootstrap over piles (``--boot``
  replicas; the bonds of a pile are correlated), std of the refitted values.
* **Band diagnostic**: mean and std of the nonzero ``ln |dy|`` per height
  and the fraction of exact zeros.

Open sides are not available in the package's public API (the piles are
periodic, and the kernels are not to be changed here); with ``4 h < W`` the
response never reaches itself across the seam, so it is the response of the
same codes with open sides; the seam still enters through the loads that
choose R or L, which the comparison of the widths at the same ``h`` bounds.

Resumable: each pile's counts go to ``--cache/W<W>_H<H>_p<j>.npz`` and are
reused.  Writes ``ph_wide_piles.png`` and ``ph_wide_piles.json`` in
``--out``.  Run from the repository root::

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 nice -n 10 python examples/ph_wide_piles.py
    python examples/ph_wide_piles.py --quick --out /tmp/phw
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

from granular import LeanPile  # noqa: E402
from granular.observables import DEFAULT_LOG_BINS  # noqa: E402

EDGES = np.asarray(DEFAULT_LOG_BINS)
CENTRES = 0.5 * (EDGES[1:] + EDGES[:-1])
DL = float(EDGES[1] - EDGES[0])


def pile_counts(W, H, j, args):
    """Counts of pile ``j`` of width ``W``: ``(nz, zeros, maxlog, grows)``."""
    path = os.path.join(args.cache, f"W{W}_H{H}_p{j}_b{args.bonds}_s{args.seed}.npz")
    if os.path.exists(path):
        d = np.load(path)
        return d["nz"], d["zeros"], d["maxlog"], d["grows"]
    ss = np.random.SeedSequence([args.seed, 13, W, H, j])
    a, b = ss.spawn(2)
    seed = int(a.generate_state(1, np.uint64)[0] >> np.uint64(1))
    pile = LeanPile(H, width=W, seed=seed)
    bonds = pa.choose_bonds(pile.bottom_bonds(), args.bonds, np.random.default_rng(b))
    hs = np.asarray(args.heights)
    nz = np.zeros((hs.size, EDGES.size - 1), np.int64)
    zeros = np.zeros(hs.size, np.int64)
    maxlog, grows = [], []
    for bd in bonds.tolist():
        r = pile.response(bd, heights=hs)
        h = r.histogram
        if np.any(h.below) or np.any(h.above) or np.any(h.nonfinite):
            raise RuntimeError(f"values outside the bins at W={W}, pile {j}, bond {bd}")
        nz += h.positive + h.negative
        zeros += h.zeros
        maxlog.append(np.asarray(r.layer_log_max_dy)[hs])
        grows.append(bool(r.grows))
    maxlog, grows = np.array(maxlog), np.array(grows)
    os.makedirs(args.cache, exist_ok=True)
    np.savez(path, nz=nz, zeros=zeros, maxlog=maxlog, grows=grows)
    return nz, zeros, maxlog, grows


def windows(sel_piles, args):
    """Per height: ``ln n_h`` per bin, the window mask and the cutoff c(h)."""
    nz = sum(p[0] for p in sel_piles)
    n_resp = sum(p[2].shape[0] for p in sel_piles)
    M = np.concatenate([p[2] for p in sel_piles])
    alive = np.isfinite(M)
    cut = np.array([M[alive[:, i], i].mean() if alive[:, i].any() else math.nan
                    for i in range(M.shape[1])])
    with np.errstate(divide="ignore"):
        ln_n = np.log(nz / (n_resp * DL))
    win = ((CENTRES[None, :] >= args.lmin) & (CENTRES[None, :] <= args.frac * cut[:, None])
           & (nz > 0))
    return ln_n, win, cut, nz, n_resp


def fits(sel_piles, args):
    """Per-height theta_h and the joint (a, rho, theta) fit."""
    ln_n, win, cut, nz, n_resp = windows(sel_piles, args)
    hs = np.asarray(args.heights, float)
    theta_h = np.full(hs.size, math.nan)
    amp_h = np.full(hs.size, math.nan)
    for i in range(hs.size):
        if win[i].sum() >= 3:
            s, c = np.polyfit(CENTRES[win[i]], ln_n[i, win[i]], 1, w=np.sqrt(nz[i, win[i]]))
            theta_h[i], amp_h[i] = 1 - s, c
    use = (hs >= args.fit_hmin) & (hs <= args.fit_hmax)
    rows, ys, ws = [], [], []
    for i in np.flatnonzero(use):
        for k in np.flatnonzero(win[i]):
            rows.append((1.0, -math.log(hs[i]), CENTRES[k]))
            ys.append(ln_n[i, k])
            ws.append(math.sqrt(nz[i, k]))
    joint = (math.nan, math.nan, math.nan)
    rms = math.nan
    if len(rows) >= 4:
        A, y, w = np.array(rows), np.array(ys), np.array(ws)
        coef = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)[0]
        joint = (float(coef[0]), float(coef[1]), 1 - float(coef[2]))
        rms = float(np.sqrt(np.sum(w ** 2 * (A @ coef - y) ** 2) / np.sum(w ** 2)))
    # rho at fixed |dy| (no theta assumed): slope of ln n_h(l) vs ln h at a fixed bin, over
    # the heights of the joint-fit range whose window holds that bin
    rho_l = []
    for lv in args.rho_l:
        k = int(np.argmin(np.abs(CENTRES - lv)))
        hi = [i for i in np.flatnonzero(use) if win[i, k]]
        rho_l.append(-float(np.polyfit(np.log(hs[hi]), ln_n[hi, k], 1,
                                       w=np.sqrt(nz[hi, k]))[0]) if len(hi) >= 3 else math.nan)
    # scaling test n_h(l) = F(l / h): n_h at fixed x = l / h (nearest bin), per height
    collapse = np.array([[float(np.exp(ln_n[i, int(np.argmin(np.abs(CENTRES - x * hs[i])))]))
                          for i in range(hs.size)] for x in args.collapse_x])
    # band diagnostic: mean/std of the nonzero ln|dy|
    tot = nz.sum(axis=1)
    mean = (nz * CENTRES).sum(axis=1) / np.maximum(tot, 1)
    std = np.sqrt((nz * (CENTRES - mean[:, None]) ** 2).sum(axis=1) / np.maximum(tot, 1))
    return {"theta_h": theta_h, "amp_h": amp_h, "cutoff": cut, "a": joint[0],
            "rho": joint[1], "theta": joint[2], "joint_rms": rms, "n_window_bins": len(rows),
            "nonzero_log_mean": mean, "nonzero_log_std": std, "n_responses": n_resp,
            "rho_at_l": np.array(rho_l), "n_at_fixed_l_over_h": collapse}


def run_width(W, args, brng):
    H = args.H
    piles = []
    for j in range(args.piles):
        t = time.time()
        piles.append(pile_counts(W, H, j, args))
        pa.log(f"W={W} pile {j + 1}/{args.piles} ({time.time() - t:.1f} s)")
    f = fits(piles, args)
    reps = [fits([piles[i] for i in brng.integers(0, len(piles), len(piles))], args)
            for _ in range(args.boot)]
    err = {k: pa.replica_std([r[k] for r in reps]).tolist() if np.ndim(f[k])
           else float(pa.replica_std([[r[k]] for r in reps])[0])
           for k in ("theta_h", "amp_h", "cutoff", "a", "rho", "theta", "nonzero_log_std",
                     "nonzero_log_mean", "rho_at_l", "n_at_fixed_l_over_h")}
    ln_n, _, _, nz, n_resp = windows(piles, args)
    zeros = sum(p[1] for p in piles)
    grows = np.concatenate([p[3] for p in piles])
    return {"W": W, "H": H, "n_piles": len(piles), "bonds_per_pile": args.bonds,
            **f, "errors": err, "zero_fraction": zeros / (n_resp * W),
            "fraction_growing": float(grows.mean()),
            "cone_fits": [bool(4 * h + 1 <= W) for h in args.heights],
            "counts_per_response": nz / n_resp}


def _f(x):
    return np.array(x, dtype=float)   # None (JSON null) -> NaN


def plot(res, png):
    plt = pa.pyplot()
    if plt is None:
        return False
    runs = res["runs"]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.4))
    axes = axes.ravel()
    hs = np.asarray(res["heights"])
    cmap = plt.get_cmap("viridis")
    l10 = 1 / math.log(10)
    a = axes[0]
    wide = runs[-1]
    C = np.asarray(wide["counts_per_response"], float)
    for i, h in enumerate(hs):
        ok = C[i] > 0
        a.plot(CENTRES[ok] * l10, (np.log(C[i][ok] / (DL * wide["W"])) - CENTRES[ok]) * l10,
               color=cmap(i / max(len(hs) - 1, 1)), lw=0.8, label=f"h = {h}")
    a.set_xlabel(r"$\log_{10}|\delta y|$")
    a.set_ylabel(r"$\log_{10} P_h(\delta y)$ per site per unit $\delta y$ (both signs)")
    a.set_title(f"W = {wide['W']}, H = {wide['H']} (periodic)")
    a.legend(fontsize=6, ncol=2)
    b = axes[1]
    for k, r in enumerate(runs):
        b.errorbar(hs, _f(r["theta_h"]), _f(r["errors"]["theta_h"]), marker="os^D"[k % 4],
                   capsize=2, ls="-", lw=0.6, label=f"W = {r['W']}")
    b.set_xlabel("h (layers above the stretched bond)")
    b.set_ylabel(r"$\theta_h$ (fit over $%g \leq \ln|\delta y| \leq %g\,c(h)$)"
                 % (res["args"]["lmin"], res["args"]["frac"]))
    b.set_title("power-law exponent per height")
    b.legend(fontsize=7)
    c = axes[2]
    for k, r in enumerate(runs):
        c.errorbar(hs, _f(r["nonzero_log_std"]), _f(r["errors"]["nonzero_log_std"]),
                   marker="os^D"[k % 4], capsize=2, ls="-", lw=0.6, label=f"W = {r['W']}")
        w4 = r["W"] / 4
        if w4 < hs.max():
            c.axvline(w4, color=f"C{k}", ls=":", lw=0.8)
    c.set_xlabel("h (dotted: h = W/4, the cone's width reaches W)")
    c.set_ylabel(r"std of the nonzero $\ln|\delta y|$")
    c.set_title("width of the distribution")
    c.legend(fontsize=7)
    d = axes[3]
    C = np.asarray(wide["counts_per_response"], float)
    cut = _f(wide["cutoff"])
    for j, lv in enumerate(res["args"]["rho_l"]):
        k = int(np.argmin(np.abs(CENTRES - lv)))
        ok = (C[:, k] > 0) & (CENTRES[k] <= res["args"]["frac"] * cut)
        d.plot(hs[ok], C[ok, k] / (DL * wide["W"]) * math.exp(-CENTRES[k]), "o-", ms=3, lw=0.6,
               label=f"ln|δy| = {CENTRES[k]:g}: ρ = {_f(wide['rho_at_l'])[j]:.2f} "
                     f"± {_f(wide['errors']['rho_at_l'])[j]:.2f}")
    d.set_xscale("log")
    d.set_yscale("log")
    d.set_xlabel("h")
    d.set_ylabel(r"$P_h(\delta y)$ at fixed $|\delta y|$")
    d.set_title(f"h-dependence at fixed |δy| (W = {wide['W']})")
    d.legend(fontsize=7)
    e = axes[4]
    for i, h in enumerate(hs):
        ok = C[i] > 0
        e.plot(CENTRES[ok] / h, C[i][ok] / DL, color=cmap(i / max(len(hs) - 1, 1)), lw=0.8,
               label=f"h = {h}")
    e.set_yscale("log")
    e.set_xlabel(r"$\ln|\delta y| / h$")
    e.set_ylabel(r"$n_h$: sites per response per unit $\ln|\delta y|$")
    e.set_title(f"scaling test n_h(l) = F(l/h) (W = {wide['W']})")
    e.legend(fontsize=6, ncol=2)
    f = axes[5]
    for key, lab in (("nonzero_log_mean", "mean"), ("nonzero_log_std", "std"),
                     ("cutoff", "c(h)")):
        f.plot(hs, _f(wide[key]) / hs, "o-", ms=3, lw=0.6, label=f"{lab} of ln|δy|, / h")
    f.set_xlabel("h")
    f.set_ylabel("per layer")
    f.set_title(f"nonzero ln|δy| over h (W = {wide['W']})")
    f.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--widths", type=int, nargs="+", default=[2002, 4002, 8000])
    ap.add_argument("--H", type=int, default=1901)
    ap.add_argument("--heights", type=int, nargs="+",
                    default=[50, 100, 200, 300, 400, 500, 600, 800, 1000, 1200, 1500, 1800])
    ap.add_argument("--piles", type=int, default=12)
    ap.add_argument("--bonds", type=int, default=16)
    ap.add_argument("--lmin", type=float, default=0.0)
    ap.add_argument("--frac", type=float, default=0.5)
    ap.add_argument("--fit-hmin", dest="fit_hmin", type=int, default=200)
    ap.add_argument("--fit-hmax", dest="fit_hmax", type=int, default=1800)
    ap.add_argument("--rho-l", dest="rho_l", type=float, nargs="+", default=[2.0, 5.0, 10.0, 20.0],
                    help="ln|dy| values at which rho = -d ln n_h / d ln h is measured")
    ap.add_argument("--collapse-x", dest="collapse_x", type=float, nargs="+",
                    default=[0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07],
                    help="values of ln|dy| / h for the scaling test n_h(l) = F(l / h)")
    ap.add_argument("--boot", type=int, default=200)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--cache", default=os.path.join("/tmp", "ph_wide_piles_cache"))
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--tag", default="", help="outputs ph_wide_piles_<tag>.json/.png")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.widths, args.H, args.heights = [40, 320], 79, [10, 20, 40, 60, 78]
        args.piles, args.bonds, args.boot, args.fit_hmin, args.fit_hmax = 4, 8, 20, 20, 78
    t0 = time.time()
    brng = np.random.default_rng([args.seed, 131])
    runs = [run_width(W, args, brng) for W in args.widths]
    for r in runs:
        e = r["errors"]
        pa.log(f"W={r['W']}: theta = {pa.fmt_pm(r['theta'], e['theta'], 3)}, rho = "
               f"{pa.fmt_pm(r['rho'], e['rho'], 3)} (h in [{args.fit_hmin}, {args.fit_hmax}],"
               f" rms {r['joint_rms']:.3f})")
        pa.log("  theta_h: " + ", ".join(f"{t:.2f}" for t in r["theta_h"]))
        pa.log("  rho at ln|dy| = " + ", ".join(
            f"{lv:g}: {pa.fmt_pm(v, ee, 2)}"
            for lv, v, ee in zip(args.rho_l, r["rho_at_l"], e["rho_at_l"])))
        pa.log("  std nonzero ln|dy|: " + ", ".join(f"{t:.2f}" for t in r["nonzero_log_std"]))
        for x, row in zip(args.collapse_x, r["n_at_fixed_l_over_h"]):
            pa.log(f"  n_h(l = {x:g} h): " + ", ".join(f"{v:.3g}" for v in row))
    res = {"item": "issue 13 item 1", "heights": args.heights, "bin_width": DL,
           "normalisation": "counts per response per unit ln|dy|, signs pooled (= W P_h per "
                            "site); density per unit dy = that * exp(-l)",
           "window": f"{args.lmin} <= ln|dy| <= {args.frac} * c(h), c(h) = mean ln max|dy| "
                     f"of layer h over the responses alive there",
           "joint_fit_heights": [args.fit_hmin, args.fit_hmax], "bin_centres": CENTRES,
           "runs": runs, **pa.meta(args, t0)}
    pa.ensure_out(args.out)
    stem = "ph_wide_piles" + (f"_{args.tag}" if args.tag else "")
    path = os.path.join(args.out, f"{stem}.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, separators=(",", ":"))
    pa.log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, f"{stem}.png")
        if plot(pa.jsonable(res), png):
            pa.log(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
