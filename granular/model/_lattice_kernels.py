"""Numba kernels of the triangular pile (see :mod:`granular.model.pile` for the model).

Every kernel takes arrays and scalars only.  Conventions (scaled coordinates
``X = x / (sqrt(3)/2)``, ``Y = y``; site ``i = k W + c`` in layer ``k`` and
column ``c`` at half-level ``t = 2k + (c mod 2)``; floor site ``H W + c``):

* directions ``0 = V``, ``1 = LL``, ``2 = LR`` from a site to its lower
  neighbours, scaled vectors ``(0, -1)``, ``(-1, -1/2)``, ``(+1, -1/2)``;
* configurations ``0 = S = {LL, LR}``, ``1 = R = {V, LR}``, ``2 = L = {V, LL}``;
  an ``extra`` site holds all three bonds (in the order V, LL, LR);
* forces in "scaled force" units ``G = (F_x / (sqrt(3)/2), F_y)``, in which
  bond forces (compression positive) are the physical ones.
"""

from __future__ import annotations

import math

import numpy as np

from rigidity.jit import jit

from .sweep import sweep_site

S, R, L = 0, 1, 2
V, LL, LR = 0, 1, 2


@jit
def lower_site(i, d, H, W):
    """Index of the lower neighbour of site ``i`` in direction ``d``."""
    k = i // W
    c = i - k * W
    if d == 0:
        return H * W + c if k == 0 else i - W
    c2 = (c - 1 + W) % W if d == 1 else (c + 1) % W
    if c % 2 == 1:
        return k * W + c2
    return H * W + c2 if k == 0 else (k - 1) * W + c2


@jit
def bond_slot(cfg, is_extra, d):
    """Position of the bond of direction ``d`` among the site's bonds (-1: absent)."""
    if is_extra:
        return d
    if cfg == 0:
        return -1 if d == 0 else d - 1
    if cfg == 1:
        return 0 if d == 0 else (1 if d == 2 else -1)
    return 0 if d == 0 else (1 if d == 1 else -1)


@jit
def srl_choice(u, gx, p_S, coin, tie=0):
    """The S/R/L rule for one site: S (0) if ``u < p_S``, else R (1) if the
    load's ``gx > 0``, L (2) if ``gx < 0``, and on a tie (``gx == 0``) by
    ``tie``: 0 = fair coin (R if ``u < coin``, ``coin = p_S + (1 - p_S) / 2``,
    else L), 1 = always R, 2 = always L, 3 = always S."""
    if u < p_S:
        return 0
    if gx > 0.0:
        return 1
    if gx < 0.0:
        return 2
    if tie == 0:
        return 1 if u < coin else 2
    return 0 if tie == 3 else tie


