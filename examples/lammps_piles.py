"""Frictionless piles settled by LAMMPS against the static contact solver.

Checks :func:`rigidity.solve_unilateral` against the simulator users run: a
2D polydisperse pile is settled under gravity by LAMMPS (Debian package
``lammps``, binary ``lmp``; ``pair_style gran/hooke`` with ``xmu = 0``), then
its settled geometry is handed to the static solver, and the two contact
networks are compared.

1. **Settling** (:func:`settle`): ``examples/lammps/in.settle_pile`` (its
   header documents every choice): ``W`` frozen floor disks of diameter 1,
   periodic in x, ``floor(W / 1.25)`` disks per row on ``--nrow`` rows falling
   under ``g = 1``, diameters uniform in ``[1 - d, 1 + d]`` (``--poly``), mass
   ``pi r^2``, contact damping and a global drag, run until every free disk's
   net force and ``sqrt(kn m) |v|`` are below ``ftol`` times the mean weight
   ``pi / 4`` (``ftol = max(1e-9, 1e-13 kn)``: rounding of the positions sets a
   floor of about ``4e-14 kn``).  Output: the atoms (``id type x y z radius mass
   vx vy fx fy``) and, from ``compute pair/local``, every neighbour pair's
   distance and force, at full precision.
2. **Reading** (:func:`read_settled`): :func:`rigidity.io.read_network` reads
   the dump (candidate contacts: gaps ``<= --margin``, default 0.1, minimum
   image along x); the floor (type 2) is pinned and floor-floor pairs dropped;
   ``eps = R_i + R_j - |x_i - x_j|``; loads: the weights ``(0, -m g)``.  The
   DEM force of a candidate is LAMMPS's pair force (0 if LAMMPS lists none).
3. **Static solve**: :func:`rigidity.solve_unilateral` with stiffness ``kn``,
   mismatch ``eps``, the weights as loads (the DEM's contact law at rest is
   exactly ``f = kn max(0, eps)``, the solver's with ``u = 0``).
4. **Comparison** (:func:`compare`).  The DEM state is not exactly static:
   its residual ``r_i = sum_b f_b n_bi + w_i`` (``f = kn max(0, eps)``) is the
   force imbalance of disk ``i``.  Its effect on the contacts is the linear
   response of the DEM's contact network (:func:`correction`: the bilateral
   elastic solve of the LAMMPS contacts, stiffness ``kn``, which balances
   the residual exactly): a change ``c_b`` of each contact force, and of
   ``kn eps`` on the open candidates.  The tolerance is ``tau = 2 max |c|``
   (``imbalance_sum = sum_i |r_i|`` is reported too).  A candidate is a *tie*
   when its DEM force, or ``kn eps`` for a gap, is within ``tau`` of 0: its
   state is not decided by the DEM and is reported,
   not compared (``closest_call``: the smallest such value, to compare with
   ``tau``).  Off the ties the DEM's contacts (force ``> tau``) must be
   exactly the solver's active contacts.  Forces: ``max |f_static - f_DEM| /
   max f_DEM``, against ``tau``, and ``static_vs_linear``: the static forces
   against the DEM forces plus their linear correction (rounding when the
   contact sets agree).  Redundancy ``O_v = n_redundant / N``
   (pebble game on the contact network, floor pinned, ``N`` free disks) of
   the DEM contacts (without and with the ties) and of the static solution.
   Also reported: ``I = kn d / (w H)`` (the stiff pile's definition: ``d``
   the radius disorder, ``w = pi / 4`` the mean weight, ``H = N / W`` the
   layers) and the mean overlap of the DEM contacts.
5. With ``--stiff-pile``: :func:`granular.observables.stiff_limit.overconstraint_sweep`
   of triangular stiff piles of ``H`` layers and width ``W`` (rounded to even)
   at the same ``I`` and ``d``, ``--stiff-samples`` samples.

Run from the repository root::

    python examples/lammps_piles.py                    # 4 kn x 2 seeds, 192 disks
    python examples/lammps_piles.py --poly 0.1 0.02 --seeds 2 --stiff-pile \
        --workdir /tmp/lp --reuse                        # the figure (~20 min)
    python examples/lammps_piles.py --kn 1e3 1e4 --seeds 1 --no-plot --out /tmp/lp
    python examples/lammps_piles.py --from-data tests/data/lammps_piles   # no LAMMPS
    python examples/lammps_piles.py --kn 1e3 1e4 1e5 1e6 --W 10 --nrow 10 --seeds 1 \\
        --store tests/data/lammps_piles      # regenerate the four d = 0.1 test piles
    python examples/lammps_piles.py --kn 1e3 1e5 --W 10 --nrow 10 --seeds 1 --poly 0.02 \
        --store tests/data/lammps_piles      # and the two d = 0.02 ones

Writes ``lammps_piles.json`` and ``lammps_piles.png`` (O_v vs kn) to
``--out`` (default ``examples/figures``).  Without a LAMMPS binary (and no
``--from-data``) it says so and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _lammps_helpers import find_lammps, store_settled  # noqa: E402

from rigidity import Network, decompose, solve_unilateral
from rigidity.exceptions import InvalidNetworkError
from rigidity.io import read_network

HERE = Path(__file__).resolve().parent
TEMPLATE = HERE / "lammps" / "in.settle_pile"
G = 1.0                 # gravity of the template
MEAN_WEIGHT = math.pi / 4  # mean disk weight of the template (diameter ~1, mass pi r^2)



def ftol_for(kn):
    """Settling tolerance of the template for stiffness ``kn`` (above its rounding floor)."""
    return max(1e-9, 1e-13 * float(kn))


# ------------------------------------------------------------------ LAMMPS
def settle(kn, prefix, *, W=16, nrow=16, poly=0.1, seed=1, ftol=None, lmp=None,
           timeout=1800):
    """Settle one pile with LAMMPS; writes ``prefix.dump``, ``prefix.pairs.dump``,
    ``prefix.json`` (the parameters) and ``prefix.log``.  Returns the parameters."""
    lmp = lmp or find_lammps()
    if lmp is None:
        raise FileNotFoundError("no LAMMPS binary (lmp) found; apt-get install lammps")
    ftol = ftol_for(kn) if ftol is None else float(ftol)
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    params = dict(kn=float(kn), W=int(W), nrow=int(nrow), poly=float(poly), seed=int(seed),
                  ftol=ftol, g=G)
    args = [lmp, "-in", str(TEMPLATE), "-log", str(prefix) + ".log", "-screen", "none"]
    for k in ("kn", "W", "nrow", "poly", "seed", "ftol"):
        args += ["-var", k, repr(params[k])]
    args += ["-var", "out", str(prefix)]
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    params["lammps_seconds"] = time.perf_counter() - t0
    if proc.returncode != 0 or not Path(str(prefix) + ".pairs.dump").is_file():
        raise RuntimeError(f"LAMMPS failed ({proc.returncode}): {proc.stdout[-2000:]}"
                           f"{proc.stderr[-2000:]}")
    log = Path(str(prefix) + ".log").read_text()
    params["steps"] = int(dump_table_steps(str(prefix) + ".dump"))
    params["halted"] = "Fix halt condition for fix-id halt2 met" in log
    with open(str(prefix) + ".json", "w") as fh:
        json.dump(params, fh, indent=1)
    return params


# ------------------------------------------------------------------ reading
def dump_table(path, item):
    """Columns of the last ``ITEM: <item>`` block of a LAMMPS text dump: a dict
    column name -> float array (e.g. ``item="ATOMS"`` or ``"ENTRIES"``)."""
    lines = Path(path).read_text().splitlines()
    heads = [k for k, s in enumerate(lines) if s.startswith("ITEM: " + item)]
    counts = [k for k, s in enumerate(lines) if s.startswith("ITEM: NUMBER OF")]
    if not heads or not counts:
        raise InvalidNetworkError(f"{path}: no 'ITEM: {item}' block")
    h = heads[-1]
    n = int(lines[max(c for c in counts if c < h) + 1])
    names = lines[h].split()[2:]
    rows = [s.split() for s in lines[h + 1:h + 1 + n]]
    if len(rows) != n or any(len(r) != len(names) for r in rows):
        raise InvalidNetworkError(f"{path}: 'ITEM: {item}' block is not {n} rows of "
                                  f"{len(names)} columns")
    data = np.array(rows, dtype=float).reshape(n, len(names))
    return {c: data[:, q] for q, c in enumerate(names)}


def dump_table_steps(path):
    """The timestep of the last snapshot of a LAMMPS dump."""
    lines = Path(path).read_text().splitlines()
    return int(lines[max(k for k, t in enumerate(lines) if t.startswith("ITEM: TIMESTEP")) + 1])


@dataclass(frozen=True, repr=False)
class SettledPile:
    """A LAMMPS-settled pile as a static contact problem (see the module docstring)."""

    network: Network          # candidate contacts, floor pinned, periodic in x
    radii: np.ndarray
    mismatch: np.ndarray      # eps per candidate (> 0 overlap)
    loads: np.ndarray         # weights (0, -m g); zero on the floor
    dem_forces: np.ndarray    # LAMMPS pair force per candidate (0 when not listed)
    lammps_net_force: np.ndarray  # fx fy of the dump (includes drag and damping)
    kn: float
    params: dict

    @property
    def n_free(self):
        return self.network.n_sites - self.network.pinned.size

    def __repr__(self):
        return (f"SettledPile(kn={self.kn:g}, n_free={self.n_free}, "
                f"n_candidates={self.network.n_bonds}, "
                f"n_dem_contacts={int((self.dem_forces > 0).sum())})")


def read_settled(prefix, margin=0.1):
    """Read ``prefix.dump``, ``prefix.pairs.dump`` and ``prefix.json`` of :func:`settle`."""
    prefix = str(prefix)
    params = json.loads(Path(prefix + ".json").read_text())
    kn = float(params["kn"])
    net0 = read_network(prefix + ".dump", margin=margin)   # the package's LAMMPS reader
    at = dump_table(prefix + ".dump", "ATOMS")
    order = np.argsort(at["id"], kind="stable")
    at = {c: v[order] for c, v in at.items()}
    ids = at["id"].astype(np.int64)
    floor = at["type"] == 2
    b = net0.bonds
    keep = ~(floor[b[:, 0]] & floor[b[:, 1]])
    box = None if net0.box is None else [None if math.isnan(v) else float(v) for v in net0.box]
    net = Network(net0.positions, b[keep], pinned=np.flatnonzero(floor), box=box)
    rad = at["radius"]
    eps = rad[net.bonds[:, 0]] + rad[net.bonds[:, 1]] - net.bond_lengths()
    loads = np.zeros((net.n_sites, 2))
    loads[~floor, 1] = -G * at["mass"][~floor]
    pr = dump_table(prefix + ".pairs.dump", "ENTRIES")
    names = list(pr)
    index = {i: k for k, i in enumerate(ids.tolist())}
    pi = np.array([index[int(v)] for v in pr[names[1]]], dtype=np.int64).reshape(-1)
    pj = np.array([index[int(v)] for v in pr[names[2]]], dtype=np.int64).reshape(-1)
    force = pr[names[4]]
    where = {(int(i), int(j)): q for q, (i, j) in enumerate(net.bonds.tolist())}
    dem = np.zeros(net.n_bonds)
    for a, c, f in zip(pi.tolist(), pj.tolist(), force.tolist(), strict=True):
        q = where.get((min(a, c), max(a, c)))
        if q is None:
            if f > 0:
                raise InvalidNetworkError(f"{prefix}: LAMMPS pair {a}-{c} pushes (force {f}) "
                                          "but is no candidate contact (margin too small?)")
            continue
        dem[q] = f
    net_force = np.column_stack([at["fx"], at["fy"]])
    return SettledPile(net, rad, eps, loads, dem, net_force, kn, params)


# ------------------------------------------------------------------ comparison
def imbalance(network, forces, loads):
    """Net force ``sum_b f_b n_bi + F_i`` on every site (rows of pinned sites zeroed):
    ``f_b > 0`` pushes the bond's ends apart."""
    n = network.bond_vectors()
    n = n / np.hypot(n[:, 0], n[:, 1])[:, None]
    r = np.array(loads, dtype=float, copy=True)
    np.add.at(r, network.bonds[:, 1], forces[:, None] * n)
    np.add.at(r, network.bonds[:, 0], -forces[:, None] * n)
    r[network.pinned] = 0.0
    return r


