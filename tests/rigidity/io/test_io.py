"""rigidity.io.formats (read_network / write_network / write_labels) and
``rigidity decompose FILE``."""

import subprocess
import sys

import numpy as np
import pytest

from rigidity import InvalidNetworkError, Network, decompose, triangular_lattice
from rigidity.io.formats import guess_format, read_labels, read_network, write_labels, write_network


def _same(a, b):
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.bonds, b.bonds)
    assert np.array_equal(a.pinned, b.pinned)
    if a.box is None:
        assert b.box is None
    else:
        assert np.array_equal(a.box, b.box, equal_nan=True)


def _networks():
    rng = np.random.default_rng(3)
    lat = triangular_lattice(6, 0.8, seed=2)
    pos = lat.positions + rng.normal(scale=1e-3, size=lat.positions.shape) / 3.0
    yield Network(pos, lat.bonds, pinned=[0, 5, 7], box=lat.box)
    yield Network(pos, lat.bonds, box=[lat.box[0], None])
    yield Network([[0.1, 0.2], [1.0 / 3.0, 0.0], [0.5, 0.8]], [[0, 1], [1, 2], [2, 0]])
    yield Network(np.zeros((0, 2)), np.zeros((0, 2), dtype=np.int64))


@pytest.mark.parametrize("net", list(_networks()), ids=["periodic", "half-open", "tri", "empty"])
def test_round_trip_npz_csv(net, tmp_path):
    write_network(tmp_path / "n.npz", net)
    _same(net, read_network(tmp_path / "n.npz"))
    write_network(tmp_path / "n.csv", net, bonds=tmp_path / "b.csv")
    _same(net, read_network(tmp_path / "n.csv", bonds=tmp_path / "b.csv"))
    back = read_network(tmp_path / "n.csv", bonds=tmp_path / "b.csv", pinned=[1],
                        format="CSV") if net.n_sites > 1 else None
    if back is not None:
        assert back.pinned.tolist() == [1]           # pinned= replaces the file's


def test_csv_hand_written(tmp_path):
    (tmp_path / "s.csv").write_text("# my sites\n  y , x,radius\n0,0,1\n\n0,1,1\n0.8,0.5,1\n")
    (tmp_path / "b.csv").write_text("j,i\n1,0\n2,1\n0,2\n")
    net = read_network(tmp_path / "s.csv", bonds=tmp_path / "b.csv")
    assert net.positions.tolist() == [[0, 0], [1, 0], [0.5, 0.8]]
    assert net.bonds.tolist() == [[0, 1], [1, 2], [2, 0]] and net.box is None


@pytest.mark.parametrize("ext", ["csv", "npz"])
def test_labels_round_trip(ext, tmp_path):
    net = triangular_lattice(16, 0.66, seed=0)
    dec = decompose(net)
    assert dec.n_regions >= 1 and dec.n_clusters > 1   # labels are not trivial
    write_labels(tmp_path / f"l.{ext}", dec, net)
    lab = read_labels(tmp_path / f"l.{ext}")
    assert lab["bond"].tolist() == list(range(net.n_bonds))
    assert np.array_equal(np.column_stack([lab["i"], lab["j"]]), net.bonds)
    assert np.array_equal(lab["independent"], dec.independent)
    assert np.array_equal(lab["overconstrained"], dec.overconstrained)
    assert np.array_equal(lab["cluster"], dec.bond_cluster)
    assert np.array_equal(lab["region"], dec.bond_region)
    with pytest.raises(InvalidNetworkError, match="bonds"):
        write_labels(tmp_path / "x.csv", dec, net.bonds[:-1])


