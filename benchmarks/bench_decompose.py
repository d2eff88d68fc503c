"""Benchmark of :func:`rigidity.decompose` on the bond-diluted periodic triangular lattice.

Run (from the repository root, with the package installed)::

    python benchmarks/bench_decompose.py                    # L = 64 .. 1024, p = 0.66, 1.0
    python benchmarks/bench_decompose.py --sizes 64 128 --repeats 2 --json out.json
    python benchmarks/bench_decompose.py --pyrigi           # + PyRigi 1.3 at n = 100, 400
    python benchmarks/bench_decompose.py --pyrigi --pyrigi-large   # + n = 1600 (~8 min)
    python benchmarks/bench_decompose.py --jacobs /path/to/driver --sizes 512 1024

What is measured:

* Compilation, outside all timings: the cold numba compile (a fresh process
  with ``ISOSTATIC_DISABLE_NUMBA_CACHE=1`` that imports :mod:`rigidity` and
  decomposes an 8 x 8 lattice) and the same with the on-disk cache (a
  compile on the first run after a kernel changed, a cache load after that).
* For each (L, p), in a fresh subprocess warmed up on a tiny lattice: the wall
  time of ``rigidity.decompose(net)`` on
  ``triangular_lattice(L, p, periodic=True, seed=s)`` (building the network is
  not timed), median / min / max over ``--repeats`` runs for each of
  ``--seeds``; its split into the pebble game (``PebbleGame(n)`` +
  ``_add_validated(bonds)``, bonds in the locality order that ``decompose``
  uses, whose computation is timed as "order") and the cluster burn,
  medians of separate runs; the peak RSS (``ru_maxrss``) of the process and
  its increment over the RSS after imports + warm-up.  Numba's allocations
  bypass tracemalloc, hence the subprocess.  The peak is reset (Linux
  ``/proc/self/clear_refs``) after the lattice is built, so the lattice
  generator's temporaries are not counted, but the network's arrays are.
* F/N = dof / n and the number of rigid clusters (means over seeds), and the
  growth exponent: the slope of log(time) against log(n) from the previous size.
* With ``--pyrigi``: PyRigi's ``Graph.rigid_components()`` (its pebble-game
  algorithm, the default for dim=2) on the same graphs at small n, open and
  periodic, p = 0.66, in a subprocess killed after ``--pyrigi-timeout`` s; its
  components with >= 2 vertices (PyRigi adds isolated vertices as singleton
  components; single bonds are components in both) are compared with our
  rigid clusters as sets of site sets, and the speed ratio is printed.

* With ``--jacobs PATH``: side by side with a build of D. J. Jacobs's Fortran
  pebble game (1996; not part of this project: build it yourself, with a
  driver of your own).  For each (L, p) the periodic lattice (seed 1) is
  written twice in a temporary folder, bonds in a random order (seed 1) and
  sorted by their smaller site label, as raw int32: ``n, m`` then ``m`` pairs
  of 0-based site labels.  ``PATH FILE`` must play the bonds in file order,
  decompose, and print on its last stdout line a JSON object with ``dof``,
  ``n_clusters``, ``n_overconstrained`` and ``cpu_s`` (CPU seconds of game +
  clusters, file reading excluded), and should give ``vmhwm_kb`` (its own
  ``VmHWM`` from ``/proc/self/status``: the whole process's peak RSS; without
  it the child's ``ru_maxrss`` from ``os.wait4`` is used, which also counts
  this process's forked pages).  Each run is its own process.  Ours, in a fresh process on the
  same files: CPU time (``time.process_time``) of ``decompose((n, bonds),
  order=...)`` for ``"given"`` on both files and ``"auto"`` on the random one,
  and the largest peak of one call above the RSS just before it (``VmHWM``
  after a reset, Linux; the bonds read are not counted, the call's result
  is).
  Counts are checked identical; medians over ``--repeats``.

Targets (one core): L=512 < 1 s, L=1024 < 5 s, peak memory < 1 GB.  The
"Fortran ref" column is Jacobs's Fortran pebble game on the lead's machine.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time

from _proc import maxrss_mb, reset_peak, status_mb

TARGET_S = {512: 1.0, 1024: 5.0}
TARGET_MB = 1024.0
FORTRAN_REF_S = {(512, 0.66): 1.0, (512, 1.0): 0.8, (1024, 0.66): 5.8, (1024, 1.0): 6.4}
PROBE = """
import json, time
t0 = time.perf_counter()
import rigidity
t1 = time.perf_counter()
rigidity.decompose(rigidity.triangular_lattice(8, 0.66, seed=0))
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_decompose": t2 - t1}))
"""


def _timed(fn):
    gc.collect()
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _run_json(args, timeout=None, env=None):
    """Run a Python subprocess and parse the JSON on its last stdout line."""
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True,
                       timeout=timeout, env={**os.environ, **(env or {})})
    if r.returncode:
        raise RuntimeError(f"subprocess failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def play(n, bonds):
    """The pebble-game half of ``decompose``: the game over all bonds, no burn."""
    import rigidity

    g = rigidity.PebbleGame(n)
    g._add_validated(bonds)
    return g


def worker(L, p, seeds, repeats, cpu):
    """Time one (L, p) in this (fresh) process; print the result as JSON."""
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})
    import numpy as np

    import rigidity
    from rigidity.pebble.decomposition import burn_clusters
    from rigidity.pebble.ordering import bond_order

    t_warm, _ = _timed(lambda: [rigidity.decompose(rigidity.triangular_lattice(8, q, seed=0))
                                for q in (0.66, 1.0)])
    reset_peak()
    rss_base = maxrss_mb()  # the current RSS after imports + warm-up
    order = []
    total, pebble, burn, dofn, ncl, nbonds, peak, reset_ok = [], [], [], [], [], [], 0.0, True
    for s in seeds:
        net = rigidity.triangular_lattice(L, p, periodic=True, seed=s)
        n, bonds = net.n_sites, np.ascontiguousarray(net.bonds, dtype=np.int64)
        gc.collect()
        reset_ok &= reset_peak()
        d = rigidity.decompose(net)  # first call: memory only
        peak = max(peak, maxrss_mb())
        dofn.append(d.dof / n)
        ncl.append(d.n_clusters)
        nbonds.append(net.n_bonds)
        del d
        for _ in range(repeats):
            t, d = _timed(lambda: rigidity.decompose(net))
            total.append(t)
            del d
            t, perm = _timed(lambda: bond_order(n, bonds, positions=net.positions,
                                                lengths=net.bond_lengths()))
            order.append(t)
            ordered = bonds if perm is None else np.ascontiguousarray(bonds[perm])
            t, g = _timed(lambda: play(n, ordered))
            pebble.append(t)
            t, d = _timed(lambda g=g, perm=perm: burn_clusters(g, perm))
            burn.append(t)
            del d, g
    print(json.dumps({
        "L": L, "p": p, "n": n, "m": statistics.mean(nbonds), "seeds": seeds,
        "times": total, "median": statistics.median(total), "min": min(total),
        "max": max(total), "order": statistics.median(order),
        "pebble": statistics.median(pebble),
        "burn": statistics.median(burn), "dof_per_n": statistics.mean(dofn),
        "n_clusters": statistics.mean(ncl), "warmup_s": t_warm, "rss_base_mb": rss_base,
        "rss_peak_mb": peak, "rss_incr_mb": peak - rss_base, "peak_reset": reset_ok,
    }))


def pyrigi_worker(L, periodic, p, seed):
    """Run PyRigi's rigid_components on one lattice; print time and components."""
    import pyrigi

    import rigidity

    net = rigidity.triangular_lattice(L, p, periodic=periodic, seed=seed)
    G = pyrigi.Graph.from_vertices_and_edges(list(range(net.n_sites)), net.bonds.tolist())
    t, comps = _timed(G.rigid_components)
    print(json.dumps({"time": t, "components": [sorted(map(int, c)) for c in comps]}))


