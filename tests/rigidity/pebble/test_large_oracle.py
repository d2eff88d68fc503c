"""Larger networks (a few hundred sites) against a float SVD of the rigidity matrix.

The SVD oracle is trusted only when the singular values show a clear gap
between the zero and nonzero ones (checked): rank = number of singular values
above ``1e-12 * s_max * max(shape)``; overconstrained bonds = support of the
left null space (entries above 1e-8).  Random real coordinates are generic
with probability one.
"""

import naive
import numpy as np
import pytest

import rigidity


@pytest.mark.parametrize("L, p, pin, seed", [
    (14, 0.70, True, 1), (14, 0.66, False, 2), (16, 0.80, True, 3), (12, 0.95, False, 4),
])
def test_diluted_lattice_vs_svd(L, p, pin, seed):
    rng = np.random.default_rng(seed)
    bonds = rigidity.triangular_lattice_bonds(L, periodic=False)
    bonds = bonds[rng.random(len(bonds)) < p]
    n = L * L
    pinned = np.arange(L) if pin else np.zeros(0, dtype=int)
    d = rigidity.decompose((n, bonds), pinned=pinned)
    rank, over = naive.svd_oracle(n, bonds, pinned, rng)
    assert d.rank == rank
    assert np.array_equal(d.overconstrained, over)
