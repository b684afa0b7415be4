r"""Fixed-step integrator of the Ritz model for the environments (numba).

One env step ``step_rod(state, p0, p1, alpha0, alpha1, params, dt, model, work) -> status``
advances one rod by ``dt`` [T0] in place, with the load ``p`` and the tilt ``alpha`` [rad]
interpolated linearly from ``(p0, alpha0)`` at the start of the step to ``(p1, alpha1)`` at
its end (the sleeve frame is not accelerated: turning ``alpha`` only turns the load).
``step_batch`` runs the same kernel over a batch with ``numba.prange``; ``rollout`` runs it
over a sequence of controls. Layouts of ``state``, ``params`` and ``work``: see
:mod:`dynamics.model`. The state is the only memory: a step is a pure function of
``(state, controls, params, dt, model)``; ``work`` is scratch.

Scheme
------
The two-stage Gauss collocation method (implicit Runge-Kutta, order 4, A-stable) applied to
``M(q) q_ddot = -[h(q, q_dot) + c M q_dot + grad V]``, written for the stage accelerations
``Z_i`` (see :func:`dynamics.model.residual`):

.. math::
    Q_i = q_0 + c_i h\,u_0 + h^2 \sum_j (A^2)_{ij} Z_j,\quad
    U_i = u_0 + h \sum_j A_{ij} Z_j,\quad \mathrm{res}(Q_i, U_i, Z_i) = 0,\\
    q_1 = q_0 + h u_0 + h^2 \sum_j (b^T A)_j Z_j,\qquad u_1 = u_0 + h \sum_j b_j Z_j .

It is solved by a simplified Newton iteration with the matrix
``delta_ij M_0 + h A_ij c M_0 + h^2 (A^2)_ij K_0`` (``M_0`` the mass matrix, ``K_0`` the Hessian
of the potential, both at the predicted midpoint ``q_0 + h u_0 / 2``), factored once per env
step and again only when the substep changes, the outside part has shortened by 20 % or
Newton has slowed down (5 sweeps). The stiff part of the problem (bending, ``K ~ 1/L``
against ``M ~ L^3``) is linear in the modal amplitudes, so this matrix is nearly exact where
it matters: the iteration contracts by ~5e-3 per sweep. It stops when the position-level
correction ``h^2 |dZ|`` (or its geometric-series estimate ``theta/(1-theta) h^2 |dZ|``) is
below ``h settings[SET_NEWTON_TOL]`` (default 2e-5 lbar per T0, 1e-6 lbar for a 0.05 T0
step; a tolerance per unit time, so that the iteration error accumulated over a run does
not grow with the number of substeps): two to three sweeps. Gauss methods
are symplectic for a constant mass matrix; with ``M(q)`` in these coordinates they are not
exactly, and the measured energy drift is what docs/dynamics.md reports.

Substeps: the bending frequencies grow like ``N^2 / L^2`` (``L = 1 - l_in``), and the lowest
one, the ringing of the short cantilever, like ``3.5 / L^2``. The substep is
``h = dt / ceil(dt / (sigma L^2))`` (``sigma = settings[SET_SUBSTEP_SCALE]``, default 0.3), so
that ``h omega_1 <= 3.5 sigma`` stays bounded as the outside part shortens, whatever ``N``
is; the higher modes are integrated stably (A-stability) but not resolved. ``h`` is reduced
inside an env step when ``sigma L^2`` falls below ``h / 1.25``, and halved (up to
``SET_MAX_HALVINGS`` times in one env step) when Newton fails.

Error control (``settings[SET_TIME_TOL] = tol > 0``, :func:`_step_controlled`): instead of
the rule above, the env step is covered by pairs of substeps ``H/2`` whose local error is
estimated by step doubling against one substep ``H`` and kept below ``0.1 tol H`` on the exit
and tip positions [lbar], and the estimated error of the total energy below ``0.03 tol H``
times the kinetic energy scale of the step (``_TOL_SAFETY``, ``_ENERGY_SAFETY``); ``sigma``
then only sets the first trial. The fixed rule
(:func:`_step_fixed`) stays the default of :func:`dynamics.model.make_model` and is
bit-identical to the integrator before the control was added. Both share the Newton solve
(:func:`_gauss_solve`). With ``settings[SET_TRACK_POWER] = 1`` either path accumulates the
work of the load and of damping on its substeps in ``work[INFO_POWER_WORK]``.

Events and failures (``STATUS_*``, the :class:`Status` enum; messages in
:data:`STATUS_MESSAGES`): the step stops at
the first substep that ends with ``1 - l_in <= SET_MIN_OUTSIDE`` (full insertion) or
``l_in <= -lhat`` (ejection); the state is left there and ``work[INFO_TIME]`` says how far the
step got. A failed solve, or a non-finite result (divergence), restores the state to the
start of the step, so the state never holds NaN. A kinetic energy above
``SET_ENERGY_LIMIT x (1 + k_hat (1 + lhat)^2 + P_hat (2 + lhat))`` at the start of a step (more
than the spring and the load could ever supply) is a divergence too. Invalid inputs
(``dt <= 0``, non-finite controls, ``alpha`` outside [0, pi/2), bad parameters, wrong shapes)
return ``STATUS_INVALID_INPUT`` without touching the state; :func:`advance` is the Python entry
point that raises ``ValueError`` instead.

Diagnostics of the last step are in ``work[:8]``: ``INFO_TIME`` (time advanced),
``INFO_SUBSTEPS``, ``INFO_NEWTON`` (Newton sweeps), ``INFO_HALVINGS`` (halvings; with error
control: rejected pairs), ``INFO_JACOBIANS`` (matrix builds), ``INFO_SUBSTEP`` (last ``h``),
``INFO_ERROR_ESTIMATE`` (error control: the sum of the accepted pairs' estimates [lbar]),
``INFO_POWER_WORK`` (the work of the load and damping [B/lbar], when tracked).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numba
import numpy as np

from . import model as _m
from .model import (N_PARAMS, N_SETTINGS, SET_ENERGY_LIMIT, SET_MAX_HALVINGS, SET_MAX_NEWTON,
                    SET_MAX_SUBSTEPS, SET_MIN_OUTSIDE, SET_NEWTON_TOL, SET_SUBSTEP_SCALE,
                    SET_TIME_TOL, SET_TRACK_POWER, _NODE_ROWS, _lu_factor, _lu_solve,
                    mass_and_stiffness, tip_position)
from .model_outputs import _energies_arrays
from .model_residual import _node_rows, _residual_arrays
from .validation import check_real

__all__ = [
    "Status", "step_rod", "step_batch", "rollout", "rollout_diagnostics", "advance", "STATUS_MESSAGES", "STATUS_OK",
    "STATUS_FULLY_INSERTED", "STATUS_EJECTED", "STATUS_DIVERGED", "STATUS_SOLVE_FAILED",
    "STATUS_INVALID_INPUT", "INFO_TIME", "INFO_SUBSTEPS", "INFO_NEWTON", "INFO_HALVINGS",
    "INFO_JACOBIANS", "INFO_SUBSTEP", "INFO_ERROR_ESTIMATE", "INFO_POWER_WORK", "status_message",
]

class Status(IntEnum):
    """Status codes of :func:`step_rod` (one declaration; the ``STATUS_*`` integers below
    are its values, for the numba kernels and for callers that compare statuses)."""

    OK = 0
    FULLY_INSERTED = 1
    EJECTED = 2
    DIVERGED = 3
    SOLVE_FAILED = 4
    INVALID_INPUT = 5


STATUS_OK = int(Status.OK)
STATUS_FULLY_INSERTED = int(Status.FULLY_INSERTED)
STATUS_EJECTED = int(Status.EJECTED)
STATUS_DIVERGED = int(Status.DIVERGED)
STATUS_SOLVE_FAILED = int(Status.SOLVE_FAILED)
STATUS_INVALID_INPUT = int(Status.INVALID_INPUT)

#: Messages of the status codes (as scipy's solve_ivp).
STATUS_MESSAGES = {
    STATUS_OK: "The step was completed.",
    STATUS_FULLY_INSERTED: "Full insertion: the outside length fell below the threshold "
                           "(settings[SET_MIN_OUTSIDE]); the step stopped there.",
    STATUS_EJECTED: "Ejection: the inner end of the rod reached the sleeve exit "
                    "(l_in <= -lhat); the step stopped there.",
    STATUS_DIVERGED: "Divergence: non-finite state or kinetic energy beyond the limit "
                     "(settings[SET_ENERGY_LIMIT] x energy scale); the state was restored to "
                     "the start of the step.",
    STATUS_SOLVE_FAILED: "The implicit solve failed (Newton did not converge after the "
                         "allowed substep halvings); the state was restored to the start "
                         "of the step.",
    STATUS_INVALID_INPUT: "Invalid input (dt <= 0, non-finite control or state, alpha "
                          "outside [0, pi/2), bad parameters or shapes); nothing was done.",
}


def status_message(status: int) -> str:
    """The message of a status code."""
    return STATUS_MESSAGES.get(int(status), f"Unknown status {status}.")


INFO_TIME = 0
INFO_SUBSTEPS = 1
INFO_NEWTON = 2
INFO_HALVINGS = 3
INFO_JACOBIANS = 4
INFO_SUBSTEP = 5
INFO_ERROR_ESTIMATE = 6
INFO_POWER_WORK = 7

_SQ3 = math.sqrt(3.0)
_C1 = 0.5 - _SQ3 / 6.0
_C2 = 0.5 + _SQ3 / 6.0
_A11 = 0.25
_A12 = 0.25 - _SQ3 / 6.0
_A21 = 0.25 + _SQ3 / 6.0
_A22 = 0.25
# A^2
_B11 = _A11 * _A11 + _A12 * _A21
_B12 = _A11 * _A12 + _A12 * _A22
_B21 = _A21 * _A11 + _A22 * _A21
_B22 = _A21 * _A12 + _A22 * _A22
# b^T A
_BA1 = 0.5 * (_A11 + _A21)
_BA2 = 0.5 * (_A12 + _A22)
# predictor: linear extrapolation of the stage accelerations to the next step's stages
_E11 = 1.0 - (1.0 + _C1 - _C1) / (_C2 - _C1)
_E12 = (1.0 + _C1 - _C1) / (_C2 - _C1)
_E21 = 1.0 - (1.0 + _C2 - _C1) / (_C2 - _C1)
_E22 = (1.0 + _C2 - _C1) / (_C2 - _C1)


#: The error control's local bound on the exit and tip positions is ``_TOL_SAFETY tol`` per
#: unit time, so that the error accumulated over runs of tens of T0 (ringing, step loads)
#: stays below ``tol`` (measured: docs/dynamics.md; at 0.1 the scene kinds of
#: tests/test_error_control.py end at 0.02-0.6 tol; 0.01, the factor before the energy
#: criterion below existed, at 0.01-0.1 tol for 2x the cost).
_TOL_SAFETY = 0.1
#: The energy criterion's bound: the step-doubling estimate of the pair's energy error is
#: kept below ``_ENERGY_SAFETY tol H max(K, E_floor)`` [B/lbar], ``K`` the largest kinetic
#: energy seen in the env step, ``E_floor = tol x`` the energy scale of the divergence check.
#: The position bound alone lets the energy of an undamped rod deep in the sleeve random-walk
#: (1.3e-3 of the peak kinetic energy over 200 T0 at tol 1e-3); with this criterion, 3e-5
#: (0.01: 3e-5 too, at 10 % more substeps on the standard scene).
_ENERGY_SAFETY = 0.03


@numba.njit(cache=True)
def _midpoint_matrices(q0, u0, h, P, alpha, params, model, work, M0, K0, qm):
    """``M0``, ``K0`` at the predicted midpoint ``q0 + h u0 / 2`` of a substep ``h``."""
    n = q0.shape[0]
    for i in range(n):
        qm[i] = q0[i] + 0.5 * h * u0[i]
    if not (qm[0] < 1.0):
        for i in range(n):
            qm[i] = q0[i]
    mass_and_stiffness(qm, P, alpha, params, model, work, M0, K0)


@numba.njit(cache=True)
def _factor_newton(M0, K0, h, c, E, piv):
    """Newton matrix ``delta_ij M0 + h A_ij c M0 + h^2 (A^2)_ij K0`` of the two Gauss stages,
    factored in place. False if singular."""
    n = M0.shape[0]
    h2 = h * h
    for i in range(n):
        for j in range(n):
            m = M0[i, j]
            kk = K0[i, j]
            cm = c * m
            E[i, j] = m + h * _A11 * cm + h2 * _B11 * kk
            E[i, n + j] = h * _A12 * cm + h2 * _B12 * kk
            E[n + i, j] = h * _A21 * cm + h2 * _B21 * kk
            E[n + i, n + j] = m + h * _A22 * cm + h2 * _B22 * kk
    return _lu_factor(E, piv)


@numba.njit(cache=True)
def _build_newton(q0, u0, h, P, alpha, params, model, work, M0, K0, E, piv, qm):
    """Newton matrix of the two Gauss stages, factored in place; ``M0``, ``K0`` at the
    predicted midpoint ``q0 + h u0 / 2`` (scratch ``qm``). False if singular."""
    _midpoint_matrices(q0, u0, h, P, alpha, params, model, work, M0, K0, qm)
    return _factor_newton(M0, K0, h, params[2], E, piv)


@numba.njit(cache=True)
def _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h):
    work[INFO_TIME] = t
    work[INFO_SUBSTEPS] = n_sub
    work[INFO_NEWTON] = n_newton
    work[INFO_HALVINGS] = n_rej
    work[INFO_JACOBIANS] = n_jac
    work[INFO_SUBSTEP] = h


@numba.njit(cache=True)
def _stage_controls(t, cs, h, dt, k, p0, p1, alpha0, alpha1):
    """``(P, alpha, cos alpha, sin alpha)`` at the stage ``t + cs h`` of a substep inside the
    env step ``dt``: the load ``P = k p`` and the tilt, linear in between."""
    ts = (t + cs * h) / dt
    a = alpha0 + (alpha1 - alpha0) * ts
    return k * (p0 + (p1 - p0) * ts), a, math.cos(a), math.sin(a)


@numba.njit(cache=True)
def _gauss_solve(q0, u0, h, t, dt, p0, p1, alpha0, alpha1, params, model, work, E, piv,
                 Q, U, Z, F, lmin, tol, max_newton):
    """Simplified Newton iteration on the two Gauss stage accelerations ``Z`` (2, n) of one
    substep ``h`` from ``(q0, u0)`` at time ``t`` inside the env step ``dt`` (controls linear
    in between). ``Z`` holds the predictor on entry, the solution on exit. ``E``/``piv``: the
    factored Newton matrix. Returns ``(converged, sweeps)``."""
    n = q0.shape[0]
    m2 = 2 * n
    k = params[0]
    h2 = h * h
    converged = False
    err_prev = 1e300
    iters = 0
    # what the stage residuals take, made once per solve rather than per call: the loads and
    # the tilt's cosine and sine at the two stages, the model's arrays, the views
    P1, _, ca1, sa1 = _stage_controls(t, _C1, h, dt, k, p0, p1, alpha0, alpha1)
    P2, _, ca2, sa2 = _stage_controls(t, _C2, h, dt, k, p0, p1, alpha0, alpha1)
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    nw = _node_rows(work, phi.shape[1])
    Q1 = Q[0]
    Q2 = Q[1]
    U1 = U[0]
    U2 = U[1]
    Z1 = Z[0]
    Z2 = Z[1]
    F1 = F[:n]
    F2 = F[n:]
    for it in range(max_newton):
        iters = it + 1
        bad = False
        for s in range(2):
            if s == 0:
                cs, b1, b2, a1, a2 = _C1, _B11, _B12, _A11, _A12
                Qs, Us, Zs, Fs, Ps, cas, sas = Q1, U1, Z1, F1, P1, ca1, sa1
            else:
                cs, b1, b2, a1, a2 = _C2, _B21, _B22, _A21, _A22
                Qs, Us, Zs, Fs, Ps, cas, sas = Q2, U2, Z2, F2, P2, ca2, sa2
            for i in range(n):
                Q[s, i] = q0[i] + cs * h * u0[i] + h2 * (b1 * Z[0, i] + b2 * Z[1, i])
                U[s, i] = u0[i] + h * (a1 * Z[0, i] + a2 * Z[1, i])
            if not (Q[s, 0] < 1.0 - 0.25 * lmin):
                bad = True
                break
            _residual_arrays(Qs, Us, Zs, Ps, cas, sas, params, xi, wq, S, phi, nw, Fs)
        if bad:
            break
        for i in range(m2):
            F[i] = -F[i]
        _lu_solve(E, piv, F)
        err = 0.0
        zmax = 0.0
        for i in range(n):
            Z[0, i] += F[i]
            Z[1, i] += F[n + i]
            d = max(abs(F[i]), abs(F[n + i]))
            if not (d < 1e300):    # NaN or inf
                bad = True
            err = max(err, d)
            zmax = max(zmax, abs(Z[0, i]), abs(Z[1, i]))
        if bad:
            break
        err *= h2
        # tolerance per unit of simulated time, with a floor at round-off
        tol_h = max(tol * h, 1e-14 * h2 * (1.0 + zmax))
        if err <= tol_h:
            converged = True
            break
        if it >= 1:
            theta = err / err_prev
            if theta >= 0.9:
                break
            if theta / (1.0 - theta) * err <= tol_h:
                converged = True
                break
        err_prev = err
    return converged, iters


@numba.njit(cache=True)
def _gauss_point(q0, u0, h, Z, q1, u1):
    """The end point of a solved Gauss substep: ``q1 = q0 + h u0 + h^2 (b^T A) Z``,
    ``u1 = u0 + h b^T Z``."""
    n = q0.shape[0]
    h2 = h * h
    for i in range(n):
        q1[i] = q0[i] + h * u0[i] + h2 * (_BA1 * Z[0, i] + _BA2 * Z[1, i])
        u1[i] = u0[i] + 0.5 * h * (Z[0, i] + Z[1, i])


@numba.njit(cache=True)
def _extrapolate(Z, ratio):
    """Predictor of the next substep's stages from this one's: the line through the stage
    accelerations at ``c_1, c_2``, evaluated at ``1 + ratio c_i`` (``ratio`` = next substep /
    this substep; ``ratio = 1`` gives the fixed-step predictor ``_E``)."""
    n = Z.shape[1]
    for i in range(n):
        z1 = Z[0, i]
        z2 = Z[1, i]
        s = (z2 - z1) / (_C2 - _C1)
        Z[0, i] = z1 + (1.0 + ratio * _C1 - _C1) * s
        Z[1, i] = z1 + (1.0 + ratio * _C2 - _C1) * s


@numba.njit(cache=True)
def _substep_power(q0, u0, h, t, dt, p0, p1, alpha0, alpha1, params, model, work, Z, qs,
                   tip, en):
    r"""Work [B/lbar] done on the rod during a solved substep by the time-varying load and by
    damping, by the Gauss quadrature on the stages (order 4, as the motion):
    ``h sum_i b_i [dV/dt|_q (Q_i, t_i) - 2 c T(Q_i, U_i)]`` with
    ``dV/dt|_q = P'(x cos a - y sin a) + P a' (-x sin a - y cos a)`` at the tip ``(x, y)``.
    ``qs`` (2n,), ``tip`` (2,), ``en`` (4,) scratch."""
    n = q0.shape[0]
    k = params[0]
    c = params[2]
    h2 = h * h
    dP = k * (p1 - p0) / dt
    da = (alpha1 - alpha0) / dt
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    nw = _node_rows(work, phi.shape[1])
    w = 0.0
    for s in range(2):
        if s == 0:
            cs = _C1
            b1 = _B11
            b2 = _B12
            a1 = _A11
            a2 = _A12
        else:
            cs = _C2
            b1 = _B21
            b2 = _B22
            a1 = _A21
            a2 = _A22
        for i in range(n):
            qs[i] = q0[i] + cs * h * u0[i] + h2 * (b1 * Z[0, i] + b2 * Z[1, i])
            qs[n + i] = u0[i] + h * (a1 * Z[0, i] + a2 * Z[1, i])
        P, a, ca, sa = _stage_controls(t, cs, h, dt, k, p0, p1, alpha0, alpha1)
        if c != 0.0:
            # the kinetic energy and, from the same shape, the tip (tip_position's, bit for bit)
            x_tip, y_tip = _energies_arrays(qs, P, a, params, xi, wq, S, phi, nw, en)
        else:
            tip_position(qs, model, work, tip)
            x_tip, y_tip = tip[0], tip[1]
        pw = dP * (x_tip * ca - y_tip * sa) + P * da * (-x_tip * sa - y_tip * ca)
        if c != 0.0:
            pw -= 2.0 * c * en[0]
        w += 0.5 * pw
    return h * w


@numba.njit(cache=True)
def _energy_ok(u0, M0, escale, limit):
    """Divergence check on the kinetic energy ``u^T M u / 2`` (``M`` at the midpoint)."""
    n = u0.shape[0]
    kin = 0.0
    for i in range(n):
        for j in range(n):
            kin += u0[i] * M0[i, j] * u0[j]
    return 0.5 * kin <= limit * escale


@numba.njit(cache=True)
def _restore(state, backup):
    for i in range(state.shape[0]):
        state[i] = backup[i]


@numba.njit(cache=True)
def _store(state, q0, u0):
    n = q0.shape[0]
    for i in range(n):
        state[i] = q0[i]
        state[n + i] = u0[i]


@numba.njit(cache=True)
def step_rod(state, p0, p1, alpha0, alpha1, params, dt, model, work):
    """Advance one rod by one env step, in place. Returns a ``STATUS_*`` code.

    Parameters
    ----------
    state : (2 (N + 1),) float64
        Packed state ``[l_in, a_1..a_N, l_in_dot, a_dot_1..a_dot_N]``, updated in place.
    p0, p1 : float
        Load ``p = P/(k lbar)`` at the start and the end of the step (linear in between).
    alpha0, alpha1 : float
        Tilt [rad] at the start and the end of the step, in [0, pi/2). The sleeve frame is
        not accelerated: a change of ``alpha`` only turns the load.
    params : (3,) float64
        ``[k_hat, lhat, c]`` (:func:`dynamics.model.make_params`).
    dt : float
        Env step [T0], > 0.
    model : RodModel
        ``model.settings[SET_TIME_TOL] > 0`` selects the error-controlled substeps
        (:func:`_step_controlled`), 0 the fixed substeps (:func:`_step_fixed`).
    work : (>= work_size(model),) float64
        Scratch memory; ``work[:8]`` receives the diagnostics ``INFO_*``.
    """
    n = state.shape[0] // 2
    N = n - 1
    G = model.xi.shape[0]
    for i in range(8):
        work[i] = 0.0
    # ---- input checks (never NaN, never a hang)
    if (state.shape[0] != 2 * n or N != model.phi.shape[0] or params.shape[0] < N_PARAMS
            or work.shape[0] < _m._work_size(N, G) or model.settings.shape[0] < N_SETTINGS):
        return STATUS_INVALID_INPUT
    if not (dt > 0.0 and math.isfinite(dt) and math.isfinite(p0) and math.isfinite(p1)):
        return STATUS_INVALID_INPUT
    if not (alpha0 >= 0.0 and alpha0 < 0.5 * math.pi and alpha1 >= 0.0
            and alpha1 < 0.5 * math.pi):
        return STATUS_INVALID_INPUT
    k = params[0]
    lhat = params[1]
    c = params[2]
    if not (k > 0.0 and math.isfinite(k) and lhat >= 0.0 and math.isfinite(lhat)
            and c >= 0.0 and math.isfinite(c)):
        return STATUS_INVALID_INPUT
    for i in range(2 * n):
        if not math.isfinite(state[i]):
            return STATUS_INVALID_INPUT
    lmin = model.settings[SET_MIN_OUTSIDE]
    if state[0] <= -lhat:
        return STATUS_EJECTED
    if 1.0 - state[0] <= lmin:
        return STATUS_FULLY_INSERTED
    if model.settings[SET_TIME_TOL] > 0.0:
        return _step_controlled(state, p0, p1, alpha0, alpha1, params, dt, model, work)
    return _step_fixed(state, p0, p1, alpha0, alpha1, params, dt, model, work)


@numba.njit(cache=True)
def _step_fixed(state, p0, p1, alpha0, alpha1, params, dt, model, work):
    """The fixed-substep control: ``h = dt / ceil(dt / (sigma L^2))``, reduced when the
    outside part shortens, halved when Newton fails (inputs checked by :func:`step_rod`)."""
    n = state.shape[0] // 2
    N = n - 1
    G = model.xi.shape[0]
    k = params[0]
    lhat = params[1]
    st = model.settings
    sigma = st[SET_SUBSTEP_SCALE]
    lmin = st[SET_MIN_OUTSIDE]
    tol = st[SET_NEWTON_TOL]
    max_newton = int(st[SET_MAX_NEWTON])
    max_sub = int(st[SET_MAX_SUBSTEPS])
    max_rej = int(st[SET_MAX_HALVINGS])
    track = st[SET_TRACK_POWER] != 0.0

    # ---- work layout
    base = 8 + _NODE_ROWS * G + 2 * N * G
    m2 = 2 * n
    M0 = work[base:base + n * n].reshape((n, n))
    base += n * n
    K0 = work[base:base + n * n].reshape((n, n))
    base += n * n
    E = work[base:base + m2 * m2].reshape((m2, m2))
    base += m2 * m2
    piv = work[base:base + m2]
    base += m2
    q0 = work[base:base + n]
    u0 = work[base + n:base + 2 * n]
    base += 2 * n
    Q = work[base:base + m2].reshape((2, n))
    base += m2
    U = work[base:base + m2].reshape((2, n))
    base += m2
    Z = work[base:base + m2].reshape((2, n))
    base += m2
    F = work[base:base + m2]
    base += m2
    backup = work[base:base + m2]
    base += m2
    qm = work[base:base + n]
    base += n
    q1 = work[base:base + n]
    u1 = work[base + n:base + 2 * n]
    base += 2 * n
    qs = work[base:base + m2]
    base += m2
    tip = work[base:base + 2]
    en = work[base + 2:base + 6]

    for i in range(n):
        q0[i] = state[i]
        u0[i] = state[n + i]
        backup[i] = state[i]
        backup[n + i] = state[n + i]

    pmax = max(abs(p0), abs(p1)) * k
    escale = 1.0 + k * (1.0 + lhat) ** 2 + pmax * (2.0 + lhat)
    h_min = dt / max_sub

    t = 0.0
    L = 1.0 - q0[0]
    nleft = int(math.ceil(dt / (sigma * L * L) - 1e-12))
    nleft = min(max(nleft, 1), max_sub)
    h = dt / nleft
    L_ref = L
    need_jac = True
    have_pred = False
    n_rej = 0
    n_sub = 0
    n_newton = 0
    n_jac = 0
    power = 0.0
    while nleft > 0:
        if need_jac:
            tm = (t + 0.5 * h) / dt
            ok = _build_newton(q0, u0, h, k * (p0 + (p1 - p0) * tm),
                               alpha0 + (alpha1 - alpha0) * tm, params, model, work,
                               M0, K0, E, piv, qm)
            n_jac += 1
            need_jac = False
            L_ref = 1.0 - q0[0]
            if not ok:
                _restore(state, backup)
                _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
                return STATUS_SOLVE_FAILED
            if n_jac == 1 and not _energy_ok(u0, M0, escale, st[SET_ENERGY_LIMIT]):
                _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
                return STATUS_DIVERGED
        if not have_pred:
            for i in range(n):
                Z[0, i] = 0.0
                Z[1, i] = 0.0
        converged, iters = _gauss_solve(q0, u0, h, t, dt, p0, p1, alpha0, alpha1, params,
                                        model, work, E, piv, Q, U, Z, F, lmin, tol,
                                        max_newton)
        n_newton += iters
        if not converged:
            if n_rej < max_rej and h > h_min:
                n_rej += 1
                h = max(0.5 * h, h_min)
                nleft = int(math.ceil((dt - t) / h - 1e-12))
                h = (dt - t) / nleft
                need_jac = True
                have_pred = False
                continue
            _restore(state, backup)
            _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
            return STATUS_SOLVE_FAILED
        if track:
            power += _substep_power(q0, u0, h, t, dt, p0, p1, alpha0, alpha1, params, model,
                                    work, Z, qs, tip, en)
        # ---- the new point, accepted
        _gauss_point(q0, u0, h, Z, q1, u1)
        for i in range(n):
            q0[i] = q1[i]
            u0[i] = u1[i]
        nleft -= 1
        n_sub += 1
        if nleft == 0:
            t = dt
        else:
            t += h
        status = _point_status(q0, u0, lhat, lmin)
        if status == STATUS_DIVERGED:
            _restore(state, backup)
            _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
            return status
        if status != STATUS_OK or nleft == 0:
            _store(state, q0, u0)
            _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
            work[INFO_POWER_WORK] = power
            return status
        # ---- predictor for the next substep: the stage accelerations' line, extrapolated
        for i in range(n):
            z1 = Z[0, i]
            z2 = Z[1, i]
            Z[0, i] = _E11 * z1 + _E12 * z2
            Z[1, i] = _E21 * z1 + _E22 * z2
        have_pred = True
        # ---- substep control
        L = 1.0 - q0[0]
        h_target = sigma * L * L
        remaining = dt - t
        if h > 1.25 * h_target:
            nn = int(math.ceil(remaining / max(h_target, h_min) - 1e-12))
            nn = max(nn, 1)
            if nn != nleft:
                h = remaining / nn
                nleft = nn
                need_jac = True
                have_pred = False
        if iters >= 5 or L < 0.8 * L_ref:
            need_jac = True
    return STATUS_OK


@numba.njit(cache=True)
def _point_status(q0, u0, lhat, lmin):
    """Status of an accepted point: divergence (non-finite), ejection, full insertion, OK."""
    for i in range(q0.shape[0]):
        if not (math.isfinite(q0[i]) and math.isfinite(u0[i])):
            return STATUS_DIVERGED
    if q0[0] <= -lhat:
        return STATUS_EJECTED
    if 1.0 - q0[0] <= lmin:
        return STATUS_FULLY_INSERTED
    return STATUS_OK


@numba.njit(cache=True)
def _total_energy(q, u, P, alpha, params, xi, wq, S, phi, nw, qs, en, tip):
    """``(E, K)``: the total energy ``kinetic + bending + spring + load`` [B/lbar] of ``(q, u)``
    at the load ``P``, ``alpha`` (:func:`dynamics.model.energies`, on the model's arrays and
    the node rows ``nw``), and its kinetic part; ``tip`` (2,) receives the tip position
    [lbar] (:func:`dynamics.model.tip_position`'s, from the same shape). ``qs`` (2n,), ``en``
    (4,) scratch."""
    n = q.shape[0]
    for i in range(n):
        qs[i] = q[i]
        qs[n + i] = u[i]
    x_tip, y_tip = _energies_arrays(qs, P, alpha, params, xi, wq, S, phi, nw, en)
    tip[0] = x_tip
    tip[1] = y_tip
    return en[0] + en[1] + en[2] + en[3], en[0]


@numba.njit(cache=True)
def _step_controlled(state, p0, p1, alpha0, alpha1, params, dt, model, work):
    r"""The error-controlled substeps (``settings[SET_TIME_TOL] = tol > 0``).

    The env step is covered by *pairs* of Gauss substeps ``h = H/2``. Each pair is compared
    with one Gauss step of ``H`` from the same point (step doubling): for a method of order 4
    the pair's local error is ``(y_pair - y_H) / 15`` to leading order. The pair is accepted
    when two estimates hold:

    - positions: ``max(|dl_in|, |d tip|) / 15 <= 0.1 tol H`` [lbar] (an error per unit time,
      safety factor ``_TOL_SAFETY = 0.1``: the global error of runs of tens of T0 then stays
      below ``tol``, measured in docs/dynamics.md);
    - energy: ``|E_pair - E_H| / 15 <= 0.03 tol H max(K, tol E_s)`` [B/lbar], ``E`` the total
      energy (:func:`_total_energy`) at the pair's end, ``K`` the largest kinetic energy at the
      accepted points and trial ends of this env step, ``E_s`` the energy scale of the
      divergence check (``_ENERGY_SAFETY = 0.03``). Phase errors dominate the position
      estimate; this one bounds the amplitude (energy) error, which otherwise random-walks over
      long undamped runs deep in the sleeve.

    The next ``H`` is ``0.9 H (bound / est)^{1/4}`` for the tighter of the two (clipped to
    [0.2, 4] H), rounded so that the pairs land on the end of the env step. A rejected pair is retried with the smaller ``H`` from the
    same formula (a failed Newton solve halves ``H``). The first trial is
    ``H = min(dt, 2 sigma L^2)``: from the state alone, so that a step is a pure function of its
    inputs. Newton's tolerance is ``min(newton_tol, tol / 100)``. The accepted pair's result
    (not the extrapolated one) is kept: the scheme is the Gauss method, order 4.
    ``work[INFO_ERROR_ESTIMATE]`` is the sum of the accepted pairs' estimates [lbar];
    ``INFO_SUBSTEPS`` counts accepted substeps (two per pair); ``INFO_HALVINGS`` rejected
    pairs. When ``H/2`` reaches ``dt / max_substeps`` the pair is accepted whatever its
    estimate (the estimate, reported, then exceeds ``tol H``) and a failed solve ends the
    step (``STATUS_SOLVE_FAILED``): a retry is made only when it shortens ``H`` (more pairs),
    so that the step ends (before 2026-12-18 a pair whose ``H`` sat an ulp above that floor was
    retried unchanged for ever).
    """
    n = state.shape[0] // 2
    N = n - 1
    G = model.xi.shape[0]
    k = params[0]
    lhat = params[1]
    c = params[2]
    st = model.settings
    sigma = st[SET_SUBSTEP_SCALE]
    lmin = st[SET_MIN_OUTSIDE]
    tol_t = st[SET_TIME_TOL]
    tol = min(st[SET_NEWTON_TOL], 0.01 * tol_t)
    max_newton = int(st[SET_MAX_NEWTON])
    max_sub = int(st[SET_MAX_SUBSTEPS])
    track = st[SET_TRACK_POWER] != 0.0

    # the model's arrays and the node rows, for the error estimates' tips and energies
    xi = model.xi
    wq = model.weights
    S = model.integ
    phi = model.phi
    nw = _node_rows(work, G)
    # ---- work layout
    base = 8 + _NODE_ROWS * G + 2 * N * G
    m2 = 2 * n
    M0 = work[base:base + n * n].reshape((n, n))
    base += n * n
    K0 = work[base:base + n * n].reshape((n, n))
    base += n * n
    E = work[base:base + m2 * m2].reshape((m2, m2))
    base += m2 * m2
    EH = work[base:base + m2 * m2].reshape((m2, m2))
    base += m2 * m2
    piv = work[base:base + m2]
    base += m2
    pivH = work[base:base + m2]
    base += m2
    q0 = work[base:base + n]
    u0 = work[base + n:base + 2 * n]
    base += 2 * n
    Q = work[base:base + m2].reshape((2, n))
    base += m2
    U = work[base:base + m2].reshape((2, n))
    base += m2
    Z = work[base:base + m2].reshape((2, n))
    base += m2
    ZH = work[base:base + m2].reshape((2, n))
    base += m2
    F = work[base:base + m2]
    base += m2
    backup = work[base:base + m2]
    base += m2
    qm = work[base:base + n]
    base += n
    q1 = work[base:base + n]
    u1 = work[base + n:base + 2 * n]
    base += 2 * n
    qH = work[base:base + n]
    uH = work[base + n:base + 2 * n]
    base += 2 * n
    qp = work[base:base + n]
    up = work[base + n:base + 2 * n]
    base += 2 * n
    qs = work[base:base + m2]
    base += m2
    tip = work[base:base + 2]
    tip_b = work[base + 2:base + 4]
    en = work[base + 4:base + 8]

    for i in range(n):
        q0[i] = state[i]
        u0[i] = state[n + i]
        backup[i] = state[i]
        backup[n + i] = state[n + i]

    pmax = max(abs(p0), abs(p1)) * k
    escale = 1.0 + k * (1.0 + lhat) ** 2 + pmax * (2.0 + lhat)
    H_min = 2.0 * dt / max_sub

    t = 0.0
    L = 1.0 - q0[0]
    npairs = int(math.ceil(dt / (2.0 * sigma * L * L) - 1e-12))
    npairs = min(max(npairs, 1), max_sub // 2 + 1)
    H = dt / npairs
    L_ref = L
    need_jac = True
    have_pred = False
    n_rej = 0
    n_sub = 0
    n_newton = 0
    n_jac = 0
    power = 0.0
    err_sum = 0.0
    kin_prev = 0.0
    kin_new = 0.0
    while npairs > 0:
        h = 0.5 * H
        if need_jac:
            tm = (t + 0.5 * H) / dt
            _midpoint_matrices(q0, u0, H, k * (p0 + (p1 - p0) * tm),
                               alpha0 + (alpha1 - alpha0) * tm, params, model, work, M0, K0,
                               qm)
            ok = _factor_newton(M0, K0, H, c, EH, pivH) and _factor_newton(M0, K0, h, c, E,
                                                                            piv)
            n_jac += 1
            need_jac = False
            L_ref = 1.0 - q0[0]
            if not ok:
                _restore(state, backup)
                _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
                return STATUS_SOLVE_FAILED
            if n_jac == 1 and not _energy_ok(u0, M0, escale, st[SET_ENERGY_LIMIT]):
                _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
                return STATUS_DIVERGED
        if not have_pred:
            for i in range(n):
                ZH[0, i] = 0.0
                ZH[1, i] = 0.0
        # ---- one step of H (the comparison)
        convH, it0 = _gauss_solve(q0, u0, H, t, dt, p0, p1, alpha0, alpha1, params, model,
                                  work, EH, pivH, Q, U, ZH, F, lmin, tol, max_newton)
        n_newton += it0
        if convH:
            _gauss_point(q0, u0, H, ZH, qH, uH)
            # predictor of the first half: the line of ZH at c_i / 2
            for i in range(n):
                s = (ZH[1, i] - ZH[0, i]) / (_C2 - _C1)
                Z[0, i] = ZH[0, i] + (0.5 * _C1 - _C1) * s
                Z[1, i] = ZH[0, i] + (0.5 * _C2 - _C1) * s
        else:
            for i in range(n):
                Z[0, i] = 0.0
                Z[1, i] = 0.0
        # ---- two steps of H / 2 (the result)
        conv = convH
        iters = it0
        pw = 0.0
        for i in range(n):
            qp[i] = q0[i]
            up[i] = u0[i]
        for half in range(2):
            if not conv:
                break
            conv, it1 = _gauss_solve(qp, up, h, t + half * h, dt, p0, p1, alpha0, alpha1,
                                     params, model, work, E, piv, Q, U, Z, F, lmin, tol,
                                     max_newton)
            n_newton += it1
            iters = max(iters, it1)
            if not conv:
                break
            if track:
                pw += _substep_power(qp, up, h, t + half * h, dt, p0, p1, alpha0, alpha1,
                                     params, model, work, Z, qs, tip, en)
            _gauss_point(qp, up, h, Z, q1, u1)
            for i in range(n):
                qp[i] = q1[i]
                up[i] = u1[i]
            _extrapolate(Z, 1.0)
        remaining = dt - t
        if not conv:
            # a failed solve: halve H, down to the floor H_min. The retry must shorten H (more
            # pairs): at the floor, where H = remaining / npairs can sit an ulp above H_min,
            # the same npairs would repeat the same failed solve for ever.
            nn = int(math.ceil(remaining / max(0.5 * H, H_min) - 1e-12))
            if nn > npairs:
                n_rej += 1
                npairs = nn
                H = remaining / npairs
                need_jac = True
                have_pred = False
                continue
            _restore(state, backup)
            _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
            return STATUS_SOLVE_FAILED
        # the total energies at the pair's end (the energy criterion below) and, from the
        # same shapes, the tips: the position estimate max(|dl_in|, |d tip|) / 15
        te = (t + H) / dt
        e_pair, k_pair = _total_energy(qp, up, k * (p0 + (p1 - p0) * te),
                                       alpha0 + (alpha1 - alpha0) * te, params, xi, wq, S,
                                       phi, nw, qs, en, tip)
        e_H, k_H = _total_energy(qH, uH, k * (p0 + (p1 - p0) * te),
                                 alpha0 + (alpha1 - alpha0) * te, params, xi, wq, S, phi, nw,
                                 qs, en, tip_b)
        dx = tip[0] - tip_b[0]
        dy = tip[1] - tip_b[1]
        est = max(abs(qp[0] - qH[0]), math.sqrt(dx * dx + dy * dy)) / 15.0
        if not math.isfinite(est):
            est = 1e300
        bound = _TOL_SAFETY * tol_t * H
        fac = 4.0
        if est > 0.0:
            fac = min(4.0, max(0.2, 0.9 * (bound / est) ** 0.25))
        # ---- the energy criterion: step doubling on the total energy at the pair's end
        kin_new = max(kin_prev, k_pair, k_H)
        est_e = abs(e_pair - e_H) / 15.0
        if not math.isfinite(est_e):
            est_e = 1e300
        bound_e = _ENERGY_SAFETY * tol_t * H * max(kin_new, escale * tol_t)
        if est_e > 0.0:
            fac = min(fac, max(0.2, 0.9 * (bound_e / est_e) ** 0.25))
        reject_e = est_e > bound_e
        nn = npairs
        if est > bound or reject_e:
            nn = int(math.ceil(remaining / max(fac * H, H_min) - 1e-12))
        if nn > npairs:
            # ---- reject: retry from the same point with a smaller H (more pairs; a pair
            # that cannot be shortened, at the floor H_min, is accepted as it is)
            n_rej += 1
            npairs = nn
            H = remaining / npairs
            need_jac = True
            have_pred = False
            continue
        # ---- accept the pair
        kin_prev = kin_new
        for i in range(n):
            q0[i] = qp[i]
            u0[i] = up[i]
        power += pw
        err_sum += est
        n_sub += 2
        npairs -= 1
        if npairs == 0:
            t = dt
        else:
            t += H
        status = _point_status(q0, u0, lhat, lmin)
        if status == STATUS_DIVERGED:
            _restore(state, backup)
            _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
            return status
        if status != STATUS_OK or npairs == 0:
            _store(state, q0, u0)
            _write_info(work, t, n_sub, n_newton, n_rej, n_jac, h)
            work[INFO_ERROR_ESTIMATE] = err_sum
            work[INFO_POWER_WORK] = power
            return status
        # ---- the next H (rounded to land on dt); predictor for its comparison step
        remaining = dt - t
        nn = int(math.ceil(remaining / max(fac * H, H_min) - 1e-12))
        nn = max(nn, 1)
        H_new = H
        if nn != npairs:
            H_new = remaining / nn
            npairs = nn
            need_jac = True
        # Z holds the last half step's stage line evaluated at 1 + c_i (units of h, from the
        # half step's start); the new comparison step's stages lie at 1 + c_i H_new / h
        r = H_new / h
        for i in range(n):
            s = (Z[1, i] - Z[0, i]) / (_C2 - _C1)
            ZH[0, i] = Z[0, i] + (r * _C1 - _C1) * s
            ZH[1, i] = Z[0, i] + (r * _C2 - _C1) * s
        have_pred = True
        H = H_new
        L = 1.0 - q0[0]
        if iters >= 5 or L < 0.8 * L_ref:
            need_jac = True
    return STATUS_OK


@numba.njit(cache=True, parallel=True)
def step_batch(states, controls, params, dt, status_out, model, work):
    """Advance a batch of rods by one env step with the single-rod kernel :func:`step_rod`.

    Parameters
    ----------
    states : (B, 2 (N + 1)) float64, updated in place.
    controls : (B, 4) float64
        ``[p0, p1, alpha0, alpha1]`` per rod.
    params : (B, 3) float64
        ``[k_hat, lhat, c]`` per rod.
    dt : float
        Env step [T0].
    status_out : (B,) int64 (or any integer dtype)
        ``STATUS_*`` of each rod.
    model : RodModel (shared by the batch)
    work : (B, >= work_size) float64, one row per rod.
    """
    B = states.shape[0]
    for b in numba.prange(B):
        status_out[b] = step_rod(states[b], controls[b, 0], controls[b, 1], controls[b, 2],
                                 controls[b, 3], params[b], dt, model, work[b])


def advance(state, p0: float, p1: float, alpha0: float, alpha1: float, params, dt: float,
            model, work=None) -> int:
    """Python entry point of :func:`step_rod` with argument checks (``ValueError`` on bad
    input: ``dt > 0``, finite ``p >= 0``, ``alpha`` in [0, pi/2), valid params and state).

    ``state`` must be a float64 C-contiguous array; it is advanced in place. Returns the
    status code (see :data:`STATUS_MESSAGES`).
    """
    dt = check_real("dt", dt, 0.0, low_open=True, unit="T0")
    p0 = check_real("p0", p0, 0.0)
    p1 = check_real("p1", p1, 0.0)
    alpha0 = check_real("alpha0", alpha0, 0.0, 0.5 * math.pi, high_open=True, unit="rad")
    alpha1 = check_real("alpha1", alpha1, 0.0, 0.5 * math.pi, high_open=True, unit="rad")
    prm = _m._check_params(params)
    if not (isinstance(state, np.ndarray) and state.dtype == np.float64
            and state.flags.c_contiguous):
        raise ValueError("state must be a C-contiguous float64 numpy array (advanced in place)")
    _m.check_state(model, state, prm[1])
    if work is None:
        work = _m.make_work(model)
    return int(step_rod(state, p0, p1, alpha0, alpha1, prm, dt, model, work))


@numba.njit(cache=True)
def rollout_diagnostics(state, controls, params, dt, model, work, states_out, info_out):
    """As :func:`rollout`, but ``info_out`` (K, 8) receives ``work[:8]`` (the ``INFO_*``
    diagnostics) of every step taken. Returns ``(status, steps)``."""
    K = controls.shape[0]
    n2 = state.shape[0]
    for j in range(n2):
        states_out[0, j] = state[j]
    for i in range(K):
        st = step_rod(state, controls[i, 0], controls[i, 1], controls[i, 2], controls[i, 3],
                      params, dt, model, work)
        for j in range(8):
            info_out[i, j] = work[j]
        if st == STATUS_INVALID_INPUT or st == STATUS_SOLVE_FAILED or st == STATUS_DIVERGED:
            return st, i
        for j in range(n2):
            states_out[i + 1, j] = state[j]
        if st != STATUS_OK:
            return st, i + 1
    return STATUS_OK, K


@numba.njit(cache=True)
def rollout(state, controls, params, dt, model, work, states_out, info_out):
    """Advance one rod through ``K`` env steps with :func:`step_rod`, recording every state.

    Parameters
    ----------
    state : (2 (N + 1),) float64, advanced in place (the last state reached).
    controls : (K, 4) float64, ``[p0, p1, alpha0, alpha1]`` of each step.
    params, dt, model, work : as :func:`step_rod`.
    states_out : (K + 1, 2 (N + 1)) float64; row 0 is the initial state, row ``i + 1`` the
        state after step ``i`` (rows after a stop are left untouched).
    info_out : (3,) float64: ``[time advanced in the last step, total substeps, total
        Newton sweeps]``.

    Returns ``(status, steps)``: the status of the last step taken and the number of steps
    taken (the run stops at the first step whose status is not ``STATUS_OK``).
    """
    K = controls.shape[0]
    n2 = state.shape[0]
    for j in range(n2):
        states_out[0, j] = state[j]
    info_out[0] = 0.0
    info_out[1] = 0.0
    info_out[2] = 0.0
    for i in range(K):
        st = step_rod(state, controls[i, 0], controls[i, 1], controls[i, 2], controls[i, 3],
                      params, dt, model, work)
        info_out[0] = work[INFO_TIME]
        info_out[1] += work[INFO_SUBSTEPS]
        info_out[2] += work[INFO_NEWTON]
        if st == STATUS_INVALID_INPUT or st == STATUS_SOLVE_FAILED or st == STATUS_DIVERGED:
            return st, i
        for j in range(n2):
            states_out[i + 1, j] = state[j]
        if st != STATUS_OK:
            return st, i + 1
    return STATUS_OK, K
