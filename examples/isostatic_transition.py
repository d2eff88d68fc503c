"""The contact network of a disk pile becomes isostatic as the grains stiffen.

Moukarzel (Phys. Rev. Lett. 81, 1634 (1998)): with stiffness ``lambda k``, self stresses
scale as ``lambda k eps`` while load stresses ``f_L`` do not change; a self
stress must pull somewhere, and push-only contacts cannot pull, so once
``I = k eps / f_L >> 1`` the contact network of a polydisperse packing has
no redundant contact (it is isostatic, up to rattlers).  This script shows
the crossover on several piles, each built and swept as follows:

1. **Packing** (``--packing``).

   * ``layered`` (default): :func:`rigidity.testing.strategies.layered_packing`
     with side walls: rows of disks on a triangular arrangement of spacing 1,
     diameters uniform in ``[1 - d, 1 + d]`` (``d = --polydispersity``,
     default 0.05), centres jittered by ``--jitter`` (0.02) normal noise,
     row 0 (floor) and the first and last disk of every row (walls) pinned,
     all radii shrunk by a common factor until nothing overlaps
     (``gapped=True``).  About ``--n`` free disks (``sqrt(n) + 2`` columns).
   * ``deposition``: radii uniform in ``[1 - d, 1 + d]`` (default d = 0.15)
     deposited one at a time between walls onto a floor (rows / columns of
     pinned disks of radius 1).  Each disk is dropped at a random x and
     follows the geometric steepest-descent deposition: fall vertically
     until it touches a disk, roll downhill around it until it touches a
     second one; stop if the two contacts hold it against gravity, else
     keep rolling on the new one (or fall again when it rolls off).  Its
     radius is then multiplied by ``1 - shrink U(0, 1)`` (``--shrink``,
     1e-3) so that all gaps are generic.  Frictionless sequential
     deposition is *not* globally stable (later disks push earlier ones
     sideways), so a drop is kept only if :func:`rigidity.rigid_limit`
     of the pile is still feasible (else another x is tried, up to 30
     times); the pile stops growing when no drop is stable, typically
     after ~100 disks, and it is loose (few candidate contacts).  Kept as an
     option; the numbers in ``examples/figures`` use ``layered``.
2. **Contacts.**  Candidate contacts are the pairs with a gap ``<=
   --margin`` (:func:`rigidity.disk_contacts`), pinned-pinned pairs
   dropped; mismatch ``eps = R_i + R_j - |x_i - x_j|`` (``< 0``: a gap).
   Loads: the weight ``-r^2`` (area / pi, downward) on every free disk.
   Stiffness ``k = 1`` on every contact.
3. **Rigid limit** :func:`rigidity.rigid_limit` (LP): forces ``f_L`` of
   rigid grains; its active network must have ``n_redundant == 0``.
4. **Sweep** of the stiffness scale ``lambda`` on a log grid, solving
   :func:`rigidity.solve_unilateral` at each scale, with

       I = lambda k <|eps|> / <f_L>,

   ``<|eps|>`` the mean |mismatch| over the candidate contacts and ``<f_L>``
   the mean force of the active contacts of the rigid limit.  (This is not
   :attr:`rigidity.StiffnessScaling.isostaticity`, which uses rms values and
   the linear load stresses of the whole candidate network; the two differ
   by an O(1) factor.)  Recorded per point: active contacts, active
   contacts per free disk, coordination ``z`` (mean number of active
   contacts of a free disk, wall / floor contacts included), redundant
   active contacts (``decomposition.n_redundant`` of the active network,
   pinned disks pinned) per free disk, floppy modes (rattlers), whether the
   network is isostatic (``n_redundant == 0``; ``decomposition.is_isostatic``
   additionally requires no floppy mode, i.e. no rattler), largest overlap.
5. **Samples**: ``--samples`` piles (default 8, seeds ``--seed``,
   ``--seed + 1``, ...), each with its own rigid limit and I scale, swept
   over the same I grid; per I the mean, standard deviation, standard error,
   min and max over the samples and the fraction with no redundant contact.
6. A figure (redundant contacts per particle vs I, and z vs I: every sample,
   mean and +- one std band, rigid limits) and a JSON with all numbers
   (every sample and the summary), in ``--out``.

Run from the repository root::

    python examples/isostatic_transition.py              # default: 8 piles of ~300 disks
    python examples/isostatic_transition.py --quick      # tiny, a few seconds
    python examples/isostatic_transition.py --n 150 --seed 3 --points 15 \\
        --polydispersity 0.1 --out /tmp/iso --no-plot
    python examples/isostatic_transition.py --packing deposition --n 200

Caveats
-------
* The model is the *small-displacement* (linearised) one of
  :mod:`rigidity.mechanics.contacts`: contact normals are those of the undeformed
  packing, and only the listed candidate pairs can ever touch.  At small
  ``I`` the soft grains overlap a lot (overlaps comparable to, or larger
  than, the margin and the gaps), which is far outside the validity of a
  linearised model: the low-``I`` end is formal.  There the mismatches no
  longer matter and the active set tends to that of the loads alone (a
  plateau, below the number of candidates: some contacts open under the
  load-induced deformation even for very soft grains).
* Redundancy is counted by the pebble game (generic rigidity) on the
  active contacts; with walls and floor pinned the count is that of a
  finite framework (no periodic axis, on purpose).
* Contact stiffness is linear (no Hertz law).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from rigidity import Network, disk_contacts, rigid_limit, solve_unilateral
from rigidity.exceptions import FloppyNetworkError


def _log(msg):
    print(msg, flush=True)


# ------------------------------------------------------------ deposition
def _circle_hits(c, a, centres, radii_plus):
    """Intersections of the circle (c, a) with the circles (centres, b):
    angles (two per circle, nan when they do not meet)."""
    d = centres - c
    D = np.hypot(d[:, 0], d[:, 1])
    b = radii_plus
    with np.errstate(invalid="ignore", divide="ignore"):
        cosg = (a * a + D * D - b * b) / (2 * a * D)
    ok = (np.abs(cosg) <= 1) & (D > 0)
    g = np.where(ok, np.arccos(np.clip(cosg, -1, 1)), np.nan)
    phi = np.arctan2(d[:, 1], d[:, 0])
    return phi + g, phi - g


def _supports(p, cj, ck):
    """Do contacts with disks at cj, ck (normals towards p) hold p against
    gravity (push-only)?"""
    nj = (p - cj) / np.hypot(*(p - cj))
    nk = (p - ck) / np.hypot(*(p - ck))
    M = np.array([nj, nk]).T
    det = np.linalg.det(M)
    if abs(det) < 1e-12:
        return False
    ab = np.linalg.solve(M, np.array([0.0, 1.0]))
    return bool(ab[0] > 0 and ab[1] > 0)


def _deposit_one(x0, r, pos, rad, rng_guard=200):
    """Steepest-descent deposition of a disk of radius r dropped at x0 on the
    disks (pos, rad).  Returns its resting centre."""
    tol = 1e-12
    p = np.array([x0, np.inf])
    exclude = -1
    for _ in range(rng_guard):
        # free fall from p
        dx = pos[:, 0] - p[0]
        reach = r + rad
        cand = np.abs(dx) < reach
        if exclude >= 0:
            cand[exclude] = False
        yc = np.full(pos.shape[0], -np.inf)
        yc[cand] = pos[cand, 1] + np.sqrt(reach[cand] ** 2 - dx[cand] ** 2)
        yc[yc > p[1] + tol] = -np.inf
        j = int(np.argmax(yc))
        if not np.isfinite(yc[j]):
            raise RuntimeError("a disk fell through the floor")
        p = np.array([p[0], yc[j]])
        # roll on j (and on successive pivots)
        prev = -1
        for _ in range(rng_guard):
            cj = pos[j]
            a = r + rad[j]
            th = math.atan2(p[1] - cj[1], p[0] - cj[0])
            right = p[0] >= cj[0]  # rolls towards theta = 0 (right) or pi (left)
            if right:
                th_end = 0.0 if th >= 0 else th  # already below: falls at once
            else:
                th = th if th >= 0 else th + 2 * np.pi
                th_end = np.pi if th <= np.pi else th
            # first other disk met while rolling from th to th_end
            near = np.hypot(pos[:, 0] - cj[0], pos[:, 1] - cj[1]) < a + r + rad + 1e-9
            near[j] = False
            if prev >= 0:
                near[prev] = False
            idx = np.flatnonzero(near)
            best, best_th = -1, th_end
            if idx.size:
                t1, t2 = _circle_hits(cj, a, pos[idx], r + rad[idx])
                for t in (t1, t2):
                    if right:
                        t = np.mod(t + np.pi, 2 * np.pi) - np.pi  # in (-pi, pi]
                        hit = (t <= th + 1e-12) & (t >= th_end)
                        if np.any(hit):
                            m = int(np.argmax(np.where(hit, t, -np.inf)))
                            if t[m] >= best_th:
                                best, best_th = int(idx[m]), float(t[m])
                    else:
                        t = np.mod(t, 2 * np.pi)
                        hit = (t >= th - 1e-12) & (t <= th_end)
                        if np.any(hit):
                            m = int(np.argmin(np.where(hit, t, np.inf)))
                            if t[m] <= best_th:
                                best, best_th = int(idx[m]), float(t[m])
            p = cj + a * np.array([math.cos(best_th), math.sin(best_th)])
            if best < 0:  # rolled off j: fall again, from beside it
                exclude = j
                break
            k = best
            if _supports(p, cj, pos[k]):
                return p
            prev, j = j, k  # keep rolling, now on k
        else:
            raise RuntimeError("deposition: too many rolling steps")
    raise RuntimeError("deposition: too many falls")


def _feasible(pos, rad, pin, margin):
    """Can push-only forces along the candidate contacts hold the pile?"""
    net, eps, F = build_problem(pos, rad, pin, margin)
    try:
        rigid_limit(net, eps, F)
    except FloppyNetworkError:
        return False
    return True


def make_pile(n, seed, polydispersity, shrink, margin, tries=30):
    """Deposit n disks between walls on a floor (see the module docstring).

    Returns positions, radii, the boolean pinned mask (floor + walls), the
    width and the number of rejected drops."""
    rng = np.random.default_rng(seed)
    d = polydispersity
    r_free = rng.uniform(1 - d, 1 + d, n)
    width = 2.0 * max(4, int(round(math.sqrt(n))))  # ~ sqrt(n) disks per layer
    height_est = 2.0 * n / (width / 2) * 1.2 + 6
    floor_x = np.arange(0.0, width + 1e-9, 2.0)
    walls_y = np.arange(2.0, height_est + 2.0, 2.0)
    pos = [np.stack([floor_x, np.zeros_like(floor_x)], 1),
           np.stack([np.zeros_like(walls_y), walls_y], 1),
           np.stack([np.full_like(walls_y, width), walls_y], 1)]
    pos = np.concatenate(pos)
    rad = np.ones(pos.shape[0])
    n_pin = pos.shape[0]
    pin = np.ones(n_pin, dtype=bool)
    rejected = 0
    for i in range(n):
        r = r_free[i]
        for _ in range(tries):
            x0 = rng.uniform(1 + r, width - 1 - r)
            p = _deposit_one(x0, r, pos, rad)
            # shrink the new disk a little: generic gaps with its supports
            r_new = r * (1.0 - shrink * rng.uniform(0.0, 1.0))
            pos2, rad2 = np.vstack([pos, p]), np.append(rad, r_new)
            pin2 = np.append(pin, False)
            if _feasible(pos2, rad2, pin2, margin):
                pos, rad, pin = pos2, rad2, pin2
                break
            rejected += 1
        else:  # the surface cannot hold any further disk: stop here
            _log(f"deposition stopped after {i} disks: no stable drop in {tries} tries")
            break
    if pos[:, 1].max() > walls_y.max():
        raise RuntimeError("the pile is higher than its walls")
    bonds, eps = disk_contacts(pos, rad, margin=0.0)
    if bonds.shape[0]:
        keep = ~(pin[bonds[:, 0]] & pin[bonds[:, 1]])
        worst = float(eps[keep].max()) if keep.any() else 0.0
        if worst > 0:
            raise RuntimeError(f"deposition produced an overlap {worst:g}")
    return pos, rad, pin, width, rejected


def build_problem(pos, rad, pin, margin):
    bonds, eps = disk_contacts(pos, rad, margin=margin)
    keep = ~(pin[bonds[:, 0]] & pin[bonds[:, 1]])
    bonds, eps = bonds[keep], eps[keep]
    pinned = np.flatnonzero(pin)
    F = np.zeros_like(pos)
    F[:, 1] = -rad ** 2
    F[pinned] = 0.0
    return Network(pos, bonds, pinned=pinned), eps, F


def layered_pile(n, seed, polydispersity, jitter, margin):
    """The ``layered`` packing of about ``n`` free disks: ``sqrt(n) + 2`` columns between
    pinned walls, ``n / sqrt(n)`` rows on a pinned floor, gapped
    (:func:`rigidity.testing.strategies.layered_packing`).  Returns ``(network,
    mismatch, loads, radii, width)``."""
    from rigidity.testing.strategies import layered_packing

    cols = max(4, int(round(math.sqrt(n))) + 2)
    layers = max(1, int(round(n / (cols - 2))))
    prob = layered_packing(layers, cols, seed=seed, polydispersity=polydispersity,
                           jitter=jitter, margin=margin, periodic=False, gapped=True)
    return (prob.network, np.asarray(prob.mismatch), np.asarray(prob.loads),
            np.asarray(prob.radii), float(cols))

def _record(state, net, n_free, pin, eps_mean, fl_mean, lam):
    act = np.asarray(state.active)
    b = net.bonds[act]
    deg = np.bincount(b.reshape(-1), minlength=net.n_sites)
    dec = state.decomposition
    overl = np.asarray(state.gaps)[act]
    return {
        "scale": lam,
        "I": lam * eps_mean / fl_mean if np.isfinite(lam) else math.inf,
        "n_active": int(act.sum()),
        "contacts_per_particle": float(act.sum()) / n_free,
        "z": float(deg[~pin].mean()),
        "n_redundant": int(state.n_redundant),
        "redundant_per_particle": state.n_redundant / n_free,
        "n_floppy": int(dec.n_floppy),
        "no_redundant": bool(state.n_redundant == 0),
        "is_isostatic": bool(dec.is_isostatic),
        "max_overlap": float(overl.max()) if overl.size else 0.0,
        "iterations": int(state.iterations),
        "relative_residual": float(state.relative_residual),
    }


def run_one(args, seed):
    """One pile (seed ``seed``): its rigid limit and the sweep over I."""
    t0 = time.perf_counter()
    if args.packing == "deposition":
        pos, rad, pin, width, rejected = make_pile(args.n, seed, args.polydispersity,
                                                   args.shrink, args.margin)
        _log(f"deposition: {rejected} drops rejected (the pile could not hold them)")
        net, eps, F = build_problem(pos, rad, pin, args.margin)
    else:
        net, eps, F, rad, width = layered_pile(args.n, seed, args.polydispersity, args.jitter,
                                               args.margin)
        pos, pin, rejected = net.positions, np.asarray(net.is_pinned), 0
    n_free = int((~pin).sum())
    _log(f"pile ({args.packing}): {n_free} free disks, {int(pin.sum())} pinned (floor + walls), "
         f"width {width:g}, height {pos[~pin, 1].max():.1f}; {net.n_bonds} candidate contacts "
         f"(gap <= {args.margin:g}), max eps {eps.max():.3g}  "
         f"[{time.perf_counter() - t0:.1f} s]")

    t1 = time.perf_counter()
    rl = rigid_limit(net, eps, F)
    fl = np.asarray(rl.forces)[np.asarray(rl.active)]
    fl_mean = float(fl.mean())
    eps_mean = float(np.abs(eps).mean())
    rigid = _record(rl, net, n_free, pin, eps_mean, fl_mean, math.inf)
    rigid["time"] = time.perf_counter() - t1
    _log(f"rigid limit: {rigid['n_active']} active contacts ({rigid['contacts_per_particle']:.3f}"
         f" per disk, z = {rigid['z']:.3f}), n_redundant = {rigid['n_redundant']}, floppy "
         f"modes {rigid['n_floppy']}  [{rigid['time']:.2f} s]")
    _log(f"I = lambda k <|eps|> / <f_L>, k = 1, <|eps|> = {eps_mean:.4g} (candidate contacts), "
         f"<f_L> = {fl_mean:.4g} (rigid-limit active contacts)")

    I_grid = np.logspace(math.log10(args.I_min), math.log10(args.I_max), args.points)
    sweep = []
    st = None  # warm start: each scale starts from the previous scale's contact state
    _log(f"{'I':>10} {'lambda':>10} {'active':>7} {'z':>6} {'red/N':>7} {'floppy':>6} "
         f"{'max overlap':>11} {'iters':>6} {'time':>6}")
    for I in I_grid:
        lam = float(I * fl_mean / eps_mean)
        t1 = time.perf_counter()
        st = solve_unilateral(net, 1.0, eps, F, scale=lam, initial=st)
        rec = _record(st, net, n_free, pin, eps_mean, fl_mean, lam)
        rec["I"] = float(I)
        rec["time"] = time.perf_counter() - t1
        sweep.append(rec)
        _log(f"{I:10.3g} {lam:10.3g} {rec['n_active']:7d} {rec['z']:6.3f} "
             f"{rec['redundant_per_particle']:7.4f} {rec['n_floppy']:6d} "
             f"{rec['max_overlap']:11.3g} {rec['iterations']:6d} {rec['time']:6.2f}")
    total = time.perf_counter() - t0
    return {
        "seed": seed,
        "n_free": n_free, "n_pinned": int(pin.sum()), "n_candidates": int(net.n_bonds),
        "width": width, "rejected_drops": rejected, "eps_mean_abs": eps_mean, "f_L_mean": fl_mean,
        "rigid_limit": rigid, "sweep": sweep, "runtime": total,
    }


def summarise(samples):
    """Per I point (the grid is the same for every sample): mean, standard
    deviation (ddof = 1) and standard error over the samples of the
    redundant contacts per particle and of z, min and max of the former, and
    the fraction of samples with no redundant contact."""
    n = len(samples)
    out = {"n_samples": n, "I": [r["I"] for r in samples[0]["sweep"]]}
    for key in ("redundant_per_particle", "z"):
        v = np.array([[r[key] for r in smp["sweep"]] for smp in samples])
        sd = v.std(axis=0, ddof=1) if n > 1 else np.full(v.shape[1], np.nan)
        out[key] = {"mean": v.mean(axis=0).tolist(), "std": sd.tolist(),
                    "stderr": (sd / math.sqrt(n)).tolist(),
                    "min": v.min(axis=0).tolist(), "max": v.max(axis=0).tolist()}
        rl = np.array([smp["rigid_limit"][key] for smp in samples])
        out[f"rigid_limit_{key}"] = {"mean": float(rl.mean()),
                                     "std": float(rl.std(ddof=1)) if n > 1 else math.nan}
    out["fraction_no_redundant"] = np.mean(
        [[r["n_redundant"] == 0 for r in smp["sweep"]] for smp in samples], axis=0).tolist()
    return out


def run(args):
    """``--samples`` piles, seeds ``--seed``, ``--seed + 1``, ...; each swept
    over the same I grid; the summary over them."""
    t0 = time.perf_counter()
    samples = []
    for j in range(args.samples):
        _log(f"--- sample {j + 1}/{args.samples} (seed {args.seed + j})")
        samples.append(run_one(args, args.seed + j))
    return {
        "params": {"packing": args.packing, "jitter": args.jitter, "n": args.n, "seed": args.seed,
                   "samples": args.samples, "polydispersity": args.polydispersity,
                   "shrink": args.shrink, "margin": args.margin, "points": args.points,
                   "I_min": args.I_min, "I_max": args.I_max, "quick": args.quick},
        "command": "python examples/isostatic_transition.py " + " ".join(sys.argv[1:]),
        "definition": "I = lambda * k * mean|eps| / mean(f_L); k = 1; mean|eps| over "
                      "candidate contacts, f_L the active rigid-limit contact forces (both "
                      "per sample); z = mean active contacts of a free disk (walls/floor "
                      "included); redundant_per_particle = n_redundant(active network) / n_free; "
                      "summary: mean, std (ddof 1), stderr, min, max over the samples",
        "samples": samples, "summary": summarise(samples),
        "runtime": time.perf_counter() - t0,
        "load_average": list(os.getloadavg()),
    }


def plot(res, path):
    """Redundant contacts per particle and z against I: every sample (thin
    lines), the mean over samples with a band of +- one standard deviation,
    and the rigid limits (mean +- std, dotted)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sm = res["summary"]
    I = np.array(sm["I"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(5.8, 6.4), sharex=True)
    for ax, key, col, lab in ((a1, "redundant_per_particle", "C0",
                               "redundant contacts per particle"),
                              (a2, "z", "C1", "z (active contacts per free disk)")):
        for j, smp in enumerate(res["samples"]):
            ax.semilogx(I, [r[key] for r in smp["sweep"]], "-", color=col, lw=0.5, alpha=0.5,
                        label="single samples" if j == 0 else None)
        m, sd = np.array(sm[key]["mean"]), np.array(sm[key]["std"])
        ax.semilogx(I, m, "o-", ms=4, color=col, label=f"mean of {sm['n_samples']} samples")
        if sm["n_samples"] > 1:
            ax.fill_between(I, m - sd, m + sd, color=col, alpha=0.2, label="± 1 std")
        rl = sm[f"rigid_limit_{key}"]
        ax.axhline(rl["mean"], color="k", ls=":", lw=1,
                   label=f"rigid limit: {rl['mean']:.3g} ± {rl['std']:.2g}")
        ax.set_ylabel(lab)
        ax.legend(fontsize=7)
    n_free = [smp["n_free"] for smp in res["samples"]]
    size = (f"{min(n_free)}" if min(n_free) == max(n_free)
            else f"{min(n_free)}-{max(n_free)}")
    a1.set_title(f"{sm['n_samples']} piles of {size} free disks, "
                 f"polydispersity {res['params']['polydispersity']:g}", fontsize=10)
    a2.set_xlabel(r"$I = \lambda k \langle|\epsilon|\rangle / \langle f_L\rangle$")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=300, help="deposited disks (default 300)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the first sample")
    ap.add_argument("--samples", type=int, default=8,
                    help="piles (seeds --seed, --seed + 1, ...; default 8)")
    ap.add_argument("--packing", choices=("layered", "deposition"), default="layered",
                    help="layered: jittered triangular rows between walls (default); "
                         "deposition: sequential steepest-descent deposition (stalls)")
    ap.add_argument("--jitter", type=float, default=0.02,
                    help="layered: position jitter (default 0.02)")
    ap.add_argument("--polydispersity", type=float, default=None,
                    help="d: radii (deposition) or diameters (layered) uniform in "
                         "[1-d, 1+d] times 1 (deposition) or 0.5 (layered) "
                         "(default 0.15 deposition, 0.05 layered)")
    ap.add_argument("--shrink", type=float, default=1e-3,
                    help="radii of free disks times 1 - shrink*U(0,1) after deposition "
                         "(generic gaps; default 1e-3)")
    ap.add_argument("--margin", type=float, default=None,
                    help="largest gap of a candidate contact "
                         "(default 0.1 deposition, 0.2 layered)")
    ap.add_argument("--points", type=int, default=20, help="I grid points (default 20)")
    ap.add_argument("--I-min", dest="I_min", type=float, default=1e-3)
    ap.add_argument("--I-max", dest="I_max", type=float, default=1e4)
    ap.add_argument("--out", default=os.path.join("examples", "output"))
    ap.add_argument("--quick", action="store_true", help="tiny run (a few seconds)")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    layered = args.packing == "layered"
    if args.polydispersity is None:
        args.polydispersity = 0.05 if layered else 0.15
    if args.margin is None:
        args.margin = 0.2 if layered else 0.1
    if args.quick:
        args.n = min(args.n, 40)
        args.points = min(args.points, 8)
        args.samples = min(args.samples, 2)
    os.makedirs(args.out, exist_ok=True)
    res = run(args)
    path = os.path.join(args.out, "isostatic_transition.json")
    with open(path, "w") as fh:
        json.dump(res, fh, indent=1)
    _log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, "isostatic_transition.png")
        plot(res, png)
        _log(f"wrote {png}")
    sm = res["summary"]
    _log("redundant per particle, mean +- std over samples: " + ", ".join(
        f"I={i:.3g}: {m:.3f}+-{d:.3f}" for i, m, d in zip(
            sm["I"], sm["redundant_per_particle"]["mean"], sm["redundant_per_particle"]["std"])))
    _log(f"total {res['runtime']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
