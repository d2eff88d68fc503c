"""The exponential tail of the stress distribution of isostatic piles.

Moukarzel (Phys. Rev. Lett. 81, 1634 (1998)): "the stress distribution is found to decay
exponentially for large stresses".  Here: bond forces under the weights
(unit weights, compression positive) of isostatic triangular piles
(``O_v = 0``, ``W = H``), divided by the mean force of their layer
(:func:`granular.observables.stress_distribution`; ``depth = H - 1 - layer``
of the bond's upper site, depth 0 = the top layer), pooled over ``--piles``
piles and over bands of ``--band`` consecutive depths starting at each of
``--depths``.

Tail decay constant ``s`` of ``P(x) ~ exp(-s x)`` for ``x >= --x-min``, two
estimators on the same histogram (bins of width ``--bin``):

* ``lsq``: :func:`granular.observables.exponential_tail_slope` (least squares
  on the log density of the non-empty bins; sparse far bins weigh as much as
  full ones);
* ``mle``: maximum likelihood of a discretised exponential above ``x_min``
  (bin index ``k`` geometric: ``s = ln((1 + m) / m) / bin``, ``m`` the mean
  ``k``), which weighs each force once; also above ``--x-min-far`` (a pure
  exponential tail gives the same rate at both thresholds).

Errors: bootstrap over piles.  Writes ``stress_tails.png`` and
``stress_tails.json`` in ``--out``.  Run::

    nice python examples/stress_tails.py             # ~1 min
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _figure_helpers as pa  # noqa: E402

from granular import TriangularPile  # noqa: E402
from granular.observables import exponential_tail_slope, stress_distribution  # noqa: E402


def mle_rate(counts, edges, x_min):
    """Discretised-exponential MLE of the decay rate above ``x_min``."""
    width = float(edges[1] - edges[0])
    k0 = int(round((x_min - edges[0]) / width))
    c = np.asarray(counts[k0:], dtype=float)
    if c.sum() < 2:
        return math.nan
    m = float((np.arange(c.size) * c).sum() / c.sum())
    return math.log((1 + m) / m) / width if m > 0 else math.nan


def run(args):
    t0 = time.time()
    H = args.H
    starts = [d for d in args.depths if d < H]
    bands = [list(range(d, min(d + args.band, H))) for d in starts]
    depths = sorted({d for b in bands for d in b})
    edges = np.arange(0.0, args.x_max + args.bin / 2, args.bin)
    per_pile = []
    dist = None
    for j in range(args.piles):
        prng, _ = pa.pile_seeds(args.seed, "stress", H, j)
        pile = TriangularPile(H, seed=prng)
        dist = stress_distribution(pile, depths=depths, bins=edges)
        row = {d: i for i, d in enumerate(dist.depths.tolist())}
        per_pile.append({
            "counts": np.array([dist.counts[[row[d] for d in b]].sum(axis=0) for b in bands]),
            "above": np.array([dist.above[[row[d] for d in b]].sum() for b in bands]),
            "below": np.array([dist.below[[row[d] for d in b]].sum() for b in bands]),
            "n": np.array([dist.n_bonds[[row[d] for d in b]].sum() for b in bands]),
            "tensile": pile.n_tensile})
    nb = len(bands)

    def rates(sel):
        C = sum(per_pile[i]["counts"] for i in sel)
        out = np.empty((3, nb))
        for i in range(nb):
            d = dataclasses.replace(dist, counts=C[i:i + 1])
            out[0, i] = exponential_tail_slope(d, x_min=args.x_min)
            out[1, i] = mle_rate(C[i], edges, args.x_min)
            out[2, i] = mle_rate(C[i], edges, args.x_min_far)
        return out, C

    est, C = rates(range(args.piles))
    brng = np.random.default_rng([args.seed, 96])
    reps = np.array([rates(brng.integers(0, args.piles, args.piles))[0]
                     for _ in range(args.boot)])
    err = pa.replica_std(reps)
    n = sum(p["n"] for p in per_pile)
    centres = 0.5 * (edges[1:] + edges[:-1])
    above_xmin = np.array([C[i][centres >= args.x_min].sum() for i in range(nb)])
    return {
        "H": H, "width": H, "n_piles": args.piles, "bands": [[b[0], b[-1]] for b in bands],
        "edges": edges, "counts": C, "n_bonds": n,
        "above_last_edge": sum(p["above"] for p in per_pile),
        "below_first_edge": sum(p["below"] for p in per_pile),
        "n_tensile": int(sum(p["tensile"] for p in per_pile)),
        "x_min": args.x_min, "n_above_x_min": above_xmin,
        "rate_lsq": est[0], "rate_lsq_err": err[0], "rate_mle": est[1], "rate_mle_err": err[1],
        "x_min_far": args.x_min_far, "rate_mle_far": est[2], "rate_mle_far_err": err[2],
        **pa.meta(args, t0)}


def plot(res, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.3))
    lo, xmax = 1.0, 0.0
    e = np.asarray(res["edges"])
    c = 0.5 * (e[1:] + e[:-1])
    for i, (d0, d1) in enumerate(res["bands"]):
        C = np.asarray(res["counts"][i], dtype=float)
        dens = C / (res["n_bonds"][i] * np.diff(e))
        ok = dens > 0
        lo, xmax = min(lo, dens[ok].min()), max(xmax, c[ok].max())
        line, = ax.semilogy(c[ok], dens[ok], ".", ms=3,
                            label=f"depth {d0}-{d1}: s = {res['rate_mle'][i]:.3f} "
                                  f"± {res['rate_mle_err'][i]:.3f} (mle)")
        sel = (c >= res["x_min"]) & (c <= c[ok].max())
        x = c[sel]
        k = C[c >= res["x_min"]].sum() / res["n_bonds"][i]
        s = res["rate_mle"][i]
        if math.isfinite(s):
            # the MLE exponential, normalised to the mass above x_min
            ax.semilogy(x, k * s * np.exp(-s * (x - res["x_min"])), "-",
                        color=line.get_color(), lw=0.7)
    ax.set_xlim(0, xmax + 0.5)
    ax.set_ylim(lo / 3, None)
    ax.set_xlabel(r"$f / \langle f \rangle_{\rm layer}$")
    ax.set_ylabel("probability density")
    ax.set_title(f"Stress distribution, isostatic piles H = W = {res['H']}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--H", type=int, default=1000)
    ap.add_argument("--piles", type=int, default=48)
    ap.add_argument("--depths", type=int, nargs="+", default=[0, 16, 64, 256, 992])
    ap.add_argument("--band", type=int, default=8)
    ap.add_argument("--bin", type=float, default=0.25)
    ap.add_argument("--x-max", dest="x_max", type=float, default=60.0)
    ap.add_argument("--x-min", dest="x_min", type=float, default=2.0)
    ap.add_argument("--x-min-far", dest="x_min_far", type=float, default=5.0,
                    help="second MLE threshold (a pure exponential gives the same rate)")
    ap.add_argument("--boot", type=int, default=300)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", default=os.path.join("examples", "figures"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.H, args.piles, args.depths, args.band, args.boot = 32, 4, [0, 8, 28], 4, 20
    pa.ensure_out(args.out)
    res = run(args)
    path = os.path.join(args.out, "stress_tails.json")
    with open(path, "w") as fh:
        json.dump(pa.jsonable(res), fh, separators=(",", ":"))
    pa.log(f"wrote {path}")
    if not args.no_plot:
        png = os.path.join(args.out, "stress_tails.png")
        plot(res, png)
        pa.log(f"wrote {png}")
    for i, (d0, d1) in enumerate(res["bands"]):
        pa.log(f"depth {d0}-{d1}: tail rate (x >= {res['x_min']}) lsq "
               f"{pa.fmt_pm(res['rate_lsq'][i], res['rate_lsq_err'][i], 3)}, mle "
               f"{pa.fmt_pm(res['rate_mle'][i], res['rate_mle_err'][i], 3)}, mle x >= "
               f"{res['x_min_far']}: "
               f"{pa.fmt_pm(res['rate_mle_far'][i], res['rate_mle_far_err'][i], 3)}; "
               f"{int(res['n_above_x_min'][i])} of {int(res['n_bonds'][i])} bonds above x_min, "
               f"{int(res['above_last_edge'][i])} beyond the last edge")
    return 0


if __name__ == "__main__":
    sys.exit(main())
