"""The pantograph (lever configuration) of Moukarzel (1998), Fig. 3.

On the triangular lattice with bond vectors ``(0, 1)`` and
``(+-sqrt3/2, 1/2)`` (the layout of :mod:`granular.model.pile`: site ``(t, c)`` at
``(c sqrt3/2, t/2)``, lower neighbours ``V = (t-2, c)``, ``LL = (t-1, c-1)``,
``LR = (t-1, c+1)``; configurations ``S = {LL, LR}``, ``R = {V, LR}``,
``L = {V, LL}``; sites with ``t < 0`` are the pinned floor).

Derivation
----------
Write a displacement as ``(w, v)`` with ``w = (sqrt3/2) u_x`` and ``v = u_y``.
The elongation of a bond from a lower site ``l`` to an upper site ``s`` is
``v_s - v_l`` (V), ``(w_s - w_l) + (v_s - v_l)/2`` (LL) and
``-(w_s - w_l) + (v_s - v_l)/2`` (LR): rational, so the kinematics is exact
in fractions.  Stretch bond ``B`` = the LL bond of site ``(0, -1)`` by
``delta`` (all other bonds keep their length) and go up site by site:

==========  ======  ==========================================  ==============
site        config  constraints                                 ``(w, v)``
==========  ======  ==========================================  ==============
(0, -1)     S       ``w + v/2 = delta``, ``-w + v/2 = 0``        (d/2, d)
(0, 3)      S       on the floor, unstretched                   (0, 0)
(1, 0)      L       ``v = 0``, ``w + v/2 = d/2 + d/2``           (d, 0)
(1, 2)      R       ``v = 0``, ``-w + v/2 = 0``                  (0, 0)
(2, -1)     R       ``v = d``, ``-w + v/2 = -d``  (LR = (1, 0))  (3d/2, d)
(2, 1)      S       ``w + v/2 = d``, ``-w + v/2 = 0``            (d/2, d)
A = (3, 0)  S       ``w + v/2 = 3d/2 + d/2``, ``-w + v/2 = 0``   (d, 2d)
==========  ======  ==========================================  ==============

Site ``(1, 0)`` is a lever pivoting on its vertical bond: the rise of
``(0, -1)`` pushes it sideways by ``w = delta``; site ``(2, -1)`` adds that
sideways motion to the rise ``delta`` it inherits through its vertical bond,
and site A, an S site held on its right by ``(2, 1)``, converts
``w + v/2 = 2 delta`` into the vertical displacement ``v_A = 2 delta`` (with
``w_A = delta``, i.e. ``u_x = 2 delta / sqrt3``).  An exhaustive search over all support cones of a
site up to
``t = 3`` (7 sites here) finds no factor larger than 2 and no factor-2 cone
with fewer sites.  Each site has two non-parallel lower bonds, so the
network (7 free sites, 4 pinned floor sites, 14 bonds) is isostatic.  By the response identity
``f_B = sum_i W_i dy_i/dl_B``, a unit weight at A puts a force 2 (compression)
on B.

Examples
--------
>>> p = pantograph()
>>> p.factor
Fraction(2, 1)
>>> round(float(pantograph_check(p).displacement_factor), 12)
2.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from rigidity import Network, decompose, solve_elastic
from rigidity.exceptions import InvalidNetworkError

__all__ = ["Pantograph", "PantographCheck", "pantograph", "pantograph_check",
           "exact_displacements", "MOTIF", "MotifCounts", "amplifying_motifs",
           "MotifProfile", "motif_profile"]

_H = math.sqrt(3.0) / 2.0
_CONF = {"S": ("LL", "LR"), "R": ("V", "LR"), "L": ("V", "LL")}
_COEF = {"V": (Fraction(0), Fraction(1)), "LL": (Fraction(1), Fraction(1, 2)),
         "LR": (Fraction(-1), Fraction(1, 2))}

#: The motif: ``(t, c)`` relative to A -> configuration; B is the LL bond of (-3, -1).
MOTIF = {(0, 0): "S", (-1, 1): "S", (-1, -1): "R", (-2, 2): "R", (-2, 0): "L",
         (-3, 3): "S", (-3, -1): "S"}
_B = ((-3, -1), "LL")


def _lower(site, d):
    t, c = site
    return {"V": (t - 2, c), "LL": (t - 1, c - 1), "LR": (t - 1, c + 1)}[d]


def exact_displacements(configs, stretched, delta=Fraction(1)):
    """Exact ``(w, v)`` displacements of an isostatic lattice cone.

    Parameters
    ----------
    configs : dict
        ``(t, c) -> "S" | "R" | "L"``; lower neighbours not in ``configs``
        are fixed (pinned).
    stretched : tuple
        ``((t, c), direction)`` of the bond stretched by ``delta``.
    delta : Fraction, default 1

    Returns
    -------
    dict
        ``(t, c) -> (w, v)`` with ``w = (sqrt3/2) u_x``, ``v = u_y`` (Fractions).

    Examples
    --------
    >>> exact_displacements({(0, 0): "S"}, ((0, 0), "LL"))[(0, 0)]
    (Fraction(1, 2), Fraction(1, 1))
    """
    u = {}
    for s in sorted(configs):
        rows = []
        for d in _CONF[configs[s]]:
            wl, vl = u.get(_lower(s, d), (Fraction(0), Fraction(0)))
            a, b = _COEF[d]
            rows.append((a, b, (delta if stretched == (s, d) else 0) + a * wl + b * vl))
        (a1, b1, r1), (a2, b2, r2) = rows
        det = a1 * b2 - a2 * b1
        u[s] = ((r1 * b2 - r2 * b1) / det, (a1 * r2 - a2 * r1) / det)
    return u


@dataclass(frozen=True)
class Pantograph:
    """The Fig. 3 lever as a :class:`rigidity.Network`.

    Attributes
    ----------
    network : Network
        Sites: the 7 motif sites, then the pinned floor sites they rest on.
    site_a : int
        Index of A.
    bond_b : int
        Index of B.
    lattice : tuple
        ``(t, c)`` of every site (A at ``(3, 0)``).
    factor : Fraction
        Exact ``dy_A / dl_B`` from :func:`exact_displacements`.
    """

    network: Network
    site_a: int
    bond_b: int
    lattice: tuple
    factor: Fraction


@dataclass(frozen=True)
class PantographCheck:
    """Elastic verification of a :class:`Pantograph`.

    Attributes
    ----------
    n_redundant, n_floppy : int
        From :func:`rigidity.decompose`.
    displacement_factor : float
        ``u_y(A) / delta`` from :func:`rigidity.solve_elastic` with mismatch on B.
    displacement_x : float
        ``u_x(A) / delta`` (exactly ``2 / sqrt3``).
    force_on_b : float
        Force on B (positive in compression) under a unit downward load at A.
    """

    n_redundant: int
    n_floppy: int
    displacement_factor: float
    displacement_x: float
    force_on_b: float


def pantograph() -> Pantograph:
    """Build the factor-2 pantograph (A = (3, 0), B = LL bond of (0, -1)).

    Returns
    -------
    Pantograph

    Examples
    --------
    >>> p = pantograph()
    >>> p.network.n_sites, p.network.n_bonds, p.network.pinned.size
    (11, 14, 4)
    """
    cfg = {(t + 3, c): k for (t, c), k in MOTIF.items()}
    moving = sorted(cfg, reverse=True)
    floor = sorted({_lower(s, d) for s in moving for d in _CONF[cfg[s]]} - set(cfg),
                   reverse=True)
    sites = moving + floor
    index = {s: i for i, s in enumerate(sites)}
    pos = [(c * _H, t / 2.0) for t, c in sites]
    bonds, b_index = [], None
    bs = ((_B[0][0] + 3, _B[0][1]), _B[1])
    for s in moving:
        for d in _CONF[cfg[s]]:
            if (s, d) == bs:
                b_index = len(bonds)
            bonds.append((index[s], index[_lower(s, d)]))
    net = Network(pos, bonds, pinned=[index[s] for s in floor])
    factor = exact_displacements(cfg, bs)[(3, 0)][1]
    return Pantograph(net, index[(3, 0)], b_index, tuple(sites), factor)


def pantograph_check(p=None, delta=1e-3) -> PantographCheck:
    """Verify a pantograph with :func:`rigidity.decompose` and :func:`rigidity.solve_elastic`.

    Parameters
    ----------
    p : Pantograph, optional
        Default :func:`pantograph`.
    delta : float, default 1e-3
        Stretch of B (mismatch ``+delta``; the solve is linear).

    Returns
    -------
    PantographCheck

    Examples
    --------
    >>> c = pantograph_check()
    >>> c.n_redundant, c.n_floppy, round(c.force_on_b, 12)
    (0, 0, 2.0)
    """
    p = pantograph() if p is None else p
    net = p.network
    dec = decompose(net)
    eps = np.zeros(net.n_bonds)
    eps[p.bond_b] = delta
    sol = solve_elastic(net, 1.0, mismatch=eps)
    loads = np.zeros((net.n_sites, 2))
    loads[p.site_a, 1] = -1.0
    f = solve_elastic(net, 1.0, loads=loads).forces[p.bond_b]
    u = sol.displacements[p.site_a]
    return PantographCheck(int(dec.n_redundant), int(dec.n_floppy), float(u[1] / delta),
                           float(u[0] / delta), float(f))


@dataclass(frozen=True)
class MotifCounts:
    """Occurrences of :data:`MOTIF` (and its mirror image) in a pile.

    Attributes
    ----------
    per_layer : ndarray of int, shape (H,)
        Occurrences whose site A lies in layer ``k``.
    anchors : tuple of int
        Site indices of the A sites (sorted).
    mirrored : tuple of bool
        Whether each occurrence is the mirror image.
    density : float
        Occurrences per layer, ``sum(per_layer) / H``.
    """

    per_layer: np.ndarray
    anchors: tuple
    mirrored: tuple
    density: float


def amplifying_motifs(pile=None, *, config=None, width=None) -> MotifCounts:
    """Count the Fig. 3 pantograph motif in a triangular pile.

    Definition: an occurrence at site A = ``(t, c)`` (``t >= 3``) is a set of
    the 7 sites ``(t + dt, c + dc)`` of :data:`MOTIF` (columns periodic)
    whose configurations are exactly those of :data:`MOTIF`, or of its
    mirror image (``dc -> -dc``, ``R <-> L``).  With the sites below held
    fixed this cone amplifies the stretch of B by exactly 2 at A; in a pile
    the supports of the motif move too, so an occurrence is a local lever,
    not a guaranteed factor 2.

    Parameters
    ----------
    pile : TriangularPile, optional
        Uses ``pile.config`` (its pile sites) and ``pile.width``.
    config, width : optional
        Instead of ``pile``: per-site configurations (0 = S, 1 = R, 2 = L;
        ``H * width`` pile sites in :mod:`granular.model.pile` order) and ``width``.

    Returns
    -------
    MotifCounts

    Examples
    --------
    >>> import numpy as np
    >>> W = 8
    >>> cfg = np.zeros(4 * W, dtype=int)   # all S: no motif
    >>> amplifying_motifs(config=cfg, width=W).anchors
    ()
    """
    if pile is not None:
        width = pile.width
        config = np.asarray(pile.config)[: pile.H * width]
    config = np.asarray(config, dtype=np.int64)
    W = int(width)
    H = config.size // W
    code = {"S": 0, "R": 1, "L": 2}
    mirror = {"S": 0, "R": 2, "L": 1}
    patterns = [(False, [(dt, dc, code[k]) for (dt, dc), k in MOTIF.items()]),
                (True, [(dt, -dc, mirror[k]) for (dt, dc), k in MOTIF.items()])]
    # grid[t, c] = configuration of site (t, c), -1 where t != c (mod 2)
    grid = np.full((2 * H, W), -1, dtype=np.int64)
    cfg = config.reshape(H, W)
    cols = np.arange(W)
    for half in range(2):
        grid[2 * np.arange(H)[:, None] + half, cols[half::2][None, :]] = cfg[:, half::2]
    found = []
    if H >= 2:
        for mir, pat in patterns:
            ok = np.ones((2 * H - 3, W), dtype=bool)      # anchors t = 3 .. 2H - 1
            for dt, dc, k in pat:
                ok &= np.roll(grid, -dc, axis=1)[3 + dt: 2 * H + dt] == k
            t, c = np.nonzero(ok)
            t = t + 3
            found += [(int(i), mir) for i in ((t // 2) * W + c).tolist()]
    found.sort()
    per_layer = np.bincount(np.array([a for a, _ in found], dtype=np.int64) // W,
                            minlength=H).astype(np.int64)
    return MotifCounts(per_layer, tuple(a for a, _ in found), tuple(m for _, m in found),
                       float(per_layer.sum()) / H)


@dataclass(frozen=True, repr=False)
class MotifProfile:
    """Density of the Fig. 3 motif per site of each layer, over samples.

    Attributes
    ----------
    H, width, n_samples : int
    p_S : float
    depth : ndarray of int, shape (H,)
        Layers counted from the top (``depth = H - 1 - layer``; the S/R/L
        rule works top-down, so depth is its natural variable).
    mean, stderr : ndarray, shape (H,)
        Occurrences (anchor A in the layer) per site, mean over the samples
        and its standard error (``std(ddof=1) / sqrt(n)``; NaN for one sample).
    overall, overall_stderr : float
        The mean per site over all layers that can hold an anchor (layers
        ``>= 2``, i.e. depth ``<= H - 3``) and its standard error over
        samples.
    """

    H: int
    width: int
    n_samples: int
    p_S: float
    depth: np.ndarray
    mean: np.ndarray
    stderr: np.ndarray
    overall: float
    overall_stderr: float

    def __repr__(self):
        return (f"MotifProfile(H={self.H}, width={self.width}, n_samples={self.n_samples}, "
                f"p_S={self.p_S}, overall={self.overall:.4g} +- {self.overall_stderr:.2g})")


def motif_profile(H, width=None, p_S=0.5, n_samples=10, seed=None) -> MotifProfile:
    """Density of amplifying motifs per site and layer in random isostatic piles.

    Counts :func:`amplifying_motifs` (both orientations) in ``n_samples``
    independent :class:`~granular.TriangularPile` ``(H, width, p_S=p_S)``
    (perfect lattice, unit weights), seeds spawned from ``seed``.  Exact
    counts; cost O(n_samples H W) (vectorised; H = W = 128: ~10 ms per sample).

    Examples
    --------
    >>> from granular.observables.pantograph import motif_profile
    >>> m = motif_profile(16, n_samples=3, seed=0)
    >>> m.mean.shape, bool(m.overall > 0)
    ((16,), True)
    """
    from granular.model.pile import TriangularPile

    from .._validation import check_pile_size
    H, W = check_pile_size(H, width)
    if not (isinstance(n_samples, (int, np.integer)) and n_samples >= 1):
        raise InvalidNetworkError(f"n_samples must be an integer >= 1; got {n_samples!r}")
    seeds = np.random.SeedSequence(seed).spawn(int(n_samples))
    per = np.empty((int(n_samples), H))
    for j, sq in enumerate(seeds):
        pile = TriangularPile(H, W, p_S=p_S, seed=np.random.default_rng(sq))
        per[j] = amplifying_motifs(pile).per_layer / W
    n = per.shape[0]
    se = per.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(H, np.nan)
    rows = per[:, 2:].mean(axis=1) if H > 2 else np.zeros(n)
    ose = float(rows.std(ddof=1) / np.sqrt(n)) if n > 1 else math.nan
    # reverse: index = depth from the top
    return MotifProfile(H, W, n, float(p_S), np.arange(H), per.mean(axis=0)[::-1].copy(),
                        se[::-1].copy(), float(rows.mean()), ose)
