"""The isostatic transition of disordered disk piles at several sizes, resumable.

The packings and the contact model are those of ``examples/isostatic_transition.py``
(``layered``: jittered triangular rows of polydisperse disks between pinned walls on a
pinned floor, gapped so that nothing overlaps; candidate contacts with a gap <=
``--margin``; weights ``-r^2``; push-only contacts of stiffness ``lambda``).  Here every
sample of every size is stored as it goes, and three control parameters are recorded
at each point, so that the report can say which one collapses the curves of different
sizes and margins:

* ``I_act = lambda k <|eps|>_act / <f_L>``: ``<|eps|>_act`` the mean mismatch of the
  contacts that carry load in the rigid limit, ``<f_L>`` their mean force there.  It
  does not depend on the candidate margin (the rigid limit's active set does not, once
  the margin holds every contact that closes), and it follows the gap scale of the
  packing, which grows with ``n`` (the gapping shrinks all radii by the largest overlap
  of the jittered lattice, an extreme value).  **The sweep's grid is in ``I_act``.**
* ``I_cand = lambda k <|eps|>_cand / <f_L>``: the definition of
  ``isostatic_transition.py``, ``<|eps|>`` over all candidates, so it grows with the
  margin.
* ``<delta>/D``: the mean overlap ``f / (lambda k)`` of the active contacts (``D = 1``),
  the DEM's control parameter ``~ m g / (k_n D)``.

Per sample and point: redundant active contacts per free disk (pebble game, exact),
floppy modes, ``z``, the method and relative residual of the solve
(:func:`rigidity.solve_unilateral`, default method, KKT-exact; warm-started from the
previous point).  The rigid limit (:func:`rigidity.rigid_limit`) comes first, since it
defines ``<f_L>``.

Usage::

    python examples/isostatic_transition_sizes.py --n 300 3000 10000 --samples 8 4 2
    python examples/isostatic_transition_sizes.py --n 300 --margin 0.4 --samples 8
    python examples/isostatic_transition_sizes.py --report        # tables, fits, figure

A pile whose rigid limit is infeasible (some grain cannot be held by pushes of its
candidate contacts, at any stiffness) is stored as such and counted in the report
(``n_infeasible``), not swept.  The candidate margin defaults to 0.3 (that of
``benchmarks/bench_contacts.py``): at 0.2 the 10^4-disk pile of seed 0 is already
infeasible, because the gapping widens the gaps as ``n`` grows.

Samples go to ``OUT/isostatic_transition_sizes/n<n>_m<margin>_s<seed>.json`` after every
point (with the last active set until the sample is complete, so an interrupted sweep
continues from its warm start);
``--report`` reads them (no solving) and writes ``OUT/isostatic_transition_sizes.json``
and ``.png``.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import platform
import subprocess
import sys
import time

import numpy as np

from rigidity import rigid_limit, solve_unilateral
from rigidity.exceptions import FloppyNetworkError

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _figure_helpers import pyplot  # noqa: E402
from isostatic_transition import layered_pile  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_I = [1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1e3, 1e4]


def _point(st, net, pin, lam, scales):
    act = np.asarray(st.active)
    deg = np.bincount(net.bonds[act].reshape(-1), minlength=net.n_sites)
    n_free = int((~pin).sum())
    f = np.asarray(st.forces)[act]
    rec = {"scale": "inf" if math.isinf(lam) else lam,
           "n_active": int(act.sum()), "z": float(deg[~pin].mean()),
           "n_redundant": int(st.n_redundant), "redundant_per_particle": st.n_redundant / n_free,
           "n_floppy": int(st.decomposition.n_floppy),
           "mean_overlap": float(f.mean() / lam) if math.isfinite(lam) and f.size else 0.0,
           "method": st.method, "relative_residual": float(st.relative_residual)}
    for name, e in (("I_act", scales["eps_act"]), ("I_cand", scales["eps_cand"])):
        rec[name] = "inf" if math.isinf(lam) else lam * e / scales["f_L"]
    return rec


def sweep_sample(n, seed, I_values, *, polydispersity=0.05, jitter=0.02, margin=0.3,
                 path=None, key=None, log=print):
    """One pile: the rigid limit, then ``solve_unilateral`` at ``lambda = I_act <f_L> /
    <|eps|>_act`` for each ``I_act`` of ``I_values`` (increasing), warm-started.  With
    ``path`` the sample is written after every point and a partial file with the same
    ``key`` is continued.  Returns the stored document (a dict)."""
    Is = [float(x) for x in I_values]
    if any(not (x > 0 and math.isfinite(x)) for x in Is) or any(
            b <= a for a, b in zip(Is, Is[1:])):
        raise ValueError(f"I values must be finite, > 0 and increasing; got {I_values!r}")
    doc = None
    if path and os.path.exists(path):
        with open(path) as fh:
            doc = json.load(fh)
        if doc.get("key") != key:
            raise SystemExit(f"{path} holds another run {doc.get('key')}; delete it")
    t0 = time.perf_counter()
    net, eps, F, rad, width = layered_pile(n, seed, polydispersity, jitter, margin)
    pin = np.asarray(net.is_pinned)

    def save():
        if path:
            tmp = path + ".tmp"
            with open(tmp, "w") as fh:
                json.dump(doc, fh)
            os.replace(tmp, path)
    if doc is None:
        t = time.perf_counter()
        try:
            rl = rigid_limit(net, eps, F)
        except FloppyNetworkError as exc:
            # no push-only forces hold every grain (at any stiffness): not a packing
            doc = {"key": key, "complete": True, "infeasible": str(exc),
                   "n_free": int((~pin).sum()), "n_candidates": int(net.n_bonds)}
            save()
            log(f"n={n} seed={seed}: infeasible, stored as such ({exc})")
            return doc
        act = np.asarray(rl.active)
        scales = {"f_L": float(np.asarray(rl.forces)[act].mean()),
                  "eps_act": float(np.abs(eps[act]).mean()),
                  "eps_cand": float(np.abs(eps).mean())}
        rec = _point(rl, net, pin, math.inf, scales)
        rec["seconds"] = round(time.perf_counter() - t, 3)
        doc = {"key": key, "complete": False, "n_free": int((~pin).sum()),
               "n_candidates": int(net.n_bonds), "width": width, "scales": scales,
               "build_seconds": round(t - t0, 3), "rigid_limit": rec, "sweep": [],
               "last_active": None}
        save()
        log(f"n={n} seed={seed}: {doc['n_free']} free disks, {net.n_bonds} candidates; rigid "
            f"limit {rec['n_active']} active, n_redundant {rec['n_redundant']} "
            f"[{rec['seconds']:.1f} s]")
    scales = doc["scales"]
    prev = None
    if doc["last_active"] is not None:
        prev = np.zeros(net.n_bonds, bool)
        prev[doc["last_active"]] = True
    for I in Is[len(doc["sweep"]):]:
        t = time.perf_counter()
        lam = I * scales["f_L"] / scales["eps_act"]
        st = solve_unilateral(net, 1.0, eps, F, lam, maxiter=50 + 20 * net.n_bonds,
                              initial=prev)
        prev = np.asarray(st.active).copy()
        rec = _point(st, net, pin, lam, scales)
        rec["seconds"] = round(time.perf_counter() - t, 3)
        doc["sweep"].append(rec)
        doc["complete"] = len(doc["sweep"]) == len(Is)
        # the warm start of the next point; a complete sample is never resumed
        doc["last_active"] = None if doc["complete"] else np.flatnonzero(prev).tolist()
        save()
        log(f"  I_act={I:9.3g}: red/N {rec['redundant_per_particle']:.4f}  z {rec['z']:.3f}  "
            f"{rec['method']}  res {rec['relative_residual']:.1e}  [{rec['seconds']:.1f} s]")
    return doc


def run(a):
    d = os.path.join(a.out, "isostatic_transition_sizes")
    os.makedirs(d, exist_ok=True)
    ns = a.samples + [a.samples[-1]] * (len(a.n) - len(a.samples))
    for n, k in zip(a.n, ns):
        for seed in range(a.seed, a.seed + k):
            path = os.path.join(d, f"n{n}_m{a.margin:g}_s{seed}.json")
            key = {"n": n, "seed": seed, "polydispersity": a.polydispersity,
                   "jitter": a.jitter, "margin": a.margin, "I_act": list(a.I)}
            if os.path.exists(path):
                with open(path) as fh:
                    if json.load(fh).get("complete"):
                        print(f"{os.path.basename(path)}: done, skipped", flush=True)
                        continue
            sweep_sample(n, seed, a.I, polydispersity=a.polydispersity, jitter=a.jitter,
                         margin=a.margin, path=path, key=key,
                         log=lambda m: print(m, flush=True))


# ---------------------------------------------------------------- report
def load(out):
    """``{(n, margin, polydispersity, I grid): [complete sample documents]}``."""
    runs = {}
    for p in sorted(glob.glob(os.path.join(out, "isostatic_transition_sizes", "*.json"))):
        with open(p) as fh:
            doc = json.load(fh)
        if doc.get("complete"):
            k = doc["key"]
            runs.setdefault((k["n"], k["margin"], k["polydispersity"], tuple(k["I_act"])),
                            []).append(doc)
    return runs


def feasible(docs):
    """The samples that are packings (their rigid limit exists)."""
    return [doc for doc in docs if "infeasible" not in doc]


def summary(runs):
    """Per run and grid point: mean +- s.e. over samples of redundant contacts per free
    disk, the fraction of samples with none, and the means of ``I_cand / I_act``, of the
    mean overlap and of ``z``; per run the rigid limit's counts."""
    rows = []
    for (n, m, d, Ikey), all_docs in sorted(runs.items()):
        docs = feasible(all_docs)
        if not docs:
            rows.append({"n": n, "margin": m, "polydispersity": d, "I_act": None,
                         "n_samples": 0, "n_infeasible": len(all_docs)})
            continue
        R = np.array([[p["redundant_per_particle"] for p in doc["sweep"]] for doc in docs])
        k = R.shape[0]
        se = R.std(axis=0, ddof=1) / math.sqrt(k) if k > 1 else np.full(R.shape[1], np.nan)
        for j, I in enumerate(Ikey):
            pts = [doc["sweep"][j] for doc in docs]
            rows.append({"n": n, "margin": m, "polydispersity": d, "I_act": I,
                         "n_samples": k, "n_infeasible": len(all_docs) - k,
                         "n_free_mean": float(np.mean([doc["n_free"] for doc in docs])),
                         "n_candidates_mean": float(np.mean([doc["n_candidates"] for doc in docs])),
                         "redundant_per_particle": float(R[:, j].mean()),
                         "stderr": None if k < 2 else float(se[j]),
                         "fraction_no_redundant": float(np.mean(R[:, j] == 0)),
                         "I_cand_mean": float(np.mean([p["I_cand"] for p in pts])),
                         "mean_overlap": float(np.mean([p["mean_overlap"] for p in pts])),
                         "z": float(np.mean([p["z"] for p in pts])),
                         "n_floppy_per_particle": float(np.mean(
                             [p["n_floppy"] / doc["n_free"] for p, doc in zip(pts, docs)])),
                         "max_relative_residual": max(p["relative_residual"] for p in pts),
                         "methods": sorted({p["method"] for p in pts}),
                         "seconds_mean": float(np.mean([p["seconds"] for p in pts]))})
        rows.append({"n": n, "margin": m, "polydispersity": d, "I_act": "inf", "n_samples": k,
                     "redundant_per_particle": float(np.mean(
                         [doc["rigid_limit"]["redundant_per_particle"] for doc in docs])),
                     "z": float(np.mean([doc["rigid_limit"]["z"] for doc in docs])),
                     "seconds_mean": float(np.mean(
                         [doc["rigid_limit"]["seconds"] for doc in docs]))})
    return rows


