"""Numba kernels of the bottom-up response of a perfect-lattice isostatic pile
(see :func:`response_kernel`), with the per-layer helpers the actual-geometry
kernels share (:func:`finish_layer`, :func:`bin_layer`, :func:`quiet_layer`)
and the physical field of the mantissas (:func:`field_from_mantissas`).

Conventions as in :mod:`granular.model._lattice_kernels` (scaled coordinates,
site ``i = k W + c``, directions ``0 = V``, ``1 = LL``, ``2 = LR``,
configurations ``0 = S``, ``1 = R``, ``2 = L``).  Inside the lattice
propagation a layer is held split by column parity: four rows of ``W / 2``
(``X``, ``Y`` of the even columns, then of the odd ones), so that each half
of the upward sweep (:mod:`granular.model.sweep`: even columns, then odd)
reads its neighbours at unit stride and compiles to vector instructions.
"""

from __future__ import annotations

import math

import numpy as np

from rigidity.jit import jit

__all__ = ["response_kernel", "response_layers", "field_from_mantissas", "scaled_value",
           "finish_layer", "bin_layer", "bin_chosen", "quiet_layer"]

_HALF_SQRT3 = math.sqrt(3.0) / 2.0


@jit(inline="always")
def _solve(q, xv, yv, xl, yl, xr, yr, dlv, dll, dlr):
    """Scaled displacement ``(X, Y)`` of a site of configuration ``q`` from
    those of its V, LL and LR neighbours and the stretches of its bonds:
    ``E . (u_i - u_j) = dl`` for its two support bonds, ``E_V = (0, 1)``,
    ``E_LL = (1, 1/2)``, ``E_LR = (-1, 1/2)``.  The three solves are all
    evaluated and one is selected (no branch on ``q`` once vectorised)."""
    a = dll + xl + 0.5 * yl   # S: = X + Y/2
    b = dlr - xr + 0.5 * yr   # S: = -X + Y/2
    Yv = yv + dlv             # R, L
    x_s = 0.5 * (a - b)
    x_r = xr + 0.5 * (Yv - yr) - dlr
    x_l = xl - 0.5 * (Yv - yl) + dll
    y_s = a + b
    return (x_s if q == 0 else (x_r if q == 1 else x_l)), (y_s if q == 0 else Yv)


@jit(inline="always")
def _stretch(j, js, d, dl):
    """The stretches ``(dlv, dll, dlr)`` of the site at position ``j`` of a
    half-layer: ``dl`` on direction ``d`` if ``j == js``, else 0.0."""
    on = j == js
    return ((dl if on and d == 0 else 0.0), (dl if on and d == 1 else 0.0),
            (dl if on and d == 2 else 0.0))


@jit(inline="always")
def _amax4(a, b, c, d, m):
    """``max(m, |a|, |b|, |c|, |d|)``, NaNs skipped (``m`` not NaN)."""
    return max(m, abs(a), abs(b), abs(c), abs(d))


