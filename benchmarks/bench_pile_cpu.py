"""CPU-time benchmark of the isostatic pile: the kernels alone and the public calls.

Run (from the repository root)::

    python benchmarks/bench_pile_cpu.py                 # H = W = 2000 and 500
    python benchmarks/bench_pile_cpu.py --H 1000 --repeats 9 --json out.json

For each H (W = H, seed 0): the minimum over ``--repeats`` calls of the
process CPU time (``time.process_time``: less sensitive than wall time to
other jobs on a shared machine, though shared caches still inflate it) of
the draw of the uniforms' classes (``draw_codes``), the build kernel alone
(preallocated outputs), the full-field response kernel alone (bond ``(site
0, LL)``, with ``dx``, ``dy`` written layer by layer), ``TriangularPile(H)``,
``pile.response(0)`` (full field) and the two together; the response kernel
also without the physical field (mantissas only) and streaming (no per-site
stores); the minor page faults of build + response (minimum over the calls)
and the CPU time and faults of the first build + response at that size in
the process (run one size alone for a fresh heap).  Point
``PYTHONPATH`` at another tree to compare commits side by side.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time

import numpy as np

from granular import TriangularPile
from granular.model import _lattice_kernels as K

try:
    from granular.model import _lattice_response as P
except ImportError:   # trees before the response kernels had their own module
    P = K


def cpu_min(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def minor_faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def faults_min(fn, repeats):
    """Minimum over ``repeats`` calls of the minor page faults of ``fn()``."""
    best = None
    for _ in range(repeats):
        f = minor_faults()
        fn()
        f = minor_faults() - f
        best = f if best is None else min(best, f)
    return best


def bench(H, repeats):
    W, N = H, H * H
    t, f = time.process_time(), minor_faults()
    TriangularPile(H, seed=0).response(0)    # the first call at this size in this process
    first, first_faults = time.process_time() - t, minor_faults() - f
    codes = np.empty(N, np.int8)    # the classes of the uniforms of seed 0 (as TriangularPile)
    K.draw_codes(np.random.default_rng(0), N, 0.5, 0.75, codes)
    cfg, forces, floor = np.empty(N, np.int8), np.empty(2 * N), np.empty((W, 2))
    e0, f0, w = np.zeros(0, bool), np.zeros(0, np.int64), np.ones(1)
    pile = TriangularPile(H, seed=0)
    conf = pile._config
    MX, MY = np.zeros((H + 1) * W), np.zeros((H + 1) * W)
    ex = np.zeros(H, np.int64)
    dx, dy = np.zeros((H + 1) * W), np.zeros((H + 1) * W)
    s1, s2, s3 = np.zeros(H), np.zeros(H), np.zeros(H)
    e1 = np.zeros(0)
    z, hl, ed, hm = (np.zeros((0, 1), np.int64), np.zeros(0, np.int64), np.array([0.0, 1.0]),
                     np.zeros((0, 6), np.int64))
    return {
        "H": H, "W": W, "repeats": repeats,
        "draw_codes": cpu_min(lambda: K.draw_codes(np.random.default_rng(0), N, 0.5, 0.75, cfg),
                              repeats),
        "build_kernel": cpu_min(lambda: K.build_kernel(H, W, codes, e0, f0, w, cfg, forces,
                                                       floor, 0), repeats),
        "response_kernel_full": cpu_min(lambda: P.response_kernel(
            H, W, conf, 0, 1, 1.0, True, True, MX, MY, ex, s1, s2, s3, hl, ed, z, z, hm,
            dx, dy), repeats),
        "response_kernel_mantissas": cpu_min(lambda: P.response_kernel(
            H, W, conf, 0, 1, 1.0, True, True, MX, MY, ex, s1, s2, s3, hl, ed, z, z, hm,
            e1, e1), repeats),
        "response_kernel_streaming": cpu_min(lambda: P.response_kernel(
            H, W, conf, 0, 1, 1.0, True, False, e1, e1, ex, s1, s2, s3, hl, ed, z, z, hm,
            e1, e1), repeats),
        "TriangularPile": cpu_min(lambda: TriangularPile(H, seed=0), repeats),
        "response_full": cpu_min(lambda: pile.response(0), repeats),
        "build_plus_response": cpu_min(lambda: TriangularPile(H, seed=0).response(0), repeats),
        "build_plus_response_faults": faults_min(lambda: TriangularPile(H, seed=0).response(0),
                                                 repeats),
        "first_build_plus_response": first, "first_faults": first_faults,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--H", type=int, nargs="+", default=[2000, 500])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--json", help="write the results to this file")
    a = ap.parse_args(argv)
    TriangularPile(8, seed=0).response(0)          # compile or load the cache, not timed
    res = {"load_average": list(os.getloadavg()), "cpus": os.cpu_count(),
           "sizes": [bench(H, a.repeats) for H in a.H]}
    keys = ("draw_codes", "build_kernel", "response_kernel_streaming",
            "response_kernel_mantissas", "response_kernel_full", "TriangularPile",
            "response_full", "build_plus_response", "first_build_plus_response")
    print("minimum CPU seconds over", a.repeats, "calls; load average",
          " ".join(f"{x:.1f}" for x in res["load_average"]))
    for r in res["sizes"]:
        print(f"H = W = {r['H']}:")
        for k in keys:
            print(f"  {k:>28} {r[k]:.5f}")
        print(f"  {'minor page faults':>28} {r['build_plus_response_faults']} "
              f"(first call: {r['first_faults']})")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
