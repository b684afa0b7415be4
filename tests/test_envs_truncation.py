"""Time-limit ends report ``outcome: "truncated"`` (issue 12), however the limit is set:
``gymnasium.make``'s registered ``TimeLimit``, ``make(..., max_episode_steps=K)``, a
``TimeLimit`` wrapped by hand, the env's own ``max_episode_steps``, the native vector env and
Gymnasium's sync vector env; and no limit means no truncation."""

import gymnasium
import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

import envs
from envs import MAX_EPISODE_STEPS
from envs import _kernels as kernels
from envs.restabilize import RestabilizeEnv
from envs.tilt import TiltEnv
from envs.track import TrackEnv

gymnasium.register_envs(envs)
IDS = tuple(MAX_EPISODE_STEPS)


def _episode(env, n_max, seed=0):
    """Zero actions (no load, no tilt change: never terminates) until the episode ends or
    ``n_max`` steps; returns the (truncated, outcome) of every step."""
    env.reset(seed=seed)
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    ends = []
    for _ in range(n_max):
        _, _, te, tr, info = env.step(a)
        assert not te
        ends.append((tr, info["outcome"]))
        if tr:
            break
    return ends


def _assert_truncated_at(ends, k):
    assert len(ends) == k
    assert ends[-1] == (True, "truncated")
    assert set(ends[:-1]) == {(False, "running")}


@pytest.mark.parametrize("env_id", IDS)
def test_registered_time_limit_reports_truncated(env_id):
    env = gymnasium.make(env_id, model="quasistatic")
    k = MAX_EPISODE_STEPS[env_id]
    _assert_truncated_at(_episode(env, k + 10), k)
    assert env.unwrapped.max_episode_steps == k == env.spec.max_episode_steps


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("model", ["quasistatic", "modal", "auto"])
def test_make_max_episode_steps_reports_truncated(env_id, model):
    env = gymnasium.make(env_id, model=model, max_episode_steps=7)
    for seed in (0, 1):  # every episode, not only the first
        _assert_truncated_at(_episode(env, 50, seed=seed), 7)
    assert env.unwrapped.max_episode_steps == 7


def test_no_time_limit_never_truncates():
    env_id = IDS[2]
    k = MAX_EPISODE_STEPS[env_id]
    env = gymnasium.make(env_id, model="quasistatic", max_episode_steps=-1)  # no TimeLimit
    ends = _episode(env, k + 20)
    assert len(ends) == k + 20 and set(ends) == {(False, "running")}
    assert env.unwrapped.max_episode_steps is None
    bare = TrackEnv(model="quasistatic")
    assert set(_episode(bare, k + 5)) == {(False, "running")}


def test_hand_made_and_nested_time_limits():
    bare = RestabilizeEnv(model="quasistatic")
    _assert_truncated_at(_episode(TimeLimit(bare, 12), 50), 12)
    inner = gymnasium.make(IDS[0], model="quasistatic", max_episode_steps=30)
    _assert_truncated_at(_episode(TimeLimit(inner, 9), 50), 9)  # the first to end it
    _assert_truncated_at(_episode(TimeLimit(gymnasium.make(IDS[0], model="quasistatic",
                                                           max_episode_steps=9), 30), 50), 9)


def test_own_limit_truncates_a_bare_env():
    env = TiltEnv(model="quasistatic", max_episode_steps=5)
    _assert_truncated_at(_episode(env, 50), 5)
    env.max_episode_steps = 3
    _assert_truncated_at(_episode(env, 50), 3)
    with pytest.raises(ValueError, match="max_episode_steps"):
        env.max_episode_steps = 0


def test_a_seeded_reset_reads_the_wrappers_again():
    env = gymnasium.make(IDS[0], model="quasistatic", max_episode_steps=6)
    env.unwrapped.reset(seed=0)  # around the wrappers: no limit seen
    assert env.unwrapped.max_episode_steps is None
    _assert_truncated_at(_episode(env, 50, seed=1), 6)  # through them, seeded


@pytest.mark.parametrize("env_id", IDS)
def test_vector_envs_report_truncated(env_id):
    for kw, k in ((dict(max_episode_steps=6), 6), ({}, MAX_EPISODE_STEPS[env_id])):
        vec = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                                 model="quasistatic", **kw)
        vec.reset(seed=0)
        a = np.zeros((2,) + vec.single_action_space.shape, dtype=np.float32)
        for i in range(k):
            _, _, te, tr, info = vec.step(a)
            assert not te.any() and tr.all() == (i == k - 1)
            assert (info["outcome"] == (kernels.Outcome.TRUNCATED if i == k - 1 else 0)).all()
    sync = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="sync",
                              model="quasistatic", max_episode_steps=6)
    sync.reset(seed=0)
    for i in range(6):
        _, _, te, tr, info = sync.step(a)
    assert tr.all() and not te.any() and list(info["outcome"]) == ["truncated"] * 2


def test_a_bare_env_has_gymnasiums_spec_slot():
    """The task classes' settings are ``task_spec``: ``spec`` stays Gymnasium's (None for a
    bare env), so that ``TimeLimit(env, k).spec`` works."""
    env = RestabilizeEnv(model="quasistatic")
    assert env.spec is None and env.task_spec.name == "restabilize"
    assert TimeLimit(env, 5).spec is None
    made = gymnasium.make(IDS[1], model="quasistatic", max_episode_steps=5)
    assert made.spec.max_episode_steps == 5 and made.unwrapped.spec.id == IDS[1]


@pytest.mark.parametrize("env_id", IDS)
def test_a_step_that_terminates_at_the_limit_is_truncated_too(env_id):
    """As Gymnasium's ``TimeLimit``: the step that reaches the limit returns ``truncated =
    True`` even when it also terminates, and keeps the terminal outcome; the same flags on
    ``make``, a bare env with its own limit, the native vector env and the sync vector env
    (before 2026-12-18 the native vector env and the bare env returned ``truncated = False``
    there, ``make`` ``True``). Full throttle on the quasi-static model ends the first step
    (``quasistatic_invalid``)."""
    one = np.ones((1,) + gymnasium.make(env_id).action_space.shape, dtype=np.float32)
    got = []
    for env in (gymnasium.make(env_id, model="quasistatic", max_episode_steps=1),
                {IDS[0]: RestabilizeEnv, IDS[1]: TiltEnv, IDS[2]: TrackEnv}[env_id](
                    model="quasistatic", max_episode_steps=1)):
        env.reset(seed=0)
        _, _, te, tr, info = env.step(one[0])
        got.append((bool(te), bool(tr), info["outcome"]))
    for mode in ("vector_entry_point", "sync"):
        vec = gymnasium.make_vec(env_id, num_envs=1, vectorization_mode=mode,
                                 model="quasistatic", max_episode_steps=1)
        vec.reset(seed=0)
        _, _, te, tr, info = vec.step(one)
        name = info["outcome"][0]
        got.append((bool(te[0]), bool(tr[0]),
                    name if isinstance(name, str) else kernels.OUTCOME_NAMES[int(name)]))
    assert got[0][:2] == (True, True) and got[0][2] not in ("running", "truncated"), got
    assert got == [got[0]] * 4, got
