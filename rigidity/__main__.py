"""Command line: ``python -m rigidity`` (also the ``rigidity`` console script).

With no arguments, decomposes the built-in default network, a bond-diluted
periodic triangular lattice (L = 256, p = 0.66, seed 0), and prints the
summary and timings.
"""

from __future__ import annotations

import argparse
import sys
import time


def main(argv=None) -> int:
    """Run the command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog="rigidity", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")
    lat = sub.add_parser("lattice", help="decompose a diluted triangular lattice (default)")
    for p in (parser, lat):
        p.add_argument("-L", type=int, default=256, help="lattice size (default 256)")
        p.add_argument("-p", type=float, default=0.66, help="bond probability (default 0.66)")
        p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
        p.add_argument("--open", action="store_true", help="open instead of periodic boundaries")
    args = parser.parse_args(argv)

    from . import decompose, triangular_lattice

    t0 = time.perf_counter()
    net = triangular_lattice(args.L, args.p, periodic=not args.open, seed=args.seed)
    t1 = time.perf_counter()
    dec = decompose(net)
    t2 = time.perf_counter()
    kind = "open" if args.open else "periodic"
    print(f"bond-diluted {kind} triangular lattice L={args.L}, p={args.p}, seed={args.seed}")
    print(dec.summary())
    print(f"floppy modes per site F/N = {dec.dof / max(net.n_sites, 1):.5f}")
    print(f"time: build {t1 - t0:.3f} s, decompose {t2 - t1:.3f} s "
          "(includes numba compilation or cache load on the first run)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
