r"""The fixed scenes of the speed/error benchmarks and one timed run of each model on a scene.

Scenes (:data:`SCENES`; their table: :mod:`benchmarks.speed_error`), and the runners that
time one model on one scene and record its trajectory (:class:`Run`): :func:`run_modal`
(the Ritz model and the environments' integrator), :func:`run_quasistatic` (the oracle's
stable equilibria), :func:`run_ivp` (scipy's ``solve_ivp`` on the same equations, the
project's reference integrator). Units: lengths in ``lbar``, time in ``T0``, loads ``p``.
"""

from __future__ import annotations

import itertools
import math
import time
import tracemalloc
from dataclasses import dataclass, field

import numba
import numpy as np

from dynamics import integrators as ig
from dynamics import model as m
from dynamics import quasistatic as qs
from dynamics.simulation import exit_events
from dynamics.validation import check_choice, check_int, check_real

#: Statuses of a run that reached its end or an exit event (not a numerical failure).
_COMPLETED = (ig.Status.OK, ig.Status.FULLY_INSERTED, ig.Status.EJECTED)

__all__ = [
    "ENV_DT",
    "REFERENCE_DT",
    "REFERENCE_IVP",
    "REFERENCE_NEWTON_TOL",
    "SCENES",
    "Run",
    "Scene",
    "peak_bytes",
    "run_ivp",
    "run_modal",
    "run_quasistatic",
    "scene_controls",
    "tip_positions",
]

#: Output grid of the converged references [T0]; every ``dt`` of the sweeps is a multiple.
REFERENCE_DT = 0.025
#: Newton tolerance of the converged references and of the fine and order series.
REFERENCE_NEWTON_TOL = 1e-12
#: The project's reference integrator (``simulate(method="reference")`` defaults).
REFERENCE_IVP = {"n_modes": 12, "method": "DOP853", "rtol": 1e-11, "atol": 1e-12}
#: The environments' control step [T0].
ENV_DT = 0.05


# ============================================================================ scenes
@dataclass(frozen=True)
class Scene:
    """A benchmark scene: a load history ``p(t)`` (a ramp ``p_final min(t / ramp_time, 1)``,
    or a step ``p_final`` from ``t = 0`` when ``ramp_time = 0``) at a fixed tilt.

    Attributes: ``name``; ``title``; ``q``; ``alpha_deg`` (tilt, degrees); ``lhat``
    [lbar]; ``damping`` ``c`` [sqrt(gamma B)/lbar^2]; ``p_final``; ``ramp_time`` [T0];
    ``t_end`` [T0]; ``check_load``: the load of the closed-form checks (statics, frequency);
    ``reference_modes`` and ``reference_substep_scale``: the converged reference's ``N`` and
    substep scale (chosen per scene from convergence studies, docs/benchmarks.md).
    """

    name: str
    title: str
    q: float
    alpha_deg: float
    lhat: float
    damping: float
    p_final: float
    ramp_time: float
    t_end: float
    check_load: float
    reference_modes: int = 16
    reference_substep_scale: float = 0.003

    def __post_init__(self):
        check_real("q", self.q, 0.0, low_open=True)
        check_real("alpha_deg", self.alpha_deg, 0.0, 90.0, high_open=True, unit="deg")
        check_real("lhat", self.lhat, 0.0, unit="lbar")
        check_real("damping", self.damping, 0.0)
        check_real("p_final", self.p_final, 0.0)
        check_real("ramp_time", self.ramp_time, 0.0, unit="T0")
        check_real("t_end", self.t_end, 0.0, low_open=True, unit="T0")
        check_real("check_load", self.check_load, 0.0)
        check_int("reference_modes", self.reference_modes, 1, m.MAX_MODES)
        check_real("reference_substep_scale", self.reference_substep_scale, 0.0, low_open=True)

    @property
    def alpha(self) -> float:
        return math.radians(self.alpha_deg)

    @property
    def conserves_energy(self) -> bool:
        """Constant load and no damping: ``E = T + V`` is conserved exactly."""
        return self.damping == 0.0 and self.ramp_time == 0.0

    def p(self, t):
        """The load at time(s) ``t`` [T0]."""
        t = np.asarray(t, dtype=float)
        if self.ramp_time == 0.0:
            return np.full_like(t, self.p_final)
        return self.p_final * np.minimum(t / self.ramp_time, 1.0)

    def n_steps(self, dt: float) -> int:
        """Env steps of ``dt`` [T0] in the scene (``dt`` must divide ``t_end``)."""
        dt = check_real("dt", dt, 0.0, self.t_end, low_open=True, unit="T0")
        k = round(self.t_end / dt)
        if abs(k * dt - self.t_end) > 1e-9 * self.t_end:
            raise ValueError(
                f"dt = {dt:g} T0 does not divide t_end = {self.t_end:g} T0 of scene {self.name!r}"
            )
        return k


