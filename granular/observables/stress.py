"""Stress distributions of a triangular pile: histograms of the bond forces
divided by their layer's mean force, per depth, and the slope of their
exponential tail (:func:`stress_distribution`, :func:`exponential_tail_slope`).
Re-exported by :mod:`granular.observables`.

* **Depth**: ``depth = H - 1 - layer`` of the bond's upper site (depth 0 =
  the top layer).  Forces are divided by the mean force of the bonds of their
  layer (all present bonds whose upper site is in it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granular.model.pile import TriangularPile
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError, RigidityError

from .._validation import check_edges

__all__ = ["StressDistribution", "stress_distribution", "exponential_tail_slope"]

_DEFAULT_STRESS_BINS = np.linspace(0.0, 10.0, 41)
_DEFAULT_STRESS_BINS.setflags(write=False)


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
    edges = check_edges(bins)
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
