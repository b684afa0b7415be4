"""Where an agent stands (issue 13): the robustness table of `rodsleeve evaluate` (models x
action delay x observation noise) with a progress bar, saved baselines kept, and the trained
ranges a shipped policy is refused outside."""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from cli_helpers import train_tiny_run

import envs  # noqa: F401
from training.policies import (
    NumpyPolicy,
    PolicyMismatchError,
    load_shipped_policy,
    policy_fits_env,
    shipped_policy_path,
    shipped_scene,
)
from training.wrappers import ResetOptions

RESTAB, TILT, TRACK = "RodSleeve/Restabilize-v0", "RodSleeve/Tilt-v0", "RodSleeve/Track-v0"


# ------------------------------------------------------------------ trained ranges
def _shipped(env_id):
    return NumpyPolicy(shipped_policy_path(env_id))


@pytest.mark.parametrize("env_id", [RESTAB, TILT, TRACK])
def test_shipped_policy_fits_its_own_scene(env_id):
    env = gymnasium.make(env_id, **shipped_scene(env_id))
    assert policy_fits_env(_shipped(env_id), env) == (True, "fits")
    # and the trained damping range as reset options
    assert policy_fits_env(_shipped(env_id), env, {"damping": [0.04, 0.06]})[0]


@pytest.mark.parametrize(
    "env_id, change, options, word",
    [
        # Track at 25 deg: the old check compared the env's tilt with itself
        (TRACK, {"alpha": math.radians(25.0)}, None, "tilt"),
        (TRACK, {"reference_period": [3.0, 6.0]}, None, "reference period"),
        (TRACK, {"reference_amplitude": 0.8}, None, "reference amplitude"),
        (TRACK, {}, {"reference_period": [4.0, 7.0]}, "reference period"),
        (RESTAB, {"alpha": math.radians(18.0)}, None, "tilt"),
        (RESTAB, {"alpha_range": [math.radians(19.0), math.radians(22.0)]}, None, "tilt"),
        (RESTAB, {}, {"damping": [0.02, 0.06]}, "damping"),
        (RESTAB, {"damping": 0.1}, None, "damping"),
        (RESTAB, {"lhat": 0.7}, None, "lhat"),
        (RESTAB, {"model": "quasistatic"}, None, "model"),
        # auto is dynamic too (cfg.dynamic), but a different model from the trained modal one
        (RESTAB, {"model": "auto"}, None, "auto model"),
        (TRACK, {"model": "auto"}, None, "auto model"),
        (TILT, {"tilt_range": [math.radians(15.0), 0.5373576931288214]}, None, "tilt range"),
        (TILT, {"control_load": True}, None, "actions"),
    ],
)
def test_a_scene_outside_a_trained_range_is_refused_naming_it(env_id, change, options, word):
    kw = {**shipped_scene(env_id), **change}
    env = gymnasium.make(env_id, **kw)
    fits, reason = policy_fits_env(_shipped(env_id), env, options)
    assert not fits and word in reason, reason
    # the reason reaches a caller that loads the policy for that env
    wrapped = ResetOptions(env, options) if options else env
    with pytest.raises(PolicyMismatchError, match=word):
        load_shipped_policy(env_id, wrapped, strict=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert load_shipped_policy(env_id, wrapped) is None
    assert any(word in str(w.message) for w in caught)


def test_the_reference_model_is_the_modal_family_and_fits():
    # a modal-trained policy is valid on the converged model of the same equations
    env = gymnasium.make(RESTAB, **{**shipped_scene(RESTAB), "model": "reference"})
    assert policy_fits_env(_shipped(RESTAB), env) == (True, "fits")
    from training.policies import model_family

    assert model_family("reference") == model_family("modal") != model_family("auto")
    with pytest.raises(ValueError, match="model"):
        model_family("spectral")


def test_ranges_inside_the_trained_ones_fit():
    kw = {**shipped_scene(RESTAB), "alpha_range": [math.radians(19.5), math.radians(20.5)]}
    env = ResetOptions(gymnasium.make(RESTAB, **kw), {"damping": [0.045, 0.055]})
    assert policy_fits_env(_shipped(RESTAB), env) == (True, "fits")
    assert load_shipped_policy(RESTAB, env, strict=True) is not None


# ------------------------------------------------------------------ evaluate
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    pytest.importorskip("stable_baselines3")
    return train_tiny_run(tmp_path_factory.mktemp("evalruns"))


def test_robustness_table_and_kept_baselines(tiny_run):
    from training.evaluate import evaluate_run

    kw = dict(episodes=4, seed=100, ramp_rates=4, models=("default", "modal"),
              delays=(0, 1), noises=(0.0, 0.01))
    first = evaluate_run(tiny_run, baselines=True, **kw)
    assert len(first.robustness) == 8
    keys = {(r["model"], r["action_delay"], r["observation_noise"]) for r in first.robustness}
    assert keys == {(m, d, x) for m in ("quasistatic", "modal") for d in (0, 1)
                    for x in (0.0, 0.01)}
    own = next(r for r in first.robustness if r == {**r, "model": "quasistatic",
                                                   "action_delay": 0, "observation_noise": 0.0})
    assert own["success_rate"] == first.agent.success_rate
    assert own["mean_return"] == first.agent.mean_return
    # a delayed or noisy condition is a different experiment: its returns differ
    delayed = next(r for r in first.robustness if r["model"] == "quasistatic"
                   and r["action_delay"] == 1 and r["observation_noise"] == 0.0)
    assert delayed["mean_return"] != own["mean_return"]
    saved = json.loads((tiny_run / "evaluation_config.json").read_text())
    assert saved["baselines"] and len(saved["robustness"]) == 8
    # agent only: the saved baselines of the same episodes are kept, not overwritten
    again = evaluate_run(tiny_run, baselines=False, **kw)
    kept = json.loads((tiny_run / "evaluation_config.json").read_text())
    assert again.baselines_kept_from == "evaluation_config.json"
    assert [b["name"] for b in kept["baselines"]] == [b["name"] for b in saved["baselines"]]
    assert [b["success_rate"] for b in kept["baselines"]] == [
        b["success_rate"] for b in saved["baselines"]]
    assert kept["sweep"] == saved["sweep"]
    # agent only on other episodes: written beside, the baselines file untouched
    evaluate_run(tiny_run, baselines=False, **{**kw, "seed": 500})
    assert json.loads((tiny_run / "evaluation_config.json").read_text()) == kept
    other = json.loads((tiny_run / "evaluation_config_agent.json").read_text())
    assert other["seed"] == 500 and other["baselines"] == []


def test_evaluate_command_shows_a_progress_bar_with_an_eta(tiny_run):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    r = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "evaluate", str(tiny_run), "--episodes", "3",
         "--no-baselines", "--models", "default", "--delays", "0,1", "--noises", "0"],
        check=False, capture_output=True, text=True, timeout=600, env=env,
    )
    assert r.returncode == 0, r.stderr
    assert "rod-step" in r.stderr and "<" in r.stderr  # tqdm: [elapsed<remaining]
    assert "agent by condition" in r.stdout
    lines = [ln for ln in r.stdout.splitlines() if "quasistatic" in ln and "%" in ln]
    assert len(lines) == 2
    bad = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "evaluate", str(tiny_run), "--delays", "x"],
        check=False, capture_output=True, text=True, timeout=600, env=env,
    )
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_rollout_with_delay_equals_the_wrapped_single_env():
    """The evaluation's batched delay and noise are the wrappers' (row 0 against a single
    env driven by the same constant-ramp policy)."""
    from training.evaluate import ConstantRows, rollout
    from training.wrappers import ActionDelay, ObservationNoise

    seeds = [21, 22]
    acts = np.array([[0.07], [0.09]], dtype=np.float32).astype(np.float64)
    batch = rollout(RESTAB, {}, None, lambda v: ConstantRows(acts), seeds,
                    action_delay=1, observation_noise=0.01)
    assert batch.steps.min() > 100
    for i, s in enumerate(seeds):
        env = ObservationNoise(ActionDelay(gymnasium.make(RESTAB), 1), 0.01)
        env.reset(seed=s)
        ret, steps = 0.0, 0
        while True:
            _, r, term, trunc, info = env.step(acts[i].astype(np.float32))
            ret += r
            steps += 1
            if term or trunc:
                break
        assert steps == batch.steps[i] and ret == pytest.approx(batch.returns[i], rel=1e-12)
        assert info["restabilize_time"] == batch.restabilize_time[i]


