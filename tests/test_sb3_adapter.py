"""envs/sb3.py against SB3's own DummyVecEnv (stable_baselines3/common/vec_env/dummy_vec_env.py):
the same observations, rewards, dones, terminal observations and truncation flags step by
step (same seeds, same actions), set_options and seed used once at the next reset, and the
indices of get_attr / set_attr / env_method / env_is_wrapped honoured."""

import gymnasium
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import envs  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from envs.sb3 import SB3VecEnv, make_sb3_vec_env  # noqa: E402

gymnasium.register_envs(envs)
ENV = "RodSleeve/Restabilize-v0"
N = 3
STEPS = 450  # a short time limit, so that some episodes are truncated


def _single(steps):
    """A single env whose ``info["outcome"]`` reads ``"truncated"`` at the time limit
    ``steps`` (the env finds the limit of the ``TimeLimit`` wrapper that ``make`` adds)."""
    return gymnasium.make(ENV, model="quasistatic", max_episode_steps=steps)


def _tilts(v, obs):
    """The tilt alpha [rad] in the observations ``obs`` (entry 2, divided by its scale)."""
    return obs[:, 2] * v.get_attr("config")[0].bounds[2, 2]


def _pair(seed=5):
    ours = make_sb3_vec_env(ENV, n_envs=N, seed=seed, model="quasistatic",
                            max_episode_steps=STEPS)
    theirs = DummyVecEnv([lambda: _single(STEPS) for _ in range(N)])
    theirs.seed(seed)
    return ours, theirs


def test_steps_match_dummy_vec_env_through_terminations_and_truncations():
    ours, theirs = _pair()
    assert np.array_equal(ours.reset(), theirs.reset())
    # rows 0 and 1 restabilize (at different steps), row 2 does not load: truncated
    actions = np.array([[0.06], [0.05], [0.0]], dtype=np.float32)
    outcomes = set()
    for _ in range(2 * STEPS + 10):
        o1, r1, d1, i1 = ours.step(actions)
        o2, r2, d2, i2 = theirs.step(actions)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
        for i in np.flatnonzero(d1):
            assert np.array_equal(i1[i]["terminal_observation"], i2[i]["terminal_observation"])
            assert i1[i]["TimeLimit.truncated"] == i2[i]["TimeLimit.truncated"]
            assert i1[i]["outcome"] == i2[i]["outcome"]
            outcomes.add((i1[i]["outcome"], i1[i]["TimeLimit.truncated"]))
    assert ("success", False) in outcomes and ("truncated", True) in outcomes


def test_set_options_and_seed_are_used_once_at_the_next_reset():
    ours, theirs = _pair()
    for v in (ours, theirs):
        v.set_options({"alpha": 0.30})
        v.seed(11)
    o1, o2 = ours.reset(), theirs.reset()
    assert np.array_equal(o1, o2)
    assert np.allclose(_tilts(ours, o1), 0.30)  # the tilt [rad] of each env's new scene
    o1, o2 = ours.reset(), theirs.reset()  # options used once: the default tilt again
    assert np.array_equal(o1, o2)
    assert np.allclose(_tilts(ours, o1), np.radians(20.0))


def test_reset_options_persist_over_resets():
    v = make_sb3_vec_env(ENV, n_envs=2, seed=0, model="quasistatic",
                         reset_options={"alpha": 0.25})
    assert np.allclose(_tilts(v, v.reset()), 0.25)
    assert np.allclose(_tilts(v, v.reset()), 0.25)


def test_different_options_per_env_through_the_partial_reset():
    v = make_sb3_vec_env(ENV, n_envs=3, seed=0, model="quasistatic")
    v.set_options([{"alpha": 0.25}, {"alpha": 0.30}, {"alpha": 0.25}])
    assert np.allclose(_tilts(v, v.reset()), [0.25, 0.30, 0.25])


def test_the_adapter_needs_a_native_partial_reset():
    class NoPartialReset(gymnasium.vector.VectorEnv):
        num_envs = 1

    with pytest.raises(ValueError, match="no partial reset"):
        SB3VecEnv(NoPartialReset())


def test_the_adapter_reaches_into_no_private_state():
    import inspect
    import re

    import envs.sb3

    src = inspect.getsource(envs.sb3)
    assert "native" in src and not re.search(r"(native|venv|\bv)\._", src)


def test_indices_are_honoured():
    ours, theirs = _pair()
    for v in (ours, theirs):
        assert len(v.get_attr("render_mode", indices=[0, 2])) == 2
        assert len(v.get_attr("render_mode", indices=1)) == 1
        assert v.env_is_wrapped(Monitor, indices=[1]) == [False]
        assert len(v.env_is_wrapped(Monitor)) == N
    assert ours.get_attr("num_envs") == [N] * N
    assert len(ours.env_method("render", indices=None)) == N
    with pytest.raises(ValueError, match="share"):
        ours.set_attr("max_episode_steps", 10, indices=[0])
    with pytest.raises(ValueError, match="share"):
        ours.env_method("render", indices=[1])
    ours.set_attr("max_episode_steps", 10)
    assert ours.get_attr("max_episode_steps") == [10] * N


def test_env_is_wrapped_sees_the_vector_wrappers():
    venv = gymnasium.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point",
                              model="quasistatic")
    wrapped = gymnasium.wrappers.vector.RecordEpisodeStatistics(venv)
    v = SB3VecEnv(wrapped)
    assert v.env_is_wrapped(gymnasium.wrappers.vector.RecordEpisodeStatistics) == [True, True]
    assert v.env_is_wrapped(Monitor) == [False, False]
    v.reset()
    assert v.step(np.zeros((2, 1), dtype=np.float32))[0].shape == (2, v.observation_space.shape[0])
