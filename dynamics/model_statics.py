"""Python level of the Ritz model: equilibria of the discrete model (:func:`solve_static`,
Newton on ``grad V = 0``), the linearization about a state (:func:`linearize`) and the modal
projection of a rotation field (:func:`project_rotation`). Re-exported by
:mod:`dynamics.model`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .model_layout import OMEGA_UNIT, RodModel, make_work, n_modes_of
from .model_matrices import _lu_factor, _lu_solve, stiffness_matrix, mass_matrix
from .model_outputs import exit_moment, tip_position, tip_rotation
from .model_residual import potential_gradient
from .model_tables import _check_alpha, _check_params, _mode_table, check_state
from .validation import check_real


@numba.njit(cache=True)
def _static_newton(q, P, alpha, params, model, work, tol, max_iter, K, g):
    """Newton on ``grad V(q) = 0`` in place; returns iterations used, or -1 on failure."""
    n = q.shape[0]
    dq = np.empty(n)
    piv = np.empty(n, dtype=np.int64)
    for it in range(max_iter):
        potential_gradient(q, P, alpha, params, model, work, g)
        stiffness_matrix(q, P, alpha, params, model, work, K)
        for i in range(n):
            dq[i] = -g[i]
        if not _lu_factor(K, piv):
            return -1
        _lu_solve(K, piv, dq)
        step = 0.0
        for i in range(n):
            if not math.isfinite(dq[i]):
                return -1
            step = max(step, abs(dq[i]))
        # keep the exit inside (-lhat, 1): damp the step if needed
        fac = 1.0
        if step > 0.5:
            fac = 0.5 / step
        for i in range(n):
            q[i] += fac * dq[i]
        if q[0] >= 1.0 or q[0] < -params[1]:
            return -1
        if step < tol:
            return it + 1
    return -1


def project_rotation(model: RodModel, theta_of_xi) -> np.ndarray:
    """Modal coefficients ``a`` (N,) of a rotation field ``theta(xi)`` (a callable on arrays,
    ``theta(0) = 0``): the least-squares fit at ``max(2G, 32)`` Gauss points of [0, 1]."""
    N = n_modes_of(model)
    m = max(2 * model.xi.size, 32)
    x, w = np.polynomial.legendre.leggauss(m)
    xi = 0.5 * (x + 1.0)
    A = _mode_table(xi, N)
    th = np.asarray(theta_of_xi(xi), dtype=float)
    if th.shape != xi.shape or not np.all(np.isfinite(th)):
        raise ValueError("theta_of_xi must return finite values, one per point")
    W = 0.5 * w
    return np.linalg.solve((A * W) @ A.T, (A * W) @ th)


@dataclass(frozen=True)
class StaticResult:
    """An equilibrium of the discrete model (``grad V = 0``) at load ``p`` and tilt ``alpha``.

    Attributes
    ----------
    state : ndarray (2 (N + 1),)
        Packed state at rest (velocities zero).
    l_in, u1, u2, theta_tip : float
        Exit position, tip displacements [lbar], tip rotation [rad].
    exit_moment : float
        ``M(l_in+)`` [B/lbar].
    F_c : float
        ``M^2/(2B)`` [B/lbar^2] (divide by ``k_hat`` for units of ``k lbar``).
    axial_balance : float
        ``k_hat l_in + F_c - P_hat cos(alpha)`` [B/lbar^2]: zero for the continuum, the
        discretization error here.
    iterations : int
    success, status, message
        ``status`` 0: converged; 1: Newton failed.
    """

    state: np.ndarray
    p: float
    alpha: float
    l_in: float
    u1: float
    u2: float
    theta_tip: float
    exit_moment: float
    F_c: float
    axial_balance: float
    iterations: int
    success: bool
    status: int
    message: str


_STATIC_MESSAGES = {0: "Converged.", 1: "Newton's method on grad V = 0 did not converge."}


def solve_static(model: RodModel, params, p: float, alpha: float, guess=None, *,
                 tol: float = 1e-13, max_iter: int = 60, continuation_steps: int = 40
                 ) -> StaticResult:
    """An equilibrium of the discrete model by Newton's method on ``grad V(q) = 0``.

    ``guess``: a packed state or coordinates ``(l, a)`` (N + 1,) to start from (e.g. a
    closed-form equilibrium projected with :func:`project_rotation`). Without a guess the
    load is stepped from 0 to ``p`` in ``continuation_steps`` equal steps, starting from
    the straight rod with a small deflection toward the load's transverse component, so
    the result lies on the branch that leaves the unloaded state (for ``alpha > 0``).
    Unstable equilibria are found as well as stable ones (Newton does not care).
    """
    prm = _check_params(params)
    p = check_real("p", p, 0.0)
    alpha = _check_alpha(alpha)
    N = n_modes_of(model)
    n = N + 1
    work = make_work(model)
    K = np.empty((n, n))
    g = np.empty(n)
    P = p * prm[0]
    if guess is not None:
        gq = np.asarray(guess, dtype=float)
        if gq.shape == (2 * n,):
            gq = gq[:n]
        if gq.shape != (n,) or not np.all(np.isfinite(gq)):
            raise ValueError(f"guess must be a packed state ({2 * n},) or coordinates ({n},)")
        q = gq.copy()
        it = _static_newton(q, P, alpha, prm, model, work, tol, max_iter, K, g)
    else:
        q = np.zeros(n)
        it = 0
        for i in range(1, continuation_steps + 1):
            pi = p * i / continuation_steps
            if alpha > 0.0 and i == 1:
                q[1] = 1e-3
            r = _static_newton(q, pi * prm[0], alpha, prm, model, work, tol, max_iter, K, g)
            if r < 0:
                it = -1
                break
            it += r
    state = np.zeros(2 * n)
    state[:n] = q
    ok = it >= 0 and np.all(np.isfinite(q))
    tip = np.empty(2)
    tip_position(state, model, work, tip)
    M = exit_moment(state, model)
    Fc = 0.5 * M * M
    status = 0 if ok else 1
    return StaticResult(state, p, alpha, float(q[0]), float(tip[0] - 1.0), float(tip[1]),
                        float(tip_rotation(state, model)), float(M), float(Fc),
                        float(prm[0] * q[0] + Fc - P * math.cos(alpha)), int(max(it, 0)),
                        bool(ok), status, _STATIC_MESSAGES[status])


@dataclass(frozen=True)
class Linearization:
    """Mass and stiffness matrices of the discrete model about a configuration.

    ``mass`` and ``stiffness`` (N + 1, N + 1): ``T = q_dot^T M q_dot / 2`` and
    ``K = d^2 V / dq^2`` at ``q``. About an equilibrium at rest the linearized equations are
    ``M dq_ddot + c M dq_dot + K dq = 0`` exactly; ``omega2`` are the generalized
    eigenvalues of ``(K, M)`` in units of ``Omega^2 = (2 pi / T0)^2``, ascending
    (negative: unstable), ``modes`` the eigenvectors (columns, M-orthonormal).
    """

    mass: np.ndarray
    stiffness: np.ndarray
    omega2: np.ndarray
    modes: np.ndarray
    success: bool
    status: int
    message: str


def linearize(model: RodModel, state, params, p: float, alpha: float) -> Linearization:
    """``M(q)``, ``K(q)`` and the frequencies ``omega^2 / Omega^2`` about the state's
    configuration at load ``p`` (>= 0) and tilt ``alpha`` [rad]."""
    import scipy.linalg

    prm = _check_params(params)
    s = check_state(model, state, prm[1])
    p = check_real("p", p, 0.0)
    alpha = _check_alpha(alpha)
    n = n_modes_of(model) + 1
    work = make_work(model)
    M = np.empty((n, n))
    K = np.empty((n, n))
    q = s[:n].copy()
    mass_matrix(q, prm, model, work, M)
    stiffness_matrix(q, p * prm[0], alpha, prm, model, work, K)
    w, V = scipy.linalg.eigh(K, M)
    return Linearization(M, K, w / OMEGA_UNIT**2, V, True, 0, "Success.")
