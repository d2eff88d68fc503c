"""Benchmark: the fixed-torus count against the finite count, side by side.

Run (from the repository root)::

    python benchmarks/bench_torus.py                          # L = 256, 512, 1024
    python benchmarks/bench_torus.py --sizes 128 256 --repeats 3

For each (L, p) with p in ``--probs`` (default 0.66 and 1.0), on
``triangular_lattice(L, p, seed=--seed)`` (building it is not timed), after a
warm-up on a tiny lattice (compilation not timed): the wall time of
``rigidity.decompose(net)`` (finite count: 3 trivial motions) and of
``rigidity.decompose(net, torus=True)`` (fixed torus), median over
``--repeats`` runs each, alternating; their ratio, and the ratio of the
medians of the process CPU times (less disturbed by other load on a shared
machine than the wall times); dof and redundant bonds of
both; and, on the torus, the number of rigid clusters that wrap and the
sites of the largest one.  Goal: torus within 2x of the finite count at
L = 1024.
"""

from __future__ import annotations

import argparse
import statistics
import time

import rigidity
from rigidity import decompose, triangular_lattice


def _time(f):
    """Wall and process CPU time of one call, and its result."""
    t = time.perf_counter()
    c = time.process_time()
    res = f()
    return time.perf_counter() - t, time.process_time() - c, res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 512, 1024])
    ap.add_argument("--probs", type=float, nargs="+", default=[0.66, 1.0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    warm = triangular_lattice(8, 0.7, seed=0)
    decompose(warm)
    decompose(warm, torus=True)
    print(f"rigidity {rigidity.__version__}; median of {args.repeats} runs, seconds")
    head = (f"{'L':>5} {'p':>5} | {'finite':>8} {'torus':>8} {'ratio':>6} {'cpu':>6} | "
            f"{'dof fin':>8} {'dof tor':>8} | {'red fin':>8} {'red tor':>8} | "
            f"{'wrap':>4} {'largest':>8}")
    print(head)
    print("-" * len(head))
    for L in args.sizes:
        for p in args.probs:
            net = triangular_lattice(L, p, seed=args.seed)
            tf, tt, cf, ct = [], [], [], []
            for _ in range(args.repeats):
                a, ca, f = _time(lambda net=net: decompose(net))
                b, cb, t = _time(lambda net=net: decompose(net, torus=True))
                tf.append(a)
                tt.append(b)
                cf.append(ca)
                ct.append(cb)
            mf, mt = statistics.median(tf), statistics.median(tt)
            cpu = statistics.median(ct) / statistics.median(cf)
            wrap = int(t.wraps.sum())
            largest = int(t.cluster_n_sites.max()) if t.n_clusters else 0
            print(f"{L:>5} {p:>5.2f} | {mf:>8.2f} {mt:>8.2f} {mt / mf:>6.2f} {cpu:>6.2f} | "
                  f"{f.dof:>8} {t.dof:>8} | {f.n_redundant:>8} {t.n_redundant:>8} | "
                  f"{wrap:>4} {largest:>8}", flush=True)


if __name__ == "__main__":
    main()