def _ov(pile, active):
    dec = decompose((pile.network.n_sites, pile.network.bonds[active]),
                    pinned=pile.network.pinned)
    return int(dec.n_redundant), int(dec.n_floppy)


def stretch(network, u):
    """``(R u)_b = n_b . (u_j - u_i)`` of every bond (``n_b`` the unit vector i -> j)."""
    n = network.bond_vectors()
    n = n / np.hypot(n[:, 0], n[:, 1])[:, None]
    du = u[network.bonds[:, 1]] - u[network.bonds[:, 0]]
    return (n * du).sum(axis=1)


def correction(pile):
    """Linear response of the DEM's contact network to its residual imbalance.

    The bilateral elastic solve (:func:`rigidity.solve_elastic`, stiffness ``kn``) of
    the LAMMPS contacts (force > 0) with mismatch ``eps`` and the weights balances
    the residual exactly; returns, per candidate, the change of its force-equivalent
    (``delta f`` on contacts, ``-kn (R u)_b`` on open candidates)."""
    from rigidity import solve_elastic

    net = pile.network
    on = pile.dem_forces > 0
    box = None if net.box is None else [None if math.isnan(v) else float(v) for v in net.box]
    sub = Network(net.positions, net.bonds[on], pinned=net.pinned, box=box)
    el = solve_elastic(sub, pile.kn, pile.mismatch[on], pile.loads)
    change = -pile.kn * stretch(net, el.displacements)
    change[on] = el.forces - pile.kn * pile.mismatch[on]
    return change


