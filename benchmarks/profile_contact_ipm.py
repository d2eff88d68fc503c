"""Where the time of the interior-point contact solver goes: CPU time of
``rigid_limit`` and ``solve_unilateral`` and of Clarabel's LP under a few
settings, on the layered packings of ``benchmarks/bench_contacts.py``.

Run (from the repository root, one thread)::

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/profile_contact_ipm.py --n 10000
    python benchmarks/profile_contact_ipm.py --n 10000 --settings default \
        iterative_refinement_enable=False equilibrate_enable=False
    python benchmarks/profile_contact_ipm.py --n 100000 --parts rigid
    python benchmarks/profile_contact_ipm.py --n 10000 --parts forms --repeats 3
    python benchmarks/profile_contact_ipm.py --n 100000 --parts normal --repeats 1

``--parts``: ``rigid`` (``rigid_limit`` with a CPU-time profile: the
normal-equation interior point and its CHOLMOD factorisations, Clarabel,
the LUs of the vertex check, pebble games), ``refinement`` (``rigid_limit``
and ``solve_unilateral`` at I = 1 with Clarabel's iterative refinement on,
then off), ``settings`` (Clarabel's LP alone, force form, tolerance
``RIGID_IPM_TOL``, once per ``--settings`` entry: ``default`` or
comma-separated ``name=value`` of ``clarabel.DefaultSettings``), ``forms``
(the rigid-limit LP in its two forms, alternately ``--repeats`` times, the
settings of ``_contact_ipm.clarabel_lp`` for both: the force form ``x = f``
of ``clarabel_forces`` with ``ks_inv = 0`` and the displacement form ``x =
u``, tolerance ``RIGID_IPM_TOL``, refinement off, one thread, the sparse
LDL ``--ldl``: by default the one ``clarabel_lp`` picks for the
displacement form's size; medians), ``normal`` (``rigid_limit`` with
the normal-equation interior point and with Clarabel only, alternately
``--repeats`` times: CPU medians, ratio, same vertex).  CPU times
(``time.process_time``) are printed beside wall times: on a shared machine
the wall time is that of a process that got only part of a core.  Peak RSS
is the process's maximum so far.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import resource
import statistics
import sys
import time

import numpy as np
import scipy.sparse as sp
from bench_contacts import packing

from rigidity import rigid_limit, solve_unilateral
from rigidity.mechanics import _contact_ipm
from rigidity.mechanics._contact_state import _setup


def rss_gb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def clock(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def part_rigid(net, eps, F):
    prof = cProfile.Profile(time.process_time)
    prof.enable()
    st, w, c = clock(lambda: rigid_limit(net, eps, F))
    prof.disable()
    print(f"rigid_limit: {st.method}, {st.iterations} it., {int(st.active.sum())} active, "
          f"n_redundant {st.n_redundant}, rel. residual {st.relative_residual:.1e}; "
          f"wall {w:.2f} s, CPU {c:.2f} s, peak RSS {rss_gb():.2f} GB", flush=True)
    stats = pstats.Stats(prof).stats
    parts = {"normal-equation IPM (normal_lp)": "'normal_lp'",
             "  of which CHOLMOD numeric": "cvxopt.cholmod.numeric",
             "Clarabel solve": "'solve' of 'builtins.DefaultSolver'",
             "sparse LU (gstrf)": "gstrf", "pebble game": "add_bonds_kernel",
             "HiGHS (linprog)": "_linprog_highs"}
    for label, key in parts.items():
        hits = [(v[1], v[3]) for k, v in stats.items() if key in str(k)]
        if hits:
            calls, cpu = sum(h[0] for h in hits), sum(h[1] for h in hits)
            print(f"  {label}: {calls} calls, CPU {cpu:.2f} s")
    return st


def part_refinement(net, eps, F):
    saved = _contact_ipm.IPM_REFINEMENT
    try:
        for ref in (True, False):
            _contact_ipm.IPM_REFINEMENT = ref
            st, w, c = clock(lambda: rigid_limit(net, eps, F))
            print(f"refinement {ref}: rigid_limit {st.method} wall {w:.2f} s CPU {c:.2f} s",
                  flush=True)
            lam = float(np.asarray(st.forces)[st.active].mean()) / float(np.abs(eps).mean())
            s2, w, c = clock(lambda lam=lam: solve_unilateral(net, 1.0, eps, F, scale=lam))
            print(f"refinement {ref}: solve_unilateral I=1 {s2.method} wall {w:.2f} s "
                  f"CPU {c:.2f} s, rel. residual {s2.relative_residual:.1e}", flush=True)
    finally:
        _contact_ipm.IPM_REFINEMENT = saved


def _value(v):
    if v in ("True", "False"):
        return v == "True"
    for cast in (int, float):
        try:
            return cast(v)
        except ValueError:
            pass
    return v


def part_settings(net, eps, F, variants):
    import clarabel

    eps, F_all, free, R = _setup(net, eps, F)
    Ff = F_all[free].reshape(-1)
    m, N = R.shape
    P = sp.csc_matrix((m, m))
    A = sp.vstack([R.T, -sp.identity(m, format="csr")]).tocsc()
    b = np.concatenate([-Ff, np.zeros(m)])
    cones = [clarabel.ZeroConeT(N), clarabel.NonnegativeConeT(m)]
    tol = _contact_ipm.RIGID_IPM_TOL
    for variant in variants:
        s = clarabel.DefaultSettings()
        s.verbose, s.max_threads = False, 1
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = s.tol_ktratio = tol
        for item in variant.split(","):
            if item != "default":
                name, v = item.split("=")
                setattr(s, name, _value(v))
        sol, w, c = clock(lambda s=s: clarabel.DefaultSolver(P, -eps, A, b, cones, s).solve())
        print(f"Clarabel LP [{variant}]: {sol.status}, {sol.iterations} it., wall {w:.2f} s, "
              f"CPU {c:.2f} s, peak RSS {rss_gb():.2f} GB", flush=True)


def part_forms(net, eps, F, repeats, ldl):
    import clarabel

    eps, F_all, free, R = _setup(net, eps, F)
    Ff = F_all[free].reshape(-1)
    m, N = R.shape
    tol = _contact_ipm.RIGID_IPM_TOL
    if ldl == "rule":  # as _contact_ipm.clarabel_lp picks it
        ldl = "qdldl" if N + m <= _contact_ipm.RIGID_QDLDL_MAX else "faer"

    def settings():
        s = clarabel.DefaultSettings()
        s.verbose, s.max_threads, s.direct_solve_method = False, 1, ldl
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = tol
        s.tol_ktratio = min(s.tol_ktratio, tol)
        s.iterative_refinement_enable = _contact_ipm.IPM_REFINEMENT
        return s

    A = sp.vstack([R.T, -sp.identity(m, format="csr")]).tocsc()
    b = np.concatenate([-Ff, np.zeros(m)])
    forms = {
        "force form (x = f)": lambda: clarabel.DefaultSolver(
            sp.csc_matrix((m, m)), -eps, A, b,
            [clarabel.ZeroConeT(N), clarabel.NonnegativeConeT(m)], settings()).solve(),
        "displacement form (x = u)": lambda: clarabel.DefaultSolver(
            sp.csc_matrix((N, N)), -Ff, (-R).tocsc(), -eps, [clarabel.NonnegativeConeT(m)],
            settings()).solve()}
    times = {name: [] for name in forms}
    for _ in range(repeats):
        for name, fn in forms.items():
            sol, w, c = clock(fn)
            times[name].append((w, c))
            print(f"  {name}: {sol.status}, {sol.iterations} it., wall {w:.2f} s, CPU {c:.2f} s",
                  flush=True)
    for name, t in times.items():
        print(f"Clarabel LP ({ldl}, one thread), {name}: median wall "
              f"{statistics.median(x[0] for x in t):.2f} s, CPU "
              f"{statistics.median(x[1] for x in t):.2f} s ({repeats} runs), "
              f"peak RSS {rss_gb():.2f} GB", flush=True)


def part_normal(net, eps, F, repeats):
    """``rigid_limit`` with the normal-equation interior point (the default)
    and without it (``RIGID_NORMAL_IPM = False``: Clarabel's point),
    alternately ``repeats`` times; CPU medians, their ratio, and whether the
    two vertices agree."""
    saved = _contact_ipm.RIGID_NORMAL_IPM
    times, states = {True: [], False: []}, {}
    try:
        for _ in range(repeats):
            for normal in (True, False):
                _contact_ipm.RIGID_NORMAL_IPM = normal
                st, w, c = clock(lambda: rigid_limit(net, eps, F))
                times[normal].append((w, c))
                states[normal] = st
                print(f"  {'normal-equation IPM' if normal else 'Clarabel only'}: {st.method}, "
                      f"{st.iterations} it., rel. residual {st.relative_residual:.1e}, wall "
                      f"{w:.2f} s, CPU {c:.2f} s", flush=True)
    finally:
        _contact_ipm.RIGID_NORMAL_IPM = saved
    med = {k: statistics.median(x[1] for x in v) for k, v in times.items()}
    a, b = states[True], states[False]
    diff = float(np.abs(a.forces - b.forces).max()) / max(float(b.forces.max()), 1e-300)
    print(f"rigid_limit, CPU medians of {repeats}: normal-equation IPM {med[True]:.2f} s, "
          f"Clarabel only {med[False]:.2f} s, ratio {med[True] / med[False]:.2f}; same active "
          f"{bool(np.array_equal(a.active, b.active))}, max rel. force diff {diff:.1e}; "
          f"peak RSS {rss_gb():.2f} GB", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--margin", type=float, default=0.3)
    ap.add_argument("--parts", nargs="+", default=["rigid", "refinement", "settings"],
                    choices=["rigid", "refinement", "settings", "forms", "normal"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ldl", default="rule", choices=["rule", "qdldl", "faer"])
    ap.add_argument("--settings", nargs="+",
                    default=["default", "iterative_refinement_enable=False"])
    args = ap.parse_args(argv)
    rigid_limit(*packing(10, args.seed, args.margin))  # numba compilation not timed
    net, eps, F = packing(args.n, args.seed, args.margin)
    print(f"{int((~net.is_pinned).sum())} free disks, {net.n_bonds} candidate contacts",
          flush=True)
    if "rigid" in args.parts:
        part_rigid(net, eps, F)
    if "refinement" in args.parts:
        part_refinement(net, eps, F)
    if "settings" in args.parts:
        part_settings(net, eps, F, args.settings)
    if "forms" in args.parts:
        part_forms(net, eps, F, args.repeats, args.ldl)
    if "normal" in args.parts:
        part_normal(net, eps, F, args.repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
