"""Parts 3 and 4 of :mod:`granular.accuracy`: solvers for the responses of
overconstrained piles, and the pebble game against numerical ranks of the
rigidity matrix (private)."""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from rigidity import Network, decompose, rigidity_matrix, solve_elastic, triangular_lattice
from rigidity.exceptions import InvalidNetworkError

from ._accuracy_common import AccuracyRow, check_float_list, check_int_list, check_repeats, timed
from .pile import TriangularPile

__all__ = ["overconstrained_solvers", "rank_methods", "numerical_ranks", "sparse_qr_rank"]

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
        raise InvalidNetworkError(f"overconstraint must be in (0, 1]; got {overconstraint!r}")
    tolerances = check_float_list(tolerances, "tolerances")
    n_bonds = check_int_list([n_bonds], "n_bonds")[0]
    repeats = check_repeats(repeats)
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise InvalidNetworkError(f"time_limit must be a number > 0; got {time_limit!r}")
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


# ---------------------------------------------------------------- part 4
def numerical_ranks(R, rel_tols=(1e-12, 1e-8, 1e-4)):
    """Ranks of a (small, dense) matrix from one SVD.

    ``"default"``: :func:`numpy.linalg.matrix_rank`'s rule ``s > s_max
    max(m, n) eps``; ``"rtol=x"``: ``s > x s_max``; ``"gap"``: the position
    of the largest ratio ``s_i / s_(i+1)`` of consecutive singular values.
    Returns ``(dict of ranks, singular values)``.  Cost: one dense SVD,
    O(m n min(m, n)) (6 s for 2000 x 2000 on a shared core).

    Examples
    --------
    >>> import numpy as np
    >>> ranks, s = numerical_ranks(np.outer([1.0, 2.0, 3.0], [1.0, 1.0]), rel_tols=(1e-8,))
    >>> ranks
    {'default': 1, 'rtol=1e-08': 1, 'gap': 1}
    """
    M = R.toarray() if sp.issparse(R) else np.asarray(R, dtype=float)
    s = np.linalg.svd(M, compute_uv=False)
    out = {}
    if s.size == 0 or s[0] == 0:
        return {"default": 0, "gap": 0, **{f"rtol={x:g}": 0 for x in rel_tols}}, s
    out["default"] = int((s > s[0] * max(M.shape) * _EPS).sum())
    for x in rel_tols:
        out[f"rtol={x:g}"] = int((s > x * s[0]).sum())
    floor = s[0] * _EPS * 1e-3
    ls = np.log(np.maximum(s, floor))
    gaps = ls[:-1] - ls[1:]
    out["gap"] = int(np.argmax(gaps) + 1) if gaps.size and gaps.max() > math.log(1e3) \
        else int(s.size)
    return out, s


def sparse_qr_rank(R):
    """Rank estimate of SuiteSparseQR (``sparseqr.rz`` with SPQR's default
    tolerance ``20 (m + n) eps max_j |A_j|``, i.e. ``tolerance=-2``: the
    wrapper's own default, 0, drops only exactly zero columns), or None when
    the optional package ``sparseqr`` is not installed.

    >>> import numpy as np
    >>> r = sparse_qr_rank(np.outer([1.0, 2.0, 3.0], [1.0, 1.0]))
    >>> r is None or r == 1
    True
    """
    try:
        import sparseqr
    except ImportError:
        return None
    C = sp.coo_matrix(R)
    _, _, _, rank = sparseqr.rz(C, np.zeros((C.shape[0], 1)), tolerance=-2)
    return int(rank)


def _jittered(L, p, seed, jitter):
    ss = np.random.SeedSequence(seed)
    a, b = ss.spawn(2)
    lat = triangular_lattice(L, p, periodic=False, seed=np.random.default_rng(a))
    pos = lat.positions
    if jitter > 0:
        pos = pos + jitter * np.random.default_rng(b).standard_normal(pos.shape)
    return Network(pos, lat.bonds)


