"""Frictional decomposition: time and agreement with the exact rank.

Runs, side by side on the same packings:

* ``rigidity.decompose_frictional`` (exact, modular linear algebra),
* ``rigidity.plain_33_count`` (the (3, 3) multigraph count of the field),
* optionally RigidLibrary's ``Pebbles.py`` (Henkes et al.), if ``--rigidlib DIR``
  points at a checkout (never part of this repository), on the packings
  without pinned disks and small enough for its pure-Python game.

Packings: triangular crystals of equal disks with vacancies (exactly
touching in floats up to rounding; a pinned bottom row), and disordered
two-contact growth packings from ``tests/naive.py``.  Each sticking or
sliding label is drawn at random.

    OMP_NUM_THREADS=1 python benchmarks/bench_frictional.py [--sizes 1e3 1e4 1e5]
        [--disordered 1e3 1e4] [--small 60] [--rigidlib /path/to/RigidLibrary]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import time
import types

import numpy as np
from scipy.spatial import cKDTree

from rigidity import FrictionalNetwork, decompose_frictional, plain_33_count


def crystal(n_target, seed, vacancy=0.1, p_slide=0.3, pin_floor=True):
    """Triangular crystal of unit disks (diameter 2) with vacancies."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n_target / (1 - vacancy))))
    i, j = np.meshgrid(np.arange(side), np.arange(side))
    pos = np.stack([2.0 * i + (j % 2), np.sqrt(3.0) * j], -1).reshape(-1, 2)
    pos = pos[rng.random(len(pos)) > vacancy]
    pairs = cKDTree(pos).query_pairs(2.0 + 1e-9, output_type="ndarray")
    sliding = rng.random(len(pairs)) < p_slide
    pinned = np.flatnonzero(pos[:, 1] < 0.5) if pin_floor else None
    return FrictionalNetwork(pos, np.ones(len(pos)), pairs, sliding=sliding, pinned=pinned)


