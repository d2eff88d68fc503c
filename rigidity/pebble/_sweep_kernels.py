"""Compiled kernel of :func:`rigidity.percolation_sweep`: the (2, 3) pebble
game with rigid clusters and overconstrained counts kept current as bonds
arrive.  Arrays in, arrays out; status codes instead of exceptions.

All work arrays are int32 (the caller keeps sites and bonds below 2**29).
Only *independent* bonds enter the cluster and element structures: they are
numbered ``k = 0, 1, ...`` in the order they arrive (at most ``2 n``), and
every site of a rigid cluster is an end of one of its independent bonds (the
independent bonds of a rigid cluster span it: a circuit is rigid, so a
redundant bond depends on bonds of its own cluster only).  A redundant bond
is only counted.  Arrays read together for one bond, site or cluster share a
row.  Memory: about 80 bytes per site on a lattice (2 n independent bonds at
20 bytes each, with their element classes; the pebbles 16, a search stamp,
the mark and the site list's head 12, the search lists), nothing per input
bond beyond the caller's ``ends``; the searches keep no parent slots (their
path only, see ``_game_kernels._find_pebble``).

Elements
    The game's element ids are independent-bond numbers ``k``: bond ``k``
    covers an edge with its own id; the block that triangularizes the region
    of a redundant bond takes the id of an element of that region (already in
    its class).  ``uf`` is the union-find of element classes (fundamental
    circuits); a root holds ``-(2 c + f) - 1``: c user bonds in the class,
    f = 1 once it is overconstrained (so the overconstrained bonds change
    only when a class is flagged or two classes merge).
Clusters
    ``kr[k] = (i, par, next_0, next_1)``: the input id of bond ``k``
    (its ends are ``ends[i]``: no copy of them), its parent in the
    union-find whose classes are the rigid clusters (at a root: ``-1`` for a
    lone bond, ``-(s + 2)`` for a cluster with record ``s``) and the next
    nodes of the site lists of ``ends[i, 0]`` and ``ends[i, 1]``: a list
    starts at ``head[v]``, its nodes are ``2 k + t`` for the independent
    bonds k at v, v being ``ends[i, t]`` (so walking a list reads no ends).
    A cluster keeps no list of its own sites: they are reached through its
    independent bonds in the site lists.
    Records
    ``rec[s] = (sites, bonds, bits, decided)`` exist for live clusters of two
    or more bonds only (a pool with a free list, grown when full; a lone bond
    has 2 sites, 1 bond and its ends' bits): sites, bonds (independent and
    redundant), bit 0 / 1 the cluster holds a "bottom" / "top" site, and the
    burn that decided it (2 burn, + 1 if rigid).
"""

from __future__ import annotations

import numpy as np

from rigidity.jit import jit

from ._cluster_kernels import _test_site
from ._game_kernels import (
    _closure,
    _first_free,
    _gather_region,
    _n_free,
    _stamp_guard,
    _start_search,
    _write_star,
)

#: triangularize failed-search regions with at least this many sites
TRI_MIN = 4


@jit(inline="always")
def _uf_find(par, x):
    """Root of the class of ``x`` in the union-find array ``par`` (``par[root]
    < 0``), with path halving: the clusters of independent bonds and the
    element classes both use it."""
    while True:
        p = par[x]
        if p < 0:
            return x
        g = par[p]
        if g < 0:
            return p
        par[x] = g
        x = g


@jit(inline="always")
def _union_count(uf, x, y):
    """Merge the element classes of x and y, keeping ``-(2 c + f) - 1`` at the
    root (c bonds, f = 1 once overconstrained); returns how many bonds became
    overconstrained."""
    rx = _uf_find(uf, x)
    ry = _uf_find(uf, y)
    if rx == ry:
        return 0
    ex = -uf[rx] - 1
    ey = -uf[ry] - 1
    fx = ex & 1
    fy = ey & 1
    gain = 0
    if fx and not fy:
        gain = ey >> 1
    elif fy and not fx:
        gain = ex >> 1
    if ry < rx:
        rx, ry = ry, rx
    uf[ry] = rx
    uf[rx] = -(2 * ((ex >> 1) + (ey >> 1)) + (fx | fy)) - 1
    return gain


