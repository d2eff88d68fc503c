"""Robustness and speed of :func:`rigidity.solve_unilateral` on degenerate lattice stiff piles.

The stiff piles of :mod:`granular.observables.stiff_limit` (lattice positions, radii the
only disorder: many equal gaps, loads along bond lines) are the hardest
degenerate inputs we know for the active-set method (degenerate cycling is
possible on them; see the changelog).  For every seed and every I this solves the
same problem cold with each method and prints one row per solve, then a
summary: how many solves did not terminate (``ConvergenceError``), whether
the methods agree on the active contacts and the forces, the largest
relative residual and the total time per method.

Usage::

    python benchmarks/bench_stiff_pile.py                    # H = 16, 8 seeds, 10 I values
    python benchmarks/bench_stiff_pile.py --H 8 --seeds 3 --I 1 100

Times are wall-clock seconds of one cold solve (the machine may be shared:
compare the two methods within one run).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from granular.observables.stiff_limit import stiff_pile_problem
from rigidity import solve_unilateral
from rigidity.exceptions import ConvergenceError

METHODS = ("active-set", "block")


def run(a):
    rows = []
    net, k, eps, F, _ = _args(4, a.dR, 0, 1.0)  # compile (numba) outside the timings
    for m in METHODS:
        solve_unilateral(net, k, eps, F, 10.0, method=m)
    for seed in range(a.seeds):
        net, k, eps, F, _ = _args(a.H, a.dR, [0, seed], 1.0)
        for I in a.I:
            lam = I * a.H / a.dR  # I = lambda k dR / (W H), k = W = 1
            row = {"seed": seed, "I": I}
            states = {}
            for m in METHODS:
                t = time.perf_counter()
                try:
                    st = solve_unilateral(net, k, eps, F, lam, method=m, maxiter=a.maxiter)
                except ConvergenceError as exc:
                    row[m] = {"time": time.perf_counter() - t, "error": str(exc)}
                    continue
                states[m] = st
                row[m] = {"time": time.perf_counter() - t, "iterations": st.iterations,
                          "n_redundant": st.n_redundant,
                          "relative_residual": st.relative_residual,
                          "degeneracy_lps": st.degeneracy_lps}
            if len(states) == 2:
                f0, f1 = (np.asarray(states[m].forces) for m in METHODS)
                row["same_active"] = bool(np.array_equal(states["block"].active,
                                                         states["active-set"].active))
                row["force_diff"] = float(np.abs(f0 - f1).max() / max(f0.max(), 1e-300))
            rows.append(row)
            cells = []
            for m in METHODS:
                r = row[m]
                cells.append(f"{r['time']:.2f} | " + ("FAILED | | " if "error" in r else
                             f"{r['iterations']} | {r['n_redundant']} | "))
            print(f"| {seed} | {I:g} | " + "".join(cells)
                  + f"{row.get('same_active', '—')} | {row.get('force_diff', float('nan')):.1e} |",
                  flush=True)
    return rows


def _args(H, dR, seed, k):
    pile, _, eps, F = stiff_pile_problem(H, H, dR, seed)
    return pile.network(), k, eps, F, pile


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--dR", type=float, default=0.1)
    ap.add_argument("--I", type=float, nargs="+",
                    default=[1e-3, 1e-2, 0.1, 1, 3, 10, 30, 100, 300, 1000])
    ap.add_argument("--maxiter", type=int, default=200000)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    print(f"stiff piles H = W = {a.H}, dR = {a.dR}, seeds [0, 0..{a.seeds - 1}], cold solves")
    print("| seed | I | active-set s | iterations | redundant | block s | iterations | "
          "redundant | same active | max rel. force diff |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|")
    rows = run(a)
    print()
    for m in METHODS:
        ok = [r[m] for r in rows if "error" not in r[m]]
        print(f"{m}: {len(rows) - len(ok)} of {len(rows)} solves failed; total "
              f"{sum(r[m]['time'] for r in rows):.1f} s; max relative residual "
              f"{max((r['relative_residual'] for r in ok), default=float('nan')):.1e}; "
              f"degeneracy LPs {sum(r['degeneracy_lps'] for r in ok)}")
    both = [r for r in rows if "same_active" in r]
    print(f"both methods finished: {len(both)}; same active contacts in "
          f"{sum(r['same_active'] for r in both)}; max rel. force difference "
          f"{max((r['force_diff'] for r in both), default=float('nan')):.1e}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0 if all("error" not in r[m] for r in rows for m in METHODS) else 1


if __name__ == "__main__":
    sys.exit(main())
