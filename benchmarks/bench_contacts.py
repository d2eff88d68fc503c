"""Unilateral contacts: speed of ``solve_unilateral``: the interior-point
default against a plain Clarabel call, the block and single-pivot methods.

Run (from the repository root)::

    python benchmarks/bench_contacts.py                          # 300, 3000, 10^4 disks
    python benchmarks/bench_contacts.py --n 300 --repeats 3 --json out.json
    # the interior-point targets (10^3 ... 10^5 disks, plain Clarabel beside):
    python benchmarks/bench_contacts.py --n 1000 10000 --I 1e-3 1 1e3 \
        --methods clarabel ipm --lp-method clarabel ipm --repeats 1
    python benchmarks/bench_contacts.py --n 100000 --I 1e-3 1 1e3 \
        --methods clarabel ipm --lp-method clarabel ipm --repeats 1

``clarabel`` (a column of its own, same packings, same run): one plain
Clarabel call on the displacement form of the QP, ``x = [u, s]``, ``min 1/2
sum k s^2 - F . u`` s.t. ``s >= eps - R u``, ``s >= 0`` (default settings),
or on the LP ``max F . u`` s.t. ``R u >= eps`` for the rigid limit; its raw
relative residual and the number of contacts whose state its raw output
tells wrongly (the larger of ``f_b / f_scale`` and the multiplier ``/
l_scale``, against the exact answer) are printed.  ``ipm``: the default
``solve_unilateral`` / ``rigid_limit(lp_method="ipm")``; ``ipm warm``:
``initial=`` the previous I's state; ``ipm clarabel``: the default with
the normal-equation interior point switched off
(``_contact_ipm.QP_NORMAL_IPM = False``: Clarabel's point, the path before
it).  ``peak RSS`` is the process's maximum resident memory during that
call (its high-water mark is reset before each call through
``/proc/self/clear_refs``; where that is refused, the maximum so far, and
the table says "so far").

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
import resource
import statistics
import sys
import time

import numpy as np

from rigidity import rigid_limit, solve_unilateral
from rigidity.mechanics import _contact_ipm as _ipm
from rigidity.testing.strategies import layered_packing


def packing(n, seed, margin):
    cols = max(4, int(round(math.sqrt(n))) + 2)
    layers = max(1, int(round(n / (cols - 2))))
    p = layered_packing(layers, cols, seed=seed, polydispersity=0.05, jitter=0.02,
                        margin=margin, periodic=False, gapped=True)
    return p.network, np.asarray(p.mismatch), np.asarray(p.loads)


def reset_peak():
    """Reset the process's resident-memory high-water mark (Linux); False
    where refused."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    except OSError:
        return False
    return True


def timed(fn, repeats):
    """``(result, median wall time, median CPU time of this process)``; the
    memory high-water mark reset before."""
    reset_peak()
    times, cpus, out = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if times[0] > 5.0:
            break
    return out, statistics.median(times), statistics.median(cpus)


def rel(f, ref):
    s = float(np.abs(ref).max())
    return float(np.abs(f - ref).max()) / s if s > 0 else float(np.abs(f).max())


