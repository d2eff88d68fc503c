"""Per-point summaries of a sweep and the result files (CSV, NPZ, table).

:func:`summarise` turns the sample records of one point (the JSON files of
:func:`granular.study.run.compute_sample`) into one row of ``results.csv`` and the
summed histograms of ``results.npz``; :func:`write_results` writes both
atomically; :func:`table` formats the rows as the summary table printed at
the end of ``granular run``.  Means over samples report their standard error
(``sem_...``, ``nan`` below two values; ``O_v_of_I`` gives the columns
``O_v(I=x)`` and ``sem_O_v(I=x)`` per ``I``, ``D_y_of_I`` the columns
``ln_Dy(I=x)``, ``sem_ln_Dy(I=x)``, ``growing(I=x)``); ``ln D_y = -inf`` (a response that
vanishes exactly) is excluded from the mean and counted in ``n_zero_Dy``,
never dropped silently.

Examples
--------
>>> print(table([{"H": 8, "mean_log_Dy": 1.234567891}, {"H": 16, "mean_log_Dy": 2.5}]))
 H  mean_log_Dy
 8      1.23457
16          2.5
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from granular.model.elastic_response import CHECK_RTOL
from granular.model.response import growth_counts
from granular.observables import exponential_tail_slope

__all__ = ["summarise", "table", "legend", "write_results", "log_edges", "COLUMNS"]

#: What the columns of ``results.csv`` mean (printed under the table by
#: :func:`legend`); ``sem_X`` is always the standard error of ``X``.
COLUMNS = {
    "mean_log_Dy": "<ln D_y>, D_y = sum of dy^2 over the pile, for a unit stretch of one "
                   "bottom bond (mean over bonds and samples, vanishing responses excluded)",
    "n_zero_Dy": "responses that vanish (ln D_y = -inf; O_v > 0: D_y < CHECK_RTOL^2, zero "
                 "within the elastic solve's accuracy), counted, not averaged",
    "mean_log_D": "<ln D>, D = sum of |u|^2",
    "fraction_growing": "fraction of responses that reach the top (max |dy| > dl/2)",
    "mean_log_Dy_growing": "<ln D_y> over the growing responses",
    "P_h_sites": "sites binned into P_h (all of them: nothing dropped)",
    "stress_tail_slope": "slope of the exponential tail of the f/<f> distribution",
    "identity_max_rel_error": "largest |f_b - sum W dy| / |f_b| over bonds",
    "identity_fraction_exact": "fraction of bonds where the identity holds exactly",
    "mean_n_redundant": "redundant bonds per pile (pebble game; 0: isostatic)",
    "mean_n_regions": "overconstrained regions per pile",
    "mean_n_clusters": "rigid clusters per pile",
    "mean_overconstrained_bonds": "bonds in overconstrained regions per pile",
    "fraction_isostatic": "fraction of piles the pebble game finds isostatic",
    "median_critical_scale": "median lambda*: stiffness factor at which a contact turns "
                             "tensile",
    "mean_pantograph_density": "amplifying (Fig. 3) motifs per layer",
    "dR": "polydispersity of the stiff pile (diameters in [1 - dR, 1 + dR])",
    "O_v(I=": "redundant active contacts per site of the stiff pile at that I",
    "max_stiff_residual": "largest equilibrium residual of its contact states",
    "ln_Dy(I=": "<ln D_y> of the stiff pile's active network at that I, unit stretch of each "
                "active bottom contact (sample means averaged; sem over samples)",
    "growing(I=": "fraction of those responses that reach the top (max |dy| > dl/2; ties "
                  "excluded)",
    "max_response_residual": "largest relative residual of the D_y_of_I elastic solves",
}


#: ln D_y below which an elastic response (unit stretch) is zero within the
#: solve's accuracy: every |dy| is then below CHECK_RTOL * |dl|
_ELASTIC_ZERO_LOG_DY = 2.0 * math.log(CHECK_RTOL)


def log_edges(lo, hi, width):
    """Bin edges ``lo, lo + width, ...`` covering ``[lo, hi]`` (P_h bins in ``ln |dy|``)."""
    n = max(1, int(round((hi - lo) / width)))
    return np.linspace(lo, lo + n * width, n + 1)


def _finite_mean(a):
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    return (float(a.mean()) if a.size else math.nan,
            float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else math.nan)


def summarise(scene, pp, recs, arrays):
    """One summary row of point ``pp`` from its sample records ``recs``;
    histograms are added to the dict ``arrays`` (keys ``p{index}_...``)."""
    row = {"point": pp.index, "H": pp.H, "width": pp.width,
           "overconstraint": pp.overconstraint, "samples": len(recs)}
    obs = scene.observables
    if "log_Dy" in recs[0]:
        logs = np.concatenate([np.asarray(r["log_Dy"], float) for r in recs])
        verdicts = [g for r in recs for g in r["grows"]]
        grows, undecided, fraction = growth_counts(verdicts)
        if pp.overconstraint > 0:
            # elastic responses (dl = 1) are accurate to CHECK_RTOL * max(|dl|, max |u|):
            # D_y < CHECK_RTOL^2 means every |dy| is below that, a zero within the solve
            logs = np.where(logs < _ELASTIC_ZERO_LOG_DY, -np.inf, logs)
        if "D_y" in obs:
            row["mean_log_Dy"], row["sem_log_Dy"] = _finite_mean(logs)
            row["n_zero_Dy"] = int(np.isneginf(logs).sum())
        if "D" in obs:
            row["mean_log_D"], row["sem_log_D"] = _finite_mean(
                np.concatenate([np.asarray(r["log_D"], float) for r in recs]))
        if "growth_statistics" in obs:
            row["fraction_growing"] = fraction
            row["n_undecided_growth"] = int(undecided.sum())
            row["mean_log_Dy_growing"] = _finite_mean(logs[grows])[0]
    if "P_h" in obs:
        for k in ("positive", "negative", "zeros", "below", "above", "nonfinite"):
            arrays[f"p{pp.index}_P_h_{k}"] = sum(np.asarray(r["P_h"][k]) for r in recs)
        arrays[f"p{pp.index}_P_h_edges"] = log_edges(*scene.log_bins)
        arrays[f"p{pp.index}_P_h_heights"] = np.asarray(scene.heights)
        row["P_h_sites"] = int(arrays[f"p{pp.index}_P_h_zeros"].sum()
                               + arrays[f"p{pp.index}_P_h_positive"].sum()
                               + arrays[f"p{pp.index}_P_h_negative"].sum())
    if "stress_distribution" in obs:
        lo, hi, n = scene.stress_bins
        counts = sum(np.asarray(r["stress"]["counts"]) for r in recs)
        edges = np.linspace(lo, hi, n + 1)
        arrays[f"p{pp.index}_stress_counts"] = counts
        arrays[f"p{pp.index}_stress_edges"] = edges
        row["stress_bonds"] = int(sum(np.sum(r["stress"]["n_bonds"]) for r in recs))
        row["stress_tail_slope"] = exponential_tail_slope(
            SimpleNamespace(counts=counts, edges=edges))
    if "response_identity" in obs:
        rel = np.concatenate([np.asarray(r["identity"]["relative_error"], float) for r in recs])
        row["identity_max_rel_error"] = float(rel.max()) if rel.size else math.nan
        h = [x for r in recs for x in r["identity"]["holds"] if x is not None]
        row["identity_fraction_exact"] = float(np.mean(h)) if h else math.nan
        row["identity_precision"] = recs[0]["identity"]["precision"]
    if "critical_scale" in obs:
        lam = np.array([r["critical"]["critical_scale"] for r in recs], float)
        fin = np.isfinite(lam)
        row["median_critical_scale"] = float(np.median(lam))
        row["mean_log_critical_scale"], row["sem_log_critical_scale"] = _finite_mean(
            np.log(lam[fin]))
        row["n_infinite_critical_scale"] = int((~fin).sum())
        arrays[f"p{pp.index}_critical_scale"] = lam
        row["mean_isostaticity"] = _finite_mean([r["critical"]["isostaticity"]
                                                 for r in recs])[0]
    if "overload_response" in obs:
        o = [r["overload"] for r in recs]
        for k in ("log_Dy", "floor_participation", "floor_pull", "max_force"):
            row[f"mean_overload_{k}"], row[f"sem_overload_{k}"] = _finite_mean(
                [x[k] for x in o])
        row["mean_overload_loaded_bonds"] = float(np.mean([x["n_loaded_bonds"] for x in o]))
        row["overload_opened_contacts"] = int(sum(x["n_opened"] for x in o))
        fc = np.array([x["force_check"] for x in o], float)
        row["max_overload_force_check"] = (float(fc[~np.isnan(fc)].max())
                                           if (~np.isnan(fc)).any() else math.nan)
    if "O_v_of_I" in obs:
        st = [r["stiff"] for r in recs]
        ov = np.array([x["O_v"] for x in st], float)          # (samples, n_I)
        ex = np.array([x["excess"] for x in st], float)
        fl = np.array([x["n_floppy"] for x in st], float)
        I = np.asarray(st[0]["I"], float)
        sem = (ov.std(axis=0, ddof=1) / math.sqrt(len(st)) if len(st) > 1
               else np.full(I.size, math.nan))
        arrays.update({f"p{pp.index}_O_v_of_I_I": I, f"p{pp.index}_O_v_of_I_O_v": ov,
                       f"p{pp.index}_O_v_of_I_excess": ex,
                       f"p{pp.index}_O_v_of_I_n_floppy": fl})
        row["dR"] = st[0]["dR"]
        for j, x in enumerate(I.tolist()):
            row[f"O_v(I={x:g})"] = float(ov[:, j].mean())
            row[f"sem_O_v(I={x:g})"] = float(sem[j])
        row["max_stiff_residual"] = float(np.max([x["relative_residual"] for x in st]))
    if "D_y_of_I" in obs:
        _summarise_dy_of_i(pp, [r["stiff_response"] for r in recs], row, arrays)
    if "pantograph_density" in obs:
        row["mean_pantograph_density"], row["sem_pantograph_density"] = _finite_mean(
            [r["pantograph"]["density"] for r in recs])
    if "decomposition_summary" in obs:
        for k in ("n_redundant", "n_regions", "n_clusters", "overconstrained_bonds"):
            row[f"mean_{k}"] = float(np.mean([r["decomposition"][k] for r in recs]))
        row["fraction_isostatic"] = float(np.mean([r["decomposition"]["is_isostatic"]
                                                   for r in recs]))
    return row


def _summarise_dy_of_i(pp, st, row, arrays):
    """Columns and arrays of ``D_y_of_I``: per sample and ``I`` the mean of the
    finite ``ln D_y`` over the stretched contacts, then mean and standard error
    over samples (the contacts of one sample share its network, so they are
    not independent)."""
    I = np.asarray(st[0]["I"], float)
    shape = (len(st), I.size)
    lny, lnr, frac = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    n_zero = 0
    for a, x in enumerate(st):
        for j in range(I.size):
            v = np.asarray(x["ln_Dy"][j], float)
            n_zero += int(np.isneginf(v).sum())
            lny[a, j] = _finite_mean(v)[0]
            lnr[a, j] = _finite_mean(x["ln_Dy_rigid"][j])[0]
            frac[a, j] = growth_counts(x["grows"][j])[2]
    p = f"p{pp.index}_D_y_of_I_"
    arrays.update({p + "I": I, p + "ln_Dy": lny, p + "ln_Dy_rigid": lnr,
                   p + "fraction_growing": frac,
                   p + "n_floppy": np.array([x["n_floppy"] for x in st], float),
                   p + "n_redundant": np.array([x["n_redundant"] for x in st], float)})
    row["dR"] = st[0]["dR"]
    for j, x in enumerate(I.tolist()):
        row[f"ln_Dy(I={x:g})"], row[f"sem_ln_Dy(I={x:g})"] = _finite_mean(lny[:, j])
        f = frac[:, j][~np.isnan(frac[:, j])]
        row[f"growing(I={x:g})"] = float(f.mean()) if f.size else math.nan
    row["n_zero_Dy_of_I"] = n_zero
    row["max_response_residual"] = float(max(x["max_elastic_residual"] for x in st))


def table(rows):
    """The rows as a right-aligned text table (floats to 6 significant digits)."""
    keys = list(dict.fromkeys(k for r in rows for k in r))
    fmt = [[f"{r.get(k, ''):.6g}" if isinstance(r.get(k), float) else str(r.get(k, ''))
            for k in keys] for r in rows]
    w = [max(len(k), *(len(f[i]) for f in fmt)) for i, k in enumerate(keys)]
    lines = ["  ".join(k.rjust(w[i]) for i, k in enumerate(keys))]
    lines += ["  ".join(c.rjust(w[i]) for i, c in enumerate(f)) for f in fmt]
    return "\n".join(lines)


def legend(rows, width=96):
    """Short meanings of the columns of ``rows`` that :data:`COLUMNS`
    describes, one line each (what ``granular run`` prints under its table).

    Examples
    --------
    >>> print(legend([{"H": 8, "mean_log_Dy": 1.0, "sem_log_Dy": 0.1}]))
    mean_log_Dy: <ln D_y>, D_y = sum of dy^2 over the pile, for a unit stretch of one bottom bond
      (mean over bonds and samples, vanishing responses excluded)
    sem_X: the standard error of X (nan below two values)
    """
    import textwrap
    keys = list(dict.fromkeys(k for r in rows for k in r))
    out, seen = [], set()
    for k in keys:
        d = next((v for c, v in COLUMNS.items() if k == c or (c.endswith("=") and
                                                              k.startswith(c))), None)
        name = k[:k.index("(I=")] + "(I=...)" if "(I=" in k else k
        if d is None or name in seen:
            continue
        seen.add(name)
        out.append(textwrap.fill(f"{name}: {d}", width, subsequent_indent="  "))
    if out and any(x.startswith("sem_") for x in keys):
        out.append("sem_X: the standard error of X (nan below two values)")
    return "\n".join(out)


def write_results(out, rows, arrays):
    """Write ``out/results.csv`` (floats as ``repr``, so they round-trip) and,
    if there are histograms, ``out/results.npz``; each via a temporary file
    and :func:`os.replace`."""
    out = Path(out)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    tmp = out / "results.csv.tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()}
                    for r in rows)
    os.replace(tmp, out / "results.csv")
    if arrays:
        tmp = out / "results.tmp.npz"
        np.savez(tmp, **arrays)
        os.replace(tmp, out / "results.npz")
