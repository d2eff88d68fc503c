"""Shared helpers of the paper-reproduction scripts ``fig2a_Dy_vs_H.py``,
``fig2a_conventions.py``, ``fig2b_Ph.py`` and ``stress_tails.py``: seeds,
sampling of ln D_y over piles and bonds, the bootstrap over piles, the
slope fits, and the JSON metadata.  Not a public module.

* **Seeds**: pile ``j`` of study ``tag`` at height ``H`` uses
  ``numpy.random.SeedSequence([seed, tag, H, j])``, spawned into one stream for
  the pile and one for the choice of perturbed bonds; a sample depends on
  nothing else.
* **Errors**: bonds of one pile are correlated, so every error is a
  bootstrap over *piles* (``n_boot`` replicas; the piles of each height are
  resampled with replacement, all the bonds of a resampled pile kept), and a
  slope's error is the standard deviation of the slopes refitted on the
  replicas.  Slopes are ordinary least squares over the stated fit range.
"""

from __future__ import annotations

import math
import os
import platform
import shlex
import sys
import time

import numpy as np

import granular
from granular import TriangularPile

_STUDY_TAGS = {"fig2a": 1, "conv": 2, "fig2b": 3, "stress": 4}


def pile_seeds(seed, tag, H, j):
    """``(pile_seed, bond_rng)`` of pile ``j`` (see the module notes)."""
    ss = np.random.SeedSequence([seed, _STUDY_TAGS.get(tag, 0) if isinstance(tag, str) else tag,
                                 H, j])
    a, b = ss.spawn(2)
    return np.random.default_rng(a), np.random.default_rng(b)


def meta(args, t0):
    """Provenance block of a JSON file."""
    import numba
    import scipy
    return {
        "command": "python " + " ".join(shlex.quote(a) for a in [sys.argv[0]] + sys.argv[1:]),
        "args": {k: v for k, v in vars(args).items()},
        "versions": {"python": platform.python_version(), "numpy": np.__version__,
                     "scipy": scipy.__version__, "numba": numba.__version__,
                     "granular": getattr(granular, "__version__", "repo")},
        "machine": platform.machine(), "runtime_s": round(time.time() - t0, 2),
        "cpus": os.cpu_count(), "load_average": list(os.getloadavg()),
    }


def log(msg):
    print(msg, flush=True)


# ------------------------------------------------------------------ samples
def choose_bonds(candidates, n, rng):
    """``n`` distinct bonds drawn from ``candidates`` (all of them, in order,
    if ``n`` is None or not smaller)."""
    candidates = np.asarray(candidates, dtype=np.int64)
    if n is None or n >= candidates.size:
        return candidates
    return np.sort(rng.choice(candidates, size=n, replace=False))


def bottom_bond_directions(pile):
    """Direction (0 V, 1 LL, 2 LR) of each bottom bond of an isostatic pile
    (site ``i`` owns bonds ``2i`` and ``2i + 1``; S = (LL, LR), R = (V, LR),
    L = (V, LL))."""
    cfg = np.asarray(pile.config[: pile.width], dtype=np.int64)
    first = np.where(cfg == 0, 1, 0)
    second = np.where(cfg == 2, 1, 2)
    return np.column_stack([first, second]).ravel()


def sample_log_Dy(pile, bonds):
    """``(log_Dy, grows)`` arrays of the responses to ``bonds`` (streaming
    for isostatic piles, the local elastic solver otherwise)."""
    stream = pile.overconstraint == 0
    logs = np.empty(len(bonds))
    grows = np.zeros(len(bonds), dtype=bool)
    for j, b in enumerate(np.asarray(bonds).tolist()):
        r = pile.response(b, streaming=stream)
        logs[j], grows[j] = r.log_Dy, r.grows
    return logs, grows


# ---------------------------------------------------------------- statistics
def logmeanexp(a):
    """``ln mean exp(a)`` without overflow (``-inf`` entries are zeros)."""
    a = np.asarray(a, dtype=float)
    top = float(np.max(a))
    if not math.isfinite(top):
        return top
    return top + math.log(float(np.mean(np.exp(a - top))))


def _stats(logs, grows, floor=-math.inf):
    fin = np.isfinite(logs) & (logs >= floor)
    g = fin & grows
    return {
        "mean_all": float(np.mean(logs[fin])) if fin.any() else math.nan,
        "mean_growing": float(np.mean(logs[g])) if g.any() else math.nan,
        "log_mean": logmeanexp(logs[fin]) if fin.any() else math.nan,
        "fraction_growing": float(np.mean(grows)),
    }


STAT_NAMES = ("mean_all", "mean_growing", "log_mean", "fraction_growing")


