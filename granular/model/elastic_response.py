"""Induced displacements of overconstrained piles, solved only where needed.

Stretching one bond ``b`` of an overconstrained pile (``O_v > 0``) by ``dl``
changes the lengths of the bonds overconstrained together with ``b`` only;
every other bond keeps its length and the sites follow kinematically.
:class:`LocalSolver` uses the pebble-game decomposition
(:func:`rigidity.decompose`) to solve the elastic problem on ``b``'s
overconstrained region alone, then gets the displacements of every site from
one sparse solve with a basis of the rigidity matrix.

Theory
------
Conventions of :mod:`rigidity.mechanics.elastic`: extensions ``R u``, forces ``f =
k (eps - R u)`` (compression positive), and stretching ``b`` by ``dl`` is the
mismatch ``eps = dl e_b``.  With no loads, equilibrium ``R^T f = 0`` says
``f`` is a self-stress: ``f`` lies in ``S``, the left null space of ``R``,
and ``eps - f / k`` lies in ``col(R) = S^perp``.

1. *Self-stresses split along the matroid components.*  The pebble game
   splits the bonds into the components ``Q`` of the generic rigidity
   matroid: the maximal overconstrained regions
   (``Decomposition.bond_region``) and the coloops (isostatic bonds).  The
   self-stresses supported in ``Q``, ``S_Q``, have dimension ``|Q| -
   rank(Q) >= |Q| - rank_gen(Q)`` at the actual positions; summed over
   ``Q`` the right side is ``m - rank_gen = m - rank = dim S`` because the
   actual rank is the generic one here (the isostatic sub-network is a
   basis, see 3).  The ``S_Q`` have disjoint supports, so ``S`` is their
   direct sum, also on the non-generic perfect lattice.
2. *The forces live on b's region.*  Write ``f = sum_Q f_Q``.  For ``s`` in
   ``S_Q``, ``s . (eps - f / k) = 0`` involves only the bonds of ``Q`` (``K``
   is diagonal), so for every ``Q`` not holding ``b`` it reads ``s . f_Q / k
   = 0`` for all ``s`` in ``S_Q``, i.e. ``f_Q = 0``.  If ``b`` is a coloop
   (``S`` vanishes on ``b``), ``f = 0`` everywhere.  Otherwise ``f`` is the
   force of the elastic problem restricted to the bonds of ``b``'s region
   ``Q`` (its sites, the floor pinned): the same two conditions, written
   with ``R_Q``, whose left null space is ``S_Q``.  This is the paper's
   "bonds not overconstrained with respect to b' do not change their
   lengths".
3. *Kinematics.*  The extensions are then known everywhere: ``ext = eps -
   f / k`` on ``Q`` and 0 elsewhere (``ext = dl e_b`` for a coloop).  They
   lie in ``col(R)``, so any basis ``B`` of rows determines ``u`` by ``R_B u
   = ext_B``.  The basis used is the isostatic sub-network (each site's two
   S/R/L bonds, the extra third bonds left out): its rows are
   block-triangular in the top-down order with non-singular 2 x 2 blocks
   (two different bond directions per site), so ``R_B`` is invertible at
   the actual positions, unlike a generic basis chosen by the pebble game,
   which can be singular on the lattice.  A coloop is in every basis, in
   particular in ``B``.  In practice, when ``Q`` is held in place by the
   floor, the region solve already gives ``u`` on ``Q``'s sites, and only
   the other sites ``U`` are solved, from the basis rows outside ``Q``
   (``B \\ Q`` has ``2 |U|`` rows, ``R_B`` is block-triangular in ``(Q,
   U)``, so ``R_{B\\Q, U}`` is invertible): propagating ``ext_B`` from the
   floor through ``Q`` with ``R_B`` would amplify its rounding errors by the
   exponential growth of the isostatic responses (a residual ~1e-6 at
   H = 256).  A coloop, or a region not held by the floor, uses ``R_B``.

The solver checks ``R u = ext`` on every bond after the solve (the bonds
outside ``B`` included) and raises :class:`rigidity.exceptions.RigidityError`
if it fails, so a wrong premise cannot go unnoticed.

Cost: the decomposition (one pebble game), the LU factor of ``R_B`` and the
factor of each region's stiffness matrix are computed once per pile (the
factors on first use) and shared by all responses; a response is then two
back-substitutions and a few sparse products.  On the lattice at ``O_v = 0.05`` one region
holds ~95% of the bonds at H >= 64, so the saving is the shared
factorization rather than a smaller system (``benchmarks/``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from rigidity import Network, decompose, rigidity_matrix, solve_elastic
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, RigidityError

__all__ = ["LocalResponse", "LocalSolver", "CHECK_RTOL"]

CHECK_RTOL = 1e-8
"""Relative tolerance of the check ``R u = ext`` (scale: ``max(|dl|, max|u|)``)."""


@dataclass(frozen=True, repr=False, eq=False)
class LocalResponse:
    """Result of :meth:`LocalSolver.solve` (arrays read-only).

    Attributes
    ----------
    bond : int
        The stretched bond.
    dl : float
        The stretch.
    region : int
        ``Decomposition.bond_region`` of ``bond`` (-1: isostatic, a coloop).
    region_bonds : ndarray of int
        Bonds whose length changed by the elastic solve (the region; just
        ``[bond]`` for a coloop).
    displacements : ndarray, shape (n_sites, 2)
        Physical displacement of every site (0 on the floor).
    forces : ndarray, shape (n_bonds,)
        Induced bond forces (compression positive), 0 outside the region.
    extensions : ndarray, shape (n_bonds,)
        ``R u``, the change of length of every bond.
    residual : float
        ``max |R u - ext|`` of the kinematic solve.
    """

    bond: int
    dl: float
    region: int
    region_bonds: np.ndarray
    displacements: np.ndarray
    forces: np.ndarray
    extensions: np.ndarray
    residual: float

    def __repr__(self):
        return (f"LocalResponse(bond={self.bond}, region={self.region}, "
                f"region_size={self.region_bonds.size}, residual={self.residual:.3g})")


class LocalSolver:
    """Responses of an overconstrained network to one stretched bond.

    Parameters
    ----------
    network : rigidity.Network
        Pinned sites fixed; must be rigid (no floppy mode).
    basis : array_like of int
        Indices of ``2 n_free`` bonds whose rows of the rigidity matrix are
        invertible at the actual positions (for a pile: the isostatic
        sub-network, see :meth:`granular.TriangularPile.local_solver`).
    stiffness : float or array_like, shape (n_bonds,), default 1.0
    decomposition : rigidity.Decomposition, optional
        Of ``network`` (computed if not given).

    Raises
    ------
    InvalidNetworkError
        Wrong basis size or stiffness, or a floppy network.
    RigidityError
        ``R_B`` singular.

    Notes
    -----
    See the module docstring for the method and its justification.  Setup
    (decomposition, sparse LU of ``R_B``) is done here; each region's
    stiffness matrix is factored on its first use.  The decomposition is the
    only pebble game played: whether a region is held in place by the floor
    follows from its rank in it (its independent bonds).

    Examples
    --------
    >>> import numpy as np
    >>> from granular import TriangularPile
    >>> pile = TriangularPile(6, overconstraint=0.3, seed=2)
    >>> solver = pile.local_solver()
    >>> r = solver.solve(0)
    >>> r.residual < 1e-10, bool(np.all(r.forces[solver.decomposition.bond_region
    ...                                       != r.region] == 0))
    (True, True)
    """

    def __init__(self, network, basis, stiffness=1.0, *, decomposition=None):
        self.network = network
        m = network.n_bonds
        k = np.broadcast_to(np.asarray(stiffness, dtype=float), (m,)).copy()
        if not (np.all(np.isfinite(k)) and np.all(k > 0)):
            raise InvalidNetworkError("stiffness must be finite and > 0")
        self.stiffness = _ro(k)
        self.decomposition = decompose(network) if decomposition is None else decomposition
        if self.decomposition.n_floppy != 0 or self.decomposition.n_trivial != 0:
            raise InvalidNetworkError(
                f"LocalSolver needs a rigid pinned network; n_floppy="
                f"{self.decomposition.n_floppy}, n_trivial={self.decomposition.n_trivial}")
        R, free = rigidity_matrix(network)
        self._R = R.tocsr()
        self._free = free
        basis = np.asarray(basis, dtype=np.int64)
        if basis.shape != (R.shape[1],):
            raise InvalidNetworkError(
                f"basis must hold 2 n_free = {R.shape[1]} bonds; got shape {basis.shape}")
        self.basis = _ro(basis)
        self._in_basis = np.zeros(m, dtype=bool)
        self._in_basis[basis] = True
        try:
            self._lu_B = spla.splu(self._R[basis].tocsc(), permc_spec="COLAMD")
        except RuntimeError as err:  # "Factor is exactly singular"
            raise RigidityError(f"the basis rows are singular: {err}") from err
        reg = self.decomposition.bond_region
        order = np.argsort(reg, kind="stable")
        counts = np.bincount(reg[reg >= 0], minlength=self.decomposition.n_regions)
        start = int((reg < 0).sum())
        ptr = np.concatenate([[0], np.cumsum(counts)]) + start
        self._region_ptr, self._region_order = ptr, order
        # rank of each region: the independent bonds of the game are a basis
        # of the matroid, a direct sum of its components (the regions), so
        # they hold a basis of every region
        self._region_rank = np.bincount(reg[self.decomposition.independent & (reg >= 0)],
                                        minlength=self.decomposition.n_regions)
        self._region_cache = {}

    def region_bonds(self, region) -> np.ndarray:
        """Bonds of overconstrained region ``region`` (increasing order)."""
        p = self._region_ptr
        return np.sort(self._region_order[p[region]:p[region + 1]])

    def _region_system(self, q):
        """Cached per region: its bonds, ``R_Q`` (on the columns it touches),
        the factor of ``R_Q^T K_Q R_Q`` and of the basis rows outside ``Q``
        on the other columns, or None for both when ``Q`` is not held in
        place by the floor (then the region's sites are also returned)."""
        if q not in self._region_cache:
            net = self.network
            bonds = self.region_bonds(q)
            RQ = self._R[bonds].tocsc()
            cols = np.flatnonzero(np.diff(RQ.indptr))
            RQ = RQ[:, cols].tocsr()
            sites = np.unique(net.bonds[bonds])
            n_free = int(sites.size - net.is_pinned[sites].sum())
            lu = lu_out = None
            rows_out = cols_out = R_out_Q = None
            if self._held_by_floor(q, sites, n_free) and cols.size == 2 * n_free:
                A = (RQ.T @ sp.diags(self.stiffness[bonds]) @ RQ).tocsc()
                lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                               options={"SymmetricMode": True})
                in_q = np.zeros(self._R.shape[1], dtype=bool)
                in_q[cols] = True
                rows_out = self.basis[self.decomposition.bond_region[self.basis] != q]
                cols_out = np.flatnonzero(~in_q)
                Rrows = self._R[rows_out].tocsc()
                R_out_Q = Rrows[:, cols].tocsr()
                if cols_out.size:
                    lu_out = spla.splu(Rrows[:, cols_out].tocsc(), permc_spec="COLAMD")
            self._region_cache[q] = (bonds, RQ, cols, lu, lu_out, rows_out, cols_out,
                                     R_out_Q, sites)
        return self._region_cache[q]

    def _held_by_floor(self, q, sites, n_free):
        """Whether region ``q`` alone (its bonds and ``sites``, the pinned
        ones fixed) is rigid: it touches a pinned site and its rank is ``2
        n_free``.  The rank of a set of bonds does not depend on the bonds
        outside it, so the region's rank in the whole game is its rank as a
        sub-network (:attr:`_region_rank`, no second pebble game); without a
        pinned site the rank is at most ``2 n_free - 3``."""
        return (bool(self.network.is_pinned[sites].any())
                and int(self._region_rank[q]) == 2 * n_free)

    def _region_solve(self, q, b, dl):
        """Forces on region ``q`` and, when it is held by the floor, the
        displacement vector (all free columns); else None."""
        bonds, RQ, cols, lu, lu_out, rows_out, cols_out, R_out_Q, sites = \
            self._region_system(q)
        kQ = self.stiffness[bonds]
        epsQ = np.zeros(bonds.size)
        epsQ[np.searchsorted(bonds, b)] = dl
        if lu is None:
            # not held in place by the floor: let solve_elastic fix the gauge
            net = self.network
            subnet = Network(net.positions[sites], np.searchsorted(sites, net.bonds[bonds]),
                             pinned=np.flatnonzero(net.is_pinned[sites]), box=net.box)
            return bonds, solve_elastic(subnet, kQ, mismatch=epsQ).forces, None
        uQ = lu.solve(RQ.T @ (kQ * epsQ))
        u = np.zeros(self._R.shape[1])
        u[cols] = uQ
        if cols_out.size:
            # basis rows outside Q keep their length: R_{B\Q,U} u_U = -R_{B\Q,Q} u_Q
            u[cols_out] = lu_out.solve(-(R_out_Q @ uQ))
        return bonds, kQ * (epsQ - RQ @ uQ), u

    def solve(self, bond, dl=1.0) -> LocalResponse:
        """Response to stretching ``bond`` by ``dl`` (rest length + ``dl``).

        Parameters
        ----------
        bond : int
        dl : float, default 1.0

        Returns
        -------
        LocalResponse

        Raises
        ------
        InvalidNetworkError
            ``bond`` out of range or ``dl`` not finite.
        RigidityError
            A coloop outside the basis, or the check ``R u = ext`` failed.
        """
        m = self.network.n_bonds
        if not (isinstance(bond, (int, np.integer)) and 0 <= bond < m):
            raise InvalidNetworkError(f"bond must be an integer in [0, {m}); got {bond!r}")
        if not (isinstance(dl, (int, float)) and math.isfinite(dl)):
            raise InvalidNetworkError(f"dl must be a finite number; got {dl!r}")
        b, dl = int(bond), float(dl)
        q = int(self.decomposition.bond_region[b])
        forces = np.zeros(m)
        ext = np.zeros(m)
        if q < 0:
            if not self._in_basis[b]:
                raise RigidityError(f"bond {b} is isostatic (a coloop) but not in the basis")
            bonds = np.array([b], dtype=np.int64)
            ext[b] = dl
        else:
            bonds, fQ, u = self._region_solve(q, b, dl)
            forces[bonds] = fQ
            ext[bonds] = -fQ / self.stiffness[bonds]
            ext[b] += dl
        if q < 0 or u is None:
            u = self._lu_B.solve(ext[self.basis])
        got = self._R @ u
        resid = float(np.abs(got - ext).max()) if m else 0.0
        scale = max(abs(dl), float(np.abs(u).max()) if u.size else 0.0, 1e-300)
        if not resid <= CHECK_RTOL * scale:
            raise RigidityError(
                f"kinematic check failed for bond {b}: max |R u - ext| = {resid:.3g} "
                f"(scale {scale:.3g}); the decomposition premise does not hold here")
        disp = np.zeros((self.network.n_sites, 2))
        disp[self._free] = u.reshape(-1, 2)
        return LocalResponse(bond=b, dl=dl, region=q, region_bonds=_ro(bonds),
                             displacements=_ro(disp), forces=_ro(forces),
                             extensions=_ro(got), residual=resid)
