"""The robust configs of issue 13 (``training/configs/ppo_robust*.yaml``): each entry is the
shipped ``ppo.yaml`` entry of its task plus an action delay of 0..1 control step drawn per
episode, 0.01 lbar of position noise and fixed substeps; rl-zoo3's own loader builds it with
the delay and noise wrappers; the command in the file's header names the file and its env."""

from __future__ import annotations

import argparse
import re

import pytest

import envs  # noqa: F401
from training.config import CONFIG_DIR, resolve_config

ROBUST = [
    ("ppo_robust.yaml", "RodSleeve/Restabilize-v0"),
    ("ppo_robust_track.yaml", "RodSleeve/Track-v0"),
    ("ppo_robust_tilt.yaml", "RodSleeve/Tilt-v0"),
]
#: what a robust entry adds to the shipped one (resolved, project keys)
ADDED = {"action_delay": [0, 1], "observation_noise": 0.01}
#: project-only settings that may differ (how often a run is checkpointed)
FREE = {"checkpoint_freq"}


@pytest.mark.parametrize("name, env_id", ROBUST)
def test_robust_entry_is_the_shipped_entry_plus_delay_noise_and_fixed_substeps(name, env_id):
    shipped = resolve_config("ppo", env_id)
    robust = resolve_config("ppo", env_id, CONFIG_DIR / name)
    for key, val in ADDED.items():
        assert shipped.get(key) is None, key
        assert robust[key] == val, key
    kw = dict(robust["env_kwargs"])
    assert kw.pop("time_tol") == 0.0
    shipped_kw = dict(shipped["env_kwargs"])
    shipped_kw.pop("time_tol", None)
    assert kw == shipped_kw
    rest = set(shipped) | set(robust)
    for key in rest - set(ADDED) - FREE - {"env_kwargs"}:
        assert robust.get(key) == shipped.get(key), key


#: robust configs with a success-tolerance curriculum: (file, env id, the robust file it extends)
CURRICULUM = [
    ("ppo_robust_tilt_curriculum.yaml", "RodSleeve/Tilt-v0", "ppo_robust_tilt.yaml"),
]


@pytest.mark.parametrize("name, env_id, base", CURRICULUM)
def test_curriculum_entry_is_the_robust_entry_plus_loose_early_stages(name, env_id, base):
    """The Tilt curriculum file is the robust Tilt entry (scenes, delay, noise, fixed
    substeps, hyperparameters, reward weights) at 1.5M steps, plus stages whose success test
    is looser than the true task's; validation and the best model use the true task."""
    from training.curriculum import check_curriculum, stage_env_kwargs

    robust = resolve_config("ppo", env_id, CONFIG_DIR / base)
    cur = resolve_config("ppo", env_id, CONFIG_DIR / name)
    assert cur["n_timesteps"] == 1_500_000
    assert cur["env_kwargs"] == robust["env_kwargs"]
    for key in (set(robust) | set(cur)) - {"n_timesteps", "curriculum"} - FREE:
        assert cur.get(key) == robust.get(key), key
    stages = check_curriculum(cur["curriculum"])
    assert [s["until"] for s in stages] == [0.1, 0.2, 0.3]
    assert all(s["env_kwargs"]["settle_tol"] > 0.01 for s in stages)
    assert "settle_tol" not in cur["env_kwargs"] and "straight_tol" not in cur["env_kwargs"]
    assert stage_env_kwargs(cur, len(stages)) == cur["env_kwargs"]
    assert stage_env_kwargs(cur, 0)["alpha_range"] == cur["env_kwargs"]["alpha_range"]


@pytest.mark.parametrize("name, env_id", ROBUST + [c[:2] for c in CURRICULUM])
def test_header_command_names_the_file_and_its_env(name, env_id):
    text = (CONFIG_DIR / name).read_text()
    header = "\n".join(line for line in text.splitlines() if line.startswith("#"))
    cmd = re.search(r"rodsleeve sweep(.*?)\n#\s*\S", header.replace("\\\n#", " "), re.S)
    assert cmd, "no `rodsleeve sweep` command in the header"
    words = [w.strip("`") for w in cmd.group(1).split()]
    assert f"training/configs/{name}" in words
    assert "--seeds" in words and words[words.index("--seeds") + 1] == "0-4"
    if "--env" in words:
        assert words[words.index("--env") + 1] == env_id
    else:
        assert env_id == "RodSleeve/Restabilize-v0"  # the sweep's default env


@pytest.mark.parametrize("name, env_id", ROBUST[1:])
def test_zoo_builds_the_robust_entry_with_the_delay_and_noise_wrappers(name, env_id, tmp_path):
    pytest.importorskip("rl_zoo3")
    from rl_zoo3.exp_manager import ExperimentManager

    from training.wrappers import ActionDelay, ObservationNoise, ResetOptions

    exp = ExperimentManager(
        argparse.Namespace(), "ppo", env_id, str(tmp_path), config=str(CONFIG_DIR / name),
        hyperparams={"n_envs": 2}, eval_freq=-1, seed=0, verbose=0, device="cpu",
    )
    model, _ = exp.setup_experiment()
    ours = resolve_config("ppo", env_id, CONFIG_DIR / name)
    assert model.gamma == ours["gamma"]
    assert exp.env_kwargs == ours["env_kwargs"]
    env = model.get_env()
    chain, e = [], env.unwrapped.envs[0]
    while e is not None:
        chain.append(e)
        e = getattr(e, "env", None)
    delay = [w for w in chain if isinstance(w, ActionDelay)]
    noise = [w for w in chain if isinstance(w, ObservationNoise)]
    reset = [w for w in chain if isinstance(w, ResetOptions)]
    assert len(delay) == len(noise) == len(reset) == 1
    assert delay[0].delay_range == (0, 1)
    assert noise[0].std == 0.01
    assert reset[0].options == ours["reset_options"]
    assert chain[-1].unwrapped.config.time_tol == 0.0
    # a zoo episode sees both delays over a few resets (drawn per episode from {0, 1})
    seen = set()
    for s in range(20):
        env.unwrapped.envs[0].reset(seed=s)
        seen.add(delay[0].delay)
    assert seen == {0, 1}
    env.close()
