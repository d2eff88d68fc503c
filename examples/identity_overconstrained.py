"""Eq. (1) of Moukarzel (1998) on overconstrained piles, for every bottom bond.

``sum_ov f_ov dl_ov/dl_b' = sum_i W_i dy_i/dl_b'`` over the overconstrained
graph of ``b'`` (:func:`granular.observables.response_identities` with
``precision="float"``: the gravity forces of the elastic network, the local
elastic response to a unit mismatch on ``b'``, and a bound on the error from
the solvers' ``CHECK_RTOL``).  Per ``(H, O_v)`` and pile: how many bonds
hold, ties, the largest ``|lhs - rhs| / bound`` and relative error, and the
negative control: the isostatic form ``f_b' dl_b' = sum_i W_i dy_i`` (the
other ``ov`` terms dropped) on the bonds of a region, counted as failing
when it misses by more than the bound.  Pile ``j`` uses seed ``seed + j``.

Writes ``identity_overconstrained.json`` into ``--out`` (no figure).

Usage::

    python examples/identity_overconstrained.py
    python examples/identity_overconstrained.py --quick
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from _figure_helpers import log, meta

from granular import TriangularPile
from granular.observables import response_identities


def check(H, ov, seed):
    pile = TriangularPile(H, overconstraint=ov, seed=seed)
    t = time.time()
    res = response_identities(pile, precision="float")
    dt = time.time() - t
    solver, f = pile.local_solver(), pile.forces
    over_bound, rel, iso_fail, iso_n, iso_rel = [], [], 0, 0, []
    for r in res:
        diff = abs(r.force - r.weighted_sum)
        bound = r.tolerance * abs(r.force) if r.force != 0 else 0.0
        over_bound.append(diff / bound if bound > 0 else (0.0 if diff == 0 else np.inf))
        if abs(r.force) > 1e-8:
            rel.append(r.relative_error)
        lr = solver.solve(r.bond)
        if lr.region >= 0 and abs(r.force) > 1e-8:
            iso_n += 1
            d = abs(f[r.bond] * lr.extensions[r.bond] - r.weighted_sum)
            iso_fail += bool(d > bound)
            iso_rel.append(d / abs(r.force))
    return {"n_bonds": len(res), "n_holds": sum(r.holds is True for r in res),
            "n_ties": sum(r.holds is None for r in res),
            "n_near_zero_force": len(res) - len(rel),
            "max_error_over_bound": float(max(over_bound)),
            "max_relative_error": float(max(rel)) if rel else None,
            "relative_tolerance": {"min": float(min(r.tolerance for r in res if r.force)),
                                   "median": float(np.median([r.tolerance for r in res
                                                              if abs(r.force) > 1e-8]))},
            "isostatic_form": {"n_region_bonds": iso_n, "n_fails": iso_fail,
                               "median_relative_miss": float(np.median(iso_rel))
                               if iso_rel else None},
            "seconds": round(dt, 2)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--H", type=int, nargs="+", default=[8, 32, 128])
    ap.add_argument("--ov", type=float, nargs="+", default=[0.05, 0.2, 0.5])
    ap.add_argument("--samples", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="H = 8, 16; O_v = 0.2; 1 pile")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "figures"))
    ap.add_argument("--no-plot", action="store_true", help="(no figure is drawn)")
    args = ap.parse_args(argv)
    if args.quick:
        args.H, args.ov, args.samples = [8, 16], [0.2], 1
    t0 = time.time()
    rows = []
    for H in args.H:
        for ov in args.ov:
            for j in range(args.samples):
                r = {"H": H, "O_v": ov, "seed": args.seed + j,
                     **check(H, ov, args.seed + j)}
                rows.append(r)
                log(f"H={H} O_v={ov} seed={r['seed']}: {r['n_holds']}/{r['n_bonds']} hold, "
                    f"ties {r['n_ties']}, max err/bound {r['max_error_over_bound']:.2g}, "
                    f"max rel {r['max_relative_error']:.2g}, isostatic form fails "
                    f"{r['isostatic_form']['n_fails']}/{r['isostatic_form']['n_region_bonds']}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {"description": "Eq. (1) at O_v > 0 for all bottom bonds", "rows": rows,
           "meta": meta(args, t0)}
    (out / "identity_overconstrained.json").write_text(json.dumps(res, indent=1))
    log(f"wrote {out / 'identity_overconstrained.json'}")


if __name__ == "__main__":
    main()