def test_optimum_file_joins_the_baselines_on_the_same_episodes(tiny_run, tmp_path):
    """A saved schedule that is a constant rate gives exactly the constant ramp's results."""
    from training.evaluate import ConstantRows, evaluate_policies, evaluate_run, scene_settings

    opt = tmp_path / "optimum.json"
    opt.write_text(json.dumps({"best_actions": [0.3] * 40, "spec": {"tail_action": 0.3},
                               "check_time": 1.0}))
    rep = evaluate_run(tiny_run, episodes=3, seed=300, baselines=False, write=False,
                       models=("default",), delays=(0,), noises=(0.0,), optimum=str(opt))
    row = next(b for b in rep.baselines if b.kind == "optimum")
    import yaml

    cfg = yaml.safe_load((tiny_run / "config.yaml").read_text())
    kw, opts = scene_settings(cfg, "config")
    ramp = evaluate_policies(rep.env_id, kw, opts, [
        ("r", "ramp", {}, lambda v: ConstantRows(np.full((v.num_envs, 1), 0.3)))],
        [300, 301, 302])[0]
    assert row.outcomes == ramp.outcomes and row.returns == ramp.returns
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(ValueError, match="optimize"):
        evaluate_run(tiny_run, episodes=1, baselines=False, write=False, optimum=str(bad))


