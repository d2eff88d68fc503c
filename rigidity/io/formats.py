"""Reading a user's contact network from a file; writing per-bond labels.

Three input formats (chosen by ``format=`` or by the file name):

``"npz"`` (``*.npz``)
    :func:`numpy.savez` arrays ``positions`` (float, shape (n, 2)) and
    ``bonds`` (int, shape (m, 2)), optional ``pinned`` (site indices or a
    boolean mask) and ``box`` (one or two lengths; NaN: an open axis).
    Other arrays are ignored.
``"csv"`` (``*.csv``)
    Two files with a header row, columns found by name (order free, other
    columns ignored; blank lines and lines starting with ``#`` skipped):
    the *positions* file, ``x,y`` and optionally ``pinned`` (0/1), one row
    per site (site ``k`` is the ``k``-th data row), and the *bonds* file
    (``bonds=``), ``i,j``: 0-based site indices.  A comment line
    ``# box: LX LY`` in the positions file (``none`` for an open axis) makes
    the network periodic.
``"lammps"`` (``*.dump``, ``*.lammpstrj``, ``*.lammps``, ``dump.*``, or any
file whose first line starts with ``ITEM:``)
    A LAMMPS text dump (``dump ... custom ... id x y radius``): blocks
    ``ITEM: TIMESTEP``, ``ITEM: NUMBER OF ATOMS``, ``ITEM: BOX BOUNDS``
    (``pp``: periodic axis) and ``ITEM: ATOMS`` with named columns:
    ``x y`` (or ``xu yu``, or scaled ``xs ys``), ``radius`` (or
    ``diameter``), optional ``id`` (sites are sorted by it) and ``z`` (must
    be constant: the packing is 2D).  The last snapshot is used, or the one
    of ``timestep=``.  The bonds are the disk contacts, pairs with
    ``R_i + R_j - |x_i - x_j| >= -margin`` (:func:`rigidity.disk_contacts`,
    minimum image along periodic axes).

Every malformed input raises :class:`~rigidity.exceptions.InvalidNetworkError`
naming the file, and for text files the line and column.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.network import Network

from ._lammps import read_lammps
from ._parse import _err, _index, _number

__all__ = ["read_network", "write_network", "write_labels", "read_labels", "guess_format",
           "FORMATS"]

#: input formats of :func:`read_network`
FORMATS = ("npz", "csv", "lammps")
LABEL_COLUMNS = ("bond", "i", "j", "independent", "overconstrained", "cluster", "region")
_LAMMPS_SUFFIXES = (".dump", ".lammpstrj", ".lammps")


def guess_format(path) -> str:
    """Return the format of ``path`` from its name (or its first line).

    Examples
    --------
    >>> guess_format("pile.npz"), guess_format("sites.csv"), guess_format("dump.pile")
    ('npz', 'csv', 'lammps')
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".npz":
        return "npz"
    if suffix == ".csv":
        return "csv"
    if suffix in _LAMMPS_SUFFIXES or p.name.lower().startswith("dump."):
        return "lammps"
    try:
        with open(p, encoding="utf-8", errors="replace") as f:
            if f.readline().startswith("ITEM:"):
                return "lammps"
    except OSError:
        pass
    raise InvalidNetworkError(
        f"{path}: cannot tell the format from the name; pass format= one of {FORMATS}"
    )


def read_network(path, *, format=None, margin=0.0, pinned=None, bonds=None, timestep=None,
                 box=None) -> Network:
    """Read a network from an NPZ, CSV or LAMMPS dump file (see :mod:`rigidity.io.formats`).

    Parameters
    ----------
    path : str or path-like
        The file (for CSV: the positions file).
    format : {"npz", "csv", "lammps"}, optional
        Default: from the file name.
    margin : float, default 0.0
        LAMMPS only: largest gap of a pair counted as a contact.
    pinned : array_like of int or bool mask, optional
        Pinned sites; replaces any pinned sites given in the file.
    bonds : str or path-like
        CSV only (and required there): the bonds file, columns ``i,j``.
    timestep : int, optional
        LAMMPS only: the snapshot to read (default: the last).
    box : optional
        CSV only: periodic box, as for :class:`~rigidity.Network`
        (overrides a ``# box:`` line).

    Returns
    -------
    Network

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from rigidity import Network
    >>> from rigidity.io.formats import read_network, write_network
    >>> d = tempfile.mkdtemp()
    >>> net = Network([[0, 0], [1, 0], [0.5, 0.8]], [[0, 1], [1, 2], [2, 0]], pinned=[0])
    >>> write_network(os.path.join(d, "t.npz"), net)
    >>> read_network(os.path.join(d, "t.npz"))
    Network(n_sites=3, n_bonds=3, n_pinned=1, box=None)
    """
    fmt = guess_format(path) if format is None else str(format).lower()
    if fmt not in FORMATS:
        raise InvalidNetworkError(f"format must be one of {FORMATS}; got {format!r}")
    if fmt != "lammps" and (margin != 0.0 or timestep is not None):
        raise InvalidNetworkError(
            f"{path}: margin and timestep apply only to LAMMPS dumps (format {fmt!r})")
    if fmt != "csv" and (bonds is not None or box is not None):
        raise InvalidNetworkError(
            f"{path}: bonds= and box= apply only to CSV input (format {fmt!r})")
    if not Path(path).is_file():
        raise InvalidNetworkError(f"{path}: no such file")
    if fmt == "npz":
        pos, ends, pin, bx = _read_npz(path)
    elif fmt == "csv":
        pos, ends, pin, bx = _read_csv(path, bonds)
        if box is not None:
            bx = box
    else:

        pos, ends, bx = read_lammps(path, margin, timestep)
        pin = None
    if pinned is not None:
        pin = pinned
    try:
        return Network(pos, ends, pinned=pin, box=bx)
    except (InvalidNetworkError, InvalidNetworkTypeError) as e:
        raise type(e)(f"{path}: {e}") from None


