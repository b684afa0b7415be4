"""The training and evaluation surface after the second outside review (s17, defects D1-D11):
kept baselines with a NaN time, a malformed YAML config, hyperparameter ranges in configs and
``--grid``, the tensorboard part of the ``[train]`` extra, the env arguments a trained policy
is checked against, the best schedule of a failed ``optimize``, ``--cpus-per-trial`` against
the local Ray's CPUs, a bounded ``--address`` connect, the option names of ``evaluate``'s
errors, the docs' ``--models`` default and a failed ``--optimum`` file.

Every refusal is one line on stderr, exit status 2, before any run or sweep folder is made.
"""

from __future__ import annotations

import json
import math
import os
import re
import socket
import sys

import pytest
from cli_helpers import cli, refused, train_tiny_run

RESTAB, TILT = "RodSleeve/Restabilize-v0", "RodSleeve/Tilt-v0"

_cli, _refused = cli, refused


TRAIN = ["train", "--timesteps", "64", "--n-envs", "2", "--eval-freq", "0",
         "--checkpoint-freq", "0", "--no-progress"]
SWEEP = ["sweep", "--backend", "serial", "--timesteps", "64", "--n-envs", "2",
         "--eval-episodes", "1", "--eval-freq", "0", "--seeds", "0"]


# ------------------------------------------------------------------ D1 (and D11 on a run)
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    pytest.importorskip("stable_baselines3")
    return train_tiny_run(tmp_path_factory.mktemp("review2runs"))


def test_agent_only_evaluation_prints_kept_baselines_without_a_time(tiny_run, capsys):
    """D1: the documented flow (a full evaluation, then ``--no-baselines`` keeping the saved
    baselines) where a baseline never succeeds (full throttle: no time, null in the file)."""
    common = [str(tiny_run), "--episodes", "2", "--models", "default", "--delays", "0",
              "--noises", "0", "--no-progress"]
    rc, _, err = _cli(["evaluate", *common, "--ramp-rates", "2"], capsys)
    assert rc == 0, err
    saved = json.loads((tiny_run / "evaluation_config.json").read_text())
    assert any(b["mean_restabilize_time"] is None for b in saved["baselines"])
    rc, out, err = _cli(["evaluate", *common, "--no-baselines"], capsys)
    assert rc == 0, err
    assert "baselines kept from evaluation_config.json" in out
    rows = [ln for ln in out.splitlines() if ln.strip().startswith("full throttle")]
    assert len(rows) == 1 and " nan " in rows[0], out
    # the kept stats are floats again: NaN where the file has null
    from training.evaluate import _kept_baselines, scene_settings
    import yaml

    cfg = yaml.safe_load((tiny_run / "config.yaml").read_text())
    kw, opts = scene_settings(cfg, "config")
    base, _ = _kept_baselines(tiny_run / "evaluation_config.json", 10_000, 2, kw, opts)
    ft = next(b for b in base if b.name == "full throttle")
    assert math.isnan(ft.mean_restabilize_time)
    assert all(isinstance(t, float) for t in ft.restabilize_times)
    # --json keeps writing null for it
    rc, out, err = _cli(["evaluate", *common, "--no-baselines", "--json"], capsys)
    assert rc == 0, err
    assert json.loads(out)["baselines"]


def test_evaluate_refuses_a_failed_optimum_file_on_a_run(tiny_run, tmp_path, capsys):
    """D11: a failed `rodsleeve optimize` result (success false: no optimum) is refused."""
    bad = tmp_path / "o1.json"
    bad.write_text(json.dumps({"best_actions": [0.3] * 40, "spec": {"tail_action": 1.0},
                               "success": False, "status": 1, "check_time": None,
                               "message": "no schedule succeeded: no optimum"}))
    before = sorted(p.name for p in tiny_run.iterdir())
    _refused(["evaluate", str(tiny_run), "--episodes", "1", "--no-baselines", "--models",
              "default", "--delays", "0", "--noises", "0", "--no-progress", "--optimum",
              str(bad)], capsys, "optimum file", "failed",
             "success")
    assert sorted(p.name for p in tiny_run.iterdir()) == before


