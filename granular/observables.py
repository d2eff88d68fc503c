"""Observables of the triangular pile: P_h(dy), stress distributions, the
statistics of growing vs dying responses and the response identity.

Conventions (shared/reference/pile-model.md; each is a parameter or stated here)
-------------------------------------------------------------------------------
* **Height** ``h``: the sites ``h`` layers above the perturbed bond's upper
  site, i.e. layer ``base_layer + h``; ``base_layer = 0`` (the default) for
  the bottom bonds (:meth:`~granular.TriangularPile.bottom_bonds`), so then
  ``h`` is the layer index.
* **Log-binning of** ``|dy|``: bin edges are given in ``ln |dy|`` (natural
  log), so values far beyond float64 (``e^700`` and more) are binned from the
  per-layer representation ``dy = mantissa * 2**exponent[layer]`` without
  ever forming ``dy``.  Bins are half-open ``[a, b)`` except the last,
  ``[a, b]`` (as :func:`numpy.histogram`).  Positive and negative ``dy`` are
  counted separately; exact zeros, values below the first edge, above the
  last edge, and non-finite values each have their own count, so the counts
  of one height always add up to the width ``W`` (times the number of
  samples): nothing is dropped.
* **Depth** (stress distribution): ``depth = H - 1 - layer`` of the bond's
  upper site (depth 0 = the top layer).  Forces are divided by the mean force
  of the bonds of their layer (all present bonds whose upper site is in it).
* **Zero responses**: ``log_Dy = -inf`` (``D_y = 0`` exactly) is never
  averaged: means are over the finite values and the zeros are counted.

:func:`response_statistics` and :func:`response_identity` live in
:mod:`granular.responses` and are re-exported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError, RigidityError

from .pile import Response, TriangularPile
from .responses import (ResponseIdentity, ResponseStatistics, response_identities,
                        response_identity, response_statistics)
from rigidity._arrays import readonly as _ro

__all__ = [
    "DEFAULT_LOG_BINS", "DisplacementHistogram", "DisplacementHistogramEnsemble",
    "displacement_histogram", "StressDistribution", "stress_distribution",
    "exponential_tail_slope", "ResponseStatistics", "response_statistics",
    "ResponseIdentity", "response_identity", "response_identities",
]

_LN2 = math.log(2.0)
#: Default edges in ``ln |dy|``: width 0.5 from -50 to 1000 (|dy| up to e^1000).
DEFAULT_LOG_BINS = np.arange(-50.0, 1000.0 + 0.25, 0.5)
DEFAULT_LOG_BINS.setflags(write=False)
_DEFAULT_STRESS_BINS = np.linspace(0.0, 10.0, 41)
_DEFAULT_STRESS_BINS.setflags(write=False)


def _check_edges(bins, name="bins"):
    e = np.asarray(bins, dtype=float)
    if e.ndim != 1 or e.size < 2:
        raise InvalidNetworkError(f"{name} must be a 1-d array of at least 2 edges")
    if not np.all(np.isfinite(e)) or not np.all(np.diff(e) > 0):
        raise InvalidNetworkError(f"{name} must be finite and strictly increasing")
    return _ro(e)


def _bin_counts(values, edges):
    """Counts of finite ``values`` in ``edges`` (numpy.histogram rules) plus
    the numbers below the first and above the last edge."""
    nb = edges.size - 1
    idx = np.searchsorted(edges, values, side="right") - 1
    idx[values == edges[-1]] = nb - 1
    below = int(np.count_nonzero(idx < 0))
    above = int(np.count_nonzero(idx >= nb))
    ok = (idx >= 0) & (idx < nb)
    return np.bincount(idx[ok], minlength=nb), below, above


# ------------------------------------------------------------------- P_h(dy)
@dataclass(frozen=True, repr=False, eq=False)
class DisplacementHistogram:
    """Log-binned distribution of ``dy`` at chosen heights (arrays read-only).

    Attributes
    ----------
    heights : ndarray of int, shape (n_h,)
    edges : ndarray, shape (n_bins + 1,)
        Bin edges in ``ln |dy|``.
    positive, negative : ndarray of int, shape (n_h, n_bins)
        Counts of ``dy > 0`` and ``dy < 0`` by bin of ``ln |dy|``.
    zeros : ndarray of int, shape (n_h,)
        Exact zeros.
    below, above : ndarray of int, shape (n_h, 2)
        Nonzero values with ``ln |dy|`` below the first / above the last edge,
        column 0 for ``dy > 0``, column 1 for ``dy < 0``.
    nonfinite : ndarray of int, shape (n_h,)
        NaN or infinite entries (none for the scaled propagation).
    n_samples : int
        Number of responses accumulated.
    """

    heights: np.ndarray
    edges: np.ndarray
    positive: np.ndarray
    negative: np.ndarray
    zeros: np.ndarray
    below: np.ndarray
    above: np.ndarray
    nonfinite: np.ndarray
    n_samples: int

    @property
    def total(self) -> np.ndarray:
        """Number of sites counted at each height (``n_samples * W``)."""
        return (self.positive.sum(axis=1) + self.negative.sum(axis=1) + self.zeros
                + self.below.sum(axis=1) + self.above.sum(axis=1) + self.nonfinite)

    def density(self):
        """``(positive, negative)`` normalised by the total count of each height
        and the bin width in ``ln |dy|`` (probability per unit ``ln |dy|``)."""
        norm = np.maximum(self.total, 1)[:, None] * np.diff(self.edges)[None, :]
        return self.positive / norm, self.negative / norm

    def __add__(self, other):
        if not isinstance(other, DisplacementHistogram):
            return NotImplemented
        if not (np.array_equal(self.heights, other.heights)
                and np.array_equal(self.edges, other.edges)):
            raise InvalidNetworkError("histograms with different heights or edges cannot be added")
        return DisplacementHistogram(
            self.heights, self.edges, *(_ro(getattr(self, f) + getattr(other, f)) for f in
                                        ("positive", "negative", "zeros", "below", "above",
                                         "nonfinite")),
            n_samples=self.n_samples + other.n_samples)

    def __repr__(self):
        return (f"DisplacementHistogram(heights={self.heights.tolist()}, "
                f"n_bins={self.edges.size - 1}, n_samples={self.n_samples}, "
                f"total={self.total.tolist()}, zeros={self.zeros.tolist()})")


def _layer_sign_log(response, k, W):
    """``(sign, ln|dy|)`` of the ``W`` sites of layer ``k`` of ``response``
    (sign 0 with ln = -inf for zeros, NaN for non-finite entries)."""
    sl = slice(k * W, (k + 1) * W)
    if response.exact is not None:
        Y = response.exact[1][sl]
        sign = np.array([(y > 0) - (y < 0) for y in Y], dtype=np.int8)
        logs = np.array([math.log(abs(y.numerator)) - math.log(y.denominator) if y else -math.inf
                         for y in Y])
        return sign, logs
    if response.dy_mantissa is not None:
        m = np.asarray(response.dy_mantissa[sl])
        e = int(response.exponent[k])
    else:
        m, e = np.asarray(response.dy[sl], dtype=float), 0
    sign = (m > 0).astype(np.int8) - (m < 0).astype(np.int8)   # NaN -> 0, flagged below
    with np.errstate(divide="ignore", invalid="ignore"):
        if -1000 < e < 1000:   # ldexp exact and finite: identical to log |dy|
            logs = np.log(np.abs(np.ldexp(m, e)))
        else:
            logs = np.log(np.abs(m)) + e * _LN2
    logs[~np.isfinite(m)] = np.nan
    return sign, logs


class DisplacementHistogramEnsemble:
    """Accumulator of :func:`displacement_histogram` over many responses
    (counts add; :attr:`histogram` is a frozen snapshot).

    Examples
    --------
    >>> from granular import TriangularPile
    >>> from granular.observables import DisplacementHistogramEnsemble
    >>> pile = TriangularPile(10, seed=2)
    >>> ens = DisplacementHistogramEnsemble(heights=[0, 5, 9])
    >>> for b in pile.bottom_bonds():
    ...     _ = ens.add(pile.response(int(b)))
    >>> h = ens.histogram
    >>> h.n_samples, h.total.tolist()
    (20, [200, 200, 200])
    """

    def __init__(self, heights, bins=DEFAULT_LOG_BINS, *, base_layer=0):
        self.edges = _check_edges(bins)
        h = np.asarray(heights)
        if h.ndim != 1 or h.size == 0 or h.dtype.kind not in "iu":
            raise InvalidNetworkTypeError("heights must be a non-empty 1-d array of integers")
        if np.any(h < 0):
            raise InvalidNetworkError("heights must be >= 0")
        if not isinstance(base_layer, (int, np.integer)) or base_layer < 0:
            raise InvalidNetworkError(f"base_layer must be an integer >= 0; got {base_layer!r}")
        self.heights = _ro(h.astype(np.int64))
        self.base_layer = int(base_layer)
        n_h, nb = self.heights.size, self.edges.size - 1
        self._pos = np.zeros((n_h, nb), np.int64)
        self._neg = np.zeros((n_h, nb), np.int64)
        self._zeros = np.zeros(n_h, np.int64)
        self._below = np.zeros((n_h, 2), np.int64)
        self._above = np.zeros((n_h, 2), np.int64)
        self._nonfinite = np.zeros(n_h, np.int64)
        self.n_samples = 0

    def add(self, response):
        """Add the sites of ``response`` (a full-field :class:`Response`)."""
        if not isinstance(response, Response):
            raise InvalidNetworkTypeError(f"expected a Response; got {type(response).__name__}")
        if response.streaming:
            raise RigidityError("P_h needs the full field: use response(..., streaming=False)")
        H = response.exponent.size
        n = response.dy.size
        W = n // (H + 1)
        layers = self.heights + self.base_layer
        if np.any(layers >= H):
            raise InvalidNetworkError(
                f"heights {self.heights.tolist()} above layer {self.base_layer} exceed the "
                f"pile's {H} layers")
        for j, k in enumerate(layers.tolist()):
            sign, logs = _layer_sign_log(response, k, W)
            bad = np.isnan(logs) | np.isposinf(logs)
            self._nonfinite[j] += int(np.count_nonzero(bad))
            self._zeros[j] += int(np.count_nonzero((sign == 0) & ~bad))
            for col, s, out in ((0, 1, self._pos), (1, -1, self._neg)):
                c, lo, hi = _bin_counts(logs[(sign == s) & ~bad], self.edges)
                out[j] += c
                self._below[j, col] += lo
                self._above[j, col] += hi
        self.n_samples += 1
        return self

    def __repr__(self):
        return (f"DisplacementHistogramEnsemble(heights={self.heights.tolist()}, "
                f"n_bins={self.edges.size - 1}, n_samples={self.n_samples})")

    @property
    def histogram(self) -> DisplacementHistogram:
        """The counts so far (a frozen :class:`DisplacementHistogram`)."""
        return DisplacementHistogram(
            self.heights, self.edges, _ro(self._pos.copy()), _ro(self._neg.copy()),
            _ro(self._zeros.copy()), _ro(self._below.copy()), _ro(self._above.copy()),
            _ro(self._nonfinite.copy()), self.n_samples)


def displacement_histogram(response, heights, bins=DEFAULT_LOG_BINS, *, base_layer=0):
    """P_h(dy): the distribution of ``dy`` over the sites ``h`` layers above
    the perturbation, both signs, log-binned in ``|dy|``.

    Parameters
    ----------
    response : Response
        A full-field response (any precision; ``"float"`` responses are binned
        from their mantissas and per-layer exponents, so ``|dy|`` beyond
        float64 is fine).
    heights : array_like of int
        Heights ``h >= 0``; the layer binned is ``base_layer + h``.
    bins : array_like, default :data:`DEFAULT_LOG_BINS`
        Increasing edges in ``ln |dy|``.
    base_layer : int, default 0
        Layer of the perturbed bond's upper site (0 for bottom bonds).

    Returns
    -------
    DisplacementHistogram

    Examples
    --------
    >>> import numpy as np
    >>> from granular import TriangularPile
    >>> from granular.observables import displacement_histogram
    >>> pile = TriangularPile(12, seed=4)
    >>> r = pile.response(int(pile.bottom_bonds()[1]))
    >>> h = displacement_histogram(r, [0, 11], bins=np.linspace(-10, 20, 61))
    >>> h.total.tolist()
    [12, 12]
    """
    return DisplacementHistogramEnsemble(heights, bins, base_layer=base_layer).add(
        response).histogram


# -------------------------------------------------------------------- stress
@dataclass(frozen=True, repr=False, eq=False)
class StressDistribution:
    """Histogram of ``f_b / <f>_layer`` per depth (arrays read-only).

    Attributes
    ----------
    depths : ndarray of int, shape (n_d,)
        ``depth = H - 1 - layer`` of the bonds' upper site.
    edges : ndarray, shape (n_bins + 1,)
        Bin edges of the normalised force.
    counts : ndarray of int, shape (n_d, n_bins)
    below, above : ndarray of int, shape (n_d,)
        Normalised forces below the first / above the last edge (with the
        default edges, ``below`` counts the tensile bonds).
    n_bonds : ndarray of int, shape (n_d,)
        Bonds of each depth (``counts`` + ``below`` + ``above``).
    layer_mean : ndarray, shape (n_d,)
        Mean force of the layer (the normaliser).
    mean : ndarray, shape (n_d,)
        Mean of the normalised forces (1 up to rounding).
    """

    depths: np.ndarray
    edges: np.ndarray
    counts: np.ndarray
    below: np.ndarray
    above: np.ndarray
    n_bonds: np.ndarray
    layer_mean: np.ndarray
    mean: np.ndarray

    def density(self):
        """Counts per bond and per unit normalised force, shape (n_d, n_bins)."""
        return self.counts / (np.maximum(self.n_bonds, 1)[:, None] * np.diff(self.edges))

    def __repr__(self):
        return (f"StressDistribution(n_depths={self.depths.size}, "
                f"n_bins={self.edges.size - 1}, n_bonds={int(self.n_bonds.sum())})")


def _upper_layers(pile):
    if pile.overconstraint == 0:   # site i owns bonds 2i, 2i + 1
        return np.arange(pile.n_bonds, dtype=np.int64) // (2 * pile.width)
    return pile.bonds()[:, 0] // pile.width


def stress_distribution(pile, depths=None, bins=_DEFAULT_STRESS_BINS):
    """Bond forces over the mean force of their layer, histogram per depth.

    Parameters
    ----------
    pile : TriangularPile
    depths : array_like of int, optional
        Depths ``0 .. H-1`` (``depth = H - 1 - layer``); default all.
    bins : array_like, default ``linspace(0, 10, 41)``
        Increasing edges of ``f / <f>_layer``.

    Returns
    -------
    StressDistribution

    Examples
    --------
    >>> from granular import TriangularPile
    >>> from granular.observables import stress_distribution
    >>> s = stress_distribution(TriangularPile(16, seed=0), depths=[0, 15])
    >>> s.n_bonds.tolist(), [round(float(m), 12) for m in s.mean]
    ([32, 32], [1.0, 1.0])
    """
    if not isinstance(pile, TriangularPile):
        raise InvalidNetworkTypeError(f"expected a TriangularPile; got {type(pile).__name__}")
    edges = _check_edges(bins)
    H = pile.H
    d = np.arange(H, dtype=np.int64) if depths is None else np.asarray(depths)
    if d.ndim != 1 or d.dtype.kind not in "iu":
        raise InvalidNetworkTypeError("depths must be a 1-d array of integers")
    if np.any((d < 0) | (d >= H)):
        raise InvalidNetworkError(f"depths must be in [0, {H})")
    f = np.asarray(pile.forces, dtype=float)
    lay = _upper_layers(pile)
    n_per = np.bincount(lay, minlength=H)
    lmean = np.bincount(lay, weights=f, minlength=H) / np.maximum(n_per, 1)
    if np.any(lmean[n_per > 0] == 0):
        raise RigidityError("a layer has mean force 0: cannot normalise its forces")
    x = f / lmean[lay]
    nb = edges.size - 1
    want = np.full(H, -1, np.int64)
    want[H - 1 - d] = np.arange(d.size)
    row = want[lay]
    sel = row >= 0
    x, row = x[sel], row[sel]
    idx = np.searchsorted(edges, x, side="right") - 1
    idx[x == edges[-1]] = nb - 1
    lo, hi = idx < 0, idx >= nb
    ok = ~lo & ~hi
    counts = np.bincount(row[ok] * nb + idx[ok], minlength=d.size * nb).reshape(d.size, nb)
    n = np.bincount(row, minlength=d.size)
    mean = np.bincount(row, weights=x, minlength=d.size) / np.maximum(n, 1)
    return StressDistribution(
        _ro(d.astype(np.int64)), edges, _ro(counts), _ro(np.bincount(row[lo], minlength=d.size)),
        _ro(np.bincount(row[hi], minlength=d.size)), _ro(n), _ro(lmean[H - 1 - d]), _ro(mean))


def exponential_tail_slope(dist, x_min=1.0, rows=None):
    """Slope ``s`` of ``ln P(x) ~ -s x`` for ``x >= x_min``: least squares on
    the log density of the non-empty bins (centres ``>= x_min``), summing the
    counts of the chosen depth ``rows`` (indices into ``dist.depths``; all by
    default).  NaN when fewer than two bins qualify."""
    c = dist.counts if rows is None else dist.counts[np.asarray(rows)]
    c = np.atleast_2d(c).sum(axis=0)
    centres = 0.5 * (dist.edges[1:] + dist.edges[:-1])
    ok = (centres >= x_min) & (c > 0)
    if ok.sum() < 2:
        return math.nan
    y = np.log(c[ok] / np.diff(dist.edges)[ok])
    return float(-np.polyfit(centres[ok], y, 1)[0])
