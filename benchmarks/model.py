"""Speed and accuracy figures of the dynamic model (issue 3), printed, measured in one run.

``python -m benchmarks.model [--quick] [--json]`` (the lead wires ``rodsleeve bench``).

Scenes (``q = 0.3, alpha = 20 deg, lhat = 0.5``, damping ``c = 0.05``, env step 0.05 T0):

- standard: ``p`` ramped 0 -> 0.9 over 20 T0 (400 env steps);
- hard: the same ramp over 5 T0, first 5 T0 (the outside part ends short and rings).

Figures: the env integrator's tip error (the largest distance between its tip and the
converged one, :func:`tip_error`) against the converged model (N = 16, substeps of
``5e-4 L^2``), its speed for one rod (steps per second of :func:`dynamics.integrators.rollout`,
the kernel loop without Python in between) and batched (256 rods, ``step_batch`` called once
per env step from Python, 2 threads), and a plain ``scipy.integrate.solve_ivp`` on the same
equations (:func:`dynamics.model.acceleration`) at equal or better error. Timings on a shared
machine are noisy: compare the figures of one run with each other (the ratios). The one-rod
figures are timed in windows of at least :data:`TIMING_WINDOW_S` (a rollout repeated), the
configurations of a table interleaved over rounds, the best round kept
(:func:`interleaved_best`), so that a disturbance of a few ms cannot reorder them.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from dynamics import integrators as ig
from dynamics import model as m
from dynamics import simulation as sim

__all__ = ["standard_controls", "reference_tip", "tip_error", "interleaved_best", "env_run",
           "bench_single", "bench_single_many", "bench_batch", "bench_solve_ivp",
           "bench_hard_scene", "run_all", "main"]

Q, ALPHA, LHAT, DAMPING, DT = 0.3, math.radians(20.0), 0.5, 0.05, 0.05
#: the issue's accuracy bound on the tip [lbar] for the speed figures
TIP_ERROR_BOUND = 1e-3


def standard_controls(ramp_time=20.0, t_end=20.0, p_final=0.9, alpha=ALPHA, dt=DT):
    """Controls ``(K, 4)`` of a ramp ``p = p_final min(t / ramp_time, 1)`` on env steps."""
    K = int(round(t_end / dt))
    t = np.arange(K + 1) * dt
    p = p_final * np.minimum(t / ramp_time, 1.0)
    return np.ascontiguousarray(np.column_stack([p[:-1], p[1:], np.full(K, alpha),
                                                 np.full(K, alpha)]))


def reference_tip(ramp_time=20.0, t_end=20.0, n_modes=16):
    """Converged tip trajectory ``(K + 1, 2)`` (x_tip, y_tip) on the env-step grid."""
    res = sim.simulate(Q, ALPHA, LHAT, DAMPING, p=sim.ramp(0.9, ramp_time), t_end=t_end, dt=DT,
                       n_modes=n_modes, settings=dict(substep_scale=5e-4, newton_tol=1e-12))
    assert res.status == ig.Status.OK, res.message
    return np.column_stack([res.u1 + 1.0, res.u2])


def _tips(model, states):
    work = m.make_work(model)
    tip = np.empty(2)
    out = np.empty((states.shape[0], 2))
    for i, s in enumerate(states):
        m.tip_position(s, model, work, tip)
        out[i] = tip
    return out


#: The shortest timed window of one configuration [s]: a rollout of the standard scene is
#: 1.5-3 ms, so one is repeated inside a window of tens of ms; a disturbance of a few ms then
#: moves a window by a few percent, and the best of the interleaved rounds discards it.
TIMING_WINDOW_S = 0.03
#: Rounds of the interleaved timing (each configuration once per round, the order rotated).
TIMING_ROUNDS = 5
QUICK_TIMING_ROUNDS = 3


def tip_error(tips, ref) -> float:
    """The largest distance between the tips ``(n, 2)`` and the reference's [lbar] (the page's
    *tip error*; ``speed_error``'s measure)."""
    d = np.asarray(tips) - np.asarray(ref)
    return float(np.hypot(d[:, 0], d[:, 1]).max())


def _prepared_run(n_modes, controls, **settings):
    """One rod through ``controls`` with :func:`rollout`, compiled and set up: a callable
    that runs it once and returns ``(tips, info)``."""
    model = m.make_model(n_modes, **settings)
    params = m.make_params(Q, LHAT, DAMPING)
    work = m.make_work(model)
    K = controls.shape[0]
    n2 = m.state_size(n_modes)
    states = np.zeros((K + 1, n2))
    info = np.zeros(3)
    ig.rollout(np.zeros(n2), controls[:2], params, DT, model, work, states[:3], info)  # compile

    def run(want_tips=False):
        y = np.zeros(n2)
        st, k = ig.rollout(y, controls, params, DT, model, work, states, info)
        if st != 0 or k != K:
            raise RuntimeError(f"standard scene stopped: {ig.STATUS_MESSAGES[st]}")
        if want_tips:
            return _tips(model, states), {"substeps_per_step": info[1] / K,
                                          "newton_per_step": info[2] / K}
        return None

    return run


