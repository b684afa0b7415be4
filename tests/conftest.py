import os
import pathlib

# Small dense eigenproblems (the spectral stability method, the model's linearization) run
# ~5x slower with OpenBLAS's default threading on 2 shared cores than on one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest

DATA = pathlib.Path(__file__).parent / "data"

# Hypothesis: deterministic in CI, a stated budget.
try:
    from hypothesis import settings

    settings.register_profile("ci", derandomize=True, deadline=None, max_examples=40)
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
except ImportError:  # pragma: no cover
    pass


@pytest.fixture(scope="session")
def data_dir():
    return DATA


# ------------------------------------------------------------------ small training configs
def tiny_ppo_entry(n_timesteps=2048, eval_freq=100_000, robust=False):
    """The shipped Restabilize PPO entry (rl-zoo3 layout) with a small budget: 8 rods x 128
    steps per update, a [32, 32] net, two validation episodes. ``robust``: the shipped
    robust variant's extras (linear learning-rate decay, entropy bonus, action delay 0-1,
    observation noise 0.01). Returns the config as a dict."""
    entry = {
        "n_timesteps": n_timesteps,
        "n_envs": 8,
        "policy": "MlpPolicy",
        "normalize": {"norm_obs": True, "norm_reward": True},
        "policy_kwargs": "dict(net_arch=[32, 32], activation_fn=nn.Tanh)",
        "n_steps": 128,
        "batch_size": 256,
        "n_epochs": 2,
    }
    wrappers = [{"training.wrappers.ResetOptions": {"options": {"damping": [0.04, 0.06]}}}]
    if robust:
        entry.update({"learning_rate": "lin_3e-4", "ent_coef": 0.005})
        wrappers += [{"training.wrappers.ActionDelay": {"delay": [0, 1]}},
                     {"training.wrappers.ObservationNoise": {"std": 0.01}}]
    entry["env_kwargs"] = {
        "alpha_range": [0.33161255787892263, 0.3665191429188092],
        "reward_weights": {"failure": 100.0, "success": 50.0, "deviation": 2.0},
    }
    entry["env_wrapper"] = wrappers
    return {"RodSleeve/Restabilize-v0": entry,
            "rodsleeve": {"default": {"eval_freq": eval_freq, "eval_episodes": 2,
                                      "checkpoint_freq": 100_000}}}


@pytest.fixture
def tiny_ppo_config(tmp_path):
    """A factory: ``tiny_ppo_config(name, **kw)`` writes :func:`tiny_ppo_entry` (``kw``) as
    YAML to ``tmp_path / name`` and returns the path."""
    import yaml

    def write(name="tiny.yaml", **kw):
        path = tmp_path / name
        path.write_text(yaml.safe_dump(tiny_ppo_entry(**kw), sort_keys=False))
        return path

    return write


@pytest.fixture
def kept_figures(monkeypatch):
    """The figures the plotting functions close, kept open for inspection (closed after)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kept = []
    real_close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    yield kept
    for fig in kept:
        real_close(fig)