_A20 = math.radians(20.0)
SCENES = {
    s.name: s
    for s in (
        Scene(
            "slow_ramp",
            "slow ramp: p 0 -> 0.9 over 20 T0 (issue 3's standard scene)",
            0.3,
            20.0,
            0.5,
            0.05,
            0.9,
            20.0,
            20.0,
            0.9,
        ),
        Scene(
            "fast_ramp",
            "fast ramp: p 0 -> 0.9 over 5 T0 (issue 3's hard scene)",
            0.3,
            20.0,
            0.5,
            0.05,
            0.9,
            5.0,
            5.0,
            0.9,
        ),
        Scene(
            "step_load",
            "step load p = 0.3 at rest, no damping (energy conserved)",
            0.3,
            20.0,
            0.5,
            0.0,
            0.3,
            0.0,
            10.0,
            0.3,
            16,
            0.001,
        ),
        Scene(
            "near_insertion",
            "ramp to near full insertion: p -> 0.97/cos(alpha) over 20 T0, held to 30 T0",
            0.3,
            20.0,
            0.5,
            0.05,
            0.97 / math.cos(_A20),
            20.0,
            30.0,
            0.97 / math.cos(_A20),
            12,
            0.01,
        ),
        Scene(
            "ejecting",
            "ejecting: alpha = 35 deg > alpha_max, p 0 -> 0.9 over 20 T0",
            0.3,
            35.0,
            0.5,
            0.05,
            0.9,
            20.0,
            20.0,
            0.5,
        ),
    )
}


def scene_controls(scene: Scene, dt: float) -> np.ndarray:
    """Controls ``(K, 4)`` ``[p0, p1, alpha0, alpha1]`` of the env steps of ``scene``."""
    K = scene.n_steps(dt)
    t = np.arange(K + 1) * dt
    p = scene.p(t)
    if scene.ramp_time == 0.0:
        p[0] = scene.p_final  # the step is applied at t = 0
    a = scene.alpha
    return np.ascontiguousarray(np.column_stack([p[:-1], p[1:], np.full(K, a), np.full(K, a)]))


