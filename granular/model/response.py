"""The result of an induced-displacement computation on a triangular pile
(:class:`Response`), the checks of the arguments every ``response`` method
shares, and the growth verdict (:func:`classify_growth`).  The propagation
that produces most responses is :mod:`granular.model.propagation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import check_bond_index, check_response_args

__all__ = ["Response", "check_response_args", "check_bond_index", "classify_growth",
           "growth_counts"]

_HALF_SQRT3 = math.sqrt(3.0) / 2.0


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


def growth_counts(verdicts):
    """Masks and fraction of a list of growth verdicts (True, False, None).

    Returns ``(grows, undecided, fraction)``: boolean arrays of the decided
    growing responses and of the ties, and ``n_growing / n_decided`` (ties
    left out; NaN when nothing is decided).

    >>> g, u, f = growth_counts([True, None, False, True])
    >>> g.tolist(), u.tolist(), f
    ([True, False, False, True], [False, True, False, False], 0.6666666666666666)
    """
    grows = np.array([v is True for v in verdicts], dtype=bool)
    undecided = np.array([v is None for v in verdicts], dtype=bool)
    decided = int(grows.size - undecided.sum())
    return grows, undecided, float(grows.sum() / decided) if decided else math.nan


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
        for (:class:`granular.model.histogram.DisplacementHistogram`, one sample;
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


