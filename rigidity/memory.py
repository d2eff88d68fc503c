"""Memory estimates checked against a limit before large allocations.

Every constructor or run that allocates in proportion to its input size
estimates its peak memory first and calls :func:`check_memory`, so a size
that cannot fit fails at once with a :class:`~rigidity.exceptions.MemoryLimitError`
naming the computation, the estimate and the limit, instead of a raw numpy
``MemoryError`` (or the machine swapping) part-way through.

The limit is, in this order: the ``limit`` argument where a function takes
one, the environment variable ``ISOSTATIC_MEMORY_LIMIT`` (bytes, or a number
with a unit ``kB``, ``MB``, ``GB``, ``TB``, ``KiB``, ``MiB``, ``GiB``,
``TiB``; ``none`` switches the check off), or 90 % of the machine's physical
memory.  Estimates are upper bounds of the arrays the code allocates
(documented where they are computed), not measurements.
"""

from __future__ import annotations

import os
import re

from .exceptions import InvalidInputError, MemoryLimitError

__all__ = ["memory_limit", "check_memory", "format_bytes", "ENV_VAR"]

#: environment variable that sets the limit
ENV_VAR = "ISOSTATIC_MEMORY_LIMIT"
_UNITS = {"": 1, "b": 1, "kb": 10**3, "mb": 10**6, "gb": 10**9, "tb": 10**12,
          "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}


def _physical_memory() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def parse_bytes(text) -> float:
    """``"16GiB"``, ``"500 MB"``, ``"1e9"`` or a number -> bytes; ``"none"`` -> inf.

    >>> parse_bytes("2 GiB"), parse_bytes(1000), parse_bytes("none")
    (2147483648.0, 1000.0, inf)
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        s = str(text).strip().lower()
        if s in ("none", "inf", "off"):
            return float("inf")
        m = re.fullmatch(r"([0-9.]+(?:e[+-]?[0-9]+)?)\s*([a-z]*)", s)
        if m is None or m.group(2) not in _UNITS:
            raise InvalidInputError(
                f"memory limit must be a number of bytes or a number with a unit "
                f"(kB, MB, GB, TB, KiB, MiB, GiB, TiB) or 'none'; got {text!r}")
        value = float(m.group(1)) * _UNITS[m.group(2)]
    if not value > 0:
        raise InvalidInputError(f"memory limit must be > 0; got {text!r}")
    return value


def memory_limit(limit=None) -> float:
    """The memory limit in bytes (``inf``: no check); see the module docs."""
    if limit is not None:
        return parse_bytes(limit)
    env = os.environ.get(ENV_VAR)
    if env:
        return parse_bytes(env)
    phys = _physical_memory()
    return float("inf") if phys is None else 0.9 * phys


def format_bytes(n) -> str:
    """Human-readable size (powers of 1024).

    >>> format_bytes(7.28 * 2**40), format_bytes(512)
    ('7.28 TiB', '512 B')
    """
    n = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"   # pragma: no cover


def check_memory(estimate, what, limit=None) -> None:
    """Raise :class:`MemoryLimitError` if ``estimate`` bytes exceed the limit.

    ``what`` names the computation in the message (e.g. ``"TriangularPile(H=10^6,
    W=10^6)"``).

    >>> check_memory(10**6, "a small pile")
    >>> check_memory(10**15, "a huge pile", limit="1 GiB")
    Traceback (most recent call last):
    ...
    rigidity.exceptions.MemoryLimitError: a huge pile needs about 909 TiB, above the \
memory limit of 1 GiB (set ISOSTATIC_MEMORY_LIMIT, e.g. to '64GiB' or 'none', to change it)
    """
    lim = memory_limit(limit)
    if estimate > lim:
        raise MemoryLimitError(
            f"{what} needs about {format_bytes(estimate)}, above the memory limit of "
            f"{format_bytes(lim)} (set {ENV_VAR}, e.g. to '64GiB' or 'none', to change it)")
