"""Warm start from an optimized open-loop schedule: behaviour cloning before PPO (issue 13).

Why. From a random policy, PPO on the robust Restabilize config finds the careful arrival
(load fast, dip after the buckled peak, reach ``p_goal`` with the rod still) on one seed in
five; the others arrive vibrating and ring down for 50-75 T0 (docs/training.md, "Why robust
seeds fail"). The CEM of :mod:`training.optimize` finds that arrival on the nominal scene in a
few minutes, but as an open-loop schedule it fails on the randomized scenes (tilt 19-21 deg,
damping 0.04-0.06: no schedule of 12 knots succeeds on 16 such scenes within 20 T0). Feedback
is what PPO adds; the schedule is where it starts.

What (:func:`warm_start`, the config's ``warm_start`` entry):

1. The schedule: :func:`training.optimize.optimize` on the nominal scene with the run's seed
   (``knots``, ``population``, ``iterations`` of the entry), or the ``best_actions`` of a saved
   ``rodsleeve optimize --out`` file (``schedule: path``).
2. Demonstrations: the training env itself (its randomized scenes, action delay, noise and
   ``VecNormalize``, whose observation statistics the rollouts update) driven by the schedule,
   each sub-env at its own episode step (then the schedule's tail action), for
   ``demo_steps`` vector steps; the first ``demo_episode_steps`` steps of each episode are
   kept (the hold at the load cap that follows adds nothing).
3. Behaviour cloning: the policy's Gaussian mean is fitted to the demonstrated actions
   (mean squared error, Adam, ``epochs`` passes in minibatches of ``batch_size``, learning rate
   ``bc_learning_rate``) on the observations as the policy sees them (normalized with the
   final statistics). The critic and ``log_std`` are left as configured.

Then PPO trains as usual from that policy. Everything is seeded by the run's seed (torch,
the CEM, the envs), so a run is repeatable on one machine.
"""

from __future__ import annotations

import pathlib
import time

import numpy as np

__all__ = ["WARM_START_KEYS", "check_warm_start", "warm_start"]

#: Keys of the ``warm_start`` entry, with their defaults.
WARM_START_KEYS = {
    "schedule": "optimize",
    "knots": 12,
    "horizon": 2.5,
    "population": 64,
    "iterations": 40,
    "demo_steps": 2000,
    "demo_episode_steps": 200,
    "epochs": 30,
    "batch_size": 256,
    "bc_learning_rate": 1e-3,
}


def check_warm_start(entry) -> dict:
    """The ``warm_start`` entry with defaults filled in; a ``ValueError`` naming the key."""
    from dynamics.validation import check_int, check_real

    if entry is None or entry is False:
        return {}
    if entry is True:
        entry = {}
    if not isinstance(entry, dict):
        raise ValueError(f"warm_start = {entry!r} is not allowed; allowed: true, false or a "
                         f"dict with keys {sorted(WARM_START_KEYS)}")
    bad = sorted(set(entry) - set(WARM_START_KEYS))
    if bad:
        raise ValueError(f"warm_start has the key {bad[0]!r}; allowed: {sorted(WARM_START_KEYS)}")
    out = {**WARM_START_KEYS, **entry}
    sched = out["schedule"]
    if sched != "optimize" and not pathlib.Path(str(sched)).is_file():
        raise ValueError(f"warm_start schedule = {sched!r} is not allowed; allowed: 'optimize' "
                         "or the path of a `rodsleeve optimize --out` file")
    for key, lo, hi in (("knots", 2, 200), ("population", 4, 10_000), ("iterations", 1, 10_000),
                        ("demo_steps", 1, 10**7), ("demo_episode_steps", 1, 10**6),
                        ("epochs", 0, 10_000), ("batch_size", 1, 10**6)):
        out[key] = check_int(f"warm_start {key}", out[key], lo, hi)
    out["horizon"] = check_real("warm_start horizon", out["horizon"], 0.05, 100.0, unit="T0")
    out["bc_learning_rate"] = check_real("warm_start bc_learning_rate", out["bc_learning_rate"],
                                         0.0, 1.0, low_open=True)
    return out


