"""Mean vertical displacement <dy> ~ 1/H, its second moment ~ e^(cH), the sign symmetry of P(dy).

Moukarzel (Phys. Rev. Lett. 81, 1634 (1998)) averages the response identity
``f_b = sum_i W_i dy_i^(b)`` over disorder: since average stresses grow as H,
``<dy_i^(b)> ~ H^-1``, while the second moment of P(dy) grows as ``e^H``, so
``dy`` "takes exponentially large values of both signs (P(dy) is
approximately symmetric)".  This script measures the three on isostatic
piles (``O_v = 0``, ``W = H``, perfect lattice, unit weights, ``p_S = 1/2``,
periodic sides, ``tie="coin"``), stretching ``--bonds`` random bottom bonds
(``dl = 1``) of each of ``--piles`` piles per height.

Per response, over the ``N = H W`` pile sites:

* ``sum_i dy_i`` **exactly**: the multi-limb integer kernel
  (:func:`granular.observables.response_identities`, ``precision="integer"``:
  ``weighted_sum`` with unit weights), whose displacements are integers in
  scaled units.  The sum cancels by a factor up to ~1e12 at H = 256, so a
  float64 sum would be meaningless; it is also checked, bond by bond,
  against the float field below (``math.fsum`` of the exact mantissas).
* the field itself from ``precision="unscaled"`` float64: on the lattice
  ``Y = dy`` is an integer and ``X`` (scaled dx) a half-integer, so while
  every ``|X|, |Y| < 2^48`` each operation of the propagation is exact (its
  operands and results are dyadic with denominator <= 4 and below 2^52) and
  the field, hence every sign, is exact: the response is **certified**.
  Sign counts are taken on certified responses only (uncertified ones are
  counted and reported; none occur for H <= 256).
* ``D_y = sum_i dy_i^2`` from the same response (a sum of squares: no
  cancellation, relative error ~ N eps).

Per height, pooled over piles and bonds: ``<dy>`` = total ``sum dy`` / (bonds
N), ``<dy^2>`` = total ``D_y`` / (bonds N) (as a log), the fractions of sites
with ``dy > 0``, ``< 0``, ``= 0``, ``frac_pos = n+ / (n+ + n-)`` over all
nonzero sites and over the large ones (``|dy| > 1 = dl``), the mean
``ln |dy|`` of positive and of negative sites, and the mean over responses of
``sum dy / sum |dy|``.  Errors: bootstrap over piles (``--boot`` replicas; all
bonds of a resampled pile kept).  Fits: ``ln <dy> = a ln H + b`` and
``ln <dy^2> = c H + d`` (OLS over the heights; slope error = spread of the
slopes refitted on the bootstrap replicas, :func:`_figure_helpers.fit_slope`).

Seeds: pile ``j`` at height ``H`` uses ``SeedSequence([seed, 13, H, j])``.
Writes ``mean_displacement.json`` and ``mean_displacement.png`` in ``--out``
(default ``examples/figures``; run from the repository root)::

    python examples/mean_displacement.py                  # H = 8 .. 256
    python examples/mean_displacement.py --quick --out /tmp/md
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _figure_helpers as pa  # noqa: E402

from granular import TriangularPile  # noqa: E402
from granular.observables import response_identities  # noqa: E402

TAG = 13
CERT_BOUND = 2.0 ** 48
# per-pile additive totals (the bootstrap resamples piles and adds these)
_SUMS = ("n_resp", "sum_dy", "n_pos", "n_neg", "n_zero", "n_pos_large", "n_neg_large",
         "log_abs_pos", "log_abs_neg", "ratio_sum", "n_ratio", "ratio_sum_grow", "n_ratio_grow",
         "n_cert", "n_grow")


def measure_pile(H, j, seed, n_bonds):
    """Per-pile totals and per-response records of pile ``j`` at height ``H``."""
    prng, brng = pa.pile_seeds(seed, TAG, H, j)
    pile = TriangularPile(H, seed=prng)
    N = H * pile.width
    bonds = pa.choose_bonds(pile.bottom_bonds(), n_bonds, brng)
    ident = response_identities(pile, bonds, precision="integer")
    tot = dict.fromkeys(_SUMS, 0.0)
    tot["sum_dy"] = 0          # exact (Python int)
    log_Dy = []
    mismatch = 0
    for b, ri in zip(bonds.tolist(), ident):
        r = pile.response(b, precision="unscaled")
        Y = np.asarray(r.dy_mantissa[:N])
        X = np.asarray(r.dx_mantissa[:N])
        log_Dy.append(r.log_Dy)
        tot["n_resp"] += 1
        tot["n_grow"] += bool(r.grows)
        s = int(ri.weighted_sum)
        tot["sum_dy"] += s
        cert = bool(max(np.abs(Y).max(), np.abs(X).max()) < CERT_BOUND)
        if not cert:
            continue
        tot["n_cert"] += 1
        if math.fsum(Y.tolist()) != s:     # exact field and exact sum must agree
            mismatch += 1
        pos, neg = Y > 0, Y < 0
        tot["n_pos"] += int(pos.sum())
        tot["n_neg"] += int(neg.sum())
        tot["n_zero"] += int(N - pos.sum() - neg.sum())
        tot["n_pos_large"] += int((Y > 1).sum())
        tot["n_neg_large"] += int((Y < -1).sum())
        tot["log_abs_pos"] += float(np.log(Y[pos]).sum())
        tot["log_abs_neg"] += float(np.log(-Y[neg]).sum())
        a = math.fsum(np.abs(Y).tolist())
        if a > 0:
            tot["ratio_sum"] += s / a
            tot["n_ratio"] += 1
            if r.grows:
                tot["ratio_sum_grow"] += s / a
                tot["n_ratio_grow"] += 1
    forces = [int(ri.force) for ri in ident]
    return {"pile": j, "N": N, "totals": tot, "log_Dy": log_Dy, "bonds": bonds.tolist(),
            "forces": forces, "sums_dy": [int(ri.weighted_sum) for ri in ident],
            "identity_holds": all(ri.holds for ri in ident), "fsum_mismatch": mismatch}


def stats(piles, N):
    """Statistics of one height from a list of per-pile records (with repeats)."""
    t = {k: sum(p["totals"][k] for p in piles) for k in _SUMS}
    logs = np.concatenate([p["log_Dy"] for p in piles])
    nz = t["n_pos"] + t["n_neg"]
    nl = t["n_pos_large"] + t["n_neg_large"]
    nsite = t["n_pos"] + t["n_neg"] + t["n_zero"]
    return {
        "mean_dy": t["sum_dy"] / (t["n_resp"] * N),
        "log_mean_dy2": pa.logmeanexp(logs) - math.log(N),
        "frac_pos": t["n_pos"] / nz if nz else math.nan,
        "frac_pos_large": t["n_pos_large"] / nl if nl else math.nan,
        "frac_zero": t["n_zero"] / nsite if nsite else math.nan,
        "frac_large": nl / nsite if nsite else math.nan,
        "mean_log_abs_pos": t["log_abs_pos"] / t["n_pos"] if t["n_pos"] else math.nan,
        "mean_log_abs_neg": t["log_abs_neg"] / t["n_neg"] if t["n_neg"] else math.nan,
        "mean_sum_over_abs_sum": t["ratio_sum"] / t["n_ratio"] if t["n_ratio"] else math.nan,
        "mean_sum_over_abs_sum_growing": (t["ratio_sum_grow"] / t["n_ratio_grow"]
                                          if t["n_ratio_grow"] else math.nan),
        "fraction_growing": t["n_grow"] / t["n_resp"],
    }


STATS = ("mean_dy", "log_mean_dy2", "frac_pos", "frac_pos_large", "frac_zero", "frac_large",
         "mean_log_abs_pos", "mean_log_abs_neg", "mean_sum_over_abs_sum",
         "mean_sum_over_abs_sum_growing", "fraction_growing")


def identity_series(args, rng):
    """``<dy> = <f_b> / N`` over *all* bottom bonds, from the forces (the identity,
    checked exactly on every sampled bond above), to larger H."""
    rows = []
    for H in args.identity_heights:
        per = []
        for j in range(args.identity_piles):
            prng, _ = pa.pile_seeds(args.seed, TAG + 100, H, j)
            pile = TriangularPile(H, seed=prng)
            per.append(np.asarray(pile.forces)[pile.bottom_bonds()].mean() / (H * pile.width))
        per = np.array(per)
        reps = np.array([per[rng.integers(0, per.size, per.size)].mean()
                         for _ in range(args.boot)])
        rows.append({"H": H, "n_piles": int(per.size), "mean_dy": float(per.mean()),
                     "mean_dy_err": float(reps.std(ddof=1)), "replicas": reps})
        pa.log(f"identity series H={H:5d}: <dy> = <f_b>/N = {per.mean():.5g} ± "
               f"{reps.std(ddof=1):.2g}  (H <dy> = {H * per.mean():.4f})")
    Hs = np.array([r["H"] for r in rows], float)
    y = np.log([r["mean_dy"] for r in rows])
    R = np.log(np.column_stack([r["replicas"] for r in rows]))
    fits = {"all": pa.fit_slope(np.log(Hs), y, R)}
    for lo in (64, 256):
        big = Hs >= lo
        if big.sum() >= 3:
            fits[f"H>={lo}"] = pa.fit_slope(np.log(Hs[big]), y[big], R[:, big])
    for r in rows:
        del r["replicas"]
    for k, f in fits.items():
        pa.log(f"identity series, ln <dy> vs ln H ({k}): slope "
               f"{pa.fmt_pm(f['slope'], f.get('slope_err', math.nan))}")
    return {"what": "<dy> = mean over all bottom bonds of f_b / (H W), f_b the bond force "
                    "(= sum_i dy_i exactly by the response identity); errors bootstrap over piles",
            "rows": rows, "fits": fits}


def run(args):
    t0 = time.time()
    rng = np.random.default_rng([args.seed, TAG])
    rows, reps_all = [], []
    for H in args.heights:
        th = time.time()
        piles = [measure_pile(H, j, args.seed, args.bonds) for j in range(args.piles)]
        N = piles[0]["N"]
        val = stats(piles, N)
        reps = {k: np.empty(args.boot) for k in STATS}
        for r in range(args.boot):
            s = stats([piles[i] for i in rng.integers(0, len(piles), len(piles))], N)
            for k in STATS:
                reps[k][r] = s[k]
        err = {k: float(np.nanstd(reps[k], ddof=1)) for k in STATS}
        tot = {k: sum(p["totals"][k] for p in piles) for k in _SUMS}
        forces = np.concatenate([p["forces"] for p in piles])
        row = {"H": H, "width": H, "n_sites": N, "n_piles": len(piles),
               "n_responses": int(tot["n_resp"]), "n_certified": int(tot["n_cert"]),
               "identity_holds_all": all(p["identity_holds"] for p in piles),
               "fsum_mismatches": sum(p["fsum_mismatch"] for p in piles),
               "total_sum_dy": int(tot["sum_dy"]), "total_force": int(forces.sum()),
               "mean_force": float(forces.mean()),
               "counts": {k: int(tot[k]) for k in ("n_pos", "n_neg", "n_zero", "n_pos_large",
                                                    "n_neg_large")},
               "values": val, "errors": err, "time_s": round(time.time() - th, 2),
               "per_pile": [{"pile": p["pile"], "bonds": p["bonds"], "sums_dy": p["sums_dy"],
                             "forces": p["forces"], "log_Dy": p["log_Dy"]} for p in piles]}
        rows.append(row)
        reps_all.append(reps)
        pa.log(f"H={H:4d}  <dy>={val['mean_dy']:.4g}±{err['mean_dy']:.2g}  "
               f"H<dy>={H * val['mean_dy']:.3f}  ln<dy^2>={val['log_mean_dy2']:.3f}"
               f"±{err['log_mean_dy2']:.2g}  frac+={val['frac_pos']:.4f}±{err['frac_pos']:.4f}"
               f"  frac+(|dy|>1)={val['frac_pos_large']:.4f}±{err['frac_pos_large']:.4f}"
               f"  certified {row['n_certified']}/{row['n_responses']}"
               f"  ({row['time_s']} s)")
    Hs = np.array(args.heights, dtype=float)
    md = np.array([r["values"]["mean_dy"] for r in rows])
    with np.errstate(invalid="ignore", divide="ignore"):
        rep_md = np.log(np.column_stack([rp["mean_dy"] for rp in reps_all]))
    fit_mean = pa.fit_slope(np.log(Hs), np.log(md), rep_md)
    l2 = np.array([r["values"]["log_mean_dy2"] for r in rows])
    fit_m2 = pa.fit_slope(Hs, l2, np.column_stack([rp["log_mean_dy2"] for rp in reps_all]))
    fit_mean["what"] = "ln <dy> = slope * ln H + intercept"
    fit_m2["what"] = "ln <dy^2> = slope * H + intercept"
    pa.log(f"<dy> ~ H^a: a = {pa.fmt_pm(fit_mean['slope'], fit_mean.get('slope_err', math.nan))}")
    pa.log(f"ln <dy^2> ~ c H: c = {pa.fmt_pm(fit_m2['slope'], fit_m2.get('slope_err', math.nan))}")
    return {"description": __doc__.split("\n\n")[0],
            "model": {"overconstraint": 0.0, "width": "W = H", "geometry": "lattice",
                      "weight": 1.0, "p_S": 0.5, "tie": "coin", "sides": "periodic",
                      "dl": 1.0, "perturbed": "random bottom bonds (without replacement)"},
            "precision": {"sum_dy": "exact (multi-limb integers, response_identities "
                                    "precision='integer')",
                          "field": "float64 unscaled, certified exact when max(|X|,|Y|) < 2^48",
                          "D_y": "float64 (sum of squares, relative error ~ N eps)"},
            "heights": rows, "fit_mean_dy": fit_mean, "fit_log_mean_dy2": fit_m2,
            "identity_series": identity_series(args, rng),
            "meta": pa.meta(args, t0)}


def plot(res, path):
    plt = pa.pyplot()
    if plt is None:
        return
    rows = res["heights"]
    H = np.array([r["H"] for r in rows], dtype=float)
    v = {k: np.array([r["values"][k] for r in rows], dtype=float) for k in STATS}
    e = {k: np.array([r["errors"][k] for r in rows], dtype=float) for k in STATS}
    fm, f2 = res["fit_mean_dy"], res["fit_log_mean_dy2"]
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.3))
    ax[0].errorbar(H, v["mean_dy"], e["mean_dy"], fmt="o", ms=4, label="measured (exact sums)")
    idr = res["identity_series"]["rows"]
    ax[0].errorbar([r["H"] for r in idr], [r["mean_dy"] for r in idr],
                   [r["mean_dy_err"] for r in idr], fmt="x", ms=5, color="C3",
                   label="<f_b>/N, all bottom bonds (identity)")
    ax[0].plot(H, np.exp(fm["intercept"]) * H ** fm["slope"], "-", lw=1,
               label=f"fit H^a, a = {fm['slope']:.3f} ± {fm.get('slope_err', math.nan):.3f}")
    ax[0].set_xscale("log")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("H (W = H)")
    ax[0].set_ylabel("<dy>: mean vertical displacement per site")
    ax[0].legend(fontsize=8)
    ax[1].errorbar(H, v["log_mean_dy2"], e["log_mean_dy2"], fmt="o", ms=4, label="measured")
    ax[1].plot(H, f2["intercept"] + f2["slope"] * H, "-", lw=1,
               label=f"fit c H + d, c = {f2['slope']:.4f} ± {f2.get('slope_err', math.nan):.4f}")
    ax[1].set_xlabel("H (linear axis)")
    ax[1].set_ylabel("ln <dy^2> (mean over sites and responses)")
    ax[1].legend(fontsize=8)
    ax[2].errorbar(H, v["frac_pos"], e["frac_pos"], fmt="o", ms=4, label="dy != 0")
    ax[2].errorbar(H * 1.04, v["frac_pos_large"], e["frac_pos_large"], fmt="s", ms=4,
                   label="|dy| > 1")
    ax[2].axhline(0.5, color="k", lw=0.8, ls=":")
    ax[2].set_xscale("log")
    ax[2].set_xlabel("H")
    ax[2].set_ylabel("fraction of sites with dy > 0 (among those shown)")
    ax[2].legend(fontsize=8)
    fig.suptitle("isostatic S/R/L piles, bottom bond stretched by dl = 1; errors: bootstrap "
                 "over piles", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true", help="H = 8 16 32, 4 piles x 8 bonds")
    ap.add_argument("--heights", type=int, nargs="+", default=[8, 16, 32, 64, 128, 256])
    ap.add_argument("--piles", type=int, default=32)
    ap.add_argument("--bonds", type=int, default=48, help="bottom bonds per pile")
    ap.add_argument("--boot", type=int, default=400)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--identity-heights", type=int, nargs="+",
                    default=[8, 16, 32, 64, 128, 256, 512, 1024, 2048])
    ap.add_argument("--identity-piles", type=int, default=16)
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.heights, args.piles, args.bonds, args.boot = [8, 16, 32], 4, 8, 50
        args.identity_heights, args.identity_piles = [8, 16, 32, 64], 4
    if min(args.heights) < 4 or args.piles < 2 or args.bonds < 1 or args.boot < 2:
        ap.error("need heights >= 4, piles >= 2, bonds >= 1, boot >= 2")
    res = run(args)
    pa.ensure_out(args.out)
    path = os.path.join(args.out, "mean_displacement.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, indent=1)
    pa.log(f"saved {path}")
    if not args.no_plot:
        png = os.path.join(args.out, "mean_displacement.png")
        plot(res, png)
        pa.log(f"saved {png}")
    return res


if __name__ == "__main__":
    main()
