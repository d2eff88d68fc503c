"""Error and number helpers shared by the readers of :mod:`rigidity.io.formats`."""

from __future__ import annotations

import math

from rigidity.exceptions import InvalidNetworkError


def _err(path, msg, line=None):
    where = f"{path}:{line}" if line is not None else f"{path}"
    return InvalidNetworkError(f"{where}: {msg}")


def _number(path, line, col, text):
    try:
        v = float(text)
    except ValueError:
        raise _err(path, f"column {col!r}: {text!r} is not a number", line) from None
    if not math.isfinite(v):
        raise _err(path, f"column {col!r}: {text!r} is not finite", line)
    return v


def _index(path, line, col, text, n):
    try:
        v = int(text)
    except ValueError:
        raise _err(path, f"column {col!r}: {text!r} is not an integer site index",
                   line) from None
    if not 0 <= v < n:
        raise _err(path, f"column {col!r}: site {v} out of range [0, {n})", line)
    return v