def test_optimum_policy_refuses_a_failed_result_and_takes_a_good_one(tmp_path):
    """D11 without a run: ``optimum_policy`` reads the file's ``success``."""
    from training.evaluate import optimum_policy

    good = {"best_actions": [0.3] * 40, "spec": {"tail_action": 1.0}, "check_time": 2.9}
    ok = tmp_path / "ok.json"
    ok.write_text(json.dumps({**good, "success": True}))
    assert optimum_policy(ok)[1] == "optimum"
    legacy = tmp_path / "legacy.json"  # files without the key (older results) still load
    legacy.write_text(json.dumps(good))
    assert optimum_policy(legacy)[1] == "optimum"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**good, "success": False, "message": "no optimum"}))
    with pytest.raises(ValueError, match="failed .*success: false"):
        optimum_policy(bad)


# ------------------------------------------------------------------ D2
@pytest.mark.parametrize("text", ["foo: [1,2\n", "a: b: c\n", "`code`\n"])
@pytest.mark.parametrize("command", ["train", "sweep"])
def test_a_config_that_is_not_yaml_is_one_line(text, command, tmp_path, capsys):
    cfg = tmp_path / "broken.yaml"
    cfg.write_text(text)
    out = tmp_path / "out"
    argv = (TRAIN if command == "train" else SWEEP) + ["--config", str(cfg), "--out", str(out)]
    _refused(argv, capsys, "broken.yaml", "not valid YAML", "line", out_dir=out)
    assert not out.exists()


# ------------------------------------------------------------------ D3
BAD_VALUES = [
    ("n_steps", -4, "integer >= 1"),
    ("n_steps", 0, "integer >= 1"),
    ("gamma", 1.5, "(0, 1]"),
    ("gamma", 0.0, "(0, 1]"),
    ("learning_rate", -1, "> 0"),
    ("learning_rate", 0, "> 0"),
    ("batch_size", 1, ">= 2"),
    ("n_epochs", 0, ">= 1"),
    ("ent_coef", -0.1, ">= 0"),
    ("clip_range", 0, "> 0"),
    ("clip_range", -0.2, "> 0"),
    ("gae_lambda", 1.5, "[0, 1]"),
    ("vf_coef", -1, ">= 0"),
    ("max_grad_norm", 0, "> 0"),
    ("target_kl", -0.01, "> 0"),
    ("n_steps", "abc", "integer"),
]


@pytest.mark.parametrize("key, value, allowed", BAD_VALUES)
def test_config_hyperparameters_out_of_range_are_refused_before_the_run_folder(
        key, value, allowed, tiny_ppo_config, tmp_path, capsys):
    import yaml

    path = tiny_ppo_config()
    data = yaml.safe_load(path.read_text())
    data[RESTAB][key] = value
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    line = _refused(TRAIN + ["--config", str(path), "--out", str(out)], capsys,
                    f"{key} = {value!r}", allowed, out_dir=out)
    assert "allowed" in line
    assert not out.exists()


@pytest.mark.parametrize("item, allowed", [
    ("gamma=1.5", "(0, 1]"),
    ("gamma=0.99,1.5", "(0, 1]"),
    ("n_steps=-4", ">= 1"),
    ("learning_rate=-1", "> 0"),
    ("ent_coef=-0.01", ">= 0"),
    ("n_epochs=0", ">= 1"),
    ("clip_range=0", "> 0"),
    ("n_envs=0", ">= 1"),
])
def test_grid_values_out_of_range_are_refused_before_the_sweep_folder(item, allowed, tmp_path,
                                                                       capsys):
    out = tmp_path / "out"
    _refused(SWEEP + ["--out", str(out), "--grid", item], capsys, "--grid",
             item.split("=")[0], allowed, out_dir=out)
    assert not out.exists()


def test_grid_batch_size_one_is_refused_before_the_sweep_folder(tmp_path, capsys):
    out = tmp_path / "out"
    _refused(SWEEP + ["--out", str(out), "--grid", "batch_size=1"], capsys, "batch_size = 1",
             ">= 2", out_dir=out)
    assert not out.exists()


