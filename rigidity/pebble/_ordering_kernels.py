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
    gather) and whether ``order`` is the identity.  O(n + m)."""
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
    order = np.empty(m, dtype=np.int64)
    out = np.empty((m, 2), dtype=ends.dtype)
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
