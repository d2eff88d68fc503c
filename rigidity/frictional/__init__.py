"""Frictional disk packings: the exact rigidity decomposition.

* :mod:`~rigidity.frictional.decomposition` -- :class:`FrictionalNetwork`
  (disks, contacts, which contacts slide) and :func:`decompose_frictional`
  (rank, dof, redundant constraints, rigid clusters of disks with their
  rotations, overconstrained contacts), exact by linear algebra modulo random
  primes; also ``rigidity.decompose(frictional_network)``;
* :mod:`~rigidity.frictional.comparison` -- :func:`plain_33_count`, the
  field's (3, 3) multigraph count, which is not exact for disks.

Private: ``_linalg`` (the modular elimination), ``_kernels`` (its compiled
kernels).
"""

from .comparison import plain_33_count
from .decomposition import (
    TOUCH_RTOL,
    FrictionalDecomposition,
    FrictionalNetwork,
    decompose_frictional,
)

__all__ = ["FrictionalNetwork", "FrictionalDecomposition", "decompose_frictional",
           "plain_33_count", "TOUCH_RTOL"]
