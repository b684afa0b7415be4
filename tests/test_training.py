"""Training (issue 5): configs, run folders, evaluation, the numpy policy, the command line.

Cheap by construction: tiny budgets on the quasistatic model (microseconds a step).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from tolerances import POLICY_NUMPY_VS_SB3

import rodsleeve_cli

RESTAB = "RodSleeve/Restabilize-v0"
ENV_IDS = ("RodSleeve/Restabilize-v0", "RodSleeve/Tilt-v0", "RodSleeve/Track-v0")


def _rodsleeve(args, cwd, timeout=600):
    """Run the console entry point in a subprocess (its own interpreter, as a user would)."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", *args],
        check=False,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )



def _strict_json(text):
    """RFC 8259 JSON: ``NaN``/``Infinity`` (which Python's json writes) are refused."""

    def refuse(name):
        raise ValueError(f"non-JSON constant {name} in the output")

    return json.loads(text, parse_constant=refuse)

@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    """A tiny PPO run on the quasistatic Restabilize, trained in a subprocess."""
    root = tmp_path_factory.mktemp("runs")
    r = _rodsleeve(
        [
            "train",
            "--env",
            RESTAB,
            "--algo",
            "ppo",
            "--timesteps",
            "1024",
            "--n-envs",
            "4",
            "--model",
            "quasistatic",
            "--out",
            str(root),
            "--run-name",
            "smoke_{algo}_s{seed}",
            "--seed",
            "3",
            "--eval-freq",
            "512",
            "--eval-episodes",
            "2",
            "--checkpoint-freq",
            "512",
            "--no-progress",
            "--json",
        ],
        cwd=root,
    )
    assert r.returncode == 0, r.stderr
    res = _strict_json(r.stdout)
    return root / "smoke_ppo_s3", res


# ------------------------------------------------------------------ train, save, evaluate
def test_smoke_train_writes_the_run_folder(smoke_run):
    run, res = smoke_run
    assert res["success"] and res["timesteps"] >= 1024 and res["run_dir"].endswith("smoke_ppo_s3")
    for name in (
        "config.yaml",
        "args.yaml",
        "best_model.zip",
        "best_vecnormalize.pkl",
        "final_model.zip",
        "final_vecnormalize.pkl",
        "evaluations.csv",
        "train_result.json",
        "policy.npz",
        "logs/progress.csv",
    ):
        assert (run / name).is_file(), name
    assert any(p.name.startswith("events.out.tfevents") for p in (run / "logs").iterdir())
    ckpts = sorted(p.name for p in (run / "checkpoints").iterdir())
    assert "model_512_steps.zip" in ckpts and "model_vecnormalize_512_steps.pkl" in ckpts
    import yaml

    cfg = yaml.safe_load((run / "config.yaml").read_text())
    args = yaml.safe_load((run / "args.yaml").read_text())
    assert cfg["env_kwargs"]["model"] == "quasistatic" and cfg["n_timesteps"] == 1024
    assert cfg["n_envs"] == 4 and args["seed"] == 3 and args["algo"] == "ppo"
    curve = (run / "evaluations.csv").read_text().splitlines()
    assert len(curve) >= 3  # header, the validation at 512 steps, the one at the end


def test_evaluate_and_reload_from_another_folder(smoke_run, tmp_path):
    """Copy the run folder elsewhere, evaluate it from a third working directory, and reload
    the model: it gives the same actions as the original."""
    run, _ = smoke_run
    moved = tmp_path / "elsewhere" / "copied_run"
    shutil.copytree(run, moved)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    r = _rodsleeve(
        ["evaluate", str(moved), "--episodes", "3", "--ramp-rates", "3", "--json"], cwd=cwd
    )
    assert r.returncode == 0, r.stderr
    rep = _strict_json(r.stdout)
    assert rep["episodes"] == 3 and rep["env_id"] == RESTAB
    names = [b["name"] for b in rep["baselines"]]
    assert "oracle schedule" in names and "full throttle" in names
    assert len(rep["sweep"]["rates"]) >= 3
    for pol in [rep["agent"], *rep["baselines"]]:
        assert 0.0 <= pol["success_rate"] <= 1.0
        assert sum(pol["failures"].values()) == round(3 * (1 - pol["success_rate"]))
    assert (moved / "evaluation_config.json").is_file()

    from training.evaluate import load_run

    a, b = load_run(run), load_run(moved)
    obs = np.random.default_rng(0).uniform(-1, 1, (8, 16)).astype(np.float32)
    pa = a.model.predict(a.vecnormalize.normalize_obs(obs), deterministic=True)[0]
    pb = b.model.predict(b.vecnormalize.normalize_obs(obs), deterministic=True)[0]
    np.testing.assert_array_equal(pa, pb)


