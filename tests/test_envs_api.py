"""Gymnasium/SB3 conformance, registration, seeding, vector env, errors (issue 4)."""

import math
import subprocess
import sys

import gymnasium
import numpy as np
import pytest

import envs
from envs import _kernels as K

IDS = envs.ENV_IDS
FIDELITIES = ("quasistatic", "modal", "reference", "auto")


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("model", FIDELITIES)
def test_check_env_gymnasium_and_sb3(env_id, model):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gymnasium.make(env_id, model=model)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=False)
    env.close()


def test_registration_and_module_id_form():
    assert set(IDS) <= set(gymnasium.registry)
    for env_id in IDS:
        spec = gymnasium.spec(env_id)
        assert spec.max_episode_steps == envs.MAX_EPISODE_STEPS[env_id]
        assert spec.vector_entry_point is not None
    # module:id form, in a fresh interpreter with no explicit import of envs
    code = ("import gymnasium; e = gymnasium.make('envs:RodSleeve/Restabilize-v0', "
            "model='quasistatic'); o, _ = e.reset(seed=0); print(o.shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(16,)"


def _rollout(env, seed, n, rng_seed=1):
    rng = np.random.default_rng(rng_seed)
    obs, _ = env.reset(seed=seed)
    traj = [obs]
    for _ in range(n):
        obs, r, te, tr, info = env.step(env.action_space.sample() * 0 + rng.uniform(-0.3, 1.0,
                                        env.action_space.shape).astype(np.float32))
        traj.append(np.concatenate([obs, [r, te, tr]]))
        if te or tr:
            obs, _ = env.reset()
    return traj


@pytest.mark.parametrize("model", ["quasistatic", "modal"])
def test_same_seed_same_rollout(model):
    kw = dict(model=model, alpha_range=(0.25, 0.4))
    a = _rollout(gymnasium.make("RodSleeve/Restabilize-v0", max_episode_steps=40, **kw), 7, 150)
    b = _rollout(gymnasium.make("RodSleeve/Restabilize-v0", max_episode_steps=40, **kw), 7, 150)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    c = _rollout(gymnasium.make("RodSleeve/Restabilize-v0", max_episode_steps=40, **kw), 8, 10)
    assert not np.array_equal(a[0], c[0])  # another seed, another tilt


@pytest.mark.parametrize("env_id,model", [("RodSleeve/Restabilize-v0", "quasistatic"),
                                          ("RodSleeve/Restabilize-v0", "modal"),
                                          ("RodSleeve/Tilt-v0", "quasistatic"),
                                          ("RodSleeve/Track-v0", "modal")])
@pytest.mark.parametrize("B", [3, 17])  # the one-thread loop and the parallel loop
def test_vector_env_equals_single_envs_with_autoreset(env_id, model, B):
    from envs.vector import _PARALLEL_FROM

    assert (B >= _PARALLEL_FROM) == (B == 17)
    kw = dict(model=model)
    if env_id == "RodSleeve/Track-v0":
        kw["reference_period"] = (4.0, 30.0)
    elif env_id == "RodSleeve/Restabilize-v0":
        kw["alpha_range"] = (0.2, 0.4)
    vec = gymnasium.make_vec(env_id, num_envs=B, vectorization_mode="vector_entry_point",
                             max_episode_steps=30, **kw)
    singles = [gymnasium.make(env_id, max_episode_steps=30, **kw) for _ in range(B)]
    o, _ = vec.reset(seed=11)
    np.testing.assert_array_equal(o, np.array([e.reset(seed=11 + i)[0]
                                               for i, e in enumerate(singles)]))
    rng = np.random.default_rng(0)
    done = [False] * B
    n_resets = 0
    for _ in range(100):
        acts = rng.uniform(-0.2, 1.0, size=(B,) + singles[0].action_space.shape)
        acts = acts.astype(np.float32)
        o, r, te, tr, info = vec.step(acts)
        for i, e in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset: the vector env resets this one now
                oi, ri, tei, tri = e.reset()[0], 0.0, False, False
                n_resets += 1
            else:
                oi, ri, tei, tri, inf = e.step(acts[i])
                assert inf["reward_time"] == info["reward_time"][i]
            done[i] = tei or tri
            np.testing.assert_array_equal(oi, o[i])
            assert (ri, tei, tri) == (r[i], te[i], tr[i])
    assert n_resets >= B  # autoreset exercised


@pytest.mark.parametrize("extra,options", [
    (dict(observation_noise=0.01), None),        # the autoreset as a separate pass (noise)
    (dict(), {"alpha": 0.3}),                    # ... and with reset options
    (dict(action_delay=1), None),                # in the step kernel, with a delay line
])
def test_vector_autoreset_paths_equal_single_envs(extra, options):
    """The vector env resets finished rows inside the step kernel's loop unless reset options
    or observation noise need Python: each path gives the single envs' outputs bit for bit
    (17 rods: the parallel loop; quasistatic, so that episodes end and reset often)."""
    B = 17
    kw = dict(model="quasistatic", alpha_range=(0.2, 0.4), max_episode_steps=30, **extra)
    vec = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=B,
                             vectorization_mode="vector_entry_point", **kw)
    singles = [gymnasium.make("RodSleeve/Restabilize-v0", **kw) for _ in range(B)]
    o, _ = vec.reset(seed=5, options=options)
    np.testing.assert_array_equal(o, np.array([e.reset(seed=5 + i, options=options)[0]
                                               for i, e in enumerate(singles)]))
    rng = np.random.default_rng(1)
    done = [False] * B
    n_resets = 0
    for _ in range(60):
        acts = rng.uniform(-0.2, 1.0, size=(B, 1)).astype(np.float32)
        o, r, te, tr, _ = vec.step(acts)
        for i, e in enumerate(singles):
            if done[i]:
                oi, ri, tei, tri = e.reset(options=options)[0], 0.0, False, False
                n_resets += 1
            else:
                oi, ri, tei, tri, _ = e.step(acts[i])
            done[i] = tei or tri
            np.testing.assert_array_equal(oi, o[i])
            assert (ri, tei, tri) == (r[i], te[i], tr[i])
    assert n_resets >= 2 * B


