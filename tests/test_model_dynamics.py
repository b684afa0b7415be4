"""Dynamics of the Ritz model: independent FE trajectories, scipy's solve_ivp, energy,
slow loading along the oracle's path, the kernels' contracts (batch, rollout, determinism)
and the ``rodsleeve simulate`` command.

Units: ``B = gamma = lbar = 1``, time in ``T0``; scenes use q = 0.3, alpha = 20 deg,
lhat = 0.5 unless stated.
"""

import argparse
import json
import math
import os
import shutil
import subprocess

import numpy as np
import pytest

from dynamics import equilibrium as eqm
from dynamics import integrators as ig
from dynamics import model as m
from dynamics import simulation as sim
from dynamics.cli_simulate import CSV_COLUMNS, add_simulate_parser, run_simulate
from tests.tolerances import (
    MODEL_DRIFT_ENV,
    MODEL_DRIFT_REFERENCE,
    MODEL_ENV_STANDARD_TIP,
    MODEL_FE_RAMP,
    MODEL_FE_STEP,
    MODEL_GAUSS_VS_IVP,
    MODEL_POWER_BALANCE,
    MODEL_SLOW_RAMP,
)

ALPHA20 = math.radians(20.0)
#: settings of a converged run of the Gauss integrator (substeps of 5e-4 L^2 at most)
TIGHT = dict(substep_scale=0.0005, newton_tol=1e-13)


# ----------------------------------------------------------------------------- FE reference
def _load(data_dir, name):
    d = np.loadtxt(data_dir / name, delimiter=",", skiprows=1)
    return d[d[:, 0] <= 5.0 + 1e-9]


@pytest.mark.parametrize("scene", ["step", "ramp"])
def test_matches_the_independent_fe_trajectories(data_dir, scene):
    """The ALE finite-element trajectories of tests/data (t <= 5 T0), against the model at
    N = 12 integrated to convergence, per column l_in / x_tip / y_tip."""
    if scene == "step":
        d = _load(data_dir, "step_q0.3_a20_lhat0.5_p0.3_undamped_dt2.5e-4.csv")
        p, c, tol = 0.3, 0.0, MODEL_FE_STEP
    else:
        d = _load(data_dir, "ramp_q0.3_a20_lhat0.5_T5_p0.9_c0.05_dt2.5e-4.csv")
        p, c, tol = sim.ramp(0.9, 5.0), 0.05, MODEL_FE_RAMP
    res = sim.simulate(0.3, ALPHA20, 0.5, c, p=p, t_end=5.0, dt=0.005, n_modes=12, settings=TIGHT)
    assert res.status == 0
    every = 2   # the FE data are every 0.01
    ours = np.column_stack([res.l_in, res.u1 + 1.0, res.u2])[::every]
    assert np.allclose(res.t[::every], d[:, 0])
    assert np.allclose(res.p[::every], d[:, 1], atol=1e-12)
    err = np.abs(ours - d[:, 2:5]).max(axis=0)
    assert np.all(err <= np.array(tol)), err


# ----------------------------------------------------------------------------- integrators
def test_gauss_integrator_converges_to_solve_ivp():
    """The env integrator at tight settings and scipy's DOP853 on the same equations
    agree on a fast damped ramp (N = 4, t <= 2 T0)."""
    kw = dict(p=sim.ramp(0.9, 2.0), t_end=2.0, dt=0.01, n_modes=4)
    a = sim.simulate(0.3, ALPHA20, 0.5, 0.05, settings=TIGHT, **kw)
    b = sim.simulate(0.3, ALPHA20, 0.5, 0.05, method="reference", rtol=1e-11, atol=1e-12,
                     breakpoints=[2.0], **kw)
    assert a.status == b.status == 0
    for name in ("l_in", "u1", "u2", "theta_tip"):
        assert np.abs(getattr(a, name) - getattr(b, name)).max() <= MODEL_GAUSS_VS_IVP, name


def test_env_integrator_defaults_meet_the_standard_scene_accuracy():
    """The standard scene (c = 0.05, p 0 -> 0.9 over 20 T0, dt = 0.05) at the env
    integrator's defaults (error control at tol 1e-3, N chosen by the modal estimate) against
    the converged model (N = 16): tip error <= 1e-3."""
    kw = dict(p=sim.ramp(0.9, 20.0), t_end=20.0, dt=0.05)
    ref = sim.simulate(0.3, ALPHA20, 0.5, 0.05, n_modes=16,
                       settings=dict(substep_scale=0.002, newton_tol=1e-12), **kw)
    env = sim.simulate(0.3, ALPHA20, 0.5, 0.05, **kw)
    assert env.tol == sim.DEFAULT_TOL and env.modes_tried[0] == sim.MODES_START
    tip = max(np.abs(env.u1 - ref.u1).max(), np.abs(env.u2 - ref.u2).max())
    assert tip <= MODEL_ENV_STANDARD_TIP


