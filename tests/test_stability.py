"""The stability oracle (paper Sec. III.B): the shooting method on det H against an
independent Chebyshev collocation, exact limits, the load-control stability change at the
extrema of p, the perfect system's bifurcation, close and double roots, tiny outside
lengths, loops, full insertion and bad input.

Equilibria are computed here from the paper's Eq. (cubica) with scipy (independently of
``dynamics.equilibrium``, which is cross-checked once). Units: ``B = gamma = lbar = 1``,
``k_hat = 27 pi^2 q / 16``, ``P = p k_hat``; frequencies in ``Omega^2 = (2 pi / T0)^2``.
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import ellipkinc

from dynamics.stability import (
    OMEGA2_UNIT,
    VibrationResult,
    count_below,
    determinant,
    is_stable,
    lowest_omega2,
    signed_log_determinant,
    vibration_frequencies,
    vibration_frequencies_spectral,
)
from tests.tolerances import (
    STABILITY_BIFURCATION_P,
    STABILITY_CLOSE_SPLIT_MAX,
    STABILITY_CLOSE_SPLIT_MIN,
    STABILITY_FOLD_THETA_RAD,
    STABILITY_FULL_INSERTION_GAP,
    STABILITY_LIMIT_REL,
    STABILITY_METHODS_REL,
    STABILITY_ROOT_FLOOR,
    STABILITY_SMALL_L_REL,
)

deg = math.radians


# =========================================================================== helpers
def k_hat(q):
    return 27.0 * math.pi**2 * q / 16.0


def D_of(alpha, theta_l):
    """``K(eta) - F(m, eta)`` of paper Eq. (cubica), written as ``F(psi, eta)`` (Legendre's
    addition theorem, ``tan psi = cot m / sqrt(1 - eta^2)``) so that it keeps its accuracy as
    ``theta_l -> 0``; scipy takes the parameter ``eta^2``."""
    phi = theta_l + alpha
    eta = math.sin(0.5 * phi)
    sin_m = math.sin(0.5 * alpha) / eta
    cos_m = math.sqrt(math.sin(0.5 * theta_l) * math.sin(0.5 * theta_l + alpha)) / eta
    psi = math.atan2(cos_m, math.cos(0.5 * phi) * sin_m)
    return float(ellipkinc(psi, eta * eta))


def state(q, alpha, p, c):
    """``(q, alpha, p, l_eq, exit_curvature)`` of the equilibrium with
    ``cos(theta_l + alpha) = c``."""
    kap = math.sqrt(max(2.0 * p * k_hat(q) * (math.cos(alpha) - c), 0.0))
    return (q, alpha, p, p * c, kap)


def branch_roots(q, alpha, theta_l):
    """The physical roots ``p`` (``1 - p c > 0``) of paper Eq. (cubica) at ``theta_l``, ascending,
    as states."""
    c = math.cos(theta_l + alpha)
    D = D_of(alpha, theta_l)
    roots = np.roots([c * c, -2.0 * c, 1.0, -16.0 * D * D / (27.0 * math.pi**2 * q)])
    ps = sorted(r.real for r in roots if abs(r.imag) < 1e-9 * abs(r) and r.real > 0
                and 1.0 - r.real * c > 0.0)
    return [state(q, alpha, p, c) for p in ps]


def equilibria_at_load(q, alpha, p):
    """All first-mode equilibria at load ``p``: roots in ``theta_l`` of
    ``lambda (1 - p cos(theta_l + alpha)) = K - F`` (scan + brentq), plus the straight rod at
    ``alpha = 0``, ``p < 1``."""
    lam = math.sqrt(p * k_hat(q))

    def g(th):
        return lam * (1.0 - p * math.cos(th + alpha)) - D_of(alpha, th)

    grid = np.concatenate([np.geomspace(1e-9, 1e-2, 60), np.linspace(1e-2, math.pi - alpha - 1e-9,
                                                                     3000)[1:]])
    vals = [g(t) for t in grid]
    out = []
    if alpha == 0.0 and p < 1.0:
        out.append((q, alpha, p, p, 0.0))
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if fa * fb < 0.0:
            th = brentq(g, a, b, xtol=1e-15, rtol=1e-15)
            out.append(state(q, alpha, p, math.cos(th + alpha)) + (th,))
    return [s[:5] for s in out]


def high_root_with_outside_length(q, alpha, L):
    """The state with outside length ``1 - l_eq = L`` on the root that arrives at full insertion
    (``theta_l -> 0``, ``p -> 1/cos(alpha)``), or ``None`` if that root does not get so long;
    at ``alpha = 0`` the straight rod at ``p = 1 - L``."""
    if alpha == 0.0:
        return (q, 0.0, 1.0 - L, 1.0 - L, 0.0)

    def high(th):      # the upper of the two physical roots near full insertion, or None
        r = branch_roots(q, alpha, th)
        return r[1] if len(r) == 2 and r[1][2] < 1.5 / math.cos(alpha) else None

    lo = hi = 1e-12
    while True:        # walk out along the root until it is long enough
        s = high(hi)
        if s is None or hi > 1.0:
            return None
        if 1.0 - s[3] >= L:
            break
        lo, hi = hi, 2.0 * hi
    th = brentq(lambda t: 1.0 - high(t)[3] - L, lo, hi, xtol=1e-16)
    return high(th)


def clamped_free_betas(n):
    """Roots of ``1 + cos(beta) cosh(beta) = 0`` (clamped-free beam)."""
    def f(b):
        return 1.0 + math.cos(b) * math.cosh(b)

    return [brentq(f, (j - 0.5) * math.pi - 1.0, (j - 0.5) * math.pi + 1.0, xtol=1e-15)
            for j in range(1, n + 1)]


BETAS = clamped_free_betas(5)


def rel_diff(a, b):
    """Largest relative difference of two root lists, with a floor for roots near zero."""
    a, b = np.asarray(a), np.asarray(b)
    floor = STABILITY_ROOT_FLOOR * abs(b[1]) if b.size > 1 else 0.0
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), floor)))


PAPER_Q, PAPER_ALPHA = 0.7, deg(5.49)


def paper_states():
    """The paper's two example states (Fig. on det H): lowest roots at theta_l = 0.1 pi, pi/3."""
    return (branch_roots(PAPER_Q, PAPER_ALPHA, 0.1 * math.pi)[0],
            branch_roots(PAPER_Q, PAPER_ALPHA, math.pi / 3.0)[0])


