"""Training configurations: one plain-data YAML file per algorithm in the rl-zoo3 layout.

``training/configs/<algo>.yaml`` maps an env id (or ``default``) to an entry of rl-zoo3
hyperparameters, which ``python -m rl_zoo3.train --conf-file`` reads as they are (tested with
zoo's own loader): ``n_timesteps``, ``n_envs``, ``policy``, ``normalize``, ``env_kwargs``,
``env_wrapper``, ``policy_kwargs`` (a ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``
string, as zoo writes it), ``learning_rate`` (a number or ``"lin_<value>"``), ``noise_type``
and ``noise_std`` (TD3/SAC), and the SB3 algorithm's constructor arguments. Entries share the
``default`` entry through YAML merge keys (``<<: *default``). The per-episode scene ranges are
an ``env_wrapper`` entry, ``training.wrappers.ResetOptions: {options: {damping: [lo, hi]}}``;
action latency and sensor noise are ``training.wrappers.ActionDelay: {delay: [0, 1]}`` and
``training.wrappers.ObservationNoise: {std: 0.01}``.

Settings only ``rodsleeve train`` knows (validation, checkpoints, the batched env) live in the
top-level entry ``rodsleeve`` (which zoo ignores), again keyed by ``default`` and env ids::

    rodsleeve:
      default: {batched: true, eval_freq: 200000, eval_episodes: 32, eval_seed: 20000}
      RodSleeve/Restabilize-v0: {eval_freq: 250000}

The resolved entry of an env (:func:`resolve_config`) is ``default``, the env's entry,
``rodsleeve.default``, ``rodsleeve.<env id>`` and the command-line overrides, in that order
(a shallow update, except for ``env_kwargs``, ``reset_options`` and ``policy_kwargs``, merged
key by key), translated to the project's own keys (:data:`SPECIAL_KEYS`: ``policy_kwargs`` a
dict with ``activation_fn`` a name, ``reset_options``, ``action_delay``,
``observation_noise``, ``action_noise``). A file in the project's own layout (every key in
one entry, ``activation_fn: tanh``) resolves the same way. Values are plain YAML data: the
``policy_kwargs`` string is parsed (only ``dict(...)`` of literals and ``nn.<activation>``),
never evaluated. An unknown key, an unknown env id or an unknown algorithm is a
``ValueError`` that names it and lists what is allowed; so is a value of the wrong type (one
kind of error for the command line to print as one line, hence the ``noqa: TRY004`` marks).

Angles in ``env_kwargs`` and reset options are in radians, as in every env constructor.
"""

from __future__ import annotations

import ast
import copy
import inspect
import math
import pathlib
from typing import Any

import yaml

__all__ = [
    "ACTIVATIONS",
    "ALGOS",
    "CONFIG_DIR",
    "HYPERPARAMETER_RANGES",
    "PROJECT_ENTRY",
    "SPECIAL_KEYS",
    "ZOO_KEYS",
    "algo_class",
    "check_env_id",
    "check_hyperparameter",
    "load_config",
    "parse_policy_kwargs",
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
    "linearly to 0 over the run (zoo: learning_rate: lin_<value>)",
    "action_delay": "control steps of action latency: an int or [lo, hi] drawn per episode "
    "(zoo: env_wrapper training.wrappers.ActionDelay)",
    "observation_noise": "std [lbar] of the noise on the measured positions l_in, u1, u2 "
    "(zoo: env_wrapper training.wrappers.ObservationNoise)",
    "curriculum": "stages of easier env arguments before the true task (training.curriculum): "
    "a list of {until: fraction of n_timesteps, env_kwargs: {settle_tol: 0.05, ...}}; "
    "validation stays on the config's env_kwargs",
    "warm_start": "behaviour cloning of an optimized open-loop schedule before training "
    "(training.warmstart): true, or a dict (schedule: optimize | path, knots, population, "
    "iterations, demo_steps, epochs, ...)",
}

