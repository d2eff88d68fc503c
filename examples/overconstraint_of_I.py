"""O_v(I, H) of stiff triangular piles, resolved by depth, with finite-size scaling.

The model is :mod:`granular.observables.stiff_limit` (polydisperse disks of
diameters ``1 + dR u``, ``u ~ U[-1, 1]``, on the lattice sites of an ``H x H``
triangular pile, every site with its three lower neighbours as candidate
contacts, push-only contacts of stiffness ``lambda``, unit weights, floor
pinned, x periodic), swept over

    I = lambda k dR / (w H)        (k = 1, w = 1 the site weight)

from soft to stiff, each :func:`rigidity.solve_unilateral` warm-started
(``initial=``) from the previous ``I``, then the rigid limit
(:func:`rigidity.rigid_limit`, ``I = inf``).

What is measured per sample and ``I``
-------------------------------------
* ``O_v = n_redundant / N`` (pebble game on the active contacts, floor pinned).
* **By depth**: the active contacts are added to a :class:`rigidity.PebbleGame`
  layer by layer from the floor up; the redundant count of the bonds whose
  upper site is in layer ``k`` is then well defined (the rank of the
  sub-network of layers ``0..k`` does not depend on the order within it).
  Depth ``d = H - k`` (1 at the top, H at the bottom); the load on layer ``k``
  is ``~ W d``, so the layer sees a *local* ``I_loc = lambda k dR / (W d) =
  I H / d``.
* The mean overlap ``<delta>/D`` of the active contacts: ``f / (lambda k)``
  averaged over them (``D = 1`` the mean diameter) -- the DEM control
  parameter ``~ m g / (k_n D)``.

Usage::

    python examples/overconstraint_of_I.py --H 8 16 32 --samples 8 4 2 --resume
    python examples/overconstraint_of_I.py --H 16 --samples 4 --dR 0.02 --tag dR0.02 --resume
    python examples/overconstraint_of_I.py --report    # tables, fits, figure from stored samples
    python examples/overconstraint_of_I.py --H 8 16 --report --bisect 5   # I of the last
                                                       # redundant contact, per stored sample
    python examples/overconstraint_of_I.py --quick --out /tmp/ov

Every sample is written as it goes to ``OUT/overconstraint_of_I/<tag>H<H>_s<j>.json``
(after each ``I``, with the last active set, so an interrupted sweep resumes
at the next ``I`` from its warm start); ``--resume`` skips finished samples.
``--report`` reads every stored sample (no solving), and writes
``OUT/overconstraint_of_I.json`` and ``.png``.  ``--bisect STEPS`` halves each
complete stored sample's grid bracket of its last redundant contact ``STEPS``
times (cold solves; steps stored in the sample's JSON, resumable), and the
report gives ``I_last`` per sample and its scaling ``I_last ~ N^beta``.
Seeds: sample ``j`` of height ``H`` uses ``seed=[seed, H, j]`` (the same as
``dR``-independent radii ``u``).
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import platform
import shlex
import subprocess
import sys
import time

import numpy as np

from granular.observables.stiff_limit import stiff_pile_problem
from rigidity import PebbleGame, rigid_limit, solve_unilateral
from rigidity.exceptions import InvalidNetworkError

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _figure_helpers import pyplot  # noqa: E402

DEFAULT_I = [0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 1e3, 1e4, 1e5, 1e6]
HERE = os.path.dirname(os.path.abspath(__file__))


def layer_redundancy(pile, active):
    """Redundant active contacts per layer (index 0 = bottom), shape ``(H,)``.

    Bonds are added to a floor-pinned :class:`rigidity.PebbleGame` in the
    pile's bond order, which is by upper site, i.e. layer by layer from the
    floor up; the count in layer ``k`` is ``rank`` lost by its bonds given
    layers ``< k``, independent of the order inside a layer (matroid rank).
    Exact (integer pebble game); cost one pebble game.
    """
    b = np.asarray(pile.bonds())
    up = b[:, 0]
    if np.any(np.diff(up) < 0):    # the layer-by-layer order is what makes it well defined
        raise InvalidNetworkError("pile bonds are not ordered by upper site")
    act = np.asarray(active, dtype=bool)
    N = pile.H * pile.width
    game = PebbleGame(pile.n_sites, pinned=np.arange(N, pile.n_sites))
    indep = game.add_bonds(b[act]) if act.any() else np.zeros(0, bool)
    layer = np.asarray(pile.layer)[up[act]]
    return np.bincount(layer[~indep], minlength=pile.H)


def _entry(st, I, lam, pile, t):
    N = pile.H * pile.width
    red = layer_redundancy(pile, st.active)
    if int(red.sum()) != int(st.n_redundant):
        raise AssertionError("layer redundancy does not add up to the pebble game's count")
    act = np.asarray(st.active)
    f = np.asarray(st.forces)[act]
    mean_overlap = float(f.mean() / lam) if math.isfinite(lam) and f.size else 0.0
    return {"I": "inf" if math.isinf(I) else I, "scale": "inf" if math.isinf(lam) else lam,
            "n_active": int(act.sum()), "n_redundant": int(st.n_redundant),
            "n_floppy": int(st.decomposition.n_floppy), "O_v": st.n_redundant / N,
            "redundant_per_layer": red.tolist(), "mean_overlap": mean_overlap,
            "relative_residual": float(st.relative_residual), "method": st.method,
            "n_ties": int(st.n_ties),
            "seconds": round(time.perf_counter() - t, 3)}


def sweep_sample(H, I_values, dR=0.1, seed=0, *, path=None, key=None):
    """One sample's sweep over ``I`` (increasing, ``inf`` last allowed).

    Returns the list of per-``I`` entries (dicts: ``O_v``, counts,
    ``redundant_per_layer`` bottom first, ``mean_overlap``, residual,
    method, seconds).  With ``path``, the entries and the last active set are
    written after every ``I`` (atomic rename) and a partial file with the same
    ``key`` is continued from its last ``I``, warm-started.
    """
    Is = [float(x) for x in I_values]
    if any(not (x > 0) for x in Is) or any(b <= a for a, b in zip(Is, Is[1:])):
        raise InvalidNetworkError(f"I values must be > 0 and increasing; got {I_values!r}")
    pile, _, eps, F = stiff_pile_problem(H, H, dR, seed)
    net = pile.network()
    maxiter = 50 + 20 * pile.n_bonds
    done, prev = [], None
    if path and os.path.exists(path):
        with open(path) as fh:
            old = json.load(fh)
        if old.get("key") != key:
            raise SystemExit(f"{path} holds another run {old.get('key')}; delete it")
        done = old["entries"]
        if old.get("last_active") is not None:
            prev = np.zeros(pile.n_bonds, bool)
            prev[old["last_active"]] = True
    for I in Is[len(done):]:
        t = time.perf_counter()
        if math.isinf(I):
            st, lam = rigid_limit(net, eps, F), math.inf
        else:
            lam = I * H / dR
            st = solve_unilateral(net, 1.0, eps, F, lam, maxiter=maxiter, initial=prev)
            prev = np.asarray(st.active).copy()
        done.append(_entry(st, I, lam, pile, t))
        if path:
            tmp = path + ".tmp"
            with open(tmp, "w") as fh:
                json.dump({"key": key, "complete": len(done) == len(Is), "entries": done,
                           "last_active": None if prev is None
                           else np.flatnonzero(prev).tolist()}, fh)
            os.replace(tmp, path)
    return done


def grid_bracket(entries):
    """``(I_lo, I_hi)`` from one sample's sweep: the largest finite grid ``I`` with a
    redundant contact and the next finite grid ``I`` (every finite ``I`` from it on has
    none); ``None`` when no finite ``I`` has one or the largest finite one still has."""
    fin = [e for e in entries if e["I"] != "inf"]
    nz = [k for k, e in enumerate(fin) if e["n_redundant"] > 0]
    if not nz or nz[-1] + 1 >= len(fin):
        return None
    return float(fin[nz[-1]]["I"]), float(fin[nz[-1] + 1]["I"])


def bisect_last_redundant(H, entries, steps, dR=0.1, seed=0, *, done=(), save=None):
    """Bisect, in ``ln I``, the ``I`` at which a sample's last redundant contact goes.

    Starts from :func:`grid_bracket` of the sample's sweep ``entries`` and halves
    ``[I_lo, I_hi]`` ``steps`` times at the geometric midpoint: a cold
    :func:`rigidity.solve_unilateral` (default method, KKT-exact) there, ``I_lo``
    moves up if the active network keeps a redundant contact (pebble game, exact),
    else ``I_hi`` moves down.  The bracket then spans a factor
    ``(I_hi / I_lo)^(2^-steps)`` of the grid's.  ``done``: steps already made
    (replayed, not solved again); ``save(steps)`` is called after every step.
    If ``O_v`` is not monotone inside the grid bracket the point found is one
    disappearance of the redundancy in it, not necessarily the last.

    Returns ``{"I_lo", "I_hi", "steps"}`` (``None`` without a grid bracket); each
    step a dict ``I``, ``n_redundant``, ``method``, ``relative_residual``, ``seconds``.
    """
    br = grid_bracket(entries)
    if br is None:
        return None
    lo, hi = br
    made = [dict(x) for x in done]
    for x in made:
        lo, hi = (x["I"], hi) if x["n_redundant"] > 0 else (lo, x["I"])
    if len(made) < steps:
        pile, _, eps, F = stiff_pile_problem(H, H, dR, seed)
        net = pile.network()
        maxiter = 50 + 20 * pile.n_bonds
    while len(made) < steps:
        t = time.perf_counter()
        I = math.sqrt(lo * hi)
        st = solve_unilateral(net, 1.0, eps, F, I * H / dR, maxiter=maxiter)
        made.append({"I": I, "n_redundant": int(st.n_redundant), "method": st.method,
                     "relative_residual": float(st.relative_residual),
                     "seconds": round(time.perf_counter() - t, 3)})
        lo, hi = (I, hi) if st.n_redundant > 0 else (lo, I)
        if save is not None:
            save(made)
    return {"I_lo": lo, "I_hi": hi, "steps": made}


def bisect_stored(a):
    """``--bisect``: bisect every complete stored sample of ``a.H`` (tag ``a.tag``,
    ``dR = a.dR``) and store the steps in its JSON (``"bisection"``)."""
    d = os.path.join(a.out, "overconstraint_of_I")
    for H in a.H:
        for path in sorted(glob.glob(os.path.join(d, f"{a.tag}H{H}_s*.json"))):
            with open(path) as fh:
                doc = json.load(fh)
            k = doc["key"]
            if not doc.get("complete") or k["dR"] != a.dR or k["H"] != H:
                continue

            def save(made, doc=doc, path=path):
                doc["bisection"] = {"steps": made}
                tmp = path + ".tmp"
                with open(tmp, "w") as fh:
                    json.dump(doc, fh)
                os.replace(tmp, path)
            t = time.perf_counter()
            old = doc.get("bisection", {}).get("steps", [])
            r = bisect_last_redundant(H, doc["entries"], a.bisect, k["dR"], k["seed"],
                                      done=old, save=save)
            name = os.path.basename(path)
            if r is None:
                print(f"{name}: no grid bracket, not bisected", flush=True)
            else:
                print(f"{name}: last redundant contact goes in I = [{r['I_lo']:.4g}, "
                      f"{r['I_hi']:.4g}] ({time.perf_counter() - t:.0f} s)", flush=True)


def run(a):
    Is = list(a.I) + [math.inf]
    d = os.path.join(a.out, "overconstraint_of_I")
    os.makedirs(d, exist_ok=True)
    n_s = a.samples + [a.samples[-1]] * (len(a.H) - len(a.samples))
    for H, ns in zip(a.H, n_s):
        for j in range(a.first_sample, ns):
            path = os.path.join(d, f"{a.tag}H{H}_s{j}.json")
            key = {"H": H, "W": H, "dR": a.dR, "seed": [a.seed, H, j],
                   "I": [("inf" if math.isinf(x) else x) for x in Is]}
            if a.resume and os.path.exists(path):
                with open(path) as fh:
                    if json.load(fh).get("complete"):
                        print(f"H = {H} sample {j}: done, skipped", flush=True)
                        continue
            elif os.path.exists(path):
                os.remove(path)
            t = time.perf_counter()
            es = sweep_sample(H, Is, a.dR, [a.seed, H, j], path=path, key=key)
            print(f"H = {H} sample {j}: O_v " + " ".join(f"{e['O_v']:.3f}" for e in es)
                  + f"  ({time.perf_counter() - t:.0f} s; per I "
                  + " ".join(f"{e['seconds']:.0f}" for e in es) + ")", flush=True)


# ---------------------------------------------------------------- report
def _bisections(out):
    """``{(dR, H): [(I_lo, I_hi), ...]}`` from the complete samples' ``"bisection"``."""
    got = {}
    for p in sorted(glob.glob(os.path.join(out, "overconstraint_of_I", "*.json"))):
        with open(p) as fh:
            doc = json.load(fh)
        steps = doc.get("bisection", {}).get("steps")
        br = grid_bracket(doc["entries"]) if doc.get("complete") and steps else None
        if br is None:
            continue
        lo, hi = br
        for x in steps:
            lo, hi = (x["I"], hi) if x["n_redundant"] > 0 else (lo, x["I"])
        got.setdefault((doc["key"]["dR"], doc["key"]["H"]), {})[tuple(doc["key"]["seed"])] = (
            lo, hi, len(steps))
    return {k: list(v.values()) for k, v in got.items()}


