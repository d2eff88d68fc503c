"""Part 1 of the accuracy report: the precision modes of the isostatic pile
response ("float", "unscaled", "exact"): error in ``ln D_y`` and in the
response identity against time."""

from __future__ import annotations

import math
import time

import numpy as np

from granular.model.pile import TriangularPile
from granular.observables.identity import response_identity

from .._validation import check_int_list, check_repeats
from .rows import AccuracyRow, timed

__all__ = ["precision_modes", "growing_bottom_bond"]

_EPS = float(np.finfo(float).eps)


def growing_bottom_bond(pile):
    """The first bottom bond whose (streaming float) response grows, or
    ``(bottom bond 0, False)`` if none does."""
    for b in pile.bottom_bonds().tolist():
        if pile.response(b, streaming=True).grows:
            return b, True
    return int(pile.bottom_bonds()[0]), False


def _dy_error(dy, ref):
    """max |dy - ref| / max |ref| (0 if equal; inf where dy overflowed)."""
    d = np.abs(np.asarray(dy) - np.asarray(ref))
    top = float(np.abs(ref).max())
    diff = float(d.max())
    if diff == 0:
        return 0.0
    return diff / top if top > 0 else math.inf


def _lndy_error(value, ref):
    if value == ref:
        return 0.0
    if not math.isfinite(value):
        return math.inf
    return abs(value - ref)


def _extrapolate(points, H):
    """Time at ``H`` from a least-squares fit ``t = a H^s`` (log-log) through
    the last three ``(H, t)`` points (two if there are only two)."""
    pts = [(h, t) for h, t in points[-3:] if t > 0]
    if len(pts) < 2 or len({h for h, _ in pts}) < 2:
        return None
    x = np.log([h for h, _ in pts])
    y = np.log([t for _, t in pts])
    s, c = np.polyfit(x, y, 1)
    return float(math.exp(c + s * math.log(H)))


