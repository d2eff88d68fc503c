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

Scaling (docs/frictional_speed.md): time, peak memory, fill and elimination
work against n on crystals and on disordered packings grown by a compiled
two-contact placement (deposition piles on a pinned floor, all sticking or
with 30 % / 70 % sliding contacts; square growth), each case in a fresh
process, with the growth exponents of a log-log fit:

    OMP_NUM_THREADS=1 python benchmarks/bench_frictional.py --scaling 1e3 1e4 1e5
        [--json out.json]
"""

# numba's nopython mode draws with the legacy np.random functions (seeded in the kernel)
# ruff: noqa: NPY002
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import resource
import subprocess
import sys
import time
import types

import numpy as np
from scipy.spatial import cKDTree

from rigidity import FrictionalNetwork, decompose_frictional, plain_33_count
from rigidity.jit import jit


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


# ------------------------------------------- compiled growth of large packings

CLEAR = 1e-4  # every non-contact pair is clear by more than this


@jit
def _cell_of(x, y, cell, nx, ny):
    cx = min(max(int(x // cell), 0), nx - 1)
    cy = min(max(int(y // cell), 0), ny - 1)
    return cx, cy


@jit
def _clear(x, y, r, pos, rad, head, nxt, cell, nx, ny, a, b, c):
    cx, cy = _cell_of(x, y, cell, nx, ny)
    for gx in range(max(cx - 2, 0), min(cx + 3, nx)):
        for gy in range(max(cy - 2, 0), min(cy + 3, ny)):
            k = head[gx * ny + gy]
            while k >= 0:
                if k != a and k != b and k != c:
                    if np.hypot(pos[k, 0] - x, pos[k, 1] - y) - r - rad[k] <= CLEAR:
                        return False
                k = nxt[k]
    return True


@jit
def _three(x1, y1, r1, x2, y2, r2, x3, y3, r3, rlo, rhi):
    """Disk tangent to three disks, (x, y, r, ok): closed form + Newton."""
    a11, a12, a21, a22 = 2 * (x2 - x1), 2 * (y2 - y1), 2 * (x3 - x1), 2 * (y3 - y1)
    det = a11 * a22 - a12 * a21
    if abs(det) < 1e-12:
        return 0.0, 0.0, 0.0, False
    b1, b2 = 2 * (r2 - r1), 2 * (r3 - r1)
    c1 = x2 * x2 + y2 * y2 - x1 * x1 - y1 * y1 - r2 * r2 + r1 * r1
    c2 = x3 * x3 + y3 * y3 - x1 * x1 - y1 * y1 - r3 * r3 + r1 * r1
    # centre = x0 + r * x1d with A x0 = c, A x1d = -b
    x0 = (a22 * c1 - a12 * c2) / det
    y0 = (-a21 * c1 + a11 * c2) / det
    ux = (a22 * -b1 - a12 * -b2) / det
    uy = (-a21 * -b1 + a11 * -b2) / det
    qx, qy = x0 - x1, y0 - y1
    qa = ux * ux + uy * uy - 1.0
    qb = 2 * (qx * ux + qy * uy) - 2 * r1
    qc = qx * qx + qy * qy - r1 * r1
    disc = qb * qb - 4 * qa * qc
    if disc < 0 or abs(qa) < 1e-14:
        return 0.0, 0.0, 0.0, False
    for s in (1.0, -1.0):
        rr = (-qb + s * np.sqrt(disc)) / (2 * qa)
        if not (rlo <= rr <= rhi):
            continue
        z0, z1, z2 = x0 + rr * ux, y0 + rr * uy, rr
        X = np.array([x1, x2, x3])
        Y = np.array([y1, y2, y3])
        R = np.array([r1, r2, r3])
        J = np.empty((3, 3))
        F = np.empty(3)
        ok = True
        for _ in range(6):
            for q in range(3):
                dx, dy = z0 - X[q], z1 - Y[q]
                h = np.hypot(dx, dy)
                F[q] = h - z2 - R[q]
                J[q, 0], J[q, 1], J[q, 2] = dx / h, dy / h, -1.0
            if abs(np.linalg.det(J)) < 1e-9:
                ok = False
                break
            st = np.linalg.solve(J, F)
            z0, z1, z2 = z0 - st[0], z1 - st[1], z2 - st[2]
        if not ok:
            continue
        worst = 0.0
        for q in range(3):
            worst = max(worst, abs(np.hypot(z0 - X[q], z1 - Y[q]) - z2 - R[q]))
        if worst < 1e-13 and rlo <= z2 <= rhi:
            return z0, z1, z2, True
    return 0.0, 0.0, 0.0, False


@jit
def grow_kernel(n, W, H, floor, three, seed, rmin, rmax):
    """Touching packing of about n disks (radii U(rmin, rmax), rmax <= 1)
    grown by placements touching two disks, or three (Apollonius, probability
    ``three``).  ``floor``: start from a pinned row of disks on y = rmax
    with gaps and keep the upper solution (a deposition-like pile); else
    start from two disks in the middle of the W x H box, random side.
    Returns (pos, rad, contacts, n_floor)."""
    np.random.seed(seed)
    cell = 2.0
    nx, ny = int(W // cell) + 1, int(H // cell) + 1
    head = np.full(nx * ny, -1, np.int64)
    cap = n + int(W) + 4
    nxt = np.full(cap, -1, np.int64)
    pos = np.zeros((cap, 2))
    rad = np.zeros(cap)
    con = np.zeros((3 * cap, 2), np.int64)
    active = np.zeros(cap, np.int64)
    na = 0
    m = 0
    nc = 0
    nb = np.zeros(64, np.int64)
    if floor:
        x = 0.0
        while True:
            r = np.random.uniform(rmin, rmax)
            if x + 2 * r > W:
                break
            pos[m, 0], pos[m, 1], rad[m] = x + r, rmax, r
            x += 2 * r + np.random.uniform(0.2, 1.2) * rmin
            m += 1
    else:
        r0, r1 = 0.75, 0.6
        pos[0, 0], pos[0, 1], rad[0] = W / 2, H / 2, r0
        pos[1, 0], pos[1, 1], rad[1] = W / 2 + r0 + r1, H / 2, r1
        m = 2
        con[0, 0], con[0, 1] = 0, 1
        nc = 1
    n_floor = m if floor else 0
    for k in range(m):
        cx, cy = _cell_of(pos[k, 0], pos[k, 1], cell, nx, ny)
        nxt[k] = head[cx * ny + cy]
        head[cx * ny + cy] = k
        active[na] = k
        na += 1
    target = n + n_floor
    while m < target and na > 0:
        a = np.random.randint(na)
        i = active[a]
        # neighbours of i that a disk of radius <= rmax can touch with i
        cx, cy = _cell_of(pos[i, 0], pos[i, 1], cell, nx, ny)
        cnt = 0
        for gx in range(max(cx - 2, 0), min(cx + 3, nx)):
            for gy in range(max(cy - 2, 0), min(cy + 3, ny)):
                k = head[gx * ny + gy]
                while k >= 0:
                    dik = np.hypot(pos[k, 0] - pos[i, 0], pos[k, 1] - pos[i, 1])
                    if k != i and cnt < 64 and dik < rad[i] + rad[k] + 2 * rmax:
                        nb[cnt] = k
                        cnt += 1
                    k = nxt[k]
        ok = False
        for _ in range(4):
            if cnt == 0:
                break
            j = nb[np.random.randint(cnt)]
            k3 = -1
            if np.random.random() < three and cnt >= 2:
                k3 = nb[np.random.randint(cnt)]
                if k3 == j:
                    continue
                x, y, r, good = _three(pos[i, 0], pos[i, 1], rad[i], pos[j, 0], pos[j, 1], rad[j],
                                       pos[k3, 0], pos[k3, 1], rad[k3], 0.5 * rmin, rmax)
                if not good:
                    continue
            else:
                r = np.random.uniform(rmin, rmax)
                A, B = rad[i] + r, rad[j] + r
                dx, dy = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1]
                D = np.hypot(dx, dy)
                if not (abs(A - B) < D < A + B):
                    continue
                t = (A * A - B * B + D * D) / (2 * D)
                h = np.sqrt(A * A - t * t)
                ex, ey = dx / D, dy / D
                s = 1.0 if np.random.random() < 0.5 else -1.0
                x, y = pos[i, 0] + t * ex - s * h * ey, pos[i, 1] + t * ey + s * h * ex
                if floor:  # the upper solution
                    y2 = pos[i, 1] + t * ey - s * h * ex
                    if y2 > y:
                        x, y = pos[i, 0] + t * ex + s * h * ey, y2
            if not (rmax < x < W - rmax and rmax < y < H - rmax):
                continue
            if floor and y <= pos[0, 1]:
                continue
            if _clear(x, y, r, pos, rad, head, nxt, cell, nx, ny, i, j, k3):
                pos[m, 0], pos[m, 1], rad[m] = x, y, r
                cx, cy = _cell_of(x, y, cell, nx, ny)
                nxt[m] = head[cx * ny + cy]
                head[cx * ny + cy] = m
                con[nc, 0], con[nc, 1] = i, m
                con[nc + 1, 0], con[nc + 1, 1] = j, m
                nc += 2
                if k3 >= 0:
                    con[nc, 0], con[nc, 1] = k3, m
                    nc += 1
                active[na] = m
                na += 1
                m += 1
                ok = True
                break
        if not ok and np.random.random() < 0.3:
            na -= 1
            active[a] = active[na]
    return pos[:m].copy(), rad[:m].copy(), con[:nc].copy(), n_floor


def grown(n, seed, kind="pile", p_slide=0.3, three=0.0):
    """Disordered touching packing of about n free disks, radii U(0.5, 1).

    ``kind="pile"``: a deposition-like pile grown upward from a pinned floor
    row in a box 1.2 sqrt(n) wide and 3 sqrt(n) high (upper solutions);
    ``kind="square"``: grown from the centre of a 1.8 sqrt(n) square, either
    side, disks with centre y < min y + 2 pinned.  Checked: every contact
    touches (FrictionalNetwork), every other pair is clear by > CLEAR."""
    floor = kind == "pile"
    W = (1.2 if floor else 1.8) * np.sqrt(n)
    H = W * (2.5 if floor else 1.0)
    pos, rad, c, nf = grow_kernel(int(n), W, H, floor, three, int(seed), 0.5, 1.0)
    pairs = cKDTree(pos).query_pairs(2.0 + CLEAR, output_type="ndarray")
    gap = np.hypot(*(pos[pairs[:, 1]] - pos[pairs[:, 0]]).T) - rad[pairs].sum(1)
    assert int((gap <= CLEAR).sum()) == len(c), "a non-contact pair is not clear"
    pinned = np.arange(nf) if floor else np.flatnonzero(pos[:, 1] < pos[:, 1].min() + 2.0)
    sliding = np.random.default_rng([seed, 5]).random(len(c)) < p_slide
    return FrictionalNetwork(pos, rad, c, sliding=sliding, pinned=pinned)


def one_case(kind, n, p_slide, seed=1):
    """Time, peak RSS and fill of one decomposition (run in a fresh process)."""
    import random

    from rigidity.frictional import _kernels, _linalg

    fn = crystal(n, seed, p_slide=p_slide) if kind == "crystal" else grown(n, seed, kind, p_slide)
    decompose_frictional(crystal(50, 0))  # load the kernels
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    w, c = time.perf_counter(), time.process_time()
    d = decompose_frictional(fn)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    p = _linalg._random_prime(random.Random(1))
    ptr, cols, vals, owner, ncols, *_ = _linalg._system(fn, p)
    el = _kernels.echelon_kernel(ptr, cols, vals, ncols, p)
    tptr, tc, tv = _linalg._transpose_csr(ptr, cols, vals, ncols)
    rcm = _kernels.echelon_kernel(tptr, tc, tv, ptr.shape[0] - 1, p)  # before: one order
    elt, _ = _linalg._transposed_echelon(fn, p, _linalg._dissection_order(fn))
    return dict(kind=kind, p_slide=p_slide, n_disks=fn.n_disks, n_free=fn.n_disks - len(fn.pinned),
                n_contacts=fn.n_contacts, rows=fn.n_constraints, nnz=int(cols.shape[0]),
                rank=d.rank, n_floppy=d.n_floppy, n_clusters=d.n_clusters, wall=wall, cpu=cpu,
                peak_rss_mb=rss1 / 1024, rss_growth_mb=(rss1 - rss0) / 1024,
                fill_rows=int(el[3].shape[0]), work_rows=int(el[5]),
                fill_stress=int(elt[3].shape[0]), work_stress=int(elt[5]),
                fill_stress_rcm=int(rcm[3].shape[0]), work_stress_rcm=int(rcm[5]))


def scaling(sizes, kinds, out=None):
    """Each (kind, sliding fraction, size) in a fresh process; growth exponents."""
    rows = []
    print(f"{'kind':>8} {'slide':>5} {'disks':>7} {'contacts':>8} {'rank':>7} {'floppy':>6} "
          f"{'cpu s':>6} {'wall s':>6} {'rss MB':>6} {'fill rows':>9} {'work rows':>10} "
          f"{'fill stress':>11} {'work stress':>11} {'(RCM order)':>11}")
    for kind, ps in kinds:
        for n in sizes:
            cmd = [sys.executable, __file__, "--one", kind, str(int(n)), str(ps)]
            r = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                          text=True).stdout.splitlines()[-1])
            rows.append(r)
            print(f"{kind:>8} {ps:5.1f} {r['n_disks']:7d} {r['n_contacts']:8d} {r['rank']:7d} "
                  f"{r['n_floppy']:6d} {r['cpu']:6.2f} {r['wall']:6.2f} {r['rss_growth_mb']:6.0f} "
                  f"{r['fill_rows']:9d} {r['work_rows']:10d} {r['fill_stress']:11d} "
                  f"{r['work_stress']:11d} {r['work_stress_rcm']:11d}", flush=True)
        sel = [r for r in rows if r["kind"] == kind and r["p_slide"] == ps]
        if len(sel) >= 2:
            ln = np.log([r["n_disks"] for r in sel])
            for key in ("cpu", "work_rows", "work_stress", "work_stress_rcm", "fill_rows"):
                v = np.array([max(r[key], 1e-9) for r in sel])
                k = np.polyfit(ln, np.log(v), 1)[0]
                print(f"   {key} ~ n^{k:.2f}", end="")
            print()
    if out:
        with open(out, "w") as f:
            json.dump(rows, f, indent=1)
    return rows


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
    ap.add_argument("--scaling", nargs="*", type=float, default=None,
                    help="sizes of the scaling table (crystal, piles, square growth)")
    ap.add_argument("--json", default=None, help="write the scaling rows here")
    ap.add_argument("--one", nargs=3, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one_case(args.one[0], int(args.one[1]), float(args.one[2]))))
        return
    if args.scaling is not None:
        kinds = [("crystal", 0.3), ("pile", 0.0), ("pile", 0.3), ("pile", 0.7), ("square", 0.3)]
        scaling(args.scaling or [1e3, 1e4, 1e5], kinds, args.json)
        return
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