@jit(inline="always")
def _play(a, b, knew, slot_site, slot_elem, is_pinned, uf, stamp, pslot, queue, state):
    """The 4-pebble test of bond (a, b), as ``_game_kernels._add_one`` with
    k, l = 2, 3, also counting the bonds that become overconstrained.
    Returns (independent, gain).

    An independent bond covers an edge with element ``knew`` (its number).
    A redundant bond has no element of its own: the classes of its region
    (the closure of {a, b}) merge, the bond is counted in the merged class,
    which is flagged, and the block that triangularizes the region takes the
    id of one of its elements."""
    fa, fb, r = _gather_region(a, b, 4, slot_site, slot_elem, 2, stamp, pslot, queue, state)
    if fa + fb >= 4:
        s = _first_free(slot_site, 2, a)
        slot_site[s] = b
        slot_elem[s] = knew
        uf[knew] = -3  # a class of one bond, not overconstrained
        state[2] -= 1
        return True, 0
    if r < 0:  # the failed search did not list the closure of {a, b}
        r = _closure(a, b, slot_site, 2, stamp, queue, state)
    state[4] += r
    e0 = -1
    gain = 0
    last = -1
    for i in range(r):
        v = queue[i]
        for s in range(2 * v, 2 * v + 2):
            e2 = slot_elem[s]
            if e2 >= 0 and e2 != last:
                # runs of one element (a block's star) need one union
                if e0 < 0:
                    e0 = e2
                else:
                    gain += _union_count(uf, e0, e2)
                last = e2
    if e0 < 0:  # a region without edges cannot block 4 pebbles
        return False, -1
    root = _uf_find(uf, e0)
    enc = -uf[root] - 1
    c = enc >> 1
    gain += 1 if enc & 1 else c + 1
    uf[root] = -(2 * (c + 1) + 1) - 1
    if r >= TRI_MIN:
        # as _game_kernels._triangularize (no pinned sites here)
        state[1] += 1
        _write_star(a, b, fa, fb, e0, e0, e0, queue, r, slot_site, slot_elem, 2, is_pinned)
    return False, gain


@jit(inline="always")
def _size(K, kr, rec):
    """Sites of the cluster with root ``K`` (2 for a lone bond, which has no
    record)."""
    p = kr[K, 1]
    return 2 if p == -1 else rec[-p - 2, 0]


@jit(inline="always")
def _larger(K, H, kr, rec):
    """Is cluster K before cluster H in the order (more sites, then smaller
    root)?  The largest absorbed cluster is the first in this order."""
    sk = _size(K, kr, rec)
    sh = _size(H, kr, rec)
    return sk > sh or (sk == sh and K < H)


@jit(inline="always")
def _next_node(kr, node):
    """The node after ``node = 2 k + t`` in its site's list (that site is
    ``ends[kr[k, 0], t]``)."""
    return kr[node >> 1, 2 + (node & 1)]


@jit(inline="always")
def _list_sites(H, kr, kpar, ends, head, mark, listed, slist, ns, stamp, queue, state):
    """List the sites of cluster ``H`` (a root) not listed yet in this
    burn: a breadth-first search over its independent bonds (they connect
    it), from one end of its root bond, through the site lists, with a fresh
    search stamp (``queue`` as the search queue).  Returns the new length of
    ``slist``."""
    cur, _ = _start_search(ends[kr[H, 0], 0], stamp, queue, state)
    tail = 1
    q = 0
    while q < tail:
        v = queue[q]
        q += 1
        if mark[v] < listed:
            mark[v] = listed
            slist[ns] = v
            ns += 1
        nd = head[v]
        while nd >= 0:
            kk = nd >> 1
            if _uf_find(kpar, kk) == H:
                x = ends[kr[kk, 0], 1 - (nd & 1)]
                if stamp[x] != cur:
                    stamp[x] = cur
                    queue[tail] = x
                    tail += 1
            nd = _next_node(kr, nd)
    return ns


