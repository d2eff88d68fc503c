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
_HALF_SQRT3 = math.sqrt(3.0) / 2.0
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
def draw_codes(rng, n, p_S, coin, codes):
    """Draw ``n`` uniforms ``u`` from the :class:`numpy.random.Generator`
    ``rng`` (the values and the order of ``rng.random(n)``, bit for bit; the
    generator advances by the same amount) and write each one's class to
    ``codes[:n]`` (int8): 0 if ``u < p_S`` (an S site), 1 if ``p_S <= u <
    coin`` (otherwise R on a tie of the fair coin), 2 if ``u >= coin`` (L).
    The classes are all that :func:`srl_choice` reads of ``u``.  Not
    thread-safe on a generator shared with other threads (no lock taken)."""
    for i in range(n):
        u = rng.random()
        codes[i] = np.int8(u >= p_S) + np.int8(u >= coin)


@jit(inline="always")
def _pulled_load(c, cl, cr, up_v, up_ll, up_lr):
    """The load ``(gx, by)`` of the site in column ``c`` (LL/LR neighbours
    ``cl``, ``cr``) of a top-down build, before its weight: ``up_v[c]`` is the
    V force of the site above it, ``up_lr[cl]`` and ``up_ll[cr]`` the LR and
    LL forces of the two sites resting on it from the sides (0 for absent
    bonds).  The terms are added in the order a top-down sweep pushing each
    site's forces onto its lower neighbours would add them (V first, then
    the lower column first), starting from 0.0: so the sums, rounding and
    signed zeros included, are those of that push formulation."""
    a = up_lr[cl]
    b = up_ll[cr]
    if cl < cr:
        gx = (0.0 + a) - b
        by = ((0.0 - up_v[c]) - 0.5 * a) - 0.5 * b
    else:   # periodic wrap: column cr (0 or 1) is swept before cl
        gx = (0.0 - b) + a
        by = ((0.0 - up_v[c]) - 0.5 * b) - 0.5 * a
    return gx, by


def _packed(s, r, l):
    """Three small table positions (for S, R, L) in one int, 4 bits each."""
    return s | r << 4 | l << 8


# Positions, in the per-site value table (0.0, A, B, -gx, gx) of
# :func:`_build_site`, of the force of each bond of a site in configuration S,
# R, L (an absent bond gets 0.0; the V bond's position is the code itself)
# and of its two stored forces; read by shifts (:func:`_pick`), not from
# arrays, so the selection costs no loads and no branch on the random choice.
_P_LL, _P_LR = _packed(1, 0, 3), _packed(2, 4, 0)
_P_S0, _P_S1 = _packed(1, 1, 2), _packed(2, 4, 3)   # slots: S (LL, LR), R (V, LR), L (V, LL)


@jit(inline="always")
def _pick(packed, cfg):
    """Entry ``cfg`` (0, 1, 2) of a :func:`_packed` triple."""
    return (packed >> (4 * cfg)) & 15


@jit(inline="always")
def _build_site(c, cl, cr, w, q, tie, tie_cfg, up_v, up_ll, up_lr, v):
    """One site of :func:`build_kernel`: its load (:func:`_pulled_load`,
    minus its weight ``w``), its configuration from its code ``q`` and the
    load's ``gx`` (integer arithmetic), its three candidate bond forces (0 for
    absent bonds) picked from the value table ``v`` (5,) = ``(0, A, B, -gx,
    gx)``, ``A = -gy - gx/2``, ``B = -gy + gx/2``, and written over the
    column's entries of ``up_v``, ``up_ll``, ``up_lr`` (they become the forces
    "from above" of the sites below).  Returns ``(cfg, fv, fll, flr)``."""
    gx, by = _pulled_load(c, cl, cr, up_v, up_ll, up_lr)
    gy = by - w
    pos = np.int64(gx > 0.0)
    neg = np.int64(gx < 0.0)
    on_tie = q if tie == 0 else tie_cfg
    cfg = (q != 0) * (pos + 2 * neg + (1 - pos - neg) * on_tie)
    v[1] = -gy - 0.5 * gx   # A
    v[2] = -gy + 0.5 * gx   # B
    v[3] = -gx
    v[4] = gx
    fv = v[cfg]
    fll = v[_pick(_P_LL, cfg)]
    flr = v[_pick(_P_LR, cfg)]
    up_v[c] = fv
    up_ll[c] = fll
    up_lr[c] = flr
    return cfg, fv, fll, flr


@jit
def _build_layer_plain(k, W, codes, w, tie, tie_cfg, up_v, up_ll, up_lr, v, config, forces):
    """Layer ``k`` of :func:`build_kernel` in the plain case (one weight
    ``w``, bonds ``2 i, 2 i + 1``).  Returns its number of tensile forces."""
    n_tensile = 0
    for j in range(W):
        c, cl, cr, _ = sweep_site(j, W, False)
        i = k * W + c
        cfg, fv, fll, flr = _build_site(c, cl, cr, w, np.int64(codes[i]), tie, tie_cfg,
                                        up_v, up_ll, up_lr, v)
        config[i] = cfg
        n_tensile += (fv < 0.0) + (fll < 0.0) + (flr < 0.0)
        forces[2 * i] = v[_pick(_P_S0, cfg)]
        forces[2 * i + 1] = v[_pick(_P_S1, cfg)]
    return n_tensile


