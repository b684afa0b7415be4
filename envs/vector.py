"""Native vector environments: every rod of the batch stepped by one compiled kernel call.

``gymnasium.make_vec(id, num_envs=B, vectorization_mode="vector_entry_point", **kwargs)``
creates them (the kwargs are the single env's). Semantics are Gymnasium 1.x's
``AutoresetMode.NEXT_STEP``: the step on which a sub-env terminates or is truncated returns
its last observation, reward and info; on the next call of ``step`` that sub-env is reset
(its action ignored) and returns the first observation of the new episode with reward 0 and
``terminated = truncated = False``. That reset runs inside the step kernel's own parallel
loop (the scene's uniform draws taken in Python first, from the sub-env's generator), so a
vector step wakes numba's threads once, not twice (about 25 us a wake-up on the 2 shared
cores: with the quasi-static fidelity's 0.3 us per rod-step that is 8 % of a 1024-rod step);
with reset options or observation noise the reset stays a separate pass, as ``reset()``'s.
Truncation at ``max_episode_steps`` (from the registration) is done here, since no
``TimeLimit`` wrapper applies to a vector env.

Seeding: ``reset(seed=s)`` gives sub-env ``i`` the generator of a single env reset with
seed ``s + i`` (as ``SyncVectorEnv`` does), and each sub-env draws its scenes from its own
generator, in the single env's order: a vector env and ``B`` single envs stepped with the
same actions give the same observations, rewards and flags, bit for bit (tested).

``info`` holds one array per entry of the single env's info (``reward_<term>``, ``t``, ...,
shape (B,)), ``outcome`` as an int array (names in :data:`envs._kernels.OUTCOME_NAMES`) and
``_<key>`` masks all True (every sub-env reports every key).

Partial reset: ``reset(options={"reset_mask": mask})`` (Gymnasium's convention, as its
``SyncVectorEnv``) resets only the sub-envs with ``mask`` (a bool array of shape ``(B,)`` with
at least one True); the others keep their state and last observation, and are not stepped by
it. Other keys of ``options`` (``alpha``, ...) apply to the reset rows only, for this reset
(the autoreset options stay those of the last full reset); ``seed`` reseeds the reset rows
only (row ``i`` gets ``seed + i``). The returned ``info`` masks ``_<key>`` are ``mask``.

Cost (the Python around the kernel: about 4 us per step for one rod, 11-14 us for 4096 on
the 2 shared cores; ``python -m benchmarks.env_batch --overhead``, docs/envs.md): the
observations and infos are written by the
kernel, and the rewards, flags and outcomes by one compiled bookkeeping pass, into one of two
sets of output arrays used in turn (:class:`_Outputs`) and returned without a copy (``obs``,
``rewards``, ``terminated``, ``truncated`` and ``info["outcome"]`` are those arrays,
``info[key]`` read-only column views of the info table). A set is written again two steps
later only if nothing outside the env still refers to any of its arrays (``sys.getrefcount``
of each), else a new one is taken, so a returned array (or info dict) never changes under
its holder; a loop that keeps only the last step's outputs allocates nothing per step.
"""

from __future__ import annotations

import sys
from numbers import Integral
from typing import Any

import numba
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from dynamics.validation import check_int

from . import _kernels as kernels
from . import seeding
from .base import EnvConfig, check_action

__all__ = ["RodSleeveVectorEnv", "RestabilizeVectorEnv", "TiltVectorEnv", "TrackVectorEnv"]

#: Batches of at least this many rods step in numba's parallel loop; smaller ones in one
#: thread, where waking the worker threads costs more than it saves (measured on 2 cores,
#: Restabilize: 1 to 16 quasistatic rods 1.2-1.5x faster in one thread, 64 rods 1.35x
#: slower; the modal model breaks even near 16). Both loops run the same step kernel.
_PARALLEL_FROM = 16

# The info columns a step kernel may leave unwritten: ``saddle`` of ``model="auto"``'s
# quasistatic steps (they keep the last dynamic step's value) is copied from the previous
# step's table by the auto row loop (``envs._kernels._auto_rows``, its ``prev_info``) for
# each row it steps; the others stay at the reset's 0 in both tables (``saddle`` of the
# quasistatic model, ``dynamic_active`` and ``model_switches`` of the quasistatic and modal
# ones: only ``model="auto"`` writes them, every step). ``tests/test_vector_infos.py``
# compares every key with single envs.


