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
"""

from __future__ import annotations

import os

import numba

__all__ = ["jit", "CACHE"]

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