def compare_pyrigi(args):
    """PyRigi vs ours on small lattices; returns rows for the table / JSON."""
    import rigidity

    rigidity.decompose(rigidity.triangular_lattice(8, 0.66, seed=0))  # warm-up
    sides = [10, 20] + ([40] if args.pyrigi_large else [])
    rows = []
    for L in sides:
        for periodic in (False, True):
            net = rigidity.triangular_lattice(L, args.pyrigi_p, periodic=periodic,
                                              seed=args.seeds[0])
            ts = [_timed(lambda: rigidity.decompose(net))[0] for _ in range(max(args.repeats, 5))]
            d = rigidity.decompose(net)
            ours = {frozenset(d.cluster_of(c).tolist()) for c in range(d.n_clusters)}
            row = {"n": net.n_sites, "m": net.n_bonds, "periodic": periodic,
                   "ours_s": statistics.median(ts), "our_clusters": len(ours)}
            try:
                r = _run_json([__file__, "--_pyrigi-worker", str(L), str(int(periodic)),
                               str(args.pyrigi_p), str(args.seeds[0])],
                              timeout=args.pyrigi_timeout)
            except subprocess.TimeoutExpired:
                row.update(pyrigi_s=None, agree=None, note=f"timeout > {args.pyrigi_timeout} s")
                rows.append(row)
                continue
            comps = [frozenset(c) for c in r["components"]]
            theirs = {c for c in comps if len(c) >= 2}
            row.update(pyrigi_s=r["time"], pyrigi_components=len(theirs),
                       singletons=sum(len(c) == 1 for c in comps), agree=theirs == ours,
                       note="" if len(theirs) == sum(len(c) >= 2 for c in comps)
                       else "duplicate components")
            rows.append(row)
    return rows