@jit
def lattice_halves(config, base, h, js_even, js_odd, d, dl, pex, pey, pox, poy,
                   cex, cey, cox, coy, mrow):
    """One layer of the upward sweep on the parity-split rows: the even
    columns from the layer below (``p..``), then the odd ones from the layer
    below and the even columns just computed (``c..``).  Column ``c = 2 j``
    (even) or ``2 j + 1`` (odd) has code ``config[base + c]``; ``js_even``,
    ``js_odd``: the position of the stretched site in its half (-1: none),
    stretched by ``dl`` along ``d``.  ``mrow`` (h,) receives, per ``j``, the
    largest ``|X|``, ``|Y|`` of columns ``2 j`` and ``2 j + 1``."""
    # even columns 2 j: V = p_e[j], LL = p_o[j - 1] (periodic), LR = p_o[j]
    dv, dll_, dlr_ = _stretch(0, js_even, d, dl)
    x, y = _solve(config[base], pex[0], pey[0], pox[h - 1], poy[h - 1], pox[0], poy[0],
                  dv, dll_, dlr_)
    cex[0] = x
    cey[0] = y
    for j in range(1, h):
        dv, dll_, dlr_ = _stretch(j, js_even, d, dl)
        x, y = _solve(config[base + 2 * j], pex[j], pey[j], pox[j - 1], poy[j - 1], pox[j],
                      poy[j], dv, dll_, dlr_)
        cex[j] = x
        cey[j] = y
    # odd columns 2 j + 1: V = p_o[j], LL = c_e[j], LR = c_e[j + 1] (periodic)
    for j in range(h - 1):
        dv, dll_, dlr_ = _stretch(j, js_odd, d, dl)
        x, y = _solve(config[base + 2 * j + 1], pox[j], poy[j], cex[j], cey[j], cex[j + 1],
                      cey[j + 1], dv, dll_, dlr_)
        cox[j] = x
        coy[j] = y
        mrow[j] = _amax4(cex[j], cey[j], x, y, 0.0)
    j = h - 1
    dv, dll_, dlr_ = _stretch(j, js_odd, d, dl)
    x, y = _solve(config[base + 2 * j + 1], pox[j], poy[j], cex[j], cey[j], cex[0], cey[0],
                  dv, dll_, dlr_)
    cox[j] = x
    coy[j] = y
    mrow[j] = _amax4(cex[j], cey[j], x, y, 0.0)


@jit
def _row_max(mrow, h):
    """``max(0, mrow)`` with four independent running maxima (the maximum
    does not depend on the order: NaNs never enter, as in :func:`_amax4`)."""
    m0 = m1 = m2 = m3 = 0.0
    j = 0
    while j + 4 <= h:
        m0 = max(m0, mrow[j])
        m1 = max(m1, mrow[j + 1])
        m2 = max(m2, mrow[j + 2])
        m3 = max(m3, mrow[j + 3])
        j += 4
    while j < h:
        m0 = max(m0, mrow[j])
        j += 1
    return max(m0, m1, m2, m3)


@jit
def _scale_rows(cex, cey, cox, coy, h, mode, f, sh):
    """Rescale the four rows: by the power of two ``f`` (``mode`` 1, the
    product is exact or the correct rounding into the subnormals) or by
    ``ldexp(., -sh)`` (``mode`` 2)."""
    if mode == 1:
        for j in range(h):
            cex[j] *= f
            cey[j] *= f
            cox[j] *= f
            coy[j] *= f
    elif mode == 2:
        for j in range(h):
            cex[j] = math.ldexp(cex[j], -sh)
            cey[j] = math.ldexp(cey[j], -sh)
            cox[j] = math.ldexp(cox[j], -sh)
            coy[j] = math.ldexp(coy[j], -sh)


@jit
def _layer_sums(cex, cey, cox, coy, h):
    """``(sum Y^2, sum 4/3 X^2 + Y^2, max |Y|)`` over the layer's columns in
    their natural order (even ``2 j``, then odd ``2 j + 1``)."""
    sy = 0.0
    sd = 0.0
    my = 0.0
    for j in range(h):
        x = cex[j]
        y = cey[j]
        sy += y * y
        sd += (4.0 / 3.0) * x * x + y * y
        my = max(my, abs(y))
        x = cox[j]
        y = coy[j]
        sy += y * y
        sd += (4.0 / 3.0) * x * x + y * y
        my = max(my, abs(y))
    return sy, sd, my


@jit
def _interleave(ev, od, h, out, base):
    """``out[base + 2 j] = ev[j]``, ``out[base + 2 j + 1] = od[j]``."""
    for j in range(h):
        out[base + 2 * j] = ev[j]
        out[base + 2 * j + 1] = od[j]


@jit
def _interleave_scaled(ev, od, h, g, out, base):
    """:func:`_interleave` of ``v * g`` (``g`` a power of two)."""
    for j in range(h):
        out[base + 2 * j] = ev[j] * g
        out[base + 2 * j + 1] = od[j] * g