# ------------------------------------------------------------------ LAMMPS
def _disks(n, L, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(0, L, size=(n, 2)), rng.uniform(0.4, 0.7, size=n)


def _brute(pos, rad, margin, box):
    out = []
    for i in range(len(pos)):
        for j in range(i + 1, len(pos)):
            d = pos[j] - pos[i]
            for ax in range(2):
                if box is not None and box[ax] is not None:
                    d[ax] -= box[ax] * round(d[ax] / box[ax])
            if rad[i] + rad[j] - np.hypot(*d) >= -margin:
                out.append([i, j])
    return sorted(out)


def _dump(snapshots, flags="pp pp pp", cols="id type x y z radius", lo=(0.0, 0.0)):
    """Text of a dump; snapshots: list of (timestep, pos, rad, L, order)."""
    text = []
    for ts, pos, rad, L, order in snapshots:
        text += ["ITEM: TIMESTEP", str(ts), "ITEM: NUMBER OF ATOMS", str(len(pos)),
                 f"ITEM: BOX BOUNDS {flags}", f"{lo[0]} {lo[0] + L}", f"{lo[1]} {lo[1] + L}",
                 "-0.5 0.5", f"ITEM: ATOMS {cols}"]
        for k in order:
            x, y, r = (float(v) for v in (pos[k, 0], pos[k, 1], rad[k]))
            val = {"id": str(k + 1), "type": "1", "x": repr(x), "y": repr(y),
                   "z": "0.0", "radius": repr(r), "diameter": repr(2 * r),
                   "xs": repr((x - lo[0]) / L), "ys": repr((y - lo[1]) / L), "vx": "0.5"}
            text.append(" ".join(val[c] for c in cols.split()))
    return "\n".join(text) + "\n"


@pytest.mark.parametrize("flags, periodic", [("pp pp pp", (True, True)),
                                             ("ff ff ff", (False, False)),
                                             ("pp fs pp", (True, False))])
@pytest.mark.parametrize("margin", [0.0, 0.15])
def test_lammps_contacts_equal_brute_force(flags, periodic, margin, tmp_path):
    L = 8.0
    pos, rad = _disks(60, L, seed=7)
    order = np.random.default_rng(1).permutation(60)         # ids out of order
    other = _disks(60, L, seed=8)
    path = tmp_path / "pack.lammpstrj"
    path.write_text(_dump([(0, *other, L, range(60)), (500, pos, rad, L, order)], flags=flags))
    box = [L if p else None for p in periodic]
    net = read_network(path, margin=margin)
    want = _brute(pos, rad, margin, box)
    assert len(want) > 20
    assert net.bonds.tolist() == want
    assert np.array_equal(net.positions, pos)
    if any(periodic):
        assert np.array_equal(net.box, [L if p else np.nan for p in periodic], equal_nan=True)
        wrapping = _brute(pos, rad, margin, None)
        assert want != wrapping                      # the periodic case matters
    else:
        assert net.box is None
    first = read_network(path, margin=margin, timestep=0)
    assert first.bonds.tolist() == _brute(*other, margin, box)


def test_lammps_column_variants(tmp_path):
    L = 6.0
    pos, rad = _disks(30, L, seed=2)
    want = _brute(pos, rad, 0.0, [L, L])
    for cols, lo in (("x y radius", (0.0, 0.0)), ("vx id diameter y x type", (0.0, 0.0)),
                     ("id xs ys radius", (-1.0, 2.0))):
        p = tmp_path / "dump.pile"                   # LAMMPS-style name: format from it
        p.write_text(_dump([(3, pos + lo, rad, L, range(30))], cols=cols, lo=lo))
        net = read_network(p)
        assert net.bonds.tolist() == want, cols
        assert np.allclose(net.positions, pos + lo, rtol=0, atol=1e-12)


def _lammps_lines(tmp_path, edit):
    pos, rad = _disks(5, 4.0, seed=0)
    lines = _dump([(10, pos, rad, 4.0, range(5))], flags="ff ff ff").splitlines()
    edit(lines)
    p = tmp_path / "bad.dump"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.__setitem__(10, "2 1 1.0 abc 0.0 0.5"), r"bad.dump:11: column 'y': 'abc'"),
    (lambda s: s.__setitem__(10, "2 1 1.0 nan 0.0 0.5"), r"bad.dump:11: column 'y'.*not finite"),
    (lambda s: s.__setitem__(10, "2 1 1.0 1.0 0.0"), r"bad.dump:11: 5 fields"),
    (lambda s: s.__setitem__(10, "2 1 1.0 1.0 0.3 0.5"), r"bad.dump:11: column 'z'.*2D"),
    (lambda s: s.__setitem__(10, "1 1 1.0 1.0 0.0 0.5"), r"bad.dump:11: .*atom id 1 appears"),
    (lambda s: s.__setitem__(10, "2 1 1.0 1.0 0.0 -0.5"), r"bad.dump:11: column 'radius'"),
    (lambda s: s.__setitem__(8, "ITEM: ATOMS id type x y z"), r"bad.dump:9: .*radius"),
    (lambda s: s.__setitem__(3, "6"), r"bad.dump:9: .*says 6 atoms.* 5 lines"),
    (lambda s: s.__setitem__(1, "ten"), r"bad.dump:2: .*'ten' is not an integer"),
    (lambda s: s.__setitem__(5, "0 -1"), r"bad.dump:6: .*hi -1.0 <= lo 0.0"),
    (lambda s: s.__delitem__(slice(2, 4)), r"bad.dump:1: .*NUMBER OF ATOMS"),
    (lambda s: s.insert(0, "garbage"), r"bad.dump:1: expected 'ITEM: TIMESTEP'"),
])
def test_lammps_malformed(edit, match, tmp_path):
    with pytest.raises(InvalidNetworkError, match=match):
        read_network(_lammps_lines(tmp_path, edit))


