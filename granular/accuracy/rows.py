"""Shared pieces of :mod:`granular.accuracy.runner`: the result row, timing and
input checks (private)."""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["AccuracyRow", "timed"]


@dataclass(frozen=True, repr=False, eq=False)
class AccuracyRow:
    """One measured point of an accuracy-vs-time table.

    Attributes
    ----------
    part : int
        1 precision modes, 2 samples per point, 3 overconstrained solvers,
        4 pebble game vs numerical rank, 5 contact solvers.
    table : str
        Sub-table of the part (e.g. ``"lnDy"``, ``"identity"``, ``"generic"``).
    method : str
        What was run (e.g. ``"float"``, ``"cg"``, ``"svd default tol"``).
    size : int
        ``H`` (parts 1-3), the number of sites (part 4) or of free disks
        (part 5).
    param : float or None
        Tolerance (parts 3, 4, 5) or samples per point (part 2).
    error : float or None
        The error against the part's reference (see the part's function);
        ``0.0`` means exactly equal; None when it was not measured (no
        reference, or not run).
    time : float or None
        Wall time in seconds (median of ``repeats`` runs); None if not run.
    repeats : int
        Runs behind ``time`` (0: not run).
    extra : dict
        Further numbers of the row (JSON-serialisable).
    note : str
        Why a value is missing, or what is special about the row.
    """

    part: int
    table: str
    method: str
    size: int
    param: float | None
    error: float | None
    time: float | None
    repeats: int
    extra: dict = field(default_factory=dict)
    note: str = ""

    def as_dict(self):
        """The row as a JSON-ready dict (non-finite floats as strings)."""
        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return repr(v)
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, (list, tuple)):
                return [clean(x) for x in v]
            if isinstance(v, np.generic):
                return clean(v.item())
            return v
        return clean({"part": self.part, "table": self.table, "method": self.method,
                      "size": self.size, "param": self.param, "error": self.error,
                      "time": self.time, "repeats": self.repeats, "extra": self.extra,
                      "note": self.note})

    def __repr__(self):
        err = "None" if self.error is None else f"{self.error:.3g}"
        t = "None" if self.time is None else f"{self.time:.3g}"
        return (f"AccuracyRow(part={self.part}, table={self.table!r}, method={self.method!r}, "
                f"size={self.size}, param={self.param!r}, error={err}, time={t}, "
                f"repeats={self.repeats})")


def timed(fn, repeats, *, long=2.0):
    """Median wall time of ``repeats`` calls of ``fn`` and the last result.

    A first call longer than ``long`` seconds is not repeated.  Returns
    ``(median_seconds, n_runs, result)``."""
    ts, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
        if ts[0] > long:
            break
    return statistics.median(ts), len(ts), out


