"""A primal-dual interior point for the rigid-limit LP on its normal equations (private).

The LP of :func:`rigidity.rigid_limit` in standard form, forces ``x = f``::

    minimise  -eps . f   subject to  R^T f = -F,  f >= 0,

and its dual ``max -F . y`` s.t. ``R y + s = -eps``, ``s >= 0`` (``y = -u``,
``s = lam = R u - eps``).  Mehrotra's predictor-corrector (infeasible start,
Mehrotra's starting point, separate primal and dual steps of 0.995 times the
largest feasible one): each iteration factorises the ``N x N`` normal matrix
``R^T D R``, ``D = diag(f / lam)``, by CHOLMOD's supernodal Cholesky
(``cvxopt.cholmod``; symbolic factorisation once) with the smallest
relative diagonal shift of ``NORMAL_SHIFTS`` that factorises, and solves it
twice.  That is the same Schur complement Clarabel factorises inside its
``N + m`` KKT system, at a third of the cost per iteration (CHOLMOD 0.03 s
at 10^4 disks, 0.6 s at 10^5, one thread).

Precision: each solve is off by about the shift times the step (late in the
iteration its relative residual is ``1e-8 ... 3e-7`` at 10^5 disks with the
shift ``1e-20``), and the primal residual stays near that error instead of
falling to rounding (``1e-7 ... 1.4e-6`` relative at 10^5 disks; a shift of
``1e-14`` would leave it at ``1e-5 ... 1e-4``, too coarse a point to name the
vertex there).  The method stops at a relative
complementarity ``LP_COMP_TOL`` and dual residual ``LP_GAP_TOL`` with a primal
residual below ``LP_PRIMAL_TOL``; its point only
*identifies* the closed contacts, and the exact basis solve and KKT test of
:func:`rigidity.mechanics._contact_ipm.rigid` decide.  Anything else (no
convergence in ``LP_MAXITER`` iterations, a failed factorisation, an
infeasible or unbounded LP) raises :class:`IpmFailed`, and the caller runs
Clarabel.  Without ``cvxopt`` :func:`available` is False.  Cost per
iteration: one sparse product ``P d`` (the lower triangle of ``R^T D R`` is
linear in ``D``; ``P`` built once), one numeric factorisation, two solves.
"""

from __future__ import annotations

import contextlib

import numpy as np
import scipy.sparse as sp

#: stop at this relative complementarity ``f . lam / max(1, |eps . f|)`` ...
LP_COMP_TOL = 1e-10
#: ... this relative dual residual ...
LP_GAP_TOL = 1e-8
#: ... and this relative primal residual (see the module's note on precision)
LP_PRIMAL_TOL = 1e-3
#: at most this many iterations
LP_MAXITER = 80
#: the normal matrix gets ``shift * max(diag)`` on its diagonal, ``shift`` the
#: first of these with which CHOLMOD's Cholesky succeeds (kept for the later
#: iterations; none: :class:`IpmFailed`).  The shift sets the error of every
#: solve and so the primal residual: ``1e-14`` leaves it at ``1e-5 ... 1e-4`` on
#: 10^5 disks, a point that names no vertex there; ``1e-20`` at most ``1.4e-6``
#: (``docs/contact_solver_scale.md``)
NORMAL_SHIFTS = (1e-20, 1e-17, 1e-14, 1e-11)
#: the fraction of the largest feasible step taken
STEP_FRACTION = 0.995


def available():
    """True when ``cvxopt`` (CHOLMOD) can be imported."""
    try:
        import cvxopt.cholmod  # noqa: F401
    except ImportError:
        return False
    return True


