"""Integer kernels for the exact response identity of the perfect-lattice pile.

Exact integer forms (scaled coordinates, see :mod:`granular.model._lattice_kernels`):

* **Displacements.**  With ``P = X + Y/2`` and ``Q = -X + Y/2`` (the
  stretches ``E_LL . u`` and ``E_LR . u``), the 2x2 site solves become
  copies and one addition: ``S: P = P_l + dl_LL, Q = Q_r + dl_LR``;
  ``R: Y = P_v + Q_v + dl_V, Q = Q_r + dl_LR, P = Y - Q``;
  ``L: Y = P_v + Q_v + dl_V, P = P_l + dl_LL, Q = Y - P``, and
  ``Y = P + Q``.  With an integer stretch every value is an integer.
* **Forces.**  With ``A = -G_y - G_x/2`` and ``B = -G_y + G_x/2`` for the
  load ``G`` a site passes down: ``S: f_LL = A, f_LR = B``;
  ``R: f_V = A, f_LR = B - A``; ``L: f_V = B, f_LL = A - B``; a push ``f``
  adds ``(f, f)`` to ``(A, B)`` of the V neighbour, ``(f, 0)`` of the LL
  one, ``(0, f)`` of the LR one, and a weight ``w`` adds ``(w, w)``.  With
  integer weights every force is an integer.

Big integers are fixed-length two's-complement limb vectors: ``n`` int64
limbs of ``bits`` bits (value ``sum_k limb_k 2^(bits k)``), limbs ``0 .. n-2``
in ``[0, 2^bits)``, the top limb signed.  ``bits <= 62`` so that the sum of
two limbs and a carry fits in int64.  Every addition checks that the top limb
stays within ``+-2^(bits - 2)``; a kernel returns ``-1`` instead of a wrong
result once it does not (the caller retries with more limbs).
"""

from __future__ import annotations

import numpy as np

from granular.model.sweep import sweep_site
from rigidity.jit import jit


@jit
def _add(out, a, b, sign, bits, mask, lim):
    """``out = a + sign * b`` (rows of limbs; ``out`` may alias ``a``).
    Returns False on overflow of the top limb."""
    n = out.shape[0]
    carry = 0
    for k in range(n - 1):
        s = a[k] + sign * b[k] + carry
        carry = s >> bits
        out[k] = s & mask
    top = a[n - 1] + sign * b[n - 1] + carry
    out[n - 1] = top
    return -lim < top < lim


@jit
def _add_small(out, v, bits, mask, lim):
    """``out += v`` for a small integer ``v`` (``|v| < 2^bits``)."""
    n = out.shape[0]
    carry = v
    for k in range(n - 1):
        if carry == 0:
            return True
        s = out[k] + carry
        carry = s >> bits
        out[k] = s & mask
    out[n - 1] += carry
    return -lim < out[n - 1] < lim


@jit
def _abs_float(a, bits, mask, scratch):
    """``|a|`` as a float64 (correctly rounded limb by limb from the top;
    negative values are negated exactly first, into ``scratch``)."""
    n = a.shape[0]
    m = a
    if a[n - 1] < 0:
        carry = 0
        for k in range(n - 1):
            s = -a[k] + carry
            carry = s >> bits
            scratch[k] = s & mask
        scratch[n - 1] = -a[n - 1] + carry
        m = scratch
    x = 0.0
    for k in range(n - 1, -1, -1):
        x = x * (2.0 ** bits) + m[k]
    return x


@jit
def _is_zero(a):
    for k in range(a.shape[0]):
        if a[k] != 0:
            return False
    return True