#: rl-zoo3 keys the project translates (:func:`_from_zoo`).
ZOO_KEYS = ("env_wrapper", "noise_type", "noise_std")
#: The zoo top-level entry that holds the project-only settings.
PROJECT_ENTRY = "rodsleeve"
_WRAPPERS = {
    "training.wrappers.ResetOptions": ("reset_options", "options"),
    "training.wrappers.ActionDelay": ("action_delay", "delay"),
    "training.wrappers.ObservationNoise": ("observation_noise", "std"),
}
_NN_ACTIVATIONS = {"Tanh": "tanh", "ReLU": "relu", "ELU": "elu", "LeakyReLU": "leaky_relu"}

#: Activation names allowed in ``policy_kwargs.activation_fn``.
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")


#: The allowed values of the SB3 algorithm arguments a config (or a ``--grid``) may set, from
#: SB3's own asserts and the arguments' meaning (stable-baselines3 2.x ``PPO``, ``SAC``,
#: ``TD3``): ``(kind, low, high, low_open, high_open)`` with kind ``int`` or ``real`` (a
#: finite number), ``real|None`` (None: off), ``bool``. ``learning_rate`` and ``clip_range``
#: may also be ``lin_<positive number>``; SAC's ``ent_coef`` also ``auto`` / ``auto_<x>``.
#: Keys not listed (``train_freq``, buffer classes and their kwargs) are left to SB3.
HYPERPARAMETER_RANGES = {
    "learning_rate": ("real", 0.0, math.inf, True, True),
    "n_steps": ("int", 1, math.inf, False, True),
    "batch_size": ("int", 1, math.inf, False, True),
    "n_epochs": ("int", 1, math.inf, False, True),
    "gamma": ("real", 0.0, 1.0, True, False),
    "gae_lambda": ("real", 0.0, 1.0, False, False),
    "clip_range": ("real", 0.0, math.inf, True, True),
    "clip_range_vf": ("real|None", 0.0, math.inf, True, True),
    "ent_coef": ("real", 0.0, math.inf, False, True),
    "vf_coef": ("real", 0.0, math.inf, False, True),
    "max_grad_norm": ("real", 0.0, math.inf, True, True),
    "target_kl": ("real|None", 0.0, math.inf, True, True),
    "sde_sample_freq": ("int", -1, math.inf, False, True),
    "stats_window_size": ("int", 1, math.inf, False, True),
    "buffer_size": ("int", 1, math.inf, False, True),
    "learning_starts": ("int", 0, math.inf, False, True),
    "tau": ("real", 0.0, 1.0, True, False),
    "gradient_steps": ("int", -1, math.inf, False, True),
    "target_update_interval": ("int", 1, math.inf, False, True),
    "policy_delay": ("int", 1, math.inf, False, True),
    "target_policy_noise": ("real", 0.0, math.inf, False, True),
    "target_noise_clip": ("real", 0.0, math.inf, False, True),
    "target_entropy": ("real", -math.inf, math.inf, True, True),
    "normalize_advantage": ("bool", None, None, False, False),
    "use_sde": ("bool", None, None, False, False),
    "use_sde_at_warmup": ("bool", None, None, False, False),
    "optimize_memory_usage": ("bool", None, None, False, False),
}
_RANGE_NOTES = {
    "gamma": " (the discount factor)",
    "sde_sample_freq": " (-1: only at the start of each rollout)",
    "gradient_steps": " (-1: as many as environment steps; 0 would never train)",
    "n_steps": " (steps per env per update)",
}


