"""RodSleeve/Track-v0: the rod as a soft actuator tracking a tip-deflection reference."""

from __future__ import annotations

from .base import RodSleeveEnv
from .restabilize import _COMMON_OBS

__all__ = ["TrackEnv"]


class TrackEnv(RodSleeveEnv):
    __doc__ = """Track a cyclic reference of the tip deflection by ramping the load up and down.

    ## Description
    The "cyclic soft mechanism" of the paper's abstract: on the rising part of the loading
    path the quasi-static tip deflection ``u2_eq(p)`` grows monotonically with the load, so
    the load is an actuator for the deflection. The reference is
    ``u_ref(t) = A (1 - cos(2 pi t / T_ref)) / 2`` with ``A = reference_amplitude * u2_max``
    (``u2_max`` the largest deflection of that rising part). The oracle gives the open-loop
    schedule ``p(t) = u2_eq^{-1}(u_ref(t))`` (:func:`envs.policies.TrackOpenLoopPolicy`): exact
    for slow references; for references as fast as the rod's own periods the dynamics lag
    and ring, and feedback or anticipation is needed.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``: load rate ``a * max_load_rate`` [1/T0]; the load stays in
    ``[0, p_max]``.

    ## Observation Space
    ``Box(float32, (16,))``, bounded:
    {_COMMON_OBS}
    13: ``u_ref(t)`` [lbar]; 14: ``u_ref(t + dt)`` [lbar]; 15: ``d u_ref / dt`` [lbar/T0].

    ## Rewards
    ``r = tracking + action + failure``: ``tracking = -w_tracking |u2 - u_ref| / A dt``,
    ``action = -w_action a^2 dt``, ``failure = -w_failure``. Defaults: tracking 1,
    action 0.01, failure 10. ``info["tracking_error"]`` is the running mean of
    ``|u2 - u_ref| / A`` (the score: 0 is perfect).

    ## Starting State
    Straight, unloaded, at rest (``u_ref(0) = 0``).

    ## Episode End
    ### Termination
    Failures only (as Restabilize: ejected, jumped, fully inserted, diverged, quasistatic
    invalid).
    ### Truncation
    At ``max_episode_steps`` (registration: 800 steps = 40 T0).

    ## Arguments
    As Restabilize (``alpha <= alpha_max(q)``), and ``reference_period`` (20 T0; a number or
    a range to draw from) and ``reference_amplitude`` (0.6, fraction of ``u2_max``; a number
    or a range). Reset options: ``alpha``, ``reference_period``, ``reference_amplitude``,
    ``damping``.

    ## Version History
    - v0: first version.
    """.replace("{_COMMON_OBS}", _COMMON_OBS)

    task = "track"