def test_measure_shipped_adds_the_default_model_for_a_fixed_substep_config():
    """The shipped Restabilize policy was trained at ``time_tol`` 0 (fixed substeps): the
    measurement adds the env's default model (modal at its default ``time_tol``) at delay 0
    and 1, whose episodes differ from the training model's (another time stepping)."""
    from training.measure_shipped import DEFAULT_MODEL, measure
    from training.policies import load_shipped_policy

    pol = load_shipped_policy("RodSleeve/Restabilize-v0")
    assert pol.meta["config"]["env_kwargs"]["time_tol"] == 0.0
    rows = measure("restabilize", 2, 0, 40000, progress=lambda line: None)
    keys = [(r["model"], r["action_delay"], r["noise_lbar"]) for r in rows]
    assert keys == [("modal", 0, 0.0), ("modal", 1, 0.0), ("modal", 0, 0.01),
                    (DEFAULT_MODEL, 0, 0.0), (DEFAULT_MODEL, 1, 0.0)]
    assert all(r["success_rate"] == 1.0 for r in rows)


def test_measure_sweep_aggregates_the_seeds_against_the_baseline(tmp_path):
    """``measure_shipped --sweep``: every seed's policy measured in every condition; the
    aggregate over two copies of one policy is that policy's value (IQM and both interval
    ends); the ratio is the IQM over the scripted baseline's value on the same episodes;
    a missing seed is a ValueError naming the sweep, exit code 2 on the command line."""
    import shutil

    from training.measure_shipped import DEFAULT_MODEL, main, measure_sweep

    src = pathlib.Path(__file__).parent.parent / "training" / "policies" / "restabilize.npz"
    for s in (0, 1):
        (tmp_path / "runs" / f"00_s{s}").mkdir(parents=True)
        shutil.copy(src, tmp_path / "runs" / f"00_s{s}" / "policy.npz")
    out = measure_sweep("restabilize", str(tmp_path), [0, 1], episodes=2,
                        reference_episodes=0, seed=40000, progress=lambda line: None)
    conds = ["modal d0 n0", "modal d1 n0", "modal d0 n0.01", f"{DEFAULT_MODEL} d0 n0",
             f"{DEFAULT_MODEL} d1 n0"]
    assert list(out["aggregate"]) == conds
    assert set(out["baseline"]) == {c for c in conds if not c.endswith("n0.01")}
    for c in conds:
        row = next(r for r in out["seeds"]["0"]
                   if f"{r['model']} d{r['action_delay']} n{r['noise_lbar']:g}" == c)
        t = out["aggregate"][c]["mean_restabilize_time"]
        assert t["iqm"] == pytest.approx(row["mean_restabilize_time"], rel=1e-12)
        assert t["iqm_ci"] == pytest.approx([row["mean_restabilize_time"]] * 2, rel=1e-12)
        base = out["baseline"][c.replace("n0.01", "n0")]["mean_restabilize_time"]
        assert t["iqm_over_baseline"] == pytest.approx(t["iqm"] / base, rel=1e-12)
        assert out["aggregate"][c]["success_rate"]["iqm"] == 1.0
    with pytest.raises(ValueError, match="00_s2"):
        measure_sweep("restabilize", str(tmp_path), [2], progress=lambda line: None)
    assert main(["--task", "restabilize", "--sweep", str(tmp_path), "--seeds", "5"]) == 2
    # several folders pooled: each seed from the one folder that has it
    other = tmp_path / "second"
    (other / "runs" / "00_s2").mkdir(parents=True)
    shutil.copy(src, other / "runs" / "00_s2" / "policy.npz")
    pooled = measure_sweep("restabilize", [str(tmp_path), str(other)], [0, 2], episodes=1,
                           reference_episodes=0, seed=40000, progress=lambda line: None)
    assert list(pooled["seeds"]) == ["0", "2"] and pooled["sweep"] == [str(tmp_path), str(other)]
    (other / "runs" / "00_s0").mkdir(parents=True)
    shutil.copy(src, other / "runs" / "00_s0" / "policy.npz")
    with pytest.raises(ValueError, match="seed 0 has a policy in more than one folder"):
        measure_sweep("restabilize", [str(tmp_path), str(other)], [0],
                      progress=lambda line: None)
    assert main(["--task", "restabilize", "--sweep", str(tmp_path), "--sweep", str(other),
                 "--seeds", "0"]) == 2


