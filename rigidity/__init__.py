"""Rigidity of 2D bar-joint and contact networks.

The pebble game (:class:`PebbleGame`, :func:`decompose`) decomposes any 2D
network into rigid clusters, overconstrained (self-stressed) regions and
isostatic parts, with its degrees of freedom and redundant bonds.
"""

from .decomposition import Decomposition, decompose
from .exceptions import (
    FloppyNetworkError,
    InvalidNetworkError,
    InvalidNetworkTypeError,
    RigidityError,
)
from .lattices import triangular_lattice, triangular_lattice_bonds
from .network import Network
from .pebble import PebbleGame

__all__ = [
    "Decomposition",
    "decompose",
    "Network",
    "PebbleGame",
    "triangular_lattice",
    "triangular_lattice_bonds",
    "RigidityError",
    "InvalidNetworkError",
    "InvalidNetworkTypeError",
    "FloppyNetworkError",
]

__version__ = "0.1.0"
