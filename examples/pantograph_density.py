"""Density of pantographs (the amplifying motif of the paper's Fig. 3) in random isostatic piles.

1. Profile: :func:`granular.observables.pantograph.motif_profile` on ``--samples`` piles
   of ``--H`` x ``--H`` (p_S = 1/2): motifs (anchor A in the layer, both
   orientations) per site, mean +- s.e. over samples, vs depth from the top.
2. vs p_S (``--ps``): the overall motif density rho (H = W = ``--H2``) and,
   on ``--piles`` piles of the same size, the growth rate gamma of
   ``ln D_y`` per layer: for every bottom bond whose response grows,
   ``layer_log_Dy[k]`` (ln of the sum of dy^2 over layer k) is fitted
   linearly in k over the upper half of the pile (k >= H/2, where the
   response spans the whole width); gamma is the mean slope over the growing
   bonds of a pile, then mean +- s.e. over piles.  Also the fraction of
   growing responses.
3. Hypothesis tested (not derived): gamma proportional to rho (each motif a
   factor-2 lever).  The script reports gamma / rho per p_S; a constant ratio
   would support it.

Usage::

    python examples/pantograph_density.py            # ~3 min
    python examples/pantograph_density.py --quick --out /tmp/pd
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from granular import TriangularPile
from granular.observables.pantograph import motif_profile


def growth_rate(H, p_S, seed):
    """Mean slope of ln(layer D_y) per layer over the growing bottom-bond
    responses of one pile, and the fraction growing."""
    pile = TriangularPile(H, p_S=p_S, seed=seed)
    k = np.arange(H)
    sel = k >= H // 2
    slopes, n_grow, n = [], 0, 0
    for b in pile.bottom_bonds().tolist():
        r = pile.response(b, streaming=True)
        n += 1
        if not r.grows:
            continue
        n_grow += 1
        y = r.layer_log_Dy[sel]
        slopes.append(np.polyfit(k[sel], y, 1)[0])
    return (float(np.mean(slopes)) if slopes else float("nan")), n_grow / n


def plot(res, path):
    """The figure, from the JSON numbers only."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    prof, scan = res["profile"], res["p_S_scan"]["rows"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.errorbar(prof["depth"], prof["mean"], prof["stderr"], fmt=".", ms=3, elinewidth=0.5)
    a1.axhline(prof["overall"], color="k", lw=0.8,
               label=f"overall {prof['overall']:.2e} +- {prof['overall_stderr']:.1e}")
    a1.set_xlabel("depth from the top (layers)")
    a1.set_ylabel("motifs per site")
    a1.set_title(f"H = W = {prof['H']}, p_S = 1/2, {prof['n_samples']} piles")
    a1.legend(fontsize=8)
    ps = np.array([r["p_S"] for r in scan])
    nan = float("nan")
    rho = np.array([r["rho"] for r in scan])
    rse = np.array([r["rho_stderr"] for r in scan])
    gam = np.array([nan if r["gamma"] is None else r["gamma"] for r in scan])
    gse = np.array([nan if r["gamma_stderr"] is None else r["gamma_stderr"] for r in scan])
    a2.errorbar(ps, rho * 1e3, rse * 1e3, fmt="o-", color="C0", label="motifs per 1000 sites")
    a2.set_ylabel("motifs per 1000 sites", color="C0")
    a2.set_xlabel("p_S")
    b2 = a2.twinx()
    b2.errorbar(ps, gam, gse, fmt="s-", color="C1")
    b2.set_ylabel(r"$\gamma$ = slope of ln(layer $D_y$) per layer", color="C1")
    b2.set_ylim(0, None)
    a2.set_title(f"H = W = {res['p_S_scan']['H']}: motif density vs growth rate")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H", type=int, default=256, help="profile pile size (H = W)")
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--H2", type=int, default=96, help="pile size of the p_S scan")
    ap.add_argument("--piles", type=int, default=6, help="piles per p_S for the growth rate")
    ap.add_argument("--ps", type=float, nargs="+",
                    default=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "figures"))
    ap.add_argument("--no-plot", action="store_true")
    a = ap.parse_args(argv)
    if a.quick:
        a.H, a.samples, a.H2, a.piles, a.ps = 32, 6, 24, 2, [0.3, 0.5, 0.7]
    t0 = time.perf_counter()
    prof = motif_profile(a.H, p_S=0.5, n_samples=a.samples, seed=a.seed)
    print(prof)
    scan = []
    for j, p in enumerate(a.ps):
        m = motif_profile(a.H2, p_S=p, n_samples=max(a.piles, 10), seed=[a.seed, 1, j])
        g = [growth_rate(a.H2, p, seed=[a.seed, 2, j, i]) for i in range(a.piles)]
        gam = np.array([x[0] for x in g])
        fr = np.array([x[1] for x in g])
        fin = np.isfinite(gam)
        row = {"p_S": p, "rho": m.overall, "rho_stderr": m.overall_stderr,
               "gamma": float(gam[fin].mean()) if fin.any() else None,
               "gamma_stderr": float(gam[fin].std(ddof=1) / np.sqrt(fin.sum()))
               if fin.sum() > 1 else None,
               "n_piles_with_growth": int(fin.sum()), "n_piles": a.piles,
               "fraction_growing": float(fr.mean())}
        row["gamma_over_rho"] = (row["gamma"] / m.overall
                                 if row["gamma"] is not None and m.overall > 0 else None)
        scan.append(row)
        print(f"p_S={p:.2f}: rho={m.overall:.4g}+-{m.overall_stderr:.2g} per site, "
              f"gamma={row['gamma']}, growing {row['fraction_growing']:.3f}, "
              f"gamma/rho={row['gamma_over_rho']}", flush=True)
    deep = prof.depth >= prof.H // 4
    res = {
        "description": "amplifying (Fig. 3) motifs per site and layer in isostatic piles; "
                       "growth rate of ln D_y per layer vs p_S",
        "command": "python examples/pantograph_density.py" + (" --quick" if a.quick else ""),
        "profile": {"H": prof.H, "width": prof.width, "n_samples": prof.n_samples, "p_S": 0.5,
                    "depth": prof.depth.tolist(), "mean": prof.mean.tolist(),
                    "stderr": prof.stderr.tolist(), "overall": prof.overall,
                    "overall_stderr": prof.overall_stderr,
                    "mean_depth_ge_H_over_4": float(prof.mean[deep].mean())},
        "p_S_scan": {"H": a.H2, "rows": scan,
                     "gamma_definition": "slope of ln(sum over layer k of dy^2) vs k, fitted "
                                         "over k >= H/2, mean over growing bottom-bond "
                                         "responses of a pile; mean +- s.e. over piles"},
        "time_s": time.perf_counter() - t0,
    }
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "pantograph_density.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    if not a.no_plot:
        plot(res, os.path.join(a.out, "pantograph_density.png"))
    print("wrote", a.out)
    return res


if __name__ == "__main__":
    main()