def interleaved_best(runs, rounds=TIMING_ROUNDS, window_s=TIMING_WINDOW_S,
                     clock=time.perf_counter):
    """Best time of one call of each of ``runs`` (callables) [s]: each is called repeatedly
    inside a window of at least ``window_s`` (the count calibrated first), the configurations
    interleaved, in ``rounds`` rounds (the order rotated and reversed from round to round),
    the best window of each kept. A disturbance of the machine (a few ms) inflates only the
    windows it falls in, and every configuration has other rounds. Returns ``(best, calls per
    window)``."""
    counts = []
    for run in runs:  # calibration: calls in ~window_s / 4, at least one
        n = 0
        t0 = clock()
        while True:
            run()
            n += 1
            el = clock() - t0
            if el >= 0.25 * window_s:
                break
        counts.append(max(1, math.ceil(window_s / (el / n))))
    best = [math.inf] * len(runs)
    idx = list(range(len(runs)))
    for rnd in range(rounds):
        k = rnd % len(idx)
        order = idx[k:] + idx[:k]
        if rnd % 2:
            order.reverse()
        for i in order:
            run, n = runs[i], counts[i]
            t0 = clock()
            for _ in range(n):
                run()
            best[i] = min(best[i], (clock() - t0) / n)
    return best, counts


def env_run(n_modes, controls, reps=3, **settings):
    """One rod through ``controls`` with :func:`rollout`: (tips, best wall of one rollout [s],
    info), timed with :func:`interleaved_best` (``reps`` rounds)."""
    run = _prepared_run(n_modes, controls, **settings)
    tips, info = run(want_tips=True)
    (best,), _ = interleaved_best([run], rounds=max(1, reps))
    return tips, best, info


def bench_single_many(ref, modes, rounds=TIMING_ROUNDS, window_s=TIMING_WINDOW_S, **settings):
    """:func:`bench_single` for each N of ``modes``, timed together: interleaved rounds of
    windows of at least ``window_s`` (:func:`interleaved_best`), so that the rows of one call
    compare with each other."""
    ctl = standard_controls()
    K = ctl.shape[0]
    runs = [_prepared_run(N, ctl, **settings) for N in modes]
    first = [r(want_tips=True) for r in runs]
    best, counts = interleaved_best(runs, rounds=rounds, window_s=window_s)
    return [{"n_modes": N, "tip_error": tip_error(tips, ref), "us_per_step": wall / K * 1e6,
             "steps_per_s": K / wall, **info, "timing": {"rounds": rounds,
                                                         "rollouts_per_window": c}}
            for N, (tips, info), wall, c in zip(modes, first, best, counts)]


def bench_single(ref, n_modes=None, reps=TIMING_ROUNDS, **settings):
    """Speed and tip error (largest distance, :func:`tip_error`) of one rod on the standard
    scene; ``reps`` rounds of :func:`interleaved_best`."""
    n_modes = n_modes or sim.DEFAULT_MODES_ENV
    return bench_single_many(ref, (n_modes,), rounds=reps, **settings)[0]


def bench_batch(n_modes=None, batch=256, threads=2, reps=3, **settings):
    """Rod-steps per second of ``step_batch`` (one call per env step from Python), rods with
    tilts spread over 19..21 deg, on ``threads`` threads."""
    import numba

    n_modes = n_modes or sim.DEFAULT_MODES_ENV
    threads = max(1, min(threads, numba.config.NUMBA_NUM_THREADS))
    prev = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        model = m.make_model(n_modes, **settings)
        params = np.tile(m.make_params(Q, LHAT, DAMPING), (batch, 1))
        alphas = np.radians(np.linspace(19.0, 21.0, batch))
        ctl1 = standard_controls()
        K = ctl1.shape[0]
        controls = np.empty((K, batch, 4))
        controls[:, :, 0] = ctl1[:, 0:1]
        controls[:, :, 1] = ctl1[:, 1:2]
        controls[:, :, 2] = alphas
        controls[:, :, 3] = alphas
        work = m.make_work(model, batch)
        status = np.zeros(batch, dtype=np.int64)
        n2 = m.state_size(n_modes)
        ig.step_batch(np.zeros((batch, n2)), controls[0], params, DT, status, model, work)
        best = math.inf
        for _ in range(reps):
            states = np.zeros((batch, n2))
            t0 = time.perf_counter()
            for k in range(K):
                ig.step_batch(states, controls[k], params, DT, status, model, work)
            best = min(best, time.perf_counter() - t0)
            if status.any():
                raise RuntimeError("a rod of the batch stopped")
    finally:
        numba.set_num_threads(prev)
    return {"n_modes": n_modes, "batch": batch, "threads": threads,
            "rod_steps_per_s": batch * K / best, "us_per_rod_step": best / (batch * K) * 1e6}


