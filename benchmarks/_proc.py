"""Process memory readings shared by the benchmarks (Linux ``/proc``).

Imported by the benchmark scripts as ``from _proc import ...``: a script run
as ``python benchmarks/NAME.py`` has this folder first on ``sys.path``.
"""

from __future__ import annotations

import resource


def maxrss_mb():
    """The peak RSS of this process so far (``ru_maxrss``, MB).  Not reset by
    :func:`reset_peak`; a forked child inherits its parent's."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux


def status_mb(key):
    """A ``/proc/self/status`` field (``"VmRSS:"``, ``"VmHWM:"``) in MB, or None
    where it cannot be read."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def reset_peak():
    """Reset ``VmHWM`` to the current RSS (Linux >= 4.0); False if unsupported."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False
