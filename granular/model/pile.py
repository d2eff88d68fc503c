"""The triangular pile of Moukarzel (1998): isostatic (and overconstrained)
contact networks built top-down, their forces under gravity, and the
displacements induced by stretching one bond.

Conventions (shared/reference/pile-model.md; each is a parameter or stated here)
-------------------------------------------------------------------------------
* **Geometry** (``geometry="lattice"``): unit disks on a triangular lattice
  with one bond family vertical.  Column ``c = 0 .. W-1`` at ``x = c sqrt(3)/2``,
  half-level ``t = 0 .. 2H-1`` at ``y = t / 2``; a site exists where
  ``t = c (mod 2)``.  Lower neighbours of ``(t, c)``: ``V = (t-2, c)``,
  ``LL = (t-1, c-1)``, ``LR = (t-1, c+1)``, columns periodic (``W`` even, at
  least 4).
* **Site indices**: layer ``k`` is the half-levels ``{2k, 2k+1}``; site
  ``(t, c)`` is ``i = (t // 2) W + c``.  The ``W`` floor sites (the lattice
  points with ``t < 0`` that lattice bonds reach: ``t = -2`` for even ``c``,
  ``t = -1`` for odd ``c``) follow as ``H W + c``; they form layer ``-1``
  and are pinned.  Every per-site array has ``(H + 1) W`` entries, pile
  sites first.
* **Configurations** (:attr:`TriangularPile.config`): ``0 = S = {LL, LR}``,
  ``1 = R = {V, LR}``, ``2 = L = {V, LL}`` (-1 on the floor).  Built
  top-down; a site's load is its weight plus the pushes of the bonds resting
  on it.  With probability ``p_S`` the site is S, otherwise R if the load's
  ``F_x > 0``, L if ``F_x < 0`` and a fair coin if ``F_x == 0`` exactly.  One
  uniform ``u_i`` per site decides both (S if ``u_i < p_S``; the coin is R if
  ``u_i < p_S + (1 - p_S)/2``), drawn from ``numpy.random.default_rng(seed)``
  in site order.
* **Bonds**: ``(upper, lower)`` pairs, in site order and, within a site, in
  the order V, LL, LR.  For ``overconstraint = 0`` site ``i`` owns bonds
  ``2i, 2i + 1``.
* **Overconstraints**: after the isostatic choice, each site also keeps its
  third lower bond with probability ``overconstraint`` (a second uniform
  array, drawn after the first).  The S/R/L choice is made with the forces
  of the isostatic sub-network (:attr:`TriangularPile.choice_forces`); the
  forces of the overconstrained pile come from :func:`rigidity.solve_elastic`
  (stiffness ``stiffness``).
* **Scaled coordinates**: ``X = x / (sqrt(3)/2)``; the bond vectors become
  ``(0, 1)`` and ``(+-1, 1/2)``, so the lattice arithmetic is dyadic and
  exact in float64 while the numbers fit in 53 bits.  Forces are computed
  in scaled force units ``(F_x / (sqrt(3)/2), F_y)``, in which the bond
  forces are the physical ones.
"""

from __future__ import annotations

import math

import numpy as np

from granular._validation import check_pile_memory
from rigidity import Network, solve_elastic
from rigidity.arrays import fresh as _fresh
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, RigidityError

from .._validation import check_bond_index, check_pile_size
from . import _geometry_kernels, _lattice_kernels, _rational
from ._response_dispatch import DIRECTIONS, pile_response
from .geometry import site_geometry
from .response import Response

__all__ = ["TriangularPile", "Response", "CONFIG_NAMES", "DIRECTIONS"]

CONFIG_NAMES = ("S", "R", "L")
_HALF_SQRT3 = math.sqrt(3.0) / 2.0
_GEOMETRIES = ("lattice", "generic", "polydisperse")
_TIES = ("coin", "R", "L", "S")   # codes 0..3 of _lattice_kernels.srl_choice


