r"""Quasi-static fidelity: the rod follows the oracle's stable equilibria (numba kernels).

Infinitely slow loading: at every instant the rod is at a stable first-mode equilibrium of
the closed form (paper Sec. III.A, Eq. cubica), reached from the previous one by continuity
as the controls ``(p, alpha)`` change. Where the equilibrium being followed ceases to exist
(a limit point, i.e. a maximum or minimum of the load along its branch, where the lowest
frequency ``omega_1^2`` crosses zero) the rod *snaps* at the same controls to the stable
equilibrium on the far side; if that one lies outside the sleeve (``l_eq <= -lhat``) the rod
is *ejected*. This is the scene a slow experiment sees, with none of the vibration.

Method
------
The first-mode equilibria at ``(p, alpha)`` are the roots in the tip rotation ``theta_l`` of

.. math::
    f(\theta_l; p, \alpha) = \sqrt{\hat k p}\,\bigl(1 - p\cos(\theta_l + \alpha)\bigr)
                             - [K(\eta) - F(m, \eta)] = 0

(the square root of Eq. cubica with its physical sign, ``1 - p c > 0``;
:func:`dynamics._closed_form.load_residual`). For ``0 < p < 1/cos(alpha)``, ``f(0) > 0`` and
``f -> -inf`` as ``theta_l -> pi - alpha``; the roots alternate between *stable*
(``df/dtheta_l < 0``) and unstable ones: along a branch the sign of ``df/dtheta_l`` changes
exactly at the load extrema, where ``omega_1^2`` changes sign (``PHYSICS.md``; checked against
:func:`dynamics.stability.lowest_omega2` in the tests).

A step from ``(p0, alpha0)`` to ``(p1, alpha1)`` is a continuation along the straight
homotopy ``lambda in [0, 1]``, in the variable ``s = sqrt(theta_l)`` (the residual is
``~ sqrt(theta_l)`` near the straight rod, so it is smooth in ``s``): a tangent predictor
and Newton corrector, accepted when Newton converges, the root stays on the stable side and
moves by at most ``0.15`` in ``s``; otherwise the homotopy step is halved. When it falls
below ``1e-9`` of the step the followed root has met its unstable neighbour (a fold): the
rod snaps, at those controls, to the next stable root in the direction in which ``f`` lost
its root (to larger ``theta_l`` if ``f > 0`` there, else to smaller), found by a scan and
Brent's method. A search to the left that reaches ``theta_l = 0`` with ``f(0) <= 0`` means
``p cos(alpha) >= 1``: full insertion.

Packed layouts (float64)
------------------------
State ``(QS_STATE_SIZE,) = (8,)``: ``[theta_l, p, alpha, l_eq, u1, u2, exit_curvature,
slope]`` (``QS_THETA .. QS_SLOPE``): the tip rotation [rad], the load ``P/(k lbar)``, the tilt
[rad], the exit position ``l_eq`` [lbar], the tip displacement ``u1, u2`` [lbar] (sleeve
frame), ``theta'(l_eq+) = M(l_eq)/B`` [1/lbar], and ``df/ds`` at the root (a cache for the
next step's predictor; ``nan`` = unknown).

A step first tries a secant solve from the previous root with the cached slope (the exact
tangent predictor, as ``f = 0`` at the old controls), accepted when it converges with a slope
of the same sign within a factor 4 of the old one and a move of at most ``0.15`` in ``s``
(and, at a fixed tilt, not a move of more than ``0.02`` against the analytic tangent's
direction: a jump across a fold; on the reference path checked for load steps over 0.06 only,
see ``_FOLD_CHECK_DP``): about four residual evaluations and the tip state, ~1.5 us on a
random load walk. Anything else (large steps, the approach to a fold) goes through the
homotopy above. ``qs_step(..., fast=True)``, the quasi-static fidelity's path
(envs/_kernels.py), computes the same equilibria to round-off in ~0.8 us:
:func:`residual_fast` (four trigonometric calls instead of nine, no ``atan2``, Carlson's R_F
with the fast convergence test of :mod:`dynamics.elliptic`), :func:`_tip_state` likewise (R_F
and R_D from one duplication sequence), at a fixed tilt the analytic tangent in ``p``, taken
in ``theta_l``, as the secant's start (3.6 residuals per step on a random load walk against
3.9 with the tangent in ``s`` and 4.4 with none; 3.4 on the second step from rest), and the
first step from the straight rod by the secant from the small-load estimate (3.2 residuals
instead of Newton's 8 to 14); the default path stays bit-identical to
:func:`dynamics._closed_form.load_residual` (the dynamic envs follow the oracle with it, so
their trajectories do not move).

Parameters ``(QS_N_PARAMS,) = (3,)``: ``[k_hat, lhat, min_outside_length]`` (:func:`make_params`).

Info ``(QS_N_INFO,) = (4,)``, written by every step: ``[theta_before, p_at_snap,
alpha_at_snap, theta_after]`` of the last snap in the step (``nan`` where none).

Status codes share the values of :mod:`dynamics.integrators` where the meaning is the same:
``STATUS_OK = 0``, ``STATUS_FULLY_INSERTED = 1`` (outside length ``1 - l_eq`` at most
``min_outside_length``, or no equilibrium with ``theta_l > 0``), ``STATUS_EJECTED = 2``,
``STATUS_INVALID_INPUT = 5`` (nothing done), and ``STATUS_SNAPPED = 6`` (the rod jumped at a
fold and the step was completed on the new branch).

Python entry points: :func:`make_params`, :func:`initial_state`, :func:`equilibrium_state`,
:func:`follow` (a whole schedule, with argument checks and the events as a result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from . import _closed_form as cf
from .elliptic import carlson_rd, carlson_rf, carlson_rf_fast, carlson_rf_rd_fast
from .params import spring_stiffness_from_q
from .validation import check_real

__all__ = [
    "QS_THETA", "QS_P", "QS_ALPHA", "QS_L", "QS_U1", "QS_U2", "QS_KAPPA", "QS_SLOPE",
    "QS_STATE_SIZE",
    "QS_N_PARAMS", "QS_N_INFO", "STATUS_OK", "STATUS_FULLY_INSERTED", "STATUS_EJECTED",
    "STATUS_INVALID_INPUT", "STATUS_SNAPPED", "STATUS_MESSAGES", "ALPHA_MIN",
    "make_params", "initial_state", "equilibrium_state", "qs_set_state", "qs_step",
    "qs_step_batch", "stable_side", "follow", "QuasistaticTrajectory", "QuasistaticEvent",
]

QS_THETA = 0
QS_P = 1
QS_ALPHA = 2
QS_L = 3
QS_U1 = 4
QS_U2 = 5
QS_KAPPA = 6
QS_SLOPE = 7
QS_STATE_SIZE = 8
QS_N_PARAMS = 3
QS_N_INFO = 4

STATUS_OK = 0
STATUS_FULLY_INSERTED = 1
STATUS_EJECTED = 2
STATUS_INVALID_INPUT = 5
STATUS_SNAPPED = 6

#: Messages of the status codes.
STATUS_MESSAGES = {
    STATUS_OK: "The step was completed on the same equilibrium branch.",
    STATUS_FULLY_INSERTED: "Full insertion: the outside length fell to min_outside_length "
                           "(or p cos(alpha) >= 1); the state was left there.",
    STATUS_EJECTED: "Ejection: the stable equilibrium reached lies outside the sleeve "
                    "(l_eq <= -lhat); the state was left at the last equilibrium in the sleeve.",
    STATUS_INVALID_INPUT: "Invalid input (non-finite or negative load, alpha outside "
                          "[ALPHA_MIN, pi/2), bad parameters or shapes); nothing was done.",
    STATUS_SNAPPED: "Snap: the followed equilibrium reached a fold (a load extremum along its "
                    "branch) and the rod jumped, at the same controls, to the stable "
                    "equilibrium beyond; the step was completed there.",
}

#: Smallest tilt [rad] the kernels accept: at ``alpha = 0`` the straight rod is an
#: equilibrium at every load and the first-mode family starts at a bifurcation instead.
ALPHA_MIN = 1e-4

_S_JUMP = 0.15          # largest accepted change of s = sqrt(theta_l) per homotopy step
#: a secant step moving s by more than this against the tangent predictor's direction is
#: taken for a jump across a fold (a load step of 0.09 at q 0.70, 5.65 deg > alpha_max: the
#: secant from theta_l 0.41 landed on a disconnected pair of roots at 0.34, the homotopy
#: finds the fold at p 0.368 and the snap); the step then goes through the homotopy. On the
#: reference path only for load steps larger than ``_FOLD_CHECK_DP``: 0.06, above the envs'
#: largest at their default load rate (1 per T0 x 0.05 T0), where no single step of 3000
#: random scenes jumped a fold, so that those envs' oracle stays bit for bit (the shipped
#: policies were trained on it)
_S_FOLD_MOVE = 0.02
_FOLD_CHECK_DP = 0.06
_MIN_FRACTION = 1e-9    # a homotopy step this small that still fails is a fold
_NEWTON_TOL = 1e-13     # on s
_SECANT_STEP_TOL = 1e-8  # last secant step [s]: the error after it is ~ its 1.6th power
_SCAN = 0.02            # theta_l step of the snap search [rad]


@numba.njit(cache=True)
def residual(theta_l, alpha, k_hat, p):
    """``f = lambda_hat (1 - p c) - D`` with ``D = K(eta) - F(m, eta)``: the same number as
    :func:`dynamics._closed_form.load_residual`, computed with ``R_F`` only (no ``R_D``)."""
    phi = theta_l + alpha
    eta = math.sin(0.5 * phi)
    lam = math.sqrt(k_hat * p)
    out = lam * cf.outside_length(theta_l, alpha, p)
    if eta == 0.0:
        return out - 0.5 * math.pi
    sin_m = math.sin(0.5 * alpha) / eta
    cos_m = math.sqrt(max(math.sin(0.5 * theta_l) * math.sin(0.5 * theta_l + alpha), 0.0)) / eta
    k_prime = math.cos(0.5 * phi)
    psi = math.atan2(cos_m, k_prime * sin_m)
    s = math.sin(psi)
    cc = math.cos(psi) ** 2
    return out - s * carlson_rf(cc, cc + (k_prime * s) ** 2, 1.0)


@numba.njit(cache=True)
def _half_angle_terms(theta_l, alpha):
    """The trigonometry of the fast path from four calls, the half-angle sines and cosines of
    ``theta_l`` and ``alpha``, by the angle-addition formulas: ``(cos(alpha), sin(alpha),
    sin(alpha/2), eta = sin(phi/2), k' = cos(phi/2), g)``, ``phi = theta_l + alpha``, ``g =
    sin(theta_l/2) sin(theta_l/2 + alpha) = (cos(alpha) - cos(phi)) / 2`` (no cancellation)."""
    st = math.sin(0.5 * theta_l)
    ct = math.cos(0.5 * theta_l)
    sa2 = math.sin(0.5 * alpha)
    ca2 = math.cos(0.5 * alpha)
    ca = 1.0 - 2.0 * sa2 * sa2
    sa = 2.0 * sa2 * ca2
    eta = st * ca2 + ct * sa2
    k_prime = ct * ca2 - st * sa2
    g = max(st * (st * ca + ct * sa), 0.0)
    return ca, sa, sa2, eta, k_prime, g


@numba.njit(cache=True)
def _amplitude_terms(g, k_prime, sa2):
    """The amplitude ``psi = atan2(cos_m, k' sin_m)`` of the incomplete integral, by its sine and
    cosine (``cos_m = sqrt(g) / eta``, ``sin_m = sin(alpha/2) / eta``): ``(ok, sin(psi),
    cos(psi)^2, delta)`` with ``delta = cos^2 psi + k'^2 sin^2 psi`` the Carlson argument;
    ``ok`` False where ``psi`` is undefined (``g = k' sin(alpha/2) = 0``)."""
    x = k_prime * sa2
    r2 = g + x * x
    if r2 == 0.0:
        return False, 0.0, 0.0, 0.0
    sin_psi = math.sqrt(g / r2)
    cc = x * x / r2
    kp_s = k_prime * sin_psi
    return True, sin_psi, cc, cc + kp_s * kp_s


@numba.njit(cache=True)
def residual_fast(theta_l, alpha, k_hat, p):
    """:func:`residual` to round-off (relative 1e-10 at ``pi - theta_l - alpha`` = 2e-7, where
    ``D`` diverges; 1e-16 elsewhere), with four trigonometric calls instead of nine and no
    ``atan2`` (:func:`_half_angle_terms`, :func:`_amplitude_terms`)."""
    ca, sa, sa2, eta, k_prime, g = _half_angle_terms(theta_l, alpha)
    lam = math.sqrt(k_hat * p)
    out = lam * ((1.0 - p * ca) + 2.0 * p * g)   # lambda_hat (1 - p cos(phi))
    if eta == 0.0:
        return out - 0.5 * math.pi
    ok, sin_psi, cc, delta = _amplitude_terms(g, k_prime, sa2)
    if not ok:
        return out
    return out - sin_psi * carlson_rf_fast(cc, delta, 1.0)


@numba.njit(cache=True)
def _f(s, p, alpha, k_hat, fast):
    """The residual ``f`` at ``theta_l = s^2`` (``fast``: :func:`residual_fast`)."""
    if fast:
        return residual_fast(s * s, alpha, k_hat, p)
    return residual(s * s, alpha, k_hat, p)


@numba.njit(cache=True)
def _df(s, p, alpha, k_hat, fast):
    """Central difference of ``f`` in ``s``."""
    h = 1e-7 * max(s, 1e-3)
    lo = max(s - h, 0.0)
    return (_f(s + h, p, alpha, k_hat, fast) - _f(lo, p, alpha, k_hat, fast)) / (s + h - lo)


@numba.njit(cache=True)
def _tip_state(theta_l, alpha, k_hat, p):
    """:func:`dynamics._closed_form.tip_state` (paper Eq. spostamentifinaliangolo) to round-off,
    with the trigonometry of :func:`residual_fast`: ``(l_eq, u1, u2, exit_curvature)``."""
    lam = math.sqrt(k_hat * p)
    ca, sa, sa2, eta, k_prime, g = _half_angle_terms(theta_l, alpha)
    c = 1.0 - 2.0 * eta * eta                    # cos(theta_l + alpha)
    l_eq = p * c
    if lam == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    if eta == 0.0:   # the straight perfect rod: m = 0, K = E = pi/2
        D = 0.5 * math.pi
        dE = 0.5 * math.pi
        cos_m = 1.0
    else:
        cos_m = math.sqrt(g) / eta
        ok, sin_psi, cc, delta = _amplitude_terms(g, k_prime, sa2)
        if not ok:
            D = 0.0
            dE = 0.0
        else:
            rf, rd = carlson_rf_rd_fast(cc, delta, 1.0)
            D = sin_psi * rf
            e2 = eta * eta
            dE = (D - (e2 * sin_psi * sin_psi * sin_psi / 3.0) * rd
                  - eta * sa2 * sin_psi)         # eta^2 sin_m sin(psi), sin_m = sa2 / eta
    x_tip = (ca * (2.0 * dE - D) + 2.0 * eta * sa * cos_m) / lam
    y_tip = (2.0 * eta * ca * cos_m + sa * (D - 2.0 * dE)) / lam
    kappa0 = lam * math.sqrt(4.0 * g)            # lambda sqrt(2 (cos(alpha) - c))
    return l_eq, x_tip - 1.0, y_tip, kappa0


@numba.njit(cache=True)
def qs_set_state(theta_l, p, alpha, k_hat, state, fast=False):
    """Fill ``state`` (8,) with the equilibrium at ``(theta_l, p, alpha)`` and its tip state
    (``fast``: by :func:`_tip_state`, else by :func:`dynamics._closed_form.tip_state`)."""
    state[QS_THETA] = theta_l
    state[QS_P] = p
    state[QS_ALPHA] = alpha
    if theta_l <= 0.0 or p <= 0.0:
        state[QS_THETA] = 0.0
        state[QS_L] = p * math.cos(alpha)
        state[QS_U1] = -state[QS_L]
        state[QS_U2] = 0.0
        state[QS_KAPPA] = 0.0
        state[QS_SLOPE] = np.nan
        return
    state[QS_SLOPE] = np.nan
    if fast:
        l_eq, u1, u2, kappa = _tip_state(theta_l, alpha, k_hat, p)
    else:
        l_eq, u1, u2, kappa = cf.tip_state(theta_l, alpha, k_hat, p)
    state[QS_L] = l_eq
    state[QS_U1] = u1
    state[QS_U2] = u2
    state[QS_KAPPA] = kappa


@numba.njit(cache=True)
def _newton(s0, p, alpha, k_hat, fast):
    """Newton on ``f(s) = 0`` from ``s0``; returns ``(s, ok)``; ok needs ``df/ds < 0``."""
    s = s0
    for it in range(12):
        fv = _f(s, p, alpha, k_hat, fast)
        d = _df(s, p, alpha, k_hat, fast)
        if not (d < 0.0):
            return s, False
        step = fv / d
        s_new = s - step
        if s_new < 0.0:
            s_new = 0.5 * s
        if not math.isfinite(s_new):
            return s, False
        if abs(s_new - s) <= _NEWTON_TOL * max(1.0, s_new):
            s = s_new
            return s, _df(s, p, alpha, k_hat, fast) < 0.0
        s = s_new
    return s, False


@numba.njit(cache=True)
def _snap_search(theta0, p, alpha, k_hat):
    """The stable root beyond a fold at ``theta0``: returns ``(theta, found)``.

    ``f(theta0) > 0`` searches to larger ``theta_l`` (always found: ``f -> -inf`` at
    ``pi - alpha``); ``f(theta0) < 0`` to smaller (not found if ``f(0) <= 0``).
    """
    top = math.pi - alpha
    f0 = residual(theta0, alpha, k_hat, p)
    if f0 > 0.0:
        a = theta0
        fa = f0
        while True:
            b = min(a + _SCAN, top - 1e-12 * top)
            fb = residual(b, alpha, k_hat, p)
            if fb <= 0.0:
                return cf.brent_root(0, a, b, fa, fb, alpha, k_hat, p, 0.0, 1e-300), True
            if b >= top - 1e-12 * top:
                return b, True
            a = b
            fa = fb
    b = theta0
    fb = f0
    while True:
        a = max(b - _SCAN, 0.0)
        fa = residual(a, alpha, k_hat, p)
        if fa >= 0.0:
            if fa == 0.0:
                return a, a > 0.0
            return cf.brent_root(0, a, b, fa, fb, alpha, k_hat, p, 0.0, 1e-300), True
        if a <= 0.0:
            return 0.0, False
        b = a
        fb = fa


@numba.njit(cache=True)
def stable_side(theta_l, p, alpha, k_hat):
    """``df/dtheta_l < 0`` at a root: the equilibrium is stable under load control."""
    return _df(math.sqrt(theta_l), p, alpha, k_hat, False) < 0.0


@numba.njit(cache=True)
def _load_slope(k_hat, p, l_eq):
    """``df/dp`` at a root, at fixed ``theta_l`` and tilt: ``(lambda_hat / p)(1/2 - 3/2 l_eq)``
    (``f = lambda_hat (1 - p c) - D``, ``lambda_hat = sqrt(k_hat p)``, ``l_eq = p c``; ``D``
    does not depend on ``p``)."""
    return math.sqrt(k_hat * p) / p * (0.5 - 1.5 * l_eq)


@numba.njit(cache=True)
def _secant(s0, slope0, p, alpha, k_hat, fast):
    """Secant iteration for ``f(s) = 0`` at ``(p, alpha)`` from ``s0`` with first slope
    ``slope0``. Returns ``(s, slope, converged)``."""
    return _secant_from(s0, _f(s0, p, alpha, k_hat, fast), slope0, p, alpha, k_hat, fast)


@numba.njit(cache=True)
def _secant_from(s0, fa, slope0, p, alpha, k_hat, fast):
    """:func:`_secant` with the residual ``fa = f(s0)`` already known."""
    if fa == 0.0:
        return s0, slope0, True
    sa = s0
    sb = s0 - fa / slope0
    if sb < 0.0:
        sb = 0.5 * s0
    fb = _f(sb, p, alpha, k_hat, fast)
    slope = slope0
    for it in range(12):
        if fb == 0.0:
            return sb, slope, True
        den = fb - fa
        if den == 0.0 or not math.isfinite(den):
            return sb, slope, abs(sb - sa) <= _NEWTON_TOL * max(1.0, sb)
        if abs(sb - sa) > 1e-9 * max(1.0, sb):
            slope = den / (sb - sa)
        sc = sb - fb * (sb - sa) / den
        if sc < 0.0:
            sc = 0.5 * sb
        sa = sb
        fa = fb
        sb = sc
        if abs(sb - sa) <= _SECANT_STEP_TOL * max(1.0, sb):
            return sb, slope, True
        fb = _f(sb, p, alpha, k_hat, fast)
    return sb, slope, False


@numba.njit(cache=True)
def _finish(state, s, p, alpha, params, snapped, slope, fast):
    k_hat = params[0]
    lhat = params[1]
    qs_set_state(s * s, p, alpha, k_hat, state, fast)
    state[QS_SLOPE] = slope
    if state[QS_L] <= -lhat:
        return STATUS_EJECTED
    if 1.0 - state[QS_L] <= params[2]:
        return STATUS_FULLY_INSERTED
    return STATUS_SNAPPED if snapped else STATUS_OK


@numba.njit(cache=True)
def qs_step(state, p1, alpha1, params, info, fast=False):
    """Move the quasi-static rod to the controls ``(p1, alpha1)``, in place. Returns a status.

    Parameters
    ----------
    state : (8,) float64
        Packed quasi-static state (module docstring), updated in place.
    p1 : float
        New load ``P/(k lbar)``, >= 0.
    alpha1 : float
        New tilt [rad], in ``[ALPHA_MIN, pi/2)``.
    params : (3,) float64
        ``[k_hat, lhat, min_outside_length]``.
    info : (4,) float64
        Receives ``[theta_before, p_at_snap, alpha_at_snap, theta_after]`` of the last snap
        (``nan`` if none).
    fast : bool
        The quasi-static fidelity's variant: :func:`residual_fast`, :func:`_tip_state`, the
        analytic tangent predictor at a fixed tilt and the secant first step from rest (0.79
        us against 1.49 us per step on a random load walk, 0.35 against 1.66 us for a first
        step from rest; module docstring); the same equilibria to round-off (1e-12 relative
        in the env's outputs), but not bit for bit. The default
        (False) is the reference path that the dynamic envs follow for their oracle
        observations and rewards: their trajectories, and so the shipped policies' training,
        stay bit-identical (with the fast path the Restabilize config's seed 8 trained to
        different weights; docs/envs.md).
    """
    for i in range(QS_N_INFO):
        info[i] = np.nan
    k_hat = params[0]
    lhat = params[1]
    if not (k_hat > 0.0 and math.isfinite(k_hat) and lhat >= 0.0 and math.isfinite(lhat)
            and params[2] > 0.0):
        return STATUS_INVALID_INPUT
    if not (p1 >= 0.0 and math.isfinite(p1) and alpha1 >= ALPHA_MIN and alpha1 < 0.5 * math.pi):
        return STATUS_INVALID_INPUT
    p0 = state[QS_P]
    a0 = state[QS_ALPHA]
    th0 = state[QS_THETA]
    if not (p0 >= 0.0 and math.isfinite(p0) and a0 >= ALPHA_MIN and a0 < 0.5 * math.pi
            and th0 >= 0.0 and math.isfinite(th0)):
        return STATUS_INVALID_INPUT
    if state[QS_L] <= -lhat:
        return STATUS_EJECTED
    if p1 == 0.0:  # unloaded: the straight rod (the only equilibrium at p = 0)
        qs_set_state(0.0, 0.0, alpha1, k_hat, state, fast)
        return STATUS_OK
    s = math.sqrt(th0)
    if p0 == 0.0 or th0 == 0.0:
        # start from the straight rod at a tiny load, where the small-load cantilever
        # estimate theta_l ~ P_hat sin(alpha) / 2 is accurate, and continue from there
        th_guess = 0.5 * k_hat * p1 * math.sin(alpha1)
        if fast and th_guess < 0.2:
            # the fast path: the secant from the estimate with a one-sided difference slope
            # that reuses the estimate's residual (about 3 residuals, against Newton's 3 per
            # iteration and 2 for the final slope); its last chord is the slope kept for the
            # next step's secant
            s0 = math.sqrt(th_guess)
            f0 = _f(s0, p1, alpha1, k_hat, True)
            h = 1e-7 * max(s0, 1e-3)
            d0 = (_f(s0 + h, p1, alpha1, k_hat, True) - f0) / h
            if d0 < 0.0:
                s, slope, ok = _secant_from(s0, f0, d0, p1, alpha1, k_hat, True)
                if ok and slope < 0.0 and s * s < 2.0 * th_guess + 0.01:
                    return _finish(state, s, p1, alpha1, params, False, slope, True)
        if th_guess < 0.2:  # a small first load: the estimate is within a few per cent
            s, ok = _newton(math.sqrt(th_guess), p1, alpha1, k_hat, fast)
            if ok and s * s < 2.0 * th_guess + 0.01:
                return _finish(state, s, p1, alpha1, params, False, _df(s, p1, alpha1, k_hat, fast),
                               fast)
        p_start = min(p1, 1e-6)
        s, ok = _newton(math.sqrt(0.5 * k_hat * p_start * math.sin(a0)), p_start, a0, k_hat,
                        fast)
        if not ok:
            th, found = _snap_search(1e-12, p_start, a0, k_hat)
            s = math.sqrt(th)
        if p1 == p_start and alpha1 == a0:
            return _finish(state, s, p1, alpha1, params, False, _df(s, p1, alpha1, k_hat, fast),
                               fast)
        p0 = p_start
    else:
        slope0 = state[QS_SLOPE]
        if not slope0 < 0.0:
            slope0 = _df(s, p0, a0, k_hat, fast)
        if slope0 < 0.0:
            s_start = s
            if fast and state[QS_L] > -lhat:
                # the tangent predictor in p from the old root (df/dp analytic,
                # :func:`_load_slope`); it saves the secant's first residual
                f_p = _load_slope(k_hat, p0, state[QS_L])
                # taken in theta_l = s^2 (linear in p near the straight rod, where s ~ sqrt(p)
                # is not): theta_1 = theta_0 + 2 s ds/dp (p1 - p0). Residuals per step,
                # measured (a random load walk at q 0.3, 20 deg / the second step from rest):
                # no predictor 4.4 / 4.5, in s 3.9 / 4.2, in theta_l 3.6 / 3.4
                th_start = s * s - 2.0 * s * f_p * (p1 - p0) / slope0
                if alpha1 != a0:
                    # and in alpha: df/dalpha = df/dtheta_l + 1/(2 sqrt(g)) at a fixed
                    # theta_l (g = sin(theta_l/2) sin(theta_l/2 + alpha) = (eta cos m)^2:
                    # alpha moves eta and m, and dD/dm = -1/cos(alpha/2) at a fixed eta);
                    # residuals per step on a random (p, alpha) walk (q 0.3, 15-30 deg, tilt
                    # steps up to 0.5 deg): 4.0 -> 3.3; 1.48 -> 1.41 us
                    g0 = math.sin(0.5 * th0) * math.sin(0.5 * th0 + a0)
                    if g0 > 0.0:
                        f_th = slope0 / (2.0 * s)
                        th_start -= (f_th + 0.5 / math.sqrt(g0)) * (alpha1 - a0) / f_th
                s_start = math.sqrt(th_start) if th_start > 0.0 else 0.0
            s_new, slope, ok = _secant(s_start, slope0, p1, alpha1, k_hat, fast)
            if (ok and alpha1 == a0 and abs(s_new - s) > _S_FOLD_MOVE
                    and (fast or abs(p1 - p0) > _FOLD_CHECK_DP) and state[QS_L] > -lhat):
                # a large move against the tangent's direction (df/dp: :func:`_load_slope`):
                # the secant may have jumped a fold to another branch; the homotopy decides
                # (the reference path only for load steps over _FOLD_CHECK_DP: below it the
                # check also sends a few correct secant steps to the homotopy, whose root
                # differs at 1e-13, and the envs at the default load rate stay bit for bit)
                f_p = _load_slope(k_hat, p0, state[QS_L])
                if (s_new - s) * (f_p * (p1 - p0) / slope0) > 0.0:   # ds_pred = -f_p dp / f_s
                    ok = False
            if (ok and abs(s_new - s) <= _S_JUMP and slope < 0.0 and slope < 0.25 * slope0
                    and slope > 4.0 * slope0) or (ok and s_new == s):
                return _finish(state, s_new, p1, alpha1, params, False, slope, fast)
    snapped = False
    lam = 0.0
    dlam = 1.0
    dp = p1 - p0
    da = alpha1 - a0
    while lam < 1.0:
        if dlam > 1.0 - lam:
            dlam = 1.0 - lam
        pl = p0 + lam * dp
        al = a0 + lam * da
        # tangent predictor ds/dlam = -f_lam / f_s
        fs = _df(s, pl, al, k_hat, fast)
        eps = 1e-7
        fl = (_f(s, pl + eps * dp, al + eps * da, k_hat, fast) - _f(s, pl, al, k_hat, fast)) / eps
        pred = -fl / fs if fs < 0.0 else 0.0
        lam_new = lam + dlam
        if lam_new >= 1.0 - 1e-15:
            lam_new = 1.0
        pn = p0 + lam_new * dp
        an = a0 + lam_new * da
        s_try = max(s + pred * (lam_new - lam), 0.0)
        s_new, ok = _newton(s_try, pn, an, k_hat, fast)
        if ok and abs(s_new - s) <= _S_JUMP:
            s = s_new
            lam = lam_new
            dlam *= 2.0
            continue
        if dlam > _MIN_FRACTION:
            dlam *= 0.5
            continue
        # a fold at lam: the root has met its unstable neighbour; snap at (pn, an)
        th_before = s * s
        th, found = _snap_search(th_before, pn, an, k_hat)
        info[0] = th_before
        info[1] = pn
        info[2] = an
        info[3] = th
        if not found:  # no equilibrium with theta_l > 0 left: fully inserted
            qs_set_state(0.0, pn, an, k_hat, state, fast)
            return STATUS_FULLY_INSERTED
        s = math.sqrt(th)
        snapped = True
        lam = lam_new
        dlam = 1e-3
        l_now = pn * math.cos(th + an)
        if l_now <= -lhat:
            qs_set_state(th, pn, an, k_hat, state, fast)
            return STATUS_EJECTED
    return _finish(state, s, p1, alpha1, params, snapped, _df(s, p1, alpha1, k_hat, fast),
                   fast)


@numba.njit(cache=True, parallel=True)
def qs_step_batch(states, targets, params, status_out, info):
    """:func:`qs_step` over a batch: ``states`` (B, 8), ``targets`` (B, 2) = ``[p1, alpha1]``,
    ``params`` (B, 3), ``status_out`` (B,) int, ``info`` (B, 4)."""
    for b in numba.prange(states.shape[0]):
        status_out[b] = qs_step(states[b], targets[b, 0], targets[b, 1], params[b], info[b])


# ============================================================================ Python layer
def make_params(q: float, lhat: float = 0.5, min_outside_length: float = 0.01) -> np.ndarray:
    """Packed parameters ``[k_hat, lhat, min_outside_length]`` from ``q > 0``, ``lhat >= 0``
    [lbar] and the full-insertion threshold on ``1 - l_eq`` [lbar] in (0, 0.5]."""
    q = check_real("q", q, 0.0, low_open=True)
    lhat = check_real("lhat", lhat, 0.0, unit="lbar")
    mo = check_real("min_outside_length", min_outside_length, 0.0, 0.5, low_open=True,
                    unit="lbar")
    return np.array([spring_stiffness_from_q(q), lhat, mo])


def initial_state(alpha: float) -> np.ndarray:
    """The unloaded straight rod at tilt ``alpha`` [rad] in ``[ALPHA_MIN, pi/2)``."""
    alpha = check_real("alpha", alpha, ALPHA_MIN, 0.5 * math.pi, high_open=True, unit="rad")
    st = np.zeros(QS_STATE_SIZE)
    st[QS_ALPHA] = alpha
    return st


def equilibrium_state(q: float, theta_l: float, p: float, alpha: float) -> np.ndarray:
    """The packed state of the equilibrium at tip rotation ``theta_l`` (a root of the
    residual at ``(p, alpha)``; not checked)."""
    st = np.zeros(QS_STATE_SIZE)
    qs_set_state(float(theta_l), float(p), float(alpha), spring_stiffness_from_q(q), st)
    return st


@dataclass(frozen=True)
class QuasistaticEvent:
    """A snap, an ejection or a full insertion met by :func:`follow`: ``kind`` in
    ``{"snap", "ejection", "full_insertion"}``, at schedule index ``index`` and controls
    ``(p, alpha)``; for a snap, the tip rotation before and after the jump."""

    kind: str
    index: int
    p: float
    alpha: float
    theta_before: float
    theta_after: float


@dataclass(frozen=True)
class QuasistaticTrajectory:
    """The quasi-static states along a schedule: ``states[i]`` is the packed state (7,)
    after the controls ``(p[i], alpha[i])`` (8,); rows after a terminal event repeat the last
    one."""

    q: float
    lhat: float
    p: np.ndarray
    alpha: np.ndarray
    states: np.ndarray
    status: np.ndarray
    events: tuple
    success: bool
    message: str

    @property
    def theta_l(self):
        return self.states[:, QS_THETA]

    @property
    def u2(self):
        return self.states[:, QS_U2]

    @property
    def l_eq(self):
        return self.states[:, QS_L]


def follow(q: float, p, alpha, lhat: float = 0.5, *, min_outside_length: float = 0.01
           ) -> QuasistaticTrajectory:
    """Follow the stable equilibria from the unloaded rod along a schedule of controls.

    ``p`` (n,) loads >= 0 and ``alpha`` (n,) tilts [rad] in ``[ALPHA_MIN, pi/2)`` (a scalar
    tilt is broadcast). The rod starts straight and unloaded at ``alpha[0]``. Stops at an
    ejection or a full insertion (``success`` is then False and the event says where).
    """
    prm = make_params(q, lhat, min_outside_length)
    p = np.atleast_1d(np.asarray(p, dtype=float))
    alpha = np.broadcast_to(np.asarray(alpha, dtype=float), p.shape).copy()
    if p.ndim != 1 or p.size < 1:
        raise ValueError(f"p has shape {p.shape}; allowed: a 1-D schedule of loads")
    for i in range(p.size):
        check_real(f"p[{i}]", p[i], 0.0)
        check_real(f"alpha[{i}]", alpha[i], ALPHA_MIN, 0.5 * math.pi, high_open=True, unit="rad")
    st = initial_state(alpha[0])
    states = np.empty((p.size, QS_STATE_SIZE))
    status = np.zeros(p.size, dtype=np.int64)
    info = np.empty(QS_N_INFO)
    events = []
    stop = None
    for i in range(p.size):
        if stop is None:
            s = int(qs_step(st, p[i], alpha[i], prm, info))
            status[i] = s
            if math.isfinite(info[0]):
                events.append(QuasistaticEvent("snap", i, float(info[1]), float(info[2]),
                                               float(info[0]), float(info[3])))
            if s == STATUS_EJECTED:
                stop = "ejection"
            elif s == STATUS_FULLY_INSERTED:
                stop = "full_insertion"
            if stop:
                events.append(QuasistaticEvent(stop, i, float(p[i]), float(alpha[i]),
                                               float(st[QS_THETA]), float(st[QS_THETA])))
        else:
            status[i] = status[i - 1]
        states[i] = st
    msg = STATUS_MESSAGES[STATUS_OK] if stop is None else STATUS_MESSAGES[int(status[-1])]
    return QuasistaticTrajectory(float(q), float(lhat), p, alpha, states, status,
                                 tuple(events), stop is None, msg)
