"""The tasks are meaningful: slow ramps succeed on the oracle path, full throttle fails,
constant tilts fail where a tilt schedule succeeds, open-loop tracking degrades when fast."""


import gymnasium
import numpy as np
import pytest
from tolerances import (
    ENV_SLOW_RAMP_VS_PATH,
    QS_THETA_VS_ORACLE,
    TRACK_FAST_OVER_SLOW,
    TRACK_QS_EXACT,
    TRACK_SLOW_MAX,
)

import envs  # noqa: F401
from dynamics import quasistatic as qs
from dynamics.equilibrium import loading_path
from envs.policies import ConstantRampPolicy, scripted_policy


def _episode(env, policy, seed=0, options=None):
    obs, info = env.reset(seed=seed, options=options)
    rows = []
    while True:
        obs, r, te, tr, info = env.step(policy(obs))
        rows.append((info["p"], info["u2"], info["l_in"]))
        if te or tr:
            return info, np.array(rows)


@pytest.mark.parametrize("model", ["quasistatic", "modal"])
def test_slow_constant_ramp_succeeds_on_the_oracle_path(model):
    env = gymnasium.make("RodSleeve/Restabilize-v0", model=model, max_episode_steps=4000)
    p_goal = env.reset(seed=0)[1]["p_goal"]
    rate = p_goal / 160.0  # 160 T0 ramp
    info, rows = _episode(env, ConstantRampPolicy(env, load=rate / 1.0))
    assert info["outcome"] == "success"
    cfg = env.unwrapped.config
    lp = loading_path(cfg.q, cfg.alpha, 4000, cfg.lhat)
    p, u2, l_in = rows.T
    ramp = p < p_goal
    assert np.max(np.abs(u2[ramp] - np.interp(p[ramp], lp.p, lp.u2))) <= ENV_SLOW_RAMP_VS_PATH
    assert np.max(np.abs(l_in[ramp] - np.interp(p[ramp], lp.p, lp.l_eq))) <= ENV_SLOW_RAMP_VS_PATH
    # the rod went through its buckled state and back: the paper's restabilization
    assert u2.max() > 0.09 and abs(u2[-1]) <= cfg.straight_tol


def test_quasistatic_env_is_the_quasistatic_kernel():
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="quasistatic")
    info, rows = _episode(env, ConstantRampPolicy(env, load=0.03))
    cfg = env.unwrapped.config
    tr = qs.follow(cfg.q, rows[:, 0], cfg.alpha, cfg.lhat)
    np.testing.assert_allclose(rows[:, 1], tr.u2, atol=QS_THETA_VS_ORACLE, rtol=0)


@pytest.mark.parametrize("model,failures", [("modal", {"ejected", "jumped"}),
                                            ("quasistatic", {"quasistatic_invalid"})])
def test_full_throttle_fails(model, failures):
    env = gymnasium.make("RodSleeve/Restabilize-v0", model=model)
    info, _ = _episode(env, ConstantRampPolicy(env, load=1.0))
    assert info["outcome"] in failures


@pytest.mark.parametrize("model", ["quasistatic", "modal"])
def test_tilt_constant_tilt_fails_and_the_schedule_succeeds(model):
    env = gymnasium.make("RodSleeve/Tilt-v0", model=model)
    cfg = env.unwrapped.config
    assert cfg.alpha > cfg.alpha_max
    for load in (0.02, 0.1, 1.0):
        info, rows = _episode(env, ConstantRampPolicy(env, load=load, tilt=0.0))
        assert info["outcome"] not in ("success", "running"), (load, info["outcome"])
    info, rows = _episode(env, scripted_policy(env))
    assert info["outcome"] == "success"
    assert info["alpha"] == pytest.approx(cfg.alpha, abs=cfg.tilt_tol)
    assert abs(info["u2"]) <= cfg.straight_tol and info["p"] >= info["p_goal"]


def test_tilt_without_load_control():
    env = gymnasium.make("RodSleeve/Tilt-v0", model="quasistatic", control_load=False,
                         load_ramp_time=40.0)
    assert env.action_space.shape == (1,)
    info, _ = _episode(env, ConstantRampPolicy(env, tilt=0.0))
    assert info["outcome"] != "success"
    info, _ = _episode(env, scripted_policy(env))
    assert info["outcome"] == "success"


def test_track_open_loop_good_when_slow_worse_when_fast():
    env = gymnasium.make("RodSleeve/Track-v0", model="modal")
    pol = scripted_policy(env)
    slow, _ = _episode(env, pol, options={"reference_period": 40.0})
    fast, _ = _episode(env, pol, options={"reference_period": 5.0})
    assert slow["outcome"] == "truncated" and fast["outcome"] == "truncated"  # no failure
    assert slow["tracking_error"] <= TRACK_SLOW_MAX
    assert fast["tracking_error"] >= TRACK_FAST_OVER_SLOW * slow["tracking_error"]


def test_track_quasistatic_open_loop_is_exact():
    env = gymnasium.make("RodSleeve/Track-v0", model="quasistatic")
    info, _ = _episode(env, scripted_policy(env), options={"reference_period": 20.0})
    assert info["tracking_error"] <= TRACK_QS_EXACT
