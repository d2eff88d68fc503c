"""The package's single jit policy.

Every compiled kernel in :mod:`rigidity` and :mod:`granular` is decorated
with :func:`jit`, never with ``numba.njit`` directly, so that options live in
one place:

* ``nogil=True`` always (kernels may run in threads),
* ``cache=True`` unless the environment variable
  ``ISOSTATIC_DISABLE_NUMBA_CACHE`` is set to ``1`` (numba's on-disk cache does
  not notice changes in helpers defined in other files; clear ``__pycache__``
  or set the switch when developing kernels),
* no ``fastmath``: results must not depend on reassociation.

Setting ``NUMBA_DISABLE_JIT=1`` runs every kernel as plain Python (slow, but
useful for coverage and debugging).

Two bit casts for kernels that select floats without branches:
:func:`float_bits` and :func:`bits_float` (the IEEE 754 bits of a float64 as
an int64 and back; compiled to a single bitcast, plain :mod:`struct` calls
under ``NUMBA_DISABLE_JIT``).
"""

from __future__ import annotations

import os
import struct

import numba
from numba import types
from numba.extending import intrinsic

__all__ = ["jit", "CACHE", "float_bits", "bits_float"]

CACHE: bool = os.environ.get("ISOSTATIC_DISABLE_NUMBA_CACHE", "0") != "1"


def jit(func=None, **overrides):
    """Compile ``func`` with the package policy (``nogil=True``, ``cache=CACHE``).

    Used bare (``@jit``) or with keyword overrides reserved for documented
    exceptions (``@jit(cache=False)``).
    """
    options = {"nogil": True, "cache": CACHE}
    options.update(overrides)
    if func is None:
        return lambda f: numba.njit(**options)(f)
    return numba.njit(**options)(func)


if numba.config.DISABLE_JIT:
    def float_bits(x):
        """The IEEE 754 bits of the float64 ``x`` as an int64 (no conversion)."""
        return struct.unpack("<q", struct.pack("<d", float(x)))[0]

    def bits_float(i):
        """The float64 whose IEEE 754 bits are the int64 ``i``."""
        return struct.unpack("<d", struct.pack("<q", int(i)))[0]
else:
    @intrinsic
    def float_bits(typingctx, x):
        """The IEEE 754 bits of the float64 ``x`` as an int64: one bitcast,
        callable from compiled code only.

        Examples
        --------
        >>> from rigidity.jit import jit, float_bits, bits_float
        >>> neg = jit(lambda x: bits_float(float_bits(x) ^ (1 << 63)), cache=False)
        >>> neg(0.0), neg(-2.5)
        (-0.0, 2.5)
        """
        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], context.get_value_type(types.int64))
        return types.int64(types.float64), codegen

    @intrinsic
    def bits_float(typingctx, i):
        """The float64 whose IEEE 754 bits are the int64 ``i`` (the inverse of
        :func:`float_bits`): one bitcast, callable from compiled code only."""
        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], context.get_value_type(types.float64))
        return types.float64(types.int64), codegen