def last_redundant_scaling(bis, n_boot=1000):
    """Per ``(dR, H)``: geometric mean and spread of ``I_last = sqrt(I_lo I_hi)`` over
    samples; per ``dR`` with >= 2 heights: ``beta`` of ``I_last ~ N^beta`` (least squares
    of the per-H mean ``ln I_last`` on ``ln N``, bootstrap over samples within each H)."""
    rows, fits = [], []
    rng = np.random.default_rng(2)
    for dR in sorted({k[0] for k in bis}):
        Hs = sorted(H for (d, H) in bis if d == dR)
        lnI = {H: np.log([math.sqrt(lo * hi) for lo, hi, _ in bis[(dR, H)]]) for H in Hs}
        for H in Hs:
            x = lnI[H]
            rows.append({"dR": dR, "H": H, "N": H * H, "n_samples": int(x.size),
                         "I_last_geomean": float(np.exp(x.mean())),
                         "ln_I_last_std": float(x.std(ddof=1)) if x.size > 1 else None,
                         "ln_I_last_stderr": float(x.std(ddof=1) / math.sqrt(x.size))
                         if x.size > 1 else None,
                         "bracket_factor_max": float(max(hi / lo for lo, hi, _ in
                                                         bis[(dR, H)])),
                         "I_last_samples": np.exp(x).tolist()})
        if len(Hs) >= 2:
            lnN = np.log([H * H for H in Hs])
            beta = float(np.polyfit(lnN, [lnI[H].mean() for H in Hs], 1)[0])
            reps = [np.polyfit(lnN, [rng.choice(lnI[H], lnI[H].size).mean() for H in Hs], 1)[0]
                    for _ in range(n_boot)]
            fits.append({"dR": dR, "H": Hs, "beta": beta,
                         "beta_err": float(np.std(reps, ddof=1))})
    return rows, fits


