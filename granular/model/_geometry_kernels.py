"""Numba kernels of the triangular pile at *actual* (generic) geometry.

Same site, bond and buffer conventions as :mod:`granular.model._lattice_kernels`, but
the bond vectors come from the site positions ``P`` (shape ``(n_sites, 2)``,
pile sites then floor) in scaled coordinates ``X = x / (sqrt(3)/2)``,
``Y = y``, periodic in ``X`` with period ``W``.  The scaled unit vector of a
bond from ``i`` down to ``j`` is ``a = (dX, dY) / |d|`` with the physical
length ``|d| = sqrt(3/4 dX^2 + dY^2)``.  It serves twice:

* forces, in scaled force units ``G = (F_x / (sqrt(3)/2), F_y)``: a bond of
  force ``f`` (compression positive) pushes its lower end by ``f a``;
* displacements, in scaled units ``U = ((sqrt(3)/2) u_x, u_y)``: the
  stretch of the bond is ``-a . (U_i - U_j)``.

On the perfect lattice ``a`` is exactly ``(0, -1)`` or ``(+-1, -1/2)``
(``|d| = sqrt(1.0) = 1``) and every determinant is exactly 1, so these
kernels then reproduce :mod:`granular.model._lattice_kernels` bit for bit while the
values stay below 2^53.
"""

from __future__ import annotations

import math

import numpy as np

from rigidity.jit import jit

from ._lattice_kernels import bond_slot, lower_site, srl_choice
from ._lattice_response import bin_chosen, finish_layer, quiet_layer
from .sweep import sweep_site


@jit
def unit_down(P, i, j, W):
    """Scaled unit vector from site ``i`` to its lower neighbour ``j``."""
    dX = P[j, 0] - P[i, 0]
    if dX > 0.5 * W:
        dX -= W
    elif dX < -0.5 * W:
        dX += W
    dY = P[j, 1] - P[i, 1]
    n = math.sqrt(0.75 * dX * dX + dY * dY)
    return dX / n, dY / n


@jit
def _supports(cfg):
    if cfg == 0:
        return 1, 2
    if cfg == 1:
        return 0, 2
    return 0, 1


#: rounding allowance, in units of the float64 epsilon, of one accumulated
#: load component or one 2 x 2 force solve (a few rounded operations each,
#: times a safety factor of 4)
TIE_ULPS = 16.0
_EPS = 2.0**-52


