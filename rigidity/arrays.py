"""Small array helpers shared by the result classes of both packages."""

from __future__ import annotations

import numpy as np

__all__ = ["readonly"]


def readonly(a) -> np.ndarray:
    """``a`` as a C-contiguous array with its write flag cleared (copied only
    when it is not C-contiguous already)."""
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a
