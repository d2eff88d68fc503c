"""Slow, obviously-correct oracles for the rigidity tests.

Nothing here uses the package's kernels.  Two independent oracles:

* **The rigidity matrix, exactly.**  For 2D bar-joint rigidity ((k, l) = (2, 3))
  the rigidity matrix ``R`` (one row per bond, two columns per free site;
  the columns of pinned sites are deleted, which fixes them to one immobile
  ground) is built at random *integer* coordinates uniform in
  ``[0, 2**20)`` and reduced modulo the prime ``P = 2**31 - 1`` by Gaussian
  elimination on numpy int64 arrays (every product of two residues is below
  ``2**62``, so nothing overflows).  The rank of ``R`` over GF(P) at a random
  point equals the generic rank unless the point happens to be a root of one
  of the (low-degree) minors, which has probability about ``deg / P``; a
  non-generic point can only *lower* ranks, so we take the best of
  ``DRAWS = 2`` independent draws (see :class:`MatrixOracle` for how each
  derived quantity uses the draws).  :func:`float_rank` is an SVD rank at
  random real coordinates, a cross-check of the modular arithmetic.

* **Brute-force (k, l) sparsity.**  A multiset of edges is independent in the
  (k, l)-sparsity matroid (Lee & Streinu 2008, ``0 <= l < 2k``) iff every
  set ``S`` of sites spanning at least one of its edges spans at most
  ``k |S| - l`` of them.  :class:`SparsityOracle` checks this over all
  ``2**n`` site subsets (tiny graphs only) and builds the greedy basis, so
  it serves any (k, l), and (2, 3) through Laman's theorem.

Pinned sites in the (k, l) oracle: the ground is one rigid body, i.e. the
matroid is *contracted* by a maximal independent set ``T0`` of virtual edges
among the pinned sites (its span holds every edge joining two pinned sites,
whatever ``T0`` is chosen).  For (2, 3) this is the same matroid as the
rigidity matrix with the pinned columns deleted (``rank = rank(G + K_P) -
(2|P| - 3)`` for ``|P| >= 2``), which :mod:`test_naive` checks.

Definitions used throughout (the package's documented semantics):

* independent[e]: bond e is not in the span of the bonds before it;
* overconstrained[e]: e lies in a circuit, i.e. deleting it keeps the rank;
* regions: the connected components of the matroid restricted to the
  overconstrained bonds (two bonds share a region iff a circuit holds both),
  computed from the fundamental circuits of one (greedy) basis; a zero row
  (a bond between two pinned sites) is a loop, a region of its own;
* rigid pair (u, v): adding bond u-v does not raise the rank (two pinned
  sites are always a rigid pair);
* rigid cluster of bond (a, b): all sites w with (a, w) and (b, w) rigid.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg as sl
from scipy.optimize import linprog

# bond and pinned-site normalisation, shared with the 50-digit elastic oracle
from rigidity.testing.mp_elastic import as_bonds, as_pinned  # noqa: F401

#: the prime modulus (Mersenne prime 2**31 - 1)
P = 2**31 - 1
#: coordinates are uniform integers in [0, COORD_MAX)
COORD_MAX = 2**20
#: independent random points per matrix oracle
DRAWS = 2
#: relative tolerance of the float SVD rank: singular values below
#: ``FLOAT_RTOL * s_max`` count as zero
FLOAT_RTOL = 1e-9


# ---------------------------------------------------------------- helpers
def rel_err(a, exact, floor=None) -> float:
    """max |a - exact| relative to max |exact|, the error measure of the elastic tests.

    Without ``floor`` the exact value must not vanish (asserted).  With
    ``floor`` (a force scale such as max |k eps|, for an exact value that may
    vanish) the denominator is ``max(max |exact|, floor)``; a zero
    denominator then gives the absolute error."""
    exact = np.asarray(exact, dtype=float)
    scale = float(np.abs(exact).max(initial=0))
    if floor is None:
        assert scale > 0, "rel_err: the exact value is zero (pass a floor)"
    else:
        scale = max(scale, float(floor))
    err = float(np.abs(np.asarray(a) - exact).max(initial=0))
    return err / scale if scale else err


def partition(labels, keep=None) -> frozenset:
    """The partition of indices ``i`` (with ``keep[i]``) by ``labels[i]``,
    as a frozenset of frozensets (label values themselves are forgotten)."""
    groups: dict = {}
    for i, lab in enumerate(labels):
        if keep is not None and not keep[i]:
            continue
        groups.setdefault(lab, set()).add(i)
    return frozenset(frozenset(g) for g in groups.values())


class _UnionFind:
    def __init__(self, n):
        self.parent = list(range(n))

    def find(self, x):
        while self.parent[x] != x:
            self.parent[x] = self.parent[self.parent[x]]
            x = self.parent[x]
        return x

    def union(self, x, y):
        rx, ry = self.find(x), self.find(y)
        if rx != ry:
            self.parent[max(rx, ry)] = min(rx, ry)


def n_components(n_sites, bonds) -> int:
    """Connected components of the graph (isolated sites count)."""
    uf = _UnionFind(n_sites)
    for a, b in as_bonds(bonds).tolist():
        uf.union(a, b)
    return len({uf.find(v) for v in range(n_sites)})


# ------------------------------------------------------ modular linear algebra
def rref_mod(M, p=P):
    """Reduced row echelon form of the integer matrix ``M`` over GF(p).

    Returns ``(A, pivots)``: ``A`` (int64, entries in [0, p)) and the list of
    pivot columns; ``len(pivots)`` is the rank.  Row operations are whole-array
    numpy operations; every product is of two residues, so below ``p**2 < 2**62``.
    """
    A = np.array(M, dtype=np.int64) % p
    if A.ndim != 2:
        raise ValueError("rref_mod needs a 2D matrix")
    rows, cols = A.shape
    pivots = []
    r = 0
    for c in range(cols):
        if r == rows:
            break
        nz = np.flatnonzero(A[r:, c])
        if nz.size == 0:
            continue
        i = r + int(nz[0])
        if i != r:
            A[[r, i]] = A[[i, r]]
        inv = pow(int(A[r, c]), p - 2, p)
        A[r] = (A[r] * inv) % p
        f = A[:, c].copy()
        f[r] = 0
        A = (A - (f[:, None] * A[r][None, :]) % p) % p
        pivots.append(c)
        r += 1
    return A, pivots


def rank_mod(M, p=P) -> int:
    """Rank of an integer matrix over GF(p)."""
    M = np.asarray(M)
    if M.size == 0:
        return 0
    # eliminate along the shorter side
    if M.shape[0] > M.shape[1]:
        M = M.T
    return len(rref_mod(M, p)[1])


def reduce_rows_mod(E, pivots, rows, p=P):
    """Reduce each row of ``rows`` by the RREF rows ``E[:len(pivots)]``.

    A row reduces to zero iff it lies in their span."""
    X = np.array(rows, dtype=np.int64) % p
    for i, c in enumerate(pivots):
        f = X[:, c].copy()
        X = (X - (f[:, None] * E[i][None, :]) % p) % p
    return X


# ------------------------------------------------------------ rigidity matrix
def random_coordinates(n_sites, seed=0, draw=0) -> np.ndarray:
    """Integer coordinates uniform in [0, COORD_MAX), shape (n_sites, 2)."""
    rng = np.random.default_rng([int(seed), int(draw), 20240517])
    return rng.integers(0, COORD_MAX, size=(n_sites, 2), dtype=np.int64)


def rigidity_matrix(n_sites, bonds, coords, pinned=None) -> np.ndarray:
    """Rigidity matrix (rows: bonds; columns: x, y of each free site).

    Row of bond (a, b): ``d = x_a - x_b`` in a's columns, ``-d`` in b's; the
    columns of pinned sites are deleted.  Entries are exact (int64 for integer
    coordinates, float for real ones)."""
    bonds = as_bonds(bonds)
    coords = np.asarray(coords)
    R = np.zeros((bonds.shape[0], 2 * n_sites), dtype=coords.dtype)
    for e, (a, b) in enumerate(bonds.tolist()):
        d = coords[a] - coords[b]
        R[e, 2 * a : 2 * a + 2] = d
        R[e, 2 * b : 2 * b + 2] = -d
    free = np.ones(n_sites, dtype=bool)
    free[as_pinned(pinned)] = False
    cols = np.repeat(free, 2)
    return R[:, cols]


def float_rank(n_sites, bonds, pinned=None, seed=0) -> int:
    """Rank of the rigidity matrix at random real coordinates in [0, 1)^2 by
    SVD, counting singular values above ``FLOAT_RTOL * s_max``."""
    rng = np.random.default_rng([int(seed), 777])
    R = rigidity_matrix(n_sites, bonds, rng.random((n_sites, 2)), pinned)
    if R.size == 0:
        return 0
    s = np.linalg.svd(R, compute_uv=False)
    if s.size == 0 or s[0] == 0:
        return 0
    return int(np.count_nonzero(s > FLOAT_RTOL * s[0]))


class MatrixOracle:
    """Exact generic-rigidity answers for a 2D bar-joint network.

    Parameters
    ----------
    n_sites, bonds, pinned
        The network (bonds: pairs of site indices).
    seed : int
        Seed of the random points (DRAWS of them).

    How the draws are combined: let ``r`` be the largest rank over the draws
    and keep the draws that reach it ("good" draws; at a good draw, each
    quantity that is a rank of a subset of rows can only be lower than its
    generic value).  Then a bond is overconstrained if deleting it keeps the
    rank at *some* good draw; a pair is rigid if adding it keeps the rank at
    *every* good draw; bond e is independent (not spanned by earlier bonds) iff
    it is in the greedy basis, which is the componentwise-earliest basis at a
    generic point, so the earliest one over the good draws is taken.
    """

    def __init__(self, n_sites, bonds, pinned=None, seed=0):
        self.n = int(n_sites)
        self.bonds = as_bonds(bonds)
        self.m = self.bonds.shape[0]
        self.pinned = as_pinned(pinned)
        self.is_pinned = np.zeros(self.n, dtype=bool)
        self.is_pinned[self.pinned] = True
        self.n_free = self.n - self.pinned.size
        self._coords = [random_coordinates(self.n, seed, d) for d in range(DRAWS)]
        mats = [rigidity_matrix(self.n, self.bonds, c, self.pinned) % P for c in self._coords]
        ranks = [rank_mod(R) for R in mats]
        self.rank = max(ranks) if ranks else 0
        self._mats = [R for R, r in zip(mats, ranks) if r == self.rank]

        # greedy basis: pivot columns of RREF(R^T)
        best = None
        self._circuit_data = []
        for R in self._mats:
            if self.m == 0 or R.shape[1] == 0:
                A = np.zeros((0, self.m), dtype=np.int64)
                piv = []
            else:
                A, piv = rref_mod(R.T)
            key = tuple(piv)
            self._circuit_data.append((key, A))
            if best is None or key < best:
                best = key
        self.basis = list(best) if best is not None else []
        self._cache = {}

    # ------------------------------------------------------------- counts
    @property
    def dof(self) -> int:
        return 2 * self.n_free - self.rank

    @property
    def n_trivial(self) -> int:
        return 0 if self.pinned.size else min(3, 2 * self.n)

    @property
    def n_floppy(self) -> int:
        return self.dof - self.n_trivial

    @property
    def n_redundant(self) -> int:
        return self.m - self.rank

    @property
    def independent(self) -> np.ndarray:
        out = np.zeros(self.m, dtype=bool)
        out[self.basis] = True
        return out

    def is_basis(self, mask) -> bool:
        """Do the bonds where ``mask`` is true form a basis (rank many, and
        independent at some good draw)?"""
        mask = np.asarray(mask, dtype=bool)
        if int(mask.sum()) != self.rank:
            return False
        return any(rank_mod(R[mask]) == self.rank for R in self._mats) or self.rank == 0

    # ----------------------------------------------------- overconstrained
    def overconstrained(self) -> np.ndarray:
        """Coloop test: e is overconstrained iff deleting row e keeps the rank
        (at some good draw)."""
        if "over" in self._cache:
            return self._cache["over"]
        out = np.zeros(self.m, dtype=bool)
        for e in range(self.m):
            keep = np.ones(self.m, dtype=bool)
            keep[e] = False
            out[e] = any(rank_mod(R[keep]) == self.rank for R in self._mats)
        self._cache["over"] = out
        return out

    # -------------------------------------------------------------- regions
    def region_labels(self) -> np.ndarray:
        """Region label per bond (-1: in no circuit), from fundamental circuits.

        For each good draw whose greedy basis is the earliest one, every
        non-basis bond e is written in the basis (column e of RREF(R^T)); the
        fundamental circuit is e plus the basis bonds with a nonzero
        coefficient (a zero row is a loop: the circuit {e}).  Union-find over
        the circuits (and over the draws: a spurious zero can only split).
        """
        if "regions" in self._cache:
            return self._cache["regions"]
        uf = _UnionFind(self.m)
        inc = np.zeros(self.m, dtype=bool)
        basis = tuple(self.basis)
        for key, A in self._circuit_data:
            if key != basis:
                continue
            inb = set(key)
            for e in range(self.m):
                if e in inb:
                    continue
                inc[e] = True
                coef = A[: len(key), e] if A.size else np.zeros(0, dtype=np.int64)
                for i in np.flatnonzero(coef).tolist():
                    b = key[i]
                    inc[b] = True
                    uf.union(e, b)
        roots = {}
        lab = np.full(self.m, -1, dtype=np.int64)
        for e in range(self.m):
            if inc[e]:
                lab[e] = roots.setdefault(uf.find(e), len(roots))
        self._cache["regions"] = lab
        return lab

    # ------------------------------------------------------ rigid clusters
    def rigid_pairs(self) -> np.ndarray:
        """Boolean (n, n) matrix: (u, v) is a rigid pair (adding bond u-v
        does not raise the rank, at every good draw)."""
        if "pairs" in self._cache:
            return self._cache["pairs"]
        n = self.n
        rig = np.ones((n, n), dtype=bool)
        pairs = [(u, v) for u in range(n) for v in range(u + 1, n)]
        if pairs:
            for d in range(DRAWS):
                R = rigidity_matrix(self.n, self.bonds, self._coords[d], self.pinned) % P
                if rank_mod(R) != self.rank:
                    continue
                rows = rigidity_matrix(self.n, pairs, self._coords[d], self.pinned) % P
                if R.shape[0] and R.shape[1]:
                    E, piv = rref_mod(R)
                    X = reduce_rows_mod(E, piv, rows)
                else:
                    X = rows
                ok = ~X.any(axis=1)
                for (u, v), o in zip(pairs, ok.tolist()):
                    if not o:
                        rig[u, v] = rig[v, u] = False
        self._cache["pairs"] = rig
        return rig

    def bond_cluster_sites(self) -> list:
        """For each bond (a, b): frozenset of sites w rigid with a and with b."""
        rig = self.rigid_pairs()
        return [
            frozenset(np.flatnonzero(rig[a] & rig[b]).tolist())
            for a, b in self.bonds.tolist()
        ]

    def cluster_partition(self) -> frozenset:
        """Partition of the bonds into rigid clusters (bonds with equal site sets)."""
        return partition(self.bond_cluster_sites())

    def clusters(self) -> set:
        """The set of rigid clusters, each a frozenset of its sites."""
        return set(self.bond_cluster_sites())


# ----------------------------------------------------- brute-force (k, l)
class SparsityOracle:
    """The (k, l)-sparsity matroid on a multigraph, by brute force.

    ``2**n`` site subsets: keep ``n_sites`` small (<= 10).  With pinned sites
    the matroid is contracted by a maximal independent set of virtual edges
    among them (the rigid ground, see the module docstring).
    """

    def __init__(self, n_sites, bonds, k=2, l=3, pinned=None):
        self.n = int(n_sites)
        if self.n > 12:
            raise ValueError("SparsityOracle is exponential in n_sites; keep n_sites <= 12")
        self.k, self.l = int(k), int(l)
        self.bonds = as_bonds(bonds)
        self.m = self.bonds.shape[0]
        self.pinned = as_pinned(pinned)
        self.n_free = self.n - self.pinned.size
        S = np.arange(1 << self.n, dtype=np.int64)
        self._size = np.array([bin(s).count("1") for s in range(1 << self.n)], dtype=np.int64)
        self._cap = self.k * self._size - self.l
        self._S = S
        # the virtual ground: greedy maximal independent set over all pinned
        # pairs, each pair offered 2k - l times (more copies are always dependent)
        cand = [
            (int(a), int(b))
            for a, b in itertools.combinations(self.pinned.tolist(), 2)
            for _ in range(2 * self.k - self.l)
        ]
        cnt = np.zeros(1 << self.n, dtype=np.int64)
        self.ground = []
        for a, b in cand:
            new = self._try(cnt, a, b)
            if new is not None:
                cnt = new
                self.ground.append((a, b))
        self._ground_count = cnt
        self.independent = np.zeros(self.m, dtype=bool)
        for e, (a, b) in enumerate(self.bonds.tolist()):
            new = self._try(cnt, a, b)
            if new is not None:
                cnt = new
                self.independent[e] = True
        self.rank = int(self.independent.sum())

    def _inside(self, a, b):
        return ((self._S >> a) & 1).astype(bool) & ((self._S >> b) & 1).astype(bool)

    def _try(self, cnt, a, b):
        ins = self._inside(a, b)
        new = cnt + ins
        if np.all(new[ins] <= self._cap[ins]):
            return new
        return None

    def is_independent(self, edges) -> bool:
        """Is this list of bonds (plus the ground) independent?"""
        cnt = self._ground_count
        for a, b in as_bonds(edges).tolist():
            cnt = self._try(cnt, a, b)
            if cnt is None:
                return False
        return True

    def set_rank(self, edges) -> int:
        """Rank (in the contracted matroid) of a list of bonds."""
        cnt = self._ground_count
        r = 0
        for a, b in as_bonds(edges).tolist():
            new = self._try(cnt, a, b)
            if new is not None:
                cnt = new
                r += 1
        return r

    @property
    def dof(self) -> int:
        return self.k * self.n_free - self.rank

    @property
    def n_trivial(self) -> int:
        return 0 if self.pinned.size else min(self.l, self.k * self.n)

    def overconstrained(self) -> np.ndarray:
        """e is overconstrained iff deleting it keeps the rank."""
        out = np.zeros(self.m, dtype=bool)
        for e in range(self.m):
            rest = np.delete(self.bonds, e, axis=0)
            out[e] = self.set_rank(rest) == self.rank
        return out

    def bond_cluster_sites(self) -> list:
        """For each bond (a, b): the largest site set S containing a and b
        that is *spanned* (``rank(E(S)) = k |S| - l``, E(S) the bonds with
        both ends in S), as a frozenset, or None when no such S exists (the
        bond is in no tight subgraph, possible when l <= k).  Checks that the
        union of all spanned sets containing a and b is spanned (so the
        largest one is unique).  No pinned sites."""
        if self.pinned.size:
            raise ValueError("bond_cluster_sites: only without pinned sites")
        out = []
        for a, b in self.bonds.tolist():
            others = [v for v in range(self.n) if v != a and v != b]
            union = set()
            for r in range(len(others) + 1):
                for extra in itertools.combinations(others, r):
                    S = {a, b, *extra}
                    if self._spanned(S):
                        union |= S
            if not union:
                out.append(None)
                continue
            if not self._spanned(union):
                raise AssertionError(f"spanned sets containing {a}, {b} have a non-spanned union")
            out.append(frozenset(union))
        return out

    def _spanned(self, S) -> bool:
        inside = [(a, b) for a, b in self.bonds.tolist() if a in S and b in S]
        return self.set_rank(inside) == self.k * len(S) - self.l

    def region_labels(self) -> np.ndarray:
        """Regions from the fundamental circuits of the greedy basis B:
        C(e) = {e} + {b in B : B - b + e independent}."""
        B = np.flatnonzero(self.independent).tolist()
        uf = _UnionFind(self.m)
        inc = np.zeros(self.m, dtype=bool)
        for e in range(self.m):
            if self.independent[e]:
                continue
            inc[e] = True
            for b in B:
                swap = [x for x in B if x != b] + [e]
                if self.is_independent(self.bonds[swap]):
                    inc[b] = True
                    uf.union(e, b)
        roots = {}
        lab = np.full(self.m, -1, dtype=np.int64)
        for e in range(self.m):
            if inc[e]:
                lab[e] = roots.setdefault(uf.find(e), len(roots))
        return lab


def is_sparse(n_sites, edges, k, l) -> bool:
    """Brute force: every site subset S spanning >= 1 of ``edges`` spans at
    most ``k |S| - l`` of them (no pinned sites)."""
    edges = as_bonds(edges)
    for size in range(1, n_sites + 1):
        for S in itertools.combinations(range(n_sites), size):
            s = set(S)
            c = sum(1 for a, b in edges.tolist() if a in s and b in s)
            if c and c > k * size - l:
                return False
    return True


# ------------------------------------------------------ elastic networks (mpmath)
# The 50-digit elastic oracle lives in rigidity.testing.mp_elastic, so that
# the benchmarks can use it too; it uses nothing of the package either.
from rigidity.testing.mp_elastic import MP_DPS, MPElastic  # noqa: E402, F401


def stiffness_condition(positions, bonds, pinned=None, stiffness=1.0, box=None,
                        null_rtol=1e-9) -> float:
    """Condition number of ``A = R^T K R`` on the complement of its null space,
    in float64 (dense ``numpy.linalg.eigvalsh``): eigenvalues below
    ``null_rtol * lambda_max`` count as null (rigid and floppy motions)."""
    pos = np.asarray(positions, dtype=float)
    n = pos.shape[0]
    bonds = as_bonds(bonds)
    d = pos[bonds[:, 1]] - pos[bonds[:, 0]]
    if box is not None:
        for ax in range(2):
            L = np.atleast_1d(box)[ax if np.size(box) > 1 else 0]
            if L is not None and not np.isnan(L):
                d[:, ax] -= L * np.round(d[:, ax] / L)
    # rows in the naive convention (x_i - x_j in i's columns), normalised
    R = np.zeros((bonds.shape[0], 2 * n))
    for b, (i, j) in enumerate(bonds.tolist()):
        e = d[b] / np.hypot(*d[b])
        R[b, 2 * i : 2 * i + 2] = -e
        R[b, 2 * j : 2 * j + 2] = e
    free = np.ones(n, dtype=bool)
    free[as_pinned(pinned)] = False
    R = R[:, np.repeat(free, 2)]
    k = np.broadcast_to(np.asarray(stiffness, dtype=float), (bonds.shape[0],))
    A = R.T @ (k[:, None] * R)
    if A.size == 0:
        return 1.0
    ev = np.linalg.eigvalsh(A)
    top = ev[-1]
    if top <= 0:
        return 1.0
    nz = ev[ev > null_rtol * top]
    return float(top / nz[0])


# ---------------------------------------------------------------------------
# Unilateral contacts: dense rigidity matrix and brute-force contact forces
# ---------------------------------------------------------------------------
def dense_R(net):
    """Dense rigidity matrix written out from the minimum-image bond vectors
    (row b: +e_b at j, -e_b at i, pinned columns dropped); without a box it
    is the naive matrix with rows divided by the lengths."""
    if net.box is None:
        R = rigidity_matrix(net.n_sites, net.bonds, net.positions, pinned=net.pinned)
        return R / net.bond_lengths()[:, None]
    v = net.bond_vectors()
    e = v / np.hypot(v[:, 0], v[:, 1])[:, None]
    R = np.zeros((net.n_bonds, 2 * net.n_sites))
    for b, (i, j) in enumerate(net.bonds):
        R[b, 2 * j:2 * j + 2] += e[b]
        R[b, 2 * i:2 * i + 2] -= e[b]
    keep = np.repeat(~net.is_pinned, 2)
    return R[:, keep]


def free_loads(net, F):
    return np.asarray(F, dtype=float)[~net.is_pinned].reshape(-1)


def brute_force_forces(net, ks, eps, F):
    """Forces of the unilateral problem by enumeration of the closed set A,
    or None if no subset satisfies the contact law (no equilibrium)."""
    R = dense_R(net)
    Ff = free_loads(net, F)
    m = R.shape[0]
    for r in range(m + 1):
        for A in itertools.combinations(range(m), r):
            A = list(A)
            RA = R[A]
            H = RA.T @ (ks[A][:, None] * RA)
            rhs = Ff + RA.T @ (ks[A] * eps[A])
            u0, *_ = np.linalg.lstsq(H, rhs, rcond=None)
            if np.abs(H @ u0 - rhs).max() > 1e-9 * (np.abs(rhs).max() + 1):
                continue
            fA = ks[A] * (eps[A] - RA @ u0)
            if fA.size and fA.min() < -1e-10 * (np.abs(fA).max() + 1):
                continue
            # u = u0 + N z must keep every other contact open: an LP feasibility
            out = [b for b in range(m) if b not in A]
            if out:
                if RA.shape[0]:
                    _, sv, Vt = np.linalg.svd(RA)
                    rank = int((sv > 1e-10 * sv.max()).sum())
                    N = Vt[rank:].T
                else:
                    N = np.eye(R.shape[1])
                g = eps[out] - R[out] @ u0  # need g - R_out N z <= 0
                if N.shape[1] == 0:
                    if g.max() > 1e-10:
                        continue
                else:
                    lp = linprog(np.zeros(N.shape[1]), A_ub=-(R[out] @ N), b_ub=-g,
                                 bounds=(None, None), method="highs")
                    if lp.status != 0:
                        continue
            f = np.zeros(m)
            f[A] = np.maximum(fA, 0)
            return f
    return None


# ---------------------------------------------------------------------------
# Float SVD oracle with a checked gap (networks of a few hundred sites)
# ---------------------------------------------------------------------------
def svd_oracle(n, bonds, pinned, rng):
    """Rank and overconstrained bonds from a float SVD of the rigidity matrix
    at random real coordinates, trusted only with a clear gap between the
    zero and nonzero singular values (asserted)."""
    x = rng.random((n, 2))
    free = np.setdiff1d(np.arange(n), pinned)
    col = -np.ones(n, dtype=int)
    col[free] = np.arange(free.size)
    R = np.zeros((len(bonds), 2 * free.size))
    for e, (i, j) in enumerate(bonds):
        dv = x[j] - x[i]
        if col[j] >= 0:
            R[e, 2 * col[j]: 2 * col[j] + 2] = dv
        if col[i] >= 0:
            R[e, 2 * col[i]: 2 * col[i] + 2] = -dv
    U, S, _ = sl.svd(R)
    tol = S.max() * max(R.shape) * 1e-12
    r = int((S > tol).sum())
    assert S[r - 1] / S.max() > 1e-9, "no clear gap: the oracle cannot decide"
    if r < S.size:
        assert S[r] / S.max() < 1e-13
    left = U[:, r:]
    over = (np.abs(left) > 1e-8).any(axis=1) if left.shape[1] else np.zeros(len(bonds), bool)
    return r, over


# ====================================================== percolation sweep oracle
def sweep(n_sites, bonds, at, bottom=(), top=()) -> dict:
    """Rows of :func:`rigidity.percolation_sweep` from scratch, one
    :class:`MatrixOracle` per prefix ``bonds[:k]`` (k in ``at``): dof,
    redundant bonds, rigid clusters (distinct bond cluster site sets), most
    sites and most bonds of a cluster, overconstrained bonds, and whether a
    cluster holds a site of ``bottom`` and one of ``top``."""
    bonds = as_bonds(bonds)
    bottom, top = set(np.asarray(bottom).tolist()), set(np.asarray(top).tolist())
    rows = {key: [] for key in ("dof", "n_redundant", "n_clusters", "largest_cluster_sites",
                                "largest_cluster_bonds", "n_overconstrained", "spanning")}
    for k in np.asarray(at).tolist():
        o = MatrixOracle(n_sites, bonds[:k])
        per_bond = o.bond_cluster_sites()
        groups: dict = {}
        for s in per_bond:
            groups[s] = groups.get(s, 0) + 1
        rows["dof"].append(o.dof)
        rows["n_redundant"].append(o.n_redundant)
        rows["n_clusters"].append(len(groups))
        rows["largest_cluster_sites"].append(max((len(s) for s in groups), default=0))
        rows["largest_cluster_bonds"].append(max(groups.values(), default=0))
        rows["n_overconstrained"].append(int(o.overconstrained().sum()))
        rows["spanning"].append(any(s & bottom and s & top for s in groups))
    return rows


def sweep_wraps(n_sites, bonds, gains, at) -> tuple:
    """``wraps_x``, ``wraps_y`` of :func:`rigidity.percolation_sweep` with
    ``wrapping=True`` from scratch: one :class:`TorusOracle` per prefix
    ``bonds[:k]`` (k in ``at``); whether some rigid cluster of the prefix
    wraps along x (y) on the fixed torus."""
    bonds = as_bonds(bonds)
    gains = np.asarray(gains, dtype=np.int64).reshape(-1, 2)
    wx, wy = [], []
    for k in np.asarray(at).tolist():
        cl = TorusOracle(n_sites, bonds[:k], gains[:k]).clusters()
        wx.append(any(c[2] for c in cl))
        wy.append(any(c[3] for c in cl))
    return wx, wy


# =====================================================================

# Periodic networks on the fixed torus (issue 15)
# ============================================================================
# The periodic (fixed-torus) rigidity matrix: one row per bond (i, j) with
# winding (gain) g in Z^2, ``d = x_j - x_i + g * L`` (L the box lengths, held
# fixed) in j's columns and ``-d`` in i's; the columns of pinned sites are
# deleted.  Positions and box lengths are random integers, the rank is taken
# over GF(P) as for MatrixOracle (best of DRAWS draws; a bad draw can only
# lower ranks).  The trivial motions are the 2 translations (no rotation:
# rotating would change the fixed periods).
#
# Definitions (the package's documented semantics on the torus):
# * overconstrained[e]: e lies in a circuit (deleting it keeps the rank);
# * a *torus-rigid pair* (u, v): u and v have the same velocity in every
#   infinitesimal motion (u, v in one rigid body that cannot rotate: a bond
#   u-v with *any* winding would be redundant);
# * a *rigid pair with winding h* (u, v, h): the row of a bond u-v with
#   winding h lies in the row space;
# * the rigid cluster of bond (a, b, g): the sites w with a winding h such
#   that (a, w, h) and (b, w, h - g) are rigid pairs (|h| bounded by the
#   number of bonds, as a winding along a path of bonds);
# * a cluster wraps along x (y) when the bonds joining its sites with
#   consistent windings hold a cycle of nonzero net x (y) winding.

def torus_coordinates(n_sites, seed=0, draw=0):
    """Integer positions in [0, COORD_MAX)^2 and integer box lengths in
    [1, COORD_MAX)^2 for one draw."""
    rng = np.random.default_rng([int(seed), int(draw), 15150])
    x = rng.integers(0, COORD_MAX, size=(n_sites, 2), dtype=np.int64)
    L = rng.integers(1, COORD_MAX, size=2, dtype=np.int64)
    return x, L


def torus_rigidity_matrix(n_sites, bonds, gains, coords, lengths, pinned=None):
    """Periodic rigidity matrix (int64 entries, not reduced)."""
    bonds = as_bonds(bonds)
    gains = np.asarray(gains, dtype=np.int64).reshape(-1, 2)
    R = np.zeros((bonds.shape[0], 2 * n_sites), dtype=np.int64)
    for e, (i, j) in enumerate(bonds.tolist()):
        d = coords[j] - coords[i] + gains[e] * lengths
        R[e, 2 * j : 2 * j + 2] += d
        R[e, 2 * i : 2 * i + 2] -= d
    free = np.ones(n_sites, dtype=bool)
    free[as_pinned(pinned)] = False
    return R[:, np.repeat(free, 2)]


def null_space_mod(M, ncols, p=P):
    """Basis of the right null space of M over GF(p), shape (ncols - rank, ncols)."""
    if M.size == 0:
        return np.eye(ncols, dtype=np.int64)
    A, piv = rref_mod(M, p)
    free = [c for c in range(ncols) if c not in set(piv)]
    K = np.zeros((len(free), ncols), dtype=np.int64)
    for t, c in enumerate(free):
        K[t, c] = 1
        for i, pc in enumerate(piv):
            K[t, pc] = (-A[i, c]) % p
    return K


def bond_gains(positions, bonds, box):
    """Winding of each bond's minimum image: ``g`` with ``d = x_j - x_i + g L``."""
    pos = np.asarray(positions, dtype=float)
    bonds = as_bonds(bonds)
    plain = pos[bonds[:, 1]] - pos[bonds[:, 0]]
    g = np.zeros(plain.shape, dtype=np.int64)
    for ax in range(2):
        L = box[ax]
        if L is not None and not np.isnan(L):
            g[:, ax] = -np.round(plain[:, ax] / L).astype(np.int64)
    return g


