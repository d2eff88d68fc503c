"""Compiled kernels for the decomposition that follows a pebble game:
network adjacency (CSR), the rigid-cluster burn, region labels, and the
assembly of the per-bond results and cluster lists.

Arrays in, arrays out; status codes instead of exceptions.
"""

from __future__ import annotations

import numpy as np

from rigidity.jit import jit

from ._game_kernels import (
    _descend,
    _first_free,
    _gather,
    _n_free,
    _reverse_path,
    _reverse_stack,
    _slot_site,
    _stamp_guard,
    _start_search,
    _uf_find,
)


@jit
def _incidence(n, ends, split):
    """Counting sort of the bond ends by site, see :func:`incident_bonds_kernel`
    (``split``: leave out the runs of bonds grouped by their larger end)."""
    m = ends.shape[0]
    grouped = split
    if split:
        prev = -1
        for i in range(m):
            hi = max(ends[i, 0], ends[i, 1])
            if hi < prev:
                grouped = False
                break
            prev = hi
    hi_ptr = np.zeros(n + 1, dtype=np.int32)
    lo_ptr = np.zeros(n + 1, dtype=np.int32)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        if grouped:
            hi_ptr[max(a, b) + 1] += 1
            lo_ptr[min(a, b) + 1] += 1
        else:
            lo_ptr[a + 1] += 1
            lo_ptr[b + 1] += 1
    for v in range(n):
        hi_ptr[v + 1] += hi_ptr[v]
        lo_ptr[v + 1] += lo_ptr[v]
    inc = np.empty(lo_ptr[n], dtype=np.int32)
    # lo_ptr shifted by one site: lo_ptr[v + 1] is the write position of site
    # v, which ends at the start of site v + 1, where it belongs
    for v in range(n, 0, -1):
        lo_ptr[v] = lo_ptr[v - 1]
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        if grouped:
            v = min(a, b)
            inc[lo_ptr[v + 1]] = i
            lo_ptr[v + 1] += 1
        else:
            inc[lo_ptr[a + 1]] = i
            lo_ptr[a + 1] += 1
            inc[lo_ptr[b + 1]] = i
            lo_ptr[b + 1] += 1
    return hi_ptr, lo_ptr, inc


@jit
def incident_bonds_kernel(n, ends):
    """The bonds at each site, in increasing order, as ``(hi_ptr, lo_ptr,
    inc)`` (int32, 2m < 2**31): the bonds ``hi_ptr[v] .. hi_ptr[v+1] - 1``,
    then ``inc[lo_ptr[v]:lo_ptr[v+1]]``; read them with :func:`_n_bonds_at`
    and :func:`_bond_at`.  When the bonds are grouped by their larger end in
    increasing order (as the label order leaves them), the bonds whose
    larger end is ``v`` are such a run of ids and ``inc`` lists each bond
    once, at its smaller end (m entries); otherwise the runs are empty and
    ``inc`` lists each bond at both ends (2m).  The other end of bond ``e``
    at ``v`` is ``ends[e, 0] + ends[e, 1] - v``.  O(n + m)."""
    return _incidence(n, ends, True)


@jit(inline="always")
def _n_bonds_at(hi_ptr, lo_ptr, u):
    """Number of bonds at site ``u`` (:func:`incident_bonds_kernel`)."""
    return hi_ptr[u + 1] - hi_ptr[u] + lo_ptr[u + 1] - lo_ptr[u]


@jit(inline="always")
def _bond_at(hi_ptr, lo_ptr, inc, u, j):
    """The ``j``-th bond at site ``u`` (:func:`incident_bonds_kernel`)."""
    nh = hi_ptr[u + 1] - hi_ptr[u]
    return hi_ptr[u] + j if j < nh else inc[lo_ptr[u] + j - nh]


@jit(inline="always")
def _other_end(ends, e, v):
    """The end of bond ``e`` that is not ``v``."""
    return ends[e, 0] + ends[e, 1] - v


@jit(inline="always")
def _label_bonds_at(u, hi_ptr, lo_ptr, inc, ends, mark, rig, bond_cluster, c):
    """Label ``c`` for the unlabelled bonds of site ``u`` whose other end is
    also marked ``rig`` (a cluster's bonds, from one of its sites)."""
    for q in range(_n_bonds_at(hi_ptr, lo_ptr, u)):
        bnd = _bond_at(hi_ptr, lo_ptr, inc, u, q)
        if mark[_other_end(ends, bnd, u)] == rig and bond_cluster[bnd] < 0:
            bond_cluster[bnd] = c


