"""P_h(dy): log-binned histograms of the induced vertical displacements at
chosen heights, from a full field or accumulated inside a streaming
propagation (re-exported by :mod:`granular.observables`).

Conventions
-----------
* **Height** ``h``: the sites ``h`` layers above the perturbed bond's upper
  site, i.e. layer ``base_layer + h``.  :func:`displacement_histogram` takes
  ``base_layer`` (default 0, the layer of the bottom bonds); the streaming
  histograms of :meth:`granular.TriangularPile.response` and
  :meth:`granular.model.lean.LeanPile.response` (``heights=...``) use the layer of
  the perturbed bond's upper site (0 for the bottom bonds).
* **Log-binning of** ``|dy|``: edges in ``ln |dy|`` (natural log); float
  responses are binned from the per-layer representation ``dy = mantissa *
  2**exponent[layer]`` without forming ``dy``, so ``|dy|`` far beyond float64
  is fine.  ``ln |dy| = log(|ldexp(m, e)|)`` if ``-1000 < e < 1000``, else
  ``log(|m|) + e ln 2``; one numba kernel
  (:func:`granular.model._lattice_response.bin_layer`) does this for full fields and
  inside the streaming propagation, so both give the same counts.  Bins are
  half-open ``[a, b)`` except the last, ``[a, b]`` (as :func:`numpy.histogram`).
* Positive and negative ``dy`` are counted separately; exact zeros, values
  below the first edge, above the last edge, and non-finite values each have
  their own count, so the counts of one height always add up to the width
  ``W`` (times the number of samples): nothing is dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidInputError, InvalidNetworkTypeError, RigidityError

from .._validation import check_edges, check_heights
from . import _lattice_response
from .response import Response

__all__ = ["DEFAULT_LOG_BINS", "DisplacementHistogram", "DisplacementHistogramEnsemble",
           "displacement_histogram", "check_heights", "check_edges"]

#: Default edges in ``ln |dy|``: width 0.5 from -50 to 1000 (|dy| up to e^1000).
DEFAULT_LOG_BINS = np.arange(-50.0, 1000.0 + 0.25, 0.5)
DEFAULT_LOG_BINS.setflags(write=False)


def _bin_counts(values, edges):
    """Counts of finite ``values`` in ``edges`` (numpy.histogram rules) plus
    the numbers below the first and above the last edge (exact responses)."""
    nb = edges.size - 1
    idx = np.searchsorted(edges, values, side="right") - 1
    idx[values == edges[-1]] = nb - 1
    below = int(np.count_nonzero(idx < 0))
    above = int(np.count_nonzero(idx >= nb))
    ok = (idx >= 0) & (idx < nb)
    return np.bincount(idx[ok], minlength=nb), below, above


# ------------------------------------------------------------------- result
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

    @classmethod
    def _from_kernel(cls, heights, edges, hpos, hneg, hmisc, n_samples=1):
        """From the arrays filled by :func:`granular.model._lattice_response.bin_layer`."""
        return cls(heights, edges, _ro(hpos), _ro(hneg), _ro(hmisc[:, 0].copy()),
                   _ro(hmisc[:, 1:3].copy()), _ro(hmisc[:, 3:5].copy()),
                   _ro(hmisc[:, 5].copy()), n_samples)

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

    def equal_counts(self, other) -> bool:
        """Whether ``other`` has the same heights, edges, counts and samples."""
        return all(np.array_equal(getattr(self, f), getattr(other, f)) for f in
                   ("heights", "edges", "positive", "negative", "zeros", "below", "above",
                    "nonfinite", "n_samples"))

    def __add__(self, other):
        if not isinstance(other, DisplacementHistogram):
            return NotImplemented
        if not (np.array_equal(self.heights, other.heights)
                and np.array_equal(self.edges, other.edges)):
            raise InvalidInputError("histograms with different heights or edges cannot be added")
        return DisplacementHistogram(
            self.heights, self.edges, *(_ro(getattr(self, f) + getattr(other, f)) for f in
                                        ("positive", "negative", "zeros", "below", "above",
                                         "nonfinite")),
            n_samples=self.n_samples + other.n_samples)

    def __repr__(self):
        return (f"DisplacementHistogram(heights={self.heights.tolist()}, "
                f"n_bins={self.edges.size - 1}, n_samples={self.n_samples}, "
                f"total={self.total.tolist()}, zeros={self.zeros.tolist()})")


def _exact_sign_log(response, k, W):
    """``(sign, ln|dy|)`` of layer ``k`` of an exact (rational) response."""
    Y = response.exact[1][k * W:(k + 1) * W]
    sign = np.array([(y > 0) - (y < 0) for y in Y], dtype=np.int8)
    logs = np.array([math.log(abs(y.numerator)) - math.log(y.denominator) if y else -math.inf
                     for y in Y])
    return sign, logs


class DisplacementHistogramEnsemble:
    """Accumulator of :func:`displacement_histogram` over many responses
    (counts add; :attr:`histogram` is a frozen snapshot).

    :meth:`add` takes full-field responses, and streaming ones that carry a
    histogram with the same heights and edges (``response(...,
    streaming=True, heights=..., bins=...)``; their base layer, the layer of
    the perturbed bond's upper site, must be :attr:`base_layer`).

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
    >>> s = DisplacementHistogramEnsemble(heights=[0, 5, 9])
    >>> for b in pile.bottom_bonds():
    ...     _ = s.add(pile.response(int(b), streaming=True, heights=[0, 5, 9]))
    >>> s.histogram.equal_counts(h)
    True
    """

    def __init__(self, heights, bins=DEFAULT_LOG_BINS, *, base_layer=0):
        self.edges = check_edges(bins)
        self.heights = check_heights(heights)
        if not isinstance(base_layer, (int, np.integer)) or base_layer < 0:
            raise InvalidInputError(f"base_layer must be an integer >= 0; got {base_layer!r}")
        self.base_layer = int(base_layer)
        n_h, nb = self.heights.size, self.edges.size - 1
        self._pos = np.zeros((n_h, nb), np.int64)
        self._neg = np.zeros((n_h, nb), np.int64)
        self._misc = np.zeros((n_h, 6), np.int64)   # zeros, below +-, above +-, nonfinite
        self._kedges = np.array(self.edges)           # writable copy for the kernel
        self.n_samples = 0

    def add(self, response):
        """Add the sites of ``response`` (a full-field :class:`Response`, or a
        streaming one carrying a matching :attr:`Response.histogram`)."""
        if not isinstance(response, Response):
            raise InvalidNetworkTypeError(f"expected a Response; got {type(response).__name__}")
        if response.streaming:
            return self._add_streamed(response)
        H = response.exponent.size
        W = response.dy.size // (H + 1)
        layers = self.heights + self.base_layer
        if np.any(layers >= H):
            raise InvalidInputError(
                f"heights {self.heights.tolist()} above layer {self.base_layer} exceed the "
                f"pile's {H} layers")
        if response.exact is None:
            m = np.asarray(response.dy if response.dy_mantissa is None
                           else response.dy_mantissa, dtype=float)
            expo = response.exponent if response.dy_mantissa is not None else None
            for j, k in enumerate(layers.tolist()):
                _lattice_response.bin_layer(np.array(m[k * W:(k + 1) * W]),
                                        0 if expo is None else int(expo[k]), self._kedges, j,
                                        self._pos, self._neg, self._misc)
        else:
            for j, k in enumerate(layers.tolist()):
                sign, logs = _exact_sign_log(response, k, W)
                self._misc[j, 0] += int(np.count_nonzero(sign == 0))
                for col, s, out in ((0, 1, self._pos), (1, -1, self._neg)):
                    c, lo, hi = _bin_counts(logs[sign == s], self.edges)
                    out[j] += c
                    self._misc[j, 1 + col] += lo
                    self._misc[j, 3 + col] += hi
        self.n_samples += 1
        return self

    def add_field(self, dy, width):
        """Add one displacement field given as a plain array, layer by layer.

        Parameters
        ----------
        dy : array_like of float, shape (n_layers * width,)
            ``dy[k * width:(k + 1) * width]`` is layer ``k`` (any network laid
            out in layers, e.g. the active contact network of a stiff pile);
            binned as float64 with :func:`displacement_histogram`'s rules
            (exact zeros and non-finite values counted apart).
        width : int
            Sites per layer (>= 1, dividing ``len(dy)``).

        Returns
        -------
        DisplacementHistogramEnsemble
            ``self``; cost O(width log n_bins) per height.

        Examples
        --------
        >>> import numpy as np
        >>> from granular.observables import DisplacementHistogramEnsemble
        >>> ens = DisplacementHistogramEnsemble([0, 1], bins=[-1.0, 0.0, 1.0])
        >>> h = ens.add_field([0.5, -2.0, 0.0, 1.0], 2).histogram
        >>> h.positive.tolist(), h.negative.tolist(), h.zeros.tolist()
        ([[1, 0], [0, 1]], [[0, 1], [0, 0]], [0, 1])
        """
        if not isinstance(width, (int, np.integer)) or isinstance(width, bool) or width < 1:
            raise InvalidInputError(f"width must be an integer >= 1; got {width!r}")
        y = np.asarray(dy)
        if y.ndim != 1 or y.dtype.kind not in "fiu":
            raise InvalidNetworkTypeError("dy must be a 1-d array of real numbers")
        if y.size % width:
            raise InvalidInputError(f"len(dy) = {y.size} is not a multiple of width = {width}")
        n_layers = y.size // width
        layers = self.heights + self.base_layer
        if np.any(layers >= n_layers):
            raise InvalidInputError(
                f"heights {self.heights.tolist()} above layer {self.base_layer} exceed the "
                f"field's {n_layers} layers")
        y = y.astype(np.float64, copy=False)
        for j, k in enumerate(layers.tolist()):
            _lattice_response.bin_layer(np.ascontiguousarray(y[k * width:(k + 1) * width]), 0,
                                       self._kedges, j, self._pos, self._neg, self._misc)
        self.n_samples += 1
        return self

    def _add_streamed(self, response):
        h = response.histogram
        if h is None:
            raise RigidityError(
                "P_h needs the full field or a streamed histogram: use response(..., "
                "streaming=False) or response(..., streaming=True, heights=..., bins=...)")
        base = response.histogram_base_layer
        if not (np.array_equal(h.heights, self.heights) and np.array_equal(h.edges, self.edges)
                and base == self.base_layer):
            raise InvalidInputError(
                "the streamed histogram has other heights, edges or base layer "
                f"(layer {base}) than this ensemble (layer {self.base_layer})")
        self._pos += h.positive
        self._neg += h.negative
        self._misc[:, 0] += h.zeros
        self._misc[:, 1:3] += h.below
        self._misc[:, 3:5] += h.above
        self._misc[:, 5] += h.nonfinite
        self.n_samples += h.n_samples
        return self

    def __repr__(self):
        return (f"DisplacementHistogramEnsemble(heights={self.heights.tolist()}, "
                f"n_bins={self.edges.size - 1}, n_samples={self.n_samples})")

    @property
    def histogram(self) -> DisplacementHistogram:
        """The counts so far (a frozen :class:`DisplacementHistogram`)."""
        return DisplacementHistogram._from_kernel(self.heights, self.edges, self._pos.copy(),
                                                  self._neg.copy(), self._misc,
                                                  self.n_samples)


def displacement_histogram(response, heights, bins=DEFAULT_LOG_BINS, *, base_layer=0):
    """P_h(dy): the distribution of ``dy`` over the sites ``h`` layers above
    the perturbation, both signs, log-binned in ``|dy|``.

    Parameters
    ----------
    response : Response
        A full-field response (any precision; ``"float"`` responses are binned
        from their mantissas and per-layer exponents, so ``|dy|`` beyond
        float64 is fine).  For streaming responses ask the propagation for
        the histogram instead (``response(b, streaming=True, heights=h)``,
        then :attr:`Response.histogram`).
    heights : array_like of int
        Heights ``h >= 0``; the layer binned is ``base_layer + h``.
    bins : array_like, default :data:`DEFAULT_LOG_BINS`
        Increasing edges in ``ln |dy|``.
    base_layer : int, default 0
        Layer of the perturbed bond's upper site (0 for bottom bonds).

    Returns
    -------
    DisplacementHistogram
        Exact counts (no sampling); cost O(W log n_bins) per height.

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