# =========================================================================== the states
def _comparison_cases():
    """States spread over q, alpha, load, branch and lhat (each state with one lhat, in turn)."""
    cases = []
    lhats = (0.0, 0.5, 2.0)
    i = 0
    for q in (0.05, 0.3, 0.7, 1.5, 5.0):
        for adeg in (0.0, 5.0, 20.0, 60.0):
            a = deg(adeg)
            pmax = 1.0 / math.cos(a)
            states = []
            for frac in (0.3, 0.7, 1.4):
                states += equilibria_at_load(q, a, frac * pmax)
            states += [s for L in (0.05, 1e-3)
                       if (s := high_root_with_outside_length(q, a, L)) is not None]
            for s in states:
                lh = lhats[i % 3]
                i += 1
                if s[3] < -lh:       # ejected for this inside length: take a longer one
                    lh = 2.0 if s[3] >= -2.0 else None
                if lh is not None:
                    cases.append(s + (lh,))
    return cases


CASES = _comparison_cases()


def _case_id(c):
    return f"q{c[0]}-a{math.degrees(c[1]):.0f}-p{c[2]:.4g}-l{c[3]:+.3f}-lh{c[5]}"


def test_comparison_cases_cover_the_hard_regions():
    """The comparison set holds unstable, ejected (l_eq < 0), short (L <= 0.06, L = 1e-3),
    near-loop and high-branch states, lhat = 0 and 2, and every q and alpha."""
    assert len(CASES) >= 100
    unstable = [c for c in CASES if count_below(*c, 0.0) > 0]
    assert len(unstable) >= 10
    assert sum(c[3] < 0 for c in CASES) >= 5
    assert sum(1 - c[3] <= 0.06 for c in CASES) >= 30
    assert sum(1 - c[3] <= 1.001e-3 for c in CASES) >= 15
    assert sum(c[3] < -0.999 * c[2] for c in CASES) >= 5          # cos(theta_l + alpha) ~ -1
    assert {c[5] for c in CASES} == {0.0, 0.5, 2.0}
    assert {c[0] for c in CASES} == {0.05, 0.3, 0.7, 1.5, 5.0}
    assert {round(math.degrees(c[1])) for c in CASES} == {0, 5, 20, 60}


