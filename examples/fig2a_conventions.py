"""How the growth rate of ln D_y at O_v = 0 depends on the model's open conventions.

The paper (Moukarzel, Phys. Rev. Lett. 81, 1634 (1998)) leaves several choices open
(``shared/reference/pile-model.md``).  For each alternative this script
measures, on isostatic piles (``W = H``), the OLS slope per layer of three
averages of ``ln D_y`` vs ``H`` (``H >= --fit-min``): ``<ln D_y>`` over all
responses, over the growing ones only, and ``ln <D_y>``, with bootstrap-over-
piles errors (see ``examples/_figure_helpers.py``), and the fraction of growing
responses at the largest ``H``.

Conventions (one row each; the first is the package default):

* ``default``: tie rule ``"coin"``, lattice geometry, perturbed bond drawn
  among all bottom bonds (upper site in layer 0).
* (a) tie rule when the load's ``F_x == 0`` exactly: ``tie="R"``, ``"L"``,
  ``"S"`` (:class:`granular.TriangularPile`; ``"S"`` makes the perfect
  lattice all-S).
* (b) geometry: ``geometry="generic"`` with ``perturbation`` 0.01 and 0.05
  (each site displaced by that amplitude times U[-1, 1] per coordinate; the
  S/R/L uniforms are those of the lattice pile of the same seed).
* (c) perturbed bond: only the vertical bottom bonds, only the inclined ones,
  or the bonds of layer ``--layer`` (default 16) instead of layer 0.
* (d) layer definition: ``D_y`` is a sum over all sites, so counting H in
  half-levels only halves the rate (reported, not measured here); the
  half-level analysis of P_h is in ``fig2b_Ph.py``.

Writes ``fig2a_conventions.json`` (+ ``.png``) in ``--out``.  Run::

    nice python examples/fig2a_conventions.py    # 15 min wall on 2 heavily shared cores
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

CONVENTIONS = [
    ("default", "coin tie, lattice, any bottom bond", {}),
    ("tie=R", "(a) tie F_x = 0 -> always R", {"tie": "R"}),
    ("tie=L", "(a) tie F_x = 0 -> always L", {"tie": "L"}),
    ("tie=S", "(a) tie F_x = 0 -> always S (all-S pile)", {"tie": "S"}),
    ("generic 0.01", "(b) generic geometry, perturbation 0.01",
     {"geometry": "generic", "perturbation": 0.01}),
    ("generic 0.05", "(b) generic geometry, perturbation 0.05",
     {"geometry": "generic", "perturbation": 0.05}),
    ("vertical bonds", "(c) only vertical bottom bonds perturbed", {"_filter": "V"}),
    ("inclined bonds", "(c) only inclined bottom bonds perturbed", {"_filter": "inclined"}),
    ("layer L", "(c) bonds of layer --layer perturbed", {"_layer": True}),
]
AVERAGES = ("mean_all", "mean_growing", "log_mean")


def run(args):
    t0 = time.time()
    brng = np.random.default_rng([args.seed, 98])
    table = []
    for name, desc, kw in CONVENTIONS:
        if args.only and name not in args.only:
            continue
        kw = dict(kw)
        filt = kw.pop("_filter", None)
        layer = args.layer if kw.pop("_layer", False) else 0
        t = time.time()
        rows = []
        for H in args.H:
            if layer >= H:
                continue
            pp = pa.study_piles("conv", H, args.piles, args.seed, args.bonds,
                                bond_filter=filt, layer=layer, **kw)
            vals, errs, reps = pa.per_height_statistics([(p[0], p[1]) for p in pp],
                                                        args.boot, brng)
            rows.append({"H": H, "n_samples": int(sum(p[0].size for p in pp)),
                         "values": vals, "errors": errs, "_reps": reps})
        sel = [r for r in rows if r["H"] >= args.fit_min]
        fits = {}
        for k in AVERAGES:
            fits[k] = pa.fit_slope([r["H"] for r in sel], [r["values"][k] for r in sel],
                                   np.column_stack([r["_reps"][k] for r in sel]))
        for r in rows:
            del r["_reps"]
        top = rows[-1]
        table.append({"convention": name, "description": desc, "fits": fits, "rows": rows,
                      "fraction_growing_top": top["values"]["fraction_growing"],
                      "fraction_growing_top_err": top["errors"]["fraction_growing"],
                      "H_top": top["H"], "seconds": round(time.time() - t, 1)})
        pa.log(f"{name:<15} " + "  ".join(
            f"{k}={pa.fmt_pm(fits[k]['slope'], fits[k].get('slope_err', math.nan), 4)}"
            for k in AVERAGES) + f"  growing@H={top['H']}: {top['values']['fraction_growing']:.3f}"
            f"  ({time.time() - t:.0f} s)")
    d = next((r for r in table if r["convention"] == "default"), None)
    half = None
    if d is not None:
        half = {k: {"slope_per_half_level": d["fits"][k]["slope"] / 2,
                    "slope_err": d["fits"][k].get("slope_err", math.nan) / 2}
                for k in AVERAGES}
    return {"study": "convention robustness of the ln D_y growth rate (O_v = 0)",
            "fit_min": args.fit_min, "layer": args.layer, "table": table,
            "half_level_units": half, **pa.meta(args, t0)}


def plot(res, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 4))
    names = [r["convention"] for r in res["table"]]
    y = np.arange(len(names))
    for j, (k, lab) in enumerate((("mean_all", r"$\langle\ln D_y\rangle$ all"),
                                  ("mean_growing", r"$\langle\ln D_y\rangle$ growing"),
                                  ("log_mean", r"$\ln\langle D_y\rangle$"))):
        s = [r["fits"][k]["slope"] for r in res["table"]]
        e = [r["fits"][k].get("slope_err", math.nan) for r in res["table"]]
        ax.errorbar(s, y + 0.2 * (j - 1), xerr=e, fmt="os^"[j], ms=4, capsize=2, label=lab)
    ax.set_yticks(y, names)
    ax.invert_yaxis()
    ax.set_xlabel(f"slope of ln $D_y$ per layer (H >= {res['fit_min']})")
    ax.set_title("Growth rate at $O_v = 0$ under alternative conventions")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--H", type=int, nargs="+", default=[32, 64, 128, 256, 512, 1000])
    ap.add_argument("--piles", type=int, default=16)
    ap.add_argument("--bonds", type=int, default=32)
    ap.add_argument("--layer", type=int, default=16)
    ap.add_argument("--fit-min", dest="fit_min", type=int, default=128)
    ap.add_argument("--boot", type=int, default=300)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--only", nargs="*", default=None, help="run only these conventions")
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.H, args.piles, args.bonds, args.layer = [8, 12, 16, 24], 3, 4, 2
        args.fit_min, args.boot = 12, 20
    pa.ensure_out(args.out)
    res = run(args)
    path = os.path.join(args.out, "fig2a_conventions.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, indent=1)
    pa.log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, "fig2a_conventions.png")
        plot(res, png)
        pa.log(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
