"""Discretization tables of the Ritz model (Gauss-Legendre nodes, spectral integration
matrix, integrated-Legendre modes) and the constructors of its packed arrays with their input
checks: :func:`make_model`, :func:`make_params`, :func:`initial_state`, :func:`check_state`.
Re-exported by :mod:`dynamics.model` (see its docstring for the model)."""

from __future__ import annotations

import math

import numba
import numpy as np

from .model_layout import (DEFAULT_SETTINGS, MAX_MODES, N_PARAMS, SETTINGS_LAYOUT, RodModel,
                           n_modes_of, state_size)
from .params import spring_stiffness_from_q
from .validation import check_int, check_real


def _legendre_table(x: np.ndarray, m_max: int) -> np.ndarray:
    """``P_m(x)`` for ``m = 0..m_max``, shape (m_max + 1, len(x))."""
    x = np.asarray(x, dtype=float)
    P = np.empty((m_max + 1, x.size))
    P[0] = 1.0
    if m_max >= 1:
        P[1] = x
    for m in range(1, m_max):
        P[m + 1] = ((2 * m + 1) * x * P[m] - m * P[m - 1]) / (m + 1)
    return P


def _mode_table(xi: np.ndarray, n_modes: int) -> np.ndarray:
    """``varphi_j(xi)``, j = 1..N, shape (N, len(xi))."""
    x = 2.0 * np.asarray(xi, dtype=float) - 1.0
    P = _legendre_table(x, n_modes)
    out = np.empty((n_modes, x.size))
    out[0] = 0.5 * (x + 1.0)
    for j in range(2, n_modes + 1):
        out[j - 1] = (P[j] - P[j - 2]) / (2.0 * math.sqrt(2.0 * j - 1.0))
    return out


