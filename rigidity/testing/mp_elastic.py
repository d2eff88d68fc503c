"""A linear elastic network solved in 50-digit arithmetic (mpmath): the
reference of the elastic tests and of ``benchmarks/bench_elastic.py``.

It uses nothing of the package (no kernel, no solver): dense matrices built
from the float64 inputs converted exactly to mpmath numbers.  Needs
``mpmath`` (the ``test`` extra).
"""

from __future__ import annotations

import numpy as np

__all__ = ["MPElastic", "MP_DPS"]


def as_bonds(bonds) -> np.ndarray:
    """Bonds as an int64 array of shape (m, 2)."""
    b = np.asarray(bonds, dtype=np.int64)
    return b.reshape(-1, 2)


def as_pinned(pinned) -> np.ndarray:
    """Pinned sites as a sorted int64 array (None -> empty)."""
    if pinned is None:
        return np.zeros(0, dtype=np.int64)
    p = np.asarray(pinned)
    if p.dtype == bool:
        p = np.flatnonzero(p)
    return np.unique(p.astype(np.int64))

#: working precision (decimal digits) of the mpmath elastic oracle
MP_DPS = 50


class MPElastic:
    """Linear elastic network solved in ``MP_DPS``-digit arithmetic (mpmath).

    Independent of the package: the rigidity matrix is built densely from
    the float64 inputs converted exactly to mpmath numbers (positions,
    stiffnesses, mismatches, loads; minimum image along periodic axes), with
    the conventions of :mod:`rigidity.mechanics.elastic`: row ``b = (i, j)`` holds
    ``+e_b`` in ``j``'s columns and ``-e_b`` in ``i``'s, pinned sites have no
    columns, ``f = k (eps - R u)`` and ``(R^T K R) u = F + R^T K eps``.

    How the system is solved:

    * ``"pinned"`` (pinned sites, ``A = R^T K R`` nonsingular): ``mp.lu_solve``.
    * ``"free"`` (no pinned site): the saddle system ``[[A, T], [T^T, 0]]``
      with the rigid translations and the rotation about the centroid as
      ``T`` (Lagrange multipliers ``mu``): ``u`` then has no rigid part, as
      the package promises, and ``mu`` is the load imbalance (0 if balanced).
    * ``"floppy"``: the Tikhonov solve ``(A + delta I) u = b`` with ``delta =
      1e-30 ||A||``; it tends to the least-norm solution as delta -> 0, with a
      relative error of order ``delta / lambda_min`` (``lambda_min`` the
      smallest nonzero eigenvalue), far below float64 precision here.
      ``consistent`` says whether ``b`` lies in the range of ``A``
      (relative residual below 1e-20).

    Attributes (float64 arrays rounded from the exact ones)
    -----------------------------------------------------------
    u : (n, 2) displacements; f : (m,) forces (``f_mp``: the mpmath values);
    extension : (m,) ``R u``;
    kappa : condition number ``lambda_max / lambda_min`` of ``A`` on the
    complement of its null space (``mp.eigsy``); rank : numerical rank of A;
    residual : ``max |R^T f + F|``; relative_residual: relative to ``max(|F|
    + |R|^T (k |eps| + |f|))``, as in the package.
    """

    def __init__(self, positions, bonds, pinned=None, stiffness=1.0, mismatch=None,
                 loads=None, box=None, mode="auto", dps=MP_DPS):
        import mpmath

        # a private context: arithmetic on f_mp must use self.mp (mpmath.mpf
        # would round to the global 15 digits)
        self.mp = mp = mpmath.mp.clone()
        mp.dps = dps
        self._solve(positions, bonds, pinned, stiffness, mismatch, loads, box, mode)

    def _solve(self, positions, bonds, pinned, stiffness, mismatch, loads, box, mode):
        mp = self.mp
        pos = np.asarray(positions, dtype=float)
        n = pos.shape[0]
        bonds = as_bonds(bonds)
        m = bonds.shape[0]
        pin = as_pinned(pinned)
        free = [v for v in range(n) if v not in set(pin.tolist())]
        col = {v: a for a, v in enumerate(free)}
        N = 2 * len(free)
        k = np.broadcast_to(np.asarray(stiffness, dtype=float), (m,))
        eps = np.zeros(m) if mismatch is None else np.asarray(mismatch, dtype=float)
        F = np.zeros((n, 2)) if loads is None else np.asarray(loads, dtype=float)
        if box is not None:
            box = [None if (b is None or np.isnan(b)) else float(b)
                   for b in np.broadcast_to(np.asarray(box, dtype=object), (2,))]
        R = mp.zeros(m, N) if m and N else None
        for b, (i, j) in enumerate(bonds.tolist()):
            d = [mp.mpf(float(pos[j, ax])) - mp.mpf(float(pos[i, ax])) for ax in range(2)]
            if box is not None:
                for ax in range(2):
                    if box[ax] is not None:
                        L = mp.mpf(box[ax])
                        d[ax] -= L * mp.nint(d[ax] / L)
            ln = mp.sqrt(d[0] ** 2 + d[1] ** 2)
            e = [d[0] / ln, d[1] / ln]
            for site, sign in ((j, 1), (i, -1)):
                if site in col:
                    for ax in range(2):
                        R[b, 2 * col[site] + ax] = sign * e[ax]
        kk = [mp.mpf(float(x)) for x in k]
        ee = [mp.mpf(float(x)) for x in eps]
        Ff = [mp.mpf(float(F[v, ax])) for v in free for ax in range(2)]
        if mode == "auto":
            mode = "pinned" if pin.size else "free"
        self.mode = mode
        if N == 0 or m == 0:
            u = [mp.mpf(0)] * N
            A = None
        else:
            A = mp.zeros(N, N)
            b = mp.matrix(Ff)
            for r in range(m):
                nz = [c for c in range(N) if R[r, c] != 0]
                for c1 in nz:
                    b[c1] += R[r, c1] * kk[r] * ee[r]
                    for c2 in nz:
                        A[c1, c2] += R[r, c1] * kk[r] * R[r, c2]
            if mode == "pinned":
                u = list(mp.lu_solve(A, b))
            elif mode == "free":
                T = self._rigid_motions(pos, free, N)
                q = len(T)
                S = mp.zeros(N + q, N + q)
                rhs = mp.matrix(N + q, 1)
                for c1 in range(N):
                    rhs[c1] = b[c1]
                    for c2 in range(N):
                        S[c1, c2] = A[c1, c2]
                for t, vec in enumerate(T):
                    for c in range(N):
                        S[c, N + t] = vec[c]
                        S[N + t, c] = vec[c]
                sol = mp.lu_solve(S, rhs)
                u = [sol[c] for c in range(N)]
                self.imbalance = max((abs(sol[N + t]) for t in range(q)), default=mp.mpf(0))
            elif mode == "floppy":
                anorm = max(sum(abs(A[r, c]) for c in range(N)) for r in range(N))
                delta = mp.mpf(10) ** -30 * anorm
                Ad = A.copy()
                for c in range(N):
                    Ad[c, c] += delta
                u = list(mp.lu_solve(Ad, b))
            else:
                raise ValueError(f"unknown mode {mode!r}")
        ext = [mp.fsum(R[r, c] * u[c] for c in range(N)) if R is not None else mp.mpf(0)
               for r in range(m)]
        f = [kk[r] * (ee[r] - ext[r]) for r in range(m)]
        res = [Ff[c] + mp.fsum(R[r, c] * f[r] for r in range(m)) if R is not None else Ff[c]
               for c in range(N)]
        scale = [abs(Ff[c]) + mp.fsum(abs(R[r, c]) * (kk[r] * abs(ee[r]) + abs(f[r]))
                                      for r in range(m))
                 if R is not None else abs(Ff[c]) for c in range(N)]
        smax = max(scale, default=mp.mpf(0))
        self.residual = float(max((abs(x) for x in res), default=0))
        rmax = max((abs(x) for x in res), default=mp.mpf(0))
        self.relative_residual = float(rmax / smax) if smax else 0.0
        self.consistent = self.relative_residual < 1e-20
        disp = np.zeros((n, 2))
        for a, v in enumerate(free):
            disp[v] = [float(u[2 * a]), float(u[2 * a + 1])]
        self.u = disp
        self.f_mp = f
        self.f = np.array([float(x) for x in f])
        self.extension = np.array([float(x) for x in ext])
        self.kappa, self.rank = self._condition(A)

    def _rigid_motions(self, pos, free, N):
        mp = self.mp
        out = []
        for ax in range(2):
            out.append([mp.mpf(1) if c % 2 == ax else mp.mpf(0) for c in range(N)])
        if len(free) >= 2:
            P = [[mp.mpf(float(pos[v, ax])) for ax in range(2)] for v in free]
            cx = mp.fsum(p[0] for p in P) / len(P)
            cy = mp.fsum(p[1] for p in P) / len(P)
            rot = []
            for p in P:
                rot += [-(p[1] - cy), p[0] - cx]
            out.append(rot)
        return out

    def _condition(self, A):
        mp = self.mp
        if A is None:
            return 1.0, 0
        ev = mp.eigsy(A, eigvals_only=True)
        ev = sorted(abs(x) for x in ev)
        top = ev[-1]
        if top == 0:
            return 1.0, 0
        nz = [x for x in ev if x > top * mp.mpf(10) ** -25]
        return float(top / nz[0]), len(nz)