def _loglog_slope(I, R):
    """``-d ln <R> / d ln I`` over the points where the mean over rows of ``R`` is > 0
    (``None`` if fewer than two)."""
    mean = R.mean(axis=0)
    ok = mean > 0
    if ok.sum() < 2:
        return None
    return -float(np.polyfit(np.log(I[ok]), np.log(mean[ok]), 1)[0])


def tail_fits(runs, lo=3.0, hi=1e4, n_boot=1000, seed=0):
    """Per run: ``alpha`` of ``<red/N> ~ I_act^-alpha`` (least squares in log-log over the
    grid points in ``[lo, hi]`` whose mean over samples is > 0), with the standard
    deviation over ``n_boot`` bootstrap resamplings of the samples as its error (a
    resampling whose mean is 0 at a point drops that point)."""
    rng = np.random.default_rng(seed)
    out = []
    for (n, m, d, Ikey), all_docs in sorted(runs.items()):
        docs = feasible(all_docs)
        I = np.array(Ikey, dtype=float)
        sel = (I >= lo) & (I <= hi)
        if len(docs) < 1 or sel.sum() < 2:
            continue
        R = np.array([[p["redundant_per_particle"] for p in doc["sweep"]] for doc in docs])[:, sel]
        alpha = _loglog_slope(I[sel], R)
        if alpha is None:
            continue
        reps = [_loglog_slope(I[sel], R[rng.integers(0, R.shape[0], R.shape[0])])
                for _ in range(n_boot)]
        reps = [x for x in reps if x is not None]
        out.append({"n": n, "margin": m, "polydispersity": d, "n_samples": len(docs),
                    "I_fit": I[sel].tolist(), "alpha": alpha,
                    "alpha_err": float(np.std(reps, ddof=1)) if len(docs) > 1 else None})
    return out


