"""How the tension a point overload needs grows with the pile's height.

One extra vertical force ``F`` (downwards) on the middle site of the top
layer of a lattice pile of height ``H`` and periodic width ``H``
(:func:`granular.model.point_loads.overload_forces`: exact top-down
propagation on isostatic piles, the elastic solve with unit stiffness on
overconstrained ones).  Per pile, in units of ``F`` (the observables of the
``point_overload`` scene, :func:`granular.study.run.run_point`):

* ``floor_pull``: the sum of the floor's pulling (negative) vertical
  reactions;
* ``max_tension``: the largest tensile extra bond force, ``max(0, -min df)``;
* ``max_force``: ``max |df|``;
* ``n_opened``: contacts compressive under gravity and tensile with the
  overload (``F`` = one site weight).

For each ``(H, O_v)``: the mean and standard error over ``--samples`` piles
of ``ln`` of each (the distributions are broad), the median, and at
``O_v = 0`` the slope of ``ln median floor_pull`` and ``ln median
max_tension`` in ``H`` (least squares over the heights, error from a
bootstrap over the piles of each height; the median because some isostatic
piles give exactly 0).  At ``O_v > 0`` pulls below the elastic solve's
accuracy (``CHECK_RTOL`` of the force scale) are not counted.  Seeds: pile
``j`` of ``(H, O_v)`` uses ``SeedSequence([seed, H, round(1e6 O_v), j])``.

Writes ``point_overload_size.json`` and ``.png`` into ``--out``.

Usage::

    python examples/point_overload_size.py            # H = 8..128, 16 piles
    python examples/point_overload_size.py --quick    # a smoke run
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from _figure_helpers import log, meta

from granular import TriangularPile
from granular.model.point_loads import overload_forces
from rigidity.mechanics.elastic import CHECK_RTOL

KEYS = ("floor_pull", "max_tension", "max_force")


def one_pile(H, ov, seed):
    pile = TriangularPile(H, overconstraint=ov, seed=seed)
    W = pile.width
    df, floor = overload_forces(pile, (H - 1) * W + W // 2, 1.0)
    f0 = np.asarray(pile.forces)
    # isostatic: exact forces (rounded once to float), so any negative value
    # is a pull; O_v > 0: the elastic solve is good to CHECK_RTOL of the force
    # scale (about F here), so pulls below that are not counted
    tol = 0.0 if ov == 0 else CHECK_RTOL * max(1.0, float(np.abs(df).max()))
    return {"floor_pull": float(-floor[floor < -tol].sum()),
            "max_tension": float(-df.min()) if df.min() < -tol else 0.0,
            "max_force": float(np.abs(df).max()),
            "floor_total": float(floor.sum()),
            "n_opened": int(((f0 >= 0) & (f0 + df < 0)).sum())}


def _ln(x):
    return math.log(x) if x > 0 else -math.inf


def summarise(samples):
    out = {"n": len(samples),
           "mean_n_opened": float(np.mean([s["n_opened"] for s in samples])),
           "max_floor_total_error": float(max(abs(s["floor_total"] - 1) for s in samples))}
    for k in KEYS:
        v = np.array([s[k] for s in samples])
        lv = np.array([_ln(x) for x in v])
        fin = lv[np.isfinite(lv)]
        out[k] = {"median": float(np.median(v)), "mean": float(v.mean()),
                  "max": float(v.max()), "n_zero": int((v <= 0).sum()),
                  "mean_ln": float(fin.mean()) if fin.size else None,
                  "sem_ln": (float(fin.std(ddof=1) / math.sqrt(fin.size))
                             if fin.size > 1 else None)}
    return out


def slope(Hs, per_H, key, rng, n_boot):
    """OLS slope of ln(median of key) vs H (the median: some piles give 0),
    error from a bootstrap over the piles of each height; None if a median
    is 0."""
    def fit(groups):
        med = [float(np.median([s[key] for s in g])) for g in groups]
        if min(med) <= 0:
            return None
        return float(np.polyfit(Hs, np.log(med), 1)[0])
    best = fit(per_H) if len(Hs) >= 2 else None
    if best is None:
        return None
    boots = [fit([[g[i] for i in rng.integers(0, len(g), len(g))] for g in per_H])
             for _ in range(n_boot)]
    boots = [b for b in boots if b is not None]
    return {"slope_ln_median": best, "err": float(np.std(boots, ddof=1)),
            "n_boot_used": len(boots), "fit_H": list(Hs)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--H", type=int, nargs="+", default=[8, 16, 32, 64, 128])
    ap.add_argument("--ov", type=float, nargs="+", default=[0.0, 0.05, 0.1, 0.2])
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--n-boot", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="H = 8, 16; O_v = 0, 0.1; 3 piles")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "figures"))
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.H, args.ov, args.samples, args.n_boot = [8, 16], [0.0, 0.1], 3, 20
    t0 = time.time()
    rows, slopes = [], {}
    for ov in args.ov:
        per_H = []
        for H in args.H:
            samples = []
            for j in range(args.samples):
                ss = np.random.SeedSequence([args.seed, H, round(1e6 * ov), j])
                samples.append(one_pile(H, ov, int(ss.generate_state(1)[0])))
            per_H.append(samples)
            s = summarise(samples)
            rows.append({"H": H, "width": H, "O_v": ov, **s,
                         "per_pile": {k: [x[k] for x in samples] for k in KEYS}})
            log(f"H={H:4d} O_v={ov:<5} floor_pull median {s['floor_pull']['median']:.3g} "
                f"<ln> {s['floor_pull']['mean_ln']:.3f}  max_tension median "
                f"{s['max_tension']['median']:.3g}")
        if ov == 0:
            rng = np.random.default_rng(args.seed)
            slopes = {k: slope(args.H, per_H, k, rng, args.n_boot)
                      for k in ("floor_pull", "max_tension")}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {"description": "tension needed by a unit point overload on the top-layer middle "
                          "site, vs H (width = H, periodic), per O_v; units of the overload",
           "rows": rows, "isostatic_slopes_of_mean_ln_vs_H": slopes, "meta": meta(args, t0)}
    (out / "point_overload_size.json").write_text(json.dumps(res, indent=1))
    if not args.no_plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ax, k, lab in ((axes[0], "floor_pull", "floor pull / F"),
                           (axes[1], "max_tension", "largest bond tension / F")):
            for ov in args.ov:
                rr = [r for r in rows if r["O_v"] == ov and r[k]["mean_ln"] is not None]
                ax.errorbar([r["H"] for r in rr], [r[k]["mean_ln"] / math.log(10) for r in rr],
                            yerr=[(r[k]["sem_ln"] or 0) / math.log(10) for r in rr],
                            marker="o", capsize=3, label=f"$O_v$ = {ov:g}")
            ax.set_xlabel("H (linear axis)")
            ax.set_ylabel(f"<log10 {lab}>")
            ax.legend()
        fig.suptitle(f"unit point overload on the top layer, width = H, {args.samples} "
                     "piles per point\nmean ± s.e. of log10 over the piles with a nonzero value "
                     "(floor pull 0 on some small piles: see n_zero in the JSON)", fontsize=9)
        fig.tight_layout()
        fig.savefig(out / "point_overload_size.png", dpi=120)
    log(f"slopes (O_v = 0): {slopes}")
    log(f"wrote {out / 'point_overload_size.json'}")


if __name__ == "__main__":
    main()
