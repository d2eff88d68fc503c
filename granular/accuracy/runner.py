"""Accuracy costs time: error against wall time for the pile and its solvers
(``granular accuracy``, ``examples/accuracy_vs_time.py``).

Four parts, each a list of :class:`AccuracyRow` (error, median time):

1. :func:`precision_modes` -- ``pile.response(bond, precision=...)`` in
   ``"float"`` (scaled), ``"unscaled"`` and ``"exact"`` (the reference):
   error in ``ln D_y`` and in the response identity, H up to 2000 (5000 to
   show the overflow of ``"unscaled"``).
2. :func:`samples_per_point` -- measured standard error of ``<ln D_y>``
   against the time of ``n`` samples.
3. :func:`overconstrained_solvers` -- responses of O_v = 0.05 piles: whole
   network direct solve (reference), restricted to the overconstrained
   region, and Jacobi-preconditioned CG / MINRES at several tolerances.
4. :func:`rank_methods` -- rank of the rigidity matrix: pebble game (the
   generic rank) against SVD rules and sparse QR, on jittered and on
   perfect lattices.
5. :func:`contact_solvers` (``contacts``) -- push-only contacts on layered
   packings of 300 to 10^4 disks (10^5 with ``large_contacts=True``):
   Clarabel's raw answer at several tolerances, the default ``"ipm"``
   (interior point + exact polish), the ``"block"`` and ``"active-set"``
   methods: force error against the exact KKT answer, contacts in the wrong
   state, time.

:func:`run_accuracy` runs them (``quick=True``: tiny sizes, a few seconds)
and returns an :class:`AccuracyReport`; :func:`main` is the command line.
Times are wall times of one process, measured in one run (the machine may
be shared: compare ratios within a table, not across machines).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .contacts import contact_solvers
from .elastic_solvers import overconstrained_solvers
from .precision import precision_modes
from .rank_methods import numerical_ranks, rank_methods, sparse_qr_rank
from .report import format_tables, plot_pareto
from .rows import AccuracyRow
from .sampling import samples_per_point

__all__ = ["AccuracyRow", "AccuracyReport", "precision_modes", "samples_per_point",
           "overconstrained_solvers", "rank_methods", "numerical_ranks", "sparse_qr_rank",
           "contact_solvers", "run_accuracy", "format_tables", "plot_pareto",
           "add_arguments", "main", "DEFAULTS", "QUICK", "PART_NAMES", "LARGE_CONTACTS"]

DEFAULTS = {
    1: dict(heights=[16, 64, 256, 512, 1000, 2000, 5000], exact_max_H=1000, full_max_H=2000,
            repeats=3, seed=1),
    2: [dict(heights=[256], n_samples=[1, 4, 16, 64, 256], pool=1024, seed=2),
        dict(heights=[1000], n_samples=[1, 4, 16, 64], pool=256, seed=2)],
    3: dict(heights=[32, 64, 128], overconstraint=0.05, tolerances=[1e-4, 1e-8, 1e-12],
            n_bonds=3, repeats=3, seed=1),
    4: dict(sizes=[8, 16, 32, 64], p_values=[0.66, 1.0], samples=2, jitter=0.02,
            dense_max_sites=1024, rel_tols=[1e-12, 1e-8, 1e-4], repeats=3, seed=3),
    5: dict(sizes=[300, 1000, 10000], I_values=[1e-3, 1.0, 1e3],
            tolerances=[1e-4, 1e-6, 1e-8, 1e-10], block_max_bonds=12_000,
            active_set_max_bonds=2_000, repeats=3, seed=0),
}
"""Parameters of the default run (budget ~12 min on one shared core)."""

LARGE_CONTACTS = 100_000
"""Free disks of the extra part-5 size that ``large_contacts=True``
(``--large-contacts``) adds (minutes per ``I``; not in the default run)."""

PART_NAMES = {"precision": 1, "sampling": 2, "elastic": 3, "rank": 4, "contacts": 5}
"""Names accepted for the parts on the command line (``--parts contacts``)."""

QUICK = {
    1: dict(heights=[8, 16, 32], exact_max_H=16, full_max_H=32, repeats=1, seed=1),
    2: [dict(heights=[16], n_samples=[1, 4, 16], pool=64, seed=2)],
    3: dict(heights=[8, 12], overconstraint=0.05, tolerances=[1e-4, 1e-12], n_bonds=2,
            repeats=1, seed=1),
    4: dict(sizes=[6, 8], p_values=[0.66, 1.0], samples=1, jitter=0.02,
            dense_max_sites=1024, rel_tols=[1e-12, 1e-4], repeats=1, seed=3),
    5: dict(sizes=[30, 100], I_values=[1e-2, 1e2], tolerances=[1e-4, 1e-8],
            block_max_bonds=12_000, active_set_max_bonds=2_000, repeats=1, seed=0),
}
"""Parameters of ``--quick`` (a few seconds; used by the tests)."""

_RUNNERS = {1: precision_modes, 2: samples_per_point, 3: overconstrained_solvers,
            4: rank_methods, 5: contact_solvers}


@dataclass(frozen=True, repr=False, eq=False)
class AccuracyReport:
    """Rows of the parts that were run, with their parameters.

    Attributes
    ----------
    rows : tuple of AccuracyRow
    config : dict
        Part number -> the parameters it ran with.
    environment : dict
        Python / numpy / scipy / numba versions, CPU count, load average.
    """

    rows: tuple
    config: dict
    environment: dict

    def part(self, k):
        """Rows of part ``k``."""
        return [r for r in self.rows if r.part == k]

    def to_json(self):
        """A JSON string of everything (rows, config, environment)."""
        return json.dumps({"config": {str(k): v for k, v in self.config.items()},
                           "environment": self.environment,
                           "rows": [r.as_dict() for r in self.rows]}, indent=1)

    def __repr__(self):
        parts = sorted({r.part for r in self.rows})
        return f"AccuracyReport(parts={parts}, n_rows={len(self.rows)})"


def _environment():
    import numba
    import scipy
    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover - not on every platform
        load = None
    return dict(python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, numba=numba.__version__, cpus=os.cpu_count(),
                load_average=load, sparseqr=_sparseqr_version(),
                blas_threads={v: os.environ.get(v) for v in _THREAD_VARS})


_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _sparseqr_version():
    try:
        import sparseqr
    except ImportError:
        return None
    return getattr(sparseqr, "__version__", "unknown")


def _capped(cfg, max_H):
    """Drop the heights above ``max_H`` (parts 1-3)."""
    if max_H is None or "heights" not in cfg:
        return cfg
    return dict(cfg, heights=[h for h in cfg["heights"] if h <= max_H])


def _warm_up():
    """Compile / load every kernel once, so no part times numba compilation."""
    from granular.model.pile import TriangularPile
    from granular.observables.identity import response_identity
    p = TriangularPile(6, seed=0)
    p.response(0)
    p.response(0, streaming=True, precision="unscaled")
    response_identity(p, 0, "float")
    q = TriangularPile(6, overconstraint=0.3, seed=0)
    q.response(0)
    q.response(0, method="full")


def run_accuracy(parts=(1, 2, 3, 4, 5), *, quick=False, max_H=None, progress=None,
                 large_contacts=False):
    """Run the chosen parts and return an :class:`AccuracyReport`.

    Parameters
    ----------
    parts : sequence of {1, 2, 3, 4, 5}
    quick : bool, default False
        Tiny sizes (:data:`QUICK`, a few seconds) instead of :data:`DEFAULTS`
        (about 5-10 minutes).
    max_H : int, optional
        Leave out the heights above it (parts 1-3; part 4 has lattice sizes).
    progress : callable, optional
        Called with each part's table text once the part is done.
    large_contacts : bool, default False
        Part 5 also at :data:`LARGE_CONTACTS` free disks (minutes).

    Returns
    -------
    AccuracyReport

    Examples
    --------
    >>> rep = run_accuracy([1], quick=True, max_H=16)
    >>> rep
    AccuracyReport(parts=[1], n_rows=16)
    >>> [(r.method, r.error) for r in rep.part(1) if r.table == "lnDy" and r.size == 8][:2]
    [('exact', 0.0), ('float streaming', 0.0)]
    """
    from rigidity.exceptions import InvalidInputError, InvalidNetworkTypeError
    try:
        parts = sorted(set(int(k) for k in parts))
    except (TypeError, ValueError):
        raise InvalidNetworkTypeError(f"parts must be integers in 1..5; got {parts!r}") from None
    if not parts or any(k not in _RUNNERS for k in parts):
        raise InvalidInputError(f"parts must be a non-empty subset of 1..5; got {parts!r}")
    if max_H is not None and (isinstance(max_H, bool) or not isinstance(max_H, int)
                              or max_H < 1):
        raise InvalidInputError(f"max_H must be a positive integer; got {max_H!r}")
    table = QUICK if quick else DEFAULTS
    _warm_up()
    if 5 in parts:       # the contact solvers' pebble games and LPs, compiled once
        contact_solvers([12], [1.0], [1e-6], active_set_max_bonds=0)
    rows, config = [], {}
    for k in parts:
        cfgs = table[k] if isinstance(table[k], list) else [table[k]]
        cfgs = [_capped(c, max_H) for c in cfgs]
        cfgs = [c for c in cfgs if c.get("heights", [1])]
        if k == 5 and large_contacts:
            cfgs = [dict(c, sizes=list(c["sizes"]) + [LARGE_CONTACTS]) for c in cfgs]
        config[k] = cfgs
        new = []
        for c in cfgs:
            new.extend(_RUNNERS[k](**c))
        rows.extend(new)
        if progress is not None:
            progress(format_tables(new, parts=[k]))
    return AccuracyReport(tuple(rows), config, _environment())


def add_arguments(parser):
    """Add the options of ``granular accuracy`` to an argparse parser."""
    parser.add_argument("--quick", action="store_true",
                        help="tiny sizes (seconds), for tests and a first look")
    parser.add_argument("--out", default=None,
                        help="directory for accuracy_vs_time.json and .png (default: none)")
    parser.add_argument("--parts", type=_part, nargs="+", default=[1, 2, 3, 4, 5],
                        metavar="PART",
                        help="which parts to run: 1..5 or precision, sampling, elastic, rank, "
                             "contacts (default all)")
    parser.add_argument("--large-contacts", action="store_true", dest="large_contacts",
                        help=f"part 5 also at {LARGE_CONTACTS} disks (minutes per I)")
    parser.add_argument("--max-H", type=int, default=None, dest="max_H",
                        help="leave out pile heights above N (parts 1-3)")
    parser.add_argument("--no-plot", action="store_true", dest="no_plot",
                        help="do not draw the figure (also skipped without matplotlib)")
    return parser


def _part(text):
    """A part number (1..5) or its name (:data:`PART_NAMES`)."""
    if text in PART_NAMES:
        return PART_NAMES[text]
    try:
        k = int(text)
    except ValueError:
        k = None
    if k not in _RUNNERS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: a part is 1..5 or one of {', '.join(PART_NAMES)}")
    return k


def main(args=None) -> int:
    """``granular accuracy``: print the tables, write the JSON and the figure.

    ``args``: an :class:`argparse.Namespace` from :func:`add_arguments`, or a
    list of command-line strings (None: ``sys.argv[1:]``).  Returns the exit
    status.

    Examples
    --------
    >>> main(["--quick", "--parts", "2"])          # doctest: +ELLIPSIS
    ## Part 2: samples per point ...
    0
    """
    if not isinstance(args, argparse.Namespace):
        parser = add_arguments(argparse.ArgumentParser(
            prog="granular accuracy", description="Accuracy vs time of the pile and solvers."))
        args = parser.parse_args(args)
    if args.max_H is not None and args.max_H < 1:
        print("granular accuracy: --max-H must be >= 1", file=sys.stderr)
        return 2
    if not any(os.environ.get(v) for v in _THREAD_VARS):
        print("note: BLAS may use several threads (set OPENBLAS_NUM_THREADS=1 before "
              "starting: on a shared machine threaded BLAS slows the iterative solvers "
              "of part 3 by up to ~40x)", file=sys.stderr, flush=True)
    rep = run_accuracy(args.parts, quick=args.quick, max_H=args.max_H,
                       progress=lambda text: print(text, flush=True),
                       large_contacts=getattr(args, "large_contacts", False))
    if args.out is not None:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "accuracy_vs_time.json").write_text(rep.to_json())
        msg = f"wrote {out / 'accuracy_vs_time.json'}"
        if not args.no_plot:
            try:
                plot_pareto(rep, out / "accuracy_vs_time.png")
                msg += f" and {out / 'accuracy_vs_time.png'}"
            except ImportError:
                msg += " (no figure: matplotlib is not installed)"
        print(msg)
    env = rep.environment
    print(f"(wall times of one process, one run; {env['cpus']} CPUs, load average "
          f"{', '.join(f'{x:.2f}' for x in env['load_average'] or ())}; machine may be shared)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
