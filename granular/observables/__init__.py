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

:func:`response_statistics` lives in :mod:`granular.observables.growth`,
:func:`response_identity` in :mod:`granular.observables.identity`, the stress
distributions in :mod:`granular.observables.stress`, P_h
(:func:`displacement_histogram`, also accumulated inside streaming
propagations) in :mod:`granular.model.histogram`; all are re-exported here.
The pantograph motifs (:mod:`~granular.observables.pantograph`), the 1D
chain (:mod:`~granular.observables.chain1d`) and the stiff limit O_v(I)
(:mod:`~granular.observables.stiff_limit`) are modules of their own.
"""

from granular.model.histogram import (
    DEFAULT_LOG_BINS,
    DisplacementHistogram,
    DisplacementHistogramEnsemble,
    displacement_histogram,
)

from .growth import ResponseStatistics, response_statistics
from .identity import ResponseIdentity, response_identities, response_identity
from .stress import StressDistribution, exponential_tail_slope, stress_distribution

__all__ = [
    "DEFAULT_LOG_BINS", "DisplacementHistogram", "DisplacementHistogramEnsemble",
    "displacement_histogram", "StressDistribution", "stress_distribution",
    "exponential_tail_slope", "ResponseStatistics", "response_statistics",
    "ResponseIdentity", "response_identity", "response_identities",
]
