"""Rigidity of 2D bar-joint and contact networks.

The pebble game (:class:`PebbleGame`, :func:`decompose`) decomposes any 2D
network into rigid clusters, overconstrained (self-stressed) regions and
isostatic parts, with its degrees of freedom and redundant bonds.
:func:`solve_elastic` gives the forces and displacements of the network as a
linear elastic central-force network, and :func:`stiffness_scaling` splits
them into load and self stresses under ``k -> lambda k``.
"""

from .contacts import ContactState, disk_contacts, rigid_limit, solve_unilateral
from .decomposition import Decomposition, decompose
from .elastic import ElasticSolution, rigidity_matrix, solve_elastic
from .frictional import (
    FrictionalDecomposition,
    FrictionalNetwork,
    decompose_frictional,
    plain_33_count,
)
from .exceptions import (
    ConvergenceError,
    FloppyNetworkError,
    InvalidNetworkError,
    InvalidNetworkTypeError,
    RigidityError,
)
from .lattices import triangular_lattice, triangular_lattice_bonds
from .network import Network
from .pebble import PebbleGame
from .stiffness import StiffnessScaling, stiffness_scaling

__all__ = [
    "Decomposition",
    "decompose",
    "Network",
    "PebbleGame",
    "rigidity_matrix",
    "solve_elastic",
    "ElasticSolution",
    "stiffness_scaling",
    "StiffnessScaling",
    "solve_unilateral",
    "rigid_limit",
    "ContactState",
    "disk_contacts",
    "triangular_lattice",
    "triangular_lattice_bonds",
    "FrictionalNetwork",
    "FrictionalDecomposition",
    "decompose_frictional",
    "plain_33_count",
    "RigidityError",
    "InvalidNetworkError",
    "InvalidNetworkTypeError",
    "FloppyNetworkError",
    "ConvergenceError",
]

__version__ = "0.1.0"
