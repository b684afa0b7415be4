"""Multi-seed sweeps (issue 13): the aggregate estimators against known cases and rliable, and
a 2-trial sweep on a local Ray whose per-seed rows equal the serial backend's."""

from __future__ import annotations

import csv
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from tolerances import SWEEP_CI_NORMAL_REL

from training.stats import aggregate, iqm, performance_profile, stratified_bootstrap_ci


# ------------------------------------------------------------------ estimators
def test_iqm_of_a_known_sample():
    # 1..8: the middle half is 3, 4, 5, 6
    assert iqm(np.arange(1.0, 9.0)) == pytest.approx(4.5, abs=1e-12)
    # an outlier does not move the IQM, it moves the mean
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 1000.0])
    assert iqm(x) == pytest.approx(4.5, abs=1e-12)
    assert aggregate(x, use_rliable=False)["mean"] == pytest.approx(128.5)


def test_bootstrap_interval_of_the_mean_matches_the_normal_approximation():
    # for n = 400 normal scores the 95% percentile interval of the mean is mean +- 1.96 s/sqrt(n)
    rng = np.random.default_rng(3)
    x = rng.normal(2.0, 0.5, size=(400, 1))
    lo, hi = stratified_bootstrap_ci(x, np.mean, reps=4000, seed=1)
    half = 1.96 * x.std(ddof=1) / np.sqrt(len(x))
    assert (hi - lo) / 2 == pytest.approx(half, rel=SWEEP_CI_NORMAL_REL)
    assert lo < x.mean() < hi
    # a constant score has a zero-width interval
    a = aggregate(np.full(6, 0.97), use_rliable=False)
    assert a["mean_ci"] == [pytest.approx(0.97)] * 2 and a["iqm_ci"] == [pytest.approx(0.97)] * 2


def test_stratified_bootstrap_resamples_within_each_task():
    # two tasks with constant but different scores: every resample keeps each task's value,
    # so the interval of the mean over both is a single point (an unstratified bootstrap of
    # the pooled scores would not be)
    x = np.column_stack([np.zeros(5), np.ones(5)])
    lo, hi = stratified_bootstrap_ci(x, np.mean, reps=500)
    assert lo == hi == 0.5


def test_own_estimators_agree_with_rliable():
    from training.stats import _rliable

    rng = np.random.default_rng(0)
    x = rng.normal(10.0, 2.0, size=(50, 1))
    if _rliable() is None:
        # without rliable (the tune extra), the default falls back to the own estimators and
        # asking for rliable is a clear error
        assert aggregate(x, reps=200)["estimator"] == "rodsleeve"
        with pytest.raises(ValueError, match="rliable"):
            aggregate(x, reps=200, use_rliable=True)
        return
    a = aggregate(x, reps=4000, use_rliable=True)
    b = aggregate(x, reps=4000, use_rliable=False)
    assert a["estimator"] == "rliable" and b["estimator"] == "rodsleeve"
    assert a["iqm"] == pytest.approx(b["iqm"], rel=1e-12)
    half = (b["iqm_ci"][1] - b["iqm_ci"][0]) / 2
    for k in ("mean_ci", "iqm_ci"):
        for i in range(2):  # two bootstrap runs: agree to a tenth of the half width
            assert a[k][i] == pytest.approx(b[k][i], abs=0.1 * half)


def test_performance_profile_counts_runs_above_each_threshold():
    x = np.array([0.2, 0.5, 0.9, 1.0])
    p, lo, hi = performance_profile(x, [0.0, 0.5, 0.95], reps=200)
    assert p.tolist() == [1.0, 0.5, 0.25]
    assert (lo <= p).all() and (p <= hi).all()
    p, _, _ = performance_profile(np.array([3.0, np.nan, 5.0]), [4.0], lower_is_better=True)
    assert p.tolist() == [pytest.approx(1 / 3)]


def test_nan_scores_are_dropped_and_counted():
    a = aggregate([1.0, np.nan, 3.0], use_rliable=False)
    assert a["n"] == 2 and a["mean"] == 2.0


# ------------------------------------------------------------------ the command
def _sweep(tmp_path, cfg, backend, name):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    r = subprocess.run(
        [sys.executable, "-m", "training.cli_experiments", "sweep", "--config", str(cfg),
         "--seeds", "0-1", "--eval-episodes", "8", "--out", str(tmp_path), "--name", name,
         "--backend", backend, "--json", "--reps", "500"],
        check=False, capture_output=True, text=True, timeout=600, env=env,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)