def _range_text(key: str, algo: str = "ppo", low=None) -> str:
    """The allowed values of the algorithm argument ``key`` as a message says them."""
    kind, lo, hi, lo_open, hi_open = HYPERPARAMETER_RANGES[key]
    lo = lo if low is None else low
    if kind == "bool":
        return "true or false"
    if key == "gradient_steps":
        return "-1 or a positive integer" + _RANGE_NOTES[key]
    what = "an integer" if kind == "int" else "a finite number"
    if lo == -math.inf and hi == math.inf:
        text = what
    elif hi == math.inf:
        text = f"{what} {'>' if lo_open else '>='} {lo:g}"
    else:
        text = (f"{what} in {'(' if lo_open else '['}{lo:g}, {hi:g}"
                f"{')' if hi_open else ']'}")
    if kind == "real|None":
        text += ", or null (off)"
    if key in ("learning_rate", "clip_range"):
        text += ", or 'lin_<positive number>' (linear decay to 0)"
    if key == "ent_coef" and algo == "sac":
        text += ", or 'auto' / 'auto_<positive number>' (learned)"
    if key == "target_entropy":
        text += ", or 'auto'"
    if key == "batch_size" and low is not None:
        text += " (SB3: advantage normalization needs a batch of more than 1)"
    return text + _RANGE_NOTES.get(key, "")


def check_hyperparameter(algo: str, key: str, value, what: str, low=None):
    """``value`` of the algorithm argument ``key`` checked against
    :data:`HYPERPARAMETER_RANGES` (an integral float of an integer key becomes an int), else
    a ``ValueError`` ``"<what>; allowed: <range>"`` (``what``: e.g. ``"gamma = 1.5 is not
    allowed"``). ``low``: a tighter lower bound (PPO's ``batch_size`` > 1). Keys without a
    range come back as they are."""
    if key not in HYPERPARAMETER_RANGES:
        return value
    kind, lo, hi, lo_open, hi_open = HYPERPARAMETER_RANGES[key]
    lo = lo if low is None else low
    bad = ValueError(f"{what}; allowed: {_range_text(key, algo, low)}")
    if kind == "bool":
        if not isinstance(value, bool):
            raise bad
        return value
    if value is None and kind == "real|None":
        return value
    if isinstance(value, str):
        text = value.strip()
        ok = False
        if key in ("learning_rate", "clip_range") or (key == "ent_coef" and algo == "sac"):
            prefix = "lin_" if key != "ent_coef" else "auto_"
            if key == "ent_coef" and text == "auto":
                ok = True
            elif text.startswith(prefix):
                try:
                    x = float(text[len(prefix):])
                    ok = math.isfinite(x) and x > 0
                except ValueError:
                    ok = False
        elif key == "target_entropy":
            ok = text == "auto"
        if not ok:
            raise bad
        return value
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise bad
    if kind == "int":
        if not float(value).is_integer():
            raise bad
        value = int(value)
    if (value < lo or (lo_open and value == lo)) or (value > hi or (hi_open and value == hi)):
        raise bad
    if key == "gradient_steps" and value == 0:
        raise bad
    return value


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
    from .factory import require_training_deps

    require_training_deps(f"the {algo} algorithm")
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
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        raise ValueError(f"config file {str(path)!r} is not valid YAML ({_yaml_error(exc)}); "
                         "allowed: a YAML mapping of env ids to entries") from None
    except UnicodeDecodeError:
        raise ValueError(f"config file {str(path)!r} is not UTF-8 text; allowed: a YAML "
                         "file") from None
    if not isinstance(data, dict):
        raise ValueError(f"config file {str(path)!r} is not a mapping of env ids to entries")  # noqa: TRY004
    import envs

    for key in data:
        if key not in ("default", PROJECT_ENTRY) and key not in envs.ENV_IDS:
            raise ValueError(
                f"config file {str(path)!r} has the entry {key!r}, which is not "
                f"an env id; allowed: 'default', {PROJECT_ENTRY!r} or {list(envs.ENV_IDS)}"
            )
    proj = data.get(PROJECT_ENTRY) or {}
    if not isinstance(proj, dict) or any(
        k != "default" and k not in envs.ENV_IDS for k in proj
    ):
        raise ValueError(
            f"config file {str(path)!r}: the {PROJECT_ENTRY!r} entry must map 'default' or "
            f"env ids to project settings; allowed env ids: {list(envs.ENV_IDS)}"
        )
    return data