def _schedule(entry: dict, env_id: str, seed: int):
    """``(actions (n,), tail, report)`` of the entry's schedule."""
    from .optimize import OptimizeSpec, load_schedule, optimize

    if entry["schedule"] != "optimize":
        acts, tail, data = load_schedule(entry["schedule"])
        return acts, tail, {"schedule": str(entry["schedule"]), "schedule_time": data.get("time")}

    spec = OptimizeSpec(env_id=env_id, knots=entry["knots"], horizon=entry["horizon"],
                        population=entry["population"], iterations=entry["iterations"],
                        seed=seed, check_model="modal", ramp_rates=2, progress=False)
    res = optimize(spec)
    if not res.success_rate > 0:
        raise RuntimeError(f"warm start: the CEM (seed {seed}) found no restabilizing schedule "
                           "on the nominal scene; give warm_start a saved schedule")
    return (np.asarray(res.best_actions, dtype=float), spec.tail_action,
            {"schedule": "optimize", "schedule_time": res.time, "schedule_wall_s": res.wall_s})


def _demonstrations(venv, actions, tail, n_steps, keep_steps):
    """Raw observations and the schedule's actions over ``n_steps`` vector steps of the SB3
    ``venv`` (under a ``VecNormalize`` its statistics are updated and the raw observations
    are its ``get_original_obs()``)."""

    def raw(obs):
        return venv.get_original_obs() if hasattr(venv, "get_original_obs") else obs

    n = venv.num_envs
    k = np.zeros(n, dtype=np.int64)  # each sub-env's step in its episode
    obs_list, act_list = [], []
    obs = raw(venv.reset())
    for _ in range(n_steps):
        a = np.where(k < actions.size, actions[np.minimum(k, actions.size - 1)], tail)
        keep = k < keep_steps
        obs_list.append(np.asarray(obs)[keep].copy())
        act_list.append(a[keep])
        obs, _, dones, _ = venv.step(a.reshape(n, 1).astype(np.float32))
        obs = raw(obs)
        k = np.where(dones, 0, k + 1)
    return np.concatenate(obs_list), np.concatenate(act_list)


def _clone(model, obs, actions, entry, seed):
    """Fit the policy mean to ``actions`` on ``obs`` (as the policy sees them). Returns the
    final mean squared error."""
    import torch

    policy = model.policy
    gen = torch.Generator().manual_seed(int(seed))
    x = torch.as_tensor(obs, dtype=torch.float32)
    y = torch.as_tensor(actions, dtype=torch.float32).reshape(len(actions), -1)
    # the actor only: its hidden layers and output layer (SB3 ActorCriticPolicy names)
    params = [p for name, p in policy.named_parameters()
              if name.startswith(("mlp_extractor.policy_net.", "action_net."))]
    opt = torch.optim.Adam(params, lr=entry["bc_learning_rate"])
    policy.set_training_mode(True)
    for _ in range(entry["epochs"]):
        perm = torch.randperm(len(x), generator=gen)
        for i in range(0, len(x), entry["batch_size"]):
            idx = perm[i:i + entry["batch_size"]]
            mean = policy.get_distribution(x[idx]).distribution.mean
            loss = torch.mean((mean - y[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.set_training_mode(False)
    with torch.no_grad():
        mean = policy.get_distribution(x).distribution.mean
        return float(torch.mean((mean - y) ** 2))


def warm_start(model, venv, entry: dict, env_id: str, seed: int) -> dict:
    """Behaviour-clone ``model``'s policy onto the entry's schedule, demonstrated in the
    training ``venv`` (module docstring). Returns a report (schedule, samples, fit, walls)."""
    t0 = time.perf_counter()
    actions, tail, report = _schedule(entry, env_id, seed)
    t1 = time.perf_counter()
    raw, act = _demonstrations(venv, actions, tail, entry["demo_steps"],
                               entry["demo_episode_steps"])
    obs = venv.normalize_obs(raw) if hasattr(venv, "normalize_obs") else raw
    mse = _clone(model, obs, act, entry, seed)
    report.update(samples=int(len(act)), bc_mse=mse, schedule_steps=int(actions.size),
                  wall_s=time.perf_counter() - t0, demo_bc_wall_s=time.perf_counter() - t1)
    return report
