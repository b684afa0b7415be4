"""The shared base of the rod-sleeve environments: arguments, scene, spaces, step and reset.

:class:`EnvConfig` checks the constructor arguments (each by its row of the argument table,
:mod:`envs.arguments`: a ``ValueError`` naming the argument, its value and its allowed range;
the ranges that depend on other arguments derived here), asks the oracle whether the task is
feasible, builds the oracle tables, the model and the packed constants of
:mod:`envs._kernels`, and draws the per-episode scene. :class:`RodSleeveEnv` (one rod) and
:class:`envs.vector.RodSleeveVectorEnv` (a batch) both use it, and both step through the same
compiled kernel, so that a vector env and single envs stepped alike agree exactly.

Units everywhere: lengths in ``lbar``, time in ``T0 = lbar^2 sqrt(gamma/B)``, the load
``p = P/(k lbar)``, tilts in radians (the command line takes degrees).
"""

from __future__ import annotations

import inspect
import math
import sys
from typing import Any

import numpy as np

from dynamics.validation import check_choice, check_int

from . import _kernels as kernels
from . import seeding
from .arguments import COMMON, MODELS, Argument, check_number, check_pair
from .fidelity import (REFERENCE_MODES, REFERENCE_SUBSTEP_SCALE,  # base -> fidelity, never back
                       REFERENCE_TIME_TOL)
from .tasks import TASKS

__all__ = ["EnvConfig", "RodSleeveEnv", "MODELS", "DEFAULT_REWARD_WEIGHTS", "OBS_NAMES",
           "check_action", "observation_scales", "reward_bounds", "usable_tilts"]



#: Default reward weights per task (keys are the ``reward_<name>`` terms in ``info``).
#: Each accumulating penalty (time, deviation, action, tracking) totals at most its weight
#: over an episode and the potential-based terms (progress, tilt) at most theirs, so that a
#: success (``success`` > the sum of all the others) outranks every failure and time-out
#: (docs/envs.md, "Reward bound").
DEFAULT_REWARD_WEIGHTS = {name: dict(spec.reward_weights) for name, spec in TASKS.items()}


def reward_bounds(weights, task):
    """``(success_min, other_max)``: the least return of any successful episode and the
    largest of any other (failure or time-out), for any action sequence, from the weights
    (docs/envs.md): ``success_min = w_success + w_progress - w_time - w_deviation -
    w_action - w_tilt - w_tracking``, ``other_max = w_progress`` (a failure at most
    ``w_progress - w_failure``). Track has no success: ``success_min = nan``."""
    w = weights
    penalties = w["time"] + w["deviation"] + w["action"] + w["tilt"] + w["tracking"]
    if not TASKS[task].has_success:
        return math.nan, w["progress"]
    return w["success"] + w["progress"] - penalties, w["progress"]

#: Names of the 13 common observation entries (the last three are task-specific).
OBS_NAMES = ("p", "p_rate", "alpha", "alpha_rate", "l_in", "u1", "u2", "theta_tip",
             "l_in_rate", "u2_rate", "l_eq", "u2_eq", "omega2_1")

_TASK_IDS = {name: spec.kernel_id for name, spec in TASKS.items()}
assert _TASK_IDS == {"restabilize": kernels.TASK_RESTABILIZE, "tilt": kernels.TASK_TILT,
                     "track": kernels.TASK_TRACK}
_HALF_PI = 0.5 * math.pi


#: Every constructor argument, in the order of the docstrings: the common rows
#: (:data:`envs.arguments.COMMON`), then each task's own (``TaskSpec.arguments``).
ARGUMENTS: dict[str, Argument] = {a.name: a for a in COMMON}
for _spec in TASKS.values():
    ARGUMENTS.update((a.name, a) for a in _spec.arguments)
#: The arguments of every task (name -> default) and the task-specific ones; any other
#: keyword, or one of another task, is refused (``ValueError``).
COMMON_ARGUMENTS = {a.name: a.default for a in COMMON}
TASK_ARGUMENTS = {name: {a.name: a.default for a in spec.arguments}
                  for name, spec in TASKS.items()}
#: name -> (allowed values and unit, meaning): the docstrings' argument tables
#: (:func:`argument_table`), generated from the rows.
ARGUMENT_DOCS = {name: (a.allowed_text(), a.meaning) for name, a in ARGUMENTS.items()}


def argument_table(task, indent="    "):
    """The reST table of ``task``'s arguments (name, default, allowed, meaning)."""
    rows = [(n, _default_text(n, d), *ARGUMENT_DOCS[n])
            for n, d in dict(COMMON_ARGUMENTS, **TASK_ARGUMENTS[task]).items()]
    rows.append(("render_mode", "None", "rgb_array|human", "rendering"))
    rows.append(("max_episode_steps", "None", ">= 1 steps",
                 "the env's own time limit (make's TimeLimit is found by itself)"))
    widths = [max(len(r[i]) for r in rows + [("name", "default", "allowed", "meaning")])
              for i in range(4)]
    rule = indent + "  ".join("=" * w for w in widths)
    fmt = lambda r: indent + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()  # noqa
    return "\n".join([rule, fmt(("name", "default", "allowed", "meaning")), rule]
                     + [fmt(r) for r in rows] + [rule])


def _default_text(name, default):
    if name in ("max_tilt_rate", "tilt_tol"):
        return f"{math.degrees(default):g} deg" + ("/T0" if name == "max_tilt_rate" else "")
    return repr(default) if isinstance(default, str) else f"{default}"


#: The stiffness ratios and inside lengths the tasks support (tested by the fuzz test).
Q_RANGE = (ARGUMENTS["q"].low, ARGUMENTS["q"].high)
LHAT_RANGE = (ARGUMENTS["lhat"].low, ARGUMENTS["lhat"].high)
#: The reward horizon [T0] per task (the registered time limit at dt = 0.05): every
#: accumulated penalty reaches its full weight only after this long (docs/envs.md).
REWARD_HORIZON = {name: spec.reward_horizon for name, spec in TASKS.items()}
#: The largest tilt spacing [rad] of the per-scene cache of the oracle's goal, and its size.
SCENE_GRID_STEP = math.radians(0.01)
SCENE_GRID_MAX = 401


def _pow2(x):
    """The power of two nearest to ``x`` > 0 (a scale that float32 divides exactly)."""
    return 2.0 ** round(math.log2(x))


