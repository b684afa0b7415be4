"""The closed-form oracle (paper Sec. III.A) against the paper, an independent BVP solver,
exact limits and its own hard cases."""

import math

import mpmath as mp
import numpy as np
import pytest
import scipy.special as sps
from hypothesis import given, strategies as st
from scipy.optimize import brentq

from dynamics import _closed_form as cf
from dynamics import elliptic
from dynamics.equilibrium import (alpha_max, alpha_max_fit, branch_curves, equilibria,
                                  equilibrium_at_rotation, loading_path, restabilization_map,
                                  restabilizes, shape)
from dynamics.params import spring_stiffness_from_q
from tests import elastica_bvp
from tests.tolerances import (ALPHA_MAX_RAD, CARLSON_REL, CLOSED_FORM_VS_BVP, ELLIPTIC_REL,
                              FULL_INSERTION_ABS, MAX_DEFLECTION_LIMIT, PAPER_ALPHA_MAX_DEG,
                              PAPER_MAX_DEFLECTION, PAPER_Q_AT_PEAK, PATH_RESIDUAL_REL)

deg = math.radians


# --------------------------------------------------------------------------- elliptic
def test_carlson_elliptic_integrals_match_mpmath():
    rng = np.random.default_rng(1)
    for _ in range(300):
        phi, k = rng.uniform(1e-3, math.pi / 2), rng.uniform(0, 0.999)
        m = k * k
        assert elliptic.ellip_f(phi, k) == pytest.approx(float(mp.ellipf(phi, m)), rel=ELLIPTIC_REL)
        assert elliptic.ellip_e(phi, k) == pytest.approx(float(mp.ellipe(phi, m)), rel=ELLIPTIC_REL)
        assert elliptic.ellip_k(k) == pytest.approx(float(mp.ellipk(m)), rel=ELLIPTIC_REL)
        assert elliptic.ellip_e_complete(k) == pytest.approx(float(mp.ellipe(m)), rel=ELLIPTIC_REL)
    # the argument where scipy 1.17's ellipeinc jumps (scipy issue #19498)
    phi, m = 0.516508372085995, 0.2170562075121522
    assert elliptic.ellip_e(phi, math.sqrt(m)) == pytest.approx(float(mp.ellipe(phi, m)),
                                                               rel=ELLIPTIC_REL)


def test_carlson_rf_and_rd_to_a_few_ulp_with_the_default_and_the_fast_convergence_tests():
    """R_F and R_D against mpmath's elliprf / elliprd: the default duplication, the fast one
    (one or two duplications fewer: the quasi-static fidelity's fast path) and the fused pair,
    on the kernels' arguments ``(cos^2 psi, Delta, 1)`` (one of them near zero included) and on
    general ones over nine decades."""
    rng = np.random.default_rng(2)
    with mp.workdps(30):
        for i in range(1500):
            if i % 2:
                x, y, z = rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0), 1.0
                if i % 4 == 1:
                    x *= 1e-8
            else:
                x, y, z = 10.0 ** rng.uniform(-8.0, 1.0, 3)
            rf = float(mp.elliprf(x, y, z))
            rd = float(mp.elliprd(x, y, z))
            pair = elliptic.carlson_rf_rd_fast(x, y, z)
            for got, ref in ((elliptic.carlson_rf(x, y, z), rf),
                             (elliptic.carlson_rf_fast(x, y, z), rf), (pair[0], rf),
                             (elliptic.carlson_rd(x, y, z), rd),
                             (elliptic.carlson_rd_fast(x, y, z), rd), (pair[1], rd)):
                assert abs(got - ref) <= CARLSON_REL * ref


def test_addition_theorem_forms_of_D_and_dE():
    """K - F(m) and E - E(m) without cancellation equal the plain differences."""
    for alpha in (0.0, deg(5), deg(40)):
        for theta in (0.05, 0.7, 1.5):
            eta, c, sin_m, cos_m, D, dE = cf.geometry(theta, alpha)
            m2, m = eta**2, math.asin(sin_m)
            assert D == pytest.approx(float(mp.ellipk(m2) - mp.ellipf(m, m2)), rel=1e-13)
            assert dE == pytest.approx(float(mp.ellipe(m2) - mp.ellipe(m, m2)), rel=1e-13)


# --------------------------------------------------------------------------- the paper
def test_paper_alpha_max_values():
    # paper Sec. III.A: alpha_max(0.3) ~ 26.78 deg, alpha_max(0.7) ~ 5.49 deg (two decimals,
    # truncated: the exact values are 26.788 and 5.4994)
    assert alpha_max(0.3).alpha_max_deg == pytest.approx(26.78, abs=PAPER_ALPHA_MAX_DEG)
    assert alpha_max(0.7).alpha_max_deg == pytest.approx(5.49, abs=PAPER_ALPHA_MAX_DEG)