#: Action dtypes taken by the compiled copy (others go through ``check_action``).
_FAST_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


def _read_only(a):
    a.flags.writeable = False
    return a


@numba.njit(cache=True)
def _take_actions(actions, act):
    """Copy ``actions`` (B, dim) into the float64 ``act`` (B, 2) in one pass; returns whether
    every entry is finite. The loops are written out for one and two entries and free of
    branches and of floating-point sums (``x - x`` is 0 for a finite ``x``, NaN otherwise;
    the finite flags are or-ed as integers, which LLVM may reorder), so that they vectorize."""
    B = actions.shape[0]
    dim = actions.shape[1]
    bad = 0
    if dim == 1:
        for b in range(B):
            act[b, 0] = np.float64(actions[b, 0])
        for b in range(B):
            x = actions[b, 0]
            bad |= (x - x) != 0.0
    elif dim == 2:
        for b in range(B):
            act[b, 0] = np.float64(actions[b, 0])
            act[b, 1] = np.float64(actions[b, 1])
        for b in range(B):
            x = actions[b, 0]
            y = actions[b, 1]
            bad |= ((x - x) != 0.0) | ((y - y) != 0.0)
    else:
        for b in range(B):
            for j in range(dim):
                x = actions[b, j]
                act[b, j] = np.float64(x)
                bad |= (x - x) != 0.0
    return bad == 0


# _settle zeroes a fresh row's outcome with a mask: 0 must read as "running" (no flag)
if kernels.OUTCOME_RUNNING != 0:  # pragma: no cover
    raise ImportError(f"envs.vector needs OUTCOME_RUNNING = 0, not {kernels.OUTCOME_RUNNING}")


def _row_seeds(seed, num_envs):
    """The rows' seeds of ``reset(seed=seed)``: ``seed + i`` for an int, the entries of a
    list of ``num_envs`` ints; each a non-negative int, as Gymnasium's ``np_random`` wants
    (a string, a float or a flag is a ``ValueError``, not parsed or truncated)."""
    def one(name, x):
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, Integral) or x < 0:
            raise ValueError(f"{name} = {x!r} is not allowed; allowed: a non-negative int")
        return int(x)
    if isinstance(seed, (list, tuple, np.ndarray)):
        seeds = [one(f"seed[{i}]", x) for i, x in enumerate(seed)]
        if len(seeds) != num_envs:
            raise ValueError(f"seed has {len(seeds)} entries; allowed: an int or "
                             f"{num_envs} ints")
        return seeds
    first = one("seed", seed)
    return [first + i for i in range(num_envs)]


@numba.njit(cache=True)
def _settle(steps, outcome, fresh, max_steps, rewards, terminated, truncated, outcome_out,
            autoreset):
    """The bookkeeping after one vector step, in one pass over the rows: episode step counts
    ``steps`` (``max_steps`` > 0: the time limit), the returned flags, rewards and outcomes
    ``outcome_out`` from the kernel's ``outcome``; ``rewards`` come written by the step
    kernel (its rows' ``info[b, I_REWARD]``). Rows ``fresh`` (reset at this step, their
    action ignored) return reward 0, no flags and outcome 0, and their step count and
    ``outcome`` are zeroed. ``autoreset`` (an array other than ``fresh``) gets the rows to
    reset next step; returns their number.

    The bool arrays come as ``uint8`` views, and the loop is free of branches (selects and
    masks), so that LLVM vectorizes it (numba's bool loads and stores and the branches on
    them do not): 4096 rows in about a third of the time of the branchy loop."""
    B = steps.shape[0]
    limit = max_steps if max_steps > 0 else np.iinfo(np.int64).max
    n_reset = 0
    for b in range(B):
        f = fresh[b]
        keep = np.int64(f) - np.int64(1)  # all ones for a row stepped, 0 for a fresh row
        s = (steps[b] + 1) & keep
        o = outcome[b] & keep
        steps[b] = s
        outcome[b] = o
        te = np.uint8(o != kernels.OUTCOME_RUNNING)
        # as Gymnasium's TimeLimit: the step that reaches the limit is truncated even when
        # it also terminates (both flags set); its outcome stays the terminal one
        tr = np.uint8(s >= limit)
        rewards[b] = 0.0 if f else rewards[b]
        terminated[b] = te
        truncated[b] = tr
        outcome_out[b] = o + (tr & (te ^ np.uint8(1))) * kernels.OUTCOME_TRUNCATED
        a = te | tr
        autoreset[b] = a
        n_reset += a
    return n_reset


