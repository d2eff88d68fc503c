"""Compiled kernels of the (k, l) pebble game.  Arrays in, arrays out.

State of a game on ``n`` sites (all arrays owned by :class:`~rigidity.PebbleGame`):

``slot_site[v*k + s]``
    For slot ``s`` of site ``v``: ``-1`` if it holds a free pebble, otherwise
    the site ``w`` such that this pebble covers an edge directed ``v -> w``.
``slot_elem[v*k + s]``
    What the covered edge is: ``2*b`` for user bond ``b``; ``2*j + 1`` for the
    ``j``-th *block* (a set of virtual edges that replaced the independent
    edges of a rigid region, see :func:`_triangularize`); ``GROUND`` for a
    virtual edge of the rigid ground that joins pinned sites; ``-1`` if free.
``uf``, ``uf_flag``
    Union-find over elements (bonds and blocks).  Two elements share a root
    when a fundamental circuit found by the game contains both; the root's
    flag is set when its class contains a redundant bond.  The classes with a
    flag are the overconstrained (self-stressed) regions.
``state``
    ``[search stamp counter, number of blocks, free pebbles, sites visited by
    pebble searches, sites in failed-search regions, sites visited by
    cluster-burn tests]`` (the last three are work counters).

Work arrays: ``stamp`` and ``pslot`` of length ``n``, ``queue`` of length
``2n``: a search lists the sites it sees in ``queue[:n]`` and keeps its
depth-first stack in ``queue[n:]``; ``pslot`` holds the slot that reached
each site (an empty ``pslot``, as the sweep passes, selects the searches
that keep only their path on the stack, see :func:`_find_pebble`).  "Seen"
is a stamp of the search's own (a pebble search takes two), so nothing is
cleared between searches; int32 stamps are reset before a bond once their
counter reaches :data:`STAMP_RESET`.

Searches are depth-first: on diluted lattices they reach a free pebble in
fewer visits than breadth-first ones (docs/pebble_speed.md), and a failed
search visits the same set either way (everything reachable).

The helpers are compiled with ``@jit(inline="always")``: numba does not
inline one jitted function into another, and the call overhead was about a
fifth of the game's time (this costs a few seconds of cold compile).

The kernels contain no ``raise``: inconsistencies are returned as status codes
and turned into exceptions by the Python wrappers.
"""

from __future__ import annotations

from rigidity.jit import jit

GROUND = -2
#: search stamps are int32: before a bond (a burn: before a seed), a stamp
#: counter this high is reset (:func:`stamp_reset` lowers it for very large
#: networks); tests set small values
STAMP_RESET = 2**30


def stamp_reset(n, l):  # noqa: E741
    """The stamp counter's reset threshold for ``n`` sites and a (k, l)
    game: :data:`STAMP_RESET`, lowered so that what one bond (or one seed of
    a burn, or one bond of the sweep) takes cannot pass 2**31 - 1: at most
    two stamps per pebble test or search (one test per site) or
    site-listing search of the sweep (at most one per site) and 2 l + 8 more,
    i.e. fewer than 4 n + 4 l + 64.  Passed to the kernels as
    ``stamp_reset``."""
    return min(STAMP_RESET, 2**31 - 1 - 4 * n - 4 * l - 64)


@jit(inline="always")
def _first_free(slot_site, k, v):
    base = v * k
    for s in range(base, base + k):
        if slot_site[s] < 0:
            return s
    return -1


@jit(inline="always")
def _n_free(slot_site, k, v):
    c = 0
    base = v * k
    for s in range(base, base + k):
        if slot_site[s] < 0:
            c += 1
    return c


@jit(inline="always")
def _stamp_guard(stamp, state, stamp_reset):
    """Clear the search stamps once their counter ``state[0]`` has reached
    ``stamp_reset`` (see :data:`STAMP_RESET`)."""
    if state[0] >= stamp_reset:
        stamp[:] = 0
        state[0] = 0


@jit(inline="always")
def _slot_site(s, k):
    """The site of slot ``s`` (``s // k``; a shift for k = 2)."""
    return s >> 1 if k == 2 else s // k


