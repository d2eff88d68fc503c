"""Mechanics of stiff granular piles (the triangular-pile model of Moukarzel 1998).

:class:`TriangularPile` builds isostatic (and overconstrained) triangular
piles top-down by the S/R/L rule, with their forces under gravity, and
computes the displacements induced by stretching one bond
(:meth:`TriangularPile.response`, a :class:`Response`).  Observables
(P_h(dy), stress distributions, growing vs dying statistics, the response
identity) live in :mod:`granular.observables`.  Built on :mod:`rigidity`.
"""

from . import observables
from .pile import Response, TriangularPile

__all__ = ["TriangularPile", "Response", "observables"]