@jit
def build_kernel(H, W, u, p_S, extra, first_bond, weight, config, forces, floor_load, tie=0):
    """Top-down S/R/L construction and the 2x2 force solves.

    ``u`` (N,): one uniform per site (S if ``u < p_S``; otherwise the fair
    coin of a tie is R if ``u < p_S + (1 - p_S) / 2``); ``tie`` the rule of a
    tie ``F_x == 0`` (see :func:`srl_choice`; 0, the coin, by default).  ``extra`` (N,) bool or
    empty (no third bonds); ``first_bond`` (N,) or empty (then ``2 i``).
    ``weight`` (N,) or (1,).  Writes ``config`` (N,), ``forces`` (M,) (the
    third bond of an extra site gets 0: the forces that decide the choice are
    those of the isostatic sub-network) and ``floor_load`` (W, 2), the scaled
    loads passed to the floor.  Loads live in a rolling two-layer buffer.
    Returns the number of tensile (negative) forces.
    """
    buf = np.zeros((2, W, 2))
    has_extra = extra.shape[0] > 0
    given_first = first_bond.shape[0] > 0
    per_site_w = weight.shape[0] > 1
    coin = p_S + 0.5 * (1.0 - p_S)
    n_tensile = 0
    for k in range(H - 1, -1, -1):
        row = k % 2
        low = (k + 1) % 2  # buffer of layer k - 1 (floor when k == 0)
        for j in range(W):
            c, cl, cr, below = sweep_site(j, W, False)
            i = k * W + c
            w = weight[i] if per_site_w else weight[0]
            gx = buf[row, c, 0]
            gy = buf[row, c, 1] - w
            cfg = srl_choice(u[i], gx, p_S, coin, tie)
            config[i] = cfg
            # the three candidate forces, selected without branching on cfg
            # (absent bonds get +0.0; the LR push of an absent bond adds -0.0:
            # both leave every buffer entry, signed zeros included, unchanged)
            A = -gy - 0.5 * gx
            B = -gy + 0.5 * gx
            fv = 0.0 if cfg == 0 else (A if cfg == 1 else B)
            fll = A if cfg == 0 else (0.0 if cfg == 1 else -gx)
            flr = B if cfg == 0 else (gx if cfg == 1 else 0.0)
            rll = low if below else row  # layer of the LL/LR neighbours
            buf[low, c, 1] -= fv
            buf[rll, cl, 0] -= fll
            buf[rll, cl, 1] -= 0.5 * fll
            buf[rll, cr, 0] += flr if cfg != 2 else -0.0
            buf[rll, cr, 1] -= 0.5 * flr
            n_tensile += (fv < 0.0) + (fll < 0.0) + (flr < 0.0)
            b0 = first_bond[i] if given_first else 2 * i
            if has_extra and extra[i]:
                forces[b0] = fv
                forces[b0 + 1] = fll
                forces[b0 + 2] = flr
            else:   # slots: S = (LL, LR), R = (V, LR), L = (V, LL)
                forces[b0] = fll if cfg == 0 else fv
                forces[b0 + 1] = fll if cfg == 2 else flr
        if k > 0:
            buf[row, :, :] = 0.0
    floor_load[:, :] = buf[1, :, :]
    return n_tensile


@jit
def bonds_kernel(H, W, config, extra, first_bond, ends):
    """Bond ends ``(upper, lower)`` in bond order (site order, then V, LL, LR)."""
    has_extra = extra.shape[0] > 0
    for i in range(H * W):
        ex = has_extra and extra[i]
        b0 = first_bond[i] if first_bond.shape[0] > 0 else 2 * i
        for d in range(3):
            s = bond_slot(config[i], ex, d)
            if s >= 0:
                ends[b0 + s, 0] = i
                ends[b0 + s, 1] = lower_site(i, d, H, W)


@jit
def _solve_site(cfg, xv, yv, xl, yl, xr, yr, dlv, dll, dlr):
    """Scaled displacement ``(X, Y)`` of a site from those of its V, LL and LR
    neighbours and the stretches of its bonds: ``E . (u_i - u_j) = dl`` for
    its two support bonds, ``E_V = (0, 1)``, ``E_LL = (1, 1/2)``,
    ``E_LR = (-1, 1/2)``.  The three solves are evaluated and one is
    selected (no branch on ``cfg``; each is the same arithmetic as alone)."""
    a = dll + xl + 0.5 * yl   # S: = X + Y/2
    b = dlr - xr + 0.5 * yr   # S: = -X + Y/2
    Yv = yv + dlv             # R, L
    Xs = 0.5 * (a - b)
    Xr = xr + 0.5 * (Yv - yr) - dlr
    Xl = xl - 0.5 * (Yv - yl) + dll
    X = Xs if cfg == 0 else (Xr if cfg == 1 else Xl)
    Y = a + b if cfg == 0 else Yv
    return X, Y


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
def lattice_layer(k, W, config, cfg_off, site, direction, dl, prev, cur):
    """Scaled displacements of layer ``k`` (into ``cur``) from those of layer
    ``k - 1`` (``prev``) on the perfect lattice; ``config[i - cfg_off]`` is
    the code of site ``i``."""
    for j in range(W):
        c, cl, cr, below = sweep_site(j, W, True)
        low = prev if below else cur  # holder of the LL/LR neighbours
        i = k * W + c
        dlv = dll = dlr = 0.0
        if i == site:
            if direction == 0:
                dlv = dl
            elif direction == 1:
                dll = dl
            else:
                dlr = dl
        X, Y = _solve_site(config[i - cfg_off], prev[c, 0], prev[c, 1], low[cl, 0],
                           low[cl, 1], low[cr, 0], low[cr, 1], dlv, dll, dlr)
        cur[c, 0] = X
        cur[c, 1] = Y


