"""rigidity.arrays.fresh: the uninitialised arrays of the compiled kernels'
outputs (huge-page mappings for large ones), and readonly."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from rigidity import arrays


@pytest.mark.parametrize("n", [0, 1, 1000, (1 << 17) - 1, 1 << 17, (3 << 18) + 5])
@pytest.mark.parametrize("dtype", [np.float64, np.int8, np.int64])
def test_fresh_is_a_writable_array_of_its_own(n, dtype):
    a = arrays.fresh(n, dtype)
    b = arrays.fresh(n, dtype)
    assert a.shape == (n,) and a.dtype == np.dtype(dtype)
    assert a.flags.c_contiguous and a.flags.writeable
    a[:] = 3
    b[:] = 5
    assert np.all(a == 3) and np.all(b == 5)   # no shared memory
    assert not np.shares_memory(a, b)
    v = a[1:]
    del a
    v[:] = 7                                   # a view keeps the memory alive
    assert np.all(v == 7)
    c = pickle.loads(pickle.dumps(v))
    assert np.array_equal(c, v) and c.dtype == np.dtype(dtype)
    ro = arrays.readonly(v)
    assert not ro.flags.writeable and (v.size == 0 or np.shares_memory(ro, v))


def test_fresh_large_arrays_use_their_own_mapping_where_huge_pages_exist():
    a = arrays.fresh(1 << 18)                  # 2 MiB of float64
    if arrays._HUGE:
        assert not isinstance(a.base, np.ndarray) and len(a.base) % (1 << 21) == 0
    else:
        assert a.base is None
    assert arrays.fresh(10).base is None       # small: numpy.empty