def normal_pattern(R):
    """The lower triangle (with the diagonal) of ``R^T D R`` as a linear map
    of ``d``: ``(P, rows, cols, diag)`` with ``values = P @ d`` in the order
    of the entries ``(rows, cols)`` (column-major) and ``diag`` the
    positions of the diagonal entries among them."""
    Rc = sp.csr_matrix(R, dtype=np.float64)
    Rc.sort_indices()
    m, N = Rc.shape
    count = np.diff(Rc.indptr)
    k = int(count.max(initial=0))
    cols_p = np.full((m, k), -1, dtype=np.int64)
    vals_p = np.zeros((m, k))
    slot = np.arange(Rc.nnz) - np.repeat(Rc.indptr[:-1], count)
    row_of = np.repeat(np.arange(m), count)
    cols_p[row_of, slot], vals_p[row_of, slot] = Rc.indices, Rc.data
    keys, coef, owner = [], [], []
    for i in range(k):
        for j in range(k):
            p, q = cols_p[:, i], cols_p[:, j]
            sel = (p >= 0) & (q >= 0) & (p >= q)
            keys.append(q[sel] * N + p[sel])
            coef.append(vals_p[sel, i] * vals_p[sel, j])
            owner.append(np.flatnonzero(sel))
    keys = np.concatenate(keys) if keys else np.zeros(0, dtype=np.int64)
    coef = np.concatenate(coef) if coef else np.zeros(0)
    owner = np.concatenate(owner) if owner else np.zeros(0, dtype=np.int64)
    diag_keys = np.arange(N, dtype=np.int64) * (N + 1)
    pattern = np.unique(np.concatenate([keys, diag_keys]))
    P = sp.csr_matrix((coef, (np.searchsorted(pattern, keys), owner)), shape=(pattern.size, m))
    return P, pattern % N, pattern // N, np.searchsorted(pattern, diag_keys)


@contextlib.contextmanager
def normal_session():
    """CHOLMOD's supernodal factorisation switched on and float overflow,
    division and invalid-operation warnings off for one interior-point run
    (a diverging infeasible or unbounded problem ends by the finiteness
    checks, not with warnings); the previous options are restored after."""
    from cvxopt import cholmod

    options = dict(cholmod.options)
    cholmod.options["supernodal"] = 2
    try:
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            yield
    finally:
        cholmod.options.clear()
        cholmod.options.update(options)


def normal_factor(prow, pcol, N):
    """CHOLMOD's symbolic factorisation of the pattern ``(prow, pcol)`` of
    ``R^T D R`` (N x N, lower triangle; the caller sets the supernodal option)
    and the solve with its numeric factor: ``(M, symbolic, solve)``.  Each
    iterate writes its values into ``M.V`` and calls ``cholmod.numeric(M,
    symbolic)``; ``solve(r)`` then returns the solution as a float64 array."""
    from cvxopt import cholmod, matrix, spmatrix

    M = spmatrix(matrix(np.ones(prow.size)), matrix(prow.tolist()), matrix(pcol.tolist()),
                 (N, N))
    symbolic = cholmod.symbolic(M, uplo="L")

    def solve(r):
        x = matrix(np.asarray(r, dtype=np.float64))
        cholmod.solve(symbolic, x)
        return np.asarray(x).ravel()

    return M, symbolic, solve


def _max_step(v, dv):
    neg = dv < 0
    return min(1.0, float(np.min(-v[neg] / dv[neg]))) if neg.any() else 1.0


