"""Benchmark of the isostatic triangular pile: build, response, D_y, P_h.

Run (from the repository root, with the package installed)::

    python benchmarks/bench_pile.py                     # H = 256, 512, 1000, 2000
    python benchmarks/bench_pile.py --H 2000 --repeats 7 --json out.json

What is measured (one core, wall time, median of ``--repeats`` after a warm-up):

* warm-up: the first build + response + P_h on an 8 x 8 pile in this process
  (numba compile, or a load from the on-disk cache), reported separately;
* per H (W = H, one sample, seed = repeat index): ``TriangularPile(H)``
  (build), ``response(b)`` (full field) and ``response(b, streaming=True)``
  for the first growing bottom bond ``b`` (found outside the timings), D_y
  (``log_Dy``: accumulated per layer inside the response kernel, so its cost
  is in the response times; the value is printed), and
  ``displacement_histogram`` at heights 0, H/4, H/2, H-1;  ``total`` = build
  + full response + P_h (target < 0.3 s at H = 2000);
* peak memory: the peak RSS (VmHWM, else ``ru_maxrss``) of a fresh
  subprocess doing build + response (single runs, after a warm-up on a
  tiny pile; "after import" is the peak before the build).
  ``TriangularPile`` stores per-site arrays (one uniform, one configuration
  byte, two forces per site), so its streaming H = 10^4 run uses W = 2000;
* lean streaming (``granular.model.lean.LeanPile``, uniforms regenerated per
  block, no forces), ``store="codes"`` (one configuration byte per site)
  and ``store="checkpoints"`` (a load row every ``4 sqrt(H)`` layers, codes
  regenerated block by block during each response): H = W = 10^4 (10^8
  sites), build + one streamed response with P_h at heights 0, H/4, H/2,
  H-1 binned inside the propagation (bottom bonds 0, 1, ... are tried until
  one grows; the time is that of the growing one), time and peak RSS in a
  fresh subprocess (target: 30 s and 200 MB; the peak includes the
  interpreter, numpy, scipy and numba loaded by ``import granular`` and a
  first kernel call, reported as "after import").  ``--lean-H`` changes the
  size (W = H; 0 skips it).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time

from granular import TriangularPile
from granular.model.lean import LeanPile
from granular.observables import displacement_histogram


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def first_growing(pile):
    for b in pile.bottom_bonds().tolist():
        if pile.response(b, streaming=True).grows:
            return b
    return int(pile.bottom_bonds()[0])


def warm_up():
    t, _ = timed(lambda: displacement_histogram(
        TriangularPile(8, seed=0).response(0), [0, 7]))
    return t


def bench(H, repeats):
    rows = {k: [] for k in ("build", "response", "streaming", "P_h", "total")}
    log_dy = []
    heights = sorted({0, H // 4, H // 2, H - 1})
    for s in range(repeats):
        tb, pile = timed(lambda: TriangularPile(H, seed=s))
        b = first_growing(pile)
        tr, r = timed(lambda pile=pile, b=b: pile.response(b))
        ts, rs = timed(lambda pile=pile, b=b: pile.response(b, streaming=True))
        th, _ = timed(lambda r=r: displacement_histogram(r, heights))
        assert rs.log_Dy == r.log_Dy
        log_dy.append(r.log_Dy)
        for k, v in zip(rows, (tb, tr, ts, th, tb + tr + th)):
            rows[k].append(v)
        del pile, r, rs
    out = {k: statistics.median(v) for k, v in rows.items()}
    out.update(H=H, W=H, sites=H * H, log_Dy=statistics.median(log_dy))
    return out


def peak_mb():
    """Peak RSS of this process: VmHWM (Linux; reset by exec, unlike
    ru_maxrss, which a child inherits from the forking parent), else ru_maxrss."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child(H, W, streaming):
    """Subprocess body: build + one response, print time and peak RSS."""
    TriangularPile(4, seed=0).response(0, streaming=streaming)   # cache load, not timed
    base = peak_mb()
    t0 = time.perf_counter()
    pile = TriangularPile(H, width=W, seed=0)
    t1 = time.perf_counter()
    r = pile.response(int(pile.bottom_bonds()[0]), streaming=streaming)
    t2 = time.perf_counter()
    print(json.dumps(dict(H=H, W=W, streaming=streaming, build=t1 - t0, response=t2 - t1,
                          log_Dy=r.log_Dy, base_MB=base,
                          maxrss_MB=peak_mb())))


