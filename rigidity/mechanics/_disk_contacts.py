"""Candidate contacts of disk packings (private; public as
:func:`rigidity.mechanics.contacts.disk_contacts` and :func:`rigidity.disk_contacts`)."""

from __future__ import annotations

import numpy as np

from rigidity._validation import validate_box, validate_disks


def disk_contacts(positions, radii, margin=0.0, box=None):
    """Candidate contacts of a disk packing: pairs whose gap is at most ``margin``.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Disk centres.
    radii : array_like, shape (n,)
        Radii, > 0.
    margin : float, default 0.0
        Largest gap ``|x_i - x_j| - R_i - R_j`` of a listed pair (>= 0).
    box : float, or sequence of two (float or None), optional
        Periodic box lengths (None: open axis), as for
        :class:`~rigidity.Network` (minimum image).

    Returns
    -------
    bonds : ndarray of int, shape (m, 2)
        Pairs ``i < j``, sorted.
    mismatch : ndarray, shape (m,)
        ``R_i + R_j - |x_i - x_j|`` (``> 0`` an overlap, ``< 0`` a gap).

    Notes
    -----
    ``scipy.spatial.cKDTree.query_pairs`` with cut-off ``2 max(R) + margin``,
    then the exact test per pair: ``O(n log n)`` for a packing.  Along an open
    axis of a periodic ``box`` the tree gets a period larger than twice the
    extent plus the cut-off, so nothing wraps there.

    Examples
    --------
    >>> from rigidity import disk_contacts
    >>> bonds, eps = disk_contacts([[0, 0], [1.9, 0], [4, 0]], [1.0, 1.0, 1.0], margin=0.05)
    >>> bonds.tolist(), eps.round(6).tolist()    # 1-2 has a gap of 0.1 > margin
    ([[0, 1]], [0.1])
    >>> disk_contacts([[0, 0], [1.9, 0], [4, 0]], [1.0] * 3, margin=0.5)[0].tolist()
    [[0, 1], [1, 2]]
    """
    from scipy.spatial import cKDTree

    pos, rad, margin = validate_disks(positions, radii, margin)
    Lb = validate_box(box)
    n = pos.shape[0]
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    cut = 2.0 * float(rad.max()) + margin
    if Lb is None:
        pairs = cKDTree(pos).query_pairs(cut, output_type="ndarray")
    else:
        p = pos.copy()
        size = np.empty(2)
        for ax in range(2):
            if np.isnan(Lb[ax]):
                p[:, ax] -= p[:, ax].min()
                size[ax] = 2.0 * (float(p[:, ax].max()) + cut) + 1.0
            else:
                p[:, ax] %= Lb[ax]
                size[ax] = Lb[ax]
        p = np.minimum(p, np.nextafter(size, 0))  # cKDTree wants data < boxsize
        pairs = cKDTree(p, boxsize=size).query_pairs(cut, output_type="ndarray")
    pairs = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    d = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    if Lb is not None:
        for ax in range(2):
            if not np.isnan(Lb[ax]):
                d[:, ax] -= Lb[ax] * np.round(d[:, ax] / Lb[ax])
    eps = rad[pairs[:, 0]] + rad[pairs[:, 1]] - np.hypot(d[:, 0], d[:, 1])
    keep = -eps <= margin
    pairs, eps = pairs[keep], eps[keep]
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order], eps[order]