def compare(pile):
    """Static solve of a settled pile and its comparison with LAMMPS (a dict of numbers)."""
    kn, eps, net = pile.kn, pile.mismatch, pile.network
    f_law = kn * np.maximum(eps, 0.0)             # the DEM's contact law at rest
    r = imbalance(net, f_law, pile.loads)
    r_norm = np.hypot(r[:, 0], r[:, 1])
    change = correction(pile)
    tau = 2.0 * float(np.abs(change).max())
    r_lammps = imbalance(net, pile.dem_forces, pile.loads)
    t0 = time.perf_counter()
    st = solve_unilateral(net, kn, eps, pile.loads)
    seconds = time.perf_counter() - t0
    signed = np.where(pile.dem_forces > 0, pile.dem_forces, kn * eps)
    tie = np.abs(signed) <= tau
    dem = (pile.dem_forces > tau)
    differ = (dem != st.active) & ~tie
    fmax = float(pile.dem_forces.max())
    ferr = float(np.abs(st.forces - pile.dem_forces).max())
    N = pile.n_free
    W = pile.params["W"]
    H = N / W
    red_dem, flop_dem = _ov(pile, dem)
    red_tie, _ = _ov(pile, dem | tie)
    return dict(
        kn=kn, poly=pile.params["poly"], seed=pile.params["seed"], W=W, n_free=N,
        H=H, I=kn * pile.params["poly"] / (MEAN_WEIGHT * H),
        n_candidates=int(net.n_bonds), n_dem_contacts=int(dem.sum()),
        n_static_active=int(st.active.sum()), n_ties=int(tie.sum()),
        n_differ=int(differ.sum()), same_contacts=bool(not differ.any()),
        tau=tau, imbalance_sum=float(r_norm.sum()), max_imbalance=float(r_norm.max()),
        static_vs_linear=float(np.abs(st.forces - np.maximum(signed + change, 0.0)).max()
                               / fmax),
        closest_call=float(np.abs(signed).min()),  # smallest |DEM force| or kn |gap|
        max_imbalance_lammps_forces=float(np.hypot(*r_lammps.T).max()),
        max_lammps_net_force=float(np.abs(pile.lammps_net_force[~net.is_pinned]).max()),
        lammps_force_vs_law=float(np.abs(pile.dem_forces - f_law).max()),
        max_force=fmax, force_error=ferr / fmax, force_error_over_tau=ferr / tau,
        mean_overlap=float(eps[dem].mean()),
        n_redundant_dem=red_dem, n_floppy_dem=flop_dem, n_redundant_dem_with_ties=red_tie,
        n_redundant_static=int(st.n_redundant), O_v_dem=red_dem / N,
        O_v_dem_with_ties=red_tie / N, O_v_static=st.n_redundant / N,
        static_method=st.method, static_iterations=int(st.iterations),
        static_relative_residual=float(st.relative_residual), static_seconds=seconds,
        lammps_seconds=pile.params.get("lammps_seconds"), lammps_steps=pile.params.get("steps"),
    )


