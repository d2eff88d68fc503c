"""Linear algebra behind :mod:`rigidity.mechanics.elastic` (private).

The sparse rigidity matrix from unit bond vectors, the solves of
``(R^T K R) u = F + R^T K eps`` with some coordinates fixed (direct LU with
iterative refinement, shifted LU for singular systems, MINRES), and the
rigid motions of free-standing networks.  Arrays in, arrays out; the
tolerances are documented here and re-exported by :mod:`rigidity.mechanics.elastic`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: default relative tolerance handed to ``scipy.sparse.linalg.minres``
MINRES_RTOL = 1e-12
#: a solution is returned only if ``relative_residual <= CHECK_RTOL``: far
#: above the rounding level of a sound solve (about ``kappa(R) * 1e-16``, with
#: ``kappa(R)`` the condition number of the rigidity matrix), far below the
#: residual left by a load along a floppy motion (of the order of that load)
CHECK_RTOL = 1e-8
#: a solution is refused if the solve amplified its right-hand side by more
#: than this (``||A|| ||u|| / ||b||``, max-norms): beyond about
#: ``1 / eps_float64`` the stiffness matrix is singular to working precision
AMPLIFICATION_MAX = 1e15
#: loads on a free-standing network count as balanced when
#: ``|sum F| <= BALANCE_RTOL * sum |F|`` and likewise for the torque (above the
#: rounding of a float64 sum of up to ~10^6 balanced terms)
BALANCE_RTOL = 1e-9
#: a rigid rotation ``t`` is a motion of the network when
#: ``max |R t| <= NULL_RTOL * max |t|``
NULL_RTOL = 1e-10
#: at most this many iterative-refinement steps after a direct solve
MAX_REFINE = 6
EPS = float(np.finfo(np.float64).eps)
#: MINRES is restarted once on its residual when the relative residual
#: exceeds this (about a hundred roundings)
RESTART_RTOL = 1e-13
#: floppy networks, method "direct": the shift ``delta = SHIFT_RTOL * max(w)``
#: added to the stiffness matrix (``w``: the stiffness sum at each site); a
#: mode of stiffness ``lambda`` converges by a factor ``delta / (lambda +
#: delta)`` per refinement step
SHIFT_RTOL = 1e-10
#: at most this many refinement steps of the shifted solve
MAX_SHIFT_STEPS = 50
#: the shifted solve has settled when its last correction is below this
#: times the solution; a residual left then is a load along a floppy motion
SETTLED_RTOL = 1e-8
#: ... and it has stalled when a correction is at least this fraction of the
#: previous one: the loads then have a large component along a floppy motion
#: (or a mode softer than about ``delta``, floppy in float64)
STALL_RATIO = 0.9


# --------------------------------------------------------------- the matrix
def _columns(is_pinned):
    """Column-pair index of every site (-1 for pinned) and the free sites."""
    free = np.flatnonzero(~is_pinned)
    col_of = np.full(is_pinned.shape[0], -1, dtype=np.int64)
    col_of[free] = np.arange(free.shape[0], dtype=np.int64)
    return col_of, free


def _matrix(unit, bonds, col_of, n_free):
    """CSR rigidity matrix from unit bond vectors and the column map."""
    m = bonds.shape[0]
    rows, cols, vals = [], [], []
    for end, sign in ((1, 1.0), (0, -1.0)):
        c = col_of[bonds[:, end]] if m else np.zeros(0, dtype=np.int64)
        ok = c >= 0
        r = np.flatnonzero(ok)
        for ax in range(2):
            rows.append(r)
            cols.append(2 * c[ok] + ax)
            vals.append(sign * unit[ok, ax])
    rows = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    return sp.csr_matrix(
        (np.concatenate(vals), (rows, np.concatenate(cols))), shape=(m, 2 * n_free)
    )


def _unit_vectors(vectors):
    return vectors / np.hypot(vectors[:, 0], vectors[:, 1])[:, None]


# ------------------------------------------------------------ linear algebra
class _Raw:
    """What a linear solve produced (before acceptance checks)."""

    __slots__ = ("u", "f", "r", "scale", "method", "iterations", "amplification", "info",
                 "ratio")

    def __init__(self, **kw):
        for key, val in kw.items():
            setattr(self, key, val)

    @property
    def residual(self):
        return float(np.abs(self.r).max()) if self.r.size else 0.0

    @property
    def relative_residual(self):
        s = float(self.scale.max()) if self.scale.size else 0.0
        return self.residual / s if s > 0 else 0.0


def _equilibrium(R, RT, absRT, k, eps, F, u):
    """Forces, residual ``F + R^T f`` and its force scale
    ``|F| + |R|^T (k |eps| + |f|)``."""
    f = k * (eps - R @ u)
    r = RT @ f + F
    scale = absRT @ (k * np.abs(eps) + np.abs(f)) + np.abs(F)
    return f, r, scale


def _amplification(A, u, b):
    bn = float(np.abs(b).max()) if b.size else 0.0
    un = float(np.abs(u).max()) if u.size else 0.0
    if un == 0.0:
        return 0.0
    an = float(abs(A).sum(axis=1).max()) if A.shape[0] else 0.0
    return an * un / bn if bn > 0 else np.inf


def _solve_system(R, k, eps, F, fixed, method, rtol, maxiter):
    """Solve ``(R^T K R) u = F + R^T K eps`` with ``u[fixed] = 0``.

    ``method="direct"`` raises ``RuntimeError`` when the (reduced) stiffness
    matrix is exactly singular.  Returns a :class:`_Raw`."""
    N = R.shape[1]
    RT = R.T.tocsr()
    absRT = abs(RT)
    keep = np.ones(N, dtype=bool)
    keep[np.asarray(fixed, dtype=np.int64)] = False
    Rk = R[:, keep] if not keep.all() else R
    A = (Rk.T @ sp.diags(k) @ Rk).tocsc()
    b = F[keep] + Rk.T @ (k * eps)
    u = np.zeros(N)
    n = A.shape[0]

    def state(u):
        f, r, scale = _equilibrium(R, RT, absRT, k, eps, F, u)
        return f, r, scale, float(np.abs(r[keep]).max()) if n else 0.0

    if n == 0 or not np.any(b):
        f, r, scale, _ = state(u)
        return _Raw(u=u, f=f, r=r, scale=scale, method=method, iterations=0,
                    amplification=0.0, info=0, ratio=0.0)
    # the isotropic site weights w: the trace of each site's 2x2 diagonal
    # block, half of it on each coordinate (the sum of the stiffnesses at
    # that site); sites without bonds have w = 0 and get any positive value
    w = np.zeros(N)
    w[keep] = A.diagonal()
    w = np.repeat(0.5 * (w[0::2] + w[1::2]), 2)[keep]
    w = np.where(w > 0, w, w.max() if w.max() > 0 else 1.0)
    if method == "shifted":
        # iterated Tikhonov: factorize S = A + delta W once, then repeat
        # u += P (S^-1 (b - A u)), where P = 1 - S^-1 delta W removes the
        # component along the null space of A (for A p = 0, S^-1 delta W p = p;
        # a mode A v = lambda W v is shrunk by only delta / (lambda + delta)).
        # Without P, rounding noise along the null space would be amplified
        # by 1 / delta.  The iterates converge to the least-squares solution of
        # least W-norm (in the W^-1 metric): for a consistent b, the solution;
        # otherwise the residual that stays is b's floppy component.
        delta = SHIFT_RTOL * float(w.max())
        Wd = delta * w
        lu = spla.splu((A + sp.diags(Wd)).tocsc(), permc_spec="MMD_AT_PLUS_A",
                       diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        f, r, scale, rn = state(u)
        prev, steps, ratio = np.inf, 0, 0.0
        for _ in range(MAX_SHIFT_STEPS):
            du = lu.solve(r[keep])
            du -= lu.solve(Wd * du)
            size = float(np.abs(du).max())
            if not size < 0.5 * prev:
                ratio = size / prev if prev > 0 else np.inf
                break
            u[keep] += du
            f, r, scale, rn = state(u)
            steps += 1
            prev = size
            if size <= EPS * float(np.abs(u).max()) or rn == 0.0:
                break
        unorm = float(np.abs(u).max())
        settled = prev <= SETTLED_RTOL * unorm or unorm == 0.0
        # ratio: 1 when settled (converged) or stalled (corrections that no
        # longer shrink: a large component of b along the null space, which
        # the projection clears only to about eps / delta); 0 otherwise
        return _Raw(u=u, f=f, r=r, scale=scale, method="shifted", iterations=steps,
                    amplification=_amplification(A, u[keep], b), info=0,
                    ratio=1.0 if settled or ratio >= STALL_RATIO else 0.0)
    if method == "direct":
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
        u[keep] = lu.solve(b)
        f, r, scale, rn = state(u)
        # iterative refinement with the residual in force form, F + R^T f (it
        # avoids forming A u, whose terms cancel when u is large).  The residual
        # cannot measure the error along soft directions (nearly collinear
        # bonds), so steps continue while the corrections contract.
        steps = 0
        prev = float(np.abs(u).max())
        for _ in range(MAX_REFINE):
            if rn == 0.0:
                break
            du = lu.solve(r[keep])
            size = float(np.abs(du).max())
            if not size < 0.5 * prev:
                break
            u[keep] += du
            f, r, scale, rn = state(u)
            steps += 1
            prev = size
            if size <= EPS * float(np.abs(u).max()):
                break
        return _Raw(u=u, f=f, r=r, scale=scale, method="direct", iterations=steps,
                    amplification=_amplification(A, u[keep], b), info=0, ratio=0.0)
    # MINRES preconditioned by the site weights: from zero it converges to
    # the solution of least W-norm, sum_i w_i |u_i|^2 (rotation invariant)
    M = sp.diags(1.0 / w)
    A = A.tocsr()
    if maxiter is None:
        maxiter = 10 * n + 100
    count = [0]

    def cb(_x):
        count[0] += 1

    x, info = spla.minres(A, b, rtol=rtol, maxiter=maxiter, M=M, callback=cb)
    u[keep] = x
    f, r, scale, rn = state(u)
    # one restart on the force-form residual when it is above rounding level
    # (a restart on pure rounding noise would only add floppy motions to u)
    s_max = float(scale.max())
    if rn > RESTART_RTOL * s_max:
        dx, info2 = spla.minres(A, r[keep], rtol=rtol, maxiter=maxiter, M=M, callback=cb)
        trial = u.copy()
        trial[keep] += dx
        f2, r2, s2, rn2 = state(trial)
        if rn2 < 0.5 * rn:
            u, f, r, scale, info = trial, f2, r2, s2, info2
    return _Raw(u=u, f=f, r=r, scale=scale, method="minres", iterations=count[0],
                amplification=_amplification(A, u[keep], b), info=int(info), ratio=0.0)


def _acceptable(raw, check_rtol):
    return raw.relative_residual <= check_rtol and raw.amplification <= AMPLIFICATION_MAX


# ---------------------------------------------------------- rigid motions
def _unwrapped(positions, bonds, vectors, box):
    """Positions consistent with the bond vectors along a spanning forest
    (a periodic network that does not wind around the box is then a finite
    framework); the plain positions when there is no periodic box."""
    pos = np.array(positions, dtype=np.float64)
    n = pos.shape[0]
    if box is None or bonds.shape[0] == 0:
        return pos
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    ids = np.arange(1, bonds.shape[0] + 1, dtype=np.float64)
    G = sp.csr_matrix(
        (np.concatenate([ids, -ids]),
         (np.concatenate([bonds[:, 0], bonds[:, 1]]), np.concatenate([bonds[:, 1], bonds[:, 0]]))),
        shape=(n, n),
    )
    _, comp = connected_components(G, directed=False)
    roots = np.unique(comp, return_index=True)[1]
    # a virtual root n joined to one site of each component: one BFS for all
    rows = np.concatenate([G.tocoo().row, np.full(roots.size, n)])
    cols = np.concatenate([G.tocoo().col, roots])
    H = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n + 1, n + 1))
    _, pred = breadth_first_order(H, n, directed=False, return_predecessors=True)
    ptr = pred.astype(np.int64)
    ptr[n] = n
    child = np.flatnonzero(ptr[:n] != n)
    acc = np.zeros((n + 1, 2))
    acc[roots] = pos[roots]
    if child.size:
        sid = np.asarray(G[ptr[child], child]).ravel()
        acc[child] = np.sign(sid)[:, None] * vectors[np.abs(sid).astype(np.int64) - 1]
    # pointer jumping: acc[v] becomes the sum of the offsets from the root to v
    for _ in range(int(np.ceil(np.log2(n + 1))) + 1):
        acc = acc + acc[ptr]
        ptr = ptr[ptr]
    return acc[:n]


def _trivial_motions(pos, free, R):
    """Rigid translations and (when it is a motion of the network) the
    rotation about the centroid, as columns of shape (2 n_free, q)."""
    nf = free.shape[0]
    out = []
    for ax in range(2):
        t = np.zeros(2 * nf)
        t[ax::2] = 1.0
        out.append(t)
    if nf >= 2:
        c = pos[free].mean(axis=0)
        d = pos[free] - c
        t = np.zeros(2 * nf)
        t[0::2] = -d[:, 1]
        t[1::2] = d[:, 0]
        tn = float(np.abs(t).max())
        if tn > 0 and (R.shape[0] == 0 or float(np.abs(R @ t).max()) <= NULL_RTOL * tn):
            out.append(t)
    if nf == 0:
        return np.zeros((0, 0))
    return np.stack(out, axis=1)


def _gauge(pos, free, T):
    """Columns to fix so that the trivial motions ``T`` are removed: x, y of
    the free site nearest the centroid, and (rotation) the coordinate of the
    farthest site from it that the rotation moves most."""
    if free.shape[0] == 0:
        return []
    p = pos[free]
    c = p.mean(axis=0)
    a = int(np.argmin(np.hypot(*(p - c).T)))
    cols = [2 * a, 2 * a + 1]
    if T.shape[1] == 3:
        d = p - p[a]
        bsite = int(np.argmax(np.hypot(*d.T)))
        # rotation about a moves b along (-dy, dx): fix its larger component
        cols.append(2 * bsite + (0 if abs(d[bsite, 1]) > abs(d[bsite, 0]) else 1))
    return cols


def _project_out(u, T):
    if T.size == 0 or u.size == 0:
        return u
    Q, _ = np.linalg.qr(T)
    return u - Q @ (Q.T @ u)