@jit(inline="always")
def _reverse_stack(fs, last, slot_site, slot_elem, k, queue, off, top):
    """Move the free pebble in slot ``fs`` to the root of a depth-first
    search, reversing every edge of its path: ``queue[off:top]`` holds the
    slots through which the sites of the path were entered (from the root's
    down), ``last`` the slot that reached the pebble's site.  An empty
    ``slot_elem`` is not updated (a burn that no longer needs the
    elements)."""
    elem = slot_elem.shape[0] > 0
    xs = fs
    ps = last
    j = top
    while True:
        slot_site[xs] = _slot_site(ps, k)
        if elem:
            slot_elem[xs] = slot_elem[ps]
        xs = ps
        if j == off:
            break
        j -= 1
        ps = queue[j]
    slot_site[xs] = -1
    if elem:
        slot_elem[xs] = -1


@jit(inline="always")
def _descend(u, s, slot_site, k, stamp, cur, queue, off, top):
    """The next site a depth-first search enters: the site of the last slot
    below ``s`` of site ``u`` (``s = u k + k``: any of its slots), else below
    the slots on the stack, that was discovered (stamp ``cur - 1``) and not
    entered.  It is stamped ``cur`` and its slot pushed on the stack
    (``queue[off:top]``, the path from the root).  Returns ``(site, top)``,
    site -1 once the search has entered every site it discovered."""
    dis = cur - 1
    while True:
        lo = u * k
        while s > lo:
            s -= 1
            w = slot_site[s]
            if w >= 0 and stamp[w] == dis:
                stamp[w] = cur
                queue[top] = s
                return w, top + 1
        if top == off:
            return -1, top
        top -= 1
        s = queue[top]
        u = _slot_site(s, k)


@jit(inline="always")
def _start_search(root, stamp, queue, state):
    """Begin a search from ``root``: two new stamps, ``root`` stamped with the
    second (``cur``) and first in the list of sites seen.  Returns ``(cur,
    off)``, ``off`` where the stack starts in ``queue``."""
    state[0] += 2
    cur = state[0]
    stamp[root] = cur
    queue[0] = root
    return cur, queue.shape[0] >> 1


@jit(inline="always")
def _find_pebble_path(root, a, b, slot_site, slot_elem, k, stamp, queue, state):
    """:func:`_find_pebble` without parent slots: the sites seen are
    stamped ``state[0] - 1`` or ``state[0]``.

    A site entered looks at all its out-neighbours for a free pebble before
    the search goes on from its last new one (:func:`_descend`); the stack
    is the path, so no parent is stored.  Takes two stamps (discovered,
    entered)."""
    cur, off = _start_search(root, stamp, queue, state)
    dis = cur - 1
    tail = 1
    top = off
    u = root
    seen = 1
    while True:
        base = u * k
        for s in range(base, base + k):
            w = slot_site[s]
            if w < 0 or stamp[w] >= dis:
                continue
            stamp[w] = dis
            if w != a and w != b:
                fs = _first_free(slot_site, k, w)
                if fs >= 0:
                    _reverse_stack(fs, s, slot_site, slot_elem, k, queue, off, top)
                    state[3] += seen
                    return 0
            queue[tail] = w
            tail += 1
        u, top = _descend(u, base + k, slot_site, k, stamp, cur, queue, off, top)
        if u < 0:
            state[3] += seen
            return tail
        seen += 1


@jit(inline="always")
def _reverse_path(root, w, fs, slot_site, slot_elem, k, pslot):
    """Move the free pebble in slot ``fs`` of site ``w`` to ``root`` along the
    search tree, reversing every edge of the path: ``pslot[x]`` is the slot
    of the edge that reached ``x`` (its site is the parent).  An empty
    ``slot_elem`` is not updated."""
    elem = slot_elem.shape[0] > 0
    x = w
    xs = fs
    while x != root:
        ps = pslot[x]
        p = _slot_site(ps, k)
        slot_site[xs] = p
        if elem:
            slot_elem[xs] = slot_elem[ps]
        x = p
        xs = ps
    slot_site[xs] = -1
    if elem:
        slot_elem[xs] = -1


