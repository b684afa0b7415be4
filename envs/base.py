"""The shared base of the rod-sleeve environments: arguments, scene, spaces, step and reset.

:class:`EnvConfig` checks the constructor arguments (``ValueError`` naming the argument and
its allowed range, through :mod:`dynamics.validation`), asks the oracle whether the task is
feasible, builds the oracle tables, the model and the packed constants of
:mod:`envs._kernels`, and draws the per-episode scene. :class:`RodSleeveEnv` (one rod) and
:class:`envs.vector.RodSleeveVectorEnv` (a batch) both use it, and both step through the same
compiled kernel, so that a vector env and single envs stepped alike agree exactly.

Units everywhere: lengths in ``lbar``, time in ``T0 = lbar^2 sqrt(gamma/B)``, the load
``p = P/(k lbar)``, tilts in radians (the command line takes degrees).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dynamics.validation import check_choice, check_int, check_real

from . import _kernels as K

__all__ = ["EnvConfig", "RodSleeveEnv", "MODELS", "DEFAULT_REWARD_WEIGHTS", "OBS_NAMES"]

MODELS = ("quasistatic", "modal", "reference", "auto")

#: Settings of ``model="reference"``: the converged end of the modal family.
REFERENCE_MODES = 16
REFERENCE_SUBSTEP_SCALE = 0.05

#: Default reward weights per task (keys are the ``reward_<name>`` terms in ``info``).
DEFAULT_REWARD_WEIGHTS = {
    "restabilize": dict(time=1.0, progress=10.0, deviation=10.0, action=0.01, tilt=0.0,
                        tracking=0.0, success=10.0, failure=10.0),
    "tilt": dict(time=1.0, progress=10.0, deviation=10.0, action=0.01, tilt=10.0,
                 tracking=0.0, success=10.0, failure=10.0),
    "track": dict(time=0.0, progress=0.0, deviation=0.0, action=0.01, tilt=0.0,
                  tracking=1.0, success=0.0, failure=10.0),
}

#: Names of the 13 common observation entries (the last three are task-specific).
OBS_NAMES = ("p", "p_rate", "alpha", "alpha_rate", "l_in", "u1", "u2", "theta_tip",
             "l_in_rate", "u2_rate", "l_eq", "u2_eq", "omega2_1")

_TASK_IDS = {"restabilize": K.TASK_RESTABILIZE, "tilt": K.TASK_TILT, "track": K.TASK_TRACK}
_HALF_PI = 0.5 * math.pi


def _pair(name, value, low, high, unit=""):
    """A (lo, hi) pair or a scalar (lo = hi), each in [low, high]."""
    if np.ndim(value) == 0:
        v = check_real(name, value, low, high, unit=unit)
        return v, v
    vals = list(value)
    if len(vals) != 2:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: a number or a pair "
                         f"(low, high) in [{low:g}, {high:g}] {unit}".rstrip())
    lo = check_real(f"{name}[0]", vals[0], low, high, unit=unit)
    hi = check_real(f"{name}[1]", vals[1], lo, high, unit=unit)
    return lo, hi


class EnvConfig:
    """Checked arguments and derived constants of one task (shared by single and vector envs).

    See the task classes (:class:`envs.restabilize.RestabilizeEnv`, ...) for the arguments.
    """

    def __init__(self, task: str, *, q=0.3, alpha=None, lhat=0.5, damping=0.05, dt=0.05,
                 model="modal", n_modes=4, tolerance=1e-3, max_load_rate=1.0,
                 max_tilt_rate=math.radians(10.0), reward_weights=None, straight_tol=0.01,
                 settle_tol=0.01, hold_time=None, validity_tol=0.05, jump_dwell=1.0,
                 load_margin=0.25, alpha_range=None, tilt_range=None, tilt_tol=math.radians(0.5),
                 control_load=True, load_ramp_time=20.0, reference_period=20.0,
                 reference_amplitude=0.6):
        from dynamics.equilibrium import alpha_max
        from dynamics.params import spring_stiffness_from_q
        from dynamics.quasistatic import ALPHA_MIN

        self.task = check_choice("task", task, tuple(_TASK_IDS))
        self.q = check_real("q", q, 0.0, 1.0, low_open=True, high_open=True)
        self.k_hat = spring_stiffness_from_q(self.q)
        self.alpha_max = alpha_max(self.q).alpha_max
        self.lhat = check_real("lhat", lhat, 0.0, 4.0, unit="lbar")
        self.damping = check_real("damping", damping, 0.0, 10.0)
        self.dt = check_real("dt", dt, 0.0, 1.0, low_open=True, unit="T0")
        self.model = check_choice("model", model, MODELS)
        self.n_modes = check_int("n_modes", n_modes, 1, 32)
        self.tolerance = check_real("tolerance", tolerance, 0.0, low_open=True, unit="lbar")
        self.max_load_rate = check_real("max_load_rate", max_load_rate, 0.0, 100.0,
                                        low_open=True, unit="1/T0")
        self.straight_tol = check_real("straight_tol", straight_tol, 1e-4, 0.1, unit="lbar")
        self.settle_tol = check_real("settle_tol", settle_tol, 1e-5, 0.5, unit="lbar")
        self.validity_tol = check_real("validity_tol", validity_tol, 1e-4, 10.0, unit="lbar")
        self.jump_dwell = check_real("jump_dwell", jump_dwell, 0.0, 100.0, unit="T0")
        self.load_margin = check_real("load_margin", load_margin, 0.0, 0.9)
        axial_half_period = math.pi * math.sqrt((1.0 + self.lhat) / self.k_hat)
        self.hold_time = (axial_half_period if hold_time is None else
                          check_real("hold_time", hold_time, 0.0, 1000.0, unit="T0"))
        # ---- tilt: the fixed-tilt tasks need alpha <= alpha_max(q), Tilt needs alpha > it
        amax = self.alpha_max
        amax_deg = math.degrees(amax)
        if self.task == "tilt":
            default_alpha = amax + math.radians(3.0)
            a = check_real("alpha", default_alpha if alpha is None else alpha, amax, _HALF_PI,
                           low_open=True, high_open=True, unit="rad")
            lo, hi = ((a - math.radians(10.0), a) if tilt_range is None else
                      _pair("tilt_range", tilt_range, ALPHA_MIN, _HALF_PI - 1e-6, "rad"))
            lo = max(lo, ALPHA_MIN)
            if not lo < amax:
                raise ValueError(
                    f"tilt_range = ({lo:g}, {hi:g}) rad has no tilt below alpha_max(q = "
                    f"{self.q:g}) = {amax:g} rad ({amax_deg:.3f} deg): the task is infeasible; "
                    f"allowed: tilt_range[0] < {amax:g} rad")
            self.max_tilt_rate = check_real("max_tilt_rate", max_tilt_rate, 0.0, 10.0,
                                            low_open=True, unit="rad/T0")
            self.tilt_tol = check_real("tilt_tol", tilt_tol, 0.0, 0.2, low_open=True, unit="rad")
            self.control_load = bool(control_load)
            self.load_ramp_time = check_real("load_ramp_time", load_ramp_time, 0.0, 1e4,
                                             low_open=True, unit="T0")
        else:
            default_alpha = math.radians(20.0) if amax > math.radians(20.0) else 0.75 * amax
            a = check_real("alpha", default_alpha if alpha is None else alpha, ALPHA_MIN, amax,
                           unit="rad")
            lo = hi = a
            self.max_tilt_rate = 0.0
            self.tilt_tol = 0.0
            self.control_load = True
            self.load_ramp_time = 0.0
        self.alpha = a
        # per-episode randomization of the tilt (alpha_range) must keep the task's rule
        if alpha_range is None:
            self.alpha_range = (a, a)
        else:
            if self.task == "tilt":
                self.alpha_range = _pair("alpha_range", alpha_range, amax + 1e-9, hi, "rad")
            else:
                self.alpha_range = _pair("alpha_range", alpha_range, ALPHA_MIN, amax, "rad")
        if self.task == "tilt":
            hi = max(hi, self.alpha_range[1])
            if not self.alpha_range[0] >= lo:
                raise ValueError(f"alpha_range[0] = {self.alpha_range[0]:g} rad is out of range; "
                                 f"allowed: >= tilt_range[0] = {lo:g} rad")
        self.tilt_lo, self.tilt_hi = lo, hi
        # ---- Track reference
        self.reference_period = _pair("reference_period", reference_period, 0.1, 1e4, "T0")
        self.reference_amplitude = _pair("reference_amplitude", reference_amplitude, 0.01, 0.95)
        # ---- rewards
        w = dict(DEFAULT_REWARD_WEIGHTS[self.task])
        if reward_weights is not None:
            if not isinstance(reward_weights, dict):
                raise ValueError(f"reward_weights = {reward_weights!r} is not allowed; allowed: a "
                                 f"dict with keys in {sorted(w)}")
            for key, val in reward_weights.items():
                if key not in w:
                    raise ValueError(f"reward_weights has the key {key!r}; allowed: "
                                     f"{sorted(w)}")
                w[key] = check_real(f"reward_weights[{key!r}]", val, 0.0, 1e6)
        self.reward_weights = w
        # ---- model
        self.model_kind, self.model_modes, self.substep_scale = self._resolve_model()
        self.dynamic = self.model_kind != "quasistatic"
        if self.dynamic:
            from dynamics.model import make_model, make_work, state_size

            self.rod_model = make_model(self.model_modes, substep_scale=self.substep_scale)
            self.n_dyn = state_size(self.model_modes)
            self.work_size = make_work(self.rod_model).shape[0]
        else:
            self.rod_model = None
            self.n_dyn = 0
            self.work_size = 1
        self.n_est = K.E_DYN + self.n_dyn
        # ---- tables and bounds
        self.p_bound = 1.0 / math.cos(max(self.tilt_hi, self.alpha_range[1]))
        self._table = None
        # one table for every tilt an episode can have, so that the grid (hence every
        # interpolated number) does not depend on the history of the draws
        self._ensure_table(min(self.tilt_lo, self.alpha_range[0]),
                           max(self.tilt_hi, self.alpha_range[1]))
        self.action_dim = 2 if (self.task == "tilt" and self.control_load) else 1
        self.bounds = self._bounds()
        self.cfg_template = self._cfg()

    # ------------------------------------------------------------------ model choice
    def _resolve_model(self):
        if self.model == "quasistatic":
            return "quasistatic", 0, 0.0
        if self.model == "modal":
            from dynamics.model import DEFAULT_SETTINGS

            return "modal", self.n_modes, DEFAULT_SETTINGS["substep_scale"]
        if self.model == "reference":
            return "reference", REFERENCE_MODES, REFERENCE_SUBSTEP_SCALE
        from .fidelity import choose_model

        choice = choose_model(self.tolerance, dt=self.dt,
                              ramp_time=self._fastest_ramp_time())
        return choice.kind, choice.n_modes, choice.substep_scale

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

    @property
    def table(self):
        return self._table

    # ------------------------------------------------------------------ packed constants
    def _cfg(self):
        c = np.zeros(K.NC)
        c[K.C_TASK] = _TASK_IDS[self.task]
        c[K.C_DYNAMIC] = 1.0 if self.dynamic else 0.0
        c[K.C_DT] = self.dt
        c[K.C_K] = self.k_hat
        c[K.C_LHAT] = self.lhat
        c[K.C_DAMP] = self.damping
        c[K.C_QSP0:K.C_QSP0 + 3] = (self.k_hat, self.lhat, 0.01)
        c[K.C_DYP0:K.C_DYP0 + 3] = (self.k_hat, self.lhat, self.damping)
        c[K.C_RATE_P] = self.max_load_rate
        c[K.C_ALPHA_LO] = self.tilt_lo
        c[K.C_ALPHA_HI] = self.tilt_hi
        c[K.C_RATE_A] = self.max_tilt_rate
        c[K.C_ALPHA_START] = self.alpha
        c[K.C_ALPHA_TARGET] = self.alpha
        c[K.C_STRAIGHT_TOL] = self.straight_tol
        c[K.C_SETTLE_TOL] = self.settle_tol
        c[K.C_HOLD_TIME] = self.hold_time
        c[K.C_VALIDITY_TOL] = self.validity_tol
        c[K.C_TILT_TOL] = self.tilt_tol
        c[K.C_JUMP_DWELL] = self.jump_dwell
        c[K.C_CONTROL_LOAD] = 1.0 if self.control_load else 0.0
        c[K.C_LOAD_RAMP_TIME] = self.load_ramp_time if self.load_ramp_time > 0 else 1.0
        c[K.C_LOAD_MARGIN] = self.load_margin
        c[K.C_REF_PERIOD] = self.reference_period[0]
        c[K.C_REF_AMP_FRACTION] = self.reference_amplitude[0]
        for name, val in self.reward_weights.items():
            c[getattr(K, "C_W_" + name.upper())] = val
        self._write_table_grid(c)
        return c

    def _write_table_grid(self, c):
        a0, da, na, p0, dp, npnt = self._table.grid
        c[K.C_TAB_A0] = a0
        c[K.C_TAB_DA] = da
        c[K.C_TAB_NA] = na
        c[K.C_TAB_P0] = p0
        c[K.C_TAB_DP] = dp
        c[K.C_TAB_NP] = npnt

    def _bounds(self):
        b = np.zeros((2, K.NO))
        lh = self.lhat
        rp = self.max_load_rate
        ra = max(self.max_tilt_rate, 1e-6)
        pb = self.p_bound
        common = [(0.0, pb), (-rp, rp), (0.0, _HALF_PI), (-ra, ra), (-lh, 1.0), (-4.0 - lh, 1.0),
                  (-2.0, 2.0), (-2 * math.pi, 2 * math.pi), (-20.0, 20.0), (-50.0, 50.0),
                  (-lh, 1.0), (-2.0, 2.0), (-10.0, 10.0)]
        if self.task == "restabilize":
            extra = [(0.0, pb), (0.0, 1.0), (0.0, 1e4)]
        elif self.task == "tilt":
            extra = [(0.0, _HALF_PI), (0.0, pb), (0.0, 1.0)]
        else:
            extra = [(0.0, 2.0), (0.0, 2.0), (-20.0, 20.0)]
        for i, (lo, hi) in enumerate(common + extra):
            b[0, i] = lo
            b[1, i] = hi
        return b

    def spaces(self):
        from gymnasium import spaces

        obs = spaces.Box(self.bounds[0].astype(np.float32), self.bounds[1].astype(np.float32),
                         dtype=np.float32)
        act = spaces.Box(-1.0, 1.0, shape=(self.action_dim,), dtype=np.float32)
        return obs, act

    # ------------------------------------------------------------------ episodes
    def draw_scene(self, rng, options: dict | None):
        """The episode's scene from ``options`` and the randomization ranges, drawn from
        ``rng`` in a fixed order (alpha, then the reference period, amplitude, damping).

        Options (all optional): ``alpha`` (a tilt [rad] or a range (lo, hi)),
        ``reference_period`` [T0] and ``reference_amplitude`` (a number or a range; Track),
        ``damping`` (a number or a range). Ranges are drawn uniformly. Returns a dict.
        """
        options = {} if options is None else dict(options)
        allowed = {"alpha", "reference_period", "reference_amplitude", "damping"}
        for key in options:
            if key not in allowed:
                raise ValueError(f"reset option {key!r} is not allowed; allowed: {sorted(allowed)}")
        amax = self.alpha_max
        if "alpha" in options:
            if self.task == "tilt":
                a_lo, a_hi = _pair("alpha", options["alpha"], amax + 1e-9, _HALF_PI - 1e-6, "rad")
            else:
                from dynamics.quasistatic import ALPHA_MIN

                a_lo, a_hi = _pair("alpha", options["alpha"], ALPHA_MIN, amax, "rad")
        else:
            a_lo, a_hi = self.alpha_range
        alpha = a_lo if a_hi == a_lo else float(rng.uniform(a_lo, a_hi))
        per = (_pair("reference_period", options["reference_period"], 0.1, 1e4, "T0")
               if "reference_period" in options else self.reference_period)
        period = per[0] if per[0] == per[1] else float(rng.uniform(*per))
        amp = (_pair("reference_amplitude", options["reference_amplitude"], 0.01, 0.95)
               if "reference_amplitude" in options else self.reference_amplitude)
        amplitude = amp[0] if amp[0] == amp[1] else float(rng.uniform(*amp))
        dm = (_pair("damping", options["damping"], 0.0, 10.0) if "damping" in options
              else (self.damping, self.damping))
        damping = dm[0] if dm[0] == dm[1] else float(rng.uniform(*dm))
        return dict(alpha=alpha, reference_period=period, reference_amplitude=amplitude,
                    damping=damping)

    def apply_scene(self, cfg_row, scene):
        """Write a drawn scene into one row of packed constants (tables grown if needed)."""
        a = scene["alpha"]
        if self.task == "tilt":
            lo, hi = self.tilt_lo, max(self.tilt_hi, a)
            cfg_row[K.C_ALPHA_HI] = hi
        else:
            lo = hi = a
        if not self._table.covers(lo, hi):
            self._ensure_table(lo, hi)
            self._write_table_grid(cfg_row)
        cfg_row[K.C_ALPHA_START] = a
        cfg_row[K.C_ALPHA_TARGET] = a
        cfg_row[K.C_REF_PERIOD] = scene["reference_period"]
        cfg_row[K.C_REF_AMP_FRACTION] = scene["reference_amplitude"]
        cfg_row[K.C_DAMP] = scene["damping"]
        cfg_row[K.C_DYP0 + 2] = scene["damping"]

    def model_arrays(self):
        m = self.rod_model
        return (m.xi, m.weights, m.integ, m.phi, m.dphi_exit, m.phi_tip, m.settings)

    def describe(self) -> dict:
        return dict(task=self.task, q=self.q, alpha=self.alpha, alpha_max=self.alpha_max,
                    lhat=self.lhat, damping=self.damping, dt=self.dt, model=self.model_kind,
                    n_modes=self.model_modes, substep_scale=self.substep_scale,
                    max_load_rate=self.max_load_rate, max_tilt_rate=self.max_tilt_rate,
                    tilt_range=(self.tilt_lo, self.tilt_hi), straight_tol=self.straight_tol,
                    settle_tol=self.settle_tol, hold_time=self.hold_time,
                    validity_tol=self.validity_tol, reward_weights=dict(self.reward_weights))


def _make_info(info_row, outcome: int) -> dict:
    """The step's ``info``: every entry of the kernel's info row by name (``reward_<term>``
    for the reward terms, see :data:`envs._kernels.INFO_KEYS`) and the ``outcome`` name."""
    d = dict(zip(K.INFO_KEYS, info_row.tolist()))
    d["outcome"] = K.OUTCOME_NAMES[outcome]
    return d


def _import_gym():
    import gymnasium

    return gymnasium


class RodSleeveEnv(_import_gym().Env):
    """Base of the three tasks: one rod, one compiled kernel call per step.

    Subclasses set ``task`` and document themselves; see :class:`EnvConfig` for arguments.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}
    task = "restabilize"

    def __init__(self, render_mode: str | None = None, **kwargs):
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.render_mode = render_mode
        self.config = EnvConfig(self.task, **kwargs)
        cfg = self.config
        self.observation_space, self.action_space = cfg.spaces()
        self._cfg = cfg.cfg_template.copy()
        self._est = np.zeros(cfg.n_est)
        self._obs = np.zeros(K.NO, dtype=np.float32)
        self._info = np.zeros(K.NI)
        self._act = np.zeros(2)
        self._tab = cfg.table.tab
        self._bounds = cfg.bounds
        if cfg.dynamic:
            self._margs = cfg.model_arrays()
            self._work = np.zeros(cfg.work_size)
        self._outcome = K.OUTCOME_INVALID  # until reset
        self._renderer = None
        self.scene = None

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        cfg = self.config
        self.scene = cfg.draw_scene(self.np_random, options)
        self._cfg[:] = cfg.cfg_template
        cfg.apply_scene(self._cfg, self.scene)
        self._tab = cfg.table.tab
        rc = K.reset_scene(self._cfg, self._est, self._tab, self._bounds, self._obs, self._info)
        if rc != 0:
            raise ValueError(f"the scene {self.scene} has no restabilized goal at q = {cfg.q:g} "
                             "(the oracle found no straight equilibrium on the high branch)")
        self._outcome = K.OUTCOME_RUNNING
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), self._reset_info()

    def _reset_info(self):
        return dict(p_goal=float(self._cfg[K.C_P_GOAL]), alpha=float(self._cfg[K.C_ALPHA_START]),
                    p_max=float(self._cfg[K.C_P_MAX]), scene=dict(self.scene),
                    model=self.config.model_kind, n_modes=self.config.model_modes)

    def step(self, action):
        a = self._act
        try:
            a[0] = action[0]
            if self.config.action_dim == 2:
                a[1] = action[1]
        except (TypeError, IndexError):
            a_arr = np.asarray(action, dtype=float).reshape(-1)
            if a_arr.size != self.config.action_dim:
                raise ValueError(f"action has {a_arr.size} entries; allowed: "
                                 f"{self.config.action_dim} in [-1, 1]") from None
            a[:a_arr.size] = a_arr
        if not (math.isfinite(a[0]) and math.isfinite(a[1])):
            raise ValueError(f"action = {action!r} is not finite; allowed: finite values in "
                             "[-1, 1] (values outside are clipped)")
        if self._outcome != K.OUTCOME_RUNNING:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        if self.config.dynamic:
            out = K.step_dyn(a, self._cfg, self._est, self._tab, self._bounds, *self._margs,
                             self._work, self._obs, self._info)
        else:
            out = K.step_qs(a, self._cfg, self._est, self._tab, self._bounds, self._obs,
                            self._info)
        self._outcome = out
        if self.render_mode == "human":
            self.render()
        return (self._obs.copy(), float(self._info[K.I_REWARD]), out != K.OUTCOME_RUNNING,
                False, _make_info(self._info, out))

    # ------------------------------------------------------------------ state access
    @property
    def outcome(self) -> str:
        """``running``, ``success`` or a failure name (``ejected``, ``jumped``,
        ``fully_inserted``, ``diverged``, ``quasistatic_invalid``)."""
        return K.OUTCOME_NAMES[self._outcome]

    @property
    def time(self) -> float:
        return float(self._est[K.E_T])

    def get_state(self) -> dict:
        """A copy of the full episode state (for rendering and for restoring)."""
        return dict(cfg=self._cfg.copy(), est=self._est.copy(), outcome=self._outcome)

    def quasistatic_state(self) -> np.ndarray:
        from dynamics.quasistatic import QS_STATE_SIZE

        return self._est[K.E_QS:K.E_QS + QS_STATE_SIZE].copy()

    def model_state(self) -> np.ndarray | None:
        return self._est[K.E_DYN:].copy() if self.config.dynamic else None

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            return None
        from .rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.config)
        frame = self._renderer.draw(self._cfg, self._est, self._info)
        if self.render_mode == "human":
            self._renderer.show(frame)
            return None
        return frame

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
