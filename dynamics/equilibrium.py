"""Closed-form equilibria, loading paths and the restabilization region (paper Sec. III.A).

This is the project's *oracle*: exact first-mode equilibria of the elastica with a moving
boundary, from Jacobi elliptic functions, with the stability of each one from the
vibration method of Sec. III.B (:mod:`dynamics.stability`).

Conventions (see ``PHYSICS.md``): lengths in units of ``lbar``; the load ``p = P / (k lbar)``;
``q = 16 k lbar^3 / (27 pi^2 B)``; tilt ``alpha`` in radians in ``[0, pi/2)``; sleeve frame with
the exit at the origin, so the tip displacements are ``u1 = x(lbar) - lbar`` and
``u2 = y(lbar)``. Forces reported next to ``p`` (the configurational force ``F_c``) are in the
same units, ``k lbar``, so that the axial balance at the exit (paper Eq. sys:equilibrium-bcnd)
reads ``l_eq + F_c = p cos(alpha)``. The exit moment is in units of ``B / lbar``.

"First-mode" equilibria are the elastica arcs of one lobe bent toward the transverse
component of the load, ``theta_l`` in ``(0, pi - alpha)``, i.e. the paper's Eq. (cubica) with
``K(eta) - F(m, eta)``. At ``alpha = 0`` the mirror images ``-theta_l`` are equilibria too and
are not listed separately; the straight rod is listed with ``branch = "straight"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.special as sps

from . import _closed_form as cf
from .elliptic import ellip_e, ellip_e_array, ellip_f
from .params import spring_stiffness_from_q
from .validation import check_int, check_number

__all__ = [
    "Equilibrium",
    "EquilibriaResult",
    "PathEvent",
    "LoadingPath",
    "AlphaMaxResult",
    "RestabilizationMap",
    "BranchCurves",
    "equilibria",
    "equilibrium_at_rotation",
    "shape",
    "loading_path",
    "alpha_max",
    "restabilization_map",
    "restabilizes",
    "branch_curves",
    "alpha_max_fit",
]

HALF_PI = 0.5 * math.pi

#: Status codes shared by the results of this module (as scipy's ``OptimizeResult``).
STATUS_MESSAGES = {
    0: "Success.",
    1: "The load is at or beyond full insertion (p >= 1/cos(alpha)): only far-branch "
    "equilibria exist, if any.",
    2: "No restabilization for q >= 1 (the perfect system buckles): alpha_max = 0.",
    3: "Stability not computed near ejection: the far branch is a hairpin at the exit "
    "(K - F = lambda (1 + p) too large) that the vibration method cannot integrate.",
}

#: Smallest number of points of a loading path: two on each side of a snap (the last load
#: before the jump and the first after it), or the start, the fold and the end of a loop.
MIN_PATH_POINTS = 4


# --------------------------------------------------------------------------- validation
#: The oracle's q range: below 1e-12 the largest deflection at alpha_max loses its
#: sqrt(q) scaling to rounding (5.06e-11 for 4.94e-11 at 1e-20, 2.48 lbar at 1e-50); the
#: top is the cantilever limit the peers' benchmark uses (q = 1e8, a locked exit) and more.
Q_RANGE = (1e-12, 1e12)
#: The largest load: at p = 1e6 (q 30, 0.3 rad) the root of the far branch fails its own
#: equilibrium check by rounding; 1e5 holds on a grid of q in [1e-3, 100] and six tilts.
P_MAX = 1e5


def _check_q(q):
    return check_number("q", q, *Q_RANGE)


def _check_alpha(alpha):
    return check_number("alpha", alpha, 0.0, HALF_PI, high_open=True, unit="rad")


def _check_p(p):
    return check_number("p", p, 0.0, P_MAX)


def _check_lhat(lhat):
    return check_number("lhat", lhat, 0.0)


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Equilibrium:
    """One first-mode equilibrium of the rod (paper Eqs. sys:equilibrium, elasticablade).

    Attributes
    ----------
    q, alpha, p, lhat : float
        Stiffness ratio, tilt [rad], load ``P/(k lbar)`` and inside length ``lhat/lbar``.
    theta_l : float
        Rotation of the tip [rad] (0 for the straight rod).
    l_eq : float
        Exit position ``l_eq / lbar`` (> 0 inserted, < 0 pulled out).
    u1, u2 : float
        Tip displacement along and across the sleeve axis [lbar] (paper Eq.
        spostamentifinaliangolo).
    exit_curvature : float
        ``theta'(l_eq+)`` [1/lbar], i.e. the exit moment ``M(l_eq) / B``.
    F_c : float
        Configurational force ``M^2 / (2B)`` at the exit (paper Eq. config), in units of
        ``k lbar``: the axial balance is ``l_eq + F_c = p cos(alpha)``.
    branch : str
        ``"straight"``, or the root of the cubic it lies on: ``"low"`` (``p c <= 1/3``, the
        branch leaving the unloaded state; for ``c <= 0`` the only root) or ``"high"``
        (``p c >= 1/3``, the branch arriving at full insertion).
    omega2 : tuple of float or None
        The three lowest ``omega^2 / Omega^2`` of the vibration problem (Sec. III.B) at
        inside length ``lhat``; ``None`` if stability was not asked for.
    stable : bool or None
        ``omega2[0] > 0``.
    """

    q: float
    alpha: float
    p: float
    lhat: float
    theta_l: float
    l_eq: float
    u1: float
    u2: float
    exit_curvature: float
    F_c: float
    branch: str
    omega2: tuple | None = None
    stable: bool | None = None

    @property
    def exit_moment(self) -> float:
        """``M(l_eq)`` in units of ``B / lbar`` (equal to :attr:`exit_curvature`)."""
        return self.exit_curvature

    @property
    def outside_length(self) -> float:
        """``(lbar - l_eq) / lbar``."""
        return 1.0 - self.l_eq

    @property
    def x_tip(self) -> float:
        return 1.0 + self.u1

    @property
    def y_tip(self) -> float:
        return self.u2

    @property
    def eta(self) -> float:
        """Modulus ``sin((theta_l + alpha)/2)`` of the elliptic functions."""
        return math.sin(0.5 * (self.theta_l + self.alpha))

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in (
            "theta_l", "u1", "u2", "l_eq", "F_c", "exit_moment", "branch")}
        d["omega2"] = None if self.omega2 is None else list(self.omega2)
        d["stable"] = self.stable
        return d


@dataclass(frozen=True)
class EquilibriaResult:
    """Every first-mode equilibrium at one ``(q, alpha, p)``, sorted by ``theta_l``."""

    q: float
    alpha: float
    p: float
    lhat: float
    equilibria: tuple
    success: bool
    status: int
    message: str

    def __len__(self):
        return len(self.equilibria)

    def __iter__(self):
        return iter(self.equilibria)


@dataclass(frozen=True)
class PathEvent:
    """A named event on a loading path.

    ``kind`` is one of ``"bifurcation"`` (the straight perfect rod meets a bent branch),
    ``"fold"`` (the fold in ``theta_l`` where the low and high roots join and the path turns
    back toward the straight state: restabilization), ``"snap"`` (a maximum of the load along
    the branch: under increasing load the rod jumps, at the same load, to the equilibrium
    ``theta_l_after``), ``"full_insertion"`` (``p -> 1/cos(alpha)``, ``l_eq -> lbar``) and
    ``"ejection"`` (``l_eq = -lhat``: the rod leaves the sleeve).
    """

    kind: str
    p: float
    theta_l: float
    index: int
    theta_l_after: float | None = None


@dataclass(frozen=True)
class LoadingPath:
    """The equilibrium path followed under a monotonically increasing load from ``p = 0``.

    Arrays are aligned, ``p`` is nondecreasing. ``stable`` and ``omega2_1`` are ``None``
    unless stability was asked for.
    """

    q: float
    alpha: float
    lhat: float
    restabilizes: bool
    p: np.ndarray
    theta_l: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    l_eq: np.ndarray
    exit_curvature: np.ndarray
    events: tuple
    success: bool
    status: int
    message: str
    omega2_1: np.ndarray | None = None
    stable: np.ndarray | None = None

    @property
    def F_c(self) -> np.ndarray:
        """Configurational force along the path [k lbar]."""
        return self.p * math.cos(self.alpha) - self.l_eq

    def point(self, i: int) -> Equilibrium:
        """The equilibrium at path index ``i`` (without its frequencies)."""
        th = float(self.theta_l[i])
        eq = _make_equilibrium(self.q, self.alpha, float(self.p[i]), self.lhat, th,
                               spring_stiffness_from_q(self.q))
        if self.stable is None:
            return eq
        return Equilibrium(**{**eq.__dict__, "stable": bool(self.stable[i])})

    def event(self, kind: str):
        """The first event of that kind, or ``None``."""
        for e in self.events:
            if e.kind == kind:
                return e
        return None


@dataclass(frozen=True)
class AlphaMaxResult:
    """``alpha_max(q)`` and the largest deflection along the loading path there."""

    q: float
    alpha_max: float
    max_deflection: float
    p_at_max_deflection: float
    theta_l_at_max_deflection: float
    theta_l_fold: float
    success: bool
    status: int
    message: str

    @property
    def alpha_max_deg(self) -> float:
        return math.degrees(self.alpha_max)


@dataclass(frozen=True)
class RestabilizationMap:
    """The ``(q, alpha)`` restabilization region (paper Fig. 5).

    ``restabilizes[i, j]`` is for ``q[i]`` and ``alpha[j]``. ``alpha_max`` holds
    ``alpha_max(q[i])``; ``max_deflection`` the largest deflection at ``alpha_max`` (the
    inset), ``nan`` where ``q >= 1``.
    """

    q: np.ndarray
    alpha: np.ndarray
    restabilizes: np.ndarray
    alpha_max: np.ndarray
    max_deflection: np.ndarray
    success: bool = True
    status: int = 0
    message: str = STATUS_MESSAGES[0]


@dataclass(frozen=True)
class BranchCurves:
    """The roots of the cubic as functions of ``theta_l`` (paper Fig. 4, left)."""

    q: float
    alpha: float
    theta_l: np.ndarray
    p_low: np.ndarray
    p_high: np.ndarray
    omega2_low: np.ndarray | None = None
    omega2_high: np.ndarray | None = None


# --------------------------------------------------------------------------- equilibria
_GRID_CACHE: dict = {}


def _far_top(alpha: float) -> float:
    """The largest float ``theta_l < pi - alpha`` whose gap ``pi - theta_l - alpha`` is
    positive: the last tip rotation that double precision resolves (gap about 1e-16)."""
    th = math.nextafter(math.pi - alpha, 0.0)
    while cf.far_gap(th, alpha) <= 0.0:
        th = math.nextafter(th, 0.0)
    return th


def _theta_grid(alpha: float) -> np.ndarray:
    """The scan grid of :func:`equilibria`, ending at :func:`_far_top` (no node past it)."""
    g = _GRID_CACHE.get(alpha)
    if g is None:
        if len(_GRID_CACHE) > 256:
            _GRID_CACHE.clear()
        top = _far_top(alpha)
        g = cf.theta_grid(alpha, 400, 40)
        g = np.unique(np.append(g[g < top], top))
        _GRID_CACHE[alpha] = g
    return g


#: Far-branch states with ``pi - theta_l - alpha`` below this are computed in the limit
#: ``eta -> 1`` (:func:`dynamics._closed_form.far_limit_state`, whose error is
#: ``O(delta^2 ln delta)``, below 1e-16 here): there the tip rotation, a float near
#: ``pi - alpha``, is quantized (one ulp is a relative step of ~1e-4 in the load at
#: ``delta = 1e-13``) and stops existing as a separate float below ``delta ~ 4e-16``.
FAR_LIMIT_GAP = 1e-9


def _is_far_limit(theta_l: float, alpha: float) -> bool:
    """Whether ``theta_l`` is a far-branch state computed in the limit ``eta -> 1``."""
    return theta_l > HALF_PI and float(cf.far_gap(theta_l, alpha)) < FAR_LIMIT_GAP


def _limit_theta(alpha: float, k_hat: float, p: float) -> float:
    """The tip rotation of the far-limit state at load ``p``: ``pi - alpha - delta`` with
    ``K - F(m) = ln(4/k') - atanh(sin(alpha/2)) = lambda (1 + p)`` and ``k' = sin(delta/2)``
    (rounds to ``pi - alpha`` below ``delta ~ 4e-16``)."""
    D = math.sqrt(k_hat * p) * (1.0 + p)
    kp = 4.0 * math.exp(-(D + math.atanh(math.sin(0.5 * alpha))))
    return (math.pi - alpha) - 2.0 * math.asin(min(kp, 1.0))


def _make_equilibrium(q, alpha, p, lhat, theta_l, k_hat, branch=None) -> Equilibrium:
    if theta_l == 0.0:
        l_eq = p * math.cos(alpha)
        return Equilibrium(q, alpha, p, lhat, 0.0, l_eq, -l_eq, 0.0, 0.0, 0.0, "straight")
    if _is_far_limit(theta_l, alpha):
        l_eq, u1, u2, kappa0 = cf.far_limit_state(alpha, k_hat, p)
        F_c = 0.5 * kappa0 * kappa0 / k_hat
        return Equilibrium(q, alpha, p, lhat, _limit_theta(alpha, k_hat, p), l_eq, u1, u2,
                           kappa0, F_c, "low")
    l_eq, u1, u2, kappa0 = cf.tip_state(theta_l, alpha, k_hat, p)
    if branch is None:
        branch = "low" if p * math.cos(theta_l + alpha) <= 1.0 / 3.0 else "high"
    F_c = 0.5 * kappa0 * kappa0 / k_hat
    return Equilibrium(q, alpha, p, lhat, theta_l, l_eq, u1, u2, kappa0, F_c, branch)


def _with_stability(eq: Equilibrium) -> Equilibrium:
    from .stability import vibration_frequencies

    res = vibration_frequencies(eq.q, eq.alpha, eq.p, eq.l_eq, eq.exit_curvature, eq.lhat, n_roots=3)
    omega2 = tuple(float(w) for w in res.omega2)
    return Equilibrium(**{**eq.__dict__, "omega2": omega2, "stable": bool(omega2[0] > 0.0)})


def equilibria(q: float, alpha: float, p: float, lhat: float = 0.5, *,
               stability: bool = True) -> EquilibriaResult:
    """Every first-mode equilibrium at the load ``p``.

    Solves ``lambda (1 - p cos(theta_l + alpha)) = K(eta) - F(m, eta)`` (the physical roots of
    paper Eq. cubica, ``1 - p c > 0``) for ``theta_l`` in ``(0, pi - alpha)``: a scan on a
    grid clustered at both ends, Brent's method in each bracket, and a golden-section
    refinement of every local extremum of the residual so that two close roots are not
    missed. The straight rod is added at ``p = 0`` and, for ``alpha = 0``, for ``p < 1``.
    Roots with ``l_eq <= -lhat`` are not equilibria of this rod (it would have left the
    sleeve) and are not listed.

    A root with ``pi - theta_l - alpha < 1e-9`` (:data:`FAR_LIMIT_GAP`; the far branch at
    large loads, up to ``p = lhat``, or with stiff springs), including one past the last
    float below ``pi - alpha`` (the residual still positive there), is listed as the limit
    state ``eta -> 1`` (:func:`dynamics._closed_form.far_limit_state`, exact to rounding
    there), not at its quantized float ``theta_l``.

    Parameters
    ----------
    q : float
        Stiffness ratio, > 0.
    alpha : float
        Tilt [rad], in [0, pi/2).
    p : float
        Load ``P / (k lbar)``, >= 0.
    lhat : float
        Inside length ``lhat / lbar`` >= 0: roots with ``l_eq <= -lhat`` (ejected) are not
        listed; it also sets the frequencies.
    stability : bool
        Compute the three lowest ``omega^2 / Omega^2`` and the stability of each equilibrium.
    """
    q, alpha, p, lhat = _check_q(q), _check_alpha(alpha), _check_p(p), _check_lhat(lhat)
    k_hat = spring_stiffness_from_q(q)
    found = []
    if p == 0.0 or (alpha == 0.0 and p < 1.0):
        found.append(_make_equilibrium(q, alpha, p, lhat, 0.0, k_hat))
    if p > 0.0:
        out = np.empty(64)
        grid = _theta_grid(alpha)
        n = cf.equilibrium_angles(alpha, k_hat, p, grid, out)
        thetas = [float(th) for th in out[:n]]
        if cf.load_residual(grid[-1], alpha, k_hat, p) > 0.0:
            # the residual -> -inf as theta_l + alpha -> pi: a root past the last float
            thetas.append(_limit_theta(alpha, k_hat, p))
        for th in thetas:
            eq = _make_equilibrium(q, alpha, p, lhat, th, k_hat)
            if eq.l_eq > -lhat:  # otherwise the rod would have left the sleeve
                found.append(eq)
    if stability:
        found = [_with_stability(e) for e in found]
    status = 1 if p * math.cos(alpha) >= 1.0 else 0
    return EquilibriaResult(q, alpha, p, lhat, tuple(found), True, status, STATUS_MESSAGES[status])


def equilibrium_at_rotation(q: float, alpha: float, theta_l: float, branch: str = "low",
                            lhat: float = 0.5, *, stability: bool = True) -> Equilibrium:
    """The equilibrium with tip rotation ``theta_l`` on the ``"low"`` or ``"high"`` root.

    Raises ``ValueError`` if that root does not exist at ``theta_l`` (past the fold, or
    ``"high"`` with ``cos(theta_l + alpha) <= 0``).
    """
    q, alpha, lhat = _check_q(q), _check_alpha(alpha), _check_lhat(lhat)
    theta_l = check_number("theta_l", theta_l, 0.0, math.pi - alpha, low_open=True, high_open=True,
                         unit="rad")
    if branch not in ("low", "high"):
        raise ValueError(f"branch = {branch!r} is not allowed; allowed: 'low' or 'high'")
    k_hat = spring_stiffness_from_q(q)
    p_low, p_high = cf.branch_loads(theta_l, alpha, k_hat)
    p = p_low if branch == "low" else p_high
    if not math.isfinite(p):
        raise ValueError(
            f"theta_l = {theta_l:g} rad has no {branch!r} root at q = {q:g}, alpha = {alpha:g} rad "
            "(the discriminant of the cubic is negative there, or cos(theta_l + alpha) <= 0)")
    eq = _make_equilibrium(q, alpha, float(p), lhat, theta_l, k_hat, branch)
    return _with_stability(eq) if stability else eq


def shape(eq: Equilibrium, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation and position ``theta(s), x(s), y(s)`` at material points ``s`` [lbar].

    Paper Eq. (elasticablade) for ``theta``; the positions are derived here in the frame of
    the load (``e_P = (cos alpha, -sin alpha)``): with ``u = lambda (s - l_eq) + F(m, eta)``,

    .. math::
        \\sin\\tfrac{\\theta+\\alpha}{2} = \\eta\\,\\mathrm{sn}(u),\\quad
        \\xi = \\tfrac{1}{\\lambda}[2E(\\mathrm{am}\\,u) - 2E(m) - (u - u_0)],\\quad
        \\zeta = -\\tfrac{2\\eta}{\\lambda}[\\mathrm{cn}\\,u - \\cos m],

    and ``x = xi cos(alpha) + zeta sin(alpha)``, ``y = -xi sin(alpha) + zeta cos(alpha)``. For
    ``s < l_eq`` (inside the sleeve) the rod is straight: ``theta = y = 0``, ``x = s - l_eq``.
    ``s`` must lie in ``[-lhat, 1]``.
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    if not np.all(np.isfinite(s)) or s.min() < -eq.lhat - 1e-15 or s.max() > 1.0 + 1e-15:
        bad = s[~np.isfinite(s) | (s < -eq.lhat - 1e-15) | (s > 1 + 1e-15)][0]
        raise ValueError(f"s = {bad:g} is out of range; allowed: in [-lhat, 1] = [{-eq.lhat:g}, 1]")
    theta = np.zeros_like(s)
    x = s - eq.l_eq
    y = np.zeros_like(s)
    if eq.theta_l == 0.0:
        return theta, x, y
    alpha = eq.alpha
    k_hat = spring_stiffness_from_q(eq.q)
    lam = math.sqrt(k_hat * eq.p)
    eta = eq.eta
    m2 = eta * eta
    sin_m = math.sin(0.5 * alpha) / eta
    m = math.asin(min(sin_m, 1.0))
    cos_m = math.sqrt(max(math.sin(0.5 * eq.theta_l) * math.sin(0.5 * eq.theta_l + alpha), 0.0)) / eta
    u0 = ellip_f(m, eta)
    e0 = ellip_e(m, eta)
    out = s > eq.l_eq
    u = lam * (s[out] - eq.l_eq) + u0
    sn, cn, dn, ph = sps.ellipj(u, m2)
    theta[out] = 2.0 * np.arcsin(np.clip(eta * sn, -1.0, 1.0)) - alpha
    # E(am u, eta): the amplitude stays in [0, pi/2] on a first-mode arc (u <= K)
    xi = (2.0 * (ellip_e_array(np.clip(ph, 0.0, HALF_PI), eta) - e0) - (u - u0)) / lam
    zeta = -2.0 * eta * (cn - cos_m) / lam
    ca, sa = math.cos(alpha), math.sin(alpha)
    x[out] = xi * ca + zeta * sa
    y[out] = -xi * sa + zeta * ca
    return theta, x, y


# --------------------------------------------------------------------------- loading paths
def _fold_theta(alpha: float, k_hat: float, theta_argmax: float) -> float:
    """First ``theta_l`` at which ``c D^2 = 4 k_hat / 27`` (the low and high roots join)."""
    target = 4.0 * k_hat / 27.0
    f_top = cf.fold_function(theta_argmax, alpha) - target
    if f_top <= 0.0:  # touching (alpha = alpha_max to rounding)
        return theta_argmax
    # the fold function is unimodal on (0, pi/2 - alpha): a single crossing below the argmax
    a = 1e-300
    # xtol = 0: Brent's own 2 eps |theta| (relative); an absolute 1e-15 left the fold of
    # tiny tilts (theta_fold ~ alpha) 10 % off, and its state off the equilibrium
    return cf.brent_root(1, a, theta_argmax, cf.fold_function(a, alpha) - target, f_top,
                         alpha, k_hat, 0.0, target, 0.0)


def _arclength_resample(t: np.ndarray, *curves: np.ndarray, n: int) -> np.ndarray:
    """Parameter values spreading ``n`` points evenly in arc length of the given curves."""
    ds = np.zeros(t.shape[0] - 1)
    for c in curves:
        span = np.ptp(c) or 1.0
        ds += (np.diff(c) / span) ** 2
    arc = np.concatenate(([0.0], np.cumsum(np.sqrt(ds))))
    if not arc[-1] > 0.0:
        return np.linspace(t[0], t[-1], n)
    arc /= arc[-1]
    return np.interp(np.linspace(0.0, 1.0, n), arc, t)


def _empty_like_path(n):
    return [np.empty(n) for _ in range(5)]


def _loop_path(alpha, k_hat, n, theta_fold):
    """The restabilizing loop: low root up to the fold, high root back to full insertion.

    A dense pass (clustered at the fold, where the path has a fine structure as ``alpha``
    approaches ``alpha_max``) fixes the arc length; the ``n`` points are then spread evenly
    along it, and the fold itself is one of them.
    """
    tau = np.linspace(-1.0, 1.0, 513)
    dense = tau * np.abs(tau)
    th, p, u1, u2, l, kap = (np.empty_like(dense) for _ in range(6))
    cf.loop_samples(dense, theta_fold, alpha, k_hat, th, p, u1, u2, l, kap)
    sig = _arclength_resample(dense, p, u2, th, n=n)
    sig[0], sig[-1] = -1.0, 1.0
    fold_index = int(np.argmin(np.abs(sig)))
    sig[fold_index] = 0.0
    th, p, u1, u2, l, kap = (np.empty(n) for _ in range(6))
    cf.loop_samples(sig, theta_fold, alpha, k_hat, th, p, u1, u2, l, kap)
    return th, p, u1, u2, l, kap, fold_index


def _lower_extrema(theta_lo, theta_hi, alpha, k_hat, n_scan=800):
    """Local maxima and minima of the load along the low branch on ``[theta_lo, theta_hi]``."""
    th = np.linspace(theta_lo, theta_hi, n_scan)
    p = np.empty_like(th)
    dummy = [np.empty_like(th) for _ in range(4)]
    cf.lower_samples(th, alpha, k_hat, p, *dummy)
    dp = np.diff(p)
    out = []
    for i in range(1, dp.shape[0]):
        if dp[i - 1] > 0.0 >= dp[i] or dp[i - 1] < 0.0 <= dp[i]:
            sign = 1.0 if dp[i - 1] > 0.0 else -1.0
            x, fx = cf.golden_extremum(3, th[i - 1], th[i + 1], sign, alpha, k_hat, 0.0, 0.0, 1e-13)
            out.append(("max" if sign > 0 else "min", float(x), float(fx)))
    return out


def _allocate(n, lengths):
    """``n`` points over pieces of the given lengths: two at least on each, the rest in
    proportion to the length (largest remainders), summing to exactly ``n``."""
    k = len(lengths)
    if n < 2 * k:
        raise ValueError(f"n_points = {n} is too few for this path ({k} pieces joined by "
                         f"snaps); allowed: at least {2 * k}")
    total = float(sum(lengths))
    share = [(n - 2 * k) * (L / total if total > 0.0 else 1.0 / k) for L in lengths]
    counts = [2 + math.floor(x) for x in share]
    order = sorted(range(k), key=lambda i: share[i] - math.floor(share[i]), reverse=True)
    for i in order[: n - sum(counts)]:
        counts[i] += 1
    return counts


def _ejection_theta(alpha, k_hat, lhat, a, b):
    """The last float ``theta_l`` in ``[a, b]`` of the lower branch still in the sleeve
    (``l_eq >= -lhat``), next to the ejection root ``l_eq = -lhat``."""
    f = lambda t: float(cf._eval(2, t, alpha, k_hat, 0.0, lhat))
    th = float(cf.brent_root(2, a, b, f(a), f(b), alpha, k_hat, 0.0, lhat, 0.0))
    for _ in range(64):  # Brent's bracket is a few ulps wide: step to the sign change
        if f(th) >= 0.0:
            break
        th = math.nextafter(th, a)
    for _ in range(64):
        up = math.nextafter(th, b)
        if up > b or f(up) < 0.0:
            break
        th = up
    return th


def _theta_piece(a, b, alpha, k_hat):
    """Dense lower-branch samples on ``[a, b]``, clustered geometrically at ``b`` too
    (near ``theta_l + alpha = pi`` the load grows like ``exp`` of ``1/(pi - phi)``'s log)."""
    dense = np.linspace(a, b, 513)
    dense = np.unique(np.concatenate((dense, b - (b - a) * np.geomspace(1e-17, 1.0, 257))))
    dense = dense[(dense >= a) & (dense <= b)]
    arrs = [np.empty_like(dense) for _ in range(5)]
    cf.lower_samples(dense, alpha, k_hat, *arrs)
    return dense, arrs


def _limit_samples(p, alpha, k_hat):
    cols = [np.empty_like(p) for _ in range(5)]
    for i, pi in enumerate(p):
        cols[0][i] = _limit_theta(alpha, k_hat, float(pi))
        for c, v in zip(cols[1:], cf.far_limit_state(alpha, k_hat, float(pi))):
            c[i] = v
    th, l, u1, u2, kap = cols
    return th, p.copy(), u1, u2, l, kap


def _lower_path(alpha, k_hat, lhat, n, theta_start, shared_start=False):
    """Follow the low branch from ``theta_start`` to ejection, jumping at load maxima.

    Returns exactly ``n`` points (``ValueError`` if fewer than two per piece). With
    ``shared_start``, the first point (at ``theta_start``) is left out when the path
    continues smoothly from it (the caller has that point already); a snap at the start
    then has index ``-1``. When that snap ejects the rod (no state in the sleeve at its load:
    the perfect rod just past q = 1 at lhat ~ 0), no point at all: empty arrays and the snap.

    Past ``pi - theta_l - alpha = 1e-9`` (the far branch at large loads: big ``lhat`` or
    stiff springs) the path goes on in the limit ``eta -> 1``
    (:func:`dynamics._closed_form.far_limit_state`) to the ejection at ``p = lhat``.
    """
    th_c0 = HALF_PI - alpha
    hi = (math.pi - alpha) - FAR_LIMIT_GAP  # from here on: the limit eta -> 1
    f_hi = cf._eval(2, hi, alpha, k_hat, 0.0, lhat)
    beyond = False  # ejection in the limit part
    if lhat == 0.0:
        theta_eject = th_c0
    elif f_hi >= 0.0:
        theta_eject, beyond = hi, True
    else:
        theta_eject = _ejection_theta(alpha, k_hat, lhat, th_c0, hi)
    p_end = float(cf.branch_loads(theta_eject, alpha, k_hat)[0])
    p_eject = lhat if beyond else p_end  # the load at which the rod leaves the sleeve
    snaps = []  # (p, theta_before, theta_after or None: ejected, index of the piece before)
    pieces = []  # ("theta", theta_a, theta_b) or ("limit", p_a, p_b, joined to the one before)
    cursor = theta_start
    extrema = _lower_extrema(theta_start, theta_eject, alpha, k_hat)
    if extrema and extrema[0][0] == "min":  # the load falls from the start: a maximum there
        extrema.insert(0, ("max", theta_start, float(cf.branch_loads(theta_start, alpha, k_hat)[0])))
    in_limit = False
    k = 0
    while k < len(extrema):
        kind, th_x, p_x = extrema[k]
        if kind != "max" or th_x < cursor:
            k += 1
            continue
        if th_x > cursor:
            pieces.append(("theta", cursor, th_x))
        mins = [e for e in extrema[k + 1:] if e[0] == "min"]
        th_min = mins[0][1] if mins else th_x
        before = len(pieces) - 1
        if p_x >= p_eject:  # no equilibrium in the sleeve at that load: ejected at the snap
            snaps.append((p_x, th_x, None, before))
            break
        if p_x >= p_end:  # lands in the limit part (only when beyond)
            snaps.append((p_x, th_x, _limit_theta(alpha, k_hat, p_x), before))
            in_limit = True
            break
        th_after = cf.brent_root(3, th_min, theta_eject,
                                 cf._eval(3, th_min, alpha, k_hat, 0.0, p_x),
                                 p_end - p_x, alpha, k_hat, 0.0, p_x, 1e-14)
        snaps.append((p_x, th_x, float(th_after), before))
        cursor = float(th_after)
        k += 1
        while k < len(extrema) and extrema[k][1] <= cursor:
            k += 1
    ejected_by_snap = bool(snaps) and snaps[-1][2] is None
    if ejected_by_snap and not pieces:
        # the load falls from the start and no state in the sleeve carries it (the perfect
        # rod just past q = 1 at lhat ~ 0): ejected at once, no point past the start
        p_x, th_x, _, _ = snaps[0]
        empty = np.empty(0)
        return (empty, empty.copy(), empty.copy(), empty.copy(), empty.copy(), empty.copy(),
                [PathEvent("snap", p_x, th_x, -1, None)])
    if not ejected_by_snap:
        if in_limit:
            pieces.append(("limit", snaps[-1][0], lhat, False))
        else:
            pieces.append(("theta", cursor, theta_eject))
            if beyond and lhat > p_end:
                pieces.append(("limit", p_end, lhat, True))
    dense_pieces, lengths = [], []
    for kind, a, b, *_ in pieces:
        if kind == "theta":
            dense, (p, u1, u2, l, kap) = _theta_piece(a, b, alpha, k_hat)
            lengths.append(float(np.sum(np.hypot(np.diff(p),
                                                 np.hypot(np.diff(u2), np.diff(dense) / math.pi)))))
        else:
            dense = np.linspace(a, b, 513)
            _, p, u1, u2, l, kap = _limit_samples(dense, alpha, k_hat)
            lengths.append(float(np.sum(np.hypot(np.diff(p), np.diff(u2)))))
        dense_pieces.append((kind, dense, p, u2))
    smooth_start = bool(pieces) and pieces[0][1] == theta_start and pieces[0][0] == "theta"
    drop_first = shared_start and smooth_start
    counts = _allocate(n + (1 if drop_first else 0), lengths)
    cols = [[] for _ in range(6)]
    starts = []
    offset = 0
    for j, ((kind, dense, p, u2), m) in enumerate(zip(dense_pieces, counts)):
        # a limit piece right after a theta piece continues it (the states join to
        # rounding): it shares the joint point, so it gets one point more and drops it
        joined = kind == "limit" and pieces[j][3]
        t = _arclength_resample(dense, p, u2, dense if kind == "theta" else p, n=m + joined)
        t[0], t[-1] = dense[0], dense[-1]
        t = t[1:] if joined else t
        if kind == "theta":
            arrs = [np.empty_like(t) for _ in range(5)]
            cf.lower_samples(t, alpha, k_hat, *arrs)
            out = (t, *arrs)
        else:
            out = _limit_samples(t, alpha, k_hat)
        for c, a in zip(cols, out):
            c.append(a)
        starts.append(offset)
        offset += m
    th, p, u1, u2, l, kap = (np.concatenate(c) for c in cols)
    shift = 0
    if drop_first:
        th, p, u1, u2, l, kap = th[1:], p[1:], u1[1:], u2[1:], l[1:], kap[1:]
        shift = 1
    # events: a snap at the last point of the piece before it (index -1: at the start)
    out_events = []
    for p_x, th_x, th_after, before in snaps:
        idx = starts[before] + counts[before] - 1 - shift if before >= 0 else -1
        out_events.append(PathEvent("snap", p_x, th_x, idx, th_after))
    if not ejected_by_snap:
        out_events.append(PathEvent("ejection", float(p[-1]), float(th[-1]), len(p) - 1))
    return th, p, u1, u2, l, kap, out_events


def loading_path(q: float, alpha: float, n_points: int = 1000, lhat: float = 0.5, *,
                 stability: bool = False) -> LoadingPath:
    """The equilibrium path under a monotonically increasing load, from the unloaded state.

    - ``0 < alpha <= alpha_max(q)``: the low root up to the fold in ``theta_l`` (where the
      discriminant, paper Eq. (discriminant), vanishes), then the high root back to
      ``theta_l = 0`` at full insertion, ``p = 1/cos(alpha)``: asymptotic self-restabilization.
    - ``alpha > alpha_max(q)``: the low root until ejection (``l_eq = -lhat``); where the load
      has a maximum along it (tilts just above ``alpha_max``), a ``"snap"`` event marks the
      jump, at that load, to the next stable equilibrium on the same branch.
    - ``alpha = 0`` (the perfect system): straight to full insertion (``p = 1``) if ``q < 1``;
      otherwise straight until the bifurcation at ``p (1 - p)^2 = 4 / (27 q)``, then the bent
      branch (with a snap when the bifurcation is subcritical, ``1 <= q < 27/16``; where no
      bent state in the sleeve carries that load, at ``lhat ~ 0``, the snap ejects the rod
      and the path ends at the bifurcation with a ``"snap"`` event whose ``theta_l_after``
      is ``None``).

    Exactly ``n_points`` points, spread evenly in arc length of ``(p, u2, theta_l)`` over
    each piece (at least two on each: a snap ends one piece and starts the next, at the same
    load); the events (fold, snap, bifurcation, full insertion, ejection) are points of the
    path, located exactly. The ``lhat`` sets the ejection point and the frequencies.

    Ejection needs ``theta_l + alpha`` close to ``pi`` when ``lhat`` is large or the
    spring stiff (``pi - theta_l - alpha ~ exp(-sqrt(k_hat lhat) (1 + lhat))``): past the
    last float below ``pi - alpha`` the path goes on in the limit ``eta -> 1``, exact to
    rounding there, with ``theta_l = pi - alpha``, ``l_eq = -p``, to ejection at ``p = lhat``.
    Near that float the tip rotation is quantized (one ulp, 4e-16 rad, is a relative step of
    up to ~1e-4 in the load), so the ejection load of such paths is located to that
    step; elsewhere to rounding.

    Parameters
    ----------
    q, alpha : float
        Stiffness ratio (> 0) and tilt [rad] (in [0, pi/2)).
    n_points : int
        Number of points, >= 4 (:data:`MIN_PATH_POINTS`).
    lhat : float
        Inside length ``lhat / lbar`` >= 0.
    stability : bool
        Add ``omega2_1`` (the lowest ``omega^2/Omega^2``) and ``stable`` at every point.
    """
    q, alpha, lhat = _check_q(q), _check_alpha(alpha), _check_lhat(lhat)
    n = check_int("n_points", n_points, MIN_PATH_POINTS, 10_000_000)
    k_hat = spring_stiffness_from_q(q)
    if alpha == 0.0:
        path = _perfect_path(q, k_hat, lhat, n)
    else:
        G, theta_argmax = cf.max_fold_function(alpha)
        restab = G >= 4.0 * k_hat / 27.0
        if restab:
            theta_fold = _fold_theta(alpha, k_hat, theta_argmax)
            th, p, u1, u2, l, kap, i_fold = _loop_path(alpha, k_hat, n, theta_fold)
            events = (
                PathEvent("fold", float(p[i_fold]), float(theta_fold), i_fold),
                PathEvent("full_insertion", float(p[-1]), 0.0, n - 1),
            )
        else:
            th, p, u1, u2, l, kap, events = _lower_path(alpha, k_hat, lhat, n, 0.0)
            events = tuple(events)
        path = (restab, th, p, u1, u2, l, kap, events)
    restab, th, p, u1, u2, l, kap, events = path
    status, message = 0, STATUS_MESSAGES[0]
    # p is nondecreasing by construction; remove rounding-level decreases at the joints
    p = np.maximum.accumulate(p)
    omega2_1 = stable = None
    if stability:
        from .stability import lowest_omega2

        # at full insertion (no outside part left) only the axial spring-mass mode remains,
        # omega^2 = k / (gamma (lbar + lhat)); the vibration problem itself is degenerate there
        axial = k_hat / (1.0 + lhat) / (4.0 * math.pi**2)
        # (the ejection point, l_eq = -lhat, is clamped against rounding below it)
        def lowest(pi, li, ki, ti):
            if 1.0 - li < 1e-9:
                return axial
            try:
                return lowest_omega2(q, alpha, pi, max(li, -lhat), ki, lhat)
            except ValueError:
                # the far-limit hairpin (D = lambda (1 + p) in the hundreds at large lhat):
                # the vibration method's shape integration from the tip cannot reach it
                if not _is_far_limit(ti, alpha):
                    raise
                return math.nan

        omega2_1 = np.array([lowest(pi, li, ki, ti) for pi, li, ki, ti in zip(p, l, kap, th)])
        stable = omega2_1 > 0.0
        bad = ~np.isfinite(omega2_1)
        if bad.any():
            status = 3
            message = (f"{STATUS_MESSAGES[3]} ({int(bad.sum())} of {len(p)} points, p from "
                       f"{p[bad].min():.6g} to {p[bad].max():.6g}; omega2_1 is nan there and "
                       "stable False)")
    return LoadingPath(q, alpha, lhat, bool(restab), p, th, u1, u2, l, kap, tuple(events),
                       status == 0, status, message, omega2_1, stable)


def _perfect_path(q, k_hat, lhat, n):
    """``alpha = 0``: straight, then (``q >= 1``) the bifurcated branch."""
    if q < 1.0:
        p = np.linspace(0.0, 1.0, n)
        z = np.zeros(n)
        events = (PathEvent("full_insertion", 1.0, 0.0, n - 1),)
        return True, z, p, -p, z.copy(), p.copy(), z.copy(), events
    t_low, _ = cf.cubic_t_roots(4.0 / (27.0 * q))
    p_cr = float(t_low)
    n_straight = max(2, n // 10)
    # the bent branch from theta_l = 1e-9: its first point is the bifurcation (to 1e-18 in
    # the load), which the straight part ends with, so it is not repeated
    th_b, p_b, u1_b, u2_b, l_b, kap_b, ev = _lower_path(0.0, k_hat, lhat, n - n_straight, 1e-9,
                                                        shared_start=True)
    if len(p_b) == 0:  # ejected by the snap at the bifurcation: the path is the straight part
        n_straight = n
    p_s = np.linspace(0.0, p_cr, n_straight)
    z = np.zeros(n_straight)
    events = [PathEvent("bifurcation", p_cr, 0.0, n_straight - 1)]
    for e in ev:
        if e.kind == "snap" and e.theta_l < 1e-6:  # subcritical: the jump is at the bifurcation
            events.append(PathEvent("snap", p_cr, 0.0, n_straight - 1, e.theta_l_after))
        else:
            events.append(PathEvent(e.kind, e.p, e.theta_l, e.index + n_straight, e.theta_l_after))
    return (False, np.concatenate((z, th_b)), np.concatenate((p_s, p_b)),
            np.concatenate((-p_s, u1_b)), np.concatenate((z, u2_b)),
            np.concatenate((p_s, l_b)), np.concatenate((z, kap_b)), tuple(events))


# --------------------------------------------------------------------------- alpha_max
def restabilizes(q: float, alpha: float) -> bool:
    """Whether the loading path at ``(q, alpha)`` returns to the straight, fully inserted rod.

    True iff ``max_theta cos(phi) [K(eta) - F(m, eta)]^2 >= pi^2 q / 4``, i.e. the discriminant
    Eq. (discriminant) is non-positive for some ``theta_l`` (for ``alpha = 0``: iff ``q < 1``).
    """
    q, alpha = _check_q(q), _check_alpha(alpha)
    if alpha == 0.0:
        return q < 1.0
    return bool(cf.max_fold_function(alpha)[0] >= 0.25 * math.pi**2 * q)


def alpha_max(q: float) -> AlphaMaxResult:
    """The largest tilt with restabilization, ``alpha_max(q)`` (paper Fig. 5), to 1e-12 rad.

    It solves ``G(alpha) = pi^2 q / 4`` with ``G(alpha) = max_theta c D^2`` (Brent outside,
    golden section inside). The largest deflection along the path at ``alpha_max`` (the inset
    of Fig. 5) is found on the loop whose low and high roots touch at the fold: the limit of
    the restabilizing paths from below.
    """
    q = _check_q(q)
    if q >= 1.0:
        return AlphaMaxResult(q, 0.0, math.nan, math.nan, math.nan, math.nan, True, 2,
                              STATUS_MESSAGES[2])
    k_hat = spring_stiffness_from_q(q)
    a = float(cf.alpha_max_kernel(q, 1e-12))
    G, theta_fold = cf.max_fold_function(a)
    u2max, sig = cf.loop_max_deflection(theta_fold, a, k_hat, 200)
    th, p = cf.loop_point(sig, theta_fold, a, k_hat)
    return AlphaMaxResult(q, a, float(u2max), float(p), float(th), float(theta_fold), True, 0,
                          STATUS_MESSAGES[0])


def alpha_max_fit(q):
    """The paper's approximate fit Eq. (cerchio), ``pi/2 [1 - (1 - (1-q)^1.97)^(1/1.97)]`` [rad].

    Off by up to about a degree (``PHYSICS.md``): for comparison only.
    """
    q = np.asarray(q, dtype=float)
    return 0.5 * np.pi * (1.0 - (1.0 - (1.0 - q) ** 1.97) ** (1.0 / 1.97))


def restabilization_map(q_values, alpha_values, *, inset: bool = True) -> RestabilizationMap:
    """Which ``(q, alpha)`` restabilize (paper Fig. 5), with ``alpha_max(q)`` and the inset.

    ``q_values`` > 0 and ``alpha_values`` [rad] in [0, pi/2), 1-D. Cost: one ``alpha_max`` per
    ``q`` (the region is ``alpha <= alpha_max(q)``) plus, with ``inset``, one loop per ``q``.
    """
    qs = np.atleast_1d(np.asarray(q_values, dtype=float))
    als = np.atleast_1d(np.asarray(alpha_values, dtype=float))
    for v in qs:
        _check_q(v)
    for v in als:
        _check_alpha(v)
    amax = np.empty_like(qs)
    cf.alpha_max_many(qs, amax)
    # alpha_max is the exact boundary; at alpha = 0 the rule is q < 1
    region = (als[None, :] <= amax[:, None]) & (qs[:, None] < 1.0)
    defl = np.full_like(qs, np.nan)
    if inset:
        for i, (qq, a) in enumerate(zip(qs, amax)):
            if qq < 1.0:
                G, thf = cf.max_fold_function(a)
                defl[i] = cf.loop_max_deflection(thf, a, spring_stiffness_from_q(qq), 200)[0]
    return RestabilizationMap(qs, als, region, amax, defl)


def branch_curves(q: float, alpha: float, n_points: int = 600, lhat: float = 0.5, *,
                  stability: bool = False) -> BranchCurves:
    """The physical roots ``p_low(theta_l)``, ``p_high(theta_l)`` of the cubic (Fig. 4, left).

    ``nan`` where a root does not exist. With ``stability``, the lowest ``omega^2/Omega^2`` on
    each (``nan`` where the root does not exist or the rod would be out of the sleeve).
    """
    q, alpha, lhat = _check_q(q), _check_alpha(alpha), _check_lhat(lhat)
    n = check_int("n_points", n_points, 3, 10_000_000)
    k_hat = spring_stiffness_from_q(q)
    th = np.linspace(0.0, math.pi - alpha, n + 2)[1:-1]
    lo = np.empty(n)
    hi = np.empty(n)
    for i, t in enumerate(th):
        lo[i], hi[i] = cf.branch_loads(t, alpha, k_hat)
    st_lo = st_hi = None
    if stability:
        from .stability import lowest_omega2

        def flags(pp):
            out = np.full(n, np.nan)
            for i, (t, p) in enumerate(zip(th, pp)):
                if math.isfinite(p) and 0.0 < p:
                    l_eq, u1, u2, kap = cf.tip_state(t, alpha, k_hat, p)
                    if l_eq > -lhat:
                        out[i] = lowest_omega2(q, alpha, p, l_eq, kap, lhat)
            return out

        st_lo, st_hi = flags(lo), flags(hi)
    return BranchCurves(q, alpha, th, lo, hi, st_lo, st_hi)
