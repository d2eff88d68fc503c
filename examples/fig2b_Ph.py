"""Fig. 2b of Moukarzel (Phys. Rev. Lett. 81, 1634 (1998)): P_h(dy) on isostatic piles.

``P_h(dy)``: the distribution of the vertical displacement ``dy`` of the
sites ``h`` layers above a stretched bottom bond (``dl = 1``), for
``h = 200, 400, ..., 2000``, measured on isostatic piles of ``H = max(h) + 1``
layers (``W = H`` rounded up to even), so ``h`` is the layer index
(:mod:`granular.observables` conventions) and the pile is the paper's "systems
with H = 2000" (its caption calls the heights H).  ``--mode top``: the other
reading of the caption, for each h its own piles of ``H = h + 1`` layers (``W
= H`` rounded up to even) and P at their top layer (layer h).  Each sample: a pile
(``--piles``) and ``--bonds`` of its bottom bonds drawn without replacement;
full-field float64 responses with a power-of-two scale per layer (exact
rescaling: ``|dy|`` up to ``e^1000`` is binned from mantissas and exponents).

* **Histogram**: :class:`granular.observables.DisplacementHistogramEnsemble`
  (log bins of width 0.5 in ``ln |dy|``, both signs; zeros counted).  The
  figure shows ``P(dy)`` per unit ``dy`` (the density per unit ``ln |dy|``
  divided by ``|dy|``) for ``dy > 0`` (solid) and ``dy < 0`` (dashed).
* **Cutoff** ``ln delta_M(h)``, two measures: (1) ``q``-quantile
  (``--quantile``, default 0.99) of ``ln |dy|`` over all sites of height h and
  all samples (exact zeros count as the smallest values), from per-pile
  histograms of bin width 0.05; (2) the mean over responses of ``ln max |dy|``
  at height h, over the responses not yet dead there (their fraction is
  reported).  Growth rate: OLS slope vs h; errors by bootstrap over piles.
* **Layer definition (convention d)**: the same quantile cutoff per single
  half-level (layer h = half-levels 2h, even columns, and 2h+1, odd columns),
  fitted vs the half-level index.
* **Power law**: ``theta`` of ``P ~ |dy|^-theta`` from an OLS fit of the log
  density per unit ``ln |dy|`` (slope ``1 - theta``) over ``0 <= ln |dy| <=
  --theta-frac`` times the cutoff, both signs pooled (NaN when fewer than 3
  non-empty bins there).  Also per height: the fraction of exact zeros (sites
  outside the response's cone, and dead responses) and the mean and std of
  the nonzero ``ln |dy|``.

The figure draws ``dy > 0`` and ``dy < 0`` in separate panels; the density
normalisation and the exact zeros (not drawn; their fraction per height in
the legend) are written on it and, as ``plotted`` and ``zero_fraction``, in
the JSON.  Writes ``fig2b_Ph.png`` and ``fig2b_Ph.json`` in ``--out``.  Run::

    nice python examples/fig2b_Ph.py     # 7 min wall on 2 heavily shared cores
    python examples/fig2b_Ph.py --replot examples/figures/fig2b_Ph.json   # redraw only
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
from granular.observables import DisplacementHistogramEnsemble  # noqa: E402

_LN2 = math.log(2.0)
FINE = np.arange(-80.0, 800.0 + 0.025, 0.05)


def layer_log_abs(r, k, W, cols=slice(None)):
    """``ln |dy|`` of the sites of layer ``k`` (``-inf`` for zeros)."""
    m = np.asarray(r.dy_mantissa[k * W:(k + 1) * W])[cols]
    with np.errstate(divide="ignore"):
        return np.log(np.abs(m)) + int(r.exponent[k]) * _LN2


def quantile_from_counts(counts, n_zero, q, edges=FINE):
    """Upper edge of the bin holding the ``q``-quantile (zeros first)."""
    total = counts.sum() + n_zero
    need = q * total
    if need <= n_zero:
        return -math.inf
    c = np.cumsum(counts) + n_zero
    j = int(np.searchsorted(c, need, side="left"))
    return float(edges[min(j + 1, edges.size - 1)])


def _add_response(rec, r, i, k, W, ens):
    """Bin layer ``k`` of response ``r`` into height ``i`` of ``rec``."""
    ens.add(r)
    for part, cols in ((0, slice(0, None, 2)), (1, slice(1, None, 2))):
        la = layer_log_abs(r, k, W, cols)
        z = np.isneginf(la)
        c, _ = np.histogram(la[~z], FINE)
        rec["out_of_range"] += int((~z).sum() - c.sum())
        rec["half"][2 * i + part] += c
        rec["half_zero"][2 * i + part] += z.sum()
        rec["layer"][i] += c
        rec["layer_zero"][i] += z.sum()


def run(args):
    t0 = time.time()
    hs = np.asarray(args.heights, dtype=np.int64)
    top = args.mode == "top"
    Hp = int(hs.max()) + 1
    n_h = hs.size
    # one ensemble per height; in "top" mode each height has its own piles
    ens = [DisplacementHistogramEnsemble([0 if top else int(h)], base_layer=int(h) if top else 0)
           for h in hs]
    piles = []   # per replica: fine counts per layer / half-level, zeros, max logs
    for j in range(args.piles):
        t = time.time()
        rec = {"layer": np.zeros((n_h, FINE.size - 1), np.int64), "layer_zero": np.zeros(n_h),
               "half": np.zeros((2 * n_h, FINE.size - 1), np.int64),
               "half_zero": np.zeros(2 * n_h), "max_log": [], "out_of_range": 0}
        for H in ([int(h) + 1 for h in hs] if top else [Hp]):
            prng, brng = pa.pile_seeds(args.seed, "fig2b", H, j)
            pile = TriangularPile(H, seed=prng)
            W = pile.width
            bonds = pa.choose_bonds(pile.bottom_bonds(), args.bonds, brng)
            which = [int(np.flatnonzero(hs == H - 1)[0])] if top else range(n_h)
            for b in bonds.tolist():
                r = pile.response(b)
                for i in which:
                    _add_response(rec, r, i, int(hs[i]), W, ens[i])
                if top:
                    rec["max_log"].append(float(r.layer_log_max_dy[H - 1]))
                else:
                    rec["max_log"].append(np.asarray(r.layer_log_max_dy)[hs])
        M = np.array(rec["max_log"])
        rec["max_log"] = M.reshape(n_h, -1).T if top else M
        piles.append(rec)
        pa.log(f"replica {j + 1}/{args.piles}: {'top layers of H = h + 1' if top else Hp}, "
               f"{bonds.size} bonds per pile ({time.time() - t:.1f} s)")
    brng = np.random.default_rng([args.seed, 97])

    def measures(sel):
        L = sum(piles[i]["layer"] for i in sel)
        Lz = sum(piles[i]["layer_zero"] for i in sel)
        Hh = sum(piles[i]["half"] for i in sel)
        Hz = sum(piles[i]["half_zero"] for i in sel)
        q = np.array([quantile_from_counts(L[i], Lz[i], args.quantile) for i in range(n_h)])
        qh = np.array([quantile_from_counts(Hh[i], Hz[i], args.quantile)
                       for i in range(2 * n_h)])
        M = np.concatenate([piles[i]["max_log"] for i in sel])
        alive = np.isfinite(M)
        mm = np.array([M[alive[:, i], i].mean() if alive[:, i].any() else math.nan
                       for i in range(n_h)])
        return q, qh, mm, alive.mean(axis=0)

    q, qh, mm, alive = measures(range(len(piles)))
    reps = [measures(brng.integers(0, len(piles), len(piles))) for _ in range(args.boot)]
    err = [pa.replica_std([rp[m] for rp in reps]) for m in range(4)]
    t_half = np.ravel(np.column_stack([2 * hs, 2 * hs + 1]))
    fits = {
        "quantile_cutoff_per_layer": pa.fit_slope(hs, q, np.array([rp[0] for rp in reps])),
        "mean_max_log_per_layer": pa.fit_slope(hs, mm, np.array([rp[2] for rp in reps])),
        "quantile_cutoff_per_half_level": pa.fit_slope(t_half, qh,
                                                       np.array([rp[1] for rp in reps])),
    }
    for part, name in ((0, "even"), (1, "odd")):
        fits[f"quantile_cutoff_per_half_level_{name}_only"] = pa.fit_slope(
            t_half[part::2], qh[part::2], np.array([rp[1][part::2] for rp in reps]))
    hh = [e.histogram for e in ens]
    hist = {k: np.concatenate([getattr(x, k) for x in hh]) for k in
            ("positive", "negative", "zeros", "below", "above", "total")}
    edges = hh[0].edges
    norm = np.maximum(hist["total"], 1)[:, None] * np.diff(edges)[None, :]
    pos, neg = hist["positive"] / norm, hist["negative"] / norm
    centres = 0.5 * (edges[1:] + edges[:-1])
    theta = []
    for i in range(n_h):
        dens = (pos[i] + neg[i]) / 2
        ok = (centres >= 0) & (centres <= args.theta_frac * q[i]) & (dens > 0)
        theta.append(1.0 - float(np.polyfit(centres[ok], np.log(dens[ok]), 1)[0])
                     if ok.sum() >= 3 else math.nan)
    # spread of the nonzero values at each height (0.5-wide bins: +-0.15 in std)
    nz = hist["positive"] + hist["negative"]
    nz_mean = (nz * centres).sum(axis=1) / np.maximum(nz.sum(axis=1), 1)
    nz_std = np.sqrt((nz * (centres - nz_mean[:, None]) ** 2).sum(axis=1)
                     / np.maximum(nz.sum(axis=1), 1))
    n_pos = hist["positive"].sum(axis=1) + hist["above"][:, 0] + hist["below"][:, 0]
    n_neg = hist["negative"].sum(axis=1) + hist["above"][:, 1] + hist["below"][:, 1]
    return {
        "figure": "Fig. 2b", "mode": args.mode,
        "H_pile": [int(h) + 1 for h in hs] if top else Hp, "widths": [
            max(4, int(h) + 1 + (int(h) + 1) % 2) for h in hs] if top else None,
        "heights": hs, "quantile": args.quantile,
        "n_responses": [x.n_samples for x in hh], "n_piles": len(piles),
        "cutoff_quantile": q, "cutoff_quantile_err": err[0],
        "cutoff_quantile_half_levels": qh, "cutoff_quantile_half_levels_err": err[1],
        "half_levels": t_half, "mean_max_log": mm, "mean_max_log_err": err[2],
        "fraction_alive": alive, "fits": fits, "theta": theta,
        "theta_fit_range": f"0 <= ln|dy| <= {args.theta_frac} * cutoff",
        "positive": n_pos, "negative": n_neg, "zeros": hist["zeros"],
        "zero_fraction": hist["zeros"] / hist["total"], "nonzero_log_mean": nz_mean,
        "nonzero_log_std": nz_std,
        "out_of_range_fine_bins": int(sum(p["out_of_range"] for p in piles)),
        "hist_edges": edges, "hist_positive": hist["positive"],
        "hist_negative": hist["negative"], "hist_total": hist["total"],
        "hist_below": hist["below"], "hist_above": hist["above"],
        **pa.meta(args, t0)}


#: what the figure's left panels show, stored in the JSON beside it
PLOTTED = ("P_h(dy) per unit dy at each height h, separately for dy > 0 (left panel) and "
           "dy < 0 (middle panel): count of a bin of ln|dy| divided by (N_h * bin width * |dy|), "
           "N_h = all sites of height h in all responses, zeros included, so each curve "
           "integrates to the fraction of nonzero sites of its sign (the exact zeros, "
           "'zero_fraction', are not drawn); log10 on both axes")


def plot(res, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ap, an, b) = plt.subplots(1, 3, figsize=(15, 4.6))
    e = np.asarray(res["hist_edges"])
    c = 0.5 * (e[1:] + e[:-1])
    width = np.diff(e)
    tot = np.maximum(np.asarray(res["hist_total"]), 1)[:, None]
    l10 = 1 / math.log(10)
    cmap = plt.get_cmap("viridis")
    hs = res["heights"]
    zf = res["zero_fraction"]
    for i, h in enumerate(hs):
        col = cmap(i / max(len(hs) - 1, 1))
        for key, ax in (("hist_positive", ap), ("hist_negative", an)):
            d = np.asarray(res[key])[i] / (tot[i] * width)
            ok = d > 0
            # per unit dy: density per unit ln|dy| divided by |dy|
            ax.plot(c[ok] * l10, (np.log(d[ok]) - c[ok]) * l10, "-", color=col, lw=0.8,
                    label=f"h = {h} (zeros {100 * zf[i]:.0f} %)")
    where = (f"H = {res['H_pile']}" if res.get("mode", "height") == "height"
             else "top layer of H = h + 1")
    for ax, sign in ((ap, r"$\delta y > 0$"), (an, r"$\delta y < 0$")):
        ax.set_xlabel(r"$\log_{10} |\delta y|$")
        ax.set_ylabel(r"$\log_{10} P_h(\delta y)$ per unit $\delta y$")
        ax.set_title(f"Fig. 2b, {sign}: isostatic, {where}", fontsize=10)
    ap.sharey(an)
    ap.legend(fontsize=6, ncol=2, title="h (exact zeros, not drawn)", title_fontsize=6)
    q = np.asarray(res["cutoff_quantile"], dtype=float)
    b.errorbar(hs, q, res["cutoff_quantile_err"], marker="o", ls="none", capsize=2,
               label=f"{res['quantile']}-quantile of ln|δy|")
    b.errorbar(hs, res["mean_max_log"], res["mean_max_log_err"], marker="s", ls="none",
               capsize=2, label="mean ln max|δy| (alive)")
    for k, col in (("quantile_cutoff_per_layer", "C0"), ("mean_max_log_per_layer", "C1")):
        f = res["fits"][k]
        xx = np.array([f["x_min"], f["x_max"]])
        b.plot(xx, f["slope"] * xx + f["intercept"], color=col, lw=0.8,
               label=f"slope {f['slope']:.4f} ± {f.get('slope_err', math.nan):.4f} / layer")
    b.set_xlabel("h (layers above the perturbation)")
    b.set_ylabel(r"$\ln \delta_M(h)$")
    b.set_title("cutoff growth", fontsize=10)
    b.legend(fontsize=7)
    fig.text(0.5, 0.005, "density = bin count / (all sites at h, zeros included x bin width "
             "in ln|δy| x |δy|): each curve integrates to its sign's share of the nonzero "
             f"sites; responses per height: {np.ravel(res['n_responses'])[0]}", ha="center",
             fontsize=8)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--heights", type=int, nargs="+", default=list(range(200, 2001, 200)))
    ap.add_argument("--piles", type=int, default=16)
    ap.add_argument("--bonds", type=int, default=24)
    ap.add_argument("--mode", choices=("height", "top"), default="height",
                    help="height: one pile of H = max(h) + 1 layers, P at layer h (default); "
                         "top: for each h its own piles of H = h + 1 layers, P at their top "
                         "layer (outputs fig2b_Ph_top.*)")
    ap.add_argument("--quantile", type=float, default=0.99)
    ap.add_argument("--theta-frac", dest="theta_frac", type=float, default=0.5)
    ap.add_argument("--boot", type=int, default=300)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--replot", default=None, metavar="JSON",
                    help="redraw the figure from a stored fig2b JSON (no new responses; "
                         "adds the 'plotted' description if absent) and write both to --out")
    args = ap.parse_args(argv)
    if args.quick:
        args.heights, args.piles, args.bonds, args.boot = [10, 20, 30, 40], 3, 6, 20
    pa.ensure_out(args.out)
    if args.replot:
        with open(args.replot) as fh:
            res = json.load(fh)
        res.setdefault("mode", res["args"].get("mode", "height"))
        args.mode = res["mode"]
        res["plotted"] = PLOTTED
    else:
        res = run(args)
        res["plotted"] = PLOTTED
    stem = "fig2b_Ph" if args.mode == "height" else "fig2b_Ph_top"
    path = os.path.join(args.out, f"{stem}.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, separators=(",", ":"))
    pa.log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, f"{stem}.png")
        plot(res, png)
        pa.log(f"wrote {png}")
    for k, f in res["fits"].items():
        pa.log(f"{k}: {pa.fmt_pm(f['slope'], f.get('slope_err', math.nan), 5)}")
    pa.log("theta per height: " + ", ".join("nan" if t is None else f"{t:.2f}"
                                            for t in res["theta"]))
    pa.log("zero fraction: " + ", ".join(f"{z:.3f}" for z in res["zero_fraction"]))
    pa.log("std of nonzero ln|dy|: " + ", ".join(f"{z:.2f}" for z in res["nonzero_log_std"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
