"""RodSleeve/Track-v0: the rod as a soft actuator tracking a tip-deflection reference."""

from __future__ import annotations

from .base import RodSleeveEnv, argument_table
from .tasks import TASKS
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
    13: ``u_ref(t)`` [lbar] (scale 0.25); 14: ``u_ref(t + dt)`` [lbar] (0.25); 15:
    ``d u_ref / dt`` [lbar/T0] (0.125).

    ## Rewards
    ``r = tracking + action + failure``: ``tracking = -w_tracking min(|u2 - u_ref| / A, 1)
    dt / H``, ``action = -w_action a^2 dt / H`` (``H = reward_horizon`` = 40 T0, each
    penalty's episode total capped at its weight), ``failure = -w_failure``. Defaults:
    tracking 1, action 0.1, failure 2: a failure (at most -2) returns less than any episode
    that reaches the time limit (at least -1.1). ``info["tracking_error"]`` is the running mean of
    ``|u2 - u_ref| / A`` (the score: 0 is perfect).

    ## Starting State
    Straight, unloaded, at rest (``u_ref(0) = 0``).

    ## Episode End
    ### Termination
    Failures only (as Restabilize: ejected, jumped, fully inserted, diverged, quasistatic
    invalid).
    ### Truncation
    At ``max_episode_steps`` (registration: 800 steps = 40 T0); outcome ``truncated``.

    ## Arguments
    {_ARGUMENTS}

    Reset options: ``alpha``, ``reference_period``, ``reference_amplitude``, ``damping``
    (each a number or a range).

    ## Version History
    - v0: first version; issue 12 (same id): see :class:`envs.restabilize.RestabilizeEnv`.
    """.replace("{_COMMON_OBS}", _COMMON_OBS).replace("{_ARGUMENTS}",
                                                      argument_table("track").lstrip())

    task = "track"
    #: The task's settings (Gymnasium's ``spec`` is the registration's ``EnvSpec``).
    task_spec = TASKS["track"]
