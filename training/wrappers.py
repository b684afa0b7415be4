"""Gymnasium wrappers of the RodSleeve envs for training and evaluation: per-episode reset
options, action latency and sensor noise.

- :class:`ResetOptions`: resets with fixed ``options`` when the caller gives none (the
  per-episode scene ranges of a config, e.g. ``{"damping": [0.04, 0.06]}``). rl-zoo3 uses it
  through the config's ``env_wrapper`` entry.
- :class:`ActionDelay`: the action applied at step ``k`` is the one the agent chose at step
  ``k - d`` (``d`` control steps of latency, ``d * dt`` T0); the first ``d`` steps of an
  episode apply the zero action (Restabilize: hold the load; Tilt: hold the tilt; Track: hold
  the load). ``d`` is fixed, or drawn per episode from ``{lo, ..., hi}``.
- :class:`ObservationNoise`: Gaussian noise of standard deviation ``std`` [lbar] on the
  measured positions (``l_in``, ``u1``, ``u2``: :data:`NOISY_OBS`); the other entries (load,
  tilt, rates, model quantities) are exact. The envs scale their observations (``obs = raw /
  scale``, ``envs.base.observation_scales``: 1 for ``l_in``, 1/4 for ``u1``, ``u2``), so the
  noise added to an observed entry is ``std / scale``: ``std`` in lbar on the raw value.

The envs have the same two things as options (``action_delay=d``, a fixed delay with a
zero-filled queue, as :class:`ActionDelay`; ``observation_noise``, one std per entry in
observation units: :func:`position_noise` gives the one equal to ``std`` lbar on the
positions). The project's evaluation and training use the env options wherever they are
equivalent (a fixed delay; noise); the wrappers remain for what the options cannot do: a
delay drawn per episode from ``(lo, hi)`` (the robust training configs' ``[0, 1]``), and
rl-zoo3's ``env_wrapper`` entries. The env's noise comes from the env's own seeded generator
(the wrapper's from its own), so the two agree in distribution, not draw for draw.

Seeding: each wrapper owns a generator seeded at ``reset(seed=s)`` with ``(s, tag)`` (tag:
:data:`DELAY_TAG`, :data:`NOISE_TAG`), so the delays and noise of an episode follow from its
seed alone and do not change the env's own scene draws; a reset without a seed continues the
generator. :class:`BatchDelayNoise` does the same for the rows of a native vector env (row
``i`` reset with seed ``s_i`` is exactly the single wrapped env reset with ``s_i``, tested):
the evaluation's rollouts use it.
"""

from __future__ import annotations

import collections

import gymnasium
import numpy as np

__all__ = [
    "DELAY_TAG",
    "NOISE_TAG",
    "NOISY_OBS",
    "ActionDelay",
    "BatchDelayNoise",
    "ObservationNoise",
    "ResetOptions",
    "check_delay",
    "check_noise",
    "position_noise",
    "sb3_delay_noise",
    "with_env_delay_noise",
]

#: Observation entries that observation noise perturbs (positions in lbar).
NOISY_OBS = ("l_in", "u1", "u2")


def _noisy_idx(entries=NOISY_OBS):
    from envs.base import OBS_NAMES

    bad = [n for n in entries if n not in OBS_NAMES]
    if bad or not entries:
        raise ValueError(
            f"observation noise entries {list(entries)!r} are not allowed; allowed: a non-empty "
            f"list of {list(OBS_NAMES)}"
        )
    return np.array([OBS_NAMES.index(n) for n in entries])

DELAY_TAG = 0xDE1A
NOISE_TAG = 0x0153


def check_delay(delay) -> tuple[int, int]:
    """``(lo, hi)`` control steps of an action delay (an int or a pair of ints in [0, 100]);
    a ``ValueError`` naming ``action_delay`` otherwise."""
    vals = [delay] if np.ndim(delay) == 0 else list(delay)
    ok = len(vals) in (1, 2) and all(
        isinstance(v, int | np.integer) and not isinstance(v, bool) and 0 <= v <= 100
        for v in vals
    )
    if ok and len(vals) == 2 and vals[0] > vals[1]:
        ok = False
    if not ok:
        raise ValueError(
            f"action_delay = {delay!r} is not allowed; allowed: an int in [0, 100] control "
            "steps, or a pair (lo, hi) of such ints with lo <= hi"
        )
    return int(vals[0]), int(vals[-1])


def check_noise(std) -> float:
    """``std`` [lbar] of the observation noise, a finite number in [0, 1]."""
    try:
        val = float(std)
    except (TypeError, ValueError):
        val = float("nan")
    if isinstance(std, bool) or not (0.0 <= val <= 1.0):
        raise ValueError(
            f"observation_noise = {std!r} is not allowed; allowed: a standard deviation "
            "in [0, 1] lbar"
        )
    return val


