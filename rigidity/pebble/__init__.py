"""The (k, l) pebble game and the rigidity decomposition it gives.

* :mod:`~rigidity.pebble.game` -- :class:`PebbleGame` (incremental bonds,
  pinned sites) and :func:`decompose`, the whole decomposition of a network;
* :mod:`~rigidity.pebble.decomposition` -- the :class:`Decomposition` result
  and the burn of the rigid clusters;
* :mod:`~rigidity.pebble.ordering` -- the locality orders in which
  :func:`decompose` meets the bonds;
* :mod:`~rigidity.pebble.sweep` -- :func:`percolation_sweep`, the whole
  rigidity-percolation sweep in one pass (clusters kept current bond by bond);
* :mod:`~rigidity.pebble.torus` -- the fixed-torus count of periodic
  networks (:func:`decompose_torus`, also ``decompose(network, torus=True)``).

The compiled kernels are the private ``_game_kernels``, ``_cluster_kernels``
and ``_ordering_kernels``.
"""

from .decomposition import Decomposition
from .game import PebbleGame, decompose
from .ordering import ORDER_METHODS, bond_order
from .sweep import SweepResult, percolation_sweep
from .torus import TorusDecomposition, bond_windings, decompose_torus

__all__ = ["PebbleGame", "decompose", "Decomposition", "bond_order", "ORDER_METHODS",
           "percolation_sweep", "SweepResult", "decompose_torus", "TorusDecomposition",
           "bond_windings"]
