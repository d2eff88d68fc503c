"""Compiled kernel of :func:`rigidity.percolation_sweep`: the (2, 3) pebble
game with rigid clusters and overconstrained counts kept current as bonds
arrive.  Arrays in, arrays out; status codes instead of exceptions.

State beyond the game's (see :mod:`rigidity.pebble._game_kernels`):

All work arrays are int32 (the caller keeps sites and bonds below 2**30).

``cnt[x]``
    For a union-find root ``x`` of the game's element classes: how many user
    bonds the class holds (blocks hold none).  The overconstrained bonds are
    those of flagged classes, so their number changes only when a class is
    flagged or two classes merge.
``cl_par``
    Union-find over bonds whose classes are the rigid clusters (clusters
    partition the bonds).  At a root ``r``: ``cl_sites[r]``, ``cl_bonds[r]``,
    ``cl_bits[r]`` (bit 0 / 1: the cluster holds a "bottom" / "top" site) and
    the cluster's bonds as a linked list ``cl_head[r] -> nxt[.] -> ...``.
"""

from __future__ import annotations

import numpy as np

from rigidity.jit import jit

from ._cluster_kernels import _test_site
from ._game_kernels import _closure, _first_free, _gather, _n_free, _triangularize, _uf_find

#: triangularize failed-search regions with at least this many sites
TRI_MIN = 4


@jit
def _cl_find(cl_par, x):
    while cl_par[x] != x:
        cl_par[x] = cl_par[cl_par[x]]
        x = cl_par[x]
    return x


@jit
def _union_count(uf, uf_flag, cnt, x, y):
    """Merge the element classes of x and y, keeping bond counts at the root;
    returns how many bonds became overconstrained."""
    rx = _uf_find(uf, x)
    ry = _uf_find(uf, y)
    if rx == ry:
        return 0
    gain = 0
    if uf_flag[rx] and not uf_flag[ry]:
        gain = cnt[ry]
    elif uf_flag[ry] and not uf_flag[rx]:
        gain = cnt[rx]
    if ry < rx:
        rx, ry = ry, rx
    uf[ry] = rx
    cnt[rx] += cnt[ry]
    if uf_flag[ry]:
        uf_flag[rx] = 1
    return gain


@jit
def _play(a, b, el, slot_site, slot_elem, is_pinned, uf, uf_flag, cnt, stamp, par, pslot,
          queue, state):
    """The 4-pebble test of bond (a, b) with element id ``el``, as
    ``_game_kernels._add_one`` with k, l = 2, 3, also counting the bonds
    that become overconstrained.  Returns (independent, gain)."""
    fa, fb = _gather(a, b, 4, slot_site, slot_elem, 2, stamp, par, pslot, queue, state)
    if fa + fb >= 4:
        s = _first_free(slot_site, 2, a)
        slot_site[s] = b
        slot_elem[s] = el
        state[2] -= 1
        return True, 0
    r = _closure(a, b, slot_site, 2, stamp, queue, state)
    state[4] += r
    root = _uf_find(uf, el)
    gain = 0
    if not uf_flag[root]:
        uf_flag[root] = 1
        gain = cnt[root]
    for i in range(r):
        v = queue[i]
        for s in range(2 * v, 2 * v + 2):
            e2 = slot_elem[s]
            if e2 >= 0:
                gain += _union_count(uf, uf_flag, cnt, el, e2)
    if r >= TRI_MIN:
        root = _uf_find(uf, el)
        _triangularize(r, a, b, fa, fb, el, slot_site, slot_elem, 2, 3, is_pinned,
                       uf, uf_flag, queue, state)
        new_root = _uf_find(uf, el)
        if new_root != root:  # the block element became the root: move the count
            cnt[new_root] += cnt[root]
            cnt[root] = 0
    return False, gain


@jit
def _in_cluster(u, root, i, indptr, nbr_bond, cl_par):
    """Does site u hold a bond (among the first i) of the cluster ``root``?"""
    for q in range(indptr[u], indptr[u + 1]):
        e = nbr_bond[q]
        if e < i and _cl_find(cl_par, e) == root:
            return True
    return False


