"""Command line of :mod:`granular`: ``granular plan SCENE`` and
``granular run SCENE --out DIR [--workers N] [--resume]`` (also
``python -m granular``).

Errors in the scene (:class:`~granular.exceptions.SceneError`) are printed
with the key and line, and the exit status is 2; nothing is computed.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["main"]


def _parser():
    parser = argparse.ArgumentParser(
        prog="granular", description="Scenes of the triangular-pile model: plan and run.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="print the computation steps of a scene")
    p.add_argument("scene", help="scene file (TOML), e.g. examples/scenes/fig2a_Dy_vs_H.toml")
    r = sub.add_parser("run", help="run a scene's sweep, writing each sample as it finishes")
    r.add_argument("scene", help="scene file (TOML)")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    r.add_argument("--resume", action="store_true",
                   help="continue a run in --out, skipping the samples already written")
    r.add_argument("--scheduler", default=None,
                   help="dask scheduler address (not supported yet: rejected)")
    r.add_argument("--quiet", action="store_true", help="no summary table")
    from .accuracy import add_arguments
    add_arguments(sub.add_parser("accuracy", help="accuracy vs time tables and Pareto plot"))
    return parser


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
    args = _parser().parse_args(argv)
    if args.command == "accuracy":
        from .accuracy import main as accuracy_main
        return accuracy_main(args)
    from .exceptions import SceneError
    from .planner import plan
    from .scenes import load_scene
    try:
        scene = load_scene(args.scene)
        if args.command == "plan":
            print(plan(scene).describe())
            return 0
        if args.scheduler is not None:
            print("granular: --scheduler (dask) is not supported yet; run locally with "
                  "--workers N", file=sys.stderr)
            return 2
        if args.workers < 1:
            print("granular: --workers must be >= 1", file=sys.stderr)
            return 2
        from .run import run_scene
        run_scene(scene, args.out, workers=args.workers, resume=args.resume, quiet=args.quiet)
        return 0
    except SceneError as exc:
        print(f"granular: {exc}", file=sys.stderr)
        return 2