def test_paper_largest_deflection_peaks_near_q_045():
    qs = np.linspace(0.05, 0.95, 91)
    defl = np.array([alpha_max(q).max_deflection for q in qs])
    i = int(np.argmax(defl))
    assert qs[i] == pytest.approx(0.45, abs=PAPER_Q_AT_PEAK)
    assert defl[i] == pytest.approx(0.21, abs=PAPER_MAX_DEFLECTION)
    assert alpha_max(0.45).alpha_max_deg == pytest.approx(16.29, abs=PAPER_ALPHA_MAX_DEG)


def test_paper_fit_is_only_approximate():
    """Eq. (cerchio) is within about a degree of the exact boundary, not better."""
    qs = np.linspace(0.05, 0.95, 19)
    exact = np.array([alpha_max(q).alpha_max for q in qs])
    err = np.degrees(np.abs(alpha_max_fit(qs) - exact))
    assert err.max() < 1.5
    assert err.max() > 0.1  # the fit is not the exact curve: don't test against it


def test_paper_three_equilibria_at_the_example_state():
    """q = 0.7, alpha = 5.49 deg, p = 0.29: theta_l ~ 0.1 pi, ~ pi/3 and a far one ~ 0.64 pi."""
    r = equilibria(0.7, deg(5.49), 0.29, stability=False)
    th = [e.theta_l / math.pi for e in r]
    assert len(th) == 3
    assert th[0] == pytest.approx(0.1, abs=0.002)
    assert th[1] == pytest.approx(1 / 3, abs=0.01)
    assert th[2] == pytest.approx(0.64, abs=0.01)
    assert r.equilibria[2].l_eq < 0  # partly ejected


def test_full_insertion_as_p_tends_to_one_over_cos_alpha():
    for q, a in ((0.3, 20.0), (0.7, 5.0), (0.05, 60.0)):
        path = loading_path(q, deg(a), 500)
        assert path.restabilizes
        assert path.p[-1] == pytest.approx(1 / math.cos(deg(a)), rel=1e-14)
        assert abs(path.theta_l[-1]) < FULL_INSERTION_ABS
        assert abs(path.u2[-1]) < FULL_INSERTION_ABS
        assert abs(1 - path.l_eq[-1]) < FULL_INSERTION_ABS
        assert path.event("full_insertion").index == len(path.p) - 1
        # and the approach is continuous: near the end the deflection is small
        near = path.p > 0.999 / math.cos(deg(a))
        assert np.all(path.u2[near] < 0.02)


def test_restabilization_only_below_q_one():
    for q in (1.0, 1.2, 3.0):
        assert alpha_max(q).alpha_max == 0.0
        assert alpha_max(q).status == 2
        for a in (0.0, 1e-6, deg(1), deg(30), deg(80)):
            assert not restabilizes(q, a)
    for q in (0.05, 0.5, 0.99):
        am = alpha_max(q).alpha_max
        assert am > 0
        assert restabilizes(q, 0.0) and restabilizes(q, 0.5 * am)


# --------------------------------------------------------------------------- alpha_max
def _alpha_max_scipy(q):
    """Independent: scipy's elliptic integrals, bounded minimize_scalar inside, brentq outside."""
    from scipy.optimize import minimize_scalar

    def w(theta, a):
        phi = theta + a
        eta = math.sin(phi / 2)
        m = math.asin(math.sin(a / 2) / eta)
        return math.cos(phi) * (sps.ellipk(eta**2) - sps.ellipkinc(m, eta**2)) ** 2

    def g(a):
        top = math.pi / 2 - a
        r = minimize_scalar(lambda t: -w(t, a), bounds=(1e-9 * top, top * (1 - 1e-9)),
                            method="bounded", options={"xatol": 1e-12 * top})
        return -r.fun - math.pi**2 * q / 4

    return brentq(g, 1e-6, math.pi / 2 - 1e-6, xtol=1e-13)


@pytest.mark.parametrize("q", [0.05, 0.3, 0.45, 0.7, 0.95])
def test_alpha_max_to_1e9_against_independent_solve(q):
    am = alpha_max(q).alpha_max
    assert am == pytest.approx(_alpha_max_scipy(q), abs=ALPHA_MAX_RAD)
    # and it is the boundary of the region
    assert restabilizes(q, am - 10 * ALPHA_MAX_RAD)
    assert not restabilizes(q, am + 10 * ALPHA_MAX_RAD)


