"""A lean isostatic pile for very tall piles: at most one configuration byte
per site is stored (or only O(W sqrt H) checkpoints), and responses are
streamed.

:class:`LeanPile` builds the same perfect-lattice isostatic pile
(``overconstraint = 0``, scalar weight) as :class:`granular.TriangularPile`
with the same integer seed, with the same S/R/L codes, but:

* **no per-site floats**: the uniforms are regenerated block by block
  (``numpy.random.PCG64(seed)`` advanced to the block's first site, the
  same stream as ``numpy.random.default_rng(seed).random(H W)``: one 64-bit
  output per double), the loads live in the two-layer buffer of the
  top-down build and the forces are not stored;
* **streaming responses**: :meth:`LeanPile.response` propagates bottom-up
  with two rolling layers (:func:`granular.model._lattice_response.response_layers`),
  so ``dy`` is None and only the per-layer summaries (``log_Dy``,
  ``layer_log_max_dy``, ...) and, if asked for, P_h at chosen heights
  (:attr:`Response.histogram`) are returned.

Two storage modes (``store``):

* ``"codes"`` (default): the ``H W`` codes, one byte per site; a response
  costs one propagation.
* ``"checkpoints"``: the S/R/L choice is top-down (it depends on the load
  from above) and the response bottom-up, so instead of the codes only the
  load row of the top-down build is kept every ``B`` layers (``16 W`` bytes
  each; ``B = 4 sqrt(H)`` by default).  A response regenerates each block of
  ``B`` layers of codes from its checkpoint, bottom block first, and
  propagates through it: memory ``O(W sqrt H)`` (``16 W H / B + B W``
  bytes, about 8 MB at ``H = W = 10^4``) for one extra build per response.
  The regenerated codes are bit-identical (same arithmetic in the same
  order, same uniforms).

What is not lean: per-site weights (they would need 8 bytes per site; pass
a scalar, or use :class:`granular.TriangularPile`), overconstraints
(``O_v > 0`` needs elastic solves: :class:`granular.TriangularPile`), and
generic or polydisperse geometry (site positions: ``TriangularPile``).
"""

from __future__ import annotations

import math

import numpy as np

from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.memory import check_memory

from .._validation import check_bond_index, check_pile_size, check_response_args
from . import _lattice_kernels, _lattice_response, _lean_kernels
from .propagation import histogram_arrays, response_from_kernel

__all__ = ["LeanPile"]

_HALF_SQRT3 = math.sqrt(3.0) / 2.0
_PRECISIONS = ("float", "unscaled")
_STORES = ("codes", "checkpoints")


