"""RodSleeve/Tilt-v0: restabilize a rod whose tilt is beyond alpha_max, by steering the tilt."""

from __future__ import annotations

from .base import RodSleeveEnv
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
    ramps at ``p_goal / load_ramp_time``. Clipped to [-1, 1]; NaN raises ``ValueError``.

    ## Observation Space
    ``Box(float32, (16,))``, bounded:
    {_COMMON_OBS}
    13: target tilt ``alpha_0`` [rad]; 14: ``p_goal`` at ``alpha_0`` [1]; 15: progress of the
    settling hold [1].

    ## Rewards
    As Restabilize plus ``tilt = -w_tilt (|alpha' - alpha_0| - |alpha - alpha_0|) / span``
    (potential-based, ``span`` the width of ``tilt_range``; it sums to zero over an excursion
    that returns). Defaults: time 1, progress 10, deviation 10, action 0.01, tilt 10,
    success 10, failure 10.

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
    At ``max_episode_steps`` (registration: 2000 steps = 100 T0).

    ## Arguments
    As Restabilize, and:

    ==================  ==================  =============================================
    alpha               alpha_max + 3 deg   working tilt ``alpha_0`` [rad], > alpha_max(q)
    tilt_range          (alpha_0 - 10 deg,  the tilt's range [rad]; its low end must be
                        alpha_0)            below alpha_max(q) (checked: else infeasible)
    max_tilt_rate       10 deg/T0           tilt rate at ``a = 1`` [rad/T0]
    tilt_tol            0.5 deg             tilt tolerance of success [rad]
    control_load        True                the agent also sets the load rate
    load_ramp_time      20                  with control_load=False: the load ramp [T0]
    ==================  ==================  =============================================

    ## Version History
    - v0: first version.
    """.replace("{_COMMON_OBS}", _COMMON_OBS)

    task = "tilt"
