"""Trained policies without torch: the actor's MLP in numpy, and the policies the project ships.

:func:`export_policy` writes a trained SB3 model's deterministic actor (PPO: the policy
network and the action head, actions clipped to the action space; SAC and TD3: the actor,
``tanh``-squashed and rescaled to the action space) and the ``VecNormalize`` observation
statistics to one small ``.npz``. :class:`NumpyPolicy` reads it and evaluates

.. math::

    \\hat o = \\mathrm{clip}\\big((o - \\mu) / \\sqrt{\\sigma^2 + \\epsilon}, -c, c\\big),
    \\qquad h_{k+1} = f_k(W_k h_k + b_k), \\qquad a = g(h_L)

in float32 (as torch does): the same action as ``model.predict(normalized obs,
deterministic=True)`` up to round-off (tested).

:func:`load_shipped_policy` returns the shipped policy of an env id (``training/policies/
<task>.npz``) as a callable ``obs -> action``, or None when the project ships none;
``rodsleeve demo`` runs it (through ``training.cli_demo.best_policy``).
"""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np

__all__ = [
    "FITS_KEYS",
    "SHIPPED_DIR",
    "NumpyPolicy",
    "PolicyMismatchError",
    "export_policy",
    "load_shipped_policy",
    "env_ranges",
    "model_family",
    "policy_fits_env",
    "shipped_policy_path",
    "shipped_scene",
    "trained_ranges",
]

SHIPPED_DIR = pathlib.Path(__file__).parent / "policies"
_FORMAT = 1

_ACTIVATIONS = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0, dtype=x.dtype),
    "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0))).astype(x.dtype),
    "leaky_relu": lambda x: np.where(x > 0, x, 0.01 * x).astype(x.dtype),
    "identity": lambda x: x,
}


class NumpyPolicy:
    """A deterministic MLP policy read from an exported ``.npz`` (see the module docstring).

    Call it with one observation ``(obs_dim,)`` or a batch ``(B, obs_dim)``; it returns
    float32 actions ``(act_dim,)`` or ``(B, act_dim)``. ``meta`` holds the export's
    description (env id, algorithm, training run, timesteps, results).
    """

    def __init__(self, path: str | pathlib.Path):
        self.path = pathlib.Path(path)
        with np.load(self.path, allow_pickle=False) as z:
            fmt = int(z["format"])
            if fmt != _FORMAT:
                raise ValueError(
                    f"policy file {str(self.path)!r} has format {fmt}; allowed: {_FORMAT}"
                )
            n_layers = int(z["n_layers"])
            self.weights = [z[f"W{i}"].astype(np.float32) for i in range(n_layers)]
            self.biases = [z[f"b{i}"].astype(np.float32) for i in range(n_layers)]
            self.activations = [str(a) for a in z["activations"]]
            self.obs_mean = z["obs_mean"].astype(np.float64)
            self.obs_var = z["obs_var"].astype(np.float64)
            self.normalize = bool(z["normalize"])
            self.clip_obs = float(z["clip_obs"])
            self.epsilon = float(z["epsilon"])
            self.squash = bool(z["squash"])
            self.act_low = z["act_low"].astype(np.float32)
            self.act_high = z["act_high"].astype(np.float32)
            self.meta = json.loads(str(z["meta"]))
            # policies exported before the env scaled its observations (issue 12) saw the
            # raw values: map the scaled observation back (an exact power-of-two product)
            self.raw_obs = "obs_units" not in z.files
        self.obs_scale = self._raw_obs_scale() if self.raw_obs else None
        for a in self.activations:
            if a not in _ACTIVATIONS:
                raise ValueError(
                    f"policy file {str(self.path)!r} has the activation {a!r}; "
                    f"allowed: {sorted(_ACTIVATIONS)}"
                )
        self.obs_dim = self.weights[0].shape[1]
        self.act_dim = self.weights[-1].shape[0]

    def _raw_obs_scale(self):
        """The env's observation scales for the policy's training scene (raw-obs files)."""
        from envs.base import observation_scales

        from .factory import env_slug

        kw = dict((self.meta.get("config") or {}).get("env_kwargs") or {})
        keys = ("max_load_rate", "max_tilt_rate", "reward_horizon")
        return observation_scales(env_slug(self.meta.get("env_id", "")),
                                  **{k: kw[k] for k in keys if k in kw})

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """VecNormalize's observation normalization (float64, then float32)."""
        o = np.asarray(obs, dtype=np.float64)
        if self.obs_scale is not None:
            o = o * self.obs_scale
        if self.normalize:
            o = np.clip(
                (o - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon),
                -self.clip_obs,
                self.clip_obs,
            )
        return o.astype(np.float32)

    def __call__(self, obs) -> np.ndarray:
        x = self.normalize_obs(obs)
        single = x.ndim == 1
        if single:
            x = x[None, :]
        if x.shape[1] != self.obs_dim:
            raise ValueError(f"observation has {x.shape[1]} entries; allowed: {self.obs_dim}")
        for W, b, act in zip(self.weights, self.biases, self.activations):
            x = _ACTIVATIONS[act](x @ W.T + b)
        if self.squash:  # SAC/TD3: tanh output in [-1, 1], rescaled to the space
            x = self.act_low + 0.5 * (np.tanh(x) + 1.0) * (self.act_high - self.act_low)
        else:  # PPO: the Gaussian's mean, clipped to the space (SB3's predict)
            x = np.clip(x, self.act_low, self.act_high)
        x = x.astype(np.float32)
        return x[0] if single else x

    @property
    def n_bytes(self) -> int:
        return self.path.stat().st_size


