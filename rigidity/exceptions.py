"""The exception hierarchy of :mod:`rigidity` (and :mod:`granular`).

All errors raised on purpose derive from :class:`RigidityError`.  Errors about
bad input also derive from the matching builtin (``ValueError`` or
``TypeError``) so that generic handlers keep working.
"""

from __future__ import annotations

__all__ = [
    "RigidityError",
    "InvalidInputError",
    "InvalidNetworkError",
    "MemoryLimitError",
    "InvalidNetworkTypeError",
    "FloppyNetworkError",
    "ConvergenceError",
]


class RigidityError(Exception):
    """Base class of every exception raised on purpose by this package."""


class InvalidInputError(RigidityError, ValueError):
    """An input value is invalid (out of range, inconsistent, not allowed).

    Raised before anything is computed; the message names the offending
    argument and value.  Base of the more specific input errors.
    """


class InvalidNetworkError(InvalidInputError):
    """A network (positions, bonds, pinned sites, box) is malformed.

    Raised before any kernel runs; the message names the offending array,
    index or value.
    """


class MemoryLimitError(InvalidInputError, MemoryError):
    """A computation would need more memory than the limit allows.

    Raised before anything is allocated, from an estimate of the peak
    memory; the message names the computation, the estimate and the limit,
    and how to raise it (:func:`rigidity.memory.memory_limit`).
    """


class InvalidNetworkTypeError(RigidityError, TypeError):
    """An input has the wrong container type or dtype kind."""


class FloppyNetworkError(RigidityError):
    """A computation needs rigidity that the network does not have."""


class ConvergenceError(RigidityError):
    """An iterative solver stopped (iteration limit) before it reached its
    tolerance, so its answer cannot be trusted."""