class _Outputs:
    """One of the env's two sets of output arrays, used in turn (module docstring): the
    observations ``obs`` (B, NO) float32 and the info table ``info`` (B, NI) written by the
    kernels, the returned ``rewards``, ``terminated``, ``truncated`` and ``outcome`` (B,)
    written by :func:`_settle`, and ``views``: the info dict's values (read-only columns of
    ``info``, ``outcome`` and the ``_<key>`` masks).

    :meth:`held` says whether any of these arrays is referenced from outside (its reference
    count above the one at creation): the caller may hold any returned array alone, an info
    column or the info dict as well as ``obs``."""

    __slots__ = ("obs", "info", "views", "rewards", "terminated", "truncated", "outcome",
                 "flags_u8", "_arrays", "_baseline")

    def __init__(self, B: int, all_rows: np.ndarray):
        self.obs = np.zeros((B, kernels.NO), dtype=np.float32)
        self.info = np.zeros((B, kernels.NI))
        self.rewards = np.zeros(B)
        self.terminated = np.zeros(B, dtype=np.bool_)
        self.truncated = np.zeros(B, dtype=np.bool_)
        self.outcome = np.zeros(B, dtype=np.int64)
        self.flags_u8 = (self.terminated.view(np.uint8), self.truncated.view(np.uint8))
        views = {key: _read_only(self.info[:, col]) for col, key in enumerate(kernels.INFO_KEYS)}
        views["outcome"] = self.outcome
        for key in list(views):
            views["_" + key] = all_rows
        self.views = views
        self._arrays = (self.obs, self.info, self.rewards, self.terminated, self.truncated,
                        self.outcome, *(views[key] for key in kernels.INFO_KEYS))
        self._baseline = self._count()

    def _count(self) -> int:
        return sum(map(sys.getrefcount, self._arrays))

    def held(self) -> bool:
        return self._count() != self._baseline