def rank_methods(sizes, *, p_values=(0.66, 1.0), samples=2, jitter=0.02, dense_max_sites=1024,
                 rel_tols=(1e-12, 1e-8, 1e-4), repeats=3, seed=3):
    """Part 4: rank of the rigidity matrix, pebble game vs numerical methods.

    Networks: open ``L x L`` triangular lattices (``L`` in ``sizes``),
    bond-diluted with each ``p``, ``samples`` per ``(L, p)`` (seed
    ``SeedSequence([seed, L, i, s])``), no pinned site (so every rank
    counts the 3 trivial motions).  Two geometries of the same graphs:
    ``"generic"`` (every site moved by ``jitter`` times a normal deviate)
    and ``"perfect"`` (the lattice itself).  Ranks of ``R``: the pebble game
    (:func:`rigidity.decompose`, the generic rank, exact), the SVD rules of
    :func:`numerical_ranks` (dense, only for ``L^2 <= dense_max_sites``),
    and SuiteSparseQR if ``sparseqr`` is installed.

    Error of a method = mean over the networks of ``|rank - pebble rank|``;
    ``extra``: the number of networks where they disagree, the signed
    differences.  On ``"generic"`` a disagreement is a numerical error; on
    ``"perfect"`` the numerical rank is expected to be lower (straight lines
    of bonds are not generic): that is physics, not an error of either.
    Times: pebble game median of ``repeats``; SVD and QR one run each (the
    SVD serves all its rules); building the matrices not timed.

    Returns
    -------
    list of AccuracyRow

    Examples
    --------
    >>> rows = rank_methods([6], samples=1, repeats=1)
    >>> [(r.table, r.method, r.extra["disagreements"]) for r in rows
    ...  if r.method in ("pebble", "svd default")]      # doctest: +NORMALIZE_WHITESPACE
    [('generic', 'pebble', 0), ('generic', 'svd default', 0),
     ('perfect', 'pebble', 0), ('perfect', 'svd default', 0)]
    """
    sizes = check_int_list(sizes, "sizes", 2)
    p_values = check_float_list(p_values, "p_values", 0.0, 1.0 + 1e-12)
    samples = check_int_list([samples], "samples")[0]
    if not (isinstance(jitter, (int, float)) and 0 < jitter < 0.2):
        raise InvalidNetworkError(f"jitter must be in (0, 0.2); got {jitter!r}")
    rel_tols = check_float_list(rel_tols, "rel_tols")
    repeats = check_repeats(repeats)
    rows = []
    for geometry in ("generic", "perfect"):
        for L in sizes:
            acc = {}
            for i, p in enumerate(p_values):
                for s in range(samples):
                    net = _jittered(L, p, [seed, L, i, s], jitter if geometry == "generic"
                                    else 0.0)
                    t, _, d = timed(lambda: decompose(net), repeats)
                    acc.setdefault("pebble", []).append((d.rank, t))
                    R, _ = rigidity_matrix(net)
                    if L * L <= dense_max_sites:
                        t0 = time.perf_counter()
                        ranks, _ = numerical_ranks(R, rel_tols)
                        t = time.perf_counter() - t0
                        for key, rk in ranks.items():
                            acc.setdefault(f"svd {key}", []).append((rk - d.rank, t))
                    t0 = time.perf_counter()
                    rk = sparse_qr_rank(R)
                    t = time.perf_counter() - t0
                    if rk is not None:
                        acc.setdefault("spqr", []).append((rk - d.rank, t))
            n = L * L
            for method, vals in acc.items():
                diffs = [v[0] for v in vals] if method != "pebble" else [0] * len(vals)
                ranks = [v[0] for v in vals] if method == "pebble" else None
                ex = dict(L=L, n_networks=len(vals), disagreements=int(sum(x != 0 for x in diffs)),
                          differences=diffs, p_values=p_values, samples=samples,
                          jitter=jitter if geometry == "generic" else 0.0)
                if ranks is not None:
                    ex["ranks"] = ranks
                note = "reference (generic rank)" if method == "pebble" else (
                    "numerical rank of a non-generic geometry: physics, not error"
                    if geometry == "perfect" else "")
                rows.append(AccuracyRow(4, geometry, method, n, None,
                                        float(np.mean(np.abs(diffs))),
                                        float(np.median([v[1] for v in vals])),
                                        repeats if method == "pebble" else 1, ex, note))
            if "spqr" not in acc:
                rows.append(AccuracyRow(4, geometry, "spqr", n, None, None, None, 0,
                                        dict(L=L), "not run: sparseqr not installed"))
    return rows