@jit
def build_kernel(H, W, codes, extra, first_bond, weight, config, forces, floor_load, tie=0):
    """Top-down S/R/L construction and the 2x2 force solves.

    ``codes`` (N,) int8: the class of each site's uniform (:func:`draw_codes`:
    0 = S, 1/2 = not S, R/L on a tie of the fair coin); ``config`` may be the
    same array (each code is read before its site's configuration replaces
    it).  The rule is :func:`srl_choice`: S if the code is 0, else R if the
    load's ``gx > 0``, L if ``gx < 0``, and on a tie ``gx == 0`` by ``tie``
    (0 = the coin, i.e. the code; 1 = R, 2 = L, 3 = S).  ``extra`` (N,) bool or
    empty (no third bonds); ``first_bond`` (N,) or empty (then ``2 i``).
    ``weight`` (N,) or (1,).  Writes ``config`` (N,), ``forces`` (M,) (the
    third bond of an extra site gets 0: the forces that decide the choice are
    those of the isostatic sub-network) and ``floor_load`` (W, 2), the scaled
    loads passed to the floor.  Returns the number of tensile (negative)
    forces.

    Each site *pulls* its load from the three forces of the sites resting on
    it, kept per column in three rows of width W (:func:`_build_site`): no
    read-modify-write of a load buffer, and the sums are those of pushing
    the forces down site by site in the sweep's order (bit for bit).  The
    configuration is integer arithmetic and the forces are picked from a
    small table by it, so no branch depends on the random choices; the plain
    case (no extra bonds, bonds ``2 i, 2 i + 1``, one weight) has its own
    loop.  O(N) time, O(W) scratch.
    """
    up_v = np.zeros(W)    # per column: the forces of the last site built there
    up_ll = np.zeros(W)
    up_lr = np.zeros(W)
    v = np.zeros(5)
    has_extra = extra.shape[0] > 0
    given_first = first_bond.shape[0] > 0
    per_site_w = weight.shape[0] > 1
    plain = not (has_extra or given_first or per_site_w)
    tie_cfg = 0 if tie == 3 else tie
    n_tensile = 0
    for k in range(H - 1, -1, -1):
        if plain:
            n_tensile += _build_layer_plain(k, W, codes, weight[0], tie, tie_cfg, up_v, up_ll,
                                            up_lr, v, config, forces)
            continue
        for j in range(W):
            c, cl, cr, _ = sweep_site(j, W, False)
            i = k * W + c
            w = weight[i] if per_site_w else weight[0]
            cfg, fv, fll, flr = _build_site(c, cl, cr, w, np.int64(codes[i]), tie, tie_cfg,
                                            up_v, up_ll, up_lr, v)
            config[i] = cfg
            n_tensile += (fv < 0.0) + (fll < 0.0) + (flr < 0.0)
            b0 = first_bond[i] if given_first else 2 * i
            if has_extra and extra[i]:
                forces[b0] = fv
                forces[b0 + 1] = fll
                forces[b0 + 2] = flr
            else:
                forces[b0] = v[_pick(_P_S0, cfg)]
                forces[b0 + 1] = v[_pick(_P_S1, cfg)]
    for c in range(W):   # the floor: layer -1, loaded by layer 0
        if c % 2 == 1:
            gx, by = _pulled_load(c, c - 1, c + 1 if c < W - 1 else 0, up_v, up_ll, up_lr)
        else:            # an even floor site carries the V bond of layer 0 only
            gx, by = 0.0, 0.0 - up_v[c]
        floor_load[c, 0] = gx
        floor_load[c, 1] = by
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
def _solve_site(cfg, xv, yv, xl, yl, xr, yr, dlv, dll, dlr, v):
    """Scaled displacement ``(X, Y)`` of a site from those of its V, LL and LR
    neighbours and the stretches of its bonds: ``E . (u_i - u_j) = dl`` for
    its two support bonds, ``E_V = (0, 1)``, ``E_LL = (1, 1/2)``,
    ``E_LR = (-1, 1/2)``.  The three solves are evaluated into the scratch
    table ``v`` (5,) and one is picked by ``cfg`` (no branch on ``cfg``; each
    is the same arithmetic as alone)."""
    a = dll + xl + 0.5 * yl   # S: = X + Y/2
    b = dlr - xr + 0.5 * yr   # S: = -X + Y/2
    Yv = yv + dlv             # R, L
    v[0] = 0.5 * (a - b)                  # X of S
    v[1] = xr + 0.5 * (Yv - yr) - dlr     # X of R
    v[2] = xl - 0.5 * (Yv - yl) + dll     # X of L
    v[3] = a + b                          # Y of S
    v[4] = Yv                             # Y of R, L
    return v[cfg], v[3 + (cfg != 0)]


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
def lattice_layer(k, W, config, cfg_off, site, direction, dl, prev, cur, v):
    """Scaled displacements of layer ``k`` (into ``cur``) from those of layer
    ``k - 1`` (``prev``) on the perfect lattice; ``config[i - cfg_off]`` is
    the code of site ``i``; ``v`` (5,) scratch (:func:`_solve_site`).
    Returns the largest ``|X|``, ``|Y|`` of the layer (0.0 if all are 0; NaNs
    are skipped), the maximum :func:`finish_layer` computes."""
    m = 0.0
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
                           low[cl, 1], low[cr, 0], low[cr, 1], dlv, dll, dlr, v)
        cur[c, 0] = X
        cur[c, 1] = Y
        m = max(m, abs(X), abs(Y))
    return m


