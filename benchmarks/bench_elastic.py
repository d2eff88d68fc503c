"""Accuracy costs time: the linear elastic solvers against a high-precision reference.

Run (from the repository root, with the package and the test oracle importable)::

    python benchmarks/bench_elastic.py                         # L = 7 .. 590
    python benchmarks/bench_elastic.py --sizes 7 10 32 --repeats 3 --json out.json
    python benchmarks/bench_elastic.py --sizes 590 --no-lambda --time-limit 300 \
        --options splu cholmod cg:1e-08 cg:1e-12 "solve_elastic direct"   # ~10^6 bonds

Networks.  ``triangular_lattice(L, p, periodic=False, seed)`` with positions
jittered by 0.02 (generic geometry: no straight lines of bonds, which are
mechanisms the pebble game does not see), the bottom row pinned, free sites
with fewer than two bonds pruned repeatedly (dangling ends), and the seed
advanced until the pebble game finds no floppy mode (falls back to p = 1).
Gravity ``F = (0, -1)`` on every free site, mismatches ``eps = 0.01 N(0, 1)``,
stiffness either 1 ("unit") or log-uniform in [0.1, 10] ("random").

What is solved: ``A u = b`` with ``A = R^T K R`` (SPD here), ``b = F + R^T K
eps``; forces ``f = k (eps - R u)``.  The options:

* ``splu``: ``scipy.sparse.linalg.splu(A)`` (SuperLU, COLAMD, default
  pivoting), one solve, no refinement.
* ``cholmod``: scikit-sparse CHOLMOD (``sksparse.cholmod.cholesky``,
  supernodal LL^T, AMD/METIS ordering), if importable.  scikit-sparse
  0.5.0 (the newest) does not build against Debian 12's SuiteSparse 5.12;
  ``apt-get install libsuitesparse-dev`` then ``pip install
  scikit-sparse==0.4.16`` does.
* ``cg``, ``minres``: scipy, Jacobi (diagonal) preconditioner, ``rtol`` =
  the tolerance (relative residual of the preconditioned system).
* ``lsqr``: scipy LSQR on the weighted least-squares forms, two solves: the
  mismatch part ``min ||K^1/2 R u - K^1/2 eps||`` and the load part as the
  minimum-norm solution ``g`` of ``(K^1/2 R)^T g = -F`` (``f_load = K^1/2 g``
  is the load stress of least complementary energy ``sum f^2 / k``, i.e.
  the elastic one); ``atol = btol =`` the tolerance.  It gives forces only
  (no displacement error reported).
* ``solve_elastic``: the package (``method="direct"``: SuperLU + iterative
  refinement in force form, and ``method="minres"``), with the pebble-game
  decomposition precomputed (not timed).

The assembly of ``R`` and ``A`` (common to all scipy options) is not timed.

References.  ``mp50``: :class:`rigidity.testing.mp_elastic.MPElastic` (mpmath, 50 digits,
dense LU; only for n_free <= ``--mp-max-free``), its time is shown in its own
row.  ``ld-refined``: SuperLU in float64 + iterative refinement with the
residual ``F + R^T f`` and the forces computed in ``numpy.longdouble``
(x86 80-bit, eps 1.1e-19; unit vectors also in longdouble from the float64
positions), until the corrections stop shrinking; its relative residual is
printed.  At the sizes where both exist, ``ld-refined`` is compared with
``mp50`` (its row then shows its own error).  Every row says which reference
it is measured against.

Errors: ``force err = max_b |f_b - f_ref_b| / max_b |f_ref_b|`` (normwise:
bond forces near zero make a per-bond ratio meaningless), likewise the
displacement error over the free coordinates.  Times: median of
``--repeats`` runs (one run when the first takes more than 5 s).  An option
is skipped at a size when its time at the previous size, scaled by
``(bonds ratio)^1.5``, exceeds ``--time-limit`` (default 60 s), and an
iterative run is aborted ("skipped") once it passes the limit.

The last section shows the naive single solve at large lambda (stiffness
``lambda k`` with mismatches and loads) against ``stiffness_scaling``'s split
``f_load + lambda f_self``, both against the 50-digit reference.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import rigidity
from rigidity import Network, decompose, rigidity_matrix, solve_elastic, stiffness_scaling
from rigidity.lattices import triangular_lattice
from rigidity.testing.mp_elastic import MPElastic  # the 50-digit oracle of the tests

try:  # optional
    from sksparse.cholmod import cholesky as _cholmod
except Exception:  # pragma: no cover - depends on the environment
    _cholmod = None

LD = np.longdouble
TOLS = (1e-4, 1e-8, 1e-12)


class _Timeout(Exception):
    pass


class MPRef(MPElastic):
    """MPElastic without the (slow) eigenvalue condition number."""

    def _condition(self, A):
        return float("nan"), 0


# ------------------------------------------------------------------ networks
def make_network(L, p, seed, jitter=0.02):
    for s in range(seed, seed + 20):
        q = p if s < seed + 19 else 1.0
        lat = triangular_lattice(L, q, periodic=False, seed=s)
        rng = np.random.default_rng(s + 1000)
        pos = lat.positions + jitter * rng.standard_normal(lat.positions.shape)
        bonds = lat.bonds
        pinned = np.zeros(L * L, dtype=bool)  # bottom row: indices 0 .. L-1
        pinned[:L] = True
        while True:
            deg = np.bincount(bonds.reshape(-1), minlength=L * L)
            weak = (~pinned) & (deg < 2) & (deg > 0)
            if not weak.any():
                break
            bonds = bonds[~(weak[bonds[:, 0]] | weak[bonds[:, 1]])]
        deg = np.bincount(bonds.reshape(-1), minlength=L * L)
        keep = (deg > 0) | pinned
        new = np.cumsum(keep) - 1
        net = Network(pos[keep], new[bonds], pinned=np.flatnonzero(pinned[keep]))
        d = decompose(net)
        if d.n_floppy == 0:
            return net, d, q, s
    raise RuntimeError("no rigid network found")


def make_problem(net, kind, seed):
    rng = np.random.default_rng(seed)
    m, n = net.n_bonds, net.n_sites
    k = np.ones(m) if kind == "unit" else 10.0 ** rng.uniform(-1, 1, m)
    eps = 0.01 * rng.standard_normal(m)
    F = np.zeros((n, 2))
    F[~net.is_pinned, 1] = -1.0
    return k, eps, F


class Ctx:
    """Matrices of one problem (float64 and longdouble pieces)."""

    def __init__(self, net, k, eps, F):
        self.net, self.k, self.eps, self.Fall = net, k, eps, F
        R, free = rigidity_matrix(net)
        self.R, self.free = R, free
        self.F = F[free].reshape(-1)
        self.A = (R.T @ sp.diags(k) @ R).tocsc()
        self.b = self.F + R.T @ (k * eps)
        self.N = R.shape[1]
        # longdouble pieces
        col = np.full(net.n_sites, len(free), dtype=np.int64)  # pinned -> zero row
        col[free] = np.arange(len(free))
        self.ci, self.cj = col[net.bonds[:, 0]], col[net.bonds[:, 1]]
        p = net.positions.astype(LD)
        dv = p[net.bonds[:, 1]] - p[net.bonds[:, 0]]
        self.e = dv / np.sqrt((dv ** 2).sum(axis=1))[:, None]
        self.kL, self.epsL = k.astype(LD), eps.astype(LD)
        self.FL = self.F.astype(LD).reshape(-1, 2)

    def forces(self, u):
        return self.k * (self.eps - self.R @ u)

    def ld_forces_residual(self, uL):
        U = np.zeros((len(self.free) + 1, 2), dtype=LD)
        U[:-1] = uL.reshape(-1, 2)
        d = U[self.cj] - U[self.ci]
        ext = (self.e * d).sum(axis=1)
        f = self.kL * (self.epsL - ext)
        r = np.zeros_like(U)
        np.add.at(r, self.cj, self.e * f[:, None])
        np.add.at(r, self.ci, -self.e * f[:, None])
        r = r[:-1] + self.FL
        sc = np.zeros(len(self.free) + 1, dtype=LD)
        w = self.kL * np.abs(self.epsL) + np.abs(f)
        np.add.at(sc, self.cj, np.abs(self.e).sum(axis=1) * w)
        np.add.at(sc, self.ci, np.abs(self.e).sum(axis=1) * w)
        return f, r.reshape(-1), sc[:-1]


# ------------------------------------------------------------------ references
def ref_mp(ctx):
    net = ctx.net
    o = MPRef(net.positions, net.bonds, net.pinned, ctx.k, ctx.eps, ctx.Fall, mode="pinned")
    return o.f, o.u[ctx.free].reshape(-1), o.relative_residual


def ref_ld(ctx):
    lu = spla.splu(ctx.A)
    u = lu.solve(ctx.b).astype(LD)
    f, r, sc = ctx.ld_forces_residual(u)
    prev = np.inf
    for _ in range(20):
        du = lu.solve(np.asarray(r, dtype=np.float64))
        size = float(np.abs(du).max())
        if not size < 0.5 * prev:
            break
        u = u + du.astype(LD)
        f, r, sc = ctx.ld_forces_residual(u)
        prev = size
        if size <= 1e-19 * float(np.abs(u).max()):
            break
    rel = float(np.abs(r).max() / max(sc.max(), LD(1e-300)))
    return np.asarray(f, dtype=np.float64), np.asarray(u, dtype=np.float64), rel


# ------------------------------------------------------------------ options
def _op(M, deadline):
    def mv(x):
        if time.perf_counter() > deadline:
            raise _Timeout
        return M @ x

    def rmv(x):
        if time.perf_counter() > deadline:
            raise _Timeout
        return M.T @ x

    return spla.LinearOperator(M.shape, matvec=mv, rmatvec=rmv, dtype=np.float64)


def opt_splu(ctx, tol, deadline):
    u = spla.splu(ctx.A).solve(ctx.b)
    return ctx.forces(u), u, ""


def opt_cholmod(ctx, tol, deadline):
    u = _cholmod(ctx.A)(ctx.b)
    return ctx.forces(u), u, ""


def _krylov(solver, ctx, tol, deadline):
    M = sp.diags(1.0 / ctx.A.diagonal())
    it = [0]

    def cb(_x):
        it[0] += 1

    u, info = solver(_op(ctx.A.tocsr(), deadline), ctx.b, rtol=tol, M=M,
                     maxiter=20 * ctx.N + 100, callback=cb)
    return ctx.forces(u), u, f"{it[0]} it" + ("" if info == 0 else f", info {info}")


def opt_cg(ctx, tol, deadline):
    return _krylov(spla.cg, ctx, tol, deadline)


def opt_minres(ctx, tol, deadline):
    return _krylov(spla.minres, ctx, tol, deadline)


def opt_lsqr(ctx, tol, deadline):
    sk = np.sqrt(ctx.k)
    Ah = (sp.diags(sk) @ ctx.R).tocsr()
    lim = 20 * ctx.N + 100
    um, _, it1 = spla.lsqr(_op(Ah, deadline), sk * ctx.eps, atol=tol, btol=tol, iter_lim=lim)[:3]
    g, _, it2 = spla.lsqr(_op(Ah.T.tocsr(), deadline), -ctx.F, atol=tol, btol=tol,
                          iter_lim=lim)[:3]
    f = ctx.forces(um) + sk * g
    return f, None, f"{it1}+{it2} it"


def _pkg(method):
    def run(ctx, tol, deadline):
        sol = solve_elastic(ctx.net, ctx.k, ctx.eps, ctx.Fall, method=method,
                            decomposition=ctx.d)
        u = sol.displacements[ctx.free].reshape(-1)
        return sol.forces, u, f"{sol.method}, {sol.iterations} it, rr {sol.relative_residual:.1e}"
    return run


OPTIONS = [("splu", None, opt_splu), ("cholmod", None, opt_cholmod)]
OPTIONS += [(name, t, fn) for name, fn in (("cg", opt_cg), ("minres", opt_minres),
                                            ("lsqr", opt_lsqr)) for t in TOLS]
OPTIONS += [("solve_elastic direct", None, _pkg("direct")),
            ("solve_elastic minres", 1e-12, _pkg("minres"))]


def rel(a, ref):
    s = float(np.abs(ref).max())
    return float(np.abs(np.asarray(a) - ref).max()) / s if s > 0 else float(np.abs(a).max())


def timed(fn, ctx, tol, repeats, limit):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(ctx, tol, t0 + limit)
        times.append(time.perf_counter() - t0)
        if times[0] > 5.0:
            break
    return out, statistics.median(times)


# ------------------------------------------------------------------ main table
def run_sizes(args):
    rows = []
    prev = {}  # (kind, option, tol) -> (bonds, time)
    for L in args.sizes:
        net, d, q, s = make_network(L, args.p, args.seed)
        for kind in ("unit", "random"):
            k, eps, F = make_problem(net, kind, args.seed + L)
            ctx = Ctx(net, k, eps, F)
            ctx.d = d
            base = dict(L=L, sites=net.n_sites, bonds=net.n_bonds, p=q, stiffness=kind)
            nf = len(ctx.free)
            ref = {}
            t0 = time.perf_counter()
            fl, ul, rr = ref_ld(ctx)
            t_ld = time.perf_counter() - t0
            ref["ld-refined"] = (fl, ul)
            if nf <= args.mp_max_free:
                t0 = time.perf_counter()
                fm, um, rrm = ref_mp(ctx)
                t_mp = time.perf_counter() - t0
                ref["mp50"] = (fm, um)
                rows.append(dict(base, option="mpmath 50 digits (reference)", tol=None,
                                 reference="-", force_err=None, disp_err=None, time=t_mp,
                                 note=f"rel. residual {rrm:.1e}"))
                rows.append(dict(base, option="longdouble-refined (reference)", tol=None,
                                 reference="mp50", force_err=rel(fl, fm),
                                 disp_err=rel(ul, um), time=t_ld,
                                 note=f"rel. residual {rr:.1e}"))
                rname = "mp50"
            else:
                rows.append(dict(base, option="longdouble-refined (reference)", tol=None,
                                 reference="-", force_err=None, disp_err=None, time=t_ld,
                                 note=f"rel. residual {rr:.1e}"))
                rname = "ld-refined"
            fr, ur = ref[rname]
            for name, tol, fn in OPTIONS:
                if args.options and not any(_picked(o, name, tol) for o in args.options):
                    continue
                row = dict(base, option=name, tol=tol, reference=rname)
                if name == "cholmod" and _cholmod is None:
                    rows.append(dict(row, force_err=None, disp_err=None, time=None,
                                     note="not installed (scikit-sparse)"))
                    continue
                key = (kind, name, tol)
                if key in prev:
                    mb, tb = prev[key]
                    if tb is None or tb * (net.n_bonds / mb) ** 1.5 > args.time_limit:
                        rows.append(dict(row, force_err=None, disp_err=None, time=None,
                                         note=f"skipped (predicted > {args.time_limit:g} s)"))
                        prev[key] = (net.n_bonds, None)
                        continue
                try:
                    (f, u, note), t = timed(fn, ctx, tol, args.repeats, args.time_limit)
                except _Timeout:
                    rows.append(dict(row, force_err=None, disp_err=None, time=None,
                                     note=f"skipped (> {args.time_limit:g} s)"))
                    prev[key] = (net.n_bonds, None)
                    continue
                except Exception as exc:  # report, don't die
                    rows.append(dict(row, force_err=None, disp_err=None, time=None,
                                     note=f"failed: {type(exc).__name__}: {str(exc)[:80]}"))
                    prev[key] = (net.n_bonds, None)
                    continue
                prev[key] = (net.n_bonds, t)
                rows.append(dict(row, force_err=rel(f, fr),
                                 disp_err=None if u is None else rel(u, ur), time=t, note=note))
            _print_rows([r for r in rows if r["L"] == L and r["stiffness"] == kind])
            sys.stdout.flush()
    return rows


def _picked(spec, name, tol):
    """``spec`` is ``name`` or ``name:tol`` (tol compared as a float)."""
    n, _, t = spec.partition(":")
    return n == name and (not t or (tol is not None and float(t) == tol))


def _fmt(x, spec):
    return "—" if x is None else format(x, spec)


_header_done = [False]


def _print_rows(rows):
    if not _header_done[0]:
        print("| sites | bonds | k | option | tol | reference | force err | disp err "
              "| time [s] | notes |")
        print("|---:|---:|---|---|---:|---|---:|---:|---:|---|")
        _header_done[0] = True
    for r in rows:
        print(f"| {r['sites']} | {r['bonds']} | {r['stiffness']} | {r['option']} | "
              f"{_fmt(r['tol'], 'g')} | {r['reference']} | {_fmt(r['force_err'], '.1e')} | "
              f"{_fmt(r['disp_err'], '.1e')} | {_fmt(r['time'], '.3g')} | {r['note']} |")


# ------------------------------------------------------------ large lambda
def run_lambda(args):
    import mpmath

    L = 5
    net, d, _, _ = make_network(L, 1.0, args.seed)
    rng = np.random.default_rng(args.seed)
    k = 10.0 ** rng.uniform(-1, 1, net.n_bonds)
    eps = 0.1 * rng.standard_normal(net.n_bonds)
    F = np.zeros((net.n_sites, 2))
    F[~net.is_pinned, 1] = -1.0
    mp = mpmath.mp.clone()
    mp.dps = 50
    oL = MPRef(net.positions, net.bonds, net.pinned, k, None, F, mode="pinned")
    oS = MPRef(net.positions, net.bonds, net.pinned, k, eps, None, mode="pinned")
    fL, fS = oL.f_mp, oS.f_mp
    s = stiffness_scaling(net, k, eps, F)
    maxL = max(abs(x) for x in fL)

    def err(a, exact, scale):
        return float(max(abs(mp.mpf(float(x)) - y) for x, y in zip(a, exact)) / scale)

    print()
    print(f"### Large lambda: single solve vs split ({net.n_sites} sites, {net.n_bonds} bonds, "
          "pinned triangular lattice, k log-uniform in [0.1, 10], eps = 0.1 N(0,1), gravity)")
    print()
    print("Errors against the 50-digit reference f(lambda) = f_L + lambda f_S.  'load part' = "
          "f(lambda) - lambda f_S (exact f_S subtracted in 50 digits), relative to max |f_L|.")
    print()
    print("| lambda | split: f_load err | split: forces(lambda) err | "
          "single solve: f(lambda) err | single solve: load part err |")
    print("|---:|---:|---:|---:|---:|")
    out = []
    eL = err(s.f_load, fL, maxL)
    for lam in (1e-12, 1e-8, 1e-4, 1.0, 1e4, 1e8, 1e12, 1e14, 1e16):
        lm = mp.mpf(lam)
        exact = [a + lm * b for a, b in zip(fL, fS)]
        scale = max(abs(x) for x in exact)
        e_split = err(s.forces(lam), exact, scale)
        sol = solve_elastic(net, lam * k, eps, F)
        e_naive = err(sol.forces, exact, scale)
        load_part = float(max(abs(mp.mpf(float(x)) - lm * b - a)
                              for x, a, b in zip(sol.forces, fL, fS)) / maxL)
        print(f"| {lam:g} | {eL:.1e} | {e_split:.1e} | {e_naive:.1e} | {load_part:.1e} |")
        out.append(dict(scale=lam, split_f_load=eL, split_forces=e_split,
                        naive_forces=e_naive, naive_load_part=load_part))
    print()
    print("The split keeps f_load to rounding at every lambda; a single solve at stiffness "
          "lambda k carries f_L only as a part of order 1 / lambda of its result, so the "
          "load part is lost (error ~ 1e-16 lambda max|f_S| / max|f_L|) once lambda f_S "
          "dominates.")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[7, 10, 32, 100, 316, 590],
                    help="lattice sides L (about 3 p L^2 bonds)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--p", type=float, default=0.95, help="bond occupation")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--mp-max-free", type=int, default=100,
                    help="largest number of free sites for the mpmath reference")
    ap.add_argument("--no-lambda", action="store_true", help="skip the large-lambda section")
    ap.add_argument("--options", nargs="+", metavar="NAME[:TOL]",
                    help="run only these options, e.g. splu cholmod cg:1e-08 "
                         "'solve_elastic direct' (default: all)")
    ap.add_argument("--json", help="write the rows to this file")
    args = ap.parse_args(argv)
    print(f"rigidity {getattr(rigidity, '__version__', '?')}, numpy {np.__version__}, "
          f"scipy {__import__('scipy').__version__}, cholmod "
          f"{'yes' if _cholmod else 'not installed'}")
    print()
    rows = run_sizes(args)
    lam = [] if args.no_lambda else run_lambda(args)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(dict(rows=rows, large_lambda=lam), fh, indent=1)


if __name__ == "__main__":
    main()
