"""Checks shared by the :mod:`granular` constructors and studies.

Memory model of a pile (upper bounds of what the code allocates, in bytes;
``N = H W`` pile sites, ``n = N + W`` sites with the floor, ``m <= (2 +
[O_v > 0]) N`` bonds):

* build (:class:`granular.TriangularPile`): one uniform per site (8 N), the
  configuration (N), the forces (8 m); with ``O_v > 0`` a second uniform, the
  third-bond mask and bond offsets (17 N); at the actual geometry positions,
  radii and force tolerances (24 n + 8 m) plus 32 n of temporaries;
* a full (non-streaming) float response: mantissas and displacements (32 n);
* a network for the pebble game and elastic solves (positions, bonds, the
  rigidity matrix, the stiffness matrix and its sparse factor): counted as
  ``NETWORK_BYTES_PER_BOND`` per bond, a generous allowance for the factor's
  fill on these banded (width ~ W) systems; an estimate, not a bound.
"""

from __future__ import annotations

from rigidity.exceptions import InvalidInputError
from rigidity.memory import check_memory

__all__ = ["pile_memory", "check_pile_memory", "NETWORK_BYTES_PER_BOND", "resolve_alias"]

#: bytes per bond allowed for a Network, its pebble game and its elastic solve
NETWORK_BYTES_PER_BOND = 600


def pile_memory(H, W, overconstraint=0.0, geometry="lattice", *, response=True,
                network=False) -> int:
    """Estimated peak bytes of a pile of ``H x W`` (see the module docs).

    >>> pile_memory(1000, 1000) / 2**20 < 100
    True
    >>> pile_memory(10**6, 10**6) / 2**40 > 7
    True
    """
    N = int(H) * int(W)
    n = N + int(W)
    over = overconstraint > 0
    m = (3 if over else 2) * N
    total = 9 * N + 8 * m
    if over:
        total += 17 * N
    if geometry != "lattice":
        total += 56 * n + 8 * m
    if response:
        total += 32 * n
    if network:
        total += NETWORK_BYTES_PER_BOND * m
    return total


def check_pile_memory(H, W, overconstraint=0.0, geometry="lattice", *, what=None,
                      limit=None, **kw) -> int:
    """:func:`pile_memory`, checked against the memory limit
    (:func:`rigidity.memory.check_memory`); returns the estimate."""
    est = pile_memory(H, W, overconstraint, geometry, **kw)
    check_memory(est, what or f"a pile of H = {H}, W = {W}", limit)
    return est


def resolve_alias(value, old_value, name, old_name, default=None):
    """A parameter given under its name or its old spelling (not both).

    >>> resolve_alias(None, 0.2, "polydispersity", "dR")
    0.2
    >>> resolve_alias(0.1, 0.2, "polydispersity", "dR")
    Traceback (most recent call last):
    ...
    rigidity.exceptions.InvalidInputError: give polydispersity or its old spelling dR, not both
    """
    if value is not None and old_value is not None:
        raise InvalidInputError(f"give {name} or its old spelling {old_name}, not both")
    if value is not None:
        return value
    if old_value is not None:
        return old_value
    if default is None:
        raise InvalidInputError(f"{name} is required")
    return default
