"""Spatial error control of the env's modal model: the number of modes ``N`` chosen a
posteriori for the configuration in front of it (issue 11).

``model="modal"`` with ``n_modes=None`` (the default) and the error control on
(``time_tol > 0``) takes the smallest ``N`` in :data:`CANDIDATE_MODES` whose probe runs
differ from those at ``N + 2`` by at most ``MODAL_SHARE * modes_tol`` [lbar] in the exit
coordinate ``l_in`` and the tip position ``(u1, u2)``, at every env step both runs share:
``g(N) = max_t max(|l_in^N - l_in^(N+2)|, |tip^N - tip^(N+2)|)``, the a posteriori estimate
of ``N``'s modal truncation error (the difference to a richer model; the modal error falls
by 2-10x per two modes where it matters, so ``g`` is within 2x of the truncation error
itself, hence the share 1/2). If no candidate passes, :data:`MAX_MODES`. Two runs whose
episodes end differently (another outcome, or another step) have not converged: ``g = inf``.

The probe runs are the env itself, as the user configured it (every argument but the model's
accuracy, the action delay and the observation noise, which do not change open-loop
dynamics), stepped by open-loop action sequences that excite the rod as hard as the action
space allows: full rate from the start (every action entry +1: the fastest load (and tilt)
ramp, the step-like excitation), and pulses of full rate for 4 control steps in every 34
(a bang-bang schedule that rings the axial mode up, on which N = 4 is 5 % off in the
restabilization time), each from the first ``PROBE_SCENES`` seeded resets (the user's own
draws of tilt, damping and the other randomized scene parameters), for up to
``PROBE_TIME`` [T0]. Uniformly random actions are not a probe: near a buckled or unstable
state they amplify any difference (a 1e-8 change of the model grows to 0.4 lbar in 20 T0 on
Restabilize), so the gap measures the sensitivity of the motion, not the model's error.

The probe runs at ``time_tol * PROBE_TIME_TOL_FACTOR``, at least ``PROBE_TIME_TOL_FLOOR *
modes_tol``, so that the gap between two ``N`` is the modal part, not the two runs' different
time-stepping errors, and a tiny ``time_tol`` (down to the allowed 1e-12) does not make the
probes take minutes. With ``time_tol = 0``
(the legacy fixed substeps) no choice is made: ``N = FIXED_SUBSTEP_MODES``.

Measured (``python -m envs.spatial``, defaults, ``modes_tol = 1e-3``): Restabilize picks
N = 6 (g(4) = 5.8e-3, g(6) = 7.2e-5), Tilt N = 6 (7.2e-4, 1.4e-5), Track N = 6 (2.2e-3,
4.4e-5); across the documented ranges N = 4 to 8. The choice costs 0.1-3 s once per
configuration and process (cached by :func:`choose_modes`).
"""

from __future__ import annotations

import functools
import json
import math
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["CANDIDATE_MODES", "MAX_MODES", "MODAL_SHARE", "PROBE_SCENES", "PROBE_TIME",
           "PROBE_TIME_TOL_FACTOR", "PROBE_TIME_TOL_FLOOR", "FIXED_SUBSTEP_MODES", "ModesChoice", "choose_modes",
           "probe_actions", "probe_positions", "position_gap"]

#: The candidates of N, tried from the cheapest; each is checked against N + 2.
CANDIDATE_MODES = (4, 6, 8, 10)
#: N when no candidate passes (the reference model's N).
MAX_MODES = 12
#: The share of ``modes_tol`` the gap to N + 2 may take (the rest covers the gap's
#: underestimate of the truncation error itself).
MODAL_SHARE = 0.5
#: The seeded resets (seeds 0 .. PROBE_SCENES - 1) each probe starts from.
PROBE_SCENES = 2
#: The longest probe [T0].
PROBE_TIME = 10.0
#: The probe's ``time_tol`` as a fraction of the env's.
PROBE_TIME_TOL_FACTOR = 0.3
#: The probe's ``time_tol`` is at least this fraction of ``modes_tol`` [lbar/T0 per lbar].
PROBE_TIME_TOL_FLOOR = 0.01
#: N of the fixed-substep route (``time_tol = 0``), the env's default before issue 11.
FIXED_SUBSTEP_MODES = 4
#: Pulses: full rate for PULSE_ON steps in every PULSE_PERIOD.
PULSE_ON = 4
PULSE_PERIOD = 34
#: Arguments that do not change the open-loop dynamics, left out of the probe (and its key).
_NOT_DYNAMIC = ("model", "n_modes", "modes_tol", "time_tol", "action_delay",
                "observation_noise", "reward_weights", "render_mode")


@dataclass(frozen=True)
class ModesChoice:
    """The chosen ``n_modes``; ``error_estimate``: its gap ``g(N)`` [lbar] (``nan`` when no
    choice was made); ``gaps``: ``((N, g(N)), ...)`` for every candidate tried; ``wall``:
    seconds the probes took."""

    n_modes: int
    error_estimate: float
    gaps: tuple
    wall: float
    source: str


def probe_actions(kind: str, n_steps: int, action_dim: int) -> np.ndarray:
    """``(n_steps, action_dim)`` open-loop actions: ``"full"`` (all +1) or ``"pulse"``."""
    if kind == "full":
        return np.ones((n_steps, action_dim))
    if kind == "pulse":
        a = np.zeros((n_steps, action_dim))
        a[(np.arange(n_steps) % PULSE_PERIOD) < PULSE_ON] = 1.0
        return a
    raise ValueError(f"probe kind = {kind!r} is not allowed; allowed: 'full' or 'pulse'")


