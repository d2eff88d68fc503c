"""Built-in networks: the triangular lattice, bond-diluted.

The lattice is stored in rows: site ``(i, j)`` (column ``i``, row ``j``) has
index ``j * L + i`` and sits at ``x = i + (j % 2) / 2``, ``y = j * sqrt(3) / 2``.
Each site has three bonds "forward": to ``(i + 1, j)`` and to its two
neighbours in row ``j + 1``.  Periodic lattices wrap both ways in a
rectangular box ``(L, L sqrt(3) / 2)`` and need an even ``L >= 4``.
"""

from __future__ import annotations

import numbers

import numpy as np

from .exceptions import InvalidNetworkError
from .network import Network

__all__ = ["triangular_lattice_bonds", "triangular_lattice"]


def _check_L(L, periodic):
    if isinstance(L, bool) or not isinstance(L, numbers.Integral) or L < 1:
        raise InvalidNetworkError(f"L must be a positive integer; got {L!r}")
    if periodic and (L < 4 or L % 2):
        raise InvalidNetworkError(f"a periodic triangular lattice needs an even L >= 4; got {L}")


def triangular_lattice_bonds(L, periodic=True):
    """All bonds of the L x L triangular lattice, shape (3 L^2, 2) if periodic.

    Examples
    --------
    >>> triangular_lattice_bonds(4).shape
    (48, 2)
    >>> triangular_lattice_bonds(3, periodic=False).shape
    (16, 2)
    """
    _check_L(L, periodic)
    j, i = np.divmod(np.arange(L * L, dtype=np.int64), L)
    odd = j % 2
    nbrs = [(i + 1, j), (i - 1 + odd, j + 1), (i + odd, j + 1)]
    src = np.arange(L * L, dtype=np.int64)
    out = []
    for ni, nj in nbrs:
        if periodic:
            ok = np.ones(L * L, dtype=bool)
        else:
            ok = (ni >= 0) & (ni < L) & (nj < L)
        t = (nj % L) * L + (ni % L)
        out.append(np.stack([src[ok], t[ok]], axis=1))
    bonds = np.concatenate(out)
    return bonds[np.lexsort((bonds[:, 1], bonds[:, 0]))]


def triangular_lattice(L, p=1.0, periodic=True, seed=None):
    """The L x L triangular lattice with each bond kept with probability ``p``.

    Parameters
    ----------
    L : int
        Sites per row and number of rows (``L * L`` sites).
    p : float, default 1.0
        Bond occupation probability.
    periodic : bool, default True
        Periodic in both directions (rectangular box, even ``L >= 4``).
    seed : int or numpy.random.Generator, optional

    Returns
    -------
    Network

    Examples
    --------
    >>> net = triangular_lattice(8, p=1.0)
    >>> net.n_sites, net.n_bonds
    (64, 192)
    """
    if not 0.0 <= float(p) <= 1.0:
        raise InvalidNetworkError(f"p must be in [0, 1]; got {p!r}")
    _check_L(L, periodic)
    bonds = triangular_lattice_bonds(L, periodic)
    if p < 1.0:
        rng = np.random.default_rng(seed)
        bonds = bonds[rng.random(bonds.shape[0]) < p]
    j, i = np.divmod(np.arange(L * L), L)
    pos = np.stack([i + 0.5 * (j % 2), j * (np.sqrt(3) / 2)], axis=1)
    box = (float(L), L * np.sqrt(3) / 2) if periodic else None
    return Network(pos, bonds, box=box)
