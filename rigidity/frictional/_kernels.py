"""Compiled kernels of the frictional decomposition: exact linear algebra
modulo a prime on the frictional rigidity matrix.  Arrays in, arrays out.

Residues
    Every float is a dyadic rational ``m 2**e``; :func:`dyadic_residues_kernel`
    maps it to ``m 2**e mod p`` (``2**-1`` is the inverse of 2), a ring
    homomorphism from the dyadic rationals, so sums and products of residues
    are the residues of the exact sums and products.
Matrix
    :func:`assemble_kernel` writes the rows in CSR form (columns sorted):
    per contact the normal row ``d.(u_j - u_i)`` and, if sticking,
    ``(r_i + r_j) perp(d).(u_j - u_i) - |d|^2 (r_i th_i + r_j th_j)``.
Elimination
    :func:`echelon_kernel` reduces the rows one at a time against the pivot
    rows found so far (leading column = smallest column, stored normalised
    to a leading 1 with the other entries in a growing pool); a row that
    reduces to zero is dependent on the rows before it.  A binary heap keeps
    the columns of the working row in increasing order.
Kernel vectors
    :func:`kernel_vector_kernel` sets the non-pivot columns to given random
    residues and back-substitutes the pivot columns (in decreasing order).

All products are of two residues below ``p < 2**31``, hence below ``2**62``:
int64 never overflows.  No kernel raises.
"""

from __future__ import annotations

import numpy as np

from rigidity.jit import jit


@jit
def _powmod(a, e, p):
    r = 1
    a = a % p
    while e > 0:
        if e & 1:
            r = (r * a) % p
        a = (a * a) % p
        e >>= 1
    return r


@jit
def dyadic_residues_kernel(mant, expo, p):
    """Residues of ``mant[k] * 2**expo[k]`` (mant: int64 with |mant| < 2**53)."""
    out = np.empty(mant.shape[0], dtype=np.int64)
    inv2 = (p + 1) // 2
    for k in range(mant.shape[0]):
        m = mant[k]
        neg = m < 0
        if neg:
            m = -m
        r = m % p
        e = expo[k]
        if e >= 0:
            r = (r * _powmod(2, e, p)) % p
        else:
            r = (r * _powmod(inv2, -e, p)) % p
        if neg and r != 0:
            r = p - r
        out[k] = r
    return out


@jit
def _put(cols, vals, k, c, v, p):
    cols[k] = c
    vals[k] = v % p
    return k + 1


@jit
def assemble_kernel(ends, sticking, dx, dy, rad, colbase, p):
    """CSR rows of the frictional matrix (residues).

    ``dx, dy``: residues of the contact vectors ``x_j - x_i``; ``rad``:
    residues of the radii; ``colbase[v]``: first column of disk v (its
    columns are ``colbase, +1, +2`` for u_x, u_y, th), -1 if pinned.
    Returns (ptr, cols, vals, row_contact)."""
    m = ends.shape[0]
    nrows = 0
    for e in range(m):
        nrows += 2 if sticking[e] else 1
    ptr = np.zeros(nrows + 1, dtype=np.int64)
    cols = np.empty(6 * nrows, dtype=np.int64)
    vals = np.empty(6 * nrows, dtype=np.int64)
    owner = np.empty(nrows, dtype=np.int64)
    r = 0
    k = 0
    for e in range(m):
        i = ends[e, 0]
        j = ends[e, 1]
        a = dx[e]
        b = dy[e]
        bi = colbase[i]
        bj = colbase[j]
        # normal row: -d on i, +d on j (columns in increasing order)
        lo, hi = (bi, bj) if (bj < 0 or (bi >= 0 and bi < bj)) else (bj, bi)
        for side in range(2):
            base = lo if side == 0 else hi
            if base < 0:
                continue
            sgn = -1 if base == bi else 1
            k = _put(cols, vals, k, base, sgn * a + p, p)
            k = _put(cols, vals, k, base + 1, sgn * b + p, p)
        owner[r] = e
        r += 1
        ptr[r] = k
        if not sticking[e]:
            continue
        s = (rad[i] + rad[j]) % p
        px = (p - b) % p  # perp(d) = (-d_y, d_x)
        py = a
        d2 = (a * a + b * b) % p
        for side in range(2):
            base = lo if side == 0 else hi
            if base < 0:
                continue
            if base == bi:
                k = _put(cols, vals, k, base, p - (s * px) % p, p)
                k = _put(cols, vals, k, base + 1, p - (s * py) % p, p)
                k = _put(cols, vals, k, base + 2, p - (d2 * rad[i]) % p, p)
            else:
                k = _put(cols, vals, k, base, (s * px) % p, p)
                k = _put(cols, vals, k, base + 1, (s * py) % p, p)
                k = _put(cols, vals, k, base + 2, p - (d2 * rad[j]) % p, p)
        owner[r] = e
        r += 1
        ptr[r] = k
    return ptr, cols[:k].copy(), vals[:k].copy(), owner