class _Budget(Exception):
    pass


def bench_solve_ivp(ref, target_error, n_modes=None, methods=("RK45", "DOP853", "LSODA"),
                    rtols=(1e-3, 1e-4, 1e-5, 1e-6, 1e-7), budget_s=120.0):
    """Plain ``solve_ivp`` on the same equations (N modes, exact ramp, output at the env
    steps): for each method, the loosest ``rtol`` (``atol = rtol / 100``) whose tip error is
    at most ``target_error``; its wall time. A run longer than ``budget_s`` is abandoned
    and reported as ``> budget_s`` (a lower bound of its time)."""
    from scipy.integrate import solve_ivp

    n_modes = n_modes or sim.DEFAULT_MODES_ENV
    model = m.make_model(n_modes)
    params = m.make_params(Q, LHAT, DAMPING)
    work = m.make_work(model)
    out = np.empty(m.state_size(n_modes))
    k_hat = params[0]
    t_eval = np.arange(401) * DT
    rows = []
    for method in methods:
        for rtol in rtols:
            t0 = time.perf_counter()

            def rhs(t, y, t0=t0):
                if time.perf_counter() - t0 > budget_s:
                    raise _Budget()
                m.acceleration(y, 0.9 * min(t / 20.0, 1.0) * k_hat, ALPHA, params, model, work, out)
                return out.copy()

            try:
                sol = solve_ivp(rhs, (0.0, 20.0), np.zeros(out.size), method=method,
                                t_eval=t_eval, rtol=rtol, atol=rtol / 100)
            except _Budget:
                rows.append({"method": method, "rtol": rtol, "tip_error": None,
                             "wall_s": budget_s, "over_budget": True})
                break
            wall = time.perf_counter() - t0
            if not sol.success:
                rows.append({"method": method, "rtol": rtol, "tip_error": None, "wall_s": wall,
                             "over_budget": False, "message": sol.message})
                continue
            err = tip_error(_tips(model, sol.y.T), ref)
            rows.append({"method": method, "rtol": rtol, "tip_error": err, "wall_s": wall,
                         "over_budget": False, "nfev": int(sol.nfev)})
            if err <= target_error:
                break
    ok = [r for r in rows if r["tip_error"] is not None and r["tip_error"] <= target_error]
    best = min(ok, key=lambda r: r["wall_s"]) if ok else None
    return {"n_modes": n_modes, "target_error": target_error, "runs": rows, "best": best}


def bench_hard_scene(n_modes_list=(3, 4, 6), sigmas=(0.3, 0.1, 0.03), reps=TIMING_ROUNDS,
                     window_s=TIMING_WINDOW_S):
    """The fast ramp (5 T0), first 5 T0: the defaults' error, and the cheapest (N, sigma)
    reaching a tip error (largest distance, :func:`tip_error`) of 1e-3. The configurations
    are timed together: ``reps`` interleaved rounds of windows of at least ``window_s``
    (:func:`interleaved_best`), so that a disturbance of a few ms cannot reorder them."""
    ref = reference_tip(ramp_time=5.0, t_end=5.0)
    ctl = standard_controls(ramp_time=5.0, t_end=5.0)
    K = ctl.shape[0]
    cfgs = [(N, s) for N in n_modes_list for s in sigmas]
    runs = [_prepared_run(N, ctl, substep_scale=s) for N, s in cfgs]
    first = [r(want_tips=True) for r in runs]
    best, counts = interleaved_best(runs, rounds=reps, window_s=window_s)
    rows = []
    for (N, s), (tips, info), wall, c in zip(cfgs, first, best, counts):
        rows.append({"n_modes": N, "substep_scale": s, "tip_error": tip_error(tips, ref),
                     "us_per_step": wall / K * 1e6, **info,
                     "timing": {"rounds": reps, "rollouts_per_window": c}})
    default = [r for r in rows if r["n_modes"] == sim.DEFAULT_MODES_ENV
               and r["substep_scale"] == m.DEFAULT_SETTINGS["substep_scale"]]
    ok = [r for r in rows if r["tip_error"] <= 1e-3]
    return {"runs": rows, "default": default[0] if default else None,
            "cheapest_1e-3": min(ok, key=lambda r: r["us_per_step"]) if ok else None,
            "timing": {"rounds": reps, "window_s": window_s}}


