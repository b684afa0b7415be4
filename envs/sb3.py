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

The alternative for a single env is SB3's own ``DummyVecEnv([lambda: gymnasium.make(id)])``
(SB3 wraps Gymnasium envs directly), which steps the envs one by one in Python.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from . import _kernels as K

__all__ = ["SB3VecEnv", "make_sb3_vec_env"]


class SB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a native :class:`envs.vector.RodSleeveVectorEnv`."""

    def __init__(self, venv):
        self.venv = venv.unwrapped if hasattr(venv, "unwrapped") else venv
        super().__init__(self.venv.num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._actions = None
        self._seed = None
        self._info_keys = K.INFO_KEYS

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions):
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)

    def step_wait(self):
        v = self.venv
        obs, rew, term, trunc, info = v.step(self._actions)
        dones = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        if dones.any():
            rows = np.flatnonzero(dones)
            for i in rows:
                d = {key: float(info[key][i]) for key in self._info_keys}
                d["outcome"] = K.OUTCOME_NAMES[int(info["outcome"][i])]
                d["terminal_observation"] = obs[i].copy()
                d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                d["is_success"] = d["outcome"] == "success"
                infos[i] = d
            # SB3 semantics: reset now (the native env would reset on the next step)
            v._reset_rows(dones)
            v._autoreset[:] = False
            obs = v._obs.copy()
        return obs, rew.astype(np.float32), dones, infos

    def close(self):
        self.venv.close()

    def seed(self, seed=None):
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [getattr(self.venv, method_name)(*args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._indices(indices)]

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices

    def get_images(self):
        return list(self.venv.render() or [])


def make_sb3_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, **kwargs):
    """An :class:`SB3VecEnv` of ``n_envs`` rods of a registered id (kwargs: the env's)."""
    import gymnasium

    import envs  # noqa: F401  (registration)

    venv = gymnasium.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                              **kwargs)
    out = SB3VecEnv(venv)
    out.seed(seed)
    return out
