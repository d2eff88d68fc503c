"""Compiled kernels of the fixed-torus pebble game.  Arrays in, arrays out.

The game is the (2, 2) pebble game (Lee & Streinu 2008) on a *gain graph*:
every pebble-graph edge carries the winding (gain) ``g`` in Z^2 of the bond
it covers, oriented with the edge: an edge ``v -> w`` with gain ``g`` joins
``v`` to the copy of ``w`` translated by ``g`` periods.  Independence on the
fixed torus (Ross 2015) is (2, 2)-sparsity plus (2, 3)-sparsity of every
*balanced* subset (one whose cycles all have zero net winding).

State (owned by :func:`rigidity.pebble.torus.decompose_torus`), as in
:mod:`rigidity.pebble._game_kernels` with k = 2, plus ``slot_g[v*2 + s]`` (the
gain of the covered edge, 2 ints).  Elements: ``2*b`` user bond ``b``,
``2*j + 1`` block ``j`` (virtual edges that replaced a region), ``GROUND``
(virtual edges joining pinned sites).  ``state``: ``[search stamp, blocks,
free pebbles, sites searched, sites in regions, circuit tests, status]``.

A bond (a, b) with gain g is decided as follows (F: the independent set so
far, a Ross-independent gain graph; R: the closure of {a, b} in the pebble
graph after gathering):

* 4 pebbles gathered on {a, b}: independent (every set through a, b has
  room for a (2, 3) edge).
* exactly 3: R is the smallest set through a, b with 2|R| - 3 edges; the
  bond is redundant iff the edges of R are balanced and g is their winding
  from a to b.  Its circuit is then R's edges plus the bond.
* at most 2: redundant ((2, 2)-circuit).  Its circuit is either R's edges
  plus the bond (unbalanced type) or a balanced set of 2|A| - 3 edges inside
  R.  A balanced set misses an edge of every unbalanced cycle of R, and the
  bond is redundant on F - f exactly when f is outside the circuit, so the
  bond is tested on F - f for each edge f of one short unbalanced cycle:
  the first test that finds it redundant (3-pebble case) gives the balanced
  circuit; none does iff the circuit is unbalanced.  A test moves pebbles
  only inside R (closed in F, so in F - f): one that finds nothing is undone
  by restoring R's slots from a copy.  The tests are skipped
  when the outcome is forced: an end of the bond with exactly 2 edges in R
  and all of R's other elements in one overconstrained region (see
  :func:`~rigidity.pebble._torus_region_kernels._joins_one_region`), e.g. a
  new site's third bond on a wrapping rigid body.

Regions whose edges all lie in the circuit found, or all in one
overconstrained region, are *triangularized* (replaced by a star with the
same span: balanced with the region's windings as gains, or unbalanced
through two parallel centre edges of different gains), which keeps searches
short and changes no answer: the virtual edges lie in the span of one
connected part of the matroid, so the union-find of circuits still gives the
overconstrained regions exactly.  Regions mixing overconstrained and isostatic
bonds are left as they are (a star there would merge regions).  Kernels hold no
``raise``: inconsistencies set ``state[6]``.
"""

from __future__ import annotations

from rigidity.jit import jit

from ._game_kernels import _closure, _first_free, _n_free, _uf_find
from ._torus_region_kernels import (
    GROUND,
    K2,
    _joins_one_region,
    _one_class,
    _pot,
    _region_balance,
    _region_element,
    _tree_balance,
    _triangularize,
    _unbalanced_cycle,
    _union_region,
)


@jit(inline="always")
def _reverse_path(root, w, fs, slot_site, slot_elem, slot_g, par, pslot):
    """Move the free pebble in slot ``fs`` of ``w`` to ``root`` along the
    search tree, reversing each edge (and negating its gain)."""
    x = w
    xs = fs
    while x != root:
        p = par[x]
        ps = pslot[x]
        slot_site[xs] = p
        slot_elem[xs] = slot_elem[ps]
        slot_g[xs, 0] = -slot_g[ps, 0]
        slot_g[xs, 1] = -slot_g[ps, 1]
        x = p
        xs = ps
    slot_site[xs] = -1
    slot_elem[xs] = -1
    slot_g[xs, 0] = 0
    slot_g[xs, 1] = 0