@jit
def identity_kernel(H, W, config, site, direction, n, bits, total, stats):
    """``sum_i Y_i`` over the pile (unit weights) for a unit stretch of bond
    ``(site, direction)``, exactly, in ``n`` limbs of ``bits`` bits.

    Writes the limbs of the sum to ``total`` (n,) and to ``stats`` (3,):
    ``sum_i |Y_i|`` (float64 of the exact terms; may be inf beyond float64),
    ``max_i |Y_i|`` (float64) and the number of layers computed.  Stops
    early once a whole layer above the perturbation is zero (everything
    above is then zero).  Returns 0, or -1 on limb overflow.
    """
    mask = (1 << bits) - 1
    lim = 1 << (bits - 2)
    prev = np.zeros((W, 2, n), dtype=np.int64)   # [c, 0] = P, [c, 1] = Q
    cur = np.zeros((W, 2, n), dtype=np.int64)
    y = np.zeros(n, dtype=np.int64)
    scratch = np.zeros(n, dtype=np.int64)
    total[:] = 0
    k0 = site // W
    absum = 0.0
    ymax = 0.0
    layers = 0
    for k in range(k0, H):
        for j in range(W):
            c, cl, cr, below = sweep_site(j, W, True)
            low = prev if below else cur
            i = k * W + c
            dv = dll = dlr = 0
            if i == site:
                if direction == 0:
                    dv = 1
                elif direction == 1:
                    dll = 1
                else:
                    dlr = 1
            cfg = config[i]
            p = cur[c, 0]
            q = cur[c, 1]
            ok = True
            if cfg == 0:
                p[:] = low[cl, 0]
                q[:] = low[cr, 1]
                ok &= _add_small(p, dll, bits, mask, lim)
                ok &= _add_small(q, dlr, bits, mask, lim)
                ok &= _add(y, p, q, 1, bits, mask, lim)
            else:
                ok &= _add(y, prev[c, 0], prev[c, 1], 1, bits, mask, lim)
                ok &= _add_small(y, dv, bits, mask, lim)
                if cfg == 1:
                    q[:] = low[cr, 1]
                    ok &= _add_small(q, dlr, bits, mask, lim)
                    ok &= _add(p, y, q, -1, bits, mask, lim)
                else:
                    p[:] = low[cl, 0]
                    ok &= _add_small(p, dll, bits, mask, lim)
                    ok &= _add(q, y, p, -1, bits, mask, lim)
            ok &= _add(total, total, y, 1, bits, mask, lim)
            if not ok:
                return -1
            v = _abs_float(y, bits, mask, scratch)
            absum += v
            ymax = max(ymax, v)
        layers += 1
        zero = k > k0
        if zero:
            for c in range(W):
                if not (_is_zero(cur[c, 0]) and _is_zero(cur[c, 1])):
                    zero = False
                    break
        prev, cur = cur, prev
        if zero:
            break
    stats[0] = absum
    stats[1] = ymax
    stats[2] = layers
    return 0


@jit
def int_forces_kernel(H, W, config, weight, forces):
    """Exact integer bond forces (isostatic pile, bond ``2 i + slot``) under
    integer weights ``weight`` (N,) or (1,), top-down in the ``(A, B)`` form.
    Returns the number of negative forces, or -1 if a load leaves the int64
    range (``|A|, |B| > 2^62``)."""
    A = np.zeros((H + 1) * W, dtype=np.int64)
    B = np.zeros((H + 1) * W, dtype=np.int64)
    per_site = weight.shape[0] > 1
    lim = 1 << 62
    neg = 0
    for k in range(H - 1, -1, -1):
        for j in range(W):
            c, cl, cr, below = sweep_site(j, W, False)
            i = k * W + c
            w = weight[i] if per_site else weight[0]
            a = A[i] + w
            b = B[i] + w
            if abs(a) > lim or abs(b) > lim:
                return -1
            cfg = config[i]
            if cfg == 0:
                fv, fll, flr = 0, a, b
            elif cfg == 1:
                fv, fll, flr = a, 0, b - a
            else:
                fv, fll, flr = b, a - b, 0
            s = 0
            for d in range(3):
                if cfg == 0 and d == 0 or cfg == 1 and d == 1 or cfg == 2 and d == 2:
                    continue
                f = fv if d == 0 else (fll if d == 1 else flr)
                forces[2 * i + s] = f
                s += 1
                if f < 0:
                    neg += 1
            v = H * W + c if k == 0 else i - W
            A[v] += fv
            B[v] += fv
            if not below:
                jl, jr = k * W + cl, k * W + cr
            elif k == 0:
                jl, jr = H * W + cl, H * W + cr
            else:
                jl, jr = (k - 1) * W + cl, (k - 1) * W + cr
            A[jl] += fll
            B[jr] += flr
    return neg


def limbs_to_int(a, bits):
    """The Python integer of a limb vector (exact)."""
    out = 0
    for k in range(len(a) - 1, -1, -1):
        out = (out << bits) + int(a[k])
    return out

