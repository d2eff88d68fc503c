"""Hypothesis strategies that draw small networks for property tests.

Every strategy draws a :class:`Graph` ``(n_sites, bonds, pinned)``: the number
of sites, an int64 bond array of shape (m, 2) (no self-loop, no duplicate in
either orientation) and a sorted int64 array of pinned sites (possibly
empty).  It unpacks like a tuple::

    from hypothesis import given
    from .strategies import networks

    @given(networks(max_sites=10))
    def test_something(g):
        n_sites, bonds, pinned = g
        ...

Strategies
----------
:func:`gnp_graphs`
    Erdos-Renyi G(n, p), p itself drawn (empty to complete graphs).
:func:`henneberg_graphs`
    Laman (minimally rigid) graphs built by Henneberg type I (new site with
    two bonds) and type II (split a bond through a new site with a third
    bond) moves; with ``max_extra > 0``, extra random bonds on top make
    overconstrained networks.
:func:`diluted_triangular_lattices`
    Open L x L triangular lattices (L = 2..max_L) or the periodic L = 4 one,
    each bond kept with a drawn probability.
:func:`networks`
    Any of the above.
:func:`pinned_sites`
    A subset of the sites to pin (used by all of the above through their
    ``pinned`` argument: ``"never"``, ``"maybe"`` or ``"always"``).
:func:`budget`
    ``@settings(max_examples=budget(800))``: an example count scaled by the
    active hypothesis profile (x1 for the default 100 examples).
:func:`packings`
    A :class:`ContactProblem` from :func:`layered_packing`: a few layers of
    polydisperse disks on a pinned floor, with gravity.
:func:`elastic_problems`
    An :class:`ElasticProblem`: a Laman graph (plus extra bonds) at random
    generic positions, as a :class:`~rigidity.Network`, with stiffnesses,
    mismatches and loads that it can carry (see :func:`make_elastic_problem`).

Unless ``scramble=False``, site labels are permuted, bond orientations flipped
and the bond order shuffled (drawn, so hypothesis shrinks them too): a
construction order must not be a lucky order for the pebble game.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

from rigidity.lattices import triangular_lattice_bonds

__all__ = [
    "Graph",
    "pinned_sites",
    "gnp_graphs",
    "henneberg_graphs",
    "diluted_triangular_lattices",
    "networks",
    "budget",
    "ElasticProblem",
    "make_elastic_problem",
    "elastic_problems",
    "ContactProblem",
    "layered_packing",
    "packings",
]

_PINNED_MODES = ("never", "maybe", "always")


class Graph(NamedTuple):
    """A drawn network: site count, bonds (m, 2) and sorted pinned sites."""

    n_sites: int
    bonds: np.ndarray
    pinned: np.ndarray


def _as_bonds(bonds) -> np.ndarray:
    return np.asarray(list(bonds), dtype=np.int64).reshape(-1, 2)


@st.composite
def pinned_sites(draw, n_sites, pinned="maybe", max_pinned=4):
    """A sorted int64 array of distinct sites to pin.

    ``pinned``: ``"never"`` (always empty), ``"maybe"`` (empty half of the
    time) or ``"always"`` (at least one pinned site when ``n_sites >= 1``).
    At most ``max_pinned`` sites (None: any number).
    """
    if pinned not in _PINNED_MODES:
        raise ValueError(f"pinned must be one of {_PINNED_MODES}; got {pinned!r}")
    cap = n_sites if max_pinned is None else min(n_sites, max_pinned)
    if pinned == "never" or cap == 0:
        return np.zeros(0, dtype=np.int64)
    if pinned == "maybe" and not draw(st.booleans()):
        return np.zeros(0, dtype=np.int64)
    size = draw(st.integers(1, cap))
    sites = draw(st.lists(st.integers(0, n_sites - 1), min_size=size, max_size=size, unique=True))
    return np.array(sorted(sites), dtype=np.int64)


def _scramble(draw, n_sites, bonds):
    """Relabel sites, flip orientations and shuffle the bond order."""
    bonds = _as_bonds(bonds)
    m = bonds.shape[0]
    if n_sites > 1:
        perm = np.array(draw(st.permutations(range(n_sites))), dtype=np.int64)
        bonds = perm[bonds]
    if m > 1:
        order = draw(st.permutations(range(m)))
        bonds = bonds[np.array(order, dtype=np.int64)]
    if m:
        flip = np.array(draw(st.lists(st.booleans(), min_size=m, max_size=m)), dtype=bool)
        bonds[flip] = bonds[flip][:, ::-1]
    return np.ascontiguousarray(bonds)


def _finish(draw, n_sites, bonds, pinned, max_pinned, scramble):
    bonds = _scramble(draw, n_sites, bonds) if scramble else _as_bonds(bonds)
    pin = draw(pinned_sites(n_sites, pinned, max_pinned))
    return Graph(int(n_sites), bonds, pin)


@st.composite
def gnp_graphs(draw, min_sites=0, max_sites=12, pinned="never", max_pinned=4, scramble=True):
    """G(n, p) with n in [min_sites, max_sites] and p in {0, 0.01, ..., 1} drawn."""
    n = draw(st.integers(min_sites, max_sites))
    pct = draw(st.integers(0, 100))
    pairs = list(itertools.combinations(range(n), 2))
    keep = draw(st.lists(st.integers(0, 99), min_size=len(pairs), max_size=len(pairs)))
    bonds = [pq for pq, x in zip(pairs, keep) if x < pct]
    return _finish(draw, n, bonds, pinned, max_pinned, scramble)


@st.composite
def henneberg_graphs(
    draw, min_sites=2, max_sites=12, max_extra=0, pinned="never", max_pinned=4, scramble=True
):
    """A Laman graph on n in [max(2, min_sites), max_sites] sites from
    Henneberg moves, plus up to ``max_extra`` extra random bonds."""
    n = draw(st.integers(max(2, min_sites), max(2, max_sites)))
    bonds = [(0, 1)]
    for v in range(2, n):
        move = draw(st.sampled_from(("I", "II"))) if v >= 3 else "I"
        if move == "I":
            a, b = draw(st.lists(st.integers(0, v - 1), min_size=2, max_size=2, unique=True))
            bonds += [(a, v), (b, v)]
        else:
            i = draw(st.integers(0, len(bonds) - 1))
            a, b = bonds.pop(i)
            c = draw(st.sampled_from([x for x in range(v) if x != a and x != b]))
            bonds += [(a, v), (b, v), (c, v)]
    if max_extra:
        have = {tuple(sorted(e)) for e in bonds}
        free = [pq for pq in itertools.combinations(range(n), 2) if pq not in have]
        n_extra = draw(st.integers(0, min(max_extra, len(free))))
        if n_extra:
            extra = draw(
                st.lists(st.sampled_from(free), min_size=n_extra, max_size=n_extra, unique=True)
            )
            bonds += extra
    return _finish(draw, n, bonds, pinned, max_pinned, scramble)


@st.composite
def diluted_triangular_lattices(
    draw, max_L=5, periodic=None, pinned="never", max_pinned=4, scramble=True
):
    """A bond-diluted triangular lattice: open with L in [2, max_L], or the
    periodic L = 4 lattice (``periodic=None``: either); each bond kept with
    a drawn probability (``triangular_lattice_bonds`` gives the bonds)."""
    per = draw(st.booleans()) if periodic is None else bool(periodic)
    L = 4 if per else draw(st.integers(2, max_L))
    all_bonds = triangular_lattice_bonds(L, periodic=per)
    pct = draw(st.integers(0, 100))
    keep = draw(
        st.lists(st.integers(0, 99), min_size=len(all_bonds), max_size=len(all_bonds))
    )
    bonds = all_bonds[np.array(keep, dtype=np.int64) < pct] if len(all_bonds) else all_bonds
    return _finish(draw, L * L, bonds, pinned, max_pinned, scramble)


def networks(max_sites=12, pinned="maybe", max_pinned=4, lattices=True, scramble=True):
    """Random graphs, Laman graphs, Laman graphs with extra bonds and (with
    ``lattices``) small diluted triangular lattices.  Lattices may have up
    to 25 sites whatever ``max_sites`` is (L <= 5)."""
    opts = [
        gnp_graphs(0, max_sites, pinned, max_pinned, scramble),
        henneberg_graphs(2, max_sites, 0, pinned, max_pinned, scramble),
        henneberg_graphs(2, max_sites, 6, pinned, max_pinned, scramble),
    ]
    if lattices:
        opts.append(diluted_triangular_lattices(5, None, pinned, max_pinned, scramble))
    return st.one_of(opts)


def budget(n, base=100):
    """``n`` scaled by the active profile's ``max_examples`` (relative to
    ``base``), at least 1: a test's ``@settings(max_examples=budget(n))``
    runs n examples under a default profile, 5 n under one with 500, and
    n / 10 under one with 10 (e.g. for runs without JIT)."""
    return max(1, int(n) * settings.default.max_examples // base)


# ------------------------------------------------------------ elastic problems
class ElasticProblem(NamedTuple):
    """A network with stiffnesses (m,), mismatches (m,) and loads (n, 2)."""

    network: object
    stiffness: np.ndarray
    mismatch: np.ndarray
    loads: np.ndarray


def make_elastic_problem(n_sites, bonds, pinned, seed, mismatch_scale=0.01, load_scale=1.0):
    """Random generic positions and elastic data for a graph, from ``seed``.

    Positions uniform in the unit square, stiffnesses uniform in [0.5, 2],
    mismatches normal with standard deviation ``mismatch_scale`` and loads
    normal with standard deviation ``load_scale`` on the free sites (zero on
    pinned ones).  The loads are made carriable by a rigid graph: without
    pinned sites their net force and torque (about the centroid) are
    projected out; with one pinned site, their torque about it.
    """
    from rigidity.network import Network

    rng = np.random.default_rng(int(seed))
    bonds = _as_bonds(bonds)
    pinned = np.asarray(pinned, dtype=np.int64)
    pos = rng.random((n_sites, 2))
    m = bonds.shape[0]
    k = rng.uniform(0.5, 2.0, m)
    eps = mismatch_scale * rng.standard_normal(m)
    F = load_scale * rng.standard_normal((n_sites, 2))
    F[pinned] = 0.0
    free = np.ones(n_sites, dtype=bool)
    free[pinned] = False
    if pinned.size == 0:
        d = pos - pos.mean(axis=0)
        T = [np.tile([1.0, 0.0], n_sites), np.tile([0.0, 1.0], n_sites),
             np.stack([-d[:, 1], d[:, 0]], axis=1).reshape(-1)]
    elif pinned.size == 1:
        d = pos - pos[pinned[0]]
        T = [np.stack([-d[:, 1], d[:, 0]], axis=1).reshape(-1)]
    else:
        T = []
    if T:
        Q, _ = np.linalg.qr(np.stack(T, axis=1))
        f = F.reshape(-1)
        F = (f - Q @ (Q.T @ f)).reshape(n_sites, 2)
        F[pinned] = 0.0
    return ElasticProblem(Network(pos, bonds, pinned=pinned), k, eps, F)


@st.composite
def elastic_problems(draw, min_sites=3, max_sites=8, max_extra=3, pinned="maybe", max_pinned=3,
                     mismatch_scale=0.01, load_scale=1.0):
    """An :class:`ElasticProblem` on a Henneberg graph with up to
    ``max_extra`` extra bonds (so generically rigid; with one pinned site it
    keeps one floppy mode, the rotation about that site, and loads without
    torque about it), built by :func:`make_elastic_problem` from a drawn
    seed."""
    g = draw(henneberg_graphs(min_sites, max_sites, max_extra, pinned, max_pinned))
    seed = draw(st.integers(0, 2**32 - 1))
    return make_elastic_problem(g.n_sites, g.bonds, g.pinned, seed, mismatch_scale, load_scale)


# ------------------------------------------------------------ disk packings
class ContactProblem(NamedTuple):
    """A disk packing as a contact network: the :class:`~rigidity.Network` of
    candidate contacts, the radii (n,), the overlaps ``eps`` (m,) and loads
    (n, 2)."""

    network: object
    radii: np.ndarray
    mismatch: np.ndarray
    loads: np.ndarray


def layered_packing(n_layers, n_cols, seed=0, polydispersity=0.05, jitter=0.02, margin=0.2,
                    periodic=True, gapped=False):
    """A tiny deposition-like packing (deterministic for a given ``seed``).

    ``n_layers + 1`` rows of ``n_cols`` disks on a triangular arrangement of
    spacing 1 (row ``j`` at height ``j sqrt(3) / 2``, odd rows shifted by
    1/2); radii ``0.5 (1 + polydispersity U(-1, 1))``, centres moved by
    ``jitter`` times a standard normal.  Row 0 is the pinned floor.  The x
    axis is periodic with period ``n_cols`` (``periodic=True``, needs
    ``n_cols >= 3``), so every disk has two supports below; with
    ``periodic=False`` the first and last disk of every row are pinned too
    (side walls).  (The pebble game counts a periodic network as a finite
    framework, so its ``n_redundant`` is not the fixed-torus count: use open
    packings to test isostaticity by the pebble game.)  The candidate
    contacts are the pairs with a gap of at most ``margin``
    (:func:`~rigidity.disk_contacts`), except those between two floor
    disks; the loads are the weights ``-r^2`` of
    the free disks.  With ``gapped=True`` all radii are shrunk by a common
    factor until no pair overlaps (the closest pair keeps a relative gap of
    1e-3): the rigid limit then always exists (a disk wedged by overlaps
    between pinned walls has none).

    Examples
    --------
    >>> from rigidity.testing.strategies import layered_packing
    >>> p = layered_packing(2, 4, seed=1)
    >>> p.network.n_sites, p.network.pinned.tolist(), p.network.n_bonds
    (12, [0, 1, 2, 3], 24)
    """
    from rigidity.mechanics.contacts import disk_contacts
    from rigidity.network import Network

    if periodic and n_cols < 3:
        raise ValueError("a periodic layered packing needs n_cols >= 3")
    rng = np.random.default_rng(int(seed))
    rows = n_layers + 1
    j, i = np.divmod(np.arange(rows * n_cols), n_cols)
    pos = np.stack([i + 0.5 * (j % 2), j * np.sqrt(3) / 2], axis=1).astype(np.float64)
    pos += jitter * rng.standard_normal(pos.shape)
    radii = 0.5 * (1.0 + polydispersity * rng.uniform(-1.0, 1.0, pos.shape[0]))
    box = (float(n_cols), None) if periodic else None
    bonds, eps = disk_contacts(pos, radii, margin=margin, box=box)
    if gapped and bonds.shape[0]:
        rsum = radii[bonds[:, 0]] + radii[bonds[:, 1]]
        shrink = min(1.0, float(((rsum - eps) / rsum).min()) * (1 - 1e-3))
        radii = radii * shrink
        bonds, eps = disk_contacts(pos, radii, margin=margin, box=box)
    pinned = np.arange(n_cols)
    if not periodic:  # side walls: the first and last disk of every row
        pinned = np.unique(np.concatenate([pinned, np.flatnonzero((i == 0) | (i == n_cols - 1))]))
    pin = np.zeros(pos.shape[0], dtype=bool)
    pin[pinned] = True
    keep = ~(pin[bonds[:, 0]] & pin[bonds[:, 1]])  # ground-ground pairs belong to the ground
    bonds, eps = bonds[keep], eps[keep]
    F = np.zeros_like(pos)
    F[:, 1] = -radii ** 2
    F[pinned] = 0.0
    return ContactProblem(Network(pos, bonds, pinned=pinned, box=box), radii, eps, F)


@st.composite
def packings(draw, max_layers=3, max_cols=4, polydispersity=0.05, periodic=None):
    """A :class:`ContactProblem` from :func:`layered_packing` with 1 to
    ``max_layers`` layers of 3 to ``max_cols`` disks, a drawn seed and
    (unless ``periodic`` is given) a drawn periodic or walled box (walled
    ones ``gapped``)."""
    layers = draw(st.integers(1, max_layers))
    cols = draw(st.integers(3, max(3, max_cols)))
    seed = draw(st.integers(0, 2**32 - 1))
    if periodic is None:
        periodic = draw(st.booleans())
    return layered_packing(layers, cols, seed, polydispersity=polydispersity,
                           periodic=periodic, gapped=not periodic)
