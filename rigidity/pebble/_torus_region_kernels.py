"""Compiled helpers of the fixed-torus pebble game for *regions* (the
pebble-graph closure of a bond's ends): winding potentials and balance,
circuit bookkeeping (union-find over elements), a short unbalanced cycle,
and triangularization by balanced or unbalanced stars.  See
:mod:`rigidity.pebble._torus_kernels` for the state layout.
"""

from __future__ import annotations

from rigidity.jit import jit

from ._game_kernels import _uf_find, _uf_union

GROUND = -2
K2 = 2


# ------------------------------------------------------- winding potentials
@jit(inline="always")
def _wfind(v, wpar, woff, wst, cur):
    """Weighted union-find: (root, pot(v) - pot(root)); lazily reset by stamp."""
    if wst[v] != cur:
        wst[v] = cur
        wpar[v] = v
        woff[v, 0] = 0
        woff[v, 1] = 0
        return v, 0, 0
    r = v
    ox = 0
    oy = 0
    while wpar[r] != r:
        ox += woff[r, 0]
        oy += woff[r, 1]
        r = wpar[r]
    x = v
    cx = ox
    cy = oy
    while wpar[x] != x:
        nx = wpar[x]
        dx = woff[x, 0]
        dy = woff[x, 1]
        wpar[x] = r
        woff[x, 0] = cx
        woff[x, 1] = cy
        cx -= dx
        cy -= dy
        x = nx
    return r, ox, oy


@jit(inline="always")
def _region_balance(r, queue, slot_site, slot_g, wpar, woff, wst, state):
    """Windings of the edges with tail in ``queue[:r]``: True if balanced.
    Leaves the potentials in the weighted union-find (stamp ``state[0]``) if
    balanced; stops at the first inconsistent edge otherwise."""
    state[0] += 1
    cur = state[0]
    for i in range(r):
        v = queue[i]
        # a union hangs w's root under v's: v's root and offset stay valid
        rv, ovx, ovy = _wfind(v, wpar, woff, wst, cur)
        for s in range(v * K2, v * K2 + K2):
            w = slot_site[s]
            if w < 0:
                continue
            rw, owx, owy = _wfind(w, wpar, woff, wst, cur)
            if rv == rw:
                if owx - ovx != slot_g[s, 0] or owy - ovy != slot_g[s, 1]:
                    return False, cur  # unbalanced: the potentials are not needed
            else:
                wpar[rw] = rv
                woff[rw, 0] = slot_g[s, 0] + ovx - owx
                woff[rw, 1] = slot_g[s, 1] + ovy - owy
    return True, cur


@jit(inline="always")
def _tree_balance(r, queue, par, pslot, slot_site, slot_g, wpar, woff, wst, state):
    """As :func:`_region_balance` for a region ``queue[:r]`` that a failed
    search from ``queue[0]`` left: every other site was reached through the
    edge ``pslot[w]`` of ``par[w]``, listed before it, so the potentials are
    the tree's (written as a flat union-find rooted at ``queue[0]``) and the
    region is balanced iff every edge agrees with them."""
    state[0] += 1
    cur = state[0]
    root = queue[0]
    wst[root] = cur
    wpar[root] = root
    woff[root, 0] = 0
    woff[root, 1] = 0
    for i in range(1, r):
        w = queue[i]
        u = par[w]
        s = pslot[w]
        wst[w] = cur
        wpar[w] = root
        woff[w, 0] = woff[u, 0] + slot_g[s, 0]
        woff[w, 1] = woff[u, 1] + slot_g[s, 1]
    for i in range(r):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            w = slot_site[s]
            if w < 0:
                continue
            if (woff[w, 0] - woff[v, 0] != slot_g[s, 0]
                    or woff[w, 1] - woff[v, 1] != slot_g[s, 1]):
                return False, cur
    return True, cur


@jit(inline="always")
def _pot(v, wpar, woff, wst, cur):
    _, ox, oy = _wfind(v, wpar, woff, wst, cur)
    return ox, oy


# ---------------------------------------------------------------- circuits
@jit
def _union_region(el, r, queue, slot_elem, uf, uf_flag):
    uf_flag[_uf_find(uf, el)] = 1
    last = -1
    for i in range(r):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            e2 = slot_elem[s]
            if e2 >= 0 and e2 != last:
                # runs of one element (a block's star) need one union
                _uf_union(uf, uf_flag, el, e2)
                last = e2


@jit
def _one_class(el, r, queue, slot_elem, uf):
    """Do all elements with tail in ``queue[:r]`` share ``el``'s region?"""
    root = _uf_find(uf, el)
    for i in range(r):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            e2 = slot_elem[s]
            if e2 >= 0 and _uf_find(uf, e2) != root:
                return False
    return True


