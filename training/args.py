"""The typed arguments of a training run (CleanRL's ``Args``, one docstring per field).

``rodsleeve train`` fills a :class:`TrainArgs` from the command line; a run folder keeps it as
``args.yaml`` next to the resolved config (``config.yaml``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

__all__ = ["DEFAULT_RUN_NAME", "TrainArgs"]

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
