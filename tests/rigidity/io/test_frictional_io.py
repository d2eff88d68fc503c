"""rigidity.io.read_frictional and ``rigidity decompose FILE --frictional``: the
stored LAMMPS frictional piles (tests/data/lammps_frictional, settled by
examples/frictional_pile.py), the sliding test's tie band, bad input, the CLI."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import naive
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigidity import FrictionalNetwork, decompose, plain_33_count
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.io import read_frictional, read_network
from rigidity.io.frictional import CAP_ULPS, FRICTIONAL_LABEL_COLUMNS

DATA = Path(__file__).resolve().parents[2] / "data" / "lammps_frictional"
PILES = sorted(p.name[:-5] for p in DATA.glob("*.json"))
EPS = 2.0 ** -52


def _raw_pairs(prefix):
    """The pairs table of a stored pile parsed independently (template layout)."""
    lines = Path(str(prefix) + ".pairs.dump").read_text().splitlines()
    h = next(k for k, s in enumerate(lines) if s.startswith("ITEM: ENTRIES"))
    return np.array([s.split() for s in lines[h + 1:]], dtype=float)


def test_stored_piles_exist():
    assert len(PILES) >= 2


@pytest.mark.parametrize("pile", PILES)
def test_reader_on_stored_piles(pile):
    """Contacts = the pairs with a force (also the overlapping pairs found from the
    geometry alone); forces as printed; floor pinned; the sliding decision follows
    its stated rule exactly; the exact rank equals the SVD oracle's both ways."""
    prefix = DATA / pile
    fd = read_frictional(str(prefix) + ".dump", mu=0.5, pinned_types=[2])
    net = fd.network
    raw = _raw_pairs(prefix)
    on = raw[:, 4] != 0
    assert net.n_contacts == int(on.sum()) and fd.n_pairs == raw.shape[0]
    ids = fd.ids.tolist()
    pairs = {(ids.index(int(a)), ids.index(int(b))) for a, b in raw[on][:, 1:3]}
    assert {tuple(c) for c in net.contacts.tolist()} == pairs
    assert np.array_equal(fd.normal_force, raw[on][:, 4])
    assert np.array_equal(fd.tangential_force, raw[on][:, 5])
    # the geometric contacts (overlap >= 0) of the frictionless reader, floor pairs dropped
    geo = read_network(str(prefix) + ".dump")
    pin = set(net.pinned.tolist())
    geo_pairs = {tuple(sorted(b)) for b in geo.bonds.tolist() if not set(b) <= pin}
    assert geo_pairs == {tuple(sorted(c)) for c in pairs}
    assert net.pinned.size == sum(1 for s in Path(str(prefix) + ".dump").read_text()
                                  .splitlines()[9:] if s.split()[1] == "2")
    s = fd.tangential_force - 0.5 * np.abs(fd.normal_force)
    assert np.array_equal(fd.tie, np.abs(s) <= fd.tolerance)
    assert np.array_equal(net.sliding, (s > fd.tolerance) | fd.tie)
    assert fd.digits == 17 and fd.n_tensile == 0
    assert fd.closest_call > 1
    for as_ in ("sliding", "sticking"):
        fn = fd.network_with_ties(as_)
        rank = naive.fr_svd(fn.positions, fn.radii, fn.contacts, fn.sliding, fn.pinned)[0]
        d = decompose(fn)
        assert d.rank == rank
        assert plain_33_count(fn)["rank"] >= d.rank          # the field's count: never lower


def test_tilt_mobilises_contacts_and_ties_bound_the_rank():
    """The tilted piles have contacts on the Coulomb cone (ties of the data); the
    untilted one has none.  Reading ties as sticking never lowers the rank."""
    for pile in PILES:
        fd = read_frictional(DATA / (pile + ".dump"), mu=0.5, pinned_types=[2])
        if "tilt0_" in pile:
            assert fd.n_ties == 0
        else:
            assert fd.n_ties > 0
        lo = decompose(fd.network_with_ties("sliding"))
        hi = decompose(fd.network_with_ties("sticking"))
        assert lo.rank <= hi.rank and lo.n_constraints <= hi.n_constraints


def test_ties_grow_with_rtol_and_policies():
    pile = next(p for p in PILES if "tilt20" in p)
    path = DATA / (pile + ".dump")
    prev = None
    for rtol in (0.0, 1e-12, 1e-9, 1e-3, 0.1):
        fd = read_frictional(path, mu=0.5, pinned_types=[2], rtol=rtol)
        if prev is not None:
            assert (prev.tie <= fd.tie).all()
        prev = fd
    st_ = read_frictional(path, mu=0.5, pinned_types=[2], ties="sticking")
    sl = read_frictional(path, mu=0.5, pinned_types=[2])
    assert st_.n_ties == sl.n_ties > 0
    assert np.array_equal(st_.network.sliding, sl.network.sliding & ~sl.tie)
    assert np.array_equal(sl.network_with_ties("sticking").sliding, st_.network.sliding)
    with pytest.raises(InvalidNetworkError, match="ties of the sliding test"):
        read_frictional(path, mu=0.5, ties="raise")
    none = read_frictional(path, pinned_types=[2])
    assert none.mu is None and not none.network.sliding.any() and none.n_ties == 0


