r"""User-facing simulation of the rod-sleeve system: controls as functions of time, events.

:func:`simulate` runs the Ritz model (:mod:`dynamics.model`) with either integrator:

- ``method="env"``: the fixed-step two-stage Gauss integrator of the environments
  (:func:`dynamics.integrators.step_rod`), one call per step ``dt``; the controls are sampled
  at the step boundaries and interpolated linearly inside each step (exact for ramps whose
  kinks fall on step boundaries).
- ``method="reference"``: scipy's ``solve_ivp`` (``DOP853`` by default) on the same equations
  ``q_ddot = -M(q)^{-1} res(q, q_dot, 0)`` (:func:`dynamics.model.acceleration`) at tight
  tolerances, with the controls evaluated exactly at every right-hand-side call and the
  integration restarted at the ``breakpoints`` (kinks of the controls). Full insertion and
  ejection are terminal events located by ``solve_ivp``.

Units: lengths in ``lbar``, time in ``T0``, the load ``p = P/(k lbar)``, the tilt in radians,
energies in ``B/lbar``, the configurational force reported in units of ``k lbar`` (like ``p``,
so that ``l_in + F_c = p cos(alpha)`` in equilibrium, as in :mod:`dynamics.equilibrium`).

Assumption written down for users: the sleeve frame is **not accelerated**. A change of the
tilt ``alpha(t)`` turns the direction of the dead load in the sleeve frame and nothing else:
no inertial (Euler, centrifugal, Coriolis) forces of a rotating sleeve are included. This is
the right model for a load whose line of action is turned slowly; for a sleeve that is
physically rotated quickly it is an approximation.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import integrators as _ig
from . import model as _m
from .model_outputs import OUTPUT_COLUMNS as _OUTPUT_COLUMNS
from .model_outputs import output_rows as _output_rows
from .validation import check_choice, check_int, check_number

__all__ = ["simulate", "SimulationResult", "SimulationEvent", "STATUS_MESSAGES", "ramp",
           "exit_events", "position_gap",
           "DEFAULT_MODES_ENV", "DEFAULT_MODES_REFERENCE", "DEFAULT_TOL"]

#: Status codes of a simulation (the same codes as :data:`dynamics.integrators.STATUS_MESSAGES`).
_S = _ig.Status
STATUS_MESSAGES = {
    _S.OK: "The end time was reached.",
    _S.FULLY_INSERTED: "Stopped at full insertion (the outside length fell below the "
                       "threshold).",
    _S.EJECTED: "Stopped at ejection (the inner end of the rod reached the sleeve exit).",
    _S.DIVERGED: "Stopped: divergence (non-finite state or kinetic energy beyond the limit).",
    _S.SOLVE_FAILED: "Stopped: the time integration failed (implicit solve or solve_ivp step "
                     "failure).",
}
_EVENT_KINDS = {_S.FULLY_INSERTED: "fully_inserted", _S.EJECTED: "ejected",
                _S.DIVERGED: "diverged", _S.SOLVE_FAILED: "solve_failed"}
_SUCCESS = (_S.OK, _S.FULLY_INSERTED, _S.EJECTED)
_FAILED = (_S.DIVERGED, _S.SOLVE_FAILED)

#: Default number of modes for the env integrator with fixed substeps (``tol=None``) and for
#: the reference routes.
DEFAULT_MODES_ENV = 3
DEFAULT_MODES_REFERENCE = 12
#: Default error tolerance of :func:`simulate` [lbar] (exit and tip positions).
DEFAULT_TOL = 1e-3
#: Modal selection: the first ``N`` tried, the step, the largest ``N``.
MODES_START = 4
MODES_STEP = 2
MODES_MAX = 12
#: The modal selection's split of ``tol`` between space and time: the run at ``N`` is accepted
#: when ``gap(N - 2, N) <= max(MODAL_SHARE tol, tol - time_error_check)``, i.e. the modal
#: error may use at least half of ``tol`` and whatever the measured time error leaves (both
#: runs at ``time_tol_used``). The space part, the difference to ``N - 2``, is an upper
#: estimate of the run's modal error where the modes converge monotonically: 1.7-110x over it
#: on the five scenes of ``benchmarks.error_control`` (N at tol 1e-6 against the converged
#: route; the modes converge by 7-110x from N = 4 to 6, by only 1.8-2.7x per two modes beyond
#: 6 on the step loads and the ejection, so a geometric extrapolation of the measured rate,
#: ``g(N)^2 / (g(N - 2) - g(N))`` with ``g(N)`` the gap of N - 2 and N, underestimates the
#: modal error of N = 8 there by 3-5x and is not used). The floor ``MODAL_SHARE tol`` keeps
#: the rule from chasing N where the time error fills the budget. (Until 2026-12-18 the time
#: part was 3x the run's sum of local estimates, ``TIME_ERROR_FACTOR``; the measured check
#: replaced it.)
MODAL_SHARE = 0.5
#: The default path's global time check, run first, at ``N = MODES_START``: the run at ``tol``
#: is compared with a run at ``tol / TIME_CHECK_RATIO``; where their largest exit/tip
#: difference (``time_error_check``) exceeds ``TIME_SHARE tol`` the finer run becomes the
#: candidate and is checked the same way, at most ``TIME_CHECK_MAX`` times. The modal selection
#: then runs at the ``time_tol`` it settled on (``time_tol_used``), so that its gaps are modal,
#: not time errors. Why: the local control bounds the error made per unit time, not its
#: growth; where the motion is unstable (a snap-through after a fast ramp, an ejection) the
#: errors made early are amplified, and the sum of the local estimates understates the global
#: error by up to 100x (q 0.744, alpha 3.48 deg, lhat 1.13, c 0.05, p ramped to 0.752 in 2.34
#: T0 then held, 5.35 T0: sum 5.6e-5, error 5.7e-3 at tol 1e-3; docs/dynamics.md, "The global
#: time check"). The ratio 4 (not 10): the check's run is the cheapest that still sees
#: three quarters of the coarse run's error; with 10 the default fell off the speed-vs-error
#: front on the alpha_max ramp of tests/test_pareto.py (tol 1e-2 at 0.798x its work, same
#: error).
TIME_CHECK_RATIO = 4.0
TIME_SHARE = 0.5
TIME_CHECK_MAX = 3
#: ``method="converged"``: the env integrator at this tolerance [lbar] and ``N``.
CONVERGED_TOL = 1e-7
#: The most output steps ``t_end / dt`` of one call: the output arrays are ``(steps + 1, 2 N +
#: 2)`` floats (10^7 steps at N = 12: 2 GB), refused with a ValueError above it rather than
#: failing in numpy's allocation.
MAX_OUTPUT_STEPS = 10_000_000
CONVERGED_MODES = 12


@dataclass(frozen=True)
class SimulationEvent:
    """An event that ended a simulation: ``kind`` in {"fully_inserted", "ejected",
    "diverged", "solve_failed"}, time ``t`` [T0] and a message."""

    kind: str
    t: float
    message: str


@dataclass(frozen=True)
class SimulationResult:
    """A trajectory of the Ritz model.

    Attributes
    ----------
    t : ndarray (K,)
        Output times [T0] (the last one is the event time if an event stopped the run).
    state : ndarray (K, 2 (N + 1))
        Packed states (layout of :mod:`dynamics.model`).
    p, alpha : ndarray (K,)
        Load ``P/(k lbar)`` and tilt [rad] at the output times.
    l_in, u1, u2, theta_tip : ndarray (K,)
        Exit position, tip displacements ``x_tip - 1`` and ``y_tip`` [lbar], tip rotation [rad].
    F_c : ndarray (K,)
        Configurational force ``M(l_in+)^2 / (2B)`` in units of ``k lbar``.
    exit_moment : ndarray (K,)
        ``M(l_in+)`` [B/lbar].
    kinetic, potential : ndarray (K,)
        Kinetic and potential energy [B/lbar]; potential = bending + spring + the dead
        load's potential ``P (x_tip cos alpha - y_tip sin alpha)``.
    energy_drift : float
        The power-balance error ``max |E(t) - E(0) - W(t)| / max |E|``, with ``W`` the work
        of the time-varying load and of the damping. ``method="env"``: ``W`` is accumulated
        on the integrator's own substeps by the Gauss quadrature on its stages (as accurate
        as the motion), so the drift is the integrator's energy error. ``method="reference"``:
        ``W`` by the trapezoidal rule on the output grid (also limited by that rule).
    events : tuple of SimulationEvent
    n_modes, method : int, str
    wall_time : float
        Seconds spent integrating (with the modal selection: all its runs).
    steps, substeps, newton_sweeps : int
        Env steps, Gauss substeps and Newton sweeps (``method="env"``); right-hand-side
        evaluations in ``newton_sweeps`` for ``method="reference"``.
    success, status, message
        ``status`` as :data:`STATUS_MESSAGES`; ``success`` is False only for divergence or a
        failed integration (events that end a scene are successes).
    tol : float or None
        The error tolerance the run was controlled to [lbar] (None: fixed substeps).
    time_error_estimate : float
        Sum over the run of the integrator's local estimates of the exit/tip position error
        [lbar] (step doubling; error-controlled runs only, NaN otherwise). A local measure:
        it does not see the growth of errors where the motion is unstable.
    time_error_check : float
        The default path's global time check (``n_modes=None`` with ``tol``): the largest
        exit/tip difference [lbar] between the runs at ``time_tol_used`` and at
        ``time_tol_used / TIME_CHECK_RATIO``, both at the first N of the selection
        (``modes_tried[0]``): a measured estimate of the time error at that tolerance (the
        finer run's error is ~4x smaller). At most ``TIME_SHARE tol`` unless
        ``time_check_met`` is False. NaN where no check ran.
    time_tol_used : float or None
        The integrator tolerance of the returned run (and of the modal selection): ``tol``, or
        ``tol / 4``, ``tol / 16``, ... where the global check tightened it.
    time_check_met : bool
        False when the check still exceeded ``TIME_SHARE tol`` after ``TIME_CHECK_MAX``
        tightenings (the finest tolerance is used; ``time_error_check`` is the gap of the
        last two, an upper estimate of the finer one's time error).
    modal_error_estimate : float
        Largest difference of the exit and tip positions [lbar] between the run at the chosen
        ``N`` and at ``N - 2`` (the a posteriori estimate of the modal truncation error that
        chose ``N``: an upper estimate of this run's modal error where the modes converge
        monotonically, which it is on the scenes tested; NaN when ``N`` was given).
    modes_tried : tuple of int
        The ``N`` run by the modal selection.
    modal_check_met : bool
        False when the selection stopped at ``MODES_MAX`` with ``modal_error_estimate`` still
        above its budget ``max(MODAL_SHARE tol, tol - time_error_check)``: the run returned
        is the largest N the default path tries, and its modal error may exceed ``tol``
        (give ``n_modes`` above ``MODES_MAX``, or ``method="converged"``, for more).
    max_substeps_per_step, rejected_pairs : int
        Largest number of Gauss substeps in one env step; rejected substep pairs.
    """

    t: np.ndarray
    state: np.ndarray
    p: np.ndarray
    alpha: np.ndarray
    l_in: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    theta_tip: np.ndarray
    F_c: np.ndarray
    exit_moment: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    energy_drift: float
    events: tuple
    n_modes: int
    method: str
    wall_time: float
    steps: int
    substeps: int
    newton_sweeps: int
    success: bool
    status: int
    message: str
    params: np.ndarray = field(repr=False, default=None)
    tol: float | None = None
    time_error_estimate: float = float("nan")
    modal_error_estimate: float = float("nan")
    modes_tried: tuple = ()
    time_error_check: float = float("nan")
    time_tol_used: float | None = None
    time_check_met: bool = True
    modal_check_met: bool = True
    max_substeps_per_step: int = 0
    rejected_pairs: int = 0

    def final_state(self) -> dict:
        """The last output point as a plain dict (for JSON)."""
        return {
            "t": float(self.t[-1]), "p": float(self.p[-1]), "alpha": float(self.alpha[-1]),
            "l_in": float(self.l_in[-1]), "u1": float(self.u1[-1]), "u2": float(self.u2[-1]),
            "theta_tip": float(self.theta_tip[-1]), "F_c": float(self.F_c[-1]),
            "kinetic": float(self.kinetic[-1]), "potential": float(self.potential[-1]),
        }


def ramp(p_final: float, ramp_time: float):
    """``p(t) = p_final min(t / ramp_time, 1)``; ``ramp_time = 0`` is a step load at ``t = 0+``."""
    p_final = check_number("p_final", p_final, 0.0)
    ramp_time = check_number("ramp_time", ramp_time, 0.0, unit="T0")
    if ramp_time == 0.0:
        return lambda t: p_final
    return lambda t: p_final * min(max(t, 0.0) / ramp_time, 1.0)


def _control(name, value, low, high, high_open):
    """A control as a function of time: a constant checked here, a callable checked at every
    time it is evaluated (the env route's output grid, solve_ivp's own times, an event), a
    bad value a ValueError naming the time."""
    if not callable(value):
        v = check_number(name, value, low, high, high_open=high_open)
        return lambda t, v=v: v

    def checked(t):
        try:
            return check_number(name, value(t), low, high, high_open=high_open)
        except ValueError as exc:
            raise ValueError(f"{exc} (at t = {t:g} T0)") from None

    return checked


def _derived(model, params, states, p, alpha):
    """Tip, F_c, energies of each packed state (K, 2n): the columns of
    :func:`dynamics.model_outputs.output_rows`, by name."""
    out = np.empty((states.shape[0], len(_OUTPUT_COLUMNS)))
    _output_rows(np.ascontiguousarray(states, dtype=float), np.ascontiguousarray(p, dtype=float),
                 np.ascontiguousarray(alpha, dtype=float), params, model, _m.make_work(model),
                 out)
    return {name: out[:, j].copy() for j, name in enumerate(_OUTPUT_COLUMNS)}


def _energy_drift(t, p, alpha, k_hat, c, d):
    """Power-balance error of a trajectory (see :class:`SimulationResult`)."""
    E = d["kinetic"] + d["potential"]
    if t.size < 2:
        return 0.0
    # dE/dt = dV/dP dP/dt + dV/dalpha dalpha/dt - 2 c T, V_load = P (x cos a - y sin a)
    tipx = d["u1"] + 1.0
    tipy = d["u2"]
    vload = tipx * np.cos(alpha) - tipy * np.sin(alpha)
    dP = np.diff(p) * k_hat
    da = np.diff(alpha)
    P = p * k_hat
    dW = (0.5 * (vload[1:] + vload[:-1]) * dP
          + 0.5 * (P[1:] * d["load_x"][1:] + P[:-1] * d["load_x"][:-1]) * da
          - c * (d["kinetic"][1:] + d["kinetic"][:-1]) * np.diff(t))
    W = np.concatenate([[0.0], np.cumsum(dW)])
    ref = max(np.abs(E).max(), abs(E[0]), 1e-300)
    return float(np.abs(E - E[0] - W).max() / ref)


_AUTO = object()


def simulate(q: float, alpha=0.0, lhat: float = 0.5, damping: float = 0.0, *, p=0.0,
             t_end: float, dt: float = 0.05, n_modes: int | None = None,
             method: str = "env", tol=_AUTO, n_quad: int | None = None, initial_state=None,
             breakpoints=(), rtol: float = 1e-11, atol: float = 1e-12,
             ivp_method: str = "DOP853", max_step: float | None = None,
             settings: dict | None = None, progress: bool = False) -> SimulationResult:
    """Simulate the rod pushed into the sleeve.

    Parameters
    ----------
    q : float
        Stiffness ratio ``16 k lbar^3 / (27 pi^2 B)``, > 0.
    alpha : float or callable
        Tilt [rad] in [0, pi/2), or a function ``alpha(t)`` of time [T0]. The sleeve frame is
        not accelerated (see the module docstring).
    lhat : float
        Inside length ``lhat / lbar``, >= 0.
    damping : float
        ``c`` of the distributed viscous force ``-c v`` on every material point, >= 0, in
        units of ``sqrt(gamma B) / lbar^2``.
    p : float or callable
        Load ``P / (k lbar)`` >= 0, or a function ``p(t)`` (see :func:`ramp`).
    t_end : float
        End time [T0], > 0.
    dt : float
        Env step (``method="env"``/``"converged"``) or output interval
        (``method="reference"``) [T0], > 0.
    n_modes : int, optional
        ``N`` in [1, 64]. Default (``method="env"``): first the global time check at ``N = 4``
        (the run at ``tol`` against ``tol / 4``, tightened until they agree within
        ``TIME_SHARE tol``: ``time_tol_used``, ``time_error_check``), then the modal selection
        at that time tolerance (``N = 4, 6, ...`` until the largest difference ``g`` of the
        exit and tip positions at ``N - 2`` and ``N`` over the run is at most
        ``max(MODAL_SHARE tol, tol - time_error_check)``; ``N <= 12``; the run at ``N`` is
        returned, with ``g`` as its ``modal_error_estimate``), or 3 with fixed substeps
        (``tol=None``); 12 for the reference routes. With ``n_modes`` given, one run at
        ``tol``, no check.
    method : {"env", "converged", "reference"}
        ``"env"``: the environments' Gauss integrator (error-controlled by default);
        ``"converged"``: the same integrator at ``tol = 1e-7`` and ``N = 12`` (the affordable
        converged reference); ``"reference"``: scipy's ``solve_ivp`` on the same equations.
    tol : float or None
        Error tolerance [lbar] of the exit and tip positions, in [1e-9, 0.1]; default 1e-3
        (``method="env"``). It drives the integrator's local error control (settings
        ``time_tol``) and the choice of ``N``. ``None``, or a ``substep_scale`` in
        ``settings``, gives the old fixed substeps ``h <= substep_scale (1 - l_in)^2``.
    n_quad : int, optional
        Gauss nodes ``G`` (default of :func:`dynamics.model.make_model`).
    initial_state : array, optional
        Packed initial state; default the straight rod at rest, ``l_in = 0``.
    breakpoints : sequence of float
        Times [T0] where the controls have kinks (reference only: the integration restarts
        there); those outside (0, t_end) change nothing (a ramp that ends at or after
        ``t_end``).
    rtol, atol, ivp_method, max_step
        Options of ``solve_ivp`` (reference only); ``ivp_method`` in {"DOP853", "RK45",
        "Radau", "BDF", "LSODA"}.
    settings : dict, optional
        Keyword arguments of :func:`dynamics.model.make_model` (substep scale, thresholds).
    progress : bool
        Show a tqdm progress bar.
    """
    q = check_number("q", q, 0.0, low_open=True)
    lhat = check_number("lhat", lhat, 0.0)
    damping = check_number("damping", damping, 0.0)
    t_end = check_number("t_end", t_end, 0.0, low_open=True, unit="T0")
    dt = check_number("dt", dt, 0.0, low_open=True, unit="T0")
    if t_end / dt > MAX_OUTPUT_STEPS:
        raise ValueError(f"t_end / dt = {t_end:g} / {dt:g} = {t_end / dt:.3g} output steps is "
                         f"out of range; allowed: at most {MAX_OUTPUT_STEPS:,} (a longer "
                         f"run: a larger dt, or several calls with initial_state)")
    method = check_choice("method", method, ("env", "converged", "reference"))
    settings = dict(settings or {})
    if method == "converged":
        if tol is _AUTO or tol is None:
            tol = CONVERGED_TOL
        if n_modes is None:
            n_modes = CONVERGED_MODES
    elif method == "env":
        if tol is _AUTO:
            tol = None if "substep_scale" in settings else DEFAULT_TOL
    else:
        if tol is not _AUTO and tol is not None:
            raise ValueError(f"tol = {tol!r} applies to method 'env' or 'converged'; "
                             "method 'reference' takes rtol/atol")
        tol = None
    if tol is not None:
        tol = check_number("tol", tol, 1e-9, 0.1, unit="lbar")
        if "time_tol" in settings:
            raise ValueError("give the tolerance as tol, not as settings['time_tol']")
        settings["time_tol"] = tol
    select_modes = method == "env" and n_modes is None and tol is not None
    if n_modes is None:
        n_modes = (MODES_START if select_modes else
                   DEFAULT_MODES_ENV if method == "env" else DEFAULT_MODES_REFERENCE)
    n_modes = check_int("n_modes", n_modes, 1, _m.MAX_MODES)
    pf = _control("p", p, 0.0, None, False)
    af = _control("alpha", alpha, 0.0, 0.5 * math.pi, True)
    pf(0.0)  # both checked before any work
    af(0.0)
    if np.ndim(breakpoints) == 0:
        raise ValueError(f"breakpoints = {breakpoints!r} is not allowed; allowed: a sequence "
                         f"of times >= 0 T0, e.g. (2.0,)")
    bps = sorted(check_number(f"breakpoints[{i}]", b, 0.0, unit="T0")
                 for i, b in enumerate(breakpoints))
    params = _m.make_params(q, lhat, damping)
    if method in ("env", "converged"):
        settings["track_power"] = True
        # the controls on the output grid, evaluated and checked once for all the runs of the
        # time check and of the modal selection
        grid = _control_grid(pf, af, t_end, dt)

        def run(N, time_tol=None):
            st = settings if time_tol is None else dict(settings, time_tol=time_tol)
            model = _m.make_model(N, n_quad, **st)
            y0 = _initial(model, initial_state, lhat, N)
            res = _simulate_env(model, params, pf, af, y0, grid, progress, tol,
                                "env" if method == "env" else "converged")
            return _replace(res, time_tol_used=st.get("time_tol"))

        if not select_modes:
            return run(n_modes)
        if initial_state is not None:
            raise ValueError("the modal selection (n_modes=None with tol) starts from the "
                             "straight rod; give n_modes with an initial_state")
        # 1. the global time check, at the first N: the run at tol against
        #    tol / TIME_CHECK_RATIO (and tighter, above); the modal selection then runs at the
        #    time_tol it settles on, so that its gaps are not time errors
        time_tol = tol
        low = run(n_modes, time_tol)
        wall = low.wall_time
        check, met = float("nan"), False
        for _ in range(TIME_CHECK_MAX + 1):
            finer_tol = max(time_tol / TIME_CHECK_RATIO, 1e-12)   # make_model's lower bound
            finer = run(n_modes, finer_tol)
            wall += finer.wall_time
            check = _position_gap(low, finer)
            if check <= TIME_SHARE * tol:
                met = True
                break
            low, time_tol = finer, finer_tol   # not met after the last: the finest run
        # 2. the modal selection at that time_tol
        tried = [n_modes]
        while True:
            N = tried[-1] + MODES_STEP
            high = run(N, time_tol)
            wall += high.wall_time
            tried.append(N)
            est = _position_gap(low, high)
            budget = max(MODAL_SHARE * tol, tol - check)
            if est <= budget or N + MODES_STEP > MODES_MAX:
                break
            low = high
        # wall_time: all the runs of the selection and of the check
        return _replace(high, modal_error_estimate=est, modes_tried=tuple(tried),
                        wall_time=wall, time_error_check=check, time_check_met=met,
                        modal_check_met=bool(est <= budget))
    model = _m.make_model(n_modes, n_quad, **settings)
    y0 = _initial(model, initial_state, lhat, n_modes)
    ivp_method = check_choice("ivp_method", ivp_method, ("DOP853", "RK45", "Radau", "BDF",
                                                          "LSODA"))
    rtol = check_number("rtol", rtol, 1e-14, 1e-2)
    atol = check_number("atol", atol, 1e-16, 1e-2)
    if max_step is not None:
        max_step = check_number("max_step", max_step, 0.0, low_open=True, unit="T0")
    return _simulate_reference(model, params, pf, af, y0, t_end, dt, bps, rtol, atol,
                               ivp_method, max_step, progress)


def _initial(model, initial_state, lhat, N):
    if initial_state is None:
        return np.zeros(2 * (N + 1))
    return _m.check_state(model, initial_state, lhat).copy()


def _replace(res, **kw):
    import dataclasses
    return dataclasses.replace(res, **kw)


def position_gap(a: SimulationResult, b: SimulationResult) -> float:
    """Largest difference of the exit and tip positions [lbar] of two runs on the same output
    grid (over their common times; ``inf`` if they share none). An event's last row (the state
    at the event time, inside the last env step at a time that depends on the substeps) is
    left out: comparing two such rows compares the moving rod at two different times."""
    k = min(a.t.size, b.t.size)
    if a.t.size != b.t.size or a.status != _S.OK or b.status != _S.OK:
        k -= 1                    # an event ended a run: compare the common env steps
    if k <= 0:
        return float("inf")
    du = np.hypot(a.u1[:k] - b.u1[:k], a.u2[:k] - b.u2[:k])
    dl = np.abs(a.l_in[:k] - b.l_in[:k])
    return float(max(du.max(), dl.max()))


def _position_gap(a: SimulationResult, b: SimulationResult) -> float:
    """:func:`position_gap`, and at least the difference of the end times [T0] when the two
    runs end differently (the modal selection's estimate: not converged)."""
    gap = position_gap(a, b)
    if a.status != b.status:
        gap = max(gap, abs(a.t[-1] - b.t[-1]))  # different outcomes: not converged
    return gap


def _grid(t_end, dt):
    # at least one step: t_end below dt (t_end = 1e-12 at dt 0.05) is one step of t_end
    n_steps = max(1, int(math.ceil(t_end / dt - 1e-9)))
    t = np.arange(n_steps + 1) * dt
    t[-1] = t_end
    return t


def _finish(model, params, t, states, controls, status, event_t, method, wall, steps, subs,
            sweeps, work_done=None, extra=None):
    p, alpha = controls
    d = _derived(model, params, states, p, alpha)
    if work_done is None:
        drift = _energy_drift(t, p, alpha, params[0], params[2], d)
    else:
        E = d["kinetic"] + d["potential"]
        ref = max(np.abs(E).max(), 1e-300)
        drift = float(np.abs(E - E[0] - work_done[:E.size]).max() / ref) if E.size > 1 else 0.0
    events = ()
    if status != _S.OK:
        kind = _EVENT_KINDS[status]
        events = (SimulationEvent(kind, float(event_t), STATUS_MESSAGES[status]),)
    return SimulationResult(
        t=t, state=states, p=p, alpha=alpha, l_in=d["l_in"], u1=d["u1"], u2=d["u2"],
        theta_tip=d["theta_tip"], F_c=d["F_c"], exit_moment=d["exit_moment"],
        kinetic=d["kinetic"], potential=d["potential"], energy_drift=drift, events=events,
        n_modes=model.phi.shape[0], method=method, wall_time=wall, steps=steps,
        substeps=subs, newton_sweeps=sweeps, success=status in _SUCCESS, status=int(status),
        message=STATUS_MESSAGES[status], params=params, **(extra or {}))


def _progress(progress, total, desc):
    if not progress:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="step", leave=False)


