"""Hypothesis strategies for triangular piles (used by ``tests/test_pile*.py``) and
the sparse-solve oracle of their responses.

:func:`piles` draws a small :class:`~granular.TriangularPile`: ``H``, an even
width, ``p_S`` (including the end points 0 and 1), a seed and optionally an
overconstraint probability.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from granular.model.pile import TriangularPile

__all__ = ["pile_parameters", "piles", "direct_response"]


def direct_response(pile, b):
    """Oracle of :meth:`TriangularPile.response`: the displacements (shape
    (n_sites, 2)) solving ``R u = e_b`` with the sparse LU of
    :func:`scipy.sparse.linalg.spsolve` (``R`` the rigidity matrix of
    :meth:`TriangularPile.network`: square and invertible for an isostatic
    pile with its floor pinned)."""
    import scipy.sparse.linalg as spla

    from rigidity import rigidity_matrix

    R, free = rigidity_matrix(pile.network())
    assert R.shape[0] == R.shape[1]
    rhs = np.zeros(R.shape[0])
    rhs[b] = 1.0
    u = np.zeros((pile.n_sites, 2))
    u[free] = spla.spsolve(R.tocsc(), rhs).reshape(-1, 2)
    return u


@st.composite
def pile_parameters(draw, max_H=8, max_width=10, overconstraint=False):
    """A dict of :class:`~granular.TriangularPile` keyword arguments."""
    H = draw(st.integers(1, max_H))
    width = 2 * draw(st.integers(2, max(2, max_width // 2)))
    p_S = draw(st.one_of(st.sampled_from([0.0, 0.5, 1.0]), st.floats(0.0, 1.0)))
    seed = draw(st.integers(0, 2**32 - 1))
    ov = draw(st.floats(0.05, 1.0)) if overconstraint else 0.0
    return dict(H=H, width=width, p_S=p_S, seed=seed, overconstraint=ov)


@st.composite
def piles(draw, max_H=8, max_width=10, overconstraint=False):
    """A :class:`~granular.TriangularPile` drawn from :func:`pile_parameters`."""
    return TriangularPile(**draw(pile_parameters(max_H, max_width, overconstraint)))
