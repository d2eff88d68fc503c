"""Exact linear algebra of the frictional decomposition (used by
:mod:`rigidity.frictional`): random primes, exact residues of floats, the
rows of the frictional matrix mod p, elimination and random null vectors,
positions unwrapped across periodic sides, overconstrained regions."""

from __future__ import annotations

import random

import numpy as np

from . import _kernels as K

__all__ = ["dissection_order", "random_prime", "regions", "residues", "solve_mod_p",
           "system"]


def _is_prime(q: int) -> bool:
    if q < 2:
        return False
    for s in (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37):
        if q % s == 0:
            return q == s
    d, k = q - 1, 0
    while d % 2 == 0:
        d, k = d // 2, k + 1
    for a in (2, 7, 61):  # deterministic for q < 4.7e9
        y = pow(a, d, q)
        if y in (1, q - 1):
            continue
        for _ in range(k - 1):
            y = y * y % q
            if y == q - 1:
                break
        else:
            return False
    return True


def _random_prime(rng: random.Random) -> int:
    while True:
        q = rng.randrange(2**30, 2**31) | 1
        if _is_prime(q):
            return q


def _residues(values, p):
    v = np.ascontiguousarray(values, dtype=np.float64).ravel()
    mant, expo = np.frexp(v)
    m = np.round(mant * 2.0**53).astype(np.int64)
    return K.dyadic_residues_kernel(m, (expo - 53).astype(np.int64), p).reshape(np.shape(values))


def _disk_order(fn):
    """Reverse Cuthill-McKee order of the contact graph (low fill), swept
    away from the ground: with pinned disks, the graph gets one ground
    vertex joined to every pinned disk, and the order is reversed if that
    vertex is in its second half.  Rows then meet columns already held by
    the ground, and a dependent row reduces to zero in a few steps: on
    deposition piles this cut the elimination work 50-fold (2 * 10^4 disks)
    to 170-fold (10^5 disks) against a sweep from the free surface; on
    crystals and square growth it costs 2-3 times more work than plain RCM
    (see docs/frictional_speed.md)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    n, c, pin = fn.n_disks, fn.contacts, fn.pinned
    if c.shape[0] == 0:
        return np.arange(n, dtype=np.int64)
    ii = np.concatenate([c[:, 0], np.full(pin.shape[0], n, dtype=np.int64)])
    jj = np.concatenate([c[:, 1], pin])
    A = coo_matrix((np.ones(ii.shape[0]), (ii, jj)), shape=(n + 1, n + 1)).tocsr()
    order = np.asarray(reverse_cuthill_mckee(A + A.T, symmetric_mode=True), dtype=np.int64)
    if pin.shape[0] and np.flatnonzero(order == n)[0] > n / 2:
        order = order[::-1]
    return order[order != n]


#: parts of at most this many disks are not cut further by the dissection
ND_LEAF = 64


def _dissection_order(fn, leaf=None):
    """Nested-dissection order of the disks by recursive coordinate
    bisection: the box of a part is cut at the median of its longer side;
    the disks of the lower half with a contact into the upper half (the
    separator) go last, each half is ordered the same way first.  Low fill
    for the elimination of the transposed matrix (the self-stresses), where
    a reverse Cuthill-McKee order fills like a band.  Periodic packings use
    the stored (wrapped) coordinates: the cuts are then still separators of
    the contact graph, only larger ones."""
    leaf = ND_LEAF if leaf is None else leaf
    n, c = fn.n_disks, fn.contacts
    out = np.empty(n, dtype=np.int64)
    if c.shape[0] == 0 or n <= leaf:
        return np.arange(n, dtype=np.int64)
    x = fn.positions
    ends = np.concatenate([c[:, 0], c[:, 1]])
    nbr_all = np.concatenate([c[:, 1], c[:, 0]])
    srt = np.argsort(ends, kind="stable")
    nbr_all = nbr_all[srt]
    ip = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(ends, minlength=n), out=ip[1:])
    upper = np.zeros(n, dtype=bool)
    stack = [(np.arange(n, dtype=np.int64), 0)]
    while stack:
        idx, lo = stack.pop()
        if idx.size <= leaf:
            out[lo:lo + idx.size] = idx
            continue
        pts = x[idx]
        ax = int(np.ptp(pts[:, 1]) > np.ptp(pts[:, 0]))
        up = pts[:, ax] > np.median(pts[:, ax])
        if not up.any() or up.all():  # all on the median: split by index
            up = np.arange(idx.size) >= idx.size // 2
        upper[idx[up]] = True
        low = idx[~up]
        deg = ip[low + 1] - ip[low]
        start = np.repeat(ip[low] - np.concatenate([[0], np.cumsum(deg)[:-1]]), deg)
        nb = nbr_all[start + np.arange(int(deg.sum()))]
        hit = np.zeros(low.size, dtype=bool)
        hit[np.repeat(np.arange(low.size), deg)[upper[nb]]] = True
        upper[idx[up]] = False
        sep, a, bb = low[hit], low[~hit], idx[up]
        out[lo + a.size + bb.size:lo + idx.size] = sep
        stack.append((a, lo))
        stack.append((bb, lo + a.size))
    return out


def _unwrap_shifts(fn):
    """Integer box shifts per disk that unwrap the positions along a
    breadth-first tree of the contacts (disk j = disk i + contact vector)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    n, c = fn.n_disks, fn.contacts
    wind = np.zeros((n, 2), dtype=np.int64)
    if c.shape[0] == 0:
        return wind
    m = c.shape[0]
    # edge ids +1 as data (both directions), to recover the contact of each tree edge
    A = coo_matrix((np.concatenate([np.arange(1, m + 1), -np.arange(1, m + 1)]),
                    (np.concatenate([c[:, 0], c[:, 1]]), np.concatenate([c[:, 1], c[:, 0]]))),
                   shape=(n, n)).tocsr()
    seen = np.zeros(n, dtype=bool)
    for root in range(n):
        if seen[root]:
            continue
        order, pred = breadth_first_order(A, root, directed=True, return_predecessors=True)
        seen[order] = True
        for v in order[1:]:
            u = pred[v]
            e = int(A[u, v])
            # e > 0: contact (u, v) with d = x_v - x_u - s L; else contact (v, u)
            s = fn._shift[abs(e) - 1]
            wind[v] = wind[u] - s if e > 0 else wind[u] + s
    return wind


