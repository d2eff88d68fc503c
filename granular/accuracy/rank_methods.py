"""Part 4 of the accuracy report: the rank of the rigidity matrix from the
pebble game (the generic rank) against numerical rank rules (SVD thresholds,
sparse QR) on jittered and on perfect lattices."""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.sparse as sp

from rigidity import Network, decompose, rigidity_matrix, triangular_lattice
from rigidity.exceptions import InvalidInputError

from .._validation import check_float_list, check_int_list, check_repeats
from .rows import AccuracyRow, timed

__all__ = ["numerical_ranks", "sparse_qr_rank", "rank_methods"]

_EPS = float(np.finfo(float).eps)


def numerical_ranks(R, rel_tols=(1e-12, 1e-8, 1e-4)):
    """Ranks of a (small, dense) matrix from one SVD.

    ``"default"``: :func:`numpy.linalg.matrix_rank`'s rule ``s > s_max
    max(m, n) eps``; ``"rtol=x"``: ``s > x s_max``; ``"gap"``: the position
    of the largest ratio ``s_i / s_(i+1)`` of consecutive singular values.
    Returns ``(dict of ranks, singular values)``.  Cost: one dense SVD,
    O(m n min(m, n)) (6 s for 2000 x 2000 on a shared core).

    Examples
    --------
    >>> import numpy as np
    >>> ranks, s = numerical_ranks(np.outer([1.0, 2.0, 3.0], [1.0, 1.0]), rel_tols=(1e-8,))
    >>> ranks
    {'default': 1, 'rtol=1e-08': 1, 'gap': 1}
    """
    M = R.toarray() if sp.issparse(R) else np.asarray(R, dtype=float)
    s = np.linalg.svd(M, compute_uv=False)
    out = {}
    if s.size == 0 or s[0] == 0:
        return {"default": 0, "gap": 0, **{f"rtol={x:g}": 0 for x in rel_tols}}, s
    out["default"] = int((s > s[0] * max(M.shape) * _EPS).sum())
    for x in rel_tols:
        out[f"rtol={x:g}"] = int((s > x * s[0]).sum())
    floor = s[0] * _EPS * 1e-3
    ls = np.log(np.maximum(s, floor))
    gaps = ls[:-1] - ls[1:]
    out["gap"] = int(np.argmax(gaps) + 1) if gaps.size and gaps.max() > math.log(1e3) \
        else int(s.size)
    return out, s


def sparse_qr_rank(R):
    """Rank estimate of SuiteSparseQR (``sparseqr.rz`` with SPQR's default
    tolerance ``20 (m + n) eps max_j |A_j|``, i.e. ``tolerance=-2``: the
    wrapper's own default, 0, drops only exactly zero columns), or None when
    the optional package ``sparseqr`` is not installed.

    >>> import numpy as np
    >>> r = sparse_qr_rank(np.outer([1.0, 2.0, 3.0], [1.0, 1.0]))
    >>> r is None or r == 1
    True
    """
    try:
        import sparseqr
    except ImportError:
        return None
    C = sp.coo_matrix(R)
    _, _, _, rank = sparseqr.rz(C, np.zeros((C.shape[0], 1)), tolerance=-2)
    return int(rank)


def _jittered(L, p, seed, jitter):
    ss = np.random.SeedSequence(seed)
    a, b = ss.spawn(2)
    lat = triangular_lattice(L, p, periodic=False, seed=np.random.default_rng(a))
    pos = lat.positions
    if jitter > 0:
        pos = pos + jitter * np.random.default_rng(b).standard_normal(pos.shape)
    return Network(pos, lat.bonds)


