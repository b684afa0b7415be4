"""The oracle's tables an environment reads at every step (built once per scene, cached).

On a uniform grid of tilts ``alpha_i`` (one point for the fixed-tilt tasks) and loads ``p_j``,
the first-mode equilibria (:func:`dynamics._closed_form.equilibrium_angles`) give

- ``tab[0, i, j]``: ``omega_1^2 / Omega^2`` (:func:`dynamics.stability.lowest_omega2`) of the
  first stable equilibrium (the smallest tip rotation, the one a load-controlled rod follows
  from the unloaded state until a snap), the stability margin of the quasi-static state;
- ``tab[1, i, j]``: the tip rotation [rad] of the next equilibrium, the unstable one (a
  saddle) that bounds the basin of the first along the tip rotation; ``inf`` where none.

A stability call costs 0.1-0.4 ms, too slow for every env step; the table costs
``n_alpha * n_p`` of them once (about 20 ms for one tilt and 64 loads, 0.2 s for 11 tilts).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from dynamics import _closed_form as cf
from dynamics.params import spring_stiffness_from_q
from dynamics.stability import lowest_omega2

__all__ = ["OracleTable", "oracle_table"]


class OracleTable:
    """``tab`` (2, n_alpha, n_p) float64 and its grid (``alpha0, dalpha, n_alpha, p0, dp, n_p``)."""

    def __init__(self, tab, alpha0, dalpha, p0, dp):
        self.tab = tab
        self.alpha0 = float(alpha0)
        self.dalpha = float(dalpha)
        self.p0 = float(p0)
        self.dp = float(dp)

    @property
    def grid(self):
        return (self.alpha0, self.dalpha, self.tab.shape[1], self.p0, self.dp, self.tab.shape[2])

    def covers(self, alpha_lo, alpha_hi) -> bool:
        hi = self.alpha0 + self.dalpha * (self.tab.shape[1] - 1)
        return self.alpha0 - 1e-12 <= alpha_lo and alpha_hi <= hi + 1e-12


@lru_cache(maxsize=64)
def _build(q, lhat, alpha_lo, alpha_hi, n_alpha, p_max, n_p):
    k = spring_stiffness_from_q(q)
    alphas = np.linspace(alpha_lo, alpha_hi, n_alpha) if n_alpha > 1 else np.array([alpha_lo])
    ps = np.linspace(0.0, p_max, n_p)
    tab = np.full((2, n_alpha, n_p), np.inf)
    grid = cf.theta_grid(0.5 * (alpha_lo + alpha_hi), 400, 40)
    out = np.empty(64)
    axial = k / (1.0 + lhat) / (4.0 * math.pi ** 2)
    for i, a in enumerate(alphas):
        g = cf.theta_grid(a, 400, 40) if n_alpha > 1 else grid
        for j, p in enumerate(ps):
            if p == 0.0:
                # unloaded: the lowest of the clamped-free bending mode and the axial mode
                tab[0, i, j] = min(axial, 1.8751040687119611 ** 4 / (4.0 * math.pi ** 2))
                continue
            n = cf.equilibrium_angles(a, k, p, g, out)
            if n == 0:
                tab[0, i, j] = np.nan
                continue
            th1 = out[0]
            l_eq, u1, u2, kap = cf.tip_state(th1, a, k, p)
            if l_eq > -lhat and 1.0 - l_eq > 1e-6:
                try:
                    tab[0, i, j] = lowest_omega2(q, a, p, l_eq, kap, lhat)
                except (RuntimeError, ValueError):
                    tab[0, i, j] = np.nan
            else:
                tab[0, i, j] = np.nan
            if n >= 2:
                tab[1, i, j] = out[1]
        # fill holes of the margin row with the nearest finite value
        row = tab[0, i]
        bad = ~np.isfinite(row)
        if bad.any() and (~bad).any():
            idx = np.where(~bad)[0]
            row[bad] = row[idx[np.abs(idx[:, None] - np.where(bad)[0][None, :]).argmin(0)]]
    da = (alpha_hi - alpha_lo) / (n_alpha - 1) if n_alpha > 1 else 1.0
    tab.setflags(write=False)
    return OracleTable(tab, alpha_lo, da, 0.0, p_max / (n_p - 1))


def oracle_table(q: float, lhat: float, alpha_lo: float, alpha_hi: float, p_max: float,
                 *, n_p: int = 64, alpha_step: float = math.radians(1.0)) -> OracleTable:
    """The cached table for tilts in ``[alpha_lo, alpha_hi]`` [rad] and loads in ``[0, p_max]``."""
    if alpha_hi - alpha_lo < 1e-12:
        n_alpha = 1
    else:
        n_alpha = max(2, int(math.ceil((alpha_hi - alpha_lo) / alpha_step)) + 1)
    r = lambda x: round(float(x), 12)  # noqa: E731
    return _build(r(q), r(lhat), r(alpha_lo), r(alpha_hi), n_alpha, r(p_max), int(n_p))
