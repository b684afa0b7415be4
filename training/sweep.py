"""``rodsleeve sweep``: N training seeds (times an optional hyperparameter grid) on Ray Tune,
each trial one SB3 run of :func:`training.train.train` followed by an evaluation of its agent
on fresh episodes; per-seed results and aggregates with confidence intervals in one folder.

A sweep folder (``<out>/<name>``) holds:

==========================  ================================================================
``sweep.yaml``              the sweep's arguments (:class:`SweepSpec`)
``runs/<trial>/``           each trial's run folder (as ``rodsleeve train`` writes it)
``trials.csv``              one row per trial: grid point, seed, success rate, mean time to
                            restabilize (Track: tracking error), the time on the nominal
                            scene (``nominal_time``, below), training wall time, the
                            trial process's niceness (local Ray: the driver's, not Ray's 15)
``sweep.json``              the rows and, per grid point, the mean and the interquartile mean
                            of each metric with 95% stratified-bootstrap intervals
                            (:mod:`training.stats`)
``performance_profile.png`` the fraction of seeds above each success rate and below each time
``ray/``                    Ray Tune's experiment folder (trial logs, ``result.json``)
``sweep_failed.json``       only when a trial crashed or the sweep was interrupted: the error
                            and the number of trials that finished (their rows, serial
                            backend, in ``trials_partial.csv``); no ``trials.csv`` then
==========================  ================================================================

Trials run on a local Ray started by the command (``num_cpus``: the machine's CPU count;
one CPU per trial unless ``cpus_per_trial``) or, with ``address``, on a running cluster
(``ray start --head`` on one machine, ``ray start --address=<head>:6379`` on the others; see
docs/training.md). ``backend="serial"`` runs the trials one after the other in this process,
without Ray. The evaluation of a trial runs the deterministic agent on episodes ``eval_seed
..`` (by default :data:`training.evaluate.EVAL_SEED`, disjoint from the validation seeds of
training) on the run's randomized scenes, and once on the config's nominal scene (its ranges
and reset options removed, :func:`training.evaluate.scene_settings` with ``"fixed"``; episode
``eval_seed``): ``nominal_time`` [T0], the time to restabilize there, with a failed episode
counted as the episode's time limit (so that a failing seed ranks last in the IQM instead of
being dropped; Track: NaN). It is the figure to compare with ``rodsleeve optimize``'s optimum
(issue 13's "<= 1.25x the optimized schedule on the nominal scene").
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import os
import pathlib
import time
from dataclasses import dataclass, field

import yaml

from dynamics.jsonio import dumps

__all__ = ["FAILED_NAME", "SEEDS_MAX", "SEED_MAX", "TRIALS_MAX", "SweepResult", "SweepSpec", "check_grid",
           "grid_points", "run_sweep", "run_trial"]

#: The largest training or evaluation seed of a sweep.
SEED_MAX = 2**31 - 1
#: The most seeds a sweep may train (each is one trial per grid point).
SEEDS_MAX = 1000
#: The most trials (grid points x seeds) a sweep may run.
TRIALS_MAX = 10_000
#: The fields of a sweep folder's name template (``SweepSpec.name``).
NAME_FIELDS = ("env", "algo", "time")

TUNE_EXTRA_HINT = 'pip install -e ".[tune]"'
#: the evaluation metrics of a trial; every delay of ``SweepSpec.eval_delays`` after the first
#: repeats them, suffixed ``_d<delay>``
_DELAYED = ("success_rate", "mean_time", "tracking_error", "nominal_time")


def _delayed_names(delays) -> tuple:
    """``(name, metric, delay)`` of the columns of every delay after the first."""
    return tuple((f"{m}_d{d}", m, d) for d in tuple(delays)[1:] for m in _DELAYED)


def _evaluated(delays=(0,)) -> tuple:
    """The evaluation columns: the first delay's under the plain names, then the others'."""
    return _DELAYED + tuple(n for n, _, _ in _delayed_names(delays))


def _metrics(delays=(0,)) -> tuple:
    """The aggregated metrics: the evaluation columns and the training wall time."""
    return _evaluated(delays) + ("train_wall_s",)


@dataclass(frozen=True)
class SweepSpec:
    """Arguments of a sweep (defaults: the shipped config decides)."""

    env_id: str = "RodSleeve/Restabilize-v0"
    algo: str = "ppo"
    seeds: tuple = (0, 1, 2, 3, 4)
    """Training seeds, distinct, in [0, :data:`SEED_MAX`], at most :data:`SEEDS_MAX`; every
    grid point is trained once per seed (at most :data:`TRIALS_MAX` trials in all)."""
    grid: dict = field(default_factory=dict)
    """Hyperparameter grid ``{name: [values]}`` (config keys, e.g. ``learning_rate``)."""
    timesteps: int | None = None
    n_envs: int | None = None
    config: str | None = None
    model: str | None = None
    eval_episodes: int = 100
    """Episodes of each trial's final evaluation (fresh seeds)."""
    eval_seed: int = 10_000
    """First evaluation episode's seed, in [0, :data:`SEED_MAX`]."""
    eval_delays: tuple = (0,)
    """Action delays [control steps] of the final evaluation, on the same episodes: the first
    gives the row's ``success_rate``, ``mean_time``, ``tracking_error``; every further ``d``
    adds them as ``<metric>_d<d>`` (aggregated too), e.g. ``(0, 1)`` for a robust config."""
    out: str = "sweeps"
    name: str = "{env}__{algo}__{time}"
    """Template of the sweep folder's name (fields :data:`NAME_FIELDS`)."""
    backend: str = "ray"
    """``ray`` (Ray Tune) or ``serial`` (in this process, no Ray)."""
    address: str | None = None
    """Ray cluster address (``auto``, ``<head>:6379``); None: start a local Ray."""
    num_cpus: int | None = None
    """CPUs of the local Ray (None: the machine's count)."""
    cpus_per_trial: float = 1.0
    train_overrides: dict = field(default_factory=dict)
    """Config entries applied to every trial (e.g. a short ``eval_freq``)."""
    reps: int = 2000
    """Bootstrap replications of the confidence intervals."""

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["seeds"] = list(self.seeds)
        d["eval_delays"] = list(self.eval_delays)
        return d


