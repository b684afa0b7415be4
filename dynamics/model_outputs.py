"""Derived outputs of a packed state of the Ritz model (numba kernels): energies, tip
position and rotation, the exit moment and the configurational force, the outside shape.
Re-exported by :mod:`dynamics.model`."""

from __future__ import annotations

import math

import numba
import numpy as np

from .model_residual import _node_rows, _shape_rows
from .model_tables import mode_values


@numba.njit(cache=True)
def energies(state, P, alpha, params, model, work, out):
    """Energies [B/lbar] of a packed state: ``out = [kinetic, bending, spring, load]``.

    ``load = P_hat (x_tip cos alpha - y_tip sin alpha)`` is the dead load's potential, so
    ``kinetic + bending + spring + load`` is conserved at constant load without damping.
    ``out`` (4,).
    """
    phi = model.phi
    _energies_arrays(state, P, alpha, params, model.xi, model.weights, model.integ, phi,
                     _node_rows(work, phi.shape[1]), out)


@numba.njit(cache=True)
def _cum2_rows(S, nw, rx, ry, ox, oy):
    """:func:`dynamics.model_residual._cum2` on rows of the node rows ``nw``:
    ``nw[ox] = S @ nw[rx]``, ``nw[oy] = S @ nw[ry]`` (the same order of sums)."""
    G = S.shape[0]
    for i in range(G):
        ax = 0.0
        ay = 0.0
        for j in range(G):
            s = S[i, j]
            ax += s * nw[rx, j]
            ay += s * nw[ry, j]
        nw[ox, i] = ax
        nw[oy, i] = ay


@numba.njit(cache=True)
def _energies_arrays(state, P, alpha, params, xi, wq, S, phi, nw, out):
    """:func:`energies` on the model's arrays and the node rows ``nw`` passed in (no view
    or tuple field per call: the integrator's error control calls it twice per substep
    pair); the same arithmetic, bit for bit. Returns the tip position ``(x_tip, y_tip)``
    [lbar], which the load term computes on the way: the same sums as
    :func:`tip_position`, bit for bit. Rows of ``nw``: 0-2 the shape, 3 the angular
    velocity, 5-6 ``R = int e``, 7-8 ``V = int n w``, 9-10 ``n w``."""
    lhat = params[1]
    k = params[0]
    N, G = phi.shape
    n = N + 1
    _shape_rows(state, phi, nw)
    L = 1.0 - state[0]
    l = state[0]
    ld = state[n]
    for g in range(G):
        o = 0.0
        for j in range(N):
            o += state[n + 1 + j] * phi[j, g]
        nw[3, g] = o
        nw[9, g] = -nw[2, g] * o
        nw[10, g] = nw[1, g] * o
    _cum2_rows(S, nw, 1, 2, 5, 6)  # R = S cos(Theta), S sin(Theta)
    _cum2_rows(S, nw, 9, 10, 7, 8)  # V = S (n w)
    v2 = 0.0
    xt = 0.0
    yt = 0.0
    for g in range(G):
        one = 1.0 - xi[g]
        ct = nw[1, g]
        st = nw[2, g]
        vx = -ld * (nw[5, g] + one * ct) + L * nw[7, g]
        vy = -ld * (nw[6, g] + one * st) + L * nw[8, g]
        v2 += wq[g] * (vx * vx + vy * vy)
        xt += wq[g] * ct
        yt += wq[g] * st
    a2 = 0.0
    for j in range(N):
        a2 += state[1 + j] * state[1 + j]
    out[0] = 0.5 * (l + lhat) * ld * ld + 0.5 * L * v2
    out[1] = 0.5 * a2 / L
    out[2] = 0.5 * k * l * l
    out[3] = P * L * (xt * math.cos(alpha) - yt * math.sin(alpha))
    return L * xt, L * yt


@numba.njit(cache=True)
def tip_position(state, model, work, out):
    """Tip position in the sleeve frame: ``out = [x_tip, y_tip]`` [lbar] (``u1 = x_tip - 1``,
    ``u2 = y_tip``). ``out`` (2,)."""
    wq = model.weights
    phi = model.phi
    G = phi.shape[1]
    nw = _node_rows(work, G)
    _shape_rows(state, phi, nw)
    L = 1.0 - state[0]
    xt = 0.0
    yt = 0.0
    for g in range(G):
        xt += wq[g] * nw[1, g]
        yt += wq[g] * nw[2, g]
    out[0] = L * xt
    out[1] = L * yt


