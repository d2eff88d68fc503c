"""The 1D model of :mod:`granular.observables.chain1d`: D vs O_v, its regimes and exponents.

Three sweeps of the random chain (unit springs, a ground spring of stiffness
``kappa`` on each site with probability O_v, ``u_0 = 1``, ``D = sum u_i^2``):

* **weak overconstraints** (``kappa = --kappa``, default 1e-4, O_v = 0.01 .. 0.5,
  so ``kappa << O_v``): D follows the mean-field chain, ``D ~ O_v^(-1/2)``;
* **strong overconstraints at finite kappa** (``kappa = --kappa-strong``,
  default 1, O_v = 0.001 .. 0.03, so ``O_v << kappa``): the O_v -> 0 limit of a
  chain with a fixed ground stiffness, ``D ~ O_v^(-1)``;
* **pinned** (``kappa = inf``, O_v = 0.003 .. 0.3), with its exact mean
  ``<D> = (2/p - 3 - p ln p/(1 - p))/6``.

Each point is the mean of independent chains with its standard error; the
exponents are weighted least-squares slopes of ln D vs ln O_v with their
standard errors (:func:`granular.observables.chain1d.fit_exponent`); the
slope of the analytic curve on the same grid is given beside each.  Writes
``one_dimensional_model.json`` (every plotted number, the fits, the
parameters, the command) and ``one_dimensional_model.png`` in ``--out``
(default ``examples/figures``; run from the repository root).

Usage::

    python examples/one_dimensional_model.py              # examples/figures (about 15 s)
    python examples/one_dimensional_model.py --quick --out /tmp/1d
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _figure_helpers import jsonable, meta, pyplot  # noqa: E402

from granular.observables.chain1d import (  # noqa: E402
    analytic_susceptibility,
    fit_exponent,
    mean_susceptibility,
)


def sweep(O, N, n_samp, kappa, seed0):
    ms = [mean_susceptibility(o, N, n_samp, seed=seed0 + i, kappa=kappa) for i, o in enumerate(O)]
    mean = np.array([m.mean for m in ms])
    err = np.array([m.stderr for m in ms])
    s, se = fit_exponent(O, mean, err)
    return {"kappa": kappa, "n_sites": int(N), "n_samples": int(n_samp),
            "O_v": O, "D_mean": mean, "D_stderr": err,
            "fit": {"slope": s, "slope_stderr": se, "O_v_min": float(O.min()),
                    "O_v_max": float(O.max())}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--kappa", type=float, default=1e-4, help="ground stiffness, weak regime")
    ap.add_argument("--kappa-strong", type=float, default=1.0,
                    help="ground stiffness of the finite-kappa O_v -> 0 sweep")
    a = ap.parse_args(argv)
    t0 = time.time()
    n_pts, n_samp = (6, 8) if a.quick else (12, 40)

    O = np.geomspace(0.01, 0.5, n_pts)
    weak = sweep(O, int(20 / np.sqrt(a.kappa * O.min())) + 100, n_samp, a.kappa, 0)
    ana = analytic_susceptibility(O, a.kappa)
    weak["D_mean_field"] = ana
    weak["fit"]["mean_field_slope_on_grid"] = fit_exponent(O, ana, 0.01 * ana)[0]

    Os = np.geomspace(0.001, 0.03, n_pts)
    strong = sweep(Os, int(30 / Os.min()) + 100, 4 * n_samp, a.kappa_strong, 200)

    Op = np.geomspace(0.003, 0.3, n_pts)
    pinned = sweep(Op, 6000, 20 * n_samp, np.inf, 100)
    anp = analytic_susceptibility(Op, model="pinned")
    pinned["D_pinned_exact"] = anp
    pinned["fit"]["pinned_exact_slope_on_grid"] = fit_exponent(Op, anp, 0.01 * anp)[0]
    pinned["kappa"] = "inf"

    for name, r in (("weak (kappa << O_v)", weak), ("strong, finite kappa (O_v << kappa)", strong),
                    ("pinned (kappa = inf)", pinned)):
        f = r["fit"]
        print(f"{name}: kappa={r['kappa']} N={r['n_sites']} samples={r['n_samples']}  "
              f"slope {f['slope']:.4f} +- {f['slope_stderr']:.4f}")
        for o, m, e in zip(r["O_v"], r["D_mean"], r["D_stderr"]):
            print(f"   O_v={o:9.4g}  D={m:11.5g} +- {e:9.3g}")
    print(f"mean-field slope on the weak grid: {weak['fit']['mean_field_slope_on_grid']:.4f}")
    print("exact pinned slope on the pinned grid: "
          f"{pinned['fit']['pinned_exact_slope_on_grid']:.4f}")

    res = {"description": "1D chain model (granular.observables.chain1d): mean D = sum u_i^2 "
                          "vs O_v in three regimes; fits are weighted LSQ slopes of ln D vs ln O_v",
           "weak": weak, "strong_finite_kappa": strong, "pinned": pinned, "meta": meta(a, t0)}
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "one_dimensional_model.json")
    with open(path, "w") as fh:
        json.dump(jsonable(res), fh, indent=1)
    print("saved", path)

    plt = pyplot()
    if plt is None:
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    fw, fs, fp = weak["fit"], strong["fit"], pinned["fit"]
    ax.errorbar(O, weak["D_mean"], weak["D_stderr"], fmt="o", ms=4,
                label=f"kappa={a.kappa:g} (kappa << O_v): slope "
                      f"{fw['slope']:.3f}±{fw['slope_stderr']:.3f}")
    ax.plot(O, ana, "-", color="C0", lw=1, label="mean field, exact uniform chain")
    ax.errorbar(Os, strong["D_mean"], strong["D_stderr"], fmt="^", ms=4, color="C2",
                label=f"kappa={a.kappa_strong:g} (O_v << kappa): slope "
                      f"{fs['slope']:.3f}±{fs['slope_stderr']:.3f}")
    ax.errorbar(Op, pinned["D_mean"], pinned["D_stderr"], fmt="s", ms=4, color="C1",
                label=f"kappa=inf (pinned): slope {fp['slope']:.3f}±{fp['slope_stderr']:.3f}")
    ax.plot(Op, anp, "--", color="C1", lw=1, label="pinned, exact mean")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("O_v (probability of a ground spring per site)")
    ax.set_ylabel("mean D = sum_i u_i^2")
    ax.set_title("1D chain: D ~ O_v^-1/2 only while kappa << O_v", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(a.out, "one_dimensional_model.png")
    fig.savefig(path, dpi=110)
    print("saved", path)
    return res


if __name__ == "__main__":
    main()