def _default_scales():
    """(NO,) the observation scales of the default scene (entries 4..6, the positions, are the
    same for every task and scene: 1, 1/4, 1/4)."""
    from envs.base import observation_scales

    return observation_scales("restabilize")


def position_noise(std) -> list:
    """The env option ``observation_noise`` (one standard deviation per observed entry, in
    observation units) equal to :class:`ObservationNoise` ``(std)``: ``std`` [lbar] on the raw
    ``l_in``, ``u1``, ``u2`` (``std / scale`` on the observed entry), 0 on the others."""
    std = check_noise(std)
    scales = _default_scales()
    out = np.zeros(len(scales))
    idx = _noisy_idx()
    out[idx] = std / scales[idx]
    return out.tolist()


def with_env_delay_noise(env_kwargs, action_delay=0, observation_noise=0.0):
    """``(env_kwargs, wrapper_delay)``: ``env_kwargs`` with the env's own options for what
    they can do (a fixed ``action_delay``; ``observation_noise`` [lbar on the positions] as
    :func:`position_noise`), and the delay that a wrapper must still apply (``(lo, hi)`` drawn
    per episode when ``lo < hi``, else 0). An option already in ``env_kwargs`` together with
    a nonzero argument is a ``ValueError`` (the two would add up)."""
    lo, hi = check_delay(action_delay)
    std = check_noise(observation_noise)
    kw = dict(env_kwargs or {})
    for key, val in (("action_delay", hi), ("observation_noise", std)):
        if val and key in kw:
            raise ValueError(f"{key} is given twice: env_kwargs {key} = {kw[key]!r} and "
                             f"{key} = {val!r}; allowed: one of them")
    wrapper_delay = (lo, hi) if lo < hi else 0
    if lo == hi and lo:
        kw["action_delay"] = lo
    if std:
        kw["observation_noise"] = position_noise(std)
    return kw, wrapper_delay


def _rng(seed, tag):
    return np.random.default_rng([int(seed), tag])


class ResetOptions(gymnasium.Wrapper):
    """Resets with fixed ``options`` when the caller gives none."""

    def __init__(self, env, options: dict | None = None):
        super().__init__(env)
        self.options = dict(options or {})

    def reset(self, *, seed=None, options=None):
        return self.env.reset(seed=seed, options=self.options if options is None else options)


class ActionDelay(gymnasium.Wrapper):
    """``delay`` control steps of action latency (an int, or ``(lo, hi)`` drawn per episode);
    the queue starts with zero actions. ``self.delay`` is the current episode's delay."""

    def __init__(self, env, delay=1):
        super().__init__(env)
        self.delay_range = check_delay(delay)
        self.delay = self.delay_range[0]
        self._rng = None
        self._queue = collections.deque()

    def reset(self, *, seed=None, options=None):
        if seed is not None or self._rng is None:
            self._rng = _rng(0 if seed is None else seed, DELAY_TAG)
        lo, hi = self.delay_range
        self.delay = int(self._rng.integers(lo, hi + 1))
        zero = np.zeros(self.action_space.shape, dtype=self.action_space.dtype)
        self._queue = collections.deque([zero] * self.delay)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        if self.delay == 0:
            return self.env.step(action)
        self._queue.append(np.array(action, dtype=self.action_space.dtype, copy=True))
        return self.env.step(self._queue.popleft())


class ObservationNoise(gymnasium.Wrapper):
    """Gaussian noise of standard deviation ``std`` on the observation ``entries`` (names of
    :data:`envs.base.OBS_NAMES`; default :data:`NOISY_OBS`, the positions in lbar)."""

    def __init__(self, env, std=0.01, entries=NOISY_OBS):
        super().__init__(env)
        self.std = check_noise(std)
        self._rng = None
        self._idx = _noisy_idx(tuple(entries))
        # std in raw units: divided by each entry's observation scale
        self._sigma = self.std / np.asarray(env.unwrapped.config.obs_scale, float)[self._idx]

    def _noisy(self, obs):
        o = np.array(obs, dtype=np.float64)
        o[self._idx] += self._sigma * self._rng.standard_normal(len(self._idx))
        return o.astype(np.float32)

    def reset(self, *, seed=None, options=None):
        if seed is not None or self._rng is None:
            self._rng = _rng(0 if seed is None else seed, NOISE_TAG)
        obs, info = self.env.reset(seed=seed, options=options)
        return self._noisy(obs), info

    def step(self, action):
        obs, rew, term, trunc, info = self.env.step(action)
        return self._noisy(obs), rew, term, trunc, info