def test_nan_action_and_bad_shapes():
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="quasistatic")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan], dtype=np.float32))
    tilt = gymnasium.make("RodSleeve/Tilt-v0", model="quasistatic")
    tilt.reset(seed=0)
    with pytest.raises(ValueError, match="not finite"):
        tilt.step(np.array([0.1, np.inf], dtype=np.float32))
    vec = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=2, model="quasistatic",
                             vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="action .*not finite"):
        vec.step(np.array([[0.1], [np.nan]]))


@pytest.mark.parametrize("env_id,kwargs,name", [
    ("RodSleeve/Restabilize-v0", dict(q=1.5), "q"),
    ("RodSleeve/Restabilize-v0", dict(q=-0.1), "q"),
    ("RodSleeve/Restabilize-v0", dict(alpha=math.radians(30.0)), "alpha"),  # > alpha_max(0.3)
    ("RodSleeve/Restabilize-v0", dict(alpha=float("nan")), "alpha"),
    ("RodSleeve/Restabilize-v0", dict(lhat=-1.0), "lhat"),
    ("RodSleeve/Restabilize-v0", dict(damping=-0.1), "damping"),
    ("RodSleeve/Restabilize-v0", dict(dt=0.0), "dt"),
    ("RodSleeve/Restabilize-v0", dict(model="fem"), "model"),
    ("RodSleeve/Restabilize-v0", dict(n_modes=0), "n_modes"),
    ("RodSleeve/Restabilize-v0", dict(max_load_rate=0.0), "max_load_rate"),
    ("RodSleeve/Restabilize-v0", dict(reward_weights={"speed": 1.0}), "reward_weights"),
    ("RodSleeve/Restabilize-v0", dict(reward_weights={"time": -1.0}), "reward_weights"),
    ("RodSleeve/Restabilize-v0", dict(render_mode="ascii"), "render_mode"),
    ("RodSleeve/Tilt-v0", dict(alpha=math.radians(20.0)), "alpha"),  # < alpha_max(0.3)
    ("RodSleeve/Tilt-v0", dict(tilt_range=(math.radians(27.0), math.radians(30.0))),
     "tilt_range"),
    ("RodSleeve/Track-v0", dict(reference_period=0.0), "reference_period"),
    ("RodSleeve/Track-v0", dict(reference_amplitude=1.5), "reference_amplitude"),
])
def test_bad_constructor_arguments_name_the_argument(env_id, kwargs, name):
    with pytest.raises(ValueError, match=name) as exc:
        gymnasium.make(env_id, **kwargs)
    assert "allowed" in str(exc.value)


