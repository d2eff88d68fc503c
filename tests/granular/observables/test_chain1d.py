import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granular.observables.chain1d import (
    analytic_susceptibility,
    chain_response,
    fit_exponent,
    mean_susceptibility,
)


def _dense_solve(g, kappa):
    # independent assembly: spring list -> stiffness matrix, site 0 displaced by 1
    n = g.size
    K = np.zeros((n + 1, n + 1))
    for i in range(n):
        K[[i, i + 1], [i, i + 1]] += 1
        K[i, i + 1] -= 1
        K[i + 1, i] -= 1
    free = [i + 1 for i in range(n) if not (np.isinf(kappa) and g[i])]
    for i in range(n):
        if g[i] and not np.isinf(kappa):
            K[i + 1, i + 1] += kappa
    rhs = -K[np.ix_(free, [0])][:, 0]
    u = np.zeros(n + 1)
    u[free] = spla.spsolve(sp.csr_matrix(K[np.ix_(free, free)]), rhs)
    return u[1:]


@pytest.mark.parametrize("kappa", [1.0, 0.01, np.inf])
def test_tridiagonal_vs_sparse(kappa):
    r = chain_response(60, 0.3, seed=4, kappa=kappa)
    assert np.allclose(r.displacements, _dense_solve(r.grounded, kappa), atol=1e-12)


@pytest.mark.parametrize("O_v", [0.1, 0.3, 0.6])
def test_pinned_exact_mean(O_v):
    m = mean_susceptibility(O_v, 300, 3000, seed=7, kappa=np.inf)
    ref = analytic_susceptibility(O_v, model="pinned")
    assert abs(m.mean - ref) < 4 * m.stderr


def test_uniform_chain_mean_field_exact():
    # every site grounded: the mean-field formula is exact for a = kappa
    r = chain_response(4000, 1.0, seed=0, kappa=0.01)
    assert np.isclose(r.susceptibility, analytic_susceptibility(1.0, 0.01), rtol=1e-8)


def test_weak_overconstraints_exponent():
    O = np.geomspace(0.02, 0.5, 6)
    k = 1e-4
    ms = [mean_susceptibility(o, 8000, 10, seed=2, kappa=k) for o in O]
    mean = np.array([m.mean for m in ms])
    err = np.array([m.stderr for m in ms])
    assert np.all(np.abs(mean / analytic_susceptibility(O, k) - 1) < 4 * err / mean + 0.02)
    s, e = fit_exponent(O, mean, err)
    assert abs(s + 0.5) < 3 * e + 0.01


def test_rigid_overconstraints_exponent_is_minus_one():
    O = np.geomspace(0.005, 0.05, 4)
    ms = [mean_susceptibility(o, 4000, 400, seed=3, kappa=np.inf) for o in O]
    s, e = fit_exponent(O, [m.mean for m in ms], [m.stderr for m in ms])
    ref, _ = fit_exponent(O, analytic_susceptibility(O, model="pinned"), 0.01 * np.ones(4))
    assert abs(s - ref) < 4 * e and ref < -0.9