def _hold_scene(n_modes, method, **kw):
    """Ramp to p = 0.3 over 2 T0, then 100 fundamental periods at constant load, c = 0."""
    q, p = 0.3, 0.3
    model = m.make_model(n_modes)
    params = m.make_params(q, 0.5)
    eq = m.solve_static(model, params, p, ALPHA20)
    period = 1.0 / math.sqrt(m.linearize(model, eq.state, params, p, ALPHA20).omega2[0])
    first = sim.simulate(q, ALPHA20, 0.5, 0.0, p=sim.ramp(p, 2.0), t_end=2.0, dt=0.05,
                         n_modes=n_modes, method=method, breakpoints=[2.0], **kw)
    hold = sim.simulate(q, ALPHA20, 0.5, 0.0, p=p, t_end=100.0 * period, n_modes=n_modes,
                        method=method, initial_state=first.state[-1],
                        dt=1.0 if method == "reference" else 0.05, **kw)
    assert hold.status == 0
    E = hold.kinetic + hold.potential
    motion = E[0] - _energies(model, params, eq.state, p).sum()
    assert motion > 1e-2 * abs(E[0])     # a real vibration, not a state at rest
    return np.abs(E - E[0]).max() / abs(E[0])


def _energies(model, params, state, p):
    e = np.empty(4)
    m.energies(state, p * params[0], ALPHA20, params, model, m.make_work(model), e)
    return e


def test_energy_drift_reference_integrator():
    """DOP853 (rtol 1e-9) on the N = 2 model: relative drift <= 1e-8 over 100 periods."""
    drift = _hold_scene(2, "reference", rtol=1e-9, atol=1e-10)
    assert drift <= MODEL_DRIFT_REFERENCE


def test_energy_drift_env_integrator_defaults():
    """The env integrator at its defaults (N = 3, dt = 0.05): relative drift <= 1e-4."""
    drift = _hold_scene(sim.DEFAULT_MODES_ENV, "env")
    assert drift <= MODEL_DRIFT_ENV


@pytest.mark.parametrize("turning", [False, True])
def test_power_balance_with_damping_and_a_turning_load(turning):
    """E(t) - E(0) equals the work of the varying load and of the damping (-2 c T): the
    load's direction enters the energy through alpha(t) only (sleeve frame not
    accelerated)."""
    alpha = (lambda t: ALPHA20 + 0.1 * math.sin(0.7 * t)) if turning else ALPHA20
    res = sim.simulate(0.3, alpha, 0.5, 0.2, p=sim.ramp(0.5, 3.0), t_end=8.0, dt=0.01,
                       n_modes=4, settings=dict(substep_scale=0.05))
    assert res.status == 0
    E = res.kinetic + res.potential
    assert np.ptp(E) > 0.1        # the energy does change, by the work done
    assert res.energy_drift <= MODEL_POWER_BALANCE


# ----------------------------------------------------------------------------- slow loading
def _arclength_ramp(path, p_end, T):
    """p(t) moving along the oracle path at a smooth (smoothstep) rate in arc length of
    (p, u2, l_eq): the tracking lag c v / omega_1^2 stays bounded where the path is soft."""
    k = path.p <= p_end
    P, U, L = path.p[k], path.u2[k], path.l_eq[k]
    s = np.concatenate([[0.0], np.cumsum(np.sqrt(np.diff(P) ** 2 + np.diff(U) ** 2
                                                 + np.diff(L) ** 2))])
    s /= s[-1]
    rate = (P[-1] - P[-2]) / (s[-1] - s[-2])

    def p_of_t(t):
        tau = t / T
        if tau >= 1.0:       # past the end: keep loading at the last rate (to the event)
            return float(P[-1] + rate * (tau - 1.0) * 0.05)
        return float(np.interp(3 * tau ** 2 - 2 * tau ** 3, s, P))
    return p_of_t


