"""Gymnasium environments of the rod-sleeve system (issue 4).

Importing this package registers, in the ``RodSleeve`` namespace,

- ``RodSleeve/Restabilize-v0`` (:class:`envs.restabilize.RestabilizeEnv`),
- ``RodSleeve/Tilt-v0`` (:class:`envs.tilt.TiltEnv`),
- ``RodSleeve/Track-v0`` (:class:`envs.track.TrackEnv`),

each with a native vector version (``vector_entry_point``). Usage::

    import gymnasium, envs
    gymnasium.register_envs(envs)
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="quasistatic")
    # or, with no explicit import, through Gymnasium's module:id form:
    env = gymnasium.make("envs:RodSleeve/Restabilize-v0")
    vec = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=64,
                             vectorization_mode="vector_entry_point")

Registration imports nothing heavy: the env classes (numba kernels) load on ``make``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__all__ = ["ENV_IDS", "MAX_EPISODE_STEPS", "REWARD_THRESHOLD"]

#: Registered ids and their time limits [control steps].
MAX_EPISODE_STEPS = {
    "RodSleeve/Restabilize-v0": 1500,
    "RodSleeve/Tilt-v0": 2000,
    "RodSleeve/Track-v0": 800,
}
ENV_IDS = tuple(MAX_EPISODE_STEPS)
#: ``spec.reward_threshold`` of the tasks with a success test: with the default weights a
#: return above it is a success, and every success returns more (docs/envs.md, "Reward
#: bound"; tested against :func:`envs.base.reward_bounds`). Track has no success: None.
REWARD_THRESHOLD = {
    "RodSleeve/Restabilize-v0": 1.0,
    "RodSleeve/Tilt-v0": 1.0,
    "RodSleeve/Track-v0": None,
}

_ENTRY = {
    "RodSleeve/Restabilize-v0": ("envs.restabilize:RestabilizeEnv",
                                 "envs.vector:RestabilizeVectorEnv"),
    "RodSleeve/Tilt-v0": ("envs.tilt:TiltEnv", "envs.vector:TiltVectorEnv"),
    "RodSleeve/Track-v0": ("envs.track:TrackEnv", "envs.vector:TrackVectorEnv"),
}

for _id, (_ep, _vep) in _ENTRY.items():
    if _id not in registry:
        register(id=_id, entry_point=_ep, vector_entry_point=_vep,
                 max_episode_steps=MAX_EPISODE_STEPS[_id],
                 reward_threshold=REWARD_THRESHOLD[_id])
