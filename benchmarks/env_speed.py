"""Speed of the environments (prints figures; no assertions): ``python -m benchmarks.env_speed``.

For each id and fidelity: steps per second of one env (the raw env and through
``gymnasium.make``'s wrappers), of the compiled kernel alone (a numba loop over the same
steps), the Python overhead per step (env step minus kernel), and rod-steps per second of the
native vector env with 64 and 1024 rods; and the time of one ``rgb_array`` frame. The action
is a constant load rate of ``0.03 max_load_rate`` (Tilt: the same load rate and a small tilt
rate), so that the episodes run long; an env that ends is reset. Timings on a shared machine
are noisy: compare the ratios within one run.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from dynamics.model import RodModel
from envs import _kernels as kernels
from envs.arguments import MODELS

__all__ = ["bench", "main"]


@numba.njit(cache=True)
def _loop_qs(n, action, cfg, est, tab, bounds, obs, info, est0):
    for i in range(n):
        out = kernels.step_qs(action, cfg, est, tab, bounds, obs, info)
        if out != 0:
            est[:] = est0
    return 0


def _make_loops():
    """The compiled loops of the kernel alone (module level and cached: compiled once per
    checkout, not at every run)."""
    return _loop_qs, _loop_dyn


@numba.njit(cache=True)
def _loop_dyn(n, action, cfg, est, tab, bounds, xi, w, integ, phi, dphi, ptip, st, work, obs,
              info, est0):
    model = RodModel(xi, w, integ, phi, dphi, ptip, st)
    for i in range(n):
        out = kernels.step_dyn_model(action, cfg, est, tab, bounds, model, work, obs, info)
        if out != 0:
            est[:] = est0
    return 0


def _action(env_id, dim):
    a = np.zeros(dim, dtype=np.float32)
    a[0] = 0.03
    if dim == 2:
        a[1] = -0.05
    return a


def _time_env(env, action, n):
    env.reset(seed=0)
    env.step(action)
    t0 = time.perf_counter()
    for _ in range(n):
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            env.reset()
    return (time.perf_counter() - t0) / n


def bench(ids=None, models=("quasistatic", "modal"), n_single=None, n_batch=None,
          batches=(64, 1024), quick=False):
    import gymnasium

    import envs

    ids = ids or envs.ENV_IDS
    loop_qs, loop_dyn = _make_loops()
    rows = []
    for env_id in ids:
        for model in models:
            dyn = model != "quasistatic"
            n1 = n_single or (2000 if dyn else 20000)
            if quick:
                n1 //= 10
            raw = gymnasium.make(env_id, model=model).unwrapped
            wrapped = gymnasium.make(env_id, model=model)
            act = _action(env_id, raw.config.action_dim)
            t_raw = _time_env(raw, act, n1)
            t_wrap = _time_env(wrapped, act, n1)
            # kernel alone, same steps
            raw.reset(seed=0)
            a2 = np.zeros(2)
            a2[:act.size] = act
            est0 = raw._episode.copy()
            args = (a2, raw._consts, raw._episode, raw._tab, raw._bounds)
            if dyn:
                f = lambda n: loop_dyn(n, *args, *raw._margs, raw._work, raw._obs, raw._info,  # noqa
                                       est0)
            else:
                f = lambda n: loop_qs(n, *args, raw._obs, raw._info, est0)  # noqa: E731
            f(2)
            raw._episode[:] = est0
            t0 = time.perf_counter()
            f(n1)
            t_kernel = (time.perf_counter() - t0) / n1
            row = dict(env=env_id, model=model, single_steps_per_s=1.0 / t_raw,
                       wrapped_steps_per_s=1.0 / t_wrap, kernel_steps_per_s=1.0 / t_kernel,
                       python_overhead_us=(t_raw - t_kernel) * 1e6,
                       threads=numba.get_num_threads())
            for B in batches:
                vec = gymnasium.make_vec(env_id, num_envs=B, model=model,
                                         vectorization_mode="vector_entry_point")
                nb = n_batch or max(4, (20000 if not dyn else 1000) * 64 // B)
                if quick:
                    nb = max(2, nb // 10)
                acts = np.tile(act, (B, 1))
                vec.reset(seed=0)
                vec.step(acts)
                t0 = time.perf_counter()
                for _ in range(nb):
                    vec.step(acts)
                row[f"batched_{B}_steps_per_s"] = B * nb / (time.perf_counter() - t0)
                vec.close()
            rows.append(row)
            raw.close()
    # rendering
    env = gymnasium.make(ids[0], model="modal", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(200):
        env.step(np.array([0.03], dtype=np.float32))
    env.render()
    n = 50 if quick else 300
    t0 = time.perf_counter()
    for i in range(n):
        env.step(np.array([0.03], dtype=np.float32))
        env.render()
    t_frame = (time.perf_counter() - t0) / n - t_raw
    rows.append(dict(render_ms_per_frame_400x400=t_frame * 1e3, env=ids[0], model="modal",
                     note="render() after each step, step time subtracted; ghost shapes "
                          "cached per (theta, p, alpha) rounded to 1e-4"))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.env_speed",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--models", default="quasistatic,modal",
                    help=f"comma-separated, from {', '.join(MODELS)}")
    args = ap.parse_args(argv)
    models = tuple(args.models.split(","))
    bad = [m for m in models if m not in MODELS]
    if bad:
        ap.error(f"--models = {args.models!r} is not allowed; allowed: comma-separated names "
                 f"from {', '.join(MODELS)}")
    rows = bench(models=models, quick=args.quick)
    if args.json:
        from benchmarks.common import json_default
        from dynamics.jsonio import dumps

        print(dumps(rows, indent=1, default=json_default))
        return 0
    for r in rows:
        if "render_ms_per_frame_400x400" in r:
            print(f"render: {r['render_ms_per_frame_400x400']:.3f} ms per 400x400 frame")
            continue
        print(f"{r['env']:26s} {r['model']:11s} single {r['single_steps_per_s']:9.0f}/s "
              f"(wrapped {r['wrapped_steps_per_s']:8.0f}/s, "
              f"kernel {r['kernel_steps_per_s']:9.0f}/s,"
              f" overhead {r['python_overhead_us']:5.2f} us)  batched 64: "
              f"{r['batched_64_steps_per_s']:9.0f}/s  1024: {r['batched_1024_steps_per_s']:9.0f}/s"
              f"  [{r['threads']} threads]")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
