"""Reading frictional LAMMPS packings: contacts, their forces, which ones slide.

:func:`read_frictional` reads two LAMMPS text dumps of one snapshot: the atoms
(``dump custom ... id x y radius``, as for :func:`rigidity.io.read_network`,
plus ``type`` for ``pinned_types=``) and the pairs (``dump local`` of
``compute pair/local`` and ``compute property/local patom1 patom2``) with each
pair's normal force ``F_n`` and tangential force, as ``|F_t|`` or as its
components.  It returns a :class:`FrictionalDump`: the
:class:`~rigidity.FrictionalNetwork` of the contacts, each contact sticking or
sliding, with the forces, the tolerance and the ties behind that decision.

Contacts: the listed pairs with a nonzero force (LAMMPS's granular pair
styles write exactly 0 for pairs in the neighbour list that do not overlap).

Sliding: a contact is fully mobilised when ``|F_t| >= mu |F_n|``.  The data
carry the forces only to their printed precision, and LAMMPS's Coulomb cap
(``F_t *= mu |F_n| / |F_t|`` in ``gran/hooke/history``) puts a mobilised
contact on the cone only up to a few roundings.  So with the *mobilisation*
``s = |F_t| - mu |F_n|`` and the tolerance

    ``tau = h(|F_t|) + mu h(F_n) + (CAP_ULPS * eps + rtol) (|F_t| + mu |F_n|)``

(``h``: half a unit in the last printed digit, the dump's significant digits
taken as the most any force field of the file shows; ``eps`` the double
precision unit roundoff 2^-52; ``rtol`` an extra relative allowance, default
0, e.g. for a DEM state that is static only to its settling tolerance), a
contact with ``s > tau`` slides, one with ``s < -tau`` sticks, and one with
``|s| <= tau`` is a **tie**: the data cannot tell.  Ties are counted,
flagged (:attr:`FrictionalDump.tie`) and decided by ``ties=``:
``"sliding"`` (default: a contact on the cone is mobilised, the field's
convention, and what LAMMPS's cap produces), ``"sticking"``, or ``"raise"``.
:meth:`FrictionalDump.network_with_ties` gives the other reading, so that a
result can be reported for both.

Pair columns (``columns=``, a mapping role -> column name of the
``ITEM: ENTRIES`` header): roles ``id1``, ``id2`` (atom ids), ``fn`` (signed
normal force, > 0 pushes) and either ``ft`` (``|F_t|``) or ``ftx``, ``fty``
(and optionally ``ftz``).  Default: columns literally named ``id1 id2 fn
ft`` (or ``ftx fty``), else the layout of ``examples/lammps/in.settle_frictional``
(:data:`TEMPLATE_COLUMNS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError
from rigidity.frictional import TOUCH_RTOL, FrictionalNetwork

from ._lammps import read_atoms, read_entries
from ._parse import _err, _number

__all__ = ["read_frictional", "FrictionalDump", "write_frictional_labels",
           "TEMPLATE_COLUMNS", "CAP_ULPS", "TIE_POLICIES", "FRICTIONAL_LABEL_COLUMNS"]

#: pair columns of ``examples/lammps/in.settle_frictional`` (``dump local ... index
#: c_ends[1] c_ends[2] c_pairs[1..5]`` with ``pair/local dist force p4 p1 p2``)
TEMPLATE_COLUMNS = {"id1": "c_ends[1]", "id2": "c_ends[2]", "fn": "c_pairs[2]",
                    "ft": "c_pairs[3]"}
#: allowance, in units of the roundoff 2^-52, for LAMMPS's cap (one division, one
#: product, the force magnitudes recomputed by ``single()``) and this comparison,
#: with a factor of about 2 to spare
CAP_ULPS = 16
#: how ties are decided (``ties=`` of :func:`read_frictional`)
TIE_POLICIES = ("sliding", "sticking", "raise")
#: columns of :func:`write_frictional_labels`
FRICTIONAL_LABEL_COLUMNS = ("contact", "i", "j", "sliding", "tie", "normal_independent",
                            "tangent_independent", "overconstrained", "cluster", "region")
_EPS = 2.0 ** -52


@dataclass(frozen=True, repr=False, eq=False)
class FrictionalDump:
    """A frictional packing read by :func:`read_frictional` (arrays read-only).

    Attributes
    ----------
    network : FrictionalNetwork
        Disks in atom id order, the contacts (pairs with a force), ``sliding``
        as decided (ties by :attr:`ties_as`), pinned disks, periodic box.
    normal_force, tangential_force : ndarray, shape (n_contacts,)
        ``F_n`` (signed, > 0 pushes) and ``|F_t|`` of each contact.
    mu : float or None
        Friction coefficient used (None: every contact sticking, no ties).
    mobilisation, tolerance : ndarray, shape (n_contacts,)
        ``s = |F_t| - mu |F_n|`` and its tolerance ``tau`` (NaN without ``mu``).
    tie : ndarray of bool
        ``|s| <= tau``: the data cannot tell sticking from sliding.
    ties_as : str
        How the ties were decided in :attr:`network`.
    digits : int
        Significant digits of the force fields (the most seen in the file).
    closest_call : float
        Smallest ``|s| / tau`` over the contacts that are not ties (inf if
        none, NaN without ``mu``): how far the nearest decided contact is from
        the tie band.
    timestep : int
    ids : ndarray of int
        Atom ids of the disks, ascending.
    n_pairs, n_tensile : int
        Listed pairs; contacts with ``F_n < 0``.
    """

    network: FrictionalNetwork
    normal_force: np.ndarray
    tangential_force: np.ndarray
    mu: float | None
    mobilisation: np.ndarray
    tolerance: np.ndarray
    tie: np.ndarray
    ties_as: str
    digits: int
    closest_call: float
    timestep: int
    ids: np.ndarray
    n_pairs: int
    n_tensile: int

    @property
    def n_ties(self) -> int:
        """Number of ties."""
        return int(self.tie.sum())

    @property
    def n_sliding(self) -> int:
        """Sliding contacts of :attr:`network` (ties included if ``ties_as == "sliding"``)."""
        return int(self.network.sliding.sum())

    def network_with_ties(self, as_) -> FrictionalNetwork:
        """The network with the ties decided as ``as_`` ("sliding" or "sticking")."""
        if as_ not in ("sliding", "sticking"):
            raise InvalidNetworkError(f"as_ must be 'sliding' or 'sticking'; got {as_!r}")
        net = self.network
        sl = np.array(net.sliding, dtype=bool)
        sl[self.tie] = as_ == "sliding"
        box = net.box
        if box is not None:
            box = [None if np.isnan(v) else float(v) for v in box]
        return FrictionalNetwork(net.positions, net.radii, net.contacts, sliding=sl,
                                 pinned=net.pinned, box=box, touch_rtol=net.touch_rtol)

    def __repr__(self):
        return (f"FrictionalDump(n_disks={self.network.n_disks}, "
                f"n_contacts={self.network.n_contacts}, n_sliding={self.n_sliding}, "
                f"n_ties={self.n_ties}, ties_as={self.ties_as!r}, mu={self.mu}, "
                f"digits={self.digits}, timestep={self.timestep})")


def _sig_digits(tok):
    t = tok.lstrip("+-").lower()
    mant = t.split("e")[0].replace(".", "").lstrip("0")
    return len(mant)


def _half_ulp(v, digits):
    """Half a unit in the last of ``digits`` significant digits of ``v`` (0 for 0)."""
    a = np.abs(v)
    out = np.zeros_like(a)
    nz = a > 0
    out[nz] = 0.5 * 10.0 ** (np.floor(np.log10(a[nz])) - digits + 1)
    return out


def _resolve_columns(path, names, columns, hline):
    if columns is not None:
        cols = {str(k).lower(): str(v).lower() for k, v in dict(columns).items()}
        unknown = set(cols) - {"id1", "id2", "fn", "ft", "ftx", "fty", "ftz"}
        if unknown:
            raise InvalidNetworkError(f"columns: unknown roles {sorted(unknown)} (roles: id1, "
                                      "id2, fn, and ft or ftx fty [ftz])")
    elif {"id1", "id2", "fn"} <= set(names) and ("ft" in names or {"ftx", "fty"} <= set(names)):
        cols = {r: r for r in ("id1", "id2", "fn", "ft", "ftx", "fty", "ftz") if r in names}
    else:
        cols = {k: v.lower() for k, v in TEMPLATE_COLUMNS.items()}
    need = ["id1", "id2", "fn"] + (["ft"] if "ft" in cols else ["ftx", "fty"])
    missing = [r for r in need if r not in cols]
    if missing:
        raise InvalidNetworkError(f"columns: roles {missing} not given (need id1, id2, fn, "
                                  "and ft or ftx fty)")
    absent = [f"{r}={cols[r]}" for r in cols if cols[r] not in names]
    if absent:
        raise _err(path, f"pair columns {absent} are not in the header {names}; pass "
                         "columns= (roles id1 id2 fn ft, or ftx fty)", hline)
    if "ft" in cols:
        cols = {r: cols[r] for r in ("id1", "id2", "fn", "ft")}
    return cols


def _default_pairs_path(path):
    p = Path(path)
    if p.suffix.lower() == ".dump":
        return p.with_suffix(".pairs.dump")
    return Path(str(p) + ".pairs")


def read_frictional(path, pairs=None, *, mu=None, timestep=None, columns=None, pinned=None,
                    pinned_types=None, rtol=0.0, ties="sliding") -> FrictionalDump:
    """Read a frictional packing from a LAMMPS atoms dump and pairs dump.

    Parameters
    ----------
    path : str or path-like
        Atoms dump (``id x y radius``, ``type`` for ``pinned_types``).
    pairs : str or path-like, optional
        Pairs ``dump local`` (default: ``path`` with ``.dump`` replaced by
        ``.pairs.dump``, else ``path + ".pairs"``).
    mu : float, optional
        Friction coefficient (>= 0).  None: every contact sticking.
    timestep : int, optional
        Snapshot of both dumps (default: the last of each, which must agree).
    columns : mapping, optional
        Role -> pair column name (see the module docstring).
    pinned : array_like of int or bool mask, optional
        Pinned disks (indices in atom id order).
    pinned_types : sequence of int, optional
        Pin the atoms of these types (combined with ``pinned``).
    rtol : float, default 0
        Extra relative tolerance of the sliding test.
    ties : {"sliding", "sticking", "raise"}, default "sliding"
        How contacts within the tolerance of the cone are decided.

    Returns
    -------
    FrictionalDump

    Raises
    ------
    InvalidNetworkError
        Malformed files (naming file and line), unknown atom ids, pairs whose
        disks are far from touching (relative gap > 0.25: wrong columns), bad
        ``mu``/``rtol``/``ties``, or ties with ``ties="raise"``.

    Notes
    -----
    Method and precision: see the module docstring; the decision is exact
    arithmetic on the printed numbers except within ``tau``.  The contacts'
    disks overlap by the DEM's elastic overlap, so the network's
    ``touch_rtol`` is 1.5 times the largest relative gap (at least
    :data:`~rigidity.frictional.TOUCH_RTOL`); the decomposition uses the
    contact geometry as given (see :func:`rigidity.decompose_frictional`).
    Cost: linear in the file size (pure-Python parsing; timings in
    ``docs/frictional_packings.md``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> head = "ITEM: TIMESTEP\\n0\\nITEM: NUMBER OF {}\\n{}\\nITEM: BOX BOUNDS ff ff pp\\n"
    >>> box = "-2 4\\n-2 4\\n-0.5 0.5\\n"
    >>> atoms = "ITEM: ATOMS id x y radius\\n1 0 0 1\\n2 2 0 1\\n3 1 1.75 1\\n"
    >>> _ = (d / "p.dump").write_text(head.format("ATOMS", 3) + box + atoms)
    >>> ent = "ITEM: ENTRIES id1 id2 fn ft\\n1 2 1.0 0.5\\n1 3 2.0 0.25\\n2 3 0 0\\n"
    >>> _ = (d / "p.pairs.dump").write_text(head.format("ENTRIES", 3) + box + ent)
    >>> fd = read_frictional(d / "p.dump", mu=0.5)
    >>> fd.network.contacts.tolist(), fd.network.sliding.tolist(), fd.n_ties
    ([[0, 1], [0, 2]], [True, False], 1)
    """
    if ties not in TIE_POLICIES:
        raise InvalidNetworkError(f"ties must be one of {TIE_POLICIES}; got {ties!r}")
    if mu is not None:
        if isinstance(mu, bool) or not isinstance(mu, (int, float, np.integer, np.floating)):
            raise InvalidNetworkTypeError(f"mu must be a number; got {type(mu).__name__}")
        mu = float(mu)
        if not (math.isfinite(mu) and mu >= 0):
            raise InvalidNetworkError(f"mu must be finite and >= 0; got {mu!r}")
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.integer, np.floating)):
        raise InvalidNetworkTypeError(f"rtol must be a number; got {type(rtol).__name__}")
    rtol = float(rtol)
    if not (math.isfinite(rtol) and rtol >= 0):
        raise InvalidNetworkError(f"rtol must be finite and >= 0; got {rtol!r}")
    path = Path(path)
    pairs = _default_pairs_path(path) if pairs is None else Path(pairs)
    for p in (path, pairs):
        if not p.is_file():
            raise InvalidNetworkError(f"{p}: no such file")

    at = read_atoms(path, timestep, extra=("type",))
    if at["ids"] is None:
        raise _err(path, "the atoms dump needs an 'id' column to match the pairs")
    ids = at["ids"]
    n = ids.shape[0]
    step, names, tokens, lines, hline = read_entries(pairs, timestep)
    if step != at["timestep"]:
        raise _err(pairs, f"timestep {step} differs from the atoms dump's {at['timestep']}")
    cols = _resolve_columns(pairs, names, columns, hline)
    where = {r: names.index(c) for r, c in cols.items()}
    m0 = len(tokens)
    vals = {r: np.array([_number(pairs, ln, cols[r], row[where[r]])
                         for row, ln in zip(tokens, lines)], dtype=float).reshape(m0)
            for r in cols}
    force_roles = [r for r in cols if r not in ("id1", "id2")]
    digits = max((_sig_digits(row[where[r]]) for row in tokens for r in force_roles
                  if float(row[where[r]]) != 0.0), default=17)
    if "ft" in cols:
        ft = vals["ft"]
        if (ft < 0).any():
            k = int(np.flatnonzero(ft < 0)[0])
            raise _err(pairs, f"column {cols['ft']!r} (|F_t|): {ft[k]} < 0", lines[k])
        h_ft = _half_ulp(ft, digits)
    else:
        comps = [vals[r] for r in ("ftx", "fty", "ftz") if r in vals]
        ft = np.sqrt(sum(c * c for c in comps))
        h_ft = sum(_half_ulp(c, digits) for c in comps) + _EPS * ft
    fn = vals["fn"]
    on = (fn != 0) | (ft != 0)
    index = {int(v): k for k, v in enumerate(ids.tolist())}
    ends = np.empty((int(on.sum()), 2), dtype=np.int64)
    for q, k in enumerate(np.flatnonzero(on).tolist()):
        for s, r in enumerate(("id1", "id2")):
            v = vals[r][k]
            if v != round(v) or int(v) not in index:
                raise _err(pairs, f"column {cols[r]!r}: atom id {v:g} is not in {path}",
                           lines[k])
            ends[q, s] = index[int(v)]
    fn, ft, h_ft, cline = fn[on], ft[on], h_ft[on], np.asarray(lines, dtype=np.int64)[on]
    pos, rad, box = at["positions"], at["radii"], at["box"]
    if ends.shape[0]:
        d = pos[ends[:, 1]] - pos[ends[:, 0]]
        for ax in range(2):
            if box is not None and box[ax] is not None:
                d[:, ax] -= np.round(d[:, ax] / box[ax]) * box[ax]
        rs = rad[ends[:, 0]] + rad[ends[:, 1]]
        rel = np.abs(np.hypot(d[:, 0], d[:, 1]) - rs) / rs
        if rel.max() > 0.25:
            k = int(np.argmax(rel))
            raise _err(pairs, f"pair {ends[k].tolist()} has a force but a relative gap "
                              f"{rel[k]:.3g} (> 0.25): wrong columns or radii?", int(cline[k]))
        touch = max(TOUCH_RTOL, 1.5 * float(rel.max()))
    else:
        touch = TOUCH_RTOL
    pin = np.zeros(n, dtype=bool)
    if pinned_types is not None:
        if "type" not in at:
            raise _err(path, "pinned_types needs a 'type' column in the atoms dump")
        pin |= np.isin(at["type"], np.asarray(list(pinned_types), dtype=float))
    if pinned is not None:
        pa = np.asarray(pinned)
        if pa.dtype == np.bool_:
            if pa.shape != (n,):
                raise InvalidNetworkError(f"pinned mask must have shape ({n},); got {pa.shape}")
            pin |= pa
        else:
            from rigidity._validation import validate_pinned

            pin[validate_pinned(pa, n)] = True
    m = ends.shape[0]
    if mu is None:
        s = tau = np.full(m, np.nan)
        tie = np.zeros(m, dtype=bool)
        sliding = np.zeros(m, dtype=bool)
        closest = float("nan")
    else:
        afn = np.abs(fn)
        s = ft - mu * afn
        tau = h_ft + mu * _half_ulp(fn, digits) + (CAP_ULPS * _EPS + rtol) * (ft + mu * afn)
        tie = np.abs(s) <= tau
        if ties == "raise" and tie.any():
            k = int(np.flatnonzero(tie)[0])
            raise _err(pairs, f"{int(tie.sum())} contacts are ties of the sliding test "
                              f"(|F_t| - mu |F_n| within tau), the first: |F_t| = {ft[k]!r}, "
                              f"F_n = {fn[k]!r}; pass ties='sliding' or 'sticking'",
                       int(cline[k]))
        sliding = (s > tau) | (tie & (ties == "sliding"))
        ratio = np.abs(s[~tie]) / np.where(tau[~tie] > 0, tau[~tie], np.inf)
        closest = float(ratio.min()) if ratio.size else float("inf")
    bx = None if box is None else list(box)
    try:
        net = FrictionalNetwork(pos, rad, ends, sliding=sliding, pinned=np.flatnonzero(pin),
                                box=bx, touch_rtol=touch)
    except (InvalidNetworkError, InvalidNetworkTypeError) as e:
        raise type(e)(f"{pairs}: {e}") from None
    return FrictionalDump(
        network=net, normal_force=_ro(fn.copy()), tangential_force=_ro(ft.copy()), mu=mu,
        mobilisation=_ro(np.asarray(s, dtype=float).copy()),
        tolerance=_ro(np.asarray(tau, dtype=float).copy()), tie=_ro(tie.copy()),
        ties_as=("sliding" if ties == "raise" else ties), digits=int(digits),
        closest_call=closest, timestep=int(step), ids=_ro(ids.copy()), n_pairs=m0,
        n_tensile=int((fn < 0).sum()))


def write_frictional_labels(path, decomposition, dump) -> None:
    """Write per-contact labels of a frictional decomposition as CSV (or NPZ).

    Columns :data:`FRICTIONAL_LABEL_COLUMNS` (booleans as 0/1; ``cluster``:
    the rigid cluster of both ends or -1; ``region``: overconstrained region
    or -1).  ``dump`` is the :class:`FrictionalDump` (or a
    :class:`~rigidity.FrictionalNetwork`) that was decomposed.
    """
    import csv

    net = dump.network if isinstance(dump, FrictionalDump) else dump
    tie = dump.tie if isinstance(dump, FrictionalDump) else np.zeros(net.n_contacts, bool)
    if decomposition.n_contacts != net.n_contacts:
        raise InvalidNetworkError(f"decomposition has {decomposition.n_contacts} contacts, the "
                                  f"network {net.n_contacts}")
    c = net.contacts
    arrs = {"contact": np.arange(net.n_contacts), "i": c[:, 0], "j": c[:, 1],
            "sliding": net.sliding, "tie": tie,
            "normal_independent": decomposition.normal_independent,
            "tangent_independent": decomposition.tangent_independent,
            "overconstrained": decomposition.overconstrained,
            "cluster": decomposition.contact_cluster, "region": decomposition.contact_region}
    arrs = {k: np.asarray(v).astype(np.int64) for k, v in arrs.items()}
    if str(path).lower().endswith(".npz"):
        np.savez(path, **arrs)
        return
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(FRICTIONAL_LABEL_COLUMNS)
        w.writerows(zip(*(arrs[k].tolist() for k in FRICTIONAL_LABEL_COLUMNS)))