@numba.njit(cache=True)
def tip_rotation(state, model):
    """``theta(lbar) = sum_j a_j phi_j(1)`` [rad]."""
    N = model.phi.shape[0]
    t = 0.0
    for j in range(N):
        t += state[1 + j] * model.phi_tip[j]
    return t


@numba.njit(cache=True)
def exit_moment(state, model):
    """Bending moment just outside the exit ``M(l_in+) = B theta'(l_in+)`` [B/lbar]."""
    N = model.phi.shape[0]
    t = 0.0
    for j in range(N):
        t += state[1 + j] * model.dphi_exit[j]
    return t / (1.0 - state[0])


@numba.njit(cache=True)
def configurational_force(state, model):
    """``F_c = M(l_in+)^2 / (2B)`` [B/lbar^2] (paper Eq. config); divide by ``k_hat`` for
    units of ``k lbar``."""
    m = exit_moment(state, model)
    return 0.5 * m * m


#: Columns of :func:`output_rows`.
OUTPUT_COLUMNS = ("l_in", "u1", "u2", "theta_tip", "F_c", "exit_moment", "kinetic", "potential",
                  "load_x")


@numba.njit(cache=True)
def output_rows(states, p, alpha, params, model, work, out):
    """The derived outputs of each packed state of a trajectory, one row per state:
    ``out[i] = [l_in, u1, u2, theta_tip, F_c, exit_moment, kinetic, potential, load_x]``
    (:data:`OUTPUT_COLUMNS`): the exit coordinate and the tip displacement [lbar], the tip
    rotation [rad], the configurational force ``M(l_in+)^2 / (2 B k_hat)`` [k lbar], the exit
    moment [B/lbar], the kinetic and potential (bending + spring + load) energies [B/lbar] at
    the load ``P_hat = p k_hat`` and tilt ``alpha`` [rad] of the row, and ``load_x = d V /
    d alpha / P_hat = -x_tip sin alpha - y_tip cos alpha`` [lbar] (the work of a turning load).
    ``states`` (K, 2 (N + 1)), ``p``, ``alpha`` (K,), ``out`` (K, 9). The same kernels as
    :func:`energies` (whose shape also gives :func:`tip_position`'s tip, bit for bit),
    :func:`exit_moment` and :func:`tip_rotation`, one compiled loop instead of four Python
    calls per row."""
    k_hat = params[0]
    phi = model.phi
    nw = _node_rows(work, phi.shape[1])
    en = np.empty(4)
    for i in range(states.shape[0]):
        s = states[i]
        x_tip, y_tip = _energies_arrays(s, p[i] * k_hat, alpha[i], params, model.xi,
                                        model.weights, model.integ, phi, nw, en)
        mom = exit_moment(s, model)
        out[i, 0] = s[0]
        out[i, 1] = x_tip - 1.0
        out[i, 2] = y_tip
        out[i, 3] = tip_rotation(s, model)
        out[i, 4] = 0.5 * mom * mom / k_hat
        out[i, 5] = mom
        out[i, 6] = en[0]
        out[i, 7] = en[1] + en[2] + en[3]
        out[i, 8] = -x_tip * math.sin(alpha[i]) - y_tip * math.cos(alpha[i])


@numba.njit(cache=True)
def outside_shape(state, model, s_grid, theta_out, x_out, y_out):
    """Rotation and position of the outside part at ``xi`` points (M,) in [0, 1]
    (``s = l_in + xi (1 - l_in)``): ``theta`` [rad], ``x, y`` [lbar], each (M,).

    Positions use ``G``-point Gauss quadrature on each ``[0, xi_i]``.
    """
    phi = model.phi
    N, G = phi.shape
    L = 1.0 - state[0]
    xq = model.xi
    wq = model.weights
    M = s_grid.shape[0]
    vals = np.empty((N, 1))
    pt = np.empty(1)
    for i in range(M):
        xi_i = s_grid[i]
        pt[0] = xi_i
        mode_values(pt, N, vals)
        t = 0.0
        for j in range(N):
            t += state[1 + j] * vals[j, 0]
        theta_out[i] = t
        xs = 0.0
        ys = 0.0
        for g in range(G):
            pt[0] = xi_i * xq[g]
            mode_values(pt, N, vals)
            tg = 0.0
            for j in range(N):
                tg += state[1 + j] * vals[j, 0]
            xs += wq[g] * math.cos(tg)
            ys += wq[g] * math.sin(tg)
        x_out[i] = L * xi_i * xs
        y_out[i] = L * xi_i * ys
