"""Pool stored spanning thresholds of two runs of ``rigidity_percolation.py`` and refit p_c.

Both runs draw their random orders from the same streams (per seed, L and sample), so where
both hold samples of one L the shorter list must be a prefix of the longer: the script checks
it and stops if not.  Sizes are taken from the base run, plus those of the second run above
the base's largest size.  Fits: ``bootstrap_fit`` of the example (p_c + a L^(-1/nu), with and
without a b/L correction, all sizes and without the smallest), 2000 resamples; and the CPU
time the fits' statistical error needs to reach +-1e-4 (``cpu_budget`` of the example, from the
per-size spread and CPU time per sample; a run that did not record CPU times gets one sample
per size timed now).

Run (from the repository root)::

    python examples/rigidity_percolation_combine.py \\
        examples/figures/rigidity_percolation.json \\
        examples/figures/rigidity_percolation_pspan1024.json \\
        examples/figures/rigidity_percolation_span_combined.json
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys

import numpy as np


def _example():
    here = os.path.dirname(os.path.abspath(__file__))
    spec = importlib.util.spec_from_file_location(
        "rigidity_percolation", os.path.join(here, "rigidity_percolation.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _sample_cpu(rp, L, seed=2025):
    """CPU seconds of one spanning sample (sample 0) at size L, measured now."""
    import time

    grid = np.round(np.linspace(0.0, 1.0, 201), 10)
    rp.sweep_sample(8, seed, 0, grid)  # compiled (or loaded) before the clock starts
    t0 = time.process_time()
    rp.sweep_sample(L, seed, 0, grid)
    return time.process_time() - t0


def combine(base, extra, n_boot=2000, seed=(2025, 99)):
    """Pooled samples and fits (a dict like the example's ``p_span`` part)."""
    rp = _example()
    for rn in extra:
        for ro in base:
            if ro["L"] == rn["L"]:
                k = min(len(rn["samples"]), len(ro["samples"]))
                if ro["samples"][:k] != rn["samples"][:k]:
                    raise SystemExit(f"L = {rn['L']}: the runs' samples differ; "
                                     "they do not share random streams")
    top = max(r["L"] for r in base)
    rows = list(base) + [r for r in extra if r["L"] > top]
    for r in rows:
        if "cpu_per_sample_s" not in r:  # a run made before CPU times were recorded
            r["cpu_per_sample_s"] = _sample_cpu(rp, r["L"])
    sizes = [r["L"] for r in rows]
    samples = [np.array(r["samples"]) for r in rows]
    out = {"sizes": sizes, "n_samples": [len(s) for s in samples],
           "mean": [float(s.mean()) for s in samples],
           "sem": [float(s.std(ddof=1) / np.sqrt(len(s))) for s in samples], "fits": []}
    rng = np.random.default_rng(list(seed))
    for sel in (slice(None), slice(1, None)):
        for corr in (False, True):
            for nu in rp.NU_VALUES:
                if corr and len(sizes[sel]) < 4:
                    continue
                f = rp.bootstrap_fit(sizes[sel], samples[sel], nu, n_boot, rng, correction=corr)
                f["sizes"] = sizes[sel]
                out["fits"].append(f)
    out["cpu_per_sample_s"] = [r["cpu_per_sample_s"] for r in rows]
    out["std"] = [float(s.std(ddof=1)) for s in samples]
    rows = [{"L": L, "std": sd, "cpu_per_sample_s": c}
            for L, sd, c in zip(sizes, out["std"], out["cpu_per_sample_s"])]
    out["cpu_budget_1e-4"] = []
    for sel in (slice(None), slice(1, None)):  # all sizes, and without the smallest
        for b in rp._budgets(rows[sel]):
            b["sizes"] = sizes[sel]
            out["cpu_budget_1e-4"].append(b)
    return out


def plot(out, path):
    """p_span(L) of the pooled samples against L^(-1/1.21), the all-size fits
    (one term, and with b / L) and Javerzat & Notarmuzi's p_c (needs matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rp = _example()
    nu = rp.NU_VALUES[0]
    L = np.array(out["sizes"], dtype=float)
    x = L ** (-1.0 / nu)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.errorbar(x, out["mean"], yerr=out["sem"], fmt="o", label="p_span(L), open lattice")
    for L_, x_, m_ in zip(out["sizes"], x, out["mean"]):
        ax.annotate(f"L={L_}", (x_, m_), fontsize=7, xytext=(4, -8), textcoords="offset points")
    xx = np.linspace(0.0, x.max() * 1.05, 200)
    for f in out["fits"]:
        if f["nu"] != nu or f["sizes"] != out["sizes"]:
            continue
        y = f["p_c"] + f["a"] * xx
        label = f"p_c + a L^(-1/{nu})"
        if f["correction"]:
            A = np.stack([np.ones_like(L), x, 1.0 / L], axis=1)
            w = 1.0 / np.array(out["sem"])
            coef = np.linalg.lstsq(A * w[:, None], np.array(out["mean"]) * w, rcond=None)[0]
            y = coef[0] + coef[1] * xx + coef[2] * xx**nu  # 1 / L = x^nu
            label += " + b/L"
        ax.plot(xx, y, lw=1, label=f"{label}: p_c = {f['p_c']:.5f} +- {f['p_c_err']:.5f}")
    ax.axhline(rp.PC_JAVERZAT_NOTARMUZI[0], color="gray", lw=0.8, ls="--",
               label="p_c = 0.6602741")
    ax.set_xlabel(f"L^(-1/{nu})")
    ax.set_ylabel("p_span")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", help="JSON of a run (its p_span part)")
    ap.add_argument("extra", help="JSON of a second run with larger sizes")
    ap.add_argument("out", help="JSON to write")
    ap.add_argument("--n-boot", type=int, default=2000)
    ap.add_argument("--plot", metavar="PNG", help="also draw the pooled p_span(L) and fits")
    args = ap.parse_args(argv)
    with open(args.base) as fh:
        base = json.load(fh)["p_span"]["per_size"]
    with open(args.extra) as fh:
        extra = json.load(fh)["p_span"]["per_size"]
    out = combine(base, extra, n_boot=args.n_boot)
    for f in out["fits"]:
        print(f["sizes"], f.get("nu"), f.get("correction"), round(f["p_c"], 5), "+-",
              round(f["p_c_err"], 5), f"chi2 {f['chi2']:.2f} / {f['dof']}")
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=1)
    if args.plot:
        plot(out, args.plot)
    return out


if __name__ == "__main__":
    sys.exit(main() and 0)
