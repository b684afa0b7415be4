"""``rodsleeve train``, ``rodsleeve evaluate``, ``rodsleeve compare``.

Registration (:func:`add_training_parsers`) imports nothing heavy; torch, stable-baselines3,
numba and matplotlib are imported when a command runs. A ``ValueError`` (an unknown env id,
algorithm or config key, a bad argument, a bad path) prints one line on stderr and returns 2.
Numbers and paths are checked before anything is trained (:data:`BOUNDS`); ``compare``
writes its PNG atomically.
"""

from __future__ import annotations

import argparse
import os
import sys

from dynamics.jsonio import dumps

from .args import add_run_arguments

__all__ = ["add_training_parsers", "run_compare", "run_evaluate", "run_train"]

#: Bounds of the integer options (inclusive), checked before anything is computed.
BOUNDS = {
    "timesteps": (1, 10**9),
    "seed": (0, 2**31 - 1),
    "n_envs": (1, 4096),
    "eval_freq": (0, 10**9),
    "eval_episodes": (1, 10_000),
    "checkpoint_freq": (0, 10**9),
    "episodes": (1, 100_000),
    "ramp_rates": (2, 10_000),
    "dpi": (20, 600),
}


def _option(dest: str) -> str:
    """The option of an argparse dest, as the user types it (``eval_freq`` -> ``--eval-freq``)."""
    return "--" + dest.replace("_", "-")


def _check_ints(args, names):
    """Check the integer options ``names`` (dests) against :data:`BOUNDS`; a ``ValueError``
    names the option as typed (``--seed = -1 is out of range; allowed: ...``)."""
    from dynamics.validation import check_int

    for name in names:
        value = getattr(args, name, None)
        if value is not None:
            check_int(_option(name), value, *BOUNDS[name])


def _check_run_dir(name, path):
    import pathlib

    p = pathlib.Path(path)
    if not p.is_dir():
        why = "is a file" if p.exists() else "does not exist"
        raise ValueError(f"{name} = {str(path)!r} {why}; allowed: a run folder of `rodsleeve "
                         "train`")
    return p


def check_out_dir(name: str, path):
    """``dynamics.cli_io.check_output_dir`` (``path`` a folder, or creatable as one), and a
    probe that a folder can really be made where it would be (``/proc/x`` passes the
    permission test as root, then fails): a ``ValueError`` naming the option ``name``. The
    probe folder is removed at once; ``path`` itself is not created."""
    import pathlib
    import tempfile

    from dynamics.cli_io import check_output_dir

    p = check_output_dir(name, path)
    base = p.absolute()
    while not base.exists():
        base = base.parent
    try:
        probe = tempfile.mkdtemp(prefix=".rodsleeve-probe-", dir=base)
    except OSError as exc:
        raise ValueError(f"{name} = {str(path)!r}: a folder cannot be made in {str(base)!r} "
                         f"({exc.strerror or exc}); allowed: a path to a writable folder"
                         ) from None
    pathlib.Path(probe).rmdir()
    return p


def _guard(func):
    def wrapped(args):
        try:
            return func(args)
        except ValueError as exc:
            if os.environ.get("RODSLEEVE_DEBUG"):
                raise
            print(f"rodsleeve {args.command}: {exc}", file=sys.stderr)
            return 2

    wrapped.__name__ = func.__name__
    wrapped.__doc__ = func.__doc__
    return wrapped


