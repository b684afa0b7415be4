"""Training configurations: one plain-data YAML file per algorithm, keyed by env id (rl-zoo3).

``training/configs/<algo>.yaml`` maps an env id (or ``default``) to an entry; the resolved
entry of an env is ``default`` updated by the env's own entry (a shallow update, except for
``env_kwargs``, ``reset_options`` and ``policy_kwargs``, which are merged key by key). Values
are plain YAML data: numbers in scientific notation are written ``!!float 1e6``; no string is
ever evaluated. Known keys (:data:`SPECIAL_KEYS`) configure the run; every other key must be
a constructor argument of the SB3 algorithm (``learning_rate``, ``n_steps``, ...). An unknown
key, an unknown env id or an unknown algorithm is a ``ValueError`` that names it and lists
what is allowed; so is a value of the wrong type (one kind of error for the command line to
print as one line, hence the ``noqa: TRY004`` marks).

Angles in ``env_kwargs`` and ``reset_options`` are in radians, as in every env constructor.
"""

from __future__ import annotations

import copy
import inspect
import pathlib
from typing import Any

import yaml

__all__ = [
    "ACTIVATIONS",
    "ALGOS",
    "CONFIG_DIR",
    "SPECIAL_KEYS",
    "algo_class",
    "check_env_id",
    "load_config",
    "resolve_config",
]

#: Algorithms with a shipped config.
ALGOS = ("ppo", "sac", "td3")
CONFIG_DIR = pathlib.Path(__file__).parent / "configs"

#: Keys of a config entry that are not arguments of the SB3 algorithm, with their meaning.
SPECIAL_KEYS = {
    "n_timesteps": "total environment steps of the run (int)",
    "n_envs": "rods stepped together (int)",
    "policy": "SB3 policy name (only 'MlpPolicy')",
    "policy_kwargs": "dict: net_arch (list of ints), activation_fn ('tanh' | 'relu'), and "
    "the SB3 policy's other plain keyword arguments",
    "normalize": "false, true, or a dict of VecNormalize arguments (norm_obs, norm_reward, "
    "clip_obs, clip_reward, epsilon; gamma defaults to the algorithm's)",
    "batched": "true: the native vector env through envs.sb3; false: SB3's DummyVecEnv",
    "env_kwargs": "dict of env constructor arguments (radians), e.g. alpha_range, "
    "reward_weights, model",
    "reset_options": "dict of reset options drawn per episode, e.g. damping: [lo, hi]",
    "action_noise": "TD3/SAC exploration noise: {kind: normal | ornstein_uhlenbeck, sigma}",
    "eval_freq": "validation every this many environment steps (int)",
    "eval_episodes": "validation episodes (fixed seeds, deterministic policy)",
    "eval_seed": "seed of the first validation episode (int)",
    "checkpoint_freq": "checkpoint every this many environment steps (int)",
    "learning_rate_schedule": "'constant' (default) or 'linear': learning_rate decays "
    "linearly to 0 over the run",
}

#: Activation names allowed in ``policy_kwargs.activation_fn``.
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")


def check_env_id(env_id: str) -> str:
    """``env_id`` if it is a registered RodSleeve id, else a ``ValueError`` naming it."""
    import envs

    if env_id not in envs.ENV_IDS:
        raise ValueError(f"env id {env_id!r} does not exist; allowed: {list(envs.ENV_IDS)}")
    return env_id


def check_algo(algo: str) -> str:
    if algo not in ALGOS:
        raise ValueError(f"algo {algo!r} is not known; allowed: {list(ALGOS)}")
    return algo


def algo_class(algo: str):
    """The SB3 class of ``algo`` (imports stable-baselines3)."""
    check_algo(algo)
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


def _algo_arguments(algo: str) -> set[str]:
    """Constructor arguments of the SB3 algorithm that a config may set."""
    cls = algo_class(algo)
    params = set(inspect.signature(cls.__init__).parameters)
    return params - {
        "self",
        "policy",
        "env",
        "policy_kwargs",
        "action_noise",
        "verbose",
        "seed",
        "device",
        "tensorboard_log",
        "_init_setup_model",
    }


def _env_arguments() -> set[str]:
    from envs.base import EnvConfig

    return set(inspect.signature(EnvConfig.__init__).parameters) - {"self", "task"}


