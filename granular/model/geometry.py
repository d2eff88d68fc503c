"""Generic geometries of the triangular pile: a perturbed lattice
(``geometry="generic"``) and a packing of polydisperse disks
(``geometry="polydisperse"``).  Both keep the lattice topology (site and bond
indices, the S/R/L rule); forces and responses use the actual bond vectors.

Perturbation model (*convention*, :class:`granular.TriangularPile` with
``geometry="generic"``): every site, the pinned floor sites included, is
moved from its lattice point ``(c sqrt(3)/2, t/2)`` by ``(a u_x, a u_y)``,
``u_x, u_y`` independent uniforms in ``[-1, 1]`` and ``a`` the amplitude
(``perturbation``, in disk diameters, ``0 <= a < 0.2`` so that the
neighbour order and the upward orientation of every bond survive).  Draws:
``rng.uniform(-1, 1, size=(n_sites, 2))`` in site order (pile sites, then
floor), from a generator *spawned* from the pile's one, so the S/R/L uniforms
do not change with the geometry.  Bond lengths are then not 1: there is no
contact-length constraint (a "perturbed lattice", not a polydisperse
packing).

Positions are kept in scaled coordinates ``(X, Y) = (x / (sqrt(3)/2), y)``,
computed as ``(c + a u_x / (sqrt(3)/2), t/2 + a u_y)``, so that ``a = 0``
gives exactly the lattice and the kernels of :mod:`granular.model._geometry_kernels`
then reproduce the lattice ones bit for bit.

Polydisperse model (*convention*, ``geometry="polydisperse"``): disk radii
``R_i`` drawn uniformly in ``[(1 - a)/2, (1 + a)/2]`` (diameters in
``[1 - a, 1 + a]``, ``a`` = ``polydispersity``, ``0 <= a < 0.2``), pile sites
then floor, from a generator spawned from the pile's one (the S/R/L uniforms
do not change), or given as ``radii``.  Positions, bottom-up
(:func:`granular.model._geometry_kernels.polydisperse_positions_kernel`): the floor
disks of half-level ``t = -2`` at their lattice points, then every disk,
half-level by half-level, where the distances to its three lower neighbours
(V, LL, LR) best match the sums of radii (least squares: unit springs of rest
length ``R_i + R_j``, relaxed one disk at a time).  The contact mismatches
``R_i + R_j - |x_i - x_j|`` (:func:`contact_mismatch`, > 0 overlap, < 0 gap)
are then the small least-squares residuals, of both signs (standard deviation
about ``0.55 a``, not growing with H), while the positions wander slowly
(diffusively) from the lattice points.  The S/R/L bonds are bars of their
actual lengths; forces may be tensile (counted in ``n_tensile``, never
hidden).  At ``a = 0`` this is the lattice up to rounding (not bit for bit).

Why not "each disk touches its two supports exactly": that construction is
the isostatic propagation itself: a deviation of one radius is amplified
layer after layer (the growing responses of the model); in a trial (one
seed, ``a = 0.05``) some disk found no rest on its supports before
``H = 300``, whether the supports were always LL and LR or any two of the
three not overlapping the third.  The
least-squares placement uses all three lower neighbours (like ``O_v = 1``),
which screens the deviations.  Very tall piles at large ``a`` can still
break the lattice topology; that raises (:func:`check_topology`).
"""

from __future__ import annotations

import math

import numpy as np

from rigidity.exceptions import InvalidNetworkError

from . import _geometry_kernels

__all__ = ["site_geometry", "check_perturbation", "perturbed_scaled_positions", "MAX_PERTURBATION",
           "MAX_POLYDISPERSITY", "check_polydispersity", "polydisperse_radii",
           "polydisperse_scaled_positions", "check_topology", "lower_neighbours",
           "contact_mismatch"]

MAX_PERTURBATION = 0.2
MAX_POLYDISPERSITY = 0.2
_HALF_SQRT3 = math.sqrt(3.0) / 2.0


def check_perturbation(a):
    """Validate a perturbation amplitude; return it as a float.

    Examples
    --------
    >>> check_perturbation(0.05)
    0.05
    """
    if (not isinstance(a, (int, float, np.floating, np.integer)) or isinstance(a, bool)
            or not math.isfinite(a) or not 0 <= a < MAX_PERTURBATION):
        raise InvalidNetworkError(
            f"perturbation must be a number in [0, {MAX_PERTURBATION}); got {a!r}")
    return float(a)


