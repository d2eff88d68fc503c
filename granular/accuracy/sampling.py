"""Part 2 of the accuracy report: the measured standard error of ``<ln D_y>``
against the time of ``n`` samples."""

from __future__ import annotations

import math
import time

import numpy as np

from granular.model.pile import TriangularPile
from granular.model.response import growth_counts

from .._validation import check_int_list
from .rows import AccuracyRow

__all__ = ["samples_per_point"]


def _one_sample(H, ss):
    """Build one pile from ``ss`` and stretch a uniform bottom bond
    (streaming float); returns ``(ln D_y, grows, seconds)``."""
    t0 = time.perf_counter()
    pile_ss, bond_ss = ss.spawn(2)
    pile = TriangularPile(H, seed=np.random.default_rng(pile_ss))
    bottom = pile.bottom_bonds()
    b = int(bottom[np.random.default_rng(bond_ss).integers(bottom.size)])
    r = pile.response(b, streaming=True)
    return r.log_Dy, r.grows, time.perf_counter() - t0


def samples_per_point(heights, n_samples, *, pool=None, seed=2):
    """Part 2: standard error of ``<ln D_y>`` against time, for ``n`` samples.

    A sample is one pile (``W = H``, O_v = 0, its own seed
    ``SeedSequence([seed, H, j])``) and one bottom bond drawn uniformly,
    streaming float response; its time includes the build.  For each ``H``
    a pool of ``pool`` samples (default ``4 max(n_samples)``) is drawn once
    and cut into ``pool // n`` disjoint blocks of ``n``: error = the
    standard deviation of the block means (the measured standard error;
    None with fewer than 2 blocks), ``extra["se_formula"] = s / sqrt(n)``
    with ``s`` the pool's standard deviation; time = median over blocks of
    the summed sample times.  Samples with ``D_y = 0`` exactly (``ln D_y =
    -inf``, a response that vanishes in every layer) are left out of the
    means, as in :func:`granular.observables.response_statistics`, and
    counted in ``extra["n_zero"]`` (a block of zeros only has no mean:
    ``extra["n_blocks_all_zero"]``); nothing is dropped silently.

    Cost: ``pool`` samples per ``H``, ~0.005 s each at H = 256, ~0.07 s at
    H = 1000.

    Returns
    -------
    list of AccuracyRow

    Examples
    --------
    >>> rows = samples_per_point([8], [1, 4], pool=8)
    >>> [(int(r.param), r.extra["n_blocks"]) for r in rows]
    [(1, 8), (4, 2)]
    """
    heights = check_int_list(heights, "heights")
    n_samples = check_int_list(n_samples, "n_samples")
    pool = 4 * max(n_samples) if pool is None else check_int_list([pool], "pool")[0]
    rows = []
    for H in heights:
        out = [_one_sample(H, np.random.SeedSequence([seed, H, j])) for j in range(pool)]
        logs = np.array([o[0] for o in out])
        _, undecided, fraction = growth_counts([o[1] for o in out])
        secs = np.array([o[2] for o in out])
        fin = np.isfinite(logs)
        s = float(np.std(logs[fin], ddof=1)) if fin.sum() > 1 else math.nan
        for n in n_samples:
            nb = pool // n
            if nb == 0:
                rows.append(AccuracyRow(2, f"H={H}", "samples", H, n, None, None, 0,
                                        dict(pool=pool), f"not run: n > pool = {pool}"))
                continue
            blk = logs[: nb * n].reshape(nb, n)
            means = np.array([np.mean(x[np.isfinite(x)]) if np.isfinite(x).any() else math.nan
                              for x in blk])
            t_blk = secs[: nb * n].reshape(nb, n).sum(axis=1)
            ok = np.isfinite(means)
            se = float(np.std(means[ok], ddof=1)) if ok.sum() >= 2 else None
            rows.append(AccuracyRow(
                2, f"H={H}", "samples", H, n, se, float(np.median(t_blk)), nb,
                dict(pool=pool, n_blocks=nb, n_blocks_all_zero=int((~ok).sum()),
                     se_formula=s / math.sqrt(n),
                     mean_log_Dy=float(np.mean(logs[fin])), std_log_Dy=s,
                     fraction_growing=fraction,
                     n_undecided_growth=int(undecided.sum()), n_zero=int(np.isneginf(logs).sum()),
                     n_nonfinite=int((np.isnan(logs) | np.isposinf(logs)).sum()),
                     time_per_sample=float(np.median(secs))),
                "" if nb >= 2 else "one block: no measured standard error"))
    return rows
