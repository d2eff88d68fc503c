"""Input validation, in one place.

Every public entry point calls these helpers before any compiled kernel runs.
Nothing is silently repaired: a problem raises
:class:`~rigidity.exceptions.InvalidNetworkError` (a ``ValueError``) or
:class:`~rigidity.exceptions.InvalidNetworkTypeError` (a ``TypeError``) whose
message names the array, the index and the value at fault.
"""

from __future__ import annotations

import numbers

import numpy as np

from .exceptions import InvalidNetworkError, InvalidNetworkTypeError
from .jit import jit

__all__ = [
    "validate_n_sites",
    "validate_positions",
    "validate_bonds",
    "validate_pinned",
    "validate_box",
    "validate_kl",
    "check_bond_lengths",
    "validate_stiffness",
    "validate_mismatch",
    "validate_elastic_inputs",
    "validate_loads",
    "check_elastic_range",
    "validate_scale",
    "validate_elastic_decomposition",
]

INDEX_DTYPE = np.int64


def validate_n_sites(n_sites) -> int:
    """Return ``n_sites`` as a non-negative Python int."""
    if isinstance(n_sites, bool) or not isinstance(n_sites, numbers.Integral):
        raise InvalidNetworkTypeError(
            f"n_sites must be a non-negative integer; got {type(n_sites).__name__}"
        )
    n_sites = int(n_sites)
    if n_sites < 0:
        raise InvalidNetworkError(f"n_sites must be >= 0; got {n_sites}")
    return n_sites


