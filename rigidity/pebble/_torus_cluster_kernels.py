"""Compiled kernels of the rigid-cluster burn on the fixed torus, run on the
final state of the torus pebble game (:mod:`rigidity.pebble._torus_kernels`).

A rigid cluster on the torus is either

* *torus-rigid*: a (2, 2)-tight set, necessarily unbalanced, that moves only
  by translation; two of them never share a site; it may wrap around the
  box; or
* *balanced*: a balanced set with 2|V| - 3 independent bonds, a rigid body
  that can also rotate (all its cycles have zero net winding).

For a bond (a, b) not yet labelled, pebbles are gathered on its ends: only 2
means a torus-rigid cluster, 3 a balanced one (4 is impossible for a bond of
the network).  The cluster grows over network neighbours as in the finite
burn: holding the pebbles on a and b, a neighbour x is in it when a search
from x finds no further free pebble.  For a balanced cluster the failed
search's sites must also keep the cluster balanced; otherwise x is out (any
tight set holding a, b and x holds them, so no balanced one does).
Sites known to be out (or reaching a free pebble) are marked, as are sites
known to be in, so later searches in the same burn stop when they meet them.
Clusters are started from the bonds in site order (the adjacency lists), so
consecutive burns start next to each other.

Also here: the windings of the bonds (minimum images) and of each cluster
(whether it wraps).
"""

from __future__ import annotations

import numpy as np

from rigidity.jit import jit

from ._game_kernels import _first_free, _n_free
from ._torus_kernels import K2, _gather, _reverse_path
from ._torus_region_kernels import _pot, _region_balance, _wfind


@jit(inline="always")
def _search(x, a, b, rig, out, slot_site, slot_elem, slot_g, mark, stamp, par, pslot, queue,
            state, move):
    """Search from x for a free pebble off {a, b} or a site marked ``out``.
    Found: mark the path ``out`` (bring the pebble to x) and return -1.
    Not found: return the number of visited sites, listed in ``queue``."""
    if _n_free(slot_site, K2, x) > 0:
        mark[x] = out
        return -1
    state[0] += 1
    cur = state[0]
    stamp[x] = cur
    queue[0] = x
    head = 0
    tail = 1
    found = -1
    while head < tail and found < 0:
        u = queue[head]
        head += 1
        state[5] += 1
        for s in range(u * K2, u * K2 + K2):
            w = slot_site[s]
            if w < 0 or stamp[w] == cur:
                continue
            stamp[w] = cur
            mw = mark[w]
            if mw == rig:
                continue
            par[w] = u
            pslot[w] = s
            if mw == out or (w != a and w != b and _n_free(slot_site, K2, w) > 0):
                found = w
                break
            queue[tail] = w
            tail += 1
    if found < 0:
        return tail
    y = found
    while y != x:
        mark[y] = out
        y = par[y]
    mark[x] = out
    fs = _first_free(slot_site, K2, found)
    if move and fs >= 0:
        _reverse_path(x, found, fs, slot_site, slot_elem, slot_g, par, pslot)
    return -1


@jit(inline="always")
def _extend_tree(t, rig, queue, par, pslot, slot_site, slot_g, mark, stamp, cur, pot):
    """Windings for the sites ``queue[:t]`` of a failed :func:`_search` from
    ``queue[0]`` (stamp ``cur``) from their edges, whose heads are among them
    or already in the cluster (potentials ``pot`` known).  True and ``pot``
    written if consistent.

    Each site but the first was reached through the edge ``pslot[w]`` of
    ``par[w]``, listed before it: the potentials are the search tree's,
    shifted to agree with the first edge into the cluster; consistent iff
    every edge agrees with them."""
    x = queue[0]
    pot[x, 0] = 0
    pot[x, 1] = 0
    for i in range(1, t):
        w = queue[i]
        u = par[w]
        s = pslot[w]
        pot[w, 0] = pot[u, 0] + slot_g[s, 0]
        pot[w, 1] = pot[u, 1] + slot_g[s, 1]
    anchored = False
    dx = 0
    dy = 0
    for i in range(t):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            w = slot_site[s]
            if w >= 0 and mark[w] == rig:
                dx = pot[w, 0] - slot_g[s, 0] - pot[v, 0]
                dy = pot[w, 1] - slot_g[s, 1] - pot[v, 1]
                anchored = True
                break
        if anchored:
            break
    if not anchored:
        return False
    for i in range(t):
        v = queue[i]
        pot[v, 0] += dx
        pot[v, 1] += dy
    for i in range(t):
        v = queue[i]
        for s in range(v * K2, v * K2 + K2):
            w = slot_site[s]
            if w < 0:
                continue
            if mark[w] != rig and stamp[w] != cur:
                return False
            if pot[w, 0] - pot[v, 0] != slot_g[s, 0] or pot[w, 1] - pot[v, 1] != slot_g[s, 1]:
                return False
    return True