def _sequential_layers(seq, torch_nn):
    """(W, b, activation) triples of a torch ``Sequential`` of Linear and activation layers."""
    names = {
        torch_nn.Tanh: "tanh",
        torch_nn.ReLU: "relu",
        torch_nn.ELU: "elu",
        torch_nn.LeakyReLU: "leaky_relu",
    }
    layers = []
    for mod in seq:
        if isinstance(mod, torch_nn.Linear):
            layers.append(
                [mod.weight.detach().cpu().numpy(), mod.bias.detach().cpu().numpy(), "identity"]
            )
        elif type(mod) in names:
            if not layers or layers[-1][2] != "identity":
                raise ValueError(f"cannot export {seq}: an activation without a Linear layer")
            layers[-1][2] = names[type(mod)]
        elif isinstance(mod, torch_nn.Flatten | torch_nn.Identity):
            continue
        else:
            raise ValueError(
                f"cannot export the layer {mod!r}; allowed: Linear, Tanh, ReLU, ELU, LeakyReLU"
            )
    return layers


def actor_layers(model) -> tuple[list, bool]:
    """``(layers, squash)`` of the deterministic actor of a PPO, SAC or TD3 model."""
    from stable_baselines3 import PPO, SAC, TD3
    from torch import nn

    pol = model.policy
    if isinstance(model, PPO):
        if getattr(pol, "squash_output", False) or pol.use_sde:
            raise ValueError("cannot export a PPO policy with gSDE or squashed output")
        layers = _sequential_layers(pol.mlp_extractor.policy_net, nn)
        layers += _sequential_layers([pol.action_net], nn)
        return layers, False
    if isinstance(model, SAC):
        actor = pol.actor
        if actor.use_sde:
            raise ValueError("cannot export a SAC policy with gSDE")
        return _sequential_layers(actor.latent_pi, nn) + _sequential_layers([actor.mu], nn), True
    if isinstance(model, TD3):
        seq = list(pol.actor.mu)
        if not isinstance(seq[-1], nn.Tanh):
            raise ValueError("cannot export a TD3 actor that does not end in Tanh")  # noqa: TRY004
        return _sequential_layers(seq[:-1], nn), True
    raise ValueError(f"cannot export a {type(model).__name__} model; allowed: PPO, SAC, TD3")


