"""Generic (perturbed-lattice) geometry of the triangular pile.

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
gives exactly the lattice and the kernels of :mod:`granular._generic_kernels`
then reproduce the lattice ones bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from rigidity.exceptions import InvalidNetworkError

__all__ = ["check_perturbation", "perturbed_scaled_positions", "MAX_PERTURBATION"]

MAX_PERTURBATION = 0.2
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
