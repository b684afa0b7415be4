"""Native vector environments: every rod of the batch stepped by one compiled kernel call.

``gymnasium.make_vec(id, num_envs=B, vectorization_mode="vector_entry_point", **kwargs)``
creates them (the kwargs are the single env's). Semantics are Gymnasium 1.x's
``AutoresetMode.NEXT_STEP``: the step on which a sub-env terminates or is truncated returns
its last observation, reward and info; on the next call of ``step`` that sub-env is reset
(its action ignored) and returns the first observation of the new episode with reward 0 and
``terminated = truncated = False``. Truncation at ``max_episode_steps`` (from the
registration) is done here, since no ``TimeLimit`` wrapper applies to a vector env.

Seeding: ``reset(seed=s)`` gives sub-env ``i`` the generator of a single env reset with
seed ``s + i`` (as ``SyncVectorEnv`` does), and each sub-env draws its scenes from its own
generator, in the single env's order: a vector env and ``B`` single envs stepped with the
same actions give the same observations, rewards and flags, bit for bit (tested).

``info`` holds one array per entry of the single env's info (``reward_<term>``, ``t``, ...,
shape (B,)), ``outcome`` as an int array (names in :data:`envs._kernels.OUTCOME_NAMES`) and
``_<key>`` masks all True (every sub-env reports every key).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from dynamics.validation import check_int

from . import _kernels as kernels
from .base import EnvConfig, check_action

__all__ = ["RodSleeveVectorEnv", "RestabilizeVectorEnv", "TiltVectorEnv", "TrackVectorEnv"]

#: Batches of at least this many rods step in numba's parallel loop; smaller ones in one
#: thread, where waking the worker threads costs more than it saves (measured on 2 cores,
#: Restabilize: 1 to 16 quasistatic rods 1.2-1.5x faster in one thread, 64 rods 1.35x
#: slower; the modal model breaks even near 16). Both loops run the same step kernel.
_PARALLEL_FROM = 16


class RodSleeveVectorEnv(VectorEnv):
    """A batch of ``num_envs`` rods of one task; arguments as the single env's."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20,
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    task = "restabilize"

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None,
                 render_mode: str | None = None, **kwargs):
        self.num_envs = check_int("num_envs", num_envs, 1, 1 << 20)
        self.max_episode_steps = (None if max_episode_steps is None else
                                  check_int("max_episode_steps", max_episode_steps, 1))
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r} is not allowed; allowed: None or "
                             "'rgb_array'")
        self.render_mode = render_mode
        self.config = cfg = EnvConfig(self.task, **kwargs)
        obs_space, act_space = cfg.spaces()
        self.single_observation_space = obs_space
        self.single_action_space = act_space
        self.observation_space = batch_space(obs_space, self.num_envs)
        self.action_space = batch_space(act_space, self.num_envs)
        B = self.num_envs
        self._cfg = np.tile(cfg.cfg_template, (B, 1))
        self._est = np.zeros((B, cfg.n_est))
        self._obs = np.zeros((B, kernels.NO), dtype=np.float32)
        self._info = np.zeros((B, kernels.NI))
        self._act = np.zeros((B, 2))
        self._outcome = np.zeros(B, dtype=np.int64)
        self._steps = np.zeros(B, dtype=np.int64)
        self._autoreset = np.zeros(B, dtype=np.bool_)
        self._skip = np.zeros(B, dtype=np.bool_)
        self._tab = cfg.table.tab
        self._bounds = cfg.bounds
        if cfg.dynamic:
            self._margs = cfg.model_arrays()
            self._work = np.zeros((B, cfg.work_size))
        self._rngs = None
        self._options = None
        self._randomized = (cfg.alpha_range[0] != cfg.alpha_range[1]
                            or cfg.reference_period[0] != cfg.reference_period[1]
                            or cfg.reference_amplitude[0] != cfg.reference_amplitude[1])
        self._draws = np.zeros((B, max(cfg.n_draws, 1)))
        self._delay = np.zeros((B, cfg.action_delay, 2)) if cfg.action_delay else None
        self._delay_slot = 0
        self._noisy = bool(cfg.observation_noise.any())
        self._renderer = None

    # ------------------------------------------------------------------ seeding and scenes
    def _seed(self, seed):
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (1 << 31))
        if isinstance(seed, (list, tuple, np.ndarray)):
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed has {len(seeds)} entries; allowed: an int or "
                                 f"{self.num_envs} ints")
        else:
            seeds = [int(seed) + i for i in range(self.num_envs)]
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._np_random, self._np_random_seed = seeding.np_random(seeds[0])

    def _reset_rows(self, mask: np.ndarray):
        """Reset the sub-envs with ``mask`` (new scenes from their generators, then one
        batched kernel call). Scenes are drawn in Python only for those rows, and only when
        a range is randomized or reset options were given."""
        cfg = self.config
        rows = np.flatnonzero(mask)
        parallel = rows.size >= _PARALLEL_FROM
        if not self._options:  # the fast path: draws in Python, the scene in the kernel
            if cfg.n_draws:
                for i in rows:  # one draw per new episode, from the sub-env's generator
                    self._draws[i] = self._rngs[i].random(cfg.n_draws)
            self._tab = cfg.table.tab
            reset = kernels.reset_drawn_parallel if parallel else kernels.reset_drawn_serial
            reset(mask, cfg.cfg_template, cfg.scene_goals, self._draws, self._cfg, self._est,
                  self._tab, self._bounds, self._obs, self._info, self._outcome)
        else:
            self._cfg[rows] = cfg.cfg_template
            for i in rows:  # one draw per new episode (not per step)
                scene = cfg.draw_scene(self._rngs[i], self._options)
                cfg.apply_scene(self._cfg[i], scene)
            if cfg.table.tab is not self._tab:  # the table grew to cover a new tilt
                self._tab = cfg.table.tab
                for i in range(self.num_envs):
                    cfg._write_table_grid(self._cfg[i])
            reset = kernels.reset_rows_parallel if parallel else kernels.reset_rows_serial
            reset(mask, self._cfg, self._est, self._tab, self._bounds, self._obs, self._info,
                  self._outcome)
        bad = mask & (self._outcome != 0)
        if bad.any():  # not reached: EnvConfig refuses scenes without a goal
            raise RuntimeError("a drawn scene has no goal")
        self._steps[mask] = 0
        if self._delay is not None:
            self._delay[mask] = 0.0
        if self._noisy:
            for i in rows:
                self._add_noise(i)

    def _add_noise(self, i):
        """Observation noise of sub-env ``i`` from its own generator (as the single env)."""
        cfg = self.config
        noise = self._rngs[i].normal(0.0, 1.0, kernels.NO) * cfg.observation_noise
        self._obs[i] = np.clip(self._obs[i] + noise, cfg.obs_low, cfg.obs_high)

    # ------------------------------------------------------------------ API
    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        if seed is not None or self._rngs is None:
            self._seed(seed)
        self._options = None if options is None else dict(options)
        if self._options:
            self.config.draw_scene(np.random.default_rng(0), self._options)  # validate
        mask = np.ones(self.num_envs, dtype=np.bool_)
        self._reset_rows(mask)
        self._autoreset[:] = False
        return self._obs.copy(), self._infos(reset=True)

    def step(self, actions):
        if self._rngs is None:
            raise RuntimeError("step() called before reset(); call reset() first")
        dim = self.config.action_dim
        a = check_action(actions, (self.num_envs, dim))
        self._act[:, :dim] = a
        ar = self._autoreset
        if ar.any():
            self._reset_rows(ar)
        self._skip[:] = ar
        if self._delay is not None:  # apply the actions given action_delay steps ago
            slot = self._delay_slot
            given = self._act.copy()
            self._act[:] = self._delay[:, slot]
            self._delay[:, slot] = given
            self._delay[ar, slot] = 0.0  # an autoreset step's action is ignored
            self._delay_slot = (slot + 1) % self.config.action_delay
        if self.config.adaptive:
            parallel = self.num_envs >= _PARALLEL_FROM
            step = kernels.step_auto_batch if parallel else kernels.step_auto_rows
            step(self._act, self._cfg, self._est, self._tab, self._bounds, *self._margs,
                 self.config.projection, self._work, self._obs, self._info, self._outcome,
                 self._skip)
        elif self.config.dynamic:
            parallel = self.num_envs >= _PARALLEL_FROM
            step = kernels.step_dyn_batch if parallel else kernels.step_dyn_rows
            step(self._act, self._cfg, self._est, self._tab, self._bounds,
                             *self._margs, self._work, self._obs, self._info, self._outcome,
                             self._skip)
        else:
            parallel = self.num_envs >= _PARALLEL_FROM
            step = kernels.step_qs_batch if parallel else kernels.step_qs_rows
            step(self._act, self._cfg, self._est, self._tab, self._bounds,
                            self._obs, self._info, self._outcome, self._skip)
        self._steps += 1
        terminated = self._outcome != kernels.OUTCOME_RUNNING
        if self.max_episode_steps is not None:
            truncated = (self._steps >= self.max_episode_steps) & ~terminated
        else:
            truncated = np.zeros(self.num_envs, dtype=np.bool_)
        rewards = self._info[:, kernels.I_REWARD].copy()
        rewards[ar] = 0.0
        terminated[ar] = False
        truncated[ar] = False
        self._steps[ar] = 0
        self._outcome[ar] = 0
        self._autoreset = terminated | truncated
        if self._noisy:
            for i in np.flatnonzero(~ar):
                self._add_noise(i)
        infos = self._infos(reset=False, fresh=ar)
        infos["outcome"][truncated] = kernels.OUTCOME_TRUNCATED
        return self._obs.copy(), rewards, terminated, truncated, infos

    def _infos(self, reset: bool, fresh=None) -> dict:
        columns = self._info.T.copy()  # one copy; each key a contiguous row of it
        info = dict(zip(kernels.INFO_KEYS, columns))
        out = self._outcome.copy()
        info["outcome"] = out
        if reset or fresh is not None and fresh.any():
            info["p_goal"] = self._cfg[:, kernels.C_P_GOAL].copy()
        every = np.ones(self.num_envs, dtype=np.bool_)  # every env has every key
        for key in list(info):
            info["_" + key] = every
        return info

    def render(self):
        if self.render_mode is None:
            return None
        from .rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.config)
        return tuple(self._renderer.draw(self._cfg[i], self._est[i], self._info[i])
                     for i in range(self.num_envs))

    def close_extras(self, **kwargs):
        self._renderer = None


class RestabilizeVectorEnv(RodSleeveVectorEnv):
    """Native vector version of :class:`envs.restabilize.RestabilizeEnv`."""

    task = "restabilize"


class TiltVectorEnv(RodSleeveVectorEnv):
    """Native vector version of :class:`envs.tilt.TiltEnv`."""

    task = "tilt"


class TrackVectorEnv(RodSleeveVectorEnv):
    """Native vector version of :class:`envs.track.TrackEnv`."""

    task = "track"