def perturbed_scaled_positions(H, W, amplitude, rng):
    """Scaled positions ``(X, Y)`` of the ``(H + 1) W`` sites (pile, then floor).

    Parameters
    ----------
    H, W : int
        Layers and (even) width.
    amplitude : float
        Perturbation amplitude ``a`` (physical units, see the module notes).
    rng : numpy.random.Generator
        Source of the ``2 (H + 1) W`` uniforms.

    Returns
    -------
    ndarray, shape ((H + 1) W, 2)

    Examples
    --------
    >>> import numpy as np
    >>> P = perturbed_scaled_positions(1, 4, 0.0, np.random.default_rng(0))
    >>> P[:4].tolist()
    [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0], [3.0, 0.5]]
    >>> P[4:].tolist()      # the floor: t = -2 (even c), t = -1 (odd c)
    [[0.0, -1.0], [1.0, -0.5], [2.0, -1.0], [3.0, -0.5]]
    """
    c = np.tile(np.arange(W), H + 1)
    k = np.repeat(np.arange(H + 1), W)
    k[H * W:] = -1
    t = 2 * k + (c % 2)
    P = np.column_stack([c.astype(float), t / 2.0])
    d = rng.uniform(-1.0, 1.0, size=(P.shape[0], 2))
    if amplitude:
        P[:, 0] += (amplitude / _HALF_SQRT3) * d[:, 0]
        P[:, 1] += amplitude * d[:, 1]
    return P


def check_polydispersity(a):
    """Validate a polydispersity ``a`` (diameters in ``[1 - a, 1 + a]``).

    Examples
    --------
    >>> check_polydispersity(0.1)
    0.1
    """
    if (not isinstance(a, (int, float, np.floating, np.integer)) or isinstance(a, bool)
            or not math.isfinite(a) or not 0 <= a < MAX_POLYDISPERSITY):
        raise InvalidNetworkError(
            f"polydispersity must be a number in [0, {MAX_POLYDISPERSITY}); got {a!r}")
    return float(a)


def polydisperse_radii(H, W, a, rng):
    """Radii of the ``(H + 1) W`` disks (pile, then floor), uniform in
    ``[(1 - a)/2, (1 + a)/2]``: ``rng.uniform(-1, 1, n)`` scaled.

    Examples
    --------
    >>> import numpy as np
    >>> R = polydisperse_radii(2, 4, 0.1, np.random.default_rng(0))
    >>> R.shape, bool(R.min() >= 0.45 and R.max() <= 0.55)
    ((12,), True)
    """
    return 0.5 + 0.5 * a * rng.uniform(-1.0, 1.0, size=(H + 1) * W)


def lower_neighbours(H, W):
    """Index of the V, LL and LR lower neighbour of every pile site,
    shape (H W, 3).

    Examples
    --------
    >>> lower_neighbours(1, 4)[:2].tolist()
    [[4, 7, 5], [5, 0, 2]]
    """
    i = np.arange(H * W, dtype=np.int64)
    k, c = np.divmod(i, W)
    out = np.empty((H * W, 3), dtype=np.int64)
    out[:, 0] = np.where(k == 0, H * W + c, i - W)
    below = np.where(k == 0, H * W, (k - 1) * W)   # first index of layer k - 1 (or floor)
    row = np.where(c % 2 == 1, k * W, below)         # where the diagonal neighbours live
    out[:, 1] = row + (c - 1) % W
    out[:, 2] = row + (c + 1) % W
    return out


def _lower_vectors(spos, H, W):
    """Physical vectors from each pile site to its V, LL, LR neighbours,
    shape (H W, 3, 2) (minimum image in x)."""
    lo = lower_neighbours(H, W)
    d = spos[lo] - spos[: H * W, None, :]
    d[..., 0] -= W * np.round(d[..., 0] / W)
    d[..., 0] *= _HALF_SQRT3
    return d


def check_topology(spos, H, W):
    """Raise :class:`rigidity.exceptions.InvalidNetworkError` unless every
    pile site's V, LL, LR bonds point down, in this counter-clockwise order
    (LL left of V left of LR), so that every S/R/L pair is non-degenerate.

    Examples
    --------
    >>> import numpy as np
    >>> check_topology(perturbed_scaled_positions(3, 4, 0.1, np.random.default_rng(1)), 3, 4)
    """
    d = _lower_vectors(spos, H, W)
    down = np.all(d[..., 1] < 0, axis=1)
    cross = lambda a, b: a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]  # noqa: E731
    order = (cross(d[:, 1], d[:, 0]) > 0) & (cross(d[:, 0], d[:, 2]) > 0)
    bad = np.flatnonzero(~(down & order))
    if bad.size:
        raise InvalidNetworkError(
            f"the geometry breaks the lattice topology at {bad.size} site(s) (first: {bad[0]}):"
            " lower bonds must point down in the order LL, V, LR; use a smaller "
            "polydispersity or perturbation")


