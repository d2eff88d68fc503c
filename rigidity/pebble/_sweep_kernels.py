"""Compiled kernel of :func:`rigidity.percolation_sweep`: the (2, 3) pebble
game with rigid clusters and overconstrained counts kept current as bonds
arrive.  Arrays in, arrays out; status codes instead of exceptions.

State beyond the game's (see :mod:`rigidity.pebble._game_kernels`):

All work arrays are int32 (the caller keeps sites and bonds below 2**29).
Bonds are numbered in site order (:func:`local_ids_kernel`), so the data of
bonds at nearby sites is nearby in memory; arrays read together for one
site, bond or element share a row.

Elements
    Element ids are bond ids (``m`` of them): an independent bond covers an
    edge with its own id; a redundant bond never does, so the block that
    triangularizes its region takes its id (the game proper numbers blocks
    apart, 2 b + 1).
``cnt[x]``
    For a union-find root ``x`` of the game's element classes: how many user
    bonds the class holds.  The overconstrained bonds are those of flagged
    classes, so their number changes only when a class is flagged or two
    classes merge.
``cl_par``
    Union-find over bonds whose classes are the rigid clusters (clusters
    partition the bonds); ``-1`` for a bond not added yet.  At a root ``r``:
    ``cl_sites[r]``, ``cl_bonds[r]``, ``cl_bits[r]`` (bit 0 / 1: the cluster
    holds a "bottom" / "top" site) and the cluster's bonds as a linked list
    ``cl_head[r] -> nxt[.] -> ...``.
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
    _uf_find,
    _write_star,
)

#: triangularize failed-search regions with at least this many sites
TRI_MIN = 4
#: search stamps are int32: before a bond, a stamp counter this high is reset
#: (a bond takes at most 5 + 2 m < 2**30 new stamps: the caller keeps m < 2**29);
#: passed to :func:`sweep_kernel` as ``stamp_reset``
STAMP_RESET = 2**30


@jit(inline="always")
def _cl_find(cl_par, x):
    while cl_par[x] != x:
        cl_par[x] = cl_par[cl_par[x]]
        x = cl_par[x]
    return x


@jit(inline="always")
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


@jit(inline="always")
def _play(
    a, b, el, slot_site, slot_elem, is_pinned, uf, uf_flag, cnt, stamp, par, pslot, queue, state
):
    """The 4-pebble test of bond (a, b) with element id ``el``, as
    ``_game_kernels._add_one`` with k, l = 2, 3, also counting the bonds
    that become overconstrained.  Returns (independent, gain).

    Element ids are bond ids; a redundant bond's id is reused by the block
    that triangularizes its region, so there are ``m`` elements, not 2m."""
    fa, fb, r = _gather_region(a, b, 4, slot_site, slot_elem, 2, stamp, par, pslot, queue, state)
    if fa + fb >= 4:
        s = _first_free(slot_site, 2, a)
        slot_site[s] = b
        slot_elem[s] = el
        state[2] -= 1
        return True, 0
    if r < 0:  # the failed search did not list the closure of {a, b}
        r = _closure(a, b, slot_site, 2, stamp, queue, state)
    state[4] += r
    root = _uf_find(uf, el)
    gain = 0
    if not uf_flag[root]:
        uf_flag[root] = 1
        gain = cnt[root]
    last = -1
    for i in range(r):
        v = queue[i]
        for s in range(2 * v, 2 * v + 2):
            e2 = slot_elem[s]
            if e2 >= 0 and e2 != last:
                # runs of one element (a block's star) need one union
                gain += _union_count(uf, uf_flag, cnt, el, e2)
                last = e2
    if r >= TRI_MIN:
        # as _game_kernels._triangularize (no pinned sites here), but the
        # block's virtual edges take the element of the redundant bond (it is
        # in the class already and covers no edge of its own)
        state[1] += 1
        _write_star(a, b, fa, fb, el, el, el, queue, r, slot_site, slot_elem, 2, is_pinned)
    return False, gain


@jit(inline="always")
def _larger(K, H, cl_sites):
    """Is cluster K before cluster H in the order (more sites, then smaller
    root)?  The largest absorbed cluster is the first in this order."""
    return cl_sites[K] > cl_sites[H] or (cl_sites[K] == cl_sites[H] and K < H)


@jit
def bond_adjacency_kernel(n, ends):
    """The bonds at each site, CSR: ``nbr_bond[indptr[v]:indptr[v + 1]]``
    (int32, the caller keeps 2 m below 2**31; counting sort).  The
    neighbour across bond e from u is ``ends[e, 0] + ends[e, 1] - u``."""
    m = ends.shape[0]
    indptr = np.zeros(n + 1, dtype=np.int32)
    for i in range(m):
        indptr[ends[i, 0] + 1] += 1
        indptr[ends[i, 1] + 1] += 1
    for v in range(n):
        indptr[v + 1] += indptr[v]
    fill = indptr[:-1].copy()
    nbr_bond = np.empty(2 * m, dtype=np.int32)
    for i in range(m):
        for t in range(2):
            v = ends[i, t]
            nbr_bond[fill[v]] = i
            fill[v] += 1
    return indptr, nbr_bond


@jit
def local_ids_kernel(n, ends):
    """Bond ids that follow the site labels: a stable counting sort of the
    bonds by their larger end.  Returns ``(jid, loc_ends)``: ``jid[i]`` is the
    id of the i-th bond of ``ends``, ``loc_ends[jid[i]] == ends[i]`` (int32)."""
    m = ends.shape[0]
    count = np.zeros(n + 1, dtype=np.int32)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        count[(a if a > b else b) + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    jid = np.empty(m, dtype=np.int32)
    loc_ends = np.empty((m, 2), dtype=np.int32)
    for i in range(m):
        a = ends[i, 0]
        b = ends[i, 1]
        key = a if a > b else b
        pos = count[key]
        count[key] += 1
        jid[i] = pos
        loc_ends[pos, 0] = a
        loc_ends[pos, 1] = b
    return jid, loc_ends


@jit
def sweep_kernel(n, ends, jid, loc_ends, at, site_bits, indptr, nbr_bond, state, out, stamp_reset):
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
    clusters met at that site, which the scan records (``best``).

    Bond ``i`` of ``ends`` has id ``jid[i]`` (:func:`local_ids_kernel`);
    ``loc_ends``, ``indptr`` and ``nbr_bond`` use those ids.  The search
    stamps are cleared before a bond once their counter reaches
    ``stamp_reset``.

    Returns status: 0 success, 1 a failed gather, 2 a redundant bond whose
    ends share no cluster (both internal errors).
    """
    m = ends.shape[0]
    nchk = at.shape[0]
    # Arrays read together for one site, bond or element share a row, so a
    # bond at a random place costs a few cache misses, not one per array.
    slots = np.full((2 * n, 2), -1, dtype=np.int32)
    slot_site = slots[:, 0]
    slot_elem = slots[:, 1]
    srch = np.zeros((max(n, 1), 3), dtype=np.int32)  # stamps: see STAMP_RESET
    stamp = srch[:, 0]
    par = srch[:, 1]
    pslot = srch[:, 2]
    queue = np.zeros(max(n, 1), dtype=np.int32)
    is_pinned = np.zeros(n, dtype=np.bool_)
    elem = np.zeros((max(m, 1), 3), dtype=np.int32)
    uf = elem[:, 0]
    uf_flag = elem[:, 1]
    cnt = elem[:, 2]
    for x in range(uf.shape[0]):
        uf[x] = x
    clr = np.full((m, 8), -1, dtype=np.int32)
    cl_par = clr[:, 0]  # -1: bond not added yet
    cl_head = clr[:, 1]
    cl_tail = clr[:, 2]
    nxt = clr[:, 3]
    cl_sites = clr[:, 4]
    cl_bonds = clr[:, 5]
    cl_bits = clr[:, 6]
    decided = clr[:, 7]  # 2 burn (+1 if rigid): decided in burn `burn` (roots)
    for x in range(m):
        cl_sites[x] = 0
        cl_bonds[x] = 0
        cl_bits[x] = 0
        decided[x] = 0
    ms = np.zeros((n, 2), dtype=np.int32)
    mark = ms[:, 0]
    seen = ms[:, 1]  # burn id that listed the site
    for x in range(n):
        mark[x] = -1
    absorbed = np.empty(m, dtype=np.int32)
    slist = np.empty(n, dtype=np.int32)
    buf = np.empty(max(n, 1), dtype=np.int32)
    best = np.empty(max(n, 1), dtype=np.int32)  # per slist entry: largest rigid cluster there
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
        if state[0] >= stamp_reset:
            stamp[:] = 0
            state[0] = 0
        a = ends[i, 0]
        b = ends[i, 1]
        j0 = jid[i]
        el = j0
        uf[el] = el
        uf_flag[el] = 0
        cnt[el] = 1
        ok, gain = _play(
            a,
            b,
            el,
            slot_site,
            slot_elem,
            is_pinned,
            uf,
            uf_flag,
            cnt,
            stamp,
            par,
            pslot,
            queue,
            state,
        )
        n_over += gain
        if not ok:
            # the one old cluster holding both a and b takes the bond
            root = -1
            nb_b = 0
            for q in range(indptr[b], indptr[b + 1]):
                e = nbr_bond[q]
                if cl_par[e] >= 0:
                    buf[nb_b] = _cl_find(cl_par, e)
                    nb_b += 1
            for q in range(indptr[a], indptr[a + 1]):
                e = nbr_bond[q]
                if cl_par[e] >= 0:
                    r = _cl_find(cl_par, e)
                    for j in range(nb_b):
                        if buf[j] == r:
                            root = r
                            break
                    if root >= 0:
                        break
            if root < 0:
                return 2
            cl_par[j0] = root
            nxt[cl_tail[root]] = j0
            cl_tail[root] = j0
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
                    bu = -1  # the first of the largest rigid clusters at u
                    for q in range(indptr[u], indptr[u + 1]):
                        e = nbr_bond[q]
                        if cl_par[e] < 0:
                            continue
                        K = _cl_find(cl_par, e)
                        d = decided[K]
                        if d == 2 * burn:  # decided floppy
                            continue
                        if d != 2 * burn + 1:
                            x = loc_ends[e, 0] + loc_ends[e, 1] - u
                            if mark[x] != rig and mark[x] != flop:
                                _test_site(
                                    x,
                                    a,
                                    b,
                                    rig,
                                    flop,
                                    slot_site,
                                    slot_elem,
                                    2,
                                    mark,
                                    stamp,
                                    par,
                                    pslot,
                                    queue,
                                    state,
                                    buf,
                                    0,
                                    True,
                                )
                            if mark[x] != rig:
                                decided[K] = 2 * burn
                                continue
                            decided[K] = 2 * burn + 1
                            if held < 0:
                                held = K
                            elif _larger(K, held, cl_sites):
                                absorbed[nabs] = held
                                nabs += 1
                                held = K
                            else:
                                absorbed[nabs] = K
                                nabs += 1
                        if bu < 0 or _larger(K, bu, cl_sites):
                            bu = K
                    best[h] = bu
                    h += 1
                if k_scan == nabs:
                    break
                K = absorbed[k_scan]
                k_scan += 1
                e = cl_head[K]
                while e >= 0:
                    for t in range(2):
                        u = loc_ends[e, t]
                        if seen[u] != burn:
                            seen[u] = burn
                            mark[u] = rig
                            slist[ns] = u
                            ns += 1
                    e = nxt[e]
            if held < 0:
                cl_par[j0] = j0
                cl_head[j0] = j0
                cl_tail[j0] = j0
                cl_sites[j0] = 2
                cl_bonds[j0] = 1
                cl_bits[j0] = site_bits[a] | site_bits[b]
                root = j0
                n_clusters += 1
            else:
                root = held
                extra = 0
                bits = cl_bits[held]
                for j in range(ns):
                    bits |= site_bits[slist[j]]
                    if best[j] != held:  # held is first of all, so first where it is
                        extra += 1
                nb = cl_bonds[held] + 1
                for j in range(nabs):
                    K = absorbed[j]
                    nb += cl_bonds[K]
                    cl_par[K] = held
                    nxt[cl_tail[held]] = cl_head[K]
                    cl_tail[held] = cl_tail[K]
                cl_par[j0] = held
                nxt[cl_tail[held]] = j0
                cl_tail[held] = j0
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
