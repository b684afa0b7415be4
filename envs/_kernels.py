r"""Compiled env step of every task and fidelity: controls, physics, oracle, reward, observation.

One numba function advances one env by one control step (:func:`step_qs` for the quasistatic
fidelity, :func:`step_dyn` for the Ritz model of :mod:`dynamics.integrators`, :func:`step_auto`
for the adaptive model that switches between them); the batched versions
(:func:`step_qs_batch`, :func:`step_dyn_batch`, :func:`step_auto_batch` and their one-thread
``*_rows`` twins, each row loop written once and compiled twice) run the same function over
the rows of the batch, so the single env and the vector env share every line of physics,
reward and termination. No Gymnasium here; the Python layer is :mod:`envs.base`.

Packed arrays (float64 unless said)
-----------------------------------
``consts`` (NC,): the env's constants and the episode's scene, layout ``C_*`` (written by the
Python layer at construction and reset; the episode part by :func:`reset_scene`).
``episode`` (NE,): the episode state, layout ``E_*``: time, controls, timers, the quasi-static
state (8 entries from ``E_QS``, :mod:`dynamics.quasistatic`) and the model state (from
``E_DYN``, :mod:`dynamics.model`).
``tab`` (2, nA, nP): the oracle's tables on a uniform grid of tilt and load (grid in
``consts[C_TAB_*]``): ``tab[0]`` the lowest ``omega_1^2 / Omega^2`` of the first stable
equilibrium, ``tab[1]`` the tip rotation of the first unstable equilibrium (the saddle that
bounds its basin; ``inf`` where there is none).
``bounds`` (3, NO): the raw observation bounds (rows 0, 1) and the scales (row 2, powers of
two): ``obs[i] = clip(value_i, bounds[0, i], bounds[1, i]) / bounds[2, i]`` as float32;
``obs`` (NO,) float32; ``info`` (NI,): reward terms and diagnostics, layout ``I_*``.

Outcomes (return value): :class:`Outcome` (0 running, 1 success, the failures 2 ejected,
3 jumped, 4 fully inserted, 5 diverged, 6 quasistatic-invalid, 7 invalid input; 8 truncated,
reported by the Python layer). The envs hold these arrays under the same names
(``_consts``, ``_episode``; :class:`envs.base.EnvConfig` the ``consts_template`` each reset
starts from).
"""

# ruff: noqa: F821  (the C_*/E_*/I_* index constants are generated from the layouts)
from __future__ import annotations

import math
import types
from enum import IntEnum

import numba
import numpy as np

from dynamics import _closed_form as cf
from dynamics import integrators as ig
from dynamics import quasistatic as qs
from dynamics.integrators import step_rod
from dynamics.model import RodModel, _static_newton, energies, tip_position

TASK_RESTABILIZE = 0
TASK_TILT = 1
TASK_TRACK = 2


class Outcome(IntEnum):
    """How a step left the episode (the kernels return these codes; ``info["outcome"]`` is
    the lower-case name). ``TRUNCATED`` is never returned by a kernel: the Python layer
    reports it when the time limit ends a running episode."""

    RUNNING = 0
    SUCCESS = 1
    EJECTED = 2
    JUMPED = 3
    FULLY_INSERTED = 4
    DIVERGED = 5
    QUASISTATIC_INVALID = 6
    INVALID_INPUT = 7
    TRUNCATED = 8


#: ``Outcome`` names by code (``info["outcome"]``).
OUTCOME_NAMES = tuple(o.name.lower() for o in Outcome)
# plain ints for the compiled code (numba reads module globals as compile-time constants)
OUTCOME_RUNNING = int(Outcome.RUNNING)
OUTCOME_SUCCESS = int(Outcome.SUCCESS)
OUTCOME_EJECTED = int(Outcome.EJECTED)
OUTCOME_JUMPED = int(Outcome.JUMPED)
OUTCOME_FULLY_INSERTED = int(Outcome.FULLY_INSERTED)
OUTCOME_DIVERGED = int(Outcome.DIVERGED)
OUTCOME_QS_INVALID = int(Outcome.QUASISTATIC_INVALID)
OUTCOME_INVALID = int(Outcome.INVALID_INPUT)
OUTCOME_TRUNCATED = int(Outcome.TRUNCATED)

# ---- packed layouts, each declared once: an ordered list of names from which the index
# constants ``C_<name>``, ``E_<name>``, ``I_<name>`` are generated below (tested: the
# constants numba compiles are these positions).
#: ``consts``: the env's constants and the episode's scene.
CONSTS_FIELDS = (
    'TASK', 'DYNAMIC', 'DT', 'K', 'LHAT', 'DAMP', 'QSP0', 'QSP1', 'QSP2', 'DYP0', 'DYP1', 'DYP2',
    'P_MAX', 'RATE_P', 'ALPHA_LO', 'ALPHA_HI', 'RATE_A', 'ALPHA_START', 'ALPHA_TARGET', 'P_GOAL',
    'STRAIGHT_TOL', 'SETTLE_TOL', 'HOLD_TIME', 'VALIDITY_TOL', 'TILT_TOL', 'JUMP_DWELL',
    'CONTROL_LOAD', 'LOAD_RATE_FIXED', 'LOAD_RAMP_TIME', 'LOAD_MARGIN', 'REF_AMP', 'REF_PERIOD',
    'REF_AMP_FRACTION', 'U2_TRACK_MAX', 'THETA_TRACK_MAX', 'W_TIME', 'W_PROGRESS', 'W_DEVIATION',
    'W_ACTION', 'W_TILT', 'W_TRACKING', 'W_SUCCESS', 'W_FAILURE', 'TAB_A0', 'TAB_DA', 'TAB_NA',
    'TAB_P0', 'TAB_DP', 'TAB_NP', 'REWARD_HORIZON', 'DEVIATION_SCALE', 'N_ACTIONS',
    'ALPHA_DRAW_LO', 'ALPHA_DRAW_HI', 'PERIOD_DRAW_LO', 'PERIOD_DRAW_HI', 'AMP_DRAW_LO',
    'AMP_DRAW_HI', 'SCENE_A0', 'SCENE_DA', 'SCENE_N', 'FIXED_TILT', 'SETTLE_HOLD',
)
#: ``episode``: the episode state (the quasi-static state follows at ``E_QS``, the model's at
#: ``E_DYN``). ``ACC_*``: the normalized penalties accumulated so far (each capped at 1).
EPISODE_FIELDS = (
    'T', 'P', 'ALPHA', 'PRATE', 'ARATE', 'HOLD', 'DWELL', 'STEPS', 'OUTCOME', 'ERR_SUM',
    'U2_ABS_MAX', 'SUCCESS_TIME', 'DELTA', 'SCR0', 'SCR1', 'SCR2', 'SCR3',
    'ACC_TIME', 'ACC_DEVIATION', 'ACC_ACTION', 'ACC_TRACKING', 'MODE', 'SETTLED_TIME',
    'SWITCHES', 'QS_DELTA', *(f'QS_SAVE{i}' for i in range(qs.QS_STATE_SIZE)),
)
#: ``info``: reward terms and diagnostics.
INFO_FIELDS = (
    'REWARD', 'R_TIME', 'R_PROGRESS', 'R_DEVIATION', 'R_ACTION', 'R_TILT', 'R_TRACKING',
    'R_SUCCESS', 'R_FAILURE', 'T', 'P', 'ALPHA', 'L_IN', 'U1', 'U2', 'THETA_TIP', 'L_EQ', 'U2_EQ',
    'OMEGA2', 'DEVIATION', 'HOLD', 'SADDLE', 'U_REF', 'TRACK_ERR', 'MODEL_STATUS', 'SUCCESS_TIME',
    'P_GOAL', 'U2_ABS_MAX', 'KINETIC', 'DAMPING', 'ALPHA_TARGET', 'REF_PERIOD', 'REF_AMP',
    'DYNAMIC_ACTIVE', 'SWITCHES',
)