def _control_grid(pf, af, t_end, dt):
    """``(t, p, alpha)`` on the output grid of ``t_end``, ``dt`` [T0]: the controls evaluated
    and checked at every output time (a bad value raises, naming the time)."""
    tgrid = _grid(t_end, dt)
    p = np.array([pf(t) for t in tgrid])
    a = np.array([af(t) for t in tgrid])
    return tgrid, p, a


#: Bisection steps of :func:`_locate_event`: the event time to 2^-48 of an output step.
EVENT_BISECTIONS = 48


def _locate_event(model, params, y_start, control, h, status, info_row, work, state_out):
    """The time ``tau`` [T0] into the output step from ``y_start`` at which the event
    (``status``: ejection ``l_in = -lhat``, full insertion) happens, and the state there.

    The kernel stops at the end of the first substep past the event (up to a whole substep
    late: 0.011 T0 and 0.035 lbar past ``-lhat`` on a fast ejection at the defaults). Here the
    step from ``y_start`` is integrated again, with the same error control and the controls
    interpolated as in the step (``control = (p0, p1, alpha0, alpha1)`` over ``h``), to
    ``tau`` chosen by bisection between the last time without the event and the earliest
    with it. ``state_out`` (the kernel's state past the event on entry) receives the state of
    the earliest integration with the event (just past it: ``l_in`` at ``-lhat`` to
    round-off, on the event's side); returns ``(tau, diagnostics row)``: that integration's
    row, with the substeps and Newton sweeps of every trial added."""
    p0, p1, a0, a1 = control
    lo, hi = 0.0, float(info_row[_ig.INFO_TIME])
    row_hi = info_row.copy()
    out = np.empty((2, y_start.size))
    trial = np.zeros((1, info_row.size))
    spent = info_row.copy()
    for _ in range(EVENT_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            break
        f = mid / h
        ctrl = np.array([[p0, p0 + (p1 - p0) * f, a0, a0 + (a1 - a0) * f]])
        y = y_start.copy()
        st, _ = _ig.rollout_diagnostics(y, ctrl, params, mid, model, work, out, trial)
        for col in (_ig.INFO_SUBSTEPS, _ig.INFO_NEWTON, _ig.INFO_JACOBIANS):
            spent[col] += trial[0, col]
        if st == status:
            hi = min(mid, float(trial[0, _ig.INFO_TIME]))
            state_out[:] = out[1]
            row_hi = trial[0].copy()
        elif st == _S.OK:
            lo = mid
        else:  # a failed trial: keep what is located so far
            break
    row = row_hi.copy()
    row[_ig.INFO_TIME] = hi
    for col in (_ig.INFO_SUBSTEPS, _ig.INFO_NEWTON, _ig.INFO_JACOBIANS):
        row[col] = spent[col]
    return hi, row


def _simulate_env(model, params, pf, af, y, grid, progress, tol=None, method="env"):
    """One rollout of the env integrator on the output grid ``grid = (t, p, alpha)``
    (:func:`_control_grid`); ``pf``, ``af`` give the controls at an event time."""
    tgrid, p, a = grid
    K = tgrid.size
    controls = np.ascontiguousarray(np.column_stack([p[:-1], p[1:], a[:-1], a[1:]]))
    states = np.empty((K, y.size))
    work = _m.make_work(model)
    info = np.zeros((max(K - 1, 1), 8))
    h = tgrid[1] - tgrid[0]
    last_h = tgrid[-1] - tgrid[-2]
    n_main = K - 1 if abs(last_h - h) < 1e-12 * max(h, 1.0) else K - 2
    chunk = max(1, min(n_main, 2000)) if progress else max(n_main, 1)
    bar = _progress(progress and n_main > chunk, K - 1, "simulate")
    status, done = _S.OK, 0
    t0 = time.perf_counter()
    while done < n_main and status == _S.OK:
        m_ = min(chunk, n_main - done)
        st, k = _ig.rollout_diagnostics(y, controls[done:done + m_], params, h, model, work,
                                        states[done:done + m_ + 1], info[done:done + m_])
        done += k
        status = int(st)
        if bar is not None:
            bar.update(k)
    if status == _S.OK and n_main < K - 1:       # a shorter last step to land on t_end
        st, k = _ig.rollout_diagnostics(y, controls[K - 2:K - 1], params, last_h, model, work,
                                        states[K - 2:K], info[K - 2:K - 1])
        done += k
        status = int(st)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    if status == _ig.STATUS_INVALID_INPUT:   # pragma: no cover - inputs are validated above
        raise ValueError(_ig.STATUS_MESSAGES[status])
    # a failed step (divergence, solve failure) was not taken but its diagnostics count
    steps_info = info[:min(done + 1, info.shape[0])] if status in _FAILED else info[:done]
    tgrid = tgrid[:done + 1].copy()
    p_out = p[:done + 1].copy()
    a_out = a[:done + 1].copy()
    event_t = tgrid[-1]
    if status in (_ig.STATUS_FULLY_INSERTED, _ig.STATUS_EJECTED):
        tau, info[done - 1] = _locate_event(model, params, states[done - 1], controls[done - 1],
                                            tgrid[done] - tgrid[done - 1], status,
                                            info[done - 1], work, states[done])
        event_t = tgrid[done - 1] + tau
        tgrid[done] = event_t
        p_out[done] = np.array([pf(event_t)], dtype=float)[0]
        a_out[done] = np.array([af(event_t)], dtype=float)[0]
    elif status != _S.OK:
        event_t = tgrid[done]
    taken = info[:done]
    work_done = np.concatenate([[0.0], np.cumsum(taken[:, _ig.INFO_POWER_WORK])])
    subs = int(steps_info[:, _ig.INFO_SUBSTEPS].sum())
    sweeps = int(steps_info[:, _ig.INFO_NEWTON].sum())
    extra = {
        "tol": tol,
        "time_error_estimate": (float(steps_info[:, _ig.INFO_ERROR_ESTIMATE].sum())
                                if tol is not None else float("nan")),
        "max_substeps_per_step": int(steps_info[:, _ig.INFO_SUBSTEPS].max()) if len(steps_info)
        else 0,
        "rejected_pairs": int(steps_info[:, _ig.INFO_HALVINGS].sum()) if tol is not None else 0,
        "modes_tried": (model.phi.shape[0],),
    }
    return _finish(model, params, tgrid, states[:done + 1], (p_out, a_out), status, event_t,
                   method, wall, done, subs, sweeps, work_done, extra)


def exit_events(lhat: float, min_outside_length: float):
    """Terminal ``solve_ivp`` events on the state ``y = [l_in, ...]``: ejection (``l_in``
    falls through ``-lhat``) and full insertion (the outside length ``1 - l_in`` falls
    through ``min_outside_length``) [lbar]."""

    def ejected(t, y):
        return y[0] + lhat

    def inserted(t, y):
        return (1.0 - y[0]) - min_outside_length

    for event in (ejected, inserted):
        event.terminal = True
        event.direction = -1
    return ejected, inserted


def _simulate_reference(model, params, pf, af, y0, t_end, dt, bps, rtol, atol, ivp_method,
                        max_step, progress):
    from scipy.integrate import solve_ivp

    n2 = y0.size
    work = _m.make_work(model)
    # pf, af check every value (_control): at solve_ivp's own times too, so a NaN or a load
    # below 0 is a ValueError naming it and the time, not a "diverged" run or a silent p < 0

    out = np.empty(n2)
    k_hat = params[0]
    lhat = params[1]
    lmin = model.settings[_m.SET_MIN_OUTSIDE]
    nfev = [0]

    nan_out = np.full(n2, np.nan)

    def rhs(t, y):
        # A trial state outside the domain (l_in >= 1, non-finite) is not a divergence: the
        # step that produced it is a trial of solve_ivp (e.g. its first-step guess after a
        # restart at a breakpoint). NaN makes solve_ivp reject that trial and shrink the step;
        # a divergence is a non-finite accepted solution or a failed integration.
        nfev[0] += 1
        if not np.all(np.isfinite(y)) or y[0] >= 1.0:
            return nan_out.copy()
        ok = _m.acceleration(y, pf(t) * k_hat, af(t), params, model, work, out)
        if not ok or not np.all(np.isfinite(out)):
            return nan_out.copy()
        return out.copy()

    ejected, inserted = exit_events(lhat, lmin)

    tgrid = _grid(t_end, dt)
    cuts = [0.0] + [b for b in bps if 0.0 < b < t_end] + [t_end]
    ts = [np.array([0.0])]
    ys = [y0[None, :].copy()]
    status = _S.OK
    event_t = t_end
    y = y0.copy()
    bar = _progress(progress, len(cuts) - 1, "reference")
    t0 = time.perf_counter()
    kw = {} if max_step is None else {"max_step": max_step}
    for a, b in zip(cuts[:-1], cuts[1:]):
        sel = tgrid[(tgrid > a) & (tgrid <= b)]
        if sel.size == 0 or sel[-1] != b:
            sel = np.append(sel, b)
        with np.errstate(invalid="ignore", over="ignore"):
            sol = solve_ivp(rhs, (a, b), y, method=ivp_method, t_eval=sel, rtol=rtol,
                            atol=atol, events=(ejected, inserted), **kw)
        # an event before the segment's first output time leaves no output: scipy then
        # returns lists, not (n2, 0) arrays
        sol_t = np.asarray(sol.t, dtype=float).reshape(-1)
        sol_y = np.asarray(sol.y, dtype=float).reshape(n2, sol_t.size)
        if not (np.all(np.isfinite(sol_y)) and np.all(np.isfinite(rhs(b, sol_y[:, -1])))
                if sol_y.size else True):
            status = _S.DIVERGED
            event_t = sol_t[-1] if sol_t.size else a
            break
        if sol_t.size:
            ts.append(sol_t)
            ys.append(sol_y.T)
        if sol.status == 1:
            if sol.t_events[0].size:
                status, event_t, ye = _S.EJECTED, sol.t_events[0][0], sol.y_events[0][0]
            else:
                status, event_t, ye = (_S.FULLY_INSERTED, sol.t_events[1][0],
                                       sol.y_events[1][0])
            ts.append(np.array([event_t]))
            ys.append(ye[None, :])
            break
        if sol.status < 0:
            status = _S.SOLVE_FAILED
            event_t = sol_t[-1] if sol_t.size else a
            break
        y = sol_y[:, -1].copy()
        if bar is not None:
            bar.update(1)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    t = np.concatenate(ts)
    states = np.concatenate(ys)
    # drop duplicate times (an event on an output point)
    keep = np.concatenate([[True], np.diff(t) > 0])
    t = t[keep]
    controls = (np.array([pf(ti) for ti in t], dtype=float),
                np.array([af(ti) for ti in t], dtype=float))
    return _finish(model, params, t, states[keep], controls, status, event_t, "reference",
                   wall, int(t.size - 1), 0, nfev[0])