def test_alpha_max_tends_to_right_angle_as_q_tends_to_zero():
    a = [alpha_max(q).alpha_max for q in (1e-2, 1e-3, 1e-4)]
    assert a[0] < a[1] < a[2] < math.pi / 2
    assert a[2] > deg(85)


def test_largest_deflection_is_the_limit_from_below():
    for q in (0.3, 0.45, 0.7):
        r = alpha_max(q)
        below = loading_path(q, r.alpha_max * (1 - 1e-9), 4001)
        assert below.restabilizes
        assert below.u2.max() == pytest.approx(r.max_deflection, abs=MAX_DEFLECTION_LIMIT)
        assert below.u2.max() <= r.max_deflection + 1e-12


def test_map_matches_alpha_max_and_restabilizes():
    qs = np.linspace(0.05, 1.2, 12)
    als = np.radians(np.linspace(0, 60, 13))
    m = restabilization_map(qs, als)
    for i, q in enumerate(qs):
        for j, a in enumerate(als):
            assert m.restabilizes[i, j] == restabilizes(q, a)
    assert np.isnan(m.max_deflection[qs >= 1]).all()


# --------------------------------------------------------------------------- vs the BVP
def _check_against_bvp(eq):
    lg = eq.l_eq + 1e-4 * (1 - eq.l_eq)
    kg = eq.exit_curvature * (1 + 1e-4) + 1e-6
    l, kappa0, sol = elastica_bvp.solve(eq.q, eq.alpha, eq.p, lg, kg)
    assert l == pytest.approx(eq.l_eq, abs=CLOSED_FORM_VS_BVP)
    assert kappa0 == pytest.approx(eq.exit_curvature, abs=CLOSED_FORM_VS_BVP * max(1, kappa0))
    x_tip, y_tip = sol.y[2, -1], sol.y[3, -1]
    assert x_tip - 1 == pytest.approx(eq.u1, abs=CLOSED_FORM_VS_BVP)
    assert y_tip == pytest.approx(eq.u2, abs=CLOSED_FORM_VS_BVP)
    assert sol.y[0, -1] == pytest.approx(eq.theta_l, abs=CLOSED_FORM_VS_BVP)
    s = np.linspace(eq.l_eq, 1.0, 17)
    theta, x, y = shape(eq, s)
    th_n, _, x_n, y_n = sol.sol(s)
    np.testing.assert_allclose(theta, th_n, atol=CLOSED_FORM_VS_BVP)
    np.testing.assert_allclose(x, x_n, atol=CLOSED_FORM_VS_BVP)
    np.testing.assert_allclose(y, y_n, atol=CLOSED_FORM_VS_BVP)


@given(q=st.floats(0.05, 5.0), alpha_deg=st.floats(0.0, 60.0), p_frac=st.floats(0.02, 1.3))
def test_closed_form_matches_bvp_at_random_states(q, alpha_deg, p_frac):
    alpha = deg(alpha_deg)
    p = p_frac / math.cos(alpha)
    for eq in equilibria(q, alpha, p, stability=False):
        if eq.theta_l > 0 and eq.theta_l + alpha < math.pi - 1e-3:
            _check_against_bvp(eq)


@pytest.mark.parametrize("q,alpha_deg,p", [
    (0.3, 20.0, 0.3), (0.7, 5.49, 0.29), (1.2, 26.78, 0.4), (0.3, 35.0, 0.55),
    (0.05, 60.0, 1.9), (5.0, 10.0, 0.5), (0.3, 1e-6, 0.9),
])
def test_closed_form_matches_bvp_named_states(q, alpha_deg, p):
    res = equilibria(q, deg(alpha_deg), p, stability=False)
    assert len(res) >= 1
    for eq in res:
        if eq.theta_l > 0:
            _check_against_bvp(eq)


def test_shape_ends_at_the_tip_formulas_and_is_straight_inside():
    eq = equilibria(0.3, deg(20), 0.5, stability=False).equilibria[0]
    th, x, y = shape(eq, [1.0])
    assert x[0] == pytest.approx(1 + eq.u1, abs=1e-13)
    assert y[0] == pytest.approx(eq.u2, abs=1e-13)
    assert th[0] == pytest.approx(eq.theta_l, abs=1e-12)
    th, x, y = shape(eq, np.linspace(-eq.lhat, eq.l_eq, 5))
    np.testing.assert_array_equal(th, 0.0)
    np.testing.assert_array_equal(y, 0.0)
    np.testing.assert_allclose(x, np.linspace(-eq.lhat, eq.l_eq, 5) - eq.l_eq)