def _generate(prefix, fields):
    for i, name in enumerate(fields):
        globals()[prefix + name] = i
    return len(fields)


NC = _generate("C_", CONSTS_FIELDS)
E_QS = _generate("E_", EPISODE_FIELDS)
E_DYN = E_QS + qs.QS_STATE_SIZE
NI = _generate("I_", INFO_FIELDS)
_INFO_RENAME = {"SWITCHES": "model_switches", "REWARD": "reward",
                "TRACK_ERR": "tracking_error", "OMEGA2": "omega2_1",
                "SUCCESS_TIME": "restabilize_time", "U2_ABS_MAX": "max_deflection",
                "REF_AMP": "reference_amplitude", "REF_PERIOD": "reference_period"}
#: ``info`` keys in layout order (``reward_<term>`` for the reward terms).
INFO_KEYS = tuple("reward_" + n[2:].lower() if n.startswith("R_") else
                  _INFO_RENAME.get(n, n.lower()) for n in INFO_FIELDS)
REWARD_TERMS = ("time", "progress", "deviation", "action", "tilt", "tracking", "success",
                "failure")

NO = 16  # observation length (meanings in the env docstrings)

TWO_PI = 2.0 * math.pi


# ============================================================================ oracle helpers
@numba.njit(cache=True)
def table_lookup(tab, which, consts, alpha, p):
    """Bilinear interpolation of ``tab[which]`` at ``(alpha, p)`` (clamped to the grid).

    Where a corner is not finite (``tab[1]``: no saddle), the result is ``inf``.
    """
    na = int(consts[C_TAB_NA])
    npnt = int(consts[C_TAB_NP])
    if na > 1:
        x = (alpha - consts[C_TAB_A0]) / consts[C_TAB_DA]
        x = min(max(x, 0.0), na - 1.0)
        i = min(int(x), na - 2)
        fx = x - i
    else:
        i = 0
        fx = 0.0
    y = (p - consts[C_TAB_P0]) / consts[C_TAB_DP]
    y = min(max(y, 0.0), npnt - 1.0)
    j = min(int(y), npnt - 2)
    fy = y - j
    v00 = tab[which, i, j]
    v01 = tab[which, i, j + 1]
    if na > 1:
        v10 = tab[which, i + 1, j]
        v11 = tab[which, i + 1, j + 1]
    else:
        v10 = v00
        v11 = v01
    if not (math.isfinite(v00) and math.isfinite(v01) and math.isfinite(v10)
            and math.isfinite(v11)):
        return np.inf
    return ((1 - fx) * ((1 - fy) * v00 + fy * v01) + fx * ((1 - fy) * v10 + fy * v11))


@numba.njit(cache=True)
def _high_u2(theta, alpha, k):
    """Tip deflection on the high root at tip rotation ``theta`` (nan where it does not exist)."""
    pl, ph = cf.branch_loads(theta, alpha, k)
    if not math.isfinite(ph):
        return np.nan, np.nan
    return cf.tip_state(theta, alpha, k, ph)[2], ph


@numba.njit(cache=True)
def goal_load(alpha, k, straight_tol):
    """The load on the restabilized (high) branch at which the tip deflection is
    ``straight_tol`` [lbar]: beyond it, up to full insertion at ``1/cos(alpha)``, the
    oracle's stable rod is straight to within ``straight_tol``. ``nan`` if not found."""
    step = 0.002
    a = 1e-9
    ua, pa = _high_u2(a, alpha, k)
    if not (ua < straight_tol):
        return pa
    b = a
    for _ in range(800):
        b = a + step
        ub, pb = _high_u2(b, alpha, k)
        if not math.isfinite(ub):
            return np.nan
        if ub >= straight_tol:
            break
        a = b
        step *= 1.2
    else:
        return np.nan
    for _ in range(80):
        m = 0.5 * (a + b)
        um, pm = _high_u2(m, alpha, k)
        if um < straight_tol:
            a = m
        else:
            b = m
    return _high_u2(0.5 * (a + b), alpha, k)[1]


@numba.njit(cache=True)
def low_branch_extent(alpha, k):
    """``(theta_end, u2_max)``: the low root's tip rotation where the tip deflection
    ``u2`` stops growing (its maximum, or the fold with the high root), and that ``u2``.
    On ``[0, theta_end]`` the map ``p -> u2`` of the loading path is increasing."""
    n = 400
    top = 0.5 * math.pi - alpha
    best = 0.0
    th_best = 0.0
    for i in range(1, n + 1):
        th = top * i / n
        pl, ph = cf.branch_loads(th, alpha, k)
        if not math.isfinite(pl):
            break
        u2 = cf.tip_state(th, alpha, k, pl)[2]
        if u2 <= best:
            break
        best = u2
        th_best = th
    return th_best, best


@numba.njit(cache=True)
def open_loop_load(u_target, alpha, k, theta_end):
    """The quasi-static load at which the loading path's tip deflection is ``u_target``
    (0 <= u_target <= u2 at ``theta_end``): bisection in the tip rotation on the low root."""
    if u_target <= 0.0:
        return 0.0
    a = 0.0
    b = theta_end
    for _ in range(60):
        m = 0.5 * (a + b)
        pl, ph = cf.branch_loads(m, alpha, k)
        u2 = cf.tip_state(m, alpha, k, pl)[2]
        if u2 < u_target:
            a = m
        else:
            b = m
    return cf.branch_loads(0.5 * (a + b), alpha, k)[0]


@numba.njit(cache=True)
def reference_deflection(t, amp, period):
    """The Track reference ``u_ref(t) = amp (1 - cos(2 pi t / period)) / 2`` [lbar] and its
    rate [lbar/T0]."""
    w = TWO_PI / period
    return 0.5 * amp * (1.0 - math.cos(w * t)), 0.5 * amp * w * math.sin(w * t)


# ============================================================================ the tasks
# Each task's compiled logic in its own small functions; the step calls them through the
# dispatch functions below (one branch on the task per layer). Python settings: envs/tasks.py.

# ---- Restabilize (and the parts Tilt shares)
@numba.njit(cache=True)
def _restabilize_reset(consts, a0):
    """``p_max`` between the goal and full insertion at the target tilt; True if no goal."""
    pg = consts[C_P_GOAL]
    pfull = 1.0 / math.cos(consts[C_ALPHA_TARGET])
    consts[C_P_MAX] = pg + consts[C_LOAD_MARGIN] * (pfull - pg)
    return not (pg > 0.0 and pg < pfull)


