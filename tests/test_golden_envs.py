"""Env outputs against values recorded before a refactor (issue 10): bit for bit.

``python tests/test_golden_envs.py`` rewrites ``tests/data/golden_envs.json``; do that only
in a commit that changes the env's behaviour on purpose, and say so in its message.
Each case: a task, a fidelity and a fixed scene, ``N_STEPS`` steps of seeded random actions
from ``reset(seed=SEED)``; recorded: every observation, reward, termination flag, outcome
and the numeric info entries, as exact float64 reprs.
"""

import json
import pathlib
import sys

import numpy as np
import pytest

GOLDEN = pathlib.Path(__file__).parent / "data" / "golden_envs.json"
SEED = 3
N_STEPS = 25
CASES = [(task, model) for task in ("Restabilize", "Tilt", "Track")
         for model in ("quasistatic", "modal", "reference", "auto")]


def rollout(task, model, **env_kwargs):
    import gymnasium

    import envs  # noqa: F401

    if model == "modal" and "n_modes" not in env_kwargs and env_kwargs.get("time_tol") != 0.0:
        env_kwargs["n_modes"] = 4  # recorded before the default N became chosen (issue 11)
    if model == "auto" and "n_modes" not in env_kwargs and env_kwargs.get("time_tol") != 0.0:
        # recorded when auto's dynamic part took N = 3 from the measured table (substep
        # scale 0.3, the default); since then the spatial control chooses it
        env_kwargs["n_modes"] = 3
    env = gymnasium.make(f"RodSleeve/{task}-v0", model=model, **env_kwargs)
    rng = np.random.default_rng(SEED)
    obs, _ = env.reset(seed=SEED)
    rec = {"obs": [obs.astype(float).tolist()], "reward": [], "terminated": [], "info": []}
    for _ in range(N_STEPS):
        a = rng.uniform(-0.2, 0.6, env.action_space.shape).astype(np.float32)
        obs, r, te, tr, info = env.step(a)
        rec["obs"].append(obs.astype(float).tolist())
        rec["reward"].append(float(r))
        rec["terminated"].append(bool(te))
        rec["info"].append({k: (v if isinstance(v, str) else float(v))
                            for k, v in sorted(info.items())
                            if isinstance(v, (str, float, int, np.floating))})
        if te or tr:
            break
    env.close()
    return rec


@pytest.mark.parametrize("task,model", CASES)
def test_golden_env_rollout(task, model):
    golden = json.loads(GOLDEN.read_text())[f"{task}/{model}"]
    got = json.loads(json.dumps(rollout(task, model)))
    assert got == golden


if __name__ == "__main__":
    sys.path.insert(0, str(pathlib.Path(__file__).parent.parent))
    data = {f"{t}/{m}": rollout(t, m) for t, m in CASES}
    GOLDEN.write_text(json.dumps(data, indent=0, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN} ({len(data)} cases)")
