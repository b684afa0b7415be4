"""Configs in the rl-zoo3 layout (issue 13): zoo's own loader reads the shipped files and builds
the same model as ``rodsleeve train``; the project's own layout keeps working; a missing torch
is a one-line hint."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

import pytest

import envs  # noqa: F401
from training.config import ALGOS, CONFIG_DIR, parse_policy_kwargs, resolve_config

RESTAB = "RodSleeve/Restabilize-v0"


def _entries():
    import yaml

    out = []
    for algo in ALGOS:
        data = yaml.safe_load((CONFIG_DIR / f"{algo}.yaml").read_text())
        out += [(algo, k) for k in data if k.startswith("RodSleeve/")]
    return out


@pytest.mark.parametrize("algo, env_id", _entries())
def test_zoo_loads_every_shipped_entry_and_builds_the_same_model(algo, env_id, tmp_path):
    pytest.importorskip("rl_zoo3")
    from rl_zoo3.exp_manager import ExperimentManager
    from stable_baselines3.common.vec_env import VecNormalize

    from training.wrappers import ResetOptions

    exp = ExperimentManager(
        argparse.Namespace(),
        algo,
        env_id,
        str(tmp_path),
        config=str(CONFIG_DIR / f"{algo}.yaml"),
        hyperparams={"n_envs": 2},  # zoo builds a DummyVecEnv of single envs
        eval_freq=-1,
        seed=0,
        verbose=0,
        device="cpu",
    )
    model, _ = exp.setup_experiment()
    ours = resolve_config(algo, env_id)
    # the algorithm's hyperparameters as zoo built them equal the project's resolution
    for key in ("gamma", "n_steps", "batch_size", "n_epochs", "gae_lambda", "ent_coef", "tau",
                "buffer_size", "learning_starts", "policy_delay"):
        if key in ours:
            assert getattr(model, key) == ours[key], key
    assert model.lr_schedule(1.0) == pytest.approx(ours["learning_rate"], rel=1e-12)
    pk = ours["policy_kwargs"]
    assert model.policy_kwargs["net_arch"] == pk["net_arch"]
    assert model.policy_kwargs["activation_fn"].__name__.lower() == pk["activation_fn"]
    assert exp.n_timesteps == ours["n_timesteps"]
    assert exp.env_kwargs == ours["env_kwargs"]
    # the scene ranges reach zoo's envs through the ResetOptions wrapper, normalization too
    env = model.get_env()
    assert isinstance(env, VecNormalize) == bool(ours.get("normalize"))
    single = env.unwrapped.envs[0] if hasattr(env.unwrapped, "envs") else None
    chain, e = [], single
    while e is not None:
        chain.append(e)
        e = getattr(e, "env", None)
    rw = [w for w in chain if isinstance(w, ResetOptions)]
    assert rw and rw[0].options == ours["reset_options"]
    if "alpha_range" in ours["env_kwargs"]:
        assert chain[-1].unwrapped.config.alpha_range == tuple(ours["env_kwargs"]["alpha_range"])
    env.close()


def test_project_layout_still_resolves_to_the_same_entry(tmp_path):
    """The project's own layout (every key in one entry, activation names) gives the same
    resolved config as the shipped zoo-layout file."""
    path = tmp_path / "own.yaml"
    path.write_text(
        "default:\n  n_timesteps: !!float 1e6\n  n_envs: 32\n  policy: MlpPolicy\n"
        "  batched: true\n  normalize: {norm_obs: true, norm_reward: true}\n"
        "  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}\n  n_steps: 256\n"
        "  batch_size: 1024\n  n_epochs: 10\n  learning_rate: !!float 3e-4\n  gamma: 0.995\n"
        "  gae_lambda: 0.95\n  clip_range: 0.2\n  ent_coef: 0.005\n  eval_freq: 200000\n"
        "  eval_episodes: 32\n  eval_seed: 20000\n  checkpoint_freq: 500000\n"
        "RodSleeve/Restabilize-v0:\n  n_timesteps: !!float 6e6\n  eval_freq: 250000\n"
        "  env_kwargs:\n    alpha_range: [0.33161255787892263, 0.3665191429188092]\n"
        "    reward_weights: {failure: 100.0, success: 50.0, deviation: 2.0}\n"
        "    time_tol: 0.0\n"
        "  reset_options:\n    damping: [0.04, 0.06]\n"
    )
    assert resolve_config("ppo", RESTAB, path) == resolve_config("ppo", RESTAB)


def test_zoo_keys_translate_and_bad_ones_are_clear_errors(tmp_path):
    assert parse_policy_kwargs("dict(net_arch=[64, 64], activation_fn=nn.ReLU)") == {
        "net_arch": [64, 64], "activation_fn": "relu"}
    assert parse_policy_kwargs("dict(net_arch=dict(pi=[32], vf=[64]), ortho_init=False)") == {
        "net_arch": {"pi": [32], "vf": [64]}, "ortho_init": False}
    for bad in ("__import__('os').system('true')", "dict(a=open('x'))", "dict(**x)",
                "dict(activation_fn=nn.Sigmoid2)"):
        with pytest.raises(ValueError, match="policy_kwargs"):
            parse_policy_kwargs(bad)
    path = tmp_path / "c.yaml"
    path.write_text(
        "RodSleeve/Restabilize-v0:\n  n_timesteps: 100\n  n_envs: 2\n  learning_rate: lin_1e-3\n"
        "  env_wrapper:\n    - training.wrappers.ActionDelay: {delay: [0, 1]}\n"
        "    - training.wrappers.ObservationNoise: {std: 0.01}\n"
        "rodsleeve:\n  RodSleeve/Restabilize-v0: {eval_freq: 50}\n"
    )
    cfg = resolve_config("ppo", RESTAB, path)
    assert cfg["action_delay"] == [0, 1] and cfg["observation_noise"] == 0.01
    assert cfg["learning_rate"] == "lin_1e-3" and cfg["eval_freq"] == 50
    for text, word in (
        ("  env_wrapper:\n    - gymnasium.wrappers.Nope: {}\n", "env_wrapper"),
        ("  env_wrapper:\n    - training.wrappers.ActionDelay: {delay: 3.5}\n", "action_delay"),
        ("  learning_rate: lin_x\n", "learning_rate"),
        ("  noise_type: pink\n", "noise_type"),
    ):
        path.write_text("RodSleeve/Restabilize-v0:\n  n_timesteps: 100\n  n_envs: 2\n" + text)
        with pytest.raises(ValueError, match=word):
            resolve_config("ppo", RESTAB, path)
    path.write_text("rodsleeve:\n  RodSleeve/Nope-v0: {eval_freq: 5}\n")
    with pytest.raises(ValueError, match="rodsleeve"):
        resolve_config("ppo", RESTAB, path)


def test_missing_torch_is_a_one_line_hint(tmp_path):
    """`rodsleeve train` in an interpreter where torch cannot be imported."""
    block = tmp_path / "block"
    block.mkdir()
    (block / "sitecustomize.py").write_text(
        "import sys\n"
        "class _Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('torch', 'stable_baselines3'):\n"
        "            raise ModuleNotFoundError(name)\n"
        "sys.meta_path.insert(0, _Block())\n"
    )
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(block), root]))
    r = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "train", "--out", str(tmp_path / "o")],
        check=False, capture_output=True, text=True, timeout=300, env=env, cwd=root,
    )
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1, r.stderr
    assert 'pip install -e ".[train]"' in err[0] and "torch" in err[0]
    assert not (tmp_path / "o").exists()


def test_low_noise_robust_config_differs_from_the_robust_one_only_where_it_says():
    """``ppo_robust_lowstd.yaml`` is ``ppo_robust.yaml`` (same scenes, rewards, delay 0-1,
    0.01 lbar of noise) with log_std_init -2, gamma 0.998 and 1.5M steps, nothing else; and
    the model it builds starts with that exploration noise (std exp(-2))."""
    import math

    robust = resolve_config("ppo", RESTAB, CONFIG_DIR / "ppo_robust.yaml")
    low = resolve_config("ppo", RESTAB, CONFIG_DIR / "ppo_robust_lowstd.yaml")
    changed = {k for k in robust.keys() | low.keys() if robust.get(k) != low.get(k)}
    assert changed == {"policy_kwargs", "gamma", "n_timesteps"}
    assert low["gamma"] == 0.998 and low["n_timesteps"] == 1_500_000
    assert low["policy_kwargs"] == {**robust["policy_kwargs"], "log_std_init": -2.0}
    assert low["action_delay"] == [0, 1] and low["observation_noise"] == 0.01
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from training.factory import make_vec_env
    from training.train import _policy_kwargs

    venv = make_vec_env(RESTAB, 2, 0, low["env_kwargs"], low["reset_options"])
    model = PPO("MlpPolicy", venv, policy_kwargs=_policy_kwargs(low), n_steps=8, batch_size=8)
    std = model.policy.log_std.detach().exp().numpy()
    assert std == pytest.approx([math.exp(-2.0)], rel=1e-6)


@pytest.mark.parametrize("name, expected", [
    ("ppo_robust_curriculum_time25.yaml", {"env_kwargs"}),
    ("ppo_robust_curriculum_time25_late.yaml", {"env_kwargs", "curriculum"}),
    ("ppo_robust_curriculum_time25_short.yaml", {"env_kwargs", "curriculum"}),
    ("ppo_robust_curriculum_time25_late_short.yaml", {"env_kwargs", "curriculum"}),
    ("ppo_robust_curriculum_time40_late_short.yaml", {"env_kwargs", "curriculum"}),
    ("ppo_robust_curriculum_nonorm.yaml", {"env_kwargs", "normalize"}),
])
def test_curriculum_variants_differ_from_the_curriculum_config_only_where_they_say(name,
                                                                                  expected):
    """The time-weight variants change only ``reward_weights.time`` (25 or 40; ``_late``: in the true
    task only; ``_short``: with the loose stages ending at 10/20/30% instead of 20/40/60% of
    the steps); the variant without
    VecNormalize only ``normalize`` (off) and the reward weights (the env's defaults); the
    curriculum stages, scenes, delay and noise stay; both keep the reward ranking (a success's
    lower bound above any other episode's upper bound, docs/envs.md)."""
    base = resolve_config("ppo", RESTAB, CONFIG_DIR / "ppo_robust_curriculum.yaml")
    var = resolve_config("ppo", RESTAB, CONFIG_DIR / name)
    changed = {k for k in base.keys() | var.keys() if base.get(k) != var.get(k)}
    assert changed == expected
    kw_changed = {k for k in base["env_kwargs"].keys() | var["env_kwargs"].keys()
                  if base["env_kwargs"].get(k) != var["env_kwargs"].get(k)}
    assert kw_changed == {"reward_weights"}
    # the same stages; "short": ending at half the fraction of the steps; "late": each keeping
    # the curriculum's weights (time 1)
    shorten = 0.5 if "short" in name else 1.0
    stages = [{**st, "until": st["until"] * shorten} for st in base["curriculum"]]
    if "late" in name:
        stages = [{**st, "env_kwargs": {**st["env_kwargs"],
                                        "reward_weights": base["env_kwargs"]["reward_weights"]}}
                  for st in stages]
    assert var["curriculum"] == stages
    w = {"time": 1.0, "progress": 1.0, "deviation": 1.0, "action": 0.1, "success": 5.0,
         "failure": 5.0, **var["env_kwargs"].get("reward_weights", {})}
    if "_time" in name:
        weight = 40.0 if "time40" in name else 25.0
        assert var["env_kwargs"]["reward_weights"] == {
            **base["env_kwargs"]["reward_weights"], "time": weight}
    else:
        assert "reward_weights" not in var["env_kwargs"] and var["normalize"] is False
    lowest_success = w["success"] + w["progress"] - w["time"] - w["deviation"] - w["action"]
    assert lowest_success > w["progress"]
