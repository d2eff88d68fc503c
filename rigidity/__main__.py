"""Command line: ``python -m rigidity`` (also the ``rigidity`` console script).

With no arguments, decomposes the built-in default network, a bond-diluted
periodic triangular lattice (L = 256, p = 0.66, seed 0), and prints the
summary and timings (``lattice`` sets its size, probability and seed).

``rigidity decompose FILE`` decomposes a user's own network: an NPZ or CSV
file of positions and bonds, or a LAMMPS text dump of disks whose contacts
are found by overlap (formats: :mod:`rigidity.io.formats`).  It prints the summary
and writes the per-bond labels (``bond,i,j,independent,overconstrained,
cluster,region``) to ``--out`` (default ``FILE`` without its extension plus
``.labels.csv``); ``--torus`` counts a periodic network on the fixed torus
of its box (:func:`rigidity.pebble.decompose_torus`) and reports the clusters
that wrap.  ``--frictional`` reads a frictional LAMMPS packing instead (the atoms
dump ``FILE`` and its pairs dump, ``--pairs``, default ``FILE`` with
``.pairs.dump``; :func:`rigidity.io.read_frictional`): contacts are the pairs
with a force, sliding when ``|F_t| >= mu |F_n|`` within the dump's precision
(``--mu``; without it every contact sticks); it prints the exact frictional
decomposition (:func:`rigidity.decompose_frictional`), the field's plain
(3, 3) count beside it, the ties of the sliding test and, if there are any,
the decomposition with the ties read the other way; per-contact labels go
to ``--out``.  Bad input exits with status 2 and a message naming the file and
line.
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
    dec_p = sub.add_parser("decompose", help="decompose a network read from a file")
    dec_p.add_argument("file", help="NPZ, CSV (positions) or LAMMPS text dump")
    dec_p.add_argument("--bonds", help="CSV input: the bonds file (columns i,j)")
    dec_p.add_argument("--format", choices=("npz", "csv", "lammps"),
                       help="input format (default: from the file name)")
    dec_p.add_argument("--margin", type=float, default=0.0,
                       help="LAMMPS: largest gap counted as a contact (default 0)")
    dec_p.add_argument("--timestep", type=int, help="LAMMPS: snapshot (default: the last)")
    pin = dec_p.add_mutually_exclusive_group()
    pin.add_argument("--pinned-below", type=float, metavar="Y",
                     help="pin the sites with y < Y (replaces pinned sites of the file)")
    pin.add_argument("--pinned", metavar="IDS",
                     help="pin these 0-based site indices, comma separated (replaces pinned "
                          "sites of the file; LAMMPS sites are in atom id order)")
    dec_p.add_argument("--torus", action="store_true",
                       help="count the network on the fixed torus of its periodic box (2 trivial "
                            "motions, clusters that wrap); needs periodic bounds")
    dec_p.add_argument("--out", help="labels file, .csv or .npz "
                                     "(default: FILE stem + .labels.csv)")
    fr = dec_p.add_argument_group("frictional packings (LAMMPS atoms + pairs dumps)")
    fr.add_argument("--frictional", action="store_true",
                    help="decompose the frictional packing of a LAMMPS dump and its pair forces")
    fr.add_argument("--mu", type=float, help="friction coefficient (default: all contacts stick)")
    fr.add_argument("--pairs", help="pairs dump local (default: FILE with .pairs.dump)")
    fr.add_argument("--pair-columns", metavar="ROLE=NAME,...",
                    help="pair columns, roles id1 id2 fn and ft or ftx fty [ftz] (default: "
                         "columns named so, else the layout of in.settle_frictional)")
    fr.add_argument("--pinned-types", metavar="TYPES",
                    help="pin the atoms of these LAMMPS types, comma separated")
    fr.add_argument("--friction-rtol", type=float, default=0.0,
                    help="extra relative tolerance of the sliding test (default 0)")
    fr.add_argument("--ties", choices=("sliding", "sticking", "raise"), default="sliding",
                    help="how contacts within the tolerance of the cone are read "
                         "(default sliding)")
    args = parser.parse_args(argv)
    if args.command == "decompose" and args.frictional:
        return _decompose_frictional_file(args, dec_p)
    if args.command == "decompose":
        for opt in ("mu", "pairs", "pair_columns", "pinned_types"):
            if getattr(args, opt) is not None:
                dec_p.error(f"--{opt.replace('_', '-')} needs --frictional")
        return _decompose_file(args, dec_p)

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


def _decompose_file(args, parser) -> int:
    from pathlib import Path

    import numpy as np

    from rigidity.io.formats import read_network, write_labels

    from . import decompose
    from .exceptions import RigidityError

    pinned = None
    if args.pinned is not None:
        try:
            pinned = np.array([int(t) for t in args.pinned.split(",") if t.strip()],
                              dtype=np.int64)
        except ValueError:
            parser.error(f"--pinned: expected comma-separated integers; got {args.pinned!r}")
    out = args.out if args.out is not None else str(Path(args.file).with_suffix("")) + ".labels.csv"
    try:
        net = read_network(args.file, format=args.format, margin=args.margin,
                           pinned=pinned, bonds=args.bonds, timestep=args.timestep)
        if args.pinned_below is not None:
            from .network import Network

            box = None if net.box is None else [None if np.isnan(v) else v for v in net.box]
            net = Network(net.positions, net.bonds, net.positions[:, 1] < args.pinned_below,
                          box)
        t0 = time.perf_counter()
        dec = decompose(net, torus=args.torus)
        t1 = time.perf_counter()
        write_labels(out, dec, net)
    except (RigidityError, OSError) as e:
        print(f"rigidity decompose: error: {e}", file=sys.stderr)
        return 2
    print(f"{args.file}: {net!r}")
    if args.torus:
        wraps = np.asarray(dec.wraps_x) | np.asarray(dec.wraps_y)
        print(f"{dec!r}\nclusters wrapping the torus: {int(wraps.sum())} "
              f"(in x: {int(np.asarray(dec.wraps_x).sum())}, "
              f"in y: {int(np.asarray(dec.wraps_y).sum())})")
    else:
        print(dec.summary())
    print(f"labels written to {out} (decompose {t1 - t0:.3f} s)")
    return 0


def _decompose_frictional_file(args, parser) -> int:
    from pathlib import Path

    import numpy as np

    from rigidity.io.frictional import read_frictional, write_frictional_labels

    from . import decompose, plain_33_count
    from .exceptions import RigidityError

    if args.torus:
        parser.error("--torus does not apply to --frictional")
    if args.format not in (None, "lammps") or args.bonds is not None or args.margin != 0.0:
        parser.error("--frictional reads LAMMPS dumps only (no --bonds or --margin; "
                     "--format lammps)")
    columns = pinned = types = None
    if args.pair_columns is not None:
        try:
            columns = dict(t.split("=", 1) for t in args.pair_columns.split(",") if t.strip())
        except ValueError:
            parser.error(f"--pair-columns: expected ROLE=NAME,...; got {args.pair_columns!r}")
    try:
        if args.pinned is not None:
            pinned = np.array([int(t) for t in args.pinned.split(",") if t.strip()],
                              dtype=np.int64)
        if args.pinned_types is not None:
            types = [int(t) for t in args.pinned_types.split(",") if t.strip()]
    except ValueError:
        parser.error("--pinned / --pinned-types: expected comma-separated integers")
    out = args.out if args.out is not None else str(Path(args.file).with_suffix("")) + ".labels.csv"
    try:
        fd = read_frictional(args.file, args.pairs, mu=args.mu, timestep=args.timestep,
                             columns=columns, pinned=pinned, pinned_types=types,
                             rtol=args.friction_rtol, ties=args.ties)
        if args.pinned_below is not None:
            below = fd.network.positions[:, 1] < args.pinned_below
            fd = read_frictional(args.file, args.pairs, mu=args.mu, timestep=args.timestep,
                                 columns=columns, pinned=below | np.isin(
                                     np.arange(fd.network.n_disks), fd.network.pinned),
                                 rtol=args.friction_rtol, ties=args.ties)
        t0 = time.perf_counter()
        dec = decompose(fd.network)
        t1 = time.perf_counter()
        other = None
        if fd.n_ties:
            other_as = "sticking" if fd.ties_as == "sliding" else "sliding"
            other = decompose(fd.network_with_ties(other_as))
        plain = plain_33_count(fd.network)
        write_frictional_labels(out, dec, fd)
    except (RigidityError, OSError) as e:
        print(f"rigidity decompose: error: {e}", file=sys.stderr)
        return 2
    print(f"{args.file}: {fd!r}")
    print(f"{fd.network!r}")
    if fd.mu is None:
        print("no --mu: every contact sticking")
    else:
        print(f"sliding test |F_t| >= mu |F_n| (mu = {fd.mu:g}): {fd.n_sliding} sliding, "
              f"{fd.n_ties} ties (|F_t| - mu |F_n| within its tolerance, {fd.digits} digits, "
              f"rtol {args.friction_rtol:g}) read as {fd.ties_as}; nearest decided contact "
              f"at {fd.closest_call:.3g} tolerances")
    print(f"exact: {dec!r}")
    print(f"plain (3, 3) count: rank {plain['rank']}, dof {plain['dof']}, "
          f"redundant {plain['n_redundant']} "
          f"({'agrees' if plain['rank'] == dec.rank else 'differs'})")
    if other is not None:
        print(f"ties read as {other_as}: rank {other.rank}, redundant {other.n_redundant}, "
              f"floppy {other.n_floppy}, clusters {other.n_clusters}")
    print(f"labels written to {out} (decompose {t1 - t0:.3f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