def test_lammps_timestep_and_options(tmp_path):
    p = _lammps_lines(tmp_path, lambda s: None)
    assert read_network(p, timestep=10).n_sites == 5
    with pytest.raises(InvalidNetworkError, match=r"no snapshot with timestep 11 .*\[10\]"):
        read_network(p, timestep=11)
    with pytest.raises(InvalidNetworkError, match="only to LAMMPS"):
        read_network(tmp_path / "x.npz", margin=0.1)
    with pytest.raises(InvalidNetworkError, match="only to CSV"):
        read_network(p, bonds="b.csv")


# ------------------------------------------------------------------ CSV / NPZ errors
@pytest.mark.parametrize("sites, bonds, match", [
    ("x,y\n0,0\n1,zz\n", "i,j\n0,1\n", r"s.csv:3: column 'y': 'zz' is not a number"),
    ("x,y\n0,0\n1,inf\n", "i,j\n0,1\n", r"s.csv:3: column 'y'.*not finite"),
    ("x,z\n0,0\n1,0\n", "i,j\n0,1\n", r"s.csv:1: .*lacks column\(s\) \['y'\]"),
    ("x,y\n0,0\n1,0,3\n", "i,j\n0,1\n", r"s.csv:3: 3 fields, the header has 2"),
    ("x,y,pinned\n0,0,yes\n1,0,0\n", "i,j\n0,1\n", r"s.csv:2: column 'pinned'"),
    ("# box: 3 4 5\nx,y\n0,0\n", "i,j\n", r"s.csv:1: '# box:' needs one or two"),
    ("", "i,j\n", r"s.csv: empty file"),
    ("x,y\n0,0\n1,0\n", "i,j\n0,1\n1,2\n", r"b.csv:3: column 'j': site 2 out of range \[0, 2\)"),
    ("x,y\n0,0\n1,0\n", "i,j\n0,1.5\n", r"b.csv:2: column 'j': '1.5' is not an integer"),
    ("x,y\n0,0\n1,0\n", "i,j\n1,1\n", r"b.csv:2: bond joins site 1 to itself"),
    ("x,y\n0,0\n1,0\n", "i,j\n0,1\n1,0\n", r"s.csv: duplicate bond"),
    ("x,y\n0,0\n0,0\n", "i,j\n0,1\n", r"s.csv: bond 0 .* zero length"),
])
def test_csv_malformed(sites, bonds, match, tmp_path):
    (tmp_path / "s.csv").write_text(sites)
    (tmp_path / "b.csv").write_text(bonds)
    with pytest.raises(InvalidNetworkError, match=match):
        read_network(tmp_path / "s.csv", bonds=tmp_path / "b.csv")


def test_csv_needs_bonds_and_npz_errors(tmp_path):
    (tmp_path / "s.csv").write_text("x,y\n0,0\n")
    with pytest.raises(InvalidNetworkError, match="needs a bonds file"):
        read_network(tmp_path / "s.csv")
    np.savez(tmp_path / "a.npz", position=np.zeros((2, 2)), bonds=[[0, 1]])
    with pytest.raises(InvalidNetworkError, match=r"a.npz: no 'positions' array .*'position'"):
        read_network(tmp_path / "a.npz")
    np.savez(tmp_path / "b.npz", positions=np.zeros((2, 3)), bonds=[[0, 1]])
    with pytest.raises(InvalidNetworkError, match=r"b.npz: positions must have shape"):
        read_network(tmp_path / "b.npz")
    np.savez(tmp_path / "c.npz", positions=[[0, 0], [np.nan, 1]], bonds=[[0, 1]])
    with pytest.raises(InvalidNetworkError, match=r"c.npz: positions must be finite; site 1"):
        read_network(tmp_path / "c.npz")
    (tmp_path / "d.npz").write_text("not a zip")
    with pytest.raises(InvalidNetworkError, match="d.npz: not a readable NPZ"):
        read_network(tmp_path / "d.npz")
    with pytest.raises(InvalidNetworkError, match="no such file"):
        read_network(tmp_path / "missing.npz")
    (tmp_path / "w.txt").write_text("hello\n")
    with pytest.raises(InvalidNetworkError, match="cannot tell the format"):
        guess_format(tmp_path / "w.txt")
    (tmp_path / "w.txt").write_text("ITEM: TIMESTEP\n0\n")
    assert guess_format(tmp_path / "w.txt") == "lammps"