# ------------------------------------------------------------------ NPZ
def _read_npz(path):
    try:
        data = np.load(path, allow_pickle=False)
    except Exception as e:  # zipfile / format errors
        raise _err(path, f"not a readable NPZ file ({e})") from None
    with data:
        names = set(data.files)
        for need in ("positions", "bonds"):
            if need not in names:
                raise _err(path, f"no {need!r} array (arrays found: {sorted(names)})")
        try:
            arrs = {k: data[k] for k in ("positions", "bonds", "pinned", "box") if k in names}
        except ValueError as e:  # object arrays need pickle
            raise _err(path, f"unreadable array ({e})") from None
    bx = arrs.get("box")
    if bx is not None:
        bx = [None if math.isnan(v) else float(v) for v in np.atleast_1d(bx).astype(float)]
    return arrs["positions"], arrs["bonds"], arrs.get("pinned"), bx


# ------------------------------------------------------------------ CSV
def _csv_rows(path, need, optional=()):
    """Return the data rows ``[(line, {column: text})]`` of a CSV file with a
    header holding the columns ``need``, and its ``[(line, text)]`` comments."""
    comments, rows, header, hline = [], [], None, None
    with open(path, newline="", encoding="utf-8") as f:
        for line, rec in enumerate(csv.reader(f), start=1):
            if not rec or all(not c.strip() for c in rec):
                continue
            if rec[0].lstrip().startswith("#"):
                comments.append((line, ",".join(rec)))
                continue
            if header is None:
                header, hline = [c.strip().lower() for c in rec], line
                missing = [c for c in need if c not in header]
                if missing:
                    raise _err(path, f"header {rec} lacks column(s) {missing} "
                                     f"(need {list(need)}, optional {list(optional)})", hline)
                continue
            if len(rec) != len(header):
                raise _err(path, f"{len(rec)} fields, the header has {len(header)}", line)
            rows.append((line, dict(zip(header, (c.strip() for c in rec)))))
    if header is None:
        raise _err(path, f"empty file: no header row (need columns {list(need)})")
    return rows, comments


def _read_csv(path, bonds_path):
    if bonds_path is None:
        raise InvalidNetworkError(
            f"{path}: CSV input needs a bonds file with columns i,j "
            "(bonds= / --bonds)")
    rows, comments = _csv_rows(path, ("x", "y"), ("pinned",))
    pos = np.array([[_number(path, ln, c, r[c]) for c in ("x", "y")] for ln, r in rows],
                   dtype=float).reshape(-1, 2)
    pin = None
    if rows and "pinned" in rows[0][1]:
        flags = {"0": False, "1": True, "false": False, "true": True}
        mask = []
        for ln, r in rows:
            t = r["pinned"].lower()
            if t not in flags:
                raise _err(path, f"column 'pinned': {r['pinned']!r} is not 0/1/true/false", ln)
            mask.append(flags[t])
        pin = np.array(mask, dtype=bool)
    bx = None
    for ln, text in comments:
        body = text.lstrip()[1:].strip()
        if body.lower().startswith("box:"):
            parts = body[4:].replace(",", " ").split()
            if len(parts) not in (1, 2):
                raise _err(path, f"'# box:' needs one or two lengths; got {parts}", ln)
            bx = [None if p.lower() == "none" else _number(path, ln, "box", p) for p in parts]
    n = pos.shape[0]
    brows, _ = _csv_rows(bonds_path, ("i", "j"))
    ends = np.array([[_index(bonds_path, ln, c, r[c], n) for c in ("i", "j")]
                     for ln, r in brows], dtype=np.int64).reshape(-1, 2)
    for (ln, _), (a, b) in zip(brows, ends.tolist()):
        if a == b:
            raise _err(bonds_path, f"bond joins site {a} to itself", ln)
    return pos, ends, pin, bx