def per_height_statistics(per_pile, n_boot, rng, floor=-math.inf):
    """Statistics of one height from ``per_pile`` = list of ``(logs, grows)``
    (one entry per pile), with bootstrap-over-piles errors.  Samples with
    ``ln D_y < floor`` (or ``-inf``) count as zero responses: left out of the
    means of ``ln D_y``, kept in the fraction growing.

    Returns ``(values, errors, replicas)``: dicts keyed by :data:`STAT_NAMES`;
    ``replicas[name]`` has ``n_boot`` entries (for slope errors)."""
    logs = np.concatenate([p[0] for p in per_pile])
    grows = np.concatenate([p[1] for p in per_pile])
    values = _stats(logs, grows, floor)
    n = len(per_pile)
    reps = {k: np.empty(n_boot) for k in STAT_NAMES}
    for r in range(n_boot):
        pick = rng.integers(0, n, n)
        s = _stats(np.concatenate([per_pile[i][0] for i in pick]),
                   np.concatenate([per_pile[i][1] for i in pick]), floor)
        for k in STAT_NAMES:
            reps[k][r] = s[k]
    errors = {}
    for k in STAT_NAMES:
        fin = reps[k][np.isfinite(reps[k])]
        errors[k] = float(np.std(fin, ddof=1)) if n > 1 and fin.size > 1 else math.nan
    return values, errors, reps


def replica_std(reps):
    """Std (ddof 1) over axis 0 of bootstrap replicas, skipping NaN; NaN
    where fewer than two replicas are finite."""
    R = np.asarray(reps, dtype=float)
    ok = np.isfinite(R)
    n = ok.sum(axis=0)
    mean = np.where(ok, R, 0).sum(axis=0) / np.maximum(n, 1)
    var = np.where(ok, (R - mean) ** 2, 0).sum(axis=0) / np.maximum(n - 1, 1)
    return np.where(n > 1, np.sqrt(var), np.nan)


def fit_slope(x, y, replicas=None):
    """OLS slope and intercept of ``y(x)`` and the bootstrap error of the
    slope (std over ``replicas``, shape (n_boot, len(x)); NaN replicas are
    skipped, and counted)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(y)
    out = {"n_points": int(ok.sum()), "x_min": float(x.min()), "x_max": float(x.max())}
    if ok.sum() < 2:
        out.update(slope=math.nan, intercept=math.nan, slope_err=math.nan)
        return out
    slope, icpt = np.polyfit(x[ok], y[ok], 1)
    out.update(slope=float(slope), intercept=float(icpt))
    if ok.sum() >= 3:
        res = y[ok] - (slope * x[ok] + icpt)
        sxx = float(((x[ok] - x[ok].mean()) ** 2).sum())
        out["slope_err_regression"] = float(math.sqrt((res ** 2).sum() / (ok.sum() - 2) / sxx))
    if replicas is not None:
        R = np.asarray(replicas, dtype=float)
        good = np.all(np.isfinite(R), axis=1)
        sl = [np.polyfit(x, row, 1)[0] for row in R[good]]
        out["slope_err"] = float(np.std(sl, ddof=1)) if len(sl) > 1 else math.nan
        out["n_boot_used"] = int(good.sum())
        out["n_boot_skipped"] = int((~good).sum())
    return out


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend, or None (with a note) when matplotlib is
    not installed: the examples then write their JSON and skip the figure."""
    try:
        import matplotlib
    except ImportError:
        print("figure skipped: matplotlib is not installed (pip install 'isostatic[plot]')",
              flush=True)
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def ensure_out(path):
    os.makedirs(path, exist_ok=True)
    return path


def fmt_pm(v, e, digits=4):
    if not (math.isfinite(v)):
        return "nan"
    return f"{v:.{digits}f} ± {e:.{digits}f}" if math.isfinite(e) else f"{v:.{digits}f}"


def jsonable(obj):
    """Replace NaN/inf by None (strict JSON) and numpy scalars by Python ones."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def study_piles(tag, H, n_piles, seed, n_bonds, *, bond_filter=None, layer=0, **pile_kw):
    """Sample ``n_piles`` piles of height ``H`` and ``n_bonds`` bonds each.

    ``bond_filter``: None (all bonds of ``layer``), ``"V"`` or ``"inclined"``
    (bottom bonds of that direction; isostatic piles, ``layer = 0``).
    ``layer``: perturb the bonds whose upper site is in this layer
    (isostatic piles: bonds ``2 i, 2 i + 1`` of its sites).  Returns a list
    of ``(logs, grows, bonds)`` per pile."""
    out = []
    for j in range(n_piles):
        prng, brng = pile_seeds(seed, tag, H, j)
        pile = TriangularPile(H, seed=prng, **pile_kw)
        W = pile.width
        if layer:
            cand = np.arange(2 * layer * W, 2 * (layer + 1) * W, dtype=np.int64)
        else:
            cand = pile.bottom_bonds()
        if bond_filter is not None:
            d = bottom_bond_directions(pile)
            cand = cand[d == 0] if bond_filter == "V" else cand[d != 0]
        b = choose_bonds(cand, n_bonds, brng)
        logs, grows = sample_log_Dy(pile, b)
        out.append((logs, grows, b))
    return out
