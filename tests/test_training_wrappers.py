"""Action delay and observation noise (issue 13): the single-env wrappers, their batched form
in the evaluation's rollouts and in SB3 training, and the checks of their arguments."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401
from training.wrappers import (
    NOISY_OBS,
    ActionDelay,
    BatchDelayNoise,
    ObservationNoise,
    check_delay,
    check_noise,
    position_noise,
    with_env_delay_noise,
)

RESTAB = "RodSleeve/Restabilize-v0"


def _schedule(k):
    """A load-rate schedule that changes every step (so a delay is visible)."""
    return np.array([0.03 + 0.02 * np.sin(0.7 * k)], dtype=np.float32)


def _episode(env, seed, steps=40):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for k in range(steps):
        obs, *_ = env.step(_schedule(k))
        out.append(obs)
    return np.array(out)


def test_one_step_delay_applies_the_previous_action():
    plain = gymnasium.make(RESTAB, model="quasistatic")
    delayed = ActionDelay(gymnasium.make(RESTAB, model="quasistatic"), delay=1)
    plain.reset(seed=5)
    obs_d = [delayed.reset(seed=5)[0]]
    obs_p = []
    # the delayed env sees [0, a0, a1, ...]: the same as the plain env driven that way
    for k in range(30):
        obs_d.append(delayed.step(_schedule(k))[0])
        a = np.zeros(1, np.float32) if k == 0 else _schedule(k - 1)
        obs_p.append(plain.step(a)[0])
    assert np.array_equal(np.array(obs_d[1:]), np.array(obs_p))
    assert delayed.delay == 1


def test_zero_delay_and_zero_noise_change_nothing():
    a = _episode(gymnasium.make(RESTAB, model="quasistatic"), 3)
    b = _episode(
        ObservationNoise(ActionDelay(gymnasium.make(RESTAB, model="quasistatic"), 0), 0.0), 3
    )
    assert np.array_equal(a, b)


def test_noise_is_on_the_positions_only_with_the_stated_std_and_seeded():
    from envs.base import OBS_NAMES

    clean = _episode(gymnasium.make(RESTAB, model="quasistatic"), 4, steps=400)
    noisy_env = ObservationNoise(gymnasium.make(RESTAB, model="quasistatic"), std=0.01)
    noisy = _episode(noisy_env, 4, steps=400)
    idx = [OBS_NAMES.index(n) for n in NOISY_OBS]
    other = [i for i in range(clean.shape[1]) if i not in idx]
    assert np.array_equal(clean[:, other], noisy[:, other])
    # std in lbar on the raw positions: the observed entries are raw / scale (u1, u2: 1/4)
    scale = noisy_env.unwrapped.config.obs_scale[idx]
    assert list(scale) == [1.0, 0.25, 0.25]
    d = ((noisy[:, idx] - clean[:, idx]).astype(np.float64) * scale).ravel()
    # 1203 draws of N(0, 0.01): the sample std within 6% (4 sigma of its spread), mean ~ 0
    assert abs(d.std() / 0.01 - 1) < 0.06 and abs(d.mean()) < 4 * 0.01 / np.sqrt(d.size)
    again = _episode(ObservationNoise(gymnasium.make(RESTAB, model="quasistatic"), 0.01), 4,
                     steps=400)
    assert np.array_equal(noisy, again)
    other_seed = _episode(ObservationNoise(gymnasium.make(RESTAB, model="quasistatic"), 0.01), 5,
                          steps=400)
    assert not np.array_equal(noisy[1:, idx], other_seed[1:, idx])


def test_batched_rows_equal_the_single_wrapped_envs():
    seeds = [11, 12, 13, 14]
    n = len(seeds)
    venv = gymnasium.make_vec(RESTAB, num_envs=n, vectorization_mode="vector_entry_point",
                              model="quasistatic")
    obs, _ = venv.reset(seed=seeds)
    dn = BatchDelayNoise(seeds, 1, delay=(0, 2), std=0.01)
    rows = [dn.observe(obs)]
    for k in range(25):
        acts = np.stack([_schedule(k + i) for i in range(n)])
        obs, *_ = venv.step(dn.act(acts))
        rows.append(dn.observe(obs))
    rows = np.array(rows)
    drawn = set()
    for i, s in enumerate(seeds):
        env = ObservationNoise(ActionDelay(gymnasium.make(RESTAB, model="quasistatic"), (0, 2)),
                               0.01)
        o, _ = env.reset(seed=s)
        single = [o]
        for k in range(25):
            single.append(env.step(_schedule(k + i))[0])
        assert np.array_equal(rows[:, i], np.array(single)), f"row {i}"
        assert env.env.delay == dn.delays[i]
        drawn.add(int(dn.delays[i]))
    assert drawn <= {0, 1, 2}


def test_sb3_training_env_applies_delay_and_noise():
    pytest.importorskip("stable_baselines3")
    from training.factory import make_vec_env

    plain = make_vec_env(RESTAB, 2, 7, {"model": "quasistatic"})
    wrapped = make_vec_env(RESTAB, 2, 7, {"model": "quasistatic"}, action_delay=1,
                           observation_noise=0.01)
    o_p, o_w = plain.reset(), wrapped.reset()
    assert not np.array_equal(o_p, o_w)
    assert np.array_equal(np.delete(o_p, [4, 5, 6], axis=1), np.delete(o_w, [4, 5, 6], axis=1))
    a = np.full((2, 1), 0.5, np.float32)
    plain.step(np.zeros((2, 1), np.float32))
    o_p, *_ = plain.step(a)
    wrapped.step(a)
    o_w, *_ = wrapped.step(a)  # applies the first a now
    assert np.array_equal(o_p[:, 0], o_w[:, 0])  # the load (exact entry) agrees


@pytest.mark.parametrize("bad", [-1, 1.5, (2, 1), (0, 1, 2), True, "1", 101])
def test_bad_delay_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="action_delay"):
        check_delay(bad)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), 2.0, "x", True])
def test_bad_noise_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="observation_noise"):
        check_noise(bad)


def test_noise_entries_can_be_chosen_and_are_checked():
    clean = _episode(gymnasium.make(RESTAB, model="quasistatic"), 4, steps=20)
    noisy = _episode(ObservationNoise(gymnasium.make(RESTAB, model="quasistatic"), 0.01,
                                      entries=("theta_tip",)), 4, steps=20)
    from envs.base import OBS_NAMES

    k = OBS_NAMES.index("theta_tip")
    assert not np.array_equal(clean[:, k], noisy[:, k])
    assert np.array_equal(np.delete(clean, k, axis=1), np.delete(noisy, k, axis=1))
    with pytest.raises(ValueError, match="entries"):
        ObservationNoise(gymnasium.make(RESTAB), 0.01, entries=("u3",))


def test_env_noise_option_from_position_noise_is_the_wrappers_in_lbar():
    """The env's own ``observation_noise`` (observation units) built by ``position_noise``
    has the wrapper's law: std 0.01 lbar on the raw l_in, u1, u2, nothing elsewhere."""
    from envs.base import OBS_NAMES

    clean = _episode(gymnasium.make(RESTAB, model="quasistatic"), 4, steps=400)
    env = gymnasium.make(RESTAB, model="quasistatic", observation_noise=position_noise(0.01))
    noisy = _episode(env, 4, steps=400)
    idx = [OBS_NAMES.index(n) for n in NOISY_OBS]
    other = [i for i in range(clean.shape[1]) if i not in idx]
    assert np.array_equal(clean[:, other], noisy[:, other])
    d = ((noisy[:, idx] - clean[:, idx]).astype(np.float64)
         * env.unwrapped.config.obs_scale[idx]).ravel()
    assert abs(d.std() / 0.01 - 1) < 0.06 and abs(d.mean()) < 4 * 0.01 / np.sqrt(d.size)


def test_one_step_env_delay_equals_the_wrapper():
    """A fixed delay: the env's ``action_delay`` and ``ActionDelay`` both start from a
    zero-filled queue, so their episodes are identical."""
    wrapped = _episode(ActionDelay(gymnasium.make(RESTAB, model="quasistatic"), 1), 6)
    native = _episode(gymnasium.make(RESTAB, model="quasistatic", action_delay=1), 6)
    assert np.array_equal(wrapped, native)


def test_env_options_are_used_where_they_are_equivalent():
    kw, wd = with_env_delay_noise({"q": 0.3}, 1, 0.01)
    assert wd == 0 and kw["action_delay"] == 1 and kw["q"] == 0.3
    assert kw["observation_noise"] == position_noise(0.01)
    kw, wd = with_env_delay_noise({}, (0, 1), 0.0)  # a drawn delay stays the wrapper's
    assert wd == (0, 1) and "action_delay" not in kw and "observation_noise" not in kw
    assert with_env_delay_noise({}, 0, 0.0) == ({}, 0)
    with pytest.raises(ValueError, match="action_delay"):
        with_env_delay_noise({"action_delay": 2}, 1, 0.0)
