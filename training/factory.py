"""Env construction, seeding and run names for training and evaluation.

- :func:`make_env`: a CleanRL-style thunk that builds one single env (``gymnasium.make`` with
  the config's ``env_kwargs``, the per-episode ``reset_options`` applied by
  :class:`ResetOptions`, SB3's ``Monitor``); used with SB3's ``DummyVecEnv``.
- :func:`make_vec_env`: the SB3 ``VecEnv`` of a run: the native batched env through
  :class:`envs.sb3.SB3VecEnv` (one compiled kernel call for all rods, the default), or a
  ``DummyVecEnv`` of thunks; then ``VecMonitor`` and, when configured, ``VecNormalize``.
  Both routes give the same episodes for the same seed (sub-env ``i`` reset with
  ``seed + i``, scenes drawn from its own generator).
- :func:`seed_everything`, :func:`run_name`.

Heavy imports (SB3, torch) happen inside the functions.
"""

from __future__ import annotations

import contextlib
import datetime
import random

import numpy as np

from .wrappers import ResetOptions

__all__ = [
    "ResetOptions",
    "env_slug",
    "make_env",
    "make_vec_env",
    "normalize_kwargs",
    "require_training_deps",
    "TRAIN_EXTRA_HINT",
    "TRAIN_MODULES",
    "deterministic_torch",
    "numba_threads",
    "run_name",
    "seed_everything",
]


def env_slug(env_id: str) -> str:
    """``RodSleeve/Restabilize-v0`` -> ``restabilize``."""
    return env_id.split("/")[-1].split("-v")[0].lower()


def run_name(
    template: str,
    *,
    env_id: str,
    algo: str,
    seed: int,
    timesteps: int,
    n_envs: int,
    now: datetime.datetime | None = None,
    what: str = "run_name template",
    allowed: tuple | None = None,
) -> str:
    """The run folder's name from ``template`` (fields: ``env``, ``algo``, ``seed``,
    ``timesteps``, ``n_envs``, ``time``; ``allowed``: only these); an unknown field is a
    ``ValueError`` that names the template as ``what`` (e.g. the option ``--name``)."""
    now = datetime.datetime.now() if now is None else now
    fields = {
        "env": env_slug(env_id),
        "algo": algo,
        "seed": seed,
        "timesteps": timesteps,
        "n_envs": n_envs,
        "time": now.strftime("%Y%m%d-%H%M%S"),
    }
    if allowed is not None:
        fields = {k: v for k, v in fields.items() if k in allowed}
    try:
        name = template.format(**fields)
    except (KeyError, IndexError, ValueError, AttributeError) as exc:
        why = (f"the unknown field {exc}" if isinstance(exc, KeyError | IndexError)
               else f"a malformed field ({exc})")
        raise ValueError(
            f"{what} {template!r} has {why}; allowed: the fields "
            f"{', '.join('{' + k + '}' for k in sorted(fields))}"
        ) from None
    if not name or "/" in name or "\x00" in name or name in (".", ".."):
        raise ValueError(
            f"{what} {template!r} gives the folder name {name!r}; "
            "allowed: a non-empty name without '/'"
        )
    return name


@contextlib.contextmanager
def numba_threads(n: int = 1):
    """Run the batched env kernels (``numba.prange``) on ``n`` threads, restoring the
    previous setting afterwards. On the shared 2-core machine one thread is fastest: with
    two, a loaded core stalls every parallel step (measured 10x slower at 16 rods)."""
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(old)


#: The hint printed when the training dependencies are missing.
TRAIN_EXTRA_HINT = 'pip install -e ".[train]"'


#: The modules of the ``[train]`` extra (pyproject.toml) that training imports: torch,
#: stable-baselines3 and tensorboard (the run's logger writes TensorBoard event files).
TRAIN_MODULES = ("torch", "stable_baselines3", "tensorboard")


def require_training_deps(what: str = "training", tensorboard: bool = False) -> None:
    """A ``ValueError`` with a one-line hint naming the extra (the command line prints it as
    one line, exit status 2) when torch or stable-baselines3 is not installed, or
    (``tensorboard``: a command that trains and so logs to TensorBoard) tensorboard."""
    import importlib
    import importlib.util

    missing = []
    for mod in TRAIN_MODULES if tensorboard else TRAIN_MODULES[:2]:
        try:
            if mod == "tensorboard":  # found is enough (torch.utils.tensorboard imports it)
                found = importlib.util.find_spec(mod) is not None
            else:
                importlib.import_module(mod)
                found = True
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(mod)
    if missing:
        names = ", ".join(missing[:-1]) + " and " + missing[-1] if len(missing) > 1 else (
            missing[0])
        raise ValueError(
            f"{what} needs {names}, which {'are' if len(missing) > 1 else 'is'} not "
            f"installed; install the training extra: {TRAIN_EXTRA_HINT}"
        )