# --------------------------------------------------------------------------- root counts
def _count_roots_scipy(q, alpha, p, lhat=0.5, n=40001):
    """Independent count: sign changes of the residual on a very fine grid (scipy), keeping
    the roots with the rod still in the sleeve (``l_eq > -lhat``)."""
    k_hat = spring_stiffness_from_q(q)
    th = np.linspace(1e-9, math.pi - alpha - 1e-9, n)
    eta = np.sin((th + alpha) / 2)
    m = np.arcsin(np.sin(alpha / 2) / eta)
    D = sps.ellipk(eta**2) - sps.ellipkinc(m, eta**2)
    h = np.sqrt(k_hat * p) * (1 - p * np.cos(th + alpha)) - D
    change = np.sign(h[1:]) != np.sign(h[:-1])
    return int(np.sum(change & (p * np.cos(th[1:] + alpha) > -lhat)))


@given(q=st.floats(0.05, 3.0), alpha_deg=st.floats(0.5, 70.0), p_frac=st.floats(0.02, 1.5))
def test_every_equilibrium_is_found(q, alpha_deg, p_frac):
    alpha = deg(alpha_deg)
    p = p_frac / math.cos(alpha)
    found = [e for e in equilibria(q, alpha, p, stability=False) if e.theta_l > 0]
    assert len(found) == _count_roots_scipy(q, alpha, p)


def test_two_close_roots_between_grid_nodes_are_found():
    """Just below a load maximum of the low branch the two roots are 1e-5 rad apart."""
    q, alpha = 0.3, deg(26.9)
    snap = loading_path(q, alpha, 200).event("snap")
    for dp in (1e-6, 1e-9):
        r = equilibria(q, alpha, snap.p - dp, stability=False)
        near = [e.theta_l for e in r if abs(e.theta_l - snap.theta_l) < 0.01]
        assert len(near) == 2
    assert len([e for e in equilibria(q, alpha, snap.p + 1e-6, stability=False)
                if abs(e.theta_l - snap.theta_l) < 0.01]) == 0


# --------------------------------------------------------------------------- paths
def _assert_points_are_equilibria(path):
    k_hat = spring_stiffness_from_q(path.q)
    for th, p in zip(path.theta_l, path.p):
        if th > 0:
            eta, c, sin_m, cos_m, D, dE = cf.geometry(th, path.alpha)
            res = math.sqrt(k_hat * p) * (1 - p * c) - D
            assert abs(res) <= PATH_RESIDUAL_REL * max(D, 1e-3)


@pytest.mark.parametrize("q,alpha_deg", [(0.3, 20), (0.3, 26.78), (0.7, 5.49), (0.45, 9),
                                         (0.05, 80), (0.3, 35), (0.45, 20), (0.3, 26.9),
                                         (1.2, 26.78), (5.0, 10)])
def test_loading_path_is_monotone_and_made_of_equilibria(q, alpha_deg):
    path = loading_path(q, deg(alpha_deg), 400)
    assert path.p[0] == 0.0 and np.all(np.diff(path.p) >= 0)
    assert path.restabilizes == restabilizes(q, deg(alpha_deg))
    _assert_points_are_equilibria(path)
    if path.restabilizes:
        assert path.event("fold") is not None and path.event("ejection") is None
    else:
        ej = path.event("ejection")
        assert ej is not None and path.l_eq[-1] == pytest.approx(-path.lhat, abs=1e-10)


def test_snap_just_above_alpha_max_lands_on_the_same_load():
    q = 0.45
    a = alpha_max(q).alpha_max + deg(0.5)
    path = loading_path(q, a, 600)
    snap = path.event("snap")
    assert snap is not None and snap.theta_l_after > snap.theta_l
    k_hat = spring_stiffness_from_q(q)
    assert cf.branch_loads(snap.theta_l_after, a, k_hat)[0] == pytest.approx(snap.p, rel=1e-12)
    # before the snap the load rises, just after the maximum it falls
    assert cf.branch_loads(snap.theta_l + 1e-3, a, k_hat)[0] < snap.p
    # the deflection jumps at the snap
    i = snap.index
    assert path.u2[i + 1] - path.u2[i] > 0.1


def test_fold_is_where_the_discriminant_vanishes():
    q, a = 0.3, deg(20)
    path = loading_path(q, a, 400)
    fold = path.event("fold")
    k_hat = spring_stiffness_from_q(q)
    assert cf.fold_function(fold.theta_l, a) == pytest.approx(4 * k_hat / 27, rel=1e-12)
    assert fold.theta_l == pytest.approx(path.theta_l.max(), abs=1e-4)


