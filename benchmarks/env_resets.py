"""Reset cost and random-action throughput of the env layer (issue 12).

``python -m benchmarks.env_resets`` prints, per task and fidelity:

- the cost of one ``env.reset()`` of a single env [us per rod];
- the cost of the vector env's autoreset [us per rod]: every rod of a 1024-rod vector env
  reset at once with a randomized tilt through the public partial reset
  ``reset(options={"reset_mask": mask})`` (the per-row draw in Python plus the batched
  kernel);
- the rod-steps per second of a 1024-rod vector env under zero action (episodes that run to
  the time limit) and under uniform random actions (episodes that end and autoreset; timed
  after :data:`RANDOM_WARMUP` untimed random steps), and their ratio (the issue asks >= 0.3);
- the compiled step's cost of ``model="auto"`` against ``model="quasistatic"`` on the
  oracle-informed scripted schedule of each task (slow: the adaptive model stays
  quasistatic), and their ratio (the issue asks <= 2).

Figures depend on the machine and its load: compare the ratios within one run.
"""

from __future__ import annotations

import math
import time

import numpy as np

from benchmarks.env_batch import RANDOM_WARMUP_STEPS

__all__ = ["measure_resets", "measure_reset_paths", "measure_seeded_resets",
           "measure_throughput", "measure_slow_schedule", "main"]

TASKS = ("RodSleeve/Restabilize-v0", "RodSleeve/Tilt-v0", "RodSleeve/Track-v0")
#: Untimed random steps before the random-action window of :func:`main` (12.5 T0): the
#: vector-env bench's (the first steps of an episode are the cheap ones).
RANDOM_WARMUP = RANDOM_WARMUP_STEPS


def _alpha_range(env_id):
    return ((28.5, 29.7) if "Tilt" in env_id else (15.0, 25.0))


def measure_resets(env_id, model="quasistatic", n_single=2000, num_envs=1024, repeats=20):
    """``(single_us, vector_us)``: microseconds per rod of a single env's ``reset()`` and of
    the vector env's reset of all its rows (randomized tilt)."""
    import gymnasium

    import envs  # noqa: F401

    lo, hi = _alpha_range(env_id)
    kw = dict(model=model, alpha_range=(math.radians(lo), math.radians(hi)))
    env = gymnasium.make(env_id, **kw).unwrapped
    env.reset(seed=0)
    t0 = time.perf_counter()
    for i in range(n_single):
        env.reset()
    single = (time.perf_counter() - t0) / n_single * 1e6
    vec = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                             **kw)
    vec.reset(seed=0)
    mask = np.ones(num_envs, dtype=np.bool_)
    vec.reset(options={"reset_mask": mask})  # the public partial reset, every row
    t0 = time.perf_counter()
    for _ in range(repeats):
        vec.reset(options={"reset_mask": mask})
    vector = (time.perf_counter() - t0) / (repeats * num_envs) * 1e6
    return single, vector


def measure_reset_paths(env_id, model="quasistatic", num_envs=64, batches=200, batch=50):
    """``(fixed_us, ranged_us, seeded_us, one_row_us)``: microseconds of a single env's
    ``reset()`` at a fixed scene and with a randomized tilt, of its ``reset(seed=i)`` (a new
    generator each time: Gymnasium's ``seeding.np_random``), and of the vector env's
    autoreset of one row (what a step with one finished row adds: ``_reset_rows`` on a
    one-row mask, draws and kernel; ``num_envs`` rods). Each the least over ``batches``
    short batches of ``batch`` calls: the cost between the other jobs' time slices, stable
    on a loaded machine."""
    import gymnasium

    import envs  # noqa: F401

    def least(f):
        best = math.inf
        for _ in range(batches):
            t0 = time.perf_counter()
            for i in range(batch):
                f(i)
            best = min(best, time.perf_counter() - t0)
        return best / batch * 1e6

    lo, hi = _alpha_range(env_id)
    ranged = dict(model=model, alpha_range=(math.radians(lo), math.radians(hi)))
    fixed = gymnasium.make(env_id, model=model).unwrapped
    fixed.reset(seed=0)
    env = gymnasium.make(env_id, **ranged).unwrapped
    env.reset(seed=0)
    vec = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                             **ranged)
    vec.reset(seed=0)
    one_row = np.zeros(num_envs, dtype=np.bool_)
    one_row[0] = True
    return (least(lambda i: fixed.reset()), least(lambda i: env.reset()),
            least(lambda i: env.reset(seed=i)), least(lambda i: vec._reset_rows(one_row)))