@jit
def _interleave_divided(ev, od, h, g, div, out, base, te, to):
    """:func:`_interleave` of ``(v * g) / div``: the divisions first, at unit
    stride into the scratch rows ``te``, ``to`` (h,) (they vectorise there),
    then the copies."""
    for j in range(h):
        te[j] = (ev[j] * g) / div
        to[j] = (od[j] * g) / div
    _interleave(te, to, h, out, base)


@jit
def _store_rows(cex, cey, cox, coy, h, base, MX, MY, field, e, dx, dy, te, to):
    """Interleave the rows into the mantissas ``MX``, ``MY`` from ``base`` on
    and, if ``field``, the physical field (:func:`field_layer`'s values: ``y
    2**e``, ``(x 2**e) / (sqrt(3)/2)``); ``te``, ``to`` (h,) scratch."""
    _interleave(cex, cox, h, MX, base)
    _interleave(cey, coy, h, MY, base)
    if not field:
        return
    if -1022 <= e <= 1023:
        g = math.ldexp(1.0, e)
        _interleave_scaled(cey, coy, h, g, dy, base)
        _interleave_divided(cex, cox, h, g, _HALF_SQRT3, dx, base, te, to)
    else:
        for j in range(h):
            dy[base + 2 * j] = scaled_value(cey[j], e)
            dx[base + 2 * j] = scaled_value(cex[j], e) / _HALF_SQRT3
            dy[base + 2 * j + 1] = scaled_value(coy[j], e)
            dx[base + 2 * j + 1] = scaled_value(cox[j], e) / _HALF_SQRT3


