"""Exact rational arithmetic for the perfect-lattice pile (pure Python).

On the perfect lattice, in scaled coordinates ``X = x / (sqrt(3)/2)``, the
bond vectors are ``(0, 1)`` and ``(+-1, 1/2)``: every force (in scaled force
units) and every scaled displacement is a dyadic rational, computed here with
:class:`fractions.Fraction`.  This is an independent, loop-per-half-level
implementation (written on ``(t, c)`` coordinates, not on the kernels' site
indices) used by ``precision="exact"`` and by the tests.

Cost: O(N) Fraction operations whose numerators grow to O(H) bits, i.e.
O(N H) bit operations; about 10 us per site in practice (H = W = 64: ~0.1 s).
"""

from __future__ import annotations

from fractions import Fraction

__all__ = ["exact_forces", "exact_response"]

_DIRS = ("V", "LL", "LR")
_SUPPORT = {0: ("LL", "LR"), 1: ("V", "LR"), 2: ("V", "LL")}
_SCALED = {"V": (0, -1), "LL": (-1, Fraction(-1, 2)), "LR": (1, Fraction(-1, 2))}


def _lower(t, c, d, W):
    if d == "V":
        return t - 2, c
    return t - 1, (c - 1) % W if d == "LL" else (c + 1) % W


def _index(t, c, H, W):
    """Site index of (t, c): layer-major; the floor (t < 0) is H W + c."""
    if t < 0:
        return H * W + c
    return (t // 2) * W + c


def exact_forces(H, W, config, extra, weight):
    """Exact scaled loads and bond forces given the configuration.

    Returns ``(forces, gx)``: ``forces[i]`` maps each present direction of site
    ``i`` to its force (Fraction, compression positive) and ``gx[i]`` is the
    exact horizontal (scaled) load component on site ``i`` that the S/R/L rule
    looks at.  For an extra (three-bond) site the third bond gets 0, as in
    the kernel.
    """
    loads = {}
    forces = [None] * (H * W)
    gx = [None] * (H * W)
    for t in range(2 * H - 1, -1, -1):
        for c in range(t % 2, W, 2):
            i = _index(t, c, H, W)
            lx, ly = loads.get((t, c), (Fraction(0), Fraction(0)))
            w = Fraction(weight[i]) if len(weight) > 1 else Fraction(weight[0])
            ly -= w
            gx[i] = lx
            cfg = int(config[i])
            if cfg == 0:
                f = {"LL": -ly - lx / 2, "LR": -ly + lx / 2}
            elif cfg == 1:
                f = {"LR": lx, "V": -ly - lx / 2}
            else:
                f = {"LL": -lx, "V": -ly + lx / 2}
            if extra is not None and len(extra) and extra[i]:
                missing = [d for d in _DIRS if d not in f][0]
                f[missing] = Fraction(0)
            forces[i] = f
            for d, fd in f.items():
                key = _lower(t, c, d, W)
                vx, vy = _SCALED[d]
                ox, oy = loads.get(key, (Fraction(0), Fraction(0)))
                loads[key] = (ox + fd * vx, oy + fd * vy)
    return forces, gx


def exact_response(H, W, config, site, direction):
    """Exact scaled displacements ``(X, Y)`` of every site (lists of Fraction)
    when the bond of ``site`` in ``direction`` (``"V"``, ``"LL"``, ``"LR"``)
    is stretched by 1."""
    X = [Fraction(0)] * (H * W)
    Y = [Fraction(0)] * (H * W)

    def disp(t, c):
        if t < 0:
            return Fraction(0), Fraction(0)
        j = _index(t, c, H, W)
        return X[j], Y[j]

    for t in range(2 * H):
        for c in range(t % 2, W, 2):
            i = _index(t, c, H, W)
            rows = []
            for d in _SUPPORT[int(config[i])]:
                lt, lc = _lower(t, c, d, W)
                xj, yj = disp(lt, lc)
                ex, ey = -_SCALED[d][0], -_SCALED[d][1]  # unit vector from j up to i
                dl = 1 if (i == site and d == direction) else 0
                # ex X + ey Y = dl + ex xj + ey yj
                rows.append((ex, ey, dl + ex * xj + ey * yj))
            (a11, a12, b1), (a21, a22, b2) = rows
            det = Fraction(a11) * a22 - Fraction(a12) * a21
            X[i] = (b1 * a22 - a12 * b2) / det
            Y[i] = (a11 * b2 - a21 * b1) / det
    return X, Y
