"""Declarative studies: scenes (TOML) -> plan -> run -> results and figures.

* :mod:`~granular.study.scenes` -- :func:`parse_scene`, :func:`load_scene`,
  the :class:`Scene` schema;
* :mod:`~granular.study.planner` -- :func:`plan`: per sweep point only the
  steps its observables need;
* :mod:`~granular.study.run` -- :func:`run_scene` (local workers or a dask
  cluster, ``resume``), :mod:`~granular.study.samples` (seeds and piles of
  each sample), :mod:`~granular.study.results` (tables, ``results.csv``),
  :mod:`~granular.study.figures`;
* :mod:`~granular.study.cli` -- the ``granular`` command.
"""

from .planner import Plan, PointPlan, plan
from .run import RunResult, run_scene
from .scenes import Scene, load_scene, parse_scene

__all__ = ["Scene", "parse_scene", "load_scene", "Plan", "PointPlan", "plan", "run_scene",
           "RunResult"]
