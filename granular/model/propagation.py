"""The bottom-up propagation of an isostatic pile's induced displacements:
runs a propagation kernel (perfect lattice or actual geometry, full field or
streaming with O(W) memory, optionally binning P_h on the way) and wraps its
output into a :class:`granular.model.response.Response` (:func:`propagated_response`,
:func:`response_from_kernel`).  Used by :class:`granular.TriangularPile`
and :class:`granular.LeanPile`.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from rigidity.arrays import fresh as _fresh
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError

from . import _geometry_kernels, _lattice_response
from .response import Response, _log_or_ninf, _logsum, classify_growth

__all__ = ["propagated_response", "response_from_kernel", "histogram_arrays",
           "PROPAGATION_RTOL_PER_LAYER"]

_HALF_SQRT3 = math.sqrt(3.0) / 2.0
_LN2 = math.log(2.0)


PROPAGATION_RTOL_PER_LAYER = 2.0**-43
"""Relative tie window per layer of a float propagation: ``2**10`` times the
``4 u`` (``u = 2**-53``) rounding that one layer's recursion (at most four
rounded operations per site) adds to a value without cancellation.  A top-layer
maximum within ``H * PROPAGATION_RTOL_PER_LAYER`` (relative) of the growth
threshold is a tie: :func:`classify_growth` returns None, and
:meth:`granular.TriangularPile.response` re-decides it exactly on the perfect
lattice."""


def _grows(log_top_max, grow_threshold, dl, H):
    """:func:`classify_growth` of a float propagation of ``H`` layers."""
    if dl == 0:
        return False
    thr = grow_threshold * abs(dl)
    if log_top_max == -math.inf:
        return False
    if thr < sys.float_info.min:
        # the threshold would be subnormal or 0: compare max |dy| / |dl| with
        # grow_threshold instead, the window widened by the rounding of the logs
        rel = log_top_max - math.log(abs(dl))
        lt = math.log(grow_threshold)
        if rel > lt + 1.0 or rel < lt - 1.0:
            return bool(rel > lt)
        log_err = 8.0 * math.ulp(abs(log_top_max) + abs(math.log(abs(dl))))
        return classify_growth(math.exp(rel), grow_threshold,
                               (H * PROPAGATION_RTOL_PER_LAYER + log_err) * grow_threshold)
    if log_top_max > math.log(thr) + 1.0 or log_top_max < math.log(thr) - 1.0:
        return bool(log_top_max > math.log(thr))      # far from the threshold
    return classify_growth(math.exp(log_top_max), thr, H * PROPAGATION_RTOL_PER_LAYER * thr)


def histogram_arrays(heights, bins, base_layer, H):
    """Validated inputs and zeroed count arrays of an in-propagation P_h:
    ``(heights, edges, layers, hpos, hneg, hmisc)``; ``heights=None`` gives
    empty arrays (no histogram)."""
    if heights is None:
        if bins is not None:
            raise InvalidNetworkError("bins given without heights")
        z = np.zeros((0, 1), np.int64)
        return None, np.array([0.0, 1.0]), np.zeros(0, np.int64), z, z, np.zeros((0, 6),
                                                                                np.int64)
    from .._validation import check_edges, check_heights
    from .histogram import DEFAULT_LOG_BINS
    h = check_heights(heights)
    edges = check_edges(DEFAULT_LOG_BINS if bins is None else bins)
    layers = h + base_layer
    if np.any(layers >= H):
        raise InvalidNetworkError(
            f"heights {h.tolist()} above layer {base_layer} (the perturbed bond's) exceed "
            f"the pile's {H} layers")
    nb = edges.size - 1
    return (h, edges, np.ascontiguousarray(layers), np.zeros((h.size, nb), np.int64),
            np.zeros((h.size, nb), np.int64), np.zeros((h.size, 6), np.int64))


def response_from_kernel(H, W, bond, precision, streaming, grow_threshold, dl, expo, lsy, ls, lmy,
              MX=None, MY=None, hist=None, base_layer=None, field=None):
    """Wrap the outputs of a propagation kernel into a :class:`Response`;
    ``field``: ``(dx, dy)`` already computed by the kernel (full field only),
    else they are computed here from ``MX``, ``MY``."""
    two_e = expo * (2 * _LN2)
    l_dy = _log_or_ninf(lsy) + two_e
    l_d = _log_or_ninf(ls) + two_e
    l_my = _log_or_ninf(lmy) + expo * _LN2
    dy = dx = None
    if not streaming and field is not None:
        dx, dy = _ro(field[0]), _ro(field[1])
        MX, MY = _ro(MX), _ro(MY)
    elif not streaming:
        n_sites = (H + 1) * W
        HW = H * W
        dy = np.empty(n_sites)
        dx = np.empty(n_sites)
        dy[HW:] = 0.0
        dx[HW:] = 0.0
        # ldexp(mantissa, exponent of its layer), then dx / (sqrt(3)/2), in one compiled pass
        _lattice_response.field_from_mantissas(H, W, MX, MY, expo, dx, dy, _HALF_SQRT3)
        dy, dx = _ro(dy), _ro(dx)
        MX, MY = _ro(MX), _ro(MY)
    else:
        MX = MY = None
    histogram = None
    if hist is not None and hist[0] is not None:
        from .histogram import DisplacementHistogram
        h, edges, _, hpos, hneg, hmisc = hist
        histogram = DisplacementHistogram._from_kernel(h, edges, hpos, hneg, hmisc)
    return Response(bond=bond, precision=precision, streaming=bool(streaming), dy=dy, dx=dx,
                    dy_mantissa=MY, dx_mantissa=MX, exponent=_ro(expo),
                    log_Dy=_logsum(l_dy), log_D=_logsum(l_d),
                    log_max_dy=float(l_my.max()), layer_log_Dy=_ro(l_dy),
                    layer_log_max_dy=_ro(l_my), grows=_grows(l_my[-1], grow_threshold, dl, H),
                    histogram=histogram,
                    histogram_base_layer=None if histogram is None else int(base_layer))


def propagated_response(H, W, config, bond, site, direction, dl, precision, streaming,
                        grow_threshold, positions=None, heights=None, bins=None):
    """Run the bottom-up propagation of an isostatic pile and wrap it.

    ``config`` (>= H W,) S/R/L codes; ``(site, direction)`` the stretched
    bond (index ``bond``); ``precision`` ``"float"`` (scaled) or
    ``"unscaled"``; ``positions`` the scaled site positions (``(H + 1) W, 2``)
    for the actual-geometry kernel, None for the perfect lattice;
    ``heights``/``bins``: P_h binned inside the propagation (heights above
    the layer of ``site``).  Memory: O(W) plus O(H) summaries when
    ``streaming``; otherwise two floats per site.
    """
    n_sites = (H + 1) * W
    full = not streaming
    hist = histogram_arrays(heights, bins, site // W, H)
    _, edges, layers, hpos, hneg, hmisc = hist
    edges = np.array(edges)   # writable: one kernel specialisation
    expo = np.zeros(H, dtype=np.int64)
    lsy, ls, lmy = np.zeros(H), np.zeros(H), np.zeros(H)
    scaled = precision == "float"
    field = None
    if positions is None:
        # the lattice kernel writes every pile entry of MX, MY, dx, dy (no memset), each
        # once: fresh() gives them huge pages where it can (a fault per 2 MiB, not 4 KiB)
        MX, MY, dx, dy = (_fresh(n_sites if full else 0) for _ in range(4))
        for a in (MX, MY, dx, dy):
            a[H * W:] = 0.0   # the floor
        field = (dx, dy)
        _lattice_response.response_kernel(H, W, config, site, direction, float(dl), scaled, full,
                                          MX, MY, expo, lsy, ls, lmy, layers, edges, hpos, hneg,
                                         hmisc, *field)
        field = field if full else None
    else:
        MX = np.zeros(n_sites if full else 0)
        MY = np.zeros(n_sites if full else 0)
        _geometry_kernels.response_generic_kernel(H, W, positions, config, site, direction,
                                                 float(dl), scaled, full, MX, MY, expo,
                                                 lsy, ls, lmy, layers, edges, hpos, hneg,
                                                 hmisc)
    return response_from_kernel(H, W, bond, precision, streaming, grow_threshold, dl, expo,
                                lsy, ls, lmy, MX, MY, hist, site // W, field)
