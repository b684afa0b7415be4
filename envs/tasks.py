"""Each task's Python settings in one place (issue 10): one :class:`TaskSpec` per task.

The env layer (:mod:`envs.base`) reads a task's kernel id, default tilt rule, reward weights
and horizon, extra arguments, and the bounds and scales of its last three observations from
here, instead of branching on the task's name; the task classes (:mod:`envs.restabilize`,
:mod:`envs.tilt`, :mod:`envs.track`) expose their spec as ``task_spec``. The compiled per-task
logic is in :mod:`envs._kernels` (dispatched on ``kernel_id``). A fourth task adds a spec here,
its kernel functions there, and a class with its docstring.

Imports only :mod:`envs.arguments` (the rows of the task-specific arguments; no cycle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .arguments import TILT_MAX, TILT_MIN, Argument

__all__ = ["TaskSpec", "TASKS"]


@dataclass(frozen=True)
class TaskSpec:
    """The Python settings of one task.

    ``arguments``: the task's own constructor arguments (:class:`envs.arguments.Argument`
    rows, after the common ones); ``extra_obs_raw_bounds``: the raw bounds of observation
    entries 13-15 (``"p"`` stands for the load bound ``1/cos(alpha_hi)``);
    ``extra_obs_scales``: their scales (``None``: the reward horizon's power of two);
    ``fixed_tilt``: the tilt is held at the drawn one (else
    the agent steers it, Tilt); ``has_success``: a success test and a reward threshold.
    """

    name: str
    kernel_id: int
    reward_weights: dict
    reward_horizon: float  # [T0], the registered time limit at dt = 0.05
    arguments: tuple = ()
    extra_obs_scales: tuple = (1.0, 1.0, 1.0)
    extra_obs_names: tuple = ()
    extra_obs_raw_bounds: tuple = ()
    fixed_tilt: bool = True
    has_success: bool = True

    def extra_obs_bounds(self, p_bound):
        """The raw bounds of entries 13-15 at the load bound ``p_bound``."""
        return [(lo, p_bound if hi == "p" else hi) for lo, hi in self.extra_obs_raw_bounds]


TASKS = {
    "restabilize": TaskSpec(
        name="restabilize", kernel_id=0, reward_horizon=75.0,
        reward_weights=dict(time=1.0, progress=1.0, deviation=1.0, action=0.1, tilt=0.0,
                            tracking=0.0, success=5.0, failure=5.0),
        extra_obs_scales=(1.0, 1.0, None), extra_obs_names=("p_goal", "hold", "time"),
        extra_obs_raw_bounds=((0.0, "p"), (0.0, 1.0), (0.0, 1e4))),
    "tilt": TaskSpec(
        name="tilt", kernel_id=1, reward_horizon=100.0,
        reward_weights=dict(time=1.0, progress=1.0, deviation=1.0, action=0.1, tilt=1.0,
                            tracking=0.0, success=5.0, failure=5.0),
        arguments=(
            Argument("tilt_range", None, "the tilt's range; its low end below alpha_max(q)",
                     kind="pair", none=True, low=TILT_MIN, high=TILT_MAX, unit="rad"),
            Argument("max_tilt_rate", math.radians(10.0), "tilt rate at a = 1", low=0.0,
                     high=10.0, low_open=True, unit="rad/T0"),
            Argument("tilt_tol", math.radians(0.5), "tilt tolerance of success", low=0.0,
                     high=0.2, low_open=True, unit="rad"),
            Argument("control_load", True, "the agent also sets the load rate", kind="bool"),
            Argument("load_ramp_time", 20.0, "with control_load=False: the load ramp",
                     low=0.0, high=1e4, low_open=True, unit="T0")),
        extra_obs_scales=(0.5, 1.0, 1.0), extra_obs_names=("alpha_target", "p_goal", "hold"),
        extra_obs_raw_bounds=((0.0, 0.5 * math.pi), (0.0, "p"), (0.0, 1.0)), fixed_tilt=False),
    "track": TaskSpec(
        name="track", kernel_id=2, reward_horizon=40.0,
        reward_weights=dict(time=0.0, progress=0.0, deviation=0.0, action=0.1, tilt=0.0,
                            tracking=1.0, success=0.0, failure=2.0),
        arguments=(
            Argument("reference_period", 20.0, "period of the reference", kind="pair",
                     low=0.1, high=1e4, unit="T0"),
            Argument("reference_amplitude", 0.6, "reference amplitude / u2_max", kind="pair",
                     low=0.01, high=0.95)),
        extra_obs_scales=(0.25, 0.25, 0.125), extra_obs_names=("u_ref", "u_ref_next",
                                                              "u_ref_rate"),
        extra_obs_raw_bounds=((0.0, 2.0), (0.0, 2.0), (-20.0, 20.0)), has_success=False),
}