@jit
def sweep_kernel(n, ends, at, site_bits, indptr, nbr, nbr_bond, slot_site, slot_elem,
                 is_pinned, uf, uf_flag, stamp, par, pslot, queue, state, out):
    """Add the bonds ``ends`` in order; after the first ``at[c]`` bonds write
    row ``c`` of ``out``: dof, redundant, clusters, largest cluster sites,
    largest cluster bonds, overconstrained bonds, spanning (0/1).

    Clusters after an independent bond (a, b): only the cluster of (a, b) is
    new, the union of the old clusters that become rigid with it (a redundant
    bond joins the one old cluster holding both ends).  It is grown over
    clusters, not sites: an old cluster K met at a site u of the new cluster
    is absorbed iff one other site of K is rigid with respect to (a, b) (one
    pebble test, with the three pebbles of (a, b) held).  The sites of every
    absorbed cluster but the largest are scanned for further clusters; the
    largest need not be (a cluster absorbed only through it would share two
    sites with it), so a cluster's sites are scanned only when it merges into
    a larger one.

    Returns status: 0 success, 1 a failed gather, 2 a redundant bond whose
    ends share no cluster (both internal errors).
    """
    m = ends.shape[0]
    nchk = at.shape[0]
    cnt = np.zeros(uf.shape[0], dtype=np.int32)
    cl_par = np.arange(m, dtype=np.int32)
    cl_sites = np.zeros(m, dtype=np.int32)
    cl_bonds = np.zeros(m, dtype=np.int32)
    cl_bits = np.zeros(m, dtype=np.uint8)
    cl_head = np.full(m, -1, dtype=np.int32)
    cl_tail = np.full(m, -1, dtype=np.int32)
    nxt = np.full(m, -1, dtype=np.int32)
    decided = np.zeros(m, dtype=np.int32)  # burn id that decided cluster (root)
    mark = np.full(n, -1, dtype=np.int64)
    seen = np.zeros(n, dtype=np.int64)  # burn id that listed the site
    absorbed = np.empty(m, dtype=np.int32)
    slist = np.empty(n, dtype=np.int32)
    buf = np.empty(n, dtype=np.int32)
    n_clusters = 0
    big_sites = 0
    big_bonds = 0
    n_over = 0
    spans = 0
    c = 0
    while c < nchk and at[c] == 0:
        out[c, 0] = state[2]
        c += 1
    last = at[nchk - 1] if nchk else 0  # bonds after the last checkpoint are not played
    for i in range(last):
        a = ends[i, 0]
        b = ends[i, 1]
        el = 2 * i
        uf[el] = el
        uf_flag[el] = 0
        cnt[el] = 1
        ok, gain = _play(a, b, el, slot_site, slot_elem, is_pinned, uf, uf_flag, cnt,
                         stamp, par, pslot, queue, state)
        n_over += gain
        if not ok:
            # the one old cluster holding both a and b takes the bond
            root = -1
            nb_b = 0
            for q in range(indptr[b], indptr[b + 1]):
                e = nbr_bond[q]
                if e < i:
                    buf[nb_b] = _cl_find(cl_par, e)
                    nb_b += 1
            for q in range(indptr[a], indptr[a + 1]):
                e = nbr_bond[q]
                if e < i:
                    r = _cl_find(cl_par, e)
                    for j in range(nb_b):
                        if buf[j] == r:
                            root = r
                            break
                    if root >= 0:
                        break
            if root < 0:
                return 2
            cl_par[i] = root
            nxt[cl_tail[root]] = i
            cl_tail[root] = i
            cl_bonds[root] += 1
            big_bonds = max(big_bonds, cl_bonds[root])
        else:
            # _play left the 3 pebbles of (a, b) that remain on a and b
            if _n_free(slot_site, 2, a) + _n_free(slot_site, 2, b) != 3:
                return 1
            burn = i + 1
            rig = 2 * burn
            flop = rig + 1
            mark[a] = rig
            mark[b] = rig
            seen[a] = burn
            seen[b] = burn
            slist[0] = a
            slist[1] = b
            ns = 2
            held = -1  # the largest absorbed cluster (root), never scanned
            nabs = 0  # absorbed[:nabs]: the others
            h = 0  # next entry of slist to scan
            k_scan = 0  # next entry of absorbed[] whose sites to list
            while True:
                while h < ns:
                    u = slist[h]
                    h += 1
                    for q in range(indptr[u], indptr[u + 1]):
                        e = nbr_bond[q]
                        if e >= i:
                            continue
                        K = _cl_find(cl_par, e)
                        if decided[K] == burn:
                            continue
                        decided[K] = burn
                        x = nbr[q]
                        if mark[x] != rig and mark[x] != flop:
                            _test_site(x, a, b, rig, flop, slot_site, slot_elem, 2, mark, stamp,
                                       par, pslot, queue, state, buf, 0, True)
                        if mark[x] != rig:
                            continue
                        if held < 0:
                            held = K
                        elif cl_sites[K] > cl_sites[held]:
                            absorbed[nabs] = held
                            nabs += 1
                            held = K
                        else:
                            absorbed[nabs] = K
                            nabs += 1
                if k_scan == nabs:
                    break
                K = absorbed[k_scan]
                k_scan += 1
                e = cl_head[K]
                while e >= 0:
                    for t in range(2):
                        u = ends[e, t]
                        if seen[u] != burn:
                            seen[u] = burn
                            mark[u] = rig
                            slist[ns] = u
                            ns += 1
                    e = nxt[e]
            if held < 0:
                cl_par[i] = i
                cl_head[i] = i
                cl_tail[i] = i
                cl_sites[i] = 2
                cl_bonds[i] = 1
                cl_bits[i] = site_bits[a] | site_bits[b]
                root = i
                n_clusters += 1
            else:
                root = held
                extra = 0
                bits = cl_bits[held]
                for j in range(ns):
                    u = slist[j]
                    bits |= site_bits[u]
                    if not _in_cluster(u, held, i, indptr, nbr_bond, cl_par):
                        extra += 1
                nb = cl_bonds[held] + 1
                for j in range(nabs):
                    K = absorbed[j]
                    nb += cl_bonds[K]
                    cl_par[K] = held
                    nxt[cl_tail[held]] = cl_head[K]
                    cl_tail[held] = cl_tail[K]
                cl_par[i] = held
                nxt[cl_tail[held]] = i
                cl_tail[held] = i
                cl_sites[held] += extra
                cl_bonds[held] = nb
                cl_bits[held] = bits
                n_clusters += 1 - (nabs + 1)
            big_sites = max(big_sites, cl_sites[root])
            big_bonds = max(big_bonds, cl_bonds[root])
            if cl_bits[root] == 3:
                spans = 1
        while c < nchk and at[c] == i + 1:
            out[c, 0] = state[2]
            out[c, 1] = (i + 1) - (2 * n - state[2])
            out[c, 2] = n_clusters
            out[c, 3] = big_sites
            out[c, 4] = big_bonds
            out[c, 5] = n_over
            out[c, 6] = spans
            c += 1
    return 0
