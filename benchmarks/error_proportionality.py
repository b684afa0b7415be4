"""Tolerance proportionality of the error-controlled env integrator on the scene kinds (issue 11).

    python -m benchmarks.error_proportionality

For each scene kind (N = 4, dt = 0.05, from rest) the exit/tip error over ``tol`` at
tol = 1e-2, 1e-3, 1e-4 against the same model at tol 1e-9, with the accepted substeps and the
rejected pairs per env step. ``tests/test_error_control.py`` asserts the error <= 3 tol on the
same scenes (:data:`SCENES`, :func:`rollout_positions`, :func:`position_gap`); this prints the
table of docs/dynamics.md section 8.
"""

from __future__ import annotations

import math

import numpy as np

A20 = math.radians(20.0)
#: alpha_max(q = 0.3) [rad]
ALPHA_MAX_03 = math.radians(26.79)


def load_ramp(p_final, ramp_time, t_end, dt=0.05):
    """``p`` at the env-step grid: a linear ramp to ``p_final`` over ``ramp_time`` [T0] (a step
    at t = 0+ when ``ramp_time`` is 0), held to ``t_end``."""
    t = np.arange(int(round(t_end / dt)) + 1) * dt
    if ramp_time > 0:
        return p_final * np.minimum(t / ramp_time, 1.0)
    return np.full(t.size, p_final)


#: scene kinds: name -> (q, alpha [rad], lhat, c, p at the env steps, t_end [T0])
SCENES = {
    "step_at_rest": (0.3, A20, 0.5, 0.0, load_ramp(0.3, 0.0, 2.0), 2.0),
    "step_heavy_damping_short_inside": (0.5, math.radians(10.0), 0.05, 0.5,
                                        load_ramp(0.3, 0.0, 2.0), 2.0),
    "ramp_to_0.98_insertion_then_ring": (0.3, A20, 0.5, 0.0,
                                         load_ramp(0.98 / math.cos(A20), 3.0, 4.0), 4.0),
    "ramp_at_0.98_alpha_max_long_inside": (0.3, 0.98 * ALPHA_MAX_03, 2.0, 0.0,
                                           load_ramp(0.9, 3.0, 4.0), 4.0),
    "ejecting": (0.5, math.radians(10.0), 0.05, 0.5, load_ramp(0.5, 0.0, 4.0), 4.0),
}


def rollout_positions(N, prm, p, alpha, dt, t_end, **settings):
    """Positions ``(l_in, x_tip, y_tip)`` [lbar] at every env step of a rollout from rest, the
    final status and the per-step diagnostics (``info`` rows of
    :func:`dynamics.integrators.rollout_diagnostics`). ``p``, ``alpha``: controls at the env
    steps; ``settings``: :func:`dynamics.model.make_model` keywords."""
    from dynamics import integrators as ig
    from dynamics import model as m

    mod = m.make_model(N, **settings)
    K = int(round(t_end / dt))
    st = np.zeros(m.state_size(N))
    work = m.make_work(mod)
    ctrl = np.ascontiguousarray(np.column_stack([p[:K], p[1:K + 1], alpha[:K], alpha[1:K + 1]]))
    S = np.zeros((K + 1, st.size))
    info = np.zeros((K, 8))
    status, k = ig.rollout_diagnostics(st, ctrl, prm, dt, mod, work, S, info)
    pos = np.empty((k + 1, 3))
    tip = np.empty(2)
    for i in range(k + 1):
        m.tip_position(S[i], mod, work, tip)
        pos[i] = (S[i, 0], tip[0], tip[1])
    return pos, int(status), info[:k]


def position_gap(a, b, event=False):
    """Largest exit/tip distance [lbar] over the common env steps (an event's last row is the
    state where the event happened, at a time inside the step that depends on the substeps:
    left out)."""
    k = min(len(a), len(b)) - (1 if (len(a) != len(b) or event) else 0)
    return max(np.abs(a[:k, 0] - b[:k, 0]).max(), np.hypot(*(a[:k, 1:] - b[:k, 1:]).T).max())


def proportionality_table(tols=(1e-2, 1e-3, 1e-4), N=4, dt=0.05):
    """Rows ``(scene, tol, error / tol, substeps per env step, rejected pairs per env step)``."""
    from dynamics import model as m

    rows = []
    for name, (q, a, lh, c, p, T) in SCENES.items():
        prm = m.make_params(q, lh, c)
        alpha = np.full(p.size, a)
        ref, s_ref, _ = rollout_positions(N, prm, p, alpha, dt, T, time_tol=1e-9)
        for tol in tols:
            pos, s, info = rollout_positions(N, prm, p, alpha, dt, T, time_tol=tol)
            err = position_gap(pos, ref, event=s_ref != 0)
            rows.append((name, tol, err / tol, float(info[:, 1].mean()), float(info[:, 3].mean())))
    return rows


def main(argv=None):
    print("scene                                tol      error/tol  substeps/step  rejected/step")
    for name, tol, ratio, subs, rej in proportionality_table():
        print(f"{name:36s} {tol:7.0e}   {ratio:8.2f}   {subs:12.1f}   {rej:12.2f}")


if __name__ == "__main__":
    main()
