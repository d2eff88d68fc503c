"""Figures of a ``granular run`` (matplotlib, headless Agg backend).

:func:`draw_figures` draws, into ``OUT/figures``, the figures of the scene's
observables (:func:`granular.study.planner.figures_of`), each as a PNG with the
numbers behind it in a JSON file of the same name:

``D_y_vs_H``
    ``<ln D_y>`` (mean over the finite values of every perturbed bond of
    every sample, error bar one standard error) against H, one line per
    ``O_v``; the mean over the growing responses dashed when
    ``growth_statistics`` is asked.
``P_h``
    ``P_h``: probability per unit ``ln |dy|`` of the displacements ``h``
    layers above the stretched bond, both signs together, one line per
    height (one panel per point, at most 4).
``stress``
    Distribution of ``f / <f>_layer`` over all depths, log scale (one line
    per point).
``network``
    The pile of sample 0 at the smallest H (the largest O_v among those;
    rebuilt from its seed): bonds
    coloured by rigid cluster, overconstrained bonds drawn thick in black,
    and the displacement field of the first perturbed bond (or of the point
    overload) as arrows whose length is ``log10(1 + |u| / u_min)``-scaled
    (the field spans many decades), direction exact.
``O_v_vs_I``
    ``O_v(I)`` of the stiff pile (``O_v_of_I``): mean over samples (error bar
    one standard error) against ``I`` on a log axis, one line per point; the
    rigid limit ``I = inf`` cannot sit on a log axis and is given in the
    legend (and in the JSON).
``D_y_vs_I``
    ``<ln D_y>`` of the stiff pile's active network (``D_y_of_I``): the mean
    over samples of each sample's mean over its stretched contacts (error
    bar one standard error over samples) against ``I``, log axis, one line
    per point; the rigid limit in the legend (and in the JSON).

``critical_scale``
    lambda* of every sample (the stiffness factor at which the first contact
    turns tensile, :func:`rigidity.stiffness_scaling`) against the
    overconstraint density of its point, log axis, with the median per point;
    samples without a tensile bond (lambda* = inf) are counted in the legend.

Needs the ``plot`` extra (``pip install 'isostatic[plot]'``); without
matplotlib :func:`draw_figures` draws nothing and says so.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from .planner import figures_of
from .samples import sample_pile

__all__ = ["draw_figures", "network_picture_data", "MATPLOTLIB_MISSING"]

MATPLOTLIB_MISSING = ("figures skipped: matplotlib is not installed "
                      "(pip install 'isostatic[plot]')")


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        return None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


def _save(plt, fig, figdir, name, data):
    figdir.mkdir(parents=True, exist_ok=True)
    png = figdir / f"{name}.png"
    fig.savefig(figdir / f"{name}.tmp.png", dpi=90)
    plt.close(fig)
    os.replace(figdir / f"{name}.tmp.png", png)
    tmp = figdir / f"{name}.json.tmp"
    tmp.write_text(json.dumps(data, indent=1, allow_nan=True), encoding="utf-8")
    os.replace(tmp, figdir / f"{name}.json")
    return png


def _nan_to_none(x):
    return [None if (isinstance(v, float) and math.isnan(v)) else v for v in x]


def _dy_vs_h(plt, scene, rows):
    fig, ax = plt.subplots(figsize=(5, 3.6))
    data = {}
    for ov in scene.overconstraint:
        rs = [r for r in rows if r["overconstraint"] == ov]
        H = [r["H"] for r in rs]
        m = [r["mean_log_Dy"] for r in rs]
        e = [r["sem_log_Dy"] for r in rs]
        ax.errorbar(H, m, yerr=np.nan_to_num(e), marker="o", capsize=3, label=f"O_v = {ov:g}")
        entry = {"H": H, "mean_log_Dy": _nan_to_none(m), "sem_log_Dy": _nan_to_none(e)}
        if "mean_log_Dy_growing" in rs[0]:
            g = [r["mean_log_Dy_growing"] for r in rs]
            entry["mean_log_Dy_growing"] = _nan_to_none(g)
            if np.isfinite(np.asarray(g, float)).any():   # no legend entry without a line
                ax.plot(H, g, ls="--", color=ax.lines[-1].get_color(),
                        label=f"growing, O_v = {ov:g}")
            else:
                entry["note"] = "no growing response at any H: no dashed line"
        entry["n_zero_Dy"] = [r.get("n_zero_Dy") for r in rs]
        data[f"O_v={ov:g}"] = entry
    ax.set_xlabel("H")
    ax.set_ylabel(r"$\langle \ln D_y \rangle$ (zeros excluded) $\pm$ 1 s.e.")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig, data


def _ph(plt, scene, rows, arrays):
    pts = [r["point"] for r in rows][:4]
    fig, axes = plt.subplots(1, len(pts), figsize=(4.2 * len(pts), 3.4), squeeze=False)
    data = {}
    for ax, p in zip(axes[0], pts):
        edges = arrays[f"p{p}_P_h_edges"]
        c = arrays[f"p{p}_P_h_positive"] + arrays[f"p{p}_P_h_negative"]
        total = (c.sum(axis=1) + arrays[f"p{p}_P_h_zeros"] + arrays[f"p{p}_P_h_below"].sum(1)
                 + arrays[f"p{p}_P_h_above"].sum(1) + arrays[f"p{p}_P_h_nonfinite"])
        dens = c / np.maximum(total, 1)[:, None] / np.diff(edges)[None, :]
        x = 0.5 * (edges[1:] + edges[:-1])
        d = {"ln_abs_dy": x.tolist()}
        for h, row in zip(arrays[f"p{p}_P_h_heights"].tolist(), dens):
            ok = row > 0
            ax.semilogy(x[ok], row[ok], label=f"h = {h}")
            d[f"h={h}"] = row.tolist()
        r = rows[p]
        ax.set_title(f"H={r['H']}, O_v={r['overconstraint']:g}", fontsize=9)
        ax.set_xlabel(r"$\ln |\delta y|$")
        ax.set_ylabel(r"$P_h$ per unit $\ln|\delta y|$")
        ax.legend(fontsize=7)
        data[f"point {p}"] = d
    fig.tight_layout()
    return fig, data


def _stress(plt, scene, rows, arrays):
    fig, ax = plt.subplots(figsize=(5, 3.6))
    data = {}
    for r in rows:
        p = r["point"]
        edges = arrays[f"p{p}_stress_edges"]
        c = np.atleast_2d(arrays[f"p{p}_stress_counts"]).sum(axis=0)
        dens = c / max(r["stress_bonds"], 1) / np.diff(edges)
        x = 0.5 * (edges[1:] + edges[:-1])
        ok = dens > 0
        ax.semilogy(x[ok], dens[ok], marker=".", label=f"H={r['H']}, O_v={r['overconstraint']:g}")
        data[f"point {p}"] = {"f_over_mean": x.tolist(), "density": dens.tolist(),
                              "tail_slope": r.get("stress_tail_slope")}
    ax.set_xlabel(r"$f / \langle f \rangle_{layer}$")
    ax.set_ylabel("density")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig, data


def _curve_against_I(ax, r, I, m, e):
    """One point's mean and standard error against finite I; the I = inf value in the label."""
    fin = np.isfinite(I)
    label = f"H={r['H']}"
    if (~fin).any():
        label += f" (I = inf: {m[~fin][0]:.3g})"
    ax.errorbar(I[fin], m[fin], yerr=np.nan_to_num(e[fin]), marker="o", capsize=3,
                label=label)