@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_shooting_and_spectral_agree(case):
    a = vibration_frequencies(*case)
    b = vibration_frequencies_spectral(*case)
    assert a.success and b.success, (a.message, b.message)
    assert a.method == "shooting" and b.method == "spectral"
    assert rel_diff(a.omega2, b.omega2) <= STABILITY_METHODS_REL
    assert a.stable == b.stable
    assert count_below(*case, 0.0) == a.n_unstable == b.n_unstable


@pytest.mark.parametrize("gap", [1e-3, 1e-4, 1e-5])
def test_near_loop_states_agree(gap):
    """theta_l + alpha -> pi (the rod bent back into a near loop, largely pulled out)."""
    q, alpha, lhat = 0.7, deg(20), 3.0
    s = branch_roots(q, alpha, math.pi - alpha - gap)[0]
    assert s[3] < 0
    a = vibration_frequencies(*s, lhat)
    b = vibration_frequencies_spectral(*s, lhat)
    assert rel_diff(a.omega2, b.omega2) <= STABILITY_METHODS_REL
    assert a.stable == b.stable


@pytest.mark.parametrize("q, alpha_deg, p",
                         [(5.0, 60.0, 1.85), (5.0, 80.0, 1.39), (1.5, 40.0, 2.5)])
def test_loops_to_round_off(q, alpha_deg, p):
    """At high loads with a long outside part the far equilibrium is a loop whose gap
    pi - theta_l - alpha ~ 4 exp(-lambda L) is below round-off: in double precision the state
    is l_eq = -p, kappa0 = 2 lambda cos(alpha/2) (c = -1). Both methods fix the gap from L."""
    alpha, lhat = deg(alpha_deg), 3.0
    lam = math.sqrt(p * k_hat(q))
    assert 4.0 * math.exp(-lam * (1.0 + p)) < 1e-10
    s = (q, alpha, p, -p, 2.0 * lam * math.cos(0.5 * alpha))
    a = vibration_frequencies(*s, lhat)
    b = vibration_frequencies_spectral(*s, lhat)
    assert a.success and b.success
    assert rel_diff(a.omega2, b.omega2) <= STABILITY_METHODS_REL


@given(q=st.floats(0.05, 5.0), alpha_deg=st.floats(0.0, 60.0), load=st.floats(0.005, 1.6),
       lhat_extra=st.floats(0.0, 3.0))
def test_random_states_agree(q, alpha_deg, load, lhat_extra):
    """Every equilibrium at a random (q, alpha, p = load / cos(alpha)), with a random inside
    length that keeps it in the sleeve (loops are tested on their own)."""
    alpha = deg(alpha_deg)
    for s in equilibria_at_load(q, alpha, load / math.cos(alpha)):
        if s[2] > 0 and s[3] / s[2] < -0.999:
            continue
        lhat = max(0.0, -s[3]) + lhat_extra
        a = vibration_frequencies(*s, lhat)
        b = vibration_frequencies_spectral(*s, lhat)
        assert a.success and b.success
        assert rel_diff(a.omega2, b.omega2) <= STABILITY_METHODS_REL
        assert count_below(*s, lhat, 0.0) == a.n_unstable