class LeanPile:
    """An isostatic perfect-lattice pile storing only its S/R/L codes (or
    checkpoints of its top-down build).

    Parameters
    ----------
    H : int
        Number of layers (>= 1).
    width : int, optional
        Even, >= 4; default ``W = H`` rounded up to even and to at least 4.
    p_S : float, default 0.5
        Probability of the configuration S.
    weight : float, default 1.0
        Weight of every site (a finite scalar > 0; per-site weights are not
        lean: use :class:`granular.TriangularPile`).
    seed : int, optional
        Non-negative integer (the stream must be re-seekable); None draws one
        (kept in :attr:`seed`).  ``LeanPile(H, W, seed=s)`` has the codes of
        ``TriangularPile(H, W, seed=s)``.
    overconstraint : float, default 0.0
        Must be 0: ``O_v > 0`` piles need elastic solves (not lean); use
        :class:`granular.TriangularPile`.
    block_sites : int, default 2**17
        Uniforms generated per block (rounded to whole layers, at least one).
    store : {"codes", "checkpoints"}, default "codes"
        What is kept (see the module notes): the codes (``H W`` bytes) or the
        load rows every ``checkpoint_layers`` layers (``O(W sqrt H)``; each
        response then regenerates the codes block by block).
    checkpoint_layers : int, optional
        ``store="checkpoints"``: layers per block (default
        ``ceil(4 sqrt(H))``, which minimises ``16 W H / B + B W``).

    Attributes
    ----------
    H, width, n_sites, n_bonds, seed : int
        ``n_sites = (H + 1) W`` (floor included); ``n_bonds = 2 H W``.
    config : ndarray of int8, shape (H W,)
        S/R/L codes of the pile sites (read-only; no floor entries).  With
        ``store="checkpoints"`` they are regenerated on each access
        (``H W`` bytes, one build).
    n_tensile : int
        Tensile bonds of the top-down forces (0 on the perfect lattice).
    floor_load : ndarray, shape (W, 2)
        Physical load on each floor site.
    store : str
        The storage mode.
    stored_bytes : int
        Bytes kept between calls (codes, or checkpoints).

    Examples
    --------
    >>> import numpy as np
    >>> from granular import TriangularPile
    >>> from granular.model.lean import LeanPile
    >>> lean = LeanPile(8, seed=1)
    >>> bool(np.array_equal(lean.config, TriangularPile(8, seed=1).config[:64]))
    True
    >>> r = lean.response(0)
    >>> r.streaming, r.dy is None
    (True, True)
    >>> r.log_Dy == TriangularPile(8, seed=1).response(0).log_Dy
    True
    >>> small = LeanPile(8, seed=1, store="checkpoints", checkpoint_layers=3)
    >>> small.response(0, heights=[0, 7]).histogram.equal_counts(
    ...     lean.response(0, heights=[0, 7]).histogram)
    True
    """

    def __init__(self, H, width=None, p_S=0.5, weight=1.0, seed=None, *, overconstraint=0.0,
                 block_sites=2 ** 17, store="codes", checkpoint_layers=None):
        H, W = check_pile_size(H, width)
        if not isinstance(p_S, (int, float, np.floating, np.integer)) or not 0 <= p_S <= 1:
            raise InvalidNetworkError(f"p_S must be a number in [0, 1]; got {p_S!r}")
        if not isinstance(weight, (int, float, np.floating, np.integer)) or isinstance(
                weight, bool):
            raise InvalidNetworkError(
                f"LeanPile takes one scalar weight (per-site weights would cost 8 bytes per "
                f"site); use TriangularPile(weight=array) instead; got {type(weight).__name__}")
        if not math.isfinite(weight) or weight <= 0:
            raise InvalidNetworkError(f"weight must be a finite number > 0; got {weight!r}")
        if (not isinstance(overconstraint, (int, float, np.floating, np.integer))
                or overconstraint != 0):
            raise InvalidNetworkError(
                "LeanPile is isostatic only: overconstraint > 0 needs elastic solves on the "
                f"whole network (not lean); use TriangularPile; got {overconstraint!r}")
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(2, np.uint64)[0])
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
            raise InvalidNetworkTypeError(
                f"seed must be a non-negative integer (or None); got {seed!r}")
        if not isinstance(block_sites, (int, np.integer)) or block_sites < 1:
            raise InvalidNetworkError(f"block_sites must be an integer >= 1; got {block_sites!r}")
        if store not in _STORES:
            raise InvalidNetworkError(f"store must be one of {_STORES}; got {store!r}")
        if checkpoint_layers is None:
            checkpoint_layers = math.ceil(4 * math.sqrt(H))
        elif store != "checkpoints":
            raise InvalidNetworkError('checkpoint_layers needs store="checkpoints"')
        if (not isinstance(checkpoint_layers, (int, np.integer))
                or isinstance(checkpoint_layers, bool) or checkpoint_layers < 1):
            raise InvalidNetworkError(
                f"checkpoint_layers must be an integer >= 1; got {checkpoint_layers!r}")
        B = min(int(checkpoint_layers), H) if store == "checkpoints" else H
        # codes: one byte per site; checkpoints: two float loads per column per
        # block plus one block of codes; both: a block of uniforms (8 per site)
        stored = H * W if store == "codes" else -(-H // B) * W * 16 + B * W
        check_memory(stored + 8 * max(int(block_sites), W) + 64 * W,
                     f"LeanPile(H={H}, width={W}, store={store!r})")
        self.H, self.width, self.seed = H, W, int(seed)
        self.p_S, self.weight = float(p_S), float(weight)
        self.store = store
        self.n_sites = (H + 1) * W
        self.n_bonds = 2 * H * W
        self._w = np.array([self.weight])
        self._step = max(1, int(block_sites) // W)
        self._B = min(int(checkpoint_layers), H) if store == "checkpoints" else H
        buf = np.zeros((2, W, 2))
        if store == "codes":
            config = np.empty(H * W, dtype=np.int8)
            self.n_tensile = self._build(H, 0, buf, config, 0)
            self._config = _ro(config)
            self._ckpt = None
            self.stored_bytes = config.nbytes
        else:
            B = self._B
            n_blocks = -(-H // B)
            self._ckpt = np.zeros((n_blocks, W, 2))
            scratch = np.empty(B * W, dtype=np.int8)
            n_tensile = 0
            for j in range(n_blocks - 1, -1, -1):
                k_lo, k_hi = j * B, min(H, (j + 1) * B)
                self._ckpt[j] = buf[(k_hi - 1) % 2]   # loads on layer k_hi - 1; the other row is 0
                n_tensile += self._build(k_hi, k_lo, buf, scratch, k_lo * W)
            self.n_tensile = n_tensile
            self._config = None
            self.stored_bytes = self._ckpt.nbytes
        floor = buf[1].copy()
        floor[:, 0] *= _HALF_SQRT3
        self.floor_load = _ro(floor)

    def _build(self, k_hi, k_lo, buf, config, cfg_off):
        """Top-down build of layers ``k_hi - 1 .. k_lo`` (uniforms regenerated
        in blocks of ``self._step`` layers) into ``config[i - cfg_off]``;
        returns the number of tensile forces."""
        W = self.width
        bg = np.random.PCG64(self.seed)
        start = bg.state
        gen = np.random.Generator(bg)
        n_tensile = 0
        while k_hi > k_lo:
            k_b = max(k_lo, k_hi - self._step)
            bg.state = start
            bg.advance(k_b * W)
            u = gen.random((k_hi - k_b) * W)
            n_tensile += int(_lean_kernels.lean_build_block(k_hi, k_b, W, u, self.p_S, self._w,
                                                            config, cfg_off, buf))
            k_hi = k_b
        return n_tensile

    def _block_codes(self, j, scratch):
        """Regenerate the codes of checkpoint block ``j`` into ``scratch``;
        returns ``(k_lo, k_hi)``."""
        W, B = self.width, self._B
        k_lo, k_hi = j * B, min(self.H, (j + 1) * B)
        buf = np.zeros((2, W, 2))
        buf[(k_hi - 1) % 2] = self._ckpt[j]
        self._build(k_hi, k_lo, buf, scratch, k_lo * W)
        return k_lo, k_hi

    @property
    def config(self) -> np.ndarray:
        """S/R/L codes of the pile sites, shape (H W,), int8 (read-only)."""
        if self._config is not None:
            return self._config
        out = np.empty(self.H * self.width, dtype=np.int8)
        scratch = np.empty(self._B * self.width, dtype=np.int8)
        for j in range(self._ckpt.shape[0]):
            k_lo, k_hi = self._block_codes(j, scratch)
            out[k_lo * self.width:k_hi * self.width] = scratch[:(k_hi - k_lo) * self.width]
        return _ro(out)

    def _code(self, i):
        if self._config is not None:
            return int(self._config[i])
        scratch = np.empty(self._B * self.width, dtype=np.int8)
        k_lo, _ = self._block_codes(i // (self._B * self.width), scratch)
        return int(scratch[i - k_lo * self.width])

    def bottom_bonds(self) -> np.ndarray:
        """Indices of the bonds whose upper site is in layer 0 (bonds 0 to 2W - 1)."""
        return np.arange(2 * self.width if self.H > 0 else 0, dtype=np.int64)

    def bond_site_direction(self, bond):
        """``(upper site, direction)`` of a bond (site ``i`` owns ``2i, 2i + 1``)."""
        i, slot = divmod(check_bond_index(bond, self.n_bonds), 2)
        cfg = self._code(i)
        for d in range(3):
            if _lattice_kernels.bond_slot(cfg, False, d) == slot:
                return i, d
        raise AssertionError("inconsistent bond layout")  # pragma: no cover

    def response(self, bond, precision="float", *, dl=1.0, grow_threshold=0.5, heights=None,
                 bins=None):
        """Streamed displacements induced by stretching ``bond`` by ``dl``.

        Same propagation, scaling and summaries as
        :meth:`granular.TriangularPile.response` with ``streaming=True``
        (``dy``, ``dx`` are None); ``precision`` ``"float"`` or ``"unscaled"``.
        ``heights`` (and ``bins``, edges in ``ln |dy|``): P_h at these
        heights above the bond's layer, binned inside the propagation
        (:attr:`Response.histogram`, equal to the full-field
        :func:`granular.observables.displacement_histogram` of the same
        pile).  Memory O(W) besides what is stored; time O(H W), plus one
        regeneration of the codes with ``store="checkpoints"``.

        Examples
        --------
        >>> from granular.model.lean import LeanPile
        >>> r = LeanPile(6, seed=2).response(1, heights=[0, 3])
        >>> r.layer_log_Dy.shape, r.histogram.total.tolist()
        ((6,), [6, 6])
        """
        site, d = self.bond_site_direction(bond)
        check_response_args(precision, _PRECISIONS, dl, grow_threshold)
        H, W = self.H, self.width
        hist = histogram_arrays(heights, bins, site // W, H)
        _, edges, layers, hpos, hneg, hmisc = hist
        edges = np.array(edges)
        expo = np.zeros(H, dtype=np.int64)
        lsy, ls, lmy = np.zeros(H), np.zeros(H), np.zeros(H)
        none = np.zeros(0)
        prev, cur = np.zeros((W, 2)), np.zeros((W, 2))
        scaled = precision == "float"
        args = (site, d, float(dl), scaled, False, none, none, prev, cur)
        tail = (expo, lsy, ls, lmy, layers, edges, hpos, hneg, hmisc, none, none)
        if self._config is not None:
            _lattice_response.response_layers(0, H, W, self._config, 0, *args, 0, *tail)
        else:
            scratch = np.empty(self._B * W, dtype=np.int8)
            e = 0
            for j in range(self._ckpt.shape[0]):
                k_lo, k_hi = self._block_codes(j, scratch)
                e = _lattice_response.response_layers(k_lo, k_hi, W, scratch, k_lo * W, *args,
                                                      e, *tail)
        return response_from_kernel(H, W, int(bond), precision, True, grow_threshold, dl, expo,
                                    lsy, ls, lmy, hist=hist, base_layer=site // W)

    def __repr__(self):
        return (f"LeanPile(H={self.H}, width={self.width}, p_S={self.p_S}, seed={self.seed}, "
                f"store={self.store!r}, n_tensile={self.n_tensile})")
