"""LAMMPS-settled piles: time of the static contact solve, and agreement with LAMMPS.

Run (from the repository root)::

    python benchmarks/bench_lammps_piles.py                      # the stored test piles
    python benchmarks/bench_lammps_piles.py --dir DIR --methods block active-set
    python benchmarks/bench_lammps_piles.py --settle --kn 1e3 1e6 --W 16 --nrow 16

Piles: the settled states written by ``examples/lammps_piles.py`` (``DIR/*.json``
with their dumps; default ``tests/data/lammps_piles``), or, with ``--settle``, piles
settled now by LAMMPS (its wall time is reported too).  Per pile and method of
:func:`rigidity.solve_unilateral`: the median time of ``--repeats`` runs (after one
untimed warm-up solve, so numba compilation is not timed), iterations and
factorisations, and whether the active set equals LAMMPS's contacts (force above the
tolerance ``tau`` of ``examples/lammps_piles.py``, ties excluded) and the relative
force difference.  The machine may be shared: compare ratios within one run.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rigidity import solve_unilateral

ROOT = Path(__file__).resolve().parent.parent


def _example():
    spec = importlib.util.spec_from_file_location("_example_lammps_piles",
                                                  ROOT / "examples" / "lammps_piles.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def bench_pile(ex, prefix, methods, repeats):
    pile = ex.read_settled(prefix)
    ref = ex.compare(pile)  # tau, ties, the DEM contacts
    kn, net = pile.kn, pile.network
    signed = np.where(pile.dem_forces > 0, pile.dem_forces, kn * pile.mismatch)
    tie = np.abs(signed) <= ref["tau"]
    dem = pile.dem_forces > ref["tau"]
    rows = []
    for method in methods:
        times, st = [], None
        for _ in range(repeats):
            t0 = time.perf_counter()
            st = solve_unilateral(net, kn, pile.mismatch, pile.loads, method=method)
            times.append(time.perf_counter() - t0)
        rows.append({
            "pile": Path(prefix).name, "kn": kn, "n_free": pile.n_free,
            "n_candidates": int(net.n_bonds), "method": method, "ran": st.method,
            "seconds": statistics.median(times), "iterations": int(st.iterations),
            "factorizations": int(st.factorizations),
            "same_contacts": bool(np.array_equal(st.active[~tie], dem[~tie])),
            "n_ties": int(tie.sum()),
            "force_diff": float(np.abs(st.forces - pile.dem_forces).max()
                                / pile.dem_forces.max()),
            "lammps_seconds": pile.params.get("lammps_seconds"),
        })
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", default=str(ROOT / "tests" / "data" / "lammps_piles"))
    ap.add_argument("--settle", action="store_true", help="settle new piles with LAMMPS")
    ap.add_argument("--kn", type=float, nargs="+", default=[1e3, 1e4, 1e5, 1e6])
    ap.add_argument("--W", type=int, default=16)
    ap.add_argument("--nrow", type=int, default=16)
    ap.add_argument("--poly", type=float, default=0.1)
    ap.add_argument("--methods", nargs="+", default=["block", "active-set"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    ex = _example()
    if a.settle:
        work = Path(tempfile.mkdtemp(prefix="bench_lammps_piles_"))
        prefixes = []
        for kn in a.kn:
            p = work / f"pile_kn{kn:.0e}".replace("+", "")
            ex.settle(kn, p, W=a.W, nrow=a.nrow, poly=a.poly, seed=1)
            prefixes.append(str(p))
    else:
        prefixes = sorted(str(p)[:-5] for p in Path(a.dir).glob("*.json"))
    first = ex.read_settled(prefixes[0])  # warm-up: numba compilation
    solve_unilateral(first.network, first.kn, first.mismatch, first.loads)
    rows = []
    print(f"{'pile':28s} {'N':>4s} {'cand':>5s} {'method':11s} {'s':>7s} {'iter':>5s} "
          f"{'fact':>5s} same  {'df/f':>8s}  LAMMPS s")
    for p in prefixes:
        for r in bench_pile(ex, p, a.methods, a.repeats):
            rows.append(r)
            ls = r["lammps_seconds"]
            print(f"{r['pile']:28s} {r['n_free']:4d} {r['n_candidates']:5d} {r['method']:11s} "
                  f"{r['seconds']:7.3f} {r['iterations']:5d} {r['factorizations']:5d} "
                  f"{'yes' if r['same_contacts'] else 'NO ':4s} {r['force_diff']:8.1e}  "
                  f"{'' if ls is None else f'{ls:.1f}'}", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0 if all(r["same_contacts"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