@pytest.mark.parametrize("alpha_deg", [20.0, 35.0])
def test_slow_damped_loading_follows_the_oracle_path(alpha_deg):
    """p from 0 to 0.98 / cos(alpha) (alpha = 20 deg: restabilizes) or to the ejection
    (alpha = 35 deg > alpha_max: followed until the ejection event), c = 0.05, T = 1000 T0,
    N = 6 (N = 3 carries a static error of ~1e-3 at the rotations near 2 rad reached before
    the ejection): u2 and l_in on the oracle's loading path to 1e-3."""
    q = 0.3
    alpha = math.radians(alpha_deg)
    path = eqm.loading_path(q, alpha, n_points=20000, lhat=0.5)
    p_end = 0.98 / math.cos(alpha)
    T = 1000.0
    t_end = T if alpha_deg == 20.0 else 2.0 * T
    res = sim.simulate(q, alpha, 0.5, 0.05, p=_arclength_ramp(path, p_end, T), t_end=t_end,
                       dt=0.2, n_modes=6)
    if alpha_deg == 20.0:
        assert res.status == 0 and res.p[-1] == pytest.approx(p_end, abs=1e-3)
        assert abs(res.u2).max() > 0.05          # the deflection grew, then restabilized
        assert abs(res.u2[-1]) < 0.01
    else:
        assert path.events[-1].kind == "ejection"
        assert res.status == 2 and res.events[0].kind == "ejected"
        assert res.p[-1] == pytest.approx(path.events[-1].p, abs=1e-2)
    sel = res.p <= path.p.max()
    u2 = np.interp(res.p[sel], path.p, path.u2)
    l_eq = np.interp(res.p[sel], path.p, path.l_eq)
    assert np.abs(res.u2[sel] - u2).max() <= MODEL_SLOW_RAMP
    assert np.abs(res.l_in[sel] - l_eq).max() <= MODEL_SLOW_RAMP


# ----------------------------------------------------------------------------- kernel contracts
def test_batch_kernel_equals_the_single_rod_kernel():
    """step_batch (prange over step_rod) gives bit-identical results to step_rod, for rods
    with different parameters and controls."""
    model = m.make_model(4)
    B = 6
    rng = np.random.default_rng(1)
    params = np.array([m.make_params(q, lh, c) for q, lh, c in
                       zip(rng.uniform(0.2, 1.0, B), rng.uniform(0.2, 1.0, B),
                           rng.uniform(0.0, 0.2, B))])
    states = np.zeros((B, m.state_size(4)))
    work = m.make_work(model, B)
    single = states.copy()
    w1 = m.make_work(model)
    status = np.zeros(B, dtype=np.int64)
    for k in range(30):
        controls = np.column_stack([0.005 * k * np.ones(B), 0.005 * (k + 1) * np.ones(B),
                                    np.full(B, 0.3), np.full(B, 0.3 + 0.001 * k)])
        ig.step_batch(states, controls, params, 0.05, status, model, work)
        for b in range(B):
            s = ig.step_rod(single[b], *controls[b], params[b], 0.05, model, w1)
            assert s == status[b] == 0
    assert np.array_equal(states, single)


def test_the_error_estimates_tip_from_the_energies_is_tip_position_bit_for_bit():
    """The error control's position estimate takes the tips from ``_energies_arrays`` (which
    forms the same sums for the load's potential) instead of calling ``tip_position`` on the
    same states: the same numbers to the last bit, on random states of N = 3 and 6, and the
    energies are those of ``energies`` (the goldens of tests/test_golden_*.py check that the
    integrator's rollouts did not move)."""
    from dynamics.model_outputs import _energies_arrays
    from dynamics.model_residual import _node_rows

    rng = np.random.default_rng(7)
    for N in (3, 6):
        model = m.make_model(N)
        work = m.make_work(model)
        nw = _node_rows(work, model.phi.shape[1])
        n = N + 1
        for _ in range(50):
            state = np.concatenate([[rng.uniform(-0.4, 0.9)], rng.normal(0, 0.3, N),
                                    rng.normal(0, 1.0, n)])
            P, alpha = rng.uniform(0, 2), rng.uniform(0, 1.5)
            params = m.make_params(rng.uniform(0.1, 1), rng.uniform(0, 2), rng.uniform(0, 0.3))
            en, tip = np.zeros(4), np.zeros(2)
            m.energies(state, P, alpha, params, model, work, en)
            m.tip_position(state, model, work, tip)
            en2 = np.zeros(4)
            tip2 = _energies_arrays(state, P, alpha, params, model.xi, model.weights,
                                    model.integ, model.phi, nw, en2)
            assert np.array_equal(en2, en)
            assert tip2 == (tip[0], tip[1])