def test_lhat_sweep_at_one_state_agrees():
    s = branch_roots(0.3, deg(20), 1.0)[0]          # a partly ejected state needs lhat > 0.13
    for lh in (0.14, 0.5, 1.0, 5.0):
        a = vibration_frequencies(*s, lh)
        b = vibration_frequencies_spectral(*s, lh)
        assert rel_diff(a.omega2, b.omega2) <= STABILITY_METHODS_REL


# =========================================================================== p -> 0
@pytest.mark.parametrize("q", [0.05, 0.7, 5.0])
@pytest.mark.parametrize("lhat", [0.0, 0.5, 2.0])
def test_unloaded_roots_are_spring_mass_and_cantilever(q, lhat):
    """At p = 0 the rod is straight and the problem decouples: the axial spring-mass mode
    k / (gamma (lbar + lhat)) and the clamped-free bending values beta_j^4 B / (gamma lbar^4)."""
    limits = sorted([k_hat(q) / (1.0 + lhat)] + [b**4 for b in BETAS])
    expected = np.array(limits[:3]) / OMEGA2_UNIT
    for res in (vibration_frequencies(q, deg(20), 0.0, 0.0, 0.0, lhat),
                vibration_frequencies_spectral(q, deg(20), 0.0, 0.0, 0.0, lhat)):
        assert np.max(np.abs(np.array(res.omega2) / expected - 1)) <= STABILITY_LIMIT_REL
    five = vibration_frequencies(q, 0.0, 0.0, 0.0, 0.0, lhat, n_roots=5)
    assert np.max(np.abs(np.array(five.omega2) / (np.array(limits[:5]) / OMEGA2_UNIT) - 1)) \
        <= STABILITY_LIMIT_REL


@pytest.mark.parametrize("alpha_deg", [5.0, 20.0, 60.0])
def test_small_load_limit(alpha_deg):
    q, lhat = 0.3, 0.5
    s = branch_roots(q, deg(alpha_deg), 1e-8)[0]
    assert 0.0 < s[2] < 1e-7
    limits = np.array(sorted([k_hat(q) / (1.0 + lhat)] + [b**4 for b in BETAS])[:3]) / OMEGA2_UNIT
    for res in (vibration_frequencies(*s, lhat), vibration_frequencies_spectral(*s, lhat)):
        assert np.max(np.abs(np.array(res.omega2) / limits - 1)) <= STABILITY_LIMIT_REL


# =========================================================================== the paper
@pytest.mark.parametrize("lhat", [0.0, 0.5, 2.0])
def test_paper_example_states_signs(lhat):
    """q = 0.7, alpha = 5.49 deg, p ~ 0.29: theta_l = 0.1 pi stable, theta_l = pi/3 unstable
    (the paper's magnitudes are not reproducible, see PHYSICS.md: only the signs are tested)."""
    s_stable, s_unstable = paper_states()
    assert round(s_stable[2], 2) == 0.29 and round(s_unstable[2], 2) == 0.29
    for fn in (vibration_frequencies, vibration_frequencies_spectral):
        a, b = fn(*s_stable, lhat), fn(*s_unstable, lhat)
        assert a.stable and a.omega2[0] > 0 and a.n_unstable == 0
        assert not b.stable and b.omega2[0] < 0 < b.omega2[1] and b.n_unstable == 1
    assert is_stable(*s_stable, lhat) and not is_stable(*s_unstable, lhat)
    assert count_below(*s_stable, lhat, 0.0) == 0 and count_below(*s_unstable, lhat, 0.0) == 1


def test_stability_sign_does_not_depend_on_lhat():
    """Stability is a property of the energy: the inside mass changes omega^2, not its sign."""
    states = list(paper_states()) + equilibria_at_load(0.3, deg(20), 0.5) + \
        equilibria_at_load(1.5, deg(5), 0.5)
    assert {count_below(*s, 3.0, 0.0) for s in states} == {0, 1}
    for s in states:
        lhats = [max(-s[3], 0.0) + d for d in (0.0, 0.3, 1.0, 10.0)]
        counts = {count_below(*s, lh, 0.0) for lh in lhats}
        assert len(counts) == 1
        signs = {lowest_omega2(*s, lh) > 0 for lh in lhats}
        assert signs == {counts.pop() == 0}