#: The observation scales shared by every task (entries 0..12; each task's last three are in
#: its spec), as powers of two; ``None`` marks the rate scales that follow the action rates.
_COMMON_SCALES = (1.0, None, 0.5, None, 1.0, 0.25, 0.25, 1.0, 1.0, 2.0, 1.0, 0.25, 0.125)



def observation_scales(task, *, max_load_rate=1.0, max_tilt_rate=math.radians(10.0),
                       reward_horizon=None):
    """(NO,) the scale of each observed quantity: ``obs = clipped raw value / scale``, so that
    the observation is of order one (docs/envs.md lists them). Powers of two, so that
    ``obs * scale`` is the raw float32 value exactly: the load rate's is the power of two
    nearest ``max_load_rate``, the tilt rate's nearest ``max_tilt_rate`` (Tilt; else 1), the
    time's (Restabilize) nearest the reward horizon [T0]."""
    spec = TASKS[check_choice("task", task, tuple(_TASK_IDS))]
    horizon = spec.reward_horizon if reward_horizon is None else reward_horizon
    scales = list(_COMMON_SCALES) + [_pow2(horizon) if x is None else x
                                     for x in spec.extra_obs_scales]
    scales[1] = _pow2(max_load_rate)
    scales[3] = 1.0 if spec.fixed_tilt else _pow2(max_tilt_rate)
    return np.array(scales, dtype=float)


def _modal_projection(model):
    """``(N, G)``: the weighted least-squares map from a rotation field at the model's
    quadrature nodes to its modal coefficients (the adaptive model's starting guess)."""
    phi = np.asarray(model.phi)
    w = np.asarray(model.weights)
    gram = (phi * w) @ phi.T
    return np.ascontiguousarray(np.linalg.solve(gram, phi * w))


def _scene_goals(task, alphas, k_hat, straight_tol):
    out = np.empty((len(alphas), 3))
    kernels.scene_goal_grid(_TASK_IDS[task], np.asarray(alphas, dtype=float), k_hat, straight_tol,
                      out)
    return out


def usable_tilts(task, q, straight_tol=0.01):
    """The tilts [rad] at which a fixed-tilt task (Restabilize, Track) has a goal:
    ``(lo, hi)`` with ``hi = alpha_max(q)``; below ``lo`` the quasi-static path never bends
    the rod by ``straight_tol`` (no restabilized goal; Track: no rising path). Found on a grid
    of 64 tilts and refined by bisection; ``lo`` is moved inward by 1e-6 rad."""
    from dynamics.equilibrium import alpha_max
    from dynamics.params import spring_stiffness_from_q
    from dynamics.quasistatic import ALPHA_MIN

    amax = alpha_max(q).alpha_max
    k = spring_stiffness_from_q(q)
    grid = np.linspace(ALPHA_MIN, amax, 64)
    ok = np.isfinite(_scene_goals(task, grid, k, straight_tol)[:, 0])
    if not ok[-1]:
        return None
    i = len(ok) - 1
    while i > 0 and ok[i - 1]:
        i -= 1
    if i == 0:
        return ALPHA_MIN, amax
    b = _goal_edge(task, k, straight_tol, good=grid[i], bad=grid[i - 1])
    return min(b + 1e-6, amax), amax


def _goal_edge(task, k, straight_tol, good, bad):
    """The edge of the tilts with a goal between a tilt ``good`` with one and ``bad``
    without: 40 bisections, the last tilt found with a goal."""
    for _ in range(40):
        m = 0.5 * (bad + good)
        if np.isfinite(_scene_goals(task, [m], k, straight_tol)[0, 0]):
            good = m
        else:
            bad = m
    return good


def usable_working_tilts(q, straight_tol=0.01):
    """The highest working tilt [rad] of Tilt with a goal at ``q``: above ``alpha_max(q)``
    the goal (the straight rod at ``alpha_0`` after a restabilization below it, at a load
    below full insertion ``1/cos(alpha_0)``) exists up to 43.2, 49.0, 57.1 and 72.9 deg at q
    0.95, 0.6, 0.3 and 0.05; above it there is none. Found on a grid
    of 64 tilts in (alpha_max, pi/2) and refined by bisection; moved inward by 1e-6 rad."""
    from dynamics.equilibrium import alpha_max
    from dynamics.params import spring_stiffness_from_q

    from .arguments import TILT_MAX

    amax = alpha_max(q).alpha_max
    k = spring_stiffness_from_q(q)
    grid = np.linspace(math.nextafter(amax, 2.0), TILT_MAX, 64)
    ok = np.isfinite(_scene_goals("tilt", grid, k, straight_tol)[:, 0])
    if ok.all():
        return TILT_MAX
    if not ok[0]:
        return None
    j = int(np.argmin(ok))  # the first tilt without a goal; grid[j - 1] has one
    a = _goal_edge("tilt", k, straight_tol, good=grid[j - 1], bad=grid[j])
    return max(a - 1e-6, math.nextafter(amax, 2.0))