@jit
def adjacency_kernel(n, ends):
    """CSR adjacency of the bond list: ``nbr[indptr[v]:indptr[v+1]]`` are the
    neighbours of ``v`` and ``nbr_bond`` the joining bonds, in increasing
    order (counting sort)."""
    _, indptr, nbr_bond = _incidence(n, ends, False)
    nbr = np.empty_like(nbr_bond)
    for v in range(n):
        for q in range(indptr[v], indptr[v + 1]):
            nbr[q] = _other_end(ends, nbr_bond[q], v)
    return indptr, nbr, nbr_bond


@jit(inline="always")
def _append_rigid(queue, tail, mark, rig, cl_sites, nsites):
    """A failed test: the ``tail`` sites it saw (``queue[:tail]``) are rigid;
    mark them and append them to the cluster.  Returns the new length."""
    for i in range(tail):
        v = queue[i]
        mark[v] = rig
        cl_sites[nsites] = v
        nsites += 1
    return nsites


@jit(inline="always")
def _test_site_path(x, a, b, rig, flop, rig_top, slot_site, slot_elem, k, mark, stamp,
                    queue, state, cl_sites, nsites, move):
    """:func:`_test_site` without parent slots (as :func:`_find_pebble_path`)."""
    cur, off = _start_search(x, stamp, queue, state)
    dis = cur - 1
    tail = 1
    top = off
    u = x
    found = -1
    last = -1
    seen = 1
    while True:
        base = u * k
        for s in range(base, base + k):
            w = slot_site[s]
            if w < 0 or stamp[w] >= dis:
                continue
            mw = mark[w]
            if rig <= mw <= rig_top:
                stamp[w] = cur  # known rigid: neither entered nor listed
                continue
            stamp[w] = dis
            if mw == flop or (w != a and w != b and _n_free(slot_site, k, w) > 0):
                found = w
                last = s
                break
            queue[tail] = w
            tail += 1
        if found >= 0:
            break
        u, top = _descend(u, base + k, slot_site, k, stamp, cur, queue, off, top)
        if u < 0:
            break
        seen += 1
    state[5] += seen
    if found >= 0:
        mark[found] = flop
        for j in range(off, top):
            mark[slot_site[queue[j]]] = flop
        mark[x] = flop
        fs = _first_free(slot_site, k, found)
        if move and fs >= 0:
            # bring the pebble to x: it stays reachable from every site that
            # reached it (marks stay valid) and sits next to the cluster
            _reverse_stack(fs, last, slot_site, slot_elem, k, queue, off, top)
        return nsites
    return _append_rigid(queue, tail, mark, rig, cl_sites, nsites)


@jit(inline="always")
def _test_site_tree(x, a, b, rig, flop, rig_top, slot_site, slot_elem, k, mark, stamp, pslot,
                    queue, state, cl_sites, nsites, move):
    """:func:`_test_site` with parent slots (as :func:`_find_pebble_tree`)."""
    cur, off = _start_search(x, stamp, queue, state)
    tail = 1
    queue[off] = x
    top = off + 1
    found = -1
    seen = 0
    while top > off and found < 0:
        top -= 1
        u = queue[top]
        seen += 1
        base = u * k
        for s in range(base, base + k):
            w = slot_site[s]
            if w < 0 or stamp[w] == cur:
                continue
            stamp[w] = cur
            mw = mark[w]
            if rig <= mw <= rig_top:
                continue
            pslot[w] = s
            if mw == flop or (w != a and w != b and _n_free(slot_site, k, w) > 0):
                found = w
                break
            queue[tail] = w
            tail += 1
            queue[top] = w
            top += 1
    state[5] += seen
    if found >= 0:
        y = found
        while y != x:
            mark[y] = flop
            y = _slot_site(pslot[y], k)
        mark[x] = flop
        fs = _first_free(slot_site, k, found)
        if move and fs >= 0:
            # bring the pebble to x: it stays reachable from every site that
            # reached it (marks stay valid) and sits next to the cluster
            _reverse_path(x, found, fs, slot_site, slot_elem, k, pslot)
        return nsites
    return _append_rigid(queue, tail, mark, rig, cl_sites, nsites)


