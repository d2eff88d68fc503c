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
    ``identity_rank``): a stable sort by the larger end; a copy of a bond is
    then a repeated smaller end within the run of one larger end (a stamp).

    The sort is a two-level counting sort, cache-friendly on bonds in a
    random order: the bonds are first moved, with their index, to ~2048
    coarse buckets of consecutive larger ends (sequential writes), then each
    bucket is counting-sorted on its own (it fits in cache).  Both passes
    are stable, so the result is the one-level sort's.

    Returns ``(ok, order, sorted_ends, is_identity)`` (``order`` and
    ``sorted_ends`` int32, so for fewer than 2**31 sites and bonds); ``ok``
    is False (and the arrays are not meaningful) when an end is out of
    ``[0, n)``, a bond is a self-loop or two bonds join the same sites.
    O(n + m) time; a transient (m, 3) int32 copy.
    """
    m = ends.shape[0]
    order = np.empty(m, dtype=np.int32)  # m, n < 2**31 (the game's int32 limit)
    out = np.empty((m, 2), dtype=np.int32)
    sh = 0
    while (n >> sh) > 2048:
        sh += 1
    nb = (n >> sh) + 1
    ccount = np.zeros(nb + 1, dtype=np.int64)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        if a < 0 or a >= n or b < 0 or b >= n or a == b:
            return False, order, out, False
        ccount[((a if a > b else b) >> sh) + 1] += 1
    for c in range(nb):
        ccount[c + 1] += ccount[c]
    tmp = np.empty((m, 3), dtype=np.int32)
    fill = ccount[:-1].copy()
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        c = (a if a > b else b) >> sh
        f = fill[c]
        tmp[f, 0] = a
        tmp[f, 1] = b
        tmp[f, 2] = i
        fill[c] = f + 1
    w = 1 << sh
    fcount = np.zeros(w + 1, dtype=np.int64)
    same = True
    for c in range(nb):
        lo = ccount[c]
        hi = ccount[c + 1]
        if hi == lo:
            continue
        base = c << sh
        for j in range(w + 1):
            fcount[j] = 0
        for t in range(lo, hi):
            a = tmp[t, 0]
            b = tmp[t, 1]
            fcount[(a if a > b else b) - base + 1] += 1
        for j in range(w):
            fcount[j + 1] += fcount[j]
        for t in range(lo, hi):
            a = tmp[t, 0]
            b = tmp[t, 1]
            i = tmp[t, 2]
            h = (a if a > b else b) - base
            pos = lo + fcount[h]
            fcount[h] += 1
            order[pos] = i
            out[pos, 0] = a
            out[pos, 1] = b
            if pos != i:
                same = False
    # the bonds of one larger end are now contiguous: a copy repeats a smaller end
    mark = np.full(n, -1, dtype=np.int32)
    for t in range(m):
        a = out[t, 0]
        b = out[t, 1]
        h = a if a > b else b
        lo = a if a < b else b
        if mark[lo] == h:
            return False, order, out, False
        mark[lo] = h
    return True, order, out, same