class EnvConfig:
    """Checked arguments and derived constants of one task (shared by single and vector envs).

    See the task classes (:class:`envs.restabilize.RestabilizeEnv`, ...) for the arguments.
    Everything a scene can be is decided here: a configuration whose tilts (or tilt range)
    leave the usable set is refused with a ``ValueError`` naming the argument and the usable
    range, so that every later ``reset`` succeeds.
    """

    def __init__(self, task: str, **kwargs):
        from dynamics.equilibrium import alpha_max
        from dynamics.params import spring_stiffness_from_q

        self.task = check_choice("task", task, tuple(_TASK_IDS))
        self.spec = TASKS[self.task]
        allowed = dict(COMMON_ARGUMENTS, **TASK_ARGUMENTS[self.task])
        for key in kwargs:
            if key not in allowed:
                other = [t for t, a in TASK_ARGUMENTS.items() if key in a]
                where = (f" (an argument of {', '.join(other)} only)" if other else "")
                raise ValueError(f"argument {key!r} is not allowed for task {self.task!r}"
                                 f"{where}; allowed: {sorted(allowed)}")
        args = dict(allowed, **kwargs)
        self.given = set(kwargs)
        #: the spatial error control's choice of ``n_modes`` (``model="modal"`` or ``"auto"``
        #: with ``n_modes=None`` and ``time_tol > 0``; :class:`envs.spatial.ModesChoice`; for
        #: ``"auto"`` at ``modes_tol = tolerance``), else None
        self.modes_choice = None
        self._probe_kwargs = dict(kwargs)
        # ---- every argument the table bounds alone decide, checked by its row and kept as
        # the attribute of its name (None: derived below); the rest is derived from them
        for name in allowed:
            row = ARGUMENTS[name]
            if row.kind in ("real", "int", "pair", "choice", "bool"):
                setattr(self, name, row.check(args[name]))
        self.k_hat = spring_stiffness_from_q(self.q)
        self.alpha_max = alpha_max(self.q).alpha_max
        if self.reward_horizon is None:
            self.reward_horizon = REWARD_HORIZON[self.task]
        if self.hold_time is None:  # half the axial period
            self.hold_time = math.pi * math.sqrt((1.0 + self.lhat) / self.k_hat)
        alpha = args["alpha"]
        # ---- tilt: the fixed-tilt tasks need a tilt with a goal, at most alpha_max(q);
        # Tilt a working tilt above alpha_max(q) (with a goal) and a range reaching below it
        amax = self.alpha_max
        amax_deg = math.degrees(amax)
        if self.task == "tilt":
            default_alpha = amax + math.radians(3.0)
            goal_hi = usable_working_tilts(self.q, self.straight_tol)
            if goal_hi is None:
                raise ValueError(f"q = {self.q:g} has no working tilt with a goal for task "
                                 f"'tilt' (straight_tol = {self.straight_tol:g}); allowed: q in "
                                 f"[{Q_RANGE[0]:g}, {Q_RANGE[1]:g}]")
            a = check_number("alpha", default_alpha if alpha is None else alpha, amax,
                             goal_hi, low_open=True, unit="rad",
                             note=f"the working tilts with a goal at q = {self.q:g}: above "
                             f"alpha_max, up to {math.degrees(goal_hi):.2f} deg")
            # the default range: 10 deg below the working tilt, and at least 1 deg below
            # alpha_max, so that every working tilt of the documented range is feasible
            lo, hi = ((min(a - math.radians(10.0), amax - math.radians(1.0)), a)
                      if self.tilt_range is None else self.tilt_range)
            lo = max(lo, ARGUMENTS["tilt_range"].low)
            if not lo < amax:
                raise ValueError(
                    f"tilt_range = ({lo:g}, {hi:g}) rad has no tilt below alpha_max(q = "
                    f"{self.q:g}) = {amax:g} rad ({amax_deg:.3f} deg): the task is infeasible; "
                    f"allowed: tilt_range[0] < {amax:g} rad")
            if not hi >= a:
                raise ValueError(f"tilt_range[1] = {hi:g} rad is out of range; allowed: >= "
                                 f"alpha = {a:g} rad (the working tilt)")
            self.usable_alpha = (math.nextafter(amax, 2.0), min(hi, goal_hi))
        else:
            usable = usable_tilts(self.task, self.q, self.straight_tol)
            if usable is None:
                raise ValueError(f"q = {self.q:g} has no usable tilt for task {self.task!r} "
                                 f"(straight_tol = {self.straight_tol:g}); allowed: q in "
                                 f"[{Q_RANGE[0]:g}, {Q_RANGE[1]:g}] with a smaller q")
            self.usable_alpha = usable
            u_lo, u_hi = usable
            if alpha is None:
                a = next(x for x in (math.radians(20.0), 0.75 * amax, 0.5 * (u_lo + u_hi))
                         if u_lo <= x <= u_hi)
            else:
                a = check_number("alpha", alpha, u_lo, u_hi, unit="rad",
                                 note=f"the tilts with a goal at q = {self.q:g}, "
                                 f"straight_tol = {self.straight_tol:g}")
            lo = hi = a
            # no tilt control: its settings as the kernel reads them
            self.max_tilt_rate = 0.0
            self.tilt_tol = 0.0
            self.control_load = True
            self.load_ramp_time = 0.0
        self.alpha = a
        # per-episode randomization of the tilt (alpha_range) must stay in the usable set
        alpha_range = args["alpha_range"]
        if alpha_range is None:
            self.alpha_range = (a, a)
        else:
            u_lo, u_hi = self.usable_alpha
            note = (f"the usable tilts at q = {self.q:g}: "
                    + ("above alpha_max, at most tilt_range[1]" if self.task == "tilt"
                       else "those with a goal"))
            self.alpha_range = check_pair("alpha_range", alpha_range, u_lo, u_hi, "rad", note)
        if self.task == "tilt":
            hi = max(hi, self.alpha_range[1])
        self.tilt_lo, self.tilt_hi = lo, hi
        # ---- Track's reference (the other tasks hold its defaults, unused)
        for name in ("reference_period", "reference_amplitude"):
            if name not in allowed:
                setattr(self, name, ARGUMENTS[name].check(ARGUMENTS[name].default))
        # ---- rewards
        w = dict(DEFAULT_REWARD_WEIGHTS[self.task])
        reward_weights = args["reward_weights"]
        if reward_weights is not None:
            if not isinstance(reward_weights, dict):
                raise ValueError(f"reward_weights = {reward_weights!r} is not allowed; allowed: a "
                                 f"dict with keys in {sorted(w)}")
            for key, val in reward_weights.items():
                if key not in w:
                    raise ValueError(f"reward_weights has the key {key!r}; allowed: "
                                     f"{sorted(w)}")
                w[key] = ARGUMENTS["reward_weights"].check_entry(f"reward_weights[{key!r}]",
                                                                 val)
        self.reward_weights = w
        # ---- model
        self.model_kind, self.model_modes, self.substep_scale = self._resolve_model()
        #: the error control of the Ritz model [lbar/T0] (0: fixed substeps); the reference is
        #: the converged route, N = 12 at REFERENCE_TIME_TOL whatever ``time_tol`` says
        self.model_time_tol = (self.time_tol if self.model_kind in ("modal", "auto")
                               else REFERENCE_TIME_TOL if self.model_kind == "reference"
                               else 0.0)
        self.dynamic = self.model_kind != "quasistatic"
        self.adaptive = self.model_kind == "auto"
        if self.dynamic:
            from dynamics.model import make_model, make_work, state_size

            self.rod_model = make_model(self.model_modes, substep_scale=self.substep_scale,
                                        time_tol=self.model_time_tol)
            self.n_dyn = state_size(self.model_modes)
            self.work_size = make_work(self.rod_model).shape[0]
            self.projection = _modal_projection(self.rod_model)
        else:
            self.rod_model = None
            self.n_dyn = 0
            self.work_size = 1
        self.episode_size = kernels.E_DYN + self.n_dyn
        # ---- the oracle's per-scene goal, cached on a grid of the tilts an episode can have
        self._build_scene_grid()
        # ---- tables and bounds
        self.p_bound = 1.0 / math.cos(max(self.tilt_hi, self.alpha_range[1]))
        self._table = None
        # one table for every tilt an episode can have, so that the grid (hence every
        # interpolated number) does not depend on the history of the draws
        self._ensure_table(min(self.tilt_lo, self.alpha_range[0]),
                           max(self.tilt_hi, self.alpha_range[1]))
        self.action_dim = 2 if (self.task == "tilt" and self.control_load) else 1
        self.bounds = self._bounds()
        #: the observation space's bounds: the raw bounds divided by the scales (float32)
        self.obs_scale = self.bounds[2].copy()
        self.obs_low = (self.bounds[0] / self.obs_scale).astype(np.float32)
        self.obs_high = (self.bounds[1] / self.obs_scale).astype(np.float32)
        self.observation_noise = self._noise(args["observation_noise"])
        self.consts_template = self._build_consts()
        if self.task == "tilt" and not self.control_load and self.model_kind == "quasistatic":
            self._check_fixed_ramp()

    def _check_fixed_ramp(self):
        """Tilt with ``control_load=False`` on the quasi-static model: refuse a fixed load
        ramp that ends every episode on its first step (``quasistatic_invalid`` whatever the
        tilt action, at either end of ``alpha_range``): at q 0.055 and 64.5 deg the default
        20 T0 ramp has ``delta`` 0.063 > ``validity_tol`` 0.05 from the first step."""
        episode = np.zeros(self.episode_size)
        obs = np.zeros(kernels.NO, dtype=np.float32)
        info = np.zeros(kernels.NI)
        worst = 0.0  # the smallest first-step delta over the actions, largest over the tilts
        for alpha in sorted(set(self.alpha_range)):
            c = self.consts_template.copy()
            self.apply_scene(c, dict(alpha=alpha, reference_period=self.reference_period[0],
                                     reference_amplitude=self.reference_amplitude[0],
                                     damping=self.damping))
            best = math.inf
            for a in (-1.0, 0.0, 1.0):
                kernels.reset_scene(c, episode, self._table.tab, self.bounds, obs, info)
                out = kernels.step_qs(np.array([a]), c, episode, self._table.tab, self.bounds,
                                      obs, info)
                if out != kernels.OUTCOME_QS_INVALID:
                    best = -1.0
                    break
                best = min(best, info[kernels.I_DEVIATION])
            worst = max(worst, best)
        if worst > 0.0:
            need = self.load_ramp_time * worst / self.validity_tol
            raise ValueError(
                f"load_ramp_time = {self.load_ramp_time:g} T0 is out of range with "
                f"control_load=False on model='quasistatic': its fixed load ramp breaks the "
                f"quasi-static validity on the first step whatever the tilt action (delta "
                f"{worst:.3g} > validity_tol {self.validity_tol:g} at q = {self.q:g}); "
                f"allowed: load_ramp_time > {need:.3g} T0, or model='auto'")

    def _noise(self, value):
        """``observation_noise``: one standard deviation, or one per observed quantity."""
        row = ARGUMENTS["observation_noise"]
        if np.ndim(value) == 0:
            return np.full(kernels.NO, row.check_entry("observation_noise", value))
        vals = list(value) if not isinstance(value, (str, bytes)) else [value]
        if len(vals) != kernels.NO:
            raise ValueError(f"observation_noise has {len(vals)} entries; allowed: a number "
                             f"or {kernels.NO} numbers (one per observed quantity), each in "
                             f"{row.bounds_text()}")
        return np.array([row.check_entry(f"observation_noise[{i}]", v)
                         for i, v in enumerate(vals)])

    # ------------------------------------------------------------------ scene cache
    def _build_scene_grid(self):
        """The oracle's goal on a grid of the target tilts (``alpha_range``): exact for a
        fixed tilt, else linearly interpolated between tilts at most 0.01 deg apart (checked
        finite at every node here, so every draw has a goal)."""
        lo, hi = self.alpha_range
        n = 1 if hi == lo else min(SCENE_GRID_MAX,
                                   max(2, int(math.ceil((hi - lo) / SCENE_GRID_STEP)) + 1))
        alphas = np.linspace(lo, hi, n) if n > 1 else np.array([lo])
        goals = _scene_goals(self.task, alphas, self.k_hat, self.straight_tol)
        bad = ~np.isfinite(goals[:, 0])
        if bad.any():
            name = "alpha" if n == 1 else "alpha_range"
            raise ValueError(
                f"{name} = {self.alpha if n == 1 else self.alpha_range} rad has a tilt without a "
                f"goal ({alphas[bad][0]:g} rad: the oracle finds no restabilized straight rod "
                f"there at q = {self.q:g}); allowed: tilts in the usable range "
                f"[{self.usable_alpha[0]:g}, {self.usable_alpha[1]:g}] rad")
        self.scene_alphas = alphas
        self.scene_goals = goals
        self._scene_rows = [tuple(map(float, r)) for r in goals]  # fast scalar access
        self._scene_a0 = float(alphas[0])
        self._scene_da = float(alphas[1] - alphas[0]) if n > 1 else 1.0

    def scene_goal(self, alpha):
        """``(p_goal, u2_track_max, theta_track_max)`` at target tilt ``alpha`` from the
        cache (interpolated), or computed if ``alpha`` is off its grid (a reset option)."""
        rows = self._scene_rows
        n = len(rows)
        if n == 1:
            if alpha == self._scene_a0:
                return rows[0]
        else:
            x = (alpha - self._scene_a0) / self._scene_da
            if -1e-9 <= x <= n - 1 + 1e-9:
                x = min(max(x, 0.0), n - 1.0)
                i = min(int(x), n - 2)
                f = x - i
                g0, u0, t0 = rows[i]
                g1, u1, t1 = rows[i + 1]
                return ((1 - f) * g0 + f * g1, (1 - f) * u0 + f * u1, (1 - f) * t0 + f * t1)
        out = _scene_goals(self.task, [alpha], self.k_hat, self.straight_tol)[0]
        return float(out[0]), float(out[1]), float(out[2])

    # ------------------------------------------------------------------ model choice
    def _resolve_model(self):
        if self.model == "quasistatic":
            return "quasistatic", 0, 0.0
        if self.model == "reference":
            return "reference", REFERENCE_MODES, REFERENCE_SUBSTEP_SCALE
        # "modal", and the dynamic part of "auto" (the adaptive model): N given, or chosen by
        # the spatial error control (envs/spatial.py) on probes of this configuration, for
        # ``modes_tol`` (modal) or ``tolerance`` (auto; a tolerance above modes_tol's range
        # gives that range's N: the fewest modes the probes can vouch for), stepped at
        # ``time_tol``. Only auto on fixed substeps (time_tol = 0) reads the measured table
        # (envs/fidelity.py), whose rows say which (N, substep scale) meets the tolerance on
        # its benchmark scenes.
        if self.model == "modal" or self.time_tol > 0.0 or self.n_modes is not None:
            from dynamics.model import DEFAULT_SETTINGS

            n_modes = self.n_modes
            if n_modes is None:
                from .spatial import choose_modes

                modes_tol = (self.modes_tol if self.model == "modal"
                             else min(self.tolerance, ARGUMENTS["modes_tol"].high))
                self.modes_choice = choose_modes(self.task, self._probe_kwargs, modes_tol,
                                                 self.time_tol)
                n_modes = self.modes_choice.n_modes
            return self.model, n_modes, DEFAULT_SETTINGS["substep_scale"]
        from .fidelity import choose_model, load_table

        rows = [r for r in load_table()[0] if r["model"] != "quasistatic"]
        choice = choose_model(self.tolerance, dt=self.dt,
                              ramp_time=self._fastest_ramp_time(), rows=rows)
        return "auto", choice.n_modes, choice.substep_scale

    def _fastest_ramp_time(self):
        """The shortest time [T0] in which the action can ramp the load to ``1/cos(alpha)``."""
        return 1.0 / (math.cos(self.alpha) * self.max_load_rate)

    # ------------------------------------------------------------------ oracle tables
    def _ensure_table(self, lo, hi):
        from .oracle_tables import oracle_table

        if self._table is not None and self._table.covers(lo, hi):
            return
        if self._table is not None:
            lo = min(lo, self._table.alpha0)
            hi = max(hi, self._table.alpha0 + self._table.dalpha * (self._table.tab.shape[1] - 1))
        p_top = 0.995 / math.cos(hi)
        self._table = oracle_table(self.q, self.lhat, lo, hi, p_top)
        self.p_bound = max(self.p_bound, 1.0 / math.cos(hi))
        if getattr(self, "consts_template", None) is not None:  # grown by a reset option
            self._write_table_grid(self.consts_template)

    @property
    def table(self):
        return self._table

    # ------------------------------------------------------------------ packed constants
    def _build_consts(self):
        c = np.zeros(kernels.NC)
        c[kernels.C_TASK] = _TASK_IDS[self.task]
        c[kernels.C_DYNAMIC] = 1.0 if self.dynamic else 0.0
        c[kernels.C_DT] = self.dt
        c[kernels.C_K] = self.k_hat
        c[kernels.C_LHAT] = self.lhat
        c[kernels.C_DAMP] = self.damping
        c[kernels.C_QSP0:kernels.C_QSP0 + 3] = (self.k_hat, self.lhat, 0.01)
        c[kernels.C_DYP0:kernels.C_DYP0 + 3] = (self.k_hat, self.lhat, self.damping)
        c[kernels.C_RATE_P] = self.max_load_rate
        c[kernels.C_ALPHA_LO] = self.tilt_lo
        c[kernels.C_ALPHA_HI] = self.tilt_hi
        c[kernels.C_RATE_A] = self.max_tilt_rate
        c[kernels.C_ALPHA_START] = self.alpha
        c[kernels.C_ALPHA_TARGET] = self.alpha
        c[kernels.C_STRAIGHT_TOL] = self.straight_tol
        c[kernels.C_SETTLE_TOL] = self.settle_tol
        c[kernels.C_HOLD_TIME] = self.hold_time
        c[kernels.C_VALIDITY_TOL] = self.validity_tol
        c[kernels.C_TILT_TOL] = self.tilt_tol
        c[kernels.C_JUMP_DWELL] = self.jump_dwell
        c[kernels.C_CONTROL_LOAD] = 1.0 if self.control_load else 0.0
        c[kernels.C_LOAD_RAMP_TIME] = self.load_ramp_time if self.load_ramp_time > 0 else 1.0
        c[kernels.C_LOAD_MARGIN] = self.load_margin
        c[kernels.C_REF_PERIOD] = self.reference_period[0]
        c[kernels.C_REF_AMP_FRACTION] = self.reference_amplitude[0]
        c[kernels.C_REWARD_HORIZON] = self.reward_horizon
        c[kernels.C_DEVIATION_SCALE] = self.deviation_scale
        c[kernels.C_N_ACTIONS] = 2.0 if (self.task == "tilt" and self.control_load) else 1.0
        c[kernels.C_ALPHA_DRAW_LO], c[kernels.C_ALPHA_DRAW_HI] = self.alpha_range
        c[kernels.C_PERIOD_DRAW_LO], c[kernels.C_PERIOD_DRAW_HI] = self.reference_period
        c[kernels.C_AMP_DRAW_LO], c[kernels.C_AMP_DRAW_HI] = self.reference_amplitude
        c[kernels.C_SCENE_A0] = self._scene_a0
        c[kernels.C_SCENE_DA] = self._scene_da
        c[kernels.C_SCENE_N] = self.scene_goals.shape[0]
        c[kernels.C_FIXED_TILT] = 1.0 if self.spec.fixed_tilt else 0.0
        c[kernels.C_SETTLE_HOLD] = self.hold_time
        self.n_draws = sum(int(r[1] != r[0]) for r in
                           (self.alpha_range, self.reference_period, self.reference_amplitude))
        for name, val in self.reward_weights.items():
            c[getattr(kernels, "C_W_" + name.upper())] = val
        self._write_table_grid(c)
        return c

    def _write_table_grid(self, c):
        a0, da, na, p0, dp, npnt = self._table.grid
        c[kernels.C_TAB_A0] = a0
        c[kernels.C_TAB_DA] = da
        c[kernels.C_TAB_NA] = na
        c[kernels.C_TAB_P0] = p0
        c[kernels.C_TAB_DP] = dp
        c[kernels.C_TAB_NP] = npnt

    def _bounds(self):
        """(3, NO): raw lower and upper bounds of each observed quantity (values are clipped
        to them) and its scale (:func:`observation_scales`)."""
        b = np.zeros((3, kernels.NO))
        lh = self.lhat
        rp = self.max_load_rate
        ra = max(self.max_tilt_rate, 1e-6)
        # the load's bound at every tilt an episode can have, a reset option's `alpha`
        # included (up to the usable tilts' end; Tilt: its tilt range's): the space is fixed
        # here, while the oracle's table grows only when an option asks
        option_hi = self.tilt_hi if self.task == "tilt" else self.usable_alpha[1]
        pb = max(self.p_bound, 1.0 / math.cos(max(option_hi, self.alpha_range[1])))
        # the tip lies within the outside length L = 1 - l_in <= 1 + lhat of the exit:
        # u1 = x_tip - 1 in [-2 - lhat, lhat], |u2| <= 1 + lhat (the bounds of lhat <= 1 kept)
        u1_hi = max(1.0, lh)
        u2_b = max(2.0, 1.0 + lh)
        common = [(0.0, pb), (-rp, rp), (0.0, _HALF_PI), (-ra, ra), (-lh, 1.0), (-4.0 - lh, u1_hi),
                  (-u2_b, u2_b), (-2 * math.pi, 2 * math.pi), (-20.0, 20.0), (-50.0, 50.0),
                  (-lh, 1.0), (-u2_b, u2_b), (-10.0, 10.0)]
        extra = self.spec.extra_obs_bounds(pb)
        for i, (lo, hi) in enumerate(common + extra):
            b[0, i] = lo
            b[1, i] = hi
        b[2] = observation_scales(self.task, max_load_rate=self.max_load_rate,
                                  max_tilt_rate=self.max_tilt_rate,
                                  reward_horizon=self.reward_horizon)
        return b

    def spaces(self):
        from gymnasium import spaces

        obs = spaces.Box(self.obs_low, self.obs_high, dtype=np.float32)
        act = spaces.Box(-1.0, 1.0, shape=(self.action_dim,), dtype=np.float32)
        return obs, act

    # ------------------------------------------------------------------ episodes
    def draw_scene(self, rng, options: dict | None):
        """The episode's scene from ``options`` and the randomization ranges, drawn from
        ``rng`` in a fixed order (alpha, then the reference period, amplitude, damping).

        Options (all optional): ``alpha`` (a tilt [rad] or a range (lo, hi)),
        ``reference_period`` [T0] and ``reference_amplitude`` (a number or a range; Track
        only: another task's reset refuses them, as its constructor does), ``damping`` (a
        number or a range). Ranges are drawn uniformly. Returns a dict.
        """
        if not options:  # the fast path of every autoreset
            return dict(alpha=self._draw(rng, self.alpha_range),
                        reference_period=self._draw(rng, self.reference_period),
                        reference_amplitude=self._draw(rng, self.reference_amplitude),
                        damping=self.damping)
        options = dict(options)
        # the reference's options are Track's, as its constructor keywords are
        allowed = {"alpha", "damping"} | ({"reference_period", "reference_amplitude"}
                                          & set(TASK_ARGUMENTS[self.task]))
        for key in options:
            if key not in allowed:
                raise ValueError(f"reset option {key!r} is not allowed for task "
                                 f"{self.task!r}; allowed: {sorted(allowed)}")
        if "alpha" in options:
            u_lo, u_hi = self.usable_alpha
            if self.task == "tilt":  # the tilt range is fixed at construction
                u_hi = self.tilt_hi
            a_range = check_pair("alpha", options["alpha"], u_lo, u_hi, "rad",
                                 f"the usable tilts at q = {self.q:g}")
        else:
            a_range = self.alpha_range
        alpha = self._draw(rng, a_range)
        per = (ARGUMENTS["reference_period"].check(options["reference_period"])
               if "reference_period" in options else self.reference_period)
        period = self._draw(rng, per)
        amp = (ARGUMENTS["reference_amplitude"].check(options["reference_amplitude"])
               if "reference_amplitude" in options else self.reference_amplitude)
        amplitude = self._draw(rng, amp)
        row = ARGUMENTS["damping"]  # as a range: a number or a pair in its bounds
        dm = (check_pair("damping", options["damping"], row.low, row.high)
              if "damping" in options else (self.damping, self.damping))
        damping = self._draw(rng, dm)
        return dict(alpha=alpha, reference_period=period, reference_amplitude=amplitude,
                    damping=damping)

    @staticmethod
    def _draw(rng, lo_hi):
        """A uniform draw from ``(lo, hi)`` (``lo`` itself when ``lo == hi``: no draw).
        ``lo + (hi - lo) u`` is how ``Generator.uniform`` draws, without its call cost."""
        lo, hi = lo_hi
        return lo if hi == lo else lo + (hi - lo) * rng.random()

    def apply_scene(self, consts_row, scene):
        """Write a drawn scene into one row of packed constants: the tilt (held fixed for the
        whole episode by the fixed-tilt tasks), the oracle's goal from the scene cache, the
        reference and the damping (tables grown if needed)."""
        a = scene["alpha"]
        if self.task == "tilt":
            lo, hi = self.tilt_lo, self.tilt_hi
        else:
            lo = hi = a
        consts_row[kernels.C_ALPHA_LO] = lo
        consts_row[kernels.C_ALPHA_HI] = hi
        if not self._table.covers(lo, hi):
            self._ensure_table(lo, hi)
            self._write_table_grid(consts_row)
        goal, u2m, th_end = self.scene_goal(a)
        if not math.isfinite(goal):
            raise ValueError(f"alpha = {a:g} rad has no goal at q = {self.q:g}; allowed: the "
                             f"usable tilts [{self.usable_alpha[0]:g}, "
                             f"{self.usable_alpha[1]:g}] rad")
        consts_row[kernels.C_P_GOAL] = goal
        consts_row[kernels.C_U2_TRACK_MAX] = u2m
        consts_row[kernels.C_THETA_TRACK_MAX] = th_end
        consts_row[kernels.C_ALPHA_START] = a
        consts_row[kernels.C_ALPHA_TARGET] = a
        consts_row[kernels.C_REF_PERIOD] = scene["reference_period"]
        consts_row[kernels.C_REF_AMP_FRACTION] = scene["reference_amplitude"]
        consts_row[kernels.C_DAMP] = scene["damping"]
        consts_row[kernels.C_DYP0 + 2] = scene["damping"]

    def model_arrays(self):
        m = self.rod_model
        return (m.xi, m.weights, m.integ, m.phi, m.dphi_exit, m.phi_tip, m.settings)

    def describe(self) -> dict:
        return dict(task=self.task, q=self.q, alpha=self.alpha, alpha_max=self.alpha_max,
                    lhat=self.lhat, damping=self.damping, dt=self.dt, model=self.model_kind,
                    n_modes=self.model_modes, substep_scale=self.substep_scale,
                    modes_error_estimate=(math.nan if self.modes_choice is None
                                          else self.modes_choice.error_estimate),
                    time_tol=self.model_time_tol, max_load_rate=self.max_load_rate,
                    max_tilt_rate=self.max_tilt_rate,
                    tilt_range=(self.tilt_lo, self.tilt_hi), straight_tol=self.straight_tol,
                    settle_tol=self.settle_tol, hold_time=self.hold_time,
                    validity_tol=self.validity_tol, reward_weights=dict(self.reward_weights))