def export_policy(model, vecnormalize, path: str | pathlib.Path, meta: dict | None = None):
    """Write ``model``'s deterministic actor and ``vecnormalize``'s observation statistics
    (None: no normalization) to ``path`` (.npz). Returns the path."""
    layers, squash = actor_layers(model)
    space = model.action_space
    arrays = {
        "format": np.array(_FORMAT),
        "n_layers": np.array(len(layers)),
        "activations": np.array([act for _, _, act in layers]),
        "squash": np.array(squash),
        "act_low": np.asarray(space.low, np.float32),
        "act_high": np.asarray(space.high, np.float32),
        "meta": np.array(json.dumps(meta or {})),
        "obs_units": np.array("scaled"),  # the env's scaled observations (issue 12)
    }
    for i, (W, b, _) in enumerate(layers):
        arrays[f"W{i}"] = W.astype(np.float32)
        arrays[f"b{i}"] = b.astype(np.float32)
    obs_dim = layers[0][0].shape[1]
    if vecnormalize is not None and vecnormalize.norm_obs:
        arrays.update(
            normalize=np.array(True),
            obs_mean=np.asarray(vecnormalize.obs_rms.mean, np.float64),
            obs_var=np.asarray(vecnormalize.obs_rms.var, np.float64),
            clip_obs=np.array(float(vecnormalize.clip_obs)),
            epsilon=np.array(float(vecnormalize.epsilon)),
        )
    else:
        arrays.update(
            normalize=np.array(False),
            obs_mean=np.zeros(obs_dim),
            obs_var=np.ones(obs_dim),
            clip_obs=np.array(np.inf),
            epsilon=np.array(0.0),
        )
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **arrays)
    return path


def shipped_policy_path(env_id: str) -> pathlib.Path:
    """Where the shipped policy of ``env_id`` lives (``training/policies/<task>.npz``)."""
    from .factory import env_slug

    return SHIPPED_DIR / f"{env_slug(env_id)}.npz"


def _span(value, default) -> tuple[float, float]:
    """``(lo, hi)`` of a scalar or a pair (``default`` when None)."""
    value = default if value is None else value
    if np.ndim(value) == 0:
        return float(value), float(value)
    return float(value[0]), float(value[1])


def _reset_options_of(env) -> dict:
    """The reset options an env resets with by default (those of a
    :class:`training.wrappers.ResetOptions` in its wrapper chain), else ``{}``."""
    e = env
    while e is not None:
        opts = getattr(e, "options", None)
        if isinstance(opts, dict):
            return dict(opts)
        e = getattr(e, "env", None)
    return {}


def trained_ranges(meta: dict, task: str, alpha_max: float) -> dict:
    """The scene ranges a policy was trained on, from its export's ``meta``: ``{name: (lo,
    hi)}`` for ``alpha`` (the per-episode tilt, rad), ``tilt`` (Tilt: the range the agent
    may steer in, rad), ``damping``, ``reference_period`` [T0], ``reference_amplitude``,
    ``action_delay`` [control steps], the fixed ``q``, ``lhat``, ``dt``, ``max_load_rate``,
    ``load_margin``, Tilt's ``max_tilt_rate`` and (no load control) ``load_ramp_time`` (lo
    = hi), and ``obs_scale`` (the observation scales, a pair of equal tuples). Defaults are the env's
    (``alpha``: 20 deg, or 0.75 alpha_max(q) where alpha_max(q) < 20 deg; Tilt: alpha_max(q)
    + 3 deg, tilt range (alpha - 10 deg, alpha))."""
    cfg = meta.get("config") or {}
    kw = dict(cfg.get("env_kwargs") or {})
    opts = dict(cfg.get("reset_options") or {})
    if task == "tilt":
        default_alpha = alpha_max + math.radians(3.0)
    else:
        default_alpha = math.radians(20.0) if alpha_max > math.radians(20.0) else 0.75 * alpha_max
    alpha = float(kw.get("alpha", default_alpha))
    out = {key: _span(kw.get(key), d) for key, d in
           (("q", 0.3), ("lhat", 0.5), ("dt", 0.05), ("max_load_rate", 1.0),
            ("load_margin", 0.25))}
    # the action latency: the config's (a wrapper's drawn range) or the env's own argument
    out["action_delay"] = _span(cfg.get("action_delay", kw.get("action_delay")), 0)
    out["obs_scale"] = _obs_scale_key(task, kw)
    out["alpha"] = _span(opts.get("alpha", kw.get("alpha_range")), alpha)
    out["damping"] = _span(opts.get("damping"), kw.get("damping", 0.05))
    out["reference_period"] = _span(
        opts.get("reference_period", kw.get("reference_period")), 20.0
    )
    out["reference_amplitude"] = _span(
        opts.get("reference_amplitude", kw.get("reference_amplitude")), 0.6
    )
    if task == "tilt":
        from dynamics.quasistatic import ALPHA_MIN

        lo, hi = _span(kw.get("tilt_range"), None) if kw.get("tilt_range") is not None else (
            alpha - math.radians(10.0), alpha)
        out["tilt"] = (max(lo, ALPHA_MIN), max(hi, out["alpha"][1]))
        # the tilt action's scale (Tilt's max_load_rate); the load ramp without load control
        out["max_tilt_rate"] = _span(kw.get("max_tilt_rate"), math.radians(10.0))
        if not kw.get("control_load", True):
            out["load_ramp_time"] = _span(kw.get("load_ramp_time"), 20.0)
    return out