def load_config(algo: str, path: str | pathlib.Path | None = None) -> dict:
    """The raw YAML data of ``algo`` (``path``: a file to read instead of the shipped one)."""
    check_algo(algo)
    path = CONFIG_DIR / f"{algo}.yaml" if path is None else pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"config file {str(path)!r} does not exist")
    with open(path, encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    if not isinstance(data, dict):
        raise ValueError(f"config file {str(path)!r} is not a mapping of env ids to entries")  # noqa: TRY004
    import envs

    for key in data:
        if key != "default" and key not in envs.ENV_IDS:
            raise ValueError(
                f"config file {str(path)!r} has the entry {key!r}, which is not "
                f"an env id; allowed: 'default' or {list(envs.ENV_IDS)}"
            )
    return data


def resolve_config(
    algo: str, env_id: str, path: str | pathlib.Path | None = None, overrides: dict | None = None
) -> dict:
    """The checked config entry of ``env_id`` for ``algo`` (``default`` updated by the env's
    entry, then by ``overrides``). Raises ``ValueError`` naming any unknown key."""
    check_env_id(env_id)
    data = load_config(algo, path)
    where = f"{algo} config" if path is None else f"config {str(path)!r}"
    out: dict[str, Any] = {}
    for part in (data.get("default") or {}, data.get(env_id) or {}, overrides or {}):
        if not isinstance(part, dict):
            raise ValueError(f"{where}: an entry is not a mapping: {part!r}")  # noqa: TRY004
        for key, val in part.items():
            if key in ("env_kwargs", "reset_options", "policy_kwargs") and isinstance(val, dict):
                merged = dict(out.get(key) or {})
                merged.update(copy.deepcopy(val))
                out[key] = merged
            else:
                out[key] = copy.deepcopy(val)
    _check_entry(out, algo, env_id, where)
    return out


def _check_entry(cfg: dict, algo: str, env_id: str, where: str) -> None:
    allowed = set(SPECIAL_KEYS) | _algo_arguments(algo)
    for key in cfg:
        if key not in allowed:
            raise ValueError(f"{where}, {env_id}: unknown key {key!r}; allowed: {sorted(allowed)}")
    for key in ("n_timesteps", "n_envs"):
        if key not in cfg:
            raise ValueError(f"{where}, {env_id}: the key {key!r} is missing")
    _positive_int(cfg, "n_timesteps", where, env_id)
    _positive_int(cfg, "n_envs", where, env_id)
    for key in ("eval_freq", "eval_episodes", "checkpoint_freq"):
        if key in cfg:
            _positive_int(cfg, key, where, env_id)
    if cfg.get("policy", "MlpPolicy") != "MlpPolicy":
        raise ValueError(
            f"{where}, {env_id}: policy {cfg['policy']!r} is not allowed; allowed: 'MlpPolicy'"
        )
    env_args = _env_arguments()
    for key in cfg.get("env_kwargs") or {}:
        if key not in env_args:
            raise ValueError(
                f"{where}, {env_id}: unknown env_kwargs key {key!r}; allowed: {sorted(env_args)}"
            )
    allowed_opts = {"alpha", "reference_period", "reference_amplitude", "damping"}
    for key in cfg.get("reset_options") or {}:
        if key not in allowed_opts:
            raise ValueError(
                f"{where}, {env_id}: unknown reset_options key {key!r}; allowed: "
                f"{sorted(allowed_opts)}"
            )
    pk = cfg.get("policy_kwargs") or {}
    if not isinstance(pk, dict):
        raise ValueError(f"{where}, {env_id}: policy_kwargs must be a mapping")  # noqa: TRY004
    act = pk.get("activation_fn", "tanh")
    if act not in ACTIVATIONS:
        raise ValueError(
            f"{where}, {env_id}: policy_kwargs.activation_fn {act!r} is not "
            f"allowed; allowed: {list(ACTIVATIONS)}"
        )
    norm = cfg.get("normalize", False)
    if isinstance(norm, dict):
        allowed_norm = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "epsilon", "gamma"}
        for key in norm:
            if key not in allowed_norm:
                raise ValueError(
                    f"{where}, {env_id}: unknown normalize key {key!r}; allowed: "
                    f"{sorted(allowed_norm)}"
                )
    elif not isinstance(norm, bool):
        raise ValueError(  # noqa: TRY004
            f"{where}, {env_id}: normalize = {norm!r} is not allowed; allowed: "
            "true, false or a mapping of VecNormalize arguments"
        )
    sched = cfg.get("learning_rate_schedule", "constant")
    if sched not in ("constant", "linear"):
        raise ValueError(
            f"{where}, {env_id}: learning_rate_schedule {sched!r} is not allowed; "
            "allowed: 'constant', 'linear'"
        )
    noise = cfg.get("action_noise")
    if noise is not None:
        if not isinstance(noise, dict) or set(noise) - {"kind", "sigma"}:
            raise ValueError(
                f"{where}, {env_id}: action_noise = {noise!r} is not allowed; "
                "allowed: {kind: normal | ornstein_uhlenbeck, sigma: float}"
            )
        if noise.get("kind", "normal") not in ("normal", "ornstein_uhlenbeck"):
            raise ValueError(
                f"{where}, {env_id}: action_noise kind {noise.get('kind')!r} is "
                "not allowed; allowed: 'normal', 'ornstein_uhlenbeck'"
            )


def _positive_int(cfg, key, where, env_id):
    val = cfg[key]
    if isinstance(val, float) and val.is_integer():
        val = int(val)
    if isinstance(val, bool) or not isinstance(val, int) or val < 1:
        raise ValueError(
            f"{where}, {env_id}: {key} = {cfg[key]!r} is not allowed; allowed: a positive integer"
        )
    cfg[key] = val
