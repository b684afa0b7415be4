"""Speed against error of the error-controlled env integrator (issue 11).

    python -m benchmarks.error_control [--quick]

Prints, for each hard scene kind, the exit/tip error [lbar] against the converged route
(``simulate(method="converged")``: the same Gauss integrator at tol 1e-7, N = 12) and the cost
(microseconds per 0.05 T0 env step, one core: of integration, the result's ``wall_time``, and
of CPU for the whole ``simulate`` call, ``time.process_time``, which adds the Python around
the kernel, 25-50 us per env step and run here) of:
- the new defaults (``simulate(...)``: tol 1e-3, N chosen by the modal estimate; the cost
  includes every run of the N selection),
- tol 1e-2 and 1e-4 (N chosen the same way),
- the old fixed defaults (N = 3 and N = 4, substeps h <= 0.3 L^2).
Per scene it marks whether the default lies on the Pareto front of these rows (no row clearly
cheaper and at least as accurate, :func:`pareto_check`), names the rows that dominate it if
not, and the ties (cheaper within the timing resolution, as accurate).
Then the standard scene's single-rod speed (env steps per second) at tol 1e-3 for N = 6 (the
N that the env's default model and ``simulate`` choose on this scene) and 4, at tol 1e-1 (one accepted pair per env step: the floor of step doubling)
and, in the same run, at the old fixed substeps, with the work per env step. Timings: best of
3 repeats, more for cheap rows (until 0.5 s of CPU, at most 30); 5 for the standard scene
(wall time there, of the kernel alone).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

A20 = math.radians(20.0)
ALPHA_MAX_03 = math.radians(26.79)

#: (name, q, alpha, lhat, c, p(t) as (p_final, ramp_time), t_end)
SCENES = [
    ("step_at_rest", 0.3, A20, 0.5, 0.0, (0.3, 0.0), 3.0),
    ("step_heavy_damping_lhat0.05", 0.5, math.radians(10.0), 0.05, 0.5, (0.3, 0.0), 3.0),
    ("ramp_to_0.98_insertion_+1T0", 0.3, A20, 0.5, 0.0, (0.98 / math.cos(A20), 3.0), 4.0),
    ("ramp_0.98_alpha_max_lhat2", 0.3, 0.98 * ALPHA_MAX_03, 2.0, 0.0, (0.9, 3.0), 4.0),
    ("ejecting", 0.5, math.radians(10.0), 0.05, 0.5, (0.5, 0.0), 4.0),
]


def _gap(a, b):
    """The exit/tip error of run ``a`` against ``b`` [lbar]: ``dynamics.simulation.
    position_gap`` (the N selection's estimate, without its penalty on a different outcome)."""
    from dynamics.simulation import position_gap

    return position_gap(a, b)


#: cheap rows are repeated until their calls have taken this much CPU time [s] (at most
#: ``MAX_REPEATS`` calls): a best of 3 of a 10 ms call is at the mercy of the machine's load.
MIN_TOTAL_CPU = 0.5
MAX_REPEATS = 30


def _best(fn, repeats):
    """Over ``repeats`` calls of ``fn`` (more, up to ``MAX_REPEATS``, until they have taken
    ``MIN_TOTAL_CPU``): the least integration time (``wall_time`` of the result: every run of
    an N selection) and the least CPU time of the whole call (``time.process_time``:
    integration plus the Python around it) [s], and the run."""
    best, wall, cpu, total, n = None, float("inf"), float("inf"), 0.0, 0
    while n < repeats or (total < MIN_TOTAL_CPU and n < MAX_REPEATS):
        t0 = time.process_time()
        r = fn()
        c = time.process_time() - t0
        cpu, total, n = min(cpu, c), total + c, n + 1
        if r.wall_time < wall:
            best, wall = r, r.wall_time
    return best, wall, cpu


def scene_table(repeats=3):
    from dynamics.simulation import ramp, simulate

    rows = []
    for name, q, a, lh, c, (pf, tr), T in SCENES:
        kw = dict(p=ramp(pf, tr), t_end=T, dt=0.05, breakpoints=(tr,) if tr else ())
        ref = simulate(q, a, lh, c, method="converged", **kw)
        kw.pop("breakpoints")
        runs = [(DEFAULT_LABEL, dict())]
        runs += [(f"tol {t:g}", dict(tol=t)) for t in (1e-2, 1e-4)]
        runs += [(f"old fixed N={N} s=0.3", dict(n_modes=N, settings={"substep_scale": 0.3}))
                 for N in (3, 4)]
        for label, extra in runs:
            r, wall, cpu = _best(lambda: simulate(q, a, lh, c, **kw, **extra), repeats)
            n = max(r.steps, 1)
            rows.append((name, label, r.n_modes, _gap(r, ref), wall / n * 1e6,
                         r.substeps / n, cpu / n * 1e6))
    return rows


#: Resolutions of the Pareto check. A row dominates the default if it is clearly cheaper (its
#: cost below ``1 - COST_RESOLUTION`` times the default's) and not clearly less accurate (its
#: error below ``1 + ERROR_RESOLUTION`` times the default's): a cheaper row with the same
#: error counts against the default (the ramp at 0.98 alpha_max before 2026-12-17: tol 1e-2
#: gave the default's error at a quarter of its cost). The best times of one row differ by
#: 5-40 % between runs on the shared machine (2026-12-17, load 3-7), so costs within 20 % of
#: each other are called a tie; the errors are deterministic, and two runs that differ only
#: in Newton's tolerance (the same N and substeps: tol 1e-2 and 1e-3 where the largest
#: substep, not tol, sets the time error) differ by under 1 % in error and 4 % in Newton
#: sweeps, which no timing here resolves.
ERROR_RESOLUTION = 0.1
COST_RESOLUTION = 0.2
DEFAULT_LABEL = "default tol 1e-3"


def pareto_check(rows, error_resolution=ERROR_RESOLUTION, cost_resolution=COST_RESOLUTION,
                 cost=4):
    """Per scene: ``(scene, on_front, dominating)`` with ``dominating`` the rows ``(label,
    error, cost)`` that are cheaper than ``1 - cost_resolution`` times the default row's cost
    with an error below ``1 + error_resolution`` times the default's. ``rows`` as
    :func:`scene_table`: ``(scene, label, N, error, cost, ...)``; ``cost``: the index of the
    cost in a row (any measure of work: us per env step, Newton sweeps)."""
    out = []
    for scene in dict.fromkeys(r[0] for r in rows):
        mine = [r for r in rows if r[0] == scene]
        d = next(r for r in mine if r[1] == DEFAULT_LABEL)
        dom = [(r[1], r[3], r[cost]) for r in mine if r is not d
               and r[cost] < (1.0 - cost_resolution) * d[cost]
               and r[3] < (1.0 + error_resolution) * d[3]]
        out.append((scene, not dom, dom))
    return out


def standard_scene_speed(repeats=5):
    from dynamics import integrators as ig
    from dynamics import model as m

    dt, T = 0.05, 20.0
    K = int(round(T / dt))
    t = np.arange(K + 1) * dt
    p = 0.9 * np.minimum(t / 20.0, 1.0)
    ctrl = np.ascontiguousarray(np.column_stack([p[:-1], p[1:], np.full(K, A20), np.full(K, A20)]))
    prm = m.make_params(0.3, 0.5, 0.05)
    out = []
    for label, N, kw in [("tol 1e-3, N=6 (the defaults' N)", 6, dict(time_tol=1e-3)),
                         ("tol 1e-3, N=4", 4, dict(time_tol=1e-3)),
                         ("tol 1e-1, N=4 (1 pair/step)", 4, dict(time_tol=1e-1)),
                         ("old fixed s=0.3, N=4", 4, dict())]:
        mod = m.make_model(N, **kw)
        work = m.make_work(mod)
        S = np.zeros((K + 1, m.state_size(N)))
        info = np.zeros((K, 8))
        best = 1e300
        for _ in range(repeats):
            st = np.zeros(m.state_size(N))
            t0 = time.perf_counter()
            ig.rollout_diagnostics(st, ctrl, prm, dt, mod, work, S, info)
            best = min(best, time.perf_counter() - t0)
        out.append((label, K / best, info[:, ig.INFO_SUBSTEPS].mean(),
                    info[:, ig.INFO_HALVINGS].mean(), info[:, ig.INFO_NEWTON].mean(),
                    info[:, ig.INFO_JACOBIANS].mean()))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat")
    args = ap.parse_args(argv)
    reps = 1 if args.quick else 3
    print("standard scene (q 0.3, alpha 20 deg, lhat 0.5, c 0.05, ramp 0 -> 0.9 over 20 T0, "
          "dt 0.05), single rod:")
    print("  (per env step: accepted substeps, rejected pairs, Newton sweeps, Newton matrix builds)")
    for label, sps, subs, rej, newton, jac in standard_scene_speed(2 if args.quick else 5):
        print(f"  {label:30s} {sps:10.0f} env steps/s   {subs:5.2f} substeps  {rej:4.2f} rejected"
              f"  {newton:5.1f} sweeps  {jac:4.2f} builds")
    print("\nscene                          run                     N   error[lbar]  us/step  "
          "substeps/step  CPU us/step")
    rows = scene_table(reps)
    for name, label, N, err, us, subs, cpu in rows:
        print(f"{name:30s} {label:22s} {N:3d}   {err:9.2e}  {us:8.1f}  {subs:8.1f}  {cpu:11.1f}")
    print(f"\nPareto front (a row dominates the default if its cost is below "
          f"{1 - COST_RESOLUTION:g}x and its error below {1 + ERROR_RESOLUTION:g}x the "
          "default's; ties: cheaper rows, by any amount, with an error below that bound):")
    for cost, what in ((4, "integration us/step"), (6, "CPU us/step of the call")):
        print(f" cost = {what}:")
        ties = {s: dom for s, _, dom in pareto_check(rows, cost_resolution=0.0, cost=cost)}
        for name, on_front, dom in pareto_check(rows, cost=cost):
            line = f"  {name:30s} " + (
                "default on the front" if on_front else "default DOMINATED by "
                + "; ".join(f"{lb} ({e:.2e} lbar, {c:.1f} us)" for lb, e, c in dom))
            tie = [t for t in ties[name] if t not in dom]
            if tie:
                line += " (tie: " + "; ".join(f"{lb} ({e:.3e} lbar, {c:.1f} us)"
                                              for lb, e, c in tie) + ")"
            print(line)


if __name__ == "__main__":
    main()
