"""Benchmark: responses of overconstrained piles, local vs whole-network solve.

Run (from the repository root, with the package installed)::

    python benchmarks/bench_pile_overconstrained.py              # H = 64, 128, 256
    python benchmarks/bench_pile_overconstrained.py --H 256 --responses 5

What is measured (wall time, one process, after a warm-up on an 8 x 8 pile):

* per H (W = H, O_v = 0.05, seed = 1): ``build`` (``TriangularPile``);
  ``decomp`` (:func:`rigidity.decompose`) and ``setup`` (the rest of
  :class:`granular.model.elastic_response.LocalSolver`: rigidity matrix and LU of the
  isostatic basis), both shared by all responses of a sample; ``first``
  (the first local response: it factors the region's stiffness matrix, also
  shared); ``local`` and ``full`` (median per response over ``--responses``
  bottom bonds, ``method="local"`` with the factors cached vs
  ``method="full"``, i.e. :func:`rigidity.solve_elastic` of the whole
  network); ``sample`` = build + decomp + setup + first, the cost of one
  sample with one response (target < 5 s at H = 256);
* ``region``: fraction of the bonds in the largest overconstrained region,
  and ``iso``: fraction of the bottom bonds that are isostatic (coloops);
* ``max|du|``: largest difference between the local and full displacements.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from granular import TriangularPile
from granular.model.elastic_response import LocalSolver
from rigidity import decompose


def _t(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def run(H, ov, n_resp, seed=1):
    t_build, pile = _t(lambda: TriangularPile(H, overconstraint=ov, seed=seed))
    net = pile.network()
    t_dec, d = _t(lambda: decompose(net))
    t_setup, solver = _t(lambda: LocalSolver(net, pile.isostatic_bonds(), pile.stiffness,
                                             decomposition=d))
    pile._local_solver = solver  # reuse it in pile.response(method="local")
    bonds = pile.bottom_bonds()[:: max(1, pile.bottom_bonds().size // n_resp)][:n_resp]
    t_first, _ = _t(lambda: pile.response(int(bonds[0])))
    loc, full, diff = [], [], 0.0
    for b in bonds:
        tl, rl = _t(lambda: pile.response(int(b)))
        tf, rf = _t(lambda: pile.response(int(b), method="full"))
        loc.append(tl)
        full.append(tf)
        diff = max(diff, float(np.abs(rl.dy - rf.dy).max()), float(np.abs(rl.dx - rf.dx).max()))
    reg = d.bond_region
    big = np.bincount(reg[reg >= 0]).max() / pile.n_bonds if d.n_regions else 0.0
    iso = float(d.isostatic[pile.bottom_bonds()].mean())
    return dict(H=H, build=t_build, decomp=t_dec, setup=t_setup, first=t_first,
                local=statistics.median(loc), full=statistics.median(full),
                sample=t_build + t_dec + t_setup + t_first, region=big, iso=iso, diff=diff)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--H", type=int, nargs="+", default=[64, 128, 256])
    ap.add_argument("--ov", type=float, default=0.05)
    ap.add_argument("--responses", type=int, default=3)
    a = ap.parse_args()
    run(8, a.ov, 1)  # warm-up (numba caches, imports)
    cols = ["H", "build", "decomp", "setup", "first", "local", "full", "sample", "region",
            "iso", "diff"]
    print(f"O_v = {a.ov}, W = H, {a.responses} responses per H (times in s)")
    print(" ".join(f"{c:>8}" for c in cols[:-1]) + f" {'max|du|':>9}")
    for H in a.H:
        r = run(H, a.ov, a.responses)
        print(f"{r['H']:>8d} " + " ".join(f"{r[c]:8.3f}" for c in cols[1:-1])
              + f" {r['diff']:9.2e}", flush=True)


if __name__ == "__main__":
    main()
