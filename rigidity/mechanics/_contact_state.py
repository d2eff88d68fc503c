"""The contact state and the rigid-limit LP shared by :mod:`rigidity.mechanics.contacts`
(private): :class:`ContactState`, the set-up of a contact problem, the state
built from forces and displacements, and the LP call with its diagnostics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rigidity._validation import validate_loads, validate_mismatch
from rigidity.exceptions import ConvergenceError, FloppyNetworkError, InvalidNetworkError
from rigidity.pebble.decomposition import Decomposition
from rigidity.pebble.game import decompose

from ._contact_linalg import lp_forces
from ._elastic_linalg import _columns, _matrix, _unit_vectors
from .elastic import _check_network, _ro

#: :func:`rigid_limit`: a contact is active when its force exceeds this
#: times the force scale (largest load or force)
ACTIVE_RTOL = 1e-9


@dataclass(frozen=True, repr=False, eq=False)
class ContactState:
    """Result of :func:`solve_unilateral` and :func:`rigid_limit` (arrays are
    read-only).

    Attributes
    ----------
    active : ndarray of bool, shape (n_bonds,)
        Candidate contacts that carry a force.
    forces : ndarray, shape (n_bonds,)
        Contact forces, ``>= 0`` (compression), zero where inactive.
    displacements : ndarray, shape (n_sites, 2)
        Displacements of the sites (zero on pinned sites); one solution among
        many when the active network is floppy (the forces are unique).
    gaps : ndarray, shape (n_bonds,)
        ``eps - R u``: the overlap after the displacements.  Soft contacts:
        ``forces / (scale k)`` on active contacts, ``<= 0`` on inactive ones.
        Rigid limit: ``<= 0`` everywhere (no interpenetration, up to
        rounding), ``0`` on active contacts.
    decomposition : Decomposition
        :func:`~rigidity.decompose` of the active contacts (same sites and
        pinned sites).
    n_redundant : int
        ``decomposition.n_redundant``: redundant active contacts.
    scale : float
        The stiffness scale (``inf`` for :func:`rigid_limit`).
    iterations : int
        Active-set steps (unilateral: block and single-pivot steps added)
        or LP iterations (rigid limit: simplex, or interior point without
        its crossover iterations).
    method : str
        ``"primal-dual-active-set"`` (block method converged),
        ``"primal-dual-active-set+continuation"`` (after a warm start from
        softer grains), ``"...+active-set"`` (its safeguard ran the
        single-pivot method), ``"active-set"`` (single pivots only),
        ``"highs-ipm"`` or ``"highs-ds"`` (rigid limit: the LP method that ran),
        or for the interior-point defaults ``"ipm+normal+polish"`` /
        ``"ipm+normal+block"`` (the normal-equation interior point's contacts,
        exact at once / after block iterations), ``"ipm+polish"`` /
        ``"ipm+block[+continuation][+active-set]"`` (Clarabel's),
        ``"warm+block"`` (from ``initial=``), ``"ipm+vertex"`` and
        ``"ipm+highs-..."`` (rigid limit); see :func:`rigidity.solve_unilateral`
        and :func:`rigidity.rigid_limit`.
    residual, relative_residual : float
        ``max |R^T f + F|`` on the free coordinates, and divided by
        ``max(|F| + |R|^T |f|)``.
    complementarity : float
        ``max_b |f_b h_b|`` with ``h = gaps - forces / (scale k)`` the gap
        left once the contact's own compliance is removed (``h = gaps`` in
        the rigid limit): zero for an exact solution (``f >= 0``, ``h <= 0``,
        ``f h = 0``).
    factorizations : int
        Linear solves of sub-networks (each a sparse factorisation, or a
        MINRES run) made by :func:`solve_unilateral` (0 for the rigid limit).
    pebble_games : int
        Pebble games it ran (the active-set method plays one to extend its
        first working set to a spanning one, and one after each
        ``degeneracy_lps`` LP; the block phase plays none; the decomposition
        of the result not counted).
    used_lp : bool
        Whether it solved the rigid-limit LP (phase 1 of ``"active-set"``,
        or the safeguard of the block method); True for :func:`rigid_limit`.
    degeneracy_lps : int
        Linear programs solved by the active-set method because a working set
        recurred at a degenerate point (cycling; see
        :func:`solve_unilateral`); 0 in every run we have seen.
    ipm_iterations : int
        Interior-point (Clarabel) iterations of the default methods
        (``method`` starting with ``"ipm"``), not counted in ``iterations``.
    ties : ndarray of bool, shape (n_bonds,), or None
        :func:`solve_unilateral`: contacts whose state is a roundoff tie,
        both members of the complementary pair within the KKT test's
        tolerances times ``TIE_FACTOR = 10``: force ``<= 10 STEP_RTOL``
        times the force scale and gap ``h = gaps - forces / (scale k) >=
        -10 GAP_RTOL (max |eps| + max |R u|)``.  Either state passes the
        test there, so the one reported is not decided by the physics
        (the forces are, to that tolerance).  ``None`` for
        :func:`rigid_limit`.
    """

    active: np.ndarray
    forces: np.ndarray
    displacements: np.ndarray
    gaps: np.ndarray
    decomposition: Decomposition
    n_redundant: int
    scale: float
    iterations: int
    method: str
    residual: float
    relative_residual: float
    complementarity: float
    factorizations: int = 0
    pebble_games: int = 0
    used_lp: bool = True
    degeneracy_lps: int = 0
    ipm_iterations: int = 0
    ties: np.ndarray | None = None

    @property
    def n_ties(self) -> int:
        """Number of roundoff ties (``ties.sum()``; 0 when ``ties`` is None)."""
        return 0 if self.ties is None else int(self.ties.sum())

    def __repr__(self):
        return (
            f"ContactState(n_bonds={self.forces.shape[0]}, "
            f"n_active={int(self.active.sum())}, n_redundant={self.n_redundant}, "
            f"scale={self.scale:.3g}, method={self.method!r}, "
            f"iterations={self.iterations}, relative_residual={self.relative_residual:.3g}, "
            f"complementarity={self.complementarity:.3g}"
            + (f", n_ties={self.n_ties})" if self.ties is not None else ")")
        )


def _setup(network, mismatch, loads):
    _check_network(network)
    eps = validate_mismatch(mismatch, network.n_bonds)
    F_all = validate_loads(loads, network.n_sites)
    col_of, free = _columns(network.is_pinned)
    R = _matrix(_unit_vectors(network.bond_vectors()), network.bonds, col_of, free.shape[0])
    return eps, F_all, free, R


def _state(network, R, free, eps, F_all, f, u, ks_inv, iterations, method, scale, work=None,
           ipm_iterations=0, ties=None):
    n = network.n_sites
    F = F_all[free].reshape(-1)
    gaps = eps - R @ u
    r = R.T @ f + F
    res = float(np.abs(r).max()) if r.size else 0.0
    s = float((abs(R.T) @ np.abs(f) + np.abs(F)).max()) if r.size else 0.0
    active = f > 0
    h = gaps - f * ks_inv
    comp = float(np.abs(f * h).max()) if f.size else 0.0
    dec = decompose((n, network.bonds[active]), pinned=network.pinned)
    disp = np.zeros((n, 2))
    disp[free] = u.reshape(-1, 2)
    return ContactState(
        active=_ro(active), forces=_ro(f), displacements=_ro(disp), gaps=_ro(gaps),
        decomposition=dec, n_redundant=int(dec.n_redundant), scale=float(scale),
        iterations=int(iterations), method=method, residual=res,
        relative_residual=res / s if s > 0 else 0.0, complementarity=comp,
        **({} if work is None else dict(factorizations=work.factorizations,
                                        pebble_games=work.pebble_games, used_lp=work.lp,
                                        degeneracy_lps=work.escapes)),
        ipm_iterations=int(ipm_iterations if work is None else work.ipm),
        ties=None if ties is None else _ro(np.asarray(ties, dtype=bool)),
    )


def _check_pinned_overlap(network, eps):
    pin = network.is_pinned
    m = network.n_bonds
    both = pin[network.bonds[:, 0]] & pin[network.bonds[:, 1]] if m else pin[:0]
    stuck = np.flatnonzero(both & (eps > 0))
    if stuck.size:
        b = int(stuck[0])
        raise InvalidNetworkError(
            f"bond {b} joins two pinned sites {network.bonds[b].tolist()} with overlap "
            f"{eps[b]:g} > 0: rigid grains cannot remove it (no rigid limit)")


def _lp(network, R, eps, F, method="highs-ipm"):
    """The rigid-limit LP: forces, displacements (dual), LP iterations, the
    method that ran."""
    m = network.n_bonds
    pin = network.is_pinned
    _check_pinned_overlap(network, eps)
    if F.size == 0:
        return np.zeros(m), np.zeros(0), 0, method
    res, method = lp_forces(R, eps, F, method)
    if res.status == 2:
        deg = np.bincount(network.bonds.reshape(-1), minlength=network.n_sites)
        free = np.flatnonzero(~pin)
        Fs = F.reshape(-1, 2)
        lonely = free[(deg[free] == 0) & np.any(Fs != 0, axis=1)]
        extra = f"; sites {lonely[:8].tolist()} are loaded but have no candidate contact" \
            if lonely.size else ""
        raise FloppyNetworkError(
            "no compressive contact forces balance the loads (the linear program is "
            "infeasible): some loaded grains cannot be supported by pushes of their "
            "candidate contacts" + ("" if network.pinned.size else
                                     " (or the loads have a net force or torque)") + extra)
    if res.status == 3:
        raise InvalidNetworkError(
            "the rigid limit does not exist: the overlapping contacts carry a "
            "compressive self stress, so no displacement removes every overlap "
            "(linear program unbounded)")
    if res.status != 0:
        raise ConvergenceError(f"linprog failed: {res.message}")
    f = np.asarray(res.x, dtype=np.float64)
    u = -np.asarray(res.eqlin.marginals, dtype=np.float64)
    return f, u, int(res.nit), method
