"""A lean isostatic pile for very tall piles: only one configuration byte
per site is stored, and responses are streamed.

:class:`LeanPile` builds the same perfect-lattice isostatic pile
(``overconstraint = 0``, scalar weight) as :class:`granular.TriangularPile`
with the same integer seed, with the same S/R/L codes, but:

* **no per-site floats**: the uniforms are regenerated block by block
  (``numpy.random.PCG64(seed)`` advanced to the block's first site, the
  same stream as ``numpy.random.default_rng(seed).random(H W)``: one 64-bit
  output per double), the loads live in the two-layer buffer of the
  top-down build and the forces are not stored;
* **streaming responses**: :meth:`LeanPile.response` propagates bottom-up
  through the stored codes with two rolling layers
  (:func:`granular._pile_kernels.response_kernel`), so ``dy`` is None and
  only the per-layer summaries (``log_Dy``, ``layer_log_max_dy``, ...) are
  returned.

Memory: ``H W`` bytes of configuration plus O(W) floats (a block of
uniforms of about ``block_sites`` doubles, the load and displacement
buffers) plus O(H) summaries.
"""

from __future__ import annotations

import math

import numpy as np

from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError

from . import _lean_kernels, _pile_kernels
from .pile import check_pile_size
from .response import Response, _ro, propagated_response

__all__ = ["LeanPile"]

_HALF_SQRT3 = math.sqrt(3.0) / 2.0
_PRECISIONS = ("float", "unscaled")


class LeanPile:
    """An isostatic perfect-lattice pile storing only its S/R/L codes.

    Parameters
    ----------
    H : int
        Number of layers (>= 1).
    width : int, optional
        Even, >= 4; default ``W = H`` rounded up to even and to at least 4.
    p_S : float, default 0.5
        Probability of the configuration S.
    weight : float, default 1.0
        Weight of every site (finite, > 0).
    seed : int, optional
        Non-negative integer (the stream must be re-seekable); None draws one
        (kept in :attr:`seed`).  ``LeanPile(H, W, seed=s)`` has the codes of
        ``TriangularPile(H, W, seed=s)``.
    block_sites : int, default 2**17
        Uniforms generated per block (rounded to whole layers, at least one).

    Attributes
    ----------
    H, width, n_sites, n_bonds, seed : int
        ``n_sites = (H + 1) W`` (floor included); ``n_bonds = 2 H W``.
    config : ndarray of int8, shape (H W,)
        S/R/L codes of the pile sites (read-only; no floor entries).
    n_tensile : int
        Tensile bonds of the top-down forces (0 on the perfect lattice).
    floor_load : ndarray, shape (W, 2)
        Physical load on each floor site.

    Examples
    --------
    >>> import numpy as np
    >>> from granular import TriangularPile
    >>> from granular.lean import LeanPile
    >>> lean = LeanPile(8, seed=1)
    >>> bool(np.array_equal(lean.config, TriangularPile(8, seed=1).config[:64]))
    True
    >>> r = lean.response(0)
    >>> r.streaming, r.dy is None
    (True, True)
    >>> r.log_Dy == TriangularPile(8, seed=1).response(0).log_Dy
    True
    """

    def __init__(self, H, width=None, p_S=0.5, weight=1.0, seed=None, *,
                 block_sites=2 ** 17):
        H, W = check_pile_size(H, width)
        if not isinstance(p_S, (int, float, np.floating, np.integer)) or not 0 <= p_S <= 1:
            raise InvalidNetworkError(f"p_S must be a number in [0, 1]; got {p_S!r}")
        if (not isinstance(weight, (int, float, np.floating, np.integer))
                or not math.isfinite(weight) or weight <= 0):
            raise InvalidNetworkError(f"weight must be a finite number > 0; got {weight!r}")
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(2, np.uint64)[0])
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
            raise InvalidNetworkTypeError(
                f"seed must be a non-negative integer (or None); got {seed!r}")
        if not isinstance(block_sites, (int, np.integer)) or block_sites < 1:
            raise InvalidNetworkError(f"block_sites must be an integer >= 1; got {block_sites!r}")
        self.H, self.width, self.seed = H, W, int(seed)
        self.p_S, self.weight = float(p_S), float(weight)
        self.n_sites = (H + 1) * W
        self.n_bonds = 2 * H * W
        config = np.empty(H * W, dtype=np.int8)
        buf = np.zeros((2, W, 2))
        w = np.array([self.weight])
        bg = np.random.PCG64(self.seed)
        start = bg.state
        gen = np.random.Generator(bg)
        step = max(1, int(block_sites) // W)
        n_tensile = 0
        k_hi = H
        while k_hi > 0:
            k_lo = max(0, k_hi - step)
            bg.state = start
            bg.advance(k_lo * W)
            u = gen.random((k_hi - k_lo) * W)
            n_tensile += int(_lean_kernels.lean_build_block(k_hi, k_lo, W, u, self.p_S, w,
                                                            config, buf))
            k_hi = k_lo
        del u
        floor = buf[1].copy()
        floor[:, 0] *= _HALF_SQRT3
        self.floor_load = _ro(floor)
        self.n_tensile = n_tensile
        self.config = _ro(config)

    def bottom_bonds(self) -> np.ndarray:
        """Indices of the bonds whose upper site is in layer 0 (``0 .. 2W - 1``)."""
        return np.arange(2 * self.width if self.H > 0 else 0, dtype=np.int64)

    def bond_site_direction(self, bond):
        """``(upper site, direction)`` of a bond (site ``i`` owns ``2i, 2i + 1``)."""
        if not isinstance(bond, (int, np.integer)) or isinstance(bond, bool):
            raise InvalidNetworkTypeError(f"bond must be an integer; got {bond!r}")
        if not 0 <= bond < self.n_bonds:
            raise InvalidNetworkError(f"bond {bond} out of range [0, {self.n_bonds})")
        i, slot = divmod(int(bond), 2)
        cfg = int(self.config[i])
        for d in range(3):
            if _pile_kernels.bond_slot(cfg, False, d) == slot:
                return i, d
        raise AssertionError("inconsistent bond layout")  # pragma: no cover

    def response(self, bond, precision="float", *, dl=1.0, grow_threshold=0.5) -> Response:
        """Streamed displacements induced by stretching ``bond`` by ``dl``.

        Same propagation, scaling and summaries as
        :meth:`granular.TriangularPile.response` with ``streaming=True``
        (``dy``, ``dx`` are None); ``precision`` ``"float"`` or ``"unscaled"``.
        Memory O(W) besides the codes; time O(H W).

        Examples
        --------
        >>> from granular.lean import LeanPile
        >>> r = LeanPile(6, seed=2).response(1)
        >>> r.layer_log_Dy.shape
        (6,)
        """
        site, d = self.bond_site_direction(bond)
        if precision not in _PRECISIONS:
            raise InvalidNetworkError(f"precision must be one of {_PRECISIONS}; got {precision!r}")
        if not (isinstance(dl, (int, float)) and math.isfinite(dl)):
            raise InvalidNetworkError(f"dl must be a finite number; got {dl!r}")
        if not (isinstance(grow_threshold, (int, float)) and grow_threshold > 0):
            raise InvalidNetworkError(f"grow_threshold must be > 0; got {grow_threshold!r}")
        return propagated_response(self.H, self.width, self.config, int(bond), site, d, dl,
                                   precision, True, grow_threshold)

    def __repr__(self):
        return (f"LeanPile(H={self.H}, width={self.width}, p_S={self.p_S}, seed={self.seed}, "
                f"n_tensile={self.n_tensile})")
