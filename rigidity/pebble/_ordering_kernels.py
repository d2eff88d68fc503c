"""Compiled kernel for locality orders of bonds (arrays in, arrays out)."""

from __future__ import annotations

import numpy as np

from rigidity.jit import jit


@jit
def bucket_order_kernel(site_rank, ends):
    """Stable counting sort of bonds by the larger rank of their two ends.

    Returns the permutation of bond indices (O(n + m))."""
    n = site_rank.shape[0]
    m = ends.shape[0]
    count = np.zeros(n + 1, dtype=np.int64)
    key = np.empty(m, dtype=np.int64)
    for i in range(m):
        ra = site_rank[ends[i, 0]]
        rb = site_rank[ends[i, 1]]
        key[i] = ra if ra > rb else rb
        count[key[i] + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    order = np.empty(m, dtype=np.int64)
    for i in range(m):
        order[count[key[i]]] = i
        count[key[i]] += 1
    return order
