"""Numerics behind :mod:`rigidity.mechanics.contacts` (private).

The linear program of the rigid limit and the primal active-set method for
the (strictly convex) force QP of soft unilateral contacts.  Arrays in,
arrays out; the constants are documented here and re-exported by
:mod:`rigidity.mechanics.contacts`.
"""

from __future__ import annotations

import numpy as np

from rigidity.pebble.game import decompose

from ._elastic_linalg import CHECK_RTOL, MINRES_RTOL, _acceptable, _solve_system

#: the active-set step ``p`` counts as zero when ``max |p| <= STEP_RTOL *
#: max(f)`` (the working set is then optimal for its equality QP)
STEP_RTOL = 1e-12
#: the equality QP of an active-set working set must balance the loads to
#: this relative residual (MINRES polishes a shifted solve that stalls above
#: it), so that its rounding stays far below ``STEP_RTOL``
EQP_RTOL = 1e-13
#: a contact gap ``eps - R u`` counts as closed-or-open (multiplier ``>= 0``)
#: down to ``-GAP_RTOL * (max |eps| + max |R u|)`` (rounding of ``R u``)
GAP_RTOL = 1e-11
#: the saddle-point solve of a floppy working set (:func:`augmented_qp`):
#: regularisation ``gamma = AUG_SHIFT * max(ks)`` of its displacement block ...
AUG_SHIFT = 1e-10
#: ... and at most this many refinement steps on the unregularised system
AUG_STEPS = 8


#: LP methods of :func:`rigidity.rigid_limit` (``scipy.optimize.linprog``)
LP_METHODS = ("highs-ipm", "highs-ds")


def lp_forces(R, eps, F, method="highs-ipm"):
    """``min -eps . f`` s.t. ``R^T f = -F``, ``f >= 0`` by HiGHS; returns
    ``(linprog result, method that ran)``.

    ``"highs-ipm"``: interior point then crossover (HiGHS default), so the
    answer is a basic solution; should the result have more positive forces
    than equality rows (not a vertex: crossover off or failed), the dual
    simplex ``"highs-ds"`` is run instead."""
    from scipy.optimize import linprog

    A = R.T.tocsr()
    res = linprog(-eps, A_eq=A, b_eq=-F, bounds=(0, None), method=method)
    if method == "highs-ipm" and res.status == 0 and int((res.x > 0).sum()) > A.shape[0]:
        method = "highs-ds"
        res = linprog(-eps, A_eq=A, b_eq=-F, bounds=(0, None), method=method)
    return res, method


class WorkCounter:
    """Work done by one solve: linear solves (each one sparse factorisation,
    or a MINRES run), pebble games, block and single-pivot iterations,
    interior-point iterations."""

    __slots__ = ("factorizations", "pebble_games", "block", "pivots", "fallback", "lp",
                 "escapes", "continuation", "ipm")

    def __init__(self):
        self.factorizations = self.pebble_games = self.block = self.pivots = self.escapes = 0
        self.ipm = 0
        self.continuation = False
        self.fallback = ""
        self.lp = False


class _Failed(Exception):
    def __init__(self, why, iterations):
        super().__init__(why)
        self.why = why
        self.iterations = iterations


def spanning_working_set(S, eps, n_sites, bonds, pinned):
    """``S`` plus zero-force contacts that make it span the rigidity matroid of
    all candidates (the pebble game in the order: ``S``, then the other
    contacts by decreasing overlap ``eps``, each kept if independent of its
    predecessors).  The result has no floppy mode that the full candidate
    network does not have, so the multipliers ``u`` of its equality QP are
    unique (its active bounds are linearly independent)."""
    m = bonds.shape[0]
    rest = np.flatnonzero(~S)
    order = np.concatenate([np.flatnonzero(S), rest[np.argsort(-eps[rest], kind="stable")]])
    dec = decompose((n_sites, bonds[order]), pinned=pinned, order="given")
    B = S.copy()
    B[order[dec.independent]] = True
    return B, dec.n_floppy if m else 0