def measure_seeded_resets(env_id="RodSleeve/Restabilize-v0", rounds=6, batches=100, batch=50):
    """``reset(seed=i)`` [us] of ``gymnasium.make(env_id)`` (randomized tilt) with the envs'
    seeding (:mod:`envs.seeding`) and with Gymnasium's ``seeding.np_random`` put in its place,
    alternated ``rounds`` times in this process: ``{(wrapped, seeding): least us}`` for the
    env as ``gymnasium.make`` returns it (``TimeLimit`` and the checkers: a seeded reset also
    looks for the ``TimeLimit`` wrappers on the call stack) and unwrapped."""
    import gymnasium
    from gymnasium.utils import seeding as gym_seeding

    import envs  # noqa: F401
    from envs import base, seeding

    lo, hi = _alpha_range(env_id)
    env = gymnasium.make(env_id, alpha_range=(math.radians(lo), math.radians(hi)))
    env.reset(seed=0)
    fast = seeding.np_random
    out = {}
    counter = [0]

    def least(reset):
        best = math.inf
        for _ in range(batches):
            t0 = time.perf_counter()
            for _ in range(batch):
                counter[0] += 1
                reset(seed=counter[0])
            best = min(best, time.perf_counter() - t0)
        return best / batch * 1e6

    try:
        for _ in range(rounds):
            for name, fn in (("envs", fast), ("gymnasium", gym_seeding.np_random)):
                base.seeding.np_random = fn
                for wrapped, target in (("gymnasium.make", env), ("unwrapped", env.unwrapped)):
                    us = least(target.reset)
                    key = (wrapped, name)
                    out[key] = min(out.get(key, math.inf), us)
    finally:
        base.seeding.np_random = fast
    return out


def measure_throughput(env_id, model="quasistatic", num_envs=1024, n_steps=300, seed=0,
                       warmup=0, **env_kwargs):
    """``(zero_action, random_action)`` rod-steps per second of a vector env (``env_kwargs``
    go to the env, e.g. ``n_modes``); the random-action window is timed after ``warmup``
    untimed random steps (the first steps of an episode are the cheap ones:
    ``benchmarks.env_batch``)."""
    import gymnasium

    import envs  # noqa: F401

    vec = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                             model=model, **env_kwargs)
    rates = []
    for random in (False, True):
        vec.reset(seed=seed)
        rng = np.random.default_rng(seed)
        dim = vec.single_action_space.shape[0]
        acts = (rng.uniform(-1, 1, (n_steps, num_envs, dim)).astype(np.float32) if random
                else np.zeros((n_steps, num_envs, dim), dtype=np.float32))
        if random:
            for i in range(warmup):
                vec.step(acts[i % n_steps])
        vec.step(acts[0])
        t0 = time.perf_counter()
        for i in range(1, n_steps):
            vec.step(acts[i])
        rates.append((n_steps - 1) * num_envs / (time.perf_counter() - t0))
    return rates[0], rates[1]


def measure_slow_schedule(env_id, repeats=5):
    """``(quasistatic_us, auto_us)``: microseconds per compiled step on the scripted schedule
    (the actions of the oracle-informed policy on the quasistatic model, replayed)."""
    import gymnasium

    import envs  # noqa: F401
    from envs import _kernels as kernels
    from envs.policies import scripted_policy

    env = gymnasium.make(env_id, model="quasistatic").unwrapped
    pol = scripted_policy(env)
    obs, _ = env.reset(seed=0)
    actions = []
    while len(actions) < envs.MAX_EPISODE_STEPS[env_id]:
        a = np.zeros(2)
        act = pol(obs)
        a[:act.size] = act
        actions.append(a)
        obs, _, te, _, _ = env.step(act)
        if te:
            break
    out = []
    for model in ("quasistatic", "auto"):
        e = gymnasium.make(env_id, model=model).unwrapped
        c = e.config
        best = math.inf
        for _ in range(repeats):
            e.reset(seed=0)
            t0 = time.perf_counter()
            for a in actions:
                if model == "auto":
                    kernels.step_auto(a, e._consts, e._episode, e._tab, e._bounds, *e._margs,
                                      c.projection, e._work, e._obs, e._info)
                else:
                    kernels.step_qs(a, e._consts, e._episode, e._tab, e._bounds, e._obs, e._info)
            best = min(best, (time.perf_counter() - t0) / len(actions) * 1e6)
        out.append(best)
    return out[0], out[1]


def main(models=("quasistatic", "auto", "modal")):
    print("slow schedule (scripted), compiled step [us]: quasistatic, auto, ratio")
    for env_id in TASKS:
        qs_us, auto_us = measure_slow_schedule(env_id)
        print(f"{env_id}: {qs_us:.2f}, {auto_us:.2f}, {auto_us / qs_us:.2f}", flush=True)
    print("env, model: reset single [us/rod], vector autoreset [us/rod]; 1024 rods: "
          "zero-action, random-action rod-steps/s, ratio")
    for env_id in TASKS:
        for model in models:
            single, vector = measure_resets(env_id, model)
            zero, rand = measure_throughput(env_id, model, n_steps=300 if model ==
                                            "quasistatic" else 60, warmup=RANDOM_WARMUP)
            print(f"{env_id}, {model}: {single:.1f}, {vector:.1f}; {zero:,.0f}, {rand:,.0f}, "
                  f"{rand / zero:.2f}", flush=True)
    print("env, model: reset single [us, least of 200 batches]: fixed scene, randomized tilt, "
          "reset(seed=i); vector autoreset of one row of 64 [us]")
    for env_id in TASKS:
        for model in models:
            fixed, ranged, seeded, one_row = measure_reset_paths(env_id, model)
            print(f"{env_id}, {model}: {fixed:.1f}, {ranged:.1f}, {seeded:.1f}; {one_row:.1f}",
                  flush=True)
    print("reset(seed=i) [us, least of 100 batches, 6 alternated rounds], Restabilize: "
          "envs' seeding against Gymnasium's")
    for (wrapped, name), us in sorted(measure_seeded_resets().items()):
        print(f"  {wrapped:15s} {name:10s} {us:6.1f}", flush=True)


if __name__ == "__main__":  # pragma: no cover
    main()