def validate_kl(k, l) -> tuple[int, int]:
    """Check the (k, l) pebble-game parameters: integers with 0 <= l < 2k."""
    for name, v in (("k", k), ("l", l)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise InvalidNetworkTypeError(f"{name} must be an integer; got {v!r}")
    k, l = int(k), int(l)
    if k < 1:
        raise InvalidNetworkError(f"k must be >= 1; got k={k}")
    if not 0 <= l < 2 * k:
        raise InvalidNetworkError(f"(k, l) pebble games need 0 <= l < 2k; got k={k}, l={l}")
    return k, l


def validate_positions(positions) -> np.ndarray:
    """Return positions as a C-contiguous float64 array of shape (n, 2)."""
    arr = np.asarray(positions)
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)
    ):
        raise InvalidNetworkTypeError(
            f"positions must be a real numeric array; got dtype {arr.dtype}"
        )
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidNetworkError(f"positions must have shape (n, 2); got {arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad.any(axis=1))[0])
        raise InvalidNetworkError(
            f"positions must be finite; site {i} has coordinates {arr[i].tolist()}"
        )
    return arr


def validate_bonds(
    bonds, n_sites: int, duplicates: str = "raise", keep_int32: bool = False
) -> np.ndarray:
    """Return bonds as a C-contiguous int64 (or, with ``keep_int32``, int32) array, shape (m, 2).

    Parameters
    ----------
    bonds : array_like of int, shape (m, 2)
    n_sites : int
    duplicates : {"raise", "merge"}
        ``"raise"`` (default): a bond listed twice (in either orientation) is an
        error.  ``"merge"``: keep the first occurrence of each bond, drop the
        rest (explicitly requested, so not a silent repair).
    keep_int32 : bool, default False
        Return C-contiguous int32 bonds as they are (checked, not copied), to
        spare the memory of an int64 copy of large bond lists.
    """
    if duplicates not in ("raise", "merge"):
        raise InvalidNetworkError(f"duplicates must be 'raise' or 'merge'; got {duplicates!r}")
    arr = np.asarray(bonds)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        if arr.size == 0 and arr.ndim == 2 and arr.shape[1] == 2:
            arr = arr.astype(INDEX_DTYPE)
        else:
            raise InvalidNetworkTypeError(
                f"bonds must be an integer array of site indices; got dtype {arr.dtype}"
            )
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidNetworkError(f"bonds must have shape (m, 2); got {arr.shape}")
    if not (keep_int32 and arr.dtype == np.int32):
        arr = np.ascontiguousarray(arr, dtype=INDEX_DTYPE)
    arr = np.ascontiguousarray(arr)
    if arr.size:
        keep = np.ones(arr.shape[0], dtype=np.bool_)
        code, i, j = _bond_check_kernel(arr, n_sites, duplicates == "merge", keep)
        if code == 1:
            raise InvalidNetworkError(
                f"bond {i} = {arr[i].tolist()} has a site index out of range "
                f"[0, {n_sites})"
            )
        if code == 2:
            raise InvalidNetworkError(f"bond {i} = {arr[i].tolist()} is a self-loop")
        if code == 3:
            lo, hi = sorted(arr[i].tolist())
            raise InvalidNetworkError(
                f"duplicate bond: bonds {i} and {j} both join sites "
                f"{lo} and {hi} (pass duplicates='merge' "
                "to keep the first of each)"
            )
        if code == 4:
            arr = np.ascontiguousarray(arr[keep])
    return arr


@jit
def _bond_check_kernel(ends, n, merge, keep):
    """Range, self-loop and duplicate check of a bond list in O(n + m).

    Returns ``(code, i, j)``: 0 all good; 1 bond ``i`` is the first with an
    end out of ``[0, n)``; 2 bond ``i`` is the first self-loop; 3 bonds
    ``i < j`` are the first two copies of the smallest duplicated pair
    ``(lo, hi)`` (lexicographic); 4 (``merge``) duplicates found, ``keep`` is
    False on every copy after the first.  Bonds are bucketed by their smaller
    end with a stable counting sort; within a bucket a copy is detected by a
    stamp on the larger end (no hashing, no comparison sort).
    """
    m = ends.shape[0]
    loop = -1
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        if a < 0 or a >= n or b < 0 or b >= n:
            return 1, i, 0
        if a == b and loop < 0:
            loop = i
    if loop >= 0:
        return 2, loop, 0
    start = np.zeros(n + 1, dtype=np.int64)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        start[(a if a < b else b) + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    idx = np.empty(m, dtype=np.int64)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        lo = a if a < b else b
        idx[fill[lo]] = i
        fill[lo] += 1
    mark = fill  # reused: mark[h] == v when (v, h) was met in bucket v
    mark[:] = -1
    first = np.empty(n, dtype=np.int64)
    found = False
    for v in range(n):
        best_h = n
        best_i = -1
        best_j = -1
        for t in range(start[v], start[v + 1]):
            i = idx[t]
            a = ends[i, 0]
            b = ends[i, 1]
            h = a if a > b else b
            if mark[h] == v:
                found = True
                if merge:
                    keep[i] = False
                elif h < best_h:
                    best_h = h
                    best_i = first[h]
                    best_j = i
            else:
                mark[h] = v
                first[h] = i
        if best_i >= 0:
            return 3, best_i, best_j
    if found:
        return 4, 0, 0
    return 0, 0, 0


def validate_pinned(pinned, n_sites: int) -> np.ndarray:
    """Return pinned site indices as a sorted int64 array (possibly empty)."""
    if pinned is None:
        return np.zeros(0, dtype=INDEX_DTYPE)
    arr = np.asarray(pinned)
    if arr.dtype == bool:
        if arr.shape != (n_sites,):
            raise InvalidNetworkError(
                f"a boolean pinned mask must have shape ({n_sites},); got {arr.shape}"
            )
        return np.flatnonzero(arr).astype(INDEX_DTYPE)
    if arr.size == 0:
        return np.zeros(0, dtype=INDEX_DTYPE)
    if not np.issubdtype(arr.dtype, np.integer):
        raise InvalidNetworkTypeError(
            f"pinned must be integer site indices or a boolean mask; got dtype {arr.dtype}"
        )
    if arr.ndim != 1:
        raise InvalidNetworkError(f"pinned must be one-dimensional; got shape {arr.shape}")
    arr = arr.astype(INDEX_DTYPE)
    out = (arr < 0) | (arr >= n_sites)
    if out.any():
        i = int(np.flatnonzero(out)[0])
        raise InvalidNetworkError(
            f"pinned[{i}] = {int(arr[i])} is out of range [0, {n_sites})"
        )
    s = np.sort(arr)
    d = np.flatnonzero(s[1:] == s[:-1])
    if d.size:
        raise InvalidNetworkError(f"pinned site {int(s[d[0]])} is listed more than once")
    return s


def validate_box(box) -> np.ndarray | None:
    """Return periodic box lengths as float64 array of shape (2,) (NaN = open axis)."""
    if box is None:
        return None
    vals = list(np.atleast_1d(np.asarray(box, dtype=object)))
    if len(vals) == 1:
        vals = vals * 2
    if len(vals) != 2:
        raise InvalidNetworkError(
            f"box must be None, a length, or one length (or None) per axis; got {box!r}"
        )
    out = np.full(2, np.nan)
    for ax, v in enumerate(vals):
        if v is None:
            continue
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise InvalidNetworkTypeError(
                f"box[{ax}] must be a number or None; got {v!r}") from None
        if not np.isfinite(fv) or fv <= 0:
            raise InvalidNetworkError(f"box[{ax}] must be a positive finite length; got {v!r}")
        out[ax] = fv
    if np.isnan(out).all():
        return None
    return out


def check_bond_lengths(vectors: np.ndarray, bonds: np.ndarray) -> None:
    """Raise if any bond vector has zero length (coincident end sites)."""
    if vectors.shape[0] == 0:
        return
    zero = (vectors[:, 0] == 0.0) & (vectors[:, 1] == 0.0)
    if zero.any():
        b = int(np.flatnonzero(zero)[0])
        raise InvalidNetworkError(
            f"bond {b} = {bonds[b].tolist()} has zero length (its sites coincide"
            " after the minimum-image convention)"
        )


# ------------------------------------------------------------ elastic inputs
#: largest magnitude accepted for stiffnesses, loads, mismatches and their
#: products k * eps and F / k: squares (norms, rms values) then stay finite
#: in float64 (1e150 ** 2 = 1e300 < 1.8e308) and so do reciprocals
ELASTIC_MAGNITUDE_MAX = 1e150
#: largest accepted ratio max(k) / min(k).  Near 1 / (float64 epsilon) the
#: softer bonds start to vanish in the rounding of the stiffer ones at a shared
#: site; up to 1e16 the mpmath tests (tests/test_elastic_hard.py) still find
#: normwise force errors below 100 sqrt(ratio) eps, with the soft bonds exact
#: to rounding at their own scale
STIFFNESS_RATIO_MAX = 1e16


def _real_array(value, name) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype == object or arr.dtype == bool or not (
        np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)
    ):
        raise InvalidNetworkTypeError(
            f"{name} must be a real numeric array; got dtype {arr.dtype}"
        )
    return np.asarray(arr, dtype=np.float64)


def _first_bad(arr, bad, name, what, unit="bond"):
    i = int(np.flatnonzero(bad.reshape(bad.shape[0], -1).any(axis=1))[0])
    val = arr[i].tolist() if arr.ndim > 1 else float(arr[i])
    raise InvalidNetworkError(f"{name} must be {what}; {unit} {i} has {val}")


def _per_bond(value, n_bonds, name) -> np.ndarray:
    """A real scalar (applied to every bond) or array of shape (n_bonds,), as
    a C-contiguous float64 array."""
    arr = _real_array(value, name)
    if arr.ndim == 0:
        arr = np.full(n_bonds, float(arr))
    if arr.shape != (n_bonds,):
        raise InvalidNetworkError(
            f"{name} must be a scalar or have shape ({n_bonds},) (one per bond); "
            f"got shape {arr.shape}"
        )
    return np.ascontiguousarray(arr)


def validate_elastic_inputs(stiffness, mismatch, loads, n_bonds: int, n_sites: int):
    """Validate stiffness, mismatch and loads of an elastic problem together
    (including the float64 range check); return ``(k, eps, F)``."""
    k = validate_stiffness(stiffness, n_bonds)
    eps = validate_mismatch(mismatch, n_bonds)
    F = validate_loads(loads, n_sites)
    check_elastic_range(k, eps, F)
    return k, eps, F


def validate_stiffness(stiffness, n_bonds: int) -> np.ndarray:
    """Return bond stiffnesses as a float64 array of shape (n_bonds,).

    A scalar applies to every bond.  Every value must be finite and > 0, and
    ``max / min`` at most :data:`STIFFNESS_RATIO_MAX`.
    """
    arr = _per_bond(stiffness, n_bonds, "stiffness")
    if arr.size:
        bad = ~np.isfinite(arr)
        if bad.any():
            _first_bad(arr, bad, "stiffness", "finite")
        bad = arr <= 0
        if bad.any():
            _first_bad(arr, bad, "stiffness", "> 0")
        lo, hi = float(arr.min()), float(arr.max())
        if hi > ELASTIC_MAGNITUDE_MAX or lo < 1.0 / ELASTIC_MAGNITUDE_MAX:
            raise InvalidNetworkError(
                f"stiffness must lie in [{1.0 / ELASTIC_MAGNITUDE_MAX:g}, "
                f"{ELASTIC_MAGNITUDE_MAX:g}] to stay clear of float64 overflow; got "
                f"min {lo:g}, max {hi:g} (rescale the units)"
            )
        if hi / lo > STIFFNESS_RATIO_MAX:
            raise InvalidNetworkError(
                f"stiffness ratio max/min = {hi / lo:.3g} exceeds {STIFFNESS_RATIO_MAX:g}: "
                "float64 cannot hold the softer bonds next to the stiffer ones (for a "
                "common factor use rigidity.stiffness_scaling)"
            )
    return arr


def validate_mismatch(mismatch, n_bonds: int) -> np.ndarray:
    """Return length mismatches (rest minus present length) as float64, shape (n_bonds,).

    None means no mismatch (zeros); a scalar applies to every bond.
    """
    if mismatch is None:
        return np.zeros(n_bonds)
    arr = _per_bond(mismatch, n_bonds, "mismatch")
    bad = ~np.isfinite(arr)
    if bad.any():
        _first_bad(arr, bad, "mismatch", "finite")
    return arr


def validate_loads(loads, n_sites: int) -> np.ndarray:
    """Return external loads as float64, shape (n_sites, 2) (None: zeros)."""
    if loads is None:
        return np.zeros((n_sites, 2))
    arr = _real_array(loads, "loads")
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.shape != (n_sites, 2):
        raise InvalidNetworkError(
            f"loads must have shape ({n_sites}, 2) (one force per site); got shape {arr.shape}"
        )
    arr = np.ascontiguousarray(arr)
    bad = ~np.isfinite(arr)
    if bad.any():
        _first_bad(arr, bad, "loads", "finite", unit="site")
    return arr


def check_elastic_range(stiffness, mismatch, loads) -> None:
    """Raise if k * eps, the loads, the mismatches or loads / k exceed
    :data:`ELASTIC_MAGNITUDE_MAX` (float64 overflow guard)."""
    if stiffness.size == 0:
        kmax = kmin = 1.0
    else:
        kmax, kmin = float(stiffness.max()), float(stiffness.min())
    emax = float(np.abs(mismatch).max()) if mismatch.size else 0.0
    fmax = float(np.abs(loads).max()) if loads.size else 0.0
    checks = (
        ("mismatch", emax),
        ("stiffness * mismatch", kmax * emax),
        ("loads", fmax),
        ("loads / stiffness", fmax / kmin),
    )
    for what, value in checks:
        if not value <= ELASTIC_MAGNITUDE_MAX:
            raise InvalidNetworkError(
                f"{what} reaches {value:.3g}, above {ELASTIC_MAGNITUDE_MAX:g}: float64 would "
                "overflow (rescale the units)"
            )


def validate_scale(scale) -> np.ndarray:
    """Return stiffness scale factors as float64 (any shape), each finite and >= 0."""
    arr = _real_array(scale, "scale")
    bad = ~np.isfinite(arr) | (arr < 0)
    if bad.any():
        v = float(arr.reshape(-1)[np.flatnonzero(bad.reshape(-1))[0]])
        raise InvalidNetworkError(f"scale must be finite and >= 0; got {v}")
    return arr


def validate_elastic_decomposition(decomposition, n_sites: int, n_bonds: int,
                                   n_pinned: int) -> None:
    """Check that a Decomposition passed by the caller fits the network and
    is the (2, 3) bar-joint game."""
    for name in ("n_sites", "n_bonds", "n_pinned", "k", "l", "n_floppy", "overconstrained"):
        if not hasattr(decomposition, name):
            raise InvalidNetworkTypeError(
                f"decomposition must be a rigidity.Decomposition; got "
                f"{type(decomposition).__name__}"
            )
    if (decomposition.k, decomposition.l) != (2, 3):
        raise InvalidNetworkError(
            "decomposition must come from the (2, 3) pebble game (bar-joint rigidity); got "
            f"({decomposition.k}, {decomposition.l})"
        )
    got = (decomposition.n_sites, decomposition.n_bonds, decomposition.n_pinned)
    if got != (n_sites, n_bonds, n_pinned):
        raise InvalidNetworkError(
            f"decomposition is of a network with (n_sites, n_bonds, n_pinned) = {got}; "
            f"this network has {(n_sites, n_bonds, n_pinned)}"
        )


# ------------------------------------------------------------------ contacts
def validate_unilateral_scale(scale) -> float:
    """Return the stiffness scale of :func:`~rigidity.solve_unilateral`: a
    finite real number > 0."""
    arr = _real_array(scale, "scale")
    if arr.ndim != 0:
        raise InvalidNetworkError(f"scale must be a single number; got shape {arr.shape}")
    s = float(arr)
    if not (np.isfinite(s) and s > 0):
        raise InvalidNetworkError(f"scale must be finite and > 0; got {s}")
    return s


def validate_contact_options(maxiter, default_maxiter: int) -> int:
    """Check ``maxiter`` (positive int or None) of the unilateral solver;
    return the iteration limit."""
    if maxiter is None:
        return int(default_maxiter)
    if isinstance(maxiter, bool) or not isinstance(maxiter, (int, np.integer)) or maxiter < 1:
        raise InvalidNetworkError(f"maxiter must be a positive integer or None; got {maxiter!r}")
    return int(maxiter)


def validate_lp_method(lp_method, methods):
    """Check ``lp_method`` of :func:`~rigidity.rigid_limit` (one of ``methods``)."""
    if not isinstance(lp_method, str) or lp_method not in methods:
        raise InvalidNetworkError(
            f"lp_method must be one of {', '.join(map(repr, methods))}; got {lp_method!r}")
    return lp_method


def validate_unilateral_start(method, initial, n_bonds):
    """Check ``method`` (``"ipm"``, ``"block"`` or ``"active-set"``) and ``initial`` (None,
    a :class:`~rigidity.ContactState` of the same contacts, or a bool array
    of closed contacts) of :func:`~rigidity.solve_unilateral`; return the
    initial working set (bool array, shape ``(n_bonds,)``) or None."""
    if method not in ("ipm", "block", "active-set"):
        raise InvalidNetworkError(
            f"method must be 'ipm', 'block' or 'active-set'; got {method!r}")
    if initial is None:
        return None
    if method == "active-set":
        raise InvalidNetworkError("initial= is used by method='ipm' and 'block' only")
    act = getattr(initial, "active", initial)
    arr = np.asarray(act)
    if arr.dtype != np.bool_ or arr.shape != (n_bonds,):
        raise InvalidNetworkError(
            f"initial must be a ContactState of this network or a bool array of shape "
            f"({n_bonds},); got {type(initial).__name__} with dtype {arr.dtype}, "
            f"shape {arr.shape}")
    return arr.copy()


def validate_disks(positions, radii, margin):
    """Return disk centres (n, 2), radii (n,) > 0 and a margin >= 0 (finite)."""
    pos = validate_positions(positions)
    rad = _real_array(radii, "radii")
    if rad.shape != (pos.shape[0],):
        raise InvalidNetworkError(
            f"radii must have shape ({pos.shape[0]},) (one per disk); got shape {rad.shape}")
    bad = ~np.isfinite(rad) | (rad <= 0)
    if bad.any():
        _first_bad(rad, bad, "radii", "finite and > 0", unit="disk")
    mg = _real_array(margin, "margin")
    if mg.ndim != 0 or not (np.isfinite(float(mg)) and float(mg) >= 0):
        raise InvalidNetworkError(f"margin must be a finite number >= 0; got {margin!r}")
    return pos, np.ascontiguousarray(rad), float(mg)