def run_all(quick=False):
    """Every figure of the issue, in one run (``quick``: fewer repetitions and no hard-scene
    sweep)."""
    t0 = time.perf_counter()
    ref = reference_tip()
    out = {"reference_wall_s": time.perf_counter() - t0}
    modes = (sim.DEFAULT_MODES_ENV,) if quick else sorted({sim.DEFAULT_MODES_ENV, 3, 4, 6})
    out["single"] = bench_single_many(
        ref, modes, rounds=QUICK_TIMING_ROUNDS if quick else TIMING_ROUNDS)
    out["batch"] = bench_batch(reps=2 if quick else 3)
    out["batch_1_thread"] = bench_batch(reps=2 if quick else 3, threads=1)
    default = next(r for r in out["single"] if r["n_modes"] == sim.DEFAULT_MODES_ENV)
    # equal error: both within the scene's bound (the N-mode model's own error against the
    # converged one is a floor that no integrator of the same equations goes below)
    target = TIP_ERROR_BOUND
    out["solve_ivp"] = bench_solve_ivp(ref, target, budget_s=30.0 if quick else 120.0,
                                       methods=("RK45",) if quick else ("RK45", "DOP853", "LSODA"))
    best = out["solve_ivp"]["best"]
    env_wall = default["us_per_step"] * 400 * 1e-6
    if best is not None:
        out["speedup_vs_solve_ivp"] = best["wall_s"] / env_wall
    else:
        slowest = max(r["wall_s"] for r in out["solve_ivp"]["runs"])
        out["speedup_vs_solve_ivp_lower_bound"] = slowest / env_wall
    if not quick:
        out["hard"] = bench_hard_scene()
    return out


def _print(out):
    default_err = next(r["tip_error"] for r in out["single"]
                       if r["n_modes"] == sim.DEFAULT_MODES_ENV)
    print("Dynamic model, standard scene: q = 0.3, alpha = 20 deg, lhat = 0.5, c = 0.05, "
          "p 0 -> 0.9 over 20 T0, env step 0.05 T0 (400 steps)")
    print(f"  converged reference (N = 16): {out['reference_wall_s']:.1f} s")
    print("  one rod (rollout kernel loop):")
    for r in out["single"]:
        print(f"    N = {r['n_modes']:2d}: tip error {r['tip_error']:.2e} lbar, "
              f"{r['steps_per_s']:,.0f} steps/s ({r['us_per_step']:.1f} us/step), "
              f"{r['substeps_per_step']:.2f} substeps and {r['newton_per_step']:.2f} Newton "
              "sweeps per step")
    for b in (out["batch"], out["batch_1_thread"]):
        print(f"  batched: {b['batch']} rods, {b['threads']} thread(s), N = {b['n_modes']}: "
              f"{b['rod_steps_per_s']:,.0f} rod-steps/s ({b['us_per_rod_step']:.2f} us/rod-step)")
    s = out["solve_ivp"]
    print(f"  plain solve_ivp, same equations, N = {s['n_modes']}, loosest rtol with a tip "
          f"error <= {s['target_error']:.0e} (the env integrator's: {default_err:.2e}):")
    for r in s["runs"]:
        err = "n/a" if r["tip_error"] is None else f"{r['tip_error']:.2e}"
        over = " (abandoned: over budget)" if r["over_budget"] else ""
        print(f"    {r['method']:6s} rtol {r['rtol']:.0e}: tip error {err}, "
              f"{r['wall_s']:.2f} s{over}")
    if "speedup_vs_solve_ivp" in out:
        print(f"  env integrator (one rod) vs the fastest solve_ivp within the bound: "
              f"{out['speedup_vs_solve_ivp']:,.0f}x faster")
    else:
        print(f"  env integrator vs solve_ivp: more than "
              f"{out['speedup_vs_solve_ivp_lower_bound']:,.0f}x faster (no run reached the error)")
    if "hard" in out:
        h = out["hard"]
        print("  hard scene (ramp over 5 T0, first 5 T0):")
        for r in h["runs"]:
            print(f"    N = {r['n_modes']}, sigma = {r['substep_scale']:<5g}: tip error "
                  f"{r['tip_error']:.2e}, {r['us_per_step']:.1f} us/step, "
                  f"{r['substeps_per_step']:.1f} substeps/step")
        if h["default"]:
            d = h["default"]
            print(f"    defaults: tip error {d['tip_error']:.2e} at {d['us_per_step']:.1f} us/step")
        if h["cheapest_1e-3"]:
            c = h["cheapest_1e-3"]
            print(f"    cheapest at <= 1e-3: N = {c['n_modes']}, sigma = {c['substep_scale']}: "
                  f"{c['us_per_step']:.1f} us/step ({c['tip_error']:.2e})")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.model",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions, no sweep")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    out = run_all(quick=args.quick)
    if args.json:
        from benchmarks.common import json_default
        from dynamics.jsonio import dumps

        print(dumps(out, default=json_default))
    else:
        _print(out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