@numba.njit(cache=True)
def _load_rate_only(action, consts):
    """``(rate_p, rate_a, |a|^2)``: the action sets the load rate (Restabilize, Track)."""
    u0 = min(max(action[0], -1.0), 1.0)
    return u0 * consts[C_RATE_P], 0.0, u0 * u0


@numba.njit(cache=True)
def _restabilize_observation(consts, t, hold):
    """``p_goal``, hold progress, time."""
    return consts[C_P_GOAL], min(hold, 1.0), t


@numba.njit(cache=True)
def _loading_terms(consts, episode, p0, p1, step_frac):
    """``(time, progress)`` reward terms (Restabilize, Tilt)."""
    pg = consts[C_P_GOAL]
    r_time = -consts[C_W_TIME] * _accrue(episode, E_ACC_TIME, step_frac)
    r_progress = consts[C_W_PROGRESS] * (min(p1, pg) - min(p0, pg)) / pg
    return r_time, r_progress


# ---- Tilt
@numba.njit(cache=True)
def _tilt_reset(consts, a0):
    bad = _restabilize_reset(consts, a0)
    if consts[C_CONTROL_LOAD] == 0.0:
        consts[C_LOAD_RATE_FIXED] = consts[C_P_GOAL] / consts[C_LOAD_RAMP_TIME]
    return bad


@numba.njit(cache=True)
def _tilt_rates(action, consts):
    """``(rate_p, rate_a, |a|^2)``: load and tilt rates (or the tilt rate and a fixed ramp)."""
    u0 = min(max(action[0], -1.0), 1.0)
    a2 = u0 * u0
    if consts[C_CONTROL_LOAD] > 0.0:
        u1 = min(max(action[1], -1.0), 1.0)
        a2 += u1 * u1
        return u0 * consts[C_RATE_P], u1 * consts[C_RATE_A], a2
    return consts[C_LOAD_RATE_FIXED], u0 * consts[C_RATE_A], a2


@numba.njit(cache=True)
def _tilt_observation(consts, t, hold):
    """Target tilt, ``p_goal`` there, hold progress."""
    return consts[C_ALPHA_TARGET], consts[C_P_GOAL], min(hold, 1.0)


@numba.njit(cache=True)
def _tilt_term(consts, a0, a1):
    """The potential-based tilt term toward the target tilt."""
    span = max(consts[C_ALPHA_HI] - consts[C_ALPHA_LO], 1e-12)
    at = consts[C_ALPHA_TARGET]
    return -consts[C_W_TILT] * (abs(a1 - at) - abs(a0 - at)) / span


# ---- Track
@numba.njit(cache=True)
def _track_reset(consts, a0):
    """The reference amplitude from its fraction of ``u2_max``; ``p_max``; True if none."""
    pg = consts[C_P_GOAL]
    u2m = consts[C_U2_TRACK_MAX]
    consts[C_REF_AMP] = consts[C_REF_AMP_FRACTION] * u2m
    consts[C_P_MAX] = min(pg * (1.0 + consts[C_LOAD_MARGIN]), 0.9 / math.cos(a0))
    return not (u2m > 0.0 and pg > 0.0)


@numba.njit(cache=True)
def _track_observation(consts, t, hold):
    """``u_ref(t)``, ``u_ref(t + dt)``, ``du_ref/dt``."""
    ur, urd = reference_deflection(t, consts[C_REF_AMP], consts[C_REF_PERIOD])
    un, und = reference_deflection(t + consts[C_DT], consts[C_REF_AMP], consts[C_REF_PERIOD])
    return ur, un, urd


@numba.njit(cache=True)
def _track_terms(consts, episode, u2, t1, step_frac):
    """``(tracking, u_ref)``: the tracking term and the reference at the step's end."""
    u_ref, urd = reference_deflection(t1, consts[C_REF_AMP], consts[C_REF_PERIOD])
    err = abs(u2 - u_ref) / consts[C_REF_AMP]
    episode[E_ERR_SUM] += err
    r_tracking = -consts[C_W_TRACKING] * _accrue(episode, E_ACC_TRACKING,
                                                 min(err, 1.0) * step_frac)
    return r_tracking, u_ref


# ---- dispatch
@numba.njit(cache=True)
def _task_reset(task, consts, a0):
    if task == TASK_TRACK:
        return _track_reset(consts, a0)
    if task == TASK_TILT:
        return _tilt_reset(consts, a0)
    return _restabilize_reset(consts, a0)


@numba.njit(cache=True)
def _task_rates(task, action, consts):
    if task == TASK_TILT:
        return _tilt_rates(action, consts)
    return _load_rate_only(action, consts)


@numba.njit(cache=True)
def _task_observation(task, consts, t, hold):
    if task == TASK_TRACK:
        return _track_observation(consts, t, hold)
    if task == TASK_TILT:
        return _tilt_observation(consts, t, hold)
    return _restabilize_observation(consts, t, hold)


@numba.njit(cache=True)
def _task_has_success(task):
    return task != TASK_TRACK


@numba.njit(cache=True)
def _task_at_target(task, consts, a1):
    """The task's own success condition beyond the straight, settled rod at ``p_goal``."""
    if task == TASK_TILT:
        return abs(a1 - consts[C_ALPHA_TARGET]) <= consts[C_TILT_TOL]
    return True


@numba.njit(cache=True)
def _task_terms(task, consts, episode, p0, p1, a0, a1, u2, t1, step_frac):
    """``(time, progress, tilt, tracking, u_ref)`` reward terms of the task."""
    if task == TASK_TRACK:
        r_tracking, u_ref = _track_terms(consts, episode, u2, t1, step_frac)
        return 0.0, 0.0, 0.0, r_tracking, u_ref
    r_time, r_progress = _loading_terms(consts, episode, p0, p1, step_frac)
    r_tilt = _tilt_term(consts, a0, a1) if task == TASK_TILT else 0.0
    return r_time, r_progress, r_tilt, 0.0, 0.0


# ============================================================================ reset
@numba.njit(cache=True)
def reset_scene(consts, episode, tab, bounds, obs, info):
    """Start an episode: derived scene quantities (load range, reference amplitude) into
    ``consts``, the unloaded straight rod at rest into ``episode``, the first observation into
    ``obs``. The Python layer has written the scene: ``consts[C_ALPHA_START]``,
    ``consts[C_ALPHA_TARGET]``, the oracle's goal ``consts[C_P_GOAL]`` (Restabilize, Tilt: the
    goal load at the target tilt; Track: the top of the rising loading path) and, for Track,
    ``consts[C_U2_TRACK_MAX]``, ``consts[C_THETA_TRACK_MAX]``, ``consts[C_REF_PERIOD]`` and
    ``consts[C_REF_AMP_FRACTION]`` (from the per-scene cache of :class:`envs.base.EnvConfig`).
    Returns 0, or ``OUTCOME_INVALID`` if the scene has no goal (not a valid scene)."""
    for i in range(episode.shape[0]):
        episode[i] = 0.0
    a0 = consts[C_ALPHA_START]
    task = int(consts[C_TASK])
    bad = _task_reset(task, consts, a0)
    episode[E_ALPHA] = a0
    episode[E_SUCCESS_TIME] = -1.0  # until success (no NaN in info: Gymnasium compares infos)
    q = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    qs.qs_set_state(0.0, 0.0, a0, consts[C_K], q)
    # the model state (if any) stays zero: straight, l_in = 0, at rest; the oracle's lowest
    # omega^2 of that state (unloaded: the axial spring-mass mode), as a step observes it
    omega2 = table_lookup(tab, 0, consts, a0, 0.0)
    for i in range(info.shape[0]):
        info[i] = 0.0
    _observe(consts, episode, tab, bounds, obs, info, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, omega2)
    # the info row of the start (what a step's row says; the native vector env returns it)
    info[I_ALPHA] = a0
    info[I_OMEGA2] = omega2
    info[I_SUCCESS_TIME] = -1.0
    _scene_info(consts, info)
    return OUTCOME_INVALID if bad else 0


