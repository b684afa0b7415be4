"""The Ritz model's statics and linearization against the closed form and the vibration oracle.

Judges: the closed-form equilibria of :mod:`dynamics.equilibrium` (paper Eq. cubica,
elasticablade) and the shooting method of :mod:`dynamics.stability` (paper Eq.
sys:vibrations); finite differences of the model's own energy for its derivatives.
Units: ``B = gamma = lbar = 1``; frequencies in ``Omega^2 = (2 pi / T0)^2``.
"""

import math

import numpy as np
import pytest

from dynamics import equilibrium as eqm
from dynamics import model as m
from dynamics import stability as stb
from tests.tolerances import (
    MODEL_AXIAL_BALANCE,
    MODEL_ENERGY_RATE,
    MODEL_FD_REL,
    MODEL_FREQ_REL,
    MODEL_IDENTITY,
    MODEL_STATICS_FLOOR,
    MODEL_STATICS_RATE_PER_TWO_MODES,
    MODEL_STATICS_TIP_N16,
)

ALPHA20 = math.radians(20.0)


def model_equilibrium(model, params, eq):
    """The discrete model's equilibrium next to a closed-form one (projection + Newton)."""
    def theta(xi):
        return eqm.shape(eq, eq.l_eq + xi * (1.0 - eq.l_eq))[0]

    a = m.project_rotation(model, theta)
    res = m.solve_static(model, params, eq.p, eq.alpha, guess=np.r_[eq.l_eq, a])
    assert res.success, res.message
    return res


def closed_form(q, alpha, p):
    res = eqm.equilibria(q, alpha, p, 0.5, stability=False)
    eqs = [e for e in res.equilibria if e.theta_l > 0.0]
    assert eqs
    return eqs


# ----------------------------------------------------------------------------- statics
@pytest.mark.parametrize("p", [0.2, 0.6, 1.0])
def test_statics_converge_spectrally_to_closed_form(p):
    """q = 0.3, alpha = 20 deg: every first-mode equilibrium (stable or not); tip error
    <= 1e-6 at N = 16, and the stated rate (a factor per two modes) until round-off."""
    q = 0.3
    params = m.make_params(q, 0.5)
    for eq in closed_form(q, ALPHA20, p):
        errors = {}
        for N in (2, 4, 6, 8, 10, 12, 16):
            res = model_equilibrium(m.make_model(N), params, eq)
            errors[N] = max(abs(res.u1 - eq.u1), abs(res.u2 - eq.u2), abs(res.l_in - eq.l_eq))
        assert errors[16] <= MODEL_STATICS_TIP_N16, (eq.theta_l, errors)
        for N in (2, 4, 6, 8, 10):
            if errors[N] > MODEL_STATICS_FLOOR * MODEL_STATICS_RATE_PER_TWO_MODES:
                assert errors[N + 2] <= errors[N] / MODEL_STATICS_RATE_PER_TWO_MODES, errors


def test_static_continuation_lands_on_the_loading_path():
    """Without a guess, continuation in p from the unloaded rod follows the path of
    increasing load (the oracle's loading path) through the fold of alpha = 20 deg."""
    q = 0.3
    path = eqm.loading_path(q, ALPHA20, n_points=2000)
    model = m.make_model(12)
    params = m.make_params(q, 0.5)
    for p in (0.1, 0.35, 0.6, 0.9):
        res = m.solve_static(model, params, p, ALPHA20, continuation_steps=80)
        assert res.success
        assert res.u2 == pytest.approx(np.interp(p, path.p, path.u2), abs=1e-4)
        assert res.l_in == pytest.approx(np.interp(p, path.p, path.l_eq), abs=1e-4)


@pytest.mark.parametrize("q, alpha_deg, p", [(0.3, 20.0, 0.2), (0.3, 20.0, 0.6), (0.3, 20.0, 1.0),
                                             (0.7, 5.49, 0.29), (0.3, 35.0, 0.5), (1.2, 10.0, 0.3)])
def test_configurational_force_balance_from_model_state(q, alpha_deg, p):
    """k l_in + M(l_in+)^2 / 2 = P cos(alpha) in every equilibrium of the discrete model
    (N = 24), F_c from the model's own exit moment: it is not imposed anywhere, it comes
    from dV/dl of the mapped potential. Checked in units of ``k lbar`` (the oracle's, where
    the balance reads ``l_in + F_c = p cos(alpha)`` with terms of order one). The balance
    converges like the exit curvature, slower than the tip: for the far equilibria bent to
    theta_l + alpha = 2.8 rad it is 1e-7 at N = 16, 3e-10 at N = 20, 1e-11 at N = 24."""
    alpha = math.radians(alpha_deg)
    model = m.make_model(24)
    params = m.make_params(q, 0.5)
    k_hat = params[0]
    for eq in closed_form(q, alpha, p):
        if eq.l_eq <= -0.5:
            continue
        res = model_equilibrium(model, params, eq)
        M = m.exit_moment(res.state, model)
        Fc = m.configurational_force(res.state, model)
        assert Fc == pytest.approx(0.5 * M * M, rel=MODEL_IDENTITY)
        assert abs(res.l_in + Fc / k_hat - p * math.cos(alpha)) <= MODEL_AXIAL_BALANCE
        assert abs(res.axial_balance) / k_hat <= MODEL_AXIAL_BALANCE
        # and F_c is the closed form's (reported there in units of k lbar)
        assert Fc / k_hat == pytest.approx(eq.F_c, abs=MODEL_AXIAL_BALANCE)