def _load(out):
    runs = {}
    for p in sorted(glob.glob(os.path.join(out, "overconstraint_of_I", "*.json"))):
        with open(p) as fh:
            doc = json.load(fh)
        if not doc.get("complete"):
            continue
        k = doc["key"]
        runs.setdefault((k["dR"], k["H"], tuple(k["I"])), []).append(doc["entries"])
    return runs


def _fit(x, y):
    A = np.column_stack([np.ones_like(x), np.log(x)])
    c, *_ = np.linalg.lstsq(A, np.log(y), rcond=None)
    return -c[1]


def tail_fit(I, O, lo, hi, n_boot=1000, rng=None):
    """``alpha`` of ``O_v ~ I^-alpha`` by least squares of ``ln <O_v>`` on ``ln I``
    over ``lo <= I <= hi`` where the sample mean is > 0, with its bootstrap
    error over samples (rows of ``O``; replicas whose mean vanishes at a fit
    point drop that point; fewer than 2 points: replica skipped)."""
    rng = np.random.default_rng(0) if rng is None else rng
    I = np.asarray(I, float)
    sel = (I >= lo) & (I <= hi) & (O.mean(axis=0) > 0)
    if sel.sum() < 2:
        return None
    alpha = _fit(I[sel], O[:, sel].mean(axis=0))
    reps = []
    for _ in range(n_boot):
        m = O[rng.integers(0, O.shape[0], O.shape[0])][:, sel].mean(axis=0)
        ok = m > 0
        if ok.sum() >= 2:
            reps.append(_fit(I[sel][ok], m[ok]))
    return {"alpha": float(alpha), "alpha_err": float(np.std(reps, ddof=1)) if len(reps) > 1
            else None, "I_fit": I[sel].tolist(), "n_boot_used": len(reps)}