def grid_points(grid: dict) -> list[dict]:
    """Every combination of the grid's values (``[{}]`` for an empty grid)."""
    if not grid:
        return [{}]
    for key, vals in grid.items():
        if not isinstance(vals, list | tuple) or not vals:
            raise ValueError(f"grid {key!r} = {vals!r} is not allowed; allowed: a non-empty list")
    keys = list(grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


#: Project config keys (``training.config.SPECIAL_KEYS``) whose value is an integer.
_INT_KEYS = ("n_timesteps", "n_envs", "eval_freq", "eval_episodes", "eval_seed",
             "checkpoint_freq")
#: Algorithm arguments that take a number or a ``lin_<number>`` string (linear decay).
_LIN_KEYS = ("learning_rate", "clip_range")
#: Algorithm arguments whose default is None but whose value is a number.
_OPTIONAL_REALS = ("clip_range_vf", "target_kl")
#: Algorithm arguments with values of several types (SB3 checks them): not checked here.
_FREE_KEYS = ("train_freq",)


def _is_real(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _is_lin(text: str) -> bool:
    """``lin_<positive number>``: a linear decay to 0 (``training.config``)."""
    try:
        return text.startswith("lin_") and math.isfinite(x := float(text[4:])) and x > 0
    except ValueError:
        return False


def check_grid(grid: dict, algo: str, name: str = "grid") -> dict:
    """The grid with its keys and values checked against ``algo`` (imports SB3): every key
    a config key (an SB3 argument of the algorithm or one of ``SPECIAL_KEYS``), every axis a
    non-empty list of distinct values of the key's type (the type of the SB3 default: an
    integer where it is an int, a finite number where it is a float, a bool where it is a
    bool; ``learning_rate`` and ``clip_range`` also ``lin_<number>``). An integral float for
    an integer key (``1e3``) becomes an int. A ``ValueError`` names ``name`` (the option
    ``--grid`` on the command line), the key and the value."""
    import inspect

    from .config import (
        HYPERPARAMETER_RANGES,
        SPECIAL_KEYS,
        _algo_arguments,
        algo_class,
        check_algo,
        check_hyperparameter,
    )

    check_algo(algo)
    params = inspect.signature(algo_class(algo).__init__).parameters
    allowed = set(SPECIAL_KEYS) | _algo_arguments(algo)
    out = {}
    for key, vals in grid.items():
        if key not in allowed:
            raise ValueError(f"{name} {key}=... is not allowed: {key!r} is not a config key of "
                             f"{algo}; allowed: {sorted(allowed)}")
        if not isinstance(vals, list | tuple) or not vals:
            raise ValueError(f"{name} {key}={vals!r} is not allowed; allowed: a non-empty list "
                             "of values")
        default = (0 if key in _INT_KEYS else
                   params[key].default if key in params else inspect.Parameter.empty)
        if key in _OPTIONAL_REALS:
            default = 0.0
        kept = []
        for v in vals:
            what = f"{name} {key}={v!r} is not allowed"
            if v is None or (isinstance(v, str) and not v.strip()):
                raise ValueError(f"{what} (an empty value); allowed: a value for each entry")
            if key in _FREE_KEYS:
                pass
            elif isinstance(default, bool):
                if not isinstance(v, bool):
                    raise ValueError(f"{what}; allowed: true or false")
            elif isinstance(default, int):
                if not (_is_real(v) and float(v).is_integer()):
                    more = "" if key in _INT_KEYS else f" (the {algo} default is {default!r})"
                    raise ValueError(f"{what}; allowed: an integer{more}")
                v = int(v)
            elif isinstance(default, float):
                lin = key in _LIN_KEYS and isinstance(v, str) and _is_lin(v)
                if not (_is_real(v) or lin):
                    more = (" or lin_<positive number> (linear decay to 0)" if key in _LIN_KEYS
                            else "")
                    raise ValueError(f"{what}; allowed: a finite number{more} (the {algo} "
                                     f"default is {default!r})")
            if key in HYPERPARAMETER_RANGES:  # the value's range (SB3's asserts, meaning)
                v = check_hyperparameter(algo, key, v, what)
            elif key in _INT_KEYS:
                low = 0 if key == "eval_seed" else 1
                if v < low:
                    raise ValueError(f"{what}; allowed: an integer >= {low}")
            kept.append(v)
        if len({repr(v) for v in kept}) != len(kept):
            raise ValueError(f"{name} {key}={list(vals)!r} is not allowed (a value given "
                             "twice); allowed: distinct values")
        out[key] = kept
    return out


def _point_name(point: dict) -> str:
    if not point:
        return "default"
    return ",".join(f"{k}={v}" for k, v in point.items())


#: Ray's setting of its workers' niceness (read by the raylet from the environment).
WORKER_NICENESS_VAR = "RAY_worker_niceness"


def run_trial(config: dict) -> dict:
    """One trial: train with ``config["seed"]`` and the grid point's overrides, then evaluate
    the agent on fresh episodes. Returns the trial's row (a plain dict)."""
    from .args import TrainArgs
    from .evaluate import (
        _TASKS,
        agent_policy,
        evaluate_policies,
        load_run,
        nominal_scene_time,
        scene_settings,
    )
    from .factory import numba_threads
    from .train import train

    spec = config["spec"]
    point = config["point"]
    seed = int(config["seed"])
    runs = pathlib.Path(config["runs_dir"])
    runs.mkdir(parents=True, exist_ok=True)
    overrides = {**(spec.get("train_overrides") or {}), **point}
    targs = TrainArgs(
        env_id=spec["env_id"],
        algo=spec["algo"],
        timesteps=spec.get("timesteps"),
        seed=seed,
        n_envs=spec.get("n_envs"),
        out=str(runs),
        config=spec.get("config"),
        model=spec.get("model"),
        run_name=f"{config['point_id']:02d}_s{seed}",
        progress=False,
        overrides=overrides or None,
    )
    res = train(targs)
    run = load_run(res.run_dir, "best")
    env_kwargs, options = scene_settings(run.config, "config")
    seeds = [int(spec["eval_seed"]) + e for e in range(int(spec["eval_episodes"]))]
    delays = [int(d) for d in (spec.get("eval_delays") or [0])]
    task = _TASKS[run.env_id]
    t0 = time.perf_counter()
    evals = {}
    agent = agent_policy(run.model, run.vecnormalize)
    with numba_threads(1):
        for d in delays:
            st = evaluate_policies(run.env_id, env_kwargs, options,
                                   [("agent", "agent", {}, agent)], seeds, action_delay=d)[0]
            evals[d] = {
                "success_rate": st.success_rate,
                "mean_time": st.mean_restabilize_time if task != "track" else math.nan,
                "tracking_error": st.mean_tracking_error if task == "track" else math.nan,
                # the nominal scene, one deterministic episode
                "nominal_time": (nominal_scene_time(run.env_id, run.config, agent,
                                                    int(spec["eval_seed"]), action_delay=d)[0]
                                 if task != "track" else math.nan),
                "failures": st.failures,
            }
    first = evals[delays[0]]
    delayed = {name: evals[d][m] for name, m, d in _delayed_names(delays)}
    return {
        "point": _point_name(point),
        "point_id": int(config["point_id"]),
        "seed": seed,
        "success_rate": first["success_rate"],
        "mean_time": first["mean_time"],
        "tracking_error": first["tracking_error"],
        "nominal_time": first["nominal_time"],
        **delayed,
        "train_wall_s": res.wall_s,
        "eval_wall_s": time.perf_counter() - t0,
        "timesteps": res.timesteps,
        "failures": json.dumps(first["failures"]),
        "run_dir": res.run_dir,
        "niceness": os.nice(0),
    }


@dataclass(frozen=True)
class SweepResult:
    sweep_dir: str
    rows: tuple
    aggregates: dict
    plot: str
    wall_s: float
    backend: str
    success: bool = True
    status: int = 0
    message: str = "swept"

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def summary_lines(self) -> list[str]:
        lines = [f"sweep {self.sweep_dir}: {len(self.rows)} trials in {self.wall_s:.1f} s "
                 f"({self.backend})"]
        for name, agg in self.aggregates.items():
            lines.append(f"  {name}: {agg['n_trials']} seeds")
            for metric in [k for k, v in agg.items() if isinstance(v, dict)]:
                a = agg.get(metric)
                if not a or a["n"] == 0:
                    continue
                lines.append(
                    f"    {metric:<15} mean {a['mean']:.4g} [{a['mean_ci'][0]:.4g}, "
                    f"{a['mean_ci'][1]:.4g}]  IQM {a['iqm']:.4g} [{a['iqm_ci'][0]:.4g}, "
                    f"{a['iqm_ci'][1]:.4g}]  (n = {a['n']}, 95% CI)"
                )
        lines.append(f"  per-seed rows: {pathlib.Path(self.sweep_dir) / 'trials.csv'}")
        lines.append(f"  performance profile: {self.plot}")
        return lines


def _check(spec: SweepSpec, names: dict | None = None):
    """Check every argument that needs no import of SB3; ``names``: the name to give each
    field in a message (the command line's options), else the field's own."""
    from dynamics.validation import check_int

    from .config import check_algo, check_env_id
    from .factory import run_name

    def n(field):
        return (names or {}).get(field, field)

    check_env_id(spec.env_id)
    check_algo(spec.algo)
    if spec.backend not in ("ray", "serial"):
        raise ValueError(f"{n('backend')} {spec.backend!r} is not allowed; allowed: 'ray', "
                         "'serial'")
    seeds = tuple(spec.seeds)
    if not seeds:
        raise ValueError(f"{n('seeds')} is empty; allowed: one or more seeds")
    if len(seeds) > SEEDS_MAX:
        raise ValueError(f"{n('seeds')} has {len(seeds)} seeds; allowed: at most {SEEDS_MAX}")
    for s in seeds:
        check_int(f"{n('seeds')} entry", s, 0, SEED_MAX)
    twice = sorted({int(s) for s in seeds if seeds.count(s) > 1})
    if twice:
        raise ValueError(f"{n('seeds')} = {list(seeds)} repeats the seed(s) "
                         f"{', '.join(map(str, twice))}; allowed: distinct seeds (a repeated "
                         "seed trains the same agent again and counts it twice)")
    check_int(n("eval_episodes"), spec.eval_episodes, 1, 100_000)
    check_int(n("eval_seed"), spec.eval_seed, 0, SEED_MAX)
    if not spec.eval_delays or len(set(spec.eval_delays)) != len(spec.eval_delays):
        raise ValueError(f"{n('eval_delays')} = {spec.eval_delays!r} is not allowed; allowed: "
                         f"one or more distinct delays in [0, 100] control steps")
    for d in spec.eval_delays:
        check_int(f"{n('eval_delays')} entry", d, 0, 100)
    check_int(n("reps"), spec.reps, 100, 10**6)
    if spec.num_cpus is not None:
        check_int(n("num_cpus"), spec.num_cpus, 1, 100_000)
    if not (0 < float(spec.cpus_per_trial) <= 1024):
        raise ValueError(
            f"{n('cpus_per_trial')} = {spec.cpus_per_trial!r} is not allowed; allowed: (0, 1024]"
        )
    if spec.backend == "ray" and not spec.address:
        # a local Ray has num_cpus CPUs: a trial asking for more would wait for ever
        cpus = spec.num_cpus or os.cpu_count() or 1
        given = (f"{n('num_cpus')} = {spec.num_cpus}" if spec.num_cpus
                 else f"the local Ray's {cpus} CPU(s) (this machine's count; "
                      f"{n('num_cpus')} to change)")
        if float(spec.cpus_per_trial) > cpus:
            raise ValueError(
                f"{n('cpus_per_trial')} = {spec.cpus_per_trial:g} is more than {given}: no "
                f"trial could start; allowed: at most {cpus} CPU(s) per trial")
    if spec.address is not None and (not isinstance(spec.address, str)
                                     or not spec.address.strip()):
        raise ValueError(f"{n('address')} = {spec.address!r} is not allowed; allowed: 'auto', "
                         "HOST:PORT or ray://HOST:PORT of a running Ray cluster")
    if not isinstance(spec.grid, dict):
        raise ValueError(  # noqa: TRY004 (a ValueError: one line on the command line)f"{n('grid')} = {spec.grid!r} is not allowed; allowed: a mapping of "
                         "config keys to lists of values")
    points = 1
    for key, vals in spec.grid.items():
        if not isinstance(vals, list | tuple) or not vals:
            raise ValueError(f"{n('grid')} {key}={vals!r} is not allowed; allowed: a non-empty "
                             "list of values")
        points *= len(vals)
    if points * len(seeds) > TRIALS_MAX:
        raise ValueError(f"{n('grid')} and {n('seeds')} give {points} grid point(s) x "
                         f"{len(seeds)} seed(s) = {points * len(seeds)} trials; allowed: at "
                         f"most {TRIALS_MAX} trials")
    run_name(spec.name, env_id=spec.env_id, algo=spec.algo, seed=0, timesteps=0, n_envs=0,
             what=f"{n('name')} template", allowed=NAME_FIELDS)


#: Seconds :func:`_ray_connect` waits for the cluster of ``--address`` to answer.
CONNECT_TIMEOUT_S = 5.0


def _import_ray():
    try:
        import ray
        from ray import tune  # noqa: F401
    except ImportError:
        raise ValueError(
            f"rodsleeve sweep runs on Ray Tune, which is not installed; install the tune extra: "
            f"{TUNE_EXTRA_HINT} (or run with --backend serial)"
        ) from None
    return ray


def _probe_address(address: str, what: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """A ``ValueError`` naming ``what`` (the option ``--address``) unless something accepts a
    TCP connection at the cluster address (``HOST:PORT``, ``ray://HOST:PORT``; ``auto``: the
    address Ray finds, if any) within ``timeout`` seconds: ``ray.init(address=...)`` has no
    timeout and retries an address where no cluster answers for minutes."""
    import socket

    addr = address.strip()
    if addr.startswith("ray://"):
        addr = addr[len("ray://"):]
    if addr in ("auto", "local"):
        try:
            from ray._private.services import canonicalize_bootstrap_address

            found = canonicalize_bootstrap_address(addr)
        except Exception:  # a private helper: leave the lookup to ray.init
            return
        if found is None:
            raise ValueError(f"{what} {address!r}: no running Ray cluster was found (start one "
                             "with `ray start --head`); allowed: the address of a running "
                             "cluster")
        addr = found
    host, sep, port = addr.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"{what} {address!r} is not allowed; allowed: 'auto', HOST:PORT or "
                         "ray://HOST:PORT of a running Ray cluster")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise ValueError(f"{what} {address!r}: no Ray cluster answers at {host}:{port} within "
                         f"{timeout:g} s ({why}); allowed: the address of a running cluster "
                         "(`ray start --head`)") from None


def _ray_connect(spec: SweepSpec, names: dict | None = None) -> bool:
    """Start the local Ray, or connect to the cluster of ``spec.address`` (probed first, see
    :func:`_probe_address`), before the sweep folder is made; a cluster with fewer CPUs than
    ``cpus_per_trial`` is a ``ValueError``. Returns whether this call started Ray (then the
    caller shuts it down)."""
    ray = _import_ray()
    what = (names or {}).get("address", "address")
    if ray.is_initialized():
        return False
    root = str(pathlib.Path(__file__).resolve().parent.parent)
    env_vars = {
        "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p),
        "NUMBA_NUM_THREADS": os.environ.get("NUMBA_NUM_THREADS", "1"),
        "OMP_NUM_THREADS": "1",
        "RAY_AIR_NEW_OUTPUT": "0",
    }
    kw = dict(runtime_env={"env_vars": env_vars}, log_to_driver=False,
              include_dashboard=False, configure_logging=False)
    if spec.address:
        _probe_address(spec.address, what)
        try:
            ray.init(address=spec.address, **kw)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            raise ValueError(f"{what} {spec.address!r}: cannot connect to the Ray cluster "
                             f"({first})") from None
        try:
            cpus = float(ray.cluster_resources().get("CPU", 0.0))
        except Exception:  # noqa: BLE001 - the count is a check, not a requirement
            cpus = math.inf
        if float(spec.cpus_per_trial) > cpus:
            ray.shutdown()
            cpt = (names or {}).get("cpus_per_trial", "cpus_per_trial")
            raise ValueError(f"{cpt} = {spec.cpus_per_trial:g} is more than the {cpus:g} CPU(s) "
                             f"of the cluster at {spec.address}: no trial could start; allowed: "
                             f"at most {cpus:g}")
        return True
    # Ray starts its workers at niceness 15 (its `worker_niceness` default): on a
    # machine shared with other work a trial then gets almost no CPU (measured: 229
    # env steps/s against 8,000 at niceness 0). The local Ray runs them at the
    # driver's priority unless the user set RAY_worker_niceness.
    saved = os.environ.get(WORKER_NICENESS_VAR)
    os.environ.setdefault(WORKER_NICENESS_VAR, "0")
    try:
        ray.init(num_cpus=spec.num_cpus or os.cpu_count(), **kw)
    finally:
        if saved is None:
            os.environ.pop(WORKER_NICENESS_VAR, None)
    return True


def _ray_trials(spec: SweepSpec, configs: list[dict], sweep_dir: pathlib.Path) -> list[dict]:
    """The trials on the Ray that :func:`_ray_connect` started or joined."""
    _import_ray()
    from ray import tune

    def trainable(config):
        tune.report(run_trial(configs[config["trial"]]))

    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": float(spec.cpus_per_trial)}),
        param_space={"trial": tune.grid_search(list(range(len(configs))))},
        tune_config=tune.TuneConfig(
            num_samples=1,
            trial_dirname_creator=lambda t: f"trial_{t.config['trial']:03d}",
        ),
        run_config=tune.RunConfig(
            name="tune",
            storage_path=str((sweep_dir / "ray").resolve()),
            verbose=0,
            failure_config=tune.FailureConfig(max_failures=0),
        ),
    )
    import contextlib
    import sys

    with contextlib.redirect_stdout(sys.stderr):  # Tune's tables: keep stdout for --json
        grid = tuner.fit()
    if grid.errors:
        raise ValueError(f"{len(grid.errors)} sweep trial(s) failed; first: {grid.errors[0]}")
    rows = [dict(r.metrics) for r in grid]
    unfinished = [i for i, r in enumerate(rows) if "point_id" not in r]
    if unfinished:  # stopped trials (Ctrl-C) are not in grid.errors
        raise RuntimeError(f"{len(unfinished)} sweep trial(s) did not finish "
                           f"(interrupted?); no results written")
    keep = set(_row_keys(spec.eval_delays))
    return [{k: v for k, v in r.items() if k in keep} for r in rows]


def _row_keys(delays=(0,)):
    return ("point", "point_id", "seed") + _evaluated(delays) + (
        "train_wall_s", "eval_wall_s", "timesteps", "failures", "run_dir", "niceness")


def _aggregates(rows, reps, delays=(0,)):
    from .stats import aggregate

    out = {}
    for name in dict.fromkeys(r["point"] for r in rows):
        sel = [r for r in rows if r["point"] == name]
        agg = {"n_trials": len(sel), "seeds": [r["seed"] for r in sel]}
        for metric in _metrics(delays):
            vals = [float(r[metric]) for r in sel]
            agg[metric] = dict(aggregate(vals, reps=reps))
        out[name] = agg
    return out


def _plot(rows, path, task):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from .stats import performance_profile

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    names = list(dict.fromkeys(r["point"] for r in rows))
    second = "tracking_error" if task == "track" else "mean_time"
    vals2 = [float(r[second]) for r in rows if math.isfinite(float(r[second]))]
    hi2 = max(vals2) * 1.1 if vals2 else 1.0
    for name in names:
        sel = [r for r in rows if r["point"] == name]
        for ax, metric, taus, lower in (
            (axes[0], "success_rate", np.linspace(0, 1, 101), False),
            (axes[1], second, np.linspace(0, hi2, 101), True),
        ):
            x = np.array([float(r[metric]) for r in sel])
            p, lo, hi = performance_profile(x, taus, lower_is_better=lower)
            ax.plot(taus, p, label=f"{name} ({len(sel)} seeds)")
            ax.fill_between(taus, lo, hi, alpha=0.2)
    axes[0].set_xlabel("success rate $\\tau$")
    axes[0].set_ylabel("fraction of seeds with success rate > $\\tau$")
    axes[1].set_xlabel(("tracking error" if task == "track" else "mean time [T0]") + " $\\tau$")
    axes[1].set_ylabel(f"fraction of seeds with {second} <= $\\tau$")
    for ax in axes:
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("performance profiles (95% stratified-bootstrap bands)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


#: The file that marks a sweep folder whose trials did not all finish (a crash after the
#: up-front checks, or an interruption): the error and the trials that finished.
FAILED_NAME = "sweep_failed.json"


def _write_failure(sweep_dir: pathlib.Path, exc: BaseException, rows: list, n_trials: int,
                   delays) -> None:
    """Mark ``sweep_dir`` as failed: ``sweep_failed.json`` (the error, the trials that
    finished) and, where any finished (serial backend), their rows in ``trials_partial.csv``.
    The folder is kept: the finished trials' run folders are worth their training time."""
    info = {"error": f"{type(exc).__name__}: {exc}", "trials": n_trials,
            "finished": len(rows), "partial_rows": "trials_partial.csv" if rows else None}
    with open(sweep_dir / FAILED_NAME, "w", encoding="utf-8") as fh:
        fh.write(dumps(info, indent=1))
    if rows:
        with open(sweep_dir / "trials_partial.csv", "w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=list(_row_keys(delays)))
            w.writeheader()
            w.writerows(rows)


def run_sweep(spec: SweepSpec, names: dict | None = None) -> SweepResult:
    """Run the sweep (see the module docstring); raises ``ValueError`` for a bad argument,
    before any folder is made or any trial runs (``names``: the names its message gives the
    fields, e.g. the command line's options ``{"eval_seed": "--eval-seed"}``)."""
    from .factory import require_training_deps, run_name

    _check(spec, names)
    if spec.config is not None:  # Ray workers run in their own folders: an absolute path
        spec = dataclasses.replace(spec, config=str(pathlib.Path(spec.config).resolve()))
    require_training_deps("rodsleeve sweep", tensorboard=True)
    grid = check_grid(dict(spec.grid), spec.algo, (names or {}).get("grid", "grid"))
    spec = dataclasses.replace(spec, grid=grid)
    points = grid_points(grid)
    if spec.backend == "ray":  # fail before writing anything when Ray is missing
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise ValueError(
                "rodsleeve sweep runs on Ray Tune, which is not installed; install the tune "
                f"extra: {TUNE_EXTRA_HINT} (or run with --backend serial)"
            )
    # check every grid point's config before any trial starts
    from .args import TrainArgs
    from .train import resolve_run_config

    for point in points:
        resolve_run_config(TrainArgs(env_id=spec.env_id, algo=spec.algo,
                                     timesteps=spec.timesteps, n_envs=spec.n_envs,
                                     config=spec.config, model=spec.model,
                                     overrides={**spec.train_overrides, **point} or None))
    name = run_name(spec.name, env_id=spec.env_id, algo=spec.algo, seed=spec.seeds[0],
                    timesteps=spec.timesteps or 0, n_envs=spec.n_envs or 0,
                    what=f"{(names or {}).get('name', 'name')} template",
                    allowed=NAME_FIELDS)
    started = _ray_connect(spec, names) if spec.backend == "ray" else False
    try:
        return _run_in_folder(spec, points, name)
    finally:
        if started:
            import ray

            ray.shutdown()


def _run_in_folder(spec: SweepSpec, points: list, name: str) -> SweepResult:
    """The part of :func:`run_sweep` after every check (and, on Ray, after Ray is up): the
    sweep folder, the trials, the results."""
    from .evaluate import _TASKS
    from .train import _unique_dir

    sweep_dir = _unique_dir(pathlib.Path(spec.out), name)
    sweep_dir.mkdir(parents=True)
    with open(sweep_dir / "sweep.yaml", "w", encoding="utf-8") as fh:
        yaml.safe_dump(json.loads(dumps(spec.to_dict())), fh, sort_keys=False)
    spec_dict = json.loads(dumps(spec.to_dict()))
    configs = [
        {"spec": spec_dict, "point": point, "point_id": i, "seed": int(seed),
         "runs_dir": str((sweep_dir / "runs").resolve())}
        for i, point in enumerate(points)
        for seed in spec.seeds
    ]
    t0 = time.perf_counter()
    rows = []
    try:
        if spec.backend == "serial":
            for c in configs:
                rows.append(run_trial(c))
        else:
            rows = _ray_trials(spec, configs, sweep_dir)
    except BaseException as exc:  # a trial crashed or was interrupted: say so in the folder
        _write_failure(sweep_dir, exc, rows, len(configs), spec.eval_delays)
        if not isinstance(exc, Exception):  # Ctrl-C: as it is, the folder marked
            raise
        msg = (f"{exc} (the sweep folder {sweep_dir} is kept, marked by {FAILED_NAME}: "
               f"{len(rows)} of {len(configs)} trials finished)")
        try:  # the same type (a ValueError stays a one-line CLI error), else RuntimeError
            again = type(exc)(msg)
        except Exception:
            again = RuntimeError(msg)
        raise again from exc
    rows.sort(key=lambda r: (r["point_id"], r["seed"]))
    wall = time.perf_counter() - t0
    with open(sweep_dir / "trials.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(_row_keys(spec.eval_delays)))
        w.writeheader()
        w.writerows(rows)
    aggs = _aggregates(rows, spec.reps, spec.eval_delays)
    plot = sweep_dir / "performance_profile.png"
    _plot(rows, plot, _TASKS[spec.env_id])
    result = SweepResult(sweep_dir=str(sweep_dir), rows=tuple(rows), aggregates=aggs,
                         plot=str(plot), wall_s=wall, backend=spec.backend)
    with open(sweep_dir / "sweep.json", "w", encoding="utf-8") as fh:
        fh.write(dumps(result.to_dict(), indent=1))
    return result
