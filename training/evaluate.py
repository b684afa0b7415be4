"""Evaluation of a trained agent and of the scripted baselines on the same seeds and scenes.

Episode ``e`` of an evaluation with seed ``s`` is the env reset with ``seed = s + e`` and the
run's ``reset_options``: the same scene (tilt, damping, reference, drawn from the run's
randomization ranges) for every policy. All episodes of all policies run in one native
vector env (one compiled kernel call per step for every rod; row ``i`` of the batch is
exactly the single env reset with its seed, as the env's tests check).

Per policy (:class:`PolicyStats`): the success rate, the mean return (the env's raw reward),
the mean time to restabilize over the successful episodes (Restabilize, Tilt:
``info["restabilize_time"]``, the time the settling hold began) or the mean tracking error
(Track: ``info["tracking_error"]``, the episode mean of ``|u2 - u_ref| / A``), the largest
tip deflection ``max |u2|``, and the failures by kind (the env's outcomes, plus ``timeout``:
the time limit reached without success). In Track, success means reaching the time limit
without a failure.

Baselines (:func:`baseline_policies`):

- Restabilize: constant-rate ramps, swept over rates (:func:`ramp_sweep`): the best ramp is
  the one with the shortest mean time among those that succeed in at least
  ``RAMP_SUCCESS_MIN`` of the episodes; the oracle-informed schedule; full throttle.
- Tilt: constant-tilt policies (tilt rate 0) with constant load rates, swept; the scripted
  lower-load-raise schedule.
- Track: the oracle's open-loop schedule.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import asdict, dataclass, field

import numpy as np

from dynamics.jsonio import dumps

__all__ = [
    "DEFAULT_RAMP_RATES",
    "EVAL_SEED",
    "ROBUSTNESS_DELAYS",
    "ROBUSTNESS_MODELS",
    "ENV_DEFAULT_LABEL",
    "env_default_kwargs",
    "runs_env_default",
    "ROBUSTNESS_NOISES",
    "RAMP_SUCCESS_MIN",
    "EpisodeBatch",
    "EvaluationReport",
    "LoadedRun",
    "PolicyStats",
    "RampSweep",
    "agent_policy",
    "evaluate_policies",
    "evaluate_run",
    "load_run",
    "nominal_scene_time",
    "ramp_sweep",
    "rollout",
    "scene_settings",
]

#: A constant ramp counts as a fair baseline if it succeeds in at least this fraction.
RAMP_SUCCESS_MIN = 0.95
#: Seed of the first evaluation episode (validation during training uses the config's
#: ``eval_seed``, a disjoint range).
EVAL_SEED = 10_000
#: Rates of the ramp sweep (log-spaced, fractions of ``max_load_rate``): from the slowest
#: ramp that can reach ``p_goal`` within the Restabilize time limit to full throttle.
DEFAULT_RAMP_RATES = 200

_TASKS = {
    "RodSleeve/Restabilize-v0": "restabilize",
    "RodSleeve/Tilt-v0": "tilt",
    "RodSleeve/Track-v0": "track",
}


# ============================================================================ rollouts
@dataclass(frozen=True)
class EpisodeBatch:
    """Per-episode results of one rollout (arrays of shape (n,))."""

    seeds: np.ndarray
    returns: np.ndarray
    outcomes: tuple
    restabilize_time: np.ndarray
    max_deflection: np.ndarray
    tracking_error: np.ndarray
    steps: np.ndarray
    trace: dict | None = None


def _make_vec(env_id, n, env_kwargs):
    import gymnasium

    import envs  # noqa: F401

    return gymnasium.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", **(env_kwargs or {})
    )


def rollout(
    env_id: str,
    env_kwargs: dict | None,
    reset_options: dict | None,
    policy_factory,
    seeds,
    trace_row: int | None = None,
    action_delay=0,
    observation_noise: float = 0.0,
    progress=None,
) -> EpisodeBatch:
    """Run one episode per seed with the batch policy ``policy_factory(venv)`` (a callable
    ``obs (B, 16) -> actions (B, dim)``) in a native vector env; ``trace_row``: record that
    row's trajectory (t, p, alpha, u2, u2_eq, l_in, l_eq, u_ref). ``action_delay`` (control
    steps) and ``observation_noise`` (std in lbar on l_in, u1, u2) are the env's own options
    (:func:`training.wrappers.with_env_delay_noise`; a delay ``(lo, hi)`` drawn per episode
    is the wrapper's, row ``i`` seeded with ``seeds[i]``).
    ``progress``: a tqdm-like bar, advanced by rows x steps (``rows * max_episode_steps``
    in all)."""
    import envs
    from envs import _kernels as kernels

    from .wrappers import BatchDelayNoise, with_env_delay_noise

    seeds = [int(s) for s in seeds]
    n = len(seeds)
    # the env's own action_delay / observation_noise; a wrapper only for a per-episode delay
    env_kwargs, wrapper_delay = with_env_delay_noise(env_kwargs, action_delay,
                                                     observation_noise)
    venv = _make_vec(env_id, n, env_kwargs)
    max_steps = envs.MAX_EPISODE_STEPS[env_id]
    done_steps = 0
    try:
        obs, _ = venv.reset(seed=seeds, options=reset_options or None)
        dn = BatchDelayNoise(seeds, venv.single_action_space.shape[0], wrapper_delay)
        obs = dn.observe(obs)
        policy = policy_factory(venv)
        done = np.zeros(n, dtype=bool)
        ret = np.zeros(n)
        rt = np.full(n, -1.0)
        mdef = np.zeros(n)
        terr = np.zeros(n)
        steps = np.zeros(n, dtype=np.int64)
        outcome = np.zeros(n, dtype=np.int64)
        timeout = np.zeros(n, dtype=bool)
        trace = (
            None
            if trace_row is None
            else {k: [] for k in ("t", "p", "alpha", "u2", "u2_eq", "l_in", "l_eq", "u_ref")}
        )
        while not done.all():
            act = dn.act(np.asarray(policy(obs), dtype=np.float64).reshape(n, -1))
            obs, rew, term, trunc, info = venv.step(act)
            obs = dn.observe(obs)
            if progress is not None:
                progress.update(n)
                done_steps += 1
            live = ~done
            ret[live] += rew[live]
            steps[live] += 1
            if trace is not None and live[trace_row]:
                for k in trace:
                    trace[k].append(float(info[k][trace_row]))
            new = (term | trunc) & live
            if new.any():
                rt[new] = info["restabilize_time"][new]
                mdef[new] = info["max_deflection"][new]
                terr[new] = info["tracking_error"][new]
                outcome[new] = info["outcome"][new]
                timeout[new] = trunc[new] & ~term[new]
                done |= new
    finally:
        venv.close()
        if progress is not None and done_steps < max_steps:
            progress.update(n * (max_steps - done_steps))
    names = []
    for o, to in zip(outcome, timeout):
        names.append("timeout" if to else kernels.OUTCOME_NAMES[int(o)])
    if trace is not None:
        trace = {k: np.array(v) for k, v in trace.items()}
    return EpisodeBatch(
        seeds=np.array(seeds),
        returns=ret,
        outcomes=tuple(names),
        restabilize_time=rt,
        max_deflection=mdef,
        tracking_error=terr,
        steps=steps,
        trace=trace,
    )


class PerRow:
    """A batch policy from one scripted single-observation policy per row."""

    def __init__(self, venv, make_one):
        self.policies = [make_one(venv) for _ in range(venv.num_envs)]

    def __call__(self, obs):
        return np.stack([pol(o) for pol, o in zip(self.policies, obs)])


class ScheduleRows:
    """A batch policy playing one open-loop schedule on every row: ``actions[k]`` at step
    ``k``, then ``tail`` (the optimum of :mod:`training.optimize`)."""

    def __init__(self, actions, tail: float, n: int):
        self.actions = np.asarray(actions, dtype=np.float64)
        self.tail = float(tail)
        self.n = n
        self.k = 0

    def __call__(self, obs):
        a = self.actions[self.k] if self.k < len(self.actions) else self.tail
        self.k += 1
        return np.full((self.n, 1), a)


def optimum_policy(path):
    """``(name, kind, params, factory)`` of the schedule saved by ``rodsleeve optimize --out
    FILE``; a failed result (``"success": false``: no optimum) is a ``ValueError``."""
    from .optimize import load_schedule

    actions, tail, res = load_schedule(path)
    if res.get("success") is False:  # `rodsleeve optimize` found no optimum: not a baseline
        why = str(res.get("message") or "no optimum").splitlines()[0]
        raise ValueError(
            f"optimum file {str(path)!r} is a failed `rodsleeve optimize` result (success: "
            f"false; {why}); allowed: a result with an optimum (success: true)"
        )
    params = {"file": str(path), "check_time": res.get("check_time")}
    return (
        "optimized open-loop (CEM)",
        "optimum",
        params,
        lambda v: ScheduleRows(actions, tail, v.num_envs),
    )


class ConstantRows:
    """A batch policy with a constant action per row (``actions`` (B, dim))."""

    def __init__(self, actions):
        self.actions = np.asarray(actions, dtype=np.float64)

    def __call__(self, obs):
        return self.actions


# ============================================================================ statistics
@dataclass(frozen=True)
class PolicyStats:
    """Results of one policy over the evaluation episodes.

    ``mean_restabilize_time`` [T0] is over the successful episodes (NaN if none; Track:
    NaN); ``mean_tracking_error`` is the mean over episodes of the episode mean of
    ``|u2 - u_ref| / A`` (Track; NaN otherwise); ``mean_max_deflection`` and
    ``max_deflection`` [lbar] are the mean and the largest of the episodes' ``max |u2|``.
    """

    name: str
    kind: str
    params: dict
    episodes: int
    success_rate: float
    mean_return: float
    mean_restabilize_time: float
    mean_tracking_error: float
    mean_max_deflection: float
    max_deflection: float
    failures: dict
    outcomes: tuple = field(repr=False, default=())
    restabilize_times: tuple = field(repr=False, default=())
    returns: tuple = field(repr=False, default=())

    def to_dict(self, per_episode: bool = False) -> dict:
        d = asdict(self)
        if not per_episode:
            for key in ("outcomes", "restabilize_times", "returns"):
                d.pop(key)
        return d


def stats_of(
    batch: EpisodeBatch, name: str, kind: str, task: str, params: dict | None = None
) -> PolicyStats:
    out = np.array(batch.outcomes)
    if task == "track":
        succ = out == "timeout"
        failed = [o for o in out if o != "timeout"]
    else:
        succ = out == "success"
        failed = [o for o in out if o != "success"]
    fails = {}
    for o in failed:
        fails[o] = fails.get(o, 0) + 1
    rt = batch.restabilize_time
    mean_rt = float(rt[succ].mean()) if task != "track" and succ.any() else math.nan
    mean_te = float(batch.tracking_error.mean()) if task == "track" else math.nan
    return PolicyStats(
        name=name,
        kind=kind,
        params=dict(params or {}),
        episodes=len(out),
        success_rate=float(succ.mean()),
        mean_return=float(batch.returns.mean()),
        mean_restabilize_time=mean_rt,
        mean_tracking_error=mean_te,
        mean_max_deflection=float(batch.max_deflection.mean()),
        max_deflection=float(batch.max_deflection.max()),
        failures=dict(sorted(fails.items())),
        outcomes=tuple(out.tolist()),
        restabilize_times=tuple(float(x) for x in rt),
        returns=tuple(float(x) for x in batch.returns),
    )


# ============================================================================ ramp sweep
@dataclass(frozen=True)
class RampSweep:
    """Constant-rate ramps swept over ``rates`` (fractions of ``max_load_rate``) on the same
    episodes: success rates and mean times; ``best`` the index of the fastest ramp with
    success rate >= ``RAMP_SUCCESS_MIN`` (-1: none)."""

    rates: tuple
    success_rates: tuple
    mean_times: tuple
    best: int
    tilt: bool = False

    @property
    def best_rate(self) -> float:
        return self.rates[self.best] if self.best >= 0 else math.nan

    def to_dict(self) -> dict:
        return {
            "rates": list(self.rates),
            "success_rates": list(self.success_rates),
            "mean_times": list(self.mean_times),
            "best": self.best,
            "best_rate": self.best_rate,
            "tilt": self.tilt,
        }


def _ramp_rows(env_id, env_kwargs, reset_options, rates, seeds, action_dim, task, progress=None):
    """Every (rate, seed) pair in one batch: stats per rate."""
    rates = [float(r) for r in rates]
    all_seeds = [s for _ in rates for s in seeds]
    acts = np.zeros((len(all_seeds), action_dim))
    for j, r in enumerate(rates):
        acts[j * len(seeds) : (j + 1) * len(seeds), 0] = r  # load rate; tilt rate 0
    batch = rollout(
        env_id,
        env_kwargs,
        reset_options,
        lambda venv: ConstantRows(acts),
        all_seeds,
        progress=progress,
    )
    out = []
    n = len(seeds)
    for j, r in enumerate(rates):
        sl = slice(j * n, (j + 1) * n)
        sub = EpisodeBatch(
            seeds=batch.seeds[sl],
            returns=batch.returns[sl],
            outcomes=batch.outcomes[sl],
            restabilize_time=batch.restabilize_time[sl],
            max_deflection=batch.max_deflection[sl],
            tracking_error=batch.tracking_error[sl],
            steps=batch.steps[sl],
        )
        name = "constant tilt, load ramp" if task == "tilt" else "constant ramp"
        out.append(stats_of(sub, f"{name} {r:.4g}", "ramp", task, {"load_rate": r}))
    return out


def ramp_sweep(
    env_id: str,
    env_kwargs: dict | None,
    reset_options: dict | None,
    seeds,
    rates=None,
    refine: int = 6,
    max_rows: int = 4000,
    progress=None,
):
    """Sweep constant load rates on the episodes ``seeds``; returns ``(RampSweep, stats)``
    with the per-rate :class:`PolicyStats` (sorted by rate).

    ``rates``: an int (that many log-spaced rates from the slowest that can reach the goal
    in the time limit to 1) or a sequence. ``refine``: rates added between the neighbours of
    the best few qualifying ramps (the landscape is not monotone: a ramp whose duration
    cancels the axial vibration settles early), evaluated in a second pass.

    Tilt: the constant-tilt policies (tilt rate 0) with constant load rates, in the env with
    load control (``control_load=True``) on the same scenes.
    """
    task = _TASKS[env_id]
    if task == "tilt":  # constant tilt, constant load rate: the load must be controlled
        env_kwargs = {**(env_kwargs or {}), "control_load": True}
    cfg = _env_config(env_id, env_kwargs)
    if rates is None or isinstance(rates, int):
        n = DEFAULT_RAMP_RATES if rates is None else int(rates)
        import envs

        t_limit = envs.MAX_EPISODE_STEPS[env_id] * cfg.dt
        lo = min(1.0, 0.8 / (cfg.max_load_rate * t_limit))
        rates = np.geomspace(lo, 1.0, n) if n > 1 else np.array([lo])
    rates = sorted(float(r) for r in rates)
    seeds = list(seeds)
    per = max(1, max_rows // max(len(seeds), 1))
    stats = []
    for i in range(0, len(rates), per):
        stats += _ramp_rows(
            env_id,
            env_kwargs,
            reset_options,
            rates[i : i + per],
            seeds,
            cfg.action_dim,
            task,
            progress,
        )
    if refine and task == "restabilize" and len(rates) > 1:
        ok = [s for s in stats if s.success_rate >= RAMP_SUCCESS_MIN]
        ok.sort(key=lambda s: s.mean_restabilize_time)
        extra = set()
        for s in ok[:3]:
            r = s.params["load_rate"]
            j = rates.index(r)
            lo_r = rates[max(j - 1, 0)]
            hi_r = rates[min(j + 1, len(rates) - 1)]
            extra.update(np.geomspace(lo_r, hi_r, refine + 2)[1:-1].tolist())
        extra = sorted(extra - set(rates))
        for i in range(0, len(extra), per):
            stats += _ramp_rows(
                env_id,
                env_kwargs,
                reset_options,
                extra[i : i + per],
                seeds,
                cfg.action_dim,
                task,
                progress,
            )
    stats.sort(key=lambda s: s.params["load_rate"])
    best, best_t = -1, math.inf
    for j, s in enumerate(stats):
        if s.success_rate >= RAMP_SUCCESS_MIN and s.mean_restabilize_time < best_t:
            best, best_t = j, s.mean_restabilize_time
    sweep = RampSweep(
        rates=tuple(s.params["load_rate"] for s in stats),
        success_rates=tuple(s.success_rate for s in stats),
        mean_times=tuple(s.mean_restabilize_time for s in stats),
        best=best,
        tilt=task == "tilt",
    )
    return sweep, stats


def _env_config(env_id, env_kwargs):
    from envs.base import EnvConfig

    return EnvConfig(_TASKS[env_id], **(env_kwargs or {}))


# ============================================================================ baselines
def baseline_policies(env_id: str):
    """``[(name, kind, params, factory)]``: the scripted baselines of the task (the ramp
    sweep comes separately, :func:`ramp_sweep`)."""
    from envs.policies import (
        ConstantRampPolicy,
        OracleRampPolicy,
        TiltSchedulePolicy,
        TrackOpenLoopPolicy,
    )

    task = _TASKS[env_id]
    if task == "restabilize":
        return [
            ("oracle schedule", "scripted", {"lag": 0.01}, lambda v: PerRow(v, OracleRampPolicy)),
            (
                "full throttle",
                "ramp",
                {"load_rate": 1.0},
                lambda v: PerRow(v, lambda e: ConstantRampPolicy(e, load=1.0)),
            ),
        ]
    if task == "tilt":
        return [
            (
                "scripted tilt schedule",
                "scripted",
                {"lag": 0.02},
                lambda v: PerRow(v, TiltSchedulePolicy),
            )
        ]
    return [("oracle open-loop", "scripted", {}, lambda v: PerRow(v, TrackOpenLoopPolicy))]


def evaluate_policies(
    env_id,
    env_kwargs,
    reset_options,
    policies,
    seeds,
    action_delay=0,
    observation_noise=0.0,
    progress=None,
) -> list:
    """:class:`PolicyStats` of each ``(name, kind, params, factory)`` on ``seeds`` (with
    ``action_delay`` steps of latency and ``observation_noise`` [lbar], see :func:`rollout`)."""
    task = _TASKS[env_id]
    out = []
    for name, kind, params, factory in policies:
        batch = rollout(
            env_id,
            env_kwargs,
            reset_options,
            factory,
            seeds,
            action_delay=action_delay,
            observation_noise=observation_noise,
            progress=progress,
        )
        out.append(stats_of(batch, name, kind, task, params))
    return out


# ============================================================================ runs
@dataclass
class LoadedRun:
    """A run folder read back: resolved config, arguments, the SB3 model, the observation
    normalization (a VecNormalize without its venv, or None)."""

    run_dir: pathlib.Path
    config: dict
    args: dict
    model: object
    vecnormalize: object | None
    which: str

    @property
    def env_id(self) -> str:
        return self.args["env_id"]

    @property
    def algo(self) -> str:
        return self.args["algo"]


def load_run(run_dir, which: str = "best") -> LoadedRun:
    """Read a run folder (any location; paths inside are relative to it). ``which``:
    ``best`` (the best validated model; falls back to ``final`` if no validation ran) or
    ``final``."""
    import pickle

    import yaml

    from .config import algo_class

    run_dir = pathlib.Path(run_dir)
    if not (run_dir / "config.yaml").is_file():
        raise ValueError(f"run folder {str(run_dir)!r} has no config.yaml (not a run folder)")
    if which not in ("best", "final"):
        raise ValueError(f"which = {which!r} is not allowed; allowed: 'best', 'final'")
    with open(run_dir / "config.yaml", encoding="utf-8") as fh:
        config = yaml.safe_load(fh)
    with open(run_dir / "args.yaml", encoding="utf-8") as fh:
        args = yaml.safe_load(fh)
    name = which
    if name == "best" and not (run_dir / "best_model.zip").is_file():
        name = "final"
    model_path = run_dir / f"{name}_model.zip"
    if not model_path.is_file():
        raise ValueError(f"run folder {str(run_dir)!r} has no {model_path.name}")
    model = algo_class(args["algo"]).load(model_path, device="cpu")
    vn_path = run_dir / f"{name}_vecnormalize.pkl"
    vecnorm = None
    if vn_path.is_file():
        with open(vn_path, "rb") as fh:
            vecnorm = pickle.load(fh)
        vecnorm.training = False
    return LoadedRun(
        run_dir=run_dir, config=config, args=args, model=model, vecnormalize=vecnorm, which=name
    )


def agent_policy(model, vecnormalize):
    """A batch policy: VecNormalize's observation normalization, then the model's
    deterministic action."""

    def factory(venv):
        def policy(obs):
            o = vecnormalize.normalize_obs(obs) if vecnormalize is not None else obs
            act, _ = model.predict(o, deterministic=True)
            return act

        return policy

    return factory


def scene_settings(config: dict, scene: str = "config"):
    """``(env_kwargs, reset_options)`` of a resolved config. ``scene="config"``: as trained
    and validated (with the randomization ranges); ``"fixed"``: the nominal scene (ranges
    removed: ``alpha_range`` and every reset option)."""
    if scene not in ("config", "fixed"):
        raise ValueError(f"scene = {scene!r} is not allowed; allowed: 'config', 'fixed'")
    env_kwargs = dict(config.get("env_kwargs") or {})
    options = dict(config.get("reset_options") or {})
    if scene == "fixed":
        env_kwargs.pop("alpha_range", None)
        if "reference_period" in env_kwargs and np.ndim(env_kwargs["reference_period"]):
            env_kwargs["reference_period"] = float(np.mean(env_kwargs["reference_period"]))
        options = {}
    return env_kwargs, options


def nominal_scene_time(env_id: str, config: dict, policy_factory, seed: int,
                       action_delay: int = 0) -> tuple:
    """``(time [T0], outcome)`` of one episode of ``policy_factory`` (a batch policy factory,
    as :func:`rollout` takes) on the nominal scene of the resolved ``config``
    (:func:`scene_settings` with ``"fixed"``: its ranges and reset options removed), episode
    ``seed``, ``action_delay`` control steps of latency. A failed episode (Restabilize, Tilt:
    any outcome but ``success``) counts as the episode's time limit ``max_episode_steps x
    dt``, so that in an IQM over seeds a failing seed ranks last instead of being dropped.
    The figure compared with ``rodsleeve optimize``'s optimum (issue 13)."""
    import envs
    from envs.base import COMMON_ARGUMENTS

    if _TASKS[env_id] == "track":
        raise ValueError(f"env_id = {env_id!r} has no time to success; allowed: "
                         "RodSleeve/Restabilize-v0, RodSleeve/Tilt-v0")
    env_kwargs, options = scene_settings(config, "fixed")
    batch = rollout(env_id, env_kwargs, options, policy_factory, [int(seed)],
                    action_delay=action_delay)
    outcome = str(batch.outcomes[0])
    if outcome == "success":
        return float(batch.restabilize_time[0]), outcome
    dt = float(env_kwargs.get("dt", COMMON_ARGUMENTS["dt"]))
    return envs.MAX_EPISODE_STEPS[env_id] * dt, outcome


@dataclass(frozen=True)
class EvaluationReport:
    """Agent and baselines on the same episodes. ``speedup`` (Restabilize, Tilt): ``1 -
    agent time / best ramp time`` (NaN without a qualifying ramp); ``error_ratio`` (Track):
    agent tracking error / open-loop error."""

    env_id: str
    run_dir: str
    model_file: str
    scene: str
    env_kwargs: dict
    reset_options: dict
    seed: int
    episodes: int
    agent: PolicyStats
    baselines: tuple
    sweep: RampSweep | None
    speedup: float
    error_ratio: float
    wall_s: float
    success: bool = True
    status: int = 0
    message: str = "evaluated"
    robustness: tuple = ()
    baselines_kept_from: str = ""

    def to_dict(self, per_episode: bool = False) -> dict:
        return {
            "env_id": self.env_id,
            "run_dir": self.run_dir,
            "model_file": self.model_file,
            "scene": self.scene,
            "env_kwargs": self.env_kwargs,
            "reset_options": self.reset_options,
            "seed": self.seed,
            "episodes": self.episodes,
            "agent": self.agent.to_dict(per_episode),
            "baselines": [b.to_dict(per_episode) for b in self.baselines],
            "sweep": None if self.sweep is None else self.sweep.to_dict(),
            "speedup": self.speedup,
            "error_ratio": self.error_ratio,
            "robustness": [dict(r) for r in self.robustness],
            "baselines_kept_from": self.baselines_kept_from,
            "wall_s": self.wall_s,
            "success": self.success,
            "status": self.status,
            "message": self.message,
        }

    def summary_lines(self) -> list[str]:
        task = _TASKS[self.env_id]
        scene = _describe_scene(self.env_kwargs, self.reset_options)
        last = self.seed + self.episodes - 1
        head_line = (
            f"{self.env_id}: {self.episodes} episodes, seeds {self.seed}...{last}, "
            f"scene {self.scene} ({scene})"
        )
        lines = [head_line]
        rows = [self.agent] + list(self.baselines)
        head = (
            "policy",
            "success",
            "return",
            "time [T0]" if task != "track" else "track err",
            "max|u2|",
            "failures",
        )
        lines.append(
            f"  {head[0]:<34} {head[1]:>7} {head[2]:>8} {head[3]:>10} {head[4]:>8}  {head[5]}"
        )
        for s in rows:
            val = s.mean_restabilize_time if task != "track" else s.mean_tracking_error
            fails = ", ".join(f"{k} {v}" for k, v in s.failures.items()) or "-"
            lines.append(
                f"  {s.name[:34]:<34} {100 * s.success_rate:6.1f}% {s.mean_return:8.2f} "
                f"{val:10.4g} {s.mean_max_deflection:8.4f}  {fails}"
            )
        if self.sweep is not None:
            q = [
                r
                for r, sr in zip(self.sweep.rates, self.sweep.success_rates)
                if sr >= RAMP_SUCCESS_MIN
            ]
            lines.append(
                f"  ramp sweep: {len(self.sweep.rates)} rates, {len(q)} with success >= "
                f"{100 * RAMP_SUCCESS_MIN:.0f}%"
                + (
                    f"; best {self.sweep.best_rate:.4g} at "
                    f"{self.sweep.mean_times[self.sweep.best]:.2f} T0"
                    if self.sweep.best >= 0
                    else ""
                )
            )
        if self.baselines_kept_from:
            lines.append(f"  baselines kept from {self.baselines_kept_from} (same episodes)")
        if self.robustness:
            what = "time [T0]" if task != "track" else "track err"
            lines.append(
                f"  agent by condition: {'model':<11} {'delay':>5} {'noise':>6} "
                f"{'success':>8} {what:>10}  failures"
            )
            for r in self.robustness:
                val = r["mean_restabilize_time"] if task != "track" else r["mean_tracking_error"]
                fails = ", ".join(f"{k} {v}" for k, v in r["failures"].items()) or "-"
                lines.append(
                    f"  {'':<19}{r['model']:<11} {r['action_delay']:>5d} "
                    f"{r['observation_noise']:>6.3g} {100 * r['success_rate']:7.1f}% "
                    f"{val:10.4g}  {fails}"
                )
        if task != "track" and math.isfinite(self.speedup):
            lines.append(f"  agent time {100 * self.speedup:.1f}% shorter than the best ramp")
        if task == "track" and math.isfinite(self.error_ratio):
            lines.append(f"  agent error / open-loop error = {self.error_ratio:.3f}")
        lines.append(f"  ({self.wall_s:.1f} s)")
        return lines


def _describe_scene(env_kwargs, options):
    parts = []
    for k, v in list(env_kwargs.items()) + [(f"reset {k}", v) for k, v in options.items()]:
        if k == "reward_weights":
            continue
        if k in ("alpha", "alpha_range", "tilt_range", "reset alpha"):
            v = (
                f"{math.degrees(v):.3f} deg"
                if np.ndim(v) == 0
                else "[" + ", ".join(f"{math.degrees(x):.3f}" for x in v) + "] deg"
            )
        parts.append(f"{k} {v}")
    return "; ".join(parts) or "default"


#: Conditions of the robustness table: models, action delays [control steps], observation
#: noise [lbar]. ``"default"`` is the run's own model; ``"env-default"`` the env's default
#: model (``model="modal"`` with the run's arguments but its accuracy ones, ``time_tol``,
#: ``n_modes`` and ``modes_tol``: :func:`env_default_kwargs`), when that is not the run's own.
ROBUSTNESS_MODELS = ("default", "env-default", "reference")
#: The env arguments that set the model's accuracy (left out for the env's default model).
ACCURACY_ARGUMENTS = ("time_tol", "n_modes", "modes_tol")
#: The label of the env's default model in the robustness rows.
ENV_DEFAULT_LABEL = "modal (env default)"
ROBUSTNESS_DELAYS = (0, 1)
ROBUSTNESS_NOISES = (0.0, 0.01)


def env_default_kwargs(env_kwargs: dict) -> dict:
    """``env_kwargs`` with the env's default model: ``model="modal"``, its error control and
    its chosen N (the accuracy arguments left out)."""
    return {k: v for k, v in env_kwargs.items()
            if k not in ACCURACY_ARGUMENTS and k != "model"} | {"model": "modal"}


def runs_env_default(model: str, env_kwargs: dict) -> bool:
    """Whether ``model`` with ``env_kwargs`` (without ``model``) is the env's default model
    (:func:`env_default_kwargs`): the modal model with no accuracy argument set."""
    return model == "modal" and not any(k in env_kwargs for k in ACCURACY_ARGUMENTS)


def evaluate_run(
    run_dir,
    episodes: int = 100,
    seed: int = EVAL_SEED,
    baselines: bool = True,
    ramp_rates=None,
    scene: str = "config",
    which: str = "best",
    write: bool = True,
    numba_threads: int = 1,
    models=ROBUSTNESS_MODELS,
    delays=ROBUSTNESS_DELAYS,
    noises=ROBUSTNESS_NOISES,
    progress: bool = False,
    optimum=None,
) -> EvaluationReport:
    """Evaluate a run's agent and (``baselines``) the scripted baselines and the ramp sweep
    on episodes ``seed .. seed + episodes - 1``, and the agent under every condition of
    ``models`` x ``delays`` x ``noises`` (``"default"``: the run's model; the other names are
    env models, e.g. ``"reference"``; delays in control steps; noise std in lbar, see
    :mod:`training.wrappers`) on the same episodes. ``write``: also write
    ``evaluation_<scene>.json`` into the run folder; without ``baselines``, the baselines of
    an existing file on the same episodes are kept in it (and an agent-only evaluation on
    other episodes goes to ``evaluation_<scene>_agent.json``, never over saved baselines).
    ``progress``: a tqdm bar with an ETA on stderr. ``optimum``: a ``rodsleeve optimize
    --out`` file (Restabilize): its schedule joins the baselines as "optimized open-loop
    (CEM)", on the same episodes. ``numba_threads``: threads of the batched
    env kernel during the evaluation (restored afterwards)."""
    from dynamics.validation import check_int

    from .factory import numba_threads as _threads
    from .wrappers import check_delay, check_noise

    episodes = check_int("episodes", episodes, 1, 100_000)
    seed = check_int("seed", seed, 0)
    check_int("numba_threads", numba_threads, 1, 256)
    models = tuple(models)
    for m in models:
        if m not in ("default", "env-default", "quasistatic", "modal", "reference", "auto"):
            raise ValueError(
                f"model {m!r} is not allowed; allowed: 'default', 'env-default', "
                "'quasistatic', 'modal', 'reference', 'auto'"
            )
    delays = tuple(check_delay(d)[0] for d in delays)
    noises = tuple(check_noise(x) for x in noises)
    with _threads(numba_threads):
        return _evaluate_run(
            run_dir,
            episodes,
            seed,
            baselines,
            ramp_rates,
            scene,
            which,
            write,
            (models, delays, noises),
            progress,
            optimum,
        )


def _plan(env_id, episodes, baselines, ramp_rates, n_extra):
    """Row-steps an evaluation will take (for the progress bar's ETA); ``n_extra``: the
    conditions that are not the agent's own run (which is rolled out once in any case)."""
    import envs

    steps = envs.MAX_EPISODE_STEPS[env_id]
    rollouts = 1 + n_extra
    rows = rollouts * episodes
    if baselines:
        rows += len(baseline_policies(env_id)) * episodes
        if _TASKS[env_id] != "track":
            n_rates = DEFAULT_RAMP_RATES if ramp_rates is None else (
                int(ramp_rates) if isinstance(ramp_rates, int) else len(ramp_rates))
            rows += (n_rates + (18 if _TASKS[env_id] == "restabilize" else 0)) * episodes
            rows += episodes if _TASKS[env_id] == "tilt" else 0
    return rows * steps


#: The real-valued fields of :class:`PolicyStats` (NaN where they do not apply: null in JSON).
_STATS_REALS = ("success_rate", "mean_return", "mean_restabilize_time", "mean_tracking_error",
                "mean_max_deflection", "max_deflection")


def _kept_baselines(path: pathlib.Path, seed, episodes, env_kwargs, options):
    """``(baselines, sweep)`` of a saved evaluation on the same episodes, else None."""
    import json

    if not path.is_file():
        return None
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    same = (
        old.get("seed") == seed
        and old.get("episodes") == episodes
        and json.loads(dumps(old.get("env_kwargs"))) == json.loads(dumps(env_kwargs))
        and json.loads(dumps(old.get("reset_options"))) == json.loads(dumps(options))
    )
    if not same or not old.get("baselines"):
        return None
    names = {f.name for f in PolicyStats.__dataclass_fields__.values()}
    base = []
    for b in old["baselines"]:
        d = {k: v for k, v in b.items() if k in names}
        # the JSON file keeps a NaN (no time: no success, or not this task) as null
        for key in _STATS_REALS:
            if d.get(key) is None:
                d[key] = math.nan
        for key in ("outcomes", "restabilize_times", "returns"):
            d[key] = tuple(d.get(key, ()))
        for key in ("restabilize_times", "returns"):
            d[key] = tuple(math.nan if v is None else v for v in d[key])
        base.append(PolicyStats(**d))
    sw = old.get("sweep")
    sweep = None
    if sw:
        sweep = RampSweep(
            rates=tuple(sw["rates"]),
            success_rates=tuple(sw["success_rates"]),
            mean_times=tuple(math.nan if t is None else t for t in sw["mean_times"]),
            best=int(sw["best"]),
            tilt=bool(sw.get("tilt", False)),
        )
    return tuple(base), sweep


def _evaluate_run(run_dir, episodes, seed, baselines, ramp_rates, scene, which, write,
                  conditions, progress, optimum=None):
    import time

    t0 = time.perf_counter()
    run = load_run(run_dir, which)
    env_id = run.env_id
    task = _TASKS[env_id]
    opt = None
    if optimum is not None:
        if task != "restabilize":
            raise ValueError(f"optimum is for RodSleeve/Restabilize-v0 runs; this run is {env_id}")
        opt = optimum_policy(optimum)
    env_kwargs, options = scene_settings(run.config, scene)
    seeds = [seed + e for e in range(episodes)]
    models, delays, noises = conditions
    own_model = env_kwargs.get("model", "modal")
    own_is_env_default = runs_env_default(own_model, env_kwargs)
    combos = []
    for m in models:
        model = own_model if m == "default" else m
        if m == "env-default":
            model = own_model if own_is_env_default else ENV_DEFAULT_LABEL
        for d in delays:
            for x in noises:
                key = (model, d, x)
                if key not in [c[:3] for c in combos]:
                    combos.append((model, d, x, m == "default" or model == own_model))
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=_plan(env_id, episodes, baselines, ramp_rates,
                        sum(not (own and d == 0 and x == 0.0) for _, d, x, own in combos)),
            unit="rod-step",
            unit_scale=True,
            dynamic_ncols=True,
            desc=f"evaluate {pathlib.Path(run_dir).name}",
            mininterval=1.0,
        )
    try:
        agent_factory = agent_policy(run.model, run.vecnormalize)
        agent = evaluate_policies(
            env_id,
            env_kwargs,
            options,
            [
                (
                    f"agent ({run.algo}, {run.which})",
                    "agent",
                    {"run": str(run.run_dir)},
                    agent_factory,
                )
            ],
            seeds,
            progress=bar,
        )[0]
        robustness = []
        for model, d, x, own in combos:
            if own and d == 0 and x == 0.0:
                st = agent
            else:
                kw = (env_default_kwargs(env_kwargs) if model == ENV_DEFAULT_LABEL
                      else dict(env_kwargs, model=model))
                st = evaluate_policies(
                    env_id,
                    kw,
                    options,
                    [(agent.name, "agent", agent.params, agent_factory)],
                    seeds,
                    action_delay=d,
                    observation_noise=x,
                    progress=bar,
                )[0]
            robustness.append(
                {"model": model, "action_delay": d, "observation_noise": x, **st.to_dict()}
            )
        base, sweep = _baselines(env_id, env_kwargs, options, seeds, task, ramp_rates, bar,
                                 baselines)
    finally:
        if bar is not None:
            bar.close()
    kept_from = ""
    path = pathlib.Path(run_dir) / f"evaluation_{scene}.json"
    if not baselines and write:
        kept = _kept_baselines(path, seed, episodes, env_kwargs, options)
        if kept is not None:
            base, sweep = kept
            kept_from = path.name
        elif path.is_file():
            path = pathlib.Path(run_dir) / f"evaluation_{scene}_agent.json"
    if opt is not None:
        base = [b for b in base if b.kind != "optimum"]
        base += evaluate_policies(env_id, env_kwargs, options, [opt], seeds)
    speedup = math.nan
    ratio = math.nan
    if sweep is not None and sweep.best >= 0 and math.isfinite(agent.mean_restabilize_time):
        speedup = 1.0 - agent.mean_restabilize_time / sweep.mean_times[sweep.best]
    if task == "track" and base:
        ratio = agent.mean_tracking_error / base[0].mean_tracking_error
    report = EvaluationReport(
        env_id=env_id,
        run_dir=str(run.run_dir),
        model_file=f"{run.which}_model.zip",
        scene=scene,
        env_kwargs=env_kwargs,
        reset_options=options,
        seed=seed,
        episodes=episodes,
        agent=agent,
        baselines=tuple(base),
        sweep=sweep,
        speedup=speedup,
        error_ratio=ratio,
        wall_s=time.perf_counter() - t0,
        robustness=tuple(robustness),
        baselines_kept_from=kept_from,
    )
    if write:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(dumps(report.to_dict(per_episode=True), indent=1))
    return report


