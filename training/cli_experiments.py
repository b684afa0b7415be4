"""``rodsleeve sweep`` and ``rodsleeve optimize``.

Registration (:func:`add_experiment_parsers`) imports nothing heavy; Ray, torch,
stable-baselines3 and numba are imported when a command runs. A ``ValueError`` (a bad
argument, a missing extra) prints one line on stderr and returns 2.
"""

from __future__ import annotations

import argparse
import sys

from dynamics.jsonio import dumps

from .args import CLI_ENV_IDS, add_run_arguments
from .cli_training import _guard

__all__ = ["add_experiment_parsers", "run_optimize", "run_sweep"]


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


def _seeds(text: str) -> tuple:
    """``0,1,2`` or ``0-4`` (inclusive) or a mix."""
    out = []
    try:
        for part in text.split(","):
            part = part.strip()
            if not part:
                continue
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-"))
                out += list(range(lo, hi + 1))
            else:
                out.append(int(part))
    except ValueError:
        raise ValueError(
            f"--seeds {text!r} is not allowed; allowed: integers and ranges, e.g. 0-4 or 0,3,7"
        ) from None
    return tuple(out)


def _grid(items) -> dict:
    """``--grid learning_rate=1e-4,3e-4`` (repeatable): values parsed as YAML scalars."""
    import yaml

    grid = {}
    for item in items or ():
        if "=" not in item:
            raise ValueError(
                f"--grid {item!r} is not allowed; allowed: NAME=VALUE,VALUE,... (a config key)"
            )
        key, vals = item.split("=", 1)
        grid[key.strip()] = [yaml.safe_load(v) for v in vals.split(",")]
    return grid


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
    p.add_argument("--seeds", default="0-4", help="training seeds: a range 0-4, a list 0,3,7, or both")
    p.add_argument(
        "--grid",
        action="append",
        metavar="KEY=V1,V2",
        help="a hyperparameter grid axis (a config key; repeatable): every combination is "
        "trained on every seed",
    )
    p.add_argument(
        "--eval-episodes", type=int, default=100, help="fresh episodes per trial (default 100)"
    )
    p.add_argument("--eval-seed", type=int, default=10_000, help="first evaluation seed")
    p.add_argument(
        "--eval-delays",
        default="0",
        help="action delays [control steps] of the evaluation, e.g. 0,1: the first gives "
        "success_rate/mean_time/tracking_error, the others <metric>_d<delay> (default 0)",
    )
    p.add_argument("--out", default="sweeps", help="folder of the sweep folders")
    p.add_argument(
        "--name",
        default="{env}__{algo}__{time}",
        help="sweep folder template (fields: {env}, {algo}, {time})",
    )
    p.add_argument(
        "--backend",
        default="ray",
        choices=("ray", "serial"),
        help="ray: Ray Tune trials (default); serial: one after the other, no Ray",
    )
    p.add_argument(
        "--address",
        default=None,
        help="a running Ray cluster (auto, or HEAD:6379); default: start a local Ray",
    )
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray")
    p.add_argument("--cpus-per-trial", type=float, default=1.0, help="CPUs Ray reserves per trial")
    p.add_argument("--reps", type=int, default=2000, help="bootstrap replications")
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
    p.add_argument(
        "--knots", type=int, default=12, help="knots of the piecewise-linear schedule"
    )
    p.add_argument(
        "--raw", action="store_true", help="one raw action per control step instead of knots"
    )
    p.add_argument(
        "--horizon", type=float, default=2.5, help="schedule length [T0] (then the --tail action)"
    )
    p.add_argument(
        "--tail",
        type=float,
        default=1.0,
        help="action after the horizon (1: load on to the cap p_max; 0: hold the load)",
    )
    p.add_argument("--population", type=int, default=64, help="candidate schedules per iteration")
    p.add_argument("--iterations", type=int, default=40, help="CEM iterations")
    p.add_argument("--elite", type=float, default=0.125, help="elite fraction")
    p.add_argument("--episodes", type=int, default=1, help="scenes per candidate")
    p.add_argument("--seed", type=int, default=0, help="seed of the optimizer")
    p.add_argument("--scene-seed", type=int, default=10_000, help="seed of the first scene")
    p.add_argument(
        "--scene",
        default="nominal",
        choices=("nominal", "config"),
        help="nominal: the default scene (tilt 20 deg, damping 0.05); config: the PPO "
        "config's randomized scenes",
    )
    p.add_argument("--model", default="modal", help="model of the optimization")
    p.add_argument(
        "--check-model", default="reference", help="model the best schedule is re-checked on"
    )
    p.add_argument("--out", default=None, help="write the result (JSON) to this file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_guard(run_optimize))


def run_sweep(args: argparse.Namespace) -> int:
    from dynamics.cli_io import check_output_dir

    from .sweep import SweepSpec, run_sweep as _run

    check_output_dir("out", args.out)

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
    res = _run(spec)
    if args.json:
        print(dumps(res.to_dict(), indent=1))
    else:
        print("\n".join(res.summary_lines()))
    return 0


def run_optimize(args: argparse.Namespace) -> int:
    from dynamics.cli_io import OutputSet, check_output_file

    from .optimize import OptimizeSpec, optimize

    spec = OptimizeSpec(
        env_id=args.env,
        knots=None if args.raw else args.knots,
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
    out = None if args.out is None else check_output_file("out", args.out, (".json",))
    res = optimize(spec)
    if out is not None:
        with OutputSet() as outs:
            outs.temp(out).write_text(dumps(res.to_dict(), indent=1), encoding="utf-8")
    if args.json:
        print(dumps(res.to_dict(), indent=1))
    else:
        print("\n".join(res.summary_lines()))
    return 0


def main(argv=None) -> int:
    """``python -m training.cli_experiments sweep|optimize ...`` (the same commands as
    ``rodsleeve sweep|optimize``)."""
    parser = argparse.ArgumentParser(prog="rodsleeve")
    sub = parser.add_subparsers(dest="command", required=True)
    add_experiment_parsers(sub)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