@jit(inline="always")
def _find_pebble_tree(root, a, b, slot_site, slot_elem, k, stamp, pslot, queue, state):
    """:func:`_find_pebble` with parent slots: a site expanded looks at all
    its out-neighbours, which are pushed on the stack (``queue[n:]``), and
    the search goes on from the last one pushed; the slot that reached each
    site is kept in ``pslot``.  The sites seen are stamped ``state[0]``."""
    cur, off = _start_search(root, stamp, queue, state)
    tail = 1
    queue[off] = root
    top = off + 1
    seen = 0
    while top > off:
        top -= 1
        u = queue[top]
        seen += 1
        base = u * k
        for s in range(base, base + k):
            w = slot_site[s]
            if w < 0 or stamp[w] == cur:
                continue
            stamp[w] = cur
            pslot[w] = s
            if w != a and w != b:
                fs = _first_free(slot_site, k, w)
                if fs >= 0:
                    _reverse_path(root, w, fs, slot_site, slot_elem, k, pslot)
                    state[3] += seen
                    return 0
            queue[tail] = w
            tail += 1
            queue[top] = w
            top += 1
    state[3] += seen
    return tail


@jit(inline="always")
def _find_pebble(root, a, b, slot_site, slot_elem, k, stamp, pslot, queue, state):
    """Depth-first search from ``root`` for a free pebble on a site other
    than ``a`` and ``b``; if one is found, reverse the path so the pebble
    moves to ``root``.  Returns 0 on success, else the number of sites seen
    (stamped ``state[0] - 1`` or ``state[0]``, listed in ``queue``).  Takes
    two stamps.

    With a parent-slot array ``pslot`` (length n: the game's and the burn's
    searches) the search pushes every new out-neighbour of a site
    (:func:`_find_pebble_tree`); with an empty one (the sweep's, which
    saves its 4 bytes per site) it keeps only its path on the stack
    (:func:`_find_pebble_path`), at the cost of about 12 % more visits on a
    diluted lattice near p = 0.66 (docs/pebble_speed.md)."""
    if pslot.shape[0] > 0:
        return _find_pebble_tree(root, a, b, slot_site, slot_elem, k, stamp, pslot, queue, state)
    return _find_pebble_path(root, a, b, slot_site, slot_elem, k, stamp, queue, state)


@jit(inline="always")
def _gather_region(a, b, need, slot_site, slot_elem, k, stamp, pslot, queue, state):
    """Gather free pebbles on ``a`` (up to k) then ``b`` until ``need`` are on
    the pair or no more can be found.

    Returns ``(fa, fb, r)``, the pebbles on a and b and: when the last search
    failed and saw both a and b, ``r`` sites listed in ``queue[:r]``, which
    are the closure of {a, b} (everything a failed search sees is listed, so
    the set is closed; as a set equal to :func:`_closure`, in another
    order); otherwise ``r = -1``."""
    fa = _n_free(slot_site, k, a)
    fb = _n_free(slot_site, k, b)
    r = -1
    while fa < k and fa + fb < need:
        t = _find_pebble(a, a, b, slot_site, slot_elem, k, stamp, pslot, queue, state)
        if t == 0:
            fa += 1
        else:
            r = t
            break
    while fb < k and fa + fb < need:
        t = _find_pebble(b, a, b, slot_site, slot_elem, k, stamp, pslot, queue, state)
        if t == 0:
            fb += 1
            r = -1
        else:
            r = t
            break
    if r > 0 and (stamp[a] < state[0] - 1 or stamp[b] < state[0] - 1):
        r = -1
    return fa, fb, r


@jit(inline="always")
def _gather(a, b, need, slot_site, slot_elem, k, stamp, pslot, queue, state):
    """Gather free pebbles on ``a`` (up to k) then ``b`` until ``need`` are on
    the pair or no more can be found.  Returns (pebbles on a, pebbles on b)."""
    fa, fb, _ = _gather_region(a, b, need, slot_site, slot_elem, k, stamp, pslot, queue, state)
    return fa, fb


@jit(inline="always")
def _closure(a, b, slot_site, k, stamp, queue, state):
    """Sites reachable from {a, b} in the pebble graph, written to
    ``queue[:r]``; returns ``r``."""
    state[0] += 1
    cur = state[0]
    stamp[a] = cur
    queue[0] = a
    tail = 1
    if stamp[b] != cur:
        stamp[b] = cur
        queue[1] = b
        tail = 2
    head = 0
    while head < tail:
        u = queue[head]
        head += 1
        base = u * k
        for s in range(base, base + k):
            w = slot_site[s]
            if w >= 0 and stamp[w] != cur:
                stamp[w] = cur
                queue[tail] = w
                tail += 1
    return tail


@jit(inline="always")
def _uf_find(uf, x):
    while uf[x] != x:
        uf[x] = uf[uf[x]]
        x = uf[x]
    return x