@numba.njit(cache=True)
def _draw(consts, lo_slot, draws, k):
    """``(value, k')``: ``consts[lo]`` if the range ``consts[lo], consts[lo + 1]`` is one point,
    else ``lo + (hi - lo) draws[k]`` (``Generator.uniform``'s formula) and the next draw."""
    lo = consts[lo_slot]
    hi = consts[lo_slot + 1]
    if hi == lo:
        return lo, k
    return lo + (hi - lo) * draws[k], k + 1


@numba.njit(cache=True)
def reset_drawn(template, scene_tab, draws, consts, episode, tab, bounds, obs, info):
    """A new episode from the constants ``template`` (NC,) and uniform ``draws`` in [0, 1)
    (one per randomized range, in the order tilt, reference period, reference amplitude):
    the scene is drawn, the oracle's goal interpolated in ``scene_tab`` (n, 3) (the cache of
    :class:`envs.base.EnvConfig`, grid in ``consts[C_SCENE_*]``), and :func:`reset_scene` run.
    The same numbers as ``EnvConfig.draw_scene`` + ``apply_scene`` (tested)."""
    for i in range(consts.shape[0]):
        consts[i] = template[i]
    alpha, k = _draw(consts, C_ALPHA_DRAW_LO, draws, 0)
    period, k = _draw(consts, C_PERIOD_DRAW_LO, draws, k)
    amplitude, k = _draw(consts, C_AMP_DRAW_LO, draws, k)
    n = int(consts[C_SCENE_N])
    if n == 1:
        i = 0
        f = 0.0
    else:
        x = (alpha - consts[C_SCENE_A0]) / consts[C_SCENE_DA]
        x = min(max(x, 0.0), n - 1.0)
        i = min(int(x), n - 2)
        f = x - i
    if consts[C_FIXED_TILT] != 0.0:
        consts[C_ALPHA_LO] = alpha
        consts[C_ALPHA_HI] = alpha
    if n == 1:
        consts[C_P_GOAL] = scene_tab[0, 0]
        consts[C_U2_TRACK_MAX] = scene_tab[0, 1]
        consts[C_THETA_TRACK_MAX] = scene_tab[0, 2]
    else:
        consts[C_P_GOAL] = (1 - f) * scene_tab[i, 0] + f * scene_tab[i + 1, 0]
        consts[C_U2_TRACK_MAX] = (1 - f) * scene_tab[i, 1] + f * scene_tab[i + 1, 1]
        consts[C_THETA_TRACK_MAX] = (1 - f) * scene_tab[i, 2] + f * scene_tab[i + 1, 2]
    consts[C_ALPHA_START] = alpha
    consts[C_ALPHA_TARGET] = alpha
    consts[C_REF_PERIOD] = period
    consts[C_REF_AMP_FRACTION] = amplitude
    return reset_scene(consts, episode, tab, bounds, obs, info)


@numba.njit(cache=True)
def scene_goal(task, alpha, k, straight_tol):
    """The oracle's per-scene numbers at tilt ``alpha`` [rad]: ``(p_goal, u2_track_max,
    theta_track_max)``. Restabilize and Tilt: ``p_goal`` = :func:`goal_load` (``nan`` where
    the scene has none, or where it is not below full insertion ``1/cos(alpha)``); Track: ``p_goal`` the load at the end of the rising path
    (:func:`low_branch_extent`) with its deflection and tip rotation."""
    if task == TASK_TRACK:
        th_end, u2m = low_branch_extent(alpha, k)
        if not (u2m > 0.0):
            return np.nan, 0.0, 0.0
        return cf.branch_loads(th_end, alpha, k)[0], u2m, th_end
    g = goal_load(alpha, k, straight_tol)
    # a goal an episode can reach: below full insertion, p = 1/cos(alpha) (the reset's test,
    # _restabilize_reset); above about 74.6 deg at q = 0.3 Tilt's goal load is not
    if not (g > 0.0 and g < 1.0 / math.cos(alpha)):
        return np.nan, 0.0, 0.0
    return g, 0.0, 0.0


@numba.njit(cache=True)
def scene_goal_grid(task, alphas, k, straight_tol, out):
    """:func:`scene_goal` at each tilt of ``alphas`` (n,) into ``out`` (n, 3)."""
    for i in range(alphas.shape[0]):
        g, u, th = scene_goal(task, alphas[i], k, straight_tol)
        out[i, 0] = g
        out[i, 1] = u
        out[i, 2] = th


@numba.njit(cache=True)
def _scene_info(consts, info):
    info[I_P_GOAL] = consts[C_P_GOAL]
    info[I_DAMPING] = consts[C_DAMP]
    info[I_ALPHA_TARGET] = consts[C_ALPHA_TARGET]
    info[I_REF_PERIOD] = consts[C_REF_PERIOD]
    info[I_REF_AMP] = consts[C_REF_AMP]


# ============================================================================ step pieces
@numba.njit(cache=True)
def _controls(action, consts, episode):
    """Map the normalized action to the new controls; returns ``(p0, p1, a0, a1, a2sum)``."""
    task = int(consts[C_TASK])
    dt = consts[C_DT]
    rate_p, rate_a, a2 = _task_rates(task, action, consts)
    p0 = episode[E_P]
    a0 = episode[E_ALPHA]
    p1 = min(max(p0 + rate_p * dt, 0.0), consts[C_P_MAX])
    a1 = min(max(a0 + rate_a * dt, consts[C_ALPHA_LO]), consts[C_ALPHA_HI])
    return p0, p1, a0, a1, a2


@numba.njit(cache=True)
def _clip(x, lo, hi):
    if not (x == x):
        return 0.0
    return min(max(x, lo), hi)


