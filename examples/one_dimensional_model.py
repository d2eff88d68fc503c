"""The 1D model of granular.observables.chain1d: D vs O_v (numeric vs analytic) and the exponent.

Usage: python examples/one_dimensional_model.py [--out DIR] [--quick]
"""
import argparse
import os

import numpy as np

from granular.observables.chain1d import analytic_susceptibility, fit_exponent, mean_susceptibility


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "output"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--kappa", type=float, default=1e-4)
    a = ap.parse_args(argv)
    n_pts, n_samp = (6, 8) if a.quick else (12, 40)
    O = np.geomspace(0.01, 0.5, n_pts)
    N = int(20 / np.sqrt(a.kappa * O.min())) + 100
    ms = [mean_susceptibility(o, N, n_samp, seed=i, kappa=a.kappa) for i, o in enumerate(O)]
    mean = np.array([m.mean for m in ms])
    err = np.array([m.stderr for m in ms])
    ana = analytic_susceptibility(O, a.kappa)
    print(f"kappa={a.kappa}  N={N}  samples={n_samp}")
    print(" O_v        D_num        err        D_meanfield")
    for o, m, e, d in zip(O, mean, err, ana):
        print(f"{o:9.4g}  {m:11.5g}  {e:9.3g}  {d:11.5g}")
    s, se = fit_exponent(O, mean, err)
    print(f"fitted exponent (weak overconstraints): {s:.4f} +- {se:.4f}")
    sa, _ = fit_exponent(O, ana, 0.01 * ana)
    print(f"slope of the mean-field formula on the same grid: {sa:.4f}")
    Op = np.geomspace(0.003, 0.3, n_pts)
    mp = [mean_susceptibility(o, 6000, 20 * n_samp, seed=100 + i, kappa=np.inf)
          for i, o in enumerate(Op)]
    sp_, spe = fit_exponent(Op, [m.mean for m in mp], [m.stderr for m in mp])
    print(f"fitted exponent (rigid overconstraints, kappa=inf): {sp_:.4f} +- {spe:.4f}")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.errorbar(O, mean, err, fmt="o", label=f"random chain, kappa={a.kappa:g}")
    ax.plot(O, ana, "-", label="mean field (exact uniform chain)")
    ax.errorbar(Op, [m.mean for m in mp], [m.stderr for m in mp], fmt="s",
                label="pinned overconstraints (kappa=inf)")
    ax.plot(Op, analytic_susceptibility(Op, model="pinned"), "--", label="pinned, exact mean")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("O_v")
    ax.set_ylabel("D = sum u_i^2")
    ax.set_title(f"slope {s:.3f}+-{se:.3f} (weak), {sp_:.3f}+-{spe:.3f} (pinned)")
    ax.legend(fontsize=8)
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "one_dimensional_model.png")
    fig.savefig(path, dpi=100)
    print("saved", path)


if __name__ == "__main__":
    main()
