"""Compiled scalar kernels of the closed-form equilibria (paper Sec. III.A).

Internal module: no argument checks here (the public layer in :mod:`dynamics.equilibrium`
does them). Units: lengths in ``lbar``, ``k_hat = k lbar^3 / B``, the load ``p = P/(k lbar)``
and ``lambda_hat = lbar sqrt(P/B) = sqrt(k_hat p)``.

First-mode equilibria are parametrized by the tip rotation ``theta_l`` in ``(0, pi - alpha)``.
With ``phi = theta_l + alpha``, ``eta = sin(phi/2)`` and ``sin m = sin(alpha/2) / eta``
(paper, below Eq. cubica), the outside length satisfies

.. math::  \\lambda (1 - l_{eq}) = K(\\eta) - F(m, \\eta) =: D,\\qquad l_{eq} = p\\,c,\\quad c = \\cos\\phi,

which squared is the paper's cubic Eq. (cubica). ``D`` is evaluated without cancellation as
``F(psi, eta)`` with ``tan psi = cot(m) / sqrt(1 - eta^2)`` (Legendre's addition theorem),
and ``E(eta) - E(m) = E(psi, eta) - eta^2 sin(m) sin(psi)``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._roots import brent_step
from .elliptic import carlson_rd, carlson_rf

FOUR_27 = 4.0 / 27.0
GOLDEN = 0.3819660112501051  # (3 - sqrt 5) / 2


#: pi - float(pi): the low part of pi in double-double.
PI_LO = 1.2246467991473532e-16

#: Below this gap ``pi - theta_l - alpha`` :func:`geometry` works with the gap itself
#: (exact to rounding down to 1e-300); above it the ``phi``/``atan2`` form loses at most
#: ~4e-11 in ``D`` and stays bit for bit what ``dynamics.quasistatic.residual`` computes.
FAR_GAP_EXACT = 1e-5


# --------------------------------------------------------------------------- geometry
@numba.njit(cache=True)
def far_gap(theta_l, alpha):
    """``pi - theta_l - alpha`` to full relative precision where it is small.

    Where the gap is small, ``math.pi - theta_l`` and then ``- alpha`` are exact (Sterbenz's
    lemma: each pair is within a factor 2), and ``PI_LO`` restores the part of pi that
    ``math.pi`` drops: the result is the gap of the two floats ``theta_l``, ``alpha``
    themselves, rounded once.
    """
    return ((math.pi - theta_l) - alpha) + PI_LO


@numba.njit(cache=True)
def far_limit_state(alpha, k_hat, p):
    """Tip state on the lower branch at load ``p`` in the limit ``theta_l + alpha -> pi``.

    There ``eta -> 1``: ``l_eq = p c -> -p``, ``E(eta) - E(m, eta) -> 1 - sin(alpha/2)``
    and ``cos m -> cos(alpha/2)``, while ``D = lambda (1 - l_eq) = lambda (1 + p)`` stays
    finite in this form. The corrections are ``O(delta^2 ln delta)`` in
    ``delta = pi - theta_l - alpha``: below the resolution of ``theta_l`` in double
    precision (``delta < ~4e-16``, i.e. ``D > ~37``) these are the states to rounding.
    Returns ``(l_eq, u1, u2, exit_curvature)`` as :func:`tip_state`.
    """
    lam = math.sqrt(k_hat * p)
    if lam == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    sm = math.sin(0.5 * alpha)
    cm = math.cos(0.5 * alpha)
    D = lam * (1.0 + p)
    dE = 1.0 - sm
    x_tip = (ca * (2.0 * dE - D) + 2.0 * sa * cm) / lam
    y_tip = (2.0 * ca * cm + sa * (D - 2.0 * dE)) / lam
    kappa0 = lam * math.sqrt(2.0 * (ca + 1.0))
    return -p, x_tip - 1.0, y_tip, kappa0


@numba.njit(cache=True)
def geometry(theta_l, alpha):
    """Elliptic quantities of the first-mode elastica with tip rotation ``theta_l``.

    Returns ``(eta, c, sin_m, cos_m, D, dE)`` with ``c = cos(theta_l + alpha)``,
    ``D = K(eta) - F(m, eta)`` and ``dE = E(eta) - E(m, eta)``.
    """
    phi = theta_l + alpha
    gap = far_gap(theta_l, alpha) if phi > 0.5 * math.pi else 1.0
    near_pi = gap < FAR_GAP_EXACT
    if near_pi:
        # near phi = pi everything depends on delta = pi - phi, which ``pi - phi`` itself
        # gives only to ~4e-16 absolute (an O(1e-4) relative error in D at delta = 1e-13,
        # where the far branch of stiff springs ejects): :func:`far_gap` gives it exactly
        d = max(gap, 0.0)
        eta = math.cos(0.5 * d)
        k_prime = math.sin(0.5 * d)
        c = -math.cos(d)
    else:
        eta = math.sin(0.5 * phi)
        k_prime = math.cos(0.5 * phi)
        c = math.cos(phi)
    if eta == 0.0:  # the straight perfect rod: m = 0, K = E = pi/2
        return 0.0, 1.0, 0.0, 1.0, 0.5 * math.pi, 0.5 * math.pi
    sin_m = math.sin(0.5 * alpha) / eta
    # eta^2 - sin^2(alpha/2) = sin(theta_l/2) sin(theta_l/2 + alpha): no cancellation
    cos_m = math.sqrt(max(math.sin(0.5 * theta_l) * math.sin(0.5 * theta_l + alpha), 0.0)) / eta
    # tan psi = cos_m / (k' sin_m). F(psi, eta), E(psi, eta) in Carlson form with
    # 1 - eta^2 sin^2 psi written as cos^2 psi + k'^2 sin^2 psi, which keeps its accuracy
    # as phi -> pi (eta -> 1)
    if near_pi:
        # sin psi and cos psi from the two legs, not through atan2: cos(psi) near pi/2
        # would keep only an absolute accuracy of ~1e-16
        leg = k_prime * sin_m
        hyp = math.hypot(cos_m, leg)
        s = cos_m / hyp
        cc = (leg / hyp) ** 2
    else:
        # (bit for bit the formula that dynamics.quasistatic.residual mirrors)
        psi = math.atan2(cos_m, k_prime * sin_m)
        s = math.sin(psi)
        cc = math.cos(psi) ** 2
    delta = cc + (k_prime * s) ** 2
    rf = carlson_rf(cc, delta, 1.0)
    D = s * rf
    dE = D - (eta * eta * s * s * s / 3.0) * carlson_rd(cc, delta, 1.0) - eta * eta * sin_m * s
    return eta, c, sin_m, cos_m, D, dE


@numba.njit(cache=True)
def fold_function(theta_l, alpha):
    """``c D^2`` (the paper's discriminant Eq. (discriminant) vanishes where ``c D^2 = 4 k_hat/27``)."""
    eta, c, sin_m, cos_m, D, dE = geometry(theta_l, alpha)
    return c * D * D


# --------------------------------------------------------------------------- cubic roots
@numba.njit(cache=True)
def cubic_t_roots(w):
    """Roots ``t in (0, 1)`` of ``t (1 - t)^2 = w`` for ``0 <= w <= 4/27``.

    Returns ``(t_low, t_high)`` with ``t_low <= 1/3 <= t_high`` (Viete's trigonometric form,
    paper Eq. (viete), polished by Newton steps away from the double root at ``t = 1/3``).
    """
    arg = min(max(13.5 * w - 1.0, -1.0), 1.0)
    ang = math.acos(arg) / 3.0
    t_low = 2.0 / 3.0 + (2.0 / 3.0) * math.cos(ang - 4.0 * math.pi / 3.0)
    t_high = 2.0 / 3.0 + (2.0 / 3.0) * math.cos(ang - 2.0 * math.pi / 3.0)
    # Newton polish on t(1-t)^2 - w for the low root (relative accuracy as w -> 0)
    for _ in range(3):
        d = (1.0 - t_low) * (1.0 - 3.0 * t_low)
        if d <= 0.1:
            break
        t_low -= (t_low * (1.0 - t_low) ** 2 - w) / d
    # and on u = 1 - t for the high root: (1 - u) u^2 = w (relative accuracy of 1 - t)
    u = 1.0 - t_high
    for _ in range(3):
        d = u * (2.0 - 3.0 * u)
        if 3.0 * u > 0.9 or d <= 0.0:
            break
        u -= ((1.0 - u) * u * u - w) / d
    t_high = 1.0 - u
    return max(t_low, 0.0), t_high


@numba.njit(cache=True)
def single_root(a, R):
    """The positive root of ``a^2 p^3 + 2 a p^2 + p = R`` for ``a >= 0`` (case ``c = -a <= 0``)."""
    if R <= 0.0:
        return 0.0
    p = R
    if a > 0.0:
        p = min(R, (R / (a * a)) ** (1.0 / 3.0))
    # the cubic is increasing and convex on p > 0: Newton from above converges monotonically
    for _ in range(60):
        f = ((a * a * p + 2.0 * a) * p + 1.0) * p - R
        d = (3.0 * a * a * p + 4.0 * a) * p + 1.0
        step = f / d
        p -= step
        if abs(step) <= 1e-16 * p:
            break
    return p


@numba.njit(cache=True)
def branch_loads(theta_l, alpha, k_hat):
    """Physical loads ``p`` of the first-mode equilibria with tip rotation ``theta_l``.

    Returns ``(p_lower, p_upper)``: the lower root (for ``c <= 0`` the single root, which
    continues the lower branch) and the upper root (``nan`` where it does not exist: ``c <= 0``
    or past the fold, where the discriminant is negative).
    """
    eta, c, sin_m, cos_m, D, dE = geometry(theta_l, alpha)
    R = D * D / k_hat
    if c > 0.0:
        w = c * R
        if w > FOUR_27:
            # past the fold, unless by rounding only (at the fold itself; at alpha = 0,
            # q = 1 the bifurcation is at the fold: w = 4/27 (1 - 3 theta_l^2/8))
            if w > FOUR_27 * (1.0 + 8.0 * 2.2e-16):
                return np.nan, np.nan
            w = FOUR_27
        t_low, t_high = cubic_t_roots(w)
        return t_low / c, t_high / c
    return single_root(-c, R), np.nan


@numba.njit(cache=True)
def outside_length(theta_l, alpha, p):
    """``1 - p cos(theta_l + alpha)`` written as ``(1 - p cos(alpha)) + 2 p sin(theta_l/2)
    sin(theta_l/2 + alpha)``, accurate near full insertion and for small ``theta_l``."""
    return (1.0 - p * math.cos(alpha)) + 2.0 * p * math.sin(0.5 * theta_l) * math.sin(0.5 * theta_l + alpha)


@numba.njit(cache=True)
def load_residual(theta_l, alpha, k_hat, p):
    """``lambda_hat (1 - p c) - D``: zero exactly at the physical first-mode equilibria."""
    eta, c, sin_m, cos_m, D, dE = geometry(theta_l, alpha)
    return math.sqrt(k_hat * p) * outside_length(theta_l, alpha, p) - D


@numba.njit(cache=True)
def tip_state(theta_l, alpha, k_hat, p):
    """Tip displacement and exit quantities at ``(theta_l, p)`` (paper Eq. spostamentifinaliangolo).

    Returns ``(l_eq, u1, u2, exit_curvature)``; ``exit_curvature = theta'(l_eq+)`` [1/lbar]
    satisfies ``theta'^2 / 2 = lambda^2 (cos(alpha) - c)`` (the elastica's first integral).
    """
    eta, c, sin_m, cos_m, D, dE = geometry(theta_l, alpha)
    lam = math.sqrt(k_hat * p)
    l_eq = p * c
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    if lam == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    x_tip = (ca * (2.0 * dE - D) + 2.0 * eta * sa * cos_m) / lam
    y_tip = (2.0 * eta * ca * cos_m + sa * (D - 2.0 * dE)) / lam
    # cos(alpha) - cos(phi) = 2 sin(theta_l/2) sin(theta_l/2 + alpha)
    gap = 2.0 * math.sin(0.5 * theta_l) * math.sin(0.5 * theta_l + alpha)
    kappa0 = lam * math.sqrt(2.0 * max(gap, 0.0))
    return l_eq, x_tip - 1.0, y_tip, kappa0


# --------------------------------------------------------------------------- 1D solvers
@numba.njit(cache=True)
def _eval(kind, x, alpha, k_hat, p, target):
    if kind == 0:
        return load_residual(x, alpha, k_hat, p)
    if kind == 1:
        return fold_function(x, alpha) - target
    if kind == 2:  # l_eq on the lower branch + lhat (ejection where zero)
        pl, pu = branch_loads(x, alpha, k_hat)
        return pl * geometry(x, alpha)[1] + target
    if kind == 3:  # p on the lower branch minus a target load
        pl, pu = branch_loads(x, alpha, k_hat)
        return pl - target
    if kind == 4:  # p on the upper branch minus a target load
        pl, pu = branch_loads(x, alpha, k_hat)
        return pu - target
    return np.nan


@numba.njit(cache=True)
def brent_root(kind, a, b, fa, fb, alpha, k_hat, p, target, xtol):
    """Brent's root finder on ``_eval(kind, .)`` in a bracket ``[a, b]`` with ``fa * fb <= 0``.

    ``kind = 5`` finds the tilt at which ``max_fold_function(alpha) = target``.
    """
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    c = a
    fc = fa
    d = b - a
    e = d
    for _ in range(200):
        a, b, c, fa, fb, fc, d, e, done = brent_step(a, b, c, fa, fb, fc, d, e, 0.0, xtol)
        if done:
            return b
        if kind == 5:  # b is a tilt: G(alpha) - pi^2 q / 4 (restabilization boundary)
            fb = max_fold_function(b)[0] - target
        else:
            fb = _eval(kind, b, alpha, k_hat, p, target)
    return b


@numba.njit(cache=True)
def golden_extremum(kind, a, b, sign, alpha, k_hat, p, target, xtol):
    """Golden-section search for the max (``sign = 1``) or min (``sign = -1``) on ``[a, b]``."""
    x1 = a + GOLDEN * (b - a)
    x2 = b - GOLDEN * (b - a)
    f1 = sign * _eval(kind, x1, alpha, k_hat, p, target)
    f2 = sign * _eval(kind, x2, alpha, k_hat, p, target)
    while b - a > xtol:
        if f1 > f2:
            b = x2
            x2 = x1
            f2 = f1
            x1 = a + GOLDEN * (b - a)
            f1 = sign * _eval(kind, x1, alpha, k_hat, p, target)
        else:
            a = x1
            x1 = x2
            f1 = f2
            x2 = b - GOLDEN * (b - a)
            f2 = sign * _eval(kind, x2, alpha, k_hat, p, target)
    x = 0.5 * (a + b)
    return x, _eval(kind, x, alpha, k_hat, p, target)


@numba.njit(cache=True)
def max_fold_function(alpha):
    """``G(alpha) = max c D^2`` over ``theta_l in (0, pi/2 - alpha)`` and its argmax.

    The loading path restabilizes iff ``G(alpha) >= 4 k_hat / 27 = pi^2 q / 4``.
    The function is unimodal there (zero at both ends), so a coarse scan followed by a
    golden-section refinement finds the maximum to ``~1e-12`` in ``theta_l``.
    """
    hi = 0.5 * math.pi - alpha
    n = 24
    best = 1
    fbest = -1.0
    for i in range(1, n):
        f = fold_function(hi * i / n, alpha)
        if f > fbest:
            fbest = f
            best = i
    a = hi * (best - 1) / n
    b = hi * (best + 1) / n
    if best == 1:
        a = hi * 1e-9
    x, f = golden_extremum(1, a, b, 1.0, alpha, 0.0, 0.0, 0.0, 1e-11 * hi)
    return f, x


# --------------------------------------------------------------------------- equilibria
@numba.njit(cache=True)
def theta_grid(alpha, n_uniform, n_log):
    """Nodes on ``[0, pi - alpha)``: 0, uniform, plus log-spaced clusters at both ends.

    ``theta_l = 0`` is a node because the residual is finite there,
    ``lambda (1 - p cos alpha)``: a root closer to 0 than any other node (near full
    insertion it can be ``1e-17``) is still bracketed.
    """
    top = math.pi - alpha
    h = top / (n_uniform + 1)
    out = np.empty(1 + n_uniform + 2 * n_log)
    out[0] = 0.0
    k = 1
    for i in range(n_log):  # 1e-13 .. h (exclusive)
        out[k] = h * 10.0 ** (-13.0 + 13.0 * i / n_log)
        k += 1
    for i in range(n_uniform):
        out[k] = h * (i + 1)
        k += 1
    for i in range(n_log):  # top - h .. top - 1e-13 h
        out[k] = top - h * 10.0 ** (-13.0 * (i + 1) / n_log)
        k += 1
    return out


@numba.njit(cache=True)
def equilibrium_angles(alpha, k_hat, p, grid, out):
    """All tip rotations of first-mode equilibria at load ``p``; writes into ``out``, returns count.

    Zeros of :func:`load_residual` on the grid nodes are bracketed and refined by Brent's
    method; every interior local extremum of the residual is refined by golden section too,
    so that a pair of close roots between two nodes is not missed.
    """
    n = grid.shape[0]
    vals = np.empty(n)
    for i in range(n):
        vals[i] = load_residual(grid[i], alpha, k_hat, p)
    count = 0
    xtol = 1e-300  # relative precision only: roots near theta_l = 0 are tiny numbers
    for i in range(n - 1):
        if vals[i] == 0.0:
            if grid[i] > 0.0 and count < out.shape[0]:
                out[count] = grid[i]
                count += 1
            continue
        if vals[i] * vals[i + 1] < 0.0:
            if count < out.shape[0]:
                out[count] = brent_root(0, grid[i], grid[i + 1], vals[i], vals[i + 1],
                                        alpha, k_hat, p, 0.0, xtol)
                count += 1
        elif 0 < i and (vals[i] - vals[i - 1]) * (vals[i + 1] - vals[i]) < 0.0:
            # interior extremum at node i, same sign on both sides of [i-1, i+1]
            if vals[i - 1] * vals[i] > 0.0 and vals[i] * vals[i + 1] > 0.0:
                sign = 1.0 if vals[i] < 0.0 else -1.0  # search toward zero
                a = grid[i - 1]
                b = grid[i + 1]
                x, fx = golden_extremum(0, a, b, sign, alpha, k_hat, p, 0.0, 1e-14 * b)
                if fx * vals[i] < 0.0 and count + 1 < out.shape[0]:
                    out[count] = brent_root(0, a, x, vals[i - 1], fx, alpha, k_hat, p, 0.0, xtol)
                    out[count + 1] = brent_root(0, x, b, fx, vals[i + 1], alpha, k_hat, p, 0.0, xtol)
                    count += 2
    # the extremum search of node i can duplicate a root found in [i, i+1]: sort and dedupe
    srt = np.sort(out[:count])
    m = 0
    for i in range(count):
        if m == 0 or srt[i] - out[m - 1] > 1e-12:
            out[m] = srt[i]
            m += 1
    return m


# --------------------------------------------------------------------------- loading paths
@numba.njit(cache=True)
def loop_point(sigma, theta_fold, alpha, k_hat):
    """A point of the restabilizing loop, parametrized by ``sigma in [-1, 1]``.

    ``theta_l = theta_fold (1 - sigma^2)``: the lower root for ``sigma < 0`` and the upper root
    for ``sigma > 0``. The map is smooth through the fold in ``theta_l`` (``sigma = 0``), where
    ``p(theta_l)`` has a square-root branch point. Returns ``(theta_l, p)``.
    """
    theta = theta_fold * (1.0 - sigma * sigma)
    if theta <= 0.0:
        if sigma < 0.0:
            return 0.0, 0.0
        return 0.0, 1.0 / math.cos(alpha)
    eta, c, sin_m, cos_m, D, dE = geometry(theta, alpha)
    w = min(c * D * D / k_hat, FOUR_27)  # rounding at the fold itself
    t_low, t_high = cubic_t_roots(w)
    if sigma < 0.0:
        return theta, t_low / c
    return theta, t_high / c


@numba.njit(cache=True)
def loop_samples(sigmas, theta_fold, alpha, k_hat, theta_out, p_out, u1_out, u2_out, l_out, kappa_out):
    """Evaluate :func:`loop_point` and the tip state at every ``sigma``."""
    for i in range(sigmas.shape[0]):
        th, p = loop_point(sigmas[i], theta_fold, alpha, k_hat)
        theta_out[i] = th
        p_out[i] = p
        if th == 0.0:
            l_out[i] = p * math.cos(alpha)
            u1_out[i] = -l_out[i]
            u2_out[i] = 0.0
            kappa_out[i] = 0.0
        else:
            l_out[i], u1_out[i], u2_out[i], kappa_out[i] = tip_state(th, alpha, k_hat, p)


@numba.njit(cache=True)
def lower_samples(thetas, alpha, k_hat, p_out, u1_out, u2_out, l_out, kappa_out):
    """Lower-branch load and tip state at every ``theta_l`` (``nan`` past a fold)."""
    for i in range(thetas.shape[0]):
        th = thetas[i]
        if th <= 0.0:  # the unloaded state
            p_out[i] = 0.0
            l_out[i] = 0.0
            u1_out[i] = 0.0
            u2_out[i] = 0.0
            kappa_out[i] = 0.0
            continue
        pl, pu = branch_loads(th, alpha, k_hat)
        p_out[i] = pl
        if pl != pl:
            l_out[i] = np.nan
            u1_out[i] = np.nan
            u2_out[i] = np.nan
            kappa_out[i] = np.nan
        else:
            l_out[i], u1_out[i], u2_out[i], kappa_out[i] = tip_state(th, alpha, k_hat, pl)


@numba.njit(cache=True)
def loop_max_deflection(theta_fold, alpha, k_hat, n_scan):
    """Largest tip deflection ``u2`` along the restabilizing loop: scan, then golden section.

    Returns ``(u2_max, sigma_at_max)``.
    """
    best = -1.0
    ibest = 0
    for i in range(n_scan + 1):
        s = -1.0 + 2.0 * i / n_scan
        th, p = loop_point(s, theta_fold, alpha, k_hat)
        u2 = 0.0 if th == 0.0 else tip_state(th, alpha, k_hat, p)[2]
        if u2 > best:
            best = u2
            ibest = i
    a = -1.0 + 2.0 * max(ibest - 1, 0) / n_scan
    b = -1.0 + 2.0 * min(ibest + 1, n_scan) / n_scan
    x1 = a + GOLDEN * (b - a)
    x2 = b - GOLDEN * (b - a)
    th, p = loop_point(x1, theta_fold, alpha, k_hat)
    f1 = 0.0 if th == 0.0 else tip_state(th, alpha, k_hat, p)[2]
    th, p = loop_point(x2, theta_fold, alpha, k_hat)
    f2 = 0.0 if th == 0.0 else tip_state(th, alpha, k_hat, p)[2]
    while b - a > 1e-10:
        if f1 > f2:
            b = x2
            x2 = x1
            f2 = f1
            x1 = a + GOLDEN * (b - a)
            th, p = loop_point(x1, theta_fold, alpha, k_hat)
            f1 = 0.0 if th == 0.0 else tip_state(th, alpha, k_hat, p)[2]
        else:
            a = x1
            x1 = x2
            f1 = f2
            x2 = b - GOLDEN * (b - a)
            th, p = loop_point(x2, theta_fold, alpha, k_hat)
            f2 = 0.0 if th == 0.0 else tip_state(th, alpha, k_hat, p)[2]
    return max(f1, f2, best), 0.5 * (a + b)


@numba.njit(cache=True)
def alpha_max_kernel(q, xtol):
    """Largest tilt ``alpha_max(q)`` [rad] with restabilization: root of ``G(alpha) = pi^2 q / 4``.

    ``G(alpha) = max_theta c D^2`` decreases from ``pi^2/4`` at ``alpha = 0`` to 0 at
    ``alpha = pi/2``, so the root exists and is unique for ``0 < q < 1``. Returns 0 for
    ``q >= 1`` (no restabilization, paper Sec. III.A).
    """
    target = 0.25 * math.pi * math.pi * q
    if q >= 1.0:
        return 0.0
    a = 0.0
    b = 0.5 * math.pi * (1.0 - 1e-12)
    fa = math.pi * math.pi / 4.0 - target
    fb = max_fold_function(b)[0] - target
    if fb >= 0.0:
        return b
    return brent_root(5, a, b, fa, fb, 0.0, 0.0, 0.0, target, xtol)


@numba.njit(cache=True)
def alpha_max_many(qs, out):
    """:func:`alpha_max_kernel` for every entry of ``qs`` (to 1e-12 rad)."""
    for i in range(qs.shape[0]):
        out[i] = alpha_max_kernel(qs[i], 1e-12)