@numba.njit(cache=True)
def _observe(consts, episode, tab, bounds, obs, info, l_in, u1, u2, theta_tip, l_dot, u2_dot,
             omega2):
    task = int(consts[C_TASK])
    q = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    vals = (episode[E_P], episode[E_PRATE], episode[E_ALPHA], episode[E_ARATE], l_in, u1, u2,
            theta_tip, l_dot, u2_dot, q[qs.QS_L], q[qs.QS_U2], omega2)
    for i in range(13):
        obs[i] = np.float32(_clip(vals[i], bounds[0, i], bounds[1, i]) / bounds[2, i])
    t = episode[E_T]
    hold = episode[E_HOLD] / consts[C_HOLD_TIME] if consts[C_HOLD_TIME] > 0.0 else 0.0
    g0, g1, g2 = _task_observation(task, consts, t, hold)
    obs[13] = np.float32(_clip(g0, bounds[0, 13], bounds[1, 13]) / bounds[2, 13])
    obs[14] = np.float32(_clip(g1, bounds[0, 14], bounds[1, 14]) / bounds[2, 14])
    obs[15] = np.float32(_clip(g2, bounds[0, 15], bounds[1, 15]) / bounds[2, 15])


@numba.njit(cache=True)
def _tip_velocity(state, model):
    """Tip velocity ``(vx, vy)`` [lbar/T0] of a packed model state:
    ``v(1) = -l_dot R(1) + L int_0^1 n(Theta) Theta_t dxi`` (the material velocity of
    :mod:`dynamics.model` at ``xi = 1``)."""
    phi = model.phi
    wq = model.weights
    N, G = phi.shape
    n = N + 1
    L = 1.0 - state[0]
    ld = state[n]
    rx = 0.0
    ry = 0.0
    vx = 0.0
    vy = 0.0
    for g in range(G):
        th = 0.0
        om = 0.0
        for j in range(N):
            th += state[1 + j] * phi[j, g]
            om += state[n + 1 + j] * phi[j, g]
        c = math.cos(th)
        s = math.sin(th)
        rx += wq[g] * c
        ry += wq[g] * s
        vx += wq[g] * (-s) * om
        vy += wq[g] * c * om
    return -ld * rx + L * vx, -ld * ry + L * vy


@numba.njit(cache=True)
def _accrue(episode, slot, amount):
    """Add ``amount`` (>= 0) to the accumulated normalized penalty ``episode[slot]``, capped at
    1 over the episode; returns the part added (the step's penalty before its weight)."""
    room = max(1.0 - episode[slot], 0.0)
    take = min(amount, room)
    episode[slot] += take
    return take


@numba.njit(cache=True)
def _finish_step(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, outcome, l_in, u1,
                 u2, theta_tip, l_dot, u2_dot, deviation, settled, model_status, kinetic, omega2):
    """Reward, success test, observation and info after the physics of one step (``omega2``:
    the oracle's lowest ``omega^2`` at the new controls, ``table_lookup(tab, 0, ...)``)."""
    task = int(consts[C_TASK])
    dt = consts[C_DT]
    q = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    t1 = episode[E_T] + dt
    episode[E_T] = t1
    episode[E_STEPS] += 1.0
    episode[E_P] = p1
    episode[E_ALPHA] = a1
    episode[E_PRATE] = (p1 - p0) / dt
    episode[E_ARATE] = (a1 - a0) / dt
    episode[E_U2_ABS_MAX] = max(episode[E_U2_ABS_MAX], abs(u2))
    # ---- success test (Restabilize, Tilt)
    if outcome == OUTCOME_RUNNING and _task_has_success(task):
        ok = (p1 >= consts[C_P_GOAL] * (1.0 - 1e-12) and abs(u2) <= consts[C_STRAIGHT_TOL]
              and settled and _task_at_target(task, consts, a1))
        if ok:
            episode[E_HOLD] += dt
        else:
            episode[E_HOLD] = 0.0
        if episode[E_HOLD] >= consts[C_HOLD_TIME] - 1e-9 * dt:
            outcome = OUTCOME_SUCCESS
            episode[E_SUCCESS_TIME] = t1 - episode[E_HOLD]
    # ---- reward terms (module docstring: each accumulated penalty is capped at its weight)
    pg = consts[C_P_GOAL]
    step_frac = dt / consts[C_REWARD_HORIZON]
    r_time, r_progress, r_tilt, r_tracking, u_ref = _task_terms(
        task, consts, episode, p0, p1, a0, a1, u2, t1, step_frac)
    r_dev = -consts[C_W_DEVIATION] * _accrue(
        episode, E_ACC_DEVIATION, min(deviation / consts[C_DEVIATION_SCALE], 1.0) * step_frac)
    r_action = -consts[C_W_ACTION] * _accrue(episode, E_ACC_ACTION,
                                          a2 / consts[C_N_ACTIONS] * step_frac)
    r_success = consts[C_W_SUCCESS] if outcome == OUTCOME_SUCCESS else 0.0
    r_failure = -consts[C_W_FAILURE] if outcome >= OUTCOME_EJECTED else 0.0
    total = r_time + r_progress + r_dev + r_action + r_tilt + r_tracking + r_success + r_failure
    episode[E_OUTCOME] = outcome
    episode[E_DELTA] = deviation
    _observe(consts, episode, tab, bounds, obs, info, l_in, u1, u2, theta_tip, l_dot, u2_dot,
             omega2)
    info[I_REWARD] = total
    info[I_R_TIME] = r_time
    info[I_R_PROGRESS] = r_progress
    info[I_R_DEVIATION] = r_dev
    info[I_R_ACTION] = r_action
    info[I_R_TILT] = r_tilt
    info[I_R_TRACKING] = r_tracking
    info[I_R_SUCCESS] = r_success
    info[I_R_FAILURE] = r_failure
    info[I_T] = t1
    info[I_P] = p1
    info[I_ALPHA] = a1
    info[I_L_IN] = l_in
    info[I_U1] = u1
    info[I_U2] = u2
    info[I_THETA_TIP] = theta_tip
    info[I_L_EQ] = q[qs.QS_L]
    info[I_U2_EQ] = q[qs.QS_U2]
    info[I_OMEGA2] = omega2
    info[I_DEVIATION] = deviation
    info[I_HOLD] = episode[E_HOLD]
    info[I_U_REF] = u_ref
    info[I_TRACK_ERR] = episode[E_ERR_SUM] / episode[E_STEPS]
    info[I_MODEL_STATUS] = model_status
    info[I_SUCCESS_TIME] = episode[E_SUCCESS_TIME]
    info[I_P_GOAL] = pg
    info[I_U2_ABS_MAX] = episode[E_U2_ABS_MAX]
    info[I_KINETIC] = kinetic
    _scene_info(consts, info)
    return outcome


@numba.njit(cache=True)
def _qs_outcome(status):
    if status == qs.STATUS_OK:
        return OUTCOME_RUNNING
    if status == qs.STATUS_SNAPPED:
        return OUTCOME_JUMPED
    if status == qs.STATUS_EJECTED:
        return OUTCOME_EJECTED
    if status == qs.STATUS_FULLY_INSERTED:
        return OUTCOME_FULLY_INSERTED
    return OUTCOME_INVALID