def stiff_pile_reference(rows, samples=3):
    """O_v of triangular stiff piles at the (H, W, d, I) of the comparison rows: one
    :func:`granular.observables.stiff_limit.overconstraint_sweep` per (d, H, W) and sample seed."""
    from granular.observables.stiff_limit import overconstraint_sweep

    groups = {}
    for row in rows:
        H = max(1, int(round(row["H"])))
        W = max(4, 2 * int(math.ceil(row["W"] / 2)))
        groups.setdefault((row["poly"], H, W), {})[row["kn"]] = row["I"]
    out = []
    for (poly, H, W), by_kn in sorted(groups.items()):
        kns = sorted(by_kn)
        per = [overconstraint_sweep(H, [by_kn[k] for k in kns], W, polydispersity=poly, seed=s)
               for s in range(samples)]
        for q, k in enumerate(kns):
            ov = [float(p[q].O_v) for p in per]
            out.append(dict(kn=k, poly=poly, I=by_kn[k], H=H, W=W, O_v=ov,
                            O_v_mean=float(np.mean(ov))))
    return out


# ------------------------------------------------------------------ figure / CLI
def plot(rows, stiff, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.2))
    for c, poly in enumerate(sorted({r["poly"] for r in rows}, reverse=True)):
        col = f"C{c}"
        rs = [r for r in rows if r["poly"] == poly]
        kn = np.array([r["kn"] for r in rs])
        jit = np.array([1.0 + 0.06 * (r["seed"] % 5) for r in rs])
        ax.plot(kn * jit, [r["O_v_dem"] for r in rs], "o", mfc="none", ms=9, color=col,
                label=f"d = {poly:g}: LAMMPS contacts")
        ax.plot(kn * jit, [r["O_v_static"] for r in rs], "x", ms=7, color=col,
                label=f"d = {poly:g}: solve_unilateral, settled geometry")
        st = [s for s in stiff if s.get("poly") == poly]
        if st:
            ks = sorted({s["kn"] for s in st})
            ax.plot(ks, [np.mean([s["O_v_mean"] for s in st if s["kn"] == k]) for k in ks],
                    "s--", color=col, alpha=0.5, ms=4,
                    label=f"d = {poly:g}: stiff triangular pile, same I")
    ax.set_xscale("log")
    ax.set_xlabel("kn (gran/hooke)")
    ax.set_ylabel("O_v = redundant contacts per disk")
    ax.set_yscale("symlog", linthresh=1e-3)  # O_v = 0 shown; 1 / N ~ 5e-3 on the log part
    ax.set_ylim(bottom=0)
    ax.set_title(f"frictionless LAMMPS piles (gran/hooke), {rows[0]['n_free']} disks; "
                 "O_v = 0 is isostatic", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kn", type=float, nargs="+", default=[1e3, 1e4, 1e5, 1e6])
    ap.add_argument("--W", type=int, default=16)
    ap.add_argument("--nrow", type=int, default=16)
    ap.add_argument("--poly", type=float, nargs="+", default=[0.1])
    ap.add_argument("--seeds", type=int, default=2, help="seeds 1..SEEDS")
    ap.add_argument("--margin", type=float, default=0.1)
    ap.add_argument("--workdir", default=None, help="LAMMPS files (default: a temp dir)")
    ap.add_argument("--reuse", action="store_true",
                    help="keep piles already settled in --workdir with the same parameters")
    ap.add_argument("--from-data", default=None,
                    help="analyse stored piles (DIR/*.json + dumps) instead of running LAMMPS")
    ap.add_argument("--store", default=None,
                    help="copy the settled piles and the input template to this directory")
    ap.add_argument("--stiff-pile", action="store_true", help="stiff-pile O_v at the same I")
    ap.add_argument("--stiff-samples", type=int, default=3)
    ap.add_argument("--out", default=str(HERE / "figures"))
    ap.add_argument("--no-plot", action="store_true")
    a = ap.parse_args(argv)

    if a.from_data:
        prefixes = sorted(str(p)[:-5] for p in Path(a.from_data).glob("*.json"))
    else:
        if find_lammps() is None:
            print("no LAMMPS binary found (apt-get install lammps, or set $LAMMPS)")
            return 2
        work = Path(a.workdir or tempfile.mkdtemp(prefix="lammps_piles_"))
        prefixes = []
        for poly in a.poly:
            for seed in range(1, a.seeds + 1):
                for kn in a.kn:
                    p = work / f"pile_d{poly:g}_s{seed}_kn{kn:.0e}".replace("+", "")
                    want = {"kn": kn, "W": a.W, "nrow": a.nrow, "poly": poly, "seed": seed}
                    if a.reuse and Path(str(p) + ".json").is_file():
                        old = json.loads(Path(str(p) + ".json").read_text())
                        if all(old.get(k) == v for k, v in want.items()) and old["halted"]:
                            prefixes.append(str(p))
                            continue
                    par = settle(kn, p, W=a.W, nrow=a.nrow, poly=poly, seed=seed)
                    print(f"settled d={poly:g} kn={kn:g} seed={seed}: {par['steps']} steps, "
                          f"{par['lammps_seconds']:.1f} s", flush=True)
                    prefixes.append(str(p))
        if a.store:
            store_settled(a.store, TEMPLATE, prefixes)
    rows = []
    for p in prefixes:
        row = compare(read_settled(p, a.margin))
        row["pile"] = Path(p).name
        rows.append(row)
        print(f"kn={row['kn']:8.0e} N={row['n_free']} contacts DEM {row['n_dem_contacts']} "
              f"static {row['n_static_active']} ties {row['n_ties']} differ {row['n_differ']} "
              f"| force err {row['force_error']:.1e} tau {row['tau']:.1e} | O_v DEM "
              f"{row['O_v_dem']:.4f} static {row['O_v_static']:.4f} | I {row['I']:.3g}",
              flush=True)
    stiff = stiff_pile_reference(rows, a.stiff_samples) if a.stiff_pile else []
    for s in stiff:
        print(f"stiff pile d={s['poly']:g} H={s['H']} W={s['W']} I={s['I']:.3g}: "
              f"O_v {s['O_v_mean']:.4f}")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "lammps_piles.json"), "w") as fh:
        json.dump(dict(rows=rows, stiff_pile=stiff, margin=a.margin,
                       template=TEMPLATE.name), fh, indent=1)
    if not a.no_plot:
        plot(rows, stiff, os.path.join(a.out, "lammps_piles.png"))
    return 0 if all(r["same_contacts"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