def _obs_scale_key(task, kw) -> tuple:
    """The observation scales (:func:`envs.base.observation_scales`) of the env arguments
    ``kw``, as a pair of equal tuples: the policy reads observations divided by them (they
    follow ``max_load_rate``, ``max_tilt_rate`` and ``reward_horizon``)."""
    from envs.base import observation_scales

    keys = ("max_load_rate", "max_tilt_rate", "reward_horizon")
    sc = tuple(float(x) for x in observation_scales(
        task, **{k: kw[k] for k in keys if kw.get(k) is not None}))
    return sc, sc


def env_ranges(env, options: dict | None = None) -> dict:
    """The same ranges (:func:`trained_ranges`) of an env: its config, with the reset
    ``options`` it resets with (``options``, else those of a ``ResetOptions`` wrapper)."""
    cfg = env.unwrapped.config
    opts = _reset_options_of(env) if options is None else dict(options)
    out = {key: (float(getattr(cfg, key)),) * 2
           for key in ("q", "lhat", "dt", "max_load_rate", "load_margin")}
    out["action_delay"] = (float(cfg.action_delay),) * 2
    sc = tuple(float(x) for x in cfg.obs_scale)
    out["obs_scale"] = (sc, sc)
    out["alpha"] = _span(opts.get("alpha"), tuple(cfg.alpha_range))
    out["damping"] = _span(opts.get("damping"), cfg.damping)
    out["reference_period"] = _span(opts.get("reference_period"), tuple(cfg.reference_period))
    out["reference_amplitude"] = _span(
        opts.get("reference_amplitude"), tuple(cfg.reference_amplitude)
    )
    if cfg.task == "tilt":
        out["tilt"] = (float(cfg.tilt_lo), float(cfg.tilt_hi))
        out["max_tilt_rate"] = (float(cfg.max_tilt_rate),) * 2
        if not cfg.control_load:
            out["load_ramp_time"] = (float(cfg.load_ramp_time),) * 2
    return out


_RANGE_UNITS = {"alpha": "rad", "tilt": "rad", "reference_period": "T0", "lhat": "lbar",
                "dt": "T0", "max_load_rate": "1/T0", "max_tilt_rate": "rad/T0",
                "load_ramp_time": "T0", "action_delay": "control steps"}
_RANGE_NAMES = {"alpha": "tilt", "tilt": "tilt range", "damping": "damping",
                "reference_period": "reference period", "reference_amplitude":
                "reference amplitude"}


