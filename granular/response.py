"""The result of an induced-displacement computation on a triangular pile
(:class:`Response`), and the wrapper that runs a bottom-up propagation kernel
(lattice or actual geometry, full or streaming) and summarises it
(:func:`propagated_response`).  Used by :mod:`granular.pile` (through
:mod:`granular._pile_response`) and :mod:`granular.lean`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rigidity._arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError

from . import _generic_kernels, _pile_kernels

__all__ = ["Response", "propagated_response", "check_response_args", "classify_growth",
           "PROPAGATION_RTOL_PER_LAYER"]

_HALF_SQRT3 = math.sqrt(3.0) / 2.0
_LN2 = math.log(2.0)


def _log_or_ninf(a):
    a = np.asarray(a, dtype=float)
    out = np.full(a.shape, -np.inf)
    pos = a > 0
    out[pos] = np.log(a[pos])
    return out


def _logsum(logs):
    logs = np.asarray(logs, dtype=float)
    finite = logs[logs > -np.inf]
    if finite.size == 0:
        return -np.inf
    top = float(finite.max())
    if not np.isfinite(top):
        return top
    return top + math.log(float(np.exp(finite - top).sum()))


def _log_fraction(q):
    if q == 0:
        return -math.inf
    return math.log(q.numerator) - math.log(q.denominator)


def _fraction_to_float(q):
    try:
        return float(q)
    except OverflowError:
        return math.copysign(math.inf, q)


PROPAGATION_RTOL_PER_LAYER = 2.0**-43
"""Relative tie window per layer of a float propagation: ``2**10`` times the
``4 u`` (``u = 2**-53``) rounding that one layer's recursion (at most four
rounded operations per site) adds to a value without cancellation.  A top-layer
maximum within ``H * PROPAGATION_RTOL_PER_LAYER`` (relative) of the growth
threshold is a tie: :func:`classify_growth` returns None, and
:meth:`granular.TriangularPile.response` re-decides it exactly on the perfect
lattice."""


def classify_growth(top_max, threshold, window):
    """Decide whether a response grows: ``top_max > threshold`` beyond ``window``.

    ``top_max`` is the largest ``|dy|`` of the top layer (``>= 0``; may be
    ``inf``), ``threshold = grow_threshold * |dl|``, ``window >= 0`` the
    absolute accuracy of ``top_max`` as computed.  Returns True (grows),
    False (dies) or None (a tie: ``|top_max - threshold| <= window``, not
    decided by rounding).  With ``window = 0`` (exact arithmetic) the test is
    the plain ``top_max > threshold``.

    >>> classify_growth(0.75, 0.5, 1e-9), classify_growth(0.0, 0.5, 1e-9)
    (True, False)
    >>> classify_growth(0.5 + 1e-16, 0.5, 1e-9) is None
    True
    """
    if threshold == 0:
        return False
    if window == 0 or not math.isfinite(top_max):
        return bool(top_max > threshold)
    if top_max > threshold + window:
        return True
    if top_max < threshold - window:
        return False
    return None


def _grows(log_top_max, grow_threshold, dl, H):
    """:func:`classify_growth` of a float propagation of ``H`` layers."""
    if dl == 0:
        return False
    thr = grow_threshold * abs(dl)
    if log_top_max == -math.inf:
        return False
    if log_top_max > math.log(thr) + 1.0 or log_top_max < math.log(thr) - 1.0:
        return bool(log_top_max > math.log(thr))      # far from the threshold
    return classify_growth(math.exp(log_top_max), thr, H * PROPAGATION_RTOL_PER_LAYER * thr)


# ------------------------------------------------------------------- result
@dataclass(frozen=True, repr=False, eq=False)
class Response:
    """Displacements induced by stretching one bond by ``dl`` (arrays read-only).

    Attributes
    ----------
    bond : int
        The stretched bond.
    precision : str
        ``"float"`` (float64 with a power-of-two scale per layer),
        ``"unscaled"`` (plain float64, overflows near H ~ 4500), ``"exact"``
        (rationals) or ``"elastic"`` (sparse elastic solve, O_v > 0).
    streaming : bool
        True when the field was not kept (``dy`` and ``dx`` are None).
    dy, dx : ndarray, shape ((H + 1) W,), or None
        Physical displacement components of every site (0 on the floor and
        below the perturbation).  Entries beyond float64 become +-inf; the
        exact per-layer representation is ``dy_mantissa * 2**exponent[layer]``.
    dy_mantissa, dx_mantissa : ndarray or None
        Mantissas (``"float"`` and ``"unscaled"``, full mode), in scaled
        x units (``dx = dx_mantissa * 2**e / (sqrt(3)/2)``).
    exponent : ndarray of int, shape (H,)
        Power-of-two scale of each layer (all 0 except for ``"float"``).
    log_Dy, log_D : float
        Natural logs of ``D_y = sum_i dy_i^2`` and ``D = sum_i |du_i|^2``
        (-inf when zero), accumulated layer by layer from the scaled values.
    log_max_dy : float
        ``ln max_i |dy_i|`` (-inf when all zero).
    layer_log_Dy, layer_log_max_dy : ndarray, shape (H,)
        The same per layer.
    grows : bool or None
        Whether the response grows: the largest ``|dy|`` in the top layer
        exceeds ``grow_threshold * |dl|`` (default 0.5, i.e. the response
        reaches the top layer; dying responses are exactly 0 there).  None
        when the computed maximum lies within the method's accuracy of the
        threshold (a tie, reported rather than decided by rounding; see
        :func:`classify_growth`).  Exact for ``precision="exact"`` and, after
        an exact re-decision of ties, for float responses of lattice piles
        (:meth:`TriangularPile.response`).
    exact : tuple or None
        ``"exact"`` only: the scaled displacements ``(X, Y)`` as object
        arrays of :class:`fractions.Fraction`.
    histogram : DisplacementHistogram or None
        P_h accumulated inside the propagation when ``heights`` were asked
        for (:class:`granular.histogram.DisplacementHistogram`, one sample;
        the same counts as :func:`granular.observables.displacement_histogram`
        of the full field with ``base_layer = histogram_base_layer``).
    histogram_base_layer : int or None
        Layer of the perturbed bond's upper site, the origin of the heights.
    """

    bond: int
    precision: str
    streaming: bool
    dy: np.ndarray | None
    dx: np.ndarray | None
    dy_mantissa: np.ndarray | None
    dx_mantissa: np.ndarray | None
    exponent: np.ndarray
    log_Dy: float
    log_D: float
    log_max_dy: float
    layer_log_Dy: np.ndarray
    layer_log_max_dy: np.ndarray
    grows: bool | None
    exact: tuple | None = None
    histogram: object = None
    histogram_base_layer: int | None = None

    def __repr__(self):
        return (
            f"Response(bond={self.bond}, precision={self.precision!r}, "
            f"streaming={self.streaming}, log_Dy={self.log_Dy:.6g}, "
            f"log_D={self.log_D:.6g}, log_max_dy={self.log_max_dy:.6g}, grows={self.grows})"
        )


def check_bond_index(bond, n_bonds):
    """``bond`` as an int in ``[0, n_bonds)``
    (:class:`~rigidity.exceptions.InvalidNetworkTypeError` for a non-integer,
    :class:`~rigidity.exceptions.InvalidNetworkError` out of range)."""
    if not isinstance(bond, (int, np.integer)) or isinstance(bond, bool):
        raise InvalidNetworkTypeError(f"bond must be an integer; got {bond!r}")
    if not 0 <= bond < n_bonds:
        raise InvalidNetworkError(f"bond {bond} out of range [0, {n_bonds})")
    return int(bond)


def check_response_args(precision, precisions, dl, grow_threshold):
    """Validate the arguments every ``response`` method shares: ``precision``
    one of ``precisions``, ``dl`` a finite number, ``grow_threshold > 0``
    (:class:`rigidity.exceptions.InvalidNetworkError` otherwise)."""
    if precision not in precisions:
        raise InvalidNetworkError(f"precision must be one of {precisions}; got {precision!r}")
    if not (isinstance(dl, (int, float)) and math.isfinite(dl)):
        raise InvalidNetworkError(f"dl must be a finite number; got {dl!r}")
    if not (isinstance(grow_threshold, (int, float)) and grow_threshold > 0):
        raise InvalidNetworkError(f"grow_threshold must be > 0; got {grow_threshold!r}")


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
    from .histogram import DEFAULT_LOG_BINS, check_edges, check_heights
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


def summarise(H, W, bond, precision, streaming, grow_threshold, dl, expo, lsy, ls, lmy,
              MX=None, MY=None, hist=None, base_layer=None):
    """Wrap the outputs of a propagation kernel into a :class:`Response`."""
    two_e = expo * (2 * _LN2)
    l_dy = _log_or_ninf(lsy) + two_e
    l_d = _log_or_ninf(ls) + two_e
    l_my = _log_or_ninf(lmy) + expo * _LN2
    dy = dx = None
    if not streaming:
        n_sites = (H + 1) * W
        HW = H * W
        dy = np.zeros(n_sites)
        dx = np.zeros(n_sites)
        with np.errstate(over="ignore"):
            np.ldexp(MY[:HW].reshape(H, W), expo[:, None], out=dy[:HW].reshape(H, W))
            np.ldexp(MX[:HW].reshape(H, W), expo[:, None], out=dx[:HW].reshape(H, W))
            dx /= _HALF_SQRT3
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
    MX = np.zeros(n_sites if full else 0)
    MY = np.zeros(n_sites if full else 0)
    expo = np.zeros(H, dtype=np.int64)
    lsy, ls, lmy = np.zeros(H), np.zeros(H), np.zeros(H)
    scaled = precision == "float"
    if positions is None:
        _pile_kernels.response_kernel(H, W, config, site, direction, float(dl), scaled, full,
                                      MX, MY, expo, lsy, ls, lmy, layers, edges, hpos, hneg,
                                      hmisc)
    else:
        _generic_kernels.response_generic_kernel(H, W, positions, config, site, direction,
                                                 float(dl), scaled, full, MX, MY, expo,
                                                 lsy, ls, lmy, layers, edges, hpos, hneg,
                                                 hmisc)
    return summarise(H, W, bond, precision, streaming, grow_threshold, dl, expo, lsy, ls, lmy,
                     MX, MY, hist, site // W)