@jit
def build_generic_kernel(H, W, P, u, p_S, extra, first_bond, weight, config, forces,
                         floor_load, force_tol, counts):
    """Top-down S/R/L construction with 2x2 force solves at the actual bond
    vectors.  Arguments as :func:`granular.model._lattice_kernels.build_kernel` plus
    ``P``.  The choice uses the sign of the scaled load ``G_x`` (same sign as
    the physical one).

    Rounding: alongside each load the sums of the absolute values of its
    terms are accumulated; a ``|G_x|`` within ``TIE_ULPS * eps`` of that sum
    is a tie (the rule's tie branch, the fair coin: its sign is rounding),
    and each force gets the tolerance ``force_tol[b] = TIE_ULPS * eps *
    (|G| terms) / |det|``.  ``counts`` (3,) receives the number of tensile
    forces (``f < -force_tol``), of forces within ``force_tol`` of zero
    (``f != 0``: sign undecided) and of rounding-level ties of ``G_x``.
    Returns the number of tensile forces."""
    buf = np.zeros((2, W, 2))
    absbuf = np.zeros((2, W, 2))
    n_undecided = 0
    n_ties = 0
    has_extra = extra.shape[0] > 0
    per_site_w = weight.shape[0] > 1
    coin = p_S + 0.5 * (1.0 - p_S)
    n_tensile = 0
    for k in range(H - 1, -1, -1):
        row = k % 2
        low = (k + 1) % 2
        for j in range(W):
            c, cl, cr, below = sweep_site(j, W, False)
            i = k * W + c
            w = weight[i] if per_site_w else weight[0]
            gx = buf[row, c, 0]
            gy = buf[row, c, 1] - w
            sx = absbuf[row, c, 0]
            sy = absbuf[row, c, 1] + abs(w)
            if gx != 0.0 and abs(gx) <= TIE_ULPS * _EPS * sx:
                gx_choice = 0.0
                if u[i] >= p_S:
                    n_ties += 1
            else:
                gx_choice = gx
            cfg = srl_choice(u[i], gx_choice, p_S, coin)
            config[i] = cfg
            d1, d2 = _supports(cfg)
            a1x, a1y = unit_down(P, i, lower_site(i, d1, H, W), W)
            a2x, a2y = unit_down(P, i, lower_site(i, d2, H, W), W)
            det = a1x * a2y - a2x * a1y
            f1 = (gx * a2y - a2x * gy) / det
            f2 = (a1x * gy - gx * a1y) / det
            ftol = TIE_ULPS * _EPS * (abs(gx) + sx + abs(gy) + sy) / abs(det)
            ex = has_extra and extra[i]
            b0 = first_bond[i] if first_bond.shape[0] > 0 else 2 * i
            rll = low if below else row
            if ex:
                forces[b0 + (3 - d1 - d2)] = 0.0
            for q in range(2):
                d = d1 if q == 0 else d2
                f = f1 if q == 0 else f2
                ax = a1x if q == 0 else a2x
                ay = a1y if q == 0 else a2y
                forces[b0 + bond_slot(cfg, ex, d)] = f
                force_tol[b0 + bond_slot(cfg, ex, d)] = ftol
                if f < -ftol:
                    n_tensile += 1
                elif f != 0.0 and abs(f) <= ftol:
                    n_undecided += 1
                if d == 0:
                    br, bc = low, c
                elif d == 1:
                    br, bc = rll, cl
                else:
                    br, bc = rll, cr
                buf[br, bc, 0] += f * ax
                buf[br, bc, 1] += f * ay
                absbuf[br, bc, 0] += abs(f * ax)
                absbuf[br, bc, 1] += abs(f * ay)
        if k > 0:
            buf[row, :, :] = 0.0
            absbuf[row, :, :] = 0.0
    floor_load[:, :] = buf[1, :, :]
    counts[0] = n_tensile
    counts[1] = n_undecided
    counts[2] = n_ties
    return n_tensile


@jit
def response_generic_kernel(H, W, P, config, site, direction, dl, scaled, full, MX, MY,
                            exponent, lsum_y, lsum, lmax_y, hist_layer, edges, hpos, hneg,
                            hmisc):
    """Bottom-up induced displacements of an isostatic pile at the actual
    geometry: each site's two support bonds give ``E . (U_i - U_j) = dl_b``
    with ``E = -a`` (upward scaled unit vector), a 2x2 solve per site.
    Scaling, outputs and the rolling layers as
    :func:`granular.model._lattice_response.response_kernel` (``lsum`` uses the
    physical ``|du|^2 = 4/3 X^2 + Y^2``), P_h of the layers ``hist_layer``
    binned on the fly (:func:`granular.model._lattice_response.bin_layer`)."""
    prev = np.zeros((W, 2))
    cur = np.zeros((W, 2))
    k0 = site // W
    e = 0
    for k in range(H):
        if k < k0:
            quiet_layer(k, W, exponent, lsum_y, lsum, lmax_y, hist_layer, hmisc)
            continue
        for jj in range(W):
            c, cl, cr, below = sweep_site(jj, W, True)
            lowbuf = prev if below else cur
            i = k * W + c
            cfg = config[i]
            d1, d2 = _supports(cfg)
            r1 = 0.0
            r2 = 0.0
            E1x = E1y = E2x = E2y = 0.0
            for q in range(2):
                d = d1 if q == 0 else d2
                j = lower_site(i, d, H, W)
                ax, ay = unit_down(P, i, j, W)
                if d == 0:
                    ux, uy = prev[c, 0], prev[c, 1]
                else:
                    cc = cl if d == 1 else cr
                    ux, uy = lowbuf[cc, 0], lowbuf[cc, 1]
                r = -ax * ux - ay * uy
                if i == site and d == direction:
                    r += dl
                if q == 0:
                    E1x, E1y, r1 = -ax, -ay, r
                else:
                    E2x, E2y, r2 = -ax, -ay, r
            det = E1x * E2y - E1y * E2x
            cur[c, 0] = (r1 * E2y - E1y * r2) / det
            cur[c, 1] = (E1x * r2 - E2x * r1) / det
        e = finish_layer(cur, k, W, e, scaled, full, MX, MY, exponent, lsum_y, lsum, lmax_y)
        bin_chosen(cur, k, W, e, hist_layer, edges, hpos, hneg, hmisc)
        prev, cur = cur, prev
    return e


