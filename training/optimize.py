"""``rodsleeve optimize``: an optimized open-loop Restabilize schedule, the "optimum" that an
agent's time is compared with.

The schedule is the load-rate action ``a(t)`` in [-1, 1] (``dp/dt = a * max_load_rate``) for
``0 <= t < horizon``, then 1 (the load rises to the env's cap ``p_max`` and stays there,
where the env's success test holds it; a hold at ``p_goal`` itself does not count as
restabilized): either piecewise linear through ``knots``
values at ``t_j = j * horizon / (knots - 1)``, or one raw action per control step. The
cross-entropy method (CEM; Rubinstein 1999) samples a population of schedules from a
diagonal Gaussian, runs every candidate on the same episodes in one batched vector env
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, one kernel call per
step for all rods), refits the Gaussian to the elite fraction and keeps the best schedule
seen (the fastest that succeeds on every episode; until one does, the one with the fewest
failed episodes and then the lowest cost), which competes again in every iteration.
Cost of an episode: its time to restabilize (``info["restabilize_time"]``, T0) when it
succeeds within ``time_cap``; otherwise ``time_cap + 10 + 100 d`` with ``d`` the mean
distance ``|(l_in, u2) - (l_eq, u2_eq)|`` [lbar] from the quasi-static state after the
horizon (how much vibration the schedule leaves: success is "settled within ``settle_tol``
for ``hold_time``", a needle that a constant schedule misses), plus 100 for an episode that
ends in a failure (ejection, jump, ...); a success adds ``min(d, 0.04)`` to its time, which
breaks ties between times (a multiple of the control step) without reordering them. A
candidate's cost is the mean over its episodes.

The best schedule is re-run on ``check_model`` (default ``"reference"``, the converged
dynamics) on the same episodes: the time there is the optimum reported in the tables, so
that it does not exploit model error. The best constant ramp on the same episodes
(:func:`training.evaluate.ramp_sweep`) is reported beside it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["OptimizeResult", "OptimizeSpec", "load_schedule", "optimize", "run_schedule",
           "schedule_actions"]


@dataclass(frozen=True)
class OptimizeSpec:
    env_id: str = "RodSleeve/Restabilize-v0"
    knots: int | None = 12
    """Knots of the piecewise-linear schedule; None: one raw action per control step."""
    horizon: float = 2.5
    """Length of the schedule [T0]; the action is ``tail_action`` afterwards."""
    tail_action: float = 1.0
    population: int = 64
    iterations: int = 40
    elite_fraction: float = 0.125
    init_mean: float | None = None
    """Initial mean of every knot; None: the constant rate that reaches ``p_max`` at
    ``horizon``."""
    init_std: float = 0.5
    min_std: float = 0.02
    extra_std: float = 0.2
    """Noise added to the elite's spread, decaying linearly to 0 over the iterations
    (Szita and Lorincz 2006): keeps the CEM from collapsing on the first success."""
    episodes: int = 1
    """Episodes (scenes) each candidate runs on."""
    seed: int = 0
    scene_seed: int = 10_000
    scene: str = "nominal"
    """``nominal``: the env's default scene; ``config``: the PPO config's randomized scenes."""
    model: str = "modal"
    check_model: str = "reference"
    time_cap: float = 20.0
    """Episodes still running at ``time_cap`` [T0] count as failures (saves the time limit)."""
    ramp_rates: int = 100
    progress: bool = True

    def to_dict(self):
        return dataclasses.asdict(self)


def schedule_actions(params: np.ndarray, n_steps: int, dt: float, knots: int | None,
                     horizon: float, tail: float = 1.0) -> np.ndarray:
    """Actions ``(B, n_steps)`` of the schedules ``params`` (``(B, knots)`` or ``(B,
    horizon / dt)``), clipped to [-1, 1]; ``tail`` from ``horizon`` on."""
    p = np.clip(np.atleast_2d(np.asarray(params, dtype=float)), -1.0, 1.0)
    t = np.arange(n_steps) * dt
    out = np.full((p.shape[0], n_steps), float(tail))
    inside = t < horizon - 1e-12
    if knots is None:
        m = min(int(inside.sum()), p.shape[1])
        out[:, :m] = p[:, :m]
        return out
    tk = np.linspace(0.0, horizon, knots)
    for i in range(p.shape[0]):
        out[i, inside] = np.interp(t[inside], tk, p[i])
    return out


def load_schedule(path) -> tuple:
    """``(actions, tail, result)`` of a schedule saved by ``rodsleeve optimize --out FILE``:
    the best schedule's actions per control step, the action after them, and the whole saved
    result (a dict); a ``ValueError`` naming the file if it is missing or not such a result."""
    import json
    import pathlib

    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"optimum file {str(path)!r} does not exist")
    try:
        res = json.loads(path.read_text())
        actions = np.asarray(res["best_actions"], dtype=float)
        tail = float(res["spec"]["tail_action"])
    except (ValueError, KeyError, TypeError):
        raise ValueError(
            f"optimum file {str(path)!r} is not a `rodsleeve optimize --out` result"
        ) from None
    return actions, tail, res


def _scene(spec: OptimizeSpec):
    if spec.scene == "nominal":
        return {}, {}
    from .config import resolve_config
    from .evaluate import scene_settings

    kw, opts = scene_settings(resolve_config("ppo", spec.env_id), "config")
    kw.pop("reward_weights", None)
    kw.pop("model", None)
    return kw, opts


def run_schedule(env_id, env_kwargs, options, actions, seeds, time_cap, tail=1.0):
    """Run the schedules ``actions`` ``(B, n_steps)`` (then ``tail``), each on every seed
    (rows ``b * len(seeds) + e``). Returns ``(times, success, costs)`` of shape ``(B,
    len(seeds))`` (time NaN where not restabilized within ``time_cap``; cost: see the module
    docstring)."""
    import gymnasium

    import envs
    from envs import _kernels as kernels

    seeds = [int(s) for s in seeds]
    B, n_steps = actions.shape
    E = len(seeds)
    venv = gymnasium.make_vec(env_id, num_envs=B * E, vectorization_mode="vector_entry_point",
                              **env_kwargs)
    n = B * E
    config = venv.unwrapped.config if hasattr(venv, "unwrapped") else venv.config
    dt = config.dt
    scale = config.obs_scale  # observations are physical values / scale
    cap = min(int(math.ceil(time_cap / dt)), envs.MAX_EPISODE_STEPS[env_id])
    try:
        venv.reset(seed=seeds * B, options=options or None)
        done = np.zeros(n, dtype=bool)
        ok = np.zeros(n, dtype=bool)
        times = np.full(n, np.nan)
        failed = np.zeros(n, dtype=bool)
        dev = np.zeros(n)
        n_dev = 0
        rows = np.repeat(np.arange(B), E)
        success = int(kernels.Outcome.SUCCESS)
        for k in range(cap):
            a = actions[rows, k] if k < n_steps else np.full(n, float(tail))
            obs, _, term, trunc, info = venv.step(a.reshape(n, 1))
            live = ~done
            if k >= n_steps:
                raw = obs * scale
                d = np.hypot(raw[:, 4] - raw[:, 10], raw[:, 6] - raw[:, 11])
                dev[live] += d[live]
                n_dev += 1
            new = (term | trunc) & live
            if new.any():
                succ = new & (info["outcome"] == success)
                ok |= succ
                failed |= new & ~succ
                times[succ] = info["restabilize_time"][succ]
                done |= new
            if done.all():
                break
    finally:
        venv.close()
    dev /= max(n_dev, 1)
    # successes: the time, ties (times come in control steps) broken by the residual motion
    cost = np.where(ok, times + np.minimum(dev, 0.04), time_cap + 10.0 + 100.0 * dev
                    + 100.0 * failed)
    return times.reshape(B, E), ok.reshape(B, E), cost.reshape(B, E)


def _rank_keys(times, ok, cost):
    """Candidates from best to worst: by the number of failed episodes, then mean cost."""
    return np.lexsort((cost.mean(axis=1), (~ok).sum(axis=1)))


@dataclass(frozen=True)
class OptimizeResult:
    env_id: str
    spec: dict
    env_kwargs: dict
    reset_options: dict
    seeds: tuple
    best_params: tuple
    best_actions: tuple
    time: float
    """Mean time to restabilize of the best schedule on ``spec.model`` [T0]."""
    success_rate: float
    check_model: str
    check_time: float
    """The same on ``check_model`` (the optimum of the tables) [T0]."""
    check_success_rate: float
    best_ramp_rate: float
    best_ramp_time: float
    history: tuple
    """Best mean time after each iteration [T0] (inf, null in JSON: no candidate succeeded
    yet)."""
    evaluations: int
    wall_s: float
    success: bool = True
    """Whether there is an optimum: the best schedule restabilized on at least one episode
    on ``check_model`` (``check_success_rate > 0``)."""
    status: int = 0
    """0: optimized; 1: no schedule restabilized on ``check_model`` (see ``message``)."""
    message: str = "optimized"

    def to_dict(self):
        return dataclasses.asdict(self)

    def summary_lines(self):
        kind = f"{self.spec['knots']} knots" if self.spec["knots"] else "raw actions"
        scene = "nominal scene" if self.spec["scene"] == "nominal" else "config scenes"
        lines = [
            (f"{self.env_id}, {scene} ({len(self.seeds)} episode(s)): CEM over {kind}, "
             f"horizon {self.spec['horizon']:g} T0, {self.evaluations} schedules in "
             f"{self.wall_s:.1f} s"),
            (f"  best schedule on {self.spec['model']}: success {100 * self.success_rate:.0f}%, "
             f"time {_time_text(self.time)}"),
            (f"  re-checked on {self.check_model}: success {100 * self.check_success_rate:.0f}%, "
             f"time {_time_text(self.check_time)}  "
             + ("(the optimum)" if self.success else "(no optimum)")),
            f"  best constant ramp on {self.spec['model']}: "
            + (f"rate {self.best_ramp_rate:.4g}, time {_time_text(self.best_ramp_time)}"
               if math.isfinite(self.best_ramp_time) else "none restabilized"),
        ]
        if not self.success:
            lines.append(f"  FAILED: {self.message}")
        return lines


def _time_text(t: float) -> str:
    """``2.850 T0``, or ``none`` where no episode restabilized (NaN)."""
    return f"{t:.3f} T0" if math.isfinite(t) else "none"


def _outcome(spec, success_rate: float, check_success_rate: float) -> tuple:
    """``(success, status, message)`` of a result (see :class:`OptimizeResult`)."""
    if check_success_rate > 0:
        return True, 0, "optimized"
    n = spec.population * spec.iterations
    if success_rate > 0:
        return False, 1, (f"the best schedule restabilized on {spec.model} but on none of the "
                          f"{spec.episodes} episode(s) on {spec.check_model}: no optimum")
    return False, 1, (f"no schedule succeeded: the best (lowest-cost) of the {n} schedules "
                      f"tried restabilized on none of the {spec.episodes} episode(s), on "
                      f"{spec.model} or on {spec.check_model}: no optimum (try more "
                      "iterations, a larger population or another horizon)")


#: The largest ``seed`` and ``scene_seed`` (the training commands' bound).
SEED_MAX = 2**31 - 1


def _check_spec(spec: OptimizeSpec, names: dict | None = None):
    """A ``ValueError`` for a bad field; ``names``: the name to give each field in the
    message (the command line's options), else the field's own."""
    from dynamics.validation import check_int, check_real

    def n(field):
        return (names or {}).get(field, "env id" if field == "env_id" else field)

    if spec.env_id != "RodSleeve/Restabilize-v0":
        raise ValueError(f"{n('env_id')} {spec.env_id!r} is not allowed; allowed: "
                         "'RodSleeve/Restabilize-v0' (an open-loop load schedule)")
    if spec.knots is not None:
        check_int(n("knots"), spec.knots, 2, 1000)
    check_real(n("horizon"), spec.horizon, 0.0, 100.0, low_open=True, unit="T0")
    check_real(n("tail_action"), spec.tail_action, -1.0, 1.0)
    check_int(n("population"), spec.population, 4, 100_000)
    check_int(n("iterations"), spec.iterations, 1, 100_000)
    check_real(n("elite_fraction"), spec.elite_fraction, 0.0, 0.5, low_open=True)
    check_int(n("episodes"), spec.episodes, 1, 10_000)
    check_int(n("seed"), spec.seed, 0, SEED_MAX)
    check_int(n("scene_seed"), spec.scene_seed, 0, SEED_MAX)
    if spec.scene not in ("nominal", "config"):
        raise ValueError(f"{n('scene')} {spec.scene!r} is not allowed; allowed: 'nominal', "
                         "'config'")
    for name in ("model", "check_model"):
        val = getattr(spec, name)
        if val not in ("quasistatic", "modal", "reference", "auto"):
            raise ValueError(f"{n(name)} {val!r} is not allowed; allowed: 'quasistatic', "
                             "'modal', 'reference', 'auto'")


def optimize(spec: OptimizeSpec) -> OptimizeResult:
    """Run the CEM (see the module docstring)."""
    from .evaluate import ramp_sweep
    from .factory import numba_threads

    _check_spec(spec)
    t0 = time.perf_counter()
    env_kwargs, options = _scene(spec)
    seeds = [spec.scene_seed + e for e in range(spec.episodes)]
    from envs.base import EnvConfig

    cfg = EnvConfig("restabilize", **env_kwargs)
    dt = cfg.dt
    if spec.init_mean is None:
        import gymnasium

        env = gymnasium.make(spec.env_id, **env_kwargs)
        _, info = env.reset(seed=seeds[0], options=options or None)
        env.close()
        target = float(info["p_max"] if spec.tail_action > 0 else info["p_goal"])
        init_mean = min(1.0, 1.01 * target / (spec.horizon * cfg.max_load_rate))
    else:
        init_mean = float(spec.init_mean)
    n_steps = int(round(spec.horizon / dt))
    dim = spec.knots if spec.knots is not None else n_steps
    rng = np.random.default_rng(spec.seed)
    mean = np.full(dim, init_mean)
    std = np.full(dim, float(spec.init_std))
    n_elite = max(2, int(round(spec.elite_fraction * spec.population)))
    best_p, best_t = None, math.inf
    # until a schedule succeeds on every episode, the best one tried is the first in the
    # ranking (:func:`_rank_keys`: fewest failed episodes, then lowest mean cost)
    best_key = (math.inf, math.inf)
    history = []
    evals = 0
    kw = dict(env_kwargs, model=spec.model)
    bar = None
    if spec.progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=spec.iterations, unit="it", desc="optimize (CEM)", dynamic_ncols=True)
    with numba_threads(1):
        try:
            for it in range(spec.iterations):
                pop = np.clip(mean + std * rng.standard_normal((spec.population, dim)), -1, 1)
                if best_p is not None:
                    pop[0] = best_p  # elitism: the best so far competes again
                acts = schedule_actions(pop, n_steps, dt, spec.knots, spec.horizon,
                                        spec.tail_action)
                times, ok, ret = run_schedule(spec.env_id, kw, options, acts, seeds,
                                              spec.time_cap, spec.tail_action)
                evals += spec.population
                order = _rank_keys(times, ok, ret)
                top = order[0]
                if ok[top].all():
                    t_top = float(times[top].mean())
                    if t_top < best_t:
                        best_t, best_p = t_top, pop[top].copy()
                elif best_t == math.inf:  # no full success yet: the lowest cost so far
                    key = (int((~ok[top]).sum()), float(ret[top].mean()))
                    if key < best_key:
                        best_key, best_p = key, pop[top].copy()
                elite = pop[order[:n_elite]]
                mean = elite.mean(axis=0)
                frac = 1.0 - it / max(spec.iterations - 1, 1)
                std = np.sqrt(elite.var(axis=0) + (spec.extra_std * frac) ** 2)
                std = np.maximum(std, spec.min_std)
                history.append(best_t)
                if bar is not None:
                    bar.set_postfix_str(f"best {best_t:.3f} T0")
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        acts = schedule_actions(best_p[None], n_steps, dt, spec.knots, spec.horizon,
                                spec.tail_action)
        t_m, ok_m, _ = run_schedule(spec.env_id, kw, options, acts, seeds, spec.time_cap,
                                    spec.tail_action)
        t_c, ok_c, _ = run_schedule(spec.env_id, dict(env_kwargs, model=spec.check_model),
                                    options, acts, seeds, spec.time_cap, spec.tail_action)
        sweep, _ = ramp_sweep(spec.env_id, kw, options, seeds, rates=spec.ramp_rates)

    def _mean_time(t, ok):
        return float(np.mean(t[ok])) if ok.any() else math.nan

    success, status, message = _outcome(spec, float(ok_m.mean()), float(ok_c.mean()))
    return OptimizeResult(
        env_id=spec.env_id,
        spec=spec.to_dict(),
        env_kwargs=env_kwargs,
        reset_options=options,
        seeds=tuple(seeds),
        best_params=tuple(float(x) for x in best_p),
        best_actions=tuple(float(x) for x in acts[0]),
        time=_mean_time(t_m, ok_m),
        success_rate=float(ok_m.mean()),
        check_model=spec.check_model,
        check_time=_mean_time(t_c, ok_c),
        check_success_rate=float(ok_c.mean()),
        best_ramp_rate=sweep.best_rate,
        best_ramp_time=float(sweep.mean_times[sweep.best]) if sweep.best >= 0 else math.nan,
        history=tuple(history),
        evaluations=evals,
        wall_s=time.perf_counter() - t0,
        success=success,
        status=status,
        message=message,
    )
