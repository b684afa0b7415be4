"""The Restabilize env's default dynamic model against ``model="reference"`` on freshly drawn
scenes and action sequences (docs/dynamics.md, "The environments' default model"): how far
the positions an agent sees drift from the converged model, and whether the outcome is the
same.

Scenes: q 0.1-0.9, tilt 0.3-0.95 alpha_max(q), lhat 0.2-2 (the env's default damping 0.05);
actions, in turn: a constant load rate (0.05-1 of the maximum), uniform random actions in
[-1, 1], full-rate pulses (1-4 steps every 10-60 steps); 400 env steps (20 T0) or until the
episode ends, both models from the same reset seed. Per row: the largest exit/tip difference
over the common steps [lbar], the outcomes, the default model's N.

    python -m benchmarks.fresh_env_scenes --seed 11 --scenes 12
"""

from __future__ import annotations

import argparse
import math

import numpy as np

SCHEDULES = ("ramp", "random", "pulses")


def draw(rng: np.random.Generator, k: int, n_steps: int = 400):
    """Scene keywords and an action sequence for the ``k``-th draw."""
    from dynamics.equilibrium import alpha_max

    q = rng.uniform(0.1, 0.9)
    a = rng.uniform(0.3, 0.95) * alpha_max(q).alpha_max
    lh = rng.uniform(0.2, 2.0)
    kind = SCHEDULES[k % 3]
    if kind == "ramp":
        acts = np.full(n_steps, rng.uniform(0.05, 1.0))
    elif kind == "random":
        acts = rng.uniform(-1.0, 1.0, n_steps)
    else:
        period, width = int(rng.integers(10, 60)), int(rng.integers(1, 5))
        acts = np.array([1.0 if (t % period) < width else 0.0 for t in range(n_steps)])
    return kind, dict(q=float(q), alpha=float(a), lhat=float(lh)), acts


def rollout(kwargs: dict, actions, seed: int = 7):
    """Positions ``(l_in, u1, u2)`` after every step, the outcome, the env's N."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)

    env = gym.make("RodSleeve/Restabilize-v0", **kwargs)
    env.reset(seed=seed)
    pos, info = [], {}
    for a in actions:
        _, _, term, trunc, info = env.step(np.array([a], dtype=np.float32))
        pos.append((info["l_in"], info["u1"], info["u2"]))
        if term or trunc:
            break
    choice = getattr(env.unwrapped.config, "modes_choice", None)
    n_modes = choice.n_modes if choice is not None else None
    env.close()
    return np.array(pos), info.get("outcome"), n_modes


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.fresh_env_scenes",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=11, help="a non-negative integer")
    ap.add_argument("--scenes", type=int, default=12, help="scenes to draw, >= 1")
    args = ap.parse_args(argv)
    if args.seed < 0:
        ap.error(f"--seed = {args.seed} is not allowed; allowed: a non-negative integer")
    if args.scenes < 1:
        ap.error(f"--scenes = {args.scenes} is not allowed; allowed: an integer >= 1")
    from benchmarks.error_proportionality import position_gap

    rng = np.random.default_rng(args.seed)
    n_over, n_same = 0, 0
    for k in range(args.scenes):
        kind, kw, acts = draw(rng, k)
        P, out, N = rollout(kw, acts)
        R, out_ref, _ = rollout(dict(kw, model="reference"), acts)
        # over the common steps but the last (an ending step's state is at its event time)
        err = position_gap(P, R, event=True) if min(len(P), len(R)) > 1 else 0.0
        n_over += err > 1e-3
        n_same += out == out_ref
        print(f"{kind:6s} q {kw['q']:.3f} alpha {math.degrees(kw['alpha']):5.2f} deg lhat "
              f"{kw['lhat']:.2f} | N {N} steps {len(P)}/{len(R)} outcome {out}/{out_ref} "
              f"position difference {err:.2e}", flush=True)
    print(f"\n{args.scenes} scenes: the same outcome in {n_same}; positions over 1e-3 lbar in "
          f"{n_over}")


if __name__ == "__main__":
    main()