class RodSleeveVectorEnv(VectorEnv):
    """A batch of ``num_envs`` rods of one task; arguments as the single env's."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20,
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    task = "restabilize"
    #: ``reset(options={"reset_mask": mask})`` resets the masked rows only (module docstring).
    PARTIAL_RESET = True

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
        self._consts = np.tile(cfg.consts_template, (B, 1))
        self._episode = np.zeros((B, cfg.episode_size))
        self._all_rows = _read_only(np.ones(B, dtype=np.bool_))  # every env has every key
        self._bufs = [_Outputs(B, self._all_rows), _Outputs(B, self._all_rows)]  # in turn
        self._cur = 0
        self._out = self._bufs[0]
        self._obs, self._info = self._out.obs, self._out.info
        self._act = np.zeros((B, 2))
        self._outcome = np.zeros(B, dtype=np.int64)
        self._steps = np.zeros(B, dtype=np.int64)
        self._autoreset = np.zeros(B, dtype=np.bool_)  # the rows to reset at the next step
        self._any_reset = False  # self._autoreset.any()
        self._autoreset_spare = np.zeros(B, dtype=np.bool_)  # _settle's output, then swapped
        self._autoreset_u8 = self._autoreset.view(np.uint8)  # the same masks for _settle
        self._autoreset_spare_u8 = self._autoreset_spare.view(np.uint8)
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
        self._n_draws = range(cfg.n_draws)
        self._delay = np.zeros((B, cfg.action_delay, 2)) if cfg.action_delay else None
        self._delay_slot = 0
        self._noisy = bool(cfg.observation_noise.any())
        self._renderer = None
        self._act_shape = (B, cfg.action_dim)
        self._max_steps = 0 if self.max_episode_steps is None else self.max_episode_steps
        parallel = B >= _PARALLEL_FROM
        self._adaptive = cfg.adaptive
        if cfg.adaptive:
            self._step_kernel = kernels.step_auto_batch if parallel else kernels.step_auto_rows
            self._model_args = (*self._margs, cfg.projection, self._work)
        elif cfg.dynamic:
            self._step_kernel = kernels.step_dyn_batch if parallel else kernels.step_dyn_rows
            self._model_args = (*self._margs, self._work)
        else:
            self._step_kernel = kernels.step_qs_batch if parallel else kernels.step_qs_rows
            self._model_args = ()

    # ------------------------------------------------------------------ output buffers
    def _rotate(self, keep_all: bool):
        """Make the other slot current (a fresh one if its arrays are still held outside);
        ``keep_all``: copy every row of the current one into it (partial reset)."""
        k = 1 - self._cur
        if self._bufs[k].held():
            self._bufs[k] = _Outputs(self.num_envs, self._all_rows)
        out = self._bufs[k]
        obs, info = out.obs, out.info
        if keep_all:
            obs[:] = self._obs
            info[:] = self._info
        self._cur = k
        self._out = out
        self._obs, self._info = obs, info

    # ------------------------------------------------------------------ seeding and scenes
    def _seed(self, seed):
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (1 << 31))
        seeds = _row_seeds(seed, self.num_envs)
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._np_random, self._np_random_seed = seeding.np_random(seeds[0])

    def _reset_rows(self, mask: np.ndarray):
        """Reset the sub-envs with ``mask`` (new scenes from their generators, then one
        batched kernel call). Scenes are drawn in Python only for those rows, and only when
        a range is randomized or reset options were given. The step counts of the rows are
        the caller's (:func:`_settle` zeroes them at an autoreset)."""
        cfg = self.config
        rows = np.flatnonzero(mask) if (cfg.n_draws or self._options or self._noisy) else None
        n_rows = np.count_nonzero(mask) if rows is None else rows.size
        parallel = n_rows >= _PARALLEL_FROM
        if not self._options:  # the fast path: draws in Python, the scene in the kernel
            if cfg.n_draws:
                self._draw_rows(rows)
            reset = kernels.reset_drawn_parallel if parallel else kernels.reset_drawn_serial
            failed = reset(mask, cfg.consts_template, cfg.scene_goals, self._draws,
                           self._consts, self._episode, self._tab, self._bounds, self._obs,
                           self._info, self._outcome)
        else:
            self._consts[rows] = cfg.consts_template
            for i in rows:  # one draw per new episode (not per step)
                scene = cfg.draw_scene(self._rngs[i], self._options)
                cfg.apply_scene(self._consts[i], scene)
            if cfg.table.tab is not self._tab:  # the table grew to cover a new tilt
                self._tab = cfg.table.tab
                for i in range(self.num_envs):
                    cfg._write_table_grid(self._consts[i])
            reset = kernels.reset_rows_parallel if parallel else kernels.reset_rows_serial
            failed = reset(mask, self._consts, self._episode, self._tab, self._bounds,
                           self._obs, self._info, self._outcome)
        if failed:  # not reached: EnvConfig refuses scenes without a goal
            raise RuntimeError("a drawn scene has no goal")
        if self._delay is not None:
            self._delay[mask] = 0.0
        if self._noisy:
            for i in rows:
                self._add_noise(i)

    def _draw_rows(self, rows):
        """The uniform draws of a new scene for ``rows`` (indices), each from its sub-env's
        generator: the numbers of ``rngs[i].random(n_draws)``, one by one."""
        draws, rngs = self._draws, self._rngs
        for i in rows.tolist():
            rng = rngs[i]
            for k in self._n_draws:
                draws[i, k] = rng.random()

    def _add_noise(self, i):
        """Observation noise of sub-env ``i`` from its own generator (as the single env)."""
        cfg = self.config
        noise = self._rngs[i].normal(0.0, 1.0, kernels.NO) * cfg.observation_noise
        self._obs[i] = np.clip(self._obs[i] + noise, cfg.obs_low, cfg.obs_high)

    # ------------------------------------------------------------------ API
    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        options = None if options is None else dict(options)
        if options is not None and "reset_mask" in options:
            return self._partial_reset(options.pop("reset_mask"), seed, options)
        if seed is not None or self._rngs is None:
            self._seed(seed)
        self._options = options
        if self._options:
            self.config.draw_scene(np.random.default_rng(0), self._options)  # validate
        mask = np.ones(self.num_envs, dtype=np.bool_)
        self._rotate(keep_all=False)
        self._reset_rows(mask)
        self._steps[:] = 0
        self._autoreset[:] = False
        self._any_reset = False
        return self._obs, self._infos(self._outcome.copy(), self._all_rows)

    def _partial_reset(self, mask, seed, options):
        """``reset(options={"reset_mask": mask, ...})``: see the module docstring."""
        B = self.num_envs
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (B,):
            desc = (f"an array of shape {mask.shape} and dtype {mask.dtype}"
                    if isinstance(mask, np.ndarray) else f"{type(mask).__name__}")
            raise ValueError(f"options['reset_mask'] is {desc}; allowed: a numpy bool array of "
                             f"shape ({B},)")
        if not mask.any():
            raise ValueError("options['reset_mask'] has no True entry; allowed: at least one "
                             "sub-env to reset")
        if self._rngs is None:
            raise RuntimeError("a partial reset needs a full reset() first")
        mask = mask.copy()
        if seed is not None:
            seeds = _row_seeds(seed, B)
            for i in np.flatnonzero(mask):
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        if options:
            self.config.draw_scene(np.random.default_rng(0), options)  # validate
        kept = self._options
        self._options = options or None
        self._rotate(keep_all=True)
        try:
            self._reset_rows(mask)
        finally:
            self._options = kept
        self._steps[mask] = 0
        self._autoreset[mask] = False
        self._any_reset = bool(self._autoreset.any())
        self._outcome[mask] = 0
        return self._obs, self._infos(self._outcome.copy(), _read_only(mask))

    def step(self, actions):
        if self._rngs is None:
            raise RuntimeError("step() called before reset(); call reset() first")
        ar = self._autoreset  # the rows reset at this step (their actions ignored)
        if (type(actions) is np.ndarray and actions.shape == self._act_shape
                and actions.dtype in _FAST_DTYPES):
            if not _take_actions(actions, self._act):
                check_action(actions, self._act_shape)  # raises, naming the action
        else:
            a = check_action(actions, self._act_shape)
            self._act[:, :self._act_shape[1]] = a
        self._rotate(keep_all=False)
        # the autoreset: in the step kernel's own loop (the scene drawn from the rows' draws,
        # as _reset_rows' fast path) unless reset options or observation noise need Python
        fused = self._any_reset and not self._options and not self._noisy
        if fused:
            if self.config.n_draws:
                self._draw_rows(np.flatnonzero(ar))
            if self._delay is not None:
                self._delay[ar] = 0.0
        elif self._any_reset:
            self._reset_rows(ar)
        if self._delay is not None:  # apply the actions given action_delay steps ago
            slot = self._delay_slot
            given = self._act.copy()
            self._act[:] = self._delay[:, slot]
            self._delay[:, slot] = given
            self._delay[ar, slot] = 0.0  # an autoreset step's action is ignored
            self._delay_slot = (slot + 1) % self.config.action_delay
        out = self._out
        cfg = self.config
        if self._adaptive:  # with the previous step's info table (the sticky saddle column)
            failed = self._step_kernel(
                self._act, self._consts, self._episode, self._tab, self._bounds,
                *self._model_args, self._obs, self._info, self._outcome, out.rewards, ar, fused,
                cfg.consts_template, cfg.scene_goals, self._draws, self._bufs[1 - self._cur].info)
        else:
            failed = self._step_kernel(
                self._act, self._consts, self._episode, self._tab, self._bounds,
                *self._model_args, self._obs, self._info, self._outcome, out.rewards, ar, fused,
                cfg.consts_template, cfg.scene_goals, self._draws)
        if failed:  # not reached: EnvConfig refuses scenes without a goal
            raise RuntimeError("a drawn scene has no goal")
        if self._noisy:
            for i in np.flatnonzero(~ar):
                self._add_noise(i)
        ar_u8, next_u8 = self._autoreset_u8, self._autoreset_spare_u8
        self._any_reset = _settle(self._steps, self._outcome, ar_u8, self._max_steps,
                                  out.rewards, *out.flags_u8, out.outcome, next_u8) > 0
        # the next autoreset mask is the one _settle wrote; this step's is written next time
        self._autoreset, self._autoreset_spare = self._autoreset_spare, ar
        self._autoreset_u8, self._autoreset_spare_u8 = next_u8, ar_u8
        return self._obs, out.rewards, out.terminated, out.truncated, dict(out.views)

    def _infos(self, outcome, present) -> dict:
        """The info of the current buffer: read-only column views, ``outcome``, and the
        ``_<key>`` masks ``present``."""
        info = dict(self._out.views)
        info["outcome"] = outcome
        if present is not self._all_rows:
            for key in list(info):
                if key[0] != "_":
                    info["_" + key] = present
        return info

    def render(self):
        if self.render_mode is None:
            return None
        if self._rngs is None:  # no episodes yet: nothing to draw
            raise RuntimeError("render() called before reset(); call reset() first")
        from .rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.config)
        return tuple(self._renderer.draw(self._consts[i], self._episode[i], self._info[i])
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
