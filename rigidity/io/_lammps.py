"""Reading LAMMPS text dumps (the ``"lammps"`` format of :func:`rigidity.io.read_network`).

The format is documented in :mod:`rigidity.io.formats`; every malformed input raises
:class:`~rigidity.exceptions.InvalidNetworkError` naming the file and line.
"""

from __future__ import annotations

import numpy as np

from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError

from ._parse import _err, _number


def _lammps_blocks(path):
    """Split a dump into snapshots: lists of ``(item, header_line, [(line, text)])``."""
    snaps, block = [], None
    with open(path, encoding="utf-8") as f:
        for line, text in enumerate(f, start=1):
            s = text.strip()
            if s.startswith("ITEM:"):
                item = s[5:].strip()
                block = (item, line, [])
                new = item.upper() == "TIMESTEP" and any(
                    b[0].upper() == "TIMESTEP" for b in snaps[-1]) if snaps else True
                if new:
                    snaps.append([])
                snaps[-1].append(block)
            elif s:
                if block is None:
                    raise _err(path, f"expected 'ITEM: TIMESTEP'; got {s[:40]!r}", line)
                block[2].append((line, s))
    if not snaps:
        raise _err(path, "empty LAMMPS dump (no 'ITEM: TIMESTEP')")
    return snaps


def _one_int(path, block):
    item, hline, body = block
    if len(body) != 1:
        raise _err(path, f"'ITEM: {item}' must be followed by one integer", hline)
    line, text = body[0]
    try:
        return int(text)
    except ValueError:
        raise _err(path, f"'ITEM: {item}': {text!r} is not an integer", line) from None


def _snapshot_items(path, snap):
    items = {}
    for block in snap:
        key = block[0].split()[0].upper() if block[0] else ""
        key = {"NUMBER": "NUMBER OF ATOMS", "BOX": "BOX BOUNDS"}.get(key, key)
        items[key] = block
    first = snap[0]
    for need in ("TIMESTEP", "NUMBER OF ATOMS", "BOX BOUNDS", "ATOMS"):
        if need not in items:
            raise _err(path, f"snapshot lacks 'ITEM: {need}'", first[1])
    return items


def select_snapshot(path, snaps, timestep):
    """The items of the snapshot of ``timestep`` (None: the last) of the blocks ``snaps``."""
    if timestep is None:
        return _snapshot_items(path, snaps[-1])
    found = {}
    for snap in snaps:
        its = _snapshot_items(path, snap)
        found.setdefault(_one_int(path, its["TIMESTEP"]), its)
    if int(timestep) not in found:
        some = sorted(found)[:10]
        raise _err(path, f"no snapshot with timestep {timestep} (timesteps: {some}"
                         f"{' ...' if len(found) > 10 else ''})")
    return found[int(timestep)]


