"""Rigidity of 2D bar-joint and contact networks.

The pebble game (:class:`PebbleGame`, :func:`decompose`) decomposes any 2D
network into rigid clusters, overconstrained (self-stressed) regions and
isostatic parts, with its degrees of freedom and redundant bonds.
:func:`solve_elastic` gives the forces and displacements of the network as a
linear elastic central-force network, and :func:`stiffness_scaling` splits
them into load and self stresses under ``k -> lambda k``.
"""

from .exceptions import (
    ConvergenceError,
    FloppyNetworkError,
    InvalidInputError,
    InvalidNetworkError,
    InvalidNetworkTypeError,
    MemoryLimitError,
    RigidityError,
)
from .frictional import (
    FrictionalDecomposition,
    FrictionalNetwork,
    decompose_frictional,
    plain_33_count,
)
from .lattices import triangular_lattice, triangular_lattice_bonds
from .mechanics import (
    ContactState,
    ElasticSolution,
    StiffnessScaling,
    disk_contacts,
    rigid_limit,
    rigidity_matrix,
    solve_elastic,
    solve_unilateral,
    stiffness_scaling,
)
from .network import Network
from .pebble import (
    Decomposition,
    PebbleGame,
    SweepResult,
    TorusDecomposition,
    decompose,
    percolation_sweep,
)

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
    "percolation_sweep",
    "SweepResult",
    "TorusDecomposition",
    "FrictionalNetwork",
    "FrictionalDecomposition",
    "decompose_frictional",
    "plain_33_count",
    "solve_unilateral",
    "rigid_limit",
    "ContactState",
    "disk_contacts",
    "triangular_lattice",
    "triangular_lattice_bonds",
    "RigidityError",
    "InvalidInputError",
    "InvalidNetworkError",
    "MemoryLimitError",
    "InvalidNetworkTypeError",
    "FloppyNetworkError",
    "ConvergenceError",
]

__version__ = "0.1.0"
