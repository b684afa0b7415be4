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
    "carlson_rf", "carlson_rd", "carlson_rf_fast", "carlson_rd_fast", "carlson_rf_rd_fast",
    "RF_ERRTOL", "RD_ERRTOL",
    "RF_ERRTOL_FAST", "RD_ERRTOL_FAST", "ellip_f", "ellip_e", "ellip_k", "ellip_e_complete",
    "ellip_f_array", "ellip_e_array",
]


#: Convergence tests of the duplication (largest relative deviation from the mean) after which
#: the series is summed. The default ones leave a truncation error far below round-off
#: (Carlson 1995, Eqs. (2.2), (2.14): at most ``r^6 / (4 (1 - r))`` for R_F, ``3 r^6 / (1 -
#: r)^{3/2}`` for R_D: 2.5e-25 and 3e-24 at r = 1e-4); the fast ones (the quasi-static
#: fidelity's fast path; Numerical Recipes' (3rd ed.) values) bound it by 6.1e-17 for R_F at
#: 2.5e-3 and 3.4e-17 for R_D at 1.5e-3, under half an ulp, with one or two duplications
#: fewer (each divides r by about 4).
RF_ERRTOL = 1.0e-4
RD_ERRTOL = 1.0e-4
RF_ERRTOL_FAST = 2.5e-3
RD_ERRTOL_FAST = 1.5e-3


@numba.njit(cache=True)
def _duplicate(x, y, z):
    """One step of Carlson's duplication: ``(x', y', z', d)`` with ``u' = (u + lambda) / 4``,
    ``lambda = sqrt(x y) + sqrt(x z) + sqrt(y z)``, and ``d = sqrt(z) (z + lambda)`` (R_D's
    term of this step is ``1 / d``)."""
    sx = math.sqrt(x)
    sy = math.sqrt(y)
    sz = math.sqrt(z)
    lam = sx * (sy + sz) + sy * sz
    return 0.25 * (x + lam), 0.25 * (y + lam), 0.25 * (z + lam), sz * (z + lam)


@numba.njit(cache=True)
def _rf_deviations(x, y, z):
    """``(A, 1 - x/A, 1 - y/A, 1 - z/A)``, ``A = (x + y + z) / 3`` (R_F's mean)."""
    mean = (x + y + z) / 3.0
    return mean, 1.0 - x / mean, 1.0 - y / mean, 1.0 - z / mean


@numba.njit(cache=True)
def _rd_deviations(x, y, z):
    """``(A, (A - x)/A, (A - y)/A, (A - z)/A)``, ``A = (x + y + 3 z) / 5`` (R_D's mean)."""
    mean = 0.2 * (x + y + 3.0 * z)
    return mean, (mean - x) / mean, (mean - y) / mean, (mean - z) / mean


@numba.njit(cache=True)
def _rf_series(mean, dx, dy, dz):
    """R_F from the converged duplication: the series to degree 5 (Carlson 1995, Eq. (2.2))."""
    e2 = dx * dy - dz * dz
    e3 = dx * dy * dz
    return (1.0 + (e2 / 24.0 - 0.1 - 3.0 * e3 / 44.0) * e2 + e3 / 14.0) / math.sqrt(mean)


@numba.njit(cache=True)
def _rd_series(mean, dx, dy, dz, total, fac):
    """R_D from the converged duplication: ``3 total`` (the steps' terms) plus ``fac`` times
    the series to degree 5 (Carlson 1995, Eq. (2.14))."""
    ea = dx * dy
    eb = dz * dz
    ec = ea - eb
    ed = ea - 6.0 * eb
    ee = ed + ec + ec
    s = ed * (-3.0 / 14.0 + 9.0 / 88.0 * ed - 4.5 / 26.0 * dz * ee)
    s += dz * (ee / 6.0 + dz * (-9.0 / 22.0 * ec + dz * 3.0 / 26.0 * ea))
    return 3.0 * total + fac * (1.0 + s) / (mean * math.sqrt(mean))


@numba.njit(cache=True)
def _rf(x, y, z, errtol):
    for _ in range(60):
        x, y, z, _d = _duplicate(x, y, z)
        mean, dx, dy, dz = _rf_deviations(x, y, z)
        if max(abs(dx), abs(dy), abs(dz)) < errtol:
            break
    return _rf_series(mean, dx, dy, dz)


@numba.njit(cache=True)
def _rd(x, y, z, errtol):
    total = 0.0
    fac = 1.0
    for _ in range(60):
        x, y, z, d = _duplicate(x, y, z)
        total += fac / d
        fac *= 0.25
        mean, dx, dy, dz = _rd_deviations(x, y, z)
        if max(abs(dx), abs(dy), abs(dz)) < errtol:
            break
    return _rd_series(mean, dx, dy, dz, total, fac)


@numba.njit(cache=True)
def carlson_rf(x, y, z):
    r"""Carlson's :math:`R_F(x, y, z) = \tfrac12\int_0^\infty [(t+x)(t+y)(t+z)]^{-1/2} dt`.

    ``x, y, z >= 0`` with at most one of them zero.
    """
    return _rf(x, y, z, RF_ERRTOL)


@numba.njit(cache=True)
def carlson_rd(x, y, z):
    r"""Carlson's :math:`R_D(x, y, z) = \tfrac32\int_0^\infty (t+x)^{-1/2}(t+y)^{-1/2}(t+z)^{-3/2} dt`.

    ``x, y >= 0`` (not both zero), ``z > 0``.
    """
    return _rd(x, y, z, RD_ERRTOL)


@numba.njit(cache=True)
def carlson_rf_fast(x, y, z):
    """:func:`carlson_rf` with the looser convergence test :data:`RF_ERRTOL_FAST`: the same
    value within a few ulp, one or two duplications fewer."""
    return _rf(x, y, z, RF_ERRTOL_FAST)


@numba.njit(cache=True)
def carlson_rd_fast(x, y, z):
    """:func:`carlson_rd` with the looser convergence test :data:`RD_ERRTOL_FAST`."""
    return _rd(x, y, z, RD_ERRTOL_FAST)


@numba.njit(cache=True)
def carlson_rf_rd_fast(x, y, z):
    """``(R_F(x, y, z), R_D(x, y, z))`` from one duplication sequence (the two share it),
    continued until both fast convergence tests hold (:data:`RF_ERRTOL_FAST`,
    :data:`RD_ERRTOL_FAST`): :func:`carlson_rf_fast` and :func:`carlson_rd_fast` within a few
    ulp for about the cost of the second alone."""
    total = 0.0
    fac = 1.0
    for _ in range(60):
        x, y, z, d = _duplicate(x, y, z)
        total += fac / d
        fac *= 0.25
        mean_d, dx, dy, dz = _rd_deviations(x, y, z)
        mean_f, fx, fy, fz = _rf_deviations(x, y, z)
        if (max(abs(dx), abs(dy), abs(dz)) < RD_ERRTOL_FAST
                and max(abs(fx), abs(fy), abs(fz)) < RF_ERRTOL_FAST):
            break
    return _rf_series(mean_f, fx, fy, fz), _rd_series(mean_d, dx, dy, dz, total, fac)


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
