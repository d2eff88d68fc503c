"""The contact solve of one stiff pile, as ``stiff_pile_responses`` calls it,
with the normal-equation interior point on and off, side by side.

For each ``I``: ``solve_unilateral(net, 1, eps, F, lambda)`` with ``lambda =
I H / dR`` on the sample ``seed = [17, H, 0]`` of
:func:`granular.observables.stiff_limit.stiff_pile_problem` (the call of
:func:`granular.observables.stiff_response.stiff_pile_responses`), cold,
alternately with ``_contact_ipm.QP_NORMAL_IPM`` on (the default:
``"ipm+normal+..."``) and off (Clarabel's point: ``"ipm+..."``), ``--repeats``
times each.  One Markdown row per ``I``: the path that ran (interior-point and
block iterations), the median CPU time (``time.process_time``) of each, their
ratio, whether the active sets are identical and the largest force
difference relative to the largest force, both relative residuals and the
redundant contacts.  Compare the CPU columns (the machine may be shared).

Run (from the repository root)::

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/bench_stiff_contacts.py \\
        --H 64 --I 1 1e3 1e5 1e6 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

import rigidity.mechanics._contact_ipm as _ipm
from granular.observables.stiff_limit import stiff_pile_problem
from rigidity import solve_unilateral


def problem(H, dR):
    pile, _, eps, F = stiff_pile_problem(H, H + H % 2, dR, [17, H, 0])
    return pile.network(), eps, F


def run(a):
    net, eps, F = problem(8, a.dR)
    solve_unilateral(net, 1.0, eps, F, 1e3 * 8 / a.dR)  # compile (numba) before timing
    net, eps, F = problem(a.H, a.dR)
    print(f"H = {a.H}, {net.n_bonds} candidate contacts, seed [17, {a.H}, 0]")
    print("| H | contacts | I | normal on: ran | CPU [s] | off: ran | CPU [s] | on / off | "
          "same active, force diff | rel. residual on / off | redundant |")
    print("|---:|---:|---:|---|---:|---|---:|---:|---|---|---:|")
    normal = _ipm.QP_NORMAL_IPM
    rows = []
    try:
        for I in a.I:
            lam = I * a.H / a.dR
            cpu, out = {True: [], False: []}, {}
            for _ in range(a.repeats):
                for on in (True, False):
                    _ipm.QP_NORMAL_IPM = on
                    c0 = time.process_time()
                    out[on] = solve_unilateral(net, 1.0, eps, F, lam)
                    cpu[on].append(time.process_time() - c0)
            on, off = out[True], out[False]
            med = {k: statistics.median(v) for k, v in cpu.items()}
            same = bool(np.array_equal(on.active, off.active))
            diff = float(np.abs(on.forces - off.forces).max() / np.abs(off.forces).max())
            print(f"| {a.H} | {net.n_bonds} | {I:g} | {on.method} ({on.ipm_iterations} it., "
                  f"{on.iterations} block) | {med[True]:.3g} | {off.method} "
                  f"({off.ipm_iterations} it., {off.iterations} block) | {med[False]:.3g} | "
                  f"{med[True] / med[False]:.2f} | {'yes' if same else 'NO'}, {diff:.1e} | "
                  f"{on.relative_residual:.1e} / {off.relative_residual:.1e} | "
                  f"{on.n_redundant} |", flush=True)
            rows.append(dict(I=I, cpu_on=cpu[True], cpu_off=cpu[False], same_active=same,
                             force_diff=diff))
    finally:
        _ipm.QP_NORMAL_IPM = normal
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--H", type=int, default=64)
    ap.add_argument("--I", type=float, nargs="+", default=[1.0, 1e3, 1e5, 1e6])
    ap.add_argument("--dR", type=float, default=0.1)
    ap.add_argument("--repeats", type=int, default=3)
    run(ap.parse_args(argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