@jit
def torus_clusters_kernel(ends, gains, slot_site, slot_elem, slot_g, is_ground, pinned,
                          indptr, nbr, nbr_bond, stamp, par, pslot, queue, wpar, woff, wst,
                          state, move):
    """Partition the bonds into rigid clusters on the torus.

    Returns ``(status, n_clusters, bond_cluster, cl_ptr, cl_sites,
    cl_torus)``; status 0 is success, 1 a bond with 4 free pebbles, 2 a
    site-list overflow, 3 an inconsistent bond inside a balanced cluster
    (internal errors)."""
    m = ends.shape[0]
    n = indptr.shape[0] - 1
    n_pin = pinned.shape[0]
    ground = n_pin >= 2
    bond_cluster = np.full(m, -1, dtype=np.int32)
    cap = 2 * m + 2 * n + 2 * n_pin + 2
    cl_sites = np.empty(cap, dtype=np.int32)
    cl_ptr = np.zeros(m + 1, dtype=np.int32)
    cl_torus = np.zeros(m, dtype=np.bool_)
    mark = np.full(n, -1, dtype=np.int64)
    pot = np.zeros((n, 2), dtype=np.int64)
    ncl = 0
    nsites = 0
    # bonds in site order (the adjacency lists): consecutive burns start next
    # to each other, as in the finite burn
    for qe in range(2 * m):
        e = nbr_bond[qe]
        if bond_cluster[e] >= 0:
            continue
        a = ends[e, 0]
        b = ends[e, 1]
        fa, fb = _gather(a, b, 4, slot_site, slot_elem, slot_g, stamp, par, pslot, queue, state)
        if fa + fb > 3:
            return 1, ncl, bond_cluster, cl_ptr, cl_sites, cl_torus
        torus = fa + fb == 2
        rig = 2 * ncl
        out = rig + 1
        start = nsites
        if nsites + n + n_pin > cap:
            return 2, ncl, bond_cluster, cl_ptr, cl_sites, cl_torus
        if torus:
            for v in (a, b):
                mark[v] = rig
                cl_sites[nsites] = v
                nsites += 1
        else:
            # seed: the closure of {a, b}, a balanced tight set
            state[0] += 1
            cur0 = state[0]
            stamp[a] = cur0
            stamp[b] = cur0
            queue[0] = a
            queue[1] = b
            r = 2
            h = 0
            while h < r:
                u = queue[h]
                h += 1
                for s in range(u * K2, u * K2 + K2):
                    w = slot_site[s]
                    if w >= 0 and stamp[w] != cur0:
                        stamp[w] = cur0
                        queue[r] = w
                        r += 1
            bal, wcur = _region_balance(r, queue, slot_site, slot_g, wpar, woff, wst, state)
            if not bal:
                return 3, ncl, bond_cluster, cl_ptr, cl_sites, cl_torus
            for i in range(r):
                v = queue[i]
                px, py = _pot(v, wpar, woff, wst, wcur)
                pot[v, 0] = px
                pot[v, 1] = py
                mark[v] = rig
                cl_sites[nsites] = v
                nsites += 1
        ground_done = not ground
        h = start
        while h < nsites:
            u = cl_sites[h]
            h += 1
            for q in range(indptr[u], indptr[u + 1]):
                x = nbr[q]
                mx = mark[x]
                if mx == rig or mx == out:
                    continue
                if bond_cluster[nbr_bond[q]] >= 0:
                    continue
                t = _search(x, a, b, rig, out, slot_site, slot_elem, slot_g, mark, stamp, par,
                            pslot, queue, state, move)
                if t < 0:
                    continue
                if not torus and not _extend_tree(t, rig, queue, par, pslot, slot_site, slot_g,
                                                  mark, stamp, state[0], pot):
                    mark[x] = out
                    continue
                for i in range(t):
                    v = queue[i]
                    mark[v] = rig
                    cl_sites[nsites] = v
                    nsites += 1
            if torus and not ground_done and is_ground[u]:
                ground_done = True
                g = pinned[0] if pinned[0] != u else pinned[1]
                if mark[g] != rig and mark[g] != out:
                    t = _search(g, a, b, rig, out, slot_site, slot_elem, slot_g, mark, stamp,
                                par, pslot, queue, state, move)
                    if t > 0:
                        for i in range(t):
                            v = queue[i]
                            mark[v] = rig
                            cl_sites[nsites] = v
                            nsites += 1
                if mark[g] == rig:
                    for i in range(n_pin):
                        p = pinned[i]
                        if mark[p] != rig:
                            mark[p] = rig
                            cl_sites[nsites] = p
                            nsites += 1
        for i in range(start, nsites):
            u = cl_sites[i]
            for q in range(indptr[u], indptr[u + 1]):
                if mark[nbr[q]] != rig:
                    continue
                bnd = nbr_bond[q]
                if bond_cluster[bnd] >= 0:
                    continue
                if not torus:
                    i0 = ends[bnd, 0]
                    i1 = ends[bnd, 1]
                    if (pot[i1, 0] - pot[i0, 0] != gains[bnd, 0]
                            or pot[i1, 1] - pot[i0, 1] != gains[bnd, 1]):
                        return 3, ncl, bond_cluster, cl_ptr, cl_sites, cl_torus
                bond_cluster[bnd] = ncl
        cl_torus[ncl] = torus
        ncl += 1
        cl_ptr[ncl] = nsites
    return (0, ncl, bond_cluster, cl_ptr[: ncl + 1].copy(), cl_sites[:nsites].copy(),
            cl_torus[:ncl].copy())


