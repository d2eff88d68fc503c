"""The susceptibility of a stiff pile: ``D_y`` of the active contact network at a given ``I``.

Puts the two halves of Moukarzel (Phys. Rev. Lett. 81, 1634 (1998)) on one
model: the stiff pile of :mod:`granular.observables.stiff_limit` (candidate
contacts V, LL, LR of every site, polydispersity ``dR``, unit weights ``w``,
``I = lambda k dR / (w H)``) picks its active contacts at ``I``; the
displacements that a unit stretch of one bottom contact induces on that
network measure its susceptibility.

The problem (one choice; each item is a parameter or stated here)
------------------------------------------------------------------
* **Network**: the contacts of :func:`rigidity.solve_unilateral` (finite
  ``I``, cold interior point) or :func:`rigidity.rigid_limit` (``I = inf``)
  with positive force (:attr:`rigidity.ContactState.active`), on the lattice
  positions, floor pinned, sides periodic.  Inactive contacts are removed:
  a stretched contact that closed a gap would be another (nonlinear)
  problem.
* **Perturbation**: one active contact whose upper site is in layer 0
  (:meth:`granular.TriangularPile.bottom_bonds`), chosen uniformly (from a
  stream spawned from ``seed``) or given, stretched by ``dl`` (mismatch
  ``dl`` on that contact, 0 elsewhere; no loads): linear elasticity of the
  active network with the contact stiffness ``lambda k`` (only the ratio of
  stiffnesses matters, and they are all equal, so the displacements do not
  depend on ``lambda``), solved by :func:`rigidity.solve_elastic`.
* **Observable**: ``D_y = sum_i dy_i^2`` over the ``H W`` pile sites;
  ``ln D_y`` is reported, and whether the response grows (largest ``|dy|``
  in the top layer above ``0.5 |dl|``, the threshold of
  :class:`granular.Response`; a value within the solve's accuracy of the
  threshold is a tie, ``grows = None``).

Floppy sites (the choice, and why)
----------------------------------
The active network of a stiff pile is usually *not* rigid: a site left on
one contact (e.g. one vertical contact carrying an exactly vertical load) is
a floppy mode, and at large ``I`` the pebble game finds a few per pile
(``n_floppy``).  The forces and the change of length of every active contact
are then still unique; only the displacements along the floppy motions are
not (a floppy motion costs no energy, so nothing in the linear problem fixes
it).  We keep these sites and use :func:`rigidity.solve_elastic`'s solution
of least ``sum_i w_i |u_i|^2`` (``w_i`` the stiffness at site ``i``): the
response carries *no* component along a floppy motion, i.e. the least
displacement compatible with the forced contact extensions, which is the
part that the stretch actually imposes.  Because that is a gauge choice, a
gauge-free number is reported beside it: ``ln_Dy_rigid``, the sum over the
pile sites rigidly connected to the floor (the ground's rigid cluster of the
pebble game), whose displacements the extensions determine uniquely.  The
two agree when the network is rigid (``n_floppy = 0``).

Small-displacement model; the rigidity counts are generic (pebble game) while
the geometry is the perfect lattice (``solve_elastic`` refuses a system that
is singular at the actual positions beyond its floppy modes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granular.model.histogram import DEFAULT_LOG_BINS, DisplacementHistogramEnsemble
from granular.model.pile import check_pile_size
from granular.model.response import classify_growth
from rigidity import Network, rigid_limit, solve_elastic, solve_unilateral
from rigidity.exceptions import InvalidInputError, InvalidNetworkError

from .._validation import check_edges, check_heights, resolve_alias
from .stiff_limit import _check, stiff_pile_problem

__all__ = ["StiffResponse", "stiff_pile_response", "stiff_pile_responses", "GROW_THRESHOLD"]

GROW_THRESHOLD = 0.5
"""A response grows when the largest top-layer ``|dy|`` exceeds this times ``|dl|``."""


@dataclass(frozen=True)
class StiffResponse:
    """Response of a stiff pile's active network to one stretched bottom contact.

    Attributes
    ----------
    I, scale : float
        ``I = lambda k dR / (w H)`` and ``lambda`` (``inf``: rigid limit).
    H, width, n_sites : int
        ``n_sites = H width`` pile sites.
    dR : float
    seed : int or None
    bond : int
        The stretched contact (index among the candidate contacts).
    dl : float
    n_active, n_redundant, n_floppy : int
        Active contacts, redundant ones and internal floppy modes of the
        active network (pebble game, floor pinned).
    isostatic : bool
        ``n_redundant == 0 and n_floppy == 0``.
    n_unheld : int
        Pile sites outside the floor's rigid cluster (sites that a floppy
        motion can move; 0 when ``n_floppy == 0``).
    ln_Dy : float
        ``ln sum_i dy_i^2`` over the pile sites, floppy components removed
        (least-norm gauge, module docstring); ``-inf`` if ``D_y = 0``.
    ln_Dy_rigid : float
        The same sum over the sites rigid with the floor only (gauge-free).
    max_dy_top : float
        Largest ``|dy|`` in the top layer.
    grows : bool or None
        ``max_dy_top > GROW_THRESHOLD |dl|`` (None: a tie within the solve's
        accuracy).
    floppy_gauge : str
        ``"least-norm"``: how floppy motions were fixed.
    contact_method, elastic_method : str
        :attr:`rigidity.ContactState.method` and
        :attr:`rigidity.ElasticSolution.method`.
    contact_residual, elastic_residual : float
        Relative residuals of the two solves.
    histogram : DisplacementHistogram or None
        P_h(dy) of this response at the asked heights (``heights=`` of
        :func:`stiff_pile_responses`; None when none were asked): the ``width``
        sites of layer ``h``, least-norm gauge as ``ln_Dy``; values with
        ``|dy|`` inside the elastic solve's accuracy window (the ``grows``
        window: ``1e3 * elastic_residual * scale + 1e-12 * scale``, ``scale``
        the largest of ``|dl|`` and the displacements) are counted as zeros.
    """

    I: float
    scale: float
    H: int
    width: int
    n_sites: int
    dR: float
    seed: object
    bond: int
    dl: float
    n_active: int
    n_redundant: int
    n_floppy: int
    isostatic: bool
    n_unheld: int
    ln_Dy: float
    ln_Dy_rigid: float
    max_dy_top: float
    grows: object
    floppy_gauge: str
    contact_method: str
    elastic_method: str
    contact_residual: float
    elastic_residual: float
    histogram: object = None


def _ln(x):
    return math.log(x) if x > 0 else -math.inf


def _held_sites(dec, net):
    """Sites in a rigid cluster holding a pinned site (the ground's cluster)."""
    held = np.zeros(net.n_sites, dtype=bool)
    pins = np.flatnonzero(net.is_pinned)
    ground = np.unique(np.concatenate([dec.clusters_of_site(int(v)) for v in pins])) \
        if pins.size else np.empty(0, dtype=np.int64)
    for c in ground:
        held[dec.cluster_of(int(c))] = True
    return held


def _respond(pile, net, st, bond, dl, I, lam, dR, seed, heights, bins):
    act = np.flatnonzero(st.active)
    j = int(np.searchsorted(act, bond))
    sub = Network(net.positions, net.bonds[act], pinned=net.pinned, box=(net.box[0], None))
    mis = np.zeros(act.size)
    mis[j] = dl
    sol = solve_elastic(sub, 1.0, mismatch=mis, decomposition=st.decomposition)
    N = pile.H * pile.width
    dy = sol.displacements[:N, 1]
    held = _held_sites(st.decomposition, net)[:N]
    top = np.abs(dy[(pile.H - 1) * pile.width:])
    top_max = float(top.max())
    scale = max(abs(dl), float(np.abs(sol.displacements).max()))
    window = 1e3 * sol.relative_residual * scale + 1e-12 * scale
    grows = classify_growth(top_max, GROW_THRESHOLD * abs(dl), window)
    hist = None
    if heights is not None:
        resolved = np.where(np.abs(dy) > window, dy, 0.0)
        hist = DisplacementHistogramEnsemble(heights, bins).add_field(
            resolved, pile.width).histogram
    dec = st.decomposition
    return StiffResponse(
        I, lam, pile.H, pile.width, N, float(dR), seed, int(bond), float(dl), int(act.size),
        int(dec.n_redundant), int(dec.n_floppy), bool(dec.n_redundant == 0 and dec.n_floppy == 0),
        int(N - held.sum()), _ln(float(dy @ dy)), _ln(float(dy[held] @ dy[held])), top_max,
        grows, "least-norm", st.method, sol.method, float(st.relative_residual),
        float(sol.relative_residual), hist)


def _contact_state(net, eps, F, I, H, dR):
    if math.isinf(I):
        return rigid_limit(net, eps, F), math.inf
    lam = I * H / dR   # lambda = I w H / (k dR), w = k = 1
    return solve_unilateral(net, 1.0, eps, F, lam), lam


def stiff_pile_responses(H, I_values, width=None, polydispersity=None, seed=None, *,
                         bonds="all", dl=1.0, heights=None, bins=DEFAULT_LOG_BINS):
    """Responses of one stiff-pile sample at several ``I`` (module docstring).

    Parameters
    ----------
    H : int
        Layers (>= 1).
    I_values : sequence of float
        ``I > 0`` each; ``inf`` is the rigid limit.
    width : int, optional
        Even, >= 4; default ``H`` rounded up to even.
    polydispersity : float, default 0.1
        ``dR`` in ``(0, 1)``.
    seed : int, optional
        The sample (:func:`~granular.observables.stiff_limit.stiff_pile_problem`)
        and, from a spawned stream, the random bottom contact.
    bonds : {"all", "random"} or int, default "all"
        ``"all"``: every active bottom contact, in index order; ``"random"``:
        one chosen uniformly; an int: that candidate contact (it must be an
        active bottom contact at every ``I``).
    dl : float, default 1.0
        The stretch (finite, nonzero).
    heights : array_like of int, optional
        Layers ``h`` (``0 <= h < H``; the stretched contact's upper site is in
        layer 0) at which each response's P_h(dy) is binned
        (:attr:`StiffResponse.histogram`); default: none.
    bins : array_like, default :data:`granular.observables.DEFAULT_LOG_BINS`
        Edges in ``ln |dy|``.

    Returns
    -------
    tuple of tuple of StiffResponse
        One tuple per ``I`` (in order), one response per stretched contact.

    Raises
    ------
    InvalidNetworkError
        Bad ``H``, ``width``, ``dR``, ``I``, ``dl`` or ``bonds`` (checked before
        any solve), or a given bond that is not an active bottom contact.
    InvalidInputError, InvalidNetworkTypeError
        Bad ``heights`` (or ``h >= H``) or ``bins`` (before any solve).

    Notes
    -----
    Precision: the contact states are KKT-exact (relative residual <= 1e-12
    for the finite ``I``); each response is one sparse LU (shifted and refined
    when floppy) with relative residual <= 1e-8, checked by
    :func:`rigidity.solve_elastic`.  Cost per ``I``: one contact solve (cold
    interior point, or the LP of the rigid limit) plus one elastic solve per
    response, each ``O(N^1.5)``.

    Examples
    --------
    >>> from granular.observables.stiff_response import stiff_pile_responses
    >>> (r,), = stiff_pile_responses(6, [float("inf")], seed=1, bonds="random")
    >>> r.n_redundant, r.floppy_gauge, bool(r.elastic_residual < 1e-8)
    (0, 'least-norm', True)
    >>> (r,), = stiff_pile_responses(6, [float("inf")], seed=1, bonds="random", heights=[0, 5])
    >>> r.histogram.total.tolist()
    [6, 6]
    """
    H, W = check_pile_size(H, width)
    dR = resolve_alias(polydispersity, None, "polydispersity", "dR", 0.1)
    Is = _check(dR, list(I_values))
    if not Is:
        raise InvalidNetworkError("I_values must hold at least one I")
    if not (isinstance(dl, (int, float)) and math.isfinite(dl) and dl != 0):
        raise InvalidNetworkError(f"dl must be a finite nonzero number; got {dl!r}")
    if not (bonds in ("all", "random") or
            (isinstance(bonds, (int, np.integer)) and not isinstance(bonds, bool))):
        raise InvalidNetworkError(f"bonds must be 'all', 'random' or an int; got {bonds!r}")
    if heights is not None:
        heights = check_heights(heights)
        bins = check_edges(bins)
        if np.any(heights >= H):
            raise InvalidInputError(f"heights {heights.tolist()} must be below H = {H}")
    pile, _, eps, F = stiff_pile_problem(H, W, dR, seed)
    if not isinstance(bonds, str) and not 0 <= bonds < 3 * W:
        raise InvalidNetworkError(
            f"bond {bonds} is not a bottom contact (bottom contacts: 0 .. {3 * W - 1})")
    net = pile.network()
    bottom = pile.bottom_bonds()
    rng = np.random.default_rng(seed).spawn(2)[1]
    out = []
    for I in Is:
        st, lam = _contact_state(net, eps, F, I, H, dR)
        cand = bottom[st.active[bottom]]
        if bonds == "all":
            chosen = cand
        elif bonds == "random":
            chosen = [int(rng.choice(cand))]
        else:
            if not st.active[bonds]:
                raise InvalidNetworkError(f"bond {bonds} is not active at I = {I}")
            chosen = [int(bonds)]
        out.append(tuple(_respond(pile, net, st, int(b), float(dl), I, lam, dR, seed, heights,
                                  bins) for b in chosen))
    return tuple(out)


def stiff_pile_response(H, width=None, I=math.inf, polydispersity=None, seed=None, *,
                        bond=None, dl=1.0) -> StiffResponse:
    """Response of one stiff pile at one ``I`` to one stretched bottom contact.

    ``bond=None`` picks an active bottom contact uniformly; see
    :func:`stiff_pile_responses` for the parameters, precision and cost.

    Examples
    --------
    >>> from granular.observables.stiff_response import stiff_pile_response
    >>> r = stiff_pile_response(6, I=1e-2, seed=0)
    >>> r.n_floppy, r.isostatic, abs(r.ln_Dy - r.ln_Dy_rigid) < 1e-12
    (0, False, True)
    """
    return stiff_pile_responses(H, [I], width, polydispersity, seed,
                                bonds="random" if bond is None else bond, dl=dl)[0][0]