def _finish_I_axes(ax, ylabel, title):
    ax.set_xscale("log")
    ax.set_xlabel(r"$I = \lambda k\, dR / (w H)$ (w: site weight)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)


def _ov_vs_i(plt, scene, rows, arrays):
    fig, ax = plt.subplots(figsize=(5, 3.6))
    data = {}
    for r in rows:
        p = r["point"]
        I = arrays[f"p{p}_O_v_of_I_I"]
        ov = arrays[f"p{p}_O_v_of_I_O_v"]
        m = ov.mean(axis=0)
        e = (ov.std(axis=0, ddof=1) / math.sqrt(ov.shape[0]) if ov.shape[0] > 1
             else np.full(I.size, math.nan))
        _curve_against_I(ax, r, I, m, e)
        data[f"point {p}"] = {"H": r["H"], "width": r["width"], "samples": int(ov.shape[0]),
                              "dR": r.get("dR"), "I": [float(x) for x in I],
                              "mean_O_v": m.tolist(), "sem_O_v": _nan_to_none(e.tolist())}
    _finish_I_axes(ax, r"$O_v$ (redundant contacts per site)",
                   f"stiff polydisperse pile, dR = {scene.dR:g}, push-only contacts")
    fig.tight_layout()
    return fig, data


def _dy_vs_i(plt, scene, rows, arrays):
    fig, ax = plt.subplots(figsize=(5, 3.6))
    data = {}
    for r in rows:
        p = r["point"]
        I = arrays[f"p{p}_D_y_of_I_I"]
        lny = arrays[f"p{p}_D_y_of_I_ln_Dy"]
        m = np.array([r[f"ln_Dy(I={x:g})"] for x in I.tolist()])
        e = np.array([r[f"sem_ln_Dy(I={x:g})"] for x in I.tolist()])
        _curve_against_I(ax, r, I, m, e)
        data[f"point {p}"] = {"H": r["H"], "width": r["width"], "samples": int(lny.shape[0]),
                              "dR": r.get("dR"), "I": [float(x) for x in I],
                              "mean_ln_Dy": _nan_to_none(m.tolist()),
                              "sem_ln_Dy": _nan_to_none(e.tolist()),
                              "fraction_growing": _nan_to_none(
                                  [r[f"growing(I={x:g})"] for x in I.tolist()])}
    _finish_I_axes(ax, r"$\langle \ln D_y \rangle$ (active network)",
                   f"stiff pile, dR = {scene.dR:g}: response to a stretched bottom contact")
    fig.tight_layout()
    return fig, data


def _critical(plt, scene, rows, arrays):
    fig, ax = plt.subplots(figsize=(5, 3.6))
    data = {}
    xs, meds = [], []
    n_inf = 0
    for r in rows:
        p = r["point"]
        lam = np.asarray(arrays[f"p{p}_critical_scale"], float)
        fin = np.isfinite(lam)
        n_inf += int((~fin).sum())
        x = float(r["overconstraint"])
        ax.scatter(np.full(int(fin.sum()), x), lam[fin], s=12, color="C0", alpha=0.6)
        xs.append(x)
        meds.append(float(np.median(lam)))
        data[f"point {p}"] = {"H": r["H"], "overconstraint": x,
                              "critical_scale": [float(v) for v in lam],
                              "median": meds[-1]}
    order = np.argsort(xs)
    ax.plot(np.asarray(xs)[order], np.asarray(meds)[order], "k-o", ms=4,
            label="median" + (f" ({n_inf} samples without a tensile bond)" if n_inf else ""))
    ax.set_yscale("log")
    ax.set_xlabel(r"overconstraint density $O_v$")
    ax.set_ylabel(r"$\lambda^*$ (first tensile contact)")
    ax.set_title(f"{scene.title}"[:60], fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig, data


def network_picture_data(scene, pp):
    """What the network picture shows, computed for sample 0 of point ``pp``:
    a dict with ``positions``, ``bonds``, ``bond_cluster``, ``overconstrained``
    (from :func:`rigidity.decompose`), ``displacements`` (float response to
    the perturbed bond of largest ``D_y``, or to the point overload via
    :func:`rigidity.solve_elastic`) and ``stretched_bond`` (None for the
    overload)."""
    from rigidity import decompose, solve_elastic

    pile, _, bonds = sample_pile(scene, pp, 0)
    dec = decompose(pile.network())
    if scene.perturbation == "point_overload":
        F = np.zeros((pile.n_sites, 2))
        F[scene.overload_site_of(pp.H), 1] = -scene.overload
        u = np.asarray(solve_elastic(pile.network(), scene.stiffness, loads=F).displacements)
        what = f"point overload on site {scene.overload_site_of(pp.H)}"
        mark = None
    else:
        # the perturbed bond of largest D_y (a dying response shows almost nothing)
        logs = [pile.response(int(b), streaming=pp.overconstraint == 0,
                              method=scene.method).log_Dy for b in bonds]
        b = int(bonds[int(np.argmax(logs))])
        r = pile.response(b, method=scene.method)
        u = np.column_stack([np.asarray(r.dx), np.asarray(r.dy)])
        what = f"stretch of bond {b}"
        mark = b
    return {"positions": np.asarray(pile.positions()), "bonds": np.asarray(pile.bonds()),
            "bond_cluster": np.asarray(dec.bond_cluster),
            "overconstrained": np.asarray(dec.overconstrained), "displacements": u,
            "width": pile.width, "what": what, "stretched_bond": mark,
            "n_clusters": dec.n_clusters, "n_regions": dec.n_regions}


def _network(plt, scene, plan):
    pp = min(plan.points, key=lambda q: (q.H, -q.overconstraint, q.index))
    d = network_picture_data(scene, pp)
    from matplotlib.collections import LineCollection
    pos, ends, W = d["positions"], d["bonds"], d["width"]
    Lx = W * math.sqrt(3) / 2
    a, b = pos[ends[:, 0]], pos[ends[:, 1]].copy()
    dx = b[:, 0] - a[:, 0]
    b[:, 0] = a[:, 0] + dx - Lx * np.round(dx / Lx)       # periodic bonds drawn short
    fig, ax = plt.subplots(figsize=(6, 6 * (pp.H + 1) / max(Lx, 1) * 0.9 + 0.8))
    cmap = plt.get_cmap("tab20")
    colours = [cmap(c % 20) for c in d["bond_cluster"]]
    ax.add_collection(LineCollection(np.stack([a, b], 1), colors=colours, linewidths=1.2))
    oc = d["overconstrained"]
    if oc.any():
        ax.add_collection(LineCollection(np.stack([a[oc], b[oc]], 1), colors="k",
                                         linewidths=2.6, label="overconstrained"))
    if d["stretched_bond"] is not None:
        sb = d["stretched_bond"]
        ax.plot([a[sb, 0], b[sb, 0]], [a[sb, 1], b[sb, 1]], color="tab:orange", lw=4,
                label="stretched bond")
    u = d["displacements"]
    mag = np.hypot(u[:, 0], u[:, 1])
    ok = (mag > 0) & np.isfinite(mag)
    if ok.any():
        umin = mag[ok].min()
        length = np.log10(1 + mag / umin)
        length *= 0.45 / max(length.max(), 1e-300)
        with np.errstate(invalid="ignore", divide="ignore"):
            ux = np.where(ok, u[:, 0] / mag * length, 0)
            uy = np.where(ok, u[:, 1] / mag * length, 0)
        ax.quiver(pos[ok, 0], pos[ok, 1], ux[ok], uy[ok], angles="xy", scale_units="xy",
                  scale=1, color="tab:red", width=0.003, label="displacement (log length)")
    ax.set_xlim(-1, Lx + 0.5)
    ax.set_ylim(-1.5, pp.H + 0.5)
    ax.set_aspect("equal")
    ax.set_title(f"H={pp.H} W={pp.width} O_v={pp.overconstraint:g}: {d['n_clusters']} rigid "
                 f"cluster(s), {d['n_regions']} overconstrained region(s); {d['what']}",
                 fontsize=8)
    if oc.any() or ok.any() or d["stretched_bond"] is not None:
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    data = {"H": pp.H, "width": pp.width, "overconstraint": pp.overconstraint, "sample": 0,
            "what": d["what"], "n_clusters": d["n_clusters"], "n_regions": d["n_regions"],
            "overconstrained_bonds": int(oc.sum()),
            "max_abs_displacement": float(mag.max()) if mag.size else 0.0,
            "min_nonzero_displacement": float(mag[ok].min()) if ok.any() else 0.0}
    return fig, data


def draw_figures(scene, plan, rows, arrays, figdir):
    """Draw the scene's figures into ``figdir``; returns ``(paths, message)``.

    Without matplotlib nothing is drawn (``paths`` empty) and the message
    says so; nothing else changes (the run's results are complete).
    """
    names = figures_of(scene)
    if not names:
        return (), "figures: none for these observables"
    plt = _pyplot()
    if plt is None:
        return (), MATPLOTLIB_MISSING
    figdir = Path(figdir)
    out = []
    for name in names:
        if name == "D_y_vs_H":
            fig, data = _dy_vs_h(plt, scene, rows)
        elif name == "P_h":
            fig, data = _ph(plt, scene, rows, arrays)
        elif name == "stress":
            fig, data = _stress(plt, scene, rows, arrays)
        elif name == "O_v_vs_I":
            fig, data = _ov_vs_i(plt, scene, rows, arrays)
        elif name == "D_y_vs_I":
            fig, data = _dy_vs_i(plt, scene, rows, arrays)
        elif name == "critical_scale":
            fig, data = _critical(plt, scene, rows, arrays)
        else:
            fig, data = _network(plt, scene, plan)
        out.append(_save(plt, fig, figdir, name, data))
    return tuple(out), "figures: " + ", ".join(str(p) for p in out)