class BatchDelayNoise:
    """Delay and noise for the rows of a native vector env: row ``i`` reset with seed ``s_i``
    (then reset without a seed, for its next episodes) gives exactly the episodes of
    ``ObservationNoise(ActionDelay(env, delay), std)`` reset the same way (the two wrappers
    touch different things, so their order does not matter).

    ``seeds``: the rows' first reset seeds; ``act_dim``: the action dimension. Call
    :meth:`observe` on every observation, :meth:`act` on every chosen action, and
    :meth:`reset_rows` when rows start a new episode without a seed (autoreset).
    ``scales``: the env's observation scales (``config.obs_scale``; default: those of the
    default scene, which for the positions are every scene's)."""

    def __init__(self, seeds, act_dim: int, delay=0, std=0.0, entries=NOISY_OBS, scales=None):
        self.delay_range = check_delay(delay)
        self.std = check_noise(std)
        self._idx = _noisy_idx(tuple(entries))
        scales = _default_scales() if scales is None else np.asarray(scales, float)
        self._sigma = self.std / scales[self._idx]
        seeds = [int(s) for s in seeds]
        n = len(seeds)
        self._delay_rngs = [_rng(s, DELAY_TAG) for s in seeds]
        self._noise_rngs = [_rng(s, NOISE_TAG) for s in seeds]
        self.delays = np.zeros(n, dtype=np.int64)
        self._depth = max(self.delay_range[1], 1)
        self._ring = np.zeros((self._depth, n, act_dim))
        self._k = np.zeros(n, dtype=np.int64)
        self.reset_rows(np.ones(n, dtype=bool))

    @property
    def active(self) -> bool:
        return self.delay_range[1] > 0 or self.std > 0

    def reset_rows(self, mask) -> None:
        """New episodes on the rows of ``mask``: new delays, empty queues."""
        lo, hi = self.delay_range
        for i in np.flatnonzero(mask):
            self.delays[i] = int(self._delay_rngs[i].integers(lo, hi + 1))
        self._ring[:, mask] = 0.0
        self._k[mask] = 0

    def observe(self, obs: np.ndarray, rows=None) -> np.ndarray:
        """The observations the agent sees (``rows``: of these rows only, e.g. terminal
        observations)."""
        if self.std == 0:
            return obs
        o = np.array(obs, dtype=np.float64)
        sel = range(len(self._noise_rngs)) if rows is None else rows
        for j, i in enumerate(sel):
            r = j if rows is not None else i
            o[r, self._idx] += self._sigma * self._noise_rngs[i].standard_normal(len(self._idx))
        return o.astype(np.float32)

    def act(self, actions: np.ndarray) -> np.ndarray:
        """The actions the env applies this step, given the ones the agent chose."""
        n = self._ring.shape[1]
        a = np.asarray(actions, dtype=np.float64).reshape(n, -1)
        if self.delay_range[1] == 0:
            return a
        rows = np.arange(n)
        out = self._ring[(self._k - self.delays) % self._depth, rows]
        out[self.delays == 0] = a[self.delays == 0]
        self._ring[self._k % self._depth, rows] = a
        self._k += 1
        return out


def sb3_delay_noise(venv, seed: int, delay=0, std=0.0):
    """An SB3 ``VecEnvWrapper`` applying :class:`BatchDelayNoise` to ``venv`` (sub-env ``i``
    seeded ``seed + i``; SB3's same-step autoreset starts a new episode on done rows; the
    terminal observation in ``infos`` is noisy as well)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class _DelayNoise(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv)
            self.batch = BatchDelayNoise(
                [seed + i for i in range(venv.num_envs)], venv.action_space.shape[0], delay, std
            )
            self._first = True

        def reset(self):
            if not self._first:  # a later reset: new episodes everywhere, no new seeds
                self.batch.reset_rows(np.ones(self.num_envs, dtype=bool))
            self._first = False
            return self.batch.observe(self.venv.reset())

        def step_async(self, actions):
            self.venv.step_async(self.batch.act(actions).astype(np.float32))

        def step_wait(self):
            obs, rew, dones, infos = self.venv.step_wait()
            if dones.any():
                rows = np.flatnonzero(dones)
                for i in rows:
                    term = infos[i].get("terminal_observation")
                    if term is not None:
                        infos[i]["terminal_observation"] = self.batch.observe(
                            term[None, :], rows=[i]
                        )[0]
                self.batch.reset_rows(dones)
            return self.batch.observe(obs), rew, dones, infos

    return _DelayNoise(venv)