def _layer_fit(points, lo, hi, samples_of, n_boot=1000):
    """Same fit on the pooled layer data ``(I_loc, O_layer, sample)``, log-binned."""
    rng = np.random.default_rng(1)
    edges = 10.0 ** np.arange(-3, 9.01, 0.5)

    def binned(idx):
        x, y = points[idx, 0], points[idx, 1]
        b = np.digitize(x, edges)
        xs, ys = [], []
        for k in np.unique(b):
            m = b == k
            if lo <= np.exp(np.log(x[m]).mean()) <= hi and y[m].mean() > 0:
                xs.append(np.exp(np.log(x[m]).mean()))
                ys.append(y[m].mean())
        return np.array(xs), np.array(ys)
    x, y = binned(np.arange(len(points)))
    if len(x) < 2:
        return None
    alpha = _fit(x, y)
    ids = np.unique(samples_of)
    reps = []
    for _ in range(n_boot):
        pick = rng.choice(ids, ids.size)
        idx = np.concatenate([np.flatnonzero(samples_of == s) for s in pick])
        xr, yr = binned(idx)
        if len(xr) >= 2:
            reps.append(_fit(xr, yr))
    return {"alpha": float(alpha), "alpha_err": float(np.std(reps, ddof=1)),
            "bins_I_loc": x.tolist(), "bins_O": y.tolist()}


