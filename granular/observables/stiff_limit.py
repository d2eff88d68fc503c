"""The stiff limit on the triangular pile: overconstraints disappear as ``I`` grows.

Links the two halves of Moukarzel (Phys. Rev. Lett. 81, 1634 (1998)): a polydisperse
triangular pile in which every site may touch all three of its lower
neighbours, with push-only contacts, loses its redundant contacts as the
grains stiffen.

The problem (one choice; each item is a parameter or stated here)
------------------------------------------------------------------
* **Candidates**: :class:`~granular.TriangularPile` ``(H, width,
  overconstraint=1.0)``: every pile site has its V, LL and LR lower bonds;
  the floor (layer -1) is pinned, the sides periodic.
* **Mismatch**: ``dR`` is the polydispersity (``polydispersity=``; ``dR=`` is
  its old spelling, accepted): diameters uniform in ``[1 - dR, 1 + dR]``, i.e.
  radii ``r_i = (1 + dR u_i) / 2`` with ``u_i`` uniform in
  ``[-1, 1]`` (floor sites too), on the lattice positions, so
  ``eps_b = r_i + r_j - |x_i - x_j| = dR (u_i + u_j) / 2`` (overlap > 0, gap
  < 0).  Positions are *not* perturbed: the geometry stays the model's
  lattice and the radii are the only disorder, as in the paper's argument
  (self stresses ``~ lambda k eps``).  Genericity is checked, not assumed:
  the rigid limit must have no redundant contact (it has none on every
  sample we ran; see the tests).
* **Loads**: unit weights ``w = 1`` (downward) on every pile site (the
  paper's ``W``; here ``W`` is the pile's width).
* **Contacts**: :func:`rigidity.solve_unilateral` with stiffness ``k = 1``
  at scale ``lambda``; :func:`rigidity.rigid_limit` for ``lambda = inf``.
* **Isostaticity parameter**: ``I = lambda k dR / (w H)``: a typical self
  stress (``lambda k dR``) over the load force scale at the bottom of the
  pile (``w H``: a column of H unit weights).  So ``lambda = I w H / (k dR)``.
* **Overconstraint density**: ``O_v = n_redundant / N`` with ``N = H W``
  pile sites (``W`` the width) and ``n_redundant`` the redundant active contacts of the
  pebble game (:attr:`rigidity.ContactState.n_redundant`, floor pinned).
  Also reported: ``(n_active - 2 N) / N``, which equals ``O_v`` when the
  active network has no floppy mode (``n_floppy = 0``; a site that lost
  all but one contact is a floppy mode).

Small-displacement model (:mod:`rigidity.mechanics.contacts`): at small ``I`` the
overlaps are much larger than ``dR`` and the low-``I`` end is formal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granular.model.pile import TriangularPile
from rigidity import rigid_limit, solve_unilateral
from rigidity.exceptions import InvalidNetworkError

from .._validation import check_pile_size, resolve_alias

__all__ = ["StiffPileResult", "stiff_pile_problem", "overconstraint_density",
           "overconstraint_sweep"]


@dataclass(frozen=True)
class StiffPileResult:
    """One contact state of the stiff pile.

    Attributes
    ----------
    I, scale : float
        ``I = lambda k dR / (w H)`` and ``lambda`` (``inf``: rigid limit).
    H, width, n_sites : int
        ``n_sites = N = H width`` pile sites (floor excluded).
    dR : float
    seed : int or None
    n_candidates, n_active, n_redundant, n_floppy : int
        Candidate contacts ``3 N``, active ones, redundant active ones
        (pebble game) and internal floppy modes of the active network.
    O_v : float
        ``n_redundant / N``.
    excess : float
        ``(n_active - 2 N) / N`` (``= O_v - n_floppy / N``).
    relative_residual : float
        Equilibrium residual of the contact state.
    method : str
        :attr:`rigidity.ContactState.method`: what
        :func:`rigidity.solve_unilateral` ran (e.g. ``"ipm+polish"``,
        ``"warm+block"``), or the LP of the rigid limit (``"ipm+vertex"``;
        ``"ipm+highs-ipm"`` if the interior point's basis failed its check).
    """

    I: float
    scale: float
    H: int
    width: int
    n_sites: int
    dR: float
    seed: object
    n_candidates: int
    n_active: int
    n_redundant: int
    n_floppy: int
    O_v: float
    excess: float
    relative_residual: float
    method: str


def _check(dR, I_values):
    if not (isinstance(dR, (int, float)) and math.isfinite(dR) and 0 < dR < 1):
        raise InvalidNetworkError(f"dR must be a number in (0, 1) (radii > 0); got {dR!r}")
    out = []
    for I in I_values:
        if not (isinstance(I, (int, float, np.floating, np.integer)) and I > 0
                and not math.isnan(I)):
            raise InvalidNetworkError(f"I must be a number > 0 (inf: rigid limit); got {I!r}")
        out.append(float(I))
    return out


def stiff_pile_problem(H, width=None, polydispersity=None, seed=None, *, dR=None):
    """The candidate network, mismatches and loads of the stiff pile.

    Returns ``(pile, radii, mismatch, loads)``: the ``overconstraint=1`` pile
    (its :meth:`~granular.TriangularPile.network` is the candidate network),
    the radii of all ``(H + 1) W`` sites (floor included), the overlaps
    ``eps_b = r_i + r_j - 1 = dR (u_i + u_j) / 2`` and the unit weights
    (module docstring).  ``seed`` draws the pile's choices and, from a spawned
    stream, the radii.

    Examples
    --------
    >>> from granular.observables.stiff_limit import stiff_pile_problem
    >>> pile, r, eps, F = stiff_pile_problem(4, dR=0.1, seed=0)
    >>> eps.shape, F.shape, bool(abs(eps).max() <= 0.1)
    ((48,), (20, 2), True)
    """
    H, W = check_pile_size(H, width)
    dR = resolve_alias(polydispersity, dR, "polydispersity", "dR", 0.1)
    _check(dR, [])
    rng = np.random.default_rng(seed)
    pile = TriangularPile(H, W, overconstraint=1.0, seed=rng.spawn(1)[0])
    u = rng.uniform(-1.0, 1.0, pile.n_sites)
    r = 0.5 * (1.0 + dR * u)
    b = pile.bonds()
    eps = r[b[:, 0]] + r[b[:, 1]] - 1.0   # lattice bonds have unit length
    F = pile.loads()  # unit weights
    return pile, r, eps, F


def _result(st, I, scale, pile, dR, seed):
    N = pile.H * pile.width
    na = int(st.active.sum())
    return StiffPileResult(I, scale, pile.H, pile.width, N, float(dR), seed, pile.n_bonds, na,
                           int(st.n_redundant), int(st.decomposition.n_floppy),
                           st.n_redundant / N, (na - 2 * N) / N,
                           float(st.relative_residual), st.method)


def overconstraint_sweep(H, I_values, width=None, polydispersity=None, seed=None, *, maxiter=None,
                         dR=None):
    """:func:`overconstraint_density` at several ``I`` on one sample.

    ``maxiter``: active-set iteration guard of :func:`rigidity.solve_unilateral`,
    default ``50 + 20 n_candidates`` (its own default, ``50 + 4 n_bonds``, is
    too small here: from the LP vertex at small ``I`` about 5 steps per
    candidate are needed, e.g. 3730 for H = 16 at I = 1e-3).

    Returns a tuple of :class:`StiffPileResult`, in the order of
    ``I_values`` (``inf`` allowed: the rigid limit).  Cost: one
    :func:`rigidity.solve_unilateral` per finite ``I``, each warm-started
    from the previous one (block method; at ``I >~ 3`` its safeguard, the
    single-pivot active-set method, does most of the work, one sparse
    factorisation per step) and one LP for ``inf``.  The 10-point sweep of
    ``examples/stiff_pile.py``: 9-22 s per sample at H = W = 16 and
    110-185 s at H = 24 on a 2-core machine running a second job.

    Examples
    --------
    >>> from granular.observables.stiff_limit import overconstraint_sweep
    >>> lo, hi = overconstraint_sweep(6, [1e-3, float("inf")], seed=2)
    >>> bool(lo.O_v > 0.5), hi.O_v, hi.method
    (True, 0.0, 'ipm+vertex')
    """
    H, W = check_pile_size(H, width)
    dR = resolve_alias(polydispersity, dR, "polydispersity", "dR", 0.1)
    Is = _check(dR, I_values)
    pile, _, eps, F = stiff_pile_problem(H, W, dR, seed)
    net = pile.network()
    if maxiter is None:
        maxiter = 50 + 20 * pile.n_bonds
    out = []
    prev = None  # warm start: the contact state at the previous finite I
    for I in Is:
        if math.isinf(I):
            st = rigid_limit(net, eps, F)
            lam = math.inf
        else:
            lam = I * 1.0 * H / (1.0 * dR)   # lambda = I w H / (k dR), w = k = 1
            st = solve_unilateral(net, 1.0, eps, F, lam, maxiter=maxiter, initial=prev)
            prev = st
        out.append(_result(st, I, lam, pile, dR, seed))
    return tuple(out)


def overconstraint_density(H, width=None, I=1.0, polydispersity=None, seed=None, *,
                           dR=None) -> StiffPileResult:
    """Density of redundant active contacts ``O_v(I)`` of a stiff pile.

    Parameters
    ----------
    H : int
        Layers (>= 1).
    width : int, optional
        Even, >= 4; default ``H`` rounded up to even.
    I : float, default 1.0
        ``I = lambda k dR / (w H)`` (> 0; ``inf``: the rigid limit, an LP).
    polydispersity : float, default 0.1
        ``dR`` (the old spelling, accepted), in ``(0, 1)``: radii ``(1 + dR u) / 2``, ``u ~
        U[-1, 1]``.
    seed : int, optional

    Returns
    -------
    StiffPileResult
        Exact counts (pebble game on the active contacts; the active set is
        decided by the solver's forces: ``f > 0`` for the active-set QP,
        ``f > 1e-9`` times the force scale for the LP).

    Examples
    --------
    >>> from granular.observables.stiff_limit import overconstraint_density
    >>> r = overconstraint_density(6, I=float("inf"), seed=1)
    >>> r.n_redundant, r.n_candidates, bool(r.relative_residual < 1e-9)
    (0, 108, True)
    """
    return overconstraint_sweep(H, [I], width, polydispersity, seed, dR=dR)[0]