@pytest.mark.slow
def test_two_trial_sweep_on_local_ray_gathers_results_in_the_folder(tmp_path, tiny_ppo_config):
    pytest.importorskip("ray")
    cfg = tiny_ppo_config()
    res = _sweep(tmp_path, cfg, "ray", "on_ray")
    d = tmp_path / "on_ray"
    for f in ("sweep.yaml", "trials.csv", "sweep.json", "performance_profile.png"):
        assert (d / f).is_file(), f
    assert (d / "ray" / "tune").is_dir()
    rows = list(csv.DictReader(open(d / "trials.csv")))
    assert [int(r["seed"]) for r in rows] == [0, 1]
    for r in rows:  # each trial's run folder is in the sweep folder
        assert pathlib.Path(r["run_dir"]).parent.resolve() == (d / "runs").resolve()
        assert (pathlib.Path(r["run_dir"]) / "policy.npz").is_file()
        assert 0.0 <= float(r["success_rate"]) <= 1.0
        # the local Ray runs trials at the driver's priority, not at Ray's worker niceness 15
        assert int(r["niceness"]) == os.nice(0)
    agg = res["aggregates"]["default"]
    sr = [float(r["success_rate"]) for r in rows]
    assert agg["success_rate"]["mean"] == pytest.approx(np.mean(sr))
    assert agg["n_trials"] == 2
    # the same trials without Ray give the same per-seed results (training is reproducible)
    ser = _sweep(tmp_path, cfg, "serial", "serial")
    for a, b in zip(res["rows"], ser["rows"]):
        for k in ("seed", "success_rate", "mean_time", "timesteps"):
            assert a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]), k


