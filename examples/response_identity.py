"""The response identity f_b = sum_i W_i dy_i^(b) (Moukarzel 1998), exactly, up to H = 2000.

For every bottom bond b of one isostatic H x H pile (perfect lattice, unit
weights, p_S = 1/2) the script checks the identity twice:

* ``precision="integer"`` (:func:`granular.observables.response_identities`):
  forces and displacements are integers in scaled units, propagated with
  multi-limb integers whose overflow is detected, so the check is exact
  (the residual is exactly 0 or the identity fails);
* ``precision="float"``: the package's float64 response (power-of-two scale
  per layer) summed in float64, on all bottom bonds for H <= --float-all
  and on --float-bonds random bottom bonds above (it costs ~1 s per bond at
  H = 2000).

Recorded per H: the cancellation factor ``sum_i W_i |dy_i| / |f_b|`` (from
the exact terms), the float64 relative residual ``|f_b - sum| / |f_b|``, the
times, and how many bonds hold exactly.  Bonds with ``f_b = 0`` (they exist
on the perfect lattice) are counted, checked (their sum must be exactly 0),
and left out of the ratios.

Usage::

    python examples/response_identity.py                 # H = 256 512 1000 2000, all bonds
    python examples/response_identity.py --budget 2400   # what made examples/figures
    python examples/response_identity.py --quick --out /tmp/ri
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from granular import TriangularPile
from granular.observables import response_identities

LN10 = math.log(10.0)


def _stats(a):
    a = np.asarray(a, dtype=float)
    if not a.size:
        return {}
    return {"min": float(a.min()), "median": float(np.median(a)), "mean": float(a.mean()),
            "max": float(a.max())}


def run_one(H, seed, float_all, float_bonds, rng, budget=None):
    t0 = time.perf_counter()
    pile = TriangularPile(H, seed=seed)
    t_build = time.perf_counter() - t0
    all_bonds = pile.bottom_bonds()
    order = all_bonds if budget is None else rng.permutation(all_bonds)
    t0 = time.perf_counter()
    ex = []
    for j in range(0, order.size, 50):   # in chunks, so that the budget can stop it
        ex += response_identities(pile, order[j: j + 50], precision="integer")
        if budget is not None and time.perf_counter() - t0 > budget:
            break
    t_int = time.perf_counter() - t0
    bonds = np.array([r.bond for r in ex])
    nz = [r for r in ex if r.force != 0]
    zero_ok = all(r.weighted_sum == 0 for r in ex if r.force == 0)
    lc = np.array([r.log_cancellation / LN10 for r in nz])
    fb = bonds if H <= float_all else np.sort(rng.choice(bonds, min(float_bonds, bonds.size),
                                                         replace=False))
    t0 = time.perf_counter()
    fl = response_identities(pile, fb, precision="float")
    t_fl = time.perf_counter() - t0
    fl_nz = [r for r in fl if r.force != 0]
    rel = np.array([r.relative_error for r in fl_nz])
    lc_f = np.array([r.log_cancellation / LN10 for r in fl_nz])
    out = {
        "H": H, "width": pile.width, "seed": seed, "n_sites": H * pile.width,
        "n_bottom_bonds": int(all_bonds.size), "n_bonds_checked": len(ex),
        "bonds_checked": "all" if len(ex) == all_bonds.size else
                         f"random subset (time budget {budget} s)",
        "n_zero_force": len(ex) - len(nz),
        "zero_force_sums_exactly_zero": bool(zero_ok),
        "integer": {"n_holds": int(sum(r.holds for r in ex)),
                    "max_abs_residual": int(max(abs(r.force - r.weighted_sum) for r in ex)),
                    "time_s": t_int, "time_per_bond_s": t_int / len(ex),
                    "log10_cancellation": _stats(lc)},
        "float64": {"n_bonds": len(fl), "bonds": "all" if H <= float_all else "random subset",
                    "time_s": t_fl, "time_per_bond_s": t_fl / max(1, len(fl)),
                    "relative_residual": _stats(rel),
                    "n_exact": int((rel == 0).sum()),
                    "log10_cancellation": _stats(lc_f)},
        "build_time_s": t_build,
        "per_bond_log10_cancellation": lc.tolist(),
        "per_bond_float_relative_residual": rel.tolist(),
        "per_bond_float_log10_cancellation": lc_f.tolist(),
    }
    return out


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    for r in res["runs"]:
        H = r["H"]
        lc = np.array(r["per_bond_log10_cancellation"])
        a1.plot(H + np.random.default_rng(0).normal(0, 15, lc.size),
                10 ** lc, ".", ms=1.5, color="0.6", rasterized=True)
        rel = np.array(r["per_bond_float_relative_residual"])
        lcf = np.array(r["per_bond_float_log10_cancellation"])
        pos = rel > 0
        a2.plot(10 ** lcf[pos], rel[pos], "o", ms=2.5, label=f"float64, H={H}")
        if (~pos).any():
            a2.plot(10 ** lcf[~pos], np.full((~pos).sum(), 1e-18), "v", ms=3, color="k",
                    alpha=0.4)
    Hs = [r["H"] for r in res["runs"]]
    up = [np.array(r["per_bond_log10_cancellation"]) for r in res["runs"]]
    a1.plot(Hs, [10 ** np.median(u[u > 3]) if (u > 3).any() else np.nan for u in up], "s-",
            label="median over the bonds with cancellation > 10^3 (growing)")
    a1.plot(Hs, [10 ** u.max() for u in up], "^-", label="max over bottom bonds")
    a1.axhline(2.0 ** 53, ls=":", color="k", label="2^53")
    a1.set_yscale("log")
    a1.set_xticks(Hs)
    a1.set_xlabel("H (= W)")
    a1.set_ylabel(r"cancellation $\sum_i W_i|\delta y_i| / f_b$")
    a1.set_title("terms of the identity (exact)")
    a1.legend(fontsize=8)
    c = np.geomspace(1, max(10 ** max(r["integer"]["log10_cancellation"]["max"]
                                      for r in res["runs"]), 10), 50)
    a2.plot(c, np.finfo(float).eps * c, "k--", lw=1, label="eps x cancellation")
    a2.axhline(1e-18, color="k", lw=0.5)
    a2.text(1.5, 2e-18, "float64 residual exactly 0 (triangles);\n"
            "integer method: exactly 0 for every bond", fontsize=7, va="bottom")
    a2.set_xscale("log")
    a2.set_yscale("log")
    top = max([max(r["per_bond_float_relative_residual"] or [1.0]) for r in res["runs"]])
    a2.set_ylim(3e-19, max(1e2, 10 * top))
    a2.set_xlabel("cancellation factor")
    a2.set_ylabel(r"$|f_b - \sum_i W_i \delta y_i| / f_b$")
    a2.set_title("residual of the identity")
    a2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H", type=int, nargs="+", default=[256, 512, 1000, 2000])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--float-all", type=int, default=512,
                    help="float64 check on every bottom bond up to this H (default 512)")
    ap.add_argument("--float-bonds", type=int, default=40,
                    help="random bottom bonds for the float64 check above --float-all")
    ap.add_argument("--budget", type=float, default=None,
                    help="seconds per H for the integer check (bonds then in random order, "
                         "stopping after the chunk of 50 that passes it); default: all bonds")
    ap.add_argument("--quick", action="store_true", help="H = 16 32 64 (seconds)")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "figures"))
    ap.add_argument("--no-plot", action="store_true")
    argv = list(sys.argv[1:] if argv is None else argv)
    a = ap.parse_args(argv)
    Hs = [16, 32, 64] if a.quick else a.H
    rng = np.random.default_rng(a.seed)
    runs = []
    for H in Hs:
        r = run_one(H, a.seed, a.float_all, a.float_bonds, rng, a.budget)
        runs.append(r)
        i, f = r["integer"], r["float64"]
        print(f"H={H}: {i['n_holds']}/{r['n_bonds_checked']} (of {r['n_bottom_bonds']}) "
              f"bonds hold exactly "
              f"({r['n_zero_force']} with f_b = 0), "
              f"integer {i['time_per_bond_s']*1e3:.3g} ms/bond; "
              f"log10 cancellation median {i['log10_cancellation'].get('median', float('nan')):.3g}"
              f" max {i['log10_cancellation'].get('max', float('nan')):.3g}; float64 on "
              f"{f['n_bonds']} bonds: {f['n_exact']} exact, max rel residual "
              f"{f['relative_residual'].get('max', float('nan')):.3g}, "
              f"{f['time_per_bond_s']*1e3:.3g} ms/bond", flush=True)
    res = {"description": "response identity f_b = sum_i W_i dy_i over the bottom bonds of "
                          "one isostatic H x H pile (lattice, unit weights, p_S = 1/2)",
           "command": "python examples/response_identity.py " + " ".join(argv or []),
           "method_integer": "exact integers (scaled units), multi-limb with overflow detection",
           "method_float64": "TriangularPile.response(precision='float') summed in float64",
           "runs": runs}
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "response_identity.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    if not a.no_plot:
        plot(res, os.path.join(a.out, "response_identity.png"))
    print("wrote", a.out)
    return res


if __name__ == "__main__":
    main()