@jit
def close_layer(cur, k, W, e, m, scaled, full, MX, MY, exponent, lsum_y, lsum, lmax_y,
                field, dx, dy):
    """:func:`finish_layer` and :func:`field_layer` in one pass over the layer,
    the same values bit for bit, given the layer's maximum ``m`` (from
    :func:`lattice_layer`): rescale ``cur`` (if ``scaled``), record the
    exponent and the sums, store the mantissas if ``full`` and the physical
    field if ``field``.  Returns the new exponent."""
    mode = 0   # 0: no rescaling, 1: by the power of two f, 2: by ldexp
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
    exponent[k] = e
    simple = -1022 <= e <= 1023
    g = math.ldexp(1.0, e) if simple else 1.0
    sy = 0.0
    sd = 0.0
    my = 0.0
    base = k * W
    for c in range(W):
        x = cur[c, 0]
        y = cur[c, 1]
        if mode == 1:
            x *= f
            y *= f
        elif mode == 2:
            x = math.ldexp(x, -sh)
            y = math.ldexp(y, -sh)
        cur[c, 0] = x
        cur[c, 1] = y
        sy += y * y
        sd += (4.0 / 3.0) * x * x + y * y
        my = max(my, abs(y))
        if full:
            MX[base + c] = x
            MY[base + c] = y
        if field:
            if simple:
                dy[base + c] = y * g
                dx[base + c] = (x * g) / _HALF_SQRT3
            else:
                dy[base + c] = scaled_value(y, e)
                dx[base + c] = scaled_value(x, e) / _HALF_SQRT3
    lsum_y[k] = sy
    lsum[k] = sd
    lmax_y[k] = my
    return e


@jit
def response_layers(k_lo, k_hi, W, config, cfg_off, site, direction, dl, scaled, full, MX, MY,
                    prev, cur, e, exponent, lsum_y, lsum, lmax_y, hist_layer, edges, hpos,
                    hneg, hmisc, dx, dy):
    """Layers ``k_lo .. k_hi - 1`` of the bottom-up response of an isostatic
    perfect-lattice pile (see :func:`response_kernel`).

    ``prev`` (W, 2) holds layer ``k_lo - 1`` in the frame of exponent ``e``
    (zeros for the floor) and, on return, layer ``k_hi - 1``; ``cur`` is
    scratch.  ``config[i - cfg_off]`` is the code of site ``i`` (a block of
    codes).  Layers in ``hist_layer`` are binned into ``hpos``, ``hneg``,
    ``hmisc`` (:func:`bin_layer`; layers below the perturbation are zeros).
    ``dx``, ``dy`` (N,) or empty: if given (``full`` only), each layer's
    physical field is written as soon as its exponent is known
    (:func:`field_layer`, the values of :func:`field_from_mantissas`), which
    saves a second pass over the mantissas; every entry of layers
    ``k_lo .. k_hi - 1`` of ``MX``, ``MY``, ``dx``, ``dy`` is then written
    (+0.0 below the perturbation), so they need no initialisation.
    Returns the exponent of layer ``k_hi - 1``.
    """
    k0 = site // W
    p_in = prev
    n = 0
    v = np.empty(5)
    field = full and dx.shape[0] > 0
    for k in range(k_lo, k_hi):
        if k < k0:
            quiet_layer(k, W, exponent, lsum_y, lsum, lmax_y, hist_layer, hmisc)
            if field:   # the arrays may be uninitialised: a quiet layer is +0.0
                for a in (MX, MY, dx, dy):
                    a[k * W:(k + 1) * W] = 0.0
            continue
        # the floor and the layers below the perturbation are 0: prev is then 0
        m = lattice_layer(k, W, config, cfg_off, site, direction, dl, prev, cur, v)
        e = close_layer(cur, k, W, e, m, scaled, full, MX, MY, exponent, lsum_y, lsum, lmax_y,
                        field, dx, dy)
        bin_chosen(cur, k, W, e, hist_layer, edges, hpos, hneg, hmisc)
        prev, cur = cur, prev
        n += 1
    if n % 2 == 1:
        p_in[:, :] = prev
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
