"""Suite-wide configuration: hypothesis profiles and kernel warm-up.

Profiles (select with the ``HYPOTHESIS_PROFILE`` environment variable):

``ci`` (default)
    ``deadline=None`` (numba compiles on first call), ``derandomize=True`` so
    CI runs are reproducible, ``print_blob=True``.
``dev``
    Random examples, more of them, for local bug hunting.
``nojit``
    For runs under ``NUMBA_DISABLE_JIT=1``: few examples (pure Python is slow).
"""

import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# the oracles (tests/naive.py) are imported as ``naive`` from every test folder
sys.path.insert(0, str(Path(__file__).resolve().parent))

settings.register_profile(
    "ci", deadline=None, derandomize=True, print_blob=True, database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "dev", deadline=None, max_examples=500, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "nojit", deadline=None, max_examples=10, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session", autouse=True)
def _warm_kernels():
    """Compile (or load from cache) every kernel once before the tests."""
    import rigidity

    rigidity.decompose((4, np.array([[0, 1], [1, 2], [2, 0], [0, 3], [1, 3], [2, 3]])))
    rigidity.decompose((4, np.array([[0, 1], [1, 2], [2, 3]])), pinned=[0, 3])
    yield
