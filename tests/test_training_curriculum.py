"""The success-tolerance curriculum (issue 13, training/curriculum.py): the config entry is
checked, the training env's settle test really changes at the stage boundaries, seeded
training with a curriculum is repeatable, and validation stays on the true task."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
import yaml

from training.config import resolve_config
from training.curriculum import check_curriculum, stage_env_kwargs

RESTAB = "RodSleeve/Restabilize-v0"
STAGES = [{"until": 0.25, "env_kwargs": {"settle_tol": 0.05}},
          {"until": 0.5, "env_kwargs": {"settle_tol": 0.025, "straight_tol": 0.02}}]


def _curriculum_config(tiny_ppo_config, tmp_path, stages=STAGES, **kw):
    path = tiny_ppo_config("cur.yaml", **kw)
    data = yaml.safe_load(path.read_text())
    data["rodsleeve"][RESTAB] = {"curriculum": stages}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_shipped_curriculum_config_resolves():
    cfg = resolve_config("ppo", RESTAB, "training/configs/ppo_robust_curriculum.yaml")
    stages = check_curriculum(cfg["curriculum"])
    assert [s["until"] for s in stages] == sorted(s["until"] for s in stages)
    assert all(s["env_kwargs"]["settle_tol"] > 0.01 for s in stages)
    # the true task (the config's own env_kwargs, what validation uses) keeps the default 0.01
    assert "settle_tol" not in cfg["env_kwargs"]
    assert stage_env_kwargs(cfg, len(stages)) == cfg["env_kwargs"]
    assert stage_env_kwargs(cfg, 0)["settle_tol"] == stages[0]["env_kwargs"]["settle_tol"]
    assert stage_env_kwargs(cfg, 0)["alpha_range"] == cfg["env_kwargs"]["alpha_range"]


@pytest.mark.parametrize(
    ("entry", "match"),
    [
        ({"until": 0.5}, r"curriculum = \{'until': 0.5\} is not allowed"),
        ([{"until": 0.5}], r"curriculum\[0\] = \['until'\] is not allowed"),
        ([{"until": 0.5, "env_kwargs": {"settle_tol": 0.05}, "x": 1}], r"curriculum\[0\]"),
        ([{"until": 1.0, "env_kwargs": {"settle_tol": 0.05}}], r"curriculum\[0\]\.until = 1\.0"),
        ([{"until": 0.0, "env_kwargs": {"settle_tol": 0.05}}], r"curriculum\[0\]\.until = 0\.0"),
        ([{"until": "0.3", "env_kwargs": {"settle_tol": 0.05}}],
         r"curriculum\[0\]\.until = '0\.3'"),
        ([{"until": 0.6, "env_kwargs": {"settle_tol": 0.05}},
          {"until": 0.3, "env_kwargs": {"settle_tol": 0.02}}],
         r"curriculum\[1\]\.until = 0\.3 is not allowed; allowed: in \(0\.6, 1\)"),
        ([{"until": 0.3, "env_kwargs": {}}], r"curriculum\[0\]\.env_kwargs = \{\}"),
        ([{"until": 0.3, "env_kwargs": {"settle_tolerance": 0.05}}],
         r"curriculum\[0\]\.env_kwargs has the key 'settle_tolerance'"),
    ],
)
def test_malformed_curriculum_is_a_clear_error(entry, match):
    with pytest.raises(ValueError, match=match):
        resolve_config("ppo", RESTAB, overrides={"curriculum": entry})


def test_bad_stage_value_is_refused_before_training(tmp_path, tiny_ppo_config):
    pytest.importorskip("torch")
    from training.args import TrainArgs
    from training.train import train

    cfg = _curriculum_config(tiny_ppo_config, tmp_path,
                             stages=[{"until": 0.3, "env_kwargs": {"settle_tol": 0.05}},
                                     {"until": 0.6, "env_kwargs": {"settle_tol": 5.0}}])
    with pytest.raises(ValueError, match="settle_tol"):
        train(TrainArgs(env_id=RESTAB, algo="ppo", config=str(cfg), out=str(tmp_path / "r"),
                        progress=False, export=False))
    assert not (tmp_path / "r").exists()  # nothing written


def _policy_weights(run_dir):
    import torch

    with zipfile.ZipFile(run_dir / "final_model.zip") as z:
        state = torch.load(io.BytesIO(z.read("policy.pth")), map_location="cpu")
    return {k: v.numpy() for k, v in state.items()}


@pytest.mark.slow
def test_stages_switch_the_env_and_validation_stays_true(tmp_path, tiny_ppo_config, monkeypatch):
    """4 rollouts of 8 rods x 128 steps: settle_tol 0.05 on the first, 0.025 (straight_tol
    0.02) on the second, the true 0.01 on the last two, in the env's own kernel constants;
    every validation rollout gets the config's env_kwargs (no settle_tol, no straight_tol);
    the VecNormalize statistics carry over; seeded runs repeat to the bit."""
    pytest.importorskip("torch")
    from envs import _kernels as kernels
    from training import curriculum, evaluate
    from training.args import TrainArgs
    from training.train import train

    seen, validated, counts = [], [], []
    on_step = curriculum.CurriculumCallback._on_step
    on_rollout_end = curriculum.CurriculumCallback._on_rollout_end

    def spy_step(self):
        env = self.training_env
        consts = env.get_attr("_consts")[0]
        seen.append((self.num_timesteps, float(env.get_attr("config")[0].settle_tol),
                     float(np.unique(consts[:, kernels.C_SETTLE_TOL]).item()),
                     float(np.unique(consts[:, kernels.C_STRAIGHT_TOL]).item())))
        return on_step(self)

    def spy_rollout_end(self):
        before = self.training_env.obs_rms.count
        on_rollout_end(self)
        counts.append((before, self.training_env.obs_rms.count))

    rollout = evaluate.rollout

    def spy_rollout(env_id, env_kwargs, *a, **k):
        validated.append(dict(env_kwargs or {}))
        return rollout(env_id, env_kwargs, *a, **k)

    monkeypatch.setattr(curriculum.CurriculumCallback, "_on_step", spy_step)
    monkeypatch.setattr(curriculum.CurriculumCallback, "_on_rollout_end", spy_rollout_end)
    monkeypatch.setattr(evaluate, "rollout", spy_rollout)
    cfg = _curriculum_config(tiny_ppo_config, tmp_path, n_timesteps=4096, eval_freq=1024,
                             robust=True)

    def run(name):
        res = train(TrainArgs(env_id=RESTAB, algo="ppo", config=str(cfg), seed=3,
                              out=str(tmp_path), run_name=name, progress=False, export=False))
        return tmp_path / name, res

    run_a, res_a = run("a")
    assert res_a.timesteps == 4096
    steps = np.array([s[0] for s in seen])
    for lo, hi, settle, straight in [(0, 1024, 0.05, 0.01), (1024, 2048, 0.025, 0.02),
                                     (2048, 4096, 0.01, 0.01)]:
        rows = [s for s in seen if lo < s[0] <= hi]
        assert len(rows) == (hi - lo) // 8, (lo, hi, len(rows))  # one per vector step
        assert all(r[1:] == (settle, settle, straight) for r in rows), (lo, hi, set(rows[0][1:]))
    assert steps.max() == 4096
    # the statistics are the same object's, carried over the switch (VecNormalize.reset
    # adds the new stage's first observations)
    assert all(after >= before > 0 for before, after in counts)
    assert validated and all(kw.get("settle_tol", 0.01) == 0.01 and "straight_tol" not in kw
                             for kw in validated)
    rows = (run_a / "curriculum.csv").read_text().splitlines()
    assert [r.split(",")[:4] for r in rows[1:]] == [
        ["0", "0", "0.05", "0.01"], ["1", "1024", "0.025", "0.02"], ["2", "2048", "0.01", "0.01"]]
    saved = yaml.safe_load((run_a / "config.yaml").read_text())
    assert "settle_tol" not in saved["env_kwargs"] and saved["curriculum"] == STAGES

    run_b, _ = run("b")
    wa, wb = _policy_weights(run_a), _policy_weights(run_b)
    assert wa.keys() == wb.keys() and len(wa) > 6
    for k in wa:
        assert np.array_equal(wa[k], wb[k]), f"{k} differs between two seeded curriculum runs"
    assert (run_a / "evaluations.csv").read_text().split("\n")[1].split(",")[2:] == (
        run_b / "evaluations.csv").read_text().split("\n")[1].split(",")[2:]