def test_perfect_system_straight_then_bifurcation():
    p = loading_path(0.3, 0.0, 100)
    assert p.restabilizes and np.all(p.theta_l == 0) and p.p[-1] == 1.0
    for q in (1.2, 2.0):
        path = loading_path(q, 0.0, 400)
        b = path.event("bifurcation")
        assert b.p * (1 - b.p) ** 2 == pytest.approx(4 / (27 * q), rel=1e-12)
        assert np.all(path.theta_l[: b.index + 1] == 0)
        assert path.theta_l[-1] > 0
    # subcritical for 1 < q < 27/16: the rod jumps at the bifurcation load
    assert loading_path(1.2, 0.0, 200).event("snap").p == pytest.approx(
        loading_path(1.2, 0.0, 200).event("bifurcation").p)
    assert loading_path(2.0, 0.0, 200).event("snap") is None


# --------------------------------------------------------------------------- hard cases
def test_alpha_tending_to_zero_tends_to_the_perfect_path():
    path = loading_path(0.3, 1e-9, 400)
    assert path.restabilizes and path.u2.max() < 1e-6
    np.testing.assert_allclose(path.l_eq, path.p, atol=1e-6)


def test_alpha_just_below_alpha_max_still_restabilizes():
    q = 0.3
    am = alpha_max(q).alpha_max
    for eps in (1e-6, 1e-10):
        path = loading_path(q, am - eps, 400)
        assert path.restabilizes and path.event("fold") is not None
        assert path.p[-1] == pytest.approx(1 / math.cos(am - eps))


def test_theta_plus_alpha_tending_to_pi():
    """Far-branch equilibria at large loads have theta_l + alpha close to pi."""
    q, a = 0.3, deg(20)
    r = equilibria(q, a, 1.7, lhat=3.0, stability=False)  # long inside part: not ejected
    far = max(r, key=lambda e: e.theta_l)
    assert math.pi - (far.theta_l + a) < 0.01
    _check_against_bvp(far)


def test_small_and_large_q():
    for q in (1e-3, 0.01):
        path = loading_path(q, deg(45), 200)
        assert path.restabilizes
    path = loading_path(20.0, deg(5), 200)
    assert not path.restabilizes and path.event("ejection") is not None


def test_p_near_full_insertion():
    q, a = 0.3, deg(20)
    p = (1 - 1e-9) / math.cos(a)
    r = equilibria(q, a, p, stability=False)
    near = min(r, key=lambda e: e.theta_l)
    assert near.theta_l < 1e-3 and 1 - near.l_eq < 1e-6 and near.branch == "high"


def test_equilibrium_at_rotation_matches_equilibria():
    e = equilibrium_at_rotation(0.7, deg(5.49), 0.1 * math.pi, stability=False)
    r = equilibria(0.7, deg(5.49), e.p, stability=False)
    assert min(abs(x.theta_l - e.theta_l) for x in r) < 1e-12
    with pytest.raises(ValueError, match="theta_l"):
        equilibrium_at_rotation(0.3, deg(20), 0.4, branch="high")  # past the fold


def test_branch_curves_cover_both_roots():
    b = branch_curves(0.3, deg(20), 300)
    ok = np.isfinite(b.p_high)
    assert ok.any() and np.all(b.p_high[ok] >= b.p_low[ok])
    assert np.isnan(b.p_high[np.cos(b.theta_l + deg(20)) <= 0]).all()


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs,name", [
    (dict(q=0.0), "q"), (dict(q=-1.0), "q"), (dict(q=math.nan), "q"), (dict(q=math.inf), "q"),
    (dict(alpha=-0.1), "alpha"), (dict(alpha=math.pi / 2), "alpha"), (dict(alpha=math.nan), "alpha"),
    (dict(p=-0.1), "p"), (dict(p=math.inf), "p"), (dict(lhat=-0.5), "lhat"),
])
def test_bad_input_names_the_parameter(kwargs, name):
    args = dict(q=0.3, alpha=0.3, p=0.3, lhat=0.5)
    args.update(kwargs)
    with pytest.raises(ValueError, match=rf"^{name} = .*allowed"):
        equilibria(**args, stability=False)
    if "p" not in kwargs:
        with pytest.raises(ValueError, match=rf"^{name} = "):
            loading_path(args["q"], args["alpha"], 10, args["lhat"])


def test_bad_input_for_alpha_max_and_path_points():
    with pytest.raises(ValueError, match="^q = "):
        alpha_max(-0.2)
    with pytest.raises(ValueError, match="^n_points = "):
        loading_path(0.3, 0.3, 2)