# ============================================================================ one run
@dataclass(frozen=True)
class Run:
    """One model run on one scene: trajectory on its output grid, cost, status.

    ``t`` (n,) [T0], ``l_in`` (n,) [lbar], ``tip`` (n, 2) [lbar] (sleeve frame), ``energy``
    (n,) [B/lbar] (``None`` for the quasistatic model, which has no kinetic energy);
    ``on_grid`` (n,) bool: the points on the regular grid ``k dt`` (an event point is not);
    ``event`` ("" or "ejected", "fully_inserted", "diverged", "solve_failed", "snapped") and
    ``event_time`` [T0] (nan if none); ``wall_s`` best wall time of the run [s] (a lower bound
    if ``over_budget``); ``us_per_step`` microseconds per step of the run's own ``dt``
    (``wall_s / steps``: a run at ``dt = 0.1`` takes half the steps of one at 0.05); the
    property ``us_per_005_t0`` is the same cost per 0.05 T0 of simulated time (``us_per_step *
    0.05 / dt``), the basis on which runs of different ``dt`` compare;
    ``sim_time_per_s`` simulated T0 per wall second; ``peak_bytes`` (tracemalloc; ``None`` if
    not measured); ``substeps_per_step``, ``newton_per_step`` (modal) or ``nfev`` (solve_ivp).
    """

    scene: str
    model: str
    n_modes: int
    substep_scale: float
    dt: float
    newton_tol: float
    method: str
    rtol: float
    t: np.ndarray = field(repr=False)
    l_in: np.ndarray = field(repr=False)
    tip: np.ndarray = field(repr=False)
    energy: np.ndarray | None = field(repr=False)
    on_grid: np.ndarray = field(repr=False)
    event: str
    event_time: float
    steps: int
    wall_s: float
    us_per_step: float
    sim_time_per_s: float
    peak_bytes: int | None
    substeps_per_step: float
    newton_per_step: float
    nfev: int
    over_budget: bool
    success: bool
    status: int
    message: str

    @property
    def us_per_005_t0(self) -> float:
        """Microseconds per 0.05 T0 of simulated time (:func:`benchmarks.common.us_per_005_t0`)."""
        from benchmarks.common import us_per_005_t0

        return us_per_005_t0(self.us_per_step, self.dt)

    def label(self) -> str:
        if self.model == "quasistatic":
            return "quasistatic"
        if self.model == "modal":
            tol = (
                ""
                if self.newton_tol == m.DEFAULT_SETTINGS["newton_tol"]
                else f", tol {self.newton_tol:g}"
            )
            return f"modal N={self.n_modes}, sigma={self.substep_scale:g}, dt={self.dt:g}{tol}"
        return f"{self.model} {self.method} N={self.n_modes} rtol={self.rtol:g}"


def _timed_runs(build, go, reps: int, time_budget_s: float, memory: bool):
    """``(best wall time [s], buffers, peak bytes or None)`` of ``go(build())``: a 2-step run
    first compiles (or loads the numba cache); the first full run is traced by ``tracemalloc``
    when ``memory`` (tracing does not slow a numba loop; it builds its buffers inside the
    traced region); repeats reuse its buffers until ``reps`` runs or ``time_budget_s``."""
    go(build(2))
    walls, holder = [], []

    def first():
        holder.append(build())
        walls.append(go(holder[0]))

    peak = peak_bytes(first) if memory else first()
    bufs = holder[0]
    while len(walls) < reps and sum(walls) < time_budget_s:
        walls.append(go(bufs))
    return min(walls), bufs, peak


def peak_bytes(fn) -> int:
    """Peak traced memory of ``fn()`` [bytes] (``tracemalloc``: Python objects and numpy
    buffers; memory allocated by compiled numba code outside numpy is not traced)."""
    was = tracemalloc.is_tracing()
    if not was:
        tracemalloc.start()
    tracemalloc.reset_peak()
    base, _ = tracemalloc.get_traced_memory()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    if not was:
        tracemalloc.stop()
    return int(max(peak - base, 0))


def _energy_series(model, params, states, p, alpha):
    work = m.make_work(model)
    out = np.empty(4)
    E = np.empty(states.shape[0])
    for i in range(states.shape[0]):
        m.energies(states[i], p[i] * params[0], alpha, params, model, work, out)
        E[i] = out.sum()
    return E


def tip_positions(model, states):
    work = m.make_work(model)
    out = np.empty((states.shape[0], 2))
    buf = np.empty(2)
    for i in range(states.shape[0]):
        m.tip_position(states[i], model, work, buf)
        out[i] = buf
    return out


_EVENTS = {
    ig.STATUS_OK: "",
    ig.STATUS_FULLY_INSERTED: "fully_inserted",
    ig.STATUS_EJECTED: "ejected",
    ig.STATUS_DIVERGED: "diverged",
    ig.STATUS_SOLVE_FAILED: "solve_failed",
    ig.STATUS_INVALID_INPUT: "invalid_input",
}