# ------------------------------------------------------------------ CLI
def _cli(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "rigidity", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def test_cli_decompose_npz(tmp_path):
    net = triangular_lattice(16, 0.66, seed=0)
    write_network(tmp_path / "net.npz", net)
    r = _cli("decompose", tmp_path / "net.npz", "--out", tmp_path / "labels.csv")
    assert r.returncode == 0, r.stderr
    dec = decompose(net)
    assert dec.summary() in r.stdout
    lab = read_labels(tmp_path / "labels.csv")
    assert np.array_equal(lab["cluster"], dec.bond_cluster)
    assert np.array_equal(lab["region"], dec.bond_region)
    assert np.array_equal(lab["independent"], dec.independent)


def test_cli_decompose_lammps_pinned_and_errors(tmp_path):
    L = 8.0
    pos, rad = _disks(60, L, seed=7)
    (tmp_path / "p.dump").write_text(_dump([(0, pos, rad, L, range(60))], flags="pp ff pp"))
    r = _cli("decompose", tmp_path / "p.dump", "--pinned-below", 1.0, "--margin", 0.1)
    assert r.returncode == 0, r.stderr
    net = Network(pos, _brute(pos, rad, 0.1, [L, None]), pinned=pos[:, 1] < 1.0, box=[L, None])
    assert net.pinned.size > 0
    assert decompose(net).summary() in r.stdout
    lab = read_labels(tmp_path / "p.labels.csv")               # default output name
    assert np.array_equal(np.column_stack([lab["i"], lab["j"]]), net.bonds)
    r = _cli("decompose", tmp_path / "p.dump", "--pinned", "0,3", "--out", tmp_path / "o.npz")
    assert r.returncode == 0 and "(pinned 2)" in r.stdout
    (tmp_path / "s.csv").write_text("x,y\n0,0\n1,zz\n")
    r = _cli("decompose", tmp_path / "s.csv", "--bonds", tmp_path / "s.csv")
    assert r.returncode == 2 and "s.csv:3: column 'y'" in r.stderr
    r = _cli("decompose", tmp_path / "p.dump", "--pinned", "0,x")
    assert r.returncode == 2 and "--pinned" in r.stderr


def test_cli_default_and_lattice_still_work():
    r = _cli("lattice", "-L", 16)
    assert r.returncode == 0, r.stderr
    assert "triangular lattice L=16" in r.stdout and "rigid clusters" in r.stdout
    r = _cli(timeout=120)                      # no arguments: the built-in L = 256 lattice
    assert r.returncode == 0, r.stderr
    assert "L=256, p=0.66, seed=0" in r.stdout and "network is" in r.stdout


def test_cli_decompose_torus(tmp_path):
    """``rigidity decompose FILE --torus``: the fixed-torus count of a periodic
    LAMMPS dump, equal to decompose(net, torus=True); open bounds are refused."""
    L = 8.0
    pos, rad = _disks(70, L, seed=3)
    (tmp_path / "t.dump").write_text(_dump([(0, pos, rad, L, range(70))], flags="pp pp pp"))
    r = _cli("decompose", tmp_path / "t.dump", "--margin", 0.2, "--torus")
    assert r.returncode == 0, r.stderr
    net = Network(pos, _brute(pos, rad, 0.2, [L, L]), box=[L, L])
    t = decompose(net, torus=True)
    assert repr(t) in r.stdout and "clusters wrapping the torus" in r.stdout
    lab = read_labels(tmp_path / "t.labels.csv")
    assert np.array_equal(lab["independent"], t.independent)
    assert np.array_equal(lab["cluster"], t.bond_cluster)
    (tmp_path / "o.dump").write_text(_dump([(0, pos, rad, L, range(70))], flags="ff ff ff"))
    r = _cli("decompose", tmp_path / "o.dump", "--torus")
    assert r.returncode == 2 and "box" in r.stderr
