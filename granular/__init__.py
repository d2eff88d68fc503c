"""Mechanics of stiff granular piles (the triangular-pile model of Moukarzel 1998).

:class:`TriangularPile` builds isostatic (and overconstrained) triangular
piles top-down by the S/R/L rule, with their forces under gravity, and
computes the displacements induced by stretching one bond
(:meth:`TriangularPile.response`, a :class:`Response`); :class:`LeanPile`
is its one-byte-per-site variant for very tall isostatic piles.  Observables
(P_h(dy), stress distributions, growing vs dying statistics, the response
identity) live in :mod:`granular.observables`; declarative studies are run
by :func:`run_scene` (:mod:`granular.study.run`, imported on first use).  Built on
:mod:`rigidity`.
"""

from rigidity.exceptions import InvalidInputError, MemoryLimitError

from . import observables
from .exceptions import SceneError, SweepError
from .model import LeanPile, Response, TriangularPile
from .observables import (
    DisplacementHistogram,
    DisplacementHistogramEnsemble,
    displacement_histogram,
    exponential_tail_slope,
    response_identity,
    stress_distribution,
)

__all__ = ["TriangularPile", "LeanPile", "Response", "DisplacementHistogram",
           "DisplacementHistogramEnsemble", "displacement_histogram", "stress_distribution",
           "exponential_tail_slope", "response_identity", "run_scene", "observables",
           "InvalidInputError", "MemoryLimitError", "SceneError", "SweepError"]


def __getattr__(name):
    # the scene runner (planner, scenes, backends) is loaded only when asked for
    if name == "run_scene":
        from granular.study.run import run_scene
        return run_scene
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
