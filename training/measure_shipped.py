"""Measure a shipped (or any exported) policy on its task's true scene distribution.

``python -m training.measure_shipped --task restabilize --episodes 300 --reference-episodes 100
--seed 30000`` runs the policy (``training/policies/<task>.npz``, or ``--policy FILE``) with
the scenes of its training config (``env_kwargs`` and reset options: e.g. Restabilize's tilt
drawn in 19..21 deg for the whole episode, damping 0.04..0.06) on the fresh episodes ``seed,
seed + 1, ...`` under five conditions: its training model with action delay 0 and 1 control
step and with 0.01 lbar of position noise (the envs' own ``action_delay`` and
``observation_noise`` options, :func:`training.wrappers.with_env_delay_noise`), and
``model="reference"`` with delay 0 and 1 on the first ``--reference-episodes``; a config
that trains with its own ``time_tol`` (the robust ones: 0, fixed substeps) also gets the
env's default model (modal at the default ``time_tol``) with delay 0 and 1. Restabilize
rows on the training model also give success and mean time by drawn tilt (0.5 deg bins).
One JSON object per condition is printed (``--out FILE``: also written as a list), strict
JSON: a value that does not apply (Track's success time, a mean over no successes) is null.

``--sweep DIR --seeds 0-4`` measures every seed's policy of a ``rodsleeve sweep`` folder
(``DIR/runs/00_s<seed>/policy.npz``, the first grid point; ``--sweep`` given several times
pools the folders, e.g. two sweeps of seeds 0-4 and 5-9 with ``--seeds 0-9``, each seed's
policy taken from the one folder that has it) the same way, runs the task's first
scripted baseline (Track: the oracle's open loop; Restabilize: the oracle schedule; Tilt: the
scripted tilt schedule) on the same episodes of each condition without noise, and prints per
condition the mean and interquartile mean over the seeds of the task's metric (Track: mean
tracking error; the others: success rate and mean restabilize time) with 95%
stratified-bootstrap intervals (:func:`training.stats.aggregate`) and the IQM's ratio to the
baseline's value (and the ratio of the interval's upper end).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

__all__ = ["measure", "measure_sweep", "main"]

TASKS = ("restabilize", "tilt", "track")
#: Bounds of ``--episodes`` and ``--reference-episodes`` (0: no reference-model rows).
EPISODES_MAX = 100_000
#: The largest episode seed (the training commands' bound).
SEED_MAX = 2**31 - 1
#: The row label of the env's default model (modal at its default ``time_tol``), measured
#: besides the training model when a config trains on another time stepping (``time_tol``).
DEFAULT_MODEL = "modal (default)"


def _env_id(task: str) -> str:
    if task not in TASKS:
        raise ValueError(f"task = {task!r} is not allowed; allowed: {', '.join(TASKS)}")
    return f"RodSleeve/{task.capitalize()}-v0"


def _tilt_bins(env_id, env_kwargs, options, seeds, batch):
    """Restabilize: (episodes, successes, mean time) per 0.5 deg bin of the drawn tilt."""
    import gymnasium

    import envs  # noqa: F401  (registration)

    env = gymnasium.make(env_id, **env_kwargs)
    alpha = np.degrees([env.unwrapped.reset(seed=s, options=options or None)[1]["alpha"]
                        for s in seeds])
    ok = np.array([o == "success" for o in batch.outcomes])
    lo, hi = math.floor(alpha.min() * 2) / 2, math.ceil(alpha.max() * 2) / 2
    out = {}
    for a in np.arange(lo, hi, 0.5):
        m = (alpha >= a) & (alpha < a + 0.5)
        if m.any():
            t = batch.restabilize_time[m & ok]
            out[f"{a:.1f}-{a + 0.5:.1f}"] = dict(episodes=int(m.sum()), successes=int(ok[m].sum()),
                                                 mean_time=float(t.mean()) if t.size else None)
    return out


def _check_counts(episodes, reference_episodes, seed, names=None):
    """A ``ValueError`` naming the argument (``names``: the command line's options) when a
    count or the seed is out of range."""
    from dynamics.validation import check_int

    def n(field):
        return (names or {}).get(field, field)

    check_int(n("episodes"), episodes, 1, EPISODES_MAX)
    check_int(n("reference_episodes"), reference_episodes, 0, EPISODES_MAX)
    check_int(n("seed"), seed, 0, SEED_MAX)


def measure(task: str, episodes: int = 300, reference_episodes: int = 100, seed: int = 30000,
            policy_path: str | None = None, progress=print) -> list:
    """The rows (dicts) described in the module docstring (``episodes`` >= 1;
    ``reference_episodes`` 0: no reference-model rows); each is passed to ``progress`` as a
    line of strict JSON (not-applicable values null)."""
    from dynamics.jsonio import dumps

    from .evaluate import env_default_kwargs, rollout, runs_env_default, stats_of
    from .policies import NumpyPolicy, load_shipped_policy

    env_id = _env_id(task)
    _check_counts(episodes, reference_episodes, seed)
    pol = load_shipped_policy(env_id) if policy_path is None else NumpyPolicy(policy_path)
    if pol is None:
        raise ValueError(f"no shipped policy for {env_id}; give --policy FILE")
    cfg = pol.meta.get("config") or {}
    kw0 = dict(cfg.get("env_kwargs") or {})
    opts = dict(cfg.get("reset_options") or {})
    own = str(kw0.pop("model", "modal"))
    conds = [(own, 0, 0.0, episodes), (own, 1, 0.0, episodes), (own, 0, 0.01, episodes),
             ("reference", 0, 0.0, reference_episodes), ("reference", 1, 0.0, reference_episodes)]
    if own == "modal" and not runs_env_default(own, kw0):  # trained off the env default
        conds[3:3] = [(DEFAULT_MODEL, 0, 0.0, episodes), (DEFAULT_MODEL, 1, 0.0, episodes)]
    rows = []
    own_batches = {}  # delay -> the own model's batch without noise (the reference's twin)
    for model, delay, noise, n in conds:
        if n <= 0:
            continue
        seeds = list(range(seed, seed + n))
        t0 = time.perf_counter()
        kw = (env_default_kwargs(kw0) if model == DEFAULT_MODEL else {**kw0, "model": model})
        batch = rollout(env_id, kw, opts, lambda v: pol, seeds,
                        action_delay=delay, observation_noise=noise)
        st = stats_of(batch, "agent", "agent", task, {}).to_dict()
        row = dict(task=task, model=model, action_delay=delay, noise_lbar=noise, seed=seed,
                   wall_s=round(time.perf_counter() - t0, 1),
                   **{k: v for k, v in st.items()
                      if k not in ("outcomes", "restabilize_times", "returns", "params",
                                   "name", "kind")})
        if task == "restabilize" and model == own:
            row["by_tilt_deg"] = _tilt_bins(env_id, {**kw0, "model": model}, opts, seeds, batch)
        if model == own and noise == 0.0:
            own_batches[delay] = batch
        twin = own_batches.get(delay)
        if model == "reference" and twin is not None and len(twin.seeds) >= n:
            # the reference runs the first n episodes: the own model on those same episodes,
            # so that a difference of subsets is not read as one of models (on Track the
            # first 100 of 300 are harder: 0.038 against 0.032, and 0.0377 on both models)
            sub = _first(twin, n)
            st2 = stats_of(sub, "agent", "agent", task, {}).to_dict()
            row[f"{own}_same_episodes"] = {k: st2[k] for k in _metrics(task)}
        progress(dumps(row))
        rows.append(row)
    return rows


def _first(batch, n):
    """The first ``n`` episodes of an ``EpisodeBatch`` (no trace)."""
    import dataclasses

    return dataclasses.replace(
        batch, seeds=batch.seeds[:n], returns=batch.returns[:n], outcomes=batch.outcomes[:n],
        restabilize_time=batch.restabilize_time[:n], max_deflection=batch.max_deflection[:n],
        tracking_error=batch.tracking_error[:n], steps=batch.steps[:n], trace=None)


def _metrics(task):
    return ("mean_tracking_error",) if task == "track" else ("success_rate",
                                                              "mean_restabilize_time")


def _seed_policies(sweep_dirs, seeds) -> dict:
    """``{seed: path}`` of each seed's ``runs/00_s<seed>/policy.npz`` in the folders
    ``sweep_dirs``; a seed in none of them, or in more than one, is a ValueError."""
    import pathlib

    paths = {}
    for s in seeds:
        found = [q for q in (pathlib.Path(d) / "runs" / f"00_s{int(s)}" / "policy.npz"
                             for d in sweep_dirs) if q.is_file()]
        if len(found) > 1:
            raise ValueError(f"sweep: seed {int(s)} has a policy in more than one folder: "
                             f"{', '.join(map(str, found))}")
        paths[int(s)] = found[0] if found else None
    missing = [f"runs/00_s{s}/policy.npz" for s, q in paths.items() if q is None]
    if missing:
        raise ValueError(f"sweep = {', '.join(map(repr, sweep_dirs))} has no policy for the "
                         f"seeds asked: {', '.join(missing)} missing")
    return paths


def measure_sweep(task: str, sweep_dir, seeds, episodes: int = 100,
                  reference_episodes: int = 50, seed: int = 40000, progress=print) -> dict:
    """The sweep mode of the module docstring: ``{"seeds": {seed: rows}, "baseline": {condition:
    row}, "aggregate": {condition: {metric: aggregate + ratio}}}``, a condition being
    ``"<model> d<delay> n<noise>"``. ``sweep_dir``: a folder or a list of folders, pooled."""
    from dynamics.jsonio import dumps

    from .evaluate import baseline_policies, env_default_kwargs, rollout, stats_of
    from .policies import NumpyPolicy
    from .stats import aggregate

    env_id = _env_id(task)
    _check_counts(episodes, reference_episodes, seed)
    sweep_dirs = [sweep_dir] if isinstance(sweep_dir, str) else [str(d) for d in sweep_dir]
    paths = _seed_policies(sweep_dirs, seeds)
    per_seed = {}
    for s, path in paths.items():
        per_seed[s] = measure(task, episodes, reference_episodes, seed, str(path),
                              progress=lambda line: None)
        progress(dumps({"policy_seed": s, **{
            _key(r): {m: r[m] for m in _metrics(task)} for r in per_seed[s]}}))
    first = per_seed[next(iter(per_seed))]
    cfg = NumpyPolicy(str(next(iter(paths.values())))).meta.get("config") or {}
    kw0 = dict(cfg.get("env_kwargs") or {})
    opts = dict(cfg.get("reset_options") or {})
    kw0.pop("model", None)
    name, _, _, factory = baseline_policies(env_id)[0]
    baseline = {}
    for r in first:
        key = _key({**r, "noise_lbar": 0.0})
        if key in baseline:
            continue
        model, n = r["model"], r["episodes"]
        kw = env_default_kwargs(kw0) if model == DEFAULT_MODEL else {**kw0, "model": model}
        b = rollout(env_id, kw, opts, factory, list(range(seed, seed + n)),
                    action_delay=r["action_delay"])
        st = stats_of(b, name, "scripted", task, {})
        baseline[key] = {"baseline": name, **{m: float(getattr(st, m)) for m in _metrics(task)}}
    agg = {}
    for r in first:
        key = _key(r)
        agg[key] = {}
        for m in _metrics(task):
            x = [next(q for q in per_seed[s] if _key(q) == key)[m] for s in per_seed]
            a = dict(aggregate(np.asarray(x, dtype=float)))
            ref = baseline[_key({**r, "noise_lbar": 0.0})][m]
            if ref and math.isfinite(ref) and m != "success_rate":
                a["iqm_over_baseline"] = a["iqm"] / ref
                a["iqm_upper_over_baseline"] = a["iqm_ci"][1] / ref
            agg[key][m] = a
        progress(dumps({"condition": key, **agg[key]}))
    return {"task": task, "sweep": sweep_dirs[0] if len(sweep_dirs) == 1 else sweep_dirs,
            "episode_seed": seed,
            "seeds": {str(s): rows for s, rows in per_seed.items()},
            "baseline": baseline, "aggregate": agg}


def _key(row) -> str:
    return f"{row['model']} d{row['action_delay']} n{row['noise_lbar']:g}"


#: The options by argument name, for the messages of the checks.
_OPTIONS = {"episodes": "--episodes", "reference_episodes": "--reference-episodes",
            "seed": "--seed"}


def _parser() -> argparse.ArgumentParser:
    try:  # the `rodsleeve` parsers: defaults in the help, one-line usage errors (exit 2)
        from dynamics.cli_parser import CommandParser
    except ImportError:  # pragma: no cover - training/ without the package's entry point
        CommandParser = argparse.ArgumentParser
    ap = CommandParser(prog="python -m training.measure_shipped",
                       description=__doc__.split("\n\n")[0],
                       formatter_class=_formatter())
    ap.add_argument("--task", choices=TASKS, required=True, help="the task whose policy is measured")
    ap.add_argument("--episodes", type=int, default=300,
                    help=f"episodes of each condition on the training model, in [1, {EPISODES_MAX}]")
    ap.add_argument("--reference-episodes", type=int, default=100,
                    help=f"episodes of each reference-model condition, in [0, {EPISODES_MAX}] "
                    "(0: no reference rows)")
    ap.add_argument("--seed", type=int, default=30000,
                    help=f"seed of the first episode, in [0, {SEED_MAX}] (episodes seed, seed + 1, "
                    "...)")
    ap.add_argument("--policy", default=None, help="an exported .npz (default: the shipped one)")
    ap.add_argument("--out", default=None, help="also write the rows to this JSON file")
    ap.add_argument("--sweep", default=None, action="append",
                    help="a rodsleeve sweep folder: measure each of --seeds and aggregate "
                         "(repeat it to pool several folders' seeds)")
    ap.add_argument("--seeds", default="0-4", help="with --sweep: 0-4, 0,3,7 or both")
    return ap


def _formatter():
    try:
        from dynamics.cli_parser import HelpFormatter
    except ImportError:  # pragma: no cover
        return argparse.ArgumentDefaultsHelpFormatter
    return HelpFormatter


def main(argv=None) -> int:
    """The command line (``--help``); a bad argument is one line on stderr, exit status 2,
    before anything is measured (``RODSLEEVE_DEBUG=1``: the traceback)."""
    import os

    ap = _parser()
    a = ap.parse_args(argv)
    try:
        rc = _main(a)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's final flush
        return rc
    except BrokenPipeError:  # `... | head`: end quietly, as the rodsleeve commands do
        try:
            from dynamics.cli_parser import quiet_broken_pipe as _quiet_broken_pipe
        except ImportError:  # pragma: no cover
            return 141
        return _quiet_broken_pipe()
    except ValueError as exc:
        if os.environ.get("RODSLEEVE_DEBUG"):
            raise
        print(f"{ap.prog}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}",
              file=sys.stderr)
        return 2


def _main(a) -> int:
    import pathlib

    from dynamics.cli_io import OutputSet, check_output_file
    from dynamics.jsonio import dumps

    _check_counts(a.episodes, a.reference_episodes, a.seed, _OPTIONS)
    out = None if a.out is None else check_output_file("--out", a.out, (".json",))
    if a.policy is not None and not pathlib.Path(a.policy).is_file():
        raise ValueError(f"--policy = {a.policy!r} is not a file; allowed: an exported policy "
                         "(.npz)")
    if a.sweep is not None:
        from .cli_experiments import _seeds

        for d in a.sweep:
            if not pathlib.Path(d).is_dir():
                raise ValueError(f"--sweep = {d!r} is not a folder; allowed: a rodsleeve sweep "
                                 "folder")
        result = measure_sweep(a.task, a.sweep, _seeds(a.seeds), a.episodes,
                               a.reference_episodes, a.seed,
                               progress=lambda line: print(line, flush=True))
    else:
        result = measure(a.task, a.episodes, a.reference_episodes, a.seed, a.policy,
                         progress=lambda line: print(line, flush=True))
    if out is not None:
        with OutputSet() as outs:
            outs.temp(out).write_text(dumps(result, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