def dem_comparison(runs, path=None):
    """The LAMMPS piles of ``lammps_piles.json`` against the stiff pile's mean curve.

    The pile curve is the ``dR = 0.1`` run of the largest ``H`` with >= 2
    samples, interpolated linearly in ``ln I`` (``ln`` of the mean overlap).
    Two predictions per DEM pile: at the DEM's ``I`` (the paper's control
    parameter), and at the DEM's mean overlap for a pile of the DEM's
    polydispersity ``d`` (the stiff pile is invariant under ``dR -> c dR``,
    ``lambda -> lambda / c`` at fixed ``I``, so its overlaps scale as ``dR``:
    ``<delta>(I; d) = <delta>(I; 0.1) d / 0.1``).
    """
    path = os.path.join(HERE, "figures", "lammps_piles.json") if path is None else path
    if not os.path.exists(path):
        return None
    cand = [(H, k) for k in runs for H in [k[1]] if k[0] == 0.1 and len(runs[k]) >= 2]
    if not cand:
        return None
    k = max(cand, key=lambda c: (c[0], len(runs[c[1]])))[1]     # largest H, most samples
    I = np.array([math.inf if x == "inf" else x for x in k[2]])
    fin = np.isfinite(I)
    O = np.array([[e["O_v"] for e in s] for s in runs[k]])[:, fin].mean(axis=0)
    ov = np.array([[e["mean_overlap"] for e in s] for s in runs[k]])[:, fin].mean(axis=0)
    with open(path) as fh:
        rows = json.load(fh)["rows"]
    out = []
    for r in rows:
        at_I = float(np.interp(math.log(r["I"]), np.log(I[fin]), O))
        x = np.log(ov * r["poly"] / 0.1)[::-1]          # increasing overlap
        at_ov = float(np.interp(math.log(r["mean_overlap"]), x, O[::-1]))
        out.append({"kn": r["kn"], "poly": r["poly"], "seed": r["seed"], "I": r["I"],
                    "mean_overlap": r["mean_overlap"], "O_v_dem": r["O_v_dem"],
                    "O_v_pile_at_I": at_I, "O_v_pile_at_overlap": at_ov})
    return {"pile_H": k[1], "pile_samples": len(runs[k]), "rows": out}