@jit(inline="always")
def _find_pebble(root, a, b, slot_site, slot_elem, slot_g, stamp, par, pslot, queue, state):
    """Breadth-first search from ``root`` for a free pebble off {a, b};
    bring it to ``root``.  Returns 0 on success, else the number of sites
    seen (all stamped ``state[0]``, listed in ``queue``)."""
    state[0] += 1
    cur = state[0]
    stamp[root] = cur
    queue[0] = root
    head = 0
    tail = 1
    while head < tail:
        u = queue[head]
        head += 1
        for s in range(u * K2, u * K2 + K2):
            w = slot_site[s]
            if w < 0 or stamp[w] == cur:
                continue
            stamp[w] = cur
            par[w] = u
            pslot[w] = s
            if w != a and w != b:
                fs = _first_free(slot_site, K2, w)
                if fs >= 0:
                    _reverse_path(root, w, fs, slot_site, slot_elem, slot_g, par, pslot)
                    state[3] += head
                    return 0
            queue[tail] = w
            tail += 1
    state[3] += head
    return tail


@jit(inline="always")
def _gather_region(a, b, need, slot_site, slot_elem, slot_g, stamp, par, pslot, queue, state):
    """Gather free pebbles on a (up to 2) then b until ``need`` are on the pair.

    Returns ``(fa, fb, r)``: when the last search failed and saw both a and
    b, ``queue[:r]`` are the sites it saw, which is the closure of {a, b}
    (the sites a and b reach in the pebble graph; as a set, in another
    order than :func:`_closure`); otherwise ``r = -1``."""
    fa = _n_free(slot_site, K2, a)
    fb = _n_free(slot_site, K2, b)
    r = -1
    while fa < K2 and fa + fb < need:
        t = _find_pebble(a, a, b, slot_site, slot_elem, slot_g, stamp, par, pslot, queue, state)
        if t == 0:
            fa += 1
        else:
            r = t
            break
    while fb < K2 and fa + fb < need:
        t = _find_pebble(b, a, b, slot_site, slot_elem, slot_g, stamp, par, pslot, queue, state)
        if t == 0:
            fb += 1
            r = -1
        else:
            r = t
            break
    if r > 0 and (stamp[a] != state[0] or stamp[b] != state[0]):
        r = -1
    return fa, fb, r


@jit(inline="always")
def _gather(a, b, need, slot_site, slot_elem, slot_g, stamp, par, pslot, queue, state):
    """Gather free pebbles on a (up to 2) then b until ``need`` are on the pair."""
    fa, fb, _ = _gather_region(a, b, need, slot_site, slot_elem, slot_g, stamp, par, pslot,
                               queue, state)
    return fa, fb


@jit(inline="always")
def _region(a, b, r, slot_site, stamp, queue, state):
    """The closure of {a, b} in ``queue[:r]``: the one a failed gather left
    (``r > 0``, a search tree in ``par``, ``pslot``) or a fresh one.  Counts
    its sites in ``state[4]``.  Returns ``(r, tree)``."""
    tree = r > 0
    if r < 0:
        r = _closure(a, b, slot_site, K2, stamp, queue, state)
    state[4] += r
    return r, tree


@jit(inline="always")
def _cover(a, b, gx, gy, el, fa, slot_site, slot_elem, slot_g, state):
    """Cover edge a -> b (gain g) with a free pebble of a (fa > 0) or b."""
    if fa > 0:
        v = a
        w = b
    else:
        v = b
        w = a
        gx = -gx
        gy = -gy
    s = _first_free(slot_site, K2, v)
    slot_site[s] = w
    slot_elem[s] = el
    slot_g[s, 0] = gx
    slot_g[s, 1] = gy
    state[2] -= 1


# ------------------------------------------------------------- the bond test
@jit(inline="always")
def _three_case(a, b, gx, gy, r, tree, queue, par, pslot, slot_site, slot_g, wpar, woff, wst,
                state):
    """With exactly 3 pebbles on {a, b} and region ``queue[:r]`` (a search
    tree if ``tree``): is the bond redundant (balanced region, consistent
    gain)?  Returns (redundant, balanced, wcur)."""
    if tree:
        bal, wcur = _tree_balance(r, queue, par, pslot, slot_site, slot_g, wpar, woff, wst,
                                  state)
    else:
        bal, wcur = _region_balance(r, queue, slot_site, slot_g, wpar, woff, wst, state)
    if not bal:
        return False, bal, wcur
    pax, pay = _pot(a, wpar, woff, wst, wcur)
    pbx, pby = _pot(b, wpar, woff, wst, wcur)
    return (pbx - pax == gx and pby - pay == gy), bal, wcur


@jit(inline="always")
def _find_slot(u, w, gx, gy, el, slot_site, slot_elem, slot_g):
    """Current slot of the edge u -> w (gain g, element el), either way round."""
    for s in range(u * K2, u * K2 + K2):
        if (slot_site[s] == w and slot_elem[s] == el and slot_g[s, 0] == gx
                and slot_g[s, 1] == gy):
            return s
    for s in range(w * K2, w * K2 + K2):
        if (slot_site[s] == u and slot_elem[s] == el and slot_g[s, 0] == -gx
                and slot_g[s, 1] == -gy):
            return s
    return -1