def test_hyperparameter_ranges_take_the_values_sb3_takes():
    from training.config import check_hyperparameter

    def ok(algo, key, v):
        return check_hyperparameter(algo, key, v, f"{key} = {v!r} is not allowed")

    assert ok("ppo", "gamma", 1) == 1 and ok("ppo", "gamma", 0.99) == 0.99
    assert ok("ppo", "n_steps", 1024.0) == 1024 and isinstance(ok("ppo", "n_steps", 1e3), int)
    assert ok("ppo", "learning_rate", "lin_3e-4") == "lin_3e-4"
    assert ok("ppo", "clip_range_vf", None) is None and ok("ppo", "target_kl", None) is None
    assert ok("sac", "ent_coef", "auto") == "auto" and ok("sac", "ent_coef", "auto_0.1")
    assert ok("sac", "gradient_steps", -1) == -1 and ok("sac", "learning_starts", 0) == 0
    assert ok("td3", "tau", 1.0) == 1.0 and ok("td3", "policy_delay", 2) == 2
    for algo, key, v in [("sac", "ent_coef", "auto_-1"), ("sac", "ent_coef", "x"),
                         ("ppo", "ent_coef", "auto"), ("sac", "gradient_steps", 0),
                         ("td3", "tau", 0.0), ("td3", "policy_delay", 0),
                         ("ppo", "gamma", math.nan), ("ppo", "gamma", True),
                         ("ppo", "learning_rate", "lin_0")]:
        with pytest.raises(ValueError, match=re.escape(f"{key} = {v!r} is not allowed; "
                                                       "allowed: ")):
            ok(algo, key, v)


def test_every_shipped_config_is_inside_the_ranges():
    from training.config import ALGOS, CONFIG_DIR, load_config, resolve_config

    for path in sorted(CONFIG_DIR.glob("*.yaml")):
        algo = next(a for a in ALGOS if path.stem.startswith(a))
        for env_id in [k for k in load_config(algo, path) if k.startswith("RodSleeve/")]:
            resolve_config(algo, env_id, path)


# ------------------------------------------------------------------ D4
@pytest.mark.parametrize("command", ["train", "sweep"])
def test_missing_tensorboard_is_the_train_extra_hint_before_any_folder(command, monkeypatch,
                                                                       tiny_ppo_config,
                                                                       tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "tensorboard", None)  # as if not installed
    out = tmp_path / "out"
    argv = (TRAIN if command == "train" else SWEEP) + ["--config", str(tiny_ppo_config()),
                                                       "--out", str(out)]
    _refused(argv, capsys, "tensorboard", 'pip install -e ".[train]"', out_dir=out)
    assert not out.exists()


def test_the_dependency_check_covers_the_train_extra():
    """Every package of pyproject's ``[train]`` extra is checked (by its module name)."""
    import pathlib
    import tomllib

    from training.factory import TRAIN_MODULES

    py = pathlib.Path(__file__).resolve().parent.parent / "pyproject.toml"
    extra = tomllib.loads(py.read_text())["project"]["optional-dependencies"]["train"]
    names = {re.split(r"[<>=!~ \[]", e, maxsplit=1)[0].replace("-", "_") for e in extra}
    assert names == set(TRAIN_MODULES)


# ------------------------------------------------------------------ D5
@pytest.mark.parametrize("env_id, change, word", [
    (TILT, {"max_tilt_rate": 1.0}, "max_tilt_rate"),
    (TILT, {"max_tilt_rate": 0.05}, "max_tilt_rate"),
    (TILT, {"load_ramp_time": 2.0}, "load_ramp_time"),
    (RESTAB, {"load_margin": 0.5}, "load_margin"),
    (TILT, {"load_margin": 0.1}, "load_margin"),
    (RESTAB, {"action_delay": 3}, "action_delay"),
    (RESTAB, {"reward_horizon": 200.0}, "reward_horizon"),
])
def test_policy_fits_env_names_the_tilt_rate_ramp_and_the_other_dynamics_arguments(
        env_id, change, word):
    import gymnasium

    import envs  # noqa: F401
    from training.policies import (
        NumpyPolicy,
        PolicyMismatchError,
        load_shipped_policy,
        policy_fits_env,
        shipped_policy_path,
        shipped_scene,
    )

    pol = NumpyPolicy(shipped_policy_path(env_id))
    env = gymnasium.make(env_id, **{**shipped_scene(env_id), **change})
    fits, reason = policy_fits_env(pol, env)
    assert not fits and word in reason, reason
    with pytest.raises(PolicyMismatchError, match=word):
        load_shipped_policy(env_id, env, strict=True)


