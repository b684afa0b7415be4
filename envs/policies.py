"""Scripted policies: baselines and test fixtures (callables ``obs -> action``).

- :class:`ConstantRampPolicy`: a constant load rate (and a constant tilt rate in Tilt).
- :class:`OracleRampPolicy` (Restabilize): the *constant-lag* schedule of the oracle. The
  quasi-static rod lags behind a ramp by ``delta = |d u_eq/dp| p_dot / omega_1`` (a linear
  oscillator of the lowest frequency, exact without damping); the schedule ramps at the
  rate that keeps ``delta = lag`` [lbar], from the oracle's loading path ``u_eq(p)`` and the
  margin ``omega_1^2`` in the observation: fast where the rod is stiff, slow near the fold.
  It stops at ``p_goal``.
- :class:`TiltSchedulePolicy` (Tilt): lower the tilt to ``alpha_max(q) - margin``, load the
  rod along the restabilizing path with the constant-lag rate up to ``p_goal(alpha_0)``, then
  raise the tilt back to ``alpha_0`` slowly at that load.
- :class:`TrackOpenLoopPolicy` (Track): the oracle's open-loop load ``p(t) = u2_eq^{-1}(
  u_ref(t + dt))`` on the rising part of the loading path, as a load rate.

All of them read only the observation (and the env's constants at construction).
:func:`scripted_policy` picks the oracle-informed one of a task (the shipped trained
policies, with the scripted fallback, are ``training.cli_demo.best_policy``'s).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from . import _kernels as kernels

__all__ = ["ConstantRampPolicy", "OracleRampPolicy", "TiltSchedulePolicy",
           "TrackOpenLoopPolicy", "scripted_policy"]


def _config(env):
    return env.unwrapped.config


def _raw(cfg, obs):
    """The raw observed values (a list of floats) of a scaled observation."""
    return (np.asarray(obs, dtype=np.float64) * cfg.obs_scale).tolist()


class ConstantRampPolicy:
    """``action = [load]`` (or ``[load, tilt]`` for Tilt with load control), constant."""

    def __init__(self, env, load: float = 1.0, tilt: float = 0.0):
        cfg = _config(env)
        if cfg.action_dim == 2:
            self.action = np.array([load, tilt], dtype=np.float32)
        elif cfg.task == "tilt":
            self.action = np.array([tilt], dtype=np.float32)
        else:
            self.action = np.array([load], dtype=np.float32)

    def __call__(self, obs):
        return self.action.copy()


@lru_cache(maxsize=256)
def _path(q, alpha, lhat, p_cap):
    """Loading path ``(p, |d u/dp|)`` up to ``p_cap`` (arrays), for the constant-lag rate."""
    from dynamics.equilibrium import loading_path

    lp = loading_path(q, alpha, 800, lhat)
    p = lp.p
    keep = p <= p_cap * 1.05 + 1e-12
    p, u1, u2 = p[keep], lp.u1[keep], lp.u2[keep]
    dp = np.gradient(p)
    dp[dp <= 0] = np.nan
    slope = np.hypot(np.gradient(u1), np.gradient(u2)) / dp
    ok = np.isfinite(slope)
    return p[ok], slope[ok]


class OracleRampPolicy:
    """The constant-lag load schedule (module docstring); ``lag`` [lbar].

    Near the goal the rate is also capped by ``(p_goal (1 + overshoot) - p) / tau``: an
    exponential approach of time constant ``tau = approach / omega_axial`` [T0]
    (``omega_axial = sqrt(k / (gamma (lbar + lhat)))``), so that the ramp ends without a
    jump in rate, which would leave a vibration of amplitude ``lag``.
    """

    def __init__(self, env, lag: float = 0.01, approach: float = 0.5,
                 overshoot: float = 0.002):
        self.cfg = cfg = _config(env)
        self.lag = float(lag)
        self.overshoot = float(overshoot)
        self.tau = float(approach) * math.sqrt((1.0 + cfg.lhat) / cfg.k_hat)

    def rate(self, p, alpha, omega2, p_goal):
        """The constant-lag load rate [1/T0] at load ``p``."""
        cfg = self.cfg
        pp, slope = _path(cfg.q, round(float(alpha), 10), cfg.lhat, round(float(p_goal), 10))
        s = float(np.interp(p, pp, slope))
        om = 2.0 * math.pi * math.sqrt(max(float(omega2), 1e-6))
        return self.lag * om / max(s, 1e-6)

    def __call__(self, obs):
        o = _raw(self.cfg, obs)
        p, alpha, omega2, p_goal = o[0], o[2], o[12], o[13]
        if p >= p_goal * (1.0 + self.overshoot):
            return np.zeros(1, dtype=np.float32)
        r = min(self.rate(p, alpha, omega2, p_goal), self.approach_rate(p, p_goal))
        return np.array([min(r / self.cfg.max_load_rate, 1.0)], dtype=np.float32)

    def approach_rate(self, p, p_goal):
        target = p_goal * (1.0 + self.overshoot)
        return max(min((target - p) / self.tau, (target - p) / self.cfg.dt), 0.0)


class TiltSchedulePolicy:
    """Lower the tilt, load along the restabilizing path, raise the tilt (module docstring).

    ``margin`` [rad] below ``alpha_max(q)``; ``lag`` [lbar] of the loading phase;
    ``raise_rate`` the tilt rate of the return as a fraction of ``max_tilt_rate``.
    """

    def __init__(self, env, margin: float = math.radians(3.0), lag: float = 0.02,
                 raise_rate: float = 0.2):
        """``lag`` 0.02: the Tilt episode is longer (lower, load, raise) than Restabilize's."""
        self.cfg = cfg = _config(env)
        self.alpha_low = max(cfg.alpha_max - margin, cfg.tilt_lo)
        self.ramp = OracleRampPolicy(env, lag=lag)
        self.raise_rate = float(raise_rate)

    def __call__(self, obs):
        cfg = self.cfg
        o = _raw(cfg, obs)
        p, alpha, omega2 = o[0], o[2], o[12]
        alpha0, p_goal = o[13], o[14]
        tol = 1e-6
        load = 0.0
        if p < p_goal * (1.0 + 0.5 * self.ramp.overshoot):
            if alpha > self.alpha_low + tol:
                tilt = -min(1.0, (alpha - self.alpha_low) / (cfg.max_tilt_rate * cfg.dt))
            else:
                tilt = 0.0
                r = min(self.ramp.rate(p, self.alpha_low, omega2, p_goal),
                        self.ramp.approach_rate(p, p_goal))
                load = min(r / cfg.max_load_rate, 1.0)
        else:
            gap = alpha0 - alpha
            tilt = min(self.raise_rate, max(gap, 0.0) / (cfg.max_tilt_rate * cfg.dt))
        if cfg.action_dim == 2:
            return np.array([load, tilt], dtype=np.float32)
        return np.array([tilt], dtype=np.float32)


