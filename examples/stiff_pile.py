"""The stiff limit on the triangular pile: the overconstraint density O_v(I) goes to 0 as I grows.

:func:`granular.observables.stiff_limit.overconstraint_sweep` on ``--samples`` piles of
``--H`` x ``--H`` sites (all three lower contacts candidates, radii ``(1 +
dR u)/2``, ``u ~ U[-1, 1]``, on the lattice positions; unit weights;
push-only contacts of stiffness ``lambda``), swept over

    I = lambda k dR / (w H)      (k = 1, w = 1 the site weight, H the height;
                                  the pile's width is H too),

plus the rigid limit (``I = inf``, :func:`rigidity.rigid_limit`).
``O_v = n_redundant / N``: redundant active contacts (pebble game, floor
pinned) per pile site; mean +- s.e. over samples.  Also the excess of
active contacts over the isostatic count, ``(n_active - 2N)/N`` (not O_v:
it also counts the contacts that floppy sites lack, with a minus sign), and
the floppy modes (sites left with one contact).  The figure has O_v (left)
and the excess (right) on separate axes.

Usage::

    python examples/stiff_pile.py                  # H = 8, 16, 24; 6 samples each
    python examples/stiff_pile.py --quick --out /tmp/sp
    python examples/stiff_pile.py --H 16 --samples 2 --dR 0.05

Every finished sample is written at once to ``OUT/stiff_pile.H<H>.samples.json``
(``OUT/stiff_pile.samples.json`` for a single ``--H``; atomic rename); ``--resume`` reuses the
samples found there for the same
parameters instead of recomputing them.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time

import numpy as np

from granular.observables.stiff_limit import StiffPileResult, overconstraint_sweep


def _finite(x):
    return "inf" if isinstance(x, float) and math.isinf(x) else x


def _load_samples(path, key):
    """Finished samples of an earlier run with the same parameters (``key``)."""
    if not os.path.exists(path):
        return []
    with open(path) as fh:
        old = json.load(fh)
    if old.get("key") != key:
        raise SystemExit(f"{path} holds samples of other parameters {old.get('key')}; "
                         "use another --out or delete it")
    return [tuple(StiffPileResult(**{k: (math.inf if v == "inf" else v) for k, v in r.items()})
                  for r in rs) for rs in old["samples"]]


def _save_samples(path, key, runs):
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump({"key": key, "samples": [[{k: _finite(v) for k, v in
                                              dataclasses.asdict(r).items()} for r in rs]
                                            for rs in runs]}, fh)
    os.replace(tmp, path)


def _sweep_H(a, H, Is):
    """Samples for one pile height (resumable), then their table rows."""
    spath = os.path.join(a.out, "stiff_pile.samples.json" if len(a.H) == 1
                         else f"stiff_pile.H{H}.samples.json")
    key = {"H": H, "dR": a.dR, "I": [_finite(float(x)) for x in Is], "seed": a.seed}
    runs = _load_samples(spath, key)[:a.samples] if a.resume else []
    if runs:
        print(f"H = {H}: {len(runs)} finished sample(s) reused from {spath}")
    for s in range(len(runs), a.samples):
        t = time.perf_counter()
        rs = overconstraint_sweep(H, Is, dR=a.dR, seed=[a.seed, s])
        runs.append(rs)
        _save_samples(spath, key, runs)
        print(f"H = {H}, sample {s}: " + " ".join(f"{r.O_v:.3f}" for r in rs)
              + f"  ({time.perf_counter() - t:.0f} s)", flush=True)
    O = np.array([[r.O_v for r in rs] for rs in runs])
    ex = np.array([[r.excess for r in rs] for rs in runs])
    fl = np.array([[r.n_floppy for r in rs] for rs in runs])
    n = O.shape[0]
    se = O.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(O.shape[1], np.nan)
    rows = []
    for j, I in enumerate(Is):
        rows.append({"H": H, "I": "inf" if math.isinf(I) else I,
                     "scale": "inf" if math.isinf(I) else runs[0][j].scale,
                     "O_v_mean": float(O[:, j].mean()),
                     "O_v_stderr": None if n < 2 else float(se[j]),
                     "O_v_samples": O[:, j].tolist(),
                     "excess_mean": float(ex[:, j].mean()),
                     "n_floppy_mean": float(fl[:, j].mean()),
                     "n_active_mean": float(np.mean([rs[j].n_active for rs in runs])),
                     "n_redundant_samples": [rs[j].n_redundant for rs in runs],
                     "max_relative_residual": max(rs[j].relative_residual for rs in runs)})
        print(f"H = {H}, I={I:g}: O_v = {O[:, j].mean():.4f} +- {se[j]:.4f}, "
              f"(n_active-2N)/N = {ex[:, j].mean():.4f}, floppy {fl[:, j].mean():.1f}")
    return runs, O, ex, se, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H", type=int, nargs="+", default=[8, 16, 24],
                    help="pile heights (W = H), one curve each")
    ap.add_argument("--samples", type=int, default=6)
    ap.add_argument("--dR", type=float, default=0.1)
    ap.add_argument("--I", type=float, nargs="+",
                    default=[0.03, 0.1, 0.3, 1, 3, 10, 30, 100, 1000])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "figures"))
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--resume", action="store_true",
                    help="reuse the finished samples in OUT/stiff_pile*.samples.json")
    argv = list(sys.argv[1:] if argv is None else argv)
    a = ap.parse_args(argv)
    if a.quick:
        a.H, a.samples, a.I = [6], 2, [0.01, 1, 100]
    Is = list(a.I) + [math.inf]
    t0 = time.perf_counter()
    os.makedirs(a.out, exist_ok=True)
    per_H = {H: _sweep_H(a, H, Is) for H in a.H}
    rows = [r for H in a.H for r in per_H[H][4]]
    first = per_H[a.H[0]][0][0][0]
    res = {"description": "overconstraint density O_v(I) of a polydisperse triangular pile "
                          "with push-only contacts (granular.observables.stiff_limit)",
           "command": "python examples/stiff_pile.py " + " ".join(argv),
           "definition": "I = lambda k dR / (w H), k = 1, w = 1 the site weight; "
                         "O_v = n_redundant / N (pebble game on the active contacts, floor "
                         "pinned), N = H x H sites (width = H); excess = (n_active - 2N)/N",
           "H": a.H, "n_candidates": {H: per_H[H][0][0][0].n_candidates for H in a.H},
           "width": "width = H", "dR": a.dR, "n_samples": a.samples, "rows": rows,
           "time_s": time.perf_counter() - t0, "first_method": first.method}
    with open(os.path.join(a.out, "stiff_pile.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    if not a.no_plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4))
        If = np.array(Is[:-1])
        x_inf = If.max() * 10
        for c, H in enumerate(a.H):
            _, O, ex, se, _ = per_H[H]
            col = f"C{c}"
            n = O.shape[0]
            ax.errorbar(If, O[:, :-1].mean(axis=0), se[:-1], fmt="o-", color=col, ms=4,
                        label=f"H = width = {H}")
            ax.errorbar([x_inf], [O[:, -1].mean()], [se[-1]], fmt="*", ms=10, color=col)
            ex_se = ex.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(ex.shape[1], np.nan)
            bx.errorbar(If, ex[:, :-1].mean(axis=0), ex_se[:-1], fmt="s--", ms=3, color=col,
                        label=f"H = width = {H}")
            bx.errorbar([x_inf], [ex[:, -1].mean()], [ex_se[-1]], fmt="*", ms=10, color=col)
        for z in (ax, bx):
            z.plot([], [], "k*", ms=10, label=r"rigid limit ($I = \infty$, drawn at right)")
            z.axhline(0, color="k", lw=0.5)
            z.set_xscale("log")
            z.set_xlabel(r"$I = \lambda k\, \delta R / (w H)$  (w = 1: site weight)")
            z.legend(fontsize=7)
        ax.set_ylabel(r"$O_v$ = redundant active contacts / N")
        ax.set_title(f"stiff pile: $O_v(I)$, dR = {a.dR}, {a.samples} samples per H",
                     fontsize=10)
        bx.set_ylabel(r"$(n_{active} - 2N)/N$")
        bx.set_title("excess active contacts per site (not $O_v$)", fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "stiff_pile.png"), dpi=90)
        plt.close(fig)
    print("wrote", a.out)
    return res


if __name__ == "__main__":
    main()