@pytest.mark.parametrize("env_id, change", [
    (TILT, {}),
    (TILT, {"action_delay": 1}),  # inside the trained delay [0, 1]
    (RESTAB, {"reward_horizon": 80.0}),  # the same observation scale (64 T0)
    (RESTAB, {"time_tol": 1e-3}),  # the modal family's fidelity is not compared
])
def test_policy_still_fits_where_the_dynamics_are_the_trained_ones(env_id, change):
    import gymnasium

    import envs  # noqa: F401
    from training.policies import NumpyPolicy, policy_fits_env, shipped_policy_path, shipped_scene

    env = gymnasium.make(env_id, **{**shipped_scene(env_id), **change})
    assert policy_fits_env(NumpyPolicy(shipped_policy_path(env_id)), env) == (True, "fits")


def test_fits_keys_cover_every_env_argument_that_changes_dynamics_or_actions():
    """Each env argument is either compared or listed as not compared (FITS_KEYS' comment)."""
    import inspect

    from envs.base import EnvConfig
    from training import policies

    compared = set(policies.FITS_KEYS) | {"alpha_range", "tilt_range", "reference_period",
                                          "reference_amplitude", "model", "control_load"}
    not_compared = {"n_modes", "modes_tol", "time_tol", "tolerance", "validity_tol",
                    "reward_weights", "deviation_scale", "straight_tol", "settle_tol",
                    "hold_time", "tilt_tol", "jump_dwell", "observation_noise",
                    "reward_horizon"}  # reward_horizon: through obs_scale
    args = set(inspect.signature(EnvConfig.__init__).parameters) - {"self", "task"}
    assert args <= compared | not_compared, sorted(args - compared - not_compared)
    doc = inspect.getsource(policies).split("FITS_KEYS = ")[0]
    for name in not_compared - {"reward_horizon"}:
        assert name in doc, name


# ------------------------------------------------------------------ D6
def test_optimize_without_a_success_keeps_and_reports_the_lowest_cost_schedule(monkeypatch):
    import numpy as np

    import training.optimize as O

    log = []
    orig = O.run_schedule

    def rec(env_id, kw, options, acts, seeds, cap, tail=1.0):
        t, ok, c = orig(env_id, kw, options, acts, seeds, cap, tail)
        log.append((acts.copy(), c.mean(axis=1), ok.all(axis=1)))
        return t, ok, c

    monkeypatch.setattr(O, "run_schedule", rec)
    spec = O.OptimizeSpec(population=16, iterations=4, progress=False, ramp_rates=4)
    res = O.optimize(spec)
    iters = log[:spec.iterations]
    assert not res.success and not any(ok.any() for _, _, ok in iters)
    costs = np.concatenate([c for _, c, _ in iters])
    acts = np.concatenate([a for a, _, _ in iters])
    best = np.array(res.best_actions)
    assert costs.min() < iters[0][1].min()  # a later iteration found a cheaper schedule ...
    # ... and that one is reported
    i = int(np.argmin(costs))
    np.testing.assert_allclose(best, acts[i])
    # the kept elite is it: it competes again as the first candidate of the next iteration
    it = i // spec.population
    if it + 1 < spec.iterations:
        np.testing.assert_allclose(iters[it + 1][0][0], acts[i])
    assert "lowest-cost" in res.message