class TrackOpenLoopPolicy:
    """The oracle's open-loop schedule for Track (module docstring)."""

    def __init__(self, env):
        self.cfg = _config(env)
        self._alpha = None

    def __call__(self, obs):
        cfg = self.cfg
        o = _raw(cfg, obs)
        p, alpha, u_next = o[0], o[2], o[14]
        if self._alpha != alpha:
            self._alpha = alpha
            self._theta_end = kernels.low_branch_extent(alpha, cfg.k_hat)[0]
        p_target = kernels.open_loop_load(u_next, alpha, cfg.k_hat, self._theta_end)
        a = (p_target - p) / (cfg.max_load_rate * cfg.dt)
        return np.array([min(max(a, -1.0), 1.0)], dtype=np.float32)


def scripted_policy(env, kind: str = "oracle", **kwargs):
    """``kind="oracle"``: the oracle-informed policy of the env's task; ``"ramp"``: a
    constant ramp (``load``, ``tilt`` as keyword arguments)."""
    from dynamics.validation import check_choice

    check_choice("kind", kind, ("oracle", "ramp"))
    task = _config(env).task
    if kind == "ramp":
        return ConstantRampPolicy(env, **kwargs)
    if task == "restabilize":
        return OracleRampPolicy(env, **kwargs)
    if task == "tilt":
        return TiltSchedulePolicy(env, **kwargs)
    return TrackOpenLoopPolicy(env, **kwargs)