@jit(inline="always")
def _test_site(x, a, b, rig, flop, rig_top, slot_site, slot_elem, k, mark, stamp, pslot,
               queue, state, cl_sites, nsites, move):
    """Is site ``x`` rigid with respect to the pair (a, b), whose l pebbles are
    held?  Search the pebble graph from ``x`` for a free pebble (not on a or
    b), depth-first as :func:`_find_pebble` (with parent slots when
    ``pslot`` is not empty).  Sites marked ``rig`` .. ``rig_top`` in this
    burn are known to reach no free pebble (``rig_top = rig`` but in the
    sweep, whose rigid sites have three marks), sites marked ``flop`` are
    known to reach one.  On failure every site seen is rigid and is appended
    to the cluster; on success the search path is marked floppy (and with
    ``move`` the pebble found is brought to x).  Returns the new cluster
    length."""
    if _n_free(slot_site, k, x) > 0:
        mark[x] = flop
        return nsites
    if pslot.shape[0] > 0:
        return _test_site_tree(x, a, b, rig, flop, rig_top, slot_site, slot_elem, k, mark,
                               stamp, pslot, queue, state, cl_sites, nsites, move)
    return _test_site_path(x, a, b, rig, flop, rig_top, slot_site, slot_elem, k, mark, stamp,
                           queue, state, cl_sites, nsites, move)


@jit(inline="always")
def _few_open(u, k, is_pinned, hi_ptr, lo_ptr, inc, bond_cluster):
    """Site ``u`` is not pinned and fewer than k of its bonds are in no
    cluster yet: it cannot be in a tight subgraph of three or more sites
    with them (every site of one has at least k of its bonds)."""
    if is_pinned[u]:
        return False
    c = 0
    for j in range(_n_bonds_at(hi_ptr, lo_ptr, u)):
        if bond_cluster[_bond_at(hi_ptr, lo_ptr, inc, u, j)] == -1:
            c += 1
            if c >= k:
                return False
    return True


