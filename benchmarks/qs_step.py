"""Cost of one compiled quasi-static step, the fast path against the reference path.

``python -m benchmarks.qs_step [--calls 200000] [--repeats 5] [--json]`` times
:func:`dynamics.quasistatic.qs_step` with ``fast=False`` (the reference path, which the
dynamic envs follow) and ``fast=True`` (the quasi-static fidelity's path) in three patterns,
each inside one compiled loop (no Python per call), at q 0.3, 20 deg, lhat 0.5, one core:

- ``walk``: a random load walk, ``p`` moved by ``U(-1, 1) * 0.05`` per step (load rate up to
  1 per T0 at the env's step of 0.05 T0) and clipped to [0, 1];
- ``first step``: from the straight unloaded rod to ``max(U(-1, 1), 0) * 0.05`` (half of
  them stay unloaded: a random action's first step after a reset);
- ``first and second step``: from rest to ``0.01 + U(0, 1) * 0.05``, then a random step of
  up to 0.05 (the two steps of a random-action episode of the quasi-static fidelity, which
  ends after about 2 steps as ``quasistatic_invalid``).

Printed: microseconds per call (per pair for the last one), the least of ``repeats`` runs
of ``calls`` calls. A figure on a shared machine is noisy; compare the two paths of one run.
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np

from dynamics import quasistatic as qs

__all__ = ["PATTERNS", "measure", "main"]

PATTERNS = ("walk", "first step", "first and second step")


@numba.njit(cache=True)
def _from_rest(draws, params, alpha, fast, second):
    state = np.zeros(qs.QS_STATE_SIZE)
    info = np.empty(qs.QS_N_INFO)
    acc = 0.0
    for i in range(draws.shape[0]):
        for j in range(qs.QS_STATE_SIZE):
            state[j] = 0.0
        state[qs.QS_ALPHA] = alpha
        state[qs.QS_SLOPE] = np.nan
        if second:
            p1 = 0.01 + 0.5 * (draws[i, 0] + 1.0) * 0.05
        else:
            p1 = max(draws[i, 0], 0.0) * 0.05
        qs.qs_step(state, p1, alpha, params, info, fast)
        if second:
            qs.qs_step(state, min(max(p1 + draws[i, 1] * 0.05, 0.0), 2.0), alpha, params, info,
                       fast)
        acc += state[qs.QS_THETA]
    return acc


@numba.njit(cache=True)
def _walk(draws, params, alpha, fast):
    state = np.zeros(qs.QS_STATE_SIZE)
    state[qs.QS_ALPHA] = alpha
    state[qs.QS_SLOPE] = np.nan
    info = np.empty(qs.QS_N_INFO)
    p = 0.0
    acc = 0.0
    for i in range(draws.shape[0]):
        p = min(max(p + draws[i, 0] * 0.05, 0.0), 1.0)
        qs.qs_step(state, p, alpha, params, info, fast)
        acc += state[qs.QS_THETA]
    return acc


def measure(calls: int = 200_000, repeats: int = 5, seed: int = 0) -> dict:
    """``{path: {pattern: us per call}}`` for ``path`` in ``reference``, ``fast``."""
    params = qs.make_params(0.3, 0.5)
    alpha = math.radians(20.0)
    draws = np.random.default_rng(seed).uniform(-1.0, 1.0, (calls, 2))
    runs = {
        "walk": lambda d, fast: _walk(d, params, alpha, fast),
        "first step": lambda d, fast: _from_rest(d, params, alpha, fast, False),
        "first and second step": lambda d, fast: _from_rest(d, params, alpha, fast, True),
    }
    out = {}
    for path, fast in (("reference", False), ("fast", True)):
        row = {}
        for name in PATTERNS:
            runs[name](draws[:10], fast)  # compile / warm up
            best = math.inf
            for _ in range(repeats):
                t0 = time.perf_counter()
                runs[name](draws, fast)
                best = min(best, time.perf_counter() - t0)
            row[name] = best / calls * 1e6
        out[path] = row
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.calls < 10 or args.repeats < 1:
        ap.error(f"--calls = {args.calls}, --repeats = {args.repeats} are not allowed; allowed: "
                 "--calls >= 10, --repeats >= 1")
    res = measure(args.calls, args.repeats)
    if args.json:
        from dynamics.jsonio import dumps

        print(dumps(res))
        return 0
    print(f"qs_step, us per call (least of {args.repeats} runs of {args.calls:,} calls; the "
          "last pattern per pair of calls)")
    print(f"  {'path':10s} " + " ".join(f"{p:>22s}" for p in PATTERNS))
    for path, row in res.items():
        print(f"  {path:10s} " + " ".join(f"{row[p]:22.3f}" for p in PATTERNS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
