"""Frictional piles settled by LAMMPS, decomposed exactly, beside the field's (3, 3) count.

1. **Settling** (:func:`settle`): ``examples/lammps/in.settle_frictional`` (its header
   documents every choice): ``pair_style gran/hooke/history`` with ``xmu = mu``
   (default 0.5), no tangential damping (``dampflag 0``: at rest the tangential
   force is the shear spring alone, so a contact that slid stays on the Coulomb
   cone), ``W`` frozen floor disks (type 2), ``floor(W / 1.25)`` disks per row on
   ``--nrow`` rows, periodic in x; the disks fall under gravity with a drag, then
   the gravity is tilted by ``--tilt`` degrees (the pile on an inclined floor,
   below the angle of repose ``atan(mu)``), which mobilises contacts, and the pile
   settles until forces, torques and velocities are below ``ftol`` times the mean
   weight.
2. **Reading** (:func:`rigidity.io.read_frictional`): contacts are the pairs with a
   force; the floor (type 2) is pinned; a contact slides when ``|F_t| >= mu |F_n|``
   within ``tau`` (the dump's precision, plus ``rtol (|F_t| + mu |F_n|)``); ties
   (``| |F_t| - mu |F_n| | <= tau``) are reported and read both ways.
3. **Decomposition**: :func:`rigidity.decompose` (exact frictional rank, rigid
   clusters) and :func:`rigidity.plain_33_count` (the field's count) for
   ``rtol`` in ``--rtols``: ``rtol = 0`` is the data's own precision; larger
   values read contacts near the cone (mobilisation ratio ``|F_t| / mu |F_n| >=
   (1 - rtol) / (1 + rtol)``) as sliding, the threshold the field applies to DEM
   data.
4. **Figure**: one pile coloured by rigid cluster, at ``rtol = 0`` and at the
   ``--figure-rtol`` threshold; sliding contacts in red.

Run from the repository root::

    python examples/frictional_pile.py                      # settle 3 piles, ~1 min
    python examples/frictional_pile.py --from-data tests/data/lammps_frictional  # no LAMMPS
    python examples/frictional_pile.py --store tests/data/lammps_frictional      # regenerate

Writes ``frictional_pile.json`` and ``frictional_pile.png`` to ``--out`` (default
``examples/figures``).  Without a LAMMPS binary (and no ``--from-data``) it says so
and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _lammps_helpers import find_lammps, store_settled  # noqa: E402

from rigidity import decompose, plain_33_count
from rigidity.io import read_frictional

HERE = Path(__file__).resolve().parent
TEMPLATE = HERE / "lammps" / "in.settle_frictional"
#: (kn, tilt in degrees, seed) of the default piles
PILES = ((1e3, 20.0, 1), (1e5, 20.0, 1), (1e4, 0.0, 1))
RTOLS = (0.0, 1e-9, 1e-6, 1e-3, 1e-2, 3e-2, 0.1)



def settle(prefix, *, kn, tilt, seed, W=10, nrow=8, poly=0.1, mu=0.5, lmp=None,
           timeout=1200):
    """Settle one frictional pile; writes ``prefix.dump``, ``prefix.pairs.dump``,
    ``prefix.json`` (the parameters) and ``prefix.log``.  Returns the parameters."""
    lmp = lmp or find_lammps()
    if lmp is None:
        raise FileNotFoundError("no LAMMPS binary (lmp) found; apt-get install lammps")
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    params = dict(kn=float(kn), tilt=float(tilt), seed=int(seed), W=int(W), nrow=int(nrow),
                  poly=float(poly), mu=float(mu), ftol=max(1e-9, 1e-13 * float(kn)))
    args = [lmp, "-in", str(TEMPLATE), "-log", str(prefix) + ".log", "-screen", "none"]
    for k in ("kn", "tilt", "seed", "W", "nrow", "poly", "mu", "ftol"):
        args += ["-var", k, repr(params[k])]
    args += ["-var", "out", str(prefix)]
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    params["lammps_seconds"] = round(time.perf_counter() - t0, 2)
    log = Path(str(prefix) + ".log").read_text() if Path(str(prefix) + ".log").is_file() else ""
    if proc.returncode != 0 or not Path(str(prefix) + ".pairs.dump").is_file():
        raise RuntimeError(f"LAMMPS failed ({proc.returncode}): {log[-2000:]}")
    params["halted"] = "Fix halt condition for fix-id halt2 met" in log
    with open(str(prefix) + ".json", "w") as fh:
        json.dump(params, fh, indent=1)
    return params


def analyse(prefix, rtols=RTOLS):
    """Rows (one per ``rtol``) of the exact decomposition and the (3, 3) count of a pile."""
    params = json.loads(Path(str(prefix) + ".json").read_text())
    rows = []
    for rtol in rtols:
        fd = read_frictional(str(prefix) + ".dump", mu=params["mu"], pinned_types=[2],
                             rtol=rtol)
        row = dict(rtol=rtol, n_free=fd.network.n_disks - fd.network.pinned.size,
                   n_contacts=fd.network.n_contacts, n_ties=fd.n_ties,
                   n_sliding=fd.n_sliding, closest_call=fd.closest_call, digits=fd.digits)
        for as_ in ("sliding", "sticking"):
            net = fd.network_with_ties(as_)
            t0 = time.perf_counter()
            d = decompose(net)
            sec = time.perf_counter() - t0
            p = plain_33_count(net)
            row[as_] = dict(rank=d.rank, n_redundant=d.n_redundant, n_floppy=d.n_floppy,
                            n_clusters=d.n_clusters,
                            largest_cluster=int(d.cluster_sizes.max(initial=0)),
                            plain_rank=p["rank"], plain_redundant=p["n_redundant"],
                            plain_agrees=bool(p["rank"] == d.rank), seconds=round(sec, 3))
        rows.append(row)
    fd = read_frictional(str(prefix) + ".dump", mu=params["mu"], pinned_types=[2])
    ratio = fd.tangential_force / (params["mu"] * np.abs(fd.normal_force))
    top = np.sort(1.0 - ratio)[:20]
    return dict(pile=Path(prefix).name, params=params, rows=rows,
                smallest_1_minus_ratio=[float(v) for v in top])


def plot(prefix, mu, rtols, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle

    fig, axes = plt.subplots(1, len(rtols), figsize=(5.2 * len(rtols), 5.2))
    cmap = plt.get_cmap("tab20")
    for ax, rtol in zip(np.atleast_1d(axes), rtols):
        fd = read_frictional(str(prefix) + ".dump", mu=mu, pinned_types=[2], rtol=rtol)
        net = fd.network
        d = decompose(net)
        pos, rad = net.positions, net.radii
        sizes = d.cluster_sizes
        for k in range(net.n_disks):
            c = d.disk_cluster[k]
            colour = ("0.55" if k in set(net.pinned.tolist()) else
                      (cmap(c % 20) if sizes[c] > 1 else "white"))
            ax.add_patch(Circle(pos[k], rad[k], facecolor=colour, edgecolor="k", lw=0.4))
        dv = net.contact_vectors()
        a = pos[net.contacts[:, 0]]
        segs = np.stack([a, a + dv], axis=1)
        ax.add_collection(LineCollection(segs[~net.sliding], colors="k", lw=0.8))
        ax.add_collection(LineCollection(segs[net.sliding], colors="r", lw=1.6))
        p = plain_33_count(net)
        ax.set_title(f"rtol = {rtol:g}: {int(net.sliding.sum())} sliding (red), "
                     f"{fd.n_ties} ties\nexact: floppy {d.n_floppy}, {d.n_clusters} clusters, "
                     f"redundant {d.n_redundant}; (3,3): redundant {p['n_redundant']}",
                     fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlim(pos[:, 0].min() - 1, pos[:, 0].max() + 1)
        ax.set_ylim(pos[:, 1].min() - 1, pos[:, 1].max() + 1)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"{Path(prefix).name}: disks coloured by rigid cluster (white: a disk "
                 "alone, grey: pinned floor)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE,
                              capture_output=True, text=True).stdout.strip() or None
    except OSError:
        return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--W", type=int, default=10)
    ap.add_argument("--nrow", type=int, default=8)
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--rtols", type=float, nargs="+", default=list(RTOLS))
    ap.add_argument("--figure-rtol", type=float, default=0.1)
    ap.add_argument("--figure-pile", type=int, default=0, help="index of the pile drawn")
    ap.add_argument("--workdir", default=None, help="LAMMPS files (default: a temp dir)")
    ap.add_argument("--from-data", default=None,
                    help="analyse stored piles (DIR/*.json + dumps) instead of running LAMMPS")
    ap.add_argument("--store", default=None,
                    help="copy the settled piles and the input template to this directory")
    ap.add_argument("--out", default=str(HERE / "figures"))
    ap.add_argument("--no-plot", action="store_true")
    a = ap.parse_args(argv)
    t_start = time.time()
    if a.from_data:
        prefixes = sorted(str(p)[:-5] for p in Path(a.from_data).glob("*.json"))
    else:
        if find_lammps() is None:
            print("no LAMMPS binary found (apt-get install lammps, or set $LAMMPS)")
            return 2
        work = Path(a.workdir or tempfile.mkdtemp(prefix="frictional_pile_"))
        prefixes = []
        for kn, tilt, seed in PILES:
            p = work / f"fpile_kn{kn:.0e}_tilt{tilt:g}_s{seed}".replace("+", "")
            par = settle(p, kn=kn, tilt=tilt, seed=seed, W=a.W, nrow=a.nrow, mu=a.mu)
            print(f"settled kn={kn:g} tilt={tilt:g} seed={seed}: halted {par['halted']}, "
                  f"{par['lammps_seconds']:.1f} s", flush=True)
            prefixes.append(str(p))
        if a.store:
            store_settled(a.store, TEMPLATE, prefixes)
    piles = []
    for p in prefixes:
        res = analyse(p, a.rtols)
        piles.append(res)
        for r in res["rows"]:
            s, t = r["sliding"], r["sticking"]
            print(f"{res['pile']} rtol={r['rtol']:g}: N={r['n_free']} contacts "
                  f"{r['n_contacts']} ties {r['n_ties']} | ties sliding: rank {s['rank']} "
                  f"red {s['n_redundant']} floppy {s['n_floppy']} clusters {s['n_clusters']} "
                  f"(3,3) red {s['plain_redundant']} | ties sticking: red {t['n_redundant']} "
                  f"floppy {t['n_floppy']} (3,3) red {t['plain_redundant']}", flush=True)
    os.makedirs(a.out, exist_ok=True)
    prov = dict(command="python " + " ".join([sys.argv[0]] + list(argv or sys.argv[1:])),
                commit=_commit(), date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                machine=platform.machine(), cpus=os.cpu_count(),
                load_average=list(os.getloadavg()), runtime_s=round(time.time() - t_start, 1))
    with open(os.path.join(a.out, "frictional_pile.json"), "w") as fh:
        json.dump(dict(piles=piles, figure_pile=piles[a.figure_pile]["pile"] if piles else None,
                       figure_rtols=[0.0, a.figure_rtol], provenance=prov), fh, indent=1)
    if not a.no_plot and prefixes:
        plot(prefixes[a.figure_pile], a.mu, [0.0, a.figure_rtol],
             os.path.join(a.out, "frictional_pile.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