def _read_bonds(path):
    import numpy as np

    raw = np.fromfile(path, dtype=np.int32)
    return int(raw[0]), np.ascontiguousarray(raw[2:].reshape(-1, 2), dtype=np.int64)


def sbs_worker(path_random, path_sorted, repeats):
    """Our side of the side-by-side run, in this (fresh) process; prints JSON."""
    import rigidity

    for q in (0.66, 1.0):  # warm-up (compile / cache load) of the timed calls' paths
        net = rigidity.triangular_lattice(8, q, seed=0)
        for order in ("given", "auto"):
            rigidity.decompose((net.n_sites, net.bonds[::-1].copy()), order=order)
    files = {"random": _read_bonds(path_random), "sorted": _read_bonds(path_sorted)}
    gc.collect()
    out = {"rss_base_mb": status_mb("VmRSS:")}
    incr = 0.0
    for name, (kind, order) in {"given_random": ("random", "given"),
                                "auto_random": ("random", "auto"),
                                "given_sorted": ("sorted", "given")}.items():
        n, bonds = files[kind]
        ts = []
        for _ in range(repeats):
            gc.collect()
            # the call's own peak: VmHWM (reset by clear_refs, unlike ru_maxrss)
            # above the RSS just before it
            reset_peak()
            base = status_mb("VmRSS:")
            t0 = time.process_time()
            d = rigidity.decompose((n, bonds), order=order)
            ts.append(time.process_time() - t0)
            hwm = status_mb("VmHWM:")
            if base is not None and hwm is not None:
                incr = max(incr, hwm - base)
            counts = [d.dof, d.n_clusters, int(d.overconstrained.sum())]
            del d
        out[name] = {"median": statistics.median(ts), "min": min(ts), "counts": counts}
    out["rss_incr_mb"] = incr
    print(json.dumps(out))


def run_jacobs(binary, path, repeats):
    """Median CPU seconds, counts and peak RSS (MB) of the Fortran on one file."""
    import tempfile

    ts, rss, counts = [], [], None
    for _ in range(repeats):
        with tempfile.TemporaryFile("w+") as out:
            proc = subprocess.Popen([binary, path], stdout=out, stderr=subprocess.DEVNULL)
            _, status, ru = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
            if proc.returncode:
                raise RuntimeError(f"{binary} {path} failed ({proc.returncode})")
            out.seek(0)
            r = json.loads(out.read().strip().splitlines()[-1])
        ts.append(float(r["cpu_s"]))
        # VmHWM as reported by the peer itself, else the child's maxrss (which
        # counts the forked copy of this process before exec: an overestimate)
        rss.append(float(r["vmhwm_kb"]) / 1024.0 if "vmhwm_kb" in r else ru.ru_maxrss / 1024.0)
        counts = [int(r["dof"]), int(r["n_clusters"]), int(r["n_overconstrained"])]
    return {"median": statistics.median(ts), "min": min(ts), "rss_mb": max(rss),
            "counts": counts}


