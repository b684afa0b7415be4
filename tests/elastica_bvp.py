"""An independent solver for the equilibrium elastica with a moving boundary (tests only).

Shooting from the sleeve exit: the unknowns are the exit position ``l`` and the exit
curvature ``kappa0``; ``theta'' = -lambda^2 sin(theta + alpha)``, ``x' = cos theta``,
``y' = sin theta`` are integrated by scipy's DOP853 to ``s = 1``, and the two conditions are
``theta'(1) = 0`` (no moment at the tip) and ``k l + kappa0^2 / 2 = P cos(alpha)`` (axial
balance at the exit with the configurational force, paper Eq. sys:equilibrium-bcnd).
Units: ``B = lbar = 1``, ``k_hat = 27 pi^2 q / 16``, ``P_hat = p k_hat``.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root


def _rhs(s, z, lam2, alpha):
    th, dth, x, y = z
    return [dth, -lam2 * math.sin(th + alpha), math.cos(th), math.sin(th)]


def integrate(q, alpha, p, l, kappa0, s_eval=None):
    k_hat = 27 * math.pi**2 * q / 16
    lam2 = p * k_hat
    return solve_ivp(_rhs, (l, 1.0), [0.0, kappa0, 0.0, 0.0], method="DOP853", rtol=1e-13,
                     atol=1e-14, args=(lam2, alpha), t_eval=s_eval, dense_output=s_eval is None)


def solve(q, alpha, p, l_guess, kappa_guess):
    """Solve the BVP from a guess; returns ``(l, kappa0, sol)`` with ``sol.sol`` dense output."""
    k_hat = 27 * math.pi**2 * q / 16

    def residual(z):
        l, kappa0 = z
        sol = integrate(q, alpha, p, l, kappa0)
        end = sol.y[:, -1]
        return [end[1], k_hat * l + 0.5 * kappa0**2 - p * k_hat * math.cos(alpha)]

    r = root(residual, [l_guess, kappa_guess], method="hybr", options={"xtol": 1e-14})
    l, kappa0 = r.x
    # hybr may stop with "xtol too small" at round-off: judge by the residual itself
    res = np.max(np.abs(residual(r.x)))
    if res > 1e-10 * max(1.0, k_hat * p):
        raise RuntimeError(f"BVP shooting did not converge (residual {res:.2e}): {r.message}")
    return l, kappa0, integrate(q, alpha, p, l, kappa0)
