"""The route to stable-baselines3: an adapter from the native vector env to SB3's ``VecEnv``.

SB3 (2.x) has its own vector interface (``stable_baselines3.common.vec_env.VecEnv``): ``reset()``
returns only the observations, ``step_wait()`` returns ``(obs, rewards, dones, infos)`` with
``infos`` a list of dicts, and a finished sub-env is reset *in the same step*, its last
observation in ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``
set when the episode was cut by the time limit. :class:`SB3VecEnv` gives exactly that on top
of :class:`envs.vector.RodSleeveVectorEnv` (one kernel call for all rods)::

    from envs.sb3 import make_sb3_vec_env
    venv = make_sb3_vec_env("RodSleeve/Restabilize-v0", n_envs=16, seed=0, model="modal")
    model = stable_baselines3.PPO("MlpPolicy", venv)

It follows SB3's ``VecEnv`` contract as ``DummyVecEnv`` implements it (checked side by side
in ``tests/test_sb3_adapter.py``):

- ``seed(s)`` and ``set_options(opts)`` (a dict, or one dict per env) take effect at the next
  ``reset()`` and are used once, as in SB3; ``reset_options`` given to the constructor apply
  at every ``reset()`` (under the one-shot ones). Different options per env: one full reset
  with the first env's options, then a partial reset per other group of equal options.
- ``get_attr``, ``set_attr``, ``env_method`` and ``env_is_wrapped`` honour ``indices``: one
  entry per index. The rods of the native env share one configuration, so ``set_attr`` and
  ``env_method`` on a strict subset of the envs are a ``ValueError`` (use ``DummyVecEnv``
  for per-env attributes); ``env_is_wrapped`` looks through the vector env's wrapper chain.
- A finished row is reset in the same step through the native env's public partial reset,
  ``reset(options={"reset_mask": mask})`` (Gymnasium's convention), with the constructor's
  ``reset_options`` only (as ``DummyVecEnv``'s autoresets, which pass none of
  ``set_options``' one-shot options). The native env must declare it (``PARTIAL_RESET =
  True`` on its class, as :class:`envs.vector.RodSleeveVectorEnv` does); the adapter reaches
  into no private state.

For a single env, or per-env attributes, SB3's own ``DummyVecEnv([lambda:
gymnasium.make(id)])`` serves as well (it steps the envs one by one in Python).
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from . import _kernels as kernels

__all__ = ["SB3VecEnv", "make_sb3_vec_env"]


class SB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a native :class:`envs.vector.RodSleeveVectorEnv` (``venv``: the
    vector env as ``gymnasium.make_vec`` returns it, wrappers included; ``reset_options``:
    options applied at every ``reset()``)."""

    def __init__(self, venv, reset_options: dict | None = None):
        self.venv = venv
        self.native = venv.unwrapped if hasattr(venv, "unwrapped") else venv
        if not self._partial_reset_supported():
            raise ValueError(f"{type(self.native).__name__} has no partial reset "
                             "(PARTIAL_RESET = True, reset(options={'reset_mask': mask})); "
                             "allowed: a native rodsleeve vector env")
        self.reset_options = dict(reset_options or {}) or None
        self._actions = None
        super().__init__(self.native.num_envs, self.native.single_observation_space,
                         self.native.single_action_space)

    # ------------------------------------------------------------------ seeds (SB3 contract)
    @property
    def _seed(self):
        """The seeds of the next reset as the native env takes them: None, or one per row
        (kept for subclasses written against the first version of this adapter)."""
        if all(s is None for s in self._seeds):
            return None
        rng = np.random.default_rng()
        return [int(rng.integers(0, 2**31 - 1)) if s is None else int(s) for s in self._seeds]

    @_seed.setter
    def _seed(self, value):
        if value is None:
            self._reset_seeds()
        else:
            self.seed(value)

    # ------------------------------------------------------------------ reset and step
    def _options_for_reset(self) -> list:
        base = dict(self.reset_options or {})
        return [{**base, **(o or {})} for o in self._options]

    def reset(self):
        seeds = self._seed
        per_env = self._options_for_reset()
        groups = []
        for i, o in enumerate(per_env):
            for g in groups:
                if g[0] == o:
                    g[1].append(i)
                    break
            else:
                groups.append((o, [i]))
        first_opts, _ = groups[0]
        obs, info = self.venv.reset(seed=seeds, options=first_opts or None)
        for opts, rows in groups[1:]:
            mask = np.zeros(self.num_envs, dtype=np.bool_)
            mask[rows] = True
            obs, info = self.venv.reset(options={**opts, "reset_mask": mask})
        self.reset_infos = _row_dicts(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions):
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        dones = np.asarray(term | trunc)
        infos = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            d = {key: float(info[key][i]) for key in kernels.INFO_KEYS}
            d["outcome"] = kernels.OUTCOME_NAMES[int(info["outcome"][i])]
            d["terminal_observation"] = obs[i].copy()
            d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            d["is_success"] = d["outcome"] == "success"
            infos[i] = d
        if dones.any():  # SB3 semantics: reset now (the native env would on the next step)
            obs = self._reset_rows_same_step(dones)
        return obs, np.asarray(rew, dtype=np.float32), dones, infos

    def _partial_reset_supported(self) -> bool:
        return bool(getattr(type(self.native), "PARTIAL_RESET", False))

    def _reset_rows_same_step(self, mask):
        """Reset the rows ``mask`` now (the native env's partial reset); returns the
        observations of every row."""
        obs, info = self.venv.reset(options={**(self.reset_options or {}), "reset_mask": mask})
        for i, d in zip(np.flatnonzero(mask), _row_dicts(info, self.num_envs, mask)):
            self.reset_infos[i] = d
        return obs

    def close(self):
        self.venv.close()

    # ------------------------------------------------------------------ attributes
    def _all(self, indices) -> bool:
        return sorted(set(self._get_indices(indices))) == list(range(self.num_envs))

    def get_attr(self, attr_name, indices=None):
        value = getattr(self.native, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        if not self._all(indices):
            raise ValueError(f"set_attr({attr_name!r}) on envs {list(self._get_indices(indices))}: "
                             "the native vector env's rods share one configuration; allowed: "
                             "indices=None (all envs), or use DummyVecEnv")
        setattr(self.native, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        idx = list(self._get_indices(indices))
        if not self._all(indices):
            raise ValueError(f"env_method({method_name!r}) on envs {idx}: the native vector "
                             "env's rods share one env; allowed: indices=None (all envs), or "
                             "use DummyVecEnv")
        result = getattr(self.native, method_name)(*method_args, **method_kwargs)
        return [result for _ in idx]

    def env_is_wrapped(self, wrapper_class, indices=None):
        wrapped, w = False, self.venv
        while w is not None:
            if isinstance(w, wrapper_class):
                wrapped = True
                break
            w = getattr(w, "env", None)
        return [wrapped for _ in self._get_indices(indices)]

    def get_images(self):
        return list(self.native.render() or [])


def _row_dicts(info: dict, n: int, mask=None) -> list:
    """Gymnasium's vector info (arrays with ``_key`` masks) as one dict per row (the rows of
    ``mask`` only, when given)."""
    rows = range(n) if mask is None else np.flatnonzero(mask)
    out = []
    for i in rows:
        d = {}
        for key, val in info.items():
            if key.startswith("_"):
                continue
            present = info.get("_" + key)
            if present is not None and not present[i]:
                continue
            v = val[i]
            d[key] = v.item() if hasattr(v, "item") and np.ndim(v) == 0 else v
        out.append(d)
    return out


def make_sb3_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None,
                     reset_options: dict | None = None, **kwargs):
    """An :class:`SB3VecEnv` of ``n_envs`` rods of a registered id (kwargs: the env's;
    ``reset_options``: applied at every reset)."""
    import gymnasium

    import envs  # noqa: F401  (registration)

    venv = gymnasium.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                              **kwargs)
    out = SB3VecEnv(venv, reset_options)
    out.seed(seed)
    return out