def test_bad_reset_options():
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="quasistatic")
    with pytest.raises(ValueError, match="gravity"):
        env.reset(options={"gravity": 1.0})
    with pytest.raises(ValueError, match="alpha"):
        env.reset(options={"alpha": math.radians(40.0)})
    obs, info = env.reset(seed=0, options={"alpha": 0.3})
    scale = env.unwrapped.config.obs_scale[2]
    assert obs[2] * scale == pytest.approx(0.3, abs=1e-7) and info["alpha"] == 0.3


def test_reward_terms_in_info_sum_to_reward():
    env = gymnasium.make("RodSleeve/Tilt-v0", model="quasistatic")
    env.reset(seed=0)
    for _ in range(20):
        obs, r, te, tr, info = env.step(np.array([0.05, -0.5], dtype=np.float32))
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        assert len(terms) == len(K.REWARD_TERMS)
        assert r == pytest.approx(sum(terms), abs=1e-12)
        assert env.observation_space.contains(obs)


def test_sb3_vec_env_adapter():
    from stable_baselines3.common.vec_env import VecNormalize

    from envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env("RodSleeve/Restabilize-v0", n_envs=3, seed=0, model="quasistatic",
                            max_episode_steps=20)
    obs = venv.reset()
    assert obs.shape == (3, 16)
    seen_done = False
    for i in range(25):
        obs, rew, dones, infos = venv.step(np.full((3, 1), 0.5))
        if dones.any():
            seen_done = True
            j = int(np.flatnonzero(dones)[0])
            assert "terminal_observation" in infos[j]
            assert "TimeLimit.truncated" in infos[j]
            assert obs[j, 0] == 0.0  # reset in the same step: unloaded
    assert seen_done
    vn = VecNormalize(venv)
    vn.reset()
    vn.step(np.zeros((3, 1)))


def test_render_rgb_array():
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="modal", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(100):
        env.step(np.array([0.1], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    rod = (frame[..., 0] == 30) & (frame[..., 1] == 50) & (frame[..., 2] == 120)
    load = (frame[..., 0] == 210) & (frame[..., 1] == 30)
    assert rod.sum() > 100 and load.sum() > 20


def test_auto_picks_the_cheapest_model_within_tolerance(monkeypatch):
    from envs import fidelity

    rows = [dict(model="quasistatic", n_modes=0, substep_scale=0.0, dt=0.05, ramp_time=5.0,
                 error=0.2, cost_us=2.0),
            dict(model="modal", n_modes=3, substep_scale=0.25, dt=0.05, ramp_time=5.0,
                 error=2e-2, cost_us=20.0),
            dict(model="modal", n_modes=4, substep_scale=0.05, dt=0.05, ramp_time=5.0,
                 error=1e-4, cost_us=60.0),
            dict(model="modal", n_modes=4, substep_scale=0.05, dt=0.05, ramp_time=20.0,
                 error=3e-4, cost_us=90.0),
            dict(model="modal", n_modes=6, substep_scale=0.05, dt=0.1, ramp_time=5.0,
                 error=1e-6, cost_us=1.0)]  # another dt: never applies
    monkeypatch.setattr(fidelity, "load_table", lambda: (rows, "test"))
    pick = lambda tol: fidelity.choose_model(tol, dt=0.05, ramp_time=1.0)  # noqa: E731
    assert pick(0.5).kind == "quasistatic"
    assert (pick(0.05).kind, pick(0.05).n_modes) == ("modal", 3)
    c = pick(1e-3)
    assert (c.n_modes, c.substep_scale, c.error) == (4, 0.05, 3e-4)  # worst scene counts
    assert pick(1e-5).kind == "reference"
    # model="auto" is the adaptive model; on fixed substeps (time_tol = 0) its dynamic part
    # is the cheapest dynamic row (with the error control, the probes choose it:
    # tests/test_env_spatial.py)
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="auto", tolerance=0.05, time_tol=0.0)
    assert env.unwrapped.config.model_kind == "auto" and env.unwrapped.config.model_modes == 3
    assert env.unwrapped.config.substep_scale == 0.25