#: The quantities :func:`policy_fits_env` compares, in order (Track adds the reference
#: period and amplitude): the env arguments that change the dynamics, the action's meaning
#: or the observation's scale. Not compared: the fidelity settings of the modal family
#: (``n_modes``, ``modes_tol``, ``time_tol``, ``tolerance``, ``validity_tol``: the reference
#: model is accepted), the reward (``reward_weights``, ``deviation_scale``), the success and
#: failure tests (``straight_tol``, ``settle_tol``, ``hold_time``, ``tilt_tol``,
#: ``jump_dwell``) and ``observation_noise`` (a robustness condition, not a scene).
FITS_KEYS = ("q", "lhat", "dt", "max_load_rate", "max_tilt_rate", "load_ramp_time",
             "load_margin", "action_delay", "obs_scale", "alpha", "tilt", "damping")

#: Models a policy may move between: the modal model and the reference (the converged end of
#: the same modal family: the same equations, more modes, finer substeps) are one family; the
#: quasistatic model (no inertia: no axial vibration to shape) and the adaptive ``auto`` model
#: (quasistatic while that is valid, dynamic otherwise: its dynamic observations and its
#: state change with the switch) are each their own.
_MODEL_FAMILIES = {"modal": "modal", "reference": "modal", "quasistatic": "quasistatic",
                   "auto": "auto"}
_MODEL_MISMATCH_WHY = {
    "auto": " (adaptive: quasistatic while that is valid, dynamic otherwise; a different "
            "model from the fixed modal one: build the env with model='modal' or retrain "
            "on auto)",
    "quasistatic": " (no inertia: the trained schedule's speed limit does not exist there)",
}


def model_family(model: str) -> str:
    """The family of a model name (``modal`` and ``reference`` are one; ``quasistatic`` and
    ``auto`` each their own): a policy fits an env of its training model's family only."""
    if model not in _MODEL_FAMILIES:
        raise ValueError(f"model = {model!r} is not allowed; allowed: {sorted(_MODEL_FAMILIES)}")
    return _MODEL_FAMILIES[model]


def policy_fits_env(policy: NumpyPolicy, env, options: dict | None = None) -> tuple[bool, str]:
    """``(fits, reason)``: whether ``env`` (reset with ``options``, else with the options of
    its ``ResetOptions`` wrapper) is a scene the policy was trained for: the same task, a
    model of its training model's family (:func:`model_family`: ``modal`` and ``reference``
    are one; a policy trained on the modal model is not valid on the quasistatic one, whose
    speed limit it does not know, nor on the adaptive ``auto`` one, a different model),
    the same ``q``, ``lhat``, ``dt``, ``max_load_rate``, ``load_margin``, number of
    actions, Tilt's ``max_tilt_rate`` (the tilt action's scale) and, without load control,
    ``load_ramp_time``, the same observation scales (``reward_horizon`` sets the time's), an
    action delay inside the trained one, and every range the env draws from (tilt, Tilt's
    steering range, damping, Track's reference period and amplitude; :func:`env_ranges`)
    inside the trained one (:func:`trained_ranges`); :data:`FITS_KEYS` lists what is
    compared and what is not. The reason names the first quantity outside, with both
    ranges."""
    cfg = env.unwrapped.config
    meta = policy.meta
    kw = dict((meta.get("config") or {}).get("env_kwargs") or {})
    from .factory import env_slug

    if env_slug(meta.get("env_id", "")) != cfg.task:
        return False, f"trained on {meta.get('env_id')!r}, not the {cfg.task} task"
    trained_model = str(kw.get("model", "modal"))
    if model_family(trained_model) != model_family(cfg.model_kind):
        return False, (
            f"trained on the {trained_model} model, the env uses the {cfg.model_kind} model"
            + _MODEL_MISMATCH_WHY.get(cfg.model_kind, "")
        )
    if cfg.action_dim != policy.act_dim:
        return False, (
            f"the policy gives {policy.act_dim} actions, the env takes "
            f"{cfg.action_dim} (control_load = {cfg.control_load})"
        )
    trained = trained_ranges(meta, cfg.task, cfg.alpha_max)
    have = env_ranges(env, options)
    keys = list(FITS_KEYS)
    if cfg.task == "track":
        keys += ["reference_period", "reference_amplitude"]
    for key in keys:
        if key not in trained or key not in have:
            continue
        if key == "obs_scale":  # the scales the observations are divided by
            if trained[key][0] != have[key][0]:
                horizon = getattr(cfg, "reward_horizon", None)
                return False, (
                    "the env scales its observations differently from the training scene "
                    f"(reward_horizon = {horizon:g} T0 gives the time scale "
                    f"{have[key][0][-1]:g}, trained {trained[key][0][-1]:g})"
                    if trained[key][0][:-1] == have[key][0][:-1] else
                    "the env scales its observations differently from the training scene")
            continue
        (tlo, thi), (elo, ehi) = trained[key], have[key]
        tol = 1e-9 * max(1.0, abs(thi))
        if elo >= tlo - tol and ehi <= thi + tol:
            continue
        unit = " " + _RANGE_UNITS[key] if key in _RANGE_UNITS else ""
        name = _RANGE_NAMES.get(key, key)
        if tlo == thi and elo == ehi:
            return False, f"trained at {name} = {tlo:.6g}{unit}, the env has {elo:.6g}{unit}"
        return False, (
            f"{name} outside the trained range: trained [{tlo:.6g}, {thi:.6g}]{unit}, "
            f"the env draws [{elo:.6g}, {ehi:.6g}]{unit}"
        )
    return True, "fits"