# ============================================================================ steps
@numba.njit(cache=True)
def step_qs(action, consts, episode, tab, bounds, obs, info):
    """One control step of the quasistatic fidelity. Returns the outcome (``OUTCOME_*``).

    The rod is the quasi-static state itself. Its validity estimate, the lag of a linear
    oscillator of the current lowest frequency behind a static response moving at the
    current rate, ``delta = |d(u1, u2)_eq / dt| / omega_1`` [lbar] (exact for an undamped
    oscillator under a ramp), is the deviation of the reward and the settling test
    (``delta <= settle_tol``); ``delta > validity_tol`` ends the episode
    (``quasistatic_invalid``): the quasistatic model cannot represent that trajectory.
    """
    if episode[E_OUTCOME] != 0.0:
        return OUTCOME_INVALID
    p0, p1, a0, a1, a2 = _controls(action, consts, episode)
    return _qs_physics(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, True)


@numba.njit(cache=True)
def _qs_validity(consts, tab, a1, p1, du1, du2):
    """``(delta, omega2)``: ``delta = |d(u1, u2)_eq/dt| / omega_1`` [lbar] (see
    :func:`step_qs`), with the table's ``omega_1^2`` at ``(a1, p1)`` it used."""
    omega2 = table_lookup(tab, 0, consts, a1, p1)
    if omega2 > 0.0:
        return math.sqrt(du1 * du1 + du2 * du2) / (TWO_PI * math.sqrt(omega2)), omega2
    return (np.inf if (du1 != 0.0 or du2 != 0.0) else 0.0), omega2


@numba.njit(cache=True)
def _qs_physics(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, strict):
    """The quasistatic step after the controls (``strict``: a too fast step ends the
    episode as ``quasistatic_invalid``)."""
    q = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    u1_old = q[qs.QS_U1]
    u2_old = q[qs.QS_U2]
    l_old = q[qs.QS_L]
    scr = episode[E_SCR0:E_SCR0 + 4]
    status = qs.qs_step(q, p1, a1, consts[C_QSP0:C_QSP0 + 3], scr, True)   # the fast path
    dt = consts[C_DT]
    delta, omega2 = _qs_validity(consts, tab, a1, p1, (q[qs.QS_U1] - u1_old) / dt,
                                 (q[qs.QS_U2] - u2_old) / dt)
    return _qs_finish(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, strict, status,
                      u2_old, l_old, delta, omega2)


@numba.njit(cache=True)
def _qs_finish(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, strict, status, u2_old,
               l_old, delta, omega2):
    q = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    outcome = _qs_outcome(status)
    dt = consts[C_DT]
    if strict and outcome == OUTCOME_RUNNING and delta > consts[C_VALIDITY_TOL]:
        outcome = OUTCOME_QS_INVALID
    settled = delta <= consts[C_SETTLE_TOL]
    dev = min(delta, 10.0)
    episode[E_QS_DELTA] = delta
    return _finish_step(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, outcome,
                        q[qs.QS_L], q[qs.QS_U1], q[qs.QS_U2], q[qs.QS_THETA],
                        (q[qs.QS_L] - l_old) / dt, (q[qs.QS_U2] - u2_old) / dt, dev, settled,
                        status, 0.0, omega2)


@numba.njit(cache=True)
def _dyn_outcome(status):
    if status == ig.STATUS_OK:
        return OUTCOME_RUNNING
    if status == ig.STATUS_FULLY_INSERTED:
        return OUTCOME_FULLY_INSERTED
    if status == ig.STATUS_EJECTED:
        return OUTCOME_EJECTED
    if status == ig.STATUS_DIVERGED or status == ig.STATUS_SOLVE_FAILED:
        return OUTCOME_DIVERGED
    return OUTCOME_INVALID


@numba.njit(cache=True)
def step_dyn_model(action, consts, episode, tab, bounds, model, work, obs, info):
    """One control step of the dynamic fidelity (the Ritz model, :func:`step_rod`), with
    the quasi-static reference advanced alongside. Returns the outcome.

    Failures: the model's events (ejection, full insertion, divergence or a failed solve),
    a snap of the quasi-static reference (no stable restabilizing equilibrium left at these
    controls: ``jumped``), and ``jumped`` when the tip rotation stays beyond the saddle's
    (``tab[1]``) for ``jump_dwell`` [T0]. Settled: ``|l_in - l_eq|`` and ``|u2 - u2_eq|`` at
    most ``settle_tol``.
    """
    if episode[E_OUTCOME] != 0.0:
        return OUTCOME_INVALID
    p0, p1, a0, a1, a2 = _controls(action, consts, episode)
    return _dyn_physics(consts, episode, tab, bounds, model, work, obs, info, p0, p1, a0, a1, a2)


@numba.njit(cache=True)
def _dyn_physics(consts, episode, tab, bounds, model, work, obs, info, p0, p1, a0, a1, a2):
    """The dynamic step after the controls (see :func:`step_dyn_model`)."""
    n_dyn = 2 * model.phi.shape[0] + 2
    y = episode[E_DYN:E_DYN + n_dyn]
    dt = consts[C_DT]
    status = step_rod(y, p0, p1, a0, a1, consts[C_DYP0:C_DYP0 + 3], dt, model, work)
    outcome = _dyn_outcome(status)
    q = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    scr = episode[E_SCR0:E_SCR0 + 4]
    qstatus = qs.qs_step(q, p1, a1, consts[C_QSP0:C_QSP0 + 3], scr)
    if outcome == OUTCOME_RUNNING and qstatus != qs.STATUS_OK:
        outcome = _qs_outcome(qstatus)
    n = n_dyn // 2
    tip = episode[E_SCR0:E_SCR0 + 2]
    tip_position(y, model, work, tip)
    x_tip = tip[0]
    u2 = tip[1]
    th_tip = 0.0
    for j in range(n - 1):
        th_tip += y[1 + j] * model.phi_tip[j]
    vx, vy = _tip_velocity(y, model)
    l_in = y[0]
    # jump past the saddle, sustained
    saddle = table_lookup(tab, 1, consts, a1, p1)
    if th_tip > saddle:
        episode[E_DWELL] += dt
    else:
        episode[E_DWELL] = 0.0
    if outcome == OUTCOME_RUNNING and episode[E_DWELL] >= consts[C_JUMP_DWELL] - 1e-9 * dt:
        outcome = OUTCOME_JUMPED
    dl = abs(l_in - q[qs.QS_L])
    du = abs(u2 - q[qs.QS_U2])
    settled = dl <= consts[C_SETTLE_TOL] and du <= consts[C_SETTLE_TOL]
    en = episode[E_SCR0:E_SCR0 + 4]
    energies(y, 0.0, 0.0, consts[C_DYP0:C_DYP0 + 3], model, work, en)
    kin = en[0]  # kinetic energy [B/lbar]
    out = _finish_step(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, outcome,
                       l_in, x_tip - 1.0, u2, th_tip, y[n], vy, dl + du, settled, status, kin,
                       table_lookup(tab, 0, consts, a1, p1))
    info[I_SADDLE] = saddle
    info[I_DYNAMIC_ACTIVE] = 1.0
    return out


@numba.njit(cache=True)
def step_dyn(action, consts, episode, tab, bounds, xi, weights, integ, phi, dphi_exit, phi_tip,
             settings, work, obs, info):
    """:func:`step_dyn_model` with the model's tables passed as arrays (a namedtuple argument
    costs microseconds of dispatch; built here inside the compiled code instead)."""
    model = RodModel(xi, weights, integ, phi, dphi_exit, phi_tip, settings)
    return step_dyn_model(action, consts, episode, tab, bounds, model, work, obs, info)


