"""Accuracy costs time: error against wall time for the pile and its solvers.

A thin wrapper around :func:`granular.accuracy.runner.main` (the same as
``granular accuracy``); by default it writes ``accuracy_vs_time.json`` and
``accuracy_vs_time.png`` to ``examples/figures``.  Run from the repository
root::

    pip install -e ".[plot]" && python examples/accuracy_vs_time.py      # ~5-10 min
    python examples/accuracy_vs_time.py --quick --out /tmp/acc           # seconds

Options: ``--quick``, ``--out DIR``, ``--parts 1 2 3 4``, ``--max-H N``,
``--no-plot`` (see :mod:`granular.accuracy.runner`).

BLAS runs on one thread (``OPENBLAS_NUM_THREADS=1`` etc. unless already
set, before numpy is imported): on a shared machine a threaded BLAS made
each CG iteration at H = 128 about 40 times slower (vector dot products of
length 3 10^4 spread over busy cores).
"""

import os
import sys
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from granular.accuracy.runner import main  # noqa: E402  (after the thread settings)

if __name__ == "__main__":
    argv = sys.argv[1:]
    if "--out" not in argv:
        argv += ["--out", str(Path(__file__).resolve().parent / "figures")]
    sys.exit(main(argv))