def add_training_parsers(subparsers) -> None:
    """Register ``train``, ``evaluate`` and ``compare`` on an argparse subparsers object."""
    p = subparsers.add_parser(
        "train",
        help="train an SB3 agent (PPO, SAC, TD3) on a RodSleeve task",
        description="Train an agent with the config training/configs/<algo>.yaml (entry of "
        "the env id over `default`). The run folder keeps the resolved config, the arguments, "
        "the VecNormalize statistics, checkpoints, the best model, TensorBoard logs and the "
        "exported numpy policy.",
    )
    add_run_arguments(p, n_envs_max=BOUNDS["n_envs"][1])
    p.add_argument("--seed", type=int, default=0,
                   help=f"seed of the agent and the envs, in [0, {BOUNDS['seed'][1]}]")
    p.add_argument("--out", default="runs", metavar="DIR",
                   help="folder of the run folders (created if missing)")
    p.add_argument(
        "--run-name",
        default=None,
        help="run folder template (fields: {env}, {algo}, {seed}, {timesteps}, {n_envs}, "
        "{time}; default: {env}__{algo}__s{seed}__{time}; an existing folder gets -1, -2, ...)",
    )
    p.add_argument("--eval-episodes", type=int, default=None,
                   help="episodes of each validation (default: the config's)")
    p.add_argument("--checkpoint-freq", type=int, default=None,
                   help="checkpoint every N steps (0: no checkpoints; default: the config's)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_guard(run_train))

    p = subparsers.add_parser(
        "evaluate",
        help="evaluate a run's agent and the scripted baselines on the same seeds",
        description="Evaluate the agent of RUN_DIR and the scripted baselines (Restabilize: "
        "a sweep of constant ramps, the oracle schedule, full throttle; Tilt: constant-tilt "
        "policies, the scripted schedule; Track: the oracle's open-loop schedule) on episodes "
        "seed .. seed + episodes - 1 with the run's scene randomization: success rate, mean "
        "return, time to restabilize (or tracking error), largest deflection, failures by "
        "kind. Writes evaluation_<scene>.json into the run folder.",
    )
    p.add_argument("run_dir", help="a run folder written by `rodsleeve train`")
    p.add_argument("--episodes", type=int, default=100,
                   help=f"episodes of the agent and of each baseline, in [1, "
                   f"{BOUNDS['episodes'][1]}]")
    p.add_argument(
        "--seed", type=int, default=None, help="seed of the first episode (default 10000)"
    )
    p.add_argument(
        "--scene",
        default="config",
        choices=("config", "fixed"),
        help="config: the run's randomized scenes; fixed: the nominal scene",
    )
    p.add_argument(
        "--ramp-rates",
        type=int,
        default=None,
        help="rates in the constant-ramp sweep (default 200, refined near the best)",
    )
    p.add_argument("--no-baselines", action="store_true", help="evaluate the agent only")
    p.add_argument("--which", default="best", choices=("best", "final"),
                   help="best: the model of the best validation; final: the last one")
    p.add_argument(
        "--models",
        default="default,env-default,reference",
        help="models of the robustness table, comma-separated ('default': the run's own; "
        "'env-default': the env's default model, modal with its error control and chosen N)",
    )
    p.add_argument(
        "--delays", default="0,1", help="action delays [control steps] of the robustness table"
    )
    p.add_argument(
        "--noises", default="0,0.01", help="observation noise std [lbar] of the robustness table"
    )
    p.add_argument(
        "--optimum",
        default=None,
        help="a `rodsleeve optimize --out` file: its schedule joins the baselines (Restabilize)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=_guard(run_evaluate))

    p = subparsers.add_parser(
        "compare",
        help="plot learning curves and one episode of each policy (PNG)",
        description="Plot the validation curves of one or more run folders and one episode "
        "(the same seed) of each run's agent, of the best constant ramp (read from the run's "
        "evaluation, else swept) and of the scripted oracle policy against the oracle's "
        "quasi-static loading path.",
    )
    p.add_argument("run_dirs", nargs="+", help="run folders")
    p.add_argument("--out", default="compare.png", metavar="FILE",
                   help="PNG file to write (its folder must exist)")
    p.add_argument("--seed", type=int, default=None, help="seed of the episode (default 10000)")
    p.add_argument("--scene", default="config", choices=("config", "fixed"),
                   help="config: the run's randomized scene at --seed; fixed: the nominal scene")
    p.add_argument("--dpi", type=int, default=90, help="resolution of the PNG (12 x 8.5 in)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_guard(run_compare))


def run_train(args: argparse.Namespace) -> int:
    from .args import DEFAULT_RUN_NAME, TrainArgs

    _check_ints(args, ("timesteps", "seed", "n_envs", "eval_freq", "eval_episodes",
                       "checkpoint_freq"))
    check_out_dir("--out", args.out)
    if args.run_name is not None and not args.run_name.strip():
        raise ValueError(f"--run-name = {args.run_name!r} is not allowed; allowed: a "
                         "non-empty name template (omit the option for the default "
                         f"{DEFAULT_RUN_NAME!r})")
    if args.config is not None and not os.path.isfile(args.config):
        raise ValueError(f"--config = {args.config!r} is not a file; allowed: a YAML file")
    from .factory import run_name

    run_name(DEFAULT_RUN_NAME if args.run_name is None else args.run_name, env_id=args.env, algo=args.algo, seed=args.seed,
             timesteps=args.timesteps or 0, n_envs=args.n_envs or 0, what="--run-name")
    from .train import train

    targs = TrainArgs(
        env_id=args.env,
        algo=args.algo,
        timesteps=args.timesteps,
        seed=args.seed,
        n_envs=args.n_envs,
        out=args.out,
        config=args.config,
        model=args.model,
        run_name=DEFAULT_RUN_NAME if args.run_name is None else args.run_name,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        progress=not args.no_progress,
    )
    res = train(targs)
    if args.json:
        print(dumps(res.to_dict(), indent=1))
    else:
        print(
            f"trained {res.algo} on {res.env_id}: {res.timesteps} steps in {res.wall_s:.1f} s "
            f"({res.steps_per_s:.0f} steps/s)"
        )
        print(
            f"  best validation at {res.best_step} steps: success "
            f"{100 * res.best_success_rate:.1f}%, mean return {res.best_mean_return:.2f}"
        )
        print(f"  run folder: {res.run_dir}")
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    _check_ints(args, ("episodes", "seed", "ramp_rates"))
    _check_run_dir("run_dir", args.run_dir)
    models = _csv(args.models, "--models", _model_entry,
                  f"comma-separated names from {', '.join(EVAL_MODELS)}")
    delays = _csv(args.delays, "--delays", _delay_entry,
                  "comma-separated integers in [0, 100] (action delays, control steps)")
    noises = _csv(args.noises, "--noises", _noise_entry,
                  "comma-separated numbers in [0, 1] (observation noise std, lbar)")
    from .evaluate import EVAL_SEED, evaluate_run

    rep = evaluate_run(
        args.run_dir,
        episodes=args.episodes,
        seed=EVAL_SEED if args.seed is None else args.seed,
        baselines=not args.no_baselines,
        ramp_rates=args.ramp_rates,
        scene=args.scene,
        which=args.which,
        models=models,
        delays=delays,
        noises=noises,
        progress=not args.no_progress,
        optimum=args.optimum,
    )
    if args.json:
        print(dumps(rep.to_dict(), indent=1))
    else:
        print("\n".join(rep.summary_lines()))
    return 0


#: The names ``evaluate --models`` takes (``training.evaluate.evaluate_run``'s).
EVAL_MODELS = ("default", "env-default", "quasistatic", "modal", "reference", "auto")


def _model_entry(text):
    if text not in EVAL_MODELS:
        raise ValueError(text)
    return text


def _delay_entry(text):
    val = int(text)  # "1.5", "x": ValueError
    if not 0 <= val <= 100:
        raise ValueError(text)
    return val


def _noise_entry(text):
    import math

    val = float(text)
    if not (math.isfinite(val) and 0.0 <= val <= 1.0):
        raise ValueError(text)
    return val


def _csv(text, flag, entry, allowed):
    """The comma-separated values of option ``flag``, each through ``entry`` (a
    ``ValueError`` for a bad one); an empty list or entry, or a bad value, is a
    ``ValueError`` naming ``flag``, the entry and ``allowed``."""
    parts = [x.strip() for x in str(text).split(",")]
    if not any(parts):
        raise ValueError(f"{flag} {text!r} is empty; allowed: {allowed}")
    out = []
    for x in parts:
        if not x:
            raise ValueError(f"{flag} {text!r} is not allowed (an empty entry); allowed: "
                             f"{allowed}")
        try:
            out.append(entry(x))
        except ValueError:
            which = "" if len(parts) == 1 else f" (the entry {x!r})"
            raise ValueError(f"{flag} {text!r} is not allowed{which}; allowed: {allowed}"
                             ) from None
    return tuple(out)


def run_compare(args: argparse.Namespace) -> int:
    from dynamics.cli_io import OutputSet, check_output_file

    _check_ints(args, ("seed", "dpi"))
    for d in args.run_dirs:
        _check_run_dir("run_dirs", d)
    out = check_output_file("--out", args.out, (".png",))
    from .compare import compare
    from .evaluate import EVAL_SEED

    with OutputSet() as outs:
        res = compare(
            args.run_dirs,
            out=str(outs.temp(out)),
            seed=EVAL_SEED if args.seed is None else args.seed,
            scene=args.scene,
            dpi=args.dpi,
        )
    res["plot"] = str(out)
    if args.json:
        print(dumps(res, indent=1))
    else:
        print(f"wrote {res['plot']}")
        for row in res["episodes"]:
            line = f"  {row['name']}: {row['outcome']}"
            if row.get("restabilize_time") is not None:
                line += f", time {row['restabilize_time']:.2f} T0"
            if row.get("tracking_error") is not None:
                line += f", tracking error {row['tracking_error']:.4g}"
            print(line + f", max |u2| {row['max_deflection']:.4f}")
    return 0
