"""Normal-equation interior point for the force QP of unilateral contacts (private).

The QP of :func:`rigidity.solve_unilateral` in its force form (``x = f``)::

    minimise  1/2 sum_b f_b^2 / ks_b - eps . f   subject to  R^T f = -F,  f >= 0,

with the dual ``R y + s - f / ks = -eps``, ``s >= 0``, where ``y = -u`` and
``s = lam = R u - eps + f / ks`` (minus the gap left once each contact's own
compliance is removed), as in :func:`rigidity.mechanics._contact_ipm.clarabel_forces`.

Method: Mehrotra's predictor-corrector with an infeasible start (Mehrotra's
starting point) and one step length for primal and dual (``QP_STEP_FRACTION``
times the largest feasible one).  As the Hessian ``diag(1 / ks)`` is
diagonal, eliminating ``df`` and ``ds`` from the Newton system leaves the
``N x N`` normal matrix ``R^T D R`` with ``D = 1 / (1 / ks + s / f)``; it is
factorised by CHOLMOD's supernodal Cholesky (``cvxopt.cholmod``, symbolic
factorisation once, one numeric factorisation and two solves per iteration)
with a relative diagonal shift ``QP_SHIFT``.  ``D <= ks``: the stiffness
bounds the weights of the closed contacts, which keeps the normal matrix
better conditioned than the LP's (:mod:`rigidity.mechanics._lp_ipm`).  Each
solve is refined (``QP_REFINE_STEPS``) against the unshifted matrix.

Precision and cost: the point only *identifies* the closed contacts; the
exact sub-network solve and KKT test of
:func:`rigidity.mechanics._contact_ipm.unilateral` decide (relative residual
<= 1e-12), and Clarabel runs whenever this method raises or its verdict does
not pass.  It stops when the relative primal and dual residuals and the
relative complementarity ``f . s / max(1, |objective|)`` are all below
``tol``.  No convergence in ``QP_MAXITER`` iterations, a failed
factorisation or a diverging iterate (an infeasible load) raise the caller's
exception.  Per iteration: one sparse product ``P d`` (the lower triangle of
``R^T D R`` is linear in ``D``; ``P`` built once), one numeric
factorisation, two or three solves; memory: the normal matrix and its
Cholesky factor (the pattern of a 2D stiffness matrix, nested-dissection
fill).  Limits: needs ``cvxopt`` (:func:`rigidity.mechanics._lp_ipm.available`); called only for
networks with pinned sites (without, ``R^T D R`` is singular along the
trivial motions); an infeasible load is not diagnosed here (it ends in
``"Diverged"`` or ``"MaxIterations"``, and Clarabel's status decides).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._lp_ipm import _max_step, mehrotra_start, normal_factor, normal_pattern, normal_session

#: at most this many iterations
QP_MAXITER = 80
#: the normal matrix gets ``QP_SHIFT * max(diag)`` on its diagonal
QP_SHIFT = 1e-14
#: the fraction of the largest feasible step taken
QP_STEP_FRACTION = 0.995
#: refinement steps of each normal-equation solve (against the unshifted matrix)
QP_REFINE_STEPS = 1


def normal_qp(R, ks, eps, F, failed, tol=1e-8):
    """Mehrotra's method on ``R^T D R`` for the force QP: ``(f, u, lam,
    iterations, accuracy)``, ``accuracy`` the largest of the final relative
    primal and dual residuals and complementarity, or ``failed(status,
    iterations)`` raised (``failed`` an exception class taking those two)."""
    from cvxopt import cholmod, matrix

    R = sp.csr_matrix(R, dtype=np.float64)
    RT = R.T.tocsr()
    m, N = R.shape
    q = 1.0 / np.asarray(ks, dtype=np.float64)
    c, b = -np.asarray(eps, dtype=np.float64), -np.asarray(F, dtype=np.float64)
    P, prow, pcol, diag = normal_pattern(R)
    with normal_session():  # an infeasible load diverges: its overflows end it
        M, symbolic, chol_solve = normal_factor(prow, pcol, N)

        def factor(d):
            vals = P @ d
            vals[diag] += QP_SHIFT * max(float(vals[diag].max(initial=0.0)), 1.0)
            M.V = matrix(vals)
            try:
                cholmod.numeric(M, symbolic)
            except ArithmeticError:
                raise failed("NotPositiveDefinite", 0) from None

        factor(np.ones(m))  # Mehrotra's start: least-squares x, y, s, shifted positive
        x, y, s, nb, nc = mehrotra_start(R, RT, b, c, chol_solve)
        for it in range(QP_MAXITER + 1):
            rp, rd = b - RT @ x, c - R @ y - s + q * x
            pobj = float(c @ x) + 0.5 * float(q @ (x * x))
            rpn, rdn = float(np.abs(rp).max()) / nb, float(np.abs(rd).max()) / nc
            comp = float(x @ s) / max(1.0, abs(pobj))
            if comp <= tol and rdn <= tol and rpn <= tol:
                return x, -y, s, it, max(comp, rdn, rpn, np.finfo(float).eps)
            if it == QP_MAXITER:
                break
            if not (np.isfinite(pobj) and np.isfinite(rpn) and np.isfinite(rdn)) or \
                    float(s.min()) <= 0.0 or float(x.min()) <= 0.0:
                raise failed("Diverged", it)
            d = x / (q * x + s)
            factor(d)

            def newton(rc, rp=rp, rd=rd, d=d, x=x, s=s):
                # d (R dy) = dx - d (rc / x - rd);  R^T dx = rp
                v = d * (rd - rc / x)
                g = rp + RT @ v
                dy = chol_solve(g)
                for _ in range(QP_REFINE_STEPS):
                    dy += chol_solve(g - RT @ (d * (R @ dy)))
                dx = d * (R @ dy) - v
                ds = (rc - s * dx) / x
                return dx, dy, ds

            mu = float(x @ s) / m
            dxa, _, dsa = newton(-x * s)
            a = min(_max_step(x, dxa), _max_step(s, dsa))
            mu_aff = float((x + a * dxa) @ (s + a * dsa)) / m
            sigma = min(1.0, (mu_aff / mu) ** 3) if mu > 0 else 0.0
            dx, dy, ds = newton(-x * s - dxa * dsa + sigma * mu)
            a = QP_STEP_FRACTION * min(_max_step(x, dx), _max_step(s, ds))
            x, y, s = x + a * dx, y + a * dy, s + a * ds
        raise failed("MaxIterations", QP_MAXITER)
