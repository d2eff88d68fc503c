"""Execution backends of :func:`granular.study.run.run_scene` (private).

Each backend is a generator over the samples still to do, yielding
``(point, sample)`` once that sample is on disk (written atomically with
:func:`granular.study.run.write_sample`), in completion order:

* :func:`serial` - in this process;
* :func:`pool` - a :class:`concurrent.futures.ProcessPoolExecutor`
  (forkserver start method) whose workers compute and write their samples.
  Workers ignore SIGINT (Ctrl-C is handled once, by the parent, which then
  terminates them).  A worker killed from outside (OOM killer,
  ``kill -9``) breaks the pool: the samples
  already on disk are kept, a new pool is started for the rest, at most
  ``max_restarts`` times, then :class:`~granular.exceptions.SweepError`;
* :func:`dask` - futures on a :class:`dask.distributed.Client`, one per
  sample; the records come back to this process, which writes each one as it
  arrives (:func:`distributed.as_completed`).  Closing the generator (an
  exception, Ctrl-C) cancels the futures not yet finished.

Also the storage helpers of :func:`granular.study.run.run_scene`: atomic writes,
the versions recorded in ``run.json``, the resume check of a sample file and
the progress bar.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import platform
import signal
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from granular.exceptions import SweepError

__all__ = ["serial", "pool", "dask", "write_atomic", "versions", "valid_sample", "progress"]


def serial(task, scene, todo, out, is_done):
    for pp, s in todo:
        yield task(scene, pp, s, str(out))


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _context():
    """forkserver (workers fork from a single-threaded server that has
    imported the package once: fast, and safe in a threaded parent such as a
    dask client); spawn where forkserver does not exist."""
    try:
        ctx = multiprocessing.get_context("forkserver")
    except ValueError:  # pragma: no cover - Windows
        return multiprocessing.get_context("spawn")
    ctx.set_forkserver_preload(["granular.study.run"])
    return ctx


def _terminate(ex):
    # ProcessPoolExecutor has no public way to stop running tasks; its worker
    # processes are in the documented-as-private ``_processes`` mapping.
    for p in list((getattr(ex, "_processes", None) or {}).values()):
        if p.is_alive():
            p.terminate()


def pool(task, scene, todo, out, is_done, workers, max_restarts=3, on_restart=None):
    remaining = list(todo)
    restarts = 0
    while remaining:
        ex = ProcessPoolExecutor(max_workers=workers, mp_context=_context(),
                                 initializer=_ignore_sigint)
        futs = {ex.submit(task, scene, pp, s, str(out)): (pp, s) for pp, s in remaining}
        broken = False
        try:
            for f in as_completed(futs):
                try:
                    res = f.result()
                except BrokenProcessPool:
                    broken = True
                    break
                remaining.remove(futs[f])
                yield res
        except BaseException:
            _terminate(ex)
            ex.shutdown(wait=True, cancel_futures=True)
            raise
        if not broken:
            ex.shutdown(wait=True)
            continue
        _terminate(ex)
        ex.shutdown(wait=True, cancel_futures=True)
        # samples finished before the pool broke (their files are complete)
        for t in list(remaining):
            if is_done(t[0].index, t[1]):
                remaining.remove(t)
                yield t[0].index, t[1]
        restarts += 1
        if on_restart is not None:
            on_restart(restarts)
        if restarts > max_restarts:
            left = ", ".join(f"p{pp.index}/s{s}" for pp, s in remaining[:5])
            raise SweepError(f"a worker process died {restarts} times (killed, or out of "
                             f"memory?); {len(remaining)} sample(s) not done ({left}...); "
                             "finished samples are on disk: rerun with --resume")


def dask(compute, write, scene, todo, client):
    import uuid

    from distributed import as_completed as dask_completed
    token = uuid.uuid4().hex[:8]     # fresh keys: a cancelled earlier run never collides
    futs = {}
    for pp, s in todo:
        f = client.submit(compute, scene, pp, s, pure=False,
                          key=f"granular-p{pp.index}-s{s}-{token}")
        futs[f] = (pp, s)
    try:
        for f in dask_completed(list(futs)):
            pp, s = futs[f]
            write(pp.index, s, f.result())
            yield pp.index, s
    finally:
        pending = [f for f in futs if not f.done()]
        if pending:
            client.cancel(pending)


# ------------------------------------------------ storage and run metadata
def write_atomic(path, text):
    """Write ``text`` to ``path`` via a temporary file in the same directory
    and :func:`os.replace` (a file on disk is always complete)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def versions():
    """Versions of the package and its dependencies (for ``run.json``)."""
    import numba
    import scipy
    try:
        from importlib.metadata import version
        pkg = version("isostatic")
    except Exception:  # pragma: no cover - not installed
        pkg = "unknown"
    return {"isostatic": pkg, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__}


def valid_sample(scene, path, point, sample):
    """Whether ``path`` holds the complete record of this very sample."""
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return (isinstance(rec, dict) and rec.get("point") == point
            and rec.get("sample") == sample and rec.get("seed") == [scene.seed, point, sample])


def progress(total, quiet):
    """A tqdm bar on a terminal, or None (quiet, nothing to do, no tqdm)."""
    if quiet or total == 0:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    import sys
    return tqdm(total=total, unit="sample", desc="samples", file=sys.stderr,
                disable=None)     # disable=None: no bar when stderr is not a terminal