def precision_modes(heights, *, exact_max_H=512, full_max_H=2000, repeats=3, seed=1):
    """Part 1: error and time of the precision modes of ``pile.response``.

    For each ``H`` (``W = H``, O_v = 0, perfect lattice, ``seed``), the
    first growing bottom bond is stretched (dying responses are O(1) and
    easy) and ``ln D_y`` is computed in each mode: ``"float"`` (scaled;
    full field and streaming), ``"unscaled"`` (full and streaming) and
    ``"exact"`` (rationals, the reference) while ``H <= exact_max_H``;
    above, exact is not run and its time is extrapolated (``t ~ H^s``
    fitted to the last three exact runs).  The full-field modes stop at
    ``full_max_H`` (memory), the streaming ones do not.

    Table ``"lnDy"``: error ``|ln D_y - ln D_y(exact)|`` (``inf`` when
    ``D_y`` overflowed; None without an exact reference, the difference to
    streaming float is then in ``extra["vs_float"]``), ``extra["field"]``
    the normwise error of the full ``dy`` field.  Table ``"identity"``:
    :func:`granular.observables.identity.response_identity` in each mode, error =
    its ``relative_error`` (the identity is exact, so this is the error of
    the mode), with ``extra["bound"] = eps * cancellation``.  Times: median
    of ``repeats`` (exact: one run); the pile build is in ``extra``.

    Cost: the float modes are O(H W) (0.1 s at H = 2000); exact is pure
    Python, ~20 s at H = 512 and growing like ~H^2-H^3, its identity about
    1.5 times that.

    Returns
    -------
    list of AccuracyRow

    Examples
    --------
    >>> rows = precision_modes([8], exact_max_H=8, repeats=1)
    >>> [(r.table, r.method, r.error) for r in rows][:3]
    [('lnDy', 'exact', 0.0), ('lnDy', 'float streaming', 0.0), ('lnDy', 'float', 0.0)]
    """
    heights = check_int_list(heights, "heights")
    exact_max_H = check_int_list([exact_max_H], "exact_max_H", 0)[0]
    full_max_H = check_int_list([full_max_H], "full_max_H", 0)[0]
    repeats = check_repeats(repeats)
    rows, exact_times, exact_id_times = [], [], []
    for H in heights:
        t0 = time.perf_counter()
        pile = TriangularPile(H, seed=seed)
        t_build = time.perf_counter() - t0
        b, grows = growing_bottom_bond(pile)
        base = dict(bond=b, grows=grows, build_time=t_build, sites=H * pile.width)
        ref = None
        if H <= exact_max_H:
            t, n, ref = timed(lambda: pile.response(b, precision="exact"), 1)
            exact_times.append((H, t))
            rows.append(AccuracyRow(1, "lnDy", "exact", H, None, 0.0, t, n,
                                    dict(base, log_Dy=ref.log_Dy, field=0.0),
                                    "reference"))
        else:
            t_x = _extrapolate(exact_times, H)
            rows.append(AccuracyRow(1, "lnDy", "exact", H, None, None, None, 0,
                                    dict(base, extrapolated_time=t_x),
                                    f"not run: H > exact_max_H = {exact_max_H}"))
        stream_float = first = None
        for prec, streaming in (("float", True), ("float", False), ("unscaled", True),
                                ("unscaled", False)):
            method = prec + (" streaming" if streaming else "")
            if not streaming and H > full_max_H:
                rows.append(AccuracyRow(1, "lnDy", method, H, None, None, None, 0, dict(base),
                                        f"not run: full field above H = {full_max_H}"))
                continue
            with np.errstate(over="ignore", invalid="ignore"):
                t, n, r = timed(lambda: pile.response(b, precision=prec, streaming=streaming),
                                repeats)
            ex = dict(base, log_Dy=r.log_Dy, log10_max_dy=r.log_max_dy / math.log(10))
            if prec == "float" and streaming:
                stream_float, first = r.log_Dy, r
            note = "" if math.isfinite(r.log_Dy) else "overflow: D_y not finite"
            if ref is not None:
                err = _lndy_error(r.log_Dy, ref.log_Dy)
                if not streaming:
                    ex["field"] = _dy_error(r.dy, ref.dy)
            else:
                err = math.inf if not math.isfinite(r.log_Dy) else None
                if stream_float is not None and math.isfinite(r.log_Dy) and r is not first:
                    ex["vs_float"] = abs(r.log_Dy - stream_float)
                if err is None:
                    note = note or "no exact reference"
            rows.append(AccuracyRow(1, "lnDy", method, H, None, err, t, n, ex, note))
        rows.extend(_identity_rows(pile, b, H, base, exact_max_H, full_max_H, repeats,
                                   exact_id_times))
    return rows


def _identity_rows(pile, b, H, base, exact_max_H, full_max_H, repeats, exact_id_times):
    rows = []
    if H <= exact_max_H:
        t, n, r = timed(lambda: response_identity(pile, b, "exact"), 1)
        exact_id_times.append((H, t))
        rows.append(AccuracyRow(1, "identity", "exact", H, None, r.relative_error, t, n,
                                dict(base, holds=r.holds, log_cancellation=r.log_cancellation),
                                "reference"))
    else:
        rows.append(AccuracyRow(1, "identity", "exact", H, None, None, None, 0,
                                dict(base, extrapolated_time=_extrapolate(exact_id_times, H)),
                                f"not run: H > exact_max_H = {exact_max_H}"))
    for prec in ("float", "unscaled"):
        if H > full_max_H:
            rows.append(AccuracyRow(1, "identity", prec, H, None, None, None, 0, dict(base),
                                    f"not run: full field above H = {full_max_H}"))
            continue
        with np.errstate(over="ignore", invalid="ignore"):
            t, n, r = timed(lambda: response_identity(pile, b, prec), repeats)
        bound = _EPS * math.exp(min(r.log_cancellation, 700.0))
        rows.append(AccuracyRow(1, "identity", prec, H, None, r.relative_error, t, n,
                                dict(base, log_cancellation=r.log_cancellation,
                                     bound=bound),
                                "eps * cancellation > 1: float cannot check it"
                                if bound > 1 else ""))
    return rows
