"""Mechanics of central-force networks: linear elastic solves, the
stiffness-scaling split into load and self stresses, and push-only
(unilateral) contacts with their rigid limit.

* :mod:`~rigidity.mechanics.elastic` -- :func:`rigidity_matrix`,
  :func:`solve_elastic`;
* :mod:`~rigidity.mechanics.stiffness` -- :func:`stiffness_scaling`
  (``f(lambda) = f_load + lambda f_self``);
* :mod:`~rigidity.mechanics.contacts` -- :func:`solve_unilateral`,
  :func:`rigid_limit`, :func:`disk_contacts`.

Private modules: ``_elastic_linalg`` (the sparse solves), ``_contact_state``,
``_contact_linalg``, ``_contact_block`` (the contact solvers),
``_disk_contacts`` (candidate contacts of disk packings).
"""

from .contacts import ContactState, disk_contacts, rigid_limit, solve_unilateral
from .elastic import ElasticSolution, rigidity_matrix, solve_elastic
from .stiffness import StiffnessScaling, stiffness_scaling

__all__ = ["rigidity_matrix", "solve_elastic", "ElasticSolution", "stiffness_scaling",
           "StiffnessScaling", "solve_unilateral", "rigid_limit", "ContactState",
           "disk_contacts"]