def test_simulate_outputs_are_the_per_state_kernels_bit_for_bit():
    """``simulate`` derives its outputs with one compiled loop over the states
    (``output_rows``) instead of four Python calls per state: the same numbers to the last bit
    as ``tip_position``, ``energies``, ``exit_moment`` and ``tip_rotation`` on each state, with
    the configurational force ``M^2 / (2 k_hat)`` and the turning load's ``-x sin a - y cos a``
    formed as before; and an event row carries the controls at the event time."""
    from dynamics.model_outputs import OUTPUT_COLUMNS, output_rows

    rng = np.random.default_rng(11)
    for N in (3, 6):
        model = m.make_model(N)
        work = m.make_work(model)
        n = N + 1
        K = 40
        states = np.column_stack([rng.uniform(-0.4, 0.9, K), rng.normal(0, 0.3, (K, N)),
                                  rng.normal(0, 1.0, (K, n))])
        p, alpha = rng.uniform(0, 2, K), rng.uniform(0, 1.5, K)
        params = m.make_params(0.37, 0.8, 0.05)
        out = np.empty((K, len(OUTPUT_COLUMNS)))
        output_rows(states, p, alpha, params, model, work, out)
        tip, en = np.zeros(2), np.zeros(4)
        for i in range(K):
            s = states[i]
            m.tip_position(s, model, work, tip)
            m.energies(s, p[i] * params[0], alpha[i], params, model, work, en)
            mom = m.exit_moment(s, model)
            expected = [s[0], tip[0] - 1.0, tip[1], m.tip_rotation(s, model),
                        0.5 * mom * mom / params[0], mom, en[0], en[1] + en[2] + en[3],
                        -tip[0] * math.sin(alpha[i]) - tip[1] * math.cos(alpha[i])]
            assert out[i].tolist() == expected
    # an ejection inside an env step: the last row is at the event time, with its controls
    load = sim.ramp(0.9, 20.0)
    r = sim.simulate(0.3, math.radians(35), 0.5, 0.05, p=load, t_end=20.0, n_modes=4)
    assert r.events and r.events[0].kind == "ejected"
    assert r.p.tolist() == [load(t) for t in r.t]
    assert r.alpha[-1] == math.radians(35)


def test_rollout_and_determinism():
    model = m.make_model(4)
    params = m.make_params(0.3, 0.5, 0.05)
    ctl = np.array([[0.9 * i / 40, 0.9 * (i + 1) / 40, ALPHA20, ALPHA20] for i in range(40)])
    out = np.zeros((41, 10))
    info = np.zeros(3)
    y = np.zeros(10)
    st, k = ig.rollout(y, ctl, params, 0.05, model, m.make_work(model), out, info)
    assert st == 0 and k == 40
    y2 = np.zeros(10)
    w = m.make_work(model)
    for i in range(40):
        assert ig.step_rod(y2, *ctl[i], params, 0.05, model, w) == 0
        assert np.array_equal(y2, out[i + 1])
    y3 = np.zeros(10)
    ig.rollout(y3, ctl, params, 0.05, model, m.make_work(model), np.zeros((41, 10)), info)
    assert np.array_equal(y3, y)


def test_advance_validates_its_arguments():
    model = m.make_model(3)
    params = m.make_params(0.3)
    y = np.zeros(8)
    assert ig.advance(y, 0.0, 0.1, 0.2, 0.2, params, 0.05, model) == 0
    for bad in [dict(dt=0.0), dict(dt=float("nan")), dict(p1=-0.1), dict(alpha1=math.pi / 2),
                dict(alpha0=float("inf"))]:
        kw = dict(p0=0.0, p1=0.1, alpha0=0.2, alpha1=0.2, dt=0.05)
        kw.update(bad)
        with pytest.raises(ValueError, match="allowed"):
            ig.advance(y, kw["p0"], kw["p1"], kw["alpha0"], kw["alpha1"], params, kw["dt"], model)
    with pytest.raises(ValueError, match="state"):
        ig.advance(np.zeros(6), 0.0, 0.1, 0.2, 0.2, params, 0.05, model)
    with pytest.raises(ValueError, match="float64"):
        ig.advance(np.zeros(8, dtype=np.float32), 0.0, 0.1, 0.2, 0.2, params, 0.05, model)


