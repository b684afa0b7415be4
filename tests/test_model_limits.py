"""Exact limits and hard cases of the Ritz model; the kernel's events and failure modes.

- The straight rod (alpha = 0, q < 1): pure axial motion of a spring-mass system of mass
  ``gamma (lbar + lhat)``, frequency ``sqrt(k / (1 + lhat))``.
- A very stiff spring at p = 0: the cantilever, ``beta L = 1.8751, 4.6941``.
- The perfect system with q > 1 buckles where ``p (1 - p)^2 = 4 / (27 q)``.
- Hard scenes run to their end or to a named event, never NaN.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from dynamics import integrators as ig
from dynamics import model as m
from dynamics import simulation as sim
from dynamics.equilibrium import alpha_max
from tests.tolerances import (
    MODEL_AXIAL_FREQ_REL,
    MODEL_AXIAL_MOTION,
    MODEL_BIFURCATION_P,
    MODEL_BUCKLING_DELAY_P,
    MODEL_CANTILEVER_REL,
    MODEL_STRAIGHT_ABS,
)

ALPHA20 = math.radians(20.0)
#: clamped-free roots of 1 + cos(b) cosh(b) = 0
BETA = (1.8751040687, 4.6940911330)


# ----------------------------------------------------------------------------- exact limits
@pytest.mark.parametrize("q", [0.3, 0.9])
@pytest.mark.parametrize("lhat", [0.0, 0.5, 2.0])
@pytest.mark.parametrize("p", [0.0, 0.3, 0.8])
def test_straight_rod_axial_frequency(q, lhat, p):
    """alpha = 0, q < 1: the equilibrium is straight at l_in = p and its axial frequency is
    the spring-mass value sqrt(k / (gamma (lbar + lhat)))."""
    model = m.make_model(8)
    params = m.make_params(q, lhat)
    res = m.solve_static(model, params, p, 0.0)
    assert res.success
    assert np.abs(res.state[1:]).max() <= MODEL_STRAIGHT_ABS
    assert res.l_in == pytest.approx(p, abs=MODEL_STRAIGHT_ABS)
    lin = m.linearize(model, res.state, params, p, 0.0)
    k_hat = params[0]
    axial = k_hat / (1.0 + lhat) / m.OMEGA_UNIT ** 2
    # the axial mode is the eigenvector along l; it is the closest eigenvalue to the formula
    j = np.argmax(np.abs(lin.modes[0]))
    assert lin.omega2[j] == pytest.approx(axial, rel=MODEL_AXIAL_FREQ_REL)


def test_straight_rod_moves_axially_as_a_spring_mass_system():
    """A step load at alpha = 0 (q = 0.3 < 1): the rod stays straight (a = 0 exactly) and
    l_in(t) = p (1 - cos(omega t)) with omega^2 = k / (1 + lhat), no damping."""
    q, lhat, p = 0.3, 0.5, 0.4
    res = sim.simulate(q, 0.0, lhat, 0.0, p=p, t_end=60.0, dt=0.025, n_modes=4)
    assert res.status == 0
    assert np.abs(res.state[:, 1:5]).max() <= MODEL_STRAIGHT_ABS
    assert np.abs(res.u2).max() <= MODEL_STRAIGHT_ABS
    omega = math.sqrt(m.make_params(q, lhat)[0] / (1.0 + lhat))
    assert np.abs(res.l_in - p * (1.0 - np.cos(omega * res.t))).max() <= MODEL_AXIAL_MOTION


def test_cantilever_limit_with_a_very_stiff_spring():
    """q = 1e4 (the spring locks the sleeve), p = 0: the two lowest omega^2 are the
    clamped-free beta^4 B / (gamma L^4), L = lbar, beta L = 1.8751, 4.6941."""
    model = m.make_model(16)
    params = m.make_params(1e4, 0.5)
    lin = m.linearize(model, np.zeros(m.state_size(16)), params, 0.0, ALPHA20)
    expected = np.array(BETA) ** 4 / m.OMEGA_UNIT ** 2
    assert lin.omega2[:2] == pytest.approx(expected, rel=MODEL_CANTILEVER_REL)
    # the axial (spring-mass) mode k / (1 + lhat) is far above them, decoupled
    j = np.argmax(np.abs(lin.modes[0]))
    axial = params[0] / 1.5 / m.OMEGA_UNIT ** 2
    assert lin.omega2[j] == pytest.approx(axial, rel=MODEL_CANTILEVER_REL)
    assert lin.omega2[j] > 100 * expected[1]


def test_perfect_system_bifurcation_load():
    """alpha = 0, q = 1.2: omega_1^2 of the straight rod vanishes at the closed-form
    bifurcation p (1 - p)^2 = 4 / (27 q) (Euler load of the outside part, pi^2/(4 L^2))."""
    q = 1.2
    p_b = brentq(lambda p: p * (1 - p) ** 2 - 4.0 / (27.0 * q), 0.0, 1.0 / 3.0)
    model = m.make_model(16)
    params = m.make_params(q, 0.5)

    def w1(p):
        st = np.zeros(m.state_size(16))
        st[0] = p
        return m.linearize(model, st, params, p, 0.0).omega2[0]

    assert w1(0.9 * p_b) > 0 > w1(1.1 * p_b)
    p_zero = brentq(w1, 0.9 * p_b, 1.1 * p_b, xtol=1e-14)
    assert p_zero == pytest.approx(p_b, abs=MODEL_BIFURCATION_P)


@pytest.mark.parametrize("q", [1.2, 0.9])
def test_seeded_perfect_system_buckles_near_the_bifurcation_load(q):
    """alpha = 0 with a seeded imperfection a_1 = 1e-6 and a slow damped ramp: for q = 1.2
    the rod stays straight until p_b and buckles soon after it; for q = 0.9 < 1 (no
    bifurcation) it stays straight all the way."""
    N = 4
    y0 = np.zeros(m.state_size(N))
    y0[1] = 1e-6
    res = sim.simulate(q, 0.0, 0.5, 0.2, p=sim.ramp(0.4, 400.0), t_end=400.0, dt=0.1,
                       n_modes=N, initial_state=y0)
    assert res.status == 0 and np.all(np.isfinite(res.state))
    if q == 0.9:
        assert np.abs(res.u2).max() < 1e-5
        return
    p_b = brentq(lambda p: p * (1 - p) ** 2 - 4.0 / (27.0 * q), 0.0, 1.0 / 3.0)
    assert np.abs(res.u2[res.p <= p_b]).max() < 1e-5
    p_onset = res.p[np.argmax(np.abs(res.u2) > 1e-2)]
    assert p_b < p_onset <= p_b + MODEL_BUCKLING_DELAY_P
    assert np.abs(res.u2[-1]) > 0.1          # and it does not come back (q > 1)


# ----------------------------------------------------------------------------- hard cases
def _no_nan(res):
    for name in ("state", "l_in", "u1", "u2", "theta_tip", "F_c", "kinetic", "potential"):
        assert np.all(np.isfinite(getattr(res, name))), name
    assert res.success, res.message


def test_hard_step_load_at_rest():
    """A step p = 0.9 on the rod at rest (q = 0.3, alpha = 20 deg): the overshoot pulls the
    rod out of the sleeve, a named event."""
    res = sim.simulate(0.3, ALPHA20, 0.5, 0.0, p=0.9, t_end=20.0)
    _no_nan(res)
    assert res.status == 2 and res.events[0].kind == "ejected"
    assert res.l_in[-1] <= -0.5


def test_hard_ramp_to_full_insertion():
    """p ramped past 1/cos(alpha): the full-insertion event, at the load where the outside
    length reaches the threshold."""
    res = sim.simulate(0.3, ALPHA20, 0.5, 0.5, p=sim.ramp(1.2 / math.cos(ALPHA20), 40.0),
                       t_end=60.0)
    _no_nan(res)
    assert res.status == 1 and res.events[0].kind == "fully_inserted"
    outside_length = 1.0 - res.l_in[-1]
    assert outside_length <= m.DEFAULT_SETTINGS["min_outside_length"]
    assert res.p[-1] < 1.0 / math.cos(ALPHA20)       # reached before the closed form's limit


def test_hard_alpha_beyond_alpha_max_is_ejected():
    q = 0.3
    alpha = alpha_max(q).alpha_max + math.radians(5.0)
    res = sim.simulate(q, alpha, 0.5, 0.5, p=sim.ramp(1.0, 100.0), t_end=100.0)
    _no_nan(res)
    assert res.status == 2 and res.events[0].kind == "ejected"


@pytest.mark.parametrize("q", [0.05, 5.0])
def test_hard_extreme_stiffness_ratios(q):
    """q = 0.05 (soft spring: the outside part gets very short, L = 0.06) and q = 5 (stiff
    spring: the rod bends far and is pulled out)."""
    res = sim.simulate(q, ALPHA20, 0.5, 0.3, p=sim.ramp(1.0, 20.0), t_end=25.0)
    _no_nan(res)
    assert res.status in (0, 1, 2)
    if q == 0.05:
        assert res.status == 0 and 1.0 - res.l_in[-1] < 0.1
    else:
        assert res.status == 2


def test_hard_tip_rotation_near_pi():
    """alpha = 60 deg, a long inside part (lhat = 5): the load pulls the rod out and turns
    its tip until theta + alpha reaches pi (the rod along the load)."""
    res = sim.simulate(0.3, math.radians(60.0), 5.0, 0.5, p=sim.ramp(3.0, 60.0), t_end=60.0,
                       n_modes=8)
    _no_nan(res)
    assert res.status == 0
    assert np.max(res.theta_tip + res.alpha) > math.pi - 0.01


# ----------------------------------------------------------------------------- kernel events
def _kernel(N=3, **settings):
    model = m.make_model(N, **settings)
    return model, m.make_params(0.3, 0.5, 0.0), m.make_work(model)


def test_kernel_events_at_the_edges():
    model, params, work = _kernel()
    y = np.zeros(8)
    y[0] = -0.5
    assert ig.step_rod(y, 0.1, 0.1, 0.2, 0.2, params, 0.05, model, work) == ig.STATUS_EJECTED
    y[0] = 1.0 - 0.5 * m.DEFAULT_SETTINGS["min_outside_length"]
    assert ig.step_rod(y, 0.1, 0.1, 0.2, 0.2, params, 0.05, model, work) == ig.STATUS_FULLY_INSERTED
    for status in (ig.STATUS_OK, ig.STATUS_FULLY_INSERTED, ig.STATUS_EJECTED, ig.STATUS_DIVERGED,
                   ig.STATUS_SOLVE_FAILED, ig.STATUS_INVALID_INPUT):
        assert ig.status_message(status) == ig.STATUS_MESSAGES[status]


@pytest.mark.parametrize("bad", ["dt0", "dtnan", "alpha", "pnan", "statenan", "k0", "c<0"])
def test_kernel_rejects_invalid_input_without_touching_the_state(bad):
    model, params, work = _kernel()
    y = np.zeros(8)
    y[1] = 0.01
    args = dict(p0=0.1, p1=0.2, a0=0.2, a1=0.2, dt=0.05)
    prm = params.copy()
    if bad == "dt0":
        args["dt"] = 0.0
    elif bad == "dtnan":
        args["dt"] = float("nan")
    elif bad == "alpha":
        args["a1"] = math.pi / 2
    elif bad == "pnan":
        args["p1"] = float("nan")
    elif bad == "statenan":
        y[3] = float("nan")
    elif bad == "k0":
        prm[0] = 0.0
    elif bad == "c<0":
        prm[2] = -1.0
    before = y.copy()
    st = ig.step_rod(y, args["p0"], args["p1"], args["a0"], args["a1"], prm, args["dt"], model,
                     work)
    assert st == ig.STATUS_INVALID_INPUT
    assert np.array_equal(y, before, equal_nan=True)


def test_kernel_reports_divergence_and_keeps_a_finite_state():
    """An absurd velocity (kinetic energy far above any the loads can supply)."""
    model, params, work = _kernel()
    y = np.zeros(8)
    y[5] = 1e4
    before = y.copy()
    assert ig.step_rod(y, 0.1, 0.1, 0.2, 0.2, params, 0.05, model, work) == ig.STATUS_DIVERGED
    assert np.array_equal(y, before)


def test_kernel_reports_a_failed_solve_and_restores_the_state():
    """One Newton sweep allowed and no halvings: the implicit solve cannot converge."""
    model, params, work = _kernel(max_newton=1, max_halvings=0, newton_tol=1e-14)
    y = np.zeros(8)
    y[5] = 1.0
    before = y.copy()
    assert ig.step_rod(y, 0.5, 0.5, 0.2, 0.2, params, 0.05, model, work) == ig.STATUS_SOLVE_FAILED
    assert np.array_equal(y, before)


def test_reference_integrator_reports_the_ejection_event():
    res = sim.simulate(0.3, ALPHA20, 0.5, 0.0, p=0.9, t_end=3.0, n_modes=3, method="reference",
                       rtol=1e-8, atol=1e-10)
    assert res.status == 2 and res.events[0].kind == "ejected"
    assert res.l_in[-1] == pytest.approx(-0.5, abs=1e-9)
    env = sim.simulate(0.3, ALPHA20, 0.5, 0.0, p=0.9, t_end=3.0, n_modes=3,
                       settings=dict(substep_scale=0.001))
    assert env.events[0].t == pytest.approx(res.events[0].t, abs=2e-3)