def _yaml_error(exc: yaml.YAMLError) -> str:
    """One line of a PyYAML error: the problem and where (``line 2, column 1``)."""
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    mark = getattr(exc, "problem_mark", None)
    where = "" if mark is None else f" at line {mark.line + 1}, column {mark.column + 1}"
    return " ".join(f"{problem}{where}".split())


def resolve_config(
    algo: str, env_id: str, path: str | pathlib.Path | None = None, overrides: dict | None = None
) -> dict:
    """The checked config entry of ``env_id`` for ``algo`` (``default`` updated by the env's
    entry, then by ``overrides``). Raises ``ValueError`` naming any unknown key."""
    check_env_id(env_id)
    data = load_config(algo, path)
    where = f"{algo} config" if path is None else f"config {str(path)!r}"
    out: dict[str, Any] = {}
    proj = data.get(PROJECT_ENTRY) or {}
    zoo_parts = [data.get("default") or {}, data.get(env_id) or {}]
    for part in zoo_parts:
        if not isinstance(part, dict):
            raise ValueError(f"{where}: an entry is not a mapping: {part!r}")  # noqa: TRY004
    parts = [_from_zoo(dict(p), where, env_id) for p in zoo_parts]
    parts += [proj.get("default") or {}, proj.get(env_id) or {}, overrides or {}]
    for part in parts:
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


def parse_policy_kwargs(text: str, where: str = "config") -> dict:
    """rl-zoo3's ``policy_kwargs`` string (``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``)
    as a dict with the activation's name (``"tanh"``), without evaluating it: only a
    ``dict(...)`` call with literal values and ``nn.<activation>`` is allowed."""
    bad = ValueError(
        f"{where}: policy_kwargs {text!r} is not allowed; allowed: a mapping, or a string "
        "'dict(key=literal, ..., activation_fn=nn.Tanh | nn.ReLU | nn.ELU | nn.LeakyReLU)'"
    )
    try:
        node = ast.parse(text.strip(), mode="eval").body
    except SyntaxError:
        raise bad from None
    if not (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == "dict"
        and not node.args
    ):
        raise bad
    out = {}
    for kw in node.keywords:
        val = kw.value
        if kw.arg is None:
            raise bad
        if (
            isinstance(val, ast.Attribute)
            and isinstance(val.value, ast.Name)
            and val.value.id in ("nn", "th.nn", "torch.nn")
            and val.attr in _NN_ACTIVATIONS
        ):
            out[kw.arg] = _NN_ACTIVATIONS[val.attr]
            continue
        if isinstance(val, ast.Call) and isinstance(val.func, ast.Name) and val.func.id == "dict":
            out[kw.arg] = parse_policy_kwargs(ast.unparse(val), where)
            continue
        try:
            out[kw.arg] = ast.literal_eval(val)
        except ValueError:
            raise bad from None
    return out


