"""Rigidity percolation on the bond-diluted triangular lattice.

Bonds of an L x L triangular lattice are added one at a time in a random
order (the incremental pebble game of Jacobs & Thorpe 1995).  The script
measures

1. **Floppy modes per site** f(p) = F / N on the *periodic* lattice, averaged
   over samples, and compares it with reference values (periodic L = 512);
2. **The spanning threshold** on the *open* lattice: for each random bond
   order, the smallest number of bonds n_b at which some rigid cluster holds a
   site of the bottom row and a site of the top row, exactly, from one
   :func:`rigidity.percolation_sweep` per sample with a checkpoint at every
   bond count near the threshold (spanning is monotone in the number of
   bonds, since rigid clusters only grow and merge as bonds are added; a
   second sweep is made only if the threshold falls outside that window).
   The same sweep gives, per size, the floppy modes F/N, the density of
   overconstrained bonds n_over/M and the largest rigid cluster against p on
   the open lattice.  A finite-size fit
   ``p_span(L) = p_c + a L^(-1/nu)`` with nu fixed (1.21, and 1.17 to show the
   systematic) gives p_c, with errors by bootstrap over samples;
3. **The spanning-cluster fraction** P_inf(p) (sites of the largest spanning
   rigid cluster / N) on the open lattice of the largest size, from one
   incremental game per sample with a decomposition at every grid point;
4. **The wrapping threshold** on the *periodic* lattice counted on the fixed
   torus: for each random bond order, the smallest number of bonds n_w at
   which some rigid cluster wraps around the box along x (y; either; both),
   exactly, from one :func:`rigidity.percolation_sweep` with
   ``wrapping=True`` per sample (a bisection over its checkpoints with
   :func:`rigidity.decompose` ``torus=True`` of prefixes; wrapping is
   monotone in the bonds), and the same finite-size fits;
5. plots (PNG) and a JSON file with all numbers, in ``--out``.

``--parts`` picks which of 1-4 run (default all).

Run it from the repository root::

    python examples/rigidity_percolation.py              # full run, ~5 min
    python examples/rigidity_percolation.py --quick      # a few seconds
    python examples/rigidity_percolation.py --sizes 64 128 --samples 40 20 \\
        --seed 7 --out /tmp/rp --no-plot

Conventions
-----------
* Site (i, j) has index ``j * L + i``; row j is the y index, row 0 is the
  bottom and row L - 1 the top (:func:`rigidity.triangular_lattice_bonds`).
* **p counts bonds in the random order**: "at p" means the first
  ``round(p * M)`` bonds of the order are present, M being the number of bonds
  of the full lattice (3 L^2 periodic, 3 L^2 - 4 L + 1 open).  This is
  dilution at a fixed number of bonds; the reference f(p) used independent
  dilution (each bond present with probability p), which agrees with it to
  O(1 / sqrt(N)).  For the spanning threshold p_span = n_b / M with M the bond
  count of the full *open* lattice.
* F is the number of degrees of freedom left, ``PebbleGame.dof``, which
  *includes* the 3 trivial motions of the plane (as the reference does);
  N = L^2.  With the first n bonds of the order present,
  ``F(n) = 2 N - (number of independent bonds among the first n)``, so one
  ``add_bonds`` call gives F after every single bond; f(p) and the density
  of overconstrained bonds on the periodic lattice come from one
  :func:`rigidity.percolation_sweep` per sample.
* A periodic bond is an ordinary edge of the graph (see
  :func:`rigidity.decompose`); only f(p) uses the periodic lattice.
* Random bond orders come from ``numpy.random.default_rng([seed, part, L,
  sample])``: each sample is reproducible on its own, whatever the sizes and
  sample counts asked for.

References: D. J. Jacobs and M. F. Thorpe, Phys. Rev. Lett. 75, 4051 (1995)
and Phys. Rev. E 53, 3682 (1996), p_c = 0.6602 +- 0.0003; N. Javerzat and
D. Notarmuzi (2025), p_c = 0.6602741(4).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

import rigidity

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _sample_store import SampleStore  # noqa: E402

#: reference f(p) = F/N (periodic L = 512, 3 samples, F includes 3 trivial modes)
REFERENCE_F = {
    0.50: 0.50031,
    0.60: 0.20369,
    0.64: 0.09214,
    0.66: 0.0476,
    0.68: 0.02636,
    0.70: 0.01673,
    0.80: 0.00180,
}
REFERENCE_L, REFERENCE_SAMPLES = 512, 3
PC_JACOBS_THORPE = (0.6602, 0.0003)
PC_JAVERZAT_NOTARMUZI = (0.6602741, 0.0000004)
NU_VALUES = (1.21, 1.17)

# tags for the random streams (second entry of the seed sequence)
_PART_F, _PART_SPAN, _PART_PINF, _PART_WRAP = 1, 2, 3, 4
PARTS = ("floppy", "span", "pinf", "wrap")


def _log(msg):
    print(msg, flush=True)


def random_order(L, periodic, seed, part, sample):
    """All bonds of the L x L lattice in a random order (reproducible per sample).

    int32, shuffled in place: the order is ``bonds[rng.permutation(M)]`` (the
    same draws), without the int64 index array and the copy (at L = 4096 the
    bonds are 400 MB as int32).
    """
    bonds = rigidity.triangular_lattice_bonds(L, periodic=periodic, dtype=np.int32)
    np.random.default_rng([seed, part, L, sample]).shuffle(bonds)
    return bonds


# ---------------------------------------------------------------------------
# 1. floppy modes per site
# ---------------------------------------------------------------------------
def floppy_curve(L, seed, sample, p_grid):
    """(F/N, n_over/M) at each p of ``p_grid`` for one random order, periodic lattice.

    One :func:`rigidity.percolation_sweep` with a checkpoint per grid point.
    """
    order = random_order(L, True, seed, _PART_F, sample)
    n_sites, m = L * L, order.shape[0]
    n_bonds = np.rint(np.asarray(p_grid) * m).astype(np.int64)
    at = np.unique(n_bonds)
    sw = rigidity.percolation_sweep((n_sites, order), at)
    k = np.searchsorted(at, n_bonds)
    return sw.dof[k] / n_sites, sw.n_overconstrained[k] / m


# ---------------------------------------------------------------------------
# 2. spanning rigid cluster
# ---------------------------------------------------------------------------
def spanning_clusters(d, L):
    """Labels of the rigid clusters of ``d`` holding a bottom- and a top-row site."""
    ptr = d.cluster_ptr
    row = d.cluster_sites // L
    label = np.repeat(np.arange(d.n_clusters, dtype=np.int64), np.diff(ptr))
    bottom = np.zeros(d.n_clusters, dtype=bool)
    top = np.zeros(d.n_clusters, dtype=bool)
    bottom[label[row == 0]] = True
    top[label[row == L - 1]] = True
    return np.flatnonzero(bottom & top)


def spans(order, n, L):
    """Whether the first n bonds of ``order`` have a top-bottom spanning rigid cluster.

    One decomposition of the prefix (a cross-check of the sweep; the script
    itself uses :func:`sweep_sample`).
    """
    game = rigidity.PebbleGame(L * L)
    game.add_bonds(order[:n])
    return spanning_clusters(game.decompose(), L).size > 0


def search_bracket(L, nu=1.21):
    """A cheap window of p expected to hold p_span at size L (from the scaling).

    Only sets which bond counts the first sweep records one by one; the
    answer of :func:`first_spanning` never depends on it.
    """
    x = float(L) ** (-1.0 / nu)
    centre, half = 0.66 + 0.4 * x, max(1.2 * x, 0.01)
    return centre - half, centre + half


def _rows(L):
    cols = np.arange(L, dtype=np.int64)
    return cols, (L - 1) * L + cols  # bottom row 0, top row L - 1


def first_spanning(order, L, p_lo=None, p_hi=None, grid=()):
    """Smallest n such that the first n bonds of ``order`` span; (n, sweeps, sweep).

    One :func:`rigidity.percolation_sweep` of the open lattice with
    checkpoints at every bond count in the window ``[p_lo, p_hi]`` (fractions
    of the bonds; default: all of them), at the bond counts ``grid`` and at
    every 1/1000 of the bonds.  Spanning is monotone in the number of bonds
    (rigid clusters only grow and merge), so the first spanning checkpoint
    ``at[c]`` is the answer when ``at[c] - 1`` is a checkpoint too; otherwise
    (the threshold fell outside the window) a second sweep records every bond
    count in ``(at[c-1], at[c]]``.  The window thus changes the cost, never
    the answer.  ``sweep`` is the first sweep's :class:`rigidity.SweepResult`
    (its checkpoints include ``grid``).
    """
    m = order.shape[0]
    if p_lo is None or p_hi is None:
        p_lo, p_hi = 0.0, 1.0
    lo = min(m, max(0, int(np.floor(p_lo * m))))
    hi = min(m, max(lo, int(np.ceil(p_hi * m))))
    at = np.unique(np.concatenate([
        np.arange(lo, hi + 1, dtype=np.int64),
        np.rint(np.linspace(0, m, 1001)).astype(np.int64),
        np.asarray(grid, dtype=np.int64),
    ]))
    bottom, top = _rows(L)
    sweep = rigidity.percolation_sweep((L * L, order), at, spanning=(bottom, top))
    c = int(np.argmax(sweep.spanning))
    if not sweep.spanning[c]:  # pragma: no cover - the full open lattice is rigid
        raise RuntimeError("the full lattice does not span (a bug)")
    if c > 0 and at[c - 1] == at[c] - 1:
        return int(at[c]), 1, sweep
    # n = 0 never spans for L >= 2, so c > 0 here
    fine = np.arange(at[c - 1], at[c] + 1, dtype=np.int64)
    second = rigidity.percolation_sweep((L * L, order), fine, spanning=(bottom, top))
    return int(fine[int(np.argmax(second.spanning))]), 2, sweep


def sweep_sample(L, seed, sample, p_grid):
    """One random order of the open L x L lattice, one pass (rarely two).

    Returns ``(p_span, sweeps, f, over, largest)``: p_span = n_b / M exactly
    (:func:`first_spanning`), and at each p of ``p_grid`` the floppy modes per
    site F/N, the overconstrained bonds per lattice bond n_over / M and the
    largest rigid cluster's sites / N, all from the same sweep.
    """
    order = random_order(L, False, seed, _PART_SPAN, sample)
    m, n_sites = order.shape[0], L * L
    n_grid = np.rint(np.asarray(p_grid) * m).astype(np.int64)
    n_b, sweeps, sw = first_spanning(order, L, *search_bracket(L), grid=n_grid)
    k = np.searchsorted(sw.at, n_grid)
    return (n_b / m, sweeps, sw.dof[k] / n_sites, sw.n_overconstrained[k] / m,
            sw.largest_cluster_sites[k] / n_sites)


def p_span_samples(L, n_samples, seed, p_grid=(0.5,), store=None, cpu=None):
    """:func:`sweep_sample` for ``n_samples`` orders; (p_span, sweeps, f, over, largest).

    With ``store`` (a directory), finished samples are read from and appended
    to its JSON-lines file (:class:`_sample_store.SampleStore`): a stopped run
    resumes where it stopped, and a larger ``n_samples`` adds samples.  With
    ``cpu`` (a list), the CPU seconds of every sample (as stored, for a stored
    one) are appended to it.
    """
    st = None
    if store is not None:
        st = SampleStore(store, "span", seed, L, {"p_grid": [float(q) for q in p_grid]})
    rows = []
    for s in range(n_samples):
        rec = None if st is None else st.get(s)
        if rec is None:
            t0 = time.process_time()
            ps, sw, f, over, big = sweep_sample(L, seed, s, p_grid)
            rec = {"p_span": float(ps), "sweeps": int(sw), "f": f.tolist(),
                   "over": over.tolist(), "largest": big.tolist(),
                   "cpu_s": time.process_time() - t0}
            if st is not None:
                st.add(s, rec)
        rows.append((rec["p_span"], rec["sweeps"], np.array(rec["f"]), np.array(rec["over"]),
                     np.array(rec["largest"])))
        if cpu is not None:
            cpu.append(float(rec["cpu_s"]))
    ps = np.array([r[0] for r in rows])
    sweeps = int(sum(r[1] for r in rows))
    return (ps, sweeps, *(np.array([r[i] for r in rows]) for i in (2, 3, 4)))


# ---------------------------------------------------------------------------
# finite-size fit
# ---------------------------------------------------------------------------
def fit_pc(sizes, means, sems, nu, correction=False):
    """Weighted least squares of ``mean = p_c + a L^(-1/nu)`` (``+ b / L``
    with ``correction``); (p_c, a, chi2)."""
    L = np.asarray(sizes, dtype=float)
    cols = [np.ones_like(L), L ** (-1.0 / nu)] + ([1.0 / L] if correction else [])
    w = 1.0 / np.asarray(sems, dtype=float)
    A = np.stack(cols, axis=1) * w[:, None]
    b = np.asarray(means, dtype=float) * w
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    chi2 = float(np.sum((A @ coef - b) ** 2))
    return float(coef[0]), float(coef[1]), chi2


def bootstrap_fit(sizes, samples, nu, n_boot, rng, correction=False):
    """Fit on the data, errors from resampling the samples of every size."""
    means = np.array([s.mean() for s in samples])
    sems = np.array([s.std(ddof=1) / np.sqrt(s.size) for s in samples])
    sems = np.where(sems > 0, sems, 1e-6)
    pc, a, chi2 = fit_pc(sizes, means, sems, nu, correction)
    boot = np.empty((n_boot, 2))
    for k in range(n_boot):
        bm = [s[rng.integers(0, s.size, s.size)].mean() for s in samples]
        boot[k, :2] = fit_pc(sizes, bm, sems, nu, correction)[:2]
    return {
        "nu": nu,
        "correction": "b / L" if correction else None,
        "p_c": pc,
        "p_c_err": float(boot[:, 0].std(ddof=1)),
        "a": a,
        "a_err": float(boot[:, 1].std(ddof=1)),
        "chi2": chi2,
        "dof": len(sizes) - (3 if correction else 2),
        "n_boot": n_boot,
    }


def _power_law(sizes, values, at):
    """``values`` ~ c L^z fitted in logs (least squares), evaluated at ``at``."""
    z, lc = np.polyfit(np.log(sizes), np.log(values), 1)
    return np.exp(lc + z * np.log(np.asarray(at, dtype=float))), float(z)


def cpu_budget(sizes, stds, cpus, nu, target, correction=False):
    """CPU seconds for the fit's statistical error on p_c to reach ``target``.

    The weighted least-squares fit of :func:`fit_pc` on the means of
    ``N_L`` samples per size has ``Var(p_c) = [(A^T W A)^-1]_00`` with
    ``W = diag(N_L / std_L^2)``; for a total CPU time C spent as
    ``N_L = C x_L / cpu_L`` this is ``V(x) / C``.  Returns a dict with the
    CPU time ``V(x) / target^2`` for the allocation ``x`` over ``sizes`` that
    minimises V (projected-gradient search on the simplex), that allocation,
    and ``std_L``, ``cpu_L`` as used: both are power laws in L fitted to the
    given values (so sizes with few samples do not set the budget alone).
    Statistical error only: it says nothing of the fit form's systematic.
    """
    L = np.asarray(sizes, dtype=float)
    sd, z_sd = _power_law(L, stds, L)
    t, z_t = _power_law(L, cpus, L)
    cols = [np.ones_like(L), L ** (-1.0 / nu)] + ([1.0 / L] if correction else [])
    A = np.stack(cols, axis=1)

    def var1(x):  # Var(p_c) at C = 1 CPU second, allocation x
        w = x / t / sd**2
        return float(np.linalg.inv(A.T @ (A * w[:, None]))[0, 0])

    x = np.full(L.size, 1.0 / L.size)
    v = var1(x)
    step = 0.5
    for _ in range(4000):
        g = np.array([(var1(np.where(np.arange(L.size) == k, x + 1e-7, x)) - v) / 1e-7
                      for k in range(L.size)])
        y = np.clip(x * np.exp(-step * g / max(abs(g).max(), 1e-300)), 1e-9, None)
        y /= y.sum()
        vy = var1(y)
        if vy < v:
            x, v = y, vy
        else:
            step *= 0.5
            if step < 1e-6:
                break
    need = v / target**2
    return {"target": target, "nu": nu, "correction": "b / L" if correction else None,
            "cpu_s": need, "allocation": x.tolist(),
            "samples": (need * x / t).tolist(), "std_model": sd.tolist(),
            "cpu_model_s": t.tolist(), "std_exponent": z_sd, "cpu_exponent": z_t}


# ---------------------------------------------------------------------------
# 4. wrapping rigid cluster on the fixed torus
# ---------------------------------------------------------------------------
def _first_flag(at, flags):
    """Index of the first True (flags are monotone), or None."""
    c = int(np.argmax(flags))
    return c if flags[c] else None


def first_wrapping(L, seed, sample):
    """Smallest bond counts at which the first n bonds of a random order of
    the periodic L x L lattice hold a rigid cluster wrapping along x, along y
    (on the fixed torus); ``(n_x, n_y, torus_counts, sweeps)``.

    One :func:`rigidity.percolation_sweep` with ``wrapping=True`` and
    checkpoints at every bond count in a window around 0.66 (from the
    scaling) and every 1/100 of the bonds; wrapping is monotone, so the first
    wrapping checkpoint is exact when the count before it is a checkpoint
    too; otherwise a second sweep records every count in between (the
    window changes the cost, never the answer).
    """
    lat = rigidity.triangular_lattice(L, 1.0, periodic=True)
    order = random_order(L, True, seed, _PART_WRAP, sample)
    net = rigidity.Network(lat.positions, order, box=tuple(lat.box))
    m = order.shape[0]
    half = max(1.2 * float(L) ** (-1.0 / 1.21), 0.01)
    lo, hi = int(np.floor((0.66 - half) * m)), int(np.ceil((0.66 + half) * m))
    at = np.unique(np.concatenate([np.arange(lo, hi + 1, dtype=np.int64),
                                   np.rint(np.linspace(0, m, 101)).astype(np.int64)]))
    sw = rigidity.percolation_sweep(net, at, wrapping=True)
    counts, sweeps, out = sw.n_torus_counts, 1, []
    for flags in (sw.wraps_x, sw.wraps_y):
        c = _first_flag(at, flags)
        if c is None:  # pragma: no cover - the full periodic lattice wraps
            raise RuntimeError("the full periodic lattice does not wrap (a bug)")
        if c > 0 and at[c - 1] == at[c] - 1:
            out.append(int(at[c]))
            continue
        fine = np.arange(at[c - 1], at[c] + 1, dtype=np.int64)
        second = rigidity.percolation_sweep(net, fine, wrapping=True)
        counts += second.n_torus_counts
        sweeps += 1
        flags2 = second.wraps_x if len(out) == 0 else second.wraps_y
        out.append(int(fine[_first_flag(fine, flags2)]))
    return out[0], out[1], counts, sweeps


def p_wrap_samples(L, n_samples, seed):
    """:func:`first_wrapping` for ``n_samples`` orders: dict of arrays
    ``x``, ``y``, ``either``, ``both`` (thresholds n / M, M = 3 L^2), and the
    numbers of torus counts and sweeps."""
    rows = [first_wrapping(L, seed, s) for s in range(n_samples)]
    m = 3 * L * L
    nx = np.array([r[0] for r in rows], dtype=float)
    ny = np.array([r[1] for r in rows], dtype=float)
    return ({"x": nx / m, "y": ny / m, "either": np.minimum(nx, ny) / m,
             "both": np.maximum(nx, ny) / m},
            int(sum(r[2] for r in rows)), int(sum(r[3] for r in rows)))


# ---------------------------------------------------------------------------
# 3. spanning-cluster fraction
# ---------------------------------------------------------------------------
def p_inf_curve(L, seed, sample, p_grid):
    """Largest spanning rigid cluster / N at each p of ``p_grid`` (one game)."""
    order = random_order(L, False, seed, _PART_PINF, sample)
    n_sites, m = L * L, order.shape[0]
    game = rigidity.PebbleGame(n_sites)
    out, done = [], 0
    for p in p_grid:
        n = int(round(p * m))
        game.add_bonds(order[done:n])  # one compiled call per chunk
        done = n
        d = game.decompose()  # the game goes on afterwards
        span = spanning_clusters(d, L)
        out.append(d.cluster_n_sites[span].max() / n_sites if span.size else 0.0)
    return np.array(out)


# ---------------------------------------------------------------------------
# plots
# ---------------------------------------------------------------------------
def _sidecar(png, data, res):
    """The numbers a figure plots, as JSON beside its PNG (same stem)."""
    with open(os.path.splitext(png)[0] + ".json", "w") as fh:
        json.dump({"figure": os.path.basename(png), "conventions": res.get("conventions"),
                   "data": data}, fh, indent=1)


def make_plots(res, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    if "floppy" in res:
        # (a) floppy modes per site
        fp = res["floppy"]
        p, f = np.array(fp["p_grid"]), np.array(fp["f_mean"])
        fig, ax = plt.subplots(figsize=(5.5, 4))
        pm = np.linspace(0, 2 / 3, 2)
        ax.plot(pm, 2 - 3 * pm, "k:", lw=1, label="Maxwell 2 - 3p")
        ax.plot(p, f, "-", color="C0", lw=1.5, label=f"pebble game, L = {fp['L']}")
        ref_p = np.array(sorted(REFERENCE_F))
        ref_f = np.array([REFERENCE_F[q] for q in ref_p])
        ax.plot(ref_p, ref_f, "o", mfc="none", color="C3", label="reference (L = 512)")
        ax.set_xlabel("p")
        ax.set_ylabel("F / N")
        ax.set_xlim(0.4, 1.0)
        ax.set_ylim(0, 0.85)
        ax.legend(frameon=False)
        ins = ax.inset_axes([0.55, 0.45, 0.4, 0.3])
        sel = (p >= 0.6) & (p <= 0.8)
        ins.semilogy(p[sel], f[sel], "-", color="C0", lw=1.2)
        ins.semilogy(ref_p[ref_p >= 0.6], ref_f[ref_p >= 0.6], "o", mfc="none", color="C3", ms=4)
        ins.axvline(PC_JAVERZAT_NOTARMUZI[0], color="gray", lw=0.7, ls="--")
        ins.tick_params(labelsize=7)
        fig.tight_layout()
        paths.append(os.path.join(out, "rigidity_percolation_floppy.png"))
        fig.savefig(paths[-1], dpi=100)
        _sidecar(paths[-1], res["floppy"], res)
        plt.close(fig)

    if "p_inf" in res:
        # (b) spanning-cluster fraction
        pi = res["p_inf"]
        fig, ax = plt.subplots(figsize=(5.5, 4))
        for c in pi["curves"]:
            ax.plot(pi["p_grid"], c, "-", color="C0", alpha=0.3, lw=0.8)
        ax.plot(pi["p_grid"], pi["mean"], "o-", color="C0", ms=3,
                label=f"open L = {pi['L']}, {len(pi['curves'])} samples")
        ax.axvline(PC_JAVERZAT_NOTARMUZI[0], color="gray", lw=0.8, ls="--", label="p_c = 0.66027")
        ax.set_xlabel("p")
        ax.set_ylabel("P_inf (largest spanning rigid cluster / N)")
        ax.legend(frameon=False, loc="upper left")
        fig.tight_layout()
        paths.append(os.path.join(out, "rigidity_percolation_pinf.png"))
        fig.savefig(paths[-1], dpi=100)
        _sidecar(paths[-1], res["p_inf"], res)
        plt.close(fig)

    if "p_span" in res:
        # (c) finite-size scaling of p_span
        sp = res["p_span"]
        sizes = np.array(sp["sizes"], dtype=float)
        means, sems = np.array(sp["mean"]), np.array(sp["sem"])
        fits = {f["nu"]: f for f in sp["fits"]}
        nu0 = NU_VALUES[0]
        x = sizes ** (-1.0 / nu0)
        fig, ax = plt.subplots(figsize=(5.5, 4))
        ax.errorbar(x, means, yerr=sems, fmt="o", color="C0", capsize=3,
                    label="p_span(L), open lattice")
        for L, xi, yi in zip(sp["sizes"], x, means):
            ax.annotate(f"L={L}", (xi, yi), textcoords="offset points", xytext=(6, -10), fontsize=7)
        xx = np.linspace(0, x.max() * 1.05, 100)
        for nu, style in zip(NU_VALUES, ("-", "--")):
            ft = fits[nu]
            # same x axis (L^(-1/1.21)) for both: L^(-1/nu) = x^(nu0/nu)
            ax.plot(xx, ft["p_c"] + ft["a"] * xx ** (nu0 / nu), style, color="C1", lw=1,
                    label=f"fit nu={nu}: p_c = {ft['p_c']:.4f} +- {ft['p_c_err']:.4f}")
        ax.axhline(PC_JAVERZAT_NOTARMUZI[0], color="gray", lw=0.8, ls=":", label="p_c = 0.6602741")
        ax.set_xlabel(f"L^(-1/{nu0})")
        ax.set_ylabel("p_span")
        ax.set_xlim(0, None)
        ax.legend(frameon=False, fontsize=8, loc="upper left")
        fig.tight_layout()
        paths.append(os.path.join(out, "rigidity_percolation_pspan.png"))
        fig.savefig(paths[-1], dpi=100)
        _sidecar(paths[-1], {k: v for k, v in res["p_span"].items() if k != "curves"}, res)
        plt.close(fig)

        # (d) the same sweeps: overconstrained bonds and floppy modes on the open lattice
        cv = sp["curves"]
        pg = np.array(cv["p_grid"])
        sel = (pg >= 0.5) & (pg <= 0.85)
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
        for i, row in enumerate(cv["per_size"]):
            lab = f"open L = {row['L']} ({row['n_samples']})"
            a1.plot(pg[sel], np.array(row["overconstrained_mean"])[sel], "-", color=f"C{i}", lw=1.2,
                    label=lab)
            a2.semilogy(pg[sel], np.array(row["f_mean"])[sel], "-", color=f"C{i}", lw=1.2,
                        label=lab)
        for ax in (a1, a2):
            ax.axvline(PC_JAVERZAT_NOTARMUZI[0], color="gray", lw=0.7, ls="--")
            ax.set_xlabel("p")
        a1.set_ylabel("overconstrained bonds / M")
        a2.set_ylabel("F / N")
        a1.legend(frameon=False, fontsize=8)
        fig.tight_layout()
        paths.append(os.path.join(out, "rigidity_percolation_sweep.png"))
        fig.savefig(paths[-1], dpi=100)
        _sidecar(paths[-1], res["p_span"]["curves"], res)
        plt.close(fig)
    if "p_wrap" in res:  # (e) wrapping thresholds on the fixed torus
        wp = res["p_wrap"]
        nu0 = NU_VALUES[0]
        sizes = np.array(wp["sizes"], dtype=float)
        x = sizes ** (-1.0 / nu0)
        fig, ax = plt.subplots(figsize=(5.5, 4))
        for k, col in (("either", "C0"), ("both", "C2")):
            means = np.array([r[k]["mean"] for r in wp["per_size"]])
            sems = np.array([r[k]["sem"] for r in wp["per_size"]])
            ax.errorbar(x, means, yerr=sems, fmt="o", color=col, capsize=3,
                        label=f"p_wrap ({k}), torus")
            ft = wp["fits"][k][0]
            xx = np.linspace(0, x.max() * 1.05, 100)
            ax.plot(xx, ft["p_c"] + ft["a"] * xx, "-", color=col, lw=1,
                    label=f"fit nu={ft['nu']}: p_c = {ft['p_c']:.4f} +- {ft['p_c_err']:.4f}")
        ax.axhline(PC_JAVERZAT_NOTARMUZI[0], color="gray", lw=0.8, ls=":",
                   label="p_c = 0.6602741")
        ax.set_xlabel(f"L^(-1/{nu0})")
        ax.set_ylabel("p_wrap")
        ax.set_xlim(0, None)
        ax.legend(frameon=False, fontsize=8)
        fig.tight_layout()
        paths.append(os.path.join(out, "rigidity_percolation_pwrap.png"))
        fig.savefig(paths[-1], dpi=100)
        _sidecar(paths[-1], res["p_wrap"], res)
        plt.close(fig)
    return paths


# ---------------------------------------------------------------------------
# driver
# ---------------------------------------------------------------------------
def parse_args(argv=None):
    ap = argparse.ArgumentParser(
        description="Rigidity percolation on the bond-diluted triangular lattice "
        "(floppy modes, spanning threshold, spanning-cluster fraction).",
    )
    ap.add_argument("--sizes", type=int, nargs="+", default=None,
                    help="open-lattice sizes L for p_span (default 64 128 256 512)")
    ap.add_argument("--samples", type=int, nargs="+", default=None,
                    help="samples per size for p_span: one number for all sizes or one "
                    "per size (default 400 160 60 24)")
    ap.add_argument("--f-size", type=int, default=None,
                    help="periodic L for f(p) (even; default 512)")
    ap.add_argument("--f-samples", type=int, default=None, help="samples for f(p) (default 3)")
    ap.add_argument("--pinf-size", type=int, default=None,
                    help="open L for P_inf(p) (default: the largest of --sizes)")
    ap.add_argument("--pinf-samples", type=int, default=None,
                    help="samples for P_inf(p) (default 2)")
    ap.add_argument("--wrap-sizes", type=int, nargs="+", default=None,
                    help="periodic sizes L for the wrapping threshold (even; default 32 64 128)")
    ap.add_argument("--wrap-samples", type=int, nargs="+", default=None,
                    help="samples per size for the wrapping threshold: one number or one per "
                    "size (default 100 60 30)")
    ap.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS),
                    help="which parts to run (default all)")
    ap.add_argument("--n-boot", type=int, default=2000, help="bootstrap resamples for the fit")
    ap.add_argument("--seed", type=int, default=2025, help="random seed (default 2025)")
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out", default=os.path.join(here, "output"),
                    help="output directory for the JSON and PNG files (default examples/output)")
    ap.add_argument("--no-plot", action="store_true", help="write the JSON only")
    ap.add_argument("--store", default=None,
                    help="directory of per-sample results (JSON lines) for the spanning part: "
                    "finished samples are kept there and reused, so a stopped run resumes")
    ap.add_argument("--quick", action="store_true",
                    help="small sizes and few samples (a few seconds; used by the tests)")
    args = ap.parse_args(argv)

    if args.quick:
        defaults = dict(sizes=[16, 24, 32], samples=[8], f_size=32, f_samples=4,
                        pinf_size=32, pinf_samples=2, wrap_sizes=[8, 12, 16], wrap_samples=[6])
    else:
        defaults = dict(sizes=[64, 128, 256, 512], samples=[400, 160, 60, 24], f_size=512,
                        f_samples=3, pinf_size=None, pinf_samples=2, wrap_sizes=[32, 64, 128],
                        wrap_samples=[100, 60, 30])
    for k, v in defaults.items():
        if getattr(args, k) is None:
            setattr(args, k, v)
    if args.pinf_size is None:
        args.pinf_size = max(args.sizes)
    if len(args.samples) == 1:
        args.samples = args.samples * len(args.sizes)
    if len(args.samples) != len(args.sizes):
        ap.error("--samples needs one number, or one per size")
    if len(args.wrap_samples) == 1:
        args.wrap_samples = args.wrap_samples * len(args.wrap_sizes)
    if len(args.wrap_samples) != len(args.wrap_sizes):
        ap.error("--wrap-samples needs one number, or one per size")
    if "wrap" in args.parts and (min(args.wrap_sizes) < 4 or any(L % 2 for L in args.wrap_sizes)
                                 or len(args.wrap_sizes) < 2 or min(args.wrap_samples) < 2):
        ap.error("--wrap-sizes: at least two, even and >= 4 (periodic lattice), with >= 2 "
                 "samples each")
    if min(args.sizes) < 2 or min(args.samples) < 2:
        ap.error("sizes and samples must be >= 2 (errors need two samples)")
    if len(args.sizes) < 2:
        ap.error("the finite-size fit needs at least two sizes")
    if args.f_size < 4 or args.f_size % 2:
        ap.error("--f-size must be even and >= 4 (periodic lattice)")
    return args


def run(args):
    t_start = time.perf_counter()
    os.makedirs(args.out, exist_ok=True)
    res = {
        "config": {k: getattr(args, k) for k in
                   ("sizes", "samples", "f_size", "f_samples", "pinf_size", "pinf_samples",
                    "wrap_sizes", "wrap_samples", "parts", "n_boot", "seed", "quick")},
        "conventions": {
            "p": "first round(p*M) bonds of a random order present; M = bonds of the full lattice",
            "F": "PebbleGame.dof, including the 3 trivial motions; N = L^2",
            "p_span": "n_b / M, open lattice, smallest n_b with a rigid cluster touching "
                      "rows 0 and L-1",
            "p_wrap": "n_w / M, periodic lattice on the fixed torus (M = 3 L^2), smallest n_w "
                      "with a rigid cluster wrapping along x (y); either = min, both = max",
        },
        "timing_s": {},
    }

    if "floppy" in args.parts:
        _floppy_part(args, res)
    if "span" in args.parts:
        _span_part(args, res)
    if "pinf" in args.parts:
        _pinf_part(args, res)
    if "wrap" in args.parts:
        _wrap_part(args, res)
    res["timing_s"]["total_compute"] = time.perf_counter() - t_start
    json_path = os.path.join(args.out, "rigidity_percolation.json")
    with open(json_path, "w") as fh:
        json.dump(res, fh, indent=1)
    _log(f"\nwrote {json_path}")
    if not args.no_plot:
        for path in make_plots(res, args.out):
            _log(f"wrote {path}")
    _log(f"total {time.perf_counter() - t_start:.1f} s")
    return res


def _floppy_part(args, res):
    # 1. f(p) on the periodic lattice ------------------------------------------
    t0 = time.perf_counter()
    L = args.f_size
    ref_p = sorted(REFERENCE_F)
    p_grid = np.unique(np.round(np.concatenate([np.linspace(0.0, 1.0, 201), ref_p]), 10))
    both = [floppy_curve(L, args.seed, s, p_grid) for s in range(args.f_samples)]
    curves = np.array([c[0] for c in both])
    over = np.array([c[1] for c in both])
    f_mean = curves.mean(axis=0)
    f_sem = curves.std(axis=0, ddof=1) / np.sqrt(len(curves)) if len(curves) > 1 else 0 * f_mean
    # The reference diluted each bond independently: its bond count fluctuates
    # by sqrt(M p (1 - p)), M = 3 * 512^2, which moves its 3-sample mean of F/N
    # by about |df/dp| sqrt(p (1 - p) / M) / sqrt(3) (a lower bound on its error).
    slope = np.gradient(f_mean, p_grid)
    m_ref = 3 * REFERENCE_L**2
    table = []
    _log(f"\n1. floppy modes per site F/N, periodic L = {L}, {args.f_samples} samples "
         f"(F includes 3 trivial motions; p = fraction of bonds of a random order)")
    _log(f"   {'p':>5}  {'ours':>18}  {'reference':>9}  {'ours - ref':>10}  "
         f"{'ref spread if indep. dilution':>29}")
    for q in ref_p:
        i = int(np.flatnonzero(np.isclose(p_grid, q))[0])
        ref_err = abs(slope[i]) * np.sqrt(q * (1 - q) / m_ref / REFERENCE_SAMPLES)
        row = {"p": q, "ours": float(f_mean[i]), "sem": float(f_sem[i]),
               "reference": REFERENCE_F[q], "diff": float(f_mean[i] - REFERENCE_F[q]),
               "reference_dilution_err": float(ref_err)}
        table.append(row)
        _log(f"   {q:5.2f}  {row['ours']:.5f} +- {row['sem']:.5f}  {row['reference']:9.5f}  "
             f"{row['diff']:+10.5f}  {ref_err:29.5f}")
    res["floppy"] = {"L": L, "periodic": True, "n_samples": args.f_samples,
                     "p_grid": p_grid.tolist(), "f_mean": f_mean.tolist(),
                     "f_sem": f_sem.tolist(), "overconstrained_mean": over.mean(axis=0).tolist(),
                     "table": table}
    res["timing_s"]["floppy"] = time.perf_counter() - t0


def _fits(sizes, samples, n_boot, rng):
    """The fits with nu = 1.21 and 1.17, then with a b / L correction (if
    there are at least four sizes)."""
    fits = [bootstrap_fit(sizes, samples, nu, n_boot, rng) for nu in NU_VALUES]
    if len(sizes) >= 4:
        fits += [bootstrap_fit(sizes, samples, nu, n_boot, rng, correction=True)
                 for nu in NU_VALUES]
    for ft in fits:
        corr = " + b/L" if ft["correction"] else ""
        _log(f"   fit p_c + a L^(-1/{ft['nu']}){corr}: p_c = {ft['p_c']:.5f} +- "
             f"{ft['p_c_err']:.5f}, a = {ft['a']:.3f} +- {ft['a_err']:.3f}, "
             f"chi2 = {ft['chi2']:.2f} / {ft['dof']}")
    return fits


def _span_part(args, res):
    # 2. p_span(L) and p_c -------------------------------------------------------
    t0 = time.perf_counter()
    _log("\n2. spanning threshold p_span = n_b / M on the open lattice (one sweep per sample,"
         " a rigid cluster joining rows 0 and L-1, exact bond count)")
    sweep_grid = np.round(np.linspace(0.0, 1.0, 201), 10)
    samples, per_size, curves_open = [], [], []
    for L, ns in zip(args.sizes, args.samples):
        t1 = time.perf_counter()
        cpu = []
        ps, sweeps, f_o, over_o, big_o = p_span_samples(L, ns, args.seed, sweep_grid,
                                                        store=args.store, cpu=cpu)
        samples.append(ps)
        sem = ps.std(ddof=1) / np.sqrt(ps.size)
        per_size.append({"L": L, "n_samples": ns, "mean": float(ps.mean()), "sem": float(sem),
                         "std": float(ps.std(ddof=1)), "samples": ps.tolist(),
                         "sweeps": sweeps, "time_s": time.perf_counter() - t1,
                         "cpu_per_sample_s": float(np.median(cpu))})
        curves_open.append({
            "L": L, "n_samples": ns,
            "f_mean": f_o.mean(axis=0).tolist(),
            "f_sem": (f_o.std(axis=0, ddof=1) / np.sqrt(ns)).tolist(),
            "overconstrained_mean": over_o.mean(axis=0).tolist(),
            "overconstrained_sem": (over_o.std(axis=0, ddof=1) / np.sqrt(ns)).tolist(),
            "largest_cluster_mean": big_o.mean(axis=0).tolist(),
        })
        _log(f"   L = {L:4d}: p_span = {ps.mean():.5f} +- {sem:.5f}  (std {ps.std(ddof=1):.5f}, "
             f"{ns} samples, {sweeps} sweeps, {time.perf_counter() - t1:.1f} s)")
    rng = np.random.default_rng([args.seed, 99])
    fits = _fits(args.sizes, samples, args.n_boot, rng)
    _log(f"   Jacobs & Thorpe (1995): p_c = {PC_JACOBS_THORPE[0]} +- {PC_JACOBS_THORPE[1]}; "
         f"Javerzat & Notarmuzi (2025): p_c = 0.6602741(4)")
    budget = _budgets(per_size)
    res["p_span"] = {
        "sizes": list(args.sizes), "per_size": per_size,
        "mean": [r["mean"] for r in per_size], "sem": [r["sem"] for r in per_size],
        "fits": fits,
        "curves": {"p_grid": sweep_grid.tolist(), "per_size": curves_open,
                   "overconstrained": "bonds in overconstrained regions / M",
                   "largest_cluster": "sites of the largest rigid cluster / N"},
        "p_c_jacobs_thorpe_1995": list(PC_JACOBS_THORPE),
        "p_c_javerzat_notarmuzi_2025": list(PC_JAVERZAT_NOTARMUZI),
        "cpu_budget_1e-4": budget,
    }
    res["timing_s"]["p_span"] = time.perf_counter() - t0


def _budgets(per_size, target=1e-4):
    """:func:`cpu_budget` for the sizes of ``per_size`` (rows with ``std`` and
    ``cpu_per_sample_s``), both fit forms, logged."""
    sizes = [r["L"] for r in per_size]
    if len(sizes) < 3:
        return []
    out = []
    for corr in (False, True):
        if corr and len(sizes) < 4:
            continue
        b = cpu_budget(sizes, [r["std"] for r in per_size],
                       [r["cpu_per_sample_s"] for r in per_size], NU_VALUES[0], target, corr)
        out.append(b)
        form = " + b/L" if corr else ""
        _log(f"   CPU for +-{target:g} (statistical, fit{form}, nu = {NU_VALUES[0]}): "
             f"{b['cpu_s'] / 3600:.1f} h, samples "
             + ", ".join(f"{L}: {n:.0f}" for L, n in zip(sizes, b["samples"])))
    return out


def _pinf_part(args, res):
    # 3. P_inf(p) -----------------------------------------------------------------
    t0 = time.perf_counter()
    L = args.pinf_size
    p_inf_grid = np.round(np.linspace(0.60, 0.75, 31), 10)
    pc = np.array([p_inf_curve(L, args.seed, s, p_inf_grid) for s in range(args.pinf_samples)])
    res["p_inf"] = {"L": L, "periodic": False, "p_grid": p_inf_grid.tolist(),
                    "curves": pc.tolist(), "mean": pc.mean(axis=0).tolist()}
    res["timing_s"]["p_inf"] = time.perf_counter() - t0
    _log(f"\n3. spanning-cluster fraction P_inf, open L = {L}, {args.pinf_samples} samples")
    _log("   " + "  ".join(f"{q:.3f}:{v:.3f}" for q, v in
                          zip(p_inf_grid[::3], pc.mean(axis=0)[::3])))


def _wrap_part(args, res):
    # 4. p_wrap(L) on the fixed torus ------------------------------------------------
    t0 = time.perf_counter()
    _log("\n4. wrapping threshold p_wrap = n_w / M on the periodic lattice, fixed torus (one "
         "sweep with wrapping=True per sample, exact bond count)")
    kinds = ("either", "both", "x", "y")
    per_size, samples = [], {k: [] for k in kinds}
    for L, ns in zip(args.wrap_sizes, args.wrap_samples):
        t1 = time.perf_counter()
        ps, counts, sweeps = p_wrap_samples(L, ns, args.seed)
        row = {"L": L, "n_samples": ns, "torus_counts": counts, "sweeps": sweeps,
               "time_s": time.perf_counter() - t1}
        for k in kinds:
            samples[k].append(ps[k])
            row[k] = {"mean": float(ps[k].mean()),
                      "sem": float(ps[k].std(ddof=1) / np.sqrt(ns)),
                      "std": float(ps[k].std(ddof=1)), "samples": ps[k].tolist()}
        per_size.append(row)
        _log(f"   L = {L:4d}: either {row['either']['mean']:.5f} +- {row['either']['sem']:.5f}, "
             f"both {row['both']['mean']:.5f} +- {row['both']['sem']:.5f}  ({ns} samples, "
             f"{counts} torus counts, {sweeps} sweeps, {row['time_s']:.1f} s)")
    rng = np.random.default_rng([args.seed, 98])
    fits = {}
    for k in ("either", "both"):
        _log(f"   {k}:")
        fits[k] = _fits(args.wrap_sizes, samples[k], args.n_boot, rng)
    res["p_wrap"] = {"sizes": list(args.wrap_sizes), "per_size": per_size, "fits": fits,
                     "p_c_javerzat_notarmuzi_2025": list(PC_JAVERZAT_NOTARMUZI)}
    res["timing_s"]["p_wrap"] = time.perf_counter() - t0


def main(argv=None):
    run(parse_args(argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
