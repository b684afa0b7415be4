"""RodSleeve/Restabilize-v0: load the rod through its buckled state back to straight, fast."""

from __future__ import annotations

from .base import RodSleeveEnv, argument_table
from .tasks import TASKS

__all__ = ["RestabilizeEnv"]

_COMMON_OBS = """
    Each entry is the raw value (clipped to its raw bound) divided by its scale, a power of
    two (``config.obs_scale``; docs/envs.md), so that the observation is of order one; the
    raw values are in ``info``.

    ===  ==========  ==================================================  =======  =====
    idx  name        meaning                                             unit     scale
    ===  ==========  ==================================================  =======  =====
    0    p           load ``P / (k lbar)``                               1        1
    1    p_rate      load rate over the last step                        1/T0     ~rate
    2    alpha       tilt of the sleeve from the load line               rad      0.5
    3    alpha_rate  tilt rate over the last step                        rad/T0   ~rate
    4    l_in        sleeve-exit coordinate (> 0 inserted)               lbar     1
    5    u1          tip displacement along the sleeve axis              lbar     0.25
    6    u2          tip deflection across the sleeve axis               lbar     0.25
    7    theta_tip   tip rotation                                        rad      1
    8    l_in_rate   ``d l_in / dt``                                     lbar/T0  1
    9    u2_rate     ``d u2 / dt``                                       lbar/T0  2
    10   l_eq        oracle: quasi-static exit coordinate at (p, alpha)  lbar     1
    11   u2_eq       oracle: quasi-static tip deflection at (p, alpha)   lbar     0.25
    12   omega2_1    oracle: lowest ``omega^2`` of the quasi-static rod  Omega^2  0.125
    ===  ==========  ==================================================  =======  =====
"""