@contextlib.contextmanager
def deterministic_torch(threads: int = 1):
    """Run torch on ``threads`` intra-op threads with deterministic algorithms only
    (``torch.use_deterministic_algorithms``), restoring both afterwards. With the seeds of
    :func:`seed_everything` and SB3's ``seed``, one seed then gives the same policy, bit for
    bit, on the same machine and library versions (tested). A different thread count or
    machine may change the floating-point reduction order, hence the weights."""
    import torch

    old_threads = torch.get_num_threads()
    old_det = torch.are_deterministic_algorithms_enabled()
    try:
        torch.set_num_threads(int(threads))
        torch.use_deterministic_algorithms(True)
        yield
    finally:
        torch.use_deterministic_algorithms(old_det)
        torch.set_num_threads(old_threads)


def seed_everything(seed: int) -> None:
    """Seed Python's, numpy's and torch's global generators (SB3's ``set_random_seed``)."""
    random.seed(seed)
    np.random.seed(seed)
    try:
        import torch
    except ImportError:  # pragma: no cover - torch is a training dependency
        return
    torch.manual_seed(seed)


def _gym():
    import gymnasium

    import envs  # noqa: F401  (registration)

    return gymnasium


def make_env(
    env_id: str,
    seed: int,
    idx: int = 0,
    env_kwargs: dict | None = None,
    reset_options: dict | None = None,
    render_mode: str | None = None,
    monitor: bool = True,
):
    """A thunk that builds env number ``idx`` of a run: ``gymnasium.make(env_id,
    **env_kwargs)``, :class:`ResetOptions`, and SB3's ``Monitor`` (``monitor``); its action
    space is seeded with ``seed + idx`` (the env itself is seeded by its first
    ``reset(seed=seed + idx)``, as ``DummyVecEnv.seed(seed)`` does)."""

    def thunk():
        gymnasium = _gym()

        env = gymnasium.make(env_id, render_mode=render_mode, **(env_kwargs or {}))
        env = ResetOptions(env, reset_options)
        if monitor:
            from stable_baselines3.common.monitor import Monitor

            env = Monitor(env)
        env.action_space.seed(seed + idx)
        return env

    return thunk


def _sb3_native(env_id, n_envs, seed, env_kwargs, reset_options):
    """The native vector env through :class:`envs.sb3.SB3VecEnv`, resetting with
    ``reset_options`` (the native env keeps them for its autoresets)."""
    from envs.sb3 import SB3VecEnv

    gymnasium = _gym()

    venv = gymnasium.make_vec(
        env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **(env_kwargs or {})
    )
    out = SB3VecEnv(venv, reset_options)
    out.seed(seed)
    return out


def normalize_kwargs(cfg: dict, gamma: float) -> dict | None:
    """VecNormalize arguments of a resolved config (None: no normalization)."""
    norm = cfg.get("normalize", False)
    if norm is False:
        return None
    kw = {} if norm is True else dict(norm)
    kw.setdefault("gamma", gamma)
    return kw


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict | None = None,
    reset_options: dict | None = None,
    batched: bool = True,
    normalize: dict | None = None,
    training: bool = True,
    action_delay=0,
    observation_noise=0.0,
):
    """The SB3 ``VecEnv`` of a run: native batched (``batched``) or ``DummyVecEnv``, then
    ``VecMonitor``, then ``VecNormalize(**normalize)`` when ``normalize`` is a dict
    (``training=False`` freezes its statistics and returns raw rewards). ``action_delay``
    (control steps, an int or ``(lo, hi)`` per episode) and ``observation_noise`` (std in
    lbar on the positions) are the env's own options where they can be (a fixed delay,
    noise: :func:`training.wrappers.with_env_delay_noise`); a delay drawn per episode wraps
    the env in :func:`training.wrappers.sb3_delay_noise` (sub-env ``i`` seeded ``seed + i``).

    Env arguments are checked by the env (``ValueError`` naming the argument); an argument
    the env does not take is a ``ValueError`` too.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

    from .config import check_env_id
    from .wrappers import sb3_delay_noise, with_env_delay_noise

    check_env_id(env_id)
    # the env's own options for a fixed delay and for noise; the wrapper for a drawn delay
    env_kwargs, wrapper_delay = with_env_delay_noise(env_kwargs, action_delay,
                                                     observation_noise)
    try:
        if batched:
            venv = _sb3_native(env_id, n_envs, seed, env_kwargs, reset_options)
        else:
            venv = DummyVecEnv(
                [
                    make_env(env_id, seed, i, env_kwargs, reset_options, monitor=False)
                    for i in range(n_envs)
                ]
            )
            venv.seed(seed)
    except TypeError as exc:
        raise ValueError(
            f"env_kwargs {sorted(env_kwargs or {})} are not all arguments of {env_id}: {exc}"
        ) from None
    if wrapper_delay:
        venv = sb3_delay_noise(venv, seed, wrapper_delay)
    venv = VecMonitor(venv)
    if normalize is not None:
        venv = VecNormalize(
            venv,
            training=training,
            norm_reward=normalize.get("norm_reward", True) and training,
            **{k: v for k, v in normalize.items() if k != "norm_reward"},
        )
    return venv