def augmented_qp(RB, kB, eB, F):
    """The equality QP of a working set from its saddle-point (KKT) system,
    for floppy working sets.

    Solves ``f / kB + RB u = eB`` (the contact law) and ``RB^T f = -F``
    (equilibrium) for ``(f, u)`` by one sparse LU (SuperLU, partial
    pivoting) of the regularised matrix ``[[K^-1, RB], [RB^T, -gamma I]]``,
    ``gamma = AUG_SHIFT * max(kB)``, and iterative refinement on the
    unregularised system (at most ``AUG_STEPS`` steps, until both relative
    residuals are below ``EQP_RTOL``).  Unlike the stiffness matrix ``RB^T K
    RB`` (condition ``~ max(kB) / gamma``, whose shifted solve stalled near
    1e-8 on the floppy working sets of stiff piles at ``I >= 1e5``), the
    saddle-point matrix of stiff contacts is as well conditioned as ``RB``
    itself, and the forces come from equilibrium, not from the difference
    ``kB (eB - RB u)`` (which cancels for stiff contacts).  Along a floppy
    motion of ``RB`` (not seen by the loads when the QP is consistent) ``u``
    stays near 0 (its rounding divided by ``gamma``): called with ``eB = eps_B
    - R_B u_ref`` it keeps those components of ``u_ref``.

    Returns ``(u, f, equilibrium residual, law residual)`` (relative: to
    ``max(|RB^T| |f| + |F|)`` and to ``max |eB| + max |RB u| + max |f / kB|``),
    or ``None`` when the LU is singular or the result not finite.  Cost: one
    sparse LU of size ``|B| + N``."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    nb, N = RB.shape
    D = 1.0 / kB
    gamma = AUG_SHIFT * float(kB.max()) if nb else 1.0
    M = sp.bmat([[sp.diags(D), RB], [RB.T, -gamma * sp.identity(N)]], format="csc")
    try:
        lu = spla.splu(M)
    except RuntimeError:
        return None
    RT = RB.T.tocsr()
    absRT = abs(RT)
    f, u = np.zeros(nb), np.zeros(N)
    best = None
    for _ in range(AUG_STEPS + 1):
        r1 = eB - D * f - RB @ u
        r2 = -F - RT @ f
        s2 = float((absRT @ np.abs(f) + np.abs(F)).max()) if N else 0.0
        s1 = (float(np.abs(eB).max()) + float(np.abs(RB @ u).max())
              + float(np.abs(D * f).max())) if nb else 0.0
        rel = (float(np.abs(r2).max()) / s2 if s2 > 0 else 0.0,
               float(np.abs(r1).max()) / s1 if s1 > 0 else 0.0)
        if best is not None and max(rel) >= max(best[2:]):
            break  # refinement no longer helps
        best = (u, f) + rel
        if max(rel) <= EQP_RTOL:
            break
        x = lu.solve(np.concatenate([r1, r2]))
        if not np.all(np.isfinite(x)):
            break
        f, u = f + x[:nb], u + x[nb:]
    return best


def sub_network_qp(R, ks, eps, F, B, gauge, direct, count, polish=True):
    """The equality QP of a working set ``B`` (the elastic solve of that
    sub-network): ``(u, f_B)`` with ``f_B = ks (eps_B - R_B u)`` and
    ``R_B^T f_B = -F``.

    The direct sparse LU (trivial motions gauge-fixed by ``gauge``) when
    ``direct`` (``B`` spans: it is regular unless the positions are
    degenerate), accepted at ``CHECK_RTOL`` (refined LU: as accurate as
    ``B``'s conditioning allows); else, or if it is singular or fails its
    checks, the shifted least-norm solve, and MINRES whenever that result's
    relative residual exceeds ``EQP_RTOL`` (the shifted solve stalls near
    1e-8 on floppy lattice working sets, and its error, read as a step,
    made the method cycle); the best of the two at ``CHECK_RTOL`` otherwise.
    Before those, the saddle-point solve :func:`augmented_qp`, taken when it
    reaches ``EQP_RTOL`` (equilibrium) and ``GAP_RTOL`` (contact law), and
    compared with them at ``CHECK_RTOL`` otherwise.
    ``polish=False`` (the block phase): no MINRES, the shifted solve is
    taken at ``CHECK_RTOL`` or refused.  Returns ``(u, f_B, used_direct)``,
    or ``None`` when no solve reaches ``CHECK_RTOL`` (e.g. the loads have a
    component along a floppy motion of ``B``)."""
    RB = R[B]
    raw = None
    if direct:
        count.factorizations += 1
        try:
            raw = _solve_system(RB, ks[B], eps[B], F, gauge, "direct", MINRES_RTOL, None)
        except RuntimeError:  # exactly singular: degenerate positions
            raw = None
        if raw is not None and _acceptable(raw, CHECK_RTOL):
            # the LU with refinement is as accurate as this B allows (an ill-conditioned
            # basis may stop above EQP_RTOL, e.g. 7e-12 on a 3025-disk pile: the shifted
            # solve and MINRES then do worse)
            return raw.u, raw.f, True
    # floppy (or a refused LU): the saddle-point solve first
    count.factorizations += 1
    aug = augmented_qp(RB, ks[B], eps[B], F) if RB.shape[0] else None
    if aug is not None and aug[3] <= GAP_RTOL:
        if aug[2] <= EQP_RTOL:
            return aug[0], aug[1], False
        if aug[2] > CHECK_RTOL:
            aug = None
    else:
        aug = None
    best = None
    for method in ("shifted", "minres") if polish else ("shifted",):
        count.factorizations += 1
        raw = _solve_system(RB, ks[B], eps[B], F, [], method, MINRES_RTOL, None)
        if _acceptable(raw, CHECK_RTOL) and (
                best is None or raw.relative_residual < best.relative_residual):
            best = raw
        if best is not None and best.relative_residual <= EQP_RTOL:
            break
    if aug is not None and (best is None or aug[2] < best.relative_residual):
        return aug[0], aug[1], False
    return None if best is None else (best.u, best.f, False)


def degenerate_escape(R, ks, eps, f):
    """Leave (or certify) a degenerate point ``f`` of the force QP by a linear
    program: the steepest feasible direction

        minimise  g . d   subject to  R^T d = 0,  d_b >= 0 where f_b = 0,
                  -1 <= d <= 1,        g = f / ks - eps  (the gradient of q),

    by the HiGHS dual simplex.  A minimum ``< 0`` gives a feasible descent
    direction ``d``; the step ``t = min(-g.d / d.K^-1 d, max{t: f + t d >=
    0})`` is positive and lowers ``q`` strictly.  A minimum of 0 proves
    ``f`` optimal, and the LP's equality multipliers are the displacements
    ``u`` of its KKT conditions (``d = 0`` is optimal, so no box bound is
    binding).  Returns ``("step", f_new)`` or ``("optimal", u)``."""
    from scipy.optimize import linprog

    m = R.shape[0]
    g = f / ks - eps
    lo = np.where(f > 0, -1.0, 0.0)
    res = linprog(g, A_eq=R.T.tocsr(), b_eq=np.zeros(R.shape[1]),
                  bounds=np.stack([lo, np.ones(m)], axis=1), method="highs-ds")
    if res.status != 0:
        raise _Failed(f"the degeneracy LP failed: {res.message}", 0)
    d = np.asarray(res.x, dtype=np.float64)
    tol = GAP_RTOL * (float(np.abs(eps).max()) + float(np.abs(f / ks).max())) if m else 0.0
    if not res.fun < -tol:
        return "optimal", -np.asarray(res.eqlin.marginals, dtype=np.float64)
    curv = float(np.sum(d * d / ks))
    t = -float(g @ d) / curv if curv > 0 else np.inf
    neg = d < 0
    if neg.any():
        t = min(t, float(np.min(f[neg] / -d[neg])))
    return "step", np.maximum(f + t * d, 0.0)


class _Visited:
    """The working sets met since the forces last moved (cycling watch)."""

    def __init__(self):
        self._keys = set()

    def met(self, B):
        """Whether ``B`` was met before; remembers it."""
        key = np.packbits(B).tobytes()
        old = key in self._keys
        self._keys.add(key)
        return old

    def clear(self):
        self._keys.clear()


def active_set(R, ks, eps, F, f0, n_sites, bonds, pinned, maxiter, gauge=(), count=None):
    """Primal active-set method for ``min sum f^2 / (2 ks) - eps . f`` s.t.
    ``R^T f = -F``, ``f >= 0``, from the feasible ``f0`` (Nocedal & Wright,
    Alg. 16.3), with a spanning working set and the least-index rule.

    * The working set ``B`` (the contacts free to carry force; the others
      have the active bound ``f = 0``) starts as the support of ``f0``
      extended by zero-force contacts to span the rigidity matroid
      (:func:`spanning_working_set`).  Opening a blocking contact keeps it
      spanning (a blocking contact lies on a self stress of ``B``), closing
      one trivially, so the active bounds stay linearly independent: the
      multipliers ``(R u)_b - eps_b`` of the open contacts are unique and
      every equality QP is a regular sparse LU (``gauge``: the columns that
      fix the trivial motions of a free-standing network).  A floppy working
      set would leave ``u`` to a least-norm solve, accurate only to ~1e-8,
      whose spurious steps can make the method cycle (see the changelog).
    * Step components below ``STEP_RTOL`` times the force scale are
      rounding and count as zero (they neither block nor move).
    * Degeneracy (a zero step, or a step blocked at length 0): the open
      contact of *smallest index* with a negative multiplier closes, and
      among tied blocking contacts the one of smallest index opens (Bland's
      rule), until a step of positive length lowers the objective; otherwise
      the most negative multiplier closes (Dantzig's rule).
    * Cycling guard: a working set that recurs while ``f`` has not moved
      hands the point to :func:`degenerate_escape` (an LP that certifies
      optimality or gives a strictly descending step).  With it every
      working set is met at most once per value of the objective, which
      strictly decreases between runs: finite termination.

    Returns ``(f, u, iterations)``; raises :class:`_Failed`."""
    count = WorkCounter() if count is None else count
    m = R.shape[0]
    f = np.where(f0 > 0, f0, 0.0)
    B, floppy = spanning_working_set(f > 0, eps, n_sites, bonds, pinned)
    count.pebble_games += 1
    direct = floppy == 0  # try the LU (B spans); off after a failed LU until B grows
    gauge = list(gauge)
    escale = float(np.abs(eps).max()) if m else 0.0
    degenerate = False
    seen = _Visited()
    for it in range(maxiter + 1):
        if seen.met(B):  # a working set recurs at the same f: cycling; the LP decides
            count.escapes += 1
            what, x = degenerate_escape(R, ks, eps, f)
            if what == "optimal":
                return f, x, it
            f = x
            B, _ = spanning_working_set(f > 0, eps, n_sites, bonds, pinned)
            count.pebble_games += 1
            seen.clear()
            degenerate, direct = False, floppy == 0
            continue
        sol = sub_network_qp(R, ks, eps, F, B, gauge, direct, count)
        if sol is None:
            raise _Failed("an equality-constrained step could not be solved", it)
        u, fB, direct = sol
        p = fB - f[B]
        top = max(float(f.max()) if m else 0.0, float(np.abs(fB).max()) if fB.size else 0.0)
        p[np.abs(p) <= STEP_RTOL * top] = 0.0
        if not p.any():
            Ru = R @ u
            lam = Ru - eps  # bound multipliers of the open contacts: minus the gaps
            tol = GAP_RTOL * (escale + float(np.abs(Ru).max() if m else 0.0))
            lam[B] = np.inf
            viol = np.flatnonzero(lam < -tol)
            if viol.size == 0:
                f[B] = np.maximum(fB, 0.0)
                return f, u, it
            if it == maxiter:
                raise _Failed(f"maxiter={maxiter} reached", it)
            j = int(viol[0]) if degenerate else int(viol[np.argmin(lam[viol])])
            B[j] = True  # contact j closes
            degenerate = True
            direct = floppy == 0
            continue
        if it == maxiter:
            raise _Failed(f"maxiter={maxiter} reached", it)
        idx = np.flatnonzero(B)
        neg = np.flatnonzero(p < 0)
        alpha, block = 1.0, -1
        if neg.size:
            ratios = np.maximum(f[idx[neg]], 0.0) / -p[neg]
            k = int(np.argmin(ratios))  # the first minimum: the smallest contact index
            if ratios[k] < 1.0:
                alpha, block = float(ratios[k]), int(idx[neg[k]])
        degenerate = alpha == 0.0
        if not degenerate:
            seen.clear()
        f[idx] = np.maximum(f[idx] + alpha * p, 0.0)
        if block >= 0:
            f[block] = 0.0
            B[block] = False  # contact `block` opens
    raise AssertionError("unreachable")  # pragma: no cover


#: :class:`BasisLU`: at most this many row replacements before a new LU
BASIS_UPDATES = 20


class BasisLU:
    """Solves with the square basis matrix ``R_B`` (rows ``basic`` of ``R``,
    in that order) across simplex pivots.

    One sparse LU of ``R_B`` (SuperLU, COLAMD order); a pivot replaces the
    row at position ``p`` by row ``j`` of ``R`` as a Sherman-Morrison update
    of that LU (``R_B + e_p d^T``, ``d = R_j - R_{basic[p]}``: two solves
    and two vectors of length ``N``), refactorised after
    ``BASIS_UPDATES`` updates or when the update's pivot ``1 + d . R_B^-1
    e_p`` is below ``1e-8`` of its terms.  Every solve is refined twice
    against the current ``R_B`` itself, so the updates' rounding does not
    reach the result.  Raises ``RuntimeError`` (SuperLU's) on a singular
    basis."""

    def __init__(self, R, basic):
        self.R, self.basic = R, np.array(basic, dtype=np.int64)
        self._factor()

    def _factor(self):
        import scipy.sparse.linalg as spla

        self.RB = self.R[self.basic].tocsr()
        self.lu = spla.splu(self.RB.tocsc(), permc_spec="COLAMD")
        self.updates = []

    def _raw(self, h):
        x = self.lu.solve(h)
        for _, d, z, _, c in self.updates:
            x -= z * (float(d @ x) / c)
        return x

    def _raw_t(self, g):
        y = self.lu.solve(g, trans="T")
        for p, _, _, w, c in self.updates:
            y -= w * (y[p] / c)
        return y

    def solve(self, h):
        """``x`` with ``R_B x = h``."""
        x = self._raw(h)
        for _ in range(2):
            x += self._raw(h - self.RB @ x)
        return x

    def solve_t(self, g):
        """``x`` with ``R_B^T x = g``."""
        x = self._raw_t(g)
        for _ in range(2):
            x += self._raw_t(g - self.RB.T @ x)
        return x

    def replace(self, p, j):
        """Row ``j`` of ``R`` in place of the basic row at position ``p``."""
        d = (self.R[j] - self.R[self.basic[p]]).toarray().ravel()
        self.basic[p] = j
        if len(self.updates) < BASIS_UPDATES:
            e = np.zeros(d.size)
            e[p] = 1.0
            z = self._raw(e)
            c = 1.0 + float(d @ z)
            if abs(c) > 1e-8 * (1.0 + float(np.abs(d).sum() * np.abs(z).max())):
                self.updates.append((p, d, z, self._raw_t(d), c))
                self.RB = self.R[self.basic].tocsr()
                return
        self._factor()
