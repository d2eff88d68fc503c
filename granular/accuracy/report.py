"""Tables and the Pareto figure of :mod:`granular.accuracy.runner` (private)."""

from __future__ import annotations

import math

__all__ = ["format_tables", "plot_pareto", "pareto_front"]

_TITLES = {
    1: "Part 1: precision modes of the pile response (O_v = 0, W = H, one growing bond)",
    2: "Part 2: samples per point (standard error of <ln D_y>)",
    3: "Part 3: responses of overconstrained piles (O_v = 0.05, W = H)",
    4: "Part 4: rank of the rigidity matrix, pebble game vs numerical",
    5: "Part 5: push-only contacts, layered packings (Clarabel raw vs ipm+polish vs block / "
       "active-set)",
}


def _g(x, fmt=".2g"):
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    if x == 0:
        return "0"
    return format(x, fmt)


def _table(head, lines):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return "\n".join(out)


def format_tables(rows, parts=(1, 2, 3, 4, 5)):
    """Markdown tables of the rows of each part (as in the README).

    Examples
    --------
    >>> from granular.accuracy.rows import AccuracyRow
    >>> print(format_tables([AccuracyRow(2, "H=8", "samples", 8, 4, 0.5, 0.01, 3,
    ...                                  {"se_formula": 0.4, "n_blocks": 3})], parts=[2]))
    ## Part 2: samples per point (standard error of <ln D_y>)
    <BLANKLINE>
    | H | samples n | SE measured (blocks) | s / sqrt(n) | time per estimate (s) | note |
    |---|---|---|---|---|---|
    | 8 | 4 | 0.5 (3) | 0.4 | 0.01 |  |
    <BLANKLINE>
    """
    text = []
    for k in parts:
        rs = [r for r in rows if r.part == k]
        if not rs:
            continue
        text.append(f"## {_TITLES[k]}\n")
        if k == 1:
            for tab, head, col in (
                    ("lnDy", ["H", "mode", "error in ln D_y", "field error", "time (s)", "note"],
                     lambda r: _g(r.extra.get("field"))),
                    ("identity", ["H", "mode", "identity rel. error", "eps * cancellation",
                                  "time (s)", "note"], lambda r: _g(r.extra.get("bound")))):
                lines = []
                for r in (r for r in rs if r.table == tab):
                    t = _g(r.time, ".3g")
                    if r.time is None and r.extra.get("extrapolated_time"):
                        t = f"~{r.extra['extrapolated_time']:.3g} (extrapolated)"
                    note = r.note
                    if r.error is None and "vs_float" in r.extra:
                        note += f" (differs from float streaming by {_g(r.extra['vs_float'])})"
                    lines.append([r.size, r.method, _g(r.error), col(r), t, note])
                text.append(f"{tab}:\n\n" + _table(head, lines) + "\n")
        elif k == 2:
            lines = [[r.size, int(r.param),
                      f"{_g(r.error, '.3g')} ({r.extra.get('n_blocks', 0)})",
                      _g(r.extra.get("se_formula"), ".3g"), _g(r.time, ".3g"), r.note]
                     for r in rs]
            text.append(_table(["H", "samples n", "SE measured (blocks)", "s / sqrt(n)",
                                "time per estimate (s)", "note"], lines) + "\n")
        elif k == 3:
            lines = [[r.size, r.method, _g(r.param, ".0e"), _g(r.error),
                      _g(r.time, ".3g"),
                      "/".join(str(i) for i in r.extra.get("iterations", [])) or "-", r.note]
                     for r in rs]
            text.append(_table(["H", "method", "tol", "field error", "time (s)",
                                "iterations", "note"], lines) + "\n")
        elif k == 5:
            lines = []
            for r in rs:
                e = r.extra
                meth = r.method + (f" tol {r.param:.0e}" if r.param is not None else "")
                ran = e.get("ran") or e.get("status") or "-"
                ref = e.get("reference")
                lines.append([r.size, e.get("n_contacts", "-"), _g(e.get("I")), meth, ran,
                              _g(r.error), e.get("wrong_states", "-"),
                              _g(e.get("relative_residual")), _g(r.time, ".3g"),
                              r.note or (f"vs {ref}" if ref else "")])
            text.append(_table(["disks", "contacts", "I", "method", "ran", "force error",
                                "states differ", "rel. residual", "time (s)", "note"],
                               lines) + "\n")
        else:
            lines = [[r.table, r.size, r.method, _g(r.error),
                      f"{r.extra.get('disagreements', '-')}/{r.extra.get('n_networks', '-')}",
                      _g(r.time, ".3g"), r.note] for r in rs]
            text.append(_table(["geometry", "sites", "method", "mean abs(rank diff)",
                                "disagree / networks", "time (s)", "note"], lines) + "\n")
    return "\n".join(text)


