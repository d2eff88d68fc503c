"""The input checks of :mod:`granular`, shared by its constructors and studies:
sizes, bond indices, response arguments, histogram edges and heights, lists of
parameters, old spellings, and the memory model below.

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

import math

import numpy as np

from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidInputError, InvalidNetworkError, InvalidNetworkTypeError
from rigidity.memory import check_memory

__all__ = ["pile_memory", "check_pile_memory", "NETWORK_BYTES_PER_BOND", "resolve_alias",
           "check_pile_size", "check_bond_index", "check_response_args", "check_edges",
           "check_heights", "check_int_list", "check_float_list", "check_repeats"]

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


def check_edges(bins, name="bins"):
    """Validate histogram edges (1-d, >= 2, finite, strictly increasing);
    return them as a read-only float array.

    Examples
    --------
    >>> check_edges([0.0, 1.0, 2.5]).tolist()
    [0.0, 1.0, 2.5]
    """
    e = np.asarray(bins, dtype=float)
    if e.ndim != 1 or e.size < 2:
        raise InvalidInputError(f"{name} must be a 1-d array of at least 2 edges")
    if not np.all(np.isfinite(e)) or not np.all(np.diff(e) > 0):
        raise InvalidInputError(f"{name} must be finite and strictly increasing")
    return _ro(np.ascontiguousarray(e))


def check_heights(heights):
    """Validate heights (non-empty 1-d integers >= 0); return int64, read-only.

    Examples
    --------
    >>> check_heights([0, 5]).tolist()
    [0, 5]
    """
    h = np.asarray(heights)
    if h.ndim != 1 or h.size == 0 or h.dtype.kind not in "iu":
        raise InvalidNetworkTypeError("heights must be a non-empty 1-d array of integers")
    if np.any(h < 0):
        raise InvalidInputError("heights must be >= 0")
    return _ro(h.astype(np.int64))


def check_bond_index(bond, n_bonds):
    """``bond`` as an int in ``[0, n_bonds)``
    (:class:`~rigidity.exceptions.InvalidNetworkTypeError` for a non-integer,
    :class:`~rigidity.exceptions.InvalidNetworkError` out of range)."""
    if not isinstance(bond, (int, np.integer)) or isinstance(bond, bool):
        raise InvalidNetworkTypeError(f"bond must be an integer; got {bond!r}")
    if not 0 <= bond < n_bonds:
        raise InvalidNetworkError(f"bond {bond} out of range [0, {n_bonds})")
    return int(bond)


def check_response_args(precision, precisions, dl, grow_threshold):
    """Validate the arguments every ``response`` method shares: ``precision``
    one of ``precisions``, ``dl`` a finite number, ``grow_threshold > 0``
    (:class:`rigidity.exceptions.InvalidNetworkError` otherwise)."""
    if precision not in precisions:
        raise InvalidNetworkError(f"precision must be one of {precisions}; got {precision!r}")
    if not (isinstance(dl, (int, float)) and math.isfinite(dl)):
        raise InvalidNetworkError(f"dl must be a finite number; got {dl!r}")
    if not (isinstance(grow_threshold, (int, float)) and grow_threshold > 0):
        raise InvalidNetworkError(f"grow_threshold must be > 0; got {grow_threshold!r}")


def check_pile_size(H, width):
    """Validate the pile height and width; return ``(H, W)`` as ints.

    ``width=None`` gives ``W = H`` rounded up to even, at least 4 (periodic
    sides need an even width and LL != LR)."""
    if not isinstance(H, (int, np.integer)) or isinstance(H, bool) or H < 1:
        raise InvalidNetworkError(f"H must be an integer >= 1; got {H!r}")
    H = int(H)
    if width is None:
        return H, max(4, H + (H % 2))
    if not isinstance(width, (int, np.integer)) or isinstance(width, bool):
        raise InvalidNetworkTypeError(f"width must be an integer; got {width!r}")
    W = int(width)
    if W < 4 or W % 2:
        raise InvalidNetworkError(f"width must be even and >= 4 (periodic sides); got {W}")
    return H, W


def check_int_list(values, name, minimum=1):
    """Validate a non-empty sequence of integers ``>= minimum``; return a list."""
    try:
        vals = list(values)
    except TypeError:
        raise InvalidNetworkTypeError(
            f"{name} must be a sequence of integers; got {values!r}") from None
    if not vals:
        raise InvalidInputError(f"{name} must not be empty")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InvalidNetworkTypeError(f"{name} must hold integers; got {v!r}")
        if v < minimum:
            raise InvalidInputError(f"{name} must hold integers >= {minimum}; got {v}")
    return [int(v) for v in vals]


def check_float_list(values, name, low=0.0, high=1.0):
    """Validate a non-empty sequence of numbers in the open interval (low, high)."""
    try:
        vals = list(values)
    except TypeError:
        raise InvalidNetworkTypeError(
            f"{name} must be a sequence of numbers; got {values!r}") from None
    if not vals:
        raise InvalidInputError(f"{name} must not be empty")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise InvalidNetworkTypeError(f"{name} must hold numbers; got {v!r}")
        if not low < v < high:
            raise InvalidInputError(f"{name} must hold numbers in ({low}, {high}); got {v}")
    return [float(v) for v in vals]


def check_repeats(repeats):
    """Validate a repeat count (integer >= 1)."""
    return check_int_list([repeats], "repeats")[0]
