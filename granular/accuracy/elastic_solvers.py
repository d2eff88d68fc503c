"""Part 3 of the accuracy report: solvers for the responses of
overconstrained piles (whole-network direct solve, the solve restricted to
the overconstrained region, preconditioned CG / MINRES at several
tolerances), error against time."""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granular.model.pile import TriangularPile
from rigidity import decompose, rigidity_matrix, solve_elastic
from rigidity.exceptions import InvalidInputError

from .._validation import check_float_list, check_int_list, check_repeats
from .rows import AccuracyRow, timed

__all__ = ["overconstrained_solvers"]

_EPS = float(np.finfo(float).eps)


def _pick_bonds(pile, overconstrained, n):
    """Up to ``n`` bottom bonds, evenly spaced among the overconstrained ones
    (all bottom bonds if none is)."""
    bottom = pile.bottom_bonds()
    cand = bottom[overconstrained[bottom]]
    if cand.size == 0:
        cand = bottom
    step = max(1, cand.size // n)
    return [int(x) for x in cand[::step][:n]]


def _field(r):
    return np.column_stack([r.dx, r.dy])


def _field_error(u, ref):
    top = float(np.abs(ref).max())
    diff = float(np.abs(u - ref).max())
    if diff == 0:
        return 0.0
    return diff / top if top > 0 else math.inf


def overconstrained_solvers(heights, *, overconstraint=0.05, tolerances=(1e-4, 1e-8, 1e-12),
                            n_bonds=3, repeats=3, seed=1, time_limit=60.0):
    """Part 3: error of the response field of an overconstrained pile vs time.

    For each ``H`` (``W = H``, O_v = ``overconstraint``, ``seed``), up to
    ``n_bonds`` overconstrained bottom bonds are stretched by 1 and solved:

    * ``full`` -- ``pile.response(b, method="full")`` (:func:`rigidity.solve_elastic`
      of the whole network: sparse LU + refinement, decomposition included):
      the **reference** (its error is 0 by definition; its relative residual
      is in ``extra``);
    * ``local first`` -- ``method="local"`` on a pile whose solver is not
      built yet (decomposition, basis LU and region factor included), and
      ``local cached`` -- the next responses of the same pile;
    * ``cg`` and ``minres`` -- scipy on ``(R^T K R) u = R^T K eps`` with a
      Jacobi preconditioner, ``rtol`` = each tolerance, ``maxiter = 10 *
      dim``; assembly of the matrix not timed (``extra["assembly_time"]``);
      ``extra["converged"]`` is False when scipy reported no convergence
      or a solve passed ``time_limit`` seconds (it is then stopped and its
      last iterate is the one measured).

    Error = ``max |u - u_ref| / max |u_ref|`` over all sites, the largest
    over the bonds; time = median over bonds of the median of ``repeats``
    runs (one run when the first takes more than 2 s).

    Cost: a few seconds per ``H`` up to 128 (CG / MINRES at 1e-12 dominate,
    thousands of iterations; use single-threaded BLAS on a shared machine).

    Returns
    -------
    list of AccuracyRow

    Examples
    --------
    >>> rows = overconstrained_solvers([8], tolerances=[1e-12], n_bonds=1, repeats=1)
    >>> {r.method: r.error < 1e-8 for r in rows}
    {'full': True, 'local first': True, 'local cached': True, 'cg': True, 'minres': True}
    """
    heights = check_int_list(heights, "heights", 2)
    if not (isinstance(overconstraint, (int, float)) and 0 < overconstraint <= 1):
        raise InvalidInputError(f"overconstraint must be in (0, 1]; got {overconstraint!r}")
    tolerances = check_float_list(tolerances, "tolerances")
    n_bonds = check_int_list([n_bonds], "n_bonds")[0]
    repeats = check_repeats(repeats)
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise InvalidInputError(f"time_limit must be a number > 0; got {time_limit!r}")
    rows = []
    for H in heights:
        pile = TriangularPile(H, overconstraint=overconstraint, seed=seed)
        net = pile.network()
        t0 = time.perf_counter()
        d = decompose(net)
        t_dec = time.perf_counter() - t0
        bonds = _pick_bonds(pile, d.overconstrained, n_bonds)
        base = dict(bonds=bonds, n_bonds=net.n_bonds, decompose_time=t_dec,
                    region_fraction=float(np.bincount(d.bond_region[d.bond_region >= 0]).max()
                                          / net.n_bonds) if d.n_regions else 0.0)
        refs, t_full, resid = {}, [], []
        for b in bonds:
            t, _, r = timed(lambda: pile.response(b, method="full"), repeats)
            refs[b] = _field(r)
            t_full.append(t)
            eps = np.zeros(net.n_bonds)
            eps[b] = 1.0
            sol = solve_elastic(net, pile.stiffness, mismatch=eps, decomposition=d)
            resid.append(float(sol.relative_residual))
        rows.append(AccuracyRow(3, "O_v", "full", H, None, 0.0, statistics.median(t_full),
                                repeats, dict(base, relative_residual=max(resid)), "reference"))
        # local: first response of a fresh pile (setup included), then cached ones
        t_first, t_cached, e_loc = [], [], 0.0
        for _ in range(repeats):
            fresh = TriangularPile(H, overconstraint=overconstraint, seed=seed)
            t0 = time.perf_counter()
            r = fresh.response(bonds[0])
            t_first.append(time.perf_counter() - t0)
            e_loc = max(e_loc, _field_error(_field(r), refs[bonds[0]]))
        for b in bonds:
            t, _, r = timed(lambda: fresh.response(b), repeats)
            t_cached.append(t)
            e_loc = max(e_loc, _field_error(_field(r), refs[b]))
        rows.append(AccuracyRow(3, "O_v", "local first", H, None, e_loc,
                                statistics.median(t_first), repeats, dict(base),
                                "decomposition + factors included"))
        rows.append(AccuracyRow(3, "O_v", "local cached", H, None, e_loc,
                                statistics.median(t_cached), repeats, dict(base)))
        rows.extend(_iterative_rows(pile, net, bonds, refs, tolerances, repeats, H, base,
                                    time_limit))
    return rows


class _TimeLimit(Exception):
    pass


def _iterative_rows(pile, net, bonds, refs, tolerances, repeats, H, base, time_limit):
    t0 = time.perf_counter()
    R, free = rigidity_matrix(net)
    k = np.full(net.n_bonds, pile.stiffness)
    A = (R.T @ sp.diags(k) @ R).tocsr()
    Minv = sp.diags(1.0 / A.diagonal())
    t_asm = time.perf_counter() - t0
    rows = []
    for name, solver in (("cg", spla.cg), ("minres", spla.minres)):
        for tol in tolerances:
            errs, ts, conv, iters, stopped = [], [], True, [], False
            for b in bonds:
                eps = np.zeros(net.n_bonds)
                eps[b] = 1.0
                rhs = R.T @ (k * eps)
                state = {}

                def run():
                    state.update(count=0, x=np.zeros_like(rhs), stopped=False)
                    start = time.perf_counter()

                    def cb(xk):
                        state["count"] += 1
                        if time.perf_counter() - start > time_limit:
                            state["x"] = np.array(xk)
                            raise _TimeLimit
                    try:
                        x, info = solver(A, rhs, rtol=tol, M=Minv, maxiter=10 * A.shape[0],
                                         callback=cb)
                    except _TimeLimit:
                        state["stopped"] = True
                        return state["x"], -1
                    return x, info
                t, _, (x, info) = timed(run, repeats)
                u = np.zeros((net.n_sites, 2))
                u[free] = x.reshape(-1, 2)
                errs.append(_field_error(u, refs[b]))
                ts.append(t)
                conv = conv and info == 0
                stopped = stopped or state["stopped"]
                iters.append(state["count"])
            note = "" if conv else (f"stopped at the time limit ({time_limit:g} s)" if stopped
                                    else "not converged (maxiter)")
            rows.append(AccuracyRow(3, "O_v", name, H, tol, max(errs), statistics.median(ts),
                                    repeats, dict(base, assembly_time=t_asm, converged=conv,
                                                  iterations=iters), note))
    return rows
