"""Stability of the equilibria from their linear vibrations (paper Sec. III.B).

An equilibrium (paper Eqs. sys:equilibrium, sys:equilibrium-bcnd) is perturbed as
``W = W_eq + eps W~(s) cos(omega t)`` (Eq. sys:vib-modes). The modes solve the linear,
non-autonomous system (Eq. sys:vibrations) on the outside part ``s in [l_eq, lbar]``

.. math::

    x~' = -\\theta~ \\sin\\theta_{eq},\\quad y~' = \\theta~ \\cos\\theta_{eq},\\quad
    B\\theta~' = M~,\\quad N~_x' = -\\omega^2\\gamma x~,\\quad N~_y' = -\\omega^2\\gamma y~,

    M~' = N~_x \\sin\\theta_{eq} - N~_y\\cos\\theta_{eq}
          + \\theta~ (N_x \\cos\\theta_{eq} + N_y \\sin\\theta_{eq}),

with the moving-boundary conditions at the exit and the dead-load conditions at the tip
(Eq. sys:modes-bcnd)

.. math::

    x~(l_{eq}) = -l~,\\quad y~(l_{eq}) = 0,\\quad \\theta~(l_{eq}) = -l~ M(l_{eq})/B,

    N~_x(l_{eq}) = -M(l_{eq}) M~(l_{eq})/B + \\lambda^2\\sin\\alpha\\, M(l_{eq})\\, l~ - k l~
                   + \\gamma\\omega^2 (l_{eq} + \\hat l)\\, l~,

    M~(\\bar l) = N~_x(\\bar l) = N~_y(\\bar l) = 0 .

The equilibrium is stable if the lowest eigenvalue ``omega_1^2`` is positive.

Units: the project's (``B = gamma = lbar = 1``): lengths in ``lbar``, time in
``T0 = lbar^2 sqrt(gamma/B)``, forces in ``B/lbar^2``, the spring ``k_hat = 27 pi^2 q/16``, the
load ``P_hat = lambda^2 = p k_hat``. Every ``omega^2`` that enters or leaves a public function
is in units of ``Omega^2`` with ``Omega = 2 pi / T0`` (the paper's Fig. on det H), i.e. the
internal eigenvalue ``mu = omega^2 T0^2`` is ``4 pi^2`` times the reported value.

Two independent methods
-----------------------
``vibration_frequencies`` is the paper's method: shooting from the exit with the three
fundamental solutions for ``X = (l~, M~(l_eq), N~_y(l_eq))``, ``H(omega^2)`` the 3 x 3 map to
``Y = (M~(1), N~_x(1), N~_y(1))`` and the eigenvalues as the roots of ``h = det H``. It runs in
numba: classical RK4 on a uniform grid of ``[l_eq, 1]``, with ``theta_eq`` tabulated on the
half steps by RK4 *from the tip* (``theta(1) = theta_l``, ``theta'(1) = 0``, ``theta_l`` from
the first integral at the exit unless given), which stays well conditioned as the rod bends
into a loop (``theta_l + alpha -> pi``), where an integration from the exit approaches the
saddle of the pendulum and amplifies every error. Accuracy about ``1e-7`` relative on the
three lowest roots (the grid error, fourth order; ~24 steps per unit of the largest local
wavenumber times ``L``), about ``0.3 ms`` per equilibrium (``python -m dynamics.stability
``python -m benchmarks.oracle``).

``vibration_frequencies_spectral`` discretizes the same boundary-value problem, with the
moving-boundary unknown ``l~``, by Chebyshev collocation and solves the generalized matrix
eigenproblem ``A z = omega^2 B z`` (scipy.linalg.eig, the infinite eigenvalues of the
singular ``B`` discarded); ``theta_eq`` there comes from scipy's DOP853. It shares no code
with the shooting method (only the input checks), finds every eigenvalue at once (so it
cannot skip a root either), and is about a hundred times slower. It is written on the
outside part scaled to unit length (``xi = (s - l_eq)/L``, forces in ``B/L^2``), which keeps
it accurate from ``L = 1e-4`` (bending roots ``~1e17`` times the axial one) to ``L > 3``.

Why the root finder cannot skip roots
-------------------------------------
``det H`` alone cannot tell whether a bracket without a sign change holds no root or two
(the axial spring-mass mode and the first bending mode nearly coincide at small loads and
cross exactly at ``p = 0``, so their splitting can be arbitrarily small). The shooting kernel
therefore also returns an exact *eigenvalue count*: the system is Hamiltonian,
``u = (x~, y~, theta~)``, ``v = (N~_x, N~_y, M~)``, ``u' = dH/dv``, ``v' = -dH/du`` with

.. math::

    \\mathcal H = N~_x(-\\theta~\\sin\\theta_{eq}) + N~_y\\theta~\\cos\\theta_{eq} + M~^2/2
                  + \\omega^2 (x~^2 + y~^2)/2
                  - (N_x\\cos\\theta_{eq} + N_y\\sin\\theta_{eq})\\theta~^2/2,

the exit conditions span a Lagrangian plane (for every ``omega^2``) and the tip conditions are
the plane ``v = 0``. ``dH/d omega^2 >= 0`` and the inside mass ``l_eq + lhat >= 0`` make every
intersection of the propagated plane with ``v = 0`` a positive crossing as ``omega^2`` grows,
so the number of eigenvalues below ``omega^2`` is a Maslov index. It is computed from the
continuously lifted phase of ``det(U + iV)`` along ``s`` (``U, V`` the position and force parts
of the propagated frame, in symplectically rescaled coordinates) and the eigenvalues of the
symmetric matrix ``V U^{-1}`` at the tip: with ``F`` the lift and ``r_j`` those eigenvalues,
``(sum_j atan r_j - F)/pi + #{r_j < 0}`` is an integer that steps up by one at each
eigenvalue and is otherwise continuous in all parameters; below the lowest eigenvalue it is
therefore one constant for every state (``_COUNT_OFFSET = 2`` with the lift used here, read
off at ``p = 0`` where the spectrum is known, and checked against the spectral eigenvalues
at many states by the tests). With this count the roots are isolated by bisection
(a bracket whose count difference is 1 holds exactly one root, where ``h`` changes sign, and
is refined by Brent's method on the normalized determinant); a bracket that keeps a count
difference of 2 down to round-off is a double root. The count also bounds the search: the
lower end is moved down until no eigenvalue lies below it (unstable states have
``omega_1^2 < 0``) and the upper end up until ``n_roots`` lie below it, starting from the
clamped-free estimates ``beta_j^4 / L^4`` of the outside length ``L = 1 - l_eq`` and the
spring-mass value ``k / (1 + lhat)``, and the grid is sized from the largest ``|omega^2|``, the
load and the largest curvature (24 steps per unit of ``L max(|omega^2|^{1/4}, lambda,
max theta_eq', 1)``); the tests include splittings down to ``1e-7`` relative, exact double
roots, ``L`` from ``5e-5`` to ``4`` and negative roots down to ``-2 Omega^2``.

At full insertion (``l_eq = 1``, ``p = 1/cos(alpha)``) the outside part has vanished: the
functions return the limit, the spring-mass root ``k / (1 + lhat)`` and ``+inf`` for the
bending roots.

Example (``python -m dynamics.stability``): the paper's states at ``q = 0.7``,
``alpha = 5.49 deg``, ``lhat = 0.5``: ``theta_l = 0.1 pi`` (``p = 0.2903``) has
``omega^2/Omega^2 = 0.1064, 0.4484, 36.90`` (stable), ``theta_l = pi/3`` (``p = 0.2917``) has
``-0.04586, 0.5054, 15.62`` (unstable). The magnitudes printed in the paper (0.24, 1.36,
123.56 and -0.11, 1.36, 49.1) are not reproduced (see ``PHYSICS.md``); the signs are.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numba
import numpy as np

from ._roots import brent_step
from .validation import check_int, check_real

__all__ = [
    "OMEGA2_UNIT",
    "STATUS_MESSAGES",
    "VibrationResult",
    "vibration_frequencies",
    "vibration_frequencies_spectral",
    "lowest_omega2",
    "is_stable",
    "count_below",
    "determinant",
    "signed_log_determinant",
    "paper_example_states",
]

#: ``Omega^2 T0^2 = (2 pi)^2``: ``omega^2`` in units of ``Omega^2`` times this is ``omega^2 T0^2``.
OMEGA2_UNIT = 4.0 * math.pi * math.pi

#: Status codes of :class:`VibrationResult` (as scipy's ``OptimizeResult``).
STATUS_MESSAGES = {
    0: "Success.",
    1: "The eigenvalue search did not converge (grid or bracket limit reached).",
    2: "The spectral discretization did not converge (the two resolutions disagree).",
}

# clamped-free cantilever: roots of 1 + cos(beta) cosh(beta) = 0 (only estimates use them)
_BETA_CF = np.array([1.8751040687119611, 4.6940911329741745, 7.8547574382376126,
                     10.995540734875467, 14.137168391046471, 17.278759532088237])

_STEPS_PER_RADIAN = 24.0      # grid: steps per unit of L max(|mu|^(1/4), lambda, max theta', 1)
_MIN_STEPS = 48
_MAX_STEPS = 1 << 16
_MAX_PHASE_STEP = 1.0         # largest phase increment of det(U + iV) per step [rad]
_GS_EVERY = 4                 # Gram-Schmidt re-orthonormalization period [steps]
#: The raw Maslov count of :func:`_shoot` below the lowest eigenvalue (module docstring).
_COUNT_OFFSET = 2


# =========================================================================== results
@dataclass(frozen=True)
class VibrationResult:
    """The lowest vibration eigenvalues of one equilibrium (paper Sec. III.B).

    Attributes
    ----------
    omega2 : tuple of float
        The ``n_roots`` lowest ``omega^2 / Omega^2``, ascending (``Omega = 2 pi / T0``);
        a double root appears twice.
    stable : bool
        ``omega2[0] > 0`` (paper: stable iff the lowest eigenvalue is strictly positive).
    lhat : float
        Inside length ``lhat / lbar`` used (the frequencies depend on it, the sign of
        ``omega2[0]`` does not).
    n_unstable : int
        Number of eigenvalues ``omega^2 < 0`` among those found (the Morse index if it is
        below ``n_roots``).
    success : bool
    status : int
        Key of :data:`STATUS_MESSAGES`.
    message : str
    method : str
        ``"shooting"`` (det H, paper's method) or ``"spectral"`` (Chebyshev collocation).
    nfev : int
        Number of shooting integrations (``"shooting"``) or matrix eigenproblems solved.
    """

    omega2: tuple
    stable: bool
    lhat: float
    n_unstable: int
    success: bool
    status: int
    message: str
    method: str
    nfev: int


# =========================================================================== kernels
@numba.njit(cache=True)
def _theta_table(lam2, alpha, theta_l, L, n, sin_t, cos_t):
    """``theta_eq`` on the half-step grid ``s_j = l_eq + j L / (2n)``, ``j = 0..2n``.

    Classical RK4 with step ``L/(2n)`` on paper Eq. (diffproblemangolo),
    ``theta'' = -lambda^2 sin(theta + alpha)``, integrated *from the tip*, ``theta(1) =
    theta_l``, ``theta'(1) = 0``: near a loop (``theta_l + alpha -> pi``) the solution leaves
    the saddle of the pendulum there, and the integration toward the exit is well
    conditioned (from the exit it would approach the saddle and amplify every error).
    Writes ``sin_t, cos_t`` ((2n+1,) float64) and returns ``(theta(l_eq), theta'(l_eq))``,
    which are ``(0, M(l_eq)/B)`` at a true equilibrium.
    """
    hh = -L / (2 * n)
    th = theta_l
    om = 0.0
    sin_t[2 * n] = math.sin(th)
    cos_t[2 * n] = math.cos(th)
    for j in range(2 * n, 0, -1):
        k1t = om
        k1o = -lam2 * math.sin(th + alpha)
        k2t = om + 0.5 * hh * k1o
        k2o = -lam2 * math.sin(th + 0.5 * hh * k1t + alpha)
        k3t = om + 0.5 * hh * k2o
        k3o = -lam2 * math.sin(th + 0.5 * hh * k2t + alpha)
        k4t = om + hh * k3o
        k4o = -lam2 * math.sin(th + hh * k3t + alpha)
        th += hh * (k1t + 2.0 * k2t + 2.0 * k3t + k4t) / 6.0
        om += hh * (k1o + 2.0 * k2o + 2.0 * k3o + k4o) / 6.0
        sin_t[j - 1] = math.sin(th)
        cos_t[j - 1] = math.cos(th)
    return th, om


@numba.njit(cache=True, inline="always")
def _pendulum_rk4(chi, om, hh, lam2):
    """One classical RK4 step ``hh`` of the loop form's elastica ``chi'' = lam2 sin(chi)``
    (``om = chi'``); returns ``(chi, om)``."""
    k1t = om
    k1o = lam2 * math.sin(chi)
    k2t = om + 0.5 * hh * k1o
    k2o = lam2 * math.sin(chi + 0.5 * hh * k1t)
    k3t = om + 0.5 * hh * k2o
    k3o = lam2 * math.sin(chi + 0.5 * hh * k2t)
    k4t = om + hh * k3o
    k4o = lam2 * math.sin(chi + hh * k3t)
    return (chi + hh * (k1t + 2.0 * k2t + 2.0 * k3t + k4t) / 6.0,
            om + hh * (k1o + 2.0 * k2o + 2.0 * k3o + k4o) / 6.0)


@numba.njit(cache=True)
def _loop_table(lam2, alpha, gap, L, n, sin_t, cos_t):
    """:func:`_theta_table` near a loop, in the deviation ``chi = pi - alpha - theta``.

    ``chi'' = lambda^2 sin(chi)`` from the tip, ``chi(1) = gap = pi - theta_l - alpha``,
    ``chi'(1) = 0``: near the saddle ``chi`` is tiny and keeps its full relative precision,
    where ``theta`` itself could not (a loop with ``gap = 1e-13`` is an ordinary state at a
    high load with a long outside part). Same outputs as :func:`_theta_table`.
    """
    hh = -L / (2 * n)
    chi = gap
    om = 0.0
    sin_t[2 * n] = math.sin(alpha + chi)
    cos_t[2 * n] = -math.cos(alpha + chi)
    for j in range(2 * n, 0, -1):
        chi, om = _pendulum_rk4(chi, om, hh, lam2)
        sin_t[j - 1] = math.sin(alpha + chi)
        cos_t[j - 1] = -math.cos(alpha + chi)
    return (math.pi - alpha) - chi, -om


@numba.njit(cache=True)
def _table(par, n, sin_t, cos_t):
    """``theta_eq`` tables for the state ``par`` (loop form if ``par[9] > 0``)."""
    alpha = math.atan2(par[1], par[2])
    if par[9] > 0.0:
        return _loop_table(par[0], alpha, par[9], par[7], n, sin_t, cos_t)
    return _theta_table(par[0], alpha, par[8], par[7], n, sin_t, cos_t)


@numba.njit(cache=True)
def _loop_exit(lam2, alpha, gap, L, n):
    """``theta(l_eq)`` of the loop-form integration with ``n`` steps (no tables)."""
    hh = -L / n
    chi = gap
    om = 0.0
    for _ in range(n):
        chi, om = _pendulum_rk4(chi, om, hh, lam2)
    return (math.pi - alpha) - chi


@numba.njit(cache=True, inline="always")
def _rhs(x0, x1, x2, x3, x4, x5, sn, cs, b, g, ntb):
    """Scaled Eq. (sys:vibrations) for one fundamental solution; returns its derivative.

    Scaled variables ``w = (b^1.5 x~, b^1.5 y~, b^0.5 theta~, N~_x/b^1.5, N~_y/b^1.5,
    M~/b^0.5)`` (a symplectic rescaling that keeps every coefficient of order ``b``);
    ``g = mu / b^3``, ``ntb = N_t / b`` with the tangential force
    ``N_t = N_x cos(theta) + N_y sin(theta) = -P cos(theta + alpha)``.
    """
    return (-b * sn * x2, b * cs * x2, b * x5, -g * x0, -g * x1,
            b * (sn * x3 - cs * x4) + ntb * x2)


@numba.njit(cache=True)
def _cdet(w):
    """``det(U + iV)`` of a frame ``w`` ((6, 3) float64), ``U = w[:3]``, ``V = w[3:]``."""
    a00 = complex(w[0, 0], w[3, 0])
    a01 = complex(w[0, 1], w[3, 1])
    a02 = complex(w[0, 2], w[3, 2])
    a10 = complex(w[1, 0], w[4, 0])
    a11 = complex(w[1, 1], w[4, 1])
    a12 = complex(w[1, 2], w[4, 2])
    a20 = complex(w[2, 0], w[5, 0])
    a21 = complex(w[2, 1], w[5, 1])
    a22 = complex(w[2, 2], w[5, 2])
    return (a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20))


@numba.njit(cache=True)
def _gram_schmidt(w):
    """Orthonormalize the columns of ``w`` ((6, 3), in place); return ``log(r00 r11 r22)``.

    ``w -> w R^{-1}`` with ``R`` upper triangular with a positive diagonal: the plane is
    unchanged and ``det(U + iV)``, ``det V`` are divided by ``det R > 0``.
    """
    logr = 0.0
    for c in range(3):
        for d in range(c):
            dot = 0.0
            for i in range(6):
                dot += w[i, c] * w[i, d]
            for i in range(6):
                w[i, c] -= dot * w[i, d]
        nrm = 0.0
        for i in range(6):
            nrm += w[i, c] * w[i, c]
        nrm = math.sqrt(nrm)
        logr += math.log(nrm)
        for i in range(6):
            w[i, c] /= nrm
    return logr


@numba.njit(cache=True)
def _det3(a):
    return (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
            - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
            + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))


@numba.njit(cache=True)
def _sym_eig3(a, ev):
    """Eigenvalues of a symmetric 3 x 3 matrix ``a`` (copied) into ``ev`` ((3,)); cyclic Jacobi."""
    m = a.copy()
    for _ in range(50):
        off = m[0, 1] ** 2 + m[0, 2] ** 2 + m[1, 2] ** 2
        scale = m[0, 0] ** 2 + m[1, 1] ** 2 + m[2, 2] ** 2 + off
        if off <= 1e-32 * scale or off == 0.0:
            break
        for p in range(2):
            for q in range(p + 1, 3):
                apq = m[p, q]
                if apq == 0.0:
                    continue
                theta = (m[q, q] - m[p, p]) / (2.0 * apq)
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for r in range(3):
                    mrp = m[r, p]
                    mrq = m[r, q]
                    m[r, p] = c * mrp - s * mrq
                    m[r, q] = s * mrp + c * mrq
                for r in range(3):
                    mpr = m[p, r]
                    mqr = m[q, r]
                    m[p, r] = c * mpr - s * mqr
                    m[q, r] = s * mpr + c * mqr
    for i in range(3):
        ev[i] = m[i, i]


@numba.njit(cache=True)
def _shoot(mu, par, sin_t, cos_t, n):
    """Integrate Eq. (sys:vibrations) from the exit with the fundamental solutions.

    Parameters
    ----------
    mu : float
        ``omega^2 T0^2`` (internal units).
    par : (10,) float64
        ``(P, sin alpha, cos alpha, k, kappa0, m_in, l_eq, L, theta_l, gap)`` with
        ``P = lambda^2``, ``kappa0 = M(l_eq)/B``, ``m_in = l_eq + lhat``, ``L = 1 - l_eq``, the
        tip rotation ``theta_l`` and, near a loop, ``gap = pi - theta_l - alpha > 0`` (else 0).
    sin_t, cos_t : (2n+1,) float64
        ``sin, cos theta_eq`` on the half-step grid (:func:`_theta_table`).
    n : int
        Number of RK4 steps on ``[l_eq, 1]``.

    Returns
    -------
    hn : float
        ``det V(1)`` of the orthonormalized frame: the sign of ``h = det H`` (paper's
        ``H``, rows ``(M~, N~_x, N~_y)(1)``, columns ``X = (l~, M~(l_eq), N~_y(l_eq))``) and a
        bounded magnitude.
    log_scale : float
        ``h = hn exp(log_scale)``.
    raw_count : int
        Maslov count; the number of eigenvalues below ``mu`` is ``raw_count - _COUNT_OFFSET``.
    max_dphi : float
        Largest phase step of ``det(U + iV)`` [rad] (the count needs it well below pi).
    """
    P = par[0]
    sa = par[1]
    ca = par[2]
    k = par[3]
    kap = par[4]
    m_in = par[5]
    L = par[7]
    b = max(abs(mu) ** 0.25, 1.0 / L, math.sqrt(P), 1.0)
    sx = b ** 1.5
    st = math.sqrt(b)
    g = mu / (b * b * b)
    cbc = P * sa * kap - k + mu * m_in
    w = np.zeros((6, 3))
    # X = (l~, M~0, N~y0), Eq. (sys:modes-bcnd), in scaled variables
    w[0, 0] = -sx
    w[2, 0] = -st * kap
    w[3, 0] = cbc / sx
    w[3, 1] = -kap / sx
    w[5, 1] = 1.0 / st
    w[4, 2] = 1.0 / sx
    # continuous lift of arg det(U + iV) at the exit: det = -(b + kap^2/b)/sx + i cbc/b^3.5
    lift = -math.pi - math.atan2(cbc / b ** 3.5, (b + kap * kap / b) / sx)
    log_scale = 3.5 * math.log(b) + _gram_schmidt(w)
    dprev = _cdet(w)
    hs = L / n
    half = 0.5 * hs
    sixth = hs / 6.0
    max_dphi = 0.0
    nb = -P / b
    for i in range(n):
        j = 2 * i
        s0 = sin_t[j]
        c0 = cos_t[j]
        s1 = sin_t[j + 1]
        c1 = cos_t[j + 1]
        s2 = sin_t[j + 2]
        c2 = cos_t[j + 2]
        nt0 = nb * (ca * c0 - sa * s0)
        nt1 = nb * (ca * c1 - sa * s1)
        nt2 = nb * (ca * c2 - sa * s2)
        for c in range(3):
            x0 = w[0, c]
            x1 = w[1, c]
            x2 = w[2, c]
            x3 = w[3, c]
            x4 = w[4, c]
            x5 = w[5, c]
            a0, a1, a2, a3, a4, a5 = _rhs(x0, x1, x2, x3, x4, x5, s0, c0, b, g, nt0)
            b0, b1, b2, b3, b4, b5 = _rhs(x0 + half * a0, x1 + half * a1, x2 + half * a2,
                                          x3 + half * a3, x4 + half * a4, x5 + half * a5,
                                          s1, c1, b, g, nt1)
            d0, d1, d2, d3, d4, d5 = _rhs(x0 + half * b0, x1 + half * b1, x2 + half * b2,
                                          x3 + half * b3, x4 + half * b4, x5 + half * b5,
                                          s1, c1, b, g, nt1)
            e0, e1, e2, e3, e4, e5 = _rhs(x0 + hs * d0, x1 + hs * d1, x2 + hs * d2,
                                          x3 + hs * d3, x4 + hs * d4, x5 + hs * d5,
                                          s2, c2, b, g, nt2)
            w[0, c] = x0 + sixth * (a0 + 2.0 * (b0 + d0) + e0)
            w[1, c] = x1 + sixth * (a1 + 2.0 * (b1 + d1) + e1)
            w[2, c] = x2 + sixth * (a2 + 2.0 * (b2 + d2) + e2)
            w[3, c] = x3 + sixth * (a3 + 2.0 * (b3 + d3) + e3)
            w[4, c] = x4 + sixth * (a4 + 2.0 * (b4 + d4) + e4)
            w[5, c] = x5 + sixth * (a5 + 2.0 * (b5 + d5) + e5)
        if (i + 1) % _GS_EVERY == 0 or i == n - 1:
            log_scale += _gram_schmidt(w)
            d = _cdet(w)
            z = d * dprev.conjugate()
            dphi = math.atan2(z.imag, z.real)
            lift += dphi
            max_dphi = max(max_dphi, abs(dphi))
            dprev = d
    # eigenvalue count at the tip: eigenvalues r_j of the symmetric R = V U^{-1}
    U = np.empty((3, 3))
    V = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            U[r, c] = w[r, c]
            V[r, c] = w[r + 3, c]
    hn = _det3(V)
    # R = V adj(U) / det(U); a singular U (measure zero) is nudged, the count is unaffected
    du = _det3(U)
    if du == 0.0:
        du = 1e-300
    adj = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            r1 = (c + 1) % 3
            r2 = (c + 2) % 3
            c1 = (r + 1) % 3
            c2 = (r + 2) % 3
            adj[r, c] = U[r1, c1] * U[r2, c2] - U[r1, c2] * U[r2, c1]
    Rs = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            acc = 0.0
            for m in range(3):
                acc += V[r, m] * adj[m, c]
            Rs[r, c] = acc / du
    for r in range(3):
        for c in range(r + 1, 3):
            avg = 0.5 * (Rs[r, c] + Rs[c, r])
            Rs[r, c] = avg
            Rs[c, r] = avg
    ev = np.empty(3)
    _sym_eig3(Rs, ev)
    atan_sum = 0.0
    neg = 0
    for j in range(3):
        atan_sum += math.atan(ev[j])
        if ev[j] < 0.0:
            neg += 1
    raw = round((atan_sum - lift) / math.pi) + neg
    return hn, log_scale, raw, max_dphi


@numba.njit(cache=True)
def _grid_steps(mu_abs, par):
    """RK4 steps for ``|omega^2 T0^2| <= mu_abs``: ``_STEPS_PER_RADIAN`` per unit of
    ``L max(mu_abs^(1/4), lambda, max theta_eq', 1)``, the largest local wavenumber times the
    outside length; ``max theta_eq' = 2 lambda sin((theta_l + alpha)/2)`` (first integral)
    matters for strongly bent states, whose coefficients vary fastest."""
    L = par[7]
    lam = math.sqrt(par[0])
    eta = abs(math.sin(0.5 * (par[8] + math.atan2(par[1], par[2]))))
    x = L * max(mu_abs ** 0.25, lam, 2.0 * lam * eta, 1.0)
    n = int(math.ceil(_STEPS_PER_RADIAN * x))
    return min(max(n, _MIN_STEPS), _MAX_STEPS)


@numba.njit(cache=True)
def _brent(a, b, fa, fb, par, sin_t, cos_t, n, rtol, atol):
    """Brent's method on ``hn(mu)`` in ``[a, b]`` with ``fa fb < 0``, to ``rtol |root| + atol``;
    returns ``(root, nfev)``."""
    nfev = 0
    c = a
    fc = fa
    d = b - a
    e = d
    for _ in range(200):
        a, b, c, fa, fb, fc, d, e, done = brent_step(a, b, c, fa, fb, fc, d, e, rtol, atol)
        if done:
            return b, nfev
        fb = _shoot(b, par, sin_t, cos_t, n)[0]
        nfev += 1
    return b, nfev


@numba.njit(cache=True)
def _lowest_eigenvalues(par, n_roots, rtol, out):
    """The ``n_roots`` lowest eigenvalues ``mu = omega^2 T0^2`` of Eqs. (sys:vibrations),
    (sys:modes-bcnd).

    ``par`` as in :func:`_shoot`; ``out`` ((n_roots,) float64) receives them ascending;
    ``rtol`` is the relative tolerance of each root (Brent's), and the relative width below
    which a bracket still holding two roots is taken for a double root.
    Returns ``(status, nfev, n_steps, theta(l_eq), theta'(l_eq))`` (the last two from the
    tip integration of :func:`_theta_table`, for the equilibrium check); ``status`` 0 on
    success, 1 when a grid or bracket limit was reached.
    """
    k = par[3]
    L = par[7]
    m_tot = par[5] + L
    # estimates, sorted: spring-mass k / (m_in + L) and clamped-free beta_j^4 / L^4
    est = np.empty(n_roots + 1)
    est[0] = k / m_tot if m_tot > 0.0 else 1.0
    for j in range(n_roots):
        beta = _BETA_CF[j] if j < _BETA_CF.size else (j + 0.5) * math.pi
        est[j + 1] = beta ** 4 / L ** 4
    est.sort()
    hi = 1.5 * est[n_roots - 1] + 1.0
    lo = 0.0
    nfev = 0
    n = 0
    sin_t = np.empty(1)
    cos_t = np.empty(1)
    ex = (0.0, 0.0)
    # --- brackets: N(lo) = 0 and N(hi) >= n_roots on one grid sized for max(|lo|, hi)
    have_lo = False
    have_hi = False
    rl = (0.0, 0.0, 0, 0.0)
    rh = (0.0, 0.0, 0, 0.0)
    n_lo = 0
    n_hi = 0
    for _ in range(80):
        n_new = max(_grid_steps(max(hi, abs(lo)), par), n)
        if n_new != n:
            n = n_new
            sin_t = np.empty(2 * n + 1)
            cos_t = np.empty(2 * n + 1)
            ex = _table(par, n, sin_t, cos_t)
            have_lo = False
            have_hi = False
        if not have_lo:
            rl = _shoot(lo, par, sin_t, cos_t, n)
            nfev += 1
            have_lo = True
        if not have_hi:
            rh = _shoot(hi, par, sin_t, cos_t, n)
            nfev += 1
            have_hi = True
        if max(rh[3], rl[3]) > _MAX_PHASE_STEP:
            if n >= _MAX_STEPS:
                return 1, nfev, n, ex[0], ex[1]
            n = min(2 * n, _MAX_STEPS)
            sin_t = np.empty(2 * n + 1)
            cos_t = np.empty(2 * n + 1)
            ex = _table(par, n, sin_t, cos_t)
            have_lo = False
            have_hi = False
            continue
        n_hi = rh[2] - _COUNT_OFFSET
        n_lo = rl[2] - _COUNT_OFFSET
        if n_lo > 0:
            lo = -max(8.0 * abs(lo), est[0], 1.0)
            have_lo = False
            continue
        if n_hi < n_roots:
            hi = 2.0 * hi
            have_hi = False
            continue
        break
    else:
        return 1, nfev, n, ex[0], ex[1]
    # --- isolate by bisection on the count, refine simple roots by Brent on hn
    cap = 64 + 8 * n_roots
    sa_ = np.empty(cap)
    sb_ = np.empty(cap)
    sfa = np.empty(cap)
    sfb = np.empty(cap)
    sna = np.empty(cap, dtype=np.int64)
    snb = np.empty(cap, dtype=np.int64)
    top = 0
    sa_[0] = lo
    sb_[0] = hi
    sfa[0] = rl[0]
    sfb[0] = rh[0]
    sna[0] = n_lo
    snb[0] = n_hi
    top = 1
    found = 0
    scale = max(est[0], 1.0)
    while top > 0 and found < n_roots:
        top -= 1
        a = sa_[top]
        b = sb_[top]
        fa = sfa[top]
        fb = sfb[top]
        na = sna[top]
        nb = snb[top]
        if na >= n_roots or nb == na:
            continue
        width_tol = rtol * max(abs(a), abs(b), 1e-3 * scale)
        if nb - na == 1 and (fa > 0.0) != (fb > 0.0):
            root, nf = _brent(a, b, fa, fb, par, sin_t, cos_t, n, rtol, 1e-3 * rtol * scale)
            nfev += nf
            out[found] = root
            found += 1
            continue
        if b - a <= width_tol:
            # a multiple root (or a sign-less simple one at round-off width)
            for _ in range(nb - na):
                if found < n_roots:
                    out[found] = 0.5 * (a + b)
                    found += 1
            continue
        if a >= 0.0 and b > 8.0 * max(a, 1e-3 * scale):
            m = math.sqrt(max(a, 1e-3 * scale) * b)
        else:
            m = 0.5 * (a + b)
        rm = _shoot(m, par, sin_t, cos_t, n)
        nfev += 1
        nm = rm[2] - _COUNT_OFFSET
        if top + 2 > cap:
            return 1, nfev, n, ex[0], ex[1]
        # push the upper half first so that the lower half is processed first
        sa_[top] = m
        sb_[top] = b
        sfa[top] = rm[0]
        sfb[top] = fb
        sna[top] = nm
        snb[top] = nb
        top += 1
        sa_[top] = a
        sb_[top] = m
        sfa[top] = fa
        sfb[top] = rm[0]
        sna[top] = na
        snb[top] = nm
        top += 1
    if found < n_roots:
        return 1, nfev, n, ex[0], ex[1]
    return 0, nfev, n, ex[0], ex[1]


@numba.njit(cache=True)
def _count_and_det(par, mus, n, counts, hn, log_scale):
    """Count and determinant at every ``mus[i]`` ((m,) float64, ``omega^2 T0^2``) on one grid.

    Writes ``counts`` ((m,) int64: eigenvalues below ``mus[i]``), ``hn`` and ``log_scale``
    ((m,) float64: ``h = hn exp(log_scale)``). Returns
    ``(theta(l_eq), theta'(l_eq), max phase step)``.
    """
    sin_t = np.empty(2 * n + 1)
    cos_t = np.empty(2 * n + 1)
    ex = _table(par, n, sin_t, cos_t)
    worst = 0.0
    for i in range(mus.size):
        r = _shoot(mus[i], par, sin_t, cos_t, n)
        hn[i] = r[0]
        log_scale[i] = r[1]
        counts[i] = r[2] - _COUNT_OFFSET
        worst = max(worst, r[3])
    return ex[0], ex[1], worst


# =========================================================================== validation
_EQUILIBRIUM_RTOL = 1e-6   # residual of the equilibrium conditions accepted on input
_MAX_ROOTS = 50


def _real(name, x, low, high, high_open=False, low_open=False, unit=""):
    """:func:`check_real` with a fast path for a plain in-range float (the common case)."""
    if type(x) is float and math.isfinite(x):
        if (low is None or (x > low if low_open else x >= low)) and (
                high is None or (x < high if high_open else x <= high)):
            return x
    return check_real(name, x, low, high, low_open=low_open, high_open=high_open, unit=unit)


def _not_equilibrium(l_eq, kap, why):
    return ValueError(
        f"(l_eq, exit_curvature) = ({l_eq:g}, {kap:g}) is not an equilibrium at this load: "
        f"{why}; pass the exit position and curvature of an equilibrium (dynamics.equilibrium), "
        "or check_equilibrium=False")


_LOOP_GAP = 1e-3   # below this pi - theta_l - alpha, theta_eq is integrated in loop form


def _parameters(q, alpha, p, l_eq, exit_curvature, lhat):
    """Check the physical inputs; return ``par`` ((10,) float64, see :func:`_shoot`).

    The tip rotation comes from the elastica's first integral at the exit,
    ``cos(theta_l + alpha) = cos(alpha) - kappa0^2 / (2 lambda^2)``, on the side of the exit
    curvature (first-mode equilibria, ``theta_eq`` monotone). Near a loop
    (``gap = pi - theta_l - alpha < 1e-3``) that gap is only a first guess: the methods fix
    it from the outside length (:func:`_shooting_state`).
    """
    q = _real("q", q, 0.0, None, low_open=True)
    alpha = _real("alpha", alpha, 0.0, 0.5 * math.pi, high_open=True, unit="rad")
    p = _real("p", p, 0.0, None)
    lhat = _real("lhat", lhat, 0.0, None)
    l_eq = _real("l_eq", l_eq, -lhat, 1.0)
    kap = _real("exit_curvature", exit_curvature, None, None)
    k = 27.0 * math.pi**2 * q / 16.0
    P = p * k
    theta_l = gap = 0.0
    if P > 0.0 and kap != 0.0:
        # sin(phi/2)^2 = sin(alpha/2)^2 + kap^2/(4P), cos(phi/2)^2 = cos(alpha/2)^2 - kap^2/(4P)
        x = kap * kap / (4.0 * P)
        c2 = math.cos(0.5 * alpha) ** 2 - x
        if c2 < -_EQUILIBRIUM_RTOL * math.cos(0.5 * alpha) ** 2:
            raise _not_equilibrium(l_eq, kap, "the exit curvature exceeds that of the loop, "
                                   "kappa0^2 > 4 lambda^2 cos^2(alpha/2)")
        c2 = max(c2, 0.0)                                   # a loop to round-off
        s2 = math.sqrt(math.sin(0.5 * alpha) ** 2 + x)
        half_phi = math.atan2(s2, math.sqrt(c2))
        theta_l = (2.0 * half_phi if kap > 0.0 else -2.0 * half_phi) - alpha
        gap = 2.0 * math.atan2(math.sqrt(c2), s2)           # pi - phi without cancellation
        if kap > 0.0 and gap < _LOOP_GAP and l_eq < 1.0:
            gap = max(gap, 1e-300)                           # loop form (_loop_gap)
        else:
            gap = 0.0
    return np.array([P, math.sin(alpha), math.cos(alpha), k, kap, l_eq + lhat, l_eq,
                     1.0 - l_eq, theta_l, gap])


def _loop_gap(par, theta_exit):
    """Near a loop, the gap ``pi - theta_l - alpha`` for which ``theta_eq`` integrated from
    the tip over the outside length reaches the exit with ``theta = 0``; it decreases like
    ``exp(-lambda L)`` and cannot be recovered from ``kappa0`` in double precision.
    ``theta_exit(gap)`` is decreasing; Brent's method on ``log(gap)``. Returns ``par`` updated
    (unchanged if no root is bracketed: the equilibrium check then rejects the state)."""
    from scipy.optimize import brentq

    if par[9] <= 0.0:
        return par
    def f(x):
        return theta_exit(math.exp(x))

    gap = par[9]
    if gap < 1e-6:
        # kappa0 no longer resolves the gap: start from the separatrix (eta = 1), where
        # tan((pi - phi)/4) = exp(-u_tip), u_tip = lambda L + atanh(sin(alpha/2))
        alpha = math.atan2(par[1], par[2])
        u_tip = math.sqrt(par[0]) * par[7] + math.atanh(math.sin(0.5 * alpha))
        gap = max(4.0 * math.atan(math.exp(-min(u_tip, 700.0))), 1e-300)
    lo = hi = math.log(gap)
    f_lo = f_hi = f(lo)
    while f_lo < 0.0 and lo > -690.0:
        lo = max(lo - 3.0, -690.0)
        f_lo = f(lo)
    while f_hi > 0.0 and hi < math.log(2.0 * _LOOP_GAP):
        hi = min(hi + 3.0, math.log(2.0 * _LOOP_GAP))
        f_hi = f(hi)
    if not (f_lo >= 0.0 >= f_hi):
        return par
    x = lo if f_lo == 0.0 else hi if f_hi == 0.0 else brentq(f, lo, hi, xtol=1e-13, rtol=1e-14)
    out = par.copy()
    out[9] = math.exp(x)
    out[8] = math.pi - math.atan2(par[1], par[2]) - out[9]
    return out


def _shooting_state(q, alpha, p, l_eq, exit_curvature, lhat):
    """``par`` for the shooting kernels, with a near-loop gap fixed by the RK4 loop form."""
    par = _parameters(q, alpha, p, l_eq, exit_curvature, lhat)
    if par[9] > 0.0:
        alpha_ = math.atan2(par[1], par[2])
        n = 4 * _grid_steps(0.0, par)
        par = _loop_gap(par, lambda g: _loop_exit(par[0], alpha_, g, par[7], n))
    return par


def _check_equilibrium(par, theta_exit, dtheta_exit):
    """Raise ``ValueError`` unless ``(l_eq, exit_curvature)`` is an equilibrium at ``p``.

    Axial balance (paper Eq. sys:equilibrium-bcnd), ``k l_eq + kappa0^2 / 2 = P cos(alpha)``,
    relative to the largest term; and ``theta_eq`` integrated from the tip (``theta(1) =
    theta_l``, ``theta'(1) = 0``) must reach the exit with ``theta(l_eq) = 0`` (to 1e-6 rad)
    and ``theta'(l_eq) = kappa0`` (relative to ``max(|kappa0|, lambda)``).
    """
    P, _, ca, k, kap, _, l_eq, _, _, _ = par
    axial = k * l_eq + 0.5 * kap * kap - P * ca
    scale = max(P, k * abs(l_eq), 0.5 * kap * kap)
    if abs(axial) > _EQUILIBRIUM_RTOL * scale or (scale == 0.0 and axial != 0.0):
        raise _not_equilibrium(l_eq, kap, f"the axial balance k l_eq + kappa0^2/2 = P cos(alpha) "
                               f"is off by {axial:.3g} (allowed: relative {_EQUILIBRIUM_RTOL:g})")
    if abs(theta_exit) > _EQUILIBRIUM_RTOL:
        raise _not_equilibrium(l_eq, kap, f"the elastica from the free tip reaches the exit with "
                               f"theta = {theta_exit:.3g} rad, not 0 (allowed: "
                               f"{_EQUILIBRIUM_RTOL:g} rad)")
    if abs(dtheta_exit - kap) > _EQUILIBRIUM_RTOL * max(abs(kap), math.sqrt(P), 1e-300):
        raise _not_equilibrium(l_eq, kap, f"the elastica from the free tip reaches the exit with "
                               f"theta' = {dtheta_exit:.8g}, not exit_curvature")


def _full_insertion(par, n_roots):
    """The limit ``L = 1 - l_eq -> 0`` (full insertion, ``p cos(alpha) = 1``, straight rod).

    The outside part has vanished: its bending eigenvalues ``~ beta_j^4 / L^4`` are ``+inf``
    and the lowest is the whole rod on the spring, ``k / (gamma (lbar + lhat))`` (the
    quasi-static axial stiffness ``k + dF_c/dl_eq`` tends to ``k``; tested as a limit).
    Returns the ``n_roots`` lowest ``mu``; checks the state.
    """
    P, _, ca, k, kap, m_in, l_eq, _, _, _ = par
    if kap != 0.0 or abs(P * ca - k) > _EQUILIBRIUM_RTOL * k:
        raise _not_equilibrium(l_eq, kap, "full insertion (l_eq = 1) needs the straight rod, "
                               "exit_curvature = 0, at p = 1/cos(alpha)")
    mu = np.full(n_roots, np.inf)
    mu[0] = k / m_in
    return mu


def _result(mu, status, nfev, method, lhat, success=None):
    omega2 = tuple(float(x) / OMEGA2_UNIT for x in mu)
    ok = status == 0 if success is None else success
    return VibrationResult(
        omega2=omega2, stable=bool(omega2[0] > 0.0), lhat=float(lhat),
        n_unstable=int(sum(1 for x in omega2 if x < 0.0)), success=bool(ok), status=int(status),
        message=STATUS_MESSAGES[status], method=method, nfev=int(nfev))


# =========================================================================== public API
def vibration_frequencies(q: float, alpha: float, p: float, l_eq: float, exit_curvature: float,
                          lhat: float = 0.5, n_roots: int = 3, *,
                          check_equilibrium: bool = True) -> VibrationResult:
    """The ``n_roots`` lowest roots of ``h(omega^2) = det H(omega^2)`` (paper Sec. III.B).

    Shooting on Eq. (sys:vibrations) with the boundary conditions Eq. (sys:modes-bcnd); the
    roots are isolated by the eigenvalue count of the Hamiltonian system and refined by
    Brent's method (module docstring). Accuracy about ``1e-7`` relative (the RK4 grid).

    Parameters
    ----------
    q : float
        Stiffness ratio ``16 k lbar^3 / (27 pi^2 B)``, > 0.
    alpha : float
        Tilt [rad], in [0, pi/2).
    p : float
        Load ``P / (k lbar)``, >= 0.
    l_eq : float
        Exit position of the equilibrium ``l_eq / lbar``, in ``[-lhat, 1]`` (the inside mass
        ``l_eq + lhat`` is not negative; ``l_eq = 1`` is full insertion, where only the
        spring-mass root ``k / (1 + lhat)`` is finite and the others are ``+inf``).
    exit_curvature : float
        ``theta_eq'(l_eq+) = M(l_eq) / B`` [1/lbar].
    lhat : float
        Inside length ``lhat / lbar`` >= 0 (sets the inside mass ``gamma (l_eq + lhat)``).
    n_roots : int
        How many of the lowest eigenvalues, 1 to 50.
    check_equilibrium : bool
        Reject a state that is not an equilibrium (axial balance, and ``theta_eq`` from the
        tip reaching the exit with ``theta = 0``, ``theta' = exit_curvature``, to ``1e-6``).

    Returns
    -------
    VibrationResult
        ``omega2`` in units of ``Omega^2 = (2 pi / T0)^2``, ``method = "shooting"``.
    """
    n_roots = check_int("n_roots", n_roots, 1, _MAX_ROOTS)
    par = _shooting_state(q, alpha, p, l_eq, exit_curvature, lhat)
    if par[7] == 0.0:
        return _result(_full_insertion(par, n_roots), 0, 0, "shooting", lhat)
    out = np.empty(n_roots)
    status, nfev, _, th_ex, dth_ex = _lowest_eigenvalues(par, n_roots, 1e-11, out)
    if check_equilibrium:
        _check_equilibrium(par, th_ex, dth_ex)
    return _result(out, status, nfev, "shooting", lhat)


def lowest_omega2(q: float, alpha: float, p: float, l_eq: float, exit_curvature: float,
                  lhat: float = 0.5) -> float:
    """``omega_1^2 / Omega^2``, the lowest root of ``det H``: :func:`vibration_frequencies`
    with ``n_roots = 1`` (a coarser grid), as a float. Same arguments. Raises ``RuntimeError``
    if the search fails (not seen in the tests)."""
    par = _shooting_state(q, alpha, p, l_eq, exit_curvature, lhat)
    if par[7] == 0.0:
        return float(_full_insertion(par, 1)[0]) / OMEGA2_UNIT
    out = np.empty(1)
    status, _, _, th_ex, dth_ex = _lowest_eigenvalues(par, 1, 1e-11, out)
    _check_equilibrium(par, th_ex, dth_ex)
    if status != 0:
        raise RuntimeError(STATUS_MESSAGES[status])
    return float(out[0]) / OMEGA2_UNIT


def _counts_and_dets(par, mus):
    """Counts and determinant parts at ``mus`` (``omega^2 T0^2``) on one grid; checks the state."""
    n = _grid_steps(float(np.max(np.abs(mus))), par)
    counts = np.empty(mus.size, dtype=np.int64)
    hn = np.empty(mus.size)
    ls = np.empty(mus.size)
    for _ in range(8):
        th_ex, dth_ex, worst = _count_and_det(par, mus, n, counts, hn, ls)
        if worst <= _MAX_PHASE_STEP or n >= _MAX_STEPS:
            break
        n = min(2 * n, _MAX_STEPS)
    _check_equilibrium(par, th_ex, dth_ex)
    return counts, hn, ls


def count_below(q: float, alpha: float, p: float, l_eq: float, exit_curvature: float,
                lhat: float = 0.5, omega2: float = 0.0) -> int:
    """Number of vibration eigenvalues below ``omega2`` [Omega^2] (the Maslov count).

    With ``omega2 = 0`` this is the number of unstable modes (the Morse index of the second
    variation of the energy); one integration. Same other arguments as
    :func:`vibration_frequencies`.
    """
    par = _shooting_state(q, alpha, p, l_eq, exit_curvature, lhat)
    mu = _real("omega2", omega2, None, None, unit="Omega^2") * OMEGA2_UNIT
    if par[7] == 0.0:
        return int(_full_insertion(par, 1)[0] < mu)
    return int(_counts_and_dets(par, np.array([mu]))[0][0])


def is_stable(q: float, alpha: float, p: float, l_eq: float, exit_curvature: float,
              lhat: float = 0.5) -> bool:
    """``True`` if no vibration eigenvalue is negative (``count_below(..., 0) == 0``).

    One integration at ``omega^2 = 0``: the cheap stability flag for long paths. At a fold,
    where ``omega_1^2 = 0`` exactly, either answer may come back.
    """
    return count_below(q, alpha, p, l_eq, exit_curvature, lhat, 0.0) == 0


def _determinant_parts(q, alpha, p, l_eq, exit_curvature, lhat, omega2):
    par = _shooting_state(q, alpha, p, l_eq, exit_curvature, lhat)
    try:
        w2 = np.atleast_1d(np.asarray(omega2, dtype=float))
    except (TypeError, ValueError):
        w2 = None
    if w2 is None or w2.ndim != 1 or w2.size == 0 or not np.all(np.isfinite(w2)):
        raise ValueError(f"omega2 = {omega2!r} is not allowed; allowed: a non-empty 1-D array "
                         "of finite numbers (units Omega^2)")
    if par[7] == 0.0:
        raise ValueError("l_eq = 1 (full insertion): det H is not defined without an outside "
                         "part; allowed: l_eq < 1")
    _, hn, ls = _counts_and_dets(par, w2 * OMEGA2_UNIT)
    return hn, ls


def determinant(q: float, alpha: float, p: float, l_eq: float, exit_curvature: float,
                lhat: float, omega2) -> np.ndarray:
    """``h(omega^2) = det H(omega^2)`` (paper Sec. III.B) at the given ``omega2`` [Omega^2].

    ``H`` maps ``X = (l~, M~(l_eq), N~_y(l_eq))`` to ``Y = (M~(1), N~_x(1), N~_y(1))`` in the
    project's units (``B = gamma = lbar = 1``, lengths in ``lbar``, forces in ``B/lbar^2``);
    its scale depends on that normalization, its roots do not. All values come from one
    integration grid (sized for the largest ``|omega2|``), so the curve is smooth. Values
    beyond ``1e308`` are ``+-inf``: use :func:`signed_log_determinant` for plots. Same other
    arguments as :func:`vibration_frequencies`; returns an array shaped like ``omega2``
    (1-D).
    """
    hn, ls = _determinant_parts(q, alpha, p, l_eq, exit_curvature, lhat, omega2)
    with np.errstate(over="ignore"):
        return hn * np.exp(ls)


def signed_log_determinant(q: float, alpha: float, p: float, l_eq: float,
                           exit_curvature: float, lhat: float, omega2) -> np.ndarray:
    """``sign(h) ln(1 + |h|)`` (the paper's plot of det H), computed without overflow."""
    hn, ls = _determinant_parts(q, alpha, p, l_eq, exit_curvature, lhat, omega2)
    with np.errstate(divide="ignore"):
        log_abs = np.log(np.abs(hn)) + ls
    return np.sign(hn) * np.logaddexp(0.0, log_abs)


# =========================================================================== spectral method
def _cheb(N):
    """Chebyshev points ``t_j = cos(pi j / N)`` ((N+1,)) and differentiation matrix ((N+1, N+1))
    (Trefethen, Spectral Methods in MATLAB, ``cheb.m``)."""
    j = np.arange(N + 1)
    t = np.cos(np.pi * j / N)
    c = np.where((j == 0) | (j == N), 2.0, 1.0) * (-1.0) ** j
    T = np.tile(t, (N + 1, 1)).T
    dT = T - T.T
    D = np.outer(c, 1.0 / c) / (dT + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return t, D


def _with_gap(par, gap):
    out = par.copy()
    out[9] = gap
    out[8] = math.pi - math.atan2(par[1], par[2]) - gap
    return out


def _theta_nodes(par, s):
    """``theta_eq`` at the points ``s`` ((m,)), and ``(theta, theta')`` at the exit, by scipy's
    DOP853 from the tip (paper Eq. diffproblemangolo, ``theta(1) = theta_l``,
    ``theta'(1) = 0``); near a loop in the deviation ``chi = pi - alpha - theta``,
    ``chi'' = lambda^2 sin(chi)``, ``chi(1) = gap``."""
    from scipy.integrate import solve_ivp

    P, sa, ca, _, _, _, l_eq, _, theta_l, gap = par
    if P == 0.0 or (theta_l == 0.0 and sa == 0.0):   # straight: theta_eq = theta_l
        return np.full_like(s, theta_l), theta_l, 0.0
    if gap > 0.0:
        rest = math.pi - math.atan2(sa, ca)
        with np.errstate(over="ignore", invalid="ignore"):   # gaps down to 1e-300
            sol = solve_ivp(lambda _s, y: (y[1], P * math.sin(y[0])), (1.0, l_eq), (gap, 0.0),
                            method="DOP853", rtol=1e-13, atol=1e-14 * gap, dense_output=True)
        return rest - sol.sol(s)[0], rest - float(sol.y[0, -1]), -float(sol.y[1, -1])
    sol = solve_ivp(lambda _s, y: (y[1], -P * (math.sin(y[0]) * ca + math.cos(y[0]) * sa)),
                    (1.0, l_eq), (theta_l, 0.0), method="DOP853", rtol=1e-13, atol=1e-14,
                    dense_output=True)
    return sol.sol(s)[0], float(sol.y[0, -1]), float(sol.y[1, -1])


def _spectral_matrices(par, N):
    """Collocation matrices ``A, B`` ((6(N+1)+1,)*2) of ``A z = mu^ B z``, ``mu^ = mu L^4``.

    On ``xi = (s - l_eq)/L in [0, 1]`` with the outside length ``L`` as the unit:
    ``z = (x~/L, y~/L, theta~, L M~, L^2 N~_x, L^2 N~_y)`` at the ``N+1`` Chebyshev points
    (``j = 0`` the tip, ``j = N`` the exit), then ``l~/L``. Rows: Eq. (sys:vibrations) at
    every point, with the rows of ``x~, y~, theta~, N~_x`` at the exit and of ``N~_y, M~`` at
    the tip replaced by Eq. (sys:modes-bcnd), plus ``N~_x(1) = 0``.
    """
    P, sa, ca, k, kap, m_in, l_eq, L, _, _ = par
    t, D = _cheb(N)
    s = l_eq + 0.5 * L * (1.0 + t)
    theta = _theta_nodes(par, s)[0]
    sn, cs = np.sin(theta), np.cos(theta)
    nt = -P * (ca * cs - sa * sn) * L * L   # (N_x cos(theta) + N_y sin(theta)) L^2
    Dx = 2.0 * D                            # d/dxi
    n1 = N + 1
    size = 6 * n1 + 1
    A = np.zeros((size, size))
    B = np.zeros((size, size))
    X, Y, T, NX, NY, M = (slice(i * n1, (i + 1) * n1) for i in range(6))
    eye = np.eye(n1)
    A[X, X] = Dx
    A[X, T] = np.diag(sn)
    A[Y, Y] = Dx
    A[Y, T] = -np.diag(cs)
    A[T, T] = Dx
    A[T, M] = -eye
    A[NX, NX] = Dx
    B[NX, X] = -eye
    A[NY, NY] = Dx
    B[NY, Y] = -eye
    A[M, M] = Dx
    A[M, NX] = -np.diag(sn)
    A[M, NY] = np.diag(cs)
    A[M, T] = -np.diag(nt)
    dl = 6 * n1
    ex = N                                   # exit node index
    tip = 0

    def row(var, j):
        r = var * n1 + j
        A[r, :] = 0.0
        B[r, :] = 0.0
        return r

    r = row(0, ex)                       # x~ = -l~
    A[r, 0 * n1 + ex] = 1.0
    A[r, dl] = 1.0
    r = row(1, ex)                       # y~ = 0
    A[r, 1 * n1 + ex] = 1.0
    r = row(2, ex)                       # theta~ = -l~ M/B
    A[r, 2 * n1 + ex] = 1.0
    A[r, dl] = kap * L
    r = row(3, ex)                       # N~_x = -M M~/B + (lambda^2 sin(a) M - k + w^2 m_in) l~
    A[r, 3 * n1 + ex] = 1.0
    A[r, 5 * n1 + ex] = kap * L
    A[r, dl] = -(P * sa * kap - k) * L**3
    B[r, dl] = m_in / L
    r = row(4, tip)                      # N~_y(1) = 0
    A[r, 4 * n1 + tip] = 1.0
    r = row(5, tip)                      # M~(1) = 0
    A[r, 5 * n1 + tip] = 1.0
    A[dl, 3 * n1 + tip] = 1.0            # N~_x(1) = 0
    return A, B


_SPECTRAL_MAX_NODES = 96    # round-off of the collocation grows like N^2: beyond ~100 it spoils
_SPECTRAL_RTOL = 1e-8        # two resolutions N, N + 12 must agree to this (relative)


def _spectral_eigenvalues(par, N, mu_cap):
    """Finite real eigenvalues of the collocation pencil, ascending (``omega^2 T0^2``).

    ``B`` is singular: QZ returns its infinite eigenvalues either as ``inf`` or, after
    round-off, as huge finite values; everything beyond ``|mu| > mu_cap`` is discarded.
    """
    import scipy.linalg as sla

    A, B = _spectral_matrices(par, N)
    with np.errstate(invalid="ignore", divide="ignore"):
        ev = sla.eig(A, B, right=False) / par[7] ** 4
    ev = ev[np.isfinite(ev)]
    ev = ev[np.abs(ev.imag) <= 1e-8 * np.maximum(np.abs(ev.real), 1.0)].real
    return np.sort(ev[np.abs(ev) <= mu_cap])


def vibration_frequencies_spectral(q: float, alpha: float, p: float, l_eq: float,
                                   exit_curvature: float, lhat: float = 0.5, n_roots: int = 3,
                                   *, n_nodes: int | None = None,
                                   check_equilibrium: bool = True) -> VibrationResult:
    """The same eigenproblem by Chebyshev collocation (independent of the shooting method).

    Eqs. (sys:vibrations)-(sys:modes-bcnd) collocated at ``N + 1`` Chebyshev points of
    ``[l_eq, 1]`` with the unknown ``l~`` appended, solved as ``A z = omega^2 B z`` by
    ``scipy.linalg.eig`` (``B`` is singular: its infinite eigenvalues are discarded), with
    ``theta_eq`` from scipy's DOP853 (from the tip). Unless ``n_nodes`` is given, ``N`` starts
    from the size of the ``n_roots``-th clamped-free mode and grows until two resolutions
    ``N`` and ``N + 12`` agree to ``1e-8`` relative on the requested roots (``status = 2`` if
    they do not by ``N = 96``; the collocation's round-off grows like ``N^2``). Arguments as
    :func:`vibration_frequencies`; ``method = "spectral"``.

    The unknowns are scaled with the outside length ``L`` (:func:`_spectral_matrices`), so
    that the method stays accurate as ``L -> 0``, where the bending roots grow like
    ``L^-4`` and the axial one does not (tested down to ``L = 1e-4``).
    """
    par = _parameters(q, alpha, p, l_eq, exit_curvature, lhat)
    n_roots = check_int("n_roots", n_roots, 1, _MAX_ROOTS)
    if par[7] == 0.0:
        return _result(_full_insertion(par, n_roots), 0, 0, "spectral", lhat)
    par = _loop_gap(par, lambda g: _theta_nodes(_with_gap(par, g), np.array([1.0]))[1])
    if check_equilibrium:
        _check_equilibrium(par, *_theta_nodes(par, np.array([1.0]))[1:])
    L = par[7]
    beta = _BETA_CF[n_roots - 1] if n_roots <= _BETA_CF.size else (n_roots - 0.5) * math.pi
    # genuine eigenvalues are far below this: the n-th clamped-free mode, spring-mass, load
    mu_cap = 1e6 * (beta**4 / L**4 + par[3] / max(par[5] + L, 1e-3) + par[0] ** 2 + 1.0)
    if n_nodes is not None:
        N = check_int("n_nodes", n_nodes, 8, _SPECTRAL_MAX_NODES)
        ev = _spectral_eigenvalues(par, N, mu_cap)
        status = 0 if ev.size >= n_roots else 2
        mu = np.full(n_roots, np.nan)
        mu[:min(n_roots, ev.size)] = ev[:n_roots]
        return _result(mu, status, 1, "spectral", lhat, success=status == 0)
    x = max(beta, L * math.sqrt(par[0]), L)
    N = int(max(20, math.ceil(2.0 * x + 12)))
    nfev = 0
    prev = None
    while N <= _SPECTRAL_MAX_NODES:
        ev = _spectral_eigenvalues(par, N, mu_cap)
        nfev += 1
        if ev.size >= n_roots:
            cur = ev[:n_roots]
            if prev is not None:
                scale = np.maximum(np.abs(cur), 1e-3 * np.max(np.abs(cur)))
                if np.all(np.abs(cur - prev) <= _SPECTRAL_RTOL * scale):
                    return _result(cur, 0, nfev, "spectral", lhat)
            prev = cur
        N += 12
    mu = np.full(n_roots, np.nan) if prev is None else prev
    return _result(mu, 2, nfev, "spectral", lhat, success=False)


# =========================================================================== the paper's example states
def paper_example_states():
    """The four first-mode equilibria at ``theta_l = 0.1 pi`` and ``pi/3`` (both roots of the
    cubic) at ``q = 0.7``, ``alpha = 5.49 deg`` (the paper's Fig. on det H), as
    ``(q, alpha, p, l_eq, exit_curvature)``; computed here from the cubic (paper Eq. cubica)."""
    from scipy.special import ellipk, ellipkinc

    q, alpha = 0.7, math.radians(5.49)
    k = 27.0 * math.pi**2 * q / 16.0
    states = []
    for theta_l in (0.1 * math.pi, math.pi / 3.0):
        phi = theta_l + alpha
        eta = math.sin(0.5 * phi)
        c = math.cos(phi)
        m = math.asin(math.sin(0.5 * alpha) / eta)
        D = float(ellipk(eta * eta) - ellipkinc(m, eta * eta))
        for r in np.roots([c * c, -2.0 * c, 1.0, -16.0 * D * D / (27.0 * math.pi**2 * q)]):
            p = float(r.real)
            if abs(r.imag) < 1e-12 and p > 0.0 and 1.0 - p * c > 0.0:
                kap = math.sqrt(2.0 * p * k * (math.cos(alpha) - c))
                states.append((q, alpha, p, p * c, kap))
    return states


def main(argv=None):
    """``python -m dynamics.stability [--lhat L]``: the paper's example states (timings:
    ``python -m benchmarks.oracle``)."""
    ap = argparse.ArgumentParser(prog="python -m dynamics.stability",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--lhat", type=float, default=0.5)
    args = ap.parse_args(argv)
    for s in paper_example_states():
        r = vibration_frequencies(*s, args.lhat)
        print(f"p = {s[2]:.5f}, l_eq = {s[3]:+.5f}: omega^2/Omega^2 = "
              + ", ".join(f"{w:.6g}" for w in r.omega2)
              + ("  stable" if r.stable else "  unstable"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
