"""The layer sweep shared by every compiled pile kernel.

A pile layer ``k`` holds the sites ``k W + c`` (``c = 0 .. W - 1``, ``W``
even, periodic columns); the site in column ``c`` sits at half-level ``t = 2k
+ (c mod 2)``.  Its V neighbour is the site of column ``c`` in layer ``k - 1``;
its LL and LR neighbours are the columns ``c - 1`` and ``c + 1`` (periodic)
one half-level lower: in layer ``k - 1`` for an even ``c``, in layer ``k``
itself for an odd ``c``.  Every sweep over a layer therefore visits one
parity first and the other second:

* **upward** (the bottom-up responses: float lattice, actual geometry,
  exact integers): the even columns first (all their lower neighbours are
  in the finished layer below), then the odd ones (their LL/LR neighbours
  are the even columns just computed);
* **downward** (the top-down builds: loads passed from a site to its lower
  neighbours): the odd columns first (they load the even columns of the
  same layer), then the even ones (they load the layer below).

:func:`sweep_site` gives the ``j``-th site of that order.  It is compiled
inline into each kernel (``inline="always"``), so the sweep is written once
and costs what the hand-written double loop costs.  Two exceptions on the
perfect lattice run the same orders on layers held split by column parity
(unit-stride loops): the float response
(:func:`granular.model._lattice_response.lattice_halves`, vectorised; the
tests compare it with the generic-geometry kernel, which uses
:func:`sweep_site`) and the plain build
(:func:`granular.model._lattice_kernels._build_plain`; the tests compare it
bit for bit with the general build loop, which uses :func:`sweep_site`).
"""

from __future__ import annotations

from rigidity.jit import jit

__all__ = ["sweep_site"]


@jit(inline="always")
def sweep_site(j, W, upward):
    """The ``j``-th site (``0 <= j < W``) of a layer sweep.

    Parameters
    ----------
    j : int
        Position in the sweep.
    W : int
        Width of the pile (even, >= 4).
    upward : bool
        True for the bottom-up order (even columns first), False for the
        top-down one (odd columns first).

    Returns
    -------
    c, cl, cr : int
        The column and its periodic left (LL) and right (LR) neighbour
        columns.
    below : bool
        True if the LL/LR neighbours lie in the layer below (``c`` even),
        False if they lie in the same layer (``c`` odd).

    Notes
    -----
    O(1), integer arithmetic only; no bounds check (the kernels' loops run
    ``j`` over ``range(W)``).

    Examples
    --------
    >>> [sweep_site(j, 4, True)[0] for j in range(4)]
    [0, 2, 1, 3]
    >>> sweep_site(0, 4, False)
    (1, 0, 2, False)
    >>> sweep_site(2, 4, False)
    (0, 3, 1, True)
    """
    h = W // 2
    first = 0 if upward else 1
    c = 2 * j + first if j < h else 2 * (j - h) + 1 - first
    cl = c - 1 if c > 0 else W - 1
    cr = c + 1 if c < W - 1 else 0
    return c, cl, cr, c % 2 == 0