# ------------------------------------------------------------------ writing
def write_network(path, network, *, bonds=None) -> None:
    """Write a :class:`~rigidity.Network` as NPZ (``*.npz``) or CSV.

    For CSV, ``path`` gets the positions (``x,y,pinned``, and a ``# box:``
    line when periodic) and ``bonds`` (required) the bonds (``i,j``), in the
    layout :func:`read_network` reads.  Coordinates are written exactly
    (shortest round-trip repr).
    """
    if not isinstance(network, Network):
        raise InvalidNetworkTypeError(
            f"network must be a rigidity.Network; got {type(network).__name__}")
    if str(path).lower().endswith(".npz"):
        arrs = dict(positions=network.positions, bonds=network.bonds, pinned=network.pinned)
        if network.box is not None:
            arrs["box"] = network.box
        np.savez(path, **arrs)
        return
    if bonds is None:
        raise InvalidNetworkError("writing CSV needs a bonds= path for the i,j file")
    pin = network.is_pinned
    with open(path, "w", newline="", encoding="utf-8") as f:
        if network.box is not None:
            f.write("# box: " + " ".join("none" if math.isnan(v) else repr(float(v))
                                        for v in network.box) + "\n")
        w = csv.writer(f)
        w.writerow(["x", "y", "pinned"])
        for (x, y), p in zip(network.positions.tolist(), pin.tolist()):
            w.writerow([repr(x), repr(y), int(p)])
    with open(bonds, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["i", "j"])
        w.writerows(network.bonds.tolist())


def _label_arrays(decomposition, network):
    ends = network.bonds if isinstance(network, Network) else np.asarray(network)
    if ends.ndim != 2 or ends.shape[1] != 2 or ends.shape[0] != decomposition.n_bonds:
        raise InvalidNetworkError(
            f"decomposition has {decomposition.n_bonds} bonds; the network's bonds have "
            f"shape {ends.shape}")
    return {
        "bond": np.arange(ends.shape[0], dtype=np.int64),
        "i": ends[:, 0].astype(np.int64), "j": ends[:, 1].astype(np.int64),
        "independent": np.asarray(decomposition.independent, dtype=bool),
        "overconstrained": np.asarray(decomposition.overconstrained, dtype=bool),
        "cluster": np.asarray(decomposition.bond_cluster, dtype=np.int64),
        "region": np.asarray(decomposition.bond_region, dtype=np.int64),
    }


def write_labels(path, decomposition, network) -> None:
    """Write per-bond labels of a :class:`~rigidity.Decomposition`.

    Columns ``bond,i,j,independent,overconstrained,cluster,region``
    (booleans as 0/1; ``region`` is -1 off the overconstrained regions), as
    a CSV file, or as NPZ arrays of those names when ``path`` ends in ``.npz``.

    Parameters
    ----------
    path : str or path-like
    decomposition : Decomposition
    network : Network or array_like, shape (n_bonds, 2)
        The decomposed network (or its bonds), for the ``i,j`` columns.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from rigidity import Network, decompose
    >>> from rigidity.io.formats import read_labels, write_labels
    >>> net = Network([[0, 0], [1, 0], [0.5, 0.8]], [[0, 1], [1, 2], [2, 0]])
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "labels.csv"
    >>> write_labels(p, decompose(net), net)
    >>> print(p.read_text().splitlines()[1])
    0,0,1,1,0,0,-1
    >>> read_labels(p)["cluster"].tolist()
    [0, 0, 0]
    """
    arrs = _label_arrays(decomposition, network)
    if str(path).lower().endswith(".npz"):
        np.savez(path, **arrs)
        return
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(LABEL_COLUMNS)
        w.writerows(zip(*(arrs[c].astype(np.int64).tolist() for c in LABEL_COLUMNS)))


def read_labels(path) -> dict:
    """Read a file of :func:`write_labels`: a dict column name -> ndarray
    (``independent`` and ``overconstrained`` boolean, the others int)."""
    if str(path).lower().endswith(".npz"):
        with np.load(path, allow_pickle=False) as d:
            out = {c: d[c] for c in d.files}
    else:
        rows, _ = _csv_rows(path, LABEL_COLUMNS)
        out = {}
        for c in LABEL_COLUMNS:
            vals = []
            for ln, r in rows:
                try:
                    vals.append(int(r[c]))
                except ValueError:
                    raise _err(path, f"column {c!r}: {r[c]!r} is not an integer", ln) from None
            out[c] = np.array(vals, dtype=np.int64)
    missing = [c for c in LABEL_COLUMNS if c not in out]
    if missing:
        raise _err(path, f"labels file lacks {missing}")
    for c in ("independent", "overconstrained"):
        out[c] = out[c].astype(bool)
    return out