# =========================================================================== load control
FOLDS = [  # (q, alpha_deg, root index, theta_l near an extremum of p along that root)
    (0.7, 5.49, 0, 1.542),
    (0.7, 8.0, 1, 0.362),
    (0.7, 8.0, 0, 0.693),
    (0.7, 8.0, 0, 1.407),
    (0.3, 30.0, 0, 0.781),
    (0.3, 30.0, 0, 1.129),
    (1.5, 10.0, 1, 0.209),
]


@pytest.mark.parametrize("q, alpha_deg, j, theta0", FOLDS)
def test_lowest_root_changes_sign_at_the_extrema_of_p(q, alpha_deg, j, theta0):
    """Under load control omega_1^2 crosses zero exactly where p(theta_l) has a maximum or a
    minimum along a branch (the static second variation is singular there)."""
    alpha = deg(alpha_deg)
    lhat = 0.5

    def p_of(th):
        return branch_roots(q, alpha, th)[j][2]

    def dp(th):
        h = 1e-6
        return (p_of(th + h) - p_of(th - h)) / (2 * h)

    a, b = theta0 - 0.04, theta0 + 0.04
    theta_ext = brentq(dp, a, b, xtol=1e-13)

    def w1(th):
        return lowest_omega2(*branch_roots(q, alpha, th)[j], lhat)

    assert w1(a) * w1(b) < 0
    theta_zero = brentq(w1, a, b, xtol=1e-13)
    assert abs(theta_zero - theta_ext) <= STABILITY_FOLD_THETA_RAD
    # nowhere else in the window: one unstable mode on one side, none on the other
    counts = [count_below(*branch_roots(q, alpha, th)[j], lhat, 0.0) for th in (a, b)]
    assert sorted(counts) == [0, 1]


@pytest.mark.parametrize("q", [1.2, 2.0, 5.0])
def test_perfect_system_loses_stability_at_the_bifurcation(q):
    """alpha = 0, q > 1: the straight rod (l_eq = p) becomes unstable at the Euler load of the
    outside cantilever, p (1 - p)^2 = 4 / (27 q)."""
    p_cr = brentq(lambda p: p * (1 - p) ** 2 - 4.0 / (27.0 * q), 0.0, 1.0 / 3.0, xtol=1e-15)

    def w1(p):
        return lowest_omega2(q, 0.0, p, p, 0.0, 0.5)

    assert w1(0.9 * p_cr) > 0 > w1(1.1 * p_cr)
    p_zero = brentq(w1, 0.9 * p_cr, 1.1 * p_cr, xtol=1e-14)
    assert abs(p_zero - p_cr) <= STABILITY_BIFURCATION_P


# =========================================================================== close roots
def q_double(lhat):
    """q at which k / (1 + lhat) = beta_1^4: the axial and first bending modes coincide at p = 0."""
    return 16.0 * BETAS[0] ** 4 * (1.0 + lhat) / (27.0 * math.pi**2)


@pytest.mark.parametrize("lhat", [0.5, 2.0])
@pytest.mark.parametrize("alpha_deg", [10.0, 30.0])
def test_close_roots_are_both_found(lhat, alpha_deg):
    """At q = q_double and a tiny load the axial and bending modes split by ~1e-5 relative:
    no sign change of det H is visible on any practical scan, both methods find both roots."""
    q = q_double(lhat)
    s = branch_roots(q, deg(alpha_deg), 1e-5)[0]
    a = vibration_frequencies(*s, lhat)
    b = vibration_frequencies_spectral(*s, lhat)
    assert rel_diff(a.omega2, b.omega2) <= STABILITY_METHODS_REL
    for w in (a.omega2, b.omega2):
        assert (w[1] - w[0]) / w[0] >= STABILITY_CLOSE_SPLIT_MIN
        assert (w[1] - w[0]) / w[0] <= STABILITY_CLOSE_SPLIT_MAX
    mid = 0.5 * (b.omega2[0] + b.omega2[1])
    assert count_below(*s, lhat, mid) == 1
    assert count_below(*s, lhat, 0.5 * (b.omega2[1] + b.omega2[2])) == 2


