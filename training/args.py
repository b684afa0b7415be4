"""The typed arguments of a training run (CleanRL's ``Args``, one docstring per field).

``rodsleeve train`` fills a :class:`TrainArgs` from the command line; a run folder keeps it as
``args.yaml`` next to the resolved config (``config.yaml``). :func:`add_run_arguments` declares
the command-line options that ``rodsleeve train`` and ``rodsleeve sweep`` share (imports
nothing heavy).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

__all__ = ["CLI_ENV_IDS", "DEFAULT_RUN_NAME", "MODEL_CHOICES", "TrainArgs", "add_run_arguments"]

#: The env ids of the training commands (``envs.ENV_IDS``, spelled here so that registering
#: the commands imports no env); the first is the default.
CLI_ENV_IDS = ("RodSleeve/Restabilize-v0", "RodSleeve/Tilt-v0", "RodSleeve/Track-v0")
#: The env fidelities a run may override the config's with.
MODEL_CHOICES = ("quasistatic", "modal", "reference", "auto")

#: Run-name template: ``{env}`` (the task, e.g. ``restabilize``), ``{algo}``, ``{seed}``,
#: ``{timesteps}``, ``{n_envs}``, ``{time}`` (``YYYYmmdd-HHMMSS``).
DEFAULT_RUN_NAME = "{env}__{algo}__s{seed}__{time}"


@dataclass(frozen=True)
class TrainArgs:
    """Arguments of one training run (defaults: the shipped config decides)."""

    env_id: str = "RodSleeve/Restabilize-v0"
    """Registered env id (``RodSleeve/Restabilize-v0``, ``RodSleeve/Tilt-v0``,
    ``RodSleeve/Track-v0``)."""
    algo: str = "ppo"
    """SB3 algorithm: ``ppo``, ``sac`` or ``td3``."""
    timesteps: int | None = None
    """Total environment steps; None: the config's ``n_timesteps``."""
    seed: int = 0
    """Seed of torch, numpy, the action space and the training envs (sub-env ``i`` is reset
    with ``seed + i``)."""
    n_envs: int | None = None
    """Rods stepped together; None: the config's ``n_envs``."""
    out: str = "runs"
    """Folder under which the run folder is created."""
    run_name: str = DEFAULT_RUN_NAME
    """Template of the run folder's name (see :data:`DEFAULT_RUN_NAME`)."""
    config: str | None = None
    """A YAML file to read instead of ``training/configs/<algo>.yaml`` (same layout)."""
    model: str | None = None
    """Env fidelity override (``quasistatic``, ``modal``, ``reference``, ``auto``); None:
    the config's ``env_kwargs.model`` or the env's default (``modal``)."""
    eval_freq: int | None = None
    """Validation every this many steps; None: the config's ``eval_freq``; 0: none."""
    eval_episodes: int | None = None
    """Validation episodes; None: the config's ``eval_episodes``."""
    checkpoint_freq: int | None = None
    """Checkpoint every this many steps; None: the config's; 0: none."""
    torch_threads: int = 1
    """``torch.set_num_threads`` (1: small MLPs on a shared 2-core machine)."""
    numba_threads: int = 1
    """``numba.set_num_threads`` for the batched env kernel (1 is fastest on a loaded
    machine: thread contention costs more than the parallel kernel gains)."""
    progress: bool = True
    """Show a tqdm progress bar on stderr."""
    overrides: dict | None = None
    """Config entries applied over the resolved config (e.g. the hyperparameters of a
    ``rodsleeve sweep`` grid point: ``{"learning_rate": 1e-4}``), checked like the file's."""
    export: bool = True
    """Export the best model to ``policy.npz`` (the numpy policy of :mod:`training.policies`)."""

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> TrainArgs:
        """A :class:`TrainArgs` from a dict; unknown keys are a ``ValueError`` naming them."""
        names = {f.name for f in dataclasses.fields(cls)}
        for key in data:
            if key not in names:
                raise ValueError(f"unknown training argument {key!r}; allowed: {sorted(names)}")
        return cls(**data)


def add_run_arguments(parser, *, scope: str = "", n_envs_max: int | None = None) -> None:
    """Add the options of one training run that ``train`` and ``sweep`` share to ``parser``:
    ``--env``, ``--algo``, ``--timesteps``, ``--n-envs``, ``--config``, ``--model``,
    ``--eval-freq`` (dests ``env``, ``algo``, ``timesteps``, ``n_envs``, ``config``, ``model``,
    ``eval_freq``; every default but ``--env``'s and ``--algo``'s is None: the config decides).

    ``scope``: words appended to the per-run help texts (``" per trial"`` for a sweep);
    ``n_envs_max``: the largest ``--n-envs`` the command accepts, stated in its help.
    """
    at_most = "" if n_envs_max is None else f", at most {n_envs_max}"
    parser.add_argument("--env", default=CLI_ENV_IDS[0],
                        help=f"env id (one of {', '.join(CLI_ENV_IDS)})")
    parser.add_argument("--algo", default="ppo", help="ppo, sac or td3")
    parser.add_argument("--timesteps", type=int, default=None,
                        help=f"environment steps{scope} (default: the config's n_timesteps)")
    parser.add_argument("--n-envs", type=int, default=None,
                        help=f"rods stepped together{scope}{at_most} (default: the config's)")
    parser.add_argument("--config", default=None,
                        help="a YAML file (rl-zoo3 layout) to use instead of the shipped config "
                        "of the algorithm")
    parser.add_argument("--model", default=None, choices=MODEL_CHOICES,
                        help="fidelity of the training envs (default: the config's, else modal)")
    parser.add_argument("--eval-freq", type=int, default=None,
                        help=f"validation every N steps{scope} (0: only at the end; default: "
                        "the config's)")