def peak_rss_gb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def plain_clarabel(net, eps, F, lam):
    """One Clarabel call (default settings) on the displacement form; ``lam``
    None: the rigid-limit LP.  Returns ``((wall, CPU time), status, iterations, forces,
    multipliers, relative residual)``."""
    import clarabel
    import scipy.sparse as sp

    from rigidity.mechanics._contact_state import _setup

    eps, F_all, free, R = _setup(net, eps, F)
    Ff = F_all[free].reshape(-1)
    m, N = R.shape
    reset_peak()
    t0, c0 = time.perf_counter(), time.process_time()
    if lam is None:
        P, q, A, b = sp.csc_matrix((N, N)), -Ff, (-R).tocsc(), -eps
        cones = [clarabel.NonnegativeConeT(m)]
    else:
        eye = sp.identity(m)
        P = sp.block_diag([sp.csc_matrix((N, N)), lam * eye]).tocsc()
        q = np.concatenate([-Ff, np.zeros(m)])
        A = sp.vstack([sp.hstack([-R, -eye]), sp.hstack([sp.csr_matrix((m, N)), -eye])]).tocsc()
        b = np.concatenate([-eps, np.zeros(m)])
        cones = [clarabel.NonnegativeConeT(2 * m)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    sol = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    t, c = time.perf_counter() - t0, time.process_time() - c0
    x, z, sl = np.asarray(sol.x), np.asarray(sol.z), np.asarray(sol.s)
    f, mult = z[:m], sl[:m]  # the force and minus the compliance-free gap of each contact
    r = R.T @ f + Ff
    scale = float((abs(R.T) @ np.abs(f) + np.abs(Ff)).max())
    del x
    return (t, c), str(sol.status), int(sol.iterations), f, mult, \
        float(np.abs(r).max()) / scale, R


def wrong_states(f, mult, R, eps, F_free, u, exact_active):
    fs = max(float(np.abs(F_free).max()), float(np.abs(f).max()))
    ls = float(np.abs(eps).max()) + float(np.abs(R @ u).max())
    told = np.maximum(f, 0) / fs >= np.maximum(mult, 0) / ls
    return int(np.sum(told != exact_active))


def run(args):
    rows = []
    rigid_limit(*packing(10, args.seed, args.margin))  # compile (numba) before timing
    print("peak RSS: " + ("of each call" if reset_peak() else "so far (the reset was refused)"))
    for n in args.n:
        prev_old = None
        net, eps, F = packing(n, args.seed, args.margin)
        n_free = int((~net.is_pinned).sum())
        print(f"\n{n_free} free disks, {net.n_bonds} candidate contacts", flush=True)
        base = dict(n_free=n_free, bonds=net.n_bonds)
        lps, rl, plain_lp = {}, None, None
        for meth in args.lp_method:
            if meth == "clarabel":
                plain_lp = meth
                continue
            st, t, c = timed(lambda meth=meth, net=net, eps=eps, F=F: rigid_limit(
                net, eps, F, lp_method=meth),
                          args.repeats)
            rss = peak_rss_gb()
            rl = st if rl is None else rl
            same = bool(np.array_equal(np.asarray(st.active), np.asarray(rl.active)))
            diff = rel(np.asarray(st.forces), np.asarray(rl.forces))
            lps[meth] = dict(time=t, cpu_time=c, method=st.method, iterations=st.iterations,
                             n_active=int(st.active.sum()), n_redundant=st.n_redundant,
                             same_active=same, force_diff=diff,
                             relative_residual=st.relative_residual, peak_rss_gb=rss)
            print(f"  rigid_limit(lp_method={meth!r}): {t:.3g} s (CPU {c:.3g} s; ran {st.method}, "
                  f"{st.iterations} it.), {int(st.active.sum())} active of <= {2 * n_free}, "
                  f"n_redundant {st.n_redundant}, rel. residual {st.relative_residual:.1e}; "
                  f"vs {args.lp_method[0] if rl is st else lps_first(lps)}: same active {same}, "
                  f"max rel. force diff {diff:.1e}; peak RSS {rss:.2f} GB", flush=True)
        if plain_lp:
            (t, c), status, it, f, mult, rr, R = plain_clarabel(net, eps, F, None)
            rss = peak_rss_gb()
            wrong = "—"
            if rl is not None:
                wrong = wrong_states(f, mult, R, eps, np.asarray(F)[~net.is_pinned].reshape(-1),
                                     np.asarray(rl.displacements)[~net.is_pinned].reshape(-1),
                                     np.asarray(rl.active))
            lps["clarabel"] = dict(time=t, cpu_time=c, status=status, iterations=it,
                                   relative_residual=rr, wrong_states=wrong, peak_rss_gb=rss)
            print(f"  plain Clarabel LP: {t:.3g} s (CPU {c:.3g} s; {status}, {it} it.), "
                  f"raw rel. residual {rr:.1e}, contacts told wrongly {wrong}; "
                  f"peak RSS {rss:.2f} GB",
                  flush=True)
        base["lp"] = lps
        if not args.I:
            rows.append(base)
            continue
        if rl is None:
            rl = rigid_limit(net, eps, F)
        fl_mean = float(np.asarray(rl.forces)[np.asarray(rl.active)].mean())
        eps_mean = float(np.abs(eps).mean())
        warm = {}
        for I in args.I:
            lam = I * fl_mean / eps_mean
            res = {}
            skip_old = net.n_bonds > args.old_max_bonds or "active-set" not in args.methods
            if prev_old is not None and not skip_old:
                mb, tb = prev_old
                skip_old = tb is None or tb * (net.n_bonds / mb) ** 2 > args.time_limit
            todo = {"ipm": {}, "ipm warm": {"initial": warm.get("ipm")}, "ipm clarabel": {},
                    "block": {"method": "block"},
                    "block warm": {"method": "block", "initial": warm.get("block")}}
            if not skip_old:
                todo["active-set"] = {"method": "active-set"}
            plain = None
            if "clarabel" in args.methods:
                plain = plain_clarabel(net, eps, F, lam) + (peak_rss_gb(),)
            for name, kw in todo.items():
                if name not in args.methods or ("initial" in kw and kw["initial"] is None):
                    continue
                normal = _ipm.QP_NORMAL_IPM
                _ipm.QP_NORMAL_IPM = normal and name != "ipm clarabel"
                try:
                    st, t, c = timed(lambda kw=kw, net=net, eps=eps, F=F, lam=lam:
                                     solve_unilateral(net, 1.0, eps, F, scale=lam, **kw),
                                     args.repeats)
                finally:
                    _ipm.QP_NORMAL_IPM = normal
                res[name] = (st, t, c, peak_rss_gb())
            if "active-set" in res:
                prev_old = (net.n_bonds, res["active-set"][1])
            refname = next((r for r in ("active-set", "block", "ipm") if r in res), None)
            ref = None if refname is None else res[refname][0]
            if plain is not None:
                (t, c), status, it, f, mult, rr, R, rss = plain
                wrong = "—" if ref is None else wrong_states(
                    f, mult, R, eps, np.asarray(F)[~net.is_pinned].reshape(-1),
                    np.asarray(ref.displacements)[~net.is_pinned].reshape(-1),
                    np.asarray(ref.active))
                row = dict(base, I=I, scale=lam, method="clarabel", solver=status, time=t,
                           cpu_time=c, iterations=it, relative_residual=rr, wrong_states=wrong,
                           reference=refname, peak_rss_gb=rss)
                rows.append(row)
                _print(row)
            for name, (st, t, c, rss) in res.items():
                row = dict(base, I=I, scale=lam, method=name, solver=st.method, time=t, cpu_time=c,
                           iterations=st.iterations, ipm_iterations=st.ipm_iterations,
                           factorizations=st.factorizations,
                           pebble_games=st.pebble_games, used_lp=st.used_lp,
                           n_active=int(st.active.sum()), n_redundant=st.n_redundant,
                           relative_residual=st.relative_residual, reference=refname,
                           same_active=bool(np.array_equal(st.active, ref.active)),
                           force_diff=rel(np.asarray(st.forces), np.asarray(ref.forces)),
                           peak_rss_gb=rss)
                rows.append(row)
                _print(row)
            if skip_old and "active-set" in args.methods:
                why = (f"skipped (> {args.old_max_bonds} bonds)" if net.n_bonds >
                       args.old_max_bonds else f"skipped (predicted > {args.time_limit:g} s)")
                rows.append(dict(base, I=I, scale=lam, method="active-set", time=None, note=why))
                _print(rows[-1])
            for name in ("ipm", "block"):
                if name in res:
                    warm[name] = res[name][0]
    return rows


def lps_first(lps):
    return next(iter(lps))


_hdr = [False]


def _print(r):
    if not _hdr[0]:
        print("| disks | contacts | I | method | ran | time [s] | CPU [s] | IPM it. | iterations | "
              "factorisations | LP | active | redundant | rel. residual | "
              "same active, force diff (vs) | peak RSS [GB] |")
        print("|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---|---:|")
        _hdr[0] = True
    head = f"| {r['n_free']} | {r['bonds']} | {r['I']:g} | {r['method']} |"
    if r.get("time") is None:
        print(head + f" — | — | — | — | — | — | — | — | — | — | {r['note']} | — |", flush=True)
        return
    if r["method"] == "clarabel":
        print(head + f" {r['solver']} | {r['time']:.3g} | {r['cpu_time']:.3g} | "
              f"{r['iterations']} | — | — | no | — | "
              f"— | {r['relative_residual']:.1e} (raw) | {r['wrong_states']} contacts told "
              f"wrongly ({r['reference']}) | {r['peak_rss_gb']:.2f} |", flush=True)
        return
    print(head + f" {r['solver']} | {r['time']:.3g} | {r['cpu_time']:.3g} | "
          f"{r['ipm_iterations']} | "
          f"{r['iterations']} | {r['factorizations']} | "
          f"{'yes' if r['used_lp'] else 'no'} | {r['n_active']} | {r['n_redundant']} | "
          f"{r['relative_residual']:.1e} | {'yes' if r['same_active'] else 'NO'}, "
          f"{r['force_diff']:.1e} ({r['reference']}) | {r['peak_rss_gb']:.2f} |", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, nargs="+", default=[300, 3000, 10000])
    ap.add_argument("--I", type=float, nargs="*", default=[1e-3, 1e-1, 1.0, 10.0, 1e3])
    ap.add_argument("--methods", nargs="+",
                    default=["clarabel", "ipm", "ipm warm", "block", "block warm", "active-set"],
                    choices=["clarabel", "ipm", "ipm warm", "ipm clarabel", "block", "block warm",
                             "active-set"])
    ap.add_argument("--lp-method", nargs="+", default=["ipm", "highs-ipm", "highs-ds", "clarabel"],
                    choices=["ipm", "highs-ds", "highs-ipm", "clarabel"],
                    help="rigid-limit LPs (clarabel: the plain call)")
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