@jit
def _joins_one_region(a, b, r, queue, slot_site, slot_elem, uf, uf_flag):
    """True when a (2, 2)-circuit's outcome is known without circuit tests:
    the bond (a, b) (a != b) has an end x with exactly 2 pebble-graph edges
    in the region ``queue[:r]``, not both to the same site as the bond's
    other end, and every other element of the region is a user bond or
    block of one overconstrained region (no ``GROUND`` edge).

    Why: every site of a circuit has at least 3 of its edges, so the bond's
    circuit holds x's 2 edges and, the 3 not being parallel, an edge off x;
    that edge is in the one region, so the bond, x's edges and the region's
    other elements all end in one region, whichever circuit it is."""
    if a == b:
        return False
    for side in range(2):
        x = a if side == 0 else b
        y = b if side == 0 else a
        deg = 0
        other = True  # x's edges all go to y
        for i in range(r):
            v = queue[i]
            for s in range(v * K2, v * K2 + K2):
                w = slot_site[s]
                if w < 0:
                    continue
                if v == x or w == x:
                    deg += 1
                    if (w if v == x else v) != y:
                        other = False
        if deg != 2 or other:
            continue
        root = -1
        ok = True
        for i in range(r):
            v = queue[i]
            for s in range(v * K2, v * K2 + K2):
                w = slot_site[s]
                if w < 0 or v == x or w == x:
                    continue
                e2 = slot_elem[s]
                if e2 < 0:
                    return False  # a GROUND edge: leave it to the tests
                r2 = _uf_find(uf, e2)
                if root < 0:
                    root = r2
                elif r2 != root:
                    ok = False
                    break
            if not ok:
                break
        if ok and root >= 0 and uf_flag[root]:
            return True
    return False


@jit
def _region_element(r, queue, slot_elem, uf, uf_flag):
    """An element of the region ``queue[:r]`` if all its elements share one
    overconstrained region (and there is one), else -1."""
    e0 = -1
    root = -1
    for i in range(r):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            e2 = slot_elem[s]
            if e2 < 0:
                continue
            r2 = _uf_find(uf, e2)
            if root < 0:
                root = r2
                e0 = e2
            elif r2 != root:
                return -1
    if root < 0 or not uf_flag[root]:
        return -1
    return e0


@jit
def _star(r, c1, c2, pa, pb, balanced, wcur, blk, queue, slot_site, slot_elem, slot_g,
          is_ground, wpar, woff, wst):
    """Rewrite the out-edges of ``queue[:r]`` as a star on c1 (pa free
    pebbles), c2 (pb).  Balanced: gains from the region's potentials.
    Unbalanced (pa + pb = 2): two c2 -> c1 edges with gains 0 and (1, 0)."""
    if balanced:
        p1x, p1y = _pot(c1, wpar, woff, wst, wcur)
        p2x, p2y = _pot(c2, wpar, woff, wst, wcur)
    else:
        p1x = 0
        p1y = 0
        p2x = 0
        p2y = 0
    ground_c = is_ground[c1] and is_ground[c2]
    center_el = GROUND if ground_c else blk
    marker = 0  # unbalanced: the second centre edge gets one extra x winding
    for j in range(K2):
        s = c1 * K2 + j
        if j < pa:
            slot_site[s] = -1
            slot_elem[s] = -1
            slot_g[s, 0] = 0
            slot_g[s, 1] = 0
        else:
            slot_site[s] = c2
            slot_elem[s] = center_el
            slot_g[s, 0] = p2x - p1x + marker
            slot_g[s, 1] = p2y - p1y
            if not balanced:
                marker += 1
    for j in range(K2):
        s = c2 * K2 + j
        if j < pb:
            slot_site[s] = -1
            slot_elem[s] = -1
            slot_g[s, 0] = 0
            slot_g[s, 1] = 0
        else:
            slot_site[s] = c1
            slot_elem[s] = center_el
            slot_g[s, 0] = p1x - p2x + marker
            slot_g[s, 1] = p1y - p2y
            if not balanced:
                marker += 1
    for i in range(r):
        v = queue[i]
        if v == c1 or v == c2:
            continue
        el = GROUND if (ground_c and is_ground[v]) else blk
        if balanced:
            pvx, pvy = _pot(v, wpar, woff, wst, wcur)
        else:
            pvx = 0
            pvy = 0
        for j in range(K2):
            s = v * K2 + j
            c = c1 if j == 0 else c2
            slot_site[s] = c
            slot_elem[s] = el
            if c == c1:
                slot_g[s, 0] = p1x - pvx
                slot_g[s, 1] = p1y - pvy
            else:
                slot_g[s, 0] = p2x - pvx
                slot_g[s, 1] = p2y - pvy


@jit
def _new_block(el, uf, uf_flag, state):
    blk = 2 * state[1] + 1
    state[1] += 1
    uf[blk] = blk
    uf_flag[blk] = 0
    _uf_union(uf, uf_flag, el, blk)
    return blk


