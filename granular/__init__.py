"""Mechanics of stiff granular piles (the triangular-pile model of Moukarzel 1998).

:class:`TriangularPile` builds isostatic (and overconstrained) triangular
piles top-down by the S/R/L rule, with their forces under gravity, and
computes the displacements induced by stretching one bond
(:meth:`TriangularPile.response`, a :class:`Response`).  Built on
:mod:`rigidity`.
"""

from .pile import Response, TriangularPile

__all__ = ["TriangularPile", "Response"]