def test_exported_policy_reproduces_the_trained_run(smoke_run):
    """``policy.npz``, written by ``rodsleeve train`` through the export that made the shipped
    files, gives the reloaded SB3 model's deterministic actions on the env's observations."""
    import gymnasium

    import envs  # noqa: F401
    from training.evaluate import load_run
    from training.policies import NumpyPolicy

    run = load_run(smoke_run[0])
    pol = NumpyPolicy(smoke_run[0] / "policy.npz")
    assert pol.meta["env_id"] == RESTAB and pol.meta["which"] == "best"
    assert pol.meta["train_result"]["timesteps"] == smoke_run[1]["timesteps"]
    env = gymnasium.make(RESTAB, model="quasistatic")
    obs, o = [], env.reset(seed=1)[0]
    for i in range(60):
        obs.append(o)
        o, _, term, trunc, _ = env.step(pol(o))
        if term or trunc:
            o = env.reset(seed=100 + i)[0]
    obs = np.array(obs)
    assert np.ptp(run.vecnormalize.obs_rms.mean) > 0  # normalization is not the identity
    want, _ = run.model.predict(run.vecnormalize.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(pol(obs), want, rtol=0, atol=POLICY_NUMPY_VS_SB3)


def test_evaluation_is_deterministic_for_a_fixed_seed(smoke_run):
    from training.evaluate import evaluate_run

    kw = {"episodes": 3, "seed": 123, "ramp_rates": 3, "write": False}
    r1 = evaluate_run(smoke_run[0], **kw).to_dict(per_episode=True)
    r2 = evaluate_run(smoke_run[0], **kw).to_dict(per_episode=True)
    for r in (r1, r2):
        r.pop("wall_s")
    assert r1 == r2
    r3 = evaluate_run(smoke_run[0], **{**kw, "seed": 124}).to_dict(per_episode=True)
    assert r3["seed"] == 124


def test_rollout_episodes_equal_single_envs():
    """Episode ``e`` of an evaluation is the single env reset with ``seed + e`` and the
    run's reset options (the same scene for every policy)."""
    import gymnasium

    import envs  # noqa: F401
    from training.evaluate import ConstantRows, rollout

    kw = {"model": "quasistatic", "alpha_range": (math.radians(18), math.radians(22))}
    seeds = [5, 9]
    batch = rollout(
        RESTAB, kw, None, lambda v: ConstantRows(np.full((2, 1), 0.05, np.float32)), seeds
    )
    for i, s in enumerate(seeds):
        env = gymnasium.make(RESTAB, **kw)
        env.reset(seed=s)
        ret, n = 0.0, 0
        while True:
            _, r, term, trunc, info = env.step(np.array([0.05], np.float32))
            ret += r
            n += 1
            if term or trunc:
                break
        assert batch.steps[i] == n and batch.returns[i] == ret
        assert batch.restabilize_time[i] == info["restabilize_time"]


def test_batched_and_dummy_vec_env_routes_agree():
    """The native batched env and SB3's DummyVecEnv of thunks give the same episodes for
    the same seed, reset options (a damping range) included."""
    from training.factory import make_vec_env

    kw = {"model": "modal", "alpha_range": (math.radians(19), math.radians(21))}
    opts = {"damping": (0.04, 0.06)}
    a = make_vec_env(RESTAB, 3, 7, kw, opts, batched=True)
    b = make_vec_env(RESTAB, 3, 7, kw, opts, batched=False)
    oa, ob = a.reset(), b.reset()
    np.testing.assert_array_equal(oa, ob)
    act = np.full((3, 1), 0.3, dtype=np.float32)
    for _ in range(40):
        ra, rb = a.step(act), b.step(act)
        np.testing.assert_array_equal(ra[0], rb[0])
        np.testing.assert_array_equal(ra[1], rb[1])
    assert len({float(x) for x in oa[:, 2]}) == 3  # three different tilts were drawn


# ------------------------------------------------------------------ configs and errors
@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_config_resolves(algo, env_id):
    from training.config import resolve_config

    cfg = resolve_config(algo, env_id)
    assert cfg["n_timesteps"] > 0 and cfg["n_envs"] > 0


def test_unknown_config_key_is_a_clear_error(tmp_path):
    from training.config import resolve_config

    path = tmp_path / "bad.yaml"
    path.write_text("default:\n  n_timesteps: 100\n  n_envs: 2\n  learning_rat: 0.001\n")
    with pytest.raises(ValueError, match="learning_rat"):
        resolve_config("ppo", RESTAB, path)
    path.write_text("default:\n  n_timesteps: 100\n  n_envs: 2\n  env_kwargs: {alpah: 0.3}\n")
    with pytest.raises(ValueError, match="alpah"):
        resolve_config("ppo", RESTAB, path)
    path.write_text("RodSleeve/Nope-v0:\n  n_envs: 2\n")
    with pytest.raises(ValueError, match="Nope"):
        resolve_config("ppo", RESTAB, path)


def test_unknown_env_id_and_algo_are_clear_errors():
    from training.config import resolve_config

    with pytest.raises(ValueError, match="RodSleeve/Nope-v0"):
        resolve_config("ppo", "RodSleeve/Nope-v0")
    with pytest.raises(ValueError, match="a2c"):
        resolve_config("a2c", RESTAB)


@pytest.mark.parametrize(
    "argv, word",
    [
        (["train", "--env", "RodSleeve/Nope-v0"], "RodSleeve/Nope-v0"),
        (["train", "--algo", "dqn"], "dqn"),
        (["train", "--run-name", "{nope}"], "nope"),
        (["evaluate", "/nonexistent/run"], "run folder"),
    ],
)
def test_cli_errors_are_one_line_and_exit_2(argv, word, tmp_path, capsys):
    rc = rodsleeve_cli.main(argv + (["--out", str(tmp_path)] if argv[0] == "train" else []))
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and word in err[0]
    assert not any(tmp_path.iterdir())  # nothing written


def test_config_with_unknown_key_fails_train_before_writing(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("default:\n  n_timesteps: 100\n  n_envs: 2\n  n_step: 8\n")
    rc = rodsleeve_cli.main(["train", "--config", str(path), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "'n_step'" in err[0]
    assert not (tmp_path / "o").exists()


def test_run_name_template_and_args():
    import datetime

    from training.args import TrainArgs
    from training.factory import run_name

    now = datetime.datetime(2024, 5, 6, 7, 8, 9)
    name = run_name(
        "{env}__{algo}__s{seed}__{time}",
        env_id=RESTAB,
        algo="ppo",
        seed=4,
        timesteps=10,
        n_envs=2,
        now=now,
    )
    assert name == "restabilize__ppo__s4__20240506-070809"
    with pytest.raises(ValueError, match="run_name"):
        run_name("{foo}", env_id=RESTAB, algo="ppo", seed=0, timesteps=1, n_envs=1)
    assert TrainArgs.from_dict({"seed": 2}).seed == 2
    with pytest.raises(ValueError, match="sede"):
        TrainArgs.from_dict({"sede": 2})


def test_registration_is_lightweight():
    code = (
        "import sys, argparse; import training.cli_training as c; "
        "p = argparse.ArgumentParser(); c.add_training_parsers(p.add_subparsers()); "
        "print(any(m.startswith(('torch', 'stable_baselines3', 'numba', 'matplotlib')) "
        "for m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------------ the numpy policy
@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_numpy_policy_equals_the_sb3_deterministic_action(algo, tmp_path):
    """Export a (briefly trained) model with non-trivial VecNormalize statistics; the numpy
    MLP gives the SB3 policy's deterministic action on observations of the env."""
    import torch

    from training.config import algo_class
    from training.factory import make_vec_env
    from training.policies import NumpyPolicy, export_policy

    torch.manual_seed(0)
    venv = make_vec_env(
        "RodSleeve/Tilt-v0", 4, 0, {"model": "quasistatic"}, normalize={"gamma": 0.99}
    )
    kw = (
        {"n_steps": 16, "batch_size": 32}
        if algo == "ppo"
        else {"learning_starts": 16, "buffer_size": 1000}
    )
    model = algo_class(algo)(
        "MlpPolicy", venv, seed=0, device="cpu", policy_kwargs={"net_arch": [32, 32]}, **kw
    )
    model.learn(64)
    obs = []
    venv.reset()
    for _ in range(30):
        obs.append(venv.get_original_obs())
        venv.step(np.random.default_rng(len(obs)).uniform(-1, 1, (4, 2)))
    raw = np.concatenate(obs)
    assert np.ptp(venv.obs_rms.mean) > 0  # the statistics are not the identity
    path = export_policy(model, venv, tmp_path / f"{algo}.npz", {"algo": algo})
    pol = NumpyPolicy(path)
    want, _ = model.predict(venv.normalize_obs(raw), deterministic=True)
    got = pol(raw)
    assert got.shape == want.shape == (len(raw), 2) and got.dtype == np.float32
    np.testing.assert_allclose(got, want, rtol=0, atol=POLICY_NUMPY_VS_SB3)
    np.testing.assert_allclose(pol(raw[0]), want[0], rtol=0, atol=POLICY_NUMPY_VS_SB3)
    assert pol.meta == {"algo": algo}
    venv.close()


def test_numpy_policy_runs_without_torch(tmp_path):
    """The shipped-policy path imports neither torch nor stable-baselines3."""
    from training.policies import SHIPPED_DIR

    files = sorted(SHIPPED_DIR.glob("*.npz"))
    assert files, "no shipped policy"
    code = (
        "import sys, numpy as np; from training.policies import load_shipped_policy; "
        f"p = load_shipped_policy({RESTAB!r}); a = p(np.zeros(16, np.float32)); "
        "print(a.shape, any(m.startswith(('torch', 'stable_baselines3')) "
        "for m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(1,) False"


# ------------------------------------------------------------------ the shipped policies
def test_shipped_policies_are_small_and_load():
    import gymnasium

    import envs  # noqa: F401
    from training.policies import SHIPPED_DIR, load_shipped_policy, policy_fits_env, shipped_scene

    files = sorted(SHIPPED_DIR.glob("*.npz"))
    assert [p.stem for p in files] == ["restabilize", "tilt", "track"]
    assert all(p.stat().st_size <= 1_000_000 for p in files)  # each at most 1 MB
    assert sum(p.stat().st_size for p in SHIPPED_DIR.iterdir() if p.is_file()) <= 1_000_000
    for env_id in ENV_IDS:
        pol = load_shipped_policy(env_id)
        assert pol is not None, env_id
        assert pol.meta["env_id"] == env_id and pol.meta["train_result"]["timesteps"] > 0
        env = gymnasium.make(env_id, **shipped_scene(env_id))
        assert policy_fits_env(pol, env) == (True, "fits")
        assert load_shipped_policy(env_id, env=env) is not None
        obs, _ = env.reset(seed=0)
        assert env.action_space.contains(pol(obs))
        # a scene it was not trained for: the quasistatic model (whose speed limit a policy
        # trained on the dynamic model ignores) gives None, so the demo falls back
        qs = gymnasium.make(env_id, **{**shipped_scene(env_id), "model": "quasistatic"})
        assert load_shipped_policy(env_id, env=qs) is None
        assert not policy_fits_env(pol, qs)[0]
    # the Tilt policy steers the tilt only: the default Tilt env (two actions) does not fit
    fits, why = policy_fits_env(
        load_shipped_policy("RodSleeve/Tilt-v0"), gymnasium.make("RodSleeve/Tilt-v0")
    )
    assert not fits and "actions" in why


def test_shipped_tilt_policy_restabilizes_where_constant_tilts_fail():
    """The shipped Tilt agent on its nominal scene (alpha_0 = alpha_max + 3 deg, modal):
    success, while the constant-tilt policy (tilt rate 0, the same automatic load ramp)
    fails there."""
    from training.evaluate import ConstantRows, rollout
    from training.policies import load_shipped_policy, shipped_scene

    tilt = "RodSleeve/Tilt-v0"
    pol, kw = load_shipped_policy(tilt), shipped_scene(tilt)
    agent = rollout(tilt, kw, None, lambda v: pol, [0])
    const = rollout(tilt, kw, None, lambda v: ConstantRows(np.zeros((1, 1))), [0])
    assert agent.outcomes[0] == "success"
    assert const.outcomes[0] not in ("success", "timeout")


def test_shipped_track_policy_beats_the_open_loop_schedule_on_a_fast_reference():
    """The shipped Track agent at a 5 T0 reference period (modal): a mean tracking error at
    most half the oracle open-loop schedule's on the same episode."""
    from tolerances import TRACK_AGENT_OVER_OPEN_LOOP

    from training.evaluate import baseline_policies, rollout
    from training.policies import load_shipped_policy, shipped_scene

    track = "RodSleeve/Track-v0"
    pol, kw = load_shipped_policy(track), shipped_scene(track)
    assert kw["reference_period"] == 5.0
    agent = rollout(track, kw, None, lambda v: pol, [0])
    open_loop = rollout(track, kw, None, baseline_policies(track)[0][3], [0])
    assert agent.outcomes[0] == open_loop.outcomes[0] == "timeout"  # no failure
    assert agent.tracking_error[0] <= TRACK_AGENT_OVER_OPEN_LOOP * open_loop.tracking_error[0]


def test_shipped_restabilize_policy_beats_the_best_constant_ramp():
    """The shipped agent on the nominal scene (q = 0.3, alpha = 20 deg): success on the
    default model, and on the converged ``model="reference"`` a time to restabilize at least
    30% shorter than the fastest successful constant ramp of the default sweep (200 rates,
    refined; 10.85 T0 on the default model and on the reference alike, the reference sweep
    takes 2 min). The agent's own time is compared on the reference: its arrival skims the
    settle test (|l_in - l_eq| peaks at 0.0096-0.0097 lbar against settle_tol 0.01), so
    model differences of a few 1e-4 lbar move it by whole ring-down cycles (3.35 T0 on the
    reference and on N = 4 at time_tol 1e-3, 13.65 T0 on the default N = 6 at 1e-3, 3.3 T0 on
    N = 6 at 1e-4)."""
    from tolerances import RESTABILIZE_SPEEDUP_MIN

    from training.evaluate import ramp_sweep, rollout
    from training.policies import load_shipped_policy

    pol = load_shipped_policy(RESTAB)
    assert pol is not None
    assert rollout(RESTAB, {}, None, lambda v: pol, [0]).outcomes[0] == "success"
    batch = rollout(RESTAB, {"model": "reference"}, None, lambda v: pol, [0])
    assert batch.outcomes[0] == "success"
    sweep, _ = ramp_sweep(RESTAB, {}, None, [0])
    assert sweep.best >= 0
    assert batch.restabilize_time[0] <= (1 - RESTABILIZE_SPEEDUP_MIN) * sweep.mean_times[sweep.best]


def test_compare_writes_a_png(smoke_run, tmp_path, capsys):
    out = tmp_path / "cmp.png"
    rc = rodsleeve_cli.main(["compare", str(smoke_run[0]), "--out", str(out), "--json"])
    assert rc == 0
    res = _strict_json(capsys.readouterr().out)
    names = [row["name"] for row in res["episodes"]]
    assert names[0].startswith("agent ppo") and "oracle schedule" in names
    assert any(n.startswith("best constant ramp") for n in names)
    from PIL import Image

    im = Image.open(out)
    assert im.size[0] > 500 and im.size[1] > 500