def _baselines(env_id, env_kwargs, options, seeds, task, ramp_rates, bar, enabled):
    """The scripted baselines and the ramp sweep (``([], None)`` when not ``enabled``)."""
    base = []
    sweep = None
    if not enabled:
        return base, sweep
    base = evaluate_policies(
        env_id, env_kwargs, options, baseline_policies(env_id), seeds, progress=bar
    )
    if task != "track":
        sweep, sweep_stats = ramp_sweep(
            env_id, env_kwargs, options, seeds, rates=ramp_rates, progress=bar
        )
        if sweep.best >= 0:
            b = sweep_stats[sweep.best]
            base.insert(
                0,
                PolicyStats(
                    **{**asdict(b), "name": f"best constant ramp {b.params['load_rate']:.4g}"}
                ),
            )
        if task == "tilt":
            best_tilt = max(sweep_stats, key=lambda s: s.success_rate)
            base.append(
                PolicyStats(
                    **{
                        **asdict(best_tilt),
                        "name": "best constant tilt "
                        f"(load {best_tilt.params['load_rate']:.3g})",
                    }
                )
            )
            if not env_kwargs.get("control_load", True):  # the agent's env: tilt only
                dim = _env_config(env_id, env_kwargs).action_dim
                base += evaluate_policies(
                    env_id,
                    env_kwargs,
                    options,
                    [
                        (
                            "constant tilt (automatic load ramp)",
                            "ramp",
                            {"tilt_rate": 0.0},
                            lambda v: ConstantRows(np.zeros((v.num_envs, dim))),
                        )
                    ],
                    seeds,
                    progress=bar,
                )
    return base, sweep
