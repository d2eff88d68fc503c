"""The response identity ``f_b = sum_i W_i dy_i^(b)`` of Moukarzel (1998):
both sides for a bond of an isostatic pile, exactly (rationals or
multi-limb integers) or in float64 (:func:`response_identity`,
:func:`response_identities`), and its overconstrained form, Eq. (1) of the
paper, ``sum_ov f_ov dl_ov/dl_b' = sum_i W_i dy_i/dl_b'`` over the
overconstrained graph of ``b'``, in float64 with a tolerance from the
solvers' accuracy.  Re-exported by :mod:`granular.observables`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from granular.model.elastic_response import CHECK_RTOL as _LOCAL_RTOL
from granular.model.pile import TriangularPile
from rigidity import rigidity_matrix
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError, RigidityError
from rigidity.mechanics.elastic import CHECK_RTOL as _ELASTIC_RTOL

from . import _identity_kernels

__all__ = ["ResponseIdentity", "response_identity", "response_identities"]

_LN2 = math.log(2.0)


# ------------------------------------------------------------------ identity
@dataclass(frozen=True, repr=False, eq=False)
class ResponseIdentity:
    """The two sides of ``f_b = sum_i W_i dy_i^(b)`` for one bond.

    Attributes
    ----------
    bond : int
    precision : str
    force, weighted_sum : Fraction (``"exact"``), int (``"integer"``) or float
        ``f_b`` and ``sum_i W_i dy_i``.  In float mode the sum is formed from
        the mantissas with a common power-of-two scale; its rounding error is
        about ``eps * sum_i W_i |dy_i|``, so it is meaningless once the
        cancellation exceeds ``1/eps``.
    relative_error : float
        ``|force - weighted_sum| / |force|`` (0 if both are 0, inf if only
        the force is).
    cancellation : Fraction (``"exact"``) or float (``"integer"``: float64 of
        the exact ratio, inf beyond float64)
        ``sum_i W_i |dy_i| / |f_b|`` (inf if ``f_b = 0``; float mode: inf
        beyond float64, use :attr:`log_cancellation`).
    log_cancellation : float
        Its natural log.
    holds : bool or None
        ``"exact"``, ``"integer"``: whether the identity holds exactly; None
        in float mode on an isostatic pile.  ``"elastic"`` (``O_v > 0``):
        whether ``|force - weighted_sum|`` is within the derived bound
        (``tolerance * |force|``); None on a tie (within a relative
        ``2**-20`` of the bound).
    tolerance : float or None
        ``"elastic"`` only: the relative error the solvers' accuracy allows
        (see :func:`response_identity`); None otherwise.
    """

    bond: int
    precision: str
    force: object
    weighted_sum: object
    relative_error: float
    cancellation: object
    log_cancellation: float
    holds: bool | None
    tolerance: float | None = None

    def __repr__(self):
        tol = "" if self.tolerance is None else f", tolerance={self.tolerance:.3g}"
        return (f"ResponseIdentity(bond={self.bond}, precision={self.precision!r}, "
                f"force={float(self.force):.6g}, weighted_sum={float(self.weighted_sum):.6g}, "
                f"relative_error={self.relative_error:.3g}{tol}, "
                f"log_cancellation={self.log_cancellation:.6g}, holds={self.holds})")


def _flog(q):
    q = abs(q)
    if q == 0:
        return -math.inf
    return math.log(q.numerator) - math.log(q.denominator)


def _identity_one(pile, b, precision, exact_forces):
    if precision == "exact":
        f = exact_forces[b]
        _, Y = pile.response(b, precision="exact").exact
        w = pile.weight.tolist()
        rhs = sum((Fraction(wi) * y for wi, y in zip(w, Y) if y), Fraction(0))
        absum = sum((Fraction(wi) * abs(y) for wi, y in zip(w, Y) if y), Fraction(0))
        diff = abs(f - rhs)
        rel = (0.0 if diff == 0 else math.inf) if f == 0 else float(diff / abs(f))
        ratio = (Fraction(0) if absum == 0 else math.inf) if f == 0 else absum / abs(f)
        lr = (-math.inf if absum == 0 else math.inf) if f == 0 else _flog(absum) - _flog(f)
        return ResponseIdentity(b, "exact", f, rhs, rel, ratio, lr, f == rhs)
    f = float(pile.forces[b])
    r = pile.response(b, precision=precision)
    H, W = pile.H, pile.width
    w = pile.weight[: H * W].reshape(H, W)
    m = np.asarray(r.dy_mantissa[: H * W]).reshape(H, W)
    e = np.asarray(r.exponent)
    s = (w * m).sum(axis=1)        # per layer, in the layer's frame
    a = (w * np.abs(m)).sum(axis=1)
    live = a > 0
    if not live.any():
        rhs, log_abs = 0.0, -math.inf
    else:
        E = int(e[live].max())
        with np.errstate(over="ignore"):
            rhs = float(np.ldexp(np.ldexp(s[live], e[live] - E).sum(), E))
        la = np.log(a[live]) + e[live] * _LN2
        top = float(la.max())
        log_abs = top + math.log(float(np.exp(la - top).sum()))
    diff = abs(f - rhs)
    rel = (0.0 if diff == 0 else math.inf) if f == 0 else diff / abs(f)
    lr = (-math.inf if log_abs == -math.inf else math.inf) if f == 0 else log_abs - math.log(abs(f))
    with np.errstate(over="ignore"):
        ratio = float(np.exp(lr))
    return ResponseIdentity(b, precision, f, rhs, rel, ratio, lr, None)


#: Relative width of the tie window around the derived bound.
_TIE = 2.0 ** -20


def _identities_elastic(pile, bonds):
    """Eq. (1) at ``O_v > 0`` for every bond of ``bonds`` (see
    :func:`response_identity`): float64, the gravity forces of the elastic
    network and its response to a unit mismatch on each bond."""
    f = np.asarray(pile.forces, dtype=float)
    R, free = rigidity_matrix(pile.network())
    w = pile.weight[free]
    # force scale of the gravity solve, per coordinate: |F| + |R|^T |f|
    scale_g = float((np.abs(R).T @ np.abs(f)
                     + np.repeat(np.abs(w), 2) * np.tile([0.0, 1.0], free.size)).max())
    m = f.size
    eps = np.finfo(float).eps
    solver = pile.local_solver()
    out = []
    for b in bonds:
        r = solver.solve(b, 1.0)
        u = np.asarray(r.displacements)[free]            # (n_free, 2)
        ext = np.asarray(r.extensions)                    # R u, every bond
        q = np.asarray(r.region_bonds)
        lhs_terms = f[q] * ext[q]
        lhs = float(lhs_terms.sum())
        rhs_terms = w * u[:, 1]
        rhs = float(rhs_terms.sum())
        outside = np.ones(m, bool)
        outside[q] = False
        scale_u = max(1.0, float(np.abs(u).max()) if u.size else 0.0)
        absum = float(np.abs(rhs_terms).sum())
        tol_abs = (_ELASTIC_RTOL * scale_g * float(np.abs(u).sum())
                   + _LOCAL_RTOL * scale_u * float(np.abs(f[outside]).sum())
                   + 2 * (m + u.size) * eps * (float(np.abs(lhs_terms).sum()) + absum))
        diff = abs(lhs - rhs)
        if abs(diff - tol_abs) <= _TIE * tol_abs:
            holds = None
        else:
            holds = bool(diff <= tol_abs)
        if lhs == 0:
            rel = 0.0 if diff == 0 else math.inf
            tol = math.inf
            lr = -math.inf if absum == 0 else math.inf
        else:
            rel, tol = diff / abs(lhs), tol_abs / abs(lhs)
            lr = (math.log(absum) if absum > 0 else -math.inf) - math.log(abs(lhs))
        with np.errstate(over="ignore"):
            ratio = float(np.exp(lr))
        out.append(ResponseIdentity(int(b), "elastic", lhs, rhs, rel, ratio, lr, holds, tol))
    return out


_LIMB_BITS = 62


def _identity_integer(pile, bonds, limbs=2, bits=_LIMB_BITS):
    """Exact integer check of every bond (see :mod:`granular.observables._identity_kernels`).
    ``limbs``, ``bits``: the starting big-integer format; later bonds start
    with enough limbs for 4x the largest ``sum |Y|`` seen so far, and any
    overflow (detected in the kernel) reruns the bond with twice the limbs."""
    if pile._spos is not None:
        raise RigidityError('precision="integer" needs the perfect lattice (geometry="lattice")')
    if not np.all(pile._weight == 1.0):
        raise InvalidNetworkError('precision="integer" needs unit weights (weight=1.0)')
    H, W = pile.H, pile.width
    config = np.ascontiguousarray(pile._config)
    forces = np.empty(2 * H * W, dtype=np.int64)
    if _identity_kernels.int_forces_kernel(H, W, config, np.ones(1, np.int64), forces) < 0:
        raise RigidityError("integer forces left the int64 range")  # pragma: no cover
    out = []
    n_fit = 1      # limbs that held every value so far (a starting guess only:
    for b in bonds:  # overflow is detected and retried with twice the limbs)
        site, d = pile.bond_site_direction(b)
        n = max(limbs, n_fit)
        while True:
            total = np.empty(n, dtype=np.int64)
            stats = np.empty(3)
            if _identity_kernels.identity_kernel(H, W, config, site, d, n, bits,
                                                 total, stats) == 0:
                break
            n *= 2
        f = int(forces[b])
        rhs = _identity_kernels.limbs_to_int(total, bits)
        absum = float(stats[0])
        if math.isfinite(absum) and absum > 0:   # room for 4 sum|Y| (P, Q, partial sums)
            n_fit = max(n_fit, 1 + max(0, math.ceil((math.log2(absum) + 4 - bits + 2) / bits)))
        diff = abs(f - rhs)
        rel = (0.0 if diff == 0 else math.inf) if f == 0 else float(Fraction(diff, abs(f)))
        if f == 0:
            ratio = 0.0 if absum == 0 else math.inf
            lr = -math.inf if absum == 0 else math.inf
        else:
            ratio = absum / abs(f)
            lr = math.log(absum) - math.log(abs(f)) if absum > 0 else -math.inf
        out.append(ResponseIdentity(b, "integer", f, rhs, rel, ratio, lr, f == rhs))
    return out


def response_identity(pile, bond, precision="exact"):
    """Check ``f_b = sum_i W_i dy_i^(b)`` (Moukarzel 1998) for one bond.

    Parameters
    ----------
    pile : TriangularPile
        Isostatic (``overconstraint = 0``) for ``"exact"``, ``"integer"``
        and ``"unscaled"``; ``"float"`` also takes an overconstrained pile
        (``O_v > 0``, below).
    bond : int
    precision : {"exact", "integer", "float", "unscaled"}, default "exact"
        ``O_v > 0``: only ``"float"`` (the default ``"exact"`` and the
        others raise :class:`~rigidity.exceptions.RigidityError`).
        ``"exact"``: rational forces and displacements (small H, e.g. <= 64).
        ``"integer"``: the same values as exact integers (perfect lattice,
        unit weights only): the forces and the displacements of a unit
        stretch are integers in scaled units (see
        :mod:`granular.observables._identity_kernels`), propagated in a numba kernel with
        fixed-length multi-limb integers (62-bit limbs, as many as the
        values need; overflow is detected and the bond rerun with twice the
        limbs), so the check is
        exact, ``holds`` is decided on integers and the residual is exactly
        0 when it holds.  Cost: O(N) limb additions per bond (5 limbs at
        H = 2000, where ``|dy|`` reaches ~1e70), stopping early for dying
        responses (timings: the accuracy page of the docs).
        ``"float"``: :attr:`~granular.TriangularPile.forces` and the scaled
        float64 response; the cancellation is reported as a log.

    Returns
    -------
    ResponseIdentity
        ``O_v > 0``: ``precision="elastic"``, ``force`` the left side of
        Eq. (1), ``weighted_sum`` its right side, and ``tolerance``.

    Notes
    -----
    *Overconstrained piles* (Eq. (1) of the paper).  With ``R`` the rigidity
    matrix, ``f`` the gravity forces of the elastic network
    (:attr:`~granular.TriangularPile.forces`: ``R^T f = (0, W_i)`` per
    site) and ``u`` the response to a unit mismatch on ``b'``
    (:meth:`~granular.TriangularPile.local_solver`), virtual work gives
    ``f . (R u) = sum_i W_i u_y,i``, and ``R u`` (the change of length of
    every bond, ``dl_b / dl_b'`` per unit mismatch) vanishes outside the
    overconstrained graph ``Q`` of ``b'``, so ``sum_{b in Q} f_b (R u)_b =
    sum_i W_i dy_i``.  Both sides are normalised per unit mismatch of
    ``b'``; the paper's normalisation per unit change of the actual length
    (``(R u)_b' < 1``) divides both by ``(R u)_b'``, which leaves the
    relative error unchanged.  Because ``f`` and the self-stress of the
    response share the stiffness, the left side also equals ``f_b'`` (the
    response is the influence line of ``f_b'``, Mueller-Breslau); the
    isostatic form without the other ``ov`` terms, ``f_b' (R u)_b' = sum_i
    W_i dy_i``, does not hold.  The bound on ``|lhs - rhs|`` is
    ``CHECK_RTOL_e * S_g * sum |u| + CHECK_RTOL_l * max(1, max |u|) *
    sum_{b not in Q} |f_b| + 2 (m + 2 n) eps (sum_Q |f_b (R u)_b| + sum_i
    W_i |u_y,i|)``: the equilibrium residual the elastic solve allows
    (:data:`rigidity.mechanics.elastic.CHECK_RTOL` of the force scale
    ``S_g = max(|F| + |R|^T |f|)``), the length changes outside ``Q`` the
    local solver allows (:data:`granular.model.elastic_response.CHECK_RTOL`)
    and the rounding of the two sums.  ``holds`` compares the error with
    that bound; within ``2**-20`` of it, None (a tie).  Cost: one elastic
    solve of the gravity forces per pile (cached), one local response per
    bond.

    Examples
    --------
    >>> from granular import TriangularPile
    >>> from granular.observables import response_identity
    >>> pile = TriangularPile(8, seed=5)
    >>> r = response_identity(pile, 3)
    >>> r.holds, r.relative_error, bool(r.cancellation >= 1)
    (True, 0.0, True)
    >>> r2 = response_identity(pile, 3, precision="integer")
    >>> r2.holds, r2.force == r.force, r2.weighted_sum == r.weighted_sum
    (True, True, True)
    >>> r3 = response_identity(TriangularPile(8, overconstraint=0.2, seed=5), 3,
    ...                        precision="float")
    >>> r3.precision, r3.holds, bool(r3.relative_error <= r3.tolerance < 1e-4)
    ('elastic', True, True)
    """
    return response_identities(pile, [bond], precision)[0]


def response_identities(pile, bonds=None, precision="exact"):
    """:func:`response_identity` for many bonds (default the bottom bonds),
    computing the exact forces once.  Returns a list of :class:`ResponseIdentity`."""
    if not isinstance(pile, TriangularPile):
        raise InvalidNetworkTypeError(f"expected a TriangularPile; got {type(pile).__name__}")
    if precision not in ("exact", "integer", "float", "unscaled"):
        raise InvalidNetworkError(
            f'precision must be "exact", "integer", "float" or "unscaled"; got {precision!r}')
    if pile.overconstraint > 0 and precision != "float":
        raise RigidityError('on an overconstrained pile (overconstraint > 0) the identity, '
                            'Eq. (1), is checked in float64 only: use precision="float"')
    b = pile.bottom_bonds() if bonds is None else np.asarray(bonds)
    if b.ndim != 1 or (b.size and b.dtype.kind not in "iu"):
        raise InvalidNetworkTypeError("bonds must be a 1-d array of integers")
    for x in b.tolist():
        pile._check_bond(x)
    if pile.overconstraint > 0:
        return _identities_elastic(pile, b.tolist())
    if precision == "integer":
        return _identity_integer(pile, b.tolist())
    ef = pile.exact_forces()[0] if precision == "exact" else None
    return [_identity_one(pile, x, precision, ef) for x in b.tolist()]
