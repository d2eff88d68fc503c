"""Small array helpers shared by the result classes of both packages."""

from __future__ import annotations

import mmap
import sys
import threading

import numpy as np

__all__ = ["readonly", "fresh", "release_pool"]

_PAGE = 1 << 21        # a transparent huge page (x86-64, arm64 with 4 KiB pages)
_FRESH_MIN = 1 << 20   # smaller arrays come from malloc
_POOL_BYTES = 64 << 20  # mappings kept for reuse (in use or not), at most
_pool: list = []
_pool_lock = threading.Lock()


def readonly(a) -> np.ndarray:
    """``a`` as a C-contiguous array with its write flag cleared (copied only
    when it is not C-contiguous already)."""
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _huge_pages_advisable() -> bool:
    """True where ``madvise(MADV_HUGEPAGE)`` can give an anonymous mapping
    transparent huge pages: Linux, with THP ``always`` or ``madvise``."""
    if not (hasattr(mmap, "MADV_HUGEPAGE") and hasattr(mmap, "MAP_ANONYMOUS")):
        return False
    try:
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as f:
            return "[never]" not in f.read()
    except OSError:
        return False


_HUGE = _huge_pages_advisable()


def fresh(n, dtype=np.float64) -> np.ndarray:
    """An uninitialised, writable 1D array of ``n`` items of ``dtype`` whose
    first write is cheap.

    Arrays of at least 1 MiB get their own anonymous private mapping, its
    length a multiple of 2 MiB, advised for transparent huge pages: the
    first write to it then costs one page fault (and one zeroing by the
    kernel) per 2 MiB instead of one per 4 KiB page of ordinary ``malloc``
    memory, whose faults dominate a large array that is written once (about
    2.5 us a 4 KiB fault against about 0.1 ms a 2 MiB one).  Mappings are
    pooled, up to 64 MiB in all: a mapping of the right length that no array
    or view uses any more (its reference count, against that of an object
    only a list refers to, measured the same way) is handed out again,
    already faulted in, so a loop that builds and drops arrays of the same
    sizes pays no faults and no zeroing; pooled memory stays resident until
    reused or :func:`release_pool`.  Larger mappings are released when their
    arrays are.  Smaller arrays, and every array where huge pages are
    unavailable (not Linux, or THP ``never``), come from
    :func:`numpy.empty`.

    Parameters
    ----------
    n : int
        Number of items (>= 0).
    dtype : numpy dtype, optional
        Item type (default float64).

    Returns
    -------
    numpy.ndarray
        Shape ``(n,)``, C-contiguous, writable, contents undefined.

    Notes
    -----
    Memory: at most 2 MiB of address space beyond ``n`` items per array
    (resident only where written), plus at most 64 MiB of pooled mappings
    that no array uses.  The array's ``base`` is a buffer of the mapping,
    not an ndarray.  Thread-safe (one lock around the pool).

    Examples
    --------
    >>> a = fresh(3 << 18)           # 6 MiB of float64
    >>> a[:] = 1.0
    >>> a.shape, a.dtype, float(a.sum())
    ((786432,), dtype('float64'), 786432.0)
    >>> fresh(4, np.int8).shape
    (4,)
    """
    dtype = np.dtype(dtype)
    nbytes = int(n) * dtype.itemsize
    if not _HUGE or nbytes < _FRESH_MIN:
        return np.empty(int(n), dtype)
    size = -(-nbytes // _PAGE) * _PAGE
    with _pool_lock:
        m = _reusable(size)
        if m is None:
            m = mmap.mmap(-1, size, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
            try:
                m.madvise(mmap.MADV_HUGEPAGE)
            except OSError:   # advice refused: ordinary pages, still a correct array
                pass
            _keep(m)
        return np.frombuffer(m, dtype, int(n))


def _counts(items):
    """The reference counts of ``items``' elements, as seen from here (the
    interpreter's own temporary references included)."""
    return [sys.getrefcount(x) for x in items]


_UNUSED = _counts([object()])[0]   # the count of an object only a list refers to


def _reusable(size):
    """A pooled mapping of ``size`` bytes that no array uses any more (only
    the pool refers to it: every array or view of it holds a reference
    more), or None."""
    for m, c in zip(_pool, _counts(_pool)):
        if c == _UNUSED and len(m) == size:
            return m
    return None


def _keep(m):
    """Pool the new mapping ``m`` if the pool, after dropping unused mappings
    (oldest first) while it is over :data:`_POOL_BYTES`, has room for it."""
    used = [c > _UNUSED for c in _counts(_pool)]
    total = sum(len(x) for x in _pool)
    j = 0
    while total + len(m) > _POOL_BYTES and j < len(_pool):
        if not used[j]:
            total -= len(_pool.pop(j))   # unmapped with its last reference
            used.pop(j)
        else:
            j += 1
    if total + len(m) <= _POOL_BYTES:
        _pool.append(m)


def release_pool():
    """Unmap the pooled mappings of :func:`fresh` that no array uses (the
    others leave the pool and are unmapped with their last array).

    Examples
    --------
    >>> release_pool()
    """
    with _pool_lock:
        _pool.clear()
