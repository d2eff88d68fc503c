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


@pytest.mark.skipif(not arrays._HUGE, reason="no transparent huge pages here")
def test_fresh_reuses_only_mappings_no_array_uses():
    arrays.release_pool()
    n = 3 << 17                                # 3 MiB of float64: one 4 MiB mapping
    a = arrays.fresh(n)
    addr = a.ctypes.data
    a[:] = 1.0
    del a
    b = arrays.fresh(8 * n - 7, np.int8)       # same length once rounded: reused
    assert b.ctypes.data == addr
    v = b[5:].view(np.int8)                    # a view keeps the mapping in use
    del b
    live = [v]
    for _ in range(3):
        live.append(arrays.fresh(n))
        assert not any(np.shares_memory(live[-1], x) for x in live[:-1])
    for x in live[1:]:
        x[:] = 2
    v[:] = 3
    assert all(np.all(x == 2) for x in live[1:]) and np.all(v == 3)
    held = [arrays.fresh(1 << 21) for _ in range(40)]   # 16 MiB each, 640 MiB in use
    assert sum(len(m) for m in arrays._pool) <= arrays._POOL_BYTES
    assert len({x.ctypes.data for x in held}) == len(held)
    del held, live, v, x
    arrays.release_pool()
    assert arrays._pool == []


@pytest.mark.skipif(not arrays._HUGE, reason="no transparent huge pages here")
def test_fresh_from_threads_never_aliases():
    import threading
    arrays.release_pool()
    out, errors = [], []

    def work(k):
        try:
            for _ in range(20):
                a = arrays.fresh(1 << 18)
                a[:] = k
                out.append(a)
                if len(out) > 8:
                    out.pop(0)
                assert np.all(a == k)
        except AssertionError as e:   # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