def polydisperse_scaled_positions(H, W, radii):
    """Scaled positions ``(X, Y) = (x / (sqrt(3)/2), y)`` of polydisperse
    disks placed bottom-up (see the module notes).

    Parameters
    ----------
    H, W : int
        Layers and (even) width.
    radii : array_like, shape ((H + 1) W,)
        Radii (pile sites, then floor).

    Returns
    -------
    ndarray, shape ((H + 1) W, 2)
        Cost O(N) (a few Gauss-Newton steps of a 2x2 system per disk,
        converged to 1e-15 relative, at most 100).

    Raises
    ------
    rigidity.exceptions.InvalidNetworkError
        When the radii are invalid or the lattice topology breaks.

    Examples
    --------
    >>> import numpy as np
    >>> P = polydisperse_scaled_positions(1, 4, np.full(8, 0.5))   # a = 0: the lattice
    >>> bool(np.abs(P[:2] - [[0.0, 0.0], [1.0, 0.5]]).max() < 1e-12)
    True
    """
    R = np.asarray(radii, dtype=float)
    n = (H + 1) * W
    if R.shape != (n,) or not (np.all(np.isfinite(R)) and np.all(R > 0)):
        raise InvalidNetworkError(
            f"radii must be finite, > 0 and of shape ({n},) (pile sites, then floor)")
    P = np.empty((n, 2))
    bad = int(_geometry_kernels.polydisperse_positions_kernel(H, W, R, 100, P))
    if bad >= 0:
        raise InvalidNetworkError(f"disk {bad}: degenerate placement (radii too disparate)")
    P[:, 0] /= _HALF_SQRT3
    check_topology(P, H, W)
    return P


def contact_mismatch(spos, radii, H, W):
    """``R_i + R_j - |x_i - x_j|`` for every pile site ``i`` and its V, LL,
    LR lower neighbours ``j``, shape (H W, 3): > 0 overlap, < 0 gap.

    Examples
    --------
    >>> import numpy as np
    >>> P = polydisperse_scaled_positions(2, 4, np.full(12, 0.5))
    >>> bool(np.abs(contact_mismatch(P, np.full(12, 0.5), 2, 4)).max() < 1e-12)
    True
    """
    d = _lower_vectors(spos, H, W)
    lo = lower_neighbours(H, W)
    R = np.asarray(radii, dtype=float)
    return R[: H * W, None] + R[lo] - np.hypot(d[..., 0], d[..., 1])


def site_geometry(geometry, H, W, rng, perturbation=None, polydispersity=None, radii=None):
    """The site geometry of a :class:`granular.TriangularPile`: validated
    options, then ``(scaled positions or None, radii, perturbation,
    polydispersity)`` (radii 0.5 unless polydisperse: then a read-only
    broadcast of one float, no per-site memory; ``polydispersity`` NaN for
    given radii).  Random draws come from ``rng.spawn(1)[0]``.

    Examples
    --------
    >>> import numpy as np
    >>> P, R, a, p = site_geometry("polydisperse", 2, 4, np.random.default_rng(0))
    >>> P.shape, R.shape, a, p
    ((12, 2), (12,), 0.0, 0.05)
    """
    if geometry != "generic" and perturbation is not None:
        raise InvalidNetworkError('perturbation is only used with geometry="generic"')
    if geometry != "polydisperse" and (polydispersity is not None or radii is not None):
        raise InvalidNetworkError(
            'polydispersity and radii are only used with geometry="polydisperse"')
    if polydispersity is not None and radii is not None:
        raise InvalidNetworkError("give polydispersity or radii, not both")
    R = np.broadcast_to(0.5, ((H + 1) * W,))   # read-only, no memory
    spos, a, p = None, 0.0, 0.0
    if geometry == "generic":
        a = check_perturbation(0.01 if perturbation is None else perturbation)
        spos = perturbed_scaled_positions(H, W, a, rng.spawn(1)[0])
    elif geometry == "polydisperse":
        if radii is None:
            p = check_polydispersity(0.05 if polydispersity is None else polydispersity)
            R = polydisperse_radii(H, W, p, rng.spawn(1)[0])
        else:
            R, p = np.array(radii, dtype=float), math.nan
        spos = polydisperse_scaled_positions(H, W, R)
    if spos is not None:
        spos.setflags(write=False)
    R.setflags(write=False)
    return spos, R, a, p
