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
  + full response + P_h (target < 0.3 s at H = 2000), and the process CPU
  time of build + full response (its median is printed beside the wall-time
  target of 0.15 s at H = 2000);
* against a plain-numpy prototype (:func:`numpy_build`,
  :func:`numpy_response`: the same formulas vectorised over the W/2 sites of
  a half-level) at ``--numpy-H`` (default 500): build + full response of
  bottom bond 0 on the same uniforms, checked bit-identical (codes, forces,
  ``dy``), and the ratio of the medians (target >= 20), in wall time and in
  process CPU time (less sensitive to other jobs on the machine); the H =
  2000 build + one full response is compared with 0.15 s;
* peak memory: the peak RSS (VmHWM, else ``ru_maxrss``) of a fresh
  subprocess doing build + response (single runs, after a warm-up on a
  tiny pile; "after import" is the peak before the build).
  ``TriangularPile`` stores per-site arrays (one configuration byte and two
  forces per site), so its streaming H = 10^4 run uses W = 2000;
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
import statistics
import subprocess
import sys
import time

import numpy as np
from _proc import maxrss_mb, status_mb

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
    rows = {k: [] for k in ("build", "response", "streaming", "P_h", "total",
                            "build_response_cpu")}
    log_dy = []
    heights = sorted({0, H // 4, H // 2, H - 1})
    for s in range(repeats):
        c0 = time.process_time()
        tb, pile = timed(lambda: TriangularPile(H, seed=s))
        cb = time.process_time() - c0
        b = first_growing(pile)
        c0 = time.process_time()
        tr, r = timed(lambda pile=pile, b=b: pile.response(b))
        rows["build_response_cpu"].append(cb + time.process_time() - c0)
        ts, rs = timed(lambda pile=pile, b=b: pile.response(b, streaming=True))
        th, _ = timed(lambda r=r: displacement_histogram(r, heights))
        assert rs.log_Dy == r.log_Dy
        log_dy.append(r.log_Dy)
        for k, v in zip(("build", "response", "streaming", "P_h", "total"),
                        (tb, tr, ts, th, tb + tr + th)):
            rows[k].append(v)
        del pile, r, rs
    out = {k: statistics.median(v) for k, v in rows.items()}
    out.update(H=H, W=H, sites=H * H, log_Dy=statistics.median(log_dy))
    return out


# ------------------------------------------------------------ numpy prototype
def numpy_build(H, W, u, p_S=0.5):
    """Plain-numpy prototype of the isostatic lattice build: the same S/R/L
    rule (fair coin on ties) and force formulas as the compiled kernel,
    vectorised over the W/2 sites of a half-level (no numba).  Returns the
    codes (N,) int8 and the forces (2N,) in the kernel's bond order."""
    config = np.empty(H * W, np.int8)
    forces = np.empty(2 * H * W)
    coin = p_S + 0.5 * (1.0 - p_S)
    buf = np.zeros((2, W, 2))
    for t in range(2 * H - 1, -1, -1):
        k, row = t // 2, (t // 2) % 2
        low = (k + 1) % 2
        c = np.arange(t % 2, W, 2)
        i = k * W + c
        gx = buf[row, c, 0]
        gy = buf[row, c, 1] - 1.0
        uu = u[i]
        cfg = np.where(uu < p_S, 0, np.where(gx > 0, 1, np.where(gx < 0, 2,
                                                                 np.where(uu < coin, 1, 2))))
        config[i] = cfg
        A = -gy - 0.5 * gx
        B = -gy + 0.5 * gx
        fv = np.where(cfg == 0, 0.0, np.where(cfg == 1, A, B))
        fll = np.where(cfg == 0, A, np.where(cfg == 1, 0.0, -gx))
        flr = np.where(cfg == 0, B, np.where(cfg == 1, gx, 0.0))
        forces[2 * i] = np.where(cfg == 0, fll, fv)
        forces[2 * i + 1] = np.where(cfg == 2, fll, flr)
        rll = row if t % 2 == 1 else low
        cl, cr = (c - 1) % W, (c + 1) % W
        buf[low, c, 1] -= fv
        buf[rll, cl, 0] -= fll
        buf[rll, cl, 1] -= 0.5 * fll
        buf[rll, cr, 0] += np.where(cfg != 2, flr, -0.0)
        buf[rll, cr, 1] -= 0.5 * flr
        if t % 2 == 0 and k > 0:
            buf[row] = 0.0
    return config, forces


def numpy_response(H, W, config, site, direction, dl=1.0):
    """Plain-numpy prototype of the scaled bottom-up response (full field):
    per half-level the kernel's site solves, vectorised; per layer the
    power-of-two rescaling.  Returns ``dy`` of the pile sites (H W,)."""
    cfgs = config.reshape(H, W)
    prev = np.zeros((W, 2))
    dy = np.zeros((H, W))
    e = 0
    k0 = site // W
    for k in range(k0, H):
        cur = np.zeros((W, 2))
        for half in (0, 1):
            low = prev if half == 0 else cur
            c = np.arange(half, W, 2)
            cl, cr = (c - 1) % W, (c + 1) % W
            d = np.zeros((3, c.size))
            if site // W == k and site % W % 2 == half:
                d[direction, (site % W) // 2] = dl
            cfg = cfgs[k, c]
            a = d[1] + low[cl, 0] + 0.5 * low[cl, 1]
            b = d[2] - low[cr, 0] + 0.5 * low[cr, 1]
            Yv = prev[c, 1] + d[0]
            Xr = low[cr, 0] + 0.5 * (Yv - low[cr, 1]) - d[2]
            Xl = low[cl, 0] - 0.5 * (Yv - low[cl, 1]) + d[1]
            cur[c, 0] = np.where(cfg == 0, 0.5 * (a - b), np.where(cfg == 1, Xr, Xl))
            cur[c, 1] = np.where(cfg == 0, a + b, Yv)
        m = np.abs(cur).max()
        if m > 0:
            sh = int(np.frexp(m)[1])
            cur = np.ldexp(cur, -sh)
            e += sh
        with np.errstate(over="ignore"):
            dy[k] = np.ldexp(cur[:, 1], e)
        prev = cur
    return dy.ravel()


def bench_numpy(H, repeats):
    """The compiled build + full response against the numpy prototype on the
    same uniforms (W = H, seed = repeat index): medians of both, their ratio,
    and a check that codes, forces and ``dy`` agree bit for bit."""
    rows = {"compiled": [], "numpy": [], "compiled_cpu": [], "numpy_cpu": []}
    for s in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        pile = TriangularPile(H, seed=s)
        r = pile.response(0)
        rows["compiled"].append(time.perf_counter() - t0)
        rows["compiled_cpu"].append(time.process_time() - c0)
        u = np.random.default_rng(s).random(H * H)
        t0, c0 = time.perf_counter(), time.process_time()
        cfg, f = numpy_build(H, H, u)
        dy = numpy_response(H, H, cfg, 0, pile.bond_site_direction(0)[1])
        rows["numpy"].append(time.perf_counter() - t0)
        rows["numpy_cpu"].append(time.process_time() - c0)
        same = (np.array_equal(cfg, pile.config[:H * H]) and np.array_equal(f, pile.forces)
                and np.array_equal(dy, r.dy[:H * H]))
        if not same:
            raise AssertionError(f"numpy prototype disagrees with the kernels at H = {H}")
    out = {k: statistics.median(v) for k, v in rows.items()}
    out.update(H=H, ratio=out["numpy"] / out["compiled"],
               ratio_cpu=out["numpy_cpu"] / out["compiled_cpu"], bit_identical=True)
    return out


def peak_mb():
    """Peak RSS of this process: VmHWM (Linux; reset by exec, unlike
    ru_maxrss, which a child inherits from the forking parent), else ru_maxrss."""
    hwm = status_mb("VmHWM:")
    return maxrss_mb() if hwm is None else hwm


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
    ap.add_argument("--numpy-H", type=int, nargs="*", default=[500],
                    help="sizes of the comparison with the numpy prototype (none: skip)")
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
        br = big[0]["build"] + big[0]["response"]
        print(f"target H = 2000 build + one response <= 0.15 s: "
              f"{'met' if br <= 0.15 else 'NOT met'} ({br:.3f} s); CPU time "
              f"{big[0]['build_response_cpu']:.3f} s (median of the sums)")
    res["numpy"] = []
    for H in a.numpy_H:
        r = bench_numpy(H, a.repeats)
        res["numpy"].append(r)
        print(f"numpy prototype, H = W = {H}, build + full response (bit-identical): "
              f"compiled {r['compiled']:.4f} s, numpy {r['numpy']:.3f} s, "
              f"ratio {r['ratio']:.1f} (target >= 20: {'met' if r['ratio'] >= 20 else 'NOT met'}); "
              f"CPU time {r['compiled_cpu']:.4f} s / {r['numpy_cpu']:.3f} s, "
              f"ratio {r['ratio_cpu']:.1f}")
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
        print("note: TriangularPile keeps per-site arrays (~17 B/site), so its H = 10^4 run "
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