def report(a):
    runs = load(a.out)
    if not runs:
        raise SystemExit("no complete samples under "
                         + os.path.join(a.out, "isostatic_transition_sizes"))
    rows = summary(runs)
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE,
                                capture_output=True, text=True).stdout.strip()
    except OSError:  # pragma: no cover
        commit = None
    res = {"description": "isostatic transition of layered disk piles at several sizes "
                          "(examples/isostatic_transition_sizes.py)",
           "definition": "I_act = lambda k <|eps|>_act / <f_L> (eps over the rigid limit's "
                         "active contacts, f_L their rigid-limit forces; k = 1); I_cand the "
                         "same with <|eps|> over all candidates; mean_overlap = <f>/(lambda k) "
                         "over active contacts (D = 1); redundant_per_particle = n_redundant "
                         "/ n_free (pebble game, walls and floor pinned)",
           "command": "python examples/isostatic_transition_sizes.py " + " ".join(sys.argv[1:]),
           "commit": commit, "machine": platform.machine(), "cpus": os.cpu_count(),
           "load_average": list(os.getloadavg()),
           "scales": {f"n{n}_m{m:g}_d{d:g}": [doc["scales"] for doc in feasible(docs)]
                      for (n, m, d, _), docs in sorted(runs.items())},
           "rows": rows, "tail_fits": tail_fits(runs)}
    with open(os.path.join(a.out, "isostatic_transition_sizes.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    print(f"{'n':>7} {'margin':>6} {'I_act':>8} {'red/N':>16} {'none':>5} {'I_cand':>9} "
          f"{'<delta>/D':>9} {'z':>6} {'s':>6}")
    for r in rows:
        if not r["n_samples"]:
            print(f"{r['n']:7d} {r['margin']:6g}  all {r['n_infeasible']} samples infeasible")
            continue
        err = f" ± {r['stderr']:.4f}" if r.get("stderr") is not None else ""
        print(f"{r['n']:7d} {r['margin']:6g} {str(r['I_act']):>8} "
              f"{r['redundant_per_particle']:.4f}{err:>9} "
              f"{r.get('fraction_no_redundant', float('nan')):5.2f} "
              f"{r.get('I_cand_mean', float('nan')):9.3g} "
              f"{r.get('mean_overlap', float('nan')):9.2e} {r['z']:6.3f} "
              f"{r['seconds_mean']:6.1f}")
    for r in res["tail_fits"]:
        err = "" if r["alpha_err"] is None else f" ± {r['alpha_err']:.2f}"
        print(f"n={r['n']} margin={r['margin']:g} ({r['n_samples']} samples): red/N ~ "
              f"I_act^-alpha, alpha = {r['alpha']:.2f}{err} on {r['I_fit'][0]:g} ≤ I_act ≤ "
              f"{r['I_fit'][-1]:g}")
    if not a.no_plot:
        plot(runs, os.path.join(a.out, "isostatic_transition_sizes.png"))
    return res


def plot(runs, path):
    plt = pyplot()
    if plt is None:  # pragma: no cover
        return
    fig, ax = plt.subplots(1, 4, figsize=(19, 4.4))
    for c, ((_n, m, _d, Ikey), docs) in enumerate(sorted(runs.items())):
        docs = feasible(docs)
        if not docs:
            continue
        R = np.array([[p["redundant_per_particle"] for p in doc["sweep"]] for doc in docs])
        k = R.shape[0]
        se = R.std(axis=0, ddof=1) / math.sqrt(k) if k > 1 else None
        nf = int(round(np.mean([doc["n_free"] for doc in docs])))
        lab = f"{nf} disks, margin {m:g} ({k})"
        Ic = np.mean([[p["I_cand"] for p in doc["sweep"]] for doc in docs], axis=0)
        ov = np.mean([[p["mean_overlap"] for p in doc["sweep"]] for doc in docs], axis=0)
        for x, axi in ((np.array(Ikey), ax[0]), (np.array(Ikey), ax[1]), (Ic, ax[2]), (ov, ax[3])):
            axi.errorbar(x, R.mean(axis=0), se, fmt="o-", ms=3, color=f"C{c}", label=lab)
    ax[1].set_yscale("log")
    ax[1].set_title("the tail (log scale; zero means not drawn)", fontsize=9)
    for axi, lab in zip(ax, (r"$I_{act} = \lambda k\langle|\epsilon|\rangle_{act}/\langle f_L"
                             r"\rangle$", r"$I_{act}$",
                             r"$I_{cand}$ ($\langle|\epsilon|\rangle$ over candidates)",
                             r"mean overlap $\langle\delta\rangle/D$")):
        axi.set_xscale("log")
        axi.set_xlabel(lab)
        axi.set_ylabel("redundant contacts per free disk")
        axi.legend(fontsize=6)
    ax[3].invert_xaxis()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[300, 3000])
    ap.add_argument("--samples", type=int, nargs="+", default=[4],
                    help="samples per n (one number, or one per n)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the first sample")
    ap.add_argument("--polydispersity", type=float, default=0.05)
    ap.add_argument("--jitter", type=float, default=0.02)
    ap.add_argument("--margin", type=float, default=0.3)
    ap.add_argument("--I", type=float, nargs="+", default=DEFAULT_I, help="I_act grid")
    ap.add_argument("--report", action="store_true", help="only tables and figure")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--out", default=os.path.join(HERE, "figures"))
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    if a.quick:
        a.n, a.samples, a.I = [30, 60], [2], [0.01, 1.0, 100.0]
    if not a.report:
        run(a)
    return report(a)


if __name__ == "__main__":
    main()