def read_atoms(path, timestep, extra=()):
    """Atoms of one snapshot of the dump ``path``, sorted by id.

    Returns a dict: ``positions`` (n, 2), ``radii`` (n,), ``box`` (as for
    :class:`~rigidity.Network`, or None), ``timestep``, ``ids`` (int, or
    None without an ``id`` column) and the columns named in ``extra`` that
    the dump has (float arrays).
    """
    snaps = _lammps_blocks(path)
    items = select_snapshot(path, snaps, timestep)
    step = _one_int(path, items["TIMESTEP"])
    n = _one_int(path, items["NUMBER OF ATOMS"])
    if n < 0:
        raise _err(path, f"negative number of atoms {n}", items["NUMBER OF ATOMS"][1])

    item, hline, body = items["BOX BOUNDS"]
    flags = item.split()[2:]
    if any(f in ("xy", "xz", "yz") for f in flags):
        raise _err(path, "triclinic boxes are not supported", hline)
    if len(body) < 2:
        raise _err(path, "'ITEM: BOX BOUNDS' needs a 'lo hi' line per axis", hline)
    lengths, lows = [], []
    for ax, (line, text) in enumerate(body[:2]):
        parts = text.split()
        if len(parts) != 2:
            raise _err(path, f"box bounds of axis {'xy'[ax]}: expected 'lo hi'; got {text!r}",
                       line)
        lo, hi = (_number(path, line, f"box {'xy'[ax]}", p) for p in parts)
        if not hi > lo:
            raise _err(path, f"box bounds of axis {'xy'[ax]}: hi {hi} <= lo {lo}", line)
        lengths.append(hi - lo)
        lows.append(lo)
    periodic = [ax < len(flags) and flags[ax].lower() == "pp" for ax in range(2)]
    box = [lengths[ax] if periodic[ax] else None for ax in range(2)]
    box = box if any(periodic) else None

    item, hline, body = items["ATOMS"]
    cols = [c.lower() for c in item.split()[1:]]
    if len(set(cols)) != len(cols):
        raise _err(path, f"repeated column name in 'ITEM: {item}'", hline)
    xy = next((p for p in (("x", "y"), ("xu", "yu"), ("xs", "ys")) if set(p) <= set(cols)), None)
    rcol = next((c for c in ("radius", "diameter") if c in cols), None)
    if xy is None or rcol is None:
        raise _err(path, f"'ITEM: {item}' needs columns x y (or xu yu, xs ys) and radius "
                         f"(or diameter); got {cols}", hline)
    if len(body) != n:
        raise _err(path, f"'ITEM: NUMBER OF ATOMS' says {n} atoms, 'ITEM: ATOMS' has "
                         f"{len(body)} lines", hline)
    use = [c for c in ("id",) + xy + (rcol, "z") + tuple(extra) if c in cols]
    where = [cols.index(c) for c in use]
    data = np.empty((n, len(use)))
    lines = np.empty(n, dtype=np.int64)
    for k, (line, text) in enumerate(body):
        parts = text.split()
        if len(parts) != len(cols):
            raise _err(path, f"{len(parts)} fields, the ATOMS header has {len(cols)}", line)
        lines[k] = line
        for q, (c, w) in enumerate(zip(use, where)):
            data[k, q] = _number(path, line, c, parts[w])
    col = {c: data[:, q] for q, c in enumerate(use)}
    ids = None
    if "id" in col:
        ids = col["id"]
        bad = ids != np.round(ids)
        if bad.any():
            raise _err(path, f"column 'id': {ids[bad][0]} is not an integer",
                       int(lines[bad][0]))
        order = np.argsort(ids, kind="stable")
        dup = np.flatnonzero(ids[order][1:] == ids[order][:-1])
        if dup.size:
            raise _err(path, f"column 'id': atom id {int(ids[order][dup[0]])} appears twice "
                             f"(lines {int(lines[order][dup[0]])} and "
                             f"{int(lines[order][dup[0] + 1])})", int(lines[order][dup[0] + 1]))
        col = {c: v[order] for c, v in col.items()}
        lines = lines[order]
        ids = col["id"].astype(np.int64)
    if "z" in col and n and np.ptp(col["z"]) > 0:
        k = int(np.flatnonzero(col["z"] != col["z"][0])[0])
        raise _err(path, f"column 'z': {col['z'][k]} differs from {col['z'][0]} on the first "
                         "atom; only 2D packings (constant z) are supported", int(lines[k]))
    pos = np.column_stack([col[xy[0]], col[xy[1]]])
    if xy[0] == "xs":
        pos = np.asarray(lows) + pos * np.asarray(lengths)
    rad = col[rcol] / (2.0 if rcol == "diameter" else 1.0)
    bad = rad <= 0
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise _err(path, f"column {rcol!r}: {col[rcol][k]} is not > 0", int(lines[k]))
    out = dict(positions=pos, radii=rad, box=box, timestep=step, ids=ids)
    out.update({c: col[c] for c in extra if c in col})
    return out


def read_lammps(path, margin, timestep):
    """Positions, contact bonds and box of one snapshot of the dump ``path``."""
    from rigidity.mechanics.contacts import disk_contacts

    at = read_atoms(path, timestep)
    pos, rad, box = at["positions"], at["radii"], at["box"]
    try:
        ends, _ = disk_contacts(pos, rad, margin=margin, box=box)
    except (InvalidNetworkError, InvalidNetworkTypeError) as e:
        raise type(e)(f"{path}: {e}") from None
    return pos, ends, box


def read_entries(path, timestep):
    """The ``ITEM: ENTRIES`` table of one snapshot of a ``dump local`` file.

    Returns ``(step, names, tokens, lines, hline)``: the snapshot's timestep,
    the lower-cased column names, the text fields (list of rows), the line
    of each row and of the header.
    """
    snaps = _lammps_blocks(path)
    if timestep is None:
        snap = snaps[-1]
    else:
        snap = None
        for s in snaps:
            step_block = next((b for b in s if b[0].upper() == "TIMESTEP"), None)
            if step_block is not None and _one_int(path, step_block) == int(timestep):
                snap = s
                break
        if snap is None:
            raise _err(path, f"no snapshot with timestep {timestep}")
    items = {}
    for block in snap:
        key = block[0].split()[0].upper() if block[0] else ""
        items[{"NUMBER": "NUMBER OF ENTRIES"}.get(key, key)] = block
    for need in ("TIMESTEP", "NUMBER OF ENTRIES", "ENTRIES"):
        if need not in items:
            raise _err(path, f"snapshot lacks 'ITEM: {need}' (a 'dump local' file)", snap[0][1])
    step = _one_int(path, items["TIMESTEP"])
    n = _one_int(path, items["NUMBER OF ENTRIES"])
    item, hline, body = items["ENTRIES"]
    names = [c.lower() for c in item.split()[1:]]
    if len(set(names)) != len(names):
        raise _err(path, f"repeated column name in 'ITEM: {item}'", hline)
    if len(body) != n:
        raise _err(path, f"'ITEM: NUMBER OF ENTRIES' says {n}, 'ITEM: ENTRIES' has "
                         f"{len(body)} lines", hline)
    tokens, lines = [], []
    for line, text in body:
        parts = text.split()
        if len(parts) != len(names):
            raise _err(path, f"{len(parts)} fields, the ENTRIES header has {len(names)}", line)
        tokens.append(parts)
        lines.append(line)
    return step, names, tokens, lines, hline