def disordered(n, seed, p_slide=0.3):
    """Polydisperse touching packing (radii U(0.5, 1)) grown in a square by
    two-contact placements, with a cell grid: every contact touches to
    rounding, every other pair is clear by more than 1e-4.  Disks with
    centre y < 2 are pinned."""
    rng = np.random.default_rng([seed, 99])
    W = 1.45 * np.sqrt(n)
    cell = 2.0
    grid = {}
    pos = np.zeros((n, 2))
    rad = np.zeros(n)

    def add(k, x, r):
        pos[k], rad[k] = x, r
        grid.setdefault((int(x[0] // cell), int(x[1] // cell)), []).append(k)

    def near(x, reach):
        cx, cy = int(x[0] // cell), int(x[1] // cell)
        span = int(np.ceil(reach / cell))
        out = []
        for a in range(cx - span, cx + span + 1):
            for b in range(cy - span, cy + span + 1):
                out += grid.get((a, b), ())
        return np.array(out, dtype=np.int64)

    add(0, np.array([W / 2, W / 2]), 0.75)
    add(1, np.array([W / 2 + 0.75 + 0.6, W / 2]), 0.6)
    m, active, contacts = 2, [0, 1], [(0, 1)]
    while m < n and active:
        a = int(rng.integers(len(active)))
        i = active[a]
        r = rng.uniform(0.5, 1.0)
        nb = near(pos[i], 4.0)
        dist = np.hypot(*(pos[nb] - pos[i]).T)
        cand = nb[(nb != i) & (dist < rad[i] + rad[nb] + 2 * r)]
        ok = False
        for _ in range(4):
            if not cand.size:
                break
            j = int(cand[rng.integers(cand.size)])
            a_, b_ = rad[i] + r, rad[j] + r
            d = pos[j] - pos[i]
            D = np.hypot(*d)
            if not abs(a_ - b_) < D < a_ + b_:
                continue
            t = (a_ * a_ - b_ * b_ + D * D) / (2 * D)
            h = np.sqrt(a_ * a_ - t * t)
            e = d / D
            x = pos[i] + t * e + rng.choice([-1, 1]) * h * np.array([-e[1], e[0]])
            if not (0 < x[0] < W and 0 < x[1] < W):
                continue
            ks = near(x, 3.0)
            ks = ks[(ks != i) & (ks != j)]
            if not ks.size or (np.hypot(*(pos[ks] - x).T) - r - rad[ks]).min() > 1e-4:
                add(m, x, r)
                contacts += [(i, m), (j, m)]
                active.append(m)
                m += 1
                ok = True
                break
        if not ok and rng.random() < 0.3:
            active[a] = active[-1]
            active.pop()
    pos, rad = pos[:m], rad[:m]
    c = np.array(contacts, dtype=np.int64)
    sliding = rng.random(len(c)) < p_slide
    return FrictionalNetwork(pos, rad, c, sliding=sliding,
                             pinned=np.flatnonzero(pos[:, 1] < 2.0))


def growth(n, seed, p_slide=0.3):
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
    import naive

    pos, rad, pin = naive.build_growth(n, seed, three=0.2)
    c = naive.touching_contacts(pos, rad)
    return FrictionalNetwork(pos, rad, c, sliding=naive.random_sliding(c, seed, p_slide),
                             pinned=pin)


def rigidlib_rank(fn, path):
    """Rank by RigidLibrary's (3, 3) game (no pinned disks)."""
    if path not in sys.path:
        sys.path.insert(0, path)
    from Pebbles import Pebbles

    conf = types.SimpleNamespace(
        N=fn.n_disks, ncon=fn.n_contacts, I=fn.contacts[:, 0].copy(),
        J=fn.contacts[:, 1].copy(), fullmobi=fn.sliding.astype(int))
    with contextlib.redirect_stdout(io.StringIO()):
        game = Pebbles(conf, 3, 3)
        game.play_game()
    return game.ncon2 - game.fail


def timed(f, *a):
    t = time.perf_counter()
    out = f(*a)
    return out, time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", nargs="*", type=float, default=[1e3, 1e4, 1e5])
    ap.add_argument("--rigidlib", default=None)
    ap.add_argument("--rigidlib-max", type=int, default=1500)
    ap.add_argument("--small", type=int, default=40, help="small growth packings compared")
    ap.add_argument("--disordered", nargs="*", type=float, default=[1e3, 1e4],
                    help="sizes of the disordered packings (their pure-Python builder is slow)")
    args = ap.parse_args()
    decompose_frictional(crystal(50, 0))  # compile / load the kernels
    plain_33_count(crystal(50, 0))
    print("crystals with vacancies (pinned floor):")
    print(f"{'disks':>8} {'contacts':>9} {'rank':>8} {'dof':>5} {'t exact':>8} "
          f"{'(3,3) dof':>9} {'t (3,3)':>8}")
    for size in args.sizes:
        fn = crystal(int(size), 1)
        d, t1 = timed(decompose_frictional, fn)
        p, t2 = timed(plain_33_count, fn)
        print(f"{fn.n_disks:8d} {fn.n_contacts:9d} {d.rank:8d} {d.dof:5d} {t1:8.2f} "
              f"{p['dof']:9d} {t2:8.3f}", flush=True)
    print("\ndisordered two-contact growth packings (pinned bottom strip):")
    for size in args.disordered:
        fn, tb = timed(disordered, int(size), 3)
        d, t1 = timed(decompose_frictional, fn)
        p, t2 = timed(plain_33_count, fn)
        print(f"{fn.n_disks:8d} {fn.n_contacts:9d} {d.rank:8d} {d.dof:5d} {t1:8.2f} "
              f"{p['dof']:9d} {t2:8.3f}   (built in {tb:.0f} s)", flush=True)
    print(f"\ngrowth packings, no pinned disk, 10-60 disks, {args.small} of them:")
    wrong33 = wrong_rl = n_rl = rl_vs_33 = 0
    t_ex = t_33 = t_rl = 0.0
    for s in range(args.small):
        fn = growth(10 + s % 51, s, p_slide=(0.2, 0.5, 0.8)[s % 3])
        d, t1 = timed(decompose_frictional, fn)
        p, t2 = timed(plain_33_count, fn)
        t_ex += t1
        t_33 += t2
        wrong33 += p["rank"] != d.rank
        if args.rigidlib:
            r, t3 = timed(rigidlib_rank, fn, args.rigidlib)
            t_rl += t3
            n_rl += 1
            wrong_rl += r != d.rank
            rl_vs_33 += r != p["rank"]
    print(f"  plain (3,3) wrong on {wrong33}/{args.small}; time exact {t_ex:.2f} s, "
          f"(3,3) {t_33:.2f} s")
    if args.rigidlib:
        print(f"  RigidLibrary wrong on {wrong_rl}/{n_rl}, differs from plain_33_count on "
              f"{rl_vs_33}/{n_rl}; time {t_rl:.2f} s")
        print("\ncrystals without pinned disks, RigidLibrary side by side:")
        for size in (200, 500, args.rigidlib_max):
            fn = crystal(size, 2, pin_floor=False)
            d, t1 = timed(decompose_frictional, fn)
            p, t2 = timed(plain_33_count, fn)
            r, t3 = timed(rigidlib_rank, fn, args.rigidlib)
            print(f"  {fn.n_disks:6d} disks: exact rank {d.rank} ({t1:.2f} s), (3,3) "
                  f"{p['rank']} ({t2:.3f} s), RigidLibrary {r} ({t3:.2f} s)", flush=True)


if __name__ == "__main__":
    main()