def probe_positions(task: str, kwargs: dict, n_modes: int, time_tol: float):
    """Run the probes at ``n_modes``: ``(positions, end_step, outcome)`` with ``positions``
    ``(steps, B, 3)`` the exit coordinate and the tip ``(l_in, u1, u2)`` [lbar] of each probe
    rod after each env step (NaN from the step on which its episode ended), ``end_step`` (B,) the step on
    which it ended (-1: ran to the end) and ``outcome`` (B,) its outcome code."""
    from .vector import RestabilizeVectorEnv, TiltVectorEnv, TrackVectorEnv

    cls = {"restabilize": RestabilizeVectorEnv, "tilt": TiltVectorEnv,
           "track": TrackVectorEnv}[task]
    kinds = ("full", "pulse")
    B = len(kinds) * PROBE_SCENES
    env = cls(num_envs=B, model="modal", n_modes=n_modes, time_tol=time_tol, **kwargs)
    cfg = env.config
    n_steps = max(1, int(round(PROBE_TIME / cfg.dt)))
    dim = env.single_action_space.shape[0]
    actions = np.stack([probe_actions(k, n_steps, dim) for k in kinds
                        for _ in range(PROBE_SCENES)], axis=1).astype(np.float32)
    env.reset(seed=list(range(PROBE_SCENES)) * len(kinds))
    pos = np.full((n_steps, B, 3), np.nan)
    end = np.full(B, -1)
    outcome = np.zeros(B, dtype=int)
    alive = np.ones(B, dtype=bool)
    for i in range(n_steps):
        _, _, terminated, truncated, info = env.step(actions[i])
        pos[i, alive, 0] = info["l_in"][alive]
        pos[i, alive, 1] = info["u1"][alive]
        pos[i, alive, 2] = info["u2"][alive]
        done = (terminated | truncated) & alive
        end[done] = i
        outcome[done] = info["outcome"][done]
        # an event (ejection, full insertion) stops the rod inside the step, at a time that
        # depends on the substeps: the last row of an ended episode is not compared
        pos[i, done] = np.nan
        alive &= ~done
        if not alive.any():
            break
    env.close()
    return pos, end, outcome


def position_gap(a, b) -> float:
    """``g``: the largest difference [lbar] of the exit coordinate and the tip position of
    two probe results (:func:`probe_positions`) over the steps both ran; ``inf`` when a probe
    episode ended differently (another step or another outcome)."""
    pos_a, end_a, out_a = a
    pos_b, end_b, out_b = b
    if not (np.array_equal(end_a, end_b) and np.array_equal(out_a, out_b)):
        return math.inf
    d_exit = np.abs(pos_a[..., 0] - pos_b[..., 0])
    d_tip = np.hypot(pos_a[..., 1] - pos_b[..., 1], pos_a[..., 2] - pos_b[..., 2])
    both = np.isfinite(d_exit) & np.isfinite(d_tip)
    if not both.any():
        return math.inf
    return float(max(d_exit[both].max(), d_tip[both].max()))


def choose_modes(task: str, kwargs: dict, modes_tol: float, time_tol: float) -> ModesChoice:
    """The spatial error control (module docstring): ``N`` for ``task`` configured by
    ``kwargs`` (the env's constructor arguments), ``modes_tol`` [lbar], ``time_tol``
    [lbar/T0]. Deterministic, and cached per process for each configuration."""
    if time_tol == 0.0:
        return ModesChoice(FIXED_SUBSTEP_MODES, math.nan, (), 0.0, "fixed substeps")
    key = json.dumps({k: _plain(v) for k, v in sorted(kwargs.items())
                      if k not in _NOT_DYNAMIC}, sort_keys=True)
    return _choose_cached(task, key, float(modes_tol), float(time_tol))


def _plain(v):
    if isinstance(v, (np.ndarray, tuple, list)):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in sorted(v.items())}
    return v


@functools.lru_cache(maxsize=256)
def _choose_cached(task, key, modes_tol, time_tol):
    kwargs = json.loads(key)
    # the probes' own time error (over 10 T0, at most a few probe_tol per T0) stays well
    # inside the budget; the floor keeps a tiny time_tol from making the probes hang
    probe_tol = max(time_tol * PROBE_TIME_TOL_FACTOR, PROBE_TIME_TOL_FLOOR * modes_tol)
    t0 = time.perf_counter()
    budget = MODAL_SHARE * modes_tol
    gaps = []
    low = probe_positions(task, kwargs, CANDIDATE_MODES[0], probe_tol)
    for N in CANDIDATE_MODES:
        high = probe_positions(task, kwargs, N + 2, probe_tol)
        g = position_gap(low, high)
        gaps.append((N, g))
        if g <= budget:
            return ModesChoice(N, g, tuple(gaps), time.perf_counter() - t0, "probe")
        low = high
    return ModesChoice(MAX_MODES, math.nan, tuple(gaps), time.perf_counter() - t0,
                       "probe: no candidate within modes_tol")


def _main():  # pragma: no cover
    import argparse

    ap = argparse.ArgumentParser(description="The env's spatial error control on the defaults.")
    ap.add_argument("--modes-tol", type=float, default=1e-3)
    ap.add_argument("--time-tol", type=float, default=1e-3)
    args = ap.parse_args()
    for task in ("restabilize", "tilt", "track"):
        c = choose_modes(task, {}, args.modes_tol, args.time_tol)
        gaps = ", ".join(f"g({n}) = {g:.2e}" for n, g in c.gaps)
        print(f"{task}: N = {c.n_modes} ({gaps}; {c.wall:.2f} s)")


if __name__ == "__main__":  # pragma: no cover
    _main()
