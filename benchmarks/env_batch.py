"""Vector-env throughput against batch size, against the machine's measured peak (issue 14).

``python -m benchmarks.env_batch [--quick]`` prints, for each fidelity (``quasistatic``,
``modal``, ``auto``) of ``RodSleeve/Restabilize-v0`` and each batch size B (1 ... 4096):

- rod-steps per second of the native vector env under a constant action (a load rate of
  0.03 of the maximum: long episodes, truncated at the time limit) and under uniform random
  actions in [-1, 1] (episodes end and autoreset: resets included), the latter timed after
  :data:`RANDOM_WARMUP_STEPS` untimed random steps from the seeded reset (quick:
  :data:`QUICK_RANDOM_WARMUP_STEPS`): the first steps of an episode, near zero load, cost a
  third of the later ones (modal, 256 rods: 53k rod-steps/s over the first 50 steps, 15-17k
  from step 150 on, with the autoresets mixing the phases), so a window timed from the reset
  overstates the rate, the more the larger B (whose short window sees only those steps);
- the Python around the kernel per vector step [us]: the env's ``step`` with its compiled
  step kernel replaced by a Python no-op (:func:`python_overhead_us`);
- the flops per rod-step (:data:`FLOPS_PER_ROD_STEP`, counted from the kernels' loops: see
  :func:`flops_per_rod_step`) times the rate, as a fraction of the machine's measured peak:
  a numpy float64 matmul (``2 n^3`` flops, best of a few) timed in the same run;
- CartPole-v1's single-env steps per second (Gymnasium's pure-Python env, unwrapped,
  constant action, reset when done) as the yardstick of the same run.

Timings on a shared machine are noisy: compare the ratios within one run; the load average
and the cores kept busy by other processes are recorded with the figures.

``python -m benchmarks.env_batch --overhead [--models ...] [--batches 1,64,1024,4096]``
prints only the Python per vector step (seconds, not minutes: no kernel runs), for A/B runs
of two versions of the env in one session.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from benchmarks.common import FULL_BUSY_INTERVAL_S, QUICK_BUSY_INTERVAL_S

__all__ = ["BATCHES", "QUICK_BATCHES", "MODELS", "RANDOM_WARMUP_STEPS",
           "QUICK_RANDOM_WARMUP_STEPS", "matmul_peak", "cartpole_rate",
           "flops_per_rod_step", "vector_rates", "python_overhead_us", "overhead_table",
           "bench", "main"]

ENV = "RodSleeve/Restabilize-v0"
MODELS = ("quasistatic", "modal", "auto")
BATCHES = (1, 4, 16, 64, 256, 1024, 4096)
QUICK_BATCHES = (1, 256, 1024, 4096)
#: Untimed random steps before the random-action window (12.5 T0 at dt 0.05: past the
#: transient of the first steps, with the first autoresets under way).
RANDOM_WARMUP_STEPS = 250
QUICK_RANDOM_WARMUP_STEPS = 100


def matmul_peak(n: int = 1024, reps: int = 5) -> dict:
    """The machine's measured float64 peak: ``a @ b`` of two ``n x n`` arrays (numpy's BLAS,
    its default threads), ``2 n^3`` flops, best of ``reps``."""
    rng = np.random.default_rng(0)
    a = rng.random((n, n))
    b = rng.random((n, n))
    a @ b
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t0)
    return dict(n=n, reps=reps, gflops=2.0 * n**3 / best / 1e9)


def cartpole_rate(n_steps: int = 100_000) -> float:
    """Steps per second of one CartPole-v1 (unwrapped: Gymnasium's pure-Python physics)."""
    import gymnasium

    env = gymnasium.make("CartPole-v1").unwrapped
    env.reset(seed=0)
    t0 = time.perf_counter()
    a = 0
    for i in range(n_steps):
        a = 1 - a  # alternate pushes: episodes of a few hundred steps
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return n_steps / (time.perf_counter() - t0)


def flops_per_rod_step(model: str, warmup: int = RANDOM_WARMUP_STEPS) -> dict:
    """Flops per rod-step of a fidelity, counted from the kernels' loops (see
    ``docs/benchmarks.md``, "Flops per rod-step", for the count term by term), on the same
    random actions as the rates, after the same warm-up."""
    from benchmarks.flops import count

    return count(model, warmup=warmup)


def _make(model, B, **kw):
    import gymnasium

    import envs  # noqa: F401

    return gymnasium.make_vec(ENV, num_envs=B, vectorization_mode="vector_entry_point",
                              model=model, **kw)


def _steps_for(vec, acts, target_s):
    """How many vector steps fill about ``target_s`` (from two warm steps)."""
    t0 = time.perf_counter()
    vec.step(acts[0])
    vec.step(acts[1 % len(acts)])
    per = (time.perf_counter() - t0) / 2
    return int(min(max(3, target_s / max(per, 1e-9)), 20000))


def vector_rates(model: str, B: int, target_s: float = 0.3, seed: int = 0,
                 warmup: int = RANDOM_WARMUP_STEPS) -> dict:
    """Rod-steps per second of a ``B``-rod vector env: constant action, random actions (the
    latter after ``warmup`` untimed random steps)."""
    vec = _make(model, B)
    out = {}
    for name in ("constant", "random"):
        vec.reset(seed=seed)
        if name == "constant":
            acts = [np.full((B, 1), 0.03, dtype=np.float32)]
        else:
            rng = np.random.default_rng(seed)
            acts = list(rng.uniform(-1.0, 1.0, (64, B, 1)).astype(np.float32))
            for i in range(warmup):
                vec.step(acts[i % len(acts)])
        n = _steps_for(vec, acts, target_s)
        k = len(acts)
        t0 = time.perf_counter()
        for i in range(n):
            vec.step(acts[i % k])
        out[name] = B * n / (time.perf_counter() - t0)
    vec.close()
    return out


def _noop(*args):
    return None


def python_overhead_us(model: str, B: int, rounds: int = 5, n: int = 300) -> float:
    """The Python around the kernel per vector step [us]: ``vec.step`` with the env's compiled
    step kernel replaced by a Python no-op (everything else as in a real step: action check,
    buffer turn, bookkeeping pass, info dict; the no-op's call is included; what the step
    kernel's row loop does besides the physics is not: the copy of each row's reward into
    the returned array, and for ``auto`` of the row's ``saddle`` from the previous info
    table, while the row is in cache), best of ``rounds`` runs of ``n`` steps. Measured
    directly, not as a difference of two noisy times; nothing resets (the state does not
    move)."""
    vec = _make(model, B).unwrapped
    vec.reset(seed=0)
    vec._step_kernel = _noop
    acts = np.full((B, 1), 0.03, dtype=np.float32)
    vec.step(acts)
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(n):
            vec.step(acts)
        best = min(best, (time.perf_counter() - t0) / n)
    vec.close()
    return best * 1e6


def _busy_cores(interval=FULL_BUSY_INTERVAL_S):
    from benchmarks.cli import _busy_cores as busy

    return busy(interval)


def bench(quick: bool = False, models=MODELS, batches=None) -> dict:
    """Every figure of the module docstring, one dict (rows per fidelity and batch size)."""
    import numba

    batches = batches or (QUICK_BATCHES if quick else BATCHES)
    target = 0.1 if quick else 0.4
    interval = QUICK_BUSY_INTERVAL_S if quick else FULL_BUSY_INTERVAL_S
    warmup = QUICK_RANDOM_WARMUP_STEPS if quick else RANDOM_WARMUP_STEPS
    out = dict(env=ENV, threads=numba.get_num_threads(), load_average_start=os.getloadavg()[0],
               random_warmup_steps=warmup,
               busy_cores_start=_busy_cores(interval))
    out["peak"] = matmul_peak(n=768 if quick else 1024, reps=3 if quick else 7)
    out["cartpole_steps_per_s"] = cartpole_rate(30_000 if quick else 100_000)
    rows = []
    for model in models:
        fl = flops_per_rod_step(model, warmup=warmup)
        for B in batches:
            r = vector_rates(model, B, target_s=target, warmup=warmup)
            ovh = python_overhead_us(model, B, rounds=3 if quick else 5,
                                     n=100 if quick else 300)
            row = dict(model=model, B=B, constant=r["constant"], random=r["random"],
                       python_overhead_us=ovh, flops_per_rod_step=fl["flops"])
            for k in ("constant", "random"):
                row[f"{k}_peak_fraction"] = (None if fl["flops"] is None else
                                             r[k] * fl["flops"] / (out["peak"]["gflops"] * 1e9))
            rows.append(row)
        out.setdefault("flops", {})[model] = fl
    out["rows"] = rows
    out["peak_again"] = matmul_peak(n=768 if quick else 1024, reps=3 if quick else 7)
    out["load_average_end"] = os.getloadavg()[0]
    out["busy_cores_end"] = _busy_cores(interval)
    return out


def print_report(res: dict) -> None:
    peak = res["peak"]["gflops"]
    print(f"vector env throughput, {res['env']}, {res['threads']} numba threads; peak (numpy "
          f"float64 matmul n={res['peak']['n']}): {peak:.1f} GFLOP/s (again at the end: "
          f"{res['peak_again']['gflops']:.1f}); CartPole-v1 single env: "
          f"{res['cartpole_steps_per_s']:,.0f} steps/s; load average "
          f"{res['load_average_start']:.2f} -> {res['load_average_end']:.2f}, cores busy "
          f"before {res['busy_cores_start']}, after {res['busy_cores_end']}")
    print(f"  {'model':11s} {'B':>5s} {'constant':>12s} {'random':>12s} {'x CartPole':>10s} "
          f"{'python us':>9s} {'flops/rs':>9s} {'peak frac':>9s}")
    for r in res["rows"]:
        fl = r["flops_per_rod_step"]
        print(f"  {r['model']:11s} {r['B']:5d} {r['constant']:12,.0f} {r['random']:12,.0f} "
              f"{r['random'] / res['cartpole_steps_per_s']:10.2f} "
              f"{r['python_overhead_us']:9.1f} {'-' if fl is None else f'{fl:,.0f}':>9s} "
              f"{'-' if fl is None else format(r['random_peak_fraction'], '.2%'):>9s}")


def overhead_table(models=MODELS, batches=BATCHES, rounds: int = 7, n: int = 300) -> dict:
    """:func:`python_overhead_us` for each fidelity and batch size (``--overhead``)."""
    out = dict(env=ENV, load_average_start=os.getloadavg()[0], rounds=rounds, n=n)
    out["rows"] = [dict(model=m, B=B, python_overhead_us=python_overhead_us(m, B, rounds, n))
                   for m in models for B in batches]
    out["load_average_end"] = os.getloadavg()[0]
    return out


def _batches(text):
    try:
        batches = tuple(int(x) for x in text.split(","))
    except ValueError:
        batches = ()
    if not batches or min(batches) < 1:
        raise argparse.ArgumentTypeError(f"--batches = {text!r} is not allowed; allowed: "
                                         "positive integers separated by commas")
    return batches


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--batches", type=_batches, default=None,
                    help="batch sizes, e.g. 1,64,1024,4096 (default: all, or the quick ones)")
    ap.add_argument("--overhead", action="store_true",
                    help="only the Python per vector step (kernel replaced by a no-op)")
    args = ap.parse_args(argv)
    from dynamics.jsonio import dumps

    models = tuple(args.models.split(","))
    bad = [m for m in models if m not in MODELS]
    if bad:
        ap.error(f"--models = {args.models!r} is not allowed; allowed: names from {MODELS}")
    if args.overhead:
        res = overhead_table(models, args.batches or BATCHES)
        if args.json:
            print(dumps(res, indent=1))
        else:
            print(f"Python per vector step [us], {res['env']}, best of {res['rounds']} runs of "
                  f"{res['n']} steps; load average {res['load_average_start']:.2f} -> "
                  f"{res['load_average_end']:.2f}")
            for r in res["rows"]:
                print(f"  {r['model']:11s} {r['B']:5d} {r['python_overhead_us']:7.2f}")
        return 0
    res = bench(quick=args.quick, models=models, batches=args.batches)
    if args.json:
        print(dumps(res, indent=1))
    else:
        print_report(res)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