def run_modal(
    scene: Scene,
    n_modes: int,
    substep_scale: float = m.DEFAULT_SETTINGS["substep_scale"],
    dt: float = 0.05,
    newton_tol: float = m.DEFAULT_SETTINGS["newton_tol"],
    reps: int = 3,
    time_budget_s: float = 1.0,
    memory: bool = True,
) -> Run:
    """The Ritz model with the env integrator on ``scene`` (see the module docstring).

    The first run is traced by ``tracemalloc`` (``memory``: it builds the model, the work
    array, the controls and the output buffers inside the traced region); every run is
    timed; the best wall time counts; runs stop after ``reps`` or once ``time_budget_s`` is
    spent. The recorded trajectory is the last run's (they are identical: deterministic).
    """
    params = m.make_params(scene.q, scene.lhat, scene.damping)
    n2 = m.state_size(n_modes)
    info = np.zeros(3)
    result = [0, 0]

    def build(k_steps=None):
        model = m.make_model(n_modes, substep_scale=substep_scale, newton_tol=newton_tol)
        ctl = scene_controls(scene, dt)
        if k_steps is not None:
            ctl = np.ascontiguousarray(ctl[:k_steps])
        return model, m.make_work(model), ctl, np.zeros((ctl.shape[0] + 1, n2)), np.zeros(n2)

    def go(bufs):
        model, work, ctl, states, y = bufs
        y[:] = 0.0
        t0 = time.perf_counter()
        st, k = ig.rollout(y, ctl, params, dt, model, work, states, info)
        w = time.perf_counter() - t0
        result[0], result[1] = int(st), int(k)
        return w

    wall, bufs, peak = _timed_runs(build, go, reps, time_budget_s, memory)
    model, _work, _ctl, states, _ = bufs
    status, steps = result
    subs, sweeps = info[1], info[2]
    ev = _EVENTS.get(status, "unknown")
    n = steps + 1
    t = np.arange(n) * dt
    on_grid = np.ones(n, dtype=bool)
    event_time = math.nan
    if status in (ig.STATUS_EJECTED, ig.STATUS_FULLY_INSERTED):
        # the kernel stops at the first substep past the threshold: interpolate l_in linearly
        # between the last grid state and the stop to locate the crossing
        t_stop = (steps - 1) * dt + info[0]
        t[-1] = t_stop
        on_grid[-1] = False
        thr = (
            -scene.lhat if status == ig.STATUS_EJECTED else 1.0 - model.settings[m.SET_MIN_OUTSIDE]
        )
        l0, l1 = states[steps - 1, 0], states[steps, 0]
        frac = 1.0 if l1 == l0 else min(max((l0 - thr) / (l0 - l1), 0.0), 1.0)
        event_time = t[-2] + frac * (t_stop - t[-2])
    elif status != ig.STATUS_OK:
        n = steps + 1
    sts = states[:n]
    p = scene.p(t)
    if scene.ramp_time == 0.0:
        p[:] = scene.p_final
    tip = tip_positions(model, sts)
    E = _energy_series(model, params, sts, p, scene.alpha)
    steps_done = max(steps, 1)
    t_done = float(t[-1]) if n > 1 else dt
    return Run(
        scene.name,
        "modal",
        n_modes,
        float(substep_scale),
        float(dt),
        float(newton_tol),
        "gauss2",
        math.nan,
        t,
        sts[:, 0].copy(),
        tip,
        E,
        on_grid,
        ev,
        event_time,
        steps,
        wall,
        wall / steps_done * 1e6,
        t_done / wall,
        peak,
        subs / steps_done,
        sweeps / steps_done,
        0,
        False,
        status in _COMPLETED,
        status,
        ig.STATUS_MESSAGES.get(status, ""),
    )


@numba.njit(cache=True)
def _qs_rollout(state, p_targets, alpha, params, info, states_out, status_out):
    """:func:`dynamics.quasistatic.qs_step` through the loads ``p_targets`` (K,) at tilt
    ``alpha``; ``states_out`` (K + 1, 8) (row 0: the initial state), ``status_out`` (K,).
    Stops at ejection or full insertion; returns the number of steps taken."""
    for j in range(state.shape[0]):
        states_out[0, j] = state[j]
    K = p_targets.shape[0]
    for i in range(K):
        st = qs.qs_step(state, p_targets[i], alpha, params, info)
        status_out[i] = st
        for j in range(state.shape[0]):
            states_out[i + 1, j] = state[j]
        if (
            st == qs.STATUS_EJECTED
            or st == qs.STATUS_FULLY_INSERTED
            or st == qs.STATUS_INVALID_INPUT
        ):
            return i + 1
    return K