def check_action(action, shape):
    """``action`` as a float64 array of exactly ``shape``, numeric and finite, or a
    ``ValueError`` naming ``action`` (no reshaping, no truncation, no string parsing)."""
    if type(action) is np.ndarray and action.shape == shape and action.dtype.kind == "f":
        if action.size <= 4:  # a Python loop is 10x cheaper than a numpy reduction here
            for value in action.ravel().tolist():
                if not math.isfinite(value):
                    break
            else:
                return action
        else:
            total = float(action.sum())  # finite iff every entry is (else checked exactly)
            if total - total == 0.0 or np.isfinite(action).all():
                return action
        raise ValueError(f"action = {action.tolist()} is not finite; allowed: finite values "
                         "in [-1, 1] (values outside are clipped)")
    if isinstance(action, (str, bytes, dict)):
        raise ValueError(f"action = {action!r} is not allowed; allowed: an array of shape "
                         f"{shape} of finite numbers (values outside [-1, 1] are clipped)")
    arr = np.asarray(action)
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"action = {action!r} (dtype {arr.dtype}) is not numeric; allowed: an "
                         f"array of shape {shape} of finite numbers")
    if arr.shape != shape:
        raise ValueError(f"action has shape {arr.shape}; allowed: {shape} (finite numbers, "
                         "values outside [-1, 1] are clipped)")
    arr = arr.astype(np.float64, copy=False)
    if not np.isfinite(arr).all():
        raise ValueError(f"action = {arr.tolist()} is not finite; allowed: finite values in "
                         "[-1, 1] (values outside are clipped)")
    return arr