# ============================================================================ adaptive
@numba.njit(cache=True)
def _equilibrium_coordinates(q_out, episode, p, alpha, consts, model, proj, work):
    """Ritz coordinates ``(l_in, a_1..a_N)`` of the equilibrium near the quasi-static state
    at load ``p`` and tilt ``alpha``: Newton on ``grad V = 0`` (:mod:`dynamics.model`) from
    the guess ``l_in = l_eq``, ``theta(xi) = theta_tip (2 xi - xi^2)`` projected on the
    modes by ``proj`` (N, G). Keeps the guess if Newton fails. Allocates (a switch only)."""
    qst = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    N, G = proj.shape
    th_tip = qst[qs.QS_THETA]
    q_out[0] = qst[qs.QS_L]
    for j in range(N):
        acc = 0.0
        for g in range(G):
            x = model.xi[g]
            acc += proj[j, g] * th_tip * (2.0 * x - x * x)
        q_out[1 + j] = acc
    trial = q_out.copy()
    Kmat = np.empty((N + 1, N + 1))
    grad = np.empty(N + 1)
    it = _static_newton(trial, p * consts[C_K], alpha, consts[C_DYP0:C_DYP0 + 3], model, work,
                        1e-10, 30, Kmat, grad)
    if it >= 0:
        for i in range(N + 1):
            q_out[i] = trial[i]


@numba.njit(cache=True)
def step_auto_model(action, consts, episode, tab, bounds, model, proj, work, obs, info):
    """One control step of the adaptive fidelity (``model="auto"``): quasistatic while its
    validity estimate ``delta`` (:func:`step_qs`) is at most ``validity_tol``; on the first
    step where it is not, the Ritz model is started from the equilibrium at the step's start
    with the velocity the quasistatic model had over the previous step, ``(q_eq(p0, a0) -
    q_eq(p_prev, a_prev)) / dt`` (at rest on an episode's first step), and integrated (:func:`step_dyn_model`'s physics); it hands back
    to the quasistatic model once ``|l_in - l_eq| + |u2 - u2_eq| <= settle_tol`` has held
    for ``consts[C_SETTLE_HOLD]`` [T0] and ``delta`` is within ``validity_tol / 2``.
    ``info["dynamic_active"]`` says which ran this step. Returns the outcome."""
    if episode[E_OUTCOME] != 0.0:
        return OUTCOME_INVALID
    p0, p1, a0, a1, a2 = _controls(action, consts, episode)
    dt = consts[C_DT]
    n = model.phi.shape[0] + 1
    y = episode[E_DYN:E_DYN + 2 * n]
    qst = episode[E_QS:E_QS + qs.QS_STATE_SIZE]
    if episode[E_MODE] == 0.0:
        # the quasistatic step, kept if valid (else undone and the dynamic model started)
        for i in range(qs.QS_STATE_SIZE):
            episode[E_QS_SAVE0 + i] = qst[i]
        u1_old = qst[qs.QS_U1]
        u2_old = qst[qs.QS_U2]
        l_old = qst[qs.QS_L]
        status = qs.qs_step(qst, p1, a1, consts[C_QSP0:C_QSP0 + 3], episode[E_SCR0:E_SCR0 + 4],
                            True)          # the quasi-static fidelity's fast path
        delta, omega2 = _qs_validity(consts, tab, a1, p1, (qst[qs.QS_U1] - u1_old) / dt,
                                     (qst[qs.QS_U2] - u2_old) / dt)
        if delta <= consts[C_VALIDITY_TOL] or status != qs.STATUS_OK:
            out = _qs_finish(consts, episode, tab, bounds, obs, info, p0, p1, a0, a1, a2, False,
                             status, u2_old, l_old, delta, omega2)
            info[I_DYNAMIC_ACTIVE] = 0.0
            info[I_SWITCHES] = episode[E_SWITCHES]
            return out
        for i in range(qs.QS_STATE_SIZE):
            qst[i] = episode[E_QS_SAVE0 + i]
        # switch: the equilibrium at (p0, a0), moving as the quasi-static model moved it over
        # the previous step, (q_eq(p0, a0) - q_eq(p0 - dt rate_p, a0 - dt rate_a)) / dt: the
        # velocity is the past motion's, not the new controls' (a jump of the load rate
        # changes the acceleration, not the velocity); at rest on an episode's first step.
        # Before 2026-12-18 it was the rate under this step's controls: one full-throttle
        # step from rest started the rod at 0.9 lbar/T0 (kinetic energy 0.68, 0.05 lbar off
        # the reference model after one step, up to 0.5 lbar later)
        q0 = np.empty(n)
        _equilibrium_coordinates(q0, episode, p0, a0, consts, model, proj, work)
        pm = p0 - dt * episode[E_PRATE]
        am = a0 - dt * episode[E_ARATE]
        moving = episode[E_STEPS] > 0.0 and (pm != p0 or am != a0)
        ok = moving
        trial1 = q0.copy()
        if moving:
            Kmat = np.empty((n, n))
            grad = np.empty(n)
            it = _static_newton(trial1, pm * consts[C_K], am, consts[C_DYP0:C_DYP0 + 3], model,
                                work, 1e-10, 30, Kmat, grad)
            ok = it >= 0
        for i in range(n):
            y[i] = q0[i]
            y[n + i] = (q0[i] - trial1[i]) / dt if ok else 0.0
        episode[E_MODE] = 1.0
        episode[E_SETTLED_TIME] = 0.0
        episode[E_SWITCHES] += 1.0
    u1_old = qst[qs.QS_U1]
    u2_old = qst[qs.QS_U2]
    out = _dyn_physics(consts, episode, tab, bounds, model, work, obs, info, p0, p1, a0, a1, a2)
    episode[E_QS_DELTA] = _qs_validity(consts, tab, a1, p1, (qst[qs.QS_U1] - u1_old) / dt,
                                       (qst[qs.QS_U2] - u2_old) / dt)[0]
    info[I_DYNAMIC_ACTIVE] = 1.0
    # settled long enough, and slow enough for the quasistatic model: hand back
    if info[I_DEVIATION] <= consts[C_SETTLE_TOL]:
        episode[E_SETTLED_TIME] += dt
    else:
        episode[E_SETTLED_TIME] = 0.0
    if (out == OUTCOME_RUNNING and episode[E_SETTLED_TIME] >= consts[C_SETTLE_HOLD] - 1e-9 * dt
            and episode[E_QS_DELTA] <= 0.5 * consts[C_VALIDITY_TOL]):
        episode[E_MODE] = 0.0
    info[I_SWITCHES] = episode[E_SWITCHES]
    return out


@numba.njit(cache=True)
def step_auto(action, consts, episode, tab, bounds, xi, weights, integ, phi, dphi_exit, phi_tip,
              settings, proj, work, obs, info):
    """:func:`step_auto_model` with the model's tables passed as arrays."""
    model = RodModel(xi, weights, integ, phi, dphi_exit, phi_tip, settings)
    return step_auto_model(action, consts, episode, tab, bounds, model, proj, work, obs, info)


