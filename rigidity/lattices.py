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


def triangular_lattice_bonds(L, periodic=True, dtype=np.int64):
    """All bonds of the L x L triangular lattice, shape (3 L^2, 2) if periodic.

    Bonds are sorted by first end, then second end; the first end is the
    site whose three "forward" bonds they are.

    Parameters
    ----------
    L : int
    periodic : bool, default True
    dtype : {numpy.int64, numpy.int32}, default numpy.int64
        Index type of the result.  int32 halves the memory of large lattices
        (8 bytes per bond; the arrays are built in that type, the peak of the
        construction is about 20 bytes per bond).

    Examples
    --------
    >>> triangular_lattice_bonds(4).shape
    (48, 2)
    >>> triangular_lattice_bonds(3, periodic=False).shape
    (16, 2)
    >>> triangular_lattice_bonds(3, periodic=False, dtype=np.int32)[:3].tolist()
    [[0, 1], [0, 3], [1, 2]]
    """
    _check_L(L, periodic)
    dt = np.dtype(dtype)
    if dt not in (np.dtype(np.int64), np.dtype(np.int32)):
        raise InvalidNetworkError(f"dtype must be int64 or int32; got {dt}")
    if dt == np.int32 and 3 * L * L >= 2**31:
        raise InvalidNetworkError(f"L = {L}: too many bonds for int32 indices")
    n = L * L
    # targets of the three forward bonds of every site, one row per site;
    # a missing bond (open lattice) gets the sentinel n, sorted last
    tgt = np.empty((n, 3), dtype=dt)
    j, i = np.divmod(np.arange(n, dtype=dt), dt.type(L))
    odd = j % 2
    for c, (di, dj) in enumerate(((1, 0), (-1, 1), (0, 1))):
        ni = i + dt.type(di) + (odd if dj else 0)
        nj = j + dt.type(dj)
        t = tgt[:, c]
        if periodic:
            t[:] = (nj % L) * L + (ni % L)
        else:
            t[:] = nj * L + ni
            t[(ni < 0) | (ni >= L) | (nj >= L)] = n
        del ni, nj
    del i, j, odd
    tgt.sort(axis=1)
    keep = None if periodic else (tgt != n)
    m = tgt.size if keep is None else int(np.count_nonzero(keep))
    bonds = np.empty((m, 2), dtype=dt)
    src = np.arange(n, dtype=dt)
    if keep is None:
        bonds[:, 0] = np.repeat(src, 3)
        bonds[:, 1] = tgt.reshape(-1)
    else:
        bonds[:, 0] = np.repeat(src, keep.sum(axis=1))
        bonds[:, 1] = tgt[keep]
    return bonds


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
