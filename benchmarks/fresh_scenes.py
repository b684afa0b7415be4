"""`simulate(...)` at its defaults against the converged route on freshly drawn scenes of each
kind (issue 11: "make your own scenes of these kinds"), the audit behind docs/dynamics.md,
"The global time check".

Kinds (each scene drawn from a seeded generator; ``alpha_max(q)`` the paper's limit tilt):

- ``step``: a step load at rest, q 0.1-1, tilt up to 0.9 alpha_max, lhat 0.2-2, c 0 or 0.05,
  ``p cos(alpha)`` up to 0.72, 2 T0;
- ``heavy``: a step load with lhat = 0.05 and heavy damping c 0.3-1, 2 T0;
- ``insert``: a ramp to 0.98 of full insertion in 1-4 T0, then 1 T0 of ringing;
- ``amax``: a ramp at 0.98 alpha_max with lhat 1.5-3, then 1 T0 held;
- ``snap``: a fast ramp (rate 0.1-1 per T0) to ``p cos(alpha)`` 0.5-0.95, then 3 T0 held (the
  rod goes deep and may snap back out or be ejected: unstable motion);
- ``eject``: lhat 0.02-0.15, tilt 6-29 deg, a step or a 0.5 T0 ramp, 4 T0.

Each row: the largest exit/tip difference to ``method="converged"`` (N = 12, tol 1e-7), the
status of both, the chosen N, the time tolerance the default settled on and its check. The
converged route is slow on some step loads near zero tilt (the Ritz model's highest modes
ring with amplitudes ~1e-3 and must be resolved at tol 1e-7: minutes per scene).

    python -m benchmarks.fresh_scenes --seed 3 --per-kind 6 [--kinds step,snap] [--json out.json]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

KINDS = ("step", "heavy", "insert", "amax", "snap", "eject")


def draw_scene(kind: str, rng: np.random.Generator) -> dict:
    """One scene of ``kind``: ``q, alpha [rad], lhat, c, p_final, ramp_time [T0], t_end [T0]``."""
    from dynamics.equilibrium import alpha_max

    def amax(q):
        return alpha_max(q).alpha_max

    if kind == "step":
        q = rng.uniform(0.1, 1.0)
        a = rng.uniform(0.0, 0.9) * amax(q)
        lh, c = rng.uniform(0.2, 2.0), rng.choice([0.0, 0.05])
        pf, tr, T = rng.uniform(0.1, 0.8) / math.cos(a) * 0.9, 0.0, 2.0
    elif kind == "heavy":
        q = rng.uniform(0.2, 1.0)
        a = rng.uniform(0.0, 0.9) * amax(q)
        lh, c = 0.05, rng.uniform(0.3, 1.0)
        pf, tr, T = rng.uniform(0.1, 0.4), 0.0, 2.0
    elif kind == "insert":
        q = rng.uniform(0.1, 1.0)
        a = rng.uniform(0.0, 0.9) * amax(q)
        lh, c = rng.uniform(0.3, 1.5), rng.choice([0.0, 0.05])
        pf = 0.98 / math.cos(a)
        tr = rng.uniform(1.0, 4.0)
        T = tr + 1.0
    elif kind == "amax":
        q = rng.uniform(0.1, 1.0)
        a = 0.98 * amax(q)
        lh, c = rng.uniform(1.5, 3.0), rng.choice([0.0, 0.05])
        pf = rng.uniform(0.5, 0.95)
        tr = rng.uniform(1.0, 4.0)
        T = tr + 1.0
    elif kind == "snap":
        q = rng.uniform(0.1, 0.9)
        a = rng.uniform(0.0, 0.9) * amax(q)
        lh, c = rng.uniform(0.3, 2.0), rng.choice([0.0, 0.05])
        pf = rng.uniform(0.5, 0.95) / math.cos(a)
        tr = pf / rng.uniform(0.1, 1.0)
        T = tr + 3.0
    elif kind == "eject":
        q = rng.uniform(0.2, 1.0)
        a = rng.uniform(0.1, 0.5)
        lh, c = rng.uniform(0.02, 0.15), rng.uniform(0.0, 0.5)
        pf, tr, T = rng.uniform(0.3, 0.8), rng.choice([0.0, 0.5]), 4.0
    else:
        raise ValueError(f"kind = {kind!r}; allowed: {', '.join(KINDS)}")
    return dict(q=float(q), alpha=float(a), lhat=float(lh), c=float(c), p_final=float(pf),
                ramp_time=float(tr), t_end=float(T))


def audit_scene(scene: dict) -> dict:
    """The default run and the converged route on one scene; their difference [lbar]."""
    from dynamics import simulation as sim

    args = (scene["q"], scene["alpha"], scene["lhat"], scene["c"])
    kw = dict(p=sim.ramp(scene["p_final"], scene["ramp_time"]), t_end=scene["t_end"])
    t0 = time.perf_counter()
    ref = sim.simulate(*args, method="converged", **kw)
    t1 = time.perf_counter()
    res = sim.simulate(*args, **kw)
    t2 = time.perf_counter()
    return dict(scene, error=sim.position_gap(res, ref), status=res.status,
                status_converged=ref.status, n_modes=res.n_modes,
                time_tol_used=res.time_tol_used, time_error_check=res.time_error_check,
                time_check_met=bool(res.time_check_met),
                modal_error_estimate=res.modal_error_estimate,
                min_outside=float((1.0 - ref.l_in).min()), default_s=t2 - t1,
                converged_s=t1 - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.fresh_scenes",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=3, help="a non-negative integer")
    ap.add_argument("--per-kind", type=int, default=6, help="scenes per kind, >= 1")
    ap.add_argument("--kinds", default=",".join(KINDS),
                    help=f"comma-separated, from {', '.join(KINDS)}")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args(argv)
    if args.seed < 0:
        ap.error(f"--seed = {args.seed} is not allowed; allowed: a non-negative integer")
    if args.per_kind < 1:
        ap.error(f"--per-kind = {args.per_kind} is not allowed; allowed: an integer >= 1")
    kinds = args.kinds.split(",")
    if not all(k in KINDS for k in kinds):
        ap.error(f"--kinds = {args.kinds!r} is not allowed; allowed: comma-separated names "
                 f"from {', '.join(KINDS)}")
    if args.json is not None:
        from dynamics.cli_io import check_output_file

        try:
            check_output_file("--json", args.json)
        except ValueError as exc:
            ap.error(str(exc))
    from dynamics.simulation import DEFAULT_TOL

    rng = np.random.default_rng(args.seed)
    rows = []
    for kind in kinds:
        for _ in range(args.per_kind):
            r = dict(audit_scene(draw_scene(kind, rng)), kind=kind)
            rows.append(r)
            ok = r["error"] <= DEFAULT_TOL and r["status"] == r["status_converged"]
            print(f"{kind:6s} q {r['q']:.3f} alpha {math.degrees(r['alpha']):5.2f} deg lhat "
                  f"{r['lhat']:.2f} c {r['c']:.2f} p {r['p_final']:.3f} ramp {r['ramp_time']:.2f}"
                  f" T {r['t_end']:.1f} | error {r['error']:.2e} N {r['n_modes']} status "
                  f"{r['status']}/{r['status_converged']} time_tol {r['time_tol_used']:.3g} "
                  f"check {r['time_error_check']:.1e}{'' if r['time_check_met'] else ' (not met)'}"
                  f" | {r['default_s']:.2f} s / {r['converged_s']:.1f} s  "
                  f"{'ok' if ok else 'OVER'}", flush=True)
    worst = max(rows, key=lambda r: r["error"])
    print(f"\n{len(rows)} scenes: {sum(r['error'] <= DEFAULT_TOL for r in rows)} within "
          f"{DEFAULT_TOL:g} lbar, same status in "
          f"{sum(r['status'] == r['status_converged'] for r in rows)}; largest error "
          f"{worst['error']:.2e} ({worst['kind']})")
    if args.json:
        from dynamics.jsonio import dumps

        with open(args.json, "w") as f:
            f.write(dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