# --------------------------------------------------------------------- pile
class TriangularPile:
    """A triangular pile of ``H`` layers built top-down by the S/R/L rule.

    Parameters
    ----------
    H : int
        Number of layers (>= 1).
    width : int, optional
        Number of columns ``W`` (even, >= 4; periodic sides).  Default: the
        paper's ``H x H`` packing, ``W = H`` rounded up to even and to at least 4.
    overconstraint : float, default 0.0
        ``O_v``, probability that a site also keeps its third lower bond.
    p_S : float, default 0.5
        Probability of the symmetric configuration S.
    weight : float or array_like, shape (H W,), default 1.0
        Weight of each pile site (finite, > 0).
    geometry : {"lattice", "generic", "polydisperse"}, default "lattice"
        ``"generic"``: every site (floor included) is displaced from its
        lattice point by ``perturbation`` times an independent uniform in
        ``[-1, 1]`` per coordinate.  ``"polydisperse"``: disks of radii
        :attr:`radii` (diameters uniform in ``[1 - a, 1 + a]``, or given)
        placed bottom-up where their distances to the three lower
        neighbours best match the sums of radii (:mod:`granular.model.geometry`).
        Forces, :meth:`network` and :meth:`response` then use the actual
        bond vectors, and tensile bonds may appear (:attr:`n_tensile`,
        :attr:`tensile`).
    seed : int or numpy.random.Generator, optional
        Source of the random choices (see the module conventions).
    stiffness : float, default 1.0
        Bond stiffness of the elastic solves (``overconstraint > 0``).
    perturbation : float, optional
        ``geometry="generic"`` only: the amplitude (in disk diameters, >= 0,
        < 0.2; default 0.01).  Drawn from a stream spawned from ``seed``
        (:meth:`numpy.random.Generator.spawn`), so the S/R/L uniforms are
        the same as for the lattice pile with the same seed.
    polydispersity : float, optional
        ``geometry="polydisperse"`` only: ``a`` (``0 <= a < 0.2``, default
        0.05; diameters uniform in ``[1 - a, 1 + a]``, drawn from a spawned
        stream like ``perturbation``).  Tall piles at large ``a`` may break
        the lattice topology, which raises (``a = 0.1`` works to H = 3000).
    radii : array_like, shape ((H + 1) W,), optional
        ``geometry="polydisperse"`` only, instead of ``polydispersity``: the
        radii of the pile sites, then the floor.
    tie : {"coin", "R", "L", "S"}, default "coin"
        The S/R/L rule when the load's ``F_x == 0`` exactly (and S was not
        drawn): ``"coin"`` a fair coin (the module conventions), or always R,
        always L, always S (*convention* studies: every top-layer site and
        about a tenth of the deep sites of the perfect lattice are ties).
        On the perfect lattice ``"S"`` makes every site S: symmetric loads
        keep ``F_x == 0`` all the way down.  ``geometry="lattice"`` only
        (the generic and polydisperse builds and :class:`granular.LeanPile`
        use the coin).

    Attributes
    ----------
    H, width, n_sites, n_bonds : int
        ``n_sites = (H + 1) W`` includes the floor.
    config, layer : ndarray of int, shape (n_sites,)
        S/R/L code and layer of every site (-1 on the floor).
    extra : ndarray of bool, shape (n_sites,)
        Sites holding all three lower bonds.
    choice_forces : ndarray, shape (n_bonds,)
        Top-down forces of the isostatic sub-network (third bonds 0): the ones
        the S/R/L rule used.  Equal to :attr:`forces` when ``O_v = 0``.
    n_tensile : int
        Tensile bonds of the top-down forces :attr:`choice_forces` (0 on the
        perfect lattice; ``= tensile.sum()``).
    tensile : ndarray of bool, shape (n_bonds,)
        Per-bond mask of the tensile bonds (see :attr:`tensile`).
    n_tensile_undecided : int
        Actual geometry only: forces within their rounding tolerance of 0
        (``TIE_ULPS`` eps of the load terms over the 2 x 2 determinant,
        :mod:`granular.model._geometry_kernels`), neither tensile nor compressive.
    n_choice_ties : int
        Actual geometry only: non-S sites whose load ``F_x`` is within
        rounding of 0; the rule's tie branch (``tie``) chose for them.  Both
        counts are 0 on the perfect lattice, whose arithmetic is exact.
    floor_load : ndarray, shape (W, 2)
        Physical load the pile puts on each floor site.
    radii : ndarray, shape (n_sites,)
        Disk radii (0.5 unless ``geometry="polydisperse"``, then a read-only
        broadcast of one float; the perturbed ``"generic"`` lattice is not a
        packing, 0.5 is nominal there).

    Notes
    -----
    Cost of the build: O(N) time, ~0.015 us per site on the perfect lattice
    (a quarter of it the random draws; timings in the performance docs); memory: one
    byte of configuration per site (on the lattice the uniforms' S/R/L
    classes are drawn straight into it; the actual geometries hold one
    uniform per site during the build) and one float per bond (the loads
    live in a two-layer buffer).

    Examples
    --------
    >>> from granular import TriangularPile
    >>> pile = TriangularPile(8, seed=1)
    >>> pile
    TriangularPile(H=8, width=8, overconstraint=0.0, p_S=0.5, n_bonds=128, n_tensile=0)
    >>> bool((pile.forces >= 0).all())
    True
    >>> float(pile.floor_load[:, 1].sum())   # the floor carries the whole weight
    -64.0
    >>> r = pile.response(pile.bottom_bonds()[0])
    >>> r.dy.shape
    (72,)
    """

    def __init__(self, H, width=None, overconstraint=0.0, p_S=0.5, weight=1.0,
                 geometry="lattice", seed=None, *, stiffness=1.0, perturbation=None,
                 polydispersity=None, radii=None, tie="coin"):
        H, W = check_pile_size(H, width)
        if tie not in _TIES:
            raise InvalidNetworkError(f"tie must be one of {_TIES}; got {tie!r}")
        if tie != "coin" and geometry != "lattice":
            raise InvalidNetworkError('tie other than "coin" needs geometry="lattice"')
        for name, v in (("overconstraint", overconstraint), ("p_S", p_S)):
            if not isinstance(v, (int, float, np.floating, np.integer)) or not 0 <= v <= 1:
                raise InvalidNetworkError(f"{name} must be a number in [0, 1]; got {v!r}")
        if geometry not in _GEOMETRIES:
            raise InvalidNetworkError(f"geometry must be one of {_GEOMETRIES}; got {geometry!r}")
        if not (isinstance(stiffness, (int, float)) and math.isfinite(stiffness)
                and stiffness > 0):
            raise InvalidNetworkError(f"stiffness must be a finite number > 0; got {stiffness!r}")
        check_pile_memory(H, W, overconstraint, geometry,
                          what=f"TriangularPile(H={H}, width={W}, overconstraint={overconstraint})")
        N = H * W
        w = np.asarray(weight, dtype=float)
        if w.ndim == 0:
            w = w.reshape(1)
        elif w.shape != (N,):
            raise InvalidNetworkError(
                f"weight must be a scalar or have shape ({N},); got {w.shape}")
        if not (np.all(np.isfinite(w)) and np.all(w > 0)):
            raise InvalidNetworkError("weight must be finite and > 0")
        self.H, self.width = H, W
        self.overconstraint, self.p_S = float(overconstraint), float(p_S)
        self.geometry, self.stiffness = geometry, float(stiffness)
        self.tie = tie
        self._weight = _ro(w)
        rng = np.random.default_rng(seed)
        self._spos, self.radii, self.perturbation, self.polydispersity = site_geometry(
            geometry, H, W, rng, perturbation, polydispersity, radii)
        config = _fresh(N, np.int8)   # written once: huge pages where possible
        if self._spos is None:   # the uniforms' classes, drawn into config (see build_kernel)
            u = None
            _lattice_kernels.draw_codes(rng, N, self.p_S, self.p_S + 0.5 * (1.0 - self.p_S),
                                        config)
        else:
            u = rng.random(N)
        if self.overconstraint > 0:
            extra = rng.random(N) < self.overconstraint
            first = 2 * np.arange(N, dtype=np.int64)
            first[1:] += np.cumsum(extra[:-1])
            m = 2 * N + int(extra.sum())
        else:
            extra = np.zeros(0, dtype=bool)
            first = np.zeros(0, dtype=np.int64)
            m = 2 * N
        forces = _fresh(m)
        floor = np.empty((W, 2))
        self._force_tol = None
        self.n_tensile_undecided = 0
        self.n_choice_ties = 0
        if self._spos is None:
            self.n_tensile = int(_lattice_kernels.build_kernel(
                H, W, config, extra, first, w, config, forces, floor, _TIES.index(tie)))
        else:
            force_tol = np.zeros(m)
            counts = np.zeros(3, dtype=np.int64)
            self.n_tensile = int(_geometry_kernels.build_generic_kernel(
                H, W, self._spos, u, self.p_S, extra, first, w, config, forces, floor,
                force_tol, counts))
            self._force_tol = force_tol
            self.n_tensile_undecided = int(counts[1])
            self.n_choice_ties = int(counts[2])
        self._config = config
        self._extra = extra
        self._first = first
        self.n_bonds = m
        self.n_sites = N + W
        floor[:, 0] *= _HALF_SQRT3
        self.floor_load = _ro(floor)
        self.choice_forces = _ro(forces)
        self._forces = self.choice_forces if self.overconstraint == 0 else None
        self._bonds = None
        self._network = None
        self._local_solver = None

    # ----------------------------------------------------------- site arrays
    @property
    def config(self) -> np.ndarray:
        """S/R/L code (0, 1, 2) of every site, -1 on the floor (read-only)."""
        return _ro(np.concatenate([self._config, np.full(self.width, -1, np.int8)]))

    @property
    def layer(self) -> np.ndarray:
        """Layer of every site (-1 on the floor)."""
        lay = np.arange(self.n_sites, dtype=np.int64) // self.width
        lay[self.H * self.width:] = -1
        return _ro(lay)

    @property
    def extra(self) -> np.ndarray:
        """Whether each site holds all three lower bonds (False on the floor)."""
        out = np.zeros(self.n_sites, dtype=bool)
        if self._extra.size:
            out[: self._extra.size] = self._extra
        return _ro(out)

    @property
    def weight(self) -> np.ndarray:
        """Weight of every site, shape (n_sites,) (0 on the floor)."""
        N = self.H * self.width
        out = np.zeros(self.n_sites)
        out[:N] = self._weight if self._weight.size > 1 else self._weight[0]
        return _ro(out)

    @property
    def tensile(self) -> np.ndarray:
        """Per-bond mask of the tensile top-down forces: ``choice_forces < 0``
        (exact on the perfect lattice), below minus their rounding tolerance at
        the actual geometry (forces within it are counted in
        :attr:`n_tensile_undecided`, not here)."""
        if self._force_tol is None:
            return _ro(self.choice_forces < 0)
        return _ro(self.choice_forces < -self._force_tol)

    def contact_mismatch(self) -> np.ndarray:
        """``R_i + R_j - |x_i - x_j|`` of every pile site ``i`` and its V, LL,
        LR lower neighbours ``j`` (:func:`granular.model.geometry.lower_neighbours`),
        shape (H W, 3), from :attr:`radii` and :meth:`positions` (minimum
        image in x): > 0 overlap, < 0 gap; 0 up to rounding on the lattice."""
        from .geometry import contact_mismatch
        return _ro(contact_mismatch(self._scaled_positions(), self.radii, self.H, self.width))

    def _scaled_positions(self):
        return self._spos if self._spos is not None else self.positions() / [_HALF_SQRT3, 1.0]

    def positions(self) -> np.ndarray:
        """Site coordinates, shape (n_sites, 2): ``(c sqrt(3)/2, t/2)`` on the
        lattice, the actual positions for the other geometries."""
        if self._spos is not None:
            return self._spos * np.array([_HALF_SQRT3, 1.0])
        W, H = self.width, self.H
        c = np.tile(np.arange(W), H + 1)
        k = np.repeat(np.arange(H + 1), W)
        k[H * W:] = -1
        t = 2 * k + (c % 2)
        return np.column_stack([c * _HALF_SQRT3, t / 2.0])

    # ------------------------------------------------------------------ bonds
    def bonds(self) -> np.ndarray:
        """Bond ends ``(upper, lower)``, shape (n_bonds, 2) (read-only)."""
        if self._bonds is None:
            ends = np.empty((self.n_bonds, 2), dtype=np.int64)
            _lattice_kernels.bonds_kernel(self.H, self.width, self._config, self._extra,
                                       self._first, ends)
            self._bonds = _ro(ends)
        return self._bonds

    def _first_bond(self, i):
        return int(self._first[i]) if self._first.size else 2 * i

    def bottom_bonds(self) -> np.ndarray:
        """Indices of the bonds whose upper site is in layer 0."""
        end = self._first_bond(self.width) if self.H > 1 else self.n_bonds
        return np.arange(end, dtype=np.int64)

    def bond_site_direction(self, bond):
        """``(upper site, direction)`` of a bond, direction 0 = V, 1 = LL, 2 = LR."""
        b = self._check_bond(bond)
        i = int(np.searchsorted(self._first, b, side="right") - 1) if self._first.size else b // 2
        slot = b - self._first_bond(i)
        ex = bool(self._extra[i]) if self._extra.size else False
        for d in range(3):
            if _lattice_kernels.bond_slot(int(self._config[i]), ex, d) == slot:
                return i, d
        raise AssertionError("inconsistent bond layout")  # pragma: no cover

    def _check_bond(self, bond):
        return check_bond_index(bond, self.n_bonds)

    def network(self) -> Network:
        """The contact network: positions, bonds, floor pinned, periodic in x."""
        if self._network is None:
            self._network = Network(self.positions(), self.bonds(),
                                    pinned=np.arange(self.H * self.width, self.n_sites),
                                    box=(self.width * _HALF_SQRT3, None))
        return self._network

    def isostatic_bonds(self) -> np.ndarray:
        """Indices of the S/R/L (non-extra) bonds, two per pile site: the
        isostatic sub-network, a basis of the rigidity matrix."""
        if not self._extra.size:
            return np.arange(self.n_bonds, dtype=np.int64)
        keep = np.ones(self.n_bonds, dtype=bool)
        ex = np.flatnonzero(self._extra)
        # an extra site's bonds are V, LL, LR; the extra one is the direction
        # its configuration lacks: S lacks V (0), R lacks LL (1), L lacks LR (2)
        keep[self._first[ex] + self._config[ex].astype(np.int64)] = False
        return np.flatnonzero(keep)

    def local_solver(self):
        """The :class:`granular.model.elastic_response.LocalSolver` of this pile
        (decomposition and basis factor; built on first call, then cached)."""
        if self._local_solver is None:
            from .elastic_response import LocalSolver
            self._local_solver = LocalSolver(self.network(), self.isostatic_bonds(),
                                             self.stiffness)
        return self._local_solver

    def loads(self) -> np.ndarray:
        """Gravity loads ``(0, -W_i)`` on every site, shape (n_sites, 2)
        (0 on the floor sites, which are pinned): the loads of
        :attr:`forces` and of the elastic solves."""
        F = np.zeros((self.n_sites, 2))
        F[:, 1] = -self.weight
        return F

    @property
    def forces(self) -> np.ndarray:
        """Bond forces under the weights, compression positive (read-only).

        ``O_v = 0``: the top-down 2x2 solves (exact on the lattice).  ``O_v >
        0``: :func:`rigidity.solve_elastic` of :meth:`network` with unit
        (``stiffness``) bonds, computed on first access (sparse LU: small H).
        """
        if self._forces is None:
            sol = solve_elastic(self.network(), self.stiffness, loads=self.loads())
            self._forces = _ro(sol.forces)
        return self._forces

    # --------------------------------------------------------------- response
    def response(self, bond, precision="float", streaming=False, *, dl=1.0,
                 grow_threshold=0.5, method="local", heights=None, bins=None) -> Response:
        """Displacements induced by stretching ``bond`` by ``dl`` (linear response).

        Parameters
        ----------
        bond : int
            Bond index (e.g. one of :meth:`bottom_bonds`).
        precision : {"float", "unscaled", "exact"}, default "float"
            ``"float"``: the O(N) bottom-up propagation in float64 with a
            power-of-two scale per layer (never overflows; the rescaling is
            exact, so it equals ``"unscaled"`` wherever that does not
            overflow).  ``"unscaled"``: the same without scaling (a check).
            ``"exact"``: rationals (pure Python, O(N H) bit operations: use
            small H, e.g. H <= 64); perfect lattice only (other geometries
            raise :class:`rigidity.exceptions.RigidityError`).
            Other geometries: the same propagation with a 2x2 solve at the
            actual bond vectors of each site.
        streaming : bool, default False
            Keep only two layers (memory O(W) plus O(H) per-layer summaries);
            ``dy`` and ``dx`` are then None.  ``"float"``/``"unscaled"`` only.
        dl : float, default 1.0
            Stretch (the response is linear in it).
        grow_threshold : float, default 0.5
            ``grows`` is ``max |dy| > grow_threshold * |dl|`` over the top
            layer (layer H - 1).  On the perfect lattice a dying response
            (about half the bottom bonds) is exactly 0 a few layers above the
            perturbation, while a growing one reaches the top with ``|dy| >=
            dl`` (observed; ``exp(O(H))`` at large H: at H = 200 every
            growing one of 1150 samples was above ``e^10``), so any threshold
            in ``(0, 1)`` gives the same split.  The rule stays meaningful
            off the lattice, where dying responses decay without vanishing.
        method : {"local", "full"}, default "local"
            ``O_v > 0`` only (ignored otherwise): ``"local"`` solves the
            elastic problem on the bond's overconstrained region only and the
            rest kinematically (:mod:`granular.model.elastic_response`; the
            decomposition and factors are cached on the pile); ``"full"``
            solves the whole network with :func:`rigidity.solve_elastic`.
        heights : array_like of int, optional
            P_h: heights ``h >= 0`` above the layer of the bond's upper site
            (``h`` = the layer for the bottom bonds) at which ``dy`` is
            histogrammed into :attr:`Response.histogram`.  ``"float"`` and
            ``"unscaled"`` (full or streaming) bin inside the propagation
            (cost O(W log n_bins) per height, no extra memory); ``"exact"``
            and elastic responses bin the full field afterwards.  The counts
            equal :func:`granular.observables.displacement_histogram` of the
            full field with ``base_layer`` = that layer.
        bins : array_like, optional
            Edges in ``ln |dy|`` (default
            :data:`granular.observables.DEFAULT_LOG_BINS`); needs ``heights``.

        Returns
        -------
        Response

        Notes
        -----
        Isostatic piles: each site's two support bonds fix its displacement
        from those of their lower ends (``e . (u_i - u_j) = dl_b``, ``e`` the
        unit vector from the lower end up), solved layer by layer from the
        floor (fixed) up: O(N) time.  Scale: see
        :func:`granular.model._lattice_response.response_kernel`.  ``O_v > 0``
        (``precision="float"``, non-streaming): a mismatch ``+dl`` on
        ``bond`` (its rest length grows by ``dl``), solved on ``bond``'s
        overconstrained region and kinematically elsewhere
        (``method="local"``, see :mod:`granular.model.elastic_response`) or on the
        whole network (``method="full"``).

        Examples
        --------
        >>> from granular import TriangularPile
        >>> pile = TriangularPile(6, seed=3)
        >>> a = pile.response(0)
        >>> b = pile.response(0, precision="exact")
        >>> bool(abs(a.log_Dy - b.log_Dy) < 1e-12)
        True
        >>> s = pile.response(0, streaming=True, heights=[0, 5])
        >>> s.dy is None, s.histogram.total.tolist()
        (True, [6, 6])
        """
        return pile_response(self, bond, precision, streaming, dl, grow_threshold, method,
                             heights, bins)

    # ------------------------------------------------------------------ exact
    def exact_forces(self):
        """Exact bond forces (object array of Fraction, compression positive)
        from the configuration, and the exact scaled horizontal load of every
        pile site (the quantity whose sign the S/R/L rule used).  Pure Python
        (see :mod:`granular.model._rational`); O_v > 0: the top-down (choice)
        forces."""
        if self._spos is not None:
            raise RigidityError('exact_forces needs the perfect lattice (geometry="lattice")')
        per_site, gx = _rational.exact_forces(self.H, self.width, self._config,
                                                self._extra, self._weight.tolist())
        out = np.empty(self.n_bonds, dtype=object)
        for i, f in enumerate(per_site):
            ex = bool(self._extra[i]) if self._extra.size else False
            for d, name in enumerate(DIRECTIONS):
                s = _lattice_kernels.bond_slot(int(self._config[i]), ex, d)
                if s >= 0:
                    out[self._first_bond(i) + s] = f[name]
        return _ro(out), gx

    def __repr__(self):
        return (
            f"TriangularPile(H={self.H}, width={self.width}, "
            f"overconstraint={self.overconstraint}, p_S={self.p_S}, "
            f"n_bonds={self.n_bonds}, n_tensile={self.n_tensile}"
            + (f", geometry='generic', perturbation={self.perturbation})"
               if self.geometry == "generic" else
               f", geometry='polydisperse', polydispersity={self.polydispersity})"
               if self.geometry == "polydisperse" else ")")
        )