def _integration_matrix(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Spectral integration matrix on Gauss nodes ``x`` of [-1, 1], mapped to [0, 1]."""
    G = x.size
    P = _legendre_table(x, G)                      # (G + 1, G)
    # coefficients of the interpolant: c_m = (2m+1)/2 sum_g w_g P_m(x_g) f_g
    Vinv = ((2.0 * np.arange(G) + 1.0) / 2.0)[:, None] * P[:G] * w[None, :]
    # int_{-1}^{x} P_m = (P_{m+1} - P_{m-1}) / (2m+1), m >= 1; x + 1 for m = 0
    W = np.empty((G, G))
    W[:, 0] = x + 1.0
    for m in range(1, G):
        W[:, m] = (P[m + 1] - P[m - 1]) / (2 * m + 1)
    return 0.5 * (W @ Vinv)                         # d s = d xi = dx / 2


def default_quadrature(n_modes: int) -> int:
    """Default number of Gauss nodes ``G`` for ``N`` modes (see docs/dynamics.md)."""
    return int(n_modes) + 1


def make_model(n_modes: int, n_quad: int | None = None, *,
               substep_scale: float = DEFAULT_SETTINGS["substep_scale"],
               min_outside_length: float = DEFAULT_SETTINGS["min_outside_length"],
               newton_tol: float = DEFAULT_SETTINGS["newton_tol"],
               max_newton: int = DEFAULT_SETTINGS["max_newton"],
               max_substeps: int = DEFAULT_SETTINGS["max_substeps"],
               max_halvings: int = DEFAULT_SETTINGS["max_halvings"],
               energy_limit: float = DEFAULT_SETTINGS["energy_limit"],
               time_tol: float = DEFAULT_SETTINGS["time_tol"],
               track_power: bool = DEFAULT_SETTINGS["track_power"]) -> RodModel:
    """Build the discretization tables and integrator settings.

    Parameters
    ----------
    n_modes : int
        ``N``, number of rotation modes, in [1, 64].
    n_quad : int, optional
        ``G``, Gauss-Legendre nodes, in [N + 1, 160]; default ``N + 1``.
    substep_scale : float
        ``sigma`` [T0]: the env integrator's substep is at most ``sigma (1 - l_in)^2``, > 0.
    min_outside_length : float
        Full-insertion event threshold on ``1 - l_in`` [lbar], in (0, 0.5].
    newton_tol : float
        Newton stopping tolerance per unit time: a substep ``h`` stops iterating when the
        position-level correction ``h^2 |dz|`` is below ``newton_tol h`` [lbar/T0 or rad/T0],
        in (0, 1e-2]; round-off sets a floor.
    max_newton, max_substeps, max_halvings : int
        Iteration caps (>= 1, >= 1, >= 0).
    energy_limit : float
        Divergence when the kinetic energy exceeds ``energy_limit`` times the energy scale
        ``1 + k_hat (1 + lhat)^2 + P_hat (2 + lhat)``; > 1.
    time_tol : float
        Local error control of the env integrator (:mod:`dynamics.integrators`): the estimated
        error of the exit position and of the tip position [lbar] per unit time [T0] that each
        pair of substeps may commit, in [1e-12, 1e-1]; ``0`` (the default) keeps the fixed
        substeps ``h <= substep_scale (1 - l_in)^2`` of the old integrator. With control on,
        ``substep_scale`` sets only the first trial substep of each env step.
    track_power : bool
        Accumulate, on the integrator's own substeps (Gauss quadrature on its stages), the work
        done on the rod by the time-varying load and by damping (``work[INFO_POWER_WORK]``),
        for the power balance of :func:`dynamics.simulation.simulate`.
    """
    N = check_int("n_modes", n_modes, 1, MAX_MODES)
    G = default_quadrature(N) if n_quad is None else check_int("n_quad", n_quad, N + 1, 160)
    values = {
        "substep_scale": check_real("substep_scale", substep_scale, 0.0, low_open=True,
                                    unit="T0"),
        "min_outside_length": check_real("min_outside_length", min_outside_length, 0.0, 0.5,
                                         low_open=True, unit="lbar"),
        "newton_tol": check_real("newton_tol", newton_tol, 0.0, 1e-2, low_open=True),
        "max_newton": check_int("max_newton", max_newton, 1, 1000),
        "max_substeps": check_int("max_substeps", max_substeps, 1, 10**7),
        "max_halvings": check_int("max_halvings", max_halvings, 0, 30),
        "energy_limit": check_real("energy_limit", energy_limit, 1.0, low_open=True),
        "time_tol": check_real("time_tol", time_tol, 0.0, 1e-1, unit="lbar/T0"),
    }
    if 0.0 < values["time_tol"] < 1e-12:
        raise ValueError(f"time_tol = {time_tol!r} lbar/T0; allowed: 0 (fixed substeps) or "
                         "[1e-12, 0.1]")
    if not isinstance(track_power, (bool, np.bool_)):
        raise ValueError(f"track_power = {track_power!r}; allowed: True or False")
    values["track_power"] = 1.0 if track_power else 0.0
    settings = np.array([float(values[row[1]]) for row in SETTINGS_LAYOUT])
    x, w = np.polynomial.legendre.leggauss(G)
    xi = 0.5 * (x + 1.0)
    weights = 0.5 * w
    integ = _integration_matrix(x, w)
    phi = _mode_table(xi, N)
    j = np.arange(1, N + 1)
    dphi_exit = np.sqrt(2.0 * j - 1.0) * (-1.0) ** (j - 1)
    phi_tip = _mode_table(np.array([1.0]), N)[:, 0]
    return RodModel(np.ascontiguousarray(xi), np.ascontiguousarray(weights),
                    np.ascontiguousarray(integ), np.ascontiguousarray(phi),
                    np.ascontiguousarray(dphi_exit), np.ascontiguousarray(phi_tip), settings)


def make_params(q: float, lhat: float = 0.5, damping: float = 0.0) -> np.ndarray:
    """Packed per-rod parameters ``[k_hat, lhat, c]`` from ``q`` (> 0), ``lhat`` (>= 0),
    ``damping`` ``c`` (>= 0, units ``sqrt(gamma B)/lbar^2``)."""
    q = check_real("q", q, 0.0, low_open=True)
    lhat = check_real("lhat", lhat, 0.0)
    c = check_real("damping", damping, 0.0)
    return np.array([spring_stiffness_from_q(q), lhat, c])


def initial_state(model: RodModel, l_in: float = 0.0, coefficients=None) -> np.ndarray:
    """The packed state of a rod at rest: straight (or with modal ``coefficients``)."""
    N = n_modes_of(model)
    state = np.zeros(state_size(N))
    state[0] = check_real("l_in", l_in, None, 1.0, high_open=True)
    if coefficients is not None:
        a = np.asarray(coefficients, dtype=float)
        if a.shape != (N,) or not np.all(np.isfinite(a)):
            raise ValueError(f"coefficients must be {N} finite numbers; got shape {a.shape}")
        state[1:N + 1] = a
    return state


def check_state(model: RodModel, state, lhat: float) -> np.ndarray:
    """Validate a packed state: right length, finite, ``-lhat <= l_in < 1``."""
    N = n_modes_of(model)
    s = np.ascontiguousarray(state, dtype=float)
    if s.shape != (state_size(N),):
        raise ValueError(f"state has shape {s.shape}; allowed: ({state_size(N)},) for N = {N}")
    if not np.all(np.isfinite(s)):
        raise ValueError("state contains NaN or infinite entries; allowed: finite values")
    check_real("l_in (state[0])", s[0], -lhat, 1.0, high_open=True, unit="lbar")
    return s


def _check_alpha(alpha):
    return check_real("alpha", alpha, 0.0, 0.5 * math.pi, high_open=True, unit="rad")


def _check_params(params) -> np.ndarray:
    prm = np.ascontiguousarray(params, dtype=float)
    if prm.shape != (N_PARAMS,):
        raise ValueError(f"params has shape {prm.shape}; allowed: ({N_PARAMS},) "
                         "[k_hat, lhat, c] from make_params")
    check_real("k_hat (params[0])", prm[0], 0.0, low_open=True)
    check_real("lhat (params[1])", prm[1], 0.0)
    check_real("damping (params[2])", prm[2], 0.0)
    return prm


@numba.njit(cache=True)
def mode_values(xi, n_modes, out):
    """``varphi_j(xi_i)`` for arbitrary points ``xi`` (M,) in [0, 1]; ``out`` (n_modes, M)."""
    for i in range(xi.shape[0]):
        x = 2.0 * xi[i] - 1.0
        pm2 = 1.0           # P_{j-2}
        pm1 = x             # P_{j-1}
        out[0, i] = 0.5 * (x + 1.0)
        for j in range(2, n_modes + 1):
            pj = ((2 * j - 1) * x * pm1 - (j - 1) * pm2) / j
            out[j - 1, i] = (pj - pm2) / (2.0 * math.sqrt(2.0 * j - 1.0))
            pm2 = pm1
            pm1 = pj
