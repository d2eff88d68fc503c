"""Rigidity of frictional disk packings.

A :class:`FrictionalNetwork` is a packing of disks in contact: each contact
is *sticking* (the contact points may not slip: a normal and a tangential
constraint) or *sliding* (fully mobilised friction: the normal constraint
only).  Each free disk has three degrees of freedom (two translations and a
rotation); pinned disks are one immobile ground.  The frictional rigidity
matrix has, per contact i-j with unit normal ``n`` (from i to j) and tangent
``t = perp(n)``, the row ``n.(u_j - u_i)`` and, if sticking, the row
``t.(u_j - u_i) - r_i th_i - r_j th_j``; pinned disks lose their columns.

:func:`decompose_frictional` (also reached through :func:`rigidity.decompose`)
returns its rank, degrees of freedom, redundant constraints, rigid clusters
(disks moving as one rigid body, rotation included) and overconstrained
contacts, computed by exact linear algebra (see its Notes for what is exact
and what is only verified).  :func:`plain_33_count` is the count the field
uses (a (3, 3) pebble game on a multigraph), kept for comparison: it is not
exact for disks.

What is proven, what is only verified
-------------------------------------
Proven (elementary linear algebra):

* The polynomial rows used by :func:`decompose_frictional` are the
  unit-vector rows times ``|d|`` and ``|d|^2`` when ``|d| = r_i + r_j``, so
  they have the same rank.  For any centres they keep the three rigid
  motions and the gear modes (a bipartite sticking piece with fixed centres
  and ``th_i = +-c / r_i``) as exact null vectors.
* A rank mod p is never above the rational rank (a lower bound).
* The count of issue 16 is an upper bound: rows spanned by a disk set X
  vanish on the 3 rigid motions of X and on one gear mode per bipartite
  piece of the sticking graph on X, so ``rank F[X] <= 3|X| - 3 - beta_F(X)``.
  The plain (3, 3) count, ``3|X| - 3``, is a weaker upper bound.  It is
  never too low for this reason.

Only verified, not proven:

* That the count is exact (the upper bound is reached), with pinned disks
  contracted to one ground vertex that is never bipartite
  (``tests/naive.py::fr_count_rank``).  It matched the SVD rank on
  1140 random touching packings of 4-10 disks and on the gear rings
  m = 3..8, plus the property test ``test_count_rule_...``.  The packings
  mixed two-contact growth and three-contact (Apollonius) placements, with
  sliding fractions 0.2-0.8; 570 of them had a pinned floor.
* That :func:`decompose_frictional` equals the SVD oracle in rank, rigid
  clusters and overconstrained contacts.  It did on 684 packings of 5-60
  disks (growth with or without a pinned floor, Apollonius placements,
  rings), plus the property tests.  On those the plain (3, 3) count was
  right on only 279 of 684.

Not done: a near-linear combinatorial algorithm for the count, i.e. a pebble
game with parity.  The count gives this criterion, derived but neither
implemented nor tested.  Add the normals first: they form the (2, 3)
bar-joint game on the centres, and the tight sets are its rigid clusters.
Next add a frame basis of the sticking graph (spanning trees plus one odd
cycle per piece): each of its tangents is independent and no tight set
changes.  A remaining tangent i-j is then independent iff it is not in the
frame (even-cycle matroid) closure of the accepted tangents inside the
largest tight set containing i and j.  The difficulty is updating the tight
sets after such a tangent is accepted.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np

from rigidity._validation import (
    validate_bonds,
    validate_box,
    validate_disks,
    validate_pinned,
)
from rigidity.arrays import readonly as _ro
from rigidity.exceptions import InvalidNetworkError, InvalidNetworkTypeError

from ._linalg import (
    _random_prime,
    _regions,
    _solve_mod_p,
)

__all__ = [
    "TOUCH_RTOL",
    "FrictionalDecomposition",
    "FrictionalNetwork",
    "decompose_frictional",
]

#: default tolerance of the touching test: a contact must satisfy
#: ``| |x_j - x_i| - r_i - r_j | <= TOUCH_RTOL * (r_i + r_j)``
TOUCH_RTOL = 1e-6
#: number of random primes at which the rank is computed (the largest is kept)
N_PRIMES = 2


class FrictionalNetwork:
    """Disks in contact, each contact sticking or sliding.

    Parameters
    ----------
    positions : array_like of float, shape (n, 2)
        Disk centres; finite.
    radii : array_like of float, shape (n,)
        Disk radii; finite and > 0.
    contacts : array_like of int, shape (m, 2)
        Pairs of touching disks.  Out-of-range indices, self-contacts,
        duplicates (in either orientation) and pairs that do not touch are
        errors.
    sliding : array_like of bool, shape (m,), optional
        True for a sliding (fully mobilised) contact; default: all sticking.
    pinned : array_like of int or bool mask, optional
        Disks fixed to one immobile ground (translations and rotation).
    box : float, or sequence of two (float or None), optional
        Periodic box lengths (None: open axis); contact vectors use the
        minimum image.
    touch_rtol : float, default :data:`TOUCH_RTOL`
        A contact (i, j) must have ``| |d| - r_i - r_j | <= touch_rtol (r_i + r_j)``
        (``d`` the minimum-image centre vector), else InvalidNetworkError.

    Raises
    ------
    InvalidNetworkError
        Malformed positions, radii, contacts, sliding mask, pinned disks or
        box, or a contact whose disks do not touch within ``touch_rtol``; the
        message names the first offender.
    InvalidNetworkTypeError
        Non-numeric arrays, or a sliding mask that is not boolean.

    Examples
    --------
    >>> from rigidity import FrictionalNetwork
    >>> fn = FrictionalNetwork([[0, 0], [2, 0]], [1, 1], [[0, 1]], sliding=[True])
    >>> fn
    FrictionalNetwork(n_disks=2, n_contacts=1, n_sliding=1, n_pinned=0, box=None)
    """

    _is_frictional = True

    def __init__(self, positions, radii, contacts, sliding=None, pinned=None, box=None,
                 *, touch_rtol=TOUCH_RTOL):
        pos, rad, tol = validate_disks(positions, radii, touch_rtol)
        n = pos.shape[0]
        ends = validate_bonds(contacts, n).copy()
        m = ends.shape[0]
        if sliding is None:
            sl = np.zeros(m, dtype=bool)
        else:
            sl = np.asarray(sliding)
            if sl.dtype != np.bool_:
                raise InvalidNetworkTypeError(
                    f"sliding must be a boolean mask; got dtype {sl.dtype}")
            if sl.shape != (m,):
                raise InvalidNetworkError(
                    f"sliding must have shape ({m},) (one flag per contact); got {sl.shape}")
            sl = sl.copy()
        self._positions = pos.copy()
        self._radii = rad.copy()
        self._contacts = ends
        self._sliding = sl
        self._pinned = validate_pinned(pinned, n).copy()
        self._box = validate_box(box)
        self._touch_rtol = tol
        self._shift = self._image_shifts()
        d = self.contact_vectors()
        if m:
            gap = np.hypot(d[:, 0], d[:, 1]) - rad[ends[:, 0]] - rad[ends[:, 1]]
            bad = np.abs(gap) > tol * (rad[ends[:, 0]] + rad[ends[:, 1]])
            if bad.any():
                e = int(np.flatnonzero(bad)[0])
                raise InvalidNetworkError(
                    f"contact {e} = {ends[e].tolist()} does not touch: gap |d| - r_i - r_j "
                    f"= {gap[e]:.3g}, beyond touch_rtol * (r_i + r_j) = "
                    f"{tol * (rad[ends[e, 0]] + rad[ends[e, 1]]):.3g}")
        for a in (self._positions, self._radii, self._contacts, self._sliding,
                  self._pinned, self._shift):
            a.setflags(write=False)

    def _image_shifts(self):
        """Integer box shifts k (per contact, per axis): d = x_j - x_i - k L."""
        sh = np.zeros((self._contacts.shape[0], 2), dtype=np.int64)
        if self._box is not None and self._contacts.shape[0]:
            raw = self._positions[self._contacts[:, 1]] - self._positions[self._contacts[:, 0]]
            for ax in range(2):
                L = self._box[ax]
                if not np.isnan(L):
                    sh[:, ax] = np.round(raw[:, ax] / L).astype(np.int64)
        return sh

    # ------------------------------------------------------------ accessors
    positions = property(lambda self: self._positions, doc="Disk centres (read-only).")
    radii = property(lambda self: self._radii, doc="Disk radii (read-only).")
    contacts = property(lambda self: self._contacts, doc="Contact pairs (read-only).")
    sliding = property(lambda self: self._sliding, doc="Sliding mask (read-only).")
    pinned = property(lambda self: self._pinned, doc="Sorted pinned disks (read-only).")
    touch_rtol = property(lambda self: self._touch_rtol, doc="Touching tolerance used.")

    @property
    def box(self):
        """Periodic box lengths (NaN for an open axis), or None."""
        return None if self._box is None else self._box.copy()

    @property
    def n_disks(self) -> int:
        """Number of disks."""
        return int(self._positions.shape[0])

    @property
    def n_contacts(self) -> int:
        """Number of contacts."""
        return int(self._contacts.shape[0])

    @property
    def n_constraints(self) -> int:
        """Rows of the frictional matrix: one per contact plus one per sticking one."""
        return 2 * self.n_contacts - int(self._sliding.sum())

    def contact_vectors(self) -> np.ndarray:
        """``x_j - x_i`` for each contact (minimum image)."""
        c = self._contacts
        d = self._positions[c[:, 1]] - self._positions[c[:, 0]]
        if self._box is not None:
            for ax in range(2):
                if not np.isnan(self._box[ax]):
                    d[:, ax] -= self._shift[:, ax] * self._box[ax]
        return d

    def __repr__(self):
        box = None if self._box is None else [None if np.isnan(x) else float(x) for x in self._box]
        return (f"FrictionalNetwork(n_disks={self.n_disks}, n_contacts={self.n_contacts}, "
                f"n_sliding={int(self._sliding.sum())}, n_pinned={self._pinned.shape[0]}, "
                f"box={box})")


@dataclass(frozen=True, repr=False, eq=False)
class FrictionalDecomposition:
    """Result of :func:`decompose_frictional` (arrays are read-only).

    Attributes
    ----------
    n_disks, n_contacts, n_pinned, n_constraints : int
        Sizes (constraints: rows of the frictional matrix).
    rank, n_redundant : int
        Rank of the frictional matrix and ``n_constraints - rank``.
    dof, n_trivial, n_floppy : int
        ``3 n_free - rank``; trivial motions (3 with no pinned disk and at
        least one disk, else 0); ``dof - n_trivial``.
    normal_independent, tangent_independent : ndarray of bool, shape (n_contacts,)
        Whether each row was independent of the rows met before it (rows in
        the elimination order; the count of True is the rank whatever the
        order).  ``tangent_independent`` is False for sliding contacts.
    disk_cluster : ndarray of int, shape (n_disks,)
        Rigid cluster of each disk (labels 0.., by first appearance):
        disks share a label iff they move as one rigid body, rotation
        included, in every motion.  Pinned disks share one label.
    contact_cluster : ndarray of int, shape (n_contacts,)
        The cluster of both ends of a contact, -1 if its ends differ.
    overconstrained : ndarray of bool, shape (n_contacts,)
        Contacts with a row that can carry a self-stress (support of the left
        null space).
    contact_region : ndarray of int, shape (n_contacts,)
        Overconstrained contacts joined through shared free disks (labels 0..,
        -1 for the others): each region is a union of components of the
        matroid of the rows.
    """

    n_disks: int
    n_contacts: int
    n_pinned: int
    n_constraints: int
    rank: int
    n_redundant: int
    dof: int
    n_trivial: int
    n_floppy: int
    normal_independent: np.ndarray
    tangent_independent: np.ndarray
    disk_cluster: np.ndarray
    n_clusters: int
    contact_cluster: np.ndarray
    overconstrained: np.ndarray
    contact_region: np.ndarray
    n_regions: int

    @property
    def is_rigid(self) -> bool:
        """No floppy mode."""
        return self.n_floppy == 0

    @property
    def cluster_sizes(self) -> np.ndarray:
        """Number of disks of each rigid cluster."""
        return np.bincount(self.disk_cluster, minlength=self.n_clusters)

    def __repr__(self):
        return (f"FrictionalDecomposition(n_disks={self.n_disks}, n_contacts={self.n_contacts}, "
                f"rank={self.rank}, n_redundant={self.n_redundant}, dof={self.dof}, "
                f"n_floppy={self.n_floppy}, n_clusters={self.n_clusters}, "
                f"n_regions={self.n_regions})")


def decompose_frictional(fnet, *, seed=0, n_primes=N_PRIMES) -> FrictionalDecomposition:
    """Rank, degrees of freedom, rigid clusters and overconstrained contacts
    of a frictional disk packing.

    Parameters
    ----------
    fnet : FrictionalNetwork
    seed : int, default 0
        Seed of the random primes and random null-space vectors.
    n_primes : int, default :data:`N_PRIMES`
        Independent random primes at which the rank is computed.

    Returns
    -------
    FrictionalDecomposition

    Raises
    ------
    InvalidNetworkTypeError
        ``fnet`` is not a :class:`FrictionalNetwork`.
    InvalidNetworkError
        ``n_primes`` is not a positive integer.

    Notes
    -----
    Method: exact linear algebra over GF(p) for two random primes p in
    [2^30, 2^31).  Each float of the input is a dyadic rational, mapped
    exactly to GF(p).  Rows, scaled to be polynomial: ``d.(u_j - u_i)`` and
    ``(r_i + r_j) perp(d).(u_j - u_i) - |d|^2 (r_i th_i + r_j th_j)``,
    ``d = x_j - x_i``.  For exactly touching disks (``|d| = r_i + r_j``)
    these are the unit-vector rows times ``|d|`` and ``|d|^2``, so the rank
    is that of the frictional matrix.  For disks that touch only within
    ``touch_rtol`` it is the same matrix with the contact point at
    ``x_i + d r_i / (r_i + r_j)``: the three rigid motions and the gear
    (bearing) modes of the exactly touching packing remain exact motions.

    Exactness: a rank mod p is never above the rational rank.  It is below
    it only if p divides one particular nonzero integer minor D of the
    matrix with its rows cleared of denominators.  D has at most
    log2|D| / 30 prime factors in [2^30, 2^31), a range holding about
    5 * 10^7 primes, so a random prime fails with probability at most
    log2|D| / (1.5 * 10^9).  Hadamard's bound gives log2|D| <= rank *
    (bits per entry + 2), and the bits per entry are about three times the
    binary span of the input coordinates.  The bound is far from tight.
    The largest rank over ``n_primes`` independent primes is kept; each
    extra prime multiplies the bound by itself.  Rigid clusters
    compare, per disk, the rigid motion of the plane the disk follows
    (rotation, and the velocity at the origin) in two random null vectors;
    overconstrained rows are the support of two random left null vectors.
    Each can err only with probability about 1/p per disk pair or row.

    What is exact is the matrix at the given centres and radii.  Centres
    given exactly in floats are taken as they are, special or not (three
    collinear centres keep their first-order transverse motion).  A special
    packing whose coordinates are rounded (a triangular crystal, with its
    sqrt(3)) becomes a slightly perturbed packing, and the answer is the
    perturbed one's, i.e. the generic one.  A float SVD of the ideal crystal
    can then find a lower rank: in 1 of 180 small crystals with vacancies
    it was lower by 1.

    Cost: sparse elimination mod p.  The rank at each prime and the
    self-stresses come from the transposed matrix, eliminated in a
    nested-dissection order of the disks (recursive coordinate bisection);
    the rows are eliminated once, at the best prime, in a reverse
    Cuthill-McKee order swept away from the pinned disks.  Time and memory
    follow the fill, which depends on the packing: measured near-linear
    (growth exponent about 1.0-1.2 from 10^3 to 10^5 disks) on crystals,
    deposition piles and growth packings, with no proven bound (a banded
    elimination can cost up to n^2).  This is not a combinatorial
    near-linear algorithm (see the module notes,
    ``benchmarks/bench_frictional.py`` and docs/frictional_speed.md).

    Examples
    --------
    Three mutually touching disks with sticking contacts form one rigid
    body.  With sliding contacts, each keeps a free rotation:

    >>> import numpy as np
    >>> from rigidity import FrictionalNetwork, decompose_frictional
    >>> h = np.sqrt(3.0)
    >>> pos, rad, c = [[0, 0], [2, 0], [1, h]], [1, 1, 1], [[0, 1], [1, 2], [2, 0]]
    >>> d = decompose_frictional(FrictionalNetwork(pos, rad, c))
    >>> d.rank, d.n_floppy, d.n_clusters
    (6, 0, 1)
    >>> d = decompose_frictional(FrictionalNetwork(pos, rad, c, sliding=[True] * 3))
    >>> d.rank, d.n_floppy, d.n_clusters
    (3, 3, 3)
    """
    if not isinstance(fnet, FrictionalNetwork):
        raise InvalidNetworkTypeError(
            f"decompose_frictional needs a FrictionalNetwork; got {type(fnet).__name__}")
    if isinstance(n_primes, bool) or not isinstance(n_primes, (int, np.integer)) or n_primes < 1:
        raise InvalidNetworkError(f"n_primes must be a positive integer; got {n_primes!r}")
    rng = random.Random(int(seed) * 1000003 + 16)
    primes = [_random_prime(rng) for _ in range(int(n_primes))]
    gen = np.random.default_rng([int(seed), 16])
    rank, indep, owner, sig, over = _solve_mod_p(fnet, primes, gen)
    n, m = fnet.n_disks, fnet.n_contacts
    n_free = n - fnet.pinned.shape[0]
    nindep = np.zeros(m, dtype=bool)
    tindep = np.zeros(m, dtype=bool)
    first = np.ones(owner.shape[0], dtype=bool)
    first[1:] = owner[1:] != owner[:-1]
    nindep[owner[first]] = indep[first]
    tindep[owner[~first]] = indep[~first]
    if n:
        _, inv = np.unique(sig, axis=0, return_inverse=True)
        inv = inv.ravel()
        relabel = {}
        disk_cluster = np.array([relabel.setdefault(int(v), len(relabel)) for v in inv],
                                dtype=np.int64)
    else:
        disk_cluster = np.zeros(0, dtype=np.int64)
    c = fnet.contacts
    same = disk_cluster[c[:, 0]] == disk_cluster[c[:, 1]] if m else np.zeros(0, bool)
    contact_cluster = np.where(same, disk_cluster[c[:, 0]] if m else 0, -1).astype(np.int64)
    region, nreg = _regions(n, c, over, fnet.pinned)
    ntriv = 3 if (n and fnet.pinned.shape[0] == 0) else 0
    dof = 3 * n_free - rank
    return FrictionalDecomposition(
        n_disks=n, n_contacts=m, n_pinned=int(fnet.pinned.shape[0]),
        n_constraints=fnet.n_constraints, rank=rank, n_redundant=fnet.n_constraints - rank,
        dof=dof, n_trivial=ntriv, n_floppy=dof - ntriv,
        normal_independent=_ro(nindep), tangent_independent=_ro(tindep),
        disk_cluster=_ro(disk_cluster), n_clusters=int(disk_cluster.max(initial=-1) + 1),
        contact_cluster=_ro(contact_cluster), overconstrained=_ro(over),
        contact_region=_ro(region), n_regions=nreg)