@jit
def cluster_windings_kernel(n, ends, gains, bond_cluster, cl_torus):
    """Whether the bonds of each cluster hold a cycle of nonzero net x (y)
    winding: one weighted union-find over the bonds of the torus-rigid
    clusters, which share no site (so its trees never mix two clusters);
    balanced clusters have no such cycle."""
    m = ends.shape[0]
    ncl = cl_torus.shape[0]
    wx = np.zeros(ncl, dtype=np.bool_)
    wy = np.zeros(ncl, dtype=np.bool_)
    wpar = np.zeros(max(n, 1), dtype=np.int64)
    woff = np.zeros((max(n, 1), 2), dtype=np.int64)
    wst = np.full(max(n, 1), -1, dtype=np.int64)
    for e in range(m):
        c = bond_cluster[e]
        if c < 0 or not cl_torus[c] or (wx[c] and wy[c]):
            continue  # no cluster, balanced, or nothing more to learn about it
        u = ends[e, 0]
        w = ends[e, 1]
        ru, oux, ouy = _wfind(u, wpar, woff, wst, 0)
        rw, owx, owy = _wfind(w, wpar, woff, wst, 0)
        if ru == rw:
            if owx - oux != gains[e, 0]:
                wx[c] = True
            if owy - ouy != gains[e, 1]:
                wy[c] = True
        else:
            wpar[rw] = ru
            woff[rw, 0] = gains[e, 0] + oux - owx
            woff[rw, 1] = gains[e, 1] + ouy - owy
    return wx, wy


@jit
def bond_windings_kernel(positions, ends, box):
    """Winding of each bond's minimum image along the periodic axes (``box``
    entry not NaN): ``-rint(d / L)`` for the plain difference ``d`` of the
    ends' coordinates (round half to even, as ``np.round``)."""
    m = ends.shape[0]
    g = np.zeros((m, 2), dtype=np.int64)
    for ax in range(2):
        L = box[ax]
        if np.isnan(L):
            continue
        for e in range(m):
            d = positions[ends[e, 1], ax] - positions[ends[e, 0], ax]
            g[e, ax] = -np.int64(np.rint(d / L))
    return g