@pytest.mark.parametrize("lhat", [0.5, 2.0])
def test_exact_double_root_at_zero_load(lhat):
    q = q_double(lhat)
    expected = BETAS[0] ** 4 / OMEGA2_UNIT
    for res in (vibration_frequencies(q, 0.0, 0.0, 0.0, 0.0, lhat),
                vibration_frequencies_spectral(q, 0.0, 0.0, 0.0, 0.0, lhat)):
        assert res.success
        assert abs(res.omega2[0] / expected - 1) <= STABILITY_LIMIT_REL
        assert abs(res.omega2[1] / expected - 1) <= STABILITY_LIMIT_REL
        assert res.omega2[2] / expected > 10


# =========================================================================== short outside part
def rayleigh_coefficient(beta):
    """``int w'^2 / int w''^2`` of the clamped-free mode (unit length): the first-order drop
    of ``omega^2 / omega_0^2`` per unit of the compressive load ``N L^2 / B``."""
    sg = (math.cosh(beta) + math.cos(beta)) / (math.sinh(beta) + math.sin(beta))

    def d1(x):
        return beta * (math.sinh(beta * x) + math.sin(beta * x)
                       - sg * (math.cosh(beta * x) - math.cos(beta * x)))

    def d2(x):
        return beta**2 * (math.cosh(beta * x) + math.cos(beta * x)
                          - sg * (math.sinh(beta * x) + math.sin(beta * x)))

    num = quad(lambda x: d1(x) ** 2, 0, 1, epsabs=0, epsrel=1e-13)[0]
    den = quad(lambda x: d2(x) ** 2, 0, 1, epsabs=0, epsrel=1e-13)[0]
    return num / den


@pytest.mark.parametrize("q, alpha_deg", [(0.3, 20.0), (1.5, 60.0), (5.0, 40.0)])
@pytest.mark.parametrize("theta_l", [1e-4, 1e-5, 1e-6])
def test_short_outside_part_near_full_insertion(q, alpha_deg, theta_l):
    """Near full insertion (L = 1 - l_eq from 1e-2 down to 2e-4) the bending roots are those of
    a short cantilever under the axial force P cos(alpha), omega_j^2 L^4 = beta_j^4 (1 - c_j
    P cos(alpha) L^2), and the lowest root is the whole rod on the quasi-static axial
    stiffness of the exit, omega_1^2 (1 + lhat) = k + dF_c/dl_eq at fixed P, from the closed
    form: F_c = P (cos(alpha) - cos(phi)), lambda (1 - l_eq) = D(theta_l)."""
    alpha = deg(alpha_deg)
    s = branch_roots(q, alpha, theta_l)[-1]
    p, l_eq = s[2], s[3]
    L, P = 1.0 - l_eq, p * k_hat(q)
    assert L < 0.015
    h = 1e-5 * theta_l
    dD = (D_of(alpha, theta_l + h) - D_of(alpha, theta_l - h)) / (2 * h)
    k_eff = k_hat(q) - P * math.sqrt(P) * math.sin(theta_l + alpha) / dD
    x = P * math.cos(alpha) * L * L
    for lhat in (0.0, 0.5, 2.0):
        w = np.array(vibration_frequencies(*s, lhat).omega2) * OMEGA2_UNIT
        assert abs(w[0] * (1.0 + lhat) / k_eff - 1) <= STABILITY_SMALL_L_REL
        for j in (1, 2):
            expected = BETAS[j - 1] ** 4 / L**4 * (1.0 - rayleigh_coefficient(BETAS[j - 1]) * x)
            assert abs(w[j] / expected - 1) <= STABILITY_SMALL_L_REL


