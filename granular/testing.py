"""Hypothesis strategies for triangular piles (used by ``tests/test_pile.py``).

:func:`piles` draws a small :class:`~granular.TriangularPile`: ``H``, an even
width, ``p_S`` (including the end points 0 and 1), a seed and optionally an
overconstraint probability.
"""

from __future__ import annotations

from hypothesis import strategies as st

from .pile import TriangularPile

__all__ = ["pile_parameters", "piles"]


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
