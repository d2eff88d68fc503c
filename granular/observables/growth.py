"""Growing vs dying responses of a triangular pile: the fraction of growing
responses and the means of ``ln D_y`` over perturbed bonds
(:func:`response_statistics`).  Re-exported by :mod:`granular.observables`.

* **Zero responses**: ``log_Dy = -inf`` (``D_y = 0`` exactly) is never
  averaged: means are over the finite values and the zeros are counted.
* **Ties**: a response whose growth verdict is a tie (``Response.grows is
  None``) is counted in ``n_undecided`` and left out of ``fraction_growing``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granular.model.pile import TriangularPile
from granular.model.response import growth_counts
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkTypeError

__all__ = ["ResponseStatistics", "response_statistics"]


# --------------------------------------------------------- growing vs dying
@dataclass(frozen=True, repr=False, eq=False)
class ResponseStatistics:
    """Statistics of ``ln D_y`` over perturbed bonds (arrays read-only).

    Attributes
    ----------
    bonds, log_Dy, grows, undecided : ndarray, shape (n_samples,)
        Per sample; ``grows`` is True for a response decided growing,
        ``undecided`` for a tie (:attr:`granular.Response.grows` is None: the
        top-layer maximum within the method's accuracy of the threshold).
    n_samples, n_growing, n_undecided, n_zero, n_nonfinite : int
        ``n_zero``: ``D_y = 0`` exactly (``log_Dy = -inf``); ``n_nonfinite``:
        NaN or ``+inf`` (should be 0).
    fraction_growing : float
        ``n_growing / (n_samples - n_undecided)`` (ties are left out, and
        counted in ``n_undecided``).
    mean_log_Dy : float
        Mean of ``ln D_y`` over the ``n_samples - n_zero - n_nonfinite``
        finite samples (NaN if none).  The mean over all samples is ``-inf``
        when ``n_zero > 0``; it is never formed silently.
    mean_log_Dy_growing : float
        Mean over the growing (finite) samples (NaN if none).
    """

    bonds: np.ndarray
    log_Dy: np.ndarray
    grows: np.ndarray
    undecided: np.ndarray
    n_samples: int
    n_growing: int
    n_undecided: int
    n_zero: int
    n_nonfinite: int
    fraction_growing: float
    mean_log_Dy: float
    mean_log_Dy_growing: float

    def __repr__(self):
        return (f"ResponseStatistics(n_samples={self.n_samples}, n_growing={self.n_growing}, "
                f"n_undecided={self.n_undecided}, n_zero={self.n_zero}, "
                f"n_nonfinite={self.n_nonfinite}, "
                f"fraction_growing={self.fraction_growing:.6g}, "
                f"mean_log_Dy={self.mean_log_Dy:.6g}, "
                f"mean_log_Dy_growing={self.mean_log_Dy_growing:.6g})")


def _mean_or_nan(a):
    return float(np.mean(a)) if a.size else math.nan


def response_statistics(pile, bonds=None, *, precision="float"):
    """Fraction of growing responses and the means of ``ln D_y`` over bonds.

    Parameters
    ----------
    pile : TriangularPile
    bonds : array_like of int, optional
        Perturbed bonds; default :meth:`~granular.TriangularPile.bottom_bonds`.
    precision : {"float", "unscaled", "exact"}, default "float"
        Passed to :meth:`~granular.TriangularPile.response` (streaming for
        the float modes of isostatic piles).

    Returns
    -------
    ResponseStatistics

    Examples
    --------
    >>> from granular import TriangularPile
    >>> from granular.observables import response_statistics
    >>> st = response_statistics(TriangularPile(20, seed=1))
    >>> st.n_samples, st.n_growing + int((~st.grows).sum()) == st.n_samples, st.n_undecided
    (40, True, 0)
    """
    if not isinstance(pile, TriangularPile):
        raise InvalidNetworkTypeError(f"expected a TriangularPile; got {type(pile).__name__}")
    b = pile.bottom_bonds() if bonds is None else np.asarray(bonds)
    if b.ndim != 1 or (b.size and b.dtype.kind not in "iu"):
        raise InvalidNetworkTypeError("bonds must be a 1-d array of integers")
    stream = precision != "exact" and pile.overconstraint == 0
    logs, verdicts = np.empty(b.size), []
    for j, bond in enumerate(b.tolist()):
        r = pile.response(bond, precision=precision, streaming=stream)
        logs[j] = r.log_Dy
        verdicts.append(r.grows)
    grows, undecided, fraction = growth_counts(verdicts)
    zero = np.isneginf(logs)
    bad = np.isnan(logs) | np.isposinf(logs)
    fin = ~zero & ~bad
    n = int(b.size)
    return ResponseStatistics(
        _ro(b.astype(np.int64)), _ro(logs), _ro(grows), _ro(undecided), n, int(grows.sum()),
        int(undecided.sum()), int(zero.sum()), int(bad.sum()),
        fraction,
        _mean_or_nan(logs[fin]), _mean_or_nan(logs[fin & grows]))