def test_full_insertion_limit():
    """At l_eq = 1 (p = 1/cos(alpha)) only the spring-mass root k / (1 + lhat) is finite, and
    omega_1^2 on the root arriving there tends to it as theta_l -> 0 (like sqrt(theta_l))."""
    q, alpha, lhat = 0.3, deg(20), 0.5
    p = 1.0 / math.cos(alpha)
    limit = k_hat(q) / (1.0 + lhat) / OMEGA2_UNIT
    for fn in (vibration_frequencies, vibration_frequencies_spectral):
        r = fn(q, alpha, p, 1.0, 0.0, lhat)
        assert r.success and r.stable
        assert abs(r.omega2[0] / limit - 1) <= STABILITY_LIMIT_REL
        assert r.omega2[1] == r.omega2[2] == math.inf
    assert abs(lowest_omega2(q, alpha, p, 1.0, 0.0, lhat) / limit - 1) <= STABILITY_LIMIT_REL
    assert count_below(q, alpha, p, 1.0, 0.0, lhat, 1.01 * limit) == 1
    assert count_below(q, alpha, p, 1.0, 0.0, lhat, 0.99 * limit) == 0
    gaps = [abs(lowest_omega2(*branch_roots(q, alpha, th)[-1], lhat) / limit - 1)
            for th in (1e-4, 1e-6, 1e-8)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] <= STABILITY_FULL_INSERTION_GAP
    with pytest.raises(ValueError, match="not an equilibrium"):
        vibration_frequencies(q, alpha, 0.9 * p, 1.0, 0.0, lhat)
    with pytest.raises(ValueError, match="full insertion"):
        determinant(q, alpha, p, 1.0, 0.0, lhat, [1.0])


# =========================================================================== count and det H
COUNT_STATES = list(paper_states()) + [branch_roots(0.7, deg(5.49), math.pi / 3)[1],
                                       branch_roots(0.3, deg(20), 1.0)[0],
                                       high_root_with_outside_length(1.5, deg(60), 0.05)]


@pytest.mark.parametrize("s", COUNT_STATES, ids=[f"p{s[2]:.4g}" for s in COUNT_STATES])
def test_count_matches_the_spectral_eigenvalues(s):
    lhat = 0.5
    ev = vibration_frequencies_spectral(*s, lhat, n_roots=5).omega2
    probes = [ev[0] - max(1.0, abs(ev[0]))] + [0.5 * (x + y) for x, y in zip(ev[:-1], ev[1:])]
    assert [count_below(*s, lhat, w) for w in probes] == list(range(5))


def test_determinant_changes_sign_at_each_root():
    s = paper_states()[1]
    lhat = 0.5
    roots = vibration_frequencies(*s, lhat).omega2
    for r in roots:
        d = 1e-5 * abs(r)
        h_lo, h_hi = determinant(*s, lhat, [r - d, r + d])
        assert h_lo * h_hi < 0
    grid = np.linspace(-1.0, 20.0, 211)
    h = determinant(*s, lhat, grid)
    slog = signed_log_determinant(*s, lhat, grid)
    assert np.all(np.isfinite(h))
    np.testing.assert_allclose(slog, np.sign(h) * np.log1p(np.abs(h)), rtol=1e-12, atol=1e-300)
    # the sign changes of det H on the grid are the roots below 20 Omega^2
    changes = grid[:-1][np.sign(h[:-1]) != np.sign(h[1:])]
    assert len(changes) == sum(r < 20.0 for r in roots)
    # det H is a property of one grid: a root of it is a root of vibration_frequencies
    r2 = brentq(lambda w: determinant(*s, lhat, [w])[0], 0.9 * roots[1], 1.1 * roots[1],
                xtol=1e-14)
    assert abs(r2 / roots[1] - 1) <= STABILITY_METHODS_REL