class RestabilizeEnv(RodSleeveEnv):
    __doc__ = """Ramp the load so that the tilted rod buckles and then self-restabilizes, fast.

    ## Description
    An elastic rod (bending stiffness ``B``, mass per length ``gamma``) slides in a
    frictionless sleeve tilted by ``alpha`` from the load line, held by an axial spring
    ``k``; a dead load ``P`` hangs at its free end (Bosi et al., Phys. Rev. E 94, 063005,
    2016). For ``alpha <= alpha_max(q)`` a slowly increasing load first bends the rod and
    then draws it back into the sleeve until it is straight again as ``P -> k lbar /
    cos(alpha)``: asymptotic self-restabilization. The agent sets the load rate. Ramping
    fast excites vibrations (the axial spring-mass mode decays slowly) and, faster still,
    throws the rod over the saddle of its quasi-static branch onto the far, ejecting branch;
    ramping slowly is safe but slow. The goal: reach the straight, settled rod as fast as
    possible.

    Units: lengths in ``lbar``, time in ``T0 = lbar^2 sqrt(gamma/B)``, loads ``p = P/(k lbar)``,
    angles in radians.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``: the load rate ``dp/dt = a * max_load_rate`` [1/T0] over the
    next control step (values outside [-1, 1] are clipped; a wrong shape, a non-numeric or a
    non-finite action raises ``ValueError``). The load stays in ``[0, p_max]``,
    ``p_max = p_goal + load_margin (1/cos(alpha) - p_goal)``. With ``action_delay = d`` the
    action takes effect ``d`` steps later.

    ## Observation Space
    ``Box(float32, (16,))``, bounded:
    {_COMMON_OBS}
    13: ``p_goal`` [1] (scale 1); 14: progress of the settling hold ``hold / hold_time`` [1]
    (1); 15: time since reset [T0] (the power of two nearest ``reward_horizon``: 64). With
    ``model="quasistatic"`` the rates are finite differences over the step and ``l_in, u1,
    u2, theta_tip`` are the quasi-static ones. ``observation_noise`` adds seeded Gaussian
    noise (observation units).

    ## Rewards
    ``r = r_time + r_progress + r_deviation + r_action + r_success + r_failure`` per step of
    length ``dt``, each term in ``info`` as ``reward_<name>``; ``H = reward_horizon`` (75 T0)
    and every accumulating penalty capped so that its episode total is at most its weight:

    - ``time = -w_time dt / H``;
    - ``progress = w_progress [min(p', p_goal) - min(p, p_goal)] / p_goal`` (potential-based);
    - ``deviation = -w_deviation min(D / deviation_scale, 1) dt / H``,
      ``D = |l_in - l_eq| + |u2 - u2_eq|`` (dynamic models: vibration about the oracle's
      quasi-static state), or the quasistatic model's validity estimate ``delta`` (below);
    - ``action = -w_action a^2 dt / H``;
    - ``success = +w_success`` on the step that completes the settling hold;
    - ``failure = -w_failure`` on a failing step.

    Weights (``reward_weights`` keys, defaults): time 1, progress 1, deviation 1, action 0.1,
    success 5, failure 5. Bound (any action sequence): a success returns at least
    ``w_success + w_progress - w_time - w_deviation - w_action`` (3.9), any other episode at
    most ``w_progress`` (1, ``spec.reward_threshold``), a failure at most -4.

    ## Starting State
    The straight, unloaded rod at rest, ``l_in = 0``, at tilt ``alpha`` (or drawn from
    ``alpha_range`` / the ``alpha`` reset option).

    ## Episode End
    ### Termination
    - success: for ``hold_time`` [T0] without interruption (default half the axial period
      ``pi sqrt((lbar + lhat) gamma / k)``), ``p >= p_goal``, ``|u2| <= straight_tol`` and
      ``|l_in - l_eq| <= settle_tol``, ``|u2 - u2_eq| <= settle_tol`` (quasistatic:
      ``delta <= settle_tol``). ``p_goal`` is the oracle's load on the restabilized branch
      at which the quasi-static tip deflection is ``straight_tol``. ``info["restabilize_time"]``
      is the time the hold began (-1 until success).
    - failure ``ejected``: the rod leaves the sleeve (``l_in <= -lhat``);
    - failure ``jumped``: the quasi-static reference snaps at a fold, or (dynamic models) the
      tip rotation stays beyond the saddle's, ``tab[1]`` of :mod:`envs.oracle_tables`, for
      ``jump_dwell`` [T0];
    - failure ``fully_inserted``: the outside length falls to ``0.01 lbar`` (an overshoot);
    - failure ``diverged``: the model diverged or its implicit solve failed;
    - failure ``quasistatic_invalid`` (quasistatic only): the validity estimate
      ``delta = |d u_eq/dt| / omega_1`` [lbar] (the lag of a linear oscillator of the
      current lowest frequency behind a static response moving at the current rate) exceeds
      ``validity_tol``: the quasistatic model cannot represent such a fast ramp. This is what
      makes full throttle fail in the quasistatic fidelity, which has no vibration
      (``model="auto"`` runs the dynamic model instead).
    ### Truncation
    At ``max_episode_steps`` (registration: 1500 steps = 75 T0 at the default ``dt``); that
    step reports ``info["outcome"] == "truncated"``.

    ## Arguments
    {_ARGUMENTS}

    Reset options: ``alpha`` (a tilt or a range in the usable tilts), ``damping`` (a number
    or a range). Unknown and other tasks' keywords raise ``ValueError``; so does a
    configuration whose tilts leave the usable set (``envs.base.usable_tilts``).

    ## Version History
    - v0: first version; issue 12 (same id): the drawn tilt held for the episode, scenes
      validated at construction, bounded rewards that rank outcomes, scaled observations,
      ``model="auto"`` adaptive, ``action_delay``, ``observation_noise``, outcome
      ``truncated``.
    """.replace("{_COMMON_OBS}", _COMMON_OBS).replace("{_ARGUMENTS}",
                                                      argument_table("restabilize").lstrip())

    task = "restabilize"
    #: The task's settings (Gymnasium's ``spec`` is the registration's ``EnvSpec``).
    task_spec = TASKS["restabilize"]