def normal_lp(R, eps, F, failed):
    """Mehrotra's method on ``R^T D R``: ``(f, u, lam, iterations,
    accuracy)`` with ``accuracy`` the larger of the final relative
    complementarity and dual residual, or ``failed(status, iterations)``
    raised (``failed`` an exception class taking those two)."""
    from cvxopt import cholmod, matrix

    R = sp.csr_matrix(R)
    RT = R.T.tocsr()
    m, N = R.shape
    c, b = -np.asarray(eps, dtype=np.float64), -np.asarray(F, dtype=np.float64)

    P, prow, pcol, diag = normal_pattern(R)
    with normal_session():  # an infeasible or unbounded LP diverges: its overflows end it
        M, symbolic, solve = normal_factor(prow, pcol, N)

        level = [0]  # index into NORMAL_SHIFTS, kept for the later iterations

        def factor(d):
            vals = P @ d
            base = vals[diag].copy()
            top = max(float(base.max(initial=0.0)), 1.0)
            while True:  # the smallest shift (from the current level up) that factorises
                vals[diag] = base + NORMAL_SHIFTS[level[0]] * top
                M.V = matrix(vals)
                try:
                    cholmod.numeric(M, symbolic)
                    return
                except ArithmeticError:
                    if level[0] + 1 == len(NORMAL_SHIFTS):
                        raise failed("NotPositiveDefinite", 0) from None
                    level[0] += 1

        factor(np.ones(m))  # Mehrotra's start: least-squares x, y, s, shifted positive
        x, y, s, nb, nc = mehrotra_start(R, RT, b, c, solve)
        for it in range(LP_MAXITER + 1):
            rp, rd = b - RT @ x, c - R @ y - s
            pobj = float(c @ x)
            gap = abs(pobj - float(b @ y)) / max(1.0, abs(pobj))
            rpn, rdn = float(np.abs(rp).max()) / nb, float(np.abs(rd).max()) / nc
            comp = float(x @ s) / max(1.0, abs(pobj))
            if comp <= LP_COMP_TOL and rdn <= LP_GAP_TOL and rpn <= LP_PRIMAL_TOL:
                return x, -y, s, it, max(comp, rdn, np.finfo(float).eps)
            if it == LP_MAXITER:
                break
            if not (np.isfinite(gap) and np.isfinite(rpn) and np.isfinite(rdn)) or \
                    float(s.min()) <= 0.0 or float(x.min()) <= 0.0:
                raise failed("Diverged", it)
            d = x / s
            factor(d)

            def newton(rc, rp=rp, rd=rd, d=d, x=x, s=s):
                g = rp + RT @ (d * rd - rc / s)
                dy = solve(g)
                ds = rd - R @ dy
                return (rc - x * ds) / s, dy, ds

            mu = float(x @ s) / m
            dxa, _, dsa = newton(-x * s)
            ap, ad = _max_step(x, dxa), _max_step(s, dsa)
            mu_aff = float((x + ap * dxa) @ (s + ad * dsa)) / m
            sigma = min(1.0, (mu_aff / mu) ** 3) if mu > 0 else 0.0
            dx, dy, ds = newton(-x * s - dxa * dsa + sigma * mu)
            ap = STEP_FRACTION * _max_step(x, dx)
            ad = STEP_FRACTION * _max_step(s, ds)
            x, y, s = x + ap * dx, y + ad * dy, s + ad * ds
        raise failed("MaxIterations", LP_MAXITER)


def mehrotra_start(R, RT, b, c, solve):
    """Mehrotra's starting point for the normal-equation interior points (LP here,
    QP in :mod:`._qp_ipm`): the least-squares ``x = R solve(b)``, ``y =
    solve(R^T c)``, ``s = c - R y`` (``solve`` applies ``(R^T D R)^-1`` at
    ``D = 1``), shifted positive and balanced.  Returns ``x, y, s`` and the
    residual norms' scales ``nb = 1 + |b|_inf``, ``nc = 1 + |c|_inf``."""
    x = R @ solve(b)
    y = solve(RT @ c)
    s = c - R @ y
    x += max(-1.5 * float(x.min()), 0.0)
    s += max(-1.5 * float(s.min()), 0.0)
    nb, nc = 1.0 + float(np.abs(b).max()), 1.0 + float(np.abs(c).max())
    xs = float(x @ s)
    if xs > 0.0:
        x, s = x + 0.5 * xs / float(s.sum()), s + 0.5 * xs / float(x.sum())
    else:  # an exact least-squares point (e.g. no load): any interior start
        x, s = x + nb, s + nc
    return x, y, s, nb, nc