def test_axial_balance_fails_without_the_configurational_force():
    """The balance is not trivially satisfied: F_c is a visible part of it in bent states."""
    model = m.make_model(16)
    params = m.make_params(0.3, 0.5)
    eq = closed_form(0.3, ALPHA20, 0.6)[-1]
    res = model_equilibrium(model, params, eq)
    Fc = m.configurational_force(res.state, model)
    assert Fc > 1e3 * MODEL_AXIAL_BALANCE
    without = abs(params[0] * res.l_in - 0.6 * params[0] * math.cos(ALPHA20))
    assert without > 1e3 * MODEL_AXIAL_BALANCE


# ----------------------------------------------------------------------------- derivatives
def _random_state(N, seed):
    rng = np.random.default_rng(seed)
    q = np.r_[0.25, 0.4 * rng.normal(size=N)]
    u = rng.normal(size=N + 1)
    return q, u


@pytest.mark.parametrize("N", [1, 3, 6])
def test_gradient_and_hessian_are_derivatives_of_the_energy(N):
    model = m.make_model(N)
    params = m.make_params(0.3, 0.5, 0.0)
    work = m.make_work(model)
    q, _ = _random_state(N, N)
    P, alpha = 0.7 * params[0], 0.3
    n = N + 1

    def V(qq):
        e = np.empty(4)
        m.energies(np.r_[qq, np.zeros(n)], P, alpha, params, model, work, e)
        return e[1:].sum()

    def grad(qq):
        g = np.empty(n)
        m.potential_gradient(qq, P, alpha, params, model, work, g)
        return g

    eps = 1e-6
    I = np.eye(n)
    g_fd = np.array([(V(q + eps * I[i]) - V(q - eps * I[i])) / (2 * eps) for i in range(n)])
    K_fd = np.array([(grad(q + eps * I[i]) - grad(q - eps * I[i])) / (2 * eps) for i in range(n)])
    K = np.empty((n, n))
    m.stiffness_matrix(q, P, alpha, params, model, work, K)
    assert np.abs(grad(q) - g_fd).max() <= MODEL_FD_REL * max(1.0, np.abs(g_fd).max())
    assert np.abs(K - K_fd).max() <= MODEL_FD_REL * max(1.0, np.abs(K_fd).max())
    M2, K2 = np.empty((n, n)), np.empty((n, n))
    M = np.empty((n, n))
    m.mass_matrix(q, params, model, work, M)
    m.mass_and_stiffness(q, P, alpha, params, model, work, M2, K2)
    assert np.abs(M2 - M).max() <= MODEL_IDENTITY and np.abs(K2 - K).max() <= MODEL_IDENTITY


@pytest.mark.parametrize("N, c", [(1, 0.0), (3, 0.0), (5, 0.7)])
def test_equations_are_lagrange_equations_of_the_discrete_energy(N, c):
    """res(q, u, z) = M z + (Mdot u - dT/dq) + c M u + grad V with M from T = u.M.u / 2:
    the velocity terms are checked against the Christoffel terms of M by finite
    differences, so the discrete model is exactly Lagrangian (energy conserving)."""
    model = m.make_model(N)
    params = m.make_params(0.3, 0.5, c)
    work = m.make_work(model)
    q, u = _random_state(N, 10 + N)
    n = N + 1
    P, alpha = 0.5 * params[0], 0.3
    z = np.random.default_rng(0).normal(size=n)
    r0, r1, g = np.empty(n), np.empty(n), np.empty(n)
    m.residual(q, u, np.zeros(n), P, alpha, params, model, work, r0)
    m.residual(q, u, z, P, alpha, params, model, work, r1)
    m.potential_gradient(q, P, alpha, params, model, work, g)

    def Mf(qq):
        M = np.empty((n, n))
        m.mass_matrix(qq, params, model, work, M)
        return M

    M = Mf(q)
    e = np.empty(4)
    m.energies(np.r_[q, u], P, alpha, params, model, work, e)
    assert e[0] == pytest.approx(0.5 * u @ M @ u, rel=MODEL_IDENTITY)
    assert np.abs(r1 - r0 - M @ z).max() <= MODEL_IDENTITY * max(1.0, np.abs(M @ z).max())
    eps = 1e-6
    I = np.eye(n)
    dM = [(Mf(q + eps * I[k]) - Mf(q - eps * I[k])) / (2 * eps) for k in range(n)]
    Mdot = sum(dM[k] * u[k] for k in range(n))
    h = Mdot @ u - 0.5 * np.array([u @ dM[i] @ u for i in range(n)])
    expected = h + c * M @ u + g
    assert np.abs(r0 - expected).max() <= MODEL_FD_REL * max(1.0, np.abs(expected).max())