# ============================================================================ batches
# Each row loop is written once (a plain Python function over the batch's rows) and compiled
# twice: with numba.prange in parallel for large batches, and in one thread for small ones,
# where waking the worker threads costs more than the steps (same arguments, same results).
@numba.njit(cache=True)
def _skipped_row(b, fused, template, scene_tab, draws, consts, episode, tab, bounds, obs, info,
                 outcome, rewards):
    """A row the step loops do not step (``skip[b]``): reward 0 and, with ``fused``, the
    autoreset (:func:`reset_drawn`, its return value into ``outcome[b]``). Returns 1 if the
    row's new scene has no goal, else 0."""
    rewards[b] = 0.0
    if not fused:
        return 0
    o = reset_drawn(template, scene_tab, draws[b], consts[b], episode[b], tab, bounds, obs[b],
                    info[b])
    outcome[b] = o
    return 1 if o != 0 else 0


def _qs_rows(actions, consts, episode, tab, bounds, obs, info, outcome, rewards, skip, fused,
             template, scene_tab, draws):
    """:func:`step_qs` over a batch: ``actions`` (B, 2), ``consts`` (B, NC), ``episode`` (B, NE),
    ``tab`` (2, nA, nP) shared, ``bounds`` (2, NO), ``obs`` (B, NO) float32, ``info`` (B, NI),
    ``outcome`` (B,) int64, ``rewards`` (B,) float64 (the step's ``info[b, I_REWARD]``,
    copied while the row is in cache: the vector env returns it); rows with ``skip[b]`` (B,)
    bool are not stepped, their reward 0: with ``fused`` they are reset here instead
    (:func:`reset_drawn` from ``template``, ``scene_tab`` and their ``draws`` (B, n_draws), as
    :func:`_reset_drawn_rows`: the autoreset in the step's own parallel loop, one thread wake-up
    per vector step instead of two), else left alone. Returns the number of rows reset whose
    scene has no goal (0)."""
    failed = 0
    for b in numba.prange(actions.shape[0]):
        if not skip[b]:
            outcome[b] = step_qs(actions[b], consts[b], episode[b], tab, bounds, obs[b], info[b])
            rewards[b] = info[b, I_REWARD]
        else:
            failed += _skipped_row(b, fused, template, scene_tab, draws, consts, episode, tab,
                                   bounds, obs, info, outcome, rewards)
    return failed


def _dyn_rows(actions, consts, episode, tab, bounds, xi, weights, integ, phi, dphi_exit, phi_tip,
              settings, work, obs, info, outcome, rewards, skip, fused, template, scene_tab,
              draws):
    """:func:`step_dyn` over a batch (``work`` (B, W), one row per env; the other arguments
    and the return value as :func:`_qs_rows`')."""
    model = RodModel(xi, weights, integ, phi, dphi_exit, phi_tip, settings)
    failed = 0
    for b in numba.prange(actions.shape[0]):
        if not skip[b]:
            outcome[b] = step_dyn_model(actions[b], consts[b], episode[b], tab, bounds, model,
                                        work[b], obs[b], info[b])
            rewards[b] = info[b, I_REWARD]
        else:
            failed += _skipped_row(b, fused, template, scene_tab, draws, consts, episode, tab,
                                   bounds, obs, info, outcome, rewards)
    return failed


def _auto_rows(actions, consts, episode, tab, bounds, xi, weights, integ, phi, dphi_exit, phi_tip,
               settings, proj, work, obs, info, outcome, rewards, skip, fused, template,
               scene_tab, draws, prev_info):
    """:func:`step_auto` over a batch (``work`` (B, W), one row per env; the other arguments
    as :func:`_qs_rows`'). The vector env writes ``info`` and ``prev_info`` (B, NI), its
    previous step's table, in turn; a quasistatic step leaves ``info[I_SADDLE]`` as the last
    dynamic step left it, so each row stepped first takes it from ``prev_info`` (the rows
    skipped were reset, their info zeroed). ``fused``, ``template``, ``scene_tab``, ``draws``
    and the return value as :func:`_qs_rows`'."""
    model = RodModel(xi, weights, integ, phi, dphi_exit, phi_tip, settings)
    failed = 0
    for b in numba.prange(actions.shape[0]):
        if not skip[b]:
            info[b, I_SADDLE] = prev_info[b, I_SADDLE]
            outcome[b] = step_auto_model(actions[b], consts[b], episode[b], tab, bounds, model,
                                         proj, work[b], obs[b], info[b])
            rewards[b] = info[b, I_REWARD]
        else:
            failed += _skipped_row(b, fused, template, scene_tab, draws, consts, episode, tab,
                                   bounds, obs, info, outcome, rewards)
    return failed


def _reset_rows(mask, consts, episode, tab, bounds, obs, info, outcome):
    """:func:`reset_scene` for the rows with ``mask[b]``; ``outcome[b]`` its return value.
    Returns the number of rows whose scene has no goal (0)."""
    failed = 0
    for b in numba.prange(mask.shape[0]):
        if mask[b]:
            o = reset_scene(consts[b], episode[b], tab, bounds, obs[b], info[b])
            outcome[b] = o
            if o != 0:
                failed += 1
    return failed


def _reset_drawn_rows(mask, template, scene_tab, draws, consts, episode, tab, bounds, obs, info,
                      outcome):
    """:func:`reset_drawn` for the rows with ``mask[b]`` (``draws`` (B, n_draws)). Returns
    the number of rows whose scene has no goal (0)."""
    failed = 0
    for b in numba.prange(mask.shape[0]):
        if mask[b]:
            o = reset_drawn(template, scene_tab, draws[b], consts[b], episode[b], tab, bounds,
                            obs[b], info[b])
            outcome[b] = o
            if o != 0:
                failed += 1
    return failed


def _compile(loop, name, parallel):
    """``loop`` compiled under its own name (numba's cache files are named by the function's
    qualified name, so the parallel and the serial compilation must not share one)."""
    f = types.FunctionType(loop.__code__, loop.__globals__, name, loop.__defaults__,
                           loop.__closure__)
    f.__qualname__ = name
    f.__doc__ = loop.__doc__
    return numba.njit(cache=True, parallel=parallel)(f)


step_qs_batch = _compile(_qs_rows, "step_qs_batch", True)
step_qs_rows = _compile(_qs_rows, "step_qs_rows", False)
step_dyn_batch = _compile(_dyn_rows, "step_dyn_batch", True)
step_dyn_rows = _compile(_dyn_rows, "step_dyn_rows", False)
reset_rows_parallel = _compile(_reset_rows, "reset_rows_parallel", True)
reset_rows_serial = _compile(_reset_rows, "reset_rows_serial", False)
step_auto_batch = _compile(_auto_rows, "step_auto_batch", True)
step_auto_rows = _compile(_auto_rows, "step_auto_rows", False)
reset_batch = reset_rows_parallel
reset_drawn_parallel = _compile(_reset_drawn_rows, "reset_drawn_parallel", True)
reset_drawn_serial = _compile(_reset_drawn_rows, "reset_drawn_serial", False)