def test_lowest_and_flags_agree_with_the_full_search():
    for s in COUNT_STATES:
        full = vibration_frequencies(*s, 0.5)
        w1 = lowest_omega2(*s, 0.5)
        assert abs(w1 - full.omega2[0]) <= STABILITY_METHODS_REL * max(abs(full.omega2[0]), 1e-3)
        assert is_stable(*s, 0.5) == full.stable == (w1 > 0)


def test_result_is_a_frozen_dataclass():
    s = paper_states()[0]
    r = vibration_frequencies(*s, 0.5, n_roots=4)
    assert isinstance(r, VibrationResult)
    assert {f.name for f in dataclasses.fields(r)} >= {"omega2", "stable", "success", "status",
                                                      "message", "method"}
    assert len(r.omega2) == 4 and list(r.omega2) == sorted(r.omega2)
    assert r.status == 0 and r.message
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.stable = False


def test_lead_equilibria_match_the_independent_ones():
    """dynamics.equilibrium.equilibria gives the same states as the scipy solution here, and
    its stability flags are the ones of this module."""
    from dynamics.equilibrium import equilibria

    for q, adeg, p in ((0.7, 5.49, 0.29), (0.3, 20.0, 0.5), (1.5, 60.0, 0.3)):
        mine = equilibria_at_load(q, deg(adeg), p)
        theirs = equilibria(q, deg(adeg), p, lhat=0.5).equilibria
        theirs = [e for e in theirs if e.theta_l > 0]
        assert len(mine) == len(theirs)
        for s, e in zip(sorted(mine, key=lambda s: s[4]), sorted(theirs, key=lambda e: e.theta_l)):
            assert abs(s[3] - e.l_eq) <= 1e-9 and abs(s[4] - e.exit_curvature) <= 1e-8
            assert e.stable == is_stable(*s, 0.5)


# =========================================================================== bad input
GOOD = dict(q=0.7, alpha=deg(5.49), p=0.29027537901774525, l_eq=0.26622015828859463,
            exit_curvature=0.727906039193243, lhat=0.5)
BAD = [("q", 0.0), ("q", -1.0), ("q", float("nan")), ("alpha", -0.1), ("alpha", math.pi / 2),
       ("alpha", float("inf")), ("p", -0.1), ("p", float("nan")), ("lhat", -0.1),
       ("lhat", float("inf")), ("l_eq", 1.01), ("l_eq", -0.6), ("exit_curvature", float("nan")),
       ("q", "abc")]
FUNCS = [vibration_frequencies, vibration_frequencies_spectral, lowest_omega2, is_stable,
         lambda **kw: count_below(**kw, omega2=1.0),
         lambda **kw: determinant(**kw, omega2=[1.0])]


@pytest.mark.parametrize("name, value", BAD, ids=[f"{n}={v}" for n, v in BAD])
@pytest.mark.parametrize("fn", FUNCS, ids=["freq", "spectral", "lowest", "stable", "count", "det"])
def test_bad_input_names_the_parameter(fn, name, value):
    kw = dict(GOOD, **{name: value})
    with pytest.raises(ValueError, match=name):
        fn(**kw)


def test_bad_counts_and_frequencies():
    for n in (0, -1, 1.5, 51):
        with pytest.raises(ValueError, match="n_roots"):
            vibration_frequencies(**GOOD, n_roots=n)
        with pytest.raises(ValueError, match="n_roots"):
            vibration_frequencies_spectral(**GOOD, n_roots=n)
    with pytest.raises(ValueError, match="omega2"):
        count_below(**GOOD, omega2=float("nan"))
    with pytest.raises(ValueError, match="omega2"):
        determinant(**GOOD, omega2=[1.0, float("inf")])


def test_a_state_that_is_not_an_equilibrium_is_rejected():
    for change in (dict(exit_curvature=GOOD["exit_curvature"] * 1.001),
                   dict(l_eq=GOOD["l_eq"] + 1e-3), dict(p=0.3)):
        kw = dict(GOOD, **change)
        for fn in FUNCS:
            with pytest.raises(ValueError, match="not an equilibrium"):
                fn(**kw)
