"""Larger networks (a few hundred sites) against a float SVD of the rigidity matrix.

The SVD oracle is trusted only when the singular values show a clear gap
between the zero and nonzero ones (checked): rank = number of singular values
above ``1e-12 * s_max * max(shape)``; overconstrained bonds = support of the
left null space (entries above 1e-8).  Random real coordinates are generic
with probability one.
"""

import numpy as np
import pytest
import scipy.linalg as sl

import rigidity


def _svd_oracle(n, bonds, pinned, rng):
    x = rng.random((n, 2))
    free = np.setdiff1d(np.arange(n), pinned)
    col = -np.ones(n, dtype=int)
    col[free] = np.arange(free.size)
    R = np.zeros((len(bonds), 2 * free.size))
    for e, (i, j) in enumerate(bonds):
        dv = x[j] - x[i]
        if col[j] >= 0:
            R[e, 2 * col[j]: 2 * col[j] + 2] = dv
        if col[i] >= 0:
            R[e, 2 * col[i]: 2 * col[i] + 2] = -dv
    U, S, _ = sl.svd(R)
    tol = S.max() * max(R.shape) * 1e-12
    r = int((S > tol).sum())
    assert S[r - 1] / S.max() > 1e-9, "no clear gap: the oracle cannot decide"
    if r < S.size:
        assert S[r] / S.max() < 1e-13
    left = U[:, r:]
    over = (np.abs(left) > 1e-8).any(axis=1) if left.shape[1] else np.zeros(len(bonds), bool)
    return r, over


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
    rank, over = _svd_oracle(n, bonds, pinned, rng)
    assert d.rank == rank
    assert np.array_equal(d.overconstrained, over)
