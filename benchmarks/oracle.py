"""Speed of the oracle (issue 2's targets), measured and printed; no assertion on times.

Run ``python -m benchmarks.oracle`` (or ``rodsleeve bench --only oracle``). Each figure is
the median over repeats after a warm-up call (numba compilation excluded), on one core.

Targets on the project's reference machine (2 cores): a 1000-point loading path without
stability <= 5 ms; ``alpha_max(q)`` to 1e-9 rad <= 5 ms; the three lowest ``omega^2`` of one
equilibrium to 1e-6 relative <= 1 ms; a 100 x 100 ``(q, alpha)`` map <= 2 s.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from benchmarks.common import fmt_time

__all__ = ["bench_oracle", "benchmark_stability", "time_call"]


def time_call(fn, repeats: int = 20, min_time: float = 0.2) -> float:
    """Median wall time [s] of ``fn()`` over ``repeats`` runs (at least ``min_time`` in all)."""
    fn()  # warm-up: compilation and caches
    times = []
    start = time.perf_counter()
    while len(times) < repeats or time.perf_counter() - start < min_time:
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
        if len(times) > 10 * repeats:
            break
    return statistics.median(times)


def bench_oracle(quick: bool = False) -> list[dict]:
    """Measure the oracle's speed figures; returns rows ``{name, seconds, target_s, scene}``."""
    from dynamics.equilibrium import alpha_max, equilibria, loading_path, restabilization_map
    from dynamics.stability import vibration_frequencies

    reps = 5 if quick else 20
    rows = []
    a20 = math.radians(20.0)
    for alpha_deg in (20.0, 35.0):
        a = math.radians(alpha_deg)
        t = time_call(lambda: loading_path(0.3, a, 1000), reps)
        rows.append({"name": "loading path, 1000 points, no stability", "seconds": t,
                     "target_s": 5e-3, "scene": f"q = 0.3, alpha = {alpha_deg:g} deg"})
    qs = [0.1, 0.3, 0.45, 0.7, 0.9]
    t = time_call(lambda: [alpha_max(q) for q in qs], reps) / len(qs)
    rows.append({"name": "alpha_max(q) to 1e-9 rad (with the largest deflection)", "seconds": t,
                 "target_s": 5e-3, "scene": "q in {0.1, 0.3, 0.45, 0.7, 0.9}"})
    eqs = [e for p in (0.2, 0.6, 1.0) for e in equilibria(0.3, a20, p, stability=False)]
    t = time_call(lambda: [vibration_frequencies(e.q, e.alpha, e.p, e.l_eq, e.exit_curvature, 0.5)
                           for e in eqs], reps) / len(eqs)
    rows.append({"name": "three lowest omega^2 of one equilibrium (1e-6 rel)", "seconds": t,
                 "target_s": 1e-3, "scene": f"q = 0.3, alpha = 20 deg, {len(eqs)} equilibria"})
    t = time_call(lambda: equilibria(0.7, math.radians(5.49), 0.29, stability=False), reps)
    rows.append({"name": "all equilibria at one load, no stability", "seconds": t,
                 "target_s": None, "scene": "q = 0.7, alpha = 5.49 deg, p = 0.29 (three)"})
    grid_q = np.linspace(0.01, 1.2, 100)
    grid_a = np.radians(np.linspace(0.0, 89.0, 100))
    t = time_call(lambda: restabilization_map(grid_q, grid_a), 3 if quick else 5, 0.0)
    rows.append({"name": "100 x 100 (q, alpha) map with the inset", "seconds": t,
                 "target_s": 2.0, "scene": "q in [0.01, 1.2], alpha in [0, 89] deg"})
    return rows


def print_rows(rows) -> None:
    print(f"{'oracle benchmark':58s} {'measured':>12s} {'target':>10s}")
    for r in rows:
        tgt = "" if r["target_s"] is None else fmt_time(r["target_s"])
        ok = "" if r["target_s"] is None else ("  ok" if r["seconds"] <= r["target_s"] else "  MISSED")
        print(f"{r['name']:58s} {fmt_time(r['seconds']):>12s} {tgt:>10s}{ok}   [{r['scene']}]")


def benchmark_stability(repeat: int = 200, lhat: float = 0.5, verbose: bool = True) -> dict:
    """Time the stability oracle on the paper's example states and print the figures.

    Per call (median over the states of the mean of ``repeat`` calls), in microseconds:
    ``vibration_frequencies`` (three lowest), ``lowest_omega2``, ``is_stable`` and, for a
    ratio, ``vibration_frequencies_spectral`` (fewer repeats). Also the largest relative
    difference between the two methods on those states. Returns the figures as a dict.
    Timings on a shared machine are noisy: compare the ratios measured in one run.
    """
    from dynamics.stability import (is_stable, lowest_omega2, paper_example_states,
                                    vibration_frequencies, vibration_frequencies_spectral)
    from dynamics.validation import check_int

    repeat = check_int("repeat", repeat, 1, 10**6)
    states = paper_example_states()
    for s in states:  # compile / load the caches
        vibration_frequencies(*s, lhat)
        lowest_omega2(*s, lhat)
        is_stable(*s, lhat)

    def per_call(fn, reps):
        times = []
        for s in states:
            t0 = time.perf_counter()
            for _ in range(reps):
                fn(*s, lhat)
            times.append((time.perf_counter() - t0) / reps)
        return 1e6 * float(np.median(times)), 1e6 * float(np.max(times))

    three = per_call(vibration_frequencies, repeat)
    lowest = per_call(lowest_omega2, repeat)
    flag = per_call(is_stable, repeat)
    spectral = per_call(vibration_frequencies_spectral, max(1, repeat // 50))
    worst = 0.0
    nfev = []
    for s in states:
        a = vibration_frequencies(*s, lhat)
        b = vibration_frequencies_spectral(*s, lhat)
        nfev.append(a.nfev)
        x, y = np.array(a.omega2), np.array(b.omega2)
        worst = max(worst, float(np.max(np.abs(x - y) / np.abs(y))))
    out = {
        "states": len(states), "lhat": lhat,
        "three_lowest_us": three[0], "three_lowest_max_us": three[1],
        "lowest_us": lowest[0], "lowest_max_us": lowest[1],
        "is_stable_us": flag[0], "spectral_us": spectral[0],
        "max_rel_diff_methods": worst, "nfev": nfev,
    }
    if verbose:
        print(f"stability oracle, paper's example states (q = 0.7, alpha = 5.49 deg, "
              f"{len(states)} equilibria), lhat = {lhat}")
        print(f"  three lowest omega^2 (shooting): {three[0]:8.1f} us per call "
              f"(worst state {three[1]:.1f} us; {min(nfev)}-{max(nfev)} integrations)")
        print(f"  lowest omega^2 only:             {lowest[0]:8.1f} us per call")
        print(f"  is_stable (count below 0):       {flag[0]:8.1f} us per call")
        print(f"  spectral (Chebyshev, reference): {spectral[0]:8.1f} us per call "
              f"({spectral[0] / three[0]:.0f} x the shooting)")
        print(f"  max relative difference between the methods: {worst:.2e}")
    return out


if __name__ == "__main__":
    print_rows(bench_oracle())
    benchmark_stability()