def test_env_default_model_rows(tiny_run):
    """``env-default``: the env's default model (modal, error control, chosen N) beside the
    run's own (here quasistatic) and the accuracy arguments left out of it."""
    from envs.base import EnvConfig
    from training.evaluate import ENV_DEFAULT_LABEL, env_default_kwargs, evaluate_run

    kw = env_default_kwargs({"model": "modal", "time_tol": 0.0, "n_modes": 4, "modes_tol": 1e-2,
                             "q": 0.3, "alpha_range": [0.33, 0.36]})
    assert kw == {"model": "modal", "q": 0.3, "alpha_range": [0.33, 0.36]}
    cfg = EnvConfig("restabilize", **kw)
    assert cfg.modes_choice is not None and cfg.model_time_tol == 1e-3
    rep = evaluate_run(tiny_run, baselines=False, write=False, episodes=2, seed=100,
                       models=("default", "env-default"), delays=(0,), noises=(0.0,))
    assert [r["model"] for r in rep.robustness] == ["quasistatic", ENV_DEFAULT_LABEL]
    with pytest.raises(ValueError, match="env-default"):
        evaluate_run(tiny_run, models=("bogus",), episodes=1)


def test_measure_shipped_gives_the_own_model_on_the_reference_episodes():
    """The reference rows run the first ``reference_episodes`` episodes; each carries the
    own model's metric on those same episodes (``<model>_same_episodes``), the number to
    compare it with (on Track the first 100 of 300 episodes are harder: 0.038 against 0.032
    over all, 0.0377 on both models over the same 100)."""
    from training.measure_shipped import measure

    rows = measure("track", 3, 2, 40000, progress=lambda line: None)
    alone = measure("track", 2, 0, 40000, progress=lambda line: None)
    own = {r["action_delay"]: r for r in alone if r["noise_lbar"] == 0.0
           and r["model"] == "modal"}
    ref = [r for r in rows if r["model"] == "reference"]
    assert [r["action_delay"] for r in ref] == [0, 1]
    for r in ref:
        key = next(k for k in r if k.endswith("_same_episodes"))
        same = r[key]["mean_tracking_error"]
        assert same == own[r["action_delay"]]["mean_tracking_error"]
        assert abs(same - r["mean_tracking_error"]) < 1e-3
