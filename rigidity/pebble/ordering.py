"""Locality orders for the pebble game.

The answers of a decomposition (rank, clusters, regions) do not depend on the
order in which the pebble game meets the bonds, but its speed does, a lot:
bonds met in a spatially coherent sweep find free pebbles next to them, while
a random order makes searches long (on the L = 512 triangular lattice at
p = 0.66, a random bond order makes the decomposition about ten times
slower).  :func:`bond_order` returns a coherent order:

``"spatial"``
    Sites sorted in raster order (rows of height one median bond length,
    then x); bonds by the first of their ends in that order.
``"labels"``
    Bonds by the smaller of their two site labels (good when labels follow
    space, as for generated lattices).
``"rcm"``
    Sites in reverse Cuthill-McKee order of the bond graph
    (:func:`scipy.sparse.csgraph.reverse_cuthill_mckee`), for graphs without
    coordinates whose labels are scrambled.
``"auto"``
    ``"spatial"`` with positions; otherwise ``"labels"`` when the labels
    look local (median label gap of a bond below ``8 sqrt(n)``), else
    ``"rcm"``.
"""

from __future__ import annotations

import numpy as np

from rigidity.exceptions import InvalidNetworkError

from ._ordering_kernels import bucket_order_kernel, checked_label_order_kernel

__all__ = ["bond_order", "ordered_bonds", "checked_label_order", "ORDER_METHODS"]

ORDER_METHODS = ("auto", "spatial", "labels", "rcm")


def _spatial_rank(positions, lengths):
    n = positions.shape[0]
    h = float(np.median(lengths)) if lengths.size else 1.0
    if not np.isfinite(h) or h <= 0:
        h = 1.0
    y = positions[:, 1]
    row = np.floor((y - y.min()) / h).astype(np.int64) if n else np.zeros(0, np.int64)
    order = np.lexsort((positions[:, 0], row))
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n, dtype=np.int64)
    return rank


def _rcm_rank(n, ends):
    import scipy.sparse as sp
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    data = np.ones(2 * ends.shape[0], dtype=np.int8)
    rows = np.concatenate([ends[:, 0], ends[:, 1]])
    cols = np.concatenate([ends[:, 1], ends[:, 0]])
    A = sp.csr_matrix((data, (rows, cols)), shape=(n, n))
    perm = reverse_cuthill_mckee(A, symmetric_mode=True)
    rank = np.empty(n, dtype=np.int64)
    rank[perm] = np.arange(n, dtype=np.int64)
    return rank


def bond_order(n_sites, bonds, positions=None, method="auto", lengths=None):
    """A permutation of the bonds that the pebble game processes quickly.

    Parameters
    ----------
    n_sites : int
    bonds : ndarray of int64, shape (m, 2), already validated
    positions : ndarray, shape (n, 2), optional
    method : {"auto", "spatial", "labels", "rcm"}
    lengths : ndarray, optional
        Bond lengths (for the row height of the spatial order).

    Returns
    -------
    order : ndarray of int32, shape (m,), or None when the bonds are
        already in that order.

    Examples
    --------
    >>> import numpy as np
    >>> bond_order(4, np.array([[2, 3], [0, 1], [1, 2]]), method="labels").tolist()
    [1, 2, 0]
    """
    return ordered_bonds(n_sites, bonds, positions, method, lengths)[0]


def ordered_bonds(n_sites, bonds, positions=None, method="auto", lengths=None):
    """:func:`bond_order` and the bonds in that order, from one counting sort.

    Returns ``(order, bonds[order])``, or ``(None, None)`` when the bonds are
    already in that order (``bonds`` as for :func:`bond_order`; the second
    array is a new C-contiguous int32 array nobody else holds).  Fewer than 2**30
    sites and bonds (the pebble game's int32 limit).

    Examples
    --------
    >>> import numpy as np
    >>> order, b = ordered_bonds(4, np.array([[2, 3], [0, 1], [1, 2]]), method="labels")
    >>> order.tolist(), b.tolist()
    ([1, 2, 0], [[0, 1], [1, 2], [2, 3]])
    """
    if method not in ORDER_METHODS:
        raise InvalidNetworkError(
            f"order must be one of {ORDER_METHODS} or 'given'; got {method!r}")
    m = bonds.shape[0]
    if m < 2:
        return None, None
    if max(n_sites, m) >= 2**30:
        raise InvalidNetworkError(
            f"{n_sites} sites and {m} bonds: the locality order holds indices in int32 "
            "(fewer than 2**30 sites and bonds)")
    if method == "auto":
        method = "spatial" if positions is not None else _graph_method(n_sites, bonds)
    if method == "spatial":
        if positions is None:
            raise InvalidNetworkError("order='spatial' needs site positions (a Network)")
        if lengths is None:
            d = positions[bonds[:, 1]] - positions[bonds[:, 0]]
            lengths = np.hypot(d[:, 0], d[:, 1])
        rank = _spatial_rank(positions, lengths)
    elif method == "rcm":
        rank = _rcm_rank(n_sites, bonds)
    else:
        rank = np.zeros(n_sites, dtype=np.int64)
    order, out, same = bucket_order_kernel(rank, bonds, method == "labels")
    if same:
        return None, None
    return order, out


def _graph_method(n_sites, bonds):
    """``order="auto"`` without positions: the label order when bonds join
    nearby labels (median label gap below 8 sqrt(n), over at most 65 536
    bonds evenly spaced in the list), else RCM."""
    sample = bonds[:: max(1, bonds.shape[0] // 65536)]
    gap = np.median(np.abs(sample[:, 0].astype(np.int64) - sample[:, 1]))
    return "labels" if gap < 8.0 * np.sqrt(n_sites) else "rcm"


def checked_label_order(n_sites, bonds, method="auto"):
    """Validation and label order of a bare bond list in one counting sort.

    For ``method`` "labels", or "auto" when that picks the label order, and
    an integer array of shape (m, 2), m >= 2: returns ``(ends, order,
    ordered)``, the bonds as a C-contiguous int32 or int64 array (as given;
    other integer types as int64) and :func:`ordered_bonds`'s pair for them
    (both int32).  Returns None when it does not
    apply or the bonds are not valid (out-of-range end, self-loop,
    duplicate): the caller then validates them as usual, which raises the
    error.

    Examples
    --------
    >>> import numpy as np
    >>> ends, order, b = checked_label_order(4, np.array([[2, 3], [0, 1], [1, 2]]))
    >>> order.tolist(), b.tolist()
    ([1, 2, 0], [[0, 1], [1, 2], [2, 3]])
    >>> checked_label_order(4, np.array([[0, 1], [1, 0]])) is None    # a duplicate
    True
    """
    arr = np.asarray(bonds)
    if (arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 2 or arr.dtype.kind not in "iu"
            or method not in ("auto", "labels") or max(n_sites, arr.shape[0]) >= 2**30):
        return None  # (beyond the game's int32 arrays: refused there, with its error)
    if arr.dtype not in (np.int32, np.int64):
        arr = arr.astype(np.int64)
    arr = np.ascontiguousarray(arr)
    if method == "auto" and _graph_method(n_sites, arr) != "labels":
        return None
    ok, order, out, same = checked_label_order_kernel(arr, n_sites)
    if not ok:
        return None
    return (arr, None, None) if same else (arr, order, out)