def shipped_scene(env_id: str) -> dict | None:
    """The nominal env arguments of the shipped policy of ``env_id`` (its training
    ``env_kwargs`` with the randomization ranges replaced by their midpoints and without
    the reward weights), so that a caller can build an env the policy fits: e.g.
    ``gymnasium.make(env_id, **shipped_scene(env_id))``. None when none is shipped."""
    from .factory import env_slug

    path = shipped_policy_path(env_id)
    if not path.is_file():
        return None
    kw = dict((NumpyPolicy(path).meta.get("config") or {}).get("env_kwargs") or {})
    kw.pop("reward_weights", None)
    kw.setdefault("model", "modal")  # the trained model (the exports' default), explicitly
    if "alpha" in kw and "tilt_range" not in kw and env_slug(env_id) == "tilt":
        # the trained tilt range: the env's default (alpha - 10 deg, alpha) at the trained alpha
        kw["tilt_range"] = [float(kw["alpha"]) - math.radians(10.0), float(kw["alpha"])]
    rng = kw.pop("alpha_range", None)
    if rng is not None:
        kw["alpha"] = 0.5 * (float(rng[0]) + float(rng[1]))
    for key in ("reference_period", "reference_amplitude"):
        if key in kw and np.ndim(kw[key]):
            kw[key] = 0.5 * (float(kw[key][0]) + float(kw[key][1]))
    return kw


class PolicyMismatchError(ValueError):
    """A policy was asked for a scene outside its trained ranges; ``reason`` says which."""

    def __init__(self, env_id: str, reason: str):
        super().__init__(f"the shipped {env_id} policy does not fit this env: {reason}")
        self.reason = reason


def load_shipped_policy(env_id: str, env=None, strict: bool = False, options: dict | None = None):
    """The shipped trained policy of ``env_id`` as a callable ``obs -> action`` (a
    :class:`NumpyPolicy`; no torch needed), or None when the project ships none. With ``env``
    given (and its reset ``options``), a policy for a scene outside its trained ranges
    (:func:`policy_fits_env`) is refused: ``strict`` raises :class:`PolicyMismatchError`
    (a ``ValueError``) with the reason; otherwise a ``UserWarning`` gives the reason and None
    is returned (so that a caller can fall back to a scripted policy)."""
    path = shipped_policy_path(env_id)
    if not path.is_file():
        return None
    policy = NumpyPolicy(path)
    if env is not None:
        fits, reason = policy_fits_env(policy, env, options)
        if not fits:
            if strict:
                raise PolicyMismatchError(env_id, reason)
            import warnings

            warnings.warn(
                f"the shipped {env_id} policy is not used: {reason}", UserWarning, stacklevel=2
            )
            return None
    return policy