@jit(inline="always")
def _uf_union(uf, uf_flag, x, y):
    rx = _uf_find(uf, x)
    ry = _uf_find(uf, y)
    if rx == ry:
        return rx
    if ry < rx:
        rx, ry = ry, rx
    uf[ry] = rx
    if uf_flag[ry]:
        uf_flag[rx] = 1
    return rx


@jit(inline="always")
def _write_star(
    c1,
    c2,
    pa,
    pb,
    center_elem,
    leaf_elem_free,
    leaf_elem_pinned,
    sites,
    r,
    slot_site,
    slot_elem,
    k,
    is_pinned,
):
    """Replace every out-edge of the sites ``sites[:r]`` by a star on the
    centres ``c1, c2``: c1 keeps ``pa`` pebbles, c2 keeps ``pb``; the
    remaining 2k - pa - pb slots of the centres join them to each other;
    every other site sends its k slots alternately to c1 and c2."""
    base = c1 * k
    for j in range(k):
        if j < pa:
            slot_site[base + j] = -1
            slot_elem[base + j] = -1
        else:
            slot_site[base + j] = c2
            slot_elem[base + j] = center_elem
    base = c2 * k
    for j in range(k):
        if j < pb:
            slot_site[base + j] = -1
            slot_elem[base + j] = -1
        else:
            slot_site[base + j] = c1
            slot_elem[base + j] = center_elem
    for i in range(r):
        v = sites[i]
        if v == c1 or v == c2:
            continue
        el = leaf_elem_pinned if is_pinned[v] else leaf_elem_free
        base = v * k
        for j in range(k):
            slot_site[base + j] = c1 if j % 2 == 0 else c2
            slot_elem[base + j] = el


@jit(inline="always")
def _triangularize(
    r, a, b, fa, fb, el, slot_site, slot_elem, k, l, is_pinned, uf, uf_flag, queue, state
):
    """Replace the pebble-graph edges of the rigid region ``queue[:r]`` (the
    failed-search region of redundant element ``el``) by a star.

    The region is tight (2r - 3 independent edges for (2, 3)) and closed (no
    out-edge leaves it), so any other tight edge set on the same sites spans
    the same rigid body: later independence tests give the same answers, but
    a search entering the region is now one step long.  The new virtual edges
    form a *block* element, joined to ``el``'s overconstrained class (every
    virtual edge lies in the closure of that class, so classes are unchanged).

    If the region holds two or more pinned sites it is part of the fixed
    ground: the star is centred on two pinned sites, edges among pinned
    sites stay ``GROUND`` (contracted) edges, and only the free sites hang
    from the ground through block edges.
    """
    c1 = -1
    c2 = -1
    for i in range(r):
        v = queue[i]
        if is_pinned[v]:
            if c1 < 0:
                c1 = v
            else:
                c2 = v
                break
    blk = 2 * state[1] + 1
    state[1] += 1
    uf[blk] = blk
    uf_flag[blk] = 0
    _uf_union(uf, uf_flag, el, blk)
    if c2 >= 0:
        pa = k if k < l else l
        _write_star(
            c1, c2, pa, l - pa, GROUND, blk, GROUND, queue, r, slot_site, slot_elem, k, is_pinned
        )
    else:
        _write_star(a, b, fa, fb, blk, blk, blk, queue, r, slot_site, slot_elem, k, is_pinned)


@jit(inline="always")
def _add_one(
    a,
    b,
    el,
    slot_site,
    slot_elem,
    k,
    l,
    is_pinned,
    uf,
    uf_flag,
    tri_min,
    stamp,
    pslot,
    queue,
    state,
):
    """The (l+1)-pebble test for edge (a, b) with element id ``el``.

    Independent: cover it and return True.  Redundant: return False; for a
    user bond, record its fundamental circuit (the sites reachable from
    {a, b}: a tight region, all of whose edges are in the circuit) in the
    union-find, then triangularize the region when ``tri_min > 0`` and it
    has at least ``tri_min`` sites.
    """
    fa, fb, r = _gather_region(
        a, b, l + 1, slot_site, slot_elem, k, stamp, pslot, queue, state
    )
    if fa + fb >= l + 1:
        if fa > 0:
            v = a
            w = b
        else:
            v = b
            w = a
        s = _first_free(slot_site, k, v)
        slot_site[s] = w
        slot_elem[s] = el
        state[2] -= 1
        return True
    if el < 0:
        return False
    if r < 0:
        r = _closure(a, b, slot_site, k, stamp, queue, state)
    state[4] += r
    uf_flag[_uf_find(uf, el)] = 1
    last = -1
    for i in range(r):
        v = queue[i]
        base = v * k
        for s in range(base, base + k):
            e2 = slot_elem[s]
            if e2 >= 0 and e2 != last:
                # runs of one element (a block's star) need one union
                _uf_union(uf, uf_flag, el, e2)
                last = e2
    if tri_min > 0 and r >= tri_min:
        _triangularize(
            r, a, b, fa, fb, el, slot_site, slot_elem, k, l, is_pinned, uf, uf_flag, queue, state
        )
    return False


