"""A one-dimensional model of perturbation propagation with overconstraints.

The paper's 1D model (Moukarzel 1998, "[tbp]") is unpublished; **this is our
model**.  Sites ``i = 1 .. N`` on a line; unit springs join ``i - 1`` and
``i`` (site 0 is displaced by ``u_0 = 1``, the perturbation); the last site
is a free end.  Each site independently, with probability ``O_v``, carries
an extra spring of stiffness ``kappa`` to a rigid ground (an overconstraint,
which screens the perturbation).  Equilibrium is the tridiagonal system
``(u_i - u_{i-1}) + (u_i - u_{i+1}) + kappa g_i u_i = 0`` (``g_i`` in {0, 1}),
solved exactly (:func:`scipy.linalg.solve_banded`); the susceptibility is
``D = sum_{i>=1} u_i^2``.

Analytic results (``N -> infinity``)
------------------------------------
* ``"mean_field"``: the chain with ground stiffness ``a = kappa O_v`` on
  every site (exact for the uniform chain): ``u_i = lam^i`` with
  ``lam + 1/lam = 2 + a``, ``D = lam^2 / (1 - lam^2)``
  ``~ a^(-1/2) / 2`` as ``a -> 0`` (continuum: ``u'' = a u``, screening
  length ``a^(-1/2)``).  It describes the random chain when the screening
  length exceeds the spacing of the overconstraints, ``O_v >> kappa``
  (weak overconstraints); there ``D ~ O_v^(-1/2)``, the paper's law.
* ``"pinned"`` (``kappa = inf``, exact ensemble mean): the first grounded
  site ``m`` is geometric, ``u_i = 1 - i/m`` before it, so
  ``D = (2m - 3 + 1/m)/6`` and ``<D> = (2/p - 3 - p ln p/(1 - p))/6``
  ``~ 1/(3 O_v)``.  For any finite ``kappa`` the random chain crosses over
  to this regime when ``O_v << kappa``: the exponent -1/2 is the weak
  overconstraint regime only.

Examples
--------
>>> r = chain_response(50, 0.0, seed=0)
>>> round(r.susceptibility, 6)
50.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded

from rigidity.exceptions import InvalidInputError

from .._validation import resolve_alias

__all__ = ["ChainResponse", "MeanSusceptibility", "chain_matrix", "chain_response",
           "mean_susceptibility", "analytic_susceptibility", "fit_exponent"]


@dataclass(frozen=True)
class ChainResponse:
    """Displacements of one random chain.

    Attributes
    ----------
    displacements : ndarray, shape (N,)
        ``u_1 .. u_N``.
    grounded : ndarray of bool, shape (N,)
        Sites with a ground spring.
    susceptibility : float
        ``D = sum u_i^2``.
    """

    displacements: np.ndarray
    grounded: np.ndarray
    susceptibility: float


@dataclass(frozen=True)
class MeanSusceptibility:
    """Sample mean of ``D`` with its standard error."""

    overconstraint: float
    mean: float
    stderr: float
    n_samples: int


def chain_matrix(grounded, kappa=1.0):
    """Banded (1, 1) matrix and right-hand side of the chain (``u_0 = 1``).

    A pinned site (``kappa = inf``) gets the row ``u_i = 0``.

    Examples
    --------
    >>> ab, b = chain_matrix(np.array([False, False]))
    >>> ab.tolist(), b.tolist()
    ([[0.0, -1.0], [2.0, 1.0], [-1.0, 0.0]], [1.0, 0.0])
    """
    g = np.asarray(grounded, dtype=bool)
    n = g.size
    diag = np.full(n, 2.0)
    diag[-1] = 1.0
    up = np.full(n, -1.0)
    lo = np.full(n, -1.0)
    b = np.zeros(n)
    b[0] = 1.0
    if math.isinf(kappa):
        diag[g] = 1.0
        lo[g] = 0.0                      # row i: coefficient of u_{i-1} -> ab[2, i-1]
        up[g] = 0.0                      # coefficient of u_{i+1} -> ab[0, i+1]
        b[g] = 0.0
    else:
        diag = diag + kappa * g
    ab = np.zeros((3, n))
    ab[1] = diag
    ab[0, 1:] = up[:-1]
    ab[2, :-1] = lo[1:]
    return ab, b


def chain_response(n_sites, overconstraint, seed=None, kappa=1.0) -> ChainResponse:
    """Solve one random chain exactly (tridiagonal).

    Examples
    --------
    >>> r = chain_response(200, 0.5, seed=1, kappa=np.inf)
    >>> bool(r.displacements[r.grounded].max() == 0.0)
    True
    """
    rng = np.random.default_rng(seed)
    g = rng.random(int(n_sites)) < overconstraint
    ab, b = chain_matrix(g, kappa)
    u = solve_banded((1, 1), ab, b)
    return ChainResponse(u, g, float(u @ u))


def mean_susceptibility(overconstraint=None, n_sites=None, n_samples=None, seed=None, kappa=1.0,
                        *, O_v=None) -> MeanSusceptibility:
    """Mean of ``D`` over ``n_samples`` chains (seeds from one generator).

    ``overconstraint`` is O_v, the probability that a site is grounded
    (``O_v=`` is accepted as its old spelling).

    Examples
    --------
    >>> m = mean_susceptibility(0.5, 100, 20, seed=0, kappa=np.inf)
    >>> m.n_samples
    20
    """
    O_v = resolve_alias(overconstraint, O_v, "overconstraint", "O_v")
    if n_sites is None or n_samples is None:
        raise InvalidInputError("mean_susceptibility needs n_sites and n_samples")
    ss = np.random.SeedSequence(seed).spawn(int(n_samples))
    d = np.array([chain_response(n_sites, O_v, s, kappa).susceptibility for s in ss])
    err = float(d.std(ddof=1) / math.sqrt(d.size)) if d.size > 1 else float("nan")
    return MeanSusceptibility(float(O_v), float(d.mean()), err, int(d.size))


def analytic_susceptibility(overconstraint=None, kappa=1.0, model="mean_field", *, O_v=None):
    """``<D>`` for ``N -> infinity`` (see the module docstring); ``O_v=`` is
    accepted as the old spelling of ``overconstraint``.

    Examples
    --------
    >>> round(float(analytic_susceptibility(1e-8, 1.0)) * 2 * 1e-4, 3)
    1.0
    """
    O = np.asarray(resolve_alias(overconstraint, O_v, "overconstraint", "O_v"), dtype=float)
    if model == "mean_field":
        a = kappa * O
        lam = 1 + a / 2 - np.sqrt(a + a * a / 4)
        return lam ** 2 / (1 - lam ** 2)
    if model == "pinned":
        p = O
        tail = np.where(p < 1, -p * np.log(p) / np.where(p < 1, 1 - p, 1), 1.0)
        return (2 / p - 3 + tail) / 6
    raise InvalidInputError(f"model must be 'mean_field' or 'pinned'; got {model!r}")


def fit_exponent(O_v, mean, stderr):
    """Weighted least-squares slope of ``ln D`` vs ``ln O_v`` and its standard error.

    Examples
    --------
    >>> x = np.array([0.01, 0.1, 1.0]); s, e = fit_exponent(x, x ** -0.5, 0.01 * x ** -0.5)
    >>> round(s, 6)
    -0.5
    """
    x = np.log(np.asarray(O_v, float))
    y = np.log(np.asarray(mean, float))
    sy = np.asarray(stderr, float) / np.asarray(mean, float)
    w = 1 / sy ** 2
    A = np.vstack([x, np.ones_like(x)]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    coef = cov @ (A.T @ (w * y))
    return float(coef[0]), float(math.sqrt(cov[0, 0]))
