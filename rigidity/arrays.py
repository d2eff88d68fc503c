"""Small array helpers shared by the result classes of both packages."""

from __future__ import annotations

import mmap

import numpy as np

__all__ = ["readonly", "fresh"]

_PAGE = 1 << 21        # a transparent huge page (x86-64, arm64 with 4 KiB pages)
_FRESH_MIN = 1 << 20   # smaller arrays come from malloc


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
    2.5 us a 4 KiB fault against about 0.1 ms a 2 MiB one).  The mapping is
    released when the array and its views are.  Smaller arrays, and every
    array where huge pages are unavailable (not Linux, or THP ``never``),
    come from :func:`numpy.empty`.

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
    (resident only where written).  The array's ``base`` is a buffer of
    the mapping, not an ndarray.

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
    m = mmap.mmap(-1, -(-nbytes // _PAGE) * _PAGE,
                  flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    try:
        m.madvise(mmap.MADV_HUGEPAGE)
    except OSError:   # advice refused: ordinary pages, still a correct array
        pass
    return np.frombuffer(m, dtype, int(n))
