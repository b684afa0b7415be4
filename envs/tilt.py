"""RodSleeve/Tilt-v0: restabilize a rod whose tilt is beyond alpha_max, by steering the tilt."""

from __future__ import annotations

from .base import RodSleeveEnv, argument_table
from .tasks import TASKS
from .restabilize import _COMMON_OBS

__all__ = ["TiltEnv"]


class TiltEnv(RodSleeveEnv):
    __doc__ = """Steer the tilt (and the load) to restabilize a rod that cannot at its own tilt.

    ## Description
    The scene of Restabilize, but the working tilt ``alpha_0`` is above ``alpha_max(q)``: at
    any fixed tilt there, a monotone load drives the rod along the lower branch to a snap or
    to ejection, and the straight, nearly inserted equilibrium at high load (which exists and
    is stable) is out of reach. Physically possible, and the point of the task: lower the
    tilt below ``alpha_max`` (through the fold of the restabilization map), load the rod
    onto its restabilized branch, then return the tilt to ``alpha_0`` at high load, where
    the straight branch continues stably. The tilt stays in ``tilt_range`` and changes at
    most at ``max_tilt_rate``. The sleeve frame is not accelerated: a tilt change only turns
    the load.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: ``[load rate / max_load_rate, tilt rate / max_tilt_rate]``;
    with ``control_load=False``, ``Box(-1, 1, (1,))``: the tilt rate only, while the load
    ramps at ``p_goal / load_ramp_time``. Clipped to [-1, 1]; a wrong shape, a non-numeric or
    a non-finite action raises ``ValueError``.

    ## Observation Space
    ``Box(float32, (16,))``, bounded:
    {_COMMON_OBS}
    13: target tilt ``alpha_0`` [rad] (scale 0.5); 14: ``p_goal`` at ``alpha_0`` [1] (1); 15:
    progress of the settling hold [1] (1). The tilt rate's scale is the power of two nearest
    ``max_tilt_rate`` (0.125).

    ## Rewards
    As Restabilize plus ``tilt = -w_tilt (|alpha' - alpha_0| - |alpha - alpha_0|) / span``
    (potential-based, ``span`` the width of ``tilt_range``; it sums to zero over an excursion
    that returns), ``H = reward_horizon`` = 100 T0, the action penalty over both actions
    (``|a|^2 / 2``). Defaults: time 1, progress 1, deviation 1, action 0.1, tilt 1, success
    5, failure 5. Bound: a success returns at least 2.9, any other episode at most 1
    (``spec.reward_threshold``), a failure at most -4.

    ## Starting State
    The straight, unloaded rod at rest at ``alpha_0`` (``alpha`` or drawn from ``alpha_range``).

    ## Episode End
    ### Termination
    - success: for ``hold_time`` without interruption, ``|alpha - alpha_0| <= tilt_tol``,
      ``p >= p_goal(alpha_0)``, ``|u2| <= straight_tol`` and the settling test of
      Restabilize: the rod is restabilized *at its working tilt*.
    - failures as in Restabilize (``jumped`` includes the quasi-static reference snapping when
      the tilt is raised too early, at a load where its branch folds).
    ### Truncation
    At ``max_episode_steps`` (registration: 2000 steps = 100 T0); outcome ``truncated``.

    ## Arguments
    {_ARGUMENTS}

    ``alpha_range`` (the working tilts drawn per episode) must lie in (alpha_max(q),
    tilt_range[1]] and have a goal; reset option ``alpha`` likewise.

    ## Version History
    - v0: first version; issue 12 (same id): see :class:`envs.restabilize.RestabilizeEnv`.
    """.replace("{_COMMON_OBS}", _COMMON_OBS).replace("{_ARGUMENTS}",
                                                      argument_table("tilt").lstrip())

    task = "tilt"
    #: The task's settings (Gymnasium's ``spec`` is the registration's ``EnvSpec``).
    task_spec = TASKS["tilt"]