def test_simulate_validates_its_arguments():
    with pytest.raises(ValueError, match="q"):
        sim.simulate(0.0, 0.2, p=0.1, t_end=1.0)
    with pytest.raises(ValueError, match="t_end"):
        sim.simulate(0.3, 0.2, p=0.1, t_end=-1.0)
    with pytest.raises(ValueError, match="dt"):
        sim.simulate(0.3, 0.2, p=0.1, t_end=1.0, dt=0.0)
    with pytest.raises(ValueError, match="n_modes"):
        sim.simulate(0.3, 0.2, p=0.1, t_end=1.0, n_modes=0)
    with pytest.raises(ValueError, match="method"):
        sim.simulate(0.3, 0.2, p=0.1, t_end=1.0, method="euler")
    with pytest.raises(ValueError, match="alpha"):
        sim.simulate(0.3, math.pi / 2, p=0.1, t_end=1.0)
    with pytest.raises(ValueError, match="damping"):
        sim.simulate(0.3, 0.2, damping=-1.0, p=0.1, t_end=1.0)
    with pytest.raises(ValueError, match=r"p = nan .*t = 0.5"):
        sim.simulate(0.3, 0.2, p=lambda t: float("nan") if t >= 0.5 else 0.1, t_end=1.0, dt=0.1)
    with pytest.raises(ValueError, match="p_final"):
        sim.ramp(-1.0, 2.0)


# ----------------------------------------------------------------------------- command line
def _parser():
    parser = argparse.ArgumentParser(prog="rodsleeve")
    add_simulate_parser(parser.add_subparsers(dest="command"))
    return parser


def test_cli_simulate_writes_the_trajectory_and_summary(tmp_path, capsys):
    out = tmp_path / "traj.csv"
    args = _parser().parse_args([
        "simulate", "--q", "0.3", "--alpha-deg", "20", "--lhat", "0.5", "--damping", "0.05",
        "--p-final", "0.9", "--ramp-time", "2", "--t-end", "3", "--modes", "3", "--dt", "0.05",
        "--out", str(out), "--plot", str(tmp_path / "p.png"), "--gif", str(tmp_path / "a.gif"),
        "--json"])
    assert run_simulate(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == 0 and summary["events"] == []
    assert set(summary) >= {"events", "final_state", "energy_drift", "wall_time"}
    header = out.read_text().splitlines()[0].split(",")
    assert tuple(header) == CSV_COLUMNS
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (61, len(CSV_COLUMNS))
    assert data[-1, 0] == pytest.approx(3.0) and data[-1, 1] == pytest.approx(0.9)
    assert summary["final_state"]["u2"] == pytest.approx(data[-1, 5])
    assert (tmp_path / "p.png").stat().st_size > 1000 and (tmp_path / "a.gif").stat().st_size > 1000


def test_cli_simulate_reports_an_event(tmp_path, capsys):
    args = _parser().parse_args([
        "simulate", "--q", "0.3", "--alpha-deg", "20", "--p-final", "0.9", "--ramp-time", "0",
        "--t-end", "5", "--out", str(tmp_path / "t.csv"), "--json"])
    assert run_simulate(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["events"][0]["kind"] == "ejected"    # a step load p = 0.9 at rest


@pytest.mark.parametrize("flag, value", [("--q", "-1"), ("--q", "nan"), ("--q", "abc"),
                                         ("--alpha-deg", "90"), ("--lhat", "-0.5"),
                                         ("--damping", "-1"), ("--p-final", "-0.2"),
                                         ("--ramp-time", "-1"), ("--t-end", "0"),
                                         ("--dt", "0"), ("--modes", "0"), ("--modes", "65"),
                                         ("--modes", "2.5")])
def test_cli_simulate_bad_input_exits_2_with_one_line(tmp_path, capsys, flag, value):
    argv = {"--q": "0.3", "--alpha-deg": "20", "--p-final": "0.5", "--ramp-time": "1",
            "--t-end": "1", "--out": str(tmp_path / "t.csv")}
    argv[flag] = value
    args = _parser().parse_args(["simulate"] + [x for kv in argv.items() for x in kv])
    assert run_simulate(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "allowed" in err[0] and flag.lstrip("-").replace("-", "_") in err[0]


def test_cli_simulate_subprocess(tmp_path):
    """The installed console script (``pip install -e .``) dispatches to run_simulate."""
    assert shutil.which("rodsleeve") is not None
    env = dict(os.environ)
    cmd = ["rodsleeve", "simulate", "--q", "0.3", "--alpha-deg", "20", "--p-final", "0.5",
           "--ramp-time", "1", "--t-end", "1.5", "--out", str(tmp_path / "t.csv"), "--json"]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, check=False)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["final_state"]["t"] == pytest.approx(1.5)
    bad = subprocess.run(cmd[:3] + ["-2"] + cmd[4:], capture_output=True, text=True, env=env,
                         timeout=600, check=False)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