def _run_order(item):
    """Sort key of a run ``((dR, H, I grid), samples)``: the grid's ``"inf"`` as a float."""
    dR, H, Ikey = item[0]
    return dR, H, tuple(math.inf if x == "inf" else x for x in Ikey)


def report(a):
    runs = _load(a.out)
    if not runs:
        raise SystemExit("no finished samples under " + os.path.join(a.out, "overconstraint_of_I"))
    rows, fits, depth_rows, last, layer_pts, lfits = [], [], [], [], {}, []
    for (dR, H, Ikey), samples in sorted(runs.items(), key=_run_order):
        I = np.array([math.inf if x == "inf" else x for x in Ikey])
        O = np.array([[e["O_v"] for e in s] for s in samples])
        ov = np.array([[e["mean_overlap"] for e in s] for s in samples])
        n = O.shape[0]
        se = O.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.full(O.shape[1], np.nan)
        for j, x in enumerate(I):
            rows.append({"dR": dR, "H": H, "N": H * H, "I": None if math.isinf(x) else x,
                         "n_samples": n, "O_v_mean": float(O[:, j].mean()),
                         "O_v_stderr": None if n < 2 else float(se[j]),
                         "n_redundant_samples": [s[j]["n_redundant"] for s in samples],
                         "n_floppy_mean": float(np.mean([s[j]["n_floppy"] for s in samples])),
                         "mean_overlap": float(ov[:, j].mean()),
                         "max_relative_residual": max(s[j]["relative_residual"] for s in samples),
                         "methods": sorted({s[j]["method"] for s in samples}),
                         "seconds_mean": float(np.mean([s[j]["seconds"] for s in samples]))})
        fin = np.isfinite(I)
        f = tail_fit(I[fin], O[:, fin], a.fit_lo, a.fit_hi)
        fits.append({"dR": dR, "H": H, "n_samples": n, **(f or {"alpha": None})})
        # last redundant contact: smallest grid I above which every finite I has O_v = 0
        for s in samples:
            nz = [k for k, e in enumerate(s[:-1]) if e["n_redundant"] > 0]
            last.append({"dR": dR, "H": H, "N": H * H,
                         "I_last_nonzero": I[nz[-1]] if nz else None,
                         "I_first_zero_after": I[nz[-1] + 1] if nz and nz[-1] + 1 < fin.sum()
                         else None, "n_redundant_at_inf": s[-1]["n_redundant"]})
        # depth bands: quarters of the depth, top first
        bands = np.array_split(np.arange(H)[::-1], 4)      # layer indices, top band first
        for j, x in enumerate(I):
            per = np.array([s[j]["redundant_per_layer"] for s in samples])   # (n, H)
            rows_b = [float(per[:, b].sum(axis=1).mean() / (len(b) * H)) for b in bands]
            depth_rows.append({"dR": dR, "H": H, "I": None if math.isinf(x) else x,
                               "O_v_band_top_to_bottom": rows_b})
        pts = []
        for si, s in enumerate(samples):
            for j, x in enumerate(I[fin]):
                red = np.array(s[j]["redundant_per_layer"])
                depth = H - np.arange(H)
                for k in range(H):
                    pts.append((x * H / depth[k], red[k] / H, si))
        layer_pts[(dR, H)] = np.array(pts)
    for (dR, H), P in sorted(layer_pts.items()):
        lf = _layer_fit(P[:, :2], a.fit_lo, a.fit_hi, P[:, 2])
        lfits.append({"dR": dR, "H": H, **(lf or {"alpha": None})})
    dem = dem_comparison(runs)
    bis_rows, bis_fits = last_redundant_scaling(_bisections(a.out))
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE,
                                capture_output=True, text=True).stdout.strip()
    except OSError:  # pragma: no cover
        commit = None
    res = {"description": "O_v(I, H) of stiff triangular piles (examples/overconstraint_of_I.py)",
           "definition": "I = lambda k dR / (w H), k = w = 1 (w: site weight); "
                         "O_v = n_redundant / (H W), W the width; "
                         "I_loc = I H / depth for a layer at depth d (1 = top); mean_overlap = "
                         "mean f/(lambda k) over active contacts (D = 1)",
           "command": "python " + " ".join(shlex.quote(x) for x in [sys.argv[0]] + sys.argv[1:]),
           "commit": commit, "machine": platform.machine(), "cpus": os.cpu_count(),
           "load_average": list(os.getloadavg()), "fit_range": [a.fit_lo, a.fit_hi],
           "rows": rows, "tail_fits": fits, "layer_tail_fits": lfits,
           "last_redundant": last, "last_redundant_bisected": bis_rows,
           "last_redundant_fits": bis_fits, "depth_bands": depth_rows, "dem_comparison": dem}
    with open(os.path.join(a.out, "overconstraint_of_I.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    for r in fits:
        print(f"dR={r['dR']} H={r['H']} ({r['n_samples']} samples): alpha = {r['alpha']}"
              f" +- {r.get('alpha_err')} on I in {r.get('I_fit')}")
    for r in lfits:
        print(f"dR={r['dR']} H={r['H']} layers: alpha = {r['alpha']} +- {r.get('alpha_err')}")
    for r in bis_rows:
        print(f"dR={r['dR']} H={r['H']}: last redundant contact at I = "
              f"{r['I_last_geomean']:.4g} (geometric mean of {r['n_samples']} samples, "
              f"ln-std {r['ln_I_last_std']})")
    for r in bis_fits:
        print(f"dR={r['dR']}: I_last ~ N^beta, beta = {r['beta']:.3f} +- {r['beta_err']:.3f}")
    if not a.no_plot:
        _plot(a, runs, layer_pts)
    return res


def _plot(a, runs, layer_pts):
    plt = pyplot()
    if plt is None:  # pragma: no cover
        return
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
    dem = os.path.join(HERE, "figures", "lammps_piles.json")
    for c, ((dR, H, Ikey), samples) in enumerate(sorted(runs.items(), key=_run_order)):
        I = np.array([math.inf if x == "inf" else x for x in Ikey])
        fin = np.isfinite(I)
        O = np.array([[e["O_v"] for e in s] for s in samples])[:, fin]
        ov = np.array([[e["mean_overlap"] for e in s] for s in samples])[:, fin]
        n = O.shape[0]
        se = O.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else None
        lab = f"H = W = {H}, dR = {dR} ({n})"
        ax[0].errorbar(I[fin], O.mean(axis=0), se, fmt="o-", ms=3, color=f"C{c}", label=lab)
        ax[2].plot(ov.mean(axis=0), O.mean(axis=0), "o-", ms=3, color=f"C{c}", label=lab)
        P = layer_pts[(dR, H)]
        ax[1].plot(P[:, 0], P[:, 1] + 1e-4, ".", ms=1.5, alpha=0.3, color=f"C{c}")
        edges = 10.0 ** np.arange(-3, 9.01, 0.5)
        b = np.digitize(P[:, 0], edges)
        xs = [np.exp(np.log(P[b == k, 0]).mean()) for k in np.unique(b)]
        ys = [P[b == k, 1].mean() for k in np.unique(b)]
        ax[1].plot(xs, np.array(ys) + 1e-4, "-", color=f"C{c}", label=lab)
    if os.path.exists(dem):
        with open(dem) as fh:
            rows = json.load(fh)["rows"]
        for poly, mk in ((0.1, "k^"), (0.02, "kv")):
            r = [x for x in rows if x["poly"] == poly]
            ax[2].plot([x["mean_overlap"] for x in r], [x["O_v_dem"] for x in r], mk, ms=5,
                       mfc="none", label=f"LAMMPS DEM, d = {poly} ({r[0]['n_free']} disks)")
    ax[0].set_xscale("log")
    ax[0].set_xlabel(r"$I = \lambda k\,\delta R/(w H)$ (w: site weight)")
    ax[0].set_ylabel(r"$O_v$ (redundant contacts per site)")
    ax[0].set_title("whole pile")
    ax[1].set_xscale("log")
    ax[1].set_yscale("log")
    ax[1].set_xlabel(r"local $I_{loc} = I H / d$ (layer at depth d)")
    ax[1].set_ylabel(r"$O_v$ of the layer (+1e-4)")
    ax[1].set_title("by layer: bin means")
    ax[2].set_xscale("log")
    ax[2].set_xlabel(r"mean overlap $\langle\delta\rangle / D$ of active contacts")
    ax[2].set_ylabel(r"$O_v$")
    ax[2].set_title("control parameter: overlap")
    for x in ax:
        x.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "overconstraint_of_I.png"), dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H", type=int, nargs="+", default=[8, 16, 32])
    ap.add_argument("--samples", type=int, nargs="+", default=[8],
                    help="samples per H (one number, or one per H)")
    ap.add_argument("--first-sample", type=int, default=0,
                    help="start at this sample index (to split one H over processes)")
    ap.add_argument("--dR", type=float, default=0.1)
    ap.add_argument("--I", type=float, nargs="+", default=DEFAULT_I)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tag", default="", help="file-name prefix of the samples (e.g. dR0.02)")
    ap.add_argument("--fit-lo", type=float, default=3.0)
    ap.add_argument("--fit-hi", type=float, default=1e6)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--bisect", type=int, default=0, metavar="STEPS",
                    help="only bisect (no sweeps): each complete stored sample's last redundant "
                         "contact in I, STEPS halvings of its grid bracket, stored in its JSON")
    ap.add_argument("--report", action="store_true", help="only tables/fits/figure")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--out", default=os.path.join(HERE, "figures"))
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    if a.quick:
        a.H, a.samples, a.I = [4, 6], [2], [0.01, 1.0, 100.0]
    if not a.report and not a.bisect:
        run(a)
    if a.bisect:
        bisect_stored(a)
    return report(a)


if __name__ == "__main__":
    main()