@jit
def _triangularize(r, a, b, fa, fb, balanced, wcur, el, queue, slot_site, slot_elem, slot_g,
                   is_ground, uf, uf_flag, wpar, woff, wst, state):
    """Replace the region ``queue[:r]`` (all of whose edges are in the
    circuit of ``el``) by a star; centred on two ground sites if it holds any.
    A balanced region holding a ground site (only while a ground edge is
    lifted by a circuit test) is left as it is."""
    c1 = -1
    c2 = -1
    for i in range(r):
        v = queue[i]
        if is_ground[v]:
            if c1 < 0:
                c1 = v
            else:
                c2 = v
                break
    if balanced and c1 >= 0:
        return
    blk = _new_block(el, uf, uf_flag, state)
    if c2 >= 0:
        # a region with a ground site holds the (unbalanced) ground star
        _star(r, c1, c2, 2, 0, False, wcur, blk, queue, slot_site, slot_elem, slot_g,
              is_ground, wpar, woff, wst)
    else:
        _star(r, a, b, fa, fb, balanced, wcur, blk, queue, slot_site, slot_elem, slot_g,
              is_ground, wpar, woff, wst)



@jit
def _unbalanced_cycle(r, a, queue, slot_site, slot_g, loc, ptr, adj, bfs, bpar, depth,
                      pot, cyc):
    """Edges (as slots) of a short cycle of nonzero winding among the edges
    with tail in the region ``queue[:r]``, written to ``cyc``; returns its
    length (0 if the region is balanced).  Breadth-first tree from ``a``,
    then the inconsistent non-tree edge closing the shortest tree cycle.  A
    cycle of two parallel edges (as in every unbalanced star) is taken at
    once."""
    for i in range(r):
        v = queue[i]
        s0 = v * K2
        for s in range(s0, s0 + K2):
            w = slot_site[s]
            if w < 0:
                continue
            if s == s0 and slot_site[s0 + 1] == w and (
                    slot_g[s0, 0] != slot_g[s0 + 1, 0] or slot_g[s0, 1] != slot_g[s0 + 1, 1]):
                cyc[0] = s0
                cyc[1] = s0 + 1
                return 2
            for t in range(w * K2, w * K2 + K2):
                if slot_site[t] == v and (slot_g[s, 0] + slot_g[t, 0] != 0
                                          or slot_g[s, 1] + slot_g[t, 1] != 0):
                    cyc[0] = s
                    cyc[1] = t
                    return 2
    for i in range(r):
        loc[queue[i]] = i
        ptr[i] = 0
    ptr[r] = 0
    for i in range(r):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            w = slot_site[s]
            if w >= 0:
                ptr[i + 1] += 1
                ptr[loc[w] + 1] += 1
    for i in range(r):
        ptr[i + 1] += ptr[i]
    for i in range(r):
        depth[i] = ptr[i]  # fill cursor
    for i in range(r):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            w = slot_site[s]
            if w >= 0:
                adj[depth[i]] = s
                depth[i] += 1
                j = loc[w]
                adj[depth[j]] = s
                depth[j] += 1
    for i in range(r):
        depth[i] = -1
    ra = loc[a]
    depth[ra] = 0
    bpar[ra] = -1
    pot[ra, 0] = 0
    pot[ra, 1] = 0
    bfs[0] = ra
    head = 0
    tail = 1
    while head < tail:
        i = bfs[head]
        head += 1
        for q in range(ptr[i], ptr[i + 1]):
            s = adj[q]
            t = loc[s // K2]
            h = loc[slot_site[s]]
            if t == i:
                j = h
                sg = 1
            else:
                j = t
                sg = -1
            if depth[j] >= 0:
                continue
            depth[j] = depth[i] + 1
            bpar[j] = s
            pot[j, 0] = pot[i, 0] + sg * slot_g[s, 0]
            pot[j, 1] = pot[i, 1] + sg * slot_g[s, 1]
            bfs[tail] = j
            tail += 1
    best = -1
    blen = 1 << 62
    for i in range(r):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            w = slot_site[s]
            if w < 0:
                continue
            j = loc[w]
            if depth[i] < 0 or depth[j] < 0:
                continue
            if pot[j, 0] - pot[i, 0] != slot_g[s, 0] or pot[j, 1] - pot[i, 1] != slot_g[s, 1]:
                if depth[i] + depth[j] < blen:
                    blen = depth[i] + depth[j]
                    best = s
    if best < 0:
        return 0
    n = 0
    cyc[n] = best
    n += 1
    i = loc[best // K2]
    j = loc[slot_site[best]]
    while i != j:
        if depth[i] >= depth[j]:
            s = bpar[i]
            cyc[n] = s
            n += 1
            t = loc[s // K2]
            i = loc[slot_site[s]] if t == i else t
        else:
            s = bpar[j]
            cyc[n] = s
            n += 1
            t = loc[s // K2]
            j = loc[slot_site[s]] if t == j else t
    return n