def _transpose_csr(ptr, cols, vals, ncols):
    rows = np.repeat(np.arange(ptr.shape[0] - 1, dtype=np.int64), np.diff(ptr))
    order = np.argsort(cols, kind="stable")
    tptr = np.zeros(ncols + 1, dtype=np.int64)
    np.cumsum(np.bincount(cols, minlength=ncols), out=tptr[1:])
    return tptr, rows[order], vals[order]


def _system(fn, p, order=None):
    """Residues and CSR rows of the frictional matrix mod p, the disks'
    columns in ``order`` (default: reverse Cuthill-McKee) and the rows in
    the order of their first disk."""
    n = fn.n_disks
    free = np.ones(n, dtype=bool)
    free[fn.pinned] = False
    if order is None:
        order = _disk_order(fn)
    pos_in = np.empty(n, dtype=np.int64)
    pos_in[order] = np.arange(n)
    colbase = np.full(n, -1, dtype=np.int64)
    fo = order[free[order]]
    colbase[fo] = 3 * np.arange(fo.shape[0], dtype=np.int64)
    ncols = 3 * fo.shape[0]
    c = fn.contacts
    rx = _residues(fn.positions[:, 0], p)
    ry = _residues(fn.positions[:, 1], p)
    dx = (rx[c[:, 1]] - rx[c[:, 0]]) % p
    dy = (ry[c[:, 1]] - ry[c[:, 0]]) % p
    if fn._box is not None:
        for ax, d in ((0, dx), (1, dy)):
            if not np.isnan(fn._box[ax]):
                L = int(_residues(np.array([fn._box[ax]]), p)[0])
                d -= (fn._shift[:, ax] % p) * L % p
                d %= p
    rad = _residues(fn.radii, p)
    if fn._box is not None:  # unwrapped coordinates (for the rigid-motion signatures)
        wind = _unwrap_shifts(fn)
        for ax, r in ((0, rx), (1, ry)):
            if not np.isnan(fn._box[ax]):
                L = int(_residues(np.array([fn._box[ax]]), p)[0])
                r += (wind[:, ax] % p) * L % p
                r %= p
    # contacts in the order of their first disk: rows meet pivots near them
    corder = np.argsort(np.minimum(pos_in[c[:, 0]], pos_in[c[:, 1]]), kind="stable")
    ptr, cols, vals, owner = K.assemble_kernel(
        np.ascontiguousarray(c[corder]), np.ascontiguousarray(~fn.sliding[corder]),
        np.ascontiguousarray(dx[corder]), np.ascontiguousarray(dy[corder]), rad, colbase, p)
    return ptr, cols, vals, corder[owner], ncols, colbase, rx, ry


