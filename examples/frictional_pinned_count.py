"""Checks the count rule of issue 16 with pinned disks against the rank of the
frictional matrix, by brute force on small packings (a verification, not a proof).

The rule: constraints F are independent iff ``|F[X]| <= 3|X| - 3 - beta_F(X)`` for
every disk set X, with the pinned disks contracted to one ground vertex that is never
bipartite (``tests/naive.py::fr_count_rank``); the reference is the SVD rank with a
checked gap (``tests/naive.py::fr_svd``), and the field's plain (3, 3) count is
recorded beside it (``tests/naive.py::fr_plain33_rank``).  Families: packings grown
on a pinned floor of ``k`` disks (two-contact and three-contact placements), anchored
gear rings with some anchors made sticking, and packings with one pinned disk.

Run from the repository root (needs the test oracles on the path)::

    python examples/frictional_pinned_count.py --cases 300    # about 2 minutes

Writes ``frictional_pinned_count.json`` to ``--out`` (default ``examples/figures``)
and exits with status 1 if the rule and the rank disagree on any case.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import naive  # noqa: E402


def cases(n_cases, seed0=0):
    """Yield (family, positions, radii, contacts, sliding, pinned)."""
    rng = np.random.default_rng([seed0, 1616])
    for k in range(n_cases):
        fam = ("floor", "floor", "ring", "one-pinned")[k % 4]
        seed = int(rng.integers(10**6))
        p_slide = float(rng.choice([0.0, 0.2, 0.5, 0.8]))
        if fam == "floor":
            floor = int(rng.integers(2, 5))
            n = int(rng.integers(3, 8))
            pos, rad, pin = naive.build_growth(n, seed, floor=floor,
                                               three=float(rng.choice([0.0, 0.4])))
            c = naive.touching_contacts(pos, rad)
            sl = naive.random_sliding(c, seed, p_slide)
        elif fam == "ring":
            m = int(rng.integers(3, 8))
            pos, rad, pin = naive.build_ring(m, seed)
            c = naive.touching_contacts(pos, rad)
            in_ring = (c[:, 0] < m) & (c[:, 1] < m)
            # ring contacts sticking; anchors sliding, a few made sticking
            sl = ~in_ring & (rng.random(c.shape[0]) >= 0.2)
        else:
            n = int(rng.integers(3, 9))
            pos, rad, _ = naive.build_growth(n, seed, three=0.4)
            pin = np.array([int(rng.integers(len(rad)))])
            c = naive.touching_contacts(pos, rad)
            sl = naive.random_sliding(c, seed, p_slide)
        yield fam, pos, rad, c, sl, pin


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "figures"))
    a = ap.parse_args(argv)
    t0 = time.time()
    per = {}
    bad = []
    for fam, pos, rad, c, sl, pin in cases(a.cases, a.seed):
        rank = naive.fr_svd(pos, rad, c, sl, pin)[0]
        count = naive.fr_count_rank(len(rad), c, sl, pin)
        plain = naive.fr_plain33_rank(len(rad), c, sl, pin)
        f = per.setdefault(fam, dict(cases=0, rule_agrees=0, plain_agrees=0, plain_too_low=0,
                                     max_disks=0))
        f["cases"] += 1
        f["rule_agrees"] += int(count == rank)
        f["plain_agrees"] += int(plain == rank)
        f["plain_too_low"] += int(plain < rank)
        f["max_disks"] = max(f["max_disks"], len(rad))
        if count != rank:
            bad.append(dict(family=fam, positions=pos.tolist(), radii=list(map(float, rad)),
                            contacts=c.tolist(), sliding=sl.tolist(), pinned=pin.tolist(),
                            rank=rank, count=count))
    out = dict(families=per, disagreements=bad, command="python " + " ".join(
        [sys.argv[0]] + list(argv if argv is not None else sys.argv[1:])),
        runtime_s=round(time.time() - t0, 1), cpus=os.cpu_count(),
        load_average=list(os.getloadavg()))
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "frictional_pinned_count.json"), "w") as fh:
        json.dump(out, fh, indent=1)
    for fam, f in per.items():
        print(f"{fam}: {f}")
    print(f"disagreements of the rule: {len(bad)}; {out['runtime_s']} s")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