def test_missing_ray_or_bad_seeds_are_one_line_errors(tmp_path, capsys):
    from training.cli_experiments import main

    rc = main(["sweep", "--seeds", "a-b", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--seeds" in err[0]
    rc = main(["sweep", "--grid", "learning_rat=1e-4", "--out", str(tmp_path), "--backend",
               "serial"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "learning_rat" in err[0]
    assert not any(tmp_path.iterdir())


def test_experiment_registration_is_lightweight():
    code = ("import argparse, sys; import training.cli_experiments as c; "
            "p = argparse.ArgumentParser(); c.add_experiment_parsers(p.add_subparsers()); "
            "heavy = [m for m in ('ray', 'torch', 'stable_baselines3', 'numba', 'rliable') "
            "if m in sys.modules]; print(heavy); sys.exit(1 if heavy else 0)")
    r = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_train_and_sweep_share_their_run_options():
    """The options both commands declare through training.args.add_run_arguments parse to
    the same values; the env ids they offer are the registered ones."""
    import argparse

    import envs
    from training.args import CLI_ENV_IDS
    from training.cli_experiments import add_experiment_parsers
    from training.cli_training import add_training_parsers

    assert CLI_ENV_IDS == envs.ENV_IDS
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    add_training_parsers(sub)
    add_experiment_parsers(sub)
    shared = ["--env", "RodSleeve/Tilt-v0", "--algo", "sac", "--timesteps", "64", "--n-envs",
              "2", "--config", "c.yaml", "--model", "auto", "--eval-freq", "0"]
    want = dict(env="RodSleeve/Tilt-v0", algo="sac", timesteps=64, n_envs=2, config="c.yaml",
                model="auto", eval_freq=0)
    for command in ("train", "sweep"):
        got = vars(parser.parse_args([command, *shared]))
        assert {k: got[k] for k in want} == want, command
        defaults = vars(parser.parse_args([command]))
        assert defaults["env"] == CLI_ENV_IDS[0] and defaults["algo"] == "ppo"
        assert all(defaults[k] is None for k in ("timesteps", "n_envs", "config", "model",
                                                 "eval_freq")), command


def test_grid_sweep_serially_trains_every_point_on_every_seed(tmp_path, tiny_ppo_config):
    """2 grid points x 1 seed without Ray: the points' rows and aggregates are kept apart,
    and a grid value reaches the trial's resolved config."""
    import yaml

    from training.sweep import SweepSpec, run_sweep

    cfg = tiny_ppo_config(n_timesteps=1024)
    res = run_sweep(SweepSpec(config=str(cfg), seeds=(3,), grid={"n_epochs": [1, 2]},
                              eval_episodes=2, out=str(tmp_path), name="grid", backend="serial",
                              reps=200))
    assert [r["point"] for r in res.rows] == ["n_epochs=1", "n_epochs=2"]
    assert set(res.aggregates) == {"n_epochs=1", "n_epochs=2"}
    for r, epochs in zip(res.rows, (1, 2)):
        run_cfg = yaml.safe_load((pathlib.Path(r["run_dir"]) / "config.yaml").read_text())
        assert run_cfg["n_epochs"] == epochs and r["seed"] == 3


def test_sweep_evaluates_at_every_requested_delay(tmp_path, tiny_ppo_config):
    """``eval_delays=(0, 1)``: the row has the delay-1 metrics, equal to evaluating the saved
    agent at one step of delay on the same episodes; the CSV and the aggregates carry them."""
    import csv

    from training.evaluate import (
        agent_policy,
        evaluate_policies,
        load_run,
        nominal_scene_time,
        scene_settings,
    )
    from training.sweep import SweepSpec, run_sweep

    cfg = tiny_ppo_config(n_timesteps=1024)
    res = run_sweep(SweepSpec(config=str(cfg), seeds=(5,), eval_episodes=3, eval_seed=777,
                              eval_delays=(0, 1), out=str(tmp_path), name="delays",
                              backend="serial", reps=200))
    (row,) = res.rows
    run = load_run(row["run_dir"], "best")
    env_kwargs, options = scene_settings(run.config, "config")
    for d, key in ((0, "success_rate"), (1, "success_rate_d1")):
        st = evaluate_policies(run.env_id, env_kwargs, options,
                               [("agent", "agent", {}, agent_policy(run.model, run.vecnormalize))],
                               [777, 778, 779], action_delay=d)[0]
        assert row[key] == st.success_rate
        assert row["mean_time" if d == 0 else "mean_time_d1"] == pytest.approx(
            st.mean_restabilize_time, nan_ok=True)
    header = next(csv.reader(open(pathlib.Path(res.sweep_dir) / "trials.csv")))
    assert {"success_rate_d1", "mean_time_d1", "tracking_error_d1", "nominal_time",
            "nominal_time_d1"} <= set(header)
    for d, key in ((0, "nominal_time"), (1, "nominal_time_d1")):
        assert row[key] == nominal_scene_time(run.env_id, run.config,
                                              agent_policy(run.model, run.vecnormalize), 777,
                                              action_delay=d)[0]
    assert res.aggregates["default"]["success_rate_d1"]["n"] == 1


@pytest.mark.parametrize("delays", [(), (0, 0), (-1,), (0, 101)])
def test_bad_eval_delays_are_refused_naming_them(tmp_path, delays):
    from training.sweep import SweepSpec, run_sweep

    with pytest.raises(ValueError, match="eval_delays"):
        run_sweep(SweepSpec(eval_delays=delays, out=str(tmp_path), backend="serial"))


def test_nominal_scene_time_is_the_fixed_scene_episode_or_the_time_limit():
    """``nominal_scene_time`` runs the config's nominal scene (its tilt range and reset
    options removed): the oracle-informed schedule succeeds there at the time a plain env at
    the nominal tilt gives, seed for seed; a policy that never loads times out and counts as
    the episode's time limit; Track has no time to success."""
    import gymnasium
    import math

    import envs
    from envs.policies import OracleRampPolicy
    from training.evaluate import PerRow, nominal_scene_time

    env_id = "RodSleeve/Restabilize-v0"
    config = {"env_kwargs": {"alpha_range": [math.radians(19.0), math.radians(21.0)],
                             "time_tol": 0.0},
              "reset_options": {"damping": [0.04, 0.06]}}
    t, outcome = nominal_scene_time(env_id, config, lambda v: PerRow(v, OracleRampPolicy), 7)
    env = gymnasium.make(env_id, time_tol=0.0)
    obs, info = env.reset(seed=7)
    assert info["alpha"] == pytest.approx(math.radians(20.0))
    pol = OracleRampPolicy(env)
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        if term or trunc:
            break
    env.close()
    assert outcome == "success" == info["outcome"]
    assert t == pytest.approx(info["restabilize_time"], abs=1e-12) and 20.0 < t < 75.0
    zero = lambda v: (lambda obs: np.zeros((v.num_envs, 1)))  # noqa: E731
    t0, out0 = nominal_scene_time(env_id, config, zero, 7)
    assert out0 == "timeout"
    assert t0 == pytest.approx(envs.MAX_EPISODE_STEPS[env_id] * 0.05)
    with pytest.raises(ValueError, match="env_id"):
        nominal_scene_time("RodSleeve/Track-v0", {}, zero, 7)


def test_a_trial_crash_keeps_the_folder_marked_failed(tmp_path, tiny_ppo_config, monkeypatch):
    """A trial that crashes after the up-front checks: the error names the kept folder, which
    is marked by sweep_failed.json (with the finished trials' rows), and has no results."""
    from training import sweep as sw

    calls = []

    def fake_trial(config):
        calls.append(config["seed"])
        if len(calls) == 2:
            raise RuntimeError("trial exploded")
        row = dict.fromkeys(sw._row_keys((0,)), 0.0)
        row.update(point="", point_id=config["point_id"], seed=config["seed"])
        return row

    monkeypatch.setattr(sw, "run_trial", fake_trial)
    cfg = tiny_ppo_config(n_timesteps=1024)
    with pytest.raises(RuntimeError, match=r"trial exploded \(the sweep folder .* is kept, "
                                           r"marked by sweep_failed.json: 1 of 3 trials"):
        sw.run_sweep(sw.SweepSpec(config=str(cfg), seeds=(0, 1, 2), eval_episodes=2,
                                  out=str(tmp_path), name="boom", backend="serial", reps=200))
    assert calls == [0, 1]
    folder = tmp_path / "boom"
    info = json.loads((folder / sw.FAILED_NAME).read_text())
    assert info["finished"] == 1 and info["trials"] == 3 and "trial exploded" in info["error"]
    with open(folder / "trials_partial.csv", newline="") as fh:
        assert [int(r["seed"]) for r in csv.DictReader(fh)] == [0]
    assert not (folder / "trials.csv").exists() and not (folder / "sweep.json").exists()
    assert (folder / "sweep.yaml").exists()