def _signature():
    """``EnvConfig.__init__``'s signature from the argument tables (every task's arguments;
    a task refuses the others' at run time), for tools that read it (training configs)."""
    P = inspect.Parameter
    params = [P("self", P.POSITIONAL_OR_KEYWORD), P("task", P.POSITIONAL_OR_KEYWORD)]
    seen = dict(COMMON_ARGUMENTS)
    for extra in TASK_ARGUMENTS.values():
        seen.update(extra)
    params += [P(name, P.KEYWORD_ONLY, default=default) for name, default in seen.items()]
    return inspect.Signature(params)


EnvConfig.__init__.__signature__ = _signature()


def _make_info(info_row, outcome: int) -> dict:
    """The step's ``info``: every entry of the kernel's info row by name (``reward_<term>``
    for the reward terms, see :data:`envs._kernels.INFO_KEYS`) and the ``outcome`` name."""
    d = dict(zip(kernels.INFO_KEYS, info_row.tolist()))
    d["outcome"] = kernels.OUTCOME_NAMES[outcome]
    return d


def _import_gym():
    import gymnasium

    return gymnasium


def _import_time_limit():
    from gymnasium.wrappers import TimeLimit

    return TimeLimit


_TimeLimit = _import_time_limit()
#: The code of ``TimeLimit.reset``: its frames on the call stack of a reset are the
#: ``TimeLimit`` wrappers calling it (:meth:`RodSleeveEnv._find_time_limit`).
_TIME_LIMIT_RESET = _TimeLimit.reset.__code__
#: How many calling frames that search looks at (the wrappers between ``TimeLimit`` and the
#: env take about five: ``OrderEnforcing``, ``PassiveEnvChecker``, ``Wrapper.reset``).
_TIME_LIMIT_SEARCH_DEPTH = 32