@jit
def polydisperse_positions_kernel(H, W, R, n_iter, P):
    """Bottom-up placement of disks of radii ``R`` ((H + 1) W,) on the
    triangular-lattice topology; physical positions into ``P`` ((H + 1) W, 2).

    The floor disks of half-level ``t = -2`` (even columns) sit at their
    lattice points ``(c sqrt(3)/2, -1)``.  Then, half-level by half-level
    (``t = -1, 0, .., 2H - 1``), each disk goes where the distances to its
    lower neighbours (LL and LR at ``t - 1``; V at ``t - 2`` when ``t >= 0``)
    best match the sums of radii: least squares ``min sum_j (|x - x_j| -
    R_i - R_j)^2`` (the energy of unit springs of rest length ``R_i + R_j``),
    by Gauss-Newton steps (at most ``n_iter``; until a step is below 1e-15
    relative) from the mean of ``x_j + (R_i + R_j) e_j`` (``e_j`` the
    lattice unit vector from ``j`` up).  Two neighbours
    (floor half-level ``t = -1``): the exact touching position.  Columns are
    periodic (period ``W sqrt(3)/2``; x is not wrapped).  Returns -1, or the
    first site whose normal matrix is singular.
    """
    half = math.sqrt(3.0) / 2.0
    period = W * half
    HW = H * W
    X = np.empty((3, 2))
    Lr = np.empty(3)
    for c in range(0, W, 2):
        P[HW + c, 0] = c * half
        P[HW + c, 1] = -1.0
    for t in range(-1, 2 * H):
        for c in range(t % 2, W, 2):
            i = (t // 2) * W + c if t >= 0 else HW + c
            tl = t - 1
            cl = (c - 1 + W) % W
            cr = (c + 1) % W
            il = (tl // 2) * W + cl if tl >= 0 else HW + cl
            ir = (tl // 2) * W + cr if tl >= 0 else HW + cr
            X[0, 0] = P[il, 0] - (period if c == 0 else 0.0)
            X[0, 1] = P[il, 1]
            X[1, 0] = P[ir, 0] + (period if c == W - 1 else 0.0)
            X[1, 1] = P[ir, 1]
            Lr[0] = R[i] + R[il]
            Lr[1] = R[i] + R[ir]
            n = 2
            if t >= 0:
                iv = i - W if t >= 2 else HW + c
                X[2, 0] = P[iv, 0]
                X[2, 1] = P[iv, 1]
                Lr[2] = R[i] + R[iv]
                n = 3
            # start: mean of x_j + L_j e_j (lattice directions LL -> i, LR -> i, V -> i)
            x = (X[0, 0] + Lr[0] * half + X[1, 0] - Lr[1] * half) / 2.0
            y = (X[0, 1] + 0.5 * Lr[0] + X[1, 1] + 0.5 * Lr[1]) / 2.0
            if n == 3:
                x = (2.0 * x + X[2, 0]) / 3.0
                y = (2.0 * y + X[2, 1] + Lr[2]) / 3.0
            for _ in range(n_iter):
                a11 = a12 = a22 = g1 = g2 = 0.0
                for j in range(n):
                    dx = x - X[j, 0]
                    dy = y - X[j, 1]
                    d = math.sqrt(dx * dx + dy * dy)
                    jx = dx / d
                    jy = dy / d
                    r = d - Lr[j]
                    a11 += jx * jx
                    a12 += jx * jy
                    a22 += jy * jy
                    g1 += jx * r
                    g2 += jy * r
                det = a11 * a22 - a12 * a12
                if not abs(det) > 1e-14:
                    return i
                sx = (a22 * g1 - a12 * g2) / det
                sy = (a11 * g2 - a12 * g1) / det
                x -= sx
                y -= sy
                if abs(sx) + abs(sy) <= 1e-15 * (1.0 + abs(x) + abs(y)):
                    break
            P[i, 0] = x
            P[i, 1] = y
    return -1