@jit
def sweep_kernel(n, ends, at, site_bits, state, out, stamp_reset, rec_cap):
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
    a larger one.  "Largest" is first in the order of :func:`_larger`, so a
    listed site already belongs to it iff it is the first of the rigid
    clusters met at that site, which the scan records (``best``).  A lone
    bond met at a site u whose other end was scanned before in this burn was
    met there first, and absorbed (u is rigid), so it needs no record of the
    burn's decision.

    The sites of an absorbed cluster are listed as the scan meets its bonds:
    a bond of an absorbed cluster other than the largest, met at u, lists its
    other end (the first site where the scan meets a cluster is the first
    scanned site with one of its bonds, so its bonds at earlier scanned sites
    are none; it is connected by its independent bonds).  When a larger
    cluster takes the place of the largest, the former largest, whose bonds
    were not followed, has its sites listed by :func:`_list_sites`.

    ``rec_cap``: initial capacity of the cluster records (the pool grows by a
    quarter when full).  The search stamps are cleared before a bond once
    their counter reaches ``stamp_reset``.

    Returns status: 0 success, 1 a failed gather, 2 a redundant bond whose
    ends share no cluster, 4 a redundant bond with an empty region (all
    internal errors).
    """
    nchk = at.shape[0]
    nk_max = max(2 * n, 1)  # independent bonds: at most 2 n - 3
    # the game
    slots = np.full((2 * n, 2), -1, dtype=np.int32)
    slot_site = slots[:, 0]
    slot_elem = slots[:, 1]
    stamp = np.zeros(max(n, 1), dtype=np.int32)  # see _game_kernels.stamp_reset
    # no parent slots: the searches keep their path only (4 bytes per site less)
    no_pslot = np.empty(0, dtype=np.int32)
    queue = np.zeros(2 * max(n, 1), dtype=np.int32)  # visited list, then the search stack
    is_pinned = np.zeros(n, dtype=np.bool_)
    uf = np.empty(nk_max, dtype=np.int32)  # set as bonds arrive
    # the clusters
    kr = np.empty((nk_max, 4), dtype=np.int32)  # set as bonds arrive
    kpar = kr[:, 1]
    rec = np.empty((max(rec_cap, 1), 4), dtype=np.int32)
    rec_top = 0  # records 0 .. rec_top - 1 were used once
    rec_free = -1  # free list through rec[s, 0]
    ms = np.empty((n, 2), dtype=np.int32)
    mark = ms[:, 0]  # 4 burn + 0 / 1 / 2 / 3: floppy / rigid / listed / scanned
    head = ms[:, 1]  # first node (2 k + t) of the site's list, -1: none
    for x in range(n):
        mark[x] = -1
        head[x] = -1
    absorbed = np.empty(nk_max, dtype=np.int32)  # written up to the clusters of one burn
    slist = np.empty(max(n, 1), dtype=np.int32)
    best = np.empty(max(n, 1), dtype=np.int32)  # per slist entry: largest rigid cluster there
    nk = 0
    ns = 0
    nabs = 0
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
        _stamp_guard(stamp, state, stamp_reset)
        a = ends[i, 0]
        b = ends[i, 1]
        ok, gain = _play(
            a, b, nk, slot_site, slot_elem, is_pinned, uf, stamp, no_pslot, queue, state
        )
        if gain < 0:
            return 4
        n_over += gain
        rootc = -1  # root of the cluster that took the bond
        if not ok:
            # the one old cluster holding both a and b takes the bond
            # (queue is free here: a list of the cluster roots at b)
            nb_b = 0
            nd = head[b]
            while nd >= 0:
                queue[nb_b] = _uf_find(kpar, nd >> 1)
                nb_b += 1
                nd = _next_node(kr, nd)
            nd = head[a]
            while nd >= 0 and rootc < 0:
                r = _uf_find(kpar, nd >> 1)
                for j in range(nb_b):
                    if queue[j] == r:
                        rootc = r
                        break
                nd = _next_node(kr, nd)
            if rootc < 0:
                return 2
            held = rootc
            k0 = -1
        else:
            # _play left the 3 pebbles of (a, b) that remain on a and b
            if _n_free(slot_site, 2, a) + _n_free(slot_site, 2, b) != 3:
                return 1
            k0 = nk
            nk += 1
            burn = i + 1
            # marks of this burn: floppy, rigid, listed (rigid), scanned (listed)
            flop = 4 * burn  # < 2**31: burn <= m < 2**29
            rig = flop + 1
            listed = flop + 2
            scanned = flop + 3
            dec_f = 2 * burn  # a record decided in this burn: floppy / rigid
            dec_r = dec_f + 1
            mark[a] = listed
            mark[b] = listed
            slist[0] = a
            slist[1] = b
            ns = 2
            held = -1  # the largest absorbed cluster (root), never scanned
            nabs = 0  # absorbed[:nabs]: the others
            h = 0  # next entry of slist to scan
            while h < ns:
                u = slist[h]
                mark[u] = scanned
                bu = -1  # the first of the largest rigid clusters at u
                nd = head[u]
                while nd >= 0:
                    kk = nd >> 1
                    t = nd & 1
                    nxt_nd = kr[kk, 2 + t]
                    K = _uf_find(kpar, kk)
                    pK = kpar[K]
                    new = True  # not decided in this burn yet
                    if pK != -1:
                        d = rec[-pK - 2, 3]
                        if d == dec_f:
                            nd = nxt_nd
                            continue
                        if d == dec_r:
                            new = False
                    x = ends[kr[kk, 0], 1 - t]
                    if pK == -1 and mark[x] == scanned:
                        # a lone bond: met at x before iff x was scanned
                        new = False
                    if new:
                        if mark[x] < flop:
                            # (queue as the list of visited sites: a no-op copy)
                            _test_site(
                                x, a, b, rig, flop, scanned, slot_site, slot_elem, 2, mark,
                                stamp, no_pslot, queue, state, queue, 0, True,
                            )
                        if mark[x] == flop:
                            if pK != -1:
                                rec[-pK - 2, 3] = dec_f
                            nd = nxt_nd
                            continue
                        if pK != -1:
                            rec[-pK - 2, 3] = dec_r
                        if held < 0:
                            held = K
                        elif _larger(K, held, kr, rec):
                            absorbed[nabs] = held
                            nabs += 1
                            ns = _list_sites(held, kr, kpar, ends, head, mark, listed, slist, ns,
                                             stamp, queue, state)
                            held = K
                        else:
                            absorbed[nabs] = K
                            nabs += 1
                    if K != held and mark[x] < listed:
                        # x is a site of an absorbed cluster: its bonds are scanned
                        mark[x] = listed
                        slist[ns] = x
                        ns += 1
                    if bu < 0 or _larger(K, bu, kr, rec):
                        bu = K
                    nd = nxt_nd
                best[h] = bu
                h += 1
            kr[k0, 0] = i
            kr[k0, 2] = head[a]
            kr[k0, 3] = head[b]
            head[a] = 2 * k0
            head[b] = 2 * k0 + 1
            if held < 0:  # a new lone bond
                kpar[k0] = -1
                n_clusters += 1
                rootc = k0
        if held >= 0:
            # the cluster that takes the bond needs a record
            if kpar[held] == -1:
                if rec_free >= 0:
                    s = rec_free
                    rec_free = rec[s, 0]
                else:
                    if rec_top == rec.shape[0]:
                        grown = np.empty((rec.shape[0] + rec.shape[0] // 4 + 1, 4), dtype=np.int32)
                        grown[: rec.shape[0]] = rec
                        rec = grown
                    s = rec_top
                    rec_top += 1
                kpar[held] = -(s + 2)
                rec[s, 0] = 2
                rec[s, 1] = 1
                rec[s, 2] = site_bits[ends[kr[held, 0], 0]] | site_bits[ends[kr[held, 0], 1]]
                rec[s, 3] = 0
            s = -kpar[held] - 2
            if k0 < 0:  # a redundant bond
                rec[s, 1] += 1
            else:
                extra = 0
                bits = rec[s, 2]
                for j in range(ns):
                    bits |= site_bits[slist[j]]
                    if best[j] != held:  # held is first of all, so first where it is
                        extra += 1
                nb = rec[s, 1] + 1
                for j in range(nabs):
                    K = absorbed[j]
                    pK = kpar[K]
                    if pK == -1:
                        nb += 1
                    else:
                        sK = -pK - 2
                        nb += rec[sK, 1]
                        rec[sK, 0] = rec_free
                        rec_free = sK
                    kpar[K] = held
                kpar[k0] = held
                rec[s, 0] += extra
                rec[s, 1] = nb
                rec[s, 2] = bits
                n_clusters += 1 - (nabs + 1)
            rootc = held
        if kpar[rootc] == -1:
            big_sites = max(big_sites, 2)
            big_bonds = max(big_bonds, 1)
            if (site_bits[a] | site_bits[b]) == 3:
                spans = 1
        else:
            s = -kpar[rootc] - 2
            big_sites = max(big_sites, rec[s, 0])
            big_bonds = max(big_bonds, rec[s, 1])
            if rec[s, 2] == 3:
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
