"""Train an SB3 agent on a RodSleeve task; everything a run needs is kept in its folder.

A run folder (``<out>/<run name>``) holds:

==============================  ==========================================================
``config.yaml``                 the resolved config entry (``default`` + env entry + the
                                command-line overrides)
``args.yaml``                   the :class:`training.args.TrainArgs` of the run
``logs/``                       SB3's logger: ``progress.csv`` and TensorBoard event files
``checkpoints/``                ``model_<steps>_steps.zip`` and the VecNormalize statistics
                                ``model_vecnormalize_<steps>_steps.pkl``
``evaluations.csv``             the validation curve: steps, wall time, success rate, mean
                                return, mean time to restabilize / tracking error
``best_model.zip``              the model with the best validation mean return, and
``best_vecnormalize.pkl``       the observation statistics it was validated with
``final_model.zip``,            the model and statistics at the end
``final_vecnormalize.pkl``
``policy.npz``                  the best model's actor in numpy (:mod:`training.policies`)
``train_result.json``           timesteps, wall time, steps per second, best validation
==============================  ==========================================================

Validation runs the deterministic policy on fixed episodes (seeds ``eval_seed ..``, the
config's scene randomization, action delay and observation noise) every ``eval_freq`` steps, through the same rollout as
``rodsleeve evaluate`` (:func:`training.evaluate.rollout`).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import pathlib
import time
from dataclasses import dataclass

import yaml

from dynamics.jsonio import dumps

from .args import TrainArgs

__all__ = ["TrainResult", "resolve_run_config", "train"]


@dataclass(frozen=True)
class TrainResult:
    """The outcome of :func:`train`. ``status`` 0: trained to the budget."""

    success: bool
    status: int
    message: str
    run_dir: str
    env_id: str
    algo: str
    timesteps: int
    wall_s: float
    steps_per_s: float
    best_step: int
    best_mean_return: float
    best_success_rate: float
    best_mean_time: float
    best_tracking_error: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def resolve_run_config(args: TrainArgs) -> dict:
    """The config entry of a run: the YAML entry with the command-line overrides."""
    from .config import check_algo, resolve_config

    check_algo(args.algo)
    overrides = dict(args.overrides or {})
    if args.timesteps is not None:
        overrides["n_timesteps"] = args.timesteps
    if args.n_envs is not None:
        overrides["n_envs"] = args.n_envs
    if args.model is not None:
        overrides["env_kwargs"] = {**(overrides.get("env_kwargs") or {}), "model": args.model}
    for key in ("eval_freq", "eval_episodes", "checkpoint_freq"):
        val = getattr(args, key)
        if val is not None:
            overrides[key] = val
    for key in ("eval_freq", "checkpoint_freq"):
        if overrides.get(key) == 0:
            overrides.pop(key)
            overrides[key] = 10**15  # never
    return resolve_config(args.algo, args.env_id, args.config, overrides)


def _policy_kwargs(cfg):
    from torch import nn

    pk = dict(cfg.get("policy_kwargs") or {})
    acts = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}
    pk["activation_fn"] = acts[pk.get("activation_fn", "tanh")]
    return pk


def _action_noise(cfg, action_dim):
    noise = cfg.get("action_noise")
    if noise is None:
        return None
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    cls = (
        NormalActionNoise
        if noise.get("kind", "normal") == "normal"
        else OrnsteinUhlenbeckActionNoise
    )
    sigma = float(noise.get("sigma", 0.1))
    return cls(mean=np.zeros(action_dim), sigma=sigma * np.ones(action_dim))


class _linear:
    """SB3 schedule: ``value * progress_remaining`` (a picklable callable)."""

    def __init__(self, value: float):
        self.value = value

    def __call__(self, progress_remaining: float) -> float:
        return self.value * progress_remaining


def _unique_dir(parent: pathlib.Path, name: str) -> pathlib.Path:
    path = parent / name
    k = 1
    while path.exists():
        path = parent / f"{name}-{k}"
        k += 1
    return path


def _callbacks(run_dir, cfg, args, venv, env_id, n_envs, total):
    """Progress bar, checkpoints and validation (SB3 callbacks, built here so that SB3 is
    imported only when training)."""
    import numpy as np
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

    from .evaluate import _TASKS, agent_policy, rollout, stats_of

    task = _TASKS[env_id]

    class ProgressBar(BaseCallback):
        """A tqdm bar over the environment steps (SB3's own bar needs ``rich``)."""

        def _on_training_start(self):
            from tqdm.auto import tqdm

            self.bar = tqdm(
                total=total,
                unit="step",
                unit_scale=True,
                dynamic_ncols=True,
                desc=f"{args.algo} {env_id}",
                mininterval=1.0,
            )

        def _on_step(self):
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self):
            self.bar.close()

    class Validation(BaseCallback):
        """Deterministic policy on fixed episodes; the best mean return is kept."""

        def __init__(self):
            super().__init__()
            self.freq = max(int(cfg.get("eval_freq", 10**15)) // n_envs, 1)
            self.seeds = [
                int(cfg.get("eval_seed", 20_000)) + e
                for e in range(int(cfg.get("eval_episodes", 32)))
            ]
            self.best = -math.inf
            self.best_row = None
            self.t0 = time.perf_counter()
            self.path = run_dir / "evaluations.csv"
            with open(self.path, "w", newline="", encoding="utf-8") as fh:
                csv.writer(fh).writerow(
                    [
                        "timesteps",
                        "wall_s",
                        "success_rate",
                        "mean_return",
                        "mean_restabilize_time",
                        "mean_tracking_error",
                        "mean_max_deflection",
                    ]
                )

        def _on_step(self):
            if self.n_calls % self.freq == 0:
                self.validate()
            return True

        def _on_training_end(self):
            if self.best_row is None or self.best_row[0] != self.num_timesteps:
                self.validate()

        def validate(self):
            vn = venv if hasattr(venv, "obs_rms") else None
            batch = rollout(
                env_id,
                cfg.get("env_kwargs"),
                cfg.get("reset_options"),
                agent_policy(self.model, vn),
                self.seeds,
                action_delay=cfg.get("action_delay", 0),
                observation_noise=cfg.get("observation_noise", 0.0),
            )
            s = stats_of(batch, "agent", "agent", task)
            row = [
                self.num_timesteps,
                round(time.perf_counter() - self.t0, 2),
                s.success_rate,
                s.mean_return,
                s.mean_restabilize_time,
                s.mean_tracking_error,
                s.mean_max_deflection,
            ]
            with open(self.path, "a", newline="", encoding="utf-8") as fh:
                csv.writer(fh).writerow(row)
            self.logger.record("eval/success_rate", s.success_rate)
            self.logger.record("eval/mean_return", s.mean_return)
            if task == "track":
                self.logger.record("eval/mean_tracking_error", s.mean_tracking_error)
            elif np.isfinite(s.mean_restabilize_time):
                self.logger.record("eval/mean_restabilize_time", s.mean_restabilize_time)
            if s.mean_return > self.best:
                self.best = s.mean_return
                self.best_row = row
                self.model.save(run_dir / "best_model.zip")
                if vn is not None:
                    vn.save(run_dir / "best_vecnormalize.pkl")
            self.logger.record("eval/best_mean_return", self.best)

    cbs = [Validation()]
    ckpt = int(cfg.get("checkpoint_freq", 10**15))
    if ckpt < total:
        cbs.append(
            CheckpointCallback(
                save_freq=max(ckpt // n_envs, 1),
                save_path=str(run_dir / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=hasattr(venv, "obs_rms"),
            )
        )
    if args.progress:
        cbs.insert(0, ProgressBar())
    return cbs


def train(args: TrainArgs) -> TrainResult:
    """Train as configured (see the module docstring for the run folder). Raises
    ``ValueError`` for an unknown env id, algorithm or config key. ``wall_s`` of the result
    is the time of ``model.learn`` (validation included, setup and export excluded)."""
    from dynamics.validation import check_int

    from .factory import deterministic_torch, numba_threads, require_training_deps

    require_training_deps("rodsleeve train", tensorboard=True)
    check_int("numba_threads", args.numba_threads, 1, 256)
    check_int("torch_threads", args.torch_threads, 1, 256)
    with deterministic_torch(args.torch_threads), numba_threads(args.numba_threads):
        return _train(args)


def _train(args: TrainArgs) -> TrainResult:
    from dynamics.validation import check_int

    from .config import SPECIAL_KEYS, algo_class, check_env_id
    from .curriculum import curriculum_callback, stage_env_kwargs
    from .factory import make_vec_env, normalize_kwargs, run_name, seed_everything
    from .warmstart import check_warm_start

    check_env_id(args.env_id)
    cfg = resolve_run_config(args)
    check_int("seed", args.seed, 0, 2**31 - 1)
    total, n_envs = cfg["n_timesteps"], cfg["n_envs"]
    cls = algo_class(args.algo)
    algo_kwargs = {k: v for k, v in cfg.items() if k not in SPECIAL_KEYS}
    if cfg.get("learning_rate_schedule", "constant") == "linear":
        algo_kwargs["learning_rate"] = _linear(float(algo_kwargs.get("learning_rate", 3e-4)))
    for key in ("learning_rate", "clip_range"):  # zoo's "lin_<value>"
        if isinstance(algo_kwargs.get(key), str):
            algo_kwargs[key] = _linear(float(algo_kwargs[key][4:]))
    gamma = float(algo_kwargs.get("gamma", 0.99))
    norm = normalize_kwargs(cfg, gamma)
    run_dir = _unique_dir(
        pathlib.Path(args.out),
        run_name(
            args.run_name,
            env_id=args.env_id,
            algo=args.algo,
            seed=args.seed,
            timesteps=total,
            n_envs=n_envs,
        ),
    )

    from stable_baselines3.common.logger import configure

    seed_everything(args.seed)
    # the env is built before the folder is written: a bad env argument leaves no folder
    def build_env(env_kwargs, seed, normalize=None):
        return make_vec_env(
            args.env_id,
            n_envs,
            seed,
            env_kwargs,
            cfg.get("reset_options"),
            batched=cfg.get("batched", True),
            normalize=normalize,
            action_delay=cfg.get("action_delay", 0),
            observation_noise=cfg.get("observation_noise", 0.0),
        )

    venv = build_env(stage_env_kwargs(cfg, 0), args.seed, norm)  # the curriculum's first stage
    for stage in range(1, len(cfg.get("curriculum") or []) + 1):  # each stage's env arguments
        make_vec_env(args.env_id, 1, args.seed, stage_env_kwargs(cfg, stage)).close()
    try:
        run_dir.mkdir(parents=True)
    except OSError as exc:  # e.g. /proc/x as root: one line, not a traceback
        raise ValueError(f"out = {args.out!r}: the run folder {str(run_dir)!r} cannot be made "
                         f"({exc.strerror or exc}); allowed: a writable folder") from None
    with open(run_dir / "config.yaml", "w", encoding="utf-8") as fh:
        yaml.safe_dump({"env_id": args.env_id, "algo": args.algo, **cfg}, fh, sort_keys=False)
    with open(run_dir / "args.yaml", "w", encoding="utf-8") as fh:
        yaml.safe_dump(args.to_dict(), fh, sort_keys=False)
    model = cls(
        "MlpPolicy",
        venv,
        seed=args.seed,
        device="cpu",
        verbose=0,
        policy_kwargs=_policy_kwargs(cfg),
        **(
            {"action_noise": _action_noise(cfg, venv.action_space.shape[0])}
            if args.algo in ("sac", "td3")
            else {}
        ),
        **algo_kwargs,
    )
    model.set_logger(configure(str(run_dir / "logs"), ["csv", "tensorboard"]))
    warm = check_warm_start(cfg.get("warm_start"))
    if warm:
        from .warmstart import warm_start

        report = warm_start(model, venv, warm, args.env_id, args.seed)
        with open(run_dir / "warm_start.json", "w", encoding="utf-8") as fh:
            fh.write(dumps(report, indent=1))
    callbacks = _callbacks(run_dir, cfg, args, venv, args.env_id, n_envs, total)
    curriculum = curriculum_callback(cfg, total, venv, build_env, args.seed, run_dir)
    if curriculum is not None:
        callbacks.append(curriculum)
    t0 = time.perf_counter()
    model.learn(total_timesteps=total, callback=callbacks, progress_bar=False)
    wall = time.perf_counter() - t0
    model.save(run_dir / "final_model.zip")
    if norm is not None:
        venv.save(run_dir / "final_vecnormalize.pkl")
    val = next(cb for cb in callbacks if hasattr(cb, "best_row"))
    best = val.best_row or [0, 0, math.nan, math.nan, math.nan, math.nan, math.nan]
    result = TrainResult(
        success=True,
        status=0,
        message="trained",
        run_dir=str(run_dir),
        env_id=args.env_id,
        algo=args.algo,
        timesteps=int(model.num_timesteps),
        wall_s=wall,
        steps_per_s=model.num_timesteps / wall,
        best_step=int(best[0]),
        best_mean_return=float(best[3]),
        best_success_rate=float(best[2]),
        best_mean_time=float(best[4]),
        best_tracking_error=float(best[5]),
    )
    with open(run_dir / "train_result.json", "w", encoding="utf-8") as fh:
        fh.write(dumps(result.to_dict(), indent=1))
    if args.export:
        export_run(run_dir)
    model.get_env().close()  # the last stage's env under a curriculum
    return result


def export_run(run_dir, which: str = "best", path=None) -> pathlib.Path:
    """Export a run's model (``best``, else ``final``) to ``policy.npz`` in its folder (or
    ``path``), with the run's description in the file's ``meta``."""
    from .evaluate import load_run
    from .policies import export_policy

    run = load_run(run_dir, which)
    meta = {
        "env_id": run.env_id,
        "algo": run.algo,
        "which": run.which,
        "run": pathlib.Path(run.run_dir).name,
        "config": run.config,
    }
    res = pathlib.Path(run_dir) / "train_result.json"
    if res.is_file():
        meta["train_result"] = json.loads(res.read_text())
    out = pathlib.Path(run_dir) / "policy.npz" if path is None else pathlib.Path(path)
    return export_policy(run.model, run.vecnormalize, out, meta)