def _transposed_echelon(fn, p, order):
    """Elimination of the transposed matrix (columns of the disks in
    ``order``): its rank and the data of its left null vectors."""
    ptr, cols, vals, owner, ncols, *_ = _system(fn, p, order)
    tptr, tcols, tvals = _transpose_csr(ptr, cols, vals, ncols)
    return K.echelon_kernel(tptr, tcols, tvals, ptr.shape[0] - 1, p), owner


def _solve_mod_p(fn, primes, gen):
    """Rank at each prime; clusters and self-stress support at the best one.

    The rank at each prime is taken from the elimination of the transposed
    matrix in nested-dissection order (cheap: few of its rows are
    dependent).  At the best prime the rows are eliminated once in reverse
    Cuthill-McKee order (independence flags, motions); the two ranks must
    agree.  Returns (rank, indep, owner, sig, over_contacts)."""
    nd = _dissection_order(fn)
    best = None
    for p in primes:
        telim, towner = _transposed_echelon(fn, p, nd)
        rank = int(telim[0].sum())
        if best is None or rank > best[0]:
            best = (rank, p, telim, towner)
    rank, p, (tindep, tls, tll, tpc, tpv, _), towner = best
    ptr, cols, vals, owner, ncols, colbase, rx, ry = _system(fn, p)
    indep, ls, ll, pc, pv, _ = K.echelon_kernel(ptr, cols, vals, ncols, p)
    if int(indep.sum()) != rank:  # pragma: no cover - internal consistency check
        raise RuntimeError("row and column ranks differ mod p (a bug)")
    # two random motions -> per-disk rigid-motion signatures
    sig = np.concatenate([
        K.disk_signature_kernel(
            K.kernel_vector_kernel(ls, ll, pc, pv, gen.integers(0, p, ncols), p),
            colbase, rx, ry, p)
        for _ in range(2)], axis=1)
    # two random self-stresses (null vectors of M^T) -> overconstrained rows
    nrows = ptr.shape[0] - 1
    over_rows = np.zeros(nrows, dtype=bool)
    for _ in range(2):
        over_rows |= K.kernel_vector_kernel(tls, tll, tpc, tpv, gen.integers(0, p, nrows), p) != 0
    over_contacts = np.zeros(fn.n_contacts, dtype=bool)
    over_contacts[towner[over_rows]] = True
    return rank, indep, owner, sig, over_contacts


def _regions(n, c, over, pinned):
    """Overconstrained contacts joined through shared free disks."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = c.shape[0]
    region = np.full(m, -1, dtype=np.int64)
    idx = np.flatnonzero(over)
    if idx.size == 0:
        return region, 0
    freeflag = np.ones(n, dtype=bool)
    freeflag[pinned] = False
    # bipartite graph contacts (0..m-1) -- free disks (m..m+n-1)
    rows, cols = [], []
    for side in range(2):
        v = c[idx, side]
        keep = freeflag[v]
        rows.append(idx[keep])
        cols.append(m + v[keep])
    r = np.concatenate(rows)
    q = np.concatenate(cols)
    A = coo_matrix((np.ones(r.size), (r, q)), shape=(m + n, m + n))
    _, lab = connected_components(A, directed=False)
    lab = lab[idx]
    relabel = {}
    region[idx] = [relabel.setdefault(int(v), len(relabel)) for v in lab]
    return region, len(relabel)


random_prime = _random_prime
residues = _residues
system = _system
dissection_order = _dissection_order
solve_mod_p = _solve_mod_p
regions = _regions
