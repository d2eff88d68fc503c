"""The triangular-pile model: piles, their forces and their induced responses.

* :mod:`~granular.model.pile` -- :class:`TriangularPile` (S/R/L piles,
  isostatic or overconstrained, on the lattice or at an actual geometry);
* :mod:`~granular.model.lean` -- :class:`LeanPile`, one byte per site for
  very tall isostatic piles;
* :mod:`~granular.model.geometry` -- perturbed and polydisperse geometries;
* :mod:`~granular.model.response` -- the :class:`Response` result and the
  growth verdict; :mod:`~granular.model.propagation` -- the bottom-up
  propagation of isostatic responses; :mod:`~granular.model.histogram` --
  P_h, binned inside the propagation or from a full field;
* :mod:`~granular.model.elastic_response` -- responses of overconstrained
  piles restricted to the stretched bond's overconstrained region;
* :mod:`~granular.model.point_loads` -- the forces of a point overload.

Private: the compiled kernels (``_lattice_kernels``, ``_lattice_response``,
``_geometry_kernels``, ``_lean_kernels``), the exact rational pile (``_rational``) and the dispatch
behind :meth:`TriangularPile.response` (``_response_dispatch``).
"""

from .elastic_response import LocalResponse, LocalSolver
from .histogram import DisplacementHistogram, DisplacementHistogramEnsemble, displacement_histogram
from .lean import LeanPile
from .pile import TriangularPile
from .point_loads import floor_reactions, overload_forces
from .response import Response, classify_growth

__all__ = ["TriangularPile", "LeanPile", "Response", "classify_growth", "LocalSolver",
           "LocalResponse", "DisplacementHistogram", "DisplacementHistogramEnsemble",
           "displacement_histogram", "overload_forces", "floor_reactions"]