def side_by_side(a):
    """Jacobs's Fortran and ``decompose`` on the same bond files, one table."""
    import tempfile

    import numpy as np

    import rigidity

    binary = os.path.abspath(a.jacobs)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for L in a.sizes:
            for p in a.p:
                net = rigidity.triangular_lattice(L, p, periodic=True, seed=1)
                bonds = net.bonds[np.random.default_rng(1).permutation(net.n_bonds)]
                srt = bonds[np.argsort(bonds.min(axis=1), kind="stable")]
                paths = {}
                for kind, b in (("random", bonds), ("sorted", srt)):
                    paths[kind] = os.path.join(tmp, f"L{L}_p{p}_{kind}.bin")
                    with open(paths[kind], "wb") as f:
                        np.array([net.n_sites, b.shape[0]], np.int32).tofile(f)
                        b.astype(np.int32).tofile(f)
                del net, bonds, srt
                fr = {k: run_jacobs(binary, paths[k], a.repeats) for k in ("random", "sorted")}
                ours = _run_json([__file__, "--_sbs-worker", paths["random"], paths["sorted"],
                                  "--repeats", str(a.repeats)],
                                 env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})
                ref = fr["random"]["counts"]
                same = all(c == ref for c in [fr["sorted"]["counts"]] +
                           [ours[k]["counts"] for k in ("given_random", "auto_random",
                                                        "given_sorted")])
                rows.append({"L": L, "p": p, "fortran": fr, "ours": ours, "same": same})
                print(f"... L={L} p={p} done", file=sys.stderr, flush=True)
    print(f"# Side by side: Jacobs's Fortran ({binary}) and rigidity.decompose\n\n"
          f"Periodic L x L triangular lattice, seed 1, bonds in random order (seed 1) or "
          f"sorted by smaller site label; CPU seconds, median of {a.repeats}; peak RSS: "
          f"Fortran whole process / ours, one call's peak above the RSS before it (MB).\n")
    print("| L | p | Fortran random | Fortran sorted | ours given (random) | ours auto (random) "
          "| ours given (sorted) | best Fortran / ours auto | peak MB Fortran / ours "
          "| counts (F, clusters, overconstrained) identical |")
    print("|" + "---|" * 10)
    for r in rows:
        f, o = r["fortran"], r["ours"]
        best = min(f["random"]["median"], f["sorted"]["median"])
        print(f"| {r['L']} | {r['p']} | {f['random']['median']:.3f} | {f['sorted']['median']:.3f} "
              f"| {o['given_random']['median']:.3f} | {o['auto_random']['median']:.3f} "
              f"| {o['given_sorted']['median']:.3f} | {best / o['auto_random']['median']:.2f} "
              f"| {max(f['random']['rss_mb'], f['sorted']['rss_mb']):.0f} / "
              f"{o['rss_incr_mb']:.0f} | {'yes' if r['same'] else 'NO'} "
              f"{tuple(f['random']['counts'])} |")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)