@jit(inline="always")
def _add_one(a, b, gx, gy, el, slot_site, slot_elem, slot_g, is_ground, uf, uf_flag, tri_min,
             stamp, par, pslot, queue, wpar, woff, wst, loc, ptr, adj, bfs, bpar, depth, pot,
             cyc, cyc_e, r2buf, state):
    """Decide bond ``el`` = (a, b) with gain g; cover it if independent,
    else record its circuit.  Returns True if independent."""
    fa, fb, r = _gather_region(a, b, 4, slot_site, slot_elem, slot_g, stamp, par, pslot,
                               queue, state)
    if fa + fb >= 4:
        _cover(a, b, gx, gy, el, fa, slot_site, slot_elem, slot_g, state)
        return True
    r, tree = _region(a, b, r, slot_site, stamp, queue, state)
    if fa + fb == 3:
        red, bal, wcur = _three_case(a, b, gx, gy, r, tree, queue, par, pslot, slot_site,
                                     slot_g, wpar, woff, wst, state)
        if not red:
            if bal and tri_min > 0 and r >= tri_min:
                # a balanced region inside one overconstrained region: a star
                # keeps later searches short (the bond is then covered on it)
                e0 = _region_element(r, queue, slot_elem, uf, uf_flag)
                if e0 >= 0:
                    _triangularize(r, a, b, fa, fb, True, wcur, e0, queue, slot_site,
                                   slot_elem, slot_g, is_ground, uf, uf_flag, wpar, woff, wst,
                                   state)
            _cover(a, b, gx, gy, el, fa, slot_site, slot_elem, slot_g, state)
            return True
        _union_region(el, r, queue, slot_elem, uf, uf_flag)
        if tri_min > 0 and r >= tri_min:
            _triangularize(r, a, b, fa, fb, True, wcur, el, queue, slot_site, slot_elem, slot_g,
                           is_ground, uf, uf_flag, wpar, woff, wst, state)
        return False
    # (2, 2)-circuit: find out whether a balanced circuit lies inside
    if fa + fb == 2 and _joins_one_region(a, b, r, queue, slot_site, slot_elem, uf, uf_flag):
        # e.g. a new site's third bond on a wrapping rigid body: whichever
        # its circuit, the bond and the whole region end in one region
        _union_region(el, r, queue, slot_elem, uf, uf_flag)
        if tri_min > 0 and r >= tri_min:
            _triangularize(r, a, b, fa, fb, False, 0, el, queue, slot_site, slot_elem, slot_g,
                           is_ground, uf, uf_flag, wpar, woff, wst, state)
        return False
    nc = _unbalanced_cycle(r, a, queue, slot_site, slot_g, loc, ptr, adj, bfs, bpar, depth,
                           pot, cyc)
    if nc == 0:
        state[6] = 1  # a (2, 2)-tight region of F must be unbalanced
        return False
    r2 = r
    for i in range(r):
        r2buf[i] = queue[i]
    # every test moves pebbles only inside the region (closed in F, so in
    # F - f): a failed test restores its slots from this copy (rows
    # nc .. nc + 2 r2 of cyc_e)
    for i in range(r2):
        for j in range(K2):
            s = r2buf[i] * K2 + j
            q = nc + i * K2 + j
            cyc_e[q, 0] = slot_site[s]
            cyc_e[q, 1] = slot_elem[s]
            cyc_e[q, 2] = slot_g[s, 0]
            cyc_e[q, 3] = slot_g[s, 1]
    for i in range(nc):
        s = cyc[i]
        cyc_e[i, 0] = s // K2
        cyc_e[i, 1] = slot_site[s]
        cyc_e[i, 2] = slot_g[s, 0]
        cyc_e[i, 3] = slot_g[s, 1]
        cyc_e[i, 4] = slot_elem[s]
    for i in range(nc):
        u = cyc_e[i, 0]
        w = cyc_e[i, 1]
        hx = cyc_e[i, 2]
        hy = cyc_e[i, 3]
        fel = cyc_e[i, 4]
        s = _find_slot(u, w, hx, hy, fel, slot_site, slot_elem, slot_g)
        if s < 0:
            state[6] = 2
            return False
        slot_site[s] = -1
        slot_elem[s] = -1
        slot_g[s, 0] = 0
        slot_g[s, 1] = 0
        state[2] += 1
        state[5] += 1
        fa, fb, r = _gather_region(a, b, 4, slot_site, slot_elem, slot_g, stamp, par, pslot,
                                   queue, state)
        found = False
        if fa + fb == 3:
            r, tree = _region(a, b, r, slot_site, stamp, queue, state)
            red, bal, wcur = _three_case(a, b, gx, gy, r, tree, queue, par, pslot, slot_site,
                                         slot_g, wpar, woff, wst, state)
            if red:
                found = True
                _union_region(el, r, queue, slot_elem, uf, uf_flag)
                if (tri_min > 0 and r2 >= tri_min
                        and (fel < 0 or _uf_find(uf, fel) == _uf_find(uf, el))
                        and _one_class(el, r2, r2buf, slot_elem, uf)):
                    # the whole (2, 2)-tight region (f included) now lies in
                    # one overconstrained region, e.g. a new patch of a
                    # wrapping rigid body: replace it by an unbalanced star,
                    # whose 2 free pebbles stand for the 3 of F - f and f's
                    _triangularize(r2, a, b, 2, 0, False, 0, el, r2buf, slot_site, slot_elem,
                                   slot_g, is_ground, uf, uf_flag, wpar, woff, wst, state)
                    state[2] -= 1
                    return False
                if tri_min > 0 and r >= tri_min:
                    _triangularize(r, a, b, fa, fb, True, wcur, el, queue, slot_site,
                                   slot_elem, slot_g, is_ground, uf, uf_flag, wpar, woff, wst,
                                   state)
        elif fa + fb < 3:
            state[6] = 3
            return False
        if not found:
            # back to F, pebbles as before the test
            for i2 in range(r2):
                for j in range(K2):
                    s = r2buf[i2] * K2 + j
                    q = nc + i2 * K2 + j
                    slot_site[s] = cyc_e[q, 0]
                    slot_elem[s] = cyc_e[q, 1]
                    slot_g[s, 0] = cyc_e[q, 2]
                    slot_g[s, 1] = cyc_e[q, 3]
            state[2] -= 1
            continue
        # put f back (F is independent, so it can be covered again)
        fu, fw = _gather(u, w, 3, slot_site, slot_elem, slot_g, stamp, par, pslot, queue, state)
        if fu + fw < 3:
            state[6] = 4
            return False
        _cover(u, w, hx, hy, fel, fu, slot_site, slot_elem, slot_g, state)
        return False
    # no balanced circuit: the circuit is the whole (2, 2)-tight region
    fa, fb, r = _gather_region(a, b, 4, slot_site, slot_elem, slot_g, stamp, par, pslot,
                               queue, state)
    r, _ = _region(a, b, r, slot_site, stamp, queue, state)
    _union_region(el, r, queue, slot_elem, uf, uf_flag)
    if tri_min > 0 and r >= tri_min:
        _triangularize(r, a, b, fa, fb, False, 0, el, queue, slot_site, slot_elem, slot_g,
                       is_ground, uf, uf_flag, wpar, woff, wst, state)
    return False


