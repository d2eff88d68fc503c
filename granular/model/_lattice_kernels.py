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

from rigidity.jit import bits_float as _float
from rigidity.jit import float_bits as _bits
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


@jit(inline="always")
def _plain_site(q, a, b, up, wrap, w, tie, tie_cfg):
    """One site of the plain build: :func:`_build_site`'s values (the same
    operations in the same order) with the forces selected by masking their
    bits with the configuration (all-ones or zero masks: exact, signed zeros
    included; no branch and no value table).  ``a``, ``b``, ``up``: the LR
    force of the LL neighbour above, the LL force of the LR neighbour above
    and the V force of the site above; ``wrap``: the periodic seam
    (:func:`_pulled_load`'s other order).  Returns ``(cfg, fv, fll, flr,
    slot0, slot1)``."""
    if wrap:
        gx = (0.0 - b) + a
        by = ((0.0 - up) - 0.5 * b) - 0.5 * a
    else:
        gx = (0.0 + a) - b
        by = ((0.0 - up) - 0.5 * a) - 0.5 * b
    gy = by - w
    pos = np.int64(gx > 0.0)
    neg = np.int64(gx < 0.0)
    on_tie = q if tie == 0 else tie_cfg
    cfg = (q != 0) * (pos + 2 * neg + (1 - pos - neg) * on_tie)
    ia = _bits(-gy - 0.5 * gx)   # A
    ib = _bits(-gy + 0.5 * gx)   # B
    ig = _bits(gx)
    ing = _bits(-gx)
    ms = -np.int64(cfg == 0)
    mr = -np.int64(cfg == 1)
    ml = -np.int64(cfg == 2)
    fv = _float((ia & mr) | (ib & ml))                  # S: +0.0
    fll = _float((ia & ms) | (ing & ml))                # R: +0.0
    flr = _float((ib & ms) | (ig & mr))                 # L: +0.0
    s0 = _float((ia & ~ml) | (ib & ml))                 # slots as _P_S0, _P_S1
    s1 = _float((ib & ms) | (ig & mr) | (ing & ml))
    return cfg, fv, fll, flr, s0, s1


@jit(inline="always")
def _plain_one(config, forces, i, j, jl, jr, wrap, w, tie, tie_cfg, up_v, up_ll, up_lr, left,
               right):
    """Site ``i`` (position ``j`` of its half-layer) of :func:`_plain_half`."""
    cfg, fv, fll, flr, s0, s1 = _plain_site(np.int64(config[i]), left[jl], right[jr], up_v[j],
                                            wrap, w, tie, tie_cfg)
    config[i] = cfg
    up_v[j] = fv
    up_ll[j] = fll
    up_lr[j] = flr
    forces[2 * i] = s0
    forces[2 * i + 1] = s1
    return (fv < 0.0) + (fll < 0.0) + (flr < 0.0)


@jit
def _plain_half(config, forces, base, off, h, w, tie, tie_cfg, up_v, up_ll, up_lr, left, right):
    """One half-layer of the plain build: the sites ``c = 2 j + off`` (``j <
    h``) of the layer whose site 0 is ``base``.  ``up_v``, ``up_ll``,
    ``up_lr`` (h,): the forces of the sites above these columns (replaced by
    theirs); ``left``, ``right``: the LR and LL force rows of the other
    parity, read at ``j - 1 + off`` and ``j + off`` (periodic).  The site on
    the periodic seam (``j = h - 1`` for odd columns, 0 for even) is done
    apart.  Returns the number of tensile forces."""
    n_tensile = 0
    if off == 1:
        for j in range(h - 1):
            n_tensile += _plain_one(config, forces, base + 2 * j + 1, j, j, j + 1, False, w, tie,
                                    tie_cfg, up_v, up_ll, up_lr, left, right)
        n_tensile += _plain_one(config, forces, base + 2 * h - 1, h - 1, h - 1, 0, True, w, tie,
                                tie_cfg, up_v, up_ll, up_lr, left, right)
    else:
        n_tensile += _plain_one(config, forces, base, 0, h - 1, 0, True, w, tie, tie_cfg, up_v,
                                up_ll, up_lr, left, right)
        for j in range(1, h):
            n_tensile += _plain_one(config, forces, base + 2 * j, j, j - 1, j, False, w, tie,
                                    tie_cfg, up_v, up_ll, up_lr, left, right)
    return n_tensile


@jit
def _build_plain(H, W, config, w, tie, tie_cfg, up_v, up_ll, up_lr, forces):
    """The layers of :func:`build_kernel` in the plain case (one weight ``w``,
    bonds ``2 i, 2 i + 1``; the codes are read from ``config`` and replaced
    by the configurations), the forces from above kept in six rows of W / 2
    by column parity (each half-layer reads them at unit stride).  On return
    ``up_v``, ``up_ll``, ``up_lr`` (W,) hold the forces of layer 0 per
    column.  Returns the number of tensile forces."""
    h = W // 2
    rows = np.zeros((6, h))   # V, LL, LR of the even columns, then of the odd ones
    n_tensile = 0
    for k in range(H - 1, -1, -1):
        # odd columns 2 j + 1 first: LL above = even column 2 j, LR above = 2 j + 2
        n_tensile += _plain_half(config, forces, k * W, 1, h, w, tie, tie_cfg, rows[3], rows[4],
                                 rows[5], rows[2], rows[1])
        # then the even ones 2 j: LL above = odd column 2 j - 1, LR above = 2 j + 1
        n_tensile += _plain_half(config, forces, k * W, 0, h, w, tie, tie_cfg, rows[0], rows[1],
                                 rows[2], rows[5], rows[4])
    for j in range(h):
        up_v[2 * j] = rows[0, j]
        up_ll[2 * j] = rows[1, j]
        up_lr[2 * j] = rows[2, j]
        up_v[2 * j + 1] = rows[3, j]
        up_ll[2 * j + 1] = rows[4, j]
        up_lr[2 * j + 1] = rows[5, j]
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
    loops (:func:`_build_plain`: parity-split rows, forces selected by bit
    masks).  O(N) time, O(W) scratch.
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
    if plain:
        if codes.ctypes.data != config.ctypes.data:
            config[:] = codes
        n_tensile = _build_plain(H, W, config, weight[0], tie, tie_cfg, up_v, up_ll, up_lr,
                                 forces)
    for k in range(H - 1, -1, -1):
        if plain:
            break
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