def _fmt(x, nd=3):
    return "-" if x is None else f"{x:.{nd}f}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="See the module docstring for what is measured.")
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 128, 256, 512, 1024],
                    help="lattice sides L (even), default: 64 128 256 512 1024")
    ap.add_argument("--p", type=float, nargs="+", default=[0.66, 1.0],
                    help="bond occupation probabilities, default: 0.66 1.0")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per seed (default 3)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="lattice seeds (default 0)")
    ap.add_argument("--cpu", type=int, default=None, help="pin the timing subprocesses to this CPU")
    ap.add_argument("--json", metavar="PATH", help="also write all results as JSON")
    ap.add_argument("--pyrigi", action="store_true", help="compare with PyRigi at n = 100, 400")
    ap.add_argument("--pyrigi-large", action="store_true", help="PyRigi also at n = 1600 (slow)")
    ap.add_argument("--pyrigi-p", type=float, default=0.66, help="p for PyRigi (default 0.66)")
    ap.add_argument("--pyrigi-timeout", type=float, default=600.0,
                    help="kill a PyRigi run after this many seconds (default 600)")
    ap.add_argument("--jacobs", metavar="PATH",
                    help="side by side with this Jacobs Fortran driver (see module docstring)")
    ap.add_argument("--_worker", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--_sbs-worker", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--_pyrigi-worker", nargs=4, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a._worker:
        return worker(int(a._worker[0]), float(a._worker[1]), a.seeds, a.repeats, a.cpu)
    if a._sbs_worker:
        return sbs_worker(a._sbs_worker[0], a._sbs_worker[1], a.repeats)
    if a.jacobs:
        return side_by_side(a)
    if a._pyrigi_worker:
        L, per, p, s = a._pyrigi_worker
        return pyrigi_worker(int(L), bool(int(per)), float(p), int(s))
    if os.environ.get("NUMBA_DISABLE_JIT") == "1":
        sys.exit("NUMBA_DISABLE_JIT=1 is set: this would time pure Python")

    import numba
    import numpy

    import rigidity

    res = {"machine": {"python": platform.python_version(), "numpy": numpy.__version__,
                       "numba": numba.__version__, "rigidity": rigidity.__version__,
                       "cpu": platform.processor() or platform.machine(),
                       "cpu_count": os.cpu_count(), "loadavg": os.getloadavg()},
           "args": {k: v for k, v in vars(a).items() if not k.startswith("_")}}
    cold = _run_json(["-c", PROBE], env={"ISOSTATIC_DISABLE_NUMBA_CACHE": "1"})
    cached = [_run_json(["-c", PROBE]) for _ in range(2)]
    res["compile"] = {"cold_no_cache": cold, "cache_first": cached[0], "cache_second": cached[1]}
    m = res["machine"]
    print(f"# rigidity.decompose benchmark: periodic triangular lattice\n\n"
          f"Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, {m['cpu']}, "
          f"{m['cpu_count']} CPUs, load average {m['loadavg'][0]:.2f}\n\n"
          f"Compilation (8x8 lattice, fresh process; import + first decompose): "
          f"cold, cache disabled {cold['import']:.2f} + {cold['first_decompose']:.2f} s; "
          f"with cache: {cached[0]['import']:.2f} + {cached[0]['first_decompose']:.2f} s, "
          f"then {cached[1]['import']:.2f} + {cached[1]['first_decompose']:.2f} s (cache load)\n",
          flush=True)

    rows = []
    for p in a.p:
        prev = None
        for L in a.sizes:
            cmd = [__file__, "--_worker", str(L), str(p), "--repeats", str(a.repeats),
                   "--seeds", *map(str, a.seeds)] + ([] if a.cpu is None else ["--cpu", str(a.cpu)])
            r = _run_json(cmd, env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})
            r["slope"] = (None if prev is None else
                          math.log(r["median"] / prev["median"]) / math.log(r["n"] / prev["n"]))
            rows.append(r)
            prev = r
            print(f"... L={L} p={p}: {r['median']:.3f} s", file=sys.stderr, flush=True)
    res["decompose"] = rows

    print("| L | p | n | m | F/N | clusters | median (s) | min-max (s) | order (s) | pebble (s) "
          "| burn (s) | slope | peak RSS (MB) | +RSS (MB) | target (s) | Fortran ref (s) |")
    print("|" + "---|" * 16)
    for r in rows:
        tgt = TARGET_S.get(r["L"])
        ok = "" if tgt is None else (" ok" if r["median"] < tgt else " MISSED")
        print(f"| {r['L']} | {r['p']} | {r['n']} | {r['m']:.0f} | {r['dof_per_n']:.4f} "
              f"| {r['n_clusters']:.0f} | {r['median']:.4f} | {r['min']:.4f}-{r['max']:.4f} "
              f"| {r['order']:.4f} | {r['pebble']:.4f} | {r['burn']:.4f} | {_fmt(r['slope'], 2)} "
              f"| {r['rss_peak_mb']:.0f} | {r['rss_incr_mb']:.0f} "
              f"| {'-' if tgt is None else f'< {tgt:g}{ok}'} "
              f"| {_fmt(FORTRAN_REF_S.get((r['L'], r['p'])), 1)} |")
    worst = max(r["rss_peak_mb"] for r in rows)
    warm = [r["warmup_s"] for r in rows]
    print(f"\nPeak memory target < {TARGET_MB:.0f} MB: max peak RSS {worst:.0f} MB "
          f"({'ok' if worst < TARGET_MB else 'MISSED'}). Warm-up per subprocess (tiny "
          f"lattices, cache load): {min(warm):.2f}-{max(warm):.2f} s, not in the times."
          + ("" if all(r["peak_reset"] for r in rows) else
             " (peak RSS could not be reset: it includes building the lattice)"))

    if a.pyrigi:
        from importlib.metadata import version

        import pyrigi  # noqa: F401  (fail early if the bench extra is missing)

        res["pyrigi"] = prow = compare_pyrigi(a)
        print(f"\n## PyRigi {version('pyrigi')} Graph.rigid_components() vs rigidity.decompose"
              f" (p = {a.pyrigi_p}, seed {a.seeds[0]})\n")
        print("| lattice | n | m | ours (s) | PyRigi (s) | PyRigi / ours | clusters (ours) "
              "| components >= 2 sites (PyRigi) | agree |")
        print("|" + "---|" * 9)
        for r in prow:
            ratio = None if r["pyrigi_s"] is None else r["pyrigi_s"] / r["ours_s"]
            print(f"| {'periodic' if r['periodic'] else 'open'} | {r['n']} | {r['m']} "
                  f"| {r['ours_s']:.2e} | {_fmt(r['pyrigi_s'], 2)} | "
                  f"{'-' if ratio is None else f'{ratio:.2e}'} | {r['our_clusters']} "
                  f"| {r.get('pyrigi_components', '-')} "
                  f"| {'-' if r['agree'] is None else ('yes' if r['agree'] else 'NO')}"
                  f"{' ' + r['note'] if r['note'] else ''} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