@jit
def rigid_clusters_kernel(ends, l, slot_site, slot_elem, k, is_pinned, pinned,
                          hi_ptr, lo_ptr, inc, stamp, pslot, queue, state, move, region,
                          stamp_reset):
    """Partition bonds into maximal rigid clusters by the pebble-game burn.

    For each bond (a, b) not yet labelled: gather l pebbles on a and b and
    hold them; grow the cluster over network neighbours, a neighbour being in
    it when no further free pebble can be reached from it (it is rigid with
    respect to a, b).  A neighbour reached through a bond of an earlier
    cluster is skipped without a test (two clusters share at most one site).
    With two or more pinned sites the ground is one rigid
    body: if a cluster holds one pinned site, one test decides whether it
    holds them all.  Bonds with both ends in the cluster get its label.

    Without pinned sites, an overconstrained region (``region``: a label
    per bond, -1 for none, as :func:`region_labels_kernel` gives) spans a
    rigid body: when the seed bond lies in one, a neighbour reached through
    a bond of the same region is in the cluster without a test.

    The bonds at each site are read from ``hi_ptr``, ``lo_ptr``, ``inc``
    (:func:`incident_bonds_kernel`).  ``slot_elem`` may be empty: the burn
    then moves pebbles without their element ids (enough for the burn, which
    reads only where the pebbles are).

    Returns ``(status, n_clusters, bond_cluster, cl_ptr, cl_sites)``; status 0
    is success, 1 a failed gather, 2 an overflow of the site list (both
    internal errors).
    """
    m = ends.shape[0]
    n = hi_ptr.shape[0] - 1
    n_pin = pinned.shape[0]
    bond_cluster = np.full(m, -1, dtype=np.int32)
    # sum of cluster sizes <= 2m + n_pin (each cluster is connected by its bonds,
    # the ground cluster adds the pinned sites); n + n_pin of slack per burn
    cap = 2 * m + n + 2 * n_pin + 2
    cl_sites = np.empty(cap, dtype=np.int32)
    cl_ptr = np.zeros(m + 1, dtype=np.int32)
    mark = np.full(n, -1, dtype=np.int32)  # 2 * ncl + 1 < 2**31: m < 2**30
    ncl = 0
    nsites = 0
    use_regions = n_pin == 0
    # the bond's own pebble leaves at most 2k - 1 free on its ends: for
    # l = 2k - 1 the (l + 1)-th pebble cannot come and is not searched for
    need = l if l == 2 * k - 1 else l + 1
    lone_tight = l == 2 * k - 1
    # bonds in site order (each site's bonds), whatever order the game met
    # them in: consecutive burns start next to each other
    for u0 in range(n):
        for j0 in range(_n_bonds_at(hi_ptr, lo_ptr, u0)):
            e = _bond_at(hi_ptr, lo_ptr, inc, u0, j0)
            if bond_cluster[e] != -1:
                continue
            _stamp_guard(stamp, state, stamp_reset)
            a = ends[e, 0]
            b = ends[e, 1]
            if lone_tight and (_few_open(a, k, is_pinned, hi_ptr, lo_ptr, inc, bond_cluster)
                               or _few_open(b, k, is_pinned, hi_ptr, lo_ptr, inc, bond_cluster)):
                # a site with fewer than k bonds that no cluster holds yet is in no
                # larger tight subgraph: the bond is a cluster of its own
                if nsites + 2 > cap:
                    return 2, ncl, bond_cluster, cl_ptr, cl_sites
                cl_sites[nsites] = a
                cl_sites[nsites + 1] = b
                nsites += 2
                bond_cluster[e] = ncl
                ncl += 1
                cl_ptr[ncl] = nsites
                continue
            fa, fb = _gather(a, b, need, slot_site, slot_elem, k, stamp, pslot, queue,
                             state)
            if fa + fb > l:
                # a parallel copy would be independent: the bond is in no tight
                # subgraph (a lone bond is tight only when 2k - l = 1, e.g. (2, 3);
                # for l < 2k - 1 it may be in none); it gets no cluster
                bond_cluster[e] = -2
                continue
            if fa + fb != l:
                return 1, ncl, bond_cluster, cl_ptr, cl_sites
            rig = 2 * ncl
            flop = rig + 1
            start = nsites
            if nsites + n + n_pin > cap:
                return 2, ncl, bond_cluster, cl_ptr, cl_sites
            mark[a] = rig
            cl_sites[nsites] = a
            nsites += 1
            mark[b] = rig
            cl_sites[nsites] = b
            nsites += 1
            ground_done = n_pin < 2
            r0 = region[e] if use_regions else -1
            h = start
            while h < nsites:
                u = cl_sites[h]
                h += 1
                for q in range(_n_bonds_at(hi_ptr, lo_ptr, u)):
                    bq = _bond_at(hi_ptr, lo_ptr, inc, u, q)
                    x = _other_end(ends, bq, u)
                    mx = mark[x]
                    if mx == rig or mx == flop:
                        continue
                    if bond_cluster[bq] >= 0:
                        # bond (u, x) lies in an earlier cluster K: u is in K and in
                        # this cluster, so x in both would make them share two sites
                        continue
                    if r0 >= 0 and region[bq] == r0:
                        # the seed's overconstrained region is rigid: x is in
                        mark[x] = rig
                        cl_sites[nsites] = x
                        nsites += 1
                        continue
                    nsites = _test_site(x, a, b, rig, flop, rig, slot_site, slot_elem, k, mark,
                                        stamp, pslot, queue, state, cl_sites, nsites, move)
                if not ground_done and is_pinned[u]:
                    ground_done = True
                    g = pinned[0] if pinned[0] != u else pinned[1]
                    if mark[g] != rig and mark[g] != flop:
                        nsites = _test_site(g, a, b, rig, flop, rig, slot_site, slot_elem, k, mark,
                                            stamp, pslot, queue, state, cl_sites, nsites,
                                            move)
                    if mark[g] == rig:
                        for i in range(n_pin):
                            p = pinned[i]
                            if mark[p] != rig:
                                mark[p] = rig
                                cl_sites[nsites] = p
                                nsites += 1
            if 4 * (nsites - start) > n:
                # a large cluster: its bonds labelled in one pass in site order,
                # not in the search order of its list (scattered in memory); the
                # pass is O(n + m), and few clusters are this large (two share at
                # most one site, hence no pair of sites: at most ~16 of them)
                for u in range(n):
                    if mark[u] == rig:
                        _label_bonds_at(u, hi_ptr, lo_ptr, inc, ends, mark, rig, bond_cluster,
                                        ncl)
            else:
                for i in range(start, nsites):
                    _label_bonds_at(cl_sites[i], hi_ptr, lo_ptr, inc, ends, mark, rig,
                                    bond_cluster, ncl)
            ncl += 1
            cl_ptr[ncl] = nsites
    for e in range(m):
        if bond_cluster[e] == -2:
            bond_cluster[e] = -1
    return 0, ncl, bond_cluster, cl_ptr[: ncl + 1], cl_sites[:nsites]


