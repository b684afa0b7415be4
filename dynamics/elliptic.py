"""Elliptic integrals for compiled kernels (Carlson's symmetric forms).

scipy's ``ellipk``/``ellipkinc``/``ellipe``/``ellipeinc`` cannot be called from numba, so the
kernels of the oracle use Carlson's duplication algorithm (B. C. Carlson, Numer. Algorithms
10, 13 (1995)), which is accurate to a few ulp for every argument used here. The tests check
these functions against scipy.

All functions take the MODULUS ``k`` (the paper's ``eta``), as the paper does, not scipy's
parameter ``m = k**2``.

The array versions serve the shape functions too: scipy's ``ellipkinc``/``ellipeinc``
(1.17) jump by about 0.1 at isolated arguments (scipy issue #19498, open; seen here at
``phi = 0.516508372085995, m = 0.2170562075121522``), which a shape test caught.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "carlson_rf", "carlson_rd", "ellip_f", "ellip_e", "ellip_k", "ellip_e_complete",
    "ellip_f_array", "ellip_e_array",
]


@numba.njit(cache=True)
def carlson_rf(x, y, z):
    r"""Carlson's :math:`R_F(x, y, z) = \tfrac12\int_0^\infty [(t+x)(t+y)(t+z)]^{-1/2} dt`.

    ``x, y, z >= 0`` with at most one of them zero.
    """
    for _ in range(60):
        sx = math.sqrt(x)
        sy = math.sqrt(y)
        sz = math.sqrt(z)
        lam = sx * (sy + sz) + sy * sz
        x = 0.25 * (x + lam)
        y = 0.25 * (y + lam)
        z = 0.25 * (z + lam)
        mean = (x + y + z) / 3.0
        dx = 1.0 - x / mean
        dy = 1.0 - y / mean
        dz = 1.0 - z / mean
        if max(abs(dx), abs(dy), abs(dz)) < 1.0e-4:
            break
    e2 = dx * dy - dz * dz
    e3 = dx * dy * dz
    return (1.0 + (e2 / 24.0 - 0.1 - 3.0 * e3 / 44.0) * e2 + e3 / 14.0) / math.sqrt(mean)


@numba.njit(cache=True)
def carlson_rd(x, y, z):
    r"""Carlson's :math:`R_D(x, y, z) = \tfrac32\int_0^\infty (t+x)^{-1/2}(t+y)^{-1/2}(t+z)^{-3/2} dt`.

    ``x, y >= 0`` (not both zero), ``z > 0``.
    """
    total = 0.0
    fac = 1.0
    for _ in range(60):
        sx = math.sqrt(x)
        sy = math.sqrt(y)
        sz = math.sqrt(z)
        lam = sx * (sy + sz) + sy * sz
        total += fac / (sz * (z + lam))
        fac *= 0.25
        x = 0.25 * (x + lam)
        y = 0.25 * (y + lam)
        z = 0.25 * (z + lam)
        mean = 0.2 * (x + y + 3.0 * z)
        dx = (mean - x) / mean
        dy = (mean - y) / mean
        dz = (mean - z) / mean
        if max(abs(dx), abs(dy), abs(dz)) < 1.0e-4:
            break
    ea = dx * dy
    eb = dz * dz
    ec = ea - eb
    ed = ea - 6.0 * eb
    ee = ed + ec + ec
    s = ed * (-3.0 / 14.0 + 9.0 / 88.0 * ed - 4.5 / 26.0 * dz * ee)
    s += dz * (ee / 6.0 + dz * (-9.0 / 22.0 * ec + dz * 3.0 / 26.0 * ea))
    return 3.0 * total + fac * (1.0 + s) / (mean * math.sqrt(mean))


@numba.njit(cache=True)
def ellip_f(phi, k):
    r"""Incomplete integral of the first kind :math:`F(\phi, k)=\int_0^\phi (1-k^2\sin^2\psi)^{-1/2}d\psi`.

    ``0 <= phi <= pi/2``, modulus ``0 <= k <= 1`` (``phi < pi/2`` when ``k = 1``).
    """
    s = math.sin(phi)
    c = math.cos(phi)
    return s * carlson_rf(c * c, 1.0 - k * k * s * s, 1.0)


@numba.njit(cache=True)
def ellip_e(phi, k):
    r"""Incomplete integral of the second kind :math:`E(\phi, k)=\int_0^\phi (1-k^2\sin^2\psi)^{1/2}d\psi`."""
    s = math.sin(phi)
    c = math.cos(phi)
    cc = c * c
    d = 1.0 - k * k * s * s
    return s * carlson_rf(cc, d, 1.0) - (k * k * s * s * s / 3.0) * carlson_rd(cc, d, 1.0)


@numba.njit(cache=True)
def ellip_k(k):
    """Complete integral of the first kind ``K(k) = F(pi/2, k)``, ``0 <= k < 1``."""
    return carlson_rf(0.0, 1.0 - k * k, 1.0)


@numba.njit(cache=True)
def ellip_e_complete(k):
    """Complete integral of the second kind ``E(k) = E(pi/2, k)``, ``0 <= k <= 1``."""
    d = 1.0 - k * k
    return carlson_rf(0.0, d, 1.0) - (k * k / 3.0) * carlson_rd(0.0, d, 1.0)


@numba.njit(cache=True)
def ellip_f_array(phi, k):
    """:func:`ellip_f` over an array of amplitudes ``phi`` (each in [0, pi/2])."""
    out = np.empty_like(phi)
    for i in range(phi.shape[0]):
        out[i] = ellip_f(phi[i], k)
    return out


@numba.njit(cache=True)
def ellip_e_array(phi, k):
    """:func:`ellip_e` over an array of amplitudes ``phi`` (each in [0, pi/2])."""
    out = np.empty_like(phi)
    for i in range(phi.shape[0]):
        out[i] = ellip_e(phi[i], k)
    return out