# ------------------------------------------------------------------ tie band, synthetic
_HEAD = "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF {what}\n{n}\nITEM: BOX BOUNDS ff ff pp\n" \
        "-3 5\n-3 5\n-0.5 0.5\n"


def _write(tmp, rows, fmt="{:.17g}", step=0, header="id1 id2 fn ft"):
    """Two disks of radius 1 at distance 2 (atoms 1, 2) and the pair rows (fn, ft)."""
    atoms = "ITEM: ATOMS id x y radius\n1 0 0 1\n2 2 0 1\n"
    (tmp / "p.dump").write_text(_HEAD.format(step=step, what="ATOMS", n=2) + atoms)
    body = "".join(f"1 2 {fmt.format(fn)} {fmt.format(ft)}\n" for fn, ft in rows)
    (tmp / "p.pairs.dump").write_text(_HEAD.format(step=step, what="ENTRIES", n=len(rows))
                                      + f"ITEM: ENTRIES {header}\n" + body)
    return tmp / "p.dump"


@pytest.mark.parametrize("k, expect", [(0, "tie"), (4, "tie"), (-4, "tie"),
                                       (4 * CAP_ULPS, "stick"), (-4 * CAP_ULPS, "slide")])
def test_tie_band_full_precision(tmp_path, k, expect):
    """%.17g data: |F_t| = mu F_n (1 - k eps) is a tie within about CAP_ULPS
    roundings, decided outside."""
    fn, mu = 3.7, 0.5
    ft = mu * fn * (1 - k * EPS)
    fd = read_frictional(_write(tmp_path, [(fn, ft)]), mu=mu)
    assert fd.digits == 17
    got = "tie" if fd.tie[0] else ("slide" if fd.network.sliding[0] else "stick")
    assert got == expect


def test_tie_band_six_digits(tmp_path):
    """%g data (6 digits, trailing zeros dropped): the band is half a unit of the
    6th digit of each force, not of the shortest token."""
    p = _write(tmp_path, [(1.0, 0.500001)], fmt="{:g}")
    fd = read_frictional(p, mu=0.5)
    # "1" and "0.500001": 6 digits seen, h(1) = 5e-6, h(0.500001) = 5e-7
    assert fd.digits == 6 and fd.tie[0]
    assert math.isclose(fd.tolerance[0], 5e-7 + 0.5 * 5e-6 + CAP_ULPS * EPS * (1.000001),
                        rel_tol=1e-9)
    fd = read_frictional(_write(tmp_path, [(1.0, 0.490001)], fmt="{:g}"), mu=0.5)
    assert fd.digits == 6 and not fd.tie[0] and not fd.network.sliding[0]
    # a file that shows only 2 digits is read as 2-digit data: the band widens (conservative)
    fd = read_frictional(_write(tmp_path, [(1.0, 0.49)], fmt="{:g}"), mu=0.5)
    assert fd.digits == 2 and fd.tie[0]


@settings(max_examples=60)
@given(fn=st.floats(1e-6, 1e6), ratio=st.floats(0.0, 1.5), mu=st.floats(0.05, 2.0),
       rtol=st.sampled_from([0.0, 1e-9, 1e-3]))
def test_sliding_rule_property(tmp_path_factory, fn, ratio, mu, rtol):
    """On any printed pair: tie iff | |F_t| - mu F_n | <= tau, sliding iff beyond
    the band or a tie (default policy), tau >= the stated roundoff allowance."""
    ft = ratio * mu * fn
    tmp = tmp_path_factory.mktemp("p")
    fd = read_frictional(_write(tmp, [(fn, ft)]), mu=mu, rtol=rtol)
    fn_r, ft_r = fd.normal_force[0], fd.tangential_force[0]
    s = ft_r - mu * fn_r
    tau = fd.tolerance[0]
    assert tau >= (CAP_ULPS * EPS + rtol) * (ft_r + mu * fn_r)
    assert bool(fd.tie[0]) == (abs(s) <= tau)
    assert bool(fd.network.sliding[0]) == (s > tau or abs(s) <= tau)
    if abs(ratio - 1) > 1e-6 + 4 * rtol:
        assert not fd.tie[0]


def test_component_columns_and_named_mapping(tmp_path):
    p = _write(tmp_path, [(2.0, 1.0)], header="id1 id2 fn ftx")
    text = (tmp_path / "p.pairs.dump").read_text().replace("id1 id2 fn ftx", "a b c d e")
    (tmp_path / "p.pairs.dump").write_text(text.replace("1 2 2 1\n", "1 2 2 0.6 0.8\n"))
    fd = read_frictional(p, mu=0.5, columns={"id1": "a", "id2": "b", "fn": "c",
                                             "ftx": "d", "fty": "e"})
    assert fd.tangential_force[0] == pytest.approx(1.0) and fd.tie[0]
    with pytest.raises(InvalidNetworkError, match="not in the header"):
        read_frictional(p, mu=0.5)


