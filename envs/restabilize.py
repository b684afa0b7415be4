"""RodSleeve/Restabilize-v0: load the rod through its buckled state back to straight, fast."""

from __future__ import annotations

from .base import RodSleeveEnv

__all__ = ["RestabilizeEnv"]

_COMMON_OBS = """
    ===  ==========  ==================================================  ===============
    idx  name        meaning                                             unit
    ===  ==========  ==================================================  ===============
    0    p           load ``P / (k lbar)``                               1
    1    p_rate      load rate over the last step                        1/T0
    2    alpha       tilt of the sleeve from the load line               rad
    3    alpha_rate  tilt rate over the last step                        rad/T0
    4    l_in        sleeve-exit coordinate (> 0 inserted)               lbar
    5    u1          tip displacement along the sleeve axis              lbar
    6    u2          tip deflection across the sleeve axis               lbar
    7    theta_tip   tip rotation                                        rad
    8    l_in_rate   ``d l_in / dt``                                     lbar/T0
    9    u2_rate     ``d u2 / dt``                                       lbar/T0
    10   l_eq        oracle: quasi-static exit coordinate at (p, alpha)  lbar
    11   u2_eq       oracle: quasi-static tip deflection at (p, alpha)   lbar
    12   omega2_1    oracle: lowest ``omega^2`` of the quasi-static rod  Omega^2
    ===  ==========  ==================================================  ===============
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
    next control step (values outside [-1, 1] are clipped; NaN raises ``ValueError``). The
    load stays in ``[0, p_max]``, ``p_max = p_goal + load_margin (1/cos(alpha) - p_goal)``.

    ## Observation Space
    ``Box(float32, (16,))``, bounded (values are clipped to the bounds):
    {_COMMON_OBS}
    13: ``p_goal`` [1]; 14: progress of the settling hold ``hold / hold_time`` [1];
    15: time since reset [T0]. With ``model="quasistatic"`` the rates are finite differences
    over the step and ``l_in, u1, u2, theta_tip`` are the quasi-static ones.

    ## Rewards
    ``r = r_time + r_progress + r_deviation + r_action + r_success + r_failure`` per step of
    length ``dt``, each term in ``info`` as ``reward_<name>``:

    - ``time = -w_time dt``;
    - ``progress = w_progress [min(p', p_goal) - min(p, p_goal)] / p_goal`` (potential-based);
    - ``deviation = -w_deviation D dt``, ``D = |l_in - l_eq| + |u2 - u2_eq|`` (dynamic models:
      vibration about the oracle's quasi-static state), or the quasistatic model's validity
      estimate ``delta`` (below);
    - ``action = -w_action a^2 dt``;
    - ``success = +w_success`` on the step that completes the settling hold;
    - ``failure = -w_failure`` on a failing step.

    Weights (``reward_weights`` keys, defaults): time 1, progress 10, deviation 10,
    action 0.01, success 10, failure 10.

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
      makes full throttle fail in the quasistatic fidelity, which has no vibration.
    ### Truncation
    At ``max_episode_steps`` (registration: 1500 steps = 75 T0 at the default ``dt``).

    ## Arguments
    ==================  ===========  ====================================================
    q                   0.3          stiffness ratio ``16 k lbar^3 / (27 pi^2 B)``, in (0, 1)
    alpha               20 deg       tilt [rad], in ``[1e-4, alpha_max(q)]`` (checked)
    lhat                0.5          inside length ``lhat / lbar`` in [0, 4]
    damping             0.05         viscous damping ``c`` [sqrt(gamma B)/lbar^2]
    dt                  0.05         control step [T0]
    model               "modal"      "quasistatic", "modal", "reference" or "auto"
    n_modes             4            modes of the modal model (1..32)
    tolerance           1e-3         tip error [lbar] that ``model="auto"`` must meet
    max_load_rate       1.0          load rate at ``a = 1`` [1/T0]
    straight_tol        0.01         straightness of success [lbar]
    settle_tol          0.01         vibration of success [lbar]
    hold_time           None         settling hold [T0]; None: half the axial period
    validity_tol        0.05         quasistatic validity bound [lbar]
    jump_dwell          1.0          time beyond the saddle that counts as a jump [T0]
    load_margin         0.25         ``p_max`` as a fraction from ``p_goal`` to full insertion
    alpha_range         None         per-episode tilt range (lo, hi) [rad]
    reward_weights      None         dict overriding the weights above
    render_mode         None         "rgb_array" or "human"
    ==================  ===========  ====================================================

    Reset options: ``alpha`` (a tilt or a range), ``damping`` (a number or a range).

    ## Version History
    - v0: first version.
    """.replace("{_COMMON_OBS}", _COMMON_OBS)

    task = "restabilize"
