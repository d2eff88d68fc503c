"""Numba kernel of the lean (O(W) float memory) top-down build of a
perfect-lattice isostatic pile (see :mod:`granular.model.lean`).

Same conventions and arithmetic as
:func:`granular.model._lattice_kernels.build_kernel` (scaled force units, the same
formulas in the same order), but over a block of layers at a time and
without storing forces: only the S/R/L code of each site is written.
"""

from __future__ import annotations

from rigidity.jit import jit

from ._lattice_kernels import srl_choice
from .sweep import sweep_site


@jit
def lean_build_block(k_hi, k_lo, W, u, p_S, weight, config, cfg_off, buf):
    """Layers ``k_hi - 1`` down to ``k_lo``, top-down.

    ``u`` holds the uniforms of layers ``k_lo .. k_hi - 1`` (site ``k W + c``
    at ``u[(k - k_lo) W + c]``); ``weight`` (1,) is the site weight;
    ``config`` receives the codes (site ``i`` at ``config[i - cfg_off]``: the
    whole pile with ``cfg_off = 0``, or a block of layers); ``buf`` (2, W, 2) is the rolling
    load buffer, carried from the block above (zero for the top block; after
    the block with ``k_lo = 0``, ``buf[1]`` holds the scaled floor loads).
    Returns the number of tensile forces of the block.
    """
    coin = p_S + 0.5 * (1.0 - p_S)
    w = weight[0]
    n_tensile = 0
    for k in range(k_hi - 1, k_lo - 1, -1):
        row = k % 2
        low = (k + 1) % 2
        base = (k - k_lo) * W
        for j in range(W):
            c, cl, cr, below = sweep_site(j, W, False)
            gx = buf[row, c, 0]
            gy = buf[row, c, 1] - w
            cfg = srl_choice(u[base + c], gx, p_S, coin)
            config[k * W + c - cfg_off] = cfg
            rll = low if below else row
            if cfg == 0:
                fll = -gy - 0.5 * gx
                flr = -gy + 0.5 * gx
                buf[rll, cl, 0] -= fll
                buf[rll, cl, 1] -= 0.5 * fll
                buf[rll, cr, 0] += flr
                buf[rll, cr, 1] -= 0.5 * flr
                n_tensile += (fll < 0.0) + (flr < 0.0)
            elif cfg == 1:
                flr = gx
                fv = -gy - 0.5 * gx
                buf[low, c, 1] -= fv
                buf[rll, cr, 0] += flr
                buf[rll, cr, 1] -= 0.5 * flr
                n_tensile += (fv < 0.0) + (flr < 0.0)
            else:
                fll = -gx
                fv = -gy + 0.5 * gx
                buf[low, c, 1] -= fv
                buf[rll, cl, 0] -= fll
                buf[rll, cl, 1] -= 0.5 * fll
                n_tensile += (fv < 0.0) + (fll < 0.0)
        if k > 0:
            buf[row, :, :] = 0.0
    return n_tensile