@jit
def _bin_rows(k, W, e, cey, coy, ybuf, hist_layer, edges, hpos, hneg, hmisc):
    """Bin layer ``k`` (``Y`` rows, exponent ``e``) into every histogram row
    ``j`` with ``hist_layer[j] == k`` (:func:`bin_layer`, natural order)."""
    filled = False
    for j in range(hist_layer.shape[0]):
        if hist_layer[j] == k:
            if not filled:
                for i in range(W // 2):
                    ybuf[2 * i] = cey[i]
                    ybuf[2 * i + 1] = coy[i]
                filled = True
            bin_layer(ybuf, e, edges, j, hpos, hneg, hmisc)


@jit
def response_layers(k_lo, k_hi, W, config, cfg_off, site, direction, dl, scaled, full, MX, MY,
                    prev, cur, e, exponent, lsum_y, lsum, lmax_y, hist_layer, edges, hpos,
                    hneg, hmisc, dx, dy):
    """Layers ``k_lo .. k_hi - 1`` of the bottom-up response of an isostatic
    perfect-lattice pile (see :func:`response_kernel`).

    ``prev`` (W, 2) holds layer ``k_lo - 1`` in the frame of exponent ``e``
    (zeros for the floor) and, on return, layer ``k_hi - 1``; ``cur`` (W, 2)
    is unused (kept for the callers' layout).  ``config[i - cfg_off]`` is the
    code of site ``i`` (a block of codes).  Layers in ``hist_layer`` are
    binned into ``hpos``, ``hneg``, ``hmisc`` (:func:`bin_layer`; layers below
    the perturbation are zeros).  ``dx``, ``dy`` (N,) or empty: if given
    (``full`` only), each layer's physical field is written as soon as its
    exponent is known (the values of :func:`field_from_mantissas`); every
    entry of layers ``k_lo .. k_hi - 1`` of ``MX``, ``MY``, ``dx``, ``dy`` is
    then written (+0.0 below the perturbation), so they need no
    initialisation.  Returns the exponent of layer ``k_hi - 1``.

    Per layer: the sweep on parity-split rows (:func:`lattice_halves`), the
    layer maximum, the rescaling by a power of two, the mantissas and the
    field (vectorisable passes), the sums in column order (one serial pass).
    """
    k0 = site // W
    h = W // 2
    rows = np.empty((8, h))   # p_ex, p_ey, p_ox, p_oy, c_ex, c_ey, c_ox, c_oy
    mrow = np.empty(h)
    ybuf = np.empty(W)
    te = np.empty(h)   # scratch of the field's divisions
    to = np.empty(h)
    for j in range(h):
        rows[0, j] = prev[2 * j, 0]
        rows[1, j] = prev[2 * j, 1]
        rows[2, j] = prev[2 * j + 1, 0]
        rows[3, j] = prev[2 * j + 1, 1]
    p = 0   # rows p .. p + 3 hold the layer below
    field = full and dx.shape[0] > 0
    sc = site - k0 * W
    for k in range(k_lo, k_hi):
        if k < k0:
            quiet_layer(k, W, exponent, lsum_y, lsum, lmax_y, hist_layer, hmisc)
            if field:   # the arrays may be uninitialised: a quiet layer is +0.0
                for a in (MX, MY, dx, dy):
                    a[k * W:(k + 1) * W] = 0.0
            continue
        # the floor and the layers below the perturbation are 0: prev is then 0
        js_e = sc // 2 if k == k0 and sc % 2 == 0 else -1
        js_o = sc // 2 if k == k0 and sc % 2 == 1 else -1
        q = 4 - p
        cex, cey, cox, coy = rows[q], rows[q + 1], rows[q + 2], rows[q + 3]
        lattice_halves(config, k * W - cfg_off, h, js_e, js_o, direction, dl, rows[p],
                       rows[p + 1], rows[p + 2], rows[p + 3], cex, cey, cox, coy, mrow)
        m = _row_max(mrow, h)
        mode = 0
        sh = 0
        f = 1.0
        if scaled and m > 0.0:
            sh = math.frexp(m)[1]
            if -1000 < sh < 1000:   # a power of two: the product is ldexp, rounding included
                f = math.ldexp(1.0, -sh)
                mode = 1
            else:
                mode = 2
            e += sh
            _scale_rows(cex, cey, cox, coy, h, mode, f, sh)
        exponent[k] = e
        sy, sd, my = _layer_sums(cex, cey, cox, coy, h)
        lsum_y[k] = sy
        lsum[k] = sd
        lmax_y[k] = my
        if full:
            _store_rows(cex, cey, cox, coy, h, k * W, MX, MY, field, e, dx, dy, te, to)
        if hist_layer.shape[0] > 0:
            _bin_rows(k, W, e, cey, coy, ybuf, hist_layer, edges, hpos, hneg, hmisc)
        p = q
    for j in range(h):
        prev[2 * j, 0] = rows[p, j]
        prev[2 * j, 1] = rows[p + 1, j]
        prev[2 * j + 1, 0] = rows[p + 2, j]
        prev[2 * j + 1, 1] = rows[p + 3, j]
    return e


@jit
def response_kernel(H, W, config, site, direction, dl, scaled, full, MX, MY, exponent,
                    lsum_y, lsum, lmax_y, hist_layer, edges, hpos, hneg, hmisc, dx, dy):
    """Bottom-up induced displacements of an isostatic pile (O(N) time).

    Bond ``(site, direction)`` is stretched by ``dl``.  Each site's two
    support bonds fix its scaled displacement ``(X, Y)`` from those of their
    lower ends: with ``E`` the scaled unit vector from the lower end up,
    ``E . (u_i - u_j) = dl_b``, ``E_V = (0, 1)``, ``E_LL = (1, 1/2)``,
    ``E_LR = (-1, 1/2)``.

    Scaling: the values of layer ``k`` are mantissas times ``2**exponent[k]``.
    A layer is computed in the frame of the layer below, then (if ``scaled``)
    divided by the power of two that brings its largest entry into
    ``[0.5, 1)``: exact in binary floating point (no rounding, except for
    entries that fall below 2^-1022 of their layer's maximum and become
    subnormal), so the result equals plain float64 wherever the latter does
    not overflow.
    Layers below the perturbed site are zero with exponent 0.

    ``full``: mantissas are written to ``MX``, ``MY`` (N,); otherwise only two
    rolling layers of width W are kept.  Per layer ``k`` (always): ``lsum_y[k]
    = sum MY^2``, ``lsum[k] = sum (4/3 MX^2 + MY^2)`` (physical ``|du|^2``:
    ``dx = X / (sqrt(3)/2)``) and ``lmax_y[k] = max |MY|``, all in the layer's
    own frame.  P_h: the layers ``hist_layer`` (n_h,) are binned on the fly
    (:func:`bin_layer`, ``edges`` in ``ln |dy|``; empty arrays: none).
    ``dx``, ``dy`` (N,) or empty (``full`` only): the physical field of
    :func:`field_from_mantissas`, written layer by layer; then ``MX``, ``MY``,
    ``dx``, ``dy`` need no initialisation (entries from ``H W`` on, the
    floor, are not written).
    """
    prev = np.zeros((W, 2))
    cur = np.zeros((W, 2))
    return response_layers(0, H, W, config, 0, site, direction, dl, scaled, full, MX, MY,
                           prev, cur, 0, exponent, lsum_y, lsum, lmax_y, hist_layer, edges,
                           hpos, hneg, hmisc, dx, dy)


@jit
def finish_layer(cur, k, W, e, scaled, full, MX, MY, exponent, lsum_y, lsum, lmax_y):
    """Close layer ``k`` of a bottom-up response: rescale ``cur`` by the power
    of two that brings its largest entry into [0.5, 1) (if ``scaled``), record
    the layer's exponent and its sums (``sum Y^2``, ``sum 4/3 X^2 + Y^2``,
    ``max |Y|``), store the field if ``full``.  Returns the new exponent."""
    m = 0.0
    for c in range(W):
        m = max(m, abs(cur[c, 0]), abs(cur[c, 1]))
    if scaled and m > 0.0:
        sh = math.frexp(m)[1]
        if -1000 < sh < 1000:   # a power of two: the product is ldexp, rounding included
            f = math.ldexp(1.0, -sh)
            for c in range(W):
                cur[c, 0] *= f
                cur[c, 1] *= f
        else:
            for c in range(W):
                cur[c, 0] = math.ldexp(cur[c, 0], -sh)
                cur[c, 1] = math.ldexp(cur[c, 1], -sh)
        e += sh
    exponent[k] = e
    sy = 0.0
    sd = 0.0
    my = 0.0
    for c in range(W):
        x = cur[c, 0]
        y = cur[c, 1]
        sy += y * y
        sd += (4.0 / 3.0) * x * x + y * y
        my = max(my, abs(y))
        if full:
            MX[k * W + c] = x
            MY[k * W + c] = y
    lsum_y[k] = sy
    lsum[k] = sd
    lmax_y[k] = my
    return e


@jit
def bin_layer(m, e, edges, j, hpos, hneg, hmisc):
    """Add the values ``m[c] * 2**e`` (``m`` the mantissas of one layer) to
    row ``j`` of a histogram log-binned in ``ln |dy|``.

    ``ln |dy|`` is ``log(|ldexp(m, e)|)`` when ``-1000 < e < 1000`` (exact
    and finite), else ``log(|m|) + e ln 2``.  Bins of ``edges`` are
    half-open ``[a, b)`` except the last, ``[a, b]``.  ``hpos``/``hneg``
    (n_h, n_bins) count ``dy > 0``/``dy < 0``; ``hmisc`` (n_h, 6) counts
    exact zeros, below the first edge (+, -), above the last edge (+, -) and
    non-finite values (NaN, +-inf, or ``ln |dy| = +inf``).
    """
    nb = edges.shape[0] - 1
    lo = edges[0]
    hi = edges[nb]
    small = -1000 < e < 1000
    ln2e = e * math.log(2.0)
    for c in range(m.shape[0]):
        x = m[c]
        if not math.isfinite(x):
            hmisc[j, 5] += 1
            continue
        if x == 0.0:
            hmisc[j, 0] += 1
            continue
        if small:
            v = abs(math.ldexp(x, e))
            lg = math.log(v) if v > 0.0 else -math.inf
        else:
            lg = math.log(abs(x)) + ln2e
        if lg == math.inf:
            hmisc[j, 5] += 1
            continue
        col = 0 if x > 0.0 else 1
        if lg < lo:
            hmisc[j, 1 + col] += 1
        elif lg > hi:
            hmisc[j, 3 + col] += 1
        else:
            if lg == hi:
                b = nb - 1
            else:   # the last edge <= lg: numpy.searchsorted(edges, lg, "right") - 1
                a = 0
                z = nb
                while z - a > 1:
                    mid = (a + z) // 2
                    if edges[mid] <= lg:
                        a = mid
                    else:
                        z = mid
                b = a
            if col == 0:
                hpos[j, b] += 1
            else:
                hneg[j, b] += 1


@jit
def bin_chosen(cur, k, W, e, hist_layer, edges, hpos, hneg, hmisc):
    """Bin ``cur[:, 1]`` (layer ``k``, exponent ``e``) into every histogram row
    ``j`` with ``hist_layer[j] == k``."""
    for j in range(hist_layer.shape[0]):
        if hist_layer[j] == k:
            bin_layer(cur[:, 1], e, edges, j, hpos, hneg, hmisc)


@jit
def quiet_layer(k, W, exponent, lsum_y, lsum, lmax_y, hist_layer, hmisc):
    """Summaries of a layer ``k`` below the perturbation (it does not move):
    zero sums, exponent 0, and its ``W`` sites counted as zeros (``hmisc[j,
    0]``) in every histogram ``j`` of that layer."""
    exponent[k] = 0
    lsum_y[k] = 0.0
    lsum[k] = 0.0
    lmax_y[k] = 0.0
    for j in range(hist_layer.shape[0]):
        if hist_layer[j] == k:
            hmisc[j, 0] += W


@jit
def scaled_value(m, e):
    """``m * 2**e`` correctly rounded (numpy's ``ldexp``, overflow to
    ``+-inf``): one multiplication by the power of two when ``-1022 <= e <=
    1023`` (exact, or one rounding into the subnormals, as ``ldexp``); for
    ``e > 1023`` exact steps of ``2**1023`` first (a product that overflows is
    inf, as is the result); for ``e < -1022`` :func:`math.ldexp` itself."""
    if -1022 <= e <= 1023:
        return m * math.ldexp(1.0, e)
    if e < -1022:
        return math.ldexp(m, e)
    v = m
    r = e
    while r > 1023 and math.isfinite(v):
        v *= math.ldexp(1.0, 1023)   # exact while finite
        r -= 1023
    return v * math.ldexp(1.0, r) if math.isfinite(v) else v


@jit
def field_layer(k, W, MX, MY, e, dx, dy, half_sqrt3):
    """Physical displacements of layer ``k`` from its mantissas (exponent
    ``e``): ``dy[i] = MY[i] * 2**e`` and ``dx[i] = (MX[i] * 2**e) /
    half_sqrt3`` for ``i = k W .. k W + W - 1`` (:func:`scaled_value`;
    bit-identical to ``numpy.ldexp`` followed by the division).  O(W)."""
    simple = -1022 <= e <= 1023
    f = math.ldexp(1.0, e) if simple else 1.0
    for i in range(k * W, (k + 1) * W):
        if simple:
            dy[i] = MY[i] * f
            dx[i] = (MX[i] * f) / half_sqrt3
        else:
            dy[i] = scaled_value(MY[i], e)
            dx[i] = scaled_value(MX[i], e) / half_sqrt3


@jit
def field_from_mantissas(H, W, MX, MY, exponent, dx, dy, half_sqrt3):
    """Physical displacements of the pile sites from the mantissas of a
    full-field response: :func:`field_layer` for every layer ``k`` with
    exponent ``exponent[k]``.  One pass, O(H W); floor entries untouched."""
    for k in range(H):
        field_layer(k, W, MX, MY, exponent[k], dx, dy, half_sqrt3)