@pytest.mark.parametrize("edit, match", [
    (lambda a, p: (a, p.replace("1 2 3.5", "1 7 3.5")), "atom id 7"),
    (lambda a, p: (a, p.replace("ITEM: TIMESTEP\n0", "ITEM: TIMESTEP\n5")), "timestep 5"),
    (lambda a, p: (a, p.replace("1 2 3.5 1\n", "1 2 3.5 -1\n")), "< 0"),
    (lambda a, p: (a, p.replace("1 2 3.5 1\n", "1 2 x 1\n")), "not a number"),
    (lambda a, p: (a.replace("2 2 0 1", "2 9 0 1"), p), "relative gap"),
    (lambda a, p: (a.replace("ATOMS id x", "ATOMS idx x"), p), "'id' column"),
])
def test_bad_input_raises(tmp_path, edit, match):
    p = _write(tmp_path, [(3.5, 1.0)])
    a, q = edit((tmp_path / "p.dump").read_text(), (tmp_path / "p.pairs.dump").read_text())
    (tmp_path / "p.dump").write_text(a)
    (tmp_path / "p.pairs.dump").write_text(q)
    with pytest.raises(InvalidNetworkError, match=match):
        read_frictional(p, mu=0.5)


def test_bad_arguments_raise(tmp_path):
    p = _write(tmp_path, [(3.5, 1.0)])
    for kw, exc in [({"mu": -1}, InvalidNetworkError), ({"mu": float("nan")}, InvalidNetworkError),
                    ({"mu": "0.5"}, InvalidNetworkTypeError), ({"rtol": -1e-3},
                                                                InvalidNetworkError),
                    ({"ties": "maybe"}, InvalidNetworkError)]:
        with pytest.raises(exc):
            read_frictional(p, **kw)
    with pytest.raises(InvalidNetworkError, match="no such file"):
        read_frictional(p, tmp_path / "nope.dump", mu=0.5)


# ------------------------------------------------------------------ CLI
def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "rigidity", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def test_cli_frictional(tmp_path):
    pile = next(p for p in PILES if "tilt20" in p)
    dump = DATA / (pile + ".dump")
    out = tmp_path / "l.csv"
    r = _cli("decompose", dump, "--frictional", "--mu", 0.5, "--pinned-types", 2, "--out", out)
    assert r.returncode == 0, r.stderr
    fd = read_frictional(dump, mu=0.5, pinned_types=[2])
    d = decompose(fd.network)
    other = decompose(fd.network_with_ties("sticking"))
    assert f"exact: {d!r}" in r.stdout
    assert f"{fd.n_ties} ties" in r.stdout
    assert f"ties read as sticking: rank {other.rank}, redundant {other.n_redundant}" in r.stdout
    assert "plain (3, 3) count: rank" in r.stdout
    lines = out.read_text().splitlines()
    assert lines[0].split(",") == list(FRICTIONAL_LABEL_COLUMNS)
    rows = np.array([[int(v) for v in s.split(",")] for s in lines[1:]])
    assert rows.shape[0] == fd.network.n_contacts
    assert np.array_equal(rows[:, 3].astype(bool), fd.network.sliding)
    assert np.array_equal(rows[:, 4].astype(bool), fd.tie)
    assert np.array_equal(rows[:, 8], d.contact_cluster)
    # --pinned-below gives the same pinned floor here (floor at y = 0, free disks above)
    r2 = _cli("decompose", dump, "--frictional", "--mu", 0.5, "--pinned-below", 0.25,
              "--out", tmp_path / "m.csv")
    assert r2.returncode == 0 and f"exact: {d!r}" in r2.stdout


def test_cli_frictional_errors(tmp_path):
    pile = PILES[0]
    dump = DATA / (pile + ".dump")
    r = _cli("decompose", dump, "--mu", 0.5)
    assert r.returncode == 2 and "needs --frictional" in r.stderr
    r = _cli("decompose", dump, "--frictional", "--torus")
    assert r.returncode == 2
    r = _cli("decompose", dump, "--frictional", "--pairs", tmp_path / "none.dump")
    assert r.returncode == 2 and "no such file" in r.stderr
    r = _cli("decompose", dump, "--frictional", "--mu", -1, "--out", tmp_path / "x.csv")
    assert r.returncode == 2 and "mu must be" in r.stderr


def test_write_labels_on_plain_network(tmp_path):
    from rigidity.io import write_frictional_labels

    h = math.sqrt(3.0)
    fn = FrictionalNetwork([[0, 0], [2, 0], [1, h]], [1, 1, 1], [[0, 1], [1, 2], [2, 0]])
    write_frictional_labels(tmp_path / "l.npz", decompose(fn), fn)
    with np.load(tmp_path / "l.npz") as z:
        assert z["cluster"].tolist() == [0, 0, 0] and not z["tie"].any()
