"""Warm start from an open-loop schedule (issue 13, training/warmstart.py): the entry is
checked, behaviour cloning fits the actor to the demonstrated schedule and leaves the critic
and the exploration noise alone, and it is seeded."""

from __future__ import annotations

import json

import numpy as np
import pytest

from training.config import CONFIG_DIR, resolve_config
from training.warmstart import WARM_START_KEYS, check_warm_start

RESTAB = "RodSleeve/Restabilize-v0"


def _schedule_file(tmp_path, actions, tail=1.0):
    path = tmp_path / "schedule.json"
    path.write_text(json.dumps({"best_actions": list(actions), "time": 3.0,
                                "spec": {"tail_action": tail}}))
    return path


def test_entry_defaults_and_bad_entries_are_clear_errors(tmp_path):
    assert check_warm_start(None) == {} and check_warm_start(False) == {}
    assert check_warm_start(True) == WARM_START_KEYS
    assert check_warm_start({"epochs": 3})["epochs"] == 3
    with pytest.raises(ValueError, match="warm_start has the key 'epoch'"):
        check_warm_start({"epoch": 3})
    with pytest.raises(ValueError, match="warm_start schedule = 'nope.json'"):
        check_warm_start({"schedule": "nope.json"})
    with pytest.raises(ValueError, match="warm_start knots"):
        check_warm_start({"knots": 1})
    with pytest.raises(ValueError, match="warm_start = 3"):
        check_warm_start(3)
    path = _schedule_file(tmp_path, [0.5] * 4)
    assert check_warm_start({"schedule": str(path)})["schedule"] == str(path)


def test_shipped_warm_config_is_the_low_noise_one_plus_the_warm_start():
    low = resolve_config("ppo", RESTAB, CONFIG_DIR / "ppo_robust_lowstd.yaml")
    warm = resolve_config("ppo", RESTAB, CONFIG_DIR / "ppo_robust_warm.yaml")
    changed = {k for k in low.keys() | warm.keys() if low.get(k) != warm.get(k)}
    assert changed == {"warm_start", "n_timesteps"}
    assert check_warm_start(warm["warm_start"])["schedule"] == "optimize"


def _model_and_venv(seed):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from training.factory import make_vec_env, seed_everything
    from training.train import _policy_kwargs

    cfg = resolve_config("ppo", RESTAB, CONFIG_DIR / "ppo_robust_warm.yaml")
    seed_everything(seed)
    venv = make_vec_env(RESTAB, 4, seed, cfg["env_kwargs"], cfg["reset_options"],
                        normalize={"norm_obs": True, "norm_reward": True, "gamma": 0.998},
                        action_delay=cfg["action_delay"],
                        observation_noise=cfg["observation_noise"])
    model = PPO("MlpPolicy", venv, seed=seed, policy_kwargs=_policy_kwargs(cfg), n_steps=16,
                batch_size=16, device="cpu")
    return model, venv


def _actor_actions(model, venv, raw_obs):
    import torch

    with torch.no_grad():
        obs = torch.as_tensor(venv.normalize_obs(raw_obs), dtype=torch.float32)
        return model.policy.get_distribution(obs).distribution.mean.numpy()[:, 0]


def test_behaviour_cloning_fits_the_schedule_and_leaves_critic_and_noise(tmp_path):
    """A schedule ramping the action from -0.5 to 0.9 over 40 steps: after the warm start
    the deterministic actor reproduces it on the demonstrated states (mean squared error
    below 1e-2, against about 0.3 for the untrained actor); the critic's weights and
    ``log_std`` are unchanged."""
    from training.warmstart import _demonstrations, warm_start

    sched = np.linspace(-0.5, 0.9, 40)
    path = _schedule_file(tmp_path, sched, tail=1.0)
    model, venv = _model_and_venv(3)
    before = {k: v.detach().clone() for k, v in model.policy.named_parameters()}
    entry = check_warm_start({"schedule": str(path), "demo_steps": 120,
                              "demo_episode_steps": 60, "epochs": 60})
    report = warm_start(model, venv, entry, RESTAB, 3)
    # 4 rods x 120 steps, each episode's first 60 kept (an episode that ends early starts a
    # new one, whose first steps count too)
    assert 4 * 60 <= report["samples"] <= 4 * 120 and report["schedule_steps"] == 40
    assert report["bc_mse"] < 1e-2
    after = dict(model.policy.named_parameters())
    for name, value in before.items():
        same = bool((after[name].detach() == value).all())
        actor = name.startswith(("mlp_extractor.policy_net.", "action_net."))
        assert same != actor, f"{name}: {'changed' if not same else 'unchanged'}"
    # fresh demonstrations of the same schedule (new episodes): the actor follows it
    raw, act = _demonstrations(venv, sched, 1.0, 60, 60)
    err = np.mean((_actor_actions(model, venv, raw) - act) ** 2)
    untrained, venv2 = _model_and_venv(3)
    raw2, act2 = _demonstrations(venv2, sched, 1.0, 60, 60)
    err0 = np.mean((_actor_actions(untrained, venv2, raw2) - act2) ** 2)
    assert err < 2e-2 < 0.1 < err0


def test_warm_start_is_seeded(tmp_path):
    from training.warmstart import warm_start

    path = _schedule_file(tmp_path, np.linspace(0.2, 0.8, 20))
    entry = check_warm_start({"schedule": str(path), "demo_steps": 40, "epochs": 5})
    weights = []
    for _ in range(2):
        model, venv = _model_and_venv(11)
        warm_start(model, venv, entry, RESTAB, 11)
        weights.append({k: v.detach().numpy().copy()
                        for k, v in model.policy.named_parameters()})
    assert all(np.array_equal(weights[0][k], weights[1][k]) for k in weights[0])


def test_demonstrations_without_vecnormalize_are_the_env_observations():
    """Without ``VecNormalize`` the demonstrations are the env's own observations (scaled to
    order one), one per kept step, and the actions the schedule's."""
    pytest.importorskip("stable_baselines3")
    from training.factory import make_vec_env
    from training.warmstart import _demonstrations

    venv = make_vec_env(RESTAB, 3, 5, normalize=None)
    sched = np.linspace(0.1, 0.5, 10)
    obs, act = _demonstrations(venv, sched, 1.0, 12, 12)
    assert obs.shape == (3 * 12, 16) and act.shape == (3 * 12,)
    assert np.array_equal(act[:3], [0.1, 0.1, 0.1]) and np.array_equal(act[-3:], [1.0] * 3)
    first = venv.reset()  # the starting state (the unloaded straight rod at rest) again
    assert np.array_equal(obs[:3], first)
