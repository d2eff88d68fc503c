"""Induced displacements of a :class:`granular.TriangularPile`: the dispatch
behind :meth:`granular.TriangularPile.response` (argument checks, then the
bottom-up propagation, the exact rational response or the elastic response
of an overconstrained pile) and the last two of these.

Split from :mod:`granular.model.pile` (the model and its conventions are there);
the propagation itself is :func:`granular.model.propagation.propagated_response`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from fractions import Fraction

import numpy as np

from rigidity import solve_elastic
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, RigidityError

from . import _rational
from .elastic_response import CHECK_RTOL
from .propagation import histogram_arrays, propagated_response
from .response import (
    Response,
    _fraction_to_float,
    _log_fraction,
    _log_or_ninf,
    _logsum,
    check_response_args,
    classify_growth,
)

__all__ = ["pile_response", "DIRECTIONS", "PRECISIONS", "METHODS"]

DIRECTIONS = ("V", "LL", "LR")
PRECISIONS = ("float", "unscaled", "exact")
METHODS = ("local", "full")
_HALF_SQRT3 = math.sqrt(3.0) / 2.0


def pile_response(pile, bond, precision, streaming, dl, grow_threshold, method, heights,
                  bins) -> Response:
    """:meth:`granular.TriangularPile.response` of ``pile`` (see there):
    validate every argument, then dispatch."""
    b = pile._check_bond(bond)
    check_response_args(precision, PRECISIONS, dl, grow_threshold)
    if streaming and precision == "exact":
        raise InvalidNetworkError('streaming=True needs precision "float" or "unscaled"')
    if method not in METHODS:
        raise InvalidNetworkError(f"method must be one of {METHODS}; got {method!r}")
    site, d = pile.bond_site_direction(b)
    base = site // pile.width
    hist = histogram_arrays(heights, bins, base, pile.H)   # validation
    if pile.overconstraint > 0:
        r = _elastic_response(pile, b, precision, streaming, dl, grow_threshold, method)
    elif precision == "exact":
        if pile._spos is not None:
            raise RigidityError(
                'precision="exact" needs the perfect lattice (dyadic bond vectors); '
                f'geometry="{pile.geometry}" has irrational ones: use "float" or "unscaled"')
        r = _exact_response(pile.H, pile.width, pile._config, b, site, d, dl, grow_threshold)
    else:
        r = propagated_response(pile.H, pile.width, pile._config, b, site, d, dl,
                                precision, streaming, grow_threshold, pile._spos,
                                heights, bins)
        if r.grows is None and pile._spos is None:
            r = replace(r, grows=_exact_grows(pile, site, d, dl, grow_threshold))
        return r
    if hist[0] is not None:
        from .histogram import displacement_histogram
        r = replace(r, histogram=displacement_histogram(r, hist[0], hist[1], base_layer=base),
                    histogram_base_layer=base)
    return r


def _exact_grows(pile, site, d, dl, grow_threshold):
    """Growth decided in exact rational arithmetic (a float tie on the lattice)."""
    H, W = pile.H, pile.width
    _, Y = _rational.exact_response(H, W, pile._config, site, DIRECTIONS[d])
    top = max(abs(Y[(H - 1) * W + c]) for c in range(W)) * abs(Fraction(dl))
    return bool(top > Fraction(grow_threshold) * abs(Fraction(dl)))


def _exact_response(H, W, config, b, site, d, dl, grow_threshold):
    """Rational response of the perfect-lattice isostatic pile
    (:func:`granular.model._rational.exact_response`), scaled by ``dl``."""
    X, Y = _rational.exact_response(H, W, config, site, DIRECTIONS[d])
    q = Fraction(dl)
    X = [x * q for x in X] + [Fraction(0)] * W
    Y = [y * q for y in Y] + [Fraction(0)] * W
    lay_y = [sum((Y[k * W + c] ** 2 for c in range(W)), Fraction(0)) for k in range(H)]
    lay_d = [sum((Fraction(4, 3) * X[k * W + c] ** 2 + Y[k * W + c] ** 2
                  for c in range(W)), Fraction(0)) for k in range(H)]
    lay_m = [max(abs(Y[k * W + c]) for c in range(W)) for k in range(H)]
    l_dy = np.array([_log_fraction(v) for v in lay_y])
    l_my = np.array([_log_fraction(v) for v in lay_m])
    dy = np.array([_fraction_to_float(v) for v in Y])
    dx = np.array([_fraction_to_float(v) for v in X]) / _HALF_SQRT3
    return Response(bond=b, precision="exact", streaming=False, dy=_ro(dy), dx=_ro(dx),
                    dy_mantissa=None, dx_mantissa=None, exponent=_ro(np.zeros(H, np.int64)),
                    log_Dy=_log_fraction(sum(lay_y, Fraction(0))),
                    log_D=_log_fraction(sum(lay_d, Fraction(0))),
                    log_max_dy=float(l_my.max()), layer_log_Dy=_ro(l_dy),
                    layer_log_max_dy=_ro(l_my),
                    grows=bool(lay_m[-1] > Fraction(grow_threshold) * abs(q)),
                    exact=(_ro(np.array(X, dtype=object)), _ro(np.array(Y, dtype=object))))


def _elastic_response(pile, b, precision, streaming, dl, grow_threshold, method):
    """Response of an overconstrained pile: the mismatch ``dl`` on bond ``b``
    solved by the pile's :class:`granular.model.elastic_response.LocalSolver`
    (``"local"``) or by :func:`rigidity.solve_elastic` (``"full"``)."""
    if precision != "float" or streaming:
        raise RigidityError(
            "overconstrained piles (overconstraint > 0) have only the elastic response "
            'so far: precision="float", streaming=False')
    if method == "local":
        u = pile.local_solver().solve(b, dl).displacements
    else:
        eps = np.zeros(pile.n_bonds)
        eps[b] = dl
        u = solve_elastic(pile.network(), pile.stiffness, mismatch=eps).displacements
    H, W = pile.H, pile.width
    dx, dy = u[:, 0].copy(), u[:, 1].copy()
    y = dy[: H * W].reshape(H, W)
    l_dy = _log_or_ninf((y * y).sum(axis=1))
    l_d = _log_or_ninf((dx[: H * W] ** 2 + dy[: H * W] ** 2).reshape(H, W).sum(axis=1))
    l_my = _log_or_ninf(np.abs(y).max(axis=1))
    return Response(bond=b, precision="elastic", streaming=False, dy=_ro(dy), dx=_ro(dx),
                    dy_mantissa=None, dx_mantissa=None, exponent=_ro(np.zeros(H, np.int64)),
                    log_Dy=_logsum(l_dy), log_D=_logsum(l_d), log_max_dy=float(l_my.max()),
                    layer_log_Dy=_ro(l_dy), layer_log_max_dy=_ro(l_my),
                    grows=_elastic_grows(y[-1], u, dl, grow_threshold, CHECK_RTOL))


def _elastic_grows(top, u, dl, grow_threshold, rtol):
    """Growth of an elastic response: the top-layer ``max |dy|`` against
    ``grow_threshold |dl|``, ties within the solve's acceptance tolerance
    ``rtol * max(|dl|, max |u|)`` (both solvers are checked to it)."""
    if dl == 0:
        return False
    scale = max(abs(dl), float(np.abs(u).max()) if u.size else 0.0)
    return classify_growth(float(np.abs(top).max()), grow_threshold * abs(dl), rtol * scale)