# ------------------------------------------------------------------ D7, D8
def test_cpus_per_trial_above_the_local_rays_cpus_is_refused_up_front(tmp_path, capsys):
    from training.cli_experiments import SWEEP_OPTIONS
    from training.sweep import SweepSpec, _check

    with pytest.raises(ValueError, match=r"--cpus-per-trial = 2 is more than --num-cpus = 1"):
        _check(SweepSpec(num_cpus=1, cpus_per_trial=2.0), SWEEP_OPTIONS)
    n = os.cpu_count() or 1
    with pytest.raises(ValueError, match=rf"--cpus-per-trial = {n + 1} .*{n} CPU"):
        _check(SweepSpec(cpus_per_trial=float(n + 1)), SWEEP_OPTIONS)
    _check(SweepSpec(num_cpus=2, cpus_per_trial=2.0), SWEEP_OPTIONS)  # fits
    _check(SweepSpec(backend="serial", num_cpus=1, cpus_per_trial=2.0), SWEEP_OPTIONS)
    out = tmp_path / "out"
    _refused(["sweep", "--seeds", "0", "--num-cpus", "1", "--cpus-per-trial", "2", "--out",
              str(out), "--timesteps", "64"], capsys, "--cpus-per-trial", "--num-cpus",
             out_dir=out)
    assert not out.exists()


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    return port


def test_an_address_where_no_cluster_answers_fails_fast():
    import time

    from training.sweep import _probe_address

    port = _closed_port()
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=rf"--address '127.0.0.1:{port}': no Ray cluster "
                                         "answers"):
        _probe_address(f"127.0.0.1:{port}", "--address", timeout=2.0)
    assert time.perf_counter() - t0 < 5
    with pytest.raises(ValueError, match="allowed: 'auto', HOST:PORT"):
        _probe_address("nonsense", "--address")
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    try:  # something answers: the probe passes (ray.init then connects or fails)
        _probe_address(f"ray://127.0.0.1:{srv.getsockname()[1]}", "--address", timeout=2.0)
    finally:
        srv.close()


def test_the_cluster_is_joined_before_the_sweep_folder_is_made(monkeypatch, tmp_path):
    pytest.importorskip("ray")
    import training.sweep as S

    def refuse(spec, names=None):
        raise ValueError("--address: no cluster")

    monkeypatch.setattr(S, "_ray_connect", refuse)
    out = tmp_path / "out"
    spec = S.SweepSpec(seeds=(0,), timesteps=64, n_envs=2, address="127.0.0.1:1",
                       out=str(out), eval_episodes=1)
    with pytest.raises(ValueError, match="no cluster"):
        S.run_sweep(spec)
    assert not out.exists()


# ------------------------------------------------------------------ D9
@pytest.mark.parametrize("option, value, words", [
    ("--models", "foo", ("'foo'", "default, env-default")),
    ("--models", "default,foo", ("'foo'",)),
    ("--models", "", ("empty",)),
    ("--delays", "-1", ("[0, 100]",)),
    ("--delays", "101", ("[0, 100]",)),
    ("--delays", "1.5", ("integers in [0, 100]",)),
    ("--delays", "", ("empty",)),
    ("--noises", "5", ("[0, 1]",)),
    ("--noises", "nan", ("[0, 1]",)),
    ("--noises", "0,,0.01", ("empty entry",)),
])
def test_evaluate_option_errors_name_the_option(option, value, words, tmp_path, capsys):
    _refused(["evaluate", str(tmp_path), option, value], capsys, option, *words)


def test_an_empty_run_name_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    _refused(TRAIN + ["--out", str(out), "--run-name", ""], capsys, "--run-name", "non-empty",
             out_dir=out)
    _refused(TRAIN + ["--out", str(out), "--run-name", "  "], capsys, "--run-name", out_dir=out)
    assert not out.exists()


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc")
@pytest.mark.parametrize("command", ["train", "sweep"])
def test_an_out_where_no_folder_can_be_made_names_the_option(command, capsys):
    argv = (TRAIN if command == "train" else SWEEP) + ["--out", "/proc/rodsleeve-nope"]
    _refused(argv, capsys, "--out", "/proc/rodsleeve-nope")


# ------------------------------------------------------------------ D10
def test_docs_give_the_parsers_models_default():
    import argparse
    import pathlib

    from training.cli_training import add_training_parsers

    parser = argparse.ArgumentParser()
    add_training_parsers(parser.add_subparsers(dest="command"))
    ev = parser.parse_args(["evaluate", "RUN"])
    doc = (pathlib.Path(__file__).resolve().parent.parent / "docs" / "training.md").read_text()
    found = re.findall(r"`--models`\s*\(`([^`]*)`\)", doc)
    assert found and all(f == ev.models for f in found), (found, ev.models)
    assert ev.models == "default,env-default,reference"