@jit
def _heap_push(heap, hn, c):
    i = hn
    heap[i] = c
    while i > 0:
        q = (i - 1) >> 1
        if heap[q] <= heap[i]:
            break
        t = heap[q]
        heap[q] = heap[i]
        heap[i] = t
        i = q
    return hn + 1


@jit
def _heap_pop(heap, hn):
    top = heap[0]
    hn -= 1
    heap[0] = heap[hn]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= hn:
            break
        b = a + 1
        c = b if (b < hn and heap[b] < heap[a]) else a
        if heap[i] <= heap[c]:
            break
        t = heap[c]
        heap[c] = heap[i]
        heap[i] = t
        i = c
    return top, hn


@jit
def echelon_kernel(ptr, cols, vals, ncols, p):
    """Row-by-row elimination mod p.

    Returns (independent, lead_start, lead_len, pool_cols, pool_vals, work):
    ``independent[r]``: row r is not in the span of rows < r;
    ``lead_start[c] >= 0``: a pivot row leads at column c, its other entries
    are ``pool_*[lead_start[c] : lead_start[c] + lead_len[c]]`` (lead = 1);
    ``work``: entry updates done (a cost counter)."""
    m = ptr.shape[0] - 1
    lead_start = np.full(ncols, -1, dtype=np.int64)
    lead_len = np.zeros(ncols, dtype=np.int64)
    cap = max(16, 4 * cols.shape[0])
    pool_c = np.empty(cap, dtype=np.int64)
    pool_v = np.empty(cap, dtype=np.int64)
    npool = 0
    acc = np.zeros(ncols, dtype=np.int64)
    inheap = np.zeros(ncols, dtype=np.bool_)
    heap = np.empty(max(ncols, 1), dtype=np.int64)
    indep = np.zeros(m, dtype=np.bool_)
    work = 0
    for r in range(m):
        hn = 0
        for q in range(ptr[r], ptr[r + 1]):
            c = cols[q]
            acc[c] = (acc[c] + vals[q]) % p
            if not inheap[c]:
                inheap[c] = True
                hn = _heap_push(heap, hn, c)
        while hn > 0:
            c, hn = _heap_pop(heap, hn)
            inheap[c] = False
            a = acc[c]
            if a == 0:
                continue
            s = lead_start[c]
            if s >= 0:
                acc[c] = 0
                for q in range(s, s + lead_len[c]):
                    cc = pool_c[q]
                    acc[cc] = (acc[cc] + a * (p - pool_v[q])) % p
                    work += 1
                    if not inheap[cc]:
                        inheap[cc] = True
                        hn = _heap_push(heap, hn, cc)
                continue
            # a new pivot row leading at c
            if npool + hn > cap:
                cap = max(2 * cap, npool + hn)
                nc = np.empty(cap, dtype=np.int64)
                nv = np.empty(cap, dtype=np.int64)
                nc[:npool] = pool_c[:npool]
                nv[:npool] = pool_v[:npool]
                pool_c = nc
                pool_v = nv
            inv = _powmod(a, p - 2, p)
            start = npool
            while hn > 0:
                cc, hn = _heap_pop(heap, hn)
                inheap[cc] = False
                if acc[cc] != 0:
                    pool_c[npool] = cc
                    pool_v[npool] = (acc[cc] * inv) % p
                    npool += 1
                    acc[cc] = 0
            acc[c] = 0
            lead_start[c] = start
            lead_len[c] = npool - start
            indep[r] = True
    return indep, lead_start, lead_len, pool_c[:npool].copy(), pool_v[:npool].copy(), work


@jit
def kernel_vector_kernel(lead_start, lead_len, pool_c, pool_v, free_vals, p):
    """A vector x with every pivot row . x = 0: non-pivot columns take
    ``free_vals`` (residues), pivot columns are back-substituted."""
    n = lead_start.shape[0]
    x = np.empty(n, dtype=np.int64)
    for c in range(n - 1, -1, -1):
        s = lead_start[c]
        if s < 0:
            x[c] = free_vals[c]
            continue
        t = 0
        for q in range(s, s + lead_len[c]):
            t = (t + pool_v[q] * x[pool_c[q]]) % p
        x[c] = (p - t) % p
    return x


@jit
def disk_signature_kernel(x, colbase, rx, ry, p):
    """Per disk, the rigid motion of the plane it follows in motion x:
    (th, u_x + th y, u_y - th x) (residues; zero for pinned disks)."""
    n = colbase.shape[0]
    out = np.zeros((n, 3), dtype=np.int64)
    for v in range(n):
        b = colbase[v]
        if b < 0:
            continue
        th = x[b + 2]
        out[v, 0] = th
        out[v, 1] = (x[b] + th * ry[v]) % p
        out[v, 2] = (x[b + 1] + p - (th * rx[v]) % p) % p
    return out
