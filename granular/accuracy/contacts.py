"""Part 5 of :mod:`granular.accuracy.runner`: the contact solver (private).

Push-only contacts (:func:`rigidity.solve_unilateral`) on the layered
packings of ``benchmarks/bench_contacts.py``: Clarabel's raw answer at
several tolerances, against the default ``"ipm"`` method (interior point,
then the exact solve on its contacts and the KKT test: ``"ipm+polish"``)
and the two hand-written exact methods, ``"block"`` and ``"active-set"``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from rigidity import rigid_limit, rigidity_matrix, solve_unilateral

from .rows import AccuracyRow, timed

__all__ = ["contact_solvers", "contact_packing", "raw_clarabel"]

#: the layered packings of ``benchmarks/bench_contacts.py``
PACKING = dict(polydispersity=0.05, jitter=0.02, periodic=False, gapped=True)


def contact_packing(n, seed=0, margin=0.3):
    """The layered packing of about ``n`` free disks used by
    ``benchmarks/bench_contacts.py``: ``(network, mismatch, loads)``.

    :func:`rigidity.testing.strategies.layered_packing` with ``round(sqrt(n))
    + 2`` columns (walls and floor pinned), polydispersity 0.05, jitter 0.02,
    ``gapped=True`` and candidate margin ``margin`` (needs ``hypothesis``,
    which that module imports)."""
    from rigidity.testing.strategies import layered_packing
    cols = max(4, int(round(math.sqrt(n))) + 2)
    layers = max(1, int(round(n / (cols - 2))))
    p = layered_packing(layers, cols, seed=seed, margin=margin, **PACKING)
    return p.network, np.asarray(p.mismatch, float), np.asarray(p.loads, float)


def raw_clarabel(network, mismatch, loads, stiffness, tol):
    """One Clarabel solve of the force QP of :func:`rigidity.solve_unilateral`,
    ``min sum f^2 / (2 ks) - eps . f`` s.t. ``R^T f + F = 0``, ``f >= 0``
    (``ks`` the contact stiffnesses times the scale), with its gap and
    feasibility tolerances set to ``tol``: the interior point's answer as
    it is, before any polish.  Returns ``(forces, multipliers, u, status,
    iterations)``; ``multipliers`` those of ``f >= 0``, ``u`` the free
    sites' displacements (the equality's multipliers)."""
    import clarabel

    R, free = rigidity_matrix(network)
    F = np.asarray(loads, float)[free].reshape(-1)
    m, N = R.shape
    P = sp.diags(1.0 / np.broadcast_to(np.asarray(stiffness, float), (m,))).tocsc()
    A = sp.vstack([R.T, -sp.identity(m, format="csr")]).tocsc()
    b = np.concatenate([-F, np.zeros(m)])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
    settings.tol_ktratio = min(settings.tol_ktratio, tol)
    cones = [clarabel.ZeroConeT(N), clarabel.NonnegativeConeT(m)]
    sol = clarabel.DefaultSolver(P, -np.asarray(mismatch, float), A, b, cones,
                                 settings).solve()
    z = np.asarray(sol.z, float)
    return (np.asarray(sol.x, float), z[N:], z[:N], str(sol.status), int(sol.iterations))


def _force_error(f, ref):
    s = float(np.abs(ref).max())
    return float(np.abs(f - ref).max()) / s if s > 0 else float(np.abs(f).max())


def _raw_states(network, mismatch, loads, f, lam, u):
    """The closed contacts the raw answer tells: the larger member of the
    complementary pair, ``f_b / f_scale >= lam_b / l_scale`` (as the default
    method reads it)."""
    R, free = rigidity_matrix(network)
    F = np.asarray(loads, float)[free].reshape(-1)
    fs = max(float(np.abs(F).max()), float(np.abs(f).max())) or 1.0
    ls = (float(np.abs(mismatch).max()) + float(np.abs(R @ u).max())) or 1.0
    return np.maximum(f, 0) / fs >= np.maximum(lam, 0) / ls


def _residual(network, loads, f):
    R, free = rigidity_matrix(network)
    F = np.asarray(loads, float)[free].reshape(-1)
    r = R.T @ f + F
    s = float((abs(R.T) @ np.abs(f) + np.abs(F)).max())
    return float(np.abs(r).max()) / s if s > 0 else 0.0


def _check(sizes, I_values, tolerances):
    from rigidity.exceptions import InvalidInputError
    for name, xs, ok in (("sizes", sizes, lambda x: isinstance(x, (int, np.integer))
                          and not isinstance(x, bool) and x >= 4),
                         ("I_values", I_values, lambda x: isinstance(x, (int, float))
                          and math.isfinite(x) and x > 0),
                         ("tolerances", tolerances, lambda x: isinstance(x, (int, float))
                          and 0 < x < 1)):
        if not list(xs) or not all(ok(x) for x in xs):
            raise InvalidInputError(f"{name} must be a non-empty list of "
                                    + ("integers >= 4" if name == "sizes" else
                                       "finite numbers > 0" if name == "I_values" else
                                       "numbers in (0, 1)") + f"; got {xs!r}")


def contact_solvers(sizes, I_values, tolerances, *, block_max_bonds=12_000,
                    active_set_max_bonds=2_000, repeats=1, seed=0, margin=0.3):
    """Part 5: force error, contacts in the wrong state and time of the
    contact solvers on layered packings of about ``n`` free disks.

    For each size (:func:`contact_packing`) and each ``I``, the scale is
    ``lambda = I <f_L> / <|eps|>`` (``f_L`` the forces of
    :func:`rigidity.rigid_limit`, as in ``examples/isostatic_transition.py``),
    ``k = 1``.  Rows (``table = "I=..."``, ``size`` the free disks):

    * ``"clarabel raw"`` at each tolerance (``param``): :func:`raw_clarabel`
      as it is;
    * ``"ipm"``: the default :func:`rigidity.solve_unilateral`
      (``extra["ran"]`` names what ran, e.g. ``"ipm+polish"``);
    * ``"block"`` (cold start) up to ``block_max_bonds`` candidate contacts
      and ``"active-set"`` up to ``active_set_max_bonds`` (slower; above, a
      row with ``time = None`` says it was skipped).

    ``error`` is ``max_b |f_b - f_ref_b| / max |f_ref|`` against the
    reference, the first of ``"active-set"``, ``"block"``, ``"ipm"`` that ran
    (all three are KKT-exact: each passed the solver's KKT test with
    relative residual <= 1e-12); ``extra["wrong_states"]`` the contacts whose
    state (closed: ``f > 0``; raw: the larger member of the complementary
    pair) differs from the reference's; the reference's own row has
    ``error = 0.0`` and the note ``"reference"``.  ``time`` is the median of
    ``repeats`` runs (one when a run takes > 2 s), cold (no warm start).

    Returns a list of :class:`AccuracyRow` (part 5); without ``hypothesis``
    one row saying the part was skipped.

    Raises
    ------
    InvalidInputError
        Empty or bad ``sizes`` (ints >= 4), ``I_values`` (finite, > 0) or
        ``tolerances`` (in (0, 1)), before any solve.

    Notes
    -----
    Cost: one rigid limit per size, then per ``I`` the solves above; the
    single-pivot ``"active-set"`` grows fastest (about 100 s at 10^3 disks
    and small ``I`` on a shared core), hence its lower default limit.

    Examples
    --------
    >>> rows = contact_solvers([30], [1.0], [1e-6])
    >>> sorted({r.method for r in rows})
    ['active-set', 'block', 'clarabel raw', 'ipm']
    >>> [r.extra["wrong_states"] for r in rows if r.method != "clarabel raw"]
    [0, 0, 0]
    """
    _check(sizes, I_values, tolerances)
    try:
        import hypothesis  # noqa: F401  (rigidity.testing.strategies imports it)
    except ImportError:
        return [AccuracyRow(5, "-", "all", 0, None, None, None, 0, {},
                            "skipped: the layered packings need hypothesis (the test extra)")]
    rows = []
    for n in sizes:
        net, eps, F = contact_packing(int(n), seed, margin)
        n_free = int((~net.is_pinned).sum())
        m = int(net.n_bonds)
        rl = rigid_limit(net, eps, F)
        lam_unit = float(np.asarray(rl.forces)[np.asarray(rl.active)].mean()) / \
            float(np.abs(eps).mean())
        for I in I_values:
            lam = float(I) * lam_unit
            base = dict(n_contacts=m, I=float(I), scale=lam)
            exact = {}
            todo = [("ipm", {}, True), ("block", {"method": "block"}, m <= block_max_bonds),
                    ("active-set", {"method": "active-set"}, m <= active_set_max_bonds)]
            for name, kw, run in todo:
                if run:
                    t, k, st = timed(lambda kw=kw: solve_unilateral(net, 1.0, eps, F, lam, **kw),
                                     repeats)
                    exact[name] = (t, k, st)
            refname = next(x for x in ("active-set", "block", "ipm") if x in exact)
            ref = exact[refname][2]
            f_ref, a_ref = np.asarray(ref.forces), np.asarray(ref.active)
            for tol in tolerances:
                t, k, (f, mult, u, status, it) = timed(
                    lambda tol=tol: raw_clarabel(net, eps, F, lam, tol), repeats)
                closed = _raw_states(net, eps, F, f, mult, u)
                rows.append(AccuracyRow(
                    5, f"I={I:g}", "clarabel raw", n_free, float(tol), _force_error(f, f_ref),
                    t, k, dict(base, wrong_states=int(np.sum(closed != a_ref)),
                               relative_residual=_residual(net, F, f), status=status,
                               ipm_iterations=it, reference=refname),
                    "" if status == "Solved" else f"Clarabel stopped: {status}"))
            for name, _kw, _run in todo:
                if name not in exact:
                    lim = block_max_bonds if name == "block" else active_set_max_bonds
                    rows.append(AccuracyRow(5, f"I={I:g}", name, n_free, None, None, None, 0,
                                            dict(base), f"skipped (> {lim} contacts)"))
                    continue
                t, k, st = exact[name]
                rows.append(AccuracyRow(
                    5, f"I={I:g}", name, n_free, None,
                    _force_error(np.asarray(st.forces), f_ref), t, k,
                    dict(base, wrong_states=int(np.sum(np.asarray(st.active) != a_ref)),
                         relative_residual=float(st.relative_residual), ran=st.method,
                         n_active=int(np.sum(st.active)), n_redundant=int(st.n_redundant),
                         iterations=int(st.iterations),
                         ipm_iterations=int(getattr(st, "ipm_iterations", 0)),
                         factorizations=int(getattr(st, "factorizations", 0)),
                         reference=refname),
                    "reference" if name == refname else ""))
    return rows