def run_quasistatic(
    scene: Scene, dt: float = 0.05, reps: int = 5, time_budget_s: float = 0.5, memory: bool = True
) -> Run:
    """The quasi-static model (the oracle's stable equilibria) on ``scene``."""
    prm = qs.make_params(scene.q, scene.lhat)
    info = np.empty(qs.QS_N_INFO)
    res = [0]

    def build(k_steps=None):
        ctl = scene_controls(scene, dt)
        if k_steps is not None:
            ctl = ctl[:k_steps]
        K = ctl.shape[0]
        return (
            np.ascontiguousarray(ctl[:, 1]),
            np.zeros((K + 1, qs.QS_STATE_SIZE)),
            np.zeros(K, dtype=np.int64),
        )

    def go(bufs):
        targets, states, status = bufs
        st = qs.initial_state(scene.alpha)
        t0 = time.perf_counter()
        res[0] = int(_qs_rollout(st, targets, scene.alpha, prm, info, states, status))
        return time.perf_counter() - t0

    wall, bufs, peak = _timed_runs(build, go, reps, time_budget_s, memory)
    _targets, states, status = bufs
    steps = res[0]
    n = steps + 1
    t = np.arange(n) * dt
    last = int(status[steps - 1])
    ev = {qs.STATUS_EJECTED: "ejected", qs.STATUS_FULLY_INSERTED: "fully_inserted"}.get(last, "")
    snapped = bool(np.any(status[:steps] == qs.STATUS_SNAPPED))
    on_grid = np.ones(n, dtype=bool)
    event_time = t[-1] if ev else math.nan
    if ev:
        on_grid[-1] = False
    sts = states[:n]
    tip = np.column_stack([1.0 + sts[:, qs.QS_U1], sts[:, qs.QS_U2]])
    msg = "snapped at a fold" if snapped else ""
    return Run(
        scene.name,
        "quasistatic",
        0,
        0.0,
        float(dt),
        0.0,
        "qs_step",
        math.nan,
        t,
        sts[:, qs.QS_L].copy(),
        tip,
        None,
        on_grid,
        ev,
        event_time,
        steps,
        wall,
        wall / steps * 1e6,
        t[-1] / wall,
        peak,
        0.0,
        0.0,
        0,
        False,
        True,
        last,
        msg,
    )


class _Budget(Exception):
    pass


