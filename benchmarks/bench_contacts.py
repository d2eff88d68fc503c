"""Unilateral contacts: speed of ``solve_unilateral``, block vs single-pivot.

Run (from the repository root)::

    python benchmarks/bench_contacts.py                          # 300, 3000, 10^4 disks
    python benchmarks/bench_contacts.py --n 300 --repeats 3 --json out.json

Packings: the layered polydisperse piles of ``examples/isostatic_transition.py``
(:func:`rigidity.testing.strategies.layered_packing`, walls and floor
pinned, ``gapped=True``, polydispersity 0.05, jitter 0.02, gravity ``-r^2``,
``k = 1``) with about ``n`` free disks; the candidate margin is ``--margin``
(default 0.3: at 0.2 the larger piles of seed 0 have disks that no push can
hold, i.e. no equilibrium).  Scales ``lambda = I <f_L> / <|eps|>`` as in the
example, ``f_L`` the forces of :func:`rigidity.rigid_limit`.

The LP alone: ``rigid_limit`` with each ``--lp-method`` (default both
``highs-ds`` and ``highs-ipm``; median of ``--repeats``, after a warm-up call
on a tiny packing so that numba compilation is not timed), its active count,
``n_redundant`` and, against the first method, whether the active sets are
identical and the max relative force difference.  ``--I`` with no value
runs the LP comparison only::

    python benchmarks/bench_contacts.py --n 300 3000 --I --repeats 3

Per (n, I): for each method, the median time of ``--repeats`` runs (one
when a run exceeds 5 s), iterations, sparse factorisations, pebble games,
whether the LP ran, the relative residual and ``max_b |f_b - f_ref_b| /
max |f_ref|`` against the reference forces (the ``"active-set"`` result
when it ran, else the cold block result; both pass the same KKT test).
Methods: ``active-set`` (the single-pivot method from the LP vertex, the
previous implementation), ``block`` (cold start: all contacts closed) and
``block warm`` (started from the active set of the previous, smaller I of
the sweep: a sweep's cost per point).  ``active-set`` is skipped when its
predicted time (the previous size's, times the bond ratio to the power 2)
exceeds ``--time-limit``, or above ``--old-max-bonds`` contacts.  The
machine may be shared: timings are medians from one run, compare the
ratios.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time

import numpy as np

from rigidity import rigid_limit, solve_unilateral
from rigidity.testing.strategies import layered_packing


def packing(n, seed, margin):
    cols = max(4, int(round(math.sqrt(n))) + 2)
    layers = max(1, int(round(n / (cols - 2))))
    p = layered_packing(layers, cols, seed=seed, polydispersity=0.05, jitter=0.02,
                        margin=margin, periodic=False, gapped=True)
    return p.network, np.asarray(p.mismatch), np.asarray(p.loads)


def timed(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if times[0] > 5.0:
            break
    return out, statistics.median(times)


def rel(f, ref):
    s = float(np.abs(ref).max())
    return float(np.abs(f - ref).max()) / s if s > 0 else float(np.abs(f).max())


def run(args):
    rows, prev_old = [], None
    rigid_limit(*packing(10, args.seed, args.margin))  # compile (numba) before timing
    for n in args.n:
        net, eps, F = packing(n, args.seed, args.margin)
        n_free = int((~net.is_pinned).sum())
        print(f"\n{n_free} free disks, {net.n_bonds} candidate contacts", flush=True)
        lps, rl = {}, None
        for meth in args.lp_method:
            st, t = timed(lambda: rigid_limit(net, eps, F, lp_method=meth), args.repeats)
            rl = st if rl is None else rl
            same = bool(np.array_equal(np.asarray(st.active), np.asarray(rl.active)))
            diff = rel(np.asarray(st.forces), np.asarray(rl.forces))
            lps[meth] = dict(time=t, method=st.method, iterations=st.iterations,
                             n_active=int(st.active.sum()), n_redundant=st.n_redundant,
                             same_active=same, force_diff=diff)
            print(f"  rigid_limit(lp_method={meth!r}): {t:.3g} s (ran {st.method}, "
                  f"{st.iterations} it.), {int(st.active.sum())} active of <= {2 * n_free}, "
                  f"n_redundant {st.n_redundant}; vs {args.lp_method[0]}: same active {same}, "
                  f"max rel. force diff {diff:.1e}", flush=True)
        fl_mean = float(np.asarray(rl.forces)[np.asarray(rl.active)].mean())
        eps_mean = float(np.abs(eps).mean())
        base = dict(n_free=n_free, bonds=net.n_bonds, lp=lps)
        if not args.I:
            rows.append(base)
        warm = None
        for I in args.I:
            lam = I * fl_mean / eps_mean
            res = {}
            skip_old = net.n_bonds > args.old_max_bonds
            if prev_old is not None and not skip_old:
                mb, tb = prev_old
                skip_old = tb is None or tb * (net.n_bonds / mb) ** 2 > args.time_limit
            todo = [("block", {}), ("block warm", {"initial": warm})]
            if not skip_old:
                todo.insert(0, ("active-set", {"method": "active-set"}))
            for name, kw in todo:
                if name == "block warm" and warm is None:
                    continue
                st, t = timed(lambda kw=kw: solve_unilateral(net, 1.0, eps, F, scale=lam, **kw),
                              args.repeats)
                res[name] = (st, t)
            if "active-set" in res:
                prev_old = (net.n_bonds, max(prev_old[1] if prev_old and prev_old[0] ==
                                             net.n_bonds else 0.0, res["active-set"][1]))
            elif prev_old is not None and prev_old[0] != net.n_bonds:
                prev_old = (net.n_bonds, None)
            refname = "active-set" if "active-set" in res else "block"
            ref = np.asarray(res[refname][0].forces)
            for name, (st, t) in res.items():
                row = dict(base, I=I, scale=lam, method=name, solver=st.method, time=t,
                           iterations=st.iterations, factorizations=st.factorizations,
                           pebble_games=st.pebble_games, used_lp=st.used_lp,
                           n_active=int(st.active.sum()), n_redundant=st.n_redundant,
                           relative_residual=st.relative_residual, reference=refname,
                           force_diff=rel(np.asarray(st.forces), ref))
                rows.append(row)
                _print(row)
            if skip_old:
                why = (f"skipped (> {args.old_max_bonds} bonds)" if net.n_bonds >
                       args.old_max_bonds else f"skipped (predicted > {args.time_limit:g} s)")
                rows.append(dict(base, I=I, scale=lam, method="active-set", time=None, note=why))
                _print(rows[-1])
            warm = res["block"][0]
    return rows


_hdr = [False]


def _print(r):
    if not _hdr[0]:
        print("| disks | contacts | I | method | time [s] | iterations | factorisations | "
              "pebble games | LP | active | redundant | rel. residual | force diff (vs) |")
        print("|---:|---:|---:|---|---:|---:|---:|---:|---|---:|---:|---:|---|")
        _hdr[0] = True
    if r.get("time") is None:
        print(f"| {r['n_free']} | {r['bonds']} | {r['I']:g} | {r['method']} | — | — | — | — | "
              f"— | — | — | — | {r['note']} |", flush=True)
        return
    print(f"| {r['n_free']} | {r['bonds']} | {r['I']:g} | {r['method']} | {r['time']:.3g} | "
          f"{r['iterations']} | {r['factorizations']} | {r['pebble_games']} | "
          f"{'yes' if r['used_lp'] else 'no'} | {r['n_active']} | {r['n_redundant']} | "
          f"{r['relative_residual']:.1e} | {r['force_diff']:.1e} ({r['reference']}) |",
          flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, nargs="+", default=[300, 3000, 10000])
    ap.add_argument("--I", type=float, nargs="*", default=[1e-3, 1e-1, 1.0, 10.0, 1e3])
    ap.add_argument("--lp-method", nargs="+", default=["highs-ds", "highs-ipm"],
                    choices=["highs-ds", "highs-ipm"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--margin", type=float, default=0.3)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=600.0)
    ap.add_argument("--old-max-bonds", type=int, default=20000,
                    help="skip the single-pivot method above this many contacts")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    rows = run(args)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