class TorusOracle:
    """Exact fixed-torus answers for a periodic network (gains given per bond).

    Draws are combined as in :class:`MatrixOracle`: the maximal rank over the
    draws, and the "good" draws reaching it; overconstrained if deleting the
    row keeps the rank at some good draw; pairs rigid at every good draw.
    """

    def __init__(self, n_sites, bonds, gains, pinned=None, seed=0):
        self.n = int(n_sites)
        self.bonds = as_bonds(bonds)
        self.gains = np.asarray(gains, dtype=np.int64).reshape(-1, 2)
        self.m = self.bonds.shape[0]
        self.pinned = as_pinned(pinned)
        self.n_free = self.n - self.pinned.size
        draws = [torus_coordinates(self.n, seed, d) for d in range(DRAWS)]
        mats = [torus_rigidity_matrix(self.n, self.bonds, self.gains, x, L, self.pinned) % P
                for x, L in draws]
        ranks = [rank_mod(R) for R in mats]
        self.rank = max(ranks) if ranks else 0
        good = [i for i, r in enumerate(ranks) if r == self.rank]
        self._draws = [draws[i] for i in good]
        self._mats = [mats[i] for i in good]
        self._cache = {}

    @property
    def dof(self) -> int:
        return 2 * self.n_free - self.rank

    @property
    def n_trivial(self) -> int:
        return 0 if self.pinned.size or self.n == 0 else 2

    @property
    def n_redundant(self) -> int:
        return self.m - self.rank

    def is_basis(self, mask) -> bool:
        mask = np.asarray(mask, dtype=bool)
        if int(mask.sum()) != self.rank:
            return False
        return self.rank == 0 or any(rank_mod(R[mask]) == self.rank for R in self._mats)

    def overconstrained(self) -> np.ndarray:
        if "over" not in self._cache:
            out = np.zeros(self.m, dtype=bool)
            for e in range(self.m):
                keep = np.ones(self.m, dtype=bool)
                keep[e] = False
                out[e] = any(rank_mod(R[keep]) == self.rank for R in self._mats)
            self._cache["over"] = out
        return self._cache["over"]

    def _kernels(self):
        """Per good draw: (positions, lengths, null-space basis over the
        columns of *all* sites, pinned columns zero)."""
        if "ker" not in self._cache:
            out = []
            free = np.ones(self.n, dtype=bool)
            free[self.pinned] = False
            cols = np.flatnonzero(np.repeat(free, 2))
            for (x, L), R in zip(self._draws, self._mats):
                K = null_space_mod(R, cols.size)
                full = np.zeros((K.shape[0], 2 * self.n), dtype=np.int64)
                full[:, cols] = K
                out.append((x, L, full))
            self._cache["ker"] = out
        return self._cache["ker"]

    def torus_rigid_pairs(self) -> np.ndarray:
        """(n, n) bool: same velocity in every motion, at every good draw."""
        rig = np.ones((self.n, self.n), dtype=bool)
        for _, _, K in self._kernels():
            V = K.reshape(K.shape[0], self.n, 2)
            same = np.all(V[:, :, None, :] == V[:, None, :, :], axis=(0, 3))
            rig &= same
        return rig

    def _gain_sets(self, u, w):
        """Per good draw, the windings h (over GF(P)) for which a bond u-w
        with winding h is rigid: the solutions of ``K r(h) = 0``, linear in
        h, as ("none",), ("all",), ("point", hx, hy) or ("line", c, a0, a1)
        meaning h[c] = a0 - a1 * h[1 - c] (the other component free)."""
        key = ("gs", u, w)
        if key in self._cache:
            return self._cache[key]
        out = []
        self._cache[key] = out
        for x, L, K in self._kernels():
            if K.shape[0] == 0:
                out.append(("all",))
                continue
            r0 = np.zeros(2 * self.n, dtype=np.int64)
            d = x[w] - x[u]
            r0[2 * w : 2 * w + 2] += d
            r0[2 * u : 2 * u + 2] -= d
            rx = np.zeros(2 * self.n, dtype=np.int64)
            ry = np.zeros(2 * self.n, dtype=np.int64)
            rx[2 * w] += L[0]
            rx[2 * u] -= L[0]
            ry[2 * w + 1] += L[1]
            ry[2 * u + 1] -= L[1]
            c0, cx, cy = ((K @ (r % P)) % P for r in (r0, rx, ry))
            E, piv = rref_mod(np.stack([cx, cy, (-c0) % P], axis=1))
            if 2 in piv:
                out.append(("none",))
            elif len(piv) == 0:
                out.append(("all",))
            elif len(piv) == 2:
                out.append(("point", int(E[0, 2]), int(E[1, 2])))
            else:
                c = piv[0]
                out.append(("line", c, int(E[0, 2]), int(E[0, 1]) if c == 0 else 0))
        return out

    @staticmethod
    def _member(sets, h):
        """Is the integer winding h in every solution set?"""
        hx, hy = int(h[0]) % P, int(h[1]) % P
        for s in sets:
            if s[0] == "none":
                return False
            if s[0] == "point" and (s[1], s[2]) != (hx, hy):
                return False
            if s[0] == "line":
                c, a0, a1 = s[1], s[2], s[3]
                hc, ho = (hx, hy) if c == 0 else (hy, hx)
                if (a0 - a1 * ho - hc) % P:
                    return False
        return True

    def bond_cluster_sites(self) -> list:
        """For each bond: the frozenset of sites of its rigid cluster (see the
        section comment).  The winding h of a site relative to the bond's
        first end is solved for exactly (a point over GF(P), read as a
        signed integer); only when no draw pins it down (lines, whole
        planes) are the integer windings in [-n, n]^2 searched."""
        if "bcs" in self._cache:
            return self._cache["bcs"]
        H = max(self.n, 1)
        grid = [(hx, hy) for hx in range(-H, H + 1) for hy in range(-H, H + 1)]
        out = []
        for e, (a, b) in enumerate(self.bonds.tolist()):
            g = self.gains[e]
            sites = {a, b}
            for w in range(self.n):
                if w == a or w == b:
                    continue
                sa = self._gain_sets(a, w)
                sb = [s if s[0] != "point" else ("point", (s[1] + int(g[0])) % P,
                                                 (s[2] + int(g[1])) % P)
                      for s in self._gain_sets(b, w)]
                sb = [s if s[0] != "line" else self._shift_line(s, g) for s in sb]
                both = sa + sb
                pts = [s for s in both if s[0] == "point"]
                if pts:
                    hx, hy = (v if v < P // 2 else v - P for v in pts[0][1:])
                    cands = [(hx, hy)]
                elif all(s[0] == "all" for s in both):
                    cands = [(0, 0)]
                else:
                    cands = grid
                if any(self._member(both, h) for h in cands):
                    sites.add(w)
            out.append(frozenset(sites))
        self._cache["bcs"] = out
        return out

    @staticmethod
    def _shift_line(s, g):
        """The line {h: h - g on line s} (h[c] = a0 - a1 h[o] shifted by g)."""
        c, a0, a1 = s[1], s[2], s[3]
        gc, go = (int(g[0]), int(g[1])) if c == 0 else (int(g[1]), int(g[0]))
        return ("line", c, (a0 + gc + a1 * go) % P, a1)

    def clusters(self):
        """Set of (sites, torus_rigid, wraps_x, wraps_y) over the bonds' clusters."""
        tr = self.torus_rigid_pairs()
        res = set()
        for e, sites in enumerate(self.bond_cluster_sites()):
            a = int(self.bonds[e, 0])
            torus = bool(all(tr[a, w] for w in sites))
            wx = wy = False
            if torus:
                wx, wy = self._wraps(sites)
            res.add((sites, torus, wx, wy))
        return res

    def _wraps(self, sites):
        """Nonzero net winding of a cycle among the bonds inside ``sites``
        (every winding: a torus-rigid cluster)."""
        pot = {}
        wx = wy = False
        inside = [e for e, (u, v) in enumerate(self.bonds.tolist())
                  if u in sites and v in sites]
        adj = {}
        for e in inside:
            u, v = self.bonds[e].tolist()
            adj.setdefault(u, []).append((v, self.gains[e]))
            adj.setdefault(v, []).append((u, -self.gains[e]))
        for s0 in adj:
            if s0 in pot:
                continue
            pot[s0] = np.zeros(2, dtype=np.int64)
            stack = [s0]
            while stack:
                u = stack.pop()
                for v, g in adj[u]:
                    if v not in pot:
                        pot[v] = pot[u] + g
                        stack.append(v)
        for e in inside:
            u, v = self.bonds[e].tolist()
            c = pot[v] - pot[u] - self.gains[e]
            wx |= bool(c[0])
            wy |= bool(c[1])
        return wx, wy

    def region_labels(self) -> np.ndarray:
        """Region label per bond (-1: in no circuit), from the fundamental
        circuits of the greedy basis (columns of RREF(R^T)), merged over the
        good draws whose greedy basis is the earliest (as MatrixOracle)."""
        if "regions" in self._cache:
            return self._cache["regions"]
        data = []
        for R in self._mats:
            if self.m == 0 or R.shape[1] == 0:
                data.append(((), np.zeros((0, self.m), dtype=np.int64)))
            else:
                A, piv = rref_mod(R.T)
                data.append((tuple(piv), A))
        basis = min(k for k, _ in data) if data else ()
        uf = _UnionFind(self.m)
        inc = np.zeros(self.m, dtype=bool)
        for key, A in data:
            if key != basis:
                continue
            inb = set(key)
            for e in range(self.m):
                if e in inb:
                    continue
                inc[e] = True
                coef = A[: len(key), e] if A.size else np.zeros(0, dtype=np.int64)
                for i in np.flatnonzero(coef).tolist():
                    inc[key[i]] = True
                    uf.union(e, key[i])
        roots = {}
        lab = np.full(self.m, -1, dtype=np.int64)
        for e in range(self.m):
            if inc[e]:
                lab[e] = roots.setdefault(uf.find(e), len(roots))
        self._cache["regions"] = lab
        return lab

# =====================================================================
# Frictional disk packings (oracles for rigidity.frictional)
# =====================================================================
# Everything below is independent of rigidity.frictional and of every package
# kernel: numpy only.
#
# * frictional_matrix: the frictional rigidity matrix in the unit-vector form
#   of the definition.  Per contact (i, j) with unit normal n = (x_j - x_i)/|.|
#   and tangent t = perp(n) = (-n_y, n_x): the normal row n.(u_j - u_i) and,
#   for a sticking contact, the tangential row t.(u_j - u_i) - r_i th_i -
#   r_j th_j.  Columns (u_x, u_y, th) per disk; pinned disks lose their three.
# * fr_svd: its rank by SVD with a checked gap (the largest dropped singular
#   value must be below FR_DROP * s_max and the smallest kept one above
#   FR_KEEP * s_max, else AssertionError: the packing is too close to special
#   to be judged by floats), with bases of the right and left null spaces.
# * fr_clusters / fr_overconstrained: rigid clusters (disks moving as one
#   rigid body, rotation included, in every motion of the null space) and
#   contacts in the support of the left null space (self-stress).
# * builders of exactly touching packings (contact gaps ~1e-15, every other
#   gap > FR_CLEAR): two-contact growth with or without a pinned floor,
#   three-contact (Apollonius) placements, closed rings anchored to pinned
#   disks.
# * fr_count_rank: the count rule of issue 16 by brute force over subsets
#   (tiny packings), and fr_plain33_rank: the plain (3,3) multigraph count.

#: singular values below FR_DROP * s_max are zero ...
FR_DROP = 1e-9
#: ... and those kept must exceed FR_KEEP * s_max (else the gap is unclear)
FR_KEEP = 1e-5
#: every pair of disks that is not a contact has a gap above FR_CLEAR
FR_CLEAR = 1e-4
#: a pair of disks with |gap| below FR_TOUCH is a contact
FR_TOUCH = 1e-9


def frictional_matrix(positions, radii, contacts, sliding=None, pinned=None):
    """Unit-vector frictional rigidity matrix; returns (M, row_contact)."""
    x = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    c = as_bonds(contacts)
    n = x.shape[0]
    sl = np.zeros(c.shape[0], bool) if sliding is None else np.asarray(sliding, bool)
    rows, owner = [], []
    for e, (i, j) in enumerate(c.tolist()):
        d = x[j] - x[i]
        nv = d / np.hypot(*d)
        tv = np.array([-nv[1], nv[0]])
        row = np.zeros(3 * n)
        row[3 * i : 3 * i + 2] = -nv
        row[3 * j : 3 * j + 2] = nv
        rows.append(row)
        owner.append(e)
        if not sl[e]:
            row = np.zeros(3 * n)
            row[3 * i : 3 * i + 2] = -tv
            row[3 * j : 3 * j + 2] = tv
            row[3 * i + 2] -= r[i]
            row[3 * j + 2] -= r[j]
            rows.append(row)
            owner.append(e)
    M = np.array(rows).reshape(len(rows), 3 * n)
    free = np.ones(n, bool)
    free[as_pinned(pinned)] = False
    return M[:, np.repeat(free, 3)], np.array(owner, dtype=np.int64)


def fr_svd(positions, radii, contacts, sliding=None, pinned=None):
    """SVD rank with a checked gap; returns (rank, right_null, left_null, M, owner)."""
    M, owner = frictional_matrix(positions, radii, contacts, sliding, pinned)
    m, k = M.shape
    if m == 0 or k == 0:
        return 0, np.eye(k), np.eye(m), M, owner
    U, s, Vt = np.linalg.svd(M)
    top = s[0]
    rank = int(np.count_nonzero(s > FR_DROP * top))
    if rank < s.size:
        assert s[rank] < FR_DROP * top
    if rank:
        assert s[rank - 1] > FR_KEEP * top, f"unclear SVD gap: {s[rank - 1] / top:.3g}"
    return rank, Vt[rank:].T, U[:, rank:], M, owner


def fr_clusters(positions, radii, contacts, sliding=None, pinned=None, tol=1e-7):
    """Partition of the disks into rigid clusters (frozenset of frozensets).

    Each disk i follows, in a motion (u, th), the rigid motion of the plane
    with angular velocity th_i and velocity field v_i + th_i perp(y), where
    v_i = u_i - th_i perp(x_i); two disks are in one cluster iff these agree
    for every vector of the null space.  Pinned disks follow the zero motion."""
    x = np.asarray(positions, dtype=float)
    n = x.shape[0]
    _, K, _, _, _ = fr_svd(positions, radii, contacts, sliding, pinned)
    free = np.ones(n, bool)
    free[as_pinned(pinned)] = False
    full = np.zeros((3 * n, K.shape[1]))
    full[np.repeat(free, 3)] = K
    sig = np.zeros((n, 3, K.shape[1]))
    for i in range(n):
        u = full[3 * i : 3 * i + 2]
        th = full[3 * i + 2]
        sig[i, 0] = th
        sig[i, 1] = u[0] + th * x[i, 1]
        sig[i, 2] = u[1] - th * x[i, 0]
    labels = list(range(n))
    for i in range(n):
        for j in range(i):
            if labels[j] == j and np.abs(sig[i] - sig[j]).max(initial=0) < tol:
                labels[i] = j
                break
    return partition(labels)


def fr_overconstrained(positions, radii, contacts, sliding=None, pinned=None, tol=1e-7):
    """Contacts with a row in the support of the left null space (self-stress)."""
    c = as_bonds(contacts)
    _, _, L, _, owner = fr_svd(positions, radii, contacts, sliding, pinned)
    out = np.zeros(c.shape[0], bool)
    if L.shape[1]:
        hit = np.abs(L).max(axis=1) > tol
        out[owner[hit]] = True
    return out


# ------------------------------------------------------------- builders
def touching_contacts(positions, radii, touch=FR_TOUCH):
    """All pairs whose gap |x_i - x_j| - r_i - r_j is below ``touch`` in size;
    asserts every other gap exceeds FR_CLEAR."""
    x = np.asarray(positions, float)
    r = np.asarray(radii, float)
    out = []
    for i in range(x.shape[0]):
        for j in range(i + 1, x.shape[0]):
            g = np.hypot(*(x[j] - x[i])) - r[i] - r[j]
            if abs(g) < touch:
                out.append((i, j))
            else:
                assert g > FR_CLEAR, f"disks {i}, {j} neither touch nor clear: gap {g}"
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def _clear_of(x, r, pos, rad, skip):
    for k in range(len(pos)):
        if k in skip:
            continue
        if np.hypot(*(x - pos[k])) - r - rad[k] <= FR_CLEAR:
            return False
    return True


def _touch_two(xi, ri, xj, rj, r, upper=True):
    a, b = ri + r, rj + r
    d = xj - xi
    D = np.hypot(*d)
    if not abs(a - b) < D < a + b:
        return None
    t = (a * a - b * b + D * D) / (2 * D)
    h = np.sqrt(max(a * a - t * t, 0.0))
    e = d / D
    p = np.array([-e[1], e[0]])
    c1, c2 = xi + t * e + h * p, xi + t * e - h * p
    return max(c1, c2, key=lambda c: c[1]) if upper else (c1, c2)


def _touch_three(X, R):
    """Disk externally tangent to three disks (centres X, radii R): a list of
    (centre, radius) with radius > 0, Newton-polished."""
    (x1, x2, x3), (r1, r2, r3) = X, R
    A = np.array([2 * (x2 - x1), 2 * (x3 - x1)])
    bb = np.array([r2 - r1, r3 - r1]) * 2
    c = np.array([x2 @ x2 - x1 @ x1 - r2 * r2 + r1 * r1, x3 @ x3 - x1 @ x1 - r3 * r3 + r1 * r1])
    if abs(np.linalg.det(A)) < 1e-12:
        return []
    Ai = np.linalg.inv(A)
    x0, x1d = Ai @ c, Ai @ (-bb)  # centre = x0 + r * x1d  (from A x + bb r = c)
    q = x0 - x1
    qa = x1d @ x1d - 1.0
    qb = 2 * (q @ x1d) - 2 * r1
    qc = q @ q - r1 * r1
    out = []
    disc = qb * qb - 4 * qa * qc
    if disc < 0 or abs(qa) < 1e-14:
        return out
    for s in (1, -1):
        rr = (-qb + s * np.sqrt(disc)) / (2 * qa)
        if rr <= 0:
            continue
        z = np.array([*(x0 + rr * x1d), rr])
        for _ in range(6):  # Newton on |x - x_a| - r - r_a = 0
            F = np.array([np.hypot(*(z[:2] - Xa)) - z[2] - Ra for Xa, Ra in zip(X, R)])
            J = np.array([[*((z[:2] - Xa) / np.hypot(*(z[:2] - Xa))), -1.0] for Xa in X])
            if abs(np.linalg.det(J)) < 1e-9:
                break
            z = z - np.linalg.solve(J, F)
        F = np.array([np.hypot(*(z[:2] - Xa)) - z[2] - Ra for Xa, Ra in zip(X, R)])
        if np.abs(F).max() < 1e-13 and z[2] > 0:
            out.append((z[:2].copy(), float(z[2])))
    return out


def build_growth(n, seed, floor=0, pin_floor=True, three=0.0, rmin=0.5, rmax=1.0):
    """Touching packing grown by placements touching two disks (the upper
    solution, as in deposition) or, with probability ``three``, three disks
    (Apollonius).  ``floor`` disks on y = 0 (pinned if ``pin_floor``) start it;
    without a floor, two touching disks do.  Returns (positions, radii, pinned)."""
    rng = np.random.default_rng([seed, 16])
    pos, rad = [], []
    if floor:
        xcur = 0.0
        for _ in range(floor):
            r = rng.uniform(rmin, rmax)
            pos.append(np.array([xcur + r, 0.0]))
            rad.append(r)
            xcur += 2 * r + rng.uniform(0.2, 1.2) * rmin
    else:
        r0, r1 = rng.uniform(rmin, rmax, 2)
        pos += [np.array([0.0, 0.0]), np.array([r0 + r1, 0.0])]
        rad += [r0, r1]
    pinned = list(range(floor)) if (floor and pin_floor) else []
    tries = 0
    while len(pos) < n + (floor if floor else 0) and tries < 200 * n:
        tries += 1
        m = len(pos)
        i = int(rng.integers(m))
        near = [j for j in range(m) if j != i and np.hypot(*(pos[j] - pos[i])) < rad[i] + rad[j]
                + 2 * rmax]
        if not near:
            continue
        if rng.random() < three and len(near) >= 2:
            j, k = rng.choice(near, 2, replace=False)
            sols = _touch_three([pos[i], pos[j], pos[k]], [rad[i], rad[j], rad[k]])
            sols = [s for s in sols if rmin * 0.2 <= s[1] <= rmax * 1.5]
            if not sols:
                continue
            x, r = sols[int(rng.integers(len(sols)))]
            skip = {i, int(j), int(k)}
        else:
            j = int(rng.choice(near))
            r = rng.uniform(rmin, rmax)
            x = _touch_two(pos[i], rad[i], pos[j], rad[j], r)
            if x is None:
                continue
            skip = {i, j}
        if floor and x[1] < 0:
            continue
        if _clear_of(x, r, pos, rad, skip):
            pos.append(x)
            rad.append(r)
    return np.array(pos), np.array(rad), np.array(pinned, dtype=np.int64)


def build_ring(m, seed, anchored=True, r_ring=1.0):
    """A closed ring of m equal disks (regular polygon of touching disks);
    with ``anchored``, each ring disk touches two pinned disks outside.
    Returns (positions, radii, pinned, ring_contacts_mask_fn) where the
    contacts of the ring itself are those between two ring disks."""
    rng = np.random.default_rng([seed, 61])
    rho = r_ring / np.sin(np.pi / m)
    phase = rng.uniform(0, 2 * np.pi)
    pos = [rho * np.array([np.cos(phase + 2 * np.pi * k / m), np.sin(phase + 2 * np.pi * k / m)])
           for k in range(m)]
    rad = [r_ring] * m
    pinned = []
    if anchored:
        for k in range(m):
            a = phase + 2 * np.pi * k / m
            for s in (-1, 1):
                ra = r_ring * rng.uniform(0.2, 0.35)
                b = a + s * rng.uniform(0.4, 0.7)
                pos.append(pos[k] + (r_ring + ra) * np.array([np.cos(b), np.sin(b)]))
                rad.append(ra)
                pinned.append(len(pos) - 1)
    return np.array(pos), np.array(rad), np.array(pinned, dtype=np.int64)


def random_sliding(contacts, seed, p_slide):
    """Boolean sliding mask, each contact sliding with probability p_slide."""
    rng = np.random.default_rng([seed, 7])
    return rng.random(as_bonds(contacts).shape[0]) < p_slide


# ------------------------------------------------------- count rules (tiny)
def _elements(contacts, sliding):
    c = as_bonds(contacts)
    sl = np.zeros(c.shape[0], bool) if sliding is None else np.asarray(sliding, bool)
    el = []  # (i, j, is_tangent)
    for e, (i, j) in enumerate(c.tolist()):
        el.append((i, j, False))
        if not sl[e]:
            el.append((i, j, True))
    return el


def _bipartite_pieces(verts, tangent_edges, odd_loops=()):
    """Number of connected pieces without odd cycle (and without an odd loop)
    of the graph (verts, tangent_edges)."""
    verts = list(verts)
    adj = {v: [] for v in verts}
    for a, b in tangent_edges:
        adj[a].append(b)
        adj[b].append(a)
    colour = {}
    count = 0
    for v0 in verts:
        if v0 in colour:
            continue
        colour[v0] = 0
        stack, ok = [v0], v0 not in odd_loops
        while stack:
            v = stack.pop()
            for w in adj[v]:
                if w not in colour:
                    colour[w] = 1 - colour[v]
                    ok = ok and w not in odd_loops
                    stack.append(w)
                elif colour[w] == colour[v]:
                    ok = False
        count += ok
    return count


def fr_count_rank(n, contacts, sliding=None, pinned=None):
    """Rank of the count rule of issue 16 (greedy, brute force over subsets):
    a set F of elements (normal per contact, tangent per sticking contact) is
    independent iff |F[X]| <= 3|X| - 3 - beta_F(X) for every set X of vertices
    spanning an element.  Pinned disks: contracted to one ground vertex g that
    carries an odd loop (never bipartite) -- see the test for how this
    extension is checked.  Exponential: n (after contraction) <= ~10."""
    pin = set(as_pinned(pinned).tolist())
    if len(pin) >= 2:
        g = min(pin)
        relabel = {v: (g if v in pin else v) for v in range(n)}
        odd = {g}
    else:
        relabel = {v: v for v in range(n)}
        odd = set()
    els = [(relabel[i], relabel[j], t) for i, j, t in _elements(contacts, sliding)]
    verts = sorted(set(relabel.values()))
    F = []
    for el in els:
        if el[0] == el[1] and el[0] in odd:
            continue  # two pinned disks: a zero row
        F.append(el)
        ok = True
        ends = {el[0], el[1]}
        others = [v for v in verts if v not in ends]
        for k in range(len(others) + 1):
            for extra in itertools.combinations(others, k):
                X = ends | set(extra)
                inside = [f for f in F if f[0] in X and f[1] in X]
                beta = _bipartite_pieces(X, [(a, b) for a, b, t in inside if t],
                                         odd & X)
                if len(inside) > 3 * len(X) - 3 - beta:
                    ok = False
                    break
            if not ok:
                break
        if not ok:
            F.pop()
    return len(F)


def fr_plain33_rank(n, contacts, sliding=None, pinned=None):
    """The plain (3,3) multigraph count (RigidLibrary's rule): one edge per
    contact plus a parallel one per sticking contact; |F[X]| <= 3|X| - 3.
    Pinned disks contracted to one vertex whose elements are discarded when
    both ends are pinned; brute force (tiny n)."""
    pin = set(as_pinned(pinned).tolist())
    g = min(pin) if pin else None
    relabel = {v: (g if v in pin else v) for v in range(n)}
    edges = [(relabel[i], relabel[j]) for i, j, _ in _elements(contacts, sliding)]
    edges = [e for e in edges if e[0] != e[1]]
    nv = len(set(relabel.values()))
    vmap = {v: k for k, v in enumerate(sorted(set(relabel.values())))}
    edges = [(vmap[a], vmap[b]) for a, b in edges]
    rank = 0
    F = []
    for e in edges:
        F.append(e)
        if is_sparse(nv, F, 3, 3):
            rank += 1
        else:
            F.pop()
    return rank


def fr_residue(value, p=P) -> int:
    """A float as the exact dyadic rational it is, reduced mod p (fractions)."""
    from fractions import Fraction

    q = Fraction(float(value))
    return q.numerator % p * pow(q.denominator % p, p - 2, p) % p


def fr_poly_matrix_mod(positions, radii, contacts, sliding=None, pinned=None, p=P):
    """The polynomial rows of rigidity.frictional, exactly (Fractions, then
    mod p), dense, columns (u_x, u_y, th) per free disk in disk order, rows
    per contact (normal, then tangential if sticking):
    d.(u_j - u_i) and (r_i + r_j) perp(d).(u_j - u_i) - |d|^2 (r_i th_i + r_j th_j)."""
    from fractions import Fraction

    x = [[Fraction(float(a)) for a in row] for row in np.asarray(positions, float)]
    r = [Fraction(float(a)) for a in np.asarray(radii, float)]
    c = as_bonds(contacts)
    n = len(r)
    sl = np.zeros(c.shape[0], bool) if sliding is None else np.asarray(sliding, bool)
    rows = []

    def red(q):
        return q.numerator % p * pow(q.denominator % p, p - 2, p) % p

    for e, (i, j) in enumerate(c.tolist()):
        d = (x[j][0] - x[i][0], x[j][1] - x[i][1])
        row = [Fraction(0)] * (3 * n)
        row[3 * i], row[3 * i + 1] = -d[0], -d[1]
        row[3 * j], row[3 * j + 1] = d[0], d[1]
        rows.append(row)
        if not sl[e]:
            s, pd, d2 = r[i] + r[j], (-d[1], d[0]), d[0] ** 2 + d[1] ** 2
            row = [Fraction(0)] * (3 * n)
            row[3 * i], row[3 * i + 1] = -s * pd[0], -s * pd[1]
            row[3 * j], row[3 * j + 1] = s * pd[0], s * pd[1]
            row[3 * i + 2] = -d2 * r[i]
            row[3 * j + 2] = -d2 * r[j]
            rows.append(row)
    free = np.ones(n, bool)
    free[as_pinned(pinned)] = False
    keep = np.repeat(free, 3)
    M = np.array([[red(q) for q, k in zip(row, keep) if k] for row in rows], dtype=np.int64)
    return M.reshape(len(rows), int(keep.sum()))


def fr_greedy_independent(M, p=P):
    """Row k is independent iff it raises the GF(p) rank of rows 0..k."""
    out, prev = [], 0
    for k in range(M.shape[0]):
        rk = rank_mod(M[: k + 1], p)
        out.append(rk > prev)
        prev = rk
    return np.array(out, dtype=bool)


def ldexp_exact(m, e) -> float:
    """``m * 2**e`` as the float nearest to the exact rational value (Python's
    int true division is correctly rounded), ``+-inf`` beyond the float range,
    and a signed zero kept as it is: the oracle of the pile's field kernel."""
    from fractions import Fraction
    m = float(m)
    if m == 0.0 or not np.isfinite(m):
        return m
    q = Fraction(m) * (Fraction(2) ** int(e))
    try:
        return q.numerator / q.denominator
    except OverflowError:
        return float(np.copysign(np.inf, m))


def srl_codes(u, p_S) -> np.ndarray:
    """The class of each uniform of a pile's S/R/L rule, the oracle of
    ``granular.model._lattice_kernels.draw_codes``: 0 if ``u < p_S`` (S),
    else 1 if ``u < p_S + (1 - p_S) / 2`` (R on a coin tie), else 2 (L)."""
    coin = p_S + (1 - p_S) / 2
    return np.array([0 if x < p_S else (1 if x < coin else 2) for x in map(float, u)],
                    dtype=np.int8)


def bond_check(bonds, n_sites, merge=False):
    """Oracle of ``rigidity._validation._bond_check_kernel`` by a comparison
    sort (the validation's former numpy path): ``(code, i, j, keep)``."""
    arr = np.asarray(bonds, dtype=np.int64).reshape(-1, 2)
    m = arr.shape[0]
    keep = np.ones(m, dtype=bool)
    out = (arr < 0) | (arr >= n_sites)
    if out.any():
        return 1, int(np.flatnonzero(out.any(axis=1))[0]), 0, keep
    loops = arr[:, 0] == arr[:, 1]
    if loops.any():
        return 2, int(np.flatnonzero(loops)[0]), 0, keep
    lo = np.minimum(arr[:, 0], arr[:, 1])
    hi = np.maximum(arr[:, 0], arr[:, 1])
    order = np.argsort(lo * max(n_sites, 1) + hi, kind="stable")
    sk = (lo * max(n_sites, 1) + hi)[order]
    dup = np.flatnonzero(sk[1:] == sk[:-1])
    if not dup.size:
        return 0, 0, 0, keep
    if not merge:
        i, j = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
        return 3, i, j, keep
    keep[order[dup + 1]] = False
    return 4, 0, 0, keep


def first_appearance_labels(labels):
    """Labels (-1: none) renumbered 0, 1, ... by first appearance, with a
    dict; ``(new_labels, old_of_new)``."""
    new_of_old, out = {}, []
    for c in map(int, labels):
        if c < 0:
            out.append(-1)
            continue
        if c not in new_of_old:
            new_of_old[c] = len(new_of_old)
        out.append(new_of_old[c])
    return np.array(out, dtype=np.int32), list(new_of_old)


def region_labels(m, uf, uf_flag):
    """Oracle of ``rigidity.pebble._cluster_kernels.region_labels_kernel``:
    the union-find root of each bond's element ``2b`` (followed one parent
    at a time), kept where flagged, labelled by first appearance."""
    def root(x):
        while uf[x] != x:
            x = uf[x]
        return x

    raw = []
    for b in range(m):
        r = root(2 * b)
        raw.append(r if uf_flag[r] else -1)
    labels, old = first_appearance_labels(raw)
    return len(old), labels


def bond_results(perm, independent, region):
    """Oracle of ``rigidity.pebble._cluster_kernels.bond_results_kernel``:
    game-order flags and region labels moved to input order, the labels
    renumbered by first appearance there."""
    m = len(independent)
    perm = list(range(m)) if perm is None else [int(x) for x in perm]
    ind = np.zeros(m, dtype=bool)
    raw = np.full(m, -1, dtype=np.int64)
    for i in range(m):
        ind[perm[i]] = independent[i]
        raw[perm[i]] = region[i]
    labels, old = first_appearance_labels(raw)
    return len(old), ind, raw >= 0, labels


def cluster_lists(bond_cluster, cl_ptr, cl_sites, n):
    """Oracle of ``rigidity.pebble._cluster_kernels.cluster_lists_kernel``:
    clusters renumbered by first appearance in bond order, each cluster's
    site list as given, and every site's clusters in increasing label."""
    bc, old_of_new = first_appearance_labels(bond_cluster)
    lists = [[int(v) for v in cl_sites[cl_ptr[o]:cl_ptr[o + 1]]] for o in old_of_new]
    ptr = np.zeros(len(lists) + 1, dtype=np.int32)
    ptr[1:] = np.cumsum([len(x) for x in lists])
    sites = np.array([v for x in lists for v in x], dtype=np.int32)
    of_site = [[c for c, x in enumerate(lists) if v in x] for v in range(n)]
    site_ptr = np.zeros(n + 1, dtype=np.int32)
    site_ptr[1:] = np.cumsum([len(x) for x in of_site])
    site_clusters = np.array([c for x in of_site for c in x], dtype=np.int32)
    return bc, ptr, sites, site_ptr, site_clusters
