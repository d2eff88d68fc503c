"""Compiled kernel for locality orders of bonds (arrays in, arrays out)."""

from __future__ import annotations

import numpy as np

from rigidity.jit import jit


@jit
def bucket_order_kernel(site_rank, ends, identity_rank):
    """Stable counting sort of bonds by the larger rank of their two ends
    (``identity_rank``: the rank of a site is its label, ``site_rank`` is not
    read).

    Returns ``(order, sorted_ends, is_identity)``: the permutation of bond
    indices, ``ends[order]`` (written during the sort, so the caller needs no
    gather) and whether ``order`` is the identity; both arrays int32 (for
    fewer than 2**31 sites and bonds).  O(n + m)."""
    n = site_rank.shape[0]
    m = ends.shape[0]
    count = np.zeros(n + 1, dtype=np.int64)
    key = np.empty(m, dtype=np.int64)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        if identity_rank:
            ra = a
            rb = b
        else:
            ra = site_rank[a]
            rb = site_rank[b]
        key[i] = ra if ra > rb else rb
        count[key[i] + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    order = np.empty(m, dtype=np.int32)  # m, n < 2**30 (the game's int32 limit)
    out = np.empty((m, 2), dtype=np.int32)
    same = True
    for i in range(m):
        pos = count[key[i]]
        count[key[i]] += 1
        order[pos] = i
        out[pos, 0] = ends[i, 0]
        out[pos, 1] = ends[i, 1]
        if pos != i:
            same = False
    return order, out, same


@jit
def checked_label_order_kernel(ends, n):
    """The bonds' range, self-loop and duplicate check fused with their
    label order (the order of :func:`bucket_order_kernel` with
    ``identity_rank``): one stable counting sort by the larger end; a copy of
    a bond is then a repeated smaller end within one bucket (a stamp).

    Returns ``(ok, order, sorted_ends, is_identity)`` (``order`` and
    ``sorted_ends`` int32, so for fewer than 2**31 sites and bonds); ``ok`` is False (and
    the arrays are not meaningful) when an end is out of ``[0, n)``, a bond
    is a self-loop or two bonds join the same sites.  O(n + m)."""
    m = ends.shape[0]
    count = np.zeros(n + 1, dtype=np.int64)
    order = np.empty(m, dtype=np.int32)  # m, n < 2**31 (the game's int32 limit)
    out = np.empty((m, 2), dtype=np.int32)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        if a < 0 or a >= n or b < 0 or b >= n or a == b:
            return False, order, out, False
        count[(a if a > b else b) + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    same = True
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        h = a if a > b else b
        pos = count[h]
        count[h] = pos + 1
        order[pos] = i
        out[pos, 0] = a
        out[pos, 1] = b
        if pos != i:
            same = False
    # count[h] is now the end of bucket h
    mark = np.full(n, -1, dtype=np.int32)
    t = 0
    for h in range(n):
        while t < count[h]:
            a = out[t, 0]
            b = out[t, 1]
            lo = a if a < b else b
            if mark[lo] == h:
                return False, order, out, False
            mark[lo] = h
            t += 1
    return True, order, out, same
