"""The response identity ``f_b = sum_i W_i dy_i^(b)`` of Moukarzel (1998):
both sides for a bond of an isostatic pile, exactly (rationals or
multi-limb integers) or in float64 (:func:`response_identity`,
:func:`response_identities`).  Re-exported by :mod:`granular.observables`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from granular.model.pile import TriangularPile
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError, RigidityError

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
        in float mode.
    """

    bond: int
    precision: str
    force: object
    weighted_sum: object
    relative_error: float
    cancellation: object
    log_cancellation: float
    holds: bool | None

    def __repr__(self):
        return (f"ResponseIdentity(bond={self.bond}, precision={self.precision!r}, "
                f"force={float(self.force):.6g}, weighted_sum={float(self.weighted_sum):.6g}, "
                f"relative_error={self.relative_error:.3g}, "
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
        Isostatic (``overconstraint = 0``): otherwise the identity has extra
        terms and :class:`~rigidity.exceptions.RigidityError` is raised.
    bond : int
    precision : {"exact", "integer", "float", "unscaled"}, default "exact"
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
    """
    return response_identities(pile, [bond], precision)[0]


def response_identities(pile, bonds=None, precision="exact"):
    """:func:`response_identity` for many bonds (default the bottom bonds),
    computing the exact forces once.  Returns a list of :class:`ResponseIdentity`."""
    if not isinstance(pile, TriangularPile):
        raise InvalidNetworkTypeError(f"expected a TriangularPile; got {type(pile).__name__}")
    if pile.overconstraint > 0:
        raise RigidityError("the identity f_b = sum_i W_i dy_i holds for isostatic piles "
                            "(overconstraint = 0) only")
    if precision not in ("exact", "integer", "float", "unscaled"):
        raise InvalidNetworkError(
            f'precision must be "exact", "integer", "float" or "unscaled"; got {precision!r}')
    b = pile.bottom_bonds() if bonds is None else np.asarray(bonds)
    if b.ndim != 1 or (b.size and b.dtype.kind not in "iu"):
        raise InvalidNetworkTypeError("bonds must be a 1-d array of integers")
    for x in b.tolist():
        pile._check_bond(x)
    if precision == "integer":
        return _identity_integer(pile, b.tolist())
    ef = pile.exact_forces()[0] if precision == "exact" else None
    return [_identity_one(pile, x, precision, ef) for x in b.tolist()]