@jit
def torus_game_kernel(ends, gains, slot_site, slot_elem, slot_g, is_ground, uf, uf_flag,
                      tri_min, stamp, par, pslot, queue, wpar, woff, wst, loc, ptr, adj, bfs,
                      bpar, depth, pot, cyc, cyc_e, r2buf, state, independent):
    """Play every bond ``i`` (element ``2 i``) in order; write ``independent``."""
    acc = 0
    for i in range(ends.shape[0]):
        el = 2 * i
        uf[el] = el
        uf_flag[el] = 0
        ok = _add_one(ends[i, 0], ends[i, 1], gains[i, 0], gains[i, 1], el, slot_site,
                      slot_elem, slot_g, is_ground, uf, uf_flag, tri_min, stamp, par, pslot,
                      queue, wpar, woff, wst, loc, ptr, adj, bfs, bpar, depth, pot, cyc,
                      cyc_e, r2buf, state)
        independent[i] = ok
        if ok:
            acc += 1
        if state[6] != 0:
            return acc
    return acc


@jit
def init_ground_kernel(pinned, slot_site, slot_elem, slot_g, state):
    """The pinned sites (two or more) as one unbalanced rigid body: a star on
    the first two, 2|P| - 2 GROUND edges.  Returns the number of edges."""
    m = pinned.shape[0]
    c1 = pinned[0]
    c2 = pinned[1]
    for j in range(K2):
        s = c2 * K2 + j
        slot_site[s] = c1
        slot_elem[s] = GROUND
        slot_g[s, 0] = j
        slot_g[s, 1] = 0
    for i in range(2, m):
        v = pinned[i]
        for j in range(K2):
            s = v * K2 + j
            slot_site[s] = c1 if j == 0 else c2
            slot_elem[s] = GROUND
    nv = 2 * m - 2
    state[2] -= nv
    return nv
