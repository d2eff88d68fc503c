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

__all__ = [
    "validate_n_sites",
    "validate_positions",
    "validate_bonds",
    "validate_pinned",
    "validate_box",
    "validate_kl",
    "check_bond_lengths",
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


def validate_bonds(bonds, n_sites: int, duplicates: str = "raise") -> np.ndarray:
    """Return bonds as a C-contiguous int64 array of shape (m, 2).

    Parameters
    ----------
    bonds : array_like of int, shape (m, 2)
    n_sites : int
    duplicates : {"raise", "merge"}
        ``"raise"`` (default): a bond listed twice (in either orientation) is an
        error.  ``"merge"``: keep the first occurrence of each bond, drop the
        rest (explicitly requested, so not a silent repair).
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
    arr = np.ascontiguousarray(arr, dtype=INDEX_DTYPE)
    if arr.size:
        out = (arr < 0) | (arr >= n_sites)
        if out.any():
            b = int(np.flatnonzero(out.any(axis=1))[0])
            raise InvalidNetworkError(
                f"bond {b} = {arr[b].tolist()} has a site index out of range "
                f"[0, {n_sites})"
            )
        loops = arr[:, 0] == arr[:, 1]
        if loops.any():
            b = int(np.flatnonzero(loops)[0])
            raise InvalidNetworkError(f"bond {b} = {arr[b].tolist()} is a self-loop")
        lo = np.minimum(arr[:, 0], arr[:, 1])
        hi = np.maximum(arr[:, 0], arr[:, 1])
        key = lo * np.int64(max(n_sites, 1)) + hi
        order = np.argsort(key, kind="stable")
        sk = key[order]
        dup = np.flatnonzero(sk[1:] == sk[:-1])
        if dup.size:
            if duplicates == "raise":
                first, second = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
                raise InvalidNetworkError(
                    f"duplicate bond: bonds {first} and {second} both join sites "
                    f"{int(lo[first])} and {int(hi[first])} (pass duplicates='merge' "
                    "to keep the first of each)"
                )
            keep = np.ones(arr.shape[0], dtype=bool)
            keep[order[dup + 1]] = False
            arr = np.ascontiguousarray(arr[keep])
    return arr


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
            raise InvalidNetworkTypeError(f"box[{ax}] must be a number or None; got {v!r}")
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
