"""The first observation and the native vector env's reset info (an outside review,
2026-12-18): the oracle's omega_1^2 of the unloaded start is observed at reset as a step
observes it, the vector env's reset and autoreset rows carry the drawn tilt, and render()
before reset() is an error, not an invented frame."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401
from envs import _kernels as kernels

TASKS = ("Restabilize", "Tilt", "Track")


@pytest.mark.parametrize("task", TASKS)
def test_reset_observes_the_unloaded_omega2_as_a_zero_step_does(task):
    env = gymnasium.make(f"RodSleeve/{task}-v0", model="quasistatic")
    u = env.unwrapped
    obs0, info0 = env.reset(seed=5)
    zero = np.zeros(env.action_space.shape, np.float32)  # Tilt: the tilt rate 0 too
    obs1, *_ , info1 = env.step(zero)
    assert info1["p"] == 0.0 and info1["alpha"] == info0["alpha"]
    assert obs0[12] == obs1[12] and obs0[12] > 0.0
    # the axial spring-mass mode of the unloaded rod: k_hat / (1 + lhat) / (2 pi)^2
    k_hat = u._consts[kernels.C_K]
    lhat = u.config.lhat
    expected = k_hat / (1.0 + lhat) / (2.0 * math.pi) ** 2
    assert info1["omega2_1"] == pytest.approx(expected, rel=1e-6)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_native_vector_reset_info_carries_the_scene_as_the_single_env(task):
    kw = dict(model="quasistatic")
    vec = gymnasium.make_vec(f"RodSleeve/{task}-v0", num_envs=3,
                             vectorization_mode="vector_entry_point", **kw)
    obs, info = vec.reset(seed=11)
    singles = [gymnasium.make(f"RodSleeve/{task}-v0", **kw) for _ in range(3)]
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=11 + i)
        np.testing.assert_array_equal(o, obs[i])
        assert info["alpha"][i] == inf["alpha"] and info["alpha"][i] > 0.0
        assert info["p_goal"][i] == inf["p_goal"]
        step_obs, *_, step_info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert info["omega2_1"][i] == step_info["omega2_1"] > 0.0
        for key in ("p", "l_eq", "u2_eq", "restabilize_time", "p_goal", "damping"):
            np.testing.assert_equal(info[key][i], step_info[key])
        env.close()
    vec.close()


def test_vector_autoreset_row_carries_the_new_scene():
    # full load rate: quasistatic episodes end fast; the next step's row is the autoreset
    vec = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=2,
                             vectorization_mode="vector_entry_point", model="quasistatic")
    vec.reset(seed=2)
    ones = np.ones((2, 1), np.float32)
    for _ in range(400):
        _, _, te, tr, _ = vec.step(ones)
        if (te | tr).any():
            break
    assert (te | tr).any()
    done = np.flatnonzero(te | tr)
    obs, _, _, _, info = vec.step(ones)  # the autoreset step of the finished rows
    for i in done:
        assert info["alpha"][i] > 0.0 and info["t"][i] == 0.0 and info["omega2_1"][i] > 0.0
        assert obs[i][12] > 0.0
    vec.close()


@pytest.mark.parametrize("vector", [False, True])
def test_render_before_reset_is_an_error(vector):
    if vector:
        env = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=2,
                                 vectorization_mode="vector_entry_point",
                                 render_mode="rgb_array")
        env = env.unwrapped
    else:
        env = gymnasium.make("RodSleeve/Restabilize-v0", render_mode="rgb_array").unwrapped
    with pytest.raises(RuntimeError, match=r"render\(\) called before reset\(\)"):
        env.render()
    env.reset(seed=0)
    frames = env.render()
    assert (frames[0] if vector else frames).shape == (400, 400, 3)
    env.close()