@jit
def add_bonds_kernel(
    ends,
    first_bond,
    slot_site,
    slot_elem,
    k,
    l,
    is_pinned,
    uf,
    uf_flag,
    tri_min,
    stamp,
    pslot,
    queue,
    state,
    independent,
    degree,
    stamp_reset,
):
    """Add the bonds ``ends`` (shape (m, 2)) with ids ``first_bond + i``;
    write ``independent[first_bond + i]``.  Returns the number accepted.

    ``degree`` counts the bonds of each site so far.  A bond that leaves a
    site that is not pinned with at most k bonds is independent without a
    test: every site of a circuit has at least k + 1 of the circuit's bonds
    (generically, k or fewer bond directions at a site are independent), and
    such a site, with at most k - 1 bonds before, is in no rigid region and
    has a free pebble to cover it.
    """
    acc = 0
    for i in range(ends.shape[0]):
        _stamp_guard(stamp, state, stamp_reset)
        bid = first_bond + i
        el = 2 * bid
        uf[el] = el
        uf_flag[el] = 0
        a = ends[i, 0]
        b = ends[i, 1]
        da = degree[a]
        db = degree[b]
        degree[a] = da + 1
        degree[b] = db + 1
        v = -1
        if da < k and not is_pinned[a]:
            v = a
            w = b
        elif db < k and not is_pinned[b]:
            v = b
            w = a
        if v >= 0:
            s = _first_free(slot_site, k, v)
            if s >= 0:
                slot_site[s] = w
                slot_elem[s] = el
                state[2] -= 1
                independent[bid] = True
                acc += 1
                continue
        ok = _add_one(
            ends[i, 0],
            ends[i, 1],
            el,
            slot_site,
            slot_elem,
            k,
            l,
            is_pinned,
            uf,
            uf_flag,
            tri_min,
            stamp,
            pslot,
            queue,
            state,
        )
        independent[bid] = ok
        if ok:
            acc += 1
    return acc


@jit
def init_ground_kernel(
    pinned,
    slot_site,
    slot_elem,
    k,
    l,
    is_pinned,
    star_ok,
    uf,
    uf_flag,
    stamp,
    pslot,
    queue,
    state,
    stamp_reset,
):
    """Join the pinned sites into one rigid ground with virtual GROUND edges.

    With ``star_ok`` (always for (2, 3)) the ground is a star on the first two
    pinned sites, a tight graph written directly; otherwise a greedy maximal
    independent set of virtual edges among pinned sites (up to k parallel
    copies per pair) is found with the pebble game itself.  Returns the
    number of virtual edges.
    """
    m = pinned.shape[0]
    if m < 2:
        return 0
    if star_ok:
        pa = k if k < l else l
        _write_star(
            pinned[0],
            pinned[1],
            pa,
            l - pa,
            GROUND,
            GROUND,
            GROUND,
            pinned,
            m,
            slot_site,
            slot_elem,
            k,
            is_pinned,
        )
        nv = k * m - l
        state[2] -= nv
        return nv
    nv = 0
    for i in range(1, m):
        acc = 0
        for _ in range(k):
            for j in range(i):
                _stamp_guard(stamp, state, stamp_reset)
                if _add_one(
                    pinned[i],
                    pinned[j],
                    GROUND,
                    slot_site,
                    slot_elem,
                    k,
                    l,
                    is_pinned,
                    uf,
                    uf_flag,
                    0,
                    stamp,
                    pslot,
                    queue,
                    state,
                ):
                    acc += 1
                    if acc == k:
                        break
            if acc == k:
                break
        nv += acc
    return nv