@jit
def response_layers(k_lo, k_hi, W, config, cfg_off, site, direction, dl, scaled, full, MX, MY,
                    prev, cur, e, exponent, lsum_y, lsum, lmax_y, hist_layer, edges, hpos,
                    hneg, hmisc):
    """Layers ``k_lo .. k_hi - 1`` of the bottom-up response of an isostatic
    perfect-lattice pile (see :func:`response_kernel`).

    ``prev`` (W, 2) holds layer ``k_lo - 1`` in the frame of exponent ``e``
    (zeros for the floor) and, on return, layer ``k_hi - 1``; ``cur`` is
    scratch.  ``config[i - cfg_off]`` is the code of site ``i`` (a block of
    codes).  Layers in ``hist_layer`` are binned into ``hpos``, ``hneg``,
    ``hmisc`` (:func:`bin_layer`; layers below the perturbation are zeros).
    Returns the exponent of layer ``k_hi - 1``.
    """
    k0 = site // W
    p_in = prev
    n = 0
    for k in range(k_lo, k_hi):
        if k < k0:
            quiet_layer(k, W, exponent, lsum_y, lsum, lmax_y, hist_layer, hmisc)
            continue
        # the floor and the layers below the perturbation are 0: prev is then 0
        lattice_layer(k, W, config, cfg_off, site, direction, dl, prev, cur)
        e = finish_layer(cur, k, W, e, scaled, full, MX, MY, exponent, lsum_y, lsum, lmax_y)
        bin_chosen(cur, k, W, e, hist_layer, edges, hpos, hneg, hmisc)
        prev, cur = cur, prev
        n += 1
    if n % 2 == 1:
        p_in[:, :] = prev
    return e


@jit
def response_kernel(H, W, config, site, direction, dl, scaled, full, MX, MY, exponent,
                    lsum_y, lsum, lmax_y, hist_layer, edges, hpos, hneg, hmisc):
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
    """
    prev = np.zeros((W, 2))
    cur = np.zeros((W, 2))
    return response_layers(0, H, W, config, 0, site, direction, dl, scaled, full, MX, MY,
                           prev, cur, 0, exponent, lsum_y, lsum, lmax_y, hist_layer, edges,
                           hpos, hneg, hmisc)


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
def field_from_mantissas(H, W, MX, MY, exponent, dx, dy, half_sqrt3):
    """Physical displacements of the pile sites from the mantissas of a
    full-field response: ``dy[i] = MY[i] * 2**exponent[k]`` and ``dx[i] =
    (MX[i] * 2**exponent[k]) / half_sqrt3`` for every site ``i = k W + c`` of
    layer ``k`` (:func:`scaled_value`; bit-identical to ``numpy.ldexp``
    followed by the division).  One pass, O(H W); floor entries untouched."""
    for k in range(H):
        e = exponent[k]
        simple = -1022 <= e <= 1023
        f = math.ldexp(1.0, e) if simple else 1.0
        for i in range(k * W, (k + 1) * W):
            if simple:
                dy[i] = MY[i] * f
                dx[i] = (MX[i] * f) / half_sqrt3
            else:
                dy[i] = scaled_value(MY[i], e)
                dx[i] = scaled_value(MX[i], e) / half_sqrt3
