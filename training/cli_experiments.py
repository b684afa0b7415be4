"""``rodsleeve sweep`` and ``rodsleeve optimize``.

Registration (:func:`add_experiment_parsers`) imports nothing heavy; Ray, torch,
stable-baselines3 and numba are imported when a command runs. A ``ValueError`` (a bad
argument, a missing extra) prints one line on stderr and returns 2.
"""

from __future__ import annotations

import argparse
import math
import sys

from dynamics.jsonio import dumps

from .args import CLI_ENV_IDS, MODEL_CHOICES, add_run_arguments
from .cli_training import _guard

__all__ = ["add_experiment_parsers", "run_optimize", "run_sweep"]

#: The knots of ``rodsleeve optimize`` without ``--knots`` or ``--raw``.
DEFAULT_KNOTS = 12
#: Exit status of ``rodsleeve optimize`` when no schedule restabilized (the result, with
#: ``success: false``, is still printed and written).
EXIT_NO_SUCCESS = 1


def _delays(text: str) -> tuple:
    """``0,1``: integers (their range is checked by the sweep)."""
    try:
        out = tuple(int(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise ValueError(f"--eval-delays {text!r} is not allowed; allowed: integers in [0, 100], "
                         f"e.g. 0,1") from None
    if not out:
        raise ValueError(f"--eval-delays {text!r} is not allowed; allowed: one or more integers "
                         f"in [0, 100], e.g. 0,1")
    return out


#: The largest seed of ``--seeds`` and ``--eval-seed`` (the other commands' bound).
SEED_MAX = 2**31 - 1
#: The most seeds ``--seeds`` may name (every seed is one trial per grid point).
SEEDS_MAX = 1000

_SEEDS_ALLOWED = (f"allowed: distinct integers in [0, {SEED_MAX}] and ranges LO-HI "
                  f"(inclusive, LO <= HI), at most {SEEDS_MAX} seeds, e.g. 0-4 or 0,3,7")


def _seeds(text: str, flag: str = "--seeds") -> tuple:
    """``0,1,2`` or ``0-4`` (inclusive) or a mix: distinct seeds in [0, :data:`SEED_MAX`], at
    most :data:`SEEDS_MAX` of them (a repeated seed would train the same agent twice and
    count it twice in the aggregates)."""
    import re

    out = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        m = re.fullmatch(r"([0-9]+)\s*-\s*([0-9]+)|([0-9]+)", part)
        if m is None:
            raise ValueError(f"{flag} {text!r} is not allowed ({part!r} is not a seed or a "
                             f"range); {_SEEDS_ALLOWED}")
        lo, hi = (int(m.group(3)),) * 2 if m.group(3) is not None else (int(m.group(1)),
                                                                        int(m.group(2)))
        if lo > hi:
            raise ValueError(f"{flag} {text!r} is not allowed (the range {part!r} is empty); "
                             f"{_SEEDS_ALLOWED}")
        if hi > SEED_MAX:
            raise ValueError(f"{flag} {text!r} is not allowed (seed {hi} is out of range); "
                             f"{_SEEDS_ALLOWED}")
        if len(out) + hi - lo + 1 > SEEDS_MAX:
            raise ValueError(f"{flag} {text!r} is not allowed (more than {SEEDS_MAX} seeds); "
                             f"{_SEEDS_ALLOWED}")
        out += range(lo, hi + 1)
    if not out:
        raise ValueError(f"{flag} {text!r} is not allowed (no seed); {_SEEDS_ALLOWED}")
    seen, twice = set(), []
    for s in out:
        if s in seen and s not in twice:
            twice.append(s)
        seen.add(s)
    if twice:
        raise ValueError(f"{flag} {text!r} is not allowed (seed {', '.join(map(str, twice))} "
                         f"given twice); {_SEEDS_ALLOWED}")
    return tuple(out)


def _scalar(text: str):
    """A grid value: YAML's scalar (``0``, ``0.005``, ``true``, ``lin_3e-4``), with the
    exponent forms that YAML 1.1 leaves as strings (``1e-4``) read as floats."""
    import yaml

    try:
        val = yaml.safe_load(text)
    except yaml.YAMLError:
        return text.strip()
    if isinstance(val, str):
        try:
            return float(val)
        except ValueError:
            return val
    return val


def _grid(items) -> dict:
    """``--grid learning_rate=1e-4,3e-4`` (repeatable): a config key and its distinct,
    non-empty values (numbers as numbers: see :func:`_scalar`); the keys and the types of
    the values are checked against the algorithm by :func:`training.sweep.check_grid`."""
    allowed = "allowed: KEY=V1,V2,... (a config key and distinct non-empty values)"
    grid = {}
    for item in items or ():
        key, eq, vals = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ValueError(f"--grid {item!r} is not allowed (no KEY=); {allowed}")
        if key in grid:
            raise ValueError(f"--grid {item!r} is not allowed ({key!r} given twice: put its "
                             f"values in one --grid); {allowed}")
        parts = vals.split(",")
        if any(not v.strip() for v in parts):
            raise ValueError(f"--grid {item!r} is not allowed (an empty value); {allowed}")
        values = [_scalar(v) for v in parts]
        if any(v is None for v in values):
            raise ValueError(f"--grid {item!r} is not allowed (a null value); {allowed}")
        if any(isinstance(v, float) and not math.isfinite(v) for v in values):
            raise ValueError(f"--grid {item!r} is not allowed (a value that is not finite); "
                             f"{allowed}")
        if len({repr(v) for v in values}) != len(values):
            raise ValueError(f"--grid {item!r} is not allowed (a value given twice); {allowed}")
        grid[key] = values
    return grid


#: The options of ``rodsleeve sweep`` by :class:`training.sweep.SweepSpec` field, so that
#: its checks name what the user typed.
SWEEP_OPTIONS = {
    "env_id": "--env", "algo": "--algo", "seeds": "--seeds", "grid": "--grid",
    "eval_episodes": "--eval-episodes", "eval_seed": "--eval-seed",
    "eval_delays": "--eval-delays", "name": "--name", "backend": "--backend",
    "num_cpus": "--num-cpus", "cpus_per_trial": "--cpus-per-trial", "reps": "--reps",
    "timesteps": "--timesteps", "n_envs": "--n-envs", "address": "--address",
}
#: The options of ``rodsleeve optimize`` by :class:`training.optimize.OptimizeSpec` field.
OPTIMIZE_OPTIONS = {
    "env_id": "--env", "knots": "--knots", "horizon": "--horizon", "tail_action": "--tail",
    "population": "--population", "iterations": "--iterations", "elite_fraction": "--elite",
    "episodes": "--episodes", "seed": "--seed", "scene_seed": "--scene-seed",
    "scene": "--scene", "model": "--model", "check_model": "--check-model",
}


def add_experiment_parsers(subparsers) -> None:
    """Register ``sweep`` and ``optimize`` on an argparse subparsers object."""
    p = subparsers.add_parser(
        "sweep",
        help="train N seeds (x a hyperparameter grid) on Ray Tune; mean, IQM and 95%% CIs",
        description="Train one agent per seed (and per grid point) with `rodsleeve train`'s "
        "config, as Ray Tune trials on a local Ray (started with the machine's CPU count) or a "
        "cluster (--address); evaluate each agent on fresh episodes; write per-seed success "
        "and time, the mean and the interquartile mean with 95% stratified-bootstrap "
        "confidence intervals, and a performance-profile plot into the sweep folder.",
    )
    add_run_arguments(p, scope=" per trial")
    p.add_argument("--seeds", default="0-4",
                   help=f"training seeds: a range 0-4, a list 0,3,7, or both; distinct, in "
                   f"[0, {SEED_MAX}], at most {SEEDS_MAX}")
    p.add_argument(
        "--grid",
        action="append",
        metavar="KEY=V1,V2",
        help="a hyperparameter grid axis (a config key of the algorithm and distinct "
        "values of its type, e.g. learning_rate=1e-4,3e-4; repeatable, one per key): every "
        "combination is trained on every seed",
    )
    p.add_argument("--eval-episodes", type=int, default=100,
                   help="fresh episodes per trial, in [1, 100000]")
    p.add_argument("--eval-seed", type=int, default=10_000,
                   help=f"first evaluation seed, in [0, {SEED_MAX}]")
    p.add_argument(
        "--eval-delays",
        default="0",
        help="action delays [control steps] of the evaluation, e.g. 0,1: the first gives "
        "success_rate/mean_time/tracking_error, the others <metric>_d<delay>; distinct, "
        "in [0, 100]",
    )
    p.add_argument("--out", default="sweeps", help="folder of the sweep folders")
    p.add_argument(
        "--name",
        default="{env}__{algo}__{time}",
        help="sweep folder template (fields: {env}, {algo}, {time}); an existing folder "
        "gets -1, -2, ...",
    )
    p.add_argument(
        "--backend",
        default="ray",
        choices=("ray", "serial"),
        help="ray: Ray Tune trials; serial: one after the other, no Ray",
    )
    p.add_argument(
        "--address",
        default=None,
        help="a running Ray cluster (auto, or HEAD:6379); default: start a local Ray",
    )
    p.add_argument("--num-cpus", type=int, default=None,
                   help="CPUs of the local Ray (default: the machine's count)")
    p.add_argument("--cpus-per-trial", type=float, default=1.0,
                   help="CPUs Ray reserves per trial, in (0, 1024]")
    p.add_argument("--reps", type=int, default=2000,
                   help="bootstrap replications, in [100, 1000000]")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_guard(run_sweep))

    p = subparsers.add_parser(
        "optimize",
        help="optimize an open-loop load schedule (CEM) on the batched env: the 'optimum'",
        description="Cross-entropy method over an open-loop Restabilize schedule (the load "
        "rate at K knots, piecewise linear in time, or one raw action per step), every "
        "candidate run on the same episodes in the batched vector env; the best schedule is "
        "re-checked on model='reference'. Its mean time to restabilize is the 'optimum' "
        "column of the Restabilize tables.",
    )
    p.add_argument("--env", default=CLI_ENV_IDS[0], help="env id (Restabilize only)")
    shape = p.add_mutually_exclusive_group()
    shape.add_argument(
        "--knots", type=int, default=None,
        help=f"knots of the piecewise-linear schedule, in [2, 1000] (default "
        f"{DEFAULT_KNOTS}; not with --raw)",
    )
    shape.add_argument(
        "--raw", action="store_true",
        help="one raw action per control step instead of knots (not with --knots)",
    )
    p.add_argument(
        "--horizon", type=float, default=2.5,
        help="schedule length [T0], in (0, 100] (then the --tail action)"
    )
    p.add_argument(
        "--tail",
        type=float,
        default=1.0,
        help="action after the horizon, in [-1, 1] (1: load on to the cap p_max; 0: hold "
        "the load)",
    )
    p.add_argument("--population", type=int, default=64,
                   help="candidate schedules per iteration, in [4, 100000]")
    p.add_argument("--iterations", type=int, default=40, help="CEM iterations, in [1, 100000]")
    p.add_argument("--elite", type=float, default=0.125, help="elite fraction, in (0, 0.5]")
    p.add_argument("--episodes", type=int, default=1, help="scenes per candidate, in [1, 10000]")
    p.add_argument("--seed", type=int, default=0,
                   help=f"seed of the optimizer, in [0, {SEED_MAX}]")
    p.add_argument("--scene-seed", type=int, default=10_000,
                   help=f"seed of the first scene, in [0, {SEED_MAX}]")
    p.add_argument(
        "--scene",
        default="nominal",
        choices=("nominal", "config"),
        help="nominal: the default scene (tilt 20 deg, damping 0.05); config: the PPO "
        "config's randomized scenes",
    )
    p.add_argument("--model", default="modal", choices=MODEL_CHOICES,
                   help="model of the optimization")
    p.add_argument("--check-model", default="reference", choices=MODEL_CHOICES,
                   help="model the best schedule is re-checked on")
    p.add_argument("--out", default=None,
                   help="write the result (JSON) to this file (also when no schedule succeeded: "
                   "its success is false)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_guard(run_optimize))


def run_sweep(args: argparse.Namespace) -> int:
    """Every argument is checked (naming its option) before the sweep folder is made."""
    from .cli_training import _check_ints, check_out_dir
    from .sweep import SweepSpec
    from .sweep import run_sweep as _run

    _check_ints(args, ("timesteps", "n_envs", "eval_freq"))
    check_out_dir("--out", args.out)

    overrides = {}
    if args.eval_freq is not None:
        overrides["eval_freq"] = args.eval_freq
    spec = SweepSpec(
        env_id=args.env,
        algo=args.algo,
        seeds=_seeds(args.seeds),
        grid=_grid(args.grid),
        timesteps=args.timesteps,
        n_envs=args.n_envs,
        config=args.config,
        model=args.model,
        eval_episodes=args.eval_episodes,
        eval_seed=args.eval_seed,
        eval_delays=_delays(args.eval_delays),
        out=args.out,
        name=args.name,
        backend=args.backend,
        address=args.address,
        num_cpus=args.num_cpus,
        cpus_per_trial=args.cpus_per_trial,
        train_overrides=overrides,
        reps=args.reps,
    )
    res = _run(spec, names=SWEEP_OPTIONS)
    if args.json:
        print(dumps(res.to_dict(), indent=1))
    else:
        print("\n".join(res.summary_lines()))
    return 0


def run_optimize(args: argparse.Namespace) -> int:
    """Exit status 0, or :data:`EXIT_NO_SUCCESS` (with a warning on stderr) when the best
    schedule restabilized on no episode of the check model (no optimum)."""
    from dynamics.cli_io import OutputSet, check_output_file

    from .optimize import OptimizeSpec, _check_spec, optimize

    spec = OptimizeSpec(
        env_id=args.env,
        knots=None if args.raw else (DEFAULT_KNOTS if args.knots is None else args.knots),
        horizon=args.horizon,
        tail_action=args.tail,
        population=args.population,
        iterations=args.iterations,
        elite_fraction=args.elite,
        episodes=args.episodes,
        seed=args.seed,
        scene_seed=args.scene_seed,
        scene=args.scene,
        model=args.model,
        check_model=args.check_model,
        progress=not args.no_progress,
    )
    _check_spec(spec, names=OPTIMIZE_OPTIONS)
    out = None if args.out is None else check_output_file("--out", args.out, (".json",))
    res = optimize(spec)
    if out is not None:
        with OutputSet() as outs:
            outs.temp(out).write_text(dumps(res.to_dict(), indent=1), encoding="utf-8")
    if args.json:
        print(dumps(res.to_dict(), indent=1))
    else:
        print("\n".join(res.summary_lines()))
    if not res.success:
        sys.stdout.flush()
        print(f"rodsleeve optimize: warning: {res.message}", file=sys.stderr)
        return EXIT_NO_SUCCESS
    return 0


def main(argv=None) -> int:
    """``python -m training.cli_experiments sweep|optimize ...`` (the same commands as
    ``rodsleeve sweep|optimize``)."""
    try:  # the `rodsleeve` parsers: defaults in the help, one-line usage errors
        from dynamics.cli_parser import CommandParser
    except ImportError:  # pragma: no cover - training/ without the package's entry point
        CommandParser = argparse.ArgumentParser
    parser = CommandParser(prog="rodsleeve")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=CommandParser)
    add_experiment_parsers(sub)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