class RodSleeveEnv(_import_gym().Env):
    """Base of the three tasks: one rod, one compiled kernel call per step.

    Subclasses set ``task`` and document themselves; see :class:`EnvConfig` for arguments.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}
    task = "restabilize"

    @property
    def max_episode_steps(self) -> int | None:
        """The episode length [control steps] at which the env truncates: that step returns
        ``truncated = True`` and ``info["outcome"] == "truncated"``. The smallest of the
        constructor's ``max_episode_steps`` and the limits of the Gymnasium ``TimeLimit``
        wrappers that call this env's ``reset`` (``gymnasium.make``'s registered limit, or
        its ``max_episode_steps=K``), found on the call stack at the first ``reset()`` and
        at every seeded one; ``None``: no limit (a bare env, or ``make(...,
        max_episode_steps=-1)``). Settable (the env's own limit)."""
        return None if self._time_limit == math.inf else int(self._time_limit)

    @max_episode_steps.setter
    def max_episode_steps(self, steps):
        self._own_limit = (math.inf if steps is None else
                           check_int("max_episode_steps", steps, 1))
        self._time_limit = min(self._own_limit, self._wrapper_limit)

    #: The older name of :attr:`max_episode_steps`.
    time_limit = max_episode_steps

    def _find_time_limit(self):
        """Read the limits of the ``TimeLimit`` wrappers whose ``reset`` is on the call stack
        (called from :meth:`reset`; the wrappers themselves cannot be reached from inside)."""
        limit = math.inf
        try:
            frame = sys._getframe(2)  # the caller of reset()
        except ValueError:
            frame = None
        for _ in range(_TIME_LIMIT_SEARCH_DEPTH):
            if frame is None:
                break
            if frame.f_code is _TIME_LIMIT_RESET:
                wrapper = frame.f_locals.get("self")
                if isinstance(wrapper, _TimeLimit) and wrapper.unwrapped is self:
                    limit = min(limit, wrapper._max_episode_steps)
            frame = frame.f_back
        self._wrapper_limit = limit
        self._time_limit = min(self._own_limit, limit)
        self._limit_checked = True

    def __init__(self, render_mode: str | None = None, max_episode_steps: int | None = None,
                 **kwargs):
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.render_mode = render_mode
        self.config = EnvConfig(self.task, **kwargs)
        cfg = self.config
        self.observation_space, self.action_space = cfg.spaces()
        self._consts = cfg.consts_template.copy()
        self._episode = np.zeros(cfg.episode_size)
        self._obs = np.zeros(kernels.NO, dtype=np.float32)
        self._info = np.zeros(kernels.NI)
        self._act = np.zeros(2)
        self._tab = cfg.table.tab
        self._bounds = cfg.bounds
        if cfg.dynamic:
            self._margs = cfg.model_arrays()
            self._work = np.zeros(cfg.work_size)
        self._outcome = kernels.OUTCOME_INVALID  # until reset
        self._has_episode = False
        self._steps = 0
        self._wrapper_limit = math.inf
        self._limit_checked = False
        self.max_episode_steps = max_episode_steps
        self._draws = np.zeros(max(cfg.n_draws, 1))
        self._n_draws = range(cfg.n_draws)
        self._delay = np.zeros((cfg.action_delay, 2)) if cfg.action_delay else None
        self._delay_slot = 0
        self._noisy = bool(cfg.observation_noise.any())
        self._renderer = None
        self.scene = None

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:  # what gymnasium.Env.reset does, with the fast seeding
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        if seed is not None or not self._limit_checked:
            self._find_time_limit()
        cfg = self.config
        c = self._consts
        if not options:  # the fast path: draws in Python, the scene and goal in the kernel
            draws = self._draws
            if cfg.n_draws:
                rng = self.np_random
                for k in self._n_draws:  # the numbers of rng.random(n_draws), one by one
                    draws[k] = rng.random()
            rc = kernels.reset_drawn(cfg.consts_template, cfg.scene_goals, draws, c,
                                     self._episode, self._tab, self._bounds, self._obs,
                                     self._info)
            alpha = c.item(kernels.C_ALPHA_START)
            self.scene = scene = {"alpha": alpha,
                                  "reference_period": c.item(kernels.C_REF_PERIOD),
                                  "reference_amplitude": c.item(kernels.C_REF_AMP_FRACTION),
                                  "damping": cfg.damping}
        else:
            self.scene = scene = cfg.draw_scene(self.np_random, options)
            c[:] = cfg.consts_template
            cfg.apply_scene(c, scene)
            self._tab = cfg.table.tab  # grown if the options ask for a tilt beyond it
            rc = kernels.reset_scene(c, self._episode, self._tab, self._bounds, self._obs,
                                     self._info)
            alpha = c.item(kernels.C_ALPHA_START)
        if rc != 0:  # not reached: EnvConfig refuses scenes without a goal
            raise RuntimeError(f"the scene {scene} has no goal at q = {cfg.q:g}")
        self._outcome = kernels.OUTCOME_RUNNING
        self._has_episode = True
        self._steps = 0
        if self._delay is not None:
            self._delay[:] = 0.0
            self._delay_slot = 0
        if self._noisy:
            self._add_noise(self._obs)
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), {"p_goal": c.item(kernels.C_P_GOAL), "alpha": alpha,
                                  "p_max": c.item(kernels.C_P_MAX), "scene": scene.copy(),
                                  "model": cfg.model_kind, "n_modes": cfg.model_modes}

    def step(self, action):
        cfg = self.config
        a = self._act
        a[:cfg.action_dim] = check_action(action, (cfg.action_dim,))
        if self._outcome == kernels.OUTCOME_INVALID:
            raise RuntimeError("step() called before reset(); call reset() first")
        if self._outcome != kernels.OUTCOME_RUNNING:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        if self._delay is not None:  # apply the action given action_delay steps ago
            slot = self._delay_slot
            a_new = a.copy()
            a[:] = self._delay[slot]
            self._delay[slot] = a_new
            self._delay_slot = (slot + 1) % cfg.action_delay
        if cfg.adaptive:
            out = kernels.step_auto(a, self._consts, self._episode, self._tab, self._bounds,
                                    *self._margs, cfg.projection, self._work, self._obs,
                                    self._info)
        elif cfg.dynamic:
            out = kernels.step_dyn(a, self._consts, self._episode, self._tab, self._bounds,
                                   *self._margs, self._work, self._obs, self._info)
        else:
            out = kernels.step_qs(a, self._consts, self._episode, self._tab, self._bounds,
                                  self._obs, self._info)
        self._outcome = out
        self._steps += 1
        if self._noisy:
            self._add_noise(self._obs)
        info = _make_info(self._info, out)
        # as Gymnasium's TimeLimit: the step that reaches the limit is truncated even when
        # it also terminates (both flags; the outcome stays the terminal one)
        truncated = self._steps >= self._time_limit
        if truncated and out == kernels.OUTCOME_RUNNING:
            info["outcome"] = kernels.OUTCOME_NAMES[kernels.OUTCOME_TRUNCATED]
        if self.render_mode == "human":
            self.render()
        return (self._obs.copy(), float(self._info[kernels.I_REWARD]),
                out != kernels.OUTCOME_RUNNING, truncated, info)

    def _add_noise(self, obs):
        noise = self.np_random.normal(0.0, 1.0, kernels.NO) * self.config.observation_noise
        np.clip(obs + noise, self.config.obs_low, self.config.obs_high, out=noise)
        obs[:] = noise

    # ------------------------------------------------------------------ state access
    @property
    def outcome(self) -> str:
        """``running``, ``success`` or a failure name (``ejected``, ``jumped``,
        ``fully_inserted``, ``diverged``, ``quasistatic_invalid``)."""
        return kernels.OUTCOME_NAMES[self._outcome]

    @property
    def time(self) -> float:
        return float(self._episode[kernels.E_T])

    def get_state(self) -> dict:
        """A copy of the full episode state (for rendering and for restoring)."""
        return dict(consts=self._consts.copy(), episode=self._episode.copy(), outcome=self._outcome)

    def quasistatic_state(self) -> np.ndarray:
        from dynamics.quasistatic import QS_STATE_SIZE

        return self._episode[kernels.E_QS:kernels.E_QS + QS_STATE_SIZE].copy()

    def model_state(self) -> np.ndarray | None:
        """The Ritz model's packed state (``None`` for the quasistatic fidelity; with
        ``model="auto"`` it is meaningful only while ``info["dynamic_active"]``)."""
        return self._episode[kernels.E_DYN:].copy() if self.config.dynamic else None

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            return None
        if not self._has_episode:  # no episode yet: nothing to draw
            raise RuntimeError("render() called before reset(); call reset() first")
        from .rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.config)
        frame = self._renderer.draw(self._consts, self._episode, self._info)
        if self.render_mode == "human":
            self._renderer.show(frame)
            return None
        return frame

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
