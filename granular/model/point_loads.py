"""Point overload: the extra forces of one extra vertical force on a pile site.

On an isostatic pile the forces are statically determinate and linear in
the weights at fixed configuration, so the extra forces of an overload ``F``
on site ``i`` are the top-down forces of the (gravity) configuration with
``F`` as the only weight: they propagate down exactly like the gravity
forces, inside the cone below ``i`` (nothing above layer ``layer(i)`` carries
any).  They can be negative on some bonds (a contact pulled relative to its
gravity force); a contact opens where the total ``f + df`` turns tensile.
On an overconstrained pile they come from an elastic solve.
"""

from __future__ import annotations

import numpy as np

from rigidity import solve_elastic
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError

from ._rational import exact_forces

__all__ = ["overload_forces", "floor_reactions"]

#: Directions (V = 0, LL = 1, LR = 2) of the two bonds of an S, R, L site.
_SRL_DIRS = np.array([[1, 2], [0, 2], [0, 1]])


def overload_forces(pile, site, force=1.0):
    """Extra bond forces (compression positive) of an extra vertical force
    ``force`` (downwards) on pile site ``site``, and the vertical reaction
    on each floor site.

    Isostatic pile: exact top-down propagation of the overload alone
    (:func:`granular.model._rational.exact_forces` with the overload as the only
    weight, converted to float at the end; the configuration is the gravity
    one, so by linearity these are the forces added to the gravity ones).
    Overconstrained pile: :func:`rigidity.solve_elastic` of the overload
    (sparse direct solve, relative residual below ``rigidity.mechanics.elastic.CHECK_RTOL``).

    Returns
    -------
    df : ndarray, shape (n_bonds,)
    floor : ndarray, shape (width,)
        Vertical reaction of each floor site (sums to ``force``).

    Raises
    ------
    InvalidNetworkTypeError, InvalidNetworkError
        ``pile`` not a lattice :class:`~granular.TriangularPile`, ``site`` not
        a pile site, ``force`` not finite and > 0.

    Notes
    -----
    Cost: isostatic, O(N) Fraction operations (pure Python, about 10 us per
    site); overconstrained, one sparse LU of the elastic matrix.

    Examples
    --------
    >>> from granular import TriangularPile
    >>> p = TriangularPile(6, seed=3)
    >>> df, floor = overload_forces(p, 2 * 6 + 3)    # layer 2, column 3
    >>> float(floor.sum())                  # the floor takes the whole extra force
    1.0
    >>> bool((df[2 * 3 * 6:] == 0).all())   # no bond of layers 3..5 carries any of it
    True
    """
    from .pile import TriangularPile
    if not isinstance(pile, TriangularPile):
        raise InvalidNetworkTypeError(f"pile must be a TriangularPile; got {type(pile).__name__}")
    if pile.geometry != "lattice":
        raise InvalidNetworkError('overload_forces needs geometry="lattice"')
    H, W = pile.H, pile.width
    N = H * W
    if not isinstance(site, (int, np.integer)) or isinstance(site, bool) or not 0 <= site < N:
        raise InvalidNetworkError(f"site must be a pile site index in [0, {N}); got {site!r}")
    if not (isinstance(force, (int, float, np.floating)) and 0 < force < np.inf):
        raise InvalidNetworkError(f"force must be a finite number > 0; got {force!r}")
    site = int(site)
    if pile.overconstraint > 0:
        F = np.zeros((pile.n_sites, 2))
        F[site, 1] = -force
        df = np.asarray(solve_elastic(pile.network(), pile.stiffness, loads=F).forces)
    else:
        w = [0] * N
        w[site] = force
        cfg = np.asarray(pile.config)[:N]
        per_site, _ = exact_forces(H, W, cfg, np.zeros(0, bool), w)
        names = ("V", "LL", "LR")
        df = np.array([float(f[names[d]]) for i, f in enumerate(per_site)
                       for d in _SRL_DIRS[cfg[i]]])
    return df, floor_reactions(pile, df)


def floor_reactions(pile, df):
    """Vertical reaction of each floor site to the bond forces ``df``
    (compression positive) of a lattice pile: shape (width,).

    Examples
    --------
    >>> from granular import TriangularPile
    >>> p = TriangularPile(4, seed=0)
    >>> float(floor_reactions(p, p.forces).sum())      # the pile's weight
    16.0
    """
    N = pile.H * pile.width
    df = np.asarray(df, dtype=float)
    if df.shape != (pile.n_bonds,):
        raise InvalidNetworkError(f"df must have shape ({pile.n_bonds},); got {df.shape}")
    ends = pile.bonds()
    on_floor = ends[:, 1] >= N
    pos = pile.positions()
    uy = pos[ends[:, 0], 1] - pos[ends[:, 1], 1]     # unit bonds: the vertical component
    floor = np.zeros(pile.width)
    np.add.at(floor, ends[on_floor, 1] - N, df[on_floor] * uy[on_floor])
    return floor