@jit
def region_labels_kernel(m, uf, uf_flag, in_place):
    """Overconstrained region of each bond in game order from the union-find
    over elements (bond ``b`` is element ``2b``; a region is a class with a
    flag): labels ``0 ..`` by first appearance, -1 for none.

    Returns ``(n_regions, label)`` (int32).  ``in_place``: ``uf`` and
    ``uf_flag`` are the scratch space (a root's label is kept in its ``uf``
    entry, ``uf_flag`` 2 once it has one) and are left meaningless;
    otherwise the roots are renumbered by :func:`canonical_labels_kernel`
    (scratch arrays as long as ``uf``)."""
    label = np.empty(m, dtype=np.int32)
    for b in range(m):
        r = _uf_find(uf, 2 * b)
        label[b] = r if uf_flag[r] else -1
    nreg = 0
    if in_place:
        for b in range(m):
            r = label[b]
            if r >= 0:
                if uf_flag[r] != 2:
                    uf_flag[r] = 2
                    uf[r] = nreg
                    nreg += 1
                label[b] = uf[r]
    else:
        label, roots = canonical_labels_kernel(label, uf.shape[0], label)
        nreg = roots.shape[0]
    return nreg, label


@jit
def canonical_labels_kernel(labels, n_labels, out):
    """Renumber labels (-1 = none) by order of first appearance into ``out``
    (``labels`` itself is allowed).

    Returns ``(out, old_of_new)``, int32."""
    new_of_old = np.full(n_labels, -1, dtype=np.int32)
    old_of_new = np.empty(n_labels, dtype=np.int32)
    nxt = 0
    for i in range(labels.shape[0]):
        c = labels[i]
        if c < 0:
            out[i] = -1
            continue
        if new_of_old[c] < 0:
            new_of_old[c] = nxt
            old_of_new[nxt] = c
            nxt += 1
        out[i] = new_of_old[c]
    return out, old_of_new[:nxt].copy()


@jit
def bond_results_kernel(perm, independent, region, n_regions):
    """Per-bond results of a game played in order ``perm`` (the i-th bond
    played is input bond ``perm[i]``; None: the identity), in input order:
    ``(n_regions, independent, overconstrained, region)``.  ``region``: the
    game-order labels of :func:`region_labels_kernel`, relabelled ``0 ..`` by
    first appearance in input order (-1: none)."""
    m = independent.shape[0]
    ind2 = np.empty(m, dtype=np.bool_)
    reg = np.empty(m, dtype=np.int32)
    for i in range(m):
        j = i if perm is None else perm[i]
        reg[j] = region[i]
        ind2[j] = independent[i]
    reg, old_of_new = canonical_labels_kernel(reg, n_regions, reg)
    over = np.empty(m, dtype=np.bool_)
    for j in range(m):
        over[j] = reg[j] >= 0
    return old_of_new.shape[0], ind2, over, reg


@jit
def cluster_lists_kernel(bond_cluster, ncl, cl_ptr, cl_sites, n):
    """Clusters renumbered by first appearance in bond order, their site
    lists moved to that order, and the site -> clusters lists (clusters of a
    site in increasing label), by counting sorts.

    Returns ``(bond_cluster, cluster_ptr, cluster_sites, site_ptr,
    site_clusters)``, all int32; ``bond_cluster`` is the input array
    relabelled in place (-1 where it was)."""
    bc, old_of_new = canonical_labels_kernel(bond_cluster, ncl, bond_cluster)
    nxt = old_of_new.shape[0]
    ptr = np.zeros(nxt + 1, dtype=np.int32)
    for c in range(nxt):
        o = old_of_new[c]
        ptr[c + 1] = ptr[c] + cl_ptr[o + 1] - cl_ptr[o]
    total = ptr[nxt]
    sites = np.empty(total, dtype=np.int32)
    site_ptr = np.zeros(n + 1, dtype=np.int32)
    for c in range(nxt):
        o = old_of_new[c]
        q = ptr[c]
        for t in range(cl_ptr[o], cl_ptr[o + 1]):
            v = cl_sites[t]
            sites[q] = v
            q += 1
            site_ptr[v + 1] += 1
    for v in range(n):
        site_ptr[v + 1] += site_ptr[v]
    # no separate fill array: site_ptr shifted by one site first, so that
    # site_ptr[v + 1] is the write position of site v; it ends at the start
    # of site v + 1, where it belongs
    site_clusters = np.empty(total, dtype=np.int32)
    for v in range(n, 0, -1):
        site_ptr[v] = site_ptr[v - 1]
    for c in range(nxt):
        for q in range(ptr[c], ptr[c + 1]):
            v = sites[q]
            site_clusters[site_ptr[v + 1]] = c
            site_ptr[v + 1] += 1
    return bc, ptr, sites, site_ptr, site_clusters


@jit
def scatter_kernel(perm, values):
    """``out[perm[i]] = values[i]``: per-bond values of a game played in
    order ``perm`` back in input order."""
    out = np.empty_like(values)
    for i in range(perm.shape[0]):
        out[perm[i]] = values[i]
    return out