def _from_zoo(part: dict, where: str, env_id: str) -> dict:
    """One entry of zoo hyperparameters in the project's keys (see the module docstring)."""
    pk = part.get("policy_kwargs")
    if isinstance(pk, str):
        part["policy_kwargs"] = parse_policy_kwargs(pk, f"{where}, {env_id}")
    if "noise_type" in part or "noise_std" in part:
        kind = str(part.pop("noise_type", "normal")).strip()
        kinds = {"normal": "normal", "ornstein-uhlenbeck": "ornstein_uhlenbeck"}
        if kind not in kinds:
            raise ValueError(
                f"{where}, {env_id}: noise_type {kind!r} is not allowed; allowed: "
                f"{sorted(kinds)}"
            )
        part["action_noise"] = {"kind": kinds[kind], "sigma": float(part.pop("noise_std", 0.1))}
    wrappers = part.pop("env_wrapper", None)
    if wrappers is not None:
        for item in wrappers if isinstance(wrappers, list) else [wrappers]:
            name, kwargs = (item, {}) if isinstance(item, str) else (None, None)
            if isinstance(item, dict) and len(item) == 1:
                name, kwargs = next(iter(item.items()))
            if name not in _WRAPPERS or not isinstance(kwargs, dict | None):
                raise ValueError(
                    f"{where}, {env_id}: env_wrapper {item!r} is not allowed; allowed: "
                    f"{{name: {{argument: value}}}} with name in {sorted(_WRAPPERS)}"
                )
            key, arg = _WRAPPERS[name]
            extra = set(kwargs or {}) - {arg}
            if extra:
                raise ValueError(
                    f"{where}, {env_id}: env_wrapper {name} has the argument "
                    f"{sorted(extra)[0]!r}; allowed: {arg!r}"
                )
            if arg in (kwargs or {}):
                part[key] = kwargs[arg]
            elif key != "reset_options":
                part[key] = {"action_delay": 1, "observation_noise": 0.01}[key]
    return part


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
    if "eval_seed" in cfg:
        val = cfg["eval_seed"]
        if isinstance(val, float) and val.is_integer():
            val = int(val)
        if isinstance(val, bool) or not isinstance(val, int) or not 0 <= val <= 2**31 - 1:
            raise ValueError(f"{where}, {env_id}: eval_seed = {cfg['eval_seed']!r} is not "
                             "allowed; allowed: an integer in [0, 2147483647]")
        cfg["eval_seed"] = val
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
    algo_args = _algo_arguments(algo)
    for key in [k for k in cfg if k in HYPERPARAMETER_RANGES and k in algo_args]:
        low = None
        if algo == "ppo" and key == "batch_size" and cfg.get("normalize_advantage", True):
            low = 2  # SB3's assert: advantage normalization of a batch of 1 gives NaN
        cfg[key] = check_hyperparameter(
            algo, key, cfg[key], f"{where}, {env_id}: {key} = {cfg[key]!r} is not allowed",
            low=low)
    if algo == "ppo" and cfg.get("normalize_advantage", True):
        n_steps = cfg.get("n_steps", 2048)
        if n_steps * cfg["n_envs"] < 2:  # SB3's assert: `n_steps * n_envs` > 1
            raise ValueError(
                f"{where}, {env_id}: n_steps = {n_steps} x n_envs = {cfg['n_envs']} is not "
                "allowed; allowed: n_steps * n_envs > 1 (advantage normalization)")
    norm_cfg = cfg.get("normalize")
    if isinstance(norm_cfg, dict):
        for key, (lo, hi, lo_open) in (("gamma", (0.0, 1.0, True)),
                                       ("clip_obs", (0.0, math.inf, True)),
                                       ("clip_reward", (0.0, math.inf, True)),
                                       ("epsilon", (0.0, math.inf, True))):
            if key in norm_cfg:
                v = norm_cfg[key]
                if (isinstance(v, bool) or not isinstance(v, int | float)
                        or not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo)):
                    rng = f"(0, {hi:g}]" if hi != math.inf else "> 0"
                    raise ValueError(f"{where}, {env_id}: normalize.{key} = {v!r} is not "
                                     f"allowed; allowed: a finite number {rng}")
    if "action_delay" in cfg:
        from .wrappers import check_delay

        try:
            check_delay(cfg["action_delay"])
        except ValueError as exc:
            raise ValueError(f"{where}, {env_id}: {exc}") from None
    if "observation_noise" in cfg:
        from .wrappers import check_noise

        try:
            check_noise(cfg["observation_noise"])
        except ValueError as exc:
            raise ValueError(f"{where}, {env_id}: {exc}") from None
    if "warm_start" in cfg:
        from .warmstart import check_warm_start

        try:
            check_warm_start(cfg["warm_start"])
        except ValueError as exc:
            raise ValueError(f"{where}, {env_id}: {exc}") from None
    if "curriculum" in cfg:
        from .curriculum import check_curriculum

        try:
            check_curriculum(cfg["curriculum"], env_args)
        except ValueError as exc:
            raise ValueError(f"{where}, {env_id}: {exc}") from None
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