def lean_child(H, W, store):
    """Subprocess body: lean build + streamed responses with P_h at 4 heights,
    bottom bonds 0, 1, ... until one grows (at most 4 tried; each timed)."""
    heights = sorted({0, H // 4, H // 2, H - 1})
    LeanPile(4, seed=0, store=store).response(0, heights=[0, 3])   # cache load, not timed
    base = peak_mb()
    t0 = time.perf_counter()
    pile = LeanPile(H, W, seed=0, store=store)
    t1 = time.perf_counter()
    times, r = [], None
    for b in range(4):
        t = time.perf_counter()
        r = pile.response(b, heights=heights)
        times.append(time.perf_counter() - t)
        if r.grows:
            break
    h = r.histogram
    print(json.dumps(dict(H=H, W=W, streaming="lean-" + store, build=t1 - t0,
                          response=times[-1], responses_tried=len(times), bond=b,
                          grows=r.grows, log_Dy=r.log_Dy, heights=heights,
                          P_h_total=h.total.tolist(), P_h_zeros=h.zeros.tolist(),
                          stored_MB=pile.stored_bytes / 2 ** 20,
                          base_MB=base, maxrss_MB=peak_mb())))


def memory(H, W, streaming):
    if isinstance(streaming, str):
        base = [sys.executable, __file__, "--_lean_child", str(H), str(W), streaming[5:]]
        p = subprocess.run(base, capture_output=True, text=True, check=True)
        return json.loads(p.stdout.strip().splitlines()[-1])
    base = [sys.executable, __file__, "--_child", str(H), str(W), str(int(streaming))]
    p = subprocess.run(base, capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--H", type=int, nargs="+", default=[256, 512, 1000, 2000])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", help="write the results to this file")
    ap.add_argument("--no-memory", action="store_true", help="skip the subprocess runs")
    ap.add_argument("--lean-H", type=int, default=10000,
                    help="size of the lean streaming run (W = H; 0 skips it)")
    ap.add_argument("--_child", nargs=3, type=int, help=argparse.SUPPRESS)
    ap.add_argument("--_lean_child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a._child:
        return child(a._child[0], a._child[1], bool(a._child[2]))
    if a._lean_child:
        return lean_child(int(a._lean_child[0]), int(a._lean_child[1]), a._lean_child[2])
    res = {"warm_up_s": warm_up(), "sizes": [], "memory": []}
    print(f"warm-up (compile or cache load, 8x8 pile): {res['warm_up_s']:.3f} s")
    print(f"median of {a.repeats} repeats, one sample per repeat, W = H; seconds")
    hdr = ("H", "sites", "build", "response", "streaming", "P_h(4 h)", "total", "ln D_y")
    print("{:>6} {:>10} {:>8} {:>9} {:>10} {:>9} {:>8} {:>9}".format(*hdr))
    for H in a.H:
        r = bench(H, a.repeats)
        res["sizes"].append(r)
        print(f"{H:>6} {r['sites']:>10.3g} {r['build']:>8.4f} {r['response']:>9.4f} "
              f"{r['streaming']:>10.4f} {r['P_h']:>9.5f} {r['total']:>8.4f} {r['log_Dy']:>9.2f}")
    big = [x for x in res["sizes"] if x["H"] == 2000]
    if big:
        ok = "met" if big[0]["total"] < 0.3 else "NOT met"
        print(f"target H = 2000 build + response + D_y + P_h < 0.3 s: {ok} "
              f"({big[0]['total']:.3f} s)")
    if not a.no_memory:
        print("\npeak memory (fresh subprocess: import + build + one response)")
        print("{:>6} {:>6} {:>10} {:>8} {:>9} {:>10} {:>14}".format(
            "H", "W", "mode", "build", "response", "peak MB", "after import"))
        runs = [(2000, 2000, False), (2000, 2000, True), (10000, 2000, True)]
        for H, W, s in runs:
            m = memory(H, W, s)
            res["memory"].append(m)
            print(f"{H:>6} {W:>6} {'streaming' if s else 'full':>10} {m['build']:>8.3f} "
                  f"{m['response']:>9.3f} {m['maxrss_MB']:>10.0f} {m['base_MB']:>14.0f}")
        print("note: TriangularPile keeps per-site arrays (~30 B/site), so its H = 10^4 run "
              "uses W = 2000; the lean pile below stores 1 B/site.")
        for store in ("codes", "checkpoints") if a.lean_H else ():
            m = memory(a.lean_H, a.lean_H, "lean-" + store)
            res["memory"].append(m)
            tot = m["build"] + m["response"]
            print(f"{m['H']:>6} {m['W']:>6} {'lean-' + store[:5]:>10} {m['build']:>8.3f} "
                  f"{m['response']:>9.3f} {m['maxrss_MB']:>10.0f} {m['base_MB']:>14.0f}")
            print(f"  store={store!r}: build + one streamed response with P_h at "
                  f"{len(m['heights'])} heights (bond {m['bond']}, grows={m['grows']}, "
                  f"{m['responses_tried']} tried) {tot:.2f} s "
                  f"(target 30 s: {'met' if tot < 30 else 'NOT met'}), "
                  f"peak {m['maxrss_MB']:.0f} MB"
                  f" (target 200 MB: {'met' if m['maxrss_MB'] < 200 else 'NOT met'}; "
                  f"{m['maxrss_MB'] - m['base_MB']:.0f} MB above the import baseline; "
                  f"{m['stored_MB']:.1f} MB stored)")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