@pytest.mark.parametrize("c", [0.0, 0.4])
def test_energy_rate_along_the_equations(c):
    """dE/dt = -2 c T at constant load (central differences along the vector field)."""
    N = 4
    model = m.make_model(N)
    params = m.make_params(0.3, 0.5, c)
    work = m.make_work(model)
    q, u = _random_state(N, 3)
    st = np.r_[q, u]
    P, alpha = 0.6 * params[0], 0.25
    f = np.empty(st.size)
    assert m.acceleration(st, P, alpha, params, model, work, f)

    def E(s):
        e = np.empty(4)
        m.energies(s, P, alpha, params, model, work, e)
        return e.sum(), e[0]

    eps = 1e-6
    dE = (E(st + eps * f)[0] - E(st - eps * f)[0]) / (2 * eps)
    T = E(st)[1]
    assert dE == pytest.approx(-2.0 * c * T, abs=MODEL_ENERGY_RATE * max(1.0, T))


# ----------------------------------------------------------------------------- linearization
CASES = [(0.3, 20.0, 0.6), (0.7, 5.49, 0.29), (0.3, 20.0, 0.2)]


@pytest.mark.parametrize("q, alpha_deg, p", CASES)
@pytest.mark.parametrize("lhat", [0.2, 0.5, 2.0])
def test_linearized_frequencies_match_the_vibration_oracle(q, alpha_deg, p, lhat):
    """Three lowest omega^2 of the N = 16 model about the closed-form equilibria, against
    the paper's shooting method, several lhat; the cases include unstable equilibria."""
    alpha = math.radians(alpha_deg)
    model = m.make_model(16)
    params = m.make_params(q, lhat)
    seen_unstable = False
    for eq in closed_form(q, alpha, p):
        if eq.l_eq <= -lhat:
            continue
        vib = stb.vibration_frequencies(q, alpha, p, eq.l_eq, eq.exit_curvature, lhat, 3)
        res = model_equilibrium(model, params, eq)
        lin = m.linearize(model, res.state, params, p, alpha)
        ref = np.array(vib.omega2)
        assert np.all(np.abs(lin.omega2[:3] - ref) <= MODEL_FREQ_REL * np.abs(ref)), (
            eq, lin.omega2[:3], ref)
        seen_unstable |= ref[0] < 0
    if (q, alpha_deg, p) != (0.3, 20.0, 0.2):
        assert seen_unstable      # the second equilibrium there is unstable (omega_1^2 < 0)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs", [dict(n_modes=0), dict(n_modes=65), dict(n_modes=2.5),
                                    dict(n_modes=4, n_quad=3), dict(n_modes=4, substep_scale=0.0),
                                    dict(n_modes=4, min_outside_length=-1.0),
                                    dict(n_modes=4, newton_tol=float("nan"))])
def test_make_model_rejects_bad_input(kwargs):
    with pytest.raises(ValueError, match="allowed"):
        m.make_model(**kwargs)


@pytest.mark.parametrize("args", [(0.0, 0.5, 0.0), (-1.0, 0.5, 0.0), (float("nan"), 0.5, 0.0),
                                  (0.3, -0.1, 0.0), (0.3, 0.5, -0.01), (0.3, float("inf"), 0.0)])
def test_make_params_rejects_bad_input(args):
    with pytest.raises(ValueError, match="allowed"):
        m.make_params(*args)


def test_static_and_linearization_reject_bad_input():
    model = m.make_model(4)
    params = m.make_params(0.3)
    with pytest.raises(ValueError, match="p"):
        m.solve_static(model, params, -0.1, 0.3)
    with pytest.raises(ValueError, match="alpha"):
        m.solve_static(model, params, 0.1, math.pi / 2)
    with pytest.raises(ValueError, match="params"):
        m.solve_static(model, np.array([1.0, 2.0]), 0.1, 0.3)
    with pytest.raises(ValueError, match="state"):
        m.linearize(model, np.zeros(3), params, 0.1, 0.3)
    bad = np.zeros(10)
    bad[0] = -0.6   # beyond ejection for lhat = 0.5
    with pytest.raises(ValueError, match="l_in"):
        m.linearize(model, bad, params, 0.1, 0.3)
    bad[0] = float("nan")
    with pytest.raises(ValueError, match="NaN"):
        m.linearize(model, bad, params, 0.1, 0.3)
