"""Accuracy costs time: error against wall time for the pile and its solvers
(``granular accuracy``).

One module per measurement: :mod:`~granular.accuracy.precision` (the
precision modes of isostatic responses), :mod:`~granular.accuracy.sampling`
(standard error against the number of samples),
:mod:`~granular.accuracy.elastic_solvers` (solvers of overconstrained
responses), :mod:`~granular.accuracy.rank_methods` (pebble game against
numerical ranks), :mod:`~granular.accuracy.contacts` (the contact solver:
interior point, polish, active-set methods); :mod:`~granular.accuracy.rows`
(the :class:`AccuracyRow` result), :mod:`~granular.accuracy.report` (tables and the Pareto plot) and
:mod:`~granular.accuracy.runner` (:func:`run_accuracy`, the command line).
"""

from .runner import (
    DEFAULTS,
    LARGE_CONTACTS,
    PART_NAMES,
    QUICK,
    AccuracyReport,
    AccuracyRow,
    add_arguments,
    contact_solvers,
    format_tables,
    main,
    numerical_ranks,
    overconstrained_solvers,
    plot_pareto,
    precision_modes,
    rank_methods,
    run_accuracy,
    samples_per_point,
    sparse_qr_rank,
)

__all__ = ["AccuracyRow", "AccuracyReport", "precision_modes", "samples_per_point",
           "overconstrained_solvers", "rank_methods", "numerical_ranks", "sparse_qr_rank",
           "contact_solvers", "run_accuracy", "format_tables", "plot_pareto",
           "add_arguments", "main", "DEFAULTS", "QUICK", "PART_NAMES", "LARGE_CONTACTS"]