def rank_methods(sizes, *, p_values=(0.66, 1.0), samples=2, jitter=0.02, dense_max_sites=1024,
                 rel_tols=(1e-12, 1e-8, 1e-4), repeats=3, seed=3):
    """Part 4: rank of the rigidity matrix, pebble game vs numerical methods.

    Networks: open ``L x L`` triangular lattices (``L`` in ``sizes``),
    bond-diluted with each ``p``, ``samples`` per ``(L, p)`` (seed
    ``SeedSequence([seed, L, i, s])``), no pinned site (so every rank
    counts the 3 trivial motions).  Two geometries of the same graphs:
    ``"generic"`` (every site moved by ``jitter`` times a normal deviate)
    and ``"perfect"`` (the lattice itself).  Ranks of ``R``: the pebble game
    (:func:`rigidity.decompose`, the generic rank, exact), the SVD rules of
    :func:`numerical_ranks` (dense, only for ``L^2 <= dense_max_sites``),
    and SuiteSparseQR if ``sparseqr`` is installed.

    Error of a method = mean over the networks of ``|rank - pebble rank|``;
    ``extra``: the number of networks where they disagree, the signed
    differences.  On ``"generic"`` a disagreement is a numerical error; on
    ``"perfect"`` the numerical rank is expected to be lower (straight lines
    of bonds are not generic): that is physics, not an error of either.
    Times: pebble game median of ``repeats``; SVD and QR one run each (the
    SVD serves all its rules); building the matrices not timed.

    Returns
    -------
    list of AccuracyRow

    Examples
    --------
    >>> rows = rank_methods([6], samples=1, repeats=1)
    >>> [(r.table, r.method, r.extra["disagreements"]) for r in rows
    ...  if r.method in ("pebble", "svd default")]      # doctest: +NORMALIZE_WHITESPACE
    [('generic', 'pebble', 0), ('generic', 'svd default', 0),
     ('perfect', 'pebble', 0), ('perfect', 'svd default', 0)]
    """
    sizes = check_int_list(sizes, "sizes", 2)
    p_values = check_float_list(p_values, "p_values", 0.0, 1.0 + 1e-12)
    samples = check_int_list([samples], "samples")[0]
    if not (isinstance(jitter, (int, float)) and 0 < jitter < 0.2):
        raise InvalidInputError(f"jitter must be in (0, 0.2); got {jitter!r}")
    rel_tols = check_float_list(rel_tols, "rel_tols")
    repeats = check_repeats(repeats)
    rows = []
    for geometry in ("generic", "perfect"):
        for L in sizes:
            acc = {}
            for i, p in enumerate(p_values):
                for s in range(samples):
                    net = _jittered(L, p, [seed, L, i, s], jitter if geometry == "generic"
                                    else 0.0)
                    t, _, d = timed(lambda: decompose(net), repeats)
                    acc.setdefault("pebble", []).append((d.rank, t))
                    R, _ = rigidity_matrix(net)
                    if L * L <= dense_max_sites:
                        t0 = time.perf_counter()
                        ranks, _ = numerical_ranks(R, rel_tols)
                        t = time.perf_counter() - t0
                        for key, rk in ranks.items():
                            acc.setdefault(f"svd {key}", []).append((rk - d.rank, t))
                    t0 = time.perf_counter()
                    rk = sparse_qr_rank(R)
                    t = time.perf_counter() - t0
                    if rk is not None:
                        acc.setdefault("spqr", []).append((rk - d.rank, t))
            n = L * L
            for method, vals in acc.items():
                diffs = [v[0] for v in vals] if method != "pebble" else [0] * len(vals)
                ranks = [v[0] for v in vals] if method == "pebble" else None
                ex = dict(L=L, n_networks=len(vals), disagreements=int(sum(x != 0 for x in diffs)),
                          differences=diffs, p_values=p_values, samples=samples,
                          jitter=jitter if geometry == "generic" else 0.0)
                if ranks is not None:
                    ex["ranks"] = ranks
                note = "reference (generic rank)" if method == "pebble" else (
                    "numerical rank of a non-generic geometry: physics, not error"
                    if geometry == "perfect" else "")
                rows.append(AccuracyRow(4, geometry, method, n, None,
                                        float(np.mean(np.abs(diffs))),
                                        float(np.median([v[1] for v in vals])),
                                        repeats if method == "pebble" else 1, ex, note))
            if "spqr" not in acc:
                rows.append(AccuracyRow(4, geometry, "spqr", n, None, None, None, 0,
                                        dict(L=L), "not run: sparseqr not installed"))
    return rows