def run_ivp(
    scene: Scene,
    n_modes: int,
    method: str = "DOP853",
    rtol: float = 1e-11,
    atol: float | None = None,
    dt_out: float = 0.05,
    budget_s: float = 60.0,
    label: str = "solve_ivp",
    memory: bool = False,
) -> Run:
    """scipy's ``solve_ivp`` on the Ritz model's equations ``q_ddot = -M^{-1} res(q, q_dot,
    0)`` (:func:`dynamics.model.acceleration`, compiled; the right-hand side is called from
    Python), the load evaluated exactly, restarted at the ramp's kink, ejection and full
    insertion as terminal events, output at the env steps. ``atol`` defaults to ``rtol/10``
    (and ``1e-12`` at ``rtol = 1e-11``, as ``simulate(method="reference")``). A run that
    exceeds ``budget_s`` of wall time is abandoned: ``over_budget`` and ``wall_s = budget_s``
    (a lower bound on its cost)."""
    from scipy.integrate import solve_ivp

    method = check_choice("method", method, ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"))
    rtol = check_real("rtol", rtol, 1e-14, 1e-1)
    budget_s = check_real("budget_s", budget_s, 0.0, low_open=True, unit="s")
    if atol is None:
        atol = 1e-12 if rtol <= 1e-11 else rtol / 10.0
    atol = check_real("atol", atol, 1e-16, 1e-1)
    model = m.make_model(n_modes)
    params = m.make_params(scene.q, scene.lhat, scene.damping)
    work = m.make_work(model)
    n2 = m.state_size(n_modes)
    out = np.empty(n2)
    k_hat = params[0]
    alpha = scene.alpha
    lmin = model.settings[m.SET_MIN_OUTSIDE]
    lhat = scene.lhat
    K = scene.n_steps(dt_out)
    grid = np.arange(K + 1) * dt_out
    nfev = [0]
    start = [0.0]

    def pload(t):
        if scene.ramp_time == 0.0:
            return scene.p_final
        return scene.p_final * min(t / scene.ramp_time, 1.0)

    def rhs(t, y):
        nfev[0] += 1
        if time.perf_counter() - start[0] > budget_s:
            raise _Budget()
        m.acceleration(y, pload(t) * k_hat, alpha, params, model, work, out)
        return out.copy()

    ejected, inserted = exit_events(lhat, lmin)

    cuts = (
        [0.0] + ([scene.ramp_time] if 0.0 < scene.ramp_time < scene.t_end else []) + [scene.t_end]
    )

    def go():
        nfev[0] = 0
        ts, ys = [grid[:1]], [np.zeros((1, n2))]
        y = np.zeros(n2)
        ev, t_ev, status = "", math.nan, ig.Status.OK
        start[0] = time.perf_counter()
        for a, b in itertools.pairwise(cuts):
            sel = grid[(grid > a + 1e-12) & (grid <= b + 1e-12)]
            sol = solve_ivp(
                rhs,
                (a, b),
                y,
                method=method,
                t_eval=sel,
                rtol=rtol,
                atol=atol,
                events=(ejected, inserted),
            )
            if sol.t.size:
                ts.append(sol.t)
                ys.append(sol.y.T)
            if sol.status == 1:
                i_ev = 0 if sol.t_events[0].size else 1
                ev = ("ejected", "fully_inserted")[i_ev]
                t_ev = float(sol.t_events[i_ev][0])
                ts.append(np.array([t_ev]))
                ys.append(sol.y_events[i_ev][:1])
                status = ig.Status.EJECTED if i_ev == 0 else ig.Status.FULLY_INSERTED
                break
            if sol.status < 0:
                ev, status = "solve_failed", ig.Status.SOLVE_FAILED
                break
            y = sol.y[:, -1].copy()
        return np.concatenate(ts), np.concatenate(ys), ev, t_ev, status

    # compile (or load from numba's cache) the right-hand side outside the timing, as
    # run_modal does for its kernels: a cold cache must not inflate solve_ivp's wall time
    m.acceleration(np.zeros(n2), 0.0, alpha, params, model, work, out)
    over = False
    peak = None
    t0 = time.perf_counter()
    try:
        if memory:
            holder = {}
            peak = peak_bytes(lambda: holder.setdefault("r", go()))
            t0 = time.perf_counter()
        t, Y, ev, t_ev, status = go()
        wall = time.perf_counter() - t0
    except _Budget:
        over = True
        wall = budget_s
        t, Y, ev, t_ev, status = grid[:1], np.zeros((1, n2)), "", math.nan, ig.Status.OK
    on_grid = np.ones(t.size, dtype=bool)
    if ev:
        on_grid[-1] = False
    tip = tip_positions(model, Y)
    p = np.array([pload(x) for x in t])
    E = _energy_series(model, params, np.ascontiguousarray(Y), p, alpha)
    steps = max(t.size - 1, 1)
    t_reached = float(t[-1]) if not over else 0.0
    msg = "abandoned: over the wall-clock budget" if over else ""
    return Run(
        scene.name,
        label,
        n_modes,
        0.0,
        float(dt_out),
        0.0,
        method,
        float(rtol),
        t,
        Y[:, 0].copy(),
        tip,
        E,
        on_grid,
        ev,
        t_ev,
        steps,
        wall,
        wall / K * 1e6,
        (t_reached / wall) if wall > 0 else math.nan,
        peak,
        0.0,
        0.0,
        int(nfev[0]),
        over,
        (not over) and status in _COMPLETED,
        status,
        msg,
    )