def pareto_front(points):
    """Indices of the non-dominated ``(time, error)`` points (less is better
    in both), sorted by time.

    >>> pareto_front([(1, 1), (2, 0.5), (3, 0.7), (0.5, 2)])
    [3, 0, 1]
    """
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def _panel(ax, groups, floor, title, ylabel, annotate, annotate_nonzero_only=False):
    pts = []
    markers = "osD^v<>p*hX"
    for j, (label, rs) in enumerate(groups.items()):
        xs = [r.time for r in rs]
        ys = [max(r.error, floor) for r in rs]
        zero = [r.error == 0 for r in rs]
        color = f"C{j % 10}"
        hollow = label.startswith("perfect")  # the non-generic geometry
        ax.scatter(xs, ys, marker=markers[j % len(markers)], label=label, s=28, alpha=0.85,
                   facecolors="none" if hollow else color, edgecolors=color)
        if any(zero):
            ax.scatter([x for x, z in zip(xs, zero) if z], [floor] * sum(zero),
                       marker="_", s=120, color=color)
        for r, x, y in zip(rs, xs, ys):
            if annotate and (r.error > 0 or not annotate_nonzero_only):
                ax.annotate(annotate(r), (x, y), fontsize=6, xytext=(2, 2),
                            textcoords="offset points")
        pts += list(zip(xs, ys))
    if pts:
        front = pareto_front(pts)
        ax.step([pts[i][0] for i in front], [pts[i][1] for i in front], where="post",
                color="0.5", lw=0.8, zorder=0, label="Pareto front")
    ax.axhline(floor, color="0.8", lw=0.6, ls=":")
    top = max([y for _, y in pts] + [floor * 10])
    ax.set_ylim(floor / 3, top * 3)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    if groups:
        ax.legend(fontsize=6, loc="best")
    else:
        ax.text(0.5, 0.5, "not run", ha="center", va="center", transform=ax.transAxes)


def _part5(axes, five):
    groups = {}
    for r in five:
        label = r.method + (f" {r.param:.0e}" if r.param is not None else "")
        groups.setdefault(label, []).append(r)
    _panel(axes[0], groups, 1e-16, "5: contact forces (vs the exact KKT answer)",
           "max |f - f_ref| / max |f_ref|", lambda r: f"n={r.size}, I={r.extra['I']:g}",
           True)
    wrong = {k: [_WrongStates(r) for r in rs] for k, rs in groups.items()}
    _panel(axes[1], wrong, 0.5, "5: contacts whose state differs from the reference",
           "contacts (0 on the floor)", lambda r: f"n={r.size}", True)


class _WrongStates:
    """A part-5 row seen with its wrong-state count as the error."""

    def __init__(self, r):
        self.time, self.size, self.extra = r.time, r.size, r.extra
        self.error = float(r.extra.get("wrong_states", 0))


def _plottable(r):
    return r.time is not None and r.error is not None and math.isfinite(r.error)


def plot_pareto(report, path):
    """Draw the parts as log-log error-vs-time panels into ``path`` (PNG): parts
    1-4 in a 2 x 2 grid, and when part 5 ran a third row (force error and
    contacts in the wrong state against time); a report of part 5 alone gets
    that row only.

    Errors equal to 0 are drawn on a dotted floor line (log axes).  Needs
    matplotlib (the ``plot`` extra); draws on a bare
    :class:`matplotlib.figure.Figure` (Agg canvas), so pyplot's backend is
    not touched.
    """
    from matplotlib.figure import Figure  # no pyplot: the global backend is left alone

    five = [r for r in report.part(5) if _plottable(r)]
    if five and not any(r.part != 5 for r in report.rows):
        fig = Figure(figsize=(11, 4.4))
        _part5(fig.subplots(1, 2), five)
        fig.suptitle("Contact solvers: accuracy vs time (wall times of one run, shared "
                     "machine)", fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        return path
    fig = Figure(figsize=(11, 12.5 if five else 8.5))
    axes = fig.subplots(3 if five else 2, 2)
    ok = _plottable
    p1 = [r for r in report.part(1) if ok(r)]
    groups = {}
    for r in p1:
        groups.setdefault(f"{'ln D_y' if r.table == 'lnDy' else 'identity'}: {r.method}",
                          []).append(r)
    _panel(axes[0, 0], groups, 1e-17, "1: precision modes (error vs exact / identity)",
           "error (0 on the floor)", lambda r: f"H={r.size}", True)
    groups = {}
    for r in report.part(2):
        if ok(r):
            groups.setdefault(f"H = {r.size}", []).append(r)
    _panel(axes[0, 1], groups, 1e-3, "2: standard error of <ln D_y> vs samples",
           "standard error (measured)", lambda r: f"n={int(r.param)}")
    for rs in groups.values():
        if rs:
            t0, e0 = rs[0].time, rs[0].error
            ts = [r.time for r in rs]
            axes[0, 1].plot(ts, [e0 * math.sqrt(t0 / t) for t in ts], color="0.6", lw=0.6,
                            ls="--")
    groups = {}
    for r in report.part(3):
        if ok(r):
            label = r.method + (f" {r.param:.0e}" if r.param else "")
            groups.setdefault(label, []).append(r)
    _panel(axes[1, 0], groups, 1e-17, "3: O_v = 0.05 responses (vs full direct solve)",
           "max |u - u_ref| / max |u_ref|", lambda r: f"H={r.size}")
    groups = {}
    for r in report.part(4):
        if ok(r) and r.method != "pebble":
            groups.setdefault(f"{r.table}: {r.method}", []).append(r)
    for r in report.part(4):
        if ok(r) and r.method == "pebble":
            groups.setdefault(f"{r.table}: pebble", []).append(r)
    _panel(axes[1, 1], groups, 1e-2, "4: rank vs pebble game (generic rank)",
           "mean |rank - generic rank| (0 on the floor)", lambda r: f"n={r.size}", True)
    if five:
        _part5(axes[2], five)
    fig.suptitle("Accuracy costs time (wall times of one run, shared machine)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    return path
