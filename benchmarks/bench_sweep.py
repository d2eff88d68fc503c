"""Benchmark of :func:`rigidity.percolation_sweep` on the periodic triangular lattice.

Run (from the repository root, with the package importable)::

    python benchmarks/bench_sweep.py                      # L = 128 .. 1024
    python benchmarks/bench_sweep.py --sizes 512 --repeats 3 --check

What is measured, for each L in a fresh subprocess (warmed up on a tiny
lattice): all ``3 L^2`` bonds of the periodic lattice in a random order (seed
``--seed``), ``--checkpoints`` evenly spaced checkpoints from 0 to all bonds;
CPU time (``time.process_time``) of the sweep, median and min over
``--repeats``, and its peak RSS above the RSS after imports, warm-up and
building the bond array (``VmHWM`` after a reset of the peak; where that
is not supported, the process's peak, an overcount).  With ``--check``,
the rows at a few checkpoints are compared with :func:`rigidity.decompose` of the same prefixes.

With ``--int32`` the bonds are built as int32 and shuffled in place (the
same order as the int64 permutation), which ``percolation_sweep`` uses
without a copy.  ``--memory`` is the memory mode: one sweep per size, int32
bonds, and besides the sweep's peak above the bonds (``+RSS``) the peak RSS of
the whole process (``peak``: imports, bonds and sweep) and the current RSS
after imports and warm-up (``base``), so ``peak - base`` is what a caller
holding the bonds as int32 needs.

Targets (one core): L = 512 (786 432 bonds, 1000 checkpoints) <= 3 s,
L = 1024 <= 15 s, L = 4096 <= 600 s and <= 2 GB.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import time

from _proc import maxrss_mb, reset_peak, status_mb

TARGET_S = {512: 3.0, 1024: 15.0, 4096: 600.0}


def _rss_mb():
    """The current RSS (MB), from /proc (the peak so far where /proc is missing)."""
    rss = status_mb("VmRSS:")
    return maxrss_mb() if rss is None else rss


def worker(L, seed, n_chk, repeats, check, int32):
    import numpy as np

    import rigidity

    rigidity.percolation_sweep((3, [(0, 1), (1, 2), (2, 0)]), [0, 3])  # warm-up
    gc.collect()
    base_mb = _rss_mb()  # current, not the peak: compiling the kernels peaks higher
    if int32:
        bonds = rigidity.triangular_lattice_bonds(L, periodic=True, dtype=np.int32)
        np.random.default_rng(seed).shuffle(bonds)  # = bonds[permutation(m)], in place
    else:
        bonds = rigidity.triangular_lattice_bonds(L, periodic=True)
        bonds = np.ascontiguousarray(bonds[np.random.default_rng(seed).permutation(len(bonds))])
    n, m = L * L, bonds.shape[0]
    at = np.linspace(0, m, n_chk).astype(np.int64)
    gc.collect()
    # the sweep's own peak: VmHWM after a reset (clear_refs; ru_maxrss is not
    # reset) above the RSS with the bonds built
    reset_ok = reset_peak()
    base = _rss_mb()
    ts = []
    for _ in range(repeats):
        gc.collect()
        t0 = time.process_time()
        r = rigidity.percolation_sweep((n, bonds), at)
        ts.append(time.process_time() - t0)
    peak_mb = maxrss_mb()  # the whole process's
    hwm = status_mb("VmHWM:")
    peak = (hwm if reset_ok and hwm is not None else peak_mb) - base
    ok = None
    if check:
        ok = True
        for c in np.linspace(0, n_chk - 1, 5).astype(int).tolist():
            d = rigidity.decompose((n, bonds[: at[c]]))
            ok &= (d.dof == r.dof[c] and d.n_clusters == r.n_clusters[c]
                   and int(d.overconstrained.sum()) == r.n_overconstrained[c]
                   and (int(d.cluster_n_sites.max()) if d.n_clusters else 0)
                   == r.largest_cluster_sites[c])
    pc = int(np.flatnonzero(r.n_redundant > 0)[0]) if (r.n_redundant > 0).any() else -1
    print(json.dumps({"L": L, "n": n, "m": m, "checkpoints": n_chk, "median": statistics.median(ts),
                      "min": min(ts), "rss_incr_mb": peak, "base_mb": base_mb,
                      "peak_mb": peak_mb, "bond_dtype": str(bonds.dtype),
                      "check": None if ok is None else bool(ok),
                      "first_redundant_at": int(at[pc]) if pc >= 0 else None,
                      "largest_final": int(r.largest_cluster_sites[-1])}))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512, 1024])
    ap.add_argument("--checkpoints", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--check", action="store_true", help="compare a few rows with decompose")
    ap.add_argument("--int32", action="store_true",
                    help="int32 bonds shuffled in place (used by the sweep without a copy)")
    ap.add_argument("--memory", action="store_true",
                    help="memory mode: --int32, one repeat, and the whole process's peak RSS")
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--_worker", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.memory:
        a.int32, a.repeats = True, 1
    if a._worker:
        return worker(a._worker, a.seed, a.checkpoints, a.repeats, a.check, a.int32)
    rows = []
    mem = "| base (MB) | peak (MB) | peak - base (MB) " if a.memory else ""
    print("| L | sites | bonds | checkpoints | CPU median (s) | min (s) | +RSS (MB) " + mem
          + "| target (s) | rows = decompose |")
    print("|" + "---|" * (12 if a.memory else 9))
    for L in a.sizes:
        cmd = [sys.executable, __file__, "--_worker", str(L), "--seed", str(a.seed),
               "--checkpoints", str(a.checkpoints), "--repeats", str(a.repeats)]
        cmd += ["--check"] if a.check else []
        cmd += ["--int32"] if a.int32 else []
        out = subprocess.run(cmd, capture_output=True, text=True, check=True,
                             env={**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(r)
        tgt = TARGET_S.get(L)
        verdict = "-" if tgt is None else f"<= {tgt:g} {'ok' if r['median'] <= tgt else 'MISSED'}"
        chk = "-" if r["check"] is None else ("yes" if r["check"] else "NO")
        mem = (f" {r['base_mb']:.0f} | {r['peak_mb']:.0f} | {r['peak_mb'] - r['base_mb']:.0f} |"
               if a.memory else "")
        print(f"| {L} | {r['n']} | {r['m']} | {r['checkpoints']} | {r['median']:.2f} "
              f"| {r['min']:.2f} | {r['rss_incr_mb']:.0f} |{mem} {verdict} | {chk} |", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
