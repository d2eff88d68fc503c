"""Command line of :mod:`granular` (also ``python -m granular``).

* ``granular`` with no arguments: run the built-in default scene
  (:data:`DEFAULT_SCENE`, the same file as ``examples/scenes/default.toml``)
  into ``./granular-output``, resuming it if it is already there: prints the
  plan, the results table and where the figures are.
* ``granular plan [SCENE]``: print the computation steps of a scene.
* ``granular run [SCENE] [--out DIR] [--workers N | --scheduler ADDRESS]
  [--resume] [--no-figures] [--quiet]``; SCENE defaults to the default scene
  and DIR to ``./granular-output``.
* ``granular scenes``: list the built-in scenes.
* ``granular accuracy [--quick] [--out DIR] [--parts ...]``: accuracy vs time
  tables and the Pareto plot (:mod:`granular.accuracy.runner`).

Errors in the scene (:class:`~granular.exceptions.SceneError`) are printed
with the key and line, and the exit status is 2; nothing is computed.
Ctrl-C stops a run keeping every finished sample (exit status 130; continue
with ``--resume``).
"""

from __future__ import annotations

import argparse
import sys
from importlib.resources import files
from pathlib import Path

__all__ = ["main", "DEFAULT_SCENE", "DEFAULT_OUT"]

#: The default scene, packaged with :mod:`granular` (found in an editable or a
#: regular install alike).
DEFAULT_SCENE = files("granular.study") / "data" / "default.toml"
#: Output directory of ``granular`` / ``granular run`` without ``--out``.
DEFAULT_OUT = "granular-output"


def _parser():
    parser = argparse.ArgumentParser(
        prog="granular",
        description="Scenes of the triangular-pile model: plan and run. Without arguments: "
                    f"run the default scene into ./{DEFAULT_OUT}.")
    sub = parser.add_subparsers(dest="command")
    p = sub.add_parser("plan", help="print the computation steps of a scene")
    p.add_argument("scene", nargs="?", default=None,
                   help="scene file (TOML), e.g. examples/scenes/fig2a_Dy_vs_H.toml "
                        "(default: the default scene)")
    r = sub.add_parser("run", help="run a scene's sweep, writing each sample as it finishes")
    r.add_argument("scene", nargs="?", default=None,
                   help="scene file (TOML) (default: the default scene)")
    r.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    r.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    r.add_argument("--scheduler", default=None,
                   help="address of a dask.distributed scheduler (tcp://host:port): run the "
                        "samples there (needs the dask extra)")
    r.add_argument("--resume", action="store_true",
                   help="continue a run in --out, skipping the samples already written")
    r.add_argument("--no-figures", action="store_true", help="do not draw figures")
    r.add_argument("--quiet", action="store_true", help="no plan, progress bar or table")
    r.add_argument("--memory-limit", default=None,
                   help="memory one sample may use, e.g. 64GiB or none (default: the "
                        "ISOSTATIC_MEMORY_LIMIT environment variable, else 90%% of RAM)")
    sub.add_parser("scenes", help="list the built-in scenes (examples/scenes)")
    from granular.accuracy.runner import add_arguments
    add_arguments(sub.add_parser("accuracy", help="accuracy vs time tables and Pareto plot"))
    return parser


def _scene_path(arg):
    return DEFAULT_SCENE if arg is None else arg


def _run(args, scene):
    if args.workers < 1:
        print("granular: --workers must be >= 1", file=sys.stderr)
        return 2
    from .planner import plan
    from .run import run_scene
    if not args.quiet:
        print(plan(scene).describe(), flush=True)
    client = None
    if args.scheduler is not None:
        if args.workers != 1:
            print("granular: give --workers or --scheduler, not both", file=sys.stderr)
            return 2
        try:
            from distributed import Client
        except ImportError:
            print("granular: --scheduler needs dask.distributed "
                  "(pip install 'isostatic[dask]')", file=sys.stderr)
            return 2
        try:
            client = Client(args.scheduler, timeout="10s")
        except OSError as exc:
            print(f"granular: cannot reach the dask scheduler {args.scheduler}: {exc}",
                  file=sys.stderr)
            return 2
    try:
        run_scene(scene, args.out, workers=args.workers, resume=args.resume, quiet=args.quiet,
                  client=client, figures=not args.no_figures, memory_limit=args.memory_limit)
    except KeyboardInterrupt:
        print(f"\ngranular: interrupted; the finished samples are kept in {args.out}: "
              "continue with --resume", file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    return 0


def main(argv=None) -> int:
    """Run the command line; returns the exit status.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = p.write_text('[model]\\nH = 4\\n[observables]\\ncompute = ["D_y"]\\n')
    >>> main(["plan", str(p)])                      # doctest: +ELLIPSIS
    scene ...s.toml
    observables: D_y
    ...
    0
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    default_run = not argv
    args = _parser().parse_args(["run", "--resume"] if default_run else argv)
    if args.command == "accuracy":
        from granular.accuracy.runner import main as accuracy_main
        return accuracy_main(args)
    from granular.exceptions import SceneError, SweepError
    from rigidity.exceptions import InvalidInputError

    from .planner import plan
    from .scenes import load_scene
    if args.command is None:
        _parser().print_help()
        return 2
    if args.command == "scenes":
        here = Path(__file__).resolve().parents[2] / "examples" / "scenes"
        print(f"default: {DEFAULT_SCENE}")
        for f in sorted(here.glob("*.toml")) if here.is_dir() else ():
            print(f"{f}: {load_scene(f).title}")
        return 0
    try:
        scene = load_scene(_scene_path(args.scene))
        if args.command == "plan":
            print(plan(scene).describe())
            return 0
        return _run(args, scene)
    except (SceneError, SweepError, InvalidInputError) as exc:
        print(f"granular: {exc}", file=sys.stderr)
        return 2
