"""``rodsleeve bench``: every benchmark of the project in one run, with the targets.

``rodsleeve bench [--json] [--quick] [--only SECTION ...] [--out DIR] [--write-docs]``

Sections (in this order):

- ``oracle``: :mod:`dynamics.bench_oracle` and ``dynamics.stability.benchmark_stability``
  (issue 2's speed figures);
- ``model``: issue 3's figures with the functions of :mod:`dynamics.bench_model` (the
  standard scene, one rod and batched, against ``solve_ivp``; the hard scene in full runs),
  the tip errors against the converged reference of ``speed_error`` when that section runs;
- ``speed_error``: :mod:`dynamics.bench_speed_error`, error against cost for every model on
  the fixed scenes (the table behind ``model="auto"``);
- ``peers``: :mod:`dynamics.bench_peers`, plain ``solve_ivp`` on every scene and PyElastica on
  the cantilever, at equal error;
- ``envs``: :mod:`envs.bench_envs`, env steps per second (single, batched 64 and 1024, the
  Python overhead); ``--quick`` times Restabilize only;
- ``threading``: 256-rod batched stepping in fresh processes under each threading setting of
  numba (OpenMP with libgomp's default wait policy, ``OMP_WAIT_POLICY=passive``, the
  ``workqueue`` layer), 1 and 2 threads.

``--quick`` runs the same code with fewer configurations (under two minutes on the project's
2-core machine with a warm numba cache). ``--out DIR`` writes ``bench.json``,
``model_errors.json``, ``benchmarks.md`` and ``figures/bench_*.png`` there; ``--write-docs``
writes ``docs/benchmarks.md``, ``docs/figures/bench_*.png`` and ``envs/data/model_errors.json``
(the table ``model="auto"`` reads) in the source tree. Registration imports nothing heavy.
"""

from __future__ import annotations

import argparse

__all__ = [
    "SECTIONS",
    "add_bench_parser",
    "model_error_rows",
    "run_bench",
    "targets_table",
    "write_outputs",
]

SECTIONS = ("oracle", "model", "speed_error", "peers", "envs", "threading")
#: The issue 6 limit on ``--quick`` [s].
QUICK_LIMIT_S = 120.0


def add_bench_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "bench",
        help="run the benchmarks: speed against error for every model, peers, "
        "env speed, threading; the targets met or missed",
        description="Measure and print every benchmark (speed against error of every model "
        "on fixed scenes, scipy solve_ivp and PyElastica side by side, env steps per second, "
        "the oracle, numba's threading settings) and the issues' speed targets, met or "
        "missed. Timings on a shared machine are noisy: compare figures of one run.",
    )
    p.add_argument(
        "--json", action="store_true", help="print one JSON object instead of the tables"
    )
    p.add_argument(
        "--quick", action="store_true", help="fewer configurations, same code (under two minutes)"
    )
    p.add_argument(
        "--only",
        nargs="+",
        choices=SECTIONS,
        metavar="SECTION",
        help=f"run only these sections ({', '.join(SECTIONS)})",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="write bench.json, model_errors.json, benchmarks.md and figures/ into DIR",
    )
    p.add_argument(
        "--write-docs",
        action="store_true",
        help="write docs/benchmarks.md, "
        "docs/figures/bench_*.png and envs/data/model_errors.json in the source tree",
    )
    p.set_defaults(func=run_bench)


# ============================================================================ sections
def _say(quiet):
    import sys

    def say(msg):
        if not quiet:
            print(msg, file=sys.stderr, flush=True)

    return say


_ORACLE_PROBE = """
import json, sys
from dynamics import bench_oracle
from dynamics.stability import benchmark_stability
quick = sys.argv[1] == "1"
rows = bench_oracle.bench_oracle(quick=quick)
stab = benchmark_stability(repeat=20 if quick else 200, verbose=False)
print(json.dumps(dict(rows=rows, stability=stab)))
"""


def _section_oracle(quick, say):
    """Issue 2's figures, in a fresh process on one core (``OPENBLAS_NUM_THREADS=1`` unless
    set, as docs/oracle.md prescribes: the spectral check's LAPACK calls otherwise spin
    threads against the machine's other jobs)."""
    import json
    import os
    import subprocess
    import sys

    say("[oracle] loading paths, alpha_max, frequencies, map (one core, fresh process)")
    env = dict(os.environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    proc = subprocess.run(
        [sys.executable, "-c", _ORACLE_PROBE, "1" if quick else "0"],
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError("the oracle benchmark failed: " + proc.stderr.strip()[-2000:])
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["openblas_num_threads"] = env["OPENBLAS_NUM_THREADS"]
    return out


def _section_model(quick, say, speed_error=None):
    import time

    import numpy as np

    from dynamics import bench_model as bm
    from dynamics import simulation as sim

    out = {}
    ref = None
    if (
        speed_error
        and "_reference_runs" in speed_error
        and "slow_ramp" in speed_error["_reference_runs"]
    ):
        r = speed_error["_reference_runs"]["slow_ramp"]
        stride = round(bm.DT / r.dt)
        ref = np.ascontiguousarray(r.tip[::stride][:401])
        out["reference"] = "the converged reference of speed_error's slow_ramp scene"
        out["reference_wall_s"] = speed_error["references"]["slow_ramp"]["wall_s"]
    if ref is None or ref.shape[0] != 401:
        say("[model] converged reference of the standard scene")
        t0 = time.perf_counter()
        ref = bm.reference_tip()
        out["reference"] = "dynamics.bench_model.reference_tip()"
        out["reference_wall_s"] = time.perf_counter() - t0
    reps = 2 if quick else 5
    modes = (sim.DEFAULT_MODES_ENV,) if quick else sorted({sim.DEFAULT_MODES_ENV, 3, 4, 6})
    say("[model] one rod, standard scene")
    out["single"] = [bm.bench_single(ref, N, reps=reps) for N in modes]
    say("[model] batched, 256 rods")
    out["batch"] = bm.bench_batch(reps=2 if quick else 3)
    out["batch_1_thread"] = bm.bench_batch(reps=2 if quick else 3, threads=1)
    default = next(r for r in out["single"] if r["n_modes"] == sim.DEFAULT_MODES_ENV)
    say("[model] solve_ivp on the standard scene")
    out["solve_ivp"] = bm.bench_solve_ivp(
        ref,
        bm.TIP_ERROR_BOUND,
        budget_s=30.0 if quick else 120.0,
        methods=("RK45", "DOP853") if quick else ("RK45", "DOP853", "LSODA"),
    )
    env_wall = default["us_per_step"] * 400 * 1e-6
    best = out["solve_ivp"]["best"]
    if best is not None:
        out["speedup_vs_solve_ivp"] = best["wall_s"] / env_wall
    else:
        out["speedup_vs_solve_ivp_lower_bound"] = (
            max(r["wall_s"] for r in out["solve_ivp"]["runs"]) / env_wall
        )
    if not quick:
        say("[model] hard scene")
        out["hard"] = bm.bench_hard_scene()
    out["default_n_modes"] = sim.DEFAULT_MODES_ENV
    out["tip_error_bound"] = bm.TIP_ERROR_BOUND
    return out


def _section_speed_error(quick, say):
    from dynamics import bench_speed_error as bse

    return bse.run_all(quick=quick, progress=say, keep_references=True)


def _section_peers(quick, say, speed_error=None):
    from dynamics import bench_peers as bp

    refs = speed_error.get("_reference_runs") if speed_error else None
    rows = speed_error["rows"] if speed_error else None
    return bp.run_all(quick=quick, refs=refs, speed_rows=rows, progress=say)


def _section_envs(quick, say):
    import envs
    from envs import bench_envs

    ids = (envs.ENV_IDS[0],) if quick else envs.ENV_IDS
    say(f"[envs] {', '.join(ids)}: quasistatic and modal, single and batched")
    rows = bench_envs.bench(ids=ids, quick=quick)
    return {"rows": rows, "ids": list(ids)}


#: The threading settings compared (environment variables of a fresh process).
THREADING_VARIANTS = (
    (
        "OpenMP, libgomp's default wait policy (spins, then sleeps)",
        {"RODSLEEVE_THREADING_DEFAULTS": "0"},
    ),
    ("OpenMP, OMP_WAIT_POLICY=passive (the project's default)", {"OMP_WAIT_POLICY": "passive"}),
    (
        "workqueue layer (NUMBA_THREADING_LAYER=workqueue)",
        {"NUMBA_THREADING_LAYER": "workqueue", "RODSLEEVE_THREADING_DEFAULTS": "0"},
    ),
)

_THREAD_PROBE = """
import json, os, sys
from dynamics import bench_model as bm
import numba
reps = int(sys.argv[1])
r2 = bm.bench_batch(threads=2, reps=reps)
r1 = bm.bench_batch(threads=1, reps=reps)
print(json.dumps(dict(layer=numba.threading_layer(), two=r2["rod_steps_per_s"],
                      one=r1["rod_steps_per_s"],
                      omp_wait_policy=os.environ.get("OMP_WAIT_POLICY"))))
"""


def _busy_cores(interval=0.5):
    """Cores kept busy by other processes just now (``/proc/stat`` over ``interval`` s), or
    None where unavailable: the contention a measurement meets."""
    import time

    def read():
        with open("/proc/stat") as fh:
            f = [float(x) for x in fh.readline().split()[1:]]
        idle = f[3] + (f[4] if len(f) > 4 else 0.0)
        return sum(f), idle

    try:
        import os

        t0, i0 = read()
        time.sleep(interval)
        t1, i1 = read()
        return round((1.0 - (i1 - i0) / max(t1 - t0, 1e-9)) * (os.cpu_count() or 1), 2)
    except OSError:  # pragma: no cover - not Linux
        return None


def _section_threading(quick, say):
    import json
    import os
    import subprocess
    import sys

    rounds = 1 if quick else 3
    reps = 1 if quick else 3
    out = {
        "variants": [],
        "rounds": rounds,
        "note": "256 rods, N = 3, the standard scene's 400 "
        "steps, step_batch called once per env step; fresh processes; best of the rounds",
    }
    for label, env_vars in THREADING_VARIANTS:
        out["variants"].append(
            {"label": label, "env": env_vars, "two": [], "one": [], "layer": None}
        )
    for rnd in range(rounds):  # interleaved and rotated, so that load changes
        order = out["variants"][rnd % 3 :] + out["variants"][: rnd % 3]  # hit all alike
        for v in order:
            env = {
                k: x
                for k, x in os.environ.items()
                if k
                not in ("OMP_WAIT_POLICY", "NUMBA_THREADING_LAYER", "RODSLEEVE_THREADING_DEFAULTS")
            }
            env.update(v["env"])
            say(f"[threading] {v['label']} (round {rnd + 1}/{rounds})")
            load = os.getloadavg()[0]
            busy = _busy_cores()
            res = subprocess.run(
                [sys.executable, "-c", _THREAD_PROBE, str(reps)],
                env=env,
                capture_output=True,
                text=True,
                timeout=600,
                check=False,
            )
            if res.returncode != 0:
                v.setdefault("errors", []).append(res.stderr.strip().splitlines()[-1:])
                continue
            d = json.loads(res.stdout.strip().splitlines()[-1])
            v["layer"] = d["layer"]
            v["omp_wait_policy"] = d["omp_wait_policy"]
            v["two"].append(d["two"])
            v["one"].append(d["one"])
            v.setdefault("load_average", []).append(round(load, 2))
            v.setdefault("busy_cores_before", []).append(busy)
    for v in out["variants"]:
        v["best_two"] = max(v["two"]) if v["two"] else None
        v["best_one"] = max(v["one"]) if v["one"] else None
    return out


# ============================================================================ targets
def _fmt_rate(x):
    return "-" if x is None else f"{x:,.0f}"


def targets_table(res: dict) -> list:
    """Rows ``{issue, target, measured, met, why}`` for every speed target of issues 3, 4
    and 6 that this run measured (``met``: True, False, or None when not measured)."""
    rows = []
    mod = res.get("model")
    if mod:
        d = next(r for r in mod["single"] if r["n_modes"] == mod["default_n_modes"])
        rows.append(
            {
                "issue": 3,
                "target": "standard scene, one rod: >= 50,000 steps/s at tip error <= 1e-3 lbar",
                "measured": f"{d['steps_per_s']:,.0f} steps/s "
                f"(N = {d['n_modes']}, tip error {d['tip_error']:.1e})",
                "met": d["steps_per_s"] >= 5e4 and d["tip_error"] <= 1e-3,
            }
        )
        b = mod["batch"]
        rows.append(
            {
                "issue": 3,
                "target": "batched, 256 rods, 2 cores: >= 250,000 rod-steps/s",
                "measured": f"{b['rod_steps_per_s']:,.0f} ({b['threads']} threads; 1 "
                f"thread: {mod['batch_1_thread']['rod_steps_per_s']:,.0f})",
                "met": b["rod_steps_per_s"] >= 2.5e5,
            }
        )
        if "speedup_vs_solve_ivp" in mod:
            s = mod["speedup_vs_solve_ivp"]
            best = mod["solve_ivp"]["best"]
            rows.append(
                {
                    "issue": 3,
                    "target": ">= 50x faster than plain solve_ivp at equal error (standard scene)",
                    "measured": f"{s:,.0f}x (solve_ivp "
                    f"{best['method']} rtol {best['rtol']:g}: {best['wall_s']:.2f} s)",
                    "met": s >= 50,
                }
            )
        else:
            s = mod.get("speedup_vs_solve_ivp_lower_bound")
            rows.append(
                {
                    "issue": 3,
                    "target": ">= 50x faster than plain solve_ivp at equal error (standard scene)",
                    "measured": f"> {s:,.0f}x (no solve_ivp run reached the error)",
                    "met": s is not None and s >= 50,
                }
            )
        if "hard" in mod and mod["hard"].get("default"):
            h = mod["hard"]
            c = h.get("cheapest_1e-3")
            rows.append(
                {
                    "issue": 3,
                    "target": "hard scene: cost of 1e-3 lbar over the first 5 T0; "
                    "the defaults' error",
                    "measured": (
                        f"defaults: {h['default']['tip_error']:.1e} lbar at "
                        f"{h['default']['us_per_step']:.1f} us/step; cheapest at 1e-3: "
                        + (
                            "none"
                            if c is None
                            else f"N = {c['n_modes']}, sigma = "
                            f"{c['substep_scale']:g}, {c['us_per_step']:.1f} us/step"
                        )
                    ),
                    "met": None,
                }
            )
    env = res.get("envs")
    if env:
        for r in env["rows"]:
            if "single_steps_per_s" not in r:
                continue
            qs_ = r["model"] == "quasistatic"
            t1, tb = (1e5, 1e6) if qs_ else (3e4, 2e5)
            name = r["env"].split("/")[-1].replace("-v0", "")
            rows.append(
                {
                    "issue": 4,
                    "target": f"{name}, {r['model']}: single >= {t1:,.0f} steps/s",
                    "measured": f"{r['single_steps_per_s']:,.0f}",
                    "met": r["single_steps_per_s"] >= t1,
                }
            )
            for B in (64, 1024):
                k = f"batched_{B}_steps_per_s"
                rows.append(
                    {
                        "issue": 4,
                        "target": f"{name}, {r['model']}: batched {B} >= {tb:,.0f} steps/s",
                        "measured": f"{r[k]:,.0f}",
                        "met": r[k] >= tb,
                    }
                )
            ov = r["python_overhead_us"]
            rows.append(
                {
                    "issue": 4,
                    "target": f"{name}, {r['model']}: Python overhead <= 10 us per step",
                    "measured": f"{ov:.1f} us"
                    + (
                        " (negative: the noise of two timings exceeds the overhead)"
                        if ov < 0
                        else ""
                    ),
                    "met": None if ov < 0 else ov <= 10.0,
                }
            )
    peers = res.get("peers")
    if peers:
        for name, lv in peers["solve_ivp"]["equal_error"].items():
            vals = [r for r in lv if r.get("ratio") is not None]
            if not vals:
                rows.append(
                    {
                        "issue": 6,
                        "target": f"{name}: >= 50x solve_ivp at equal error",
                        "measured": "no common error level",
                        "met": None,
                    }
                )
                continue
            rows.append(
                {
                    "issue": 6,
                    "target": f"{name}: >= 50x solve_ivp at equal error",
                    "measured": "; ".join(
                        f"{r['level']:g}: {'>' if r['ratio_is_lower_bound'] else ''}"
                        f"{r['ratio']:,.0f}x"
                        for r in vals
                    ),
                    "met": _met_at_equal_error(vals, 50.0),
                    "note": _undetermined_note(vals, 50.0, peers["solve_ivp"]),
                }
            )
        c = peers["cantilever"]
        if c.get("pyelastica") == "installed":
            for key, what in (("static", "static tip"), ("frequency", "omega_1")):
                vals = [r for r in c[f"{key}_equal_error"] if r.get("ratio") is not None]
                same = [r for r in c[f"{key}_equal_error_same_route"] if r.get("ratio") is not None]
                rows.append(
                    {
                        "issue": 6,
                        "target": f"cantilever {what}: >= 100x PyElastica at equal error",
                        "measured": "any route: "
                        + "; ".join(f"{r['level']:g}: {r['ratio']:,.0f}x" for r in vals)
                        + " | same route: "
                        + "; ".join(f"{r['level']:g}: {r['ratio']:,.0f}x" for r in same),
                        "met": _met_at_equal_error(vals + same, 100.0),
                    }
                )
        else:
            rows.append(
                {
                    "issue": 6,
                    "target": "cantilever: >= 100x PyElastica at equal error",
                    "measured": str(c.get("pyelastica")),
                    "met": None,
                }
            )
    if "wall_s" in res and res.get("quick") and res.get("sections") == list(SECTIONS):
        rows.append(
            {
                "issue": 6,
                "target": "rodsleeve bench --quick < 2 min",
                "measured": f"{res['wall_s']:.0f} s",
                "met": res["wall_s"] < QUICK_LIMIT_S,
            }
        )
    return rows


def _undetermined_note(vals, target, ivp) -> str:
    """The levels whose ratio is only a lower bound below ``target`` (no ``solve_ivp`` run
    reached them within its budget), said in words; "" when there are none."""
    low = [r for r in vals if r.get("ratio_is_lower_bound") and r["ratio"] < target]
    if not low:
        return ""
    levels = ", ".join(f"{r['level']:g}" for r in low)
    return (
        f"undetermined at {levels}: no solve_ivp run "
        f"reached the level within its {ivp['budget_s']:g} s budget, so the ratio is only "
        "a lower bound"
    )


def _met_at_equal_error(vals, target):
    """False if a measured ratio is below ``target``; True if every measured ratio reaches it
    (and there is one) or, with none measured, every lower bound does; None (undetermined)
    when only lower bounds below the target are known (the peer's budget was too short to
    tell). Lower bounds below the target beside measured ratios are reported, not judged."""
    solid = [r for r in vals if not r.get("ratio_is_lower_bound")]
    lower = [r for r in vals if r.get("ratio_is_lower_bound")]
    if any(r["ratio"] < target for r in solid):
        return False
    if solid:
        return True
    if lower and all(r["ratio"] >= target for r in lower):
        return True
    return None


# ============================================================================ auto's table
def model_error_rows(speed_error: dict) -> list:
    """The rows of ``envs/data/model_errors.json`` (format of :mod:`envs.fidelity`): every
    quasistatic and modal run at the default Newton tolerance, ``error`` its largest tip
    distance to the converged reference [lbar] over the scene (an event missed or added
    counts as an infinite error and the run is left out), ``cost_us`` its microseconds per env
    step; ``ramp_time`` the scene's (0 for the step load, which no env can produce). Extra keys
    (``scene``, ``alpha_deg``, ``q``, ``p_final``) document the row; the reader ignores them."""
    import math

    from dynamics.model import DEFAULT_SETTINGS

    rows = []
    for r in speed_error["rows"]:
        if r["model"] not in ("quasistatic", "modal") or not r["success"] or r["over_budget"]:
            continue
        if r["model"] == "modal" and r["newton_tol"] != DEFAULT_SETTINGS["newton_tol"]:
            continue
        e = r["errors"]
        if e["tip"] is None or (e["event_time"] is not None and not math.isfinite(e["event_time"])):
            continue
        sc = speed_error["scenes"][r["scene"]]
        rows.append(
            {
                "model": r["model"],
                "n_modes": int(r["n_modes"]),
                "substep_scale": float(r["substep_scale"]),
                "dt": float(r["dt"]),
                "ramp_time": float(sc["ramp_time"]),
                "error": float(e["tip"]),
                "cost_us": round(float(r["us_per_step"]), 3),
                "scene": r["scene"],
                "alpha_deg": sc["alpha_deg"],
                "q": sc["q"],
                "p_final": round(sc["p_final"], 6),
            }
        )
    return rows


# ============================================================================ running
def run_bench(args: argparse.Namespace) -> int:
    import sys
    import time

    from dynamics.bench_speed_error import machine_info

    sections = list(args.only) if args.only else list(SECTIONS)
    sections = [s for s in SECTIONS if s in sections]
    say = _say(False)
    t0 = time.perf_counter()
    res = {
        "quick": bool(args.quick),
        "sections": sections,
        "command": _command(args),
        "machine_start": machine_info(),
    }
    se = None
    res["section_wall_s"] = {}

    def timed(name, fn, *a):
        ts = time.perf_counter()
        out = fn(args.quick, say, *a)
        res["section_wall_s"][name] = round(time.perf_counter() - ts, 2)
        return out

    if "oracle" in sections:
        res["oracle"] = timed("oracle", _section_oracle)
    if "speed_error" in sections:
        se = timed("speed_error", _section_speed_error)
        res["speed_error"] = se
    if "model" in sections:
        res["model"] = timed("model", _section_model, se)
    if "peers" in sections:
        res["peers"] = timed("peers", _section_peers, se)
    if "envs" in sections:
        res["envs"] = timed("envs", _section_envs)
    if "threading" in sections:
        res["threading"] = timed("threading", _section_threading)
    res["wall_s"] = time.perf_counter() - t0
    res["machine_end"] = machine_info()
    # peak RSS of this process (the benchmark, PyElastica included; the oracle and threading
    # probes run in child processes of their own), recorded here so that a page re-rendered
    # from bench.json in another process reports the run's figure, not its own
    res["peak_rss_mb"] = round(_rss_mb(), 1)
    res["targets"] = targets_table(res)
    if se:
        se.pop("_reference_runs", None)
    if args.json:
        from dynamics.jsonio import dumps

        print(dumps(res, default=_json_default))
    else:
        print_all(res)
    if args.out or args.write_docs:
        write_outputs(res, args.out, args.write_docs)
    sys.stdout.flush()
    return 0


def _json_default(x):
    import numpy as np

    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return str(x)


def _command(args) -> str:
    parts = ["rodsleeve bench"]
    if args.quick:
        parts.append("--quick")
    if args.only:
        parts.append("--only " + " ".join(args.only))
    if args.write_docs:
        parts.append("--write-docs")
    return " ".join(parts)


def print_all(res: dict) -> None:
    """Every section's tables, then the targets."""
    if "oracle" in res:
        from dynamics import bench_oracle

        print("=" * 100)
        bench_oracle.print_rows(res["oracle"]["rows"])
        s = res["oracle"]["stability"]
        print(
            f"stability oracle (paper's states): three lowest omega^2 {s['three_lowest_us']:.0f}"
            f" us, lowest {s['lowest_us']:.0f} us, is_stable {s['is_stable_us']:.0f} us, "
            f"spectral {s['spectral_us']:.0f} us"
        )
    if "speed_error" in res:
        from dynamics import bench_speed_error as bse

        print("=" * 100)
        bse.print_report(res["speed_error"])
    if "model" in res:
        from dynamics import bench_model as bm

        print("=" * 100)
        mod = dict(res["model"])
        bm._print(mod)
        print(f"  (tip errors against {mod['reference']})")
    if "peers" in res:
        from dynamics import bench_peers as bp

        print("=" * 100)
        bp.print_report(res["peers"])
    if "envs" in res:
        print("=" * 100)
        for r in res["envs"]["rows"]:
            if "render_ms_per_frame_400x400" in r:
                print(f"render: {r['render_ms_per_frame_400x400']:.3f} ms per 400x400 frame")
                continue
            print(
                f"{r['env']:26s} {r['model']:11s} single {r['single_steps_per_s']:9.0f}/s "
                f"(wrapped {r['wrapped_steps_per_s']:8.0f}/s, kernel "
                f"{r['kernel_steps_per_s']:9.0f}/s, overhead {r['python_overhead_us']:5.2f} "
                f"us)  batched 64: {r['batched_64_steps_per_s']:9.0f}/s  1024: "
                f"{r['batched_1024_steps_per_s']:9.0f}/s  [{r['threads']} threads]"
            )
    if "threading" in res:
        print("=" * 100)
        th = res["threading"]
        print(f"threading ({th['note']}), rod-steps/s, best of {th['rounds']} round(s):")
        for v in th["variants"]:
            print(
                f"  {v['label']:62s} 2 threads {_fmt_rate(v['best_two']):>9s}  1 thread "
                f"{_fmt_rate(v['best_one']):>9s}  [layer {v['layer']}; cores busy before: "
                f"{v.get('busy_cores_before')}]"
            )
    print("=" * 100)
    print(
        f"targets ({'quick' if res['quick'] else 'full'} run, {res['wall_s']:.0f} s, load "
        f"average {res['machine_start']['load_average']} -> "
        f"{res['machine_end']['load_average']}):"
    )
    if res.get("section_wall_s"):
        print(
            "  sections [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in res["section_wall_s"].items())
        )
    for t in res["targets"]:
        met = {True: "met", False: "MISSED", None: "(figure)"}[t["met"]]
        print(
            f"  issue {t['issue']}: {t['target']:70s} {met:8s} {t['measured']}"
            + (f"  [{t['note']}]" if t.get("note") else "")
        )


def write_outputs(res: dict, out_dir, write_docs: bool) -> None:
    """``bench.json``, ``model_errors.json``, ``benchmarks.md`` and the figures into
    ``out_dir``; with ``write_docs`` also into the source tree (docs/, envs/data/)."""
    import json
    import pathlib

    targets = []
    if out_dir:
        d = pathlib.Path(out_dir)
        targets.append(
            (
                d / "benchmarks.md",
                d / "figures",
                d / "model_errors.json",
                d / "bench.json",
                "figures",
            )
        )
    if write_docs:
        root = pathlib.Path(__file__).resolve().parents[1]
        targets.append(
            (
                root / "docs" / "benchmarks.md",
                root / "docs" / "figures",
                root / "envs" / "data" / "model_errors.json",
                None,
                "figures",
            )
        )
    for md, figs, table, raw, rel in targets:
        figs.mkdir(parents=True, exist_ok=True)
        table.parent.mkdir(parents=True, exist_ok=True)
        names = make_figures(res, figs)
        md.write_text(markdown(res, {k: f"{rel}/{v}" for k, v in names.items()}))
        if "speed_error" in res:
            table.write_text(json.dumps(model_error_rows(res["speed_error"]), indent=1) + "\n")
        if raw is not None:
            from dynamics.jsonio import dumps

            raw.write_text(dumps(res, default=_json_default))


# ============================================================================ figures
_FAMILY_STYLE = {
    "quasistatic": {"marker": "s", "color": "tab:gray"},
    "modal default": {"marker": "o", "color": "tab:blue"},
    "modal fine": {"marker": "o", "color": "tab:cyan"},
    "modal substeps": {"marker": "^", "color": "tab:green"},
    "modal dt": {"marker": "v", "color": "tab:olive"},
    "reference": {"marker": "*", "color": "tab:red"},
    "solve_ivp": {"marker": "x", "color": "tab:purple"},
}


def _family(row, se_plan=None):
    from dynamics.model import DEFAULT_SETTINGS

    if row["model"] == "quasistatic":
        return "quasistatic"
    if row["model"] == "reference":
        return "reference"
    if row["model"] == "solve_ivp":
        return "solve_ivp"
    if row["dt"] != 0.05:
        return "modal dt"
    if row["newton_tol"] != DEFAULT_SETTINGS["newton_tol"]:
        return "modal fine"
    if row["substep_scale"] == DEFAULT_SETTINGS["substep_scale"]:
        return "modal default"
    return "modal substeps"


def make_figures(res: dict, fig_dir) -> dict:
    """Small PNGs (matplotlib, Agg): error against cost per scene, the rates, the cantilever
    against PyElastica. Returns ``{key: file name}``."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    names = {}
    se = res.get("speed_error")
    peers = res.get("peers")
    if se:
        scenes = list(se["scenes"])
        ncol = 3
        nrow = math.ceil(len(scenes) / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(11, 3.3 * nrow), squeeze=False)
        ivp_rows = peers["solve_ivp"]["rows"] if peers else []
        for ax, name in zip(axes.flat, scenes):
            K = se["scenes"][name]["t_end"] / 0.05
            seen = set()
            for r in [x for x in se["rows"] if x["scene"] == name] + [
                x for x in ivp_rows if x["scene"] == name
            ]:
                e = r["errors"]["tip"]
                if e is None or r["over_budget"]:
                    continue
                fam = _family(r)
                st = _FAMILY_STYLE[fam]
                cost = (
                    r["us_per_step"]
                    if r["model"] in ("quasistatic", "modal")
                    else r["wall_s"] * 1e6 / K
                )
                ax.loglog(
                    cost,
                    max(e, 1e-9),
                    linestyle="none",
                    ms=5,
                    alpha=0.8,
                    label=fam if fam not in seen else None,
                    **st,
                )
                seen.add(fam)
                if fam == "modal default":
                    ax.annotate(
                        str(r["n_modes"]),
                        (cost, max(e, 1e-9)),
                        fontsize=6,
                        xytext=(2, 2),
                        textcoords="offset points",
                    )
            ax.set_title(name, fontsize=9)
            ax.set_xlabel("cost [us per 0.05 T0 env step]", fontsize=8)
            ax.set_ylabel("max tip error [lbar]", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(True, which="major", alpha=0.3)
        for ax in list(axes.flat)[len(scenes) :]:
            ax.axis("off")
        handles = {}
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(lab, h)
        fig.legend(
            handles.values(),
            handles.keys(),
            loc="lower right",
            fontsize=8,
            bbox_to_anchor=(0.98, 0.05),
        )
        fig.tight_layout()
        names["error_cost"] = "bench_error_cost.png"
        fig.savefig(fig_dir / names["error_cost"], dpi=80)
        plt.close(fig)
        # rates
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2))
        for name, pts in se["summary"]["rate_modes"].items():
            pts = [(N, e) for N, e in pts if e]
            if pts:
                a1.semilogy(*zip(*pts), "o-", ms=4, label=name)
        a1.set_xlabel("N (modes)", fontsize=8)
        a1.set_ylabel("max tip error [lbar]", fontsize=8)
        a1.set_title("spatial error (reference substeps)", fontsize=9)
        for name, pts in se["summary"]["rate_order"].items():
            pts = [(s_, e) for s_, e in pts if e]
            if pts:
                a2.loglog(*zip(*pts), "o-", ms=4, label=name)
        if se["summary"]["rate_order"]:
            s_ = [0.05, 0.0125]
            a2.loglog(s_, [2e-5 * (x / 0.05) ** 2 for x in s_], "k--", lw=0.8, label="slope 2")
        a2.set_xlabel("substep scale sigma (h <= sigma L^2)", fontsize=8)
        a2.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        a2.set_title("time-stepping error, N = 4", fontsize=9)
        for a in (a1, a2):
            a.legend(fontsize=7)
            a.tick_params(labelsize=7)
            a.grid(True, alpha=0.3)
        fig.tight_layout()
        names["rates"] = "bench_rates.png"
        fig.savefig(fig_dir / names["rates"], dpi=80)
        plt.close(fig)
    if peers:
        c = peers["cantilever"]
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
        for ax, key, title in (
            (axes[0], "static", "static tip error [lbar]"),
            (axes[1], "frequency", "omega_1^2 relative error"),
        ):
            for route, st in (
                ("static solve", {"marker": "o", "color": "tab:blue"}),
                ("linearization", {"marker": "o", "color": "tab:blue"}),
                ("damped dynamics", {"marker": "^", "color": "tab:green"}),
                ("free vibration", {"marker": "^", "color": "tab:green"}),
            ):
                pts = [
                    (r["wall_s"], max(r["error"], 1e-16))
                    for r in c[key]
                    if r["tool"] == "ours" and r["route"] == route
                ]
                if pts:
                    ax.loglog(*zip(*pts), linestyle="none", ms=5, label=f"ours: {route}", **st)
            pts = [(r["wall_s"], r["error"]) for r in c[key] if r["tool"] == "pyelastica"]
            if pts:
                ax.loglog(*zip(*pts), "s", color="tab:red", ms=5, label="PyElastica")
            ax.set_xlabel("wall time [s]", fontsize=8)
            ax.set_title(title, fontsize=9)
            ax.legend(fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        names["cantilever"] = "bench_cantilever.png"
        fig.savefig(fig_dir / names["cantilever"], dpi=80)
        plt.close(fig)
    return names


# ============================================================================ the document
#: Threading figures measured by hand under another condition than the run's (the run that
#: writes the document measures only the load it meets). Update when re-measured.
THREADING_NOTE = (
    "Measured besides (the threading section of `rodsleeve bench --quick`, 2026-12-14, both "
    "cores busy with other users' jobs, 1.96-2.0 cores busy before each probe), rod-steps/s at "
    "2 threads: libgomp's default 31,699 and 32,323, `OMP_WAIT_POLICY=passive` 101,508 and "
    "144,197, workqueue 126,281 and 135,064 (1 thread: 121,566-138,731 for all three). In an "
    "earlier full run the same day (load average 1.8): default "
    "622,736, passive 628,318, workqueue 478,762 (1 thread 271,870-344,082; the other users' "
    "jobs were restarting then, cores-busy not sampled). So passive is "
    "3-4.5x the default under contention and equal to it on free cores; workqueue matches "
    "passive under contention but was 24 % slower on free cores."
)

#: Timings of ``rodsleeve bench --quick`` measured by hand (they cannot be measured by the run
#: that writes the document; wall time of the whole command, 2 cores shared with other users'
#: jobs): warm numba cache (PyElastica installed and not), and the CI case: cold cache
#: (``NUMBA_CACHE_DIR`` pointed at an empty folder) without PyElastica. Update when re-measured.
QUICK_TIMINGS = {
    "warm_s": (49.1, 95.5),
    "warm_load": "1.7-2.3",
    "warm_no_pyelastica_s": (51.8, 89.3),
    "cold_no_pyelastica_s": 115.7,
    "cold_load": "2.6 -> 1.9",
    "cold_earlier_s": 180.2,
    "date": "2026-12-14",
}


def _e(x, spec=".1e"):
    import math

    if x is None:
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return format(x, spec)


def _closed_form_cell(v) -> str:
    """``static tip error / omega_1^2 relative error`` of one N, or ``-``."""
    return "-" if v is None else f"{_e(v['static_tip'])} / {_e(v['omega2_rel'])}"


def _table(head, rows) -> list:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def _why(t, res) -> str:
    """A sentence on why a target was missed, from the measured figures."""
    tgt = t["target"]
    mod = res.get("model") or {}
    load = res["machine_start"]["load_average"]
    if t["issue"] == 3 and "batched" in tgt:
        one = mod["batch_1_thread"]["rod_steps_per_s"]
        return (
            f"one thread gives {one:,.0f} rod-steps/s ({1e6 / one:.1f} us per rod-step), so "
            f"two free cores give about {2 * one:,.0f}; during this run the load average "
            f"was {load[0]:.1f} on 2 cores (other users' jobs were running), so the second "
            "thread had no core of its own (section Threading)."
        )
    if t["issue"] == 4:
        env = res["envs"]
        row = next(
            (
                r
                for r in env["rows"]
                if "single_steps_per_s" in r
                and tgt.startswith(r["env"].split("/")[-1].replace("-v0", ""))
                and f", {r['model']}:" in tgt
            ),
            None,
        )
        if row is None:
            return ""
        k = row["kernel_steps_per_s"]
        if 1e6 / k > 30.0:
            slow = (
                " (the benchmark's action drives this rod toward full insertion, where the "
                "substeps grow like 1/L^2: docs/envs.md)"
            )
        else:
            slow = ""
        if "batched" in tgt:
            return (
                f"the compiled step alone runs {k:,.0f} steps/s on one core "
                f"({1e6 / k:.1f} us){slow}, so two cores give at most ~{2 * k:,.0f} "
                "rod-steps/s before any overhead, and less with the load of the run "
                f"({load[0]:.1f})."
            )
        if "single" in tgt:
            return (
                f"the compiled step alone runs {k:,.0f} steps/s{slow}; the env adds "
                f"{row['python_overhead_us']:.1f} us of Python per step; load "
                f"{load[0]:.1f} during the run."
            )
        if "overhead" in tgt:
            return (
                "the overhead is the difference of two timings on a loaded machine "
                f"(load {load[0]:.1f}); rerun to separate noise from cost."
            )
    if t["issue"] == 6 and "solve_ivp" in tgt:
        name = tgt.split(":")[0]
        se, pe = res.get("speed_error") or {}, res.get("peers") or {}
        ref = se.get("references", {}).get(name, {})
        lv = pe.get("solve_ivp", {}).get("equal_error", {}).get(name, [])
        low = [
            r
            for r in lv
            if r.get("ratio") is not None and not r["ratio_is_lower_bound"] and r["ratio"] < 50
        ]
        if not low:
            return ""
        r = min(low, key=lambda x: x["ratio"])
        peer = next(
            (
                x
                for x in pe["solve_ivp"]["rows"]
                if x["scene"] == name and x["label"] == r["peer"]["label"] and not x["over_budget"]
            ),
            None,
        )
        ours_row = next(
            (
                x
                for x in se.get("rows", [])
                if x["scene"] == name and x["label"] == r["ours"]["label"]
            ),
            None,
        )
        K = ours_row["steps"] if ours_row else None
        txt = (
            f"the outside part stays long here (L >= {ref.get('outside_length_min', 0):.2f} "
            "lbar), so the equations are not stiff and an explicit method's step is set by "
            "accuracy, not stability: "
        )
        if peer is not None and peer["nfev"]:
            txt += (
                f"{peer['label']} needs {peer['nfev']:,} right-hand-side calls "
                f"({peer['wall_s'] / peer['nfev'] * 1e6:.0f} us each, mostly Python) for "
                f"{peer['wall_s']:.2f} s, "
            )
        txt += (
            f"while our cheapest run within {r['level']:g} ({r['ours']['label']}) costs "
            f"{r['ours']['cost'] * 1e3:.2f} ms"
            + (f" for its {K} env steps" if K else "")
            + f": {r['ratio']:.0f}x. The implicit step is built for the stiff scenes (the "
            "ratio is hundreds there); on a non-stiff scene its Newton iterations cost more "
            "per unit of simulated time than the few explicit stages need."
        )
        return txt
    if t["issue"] == 6 and "quick" in tgt:
        return f"load average {load[0]:.1f} during the run (2 cores)."
    return ""


def markdown(res: dict, figs: dict) -> str:
    """``docs/benchmarks.md`` from the results of one run."""
    import datetime
    import math

    L = []
    w = L.append
    mi = res["machine_start"]
    me = res["machine_end"]
    pe_ver = None
    if res.get("peers"):
        pe_ver = res["peers"]["cantilever"].get("pyelastica_version")
    w("# Benchmarks (issue 6): speed against error, peers side by side")
    w("")
    w(
        f"Generated by `{res['command']}` on {datetime.date.today().isoformat()} "
        f"({'quick' if res['quick'] else 'full'} run, {res['wall_s'] / 60:.1f} min); do not edit "
        "by hand: rerun the command (`envs/cli_bench.py` writes this page, the figures "
        "`docs/figures/bench_*.png` and `envs/data/model_errors.json`)."
    )
    w("")
    w(
        f"Machine: {mi['cores']} cores ({mi['cpu']}), shared with other users' jobs; Python "
        f"{mi['python']}, numpy {mi['numpy']}, scipy {mi['scipy']}, numba {mi['numba']} "
        f"({me['threading_layer']} threading layer, OMP_WAIT_POLICY={me['omp_wait_policy']}, "
        f"{me['numba_threads']} threads), PyElastica {pe_ver or 'not installed'}. Load average "
        f"(1, 5, 15 min) {mi['load_average']} at the start and {me['load_average']} at the end: "
        "timings move by tens of percent between runs; the figures of one run are to be "
        "compared with each other (ratios), each the best of repeats."
    )
    w("")
    w(
        "Units: lengths in `lbar`, time in `T0 = lbar^2 sqrt(gamma/B)`, loads `p = P/(k lbar)`, "
        "energies in `B/lbar`; *tip error* is the largest distance between the tip and the "
        "converged reference's over the scene [lbar]; *cost* is microseconds per env step of "
        "0.05 T0 of the compiled loop for one rod (an env adds its Python overhead, section "
        "Environments)."
    )
    w("")
    # ---------------------------------------------------------------- targets
    w("## The speed targets (issues 3, 4, 6)")
    w("")
    rows = []
    whys = []
    for t in res["targets"]:
        met = {True: "met", False: "**missed**", None: "(figure)"}[t["met"]]
        rows.append((t["issue"], t["target"], t["measured"], met))
        if t["met"] is False:
            y = _why(t, res)
            if y:
                whys.append(f"- issue {t['issue']}, {t['target']}: {y}")
    L += _table(("issue", "target", "measured", ""), rows)
    if whys:
        w("Why the missed ones are missed:")
        w("")
        L += whys
        w("")
    notes = [
        f"- issue {t['issue']}, {t['target']}: {t['note']}."
        for t in res["targets"]
        if t.get("note")
    ]
    if notes:
        w(
            "Judged on the levels measured: a `>` ratio is a lower bound (no peer run reached "
            "the level within its budget); *met*: every measured ratio reaches the target (with "
            "none measured: every lower bound does); *(figure)*: undetermined, only lower bounds "
            "are known and some are below the target. The levels left undetermined:"
        )
        w("")
        L += notes
        w("")
    qt = QUICK_TIMINGS
    if qt.get("warm_s"):
        w(
            f"`rodsleeve bench --quick` (measured by hand, {qt['date']}, wall time of the whole "
            "command on the 2 shared cores): "
            f"{qt['warm_s'][0]:.0f}-{qt['warm_s'][1]:.0f} s with a warm numba cache (load average "
            f"{qt['warm_load']}; without PyElastica {qt['warm_no_pyelastica_s'][0]:.0f}-"
            f"{qt['warm_no_pyelastica_s'][1]:.0f} s). The CI case, a cold numba cache and no "
            f"PyElastica: {qt['cold_no_pyelastica_s']:.0f} s (load average {qt['cold_load']}); "
            f"an earlier cold run under more load took {qt['cold_earlier_s']:.0f} s (with 10 s "
            "more work: the quick reference's budget was 15 s then, 5 s now). Compiling the "
            "project's numba kernels takes about 60-90 s of a cold run, so on a cold and busy "
            "machine the two minutes can be exceeded (the speed-error and peer runs compile their "
            "kernels before they are timed; a cold run's timings are still noisier)."
        )
        w("")
    # ---------------------------------------------------------------- threading
    th = res.get("threading")
    if th:
        w("## Threading: numba's layer and OpenMP's wait policy")
        w("")
        w(
            "256 rods, N = 3, the standard scene's 400 steps, `step_batch` called once per env "
            f"step, each setting in a fresh process; rod-steps per second in {th['rounds']} "
            "round(s), the settings interleaved; *cores busy* is the CPU use of other processes "
            "over the half second before each measurement (2 = both cores taken)."
        )
        w("")
        L += _table(
            (
                "setting",
                "layer",
                "2 threads, each round (cores busy before it)",
                "1 thread, each round",
            ),
            [
                (
                    v["label"],
                    v["layer"],
                    "; ".join(
                        f"{_fmt_rate(x)} ({b})"
                        for x, b in zip(
                            v["two"], v.get("busy_cores_before") or [None] * len(v["two"])
                        )
                    ),
                    "; ".join(_fmt_rate(x) for x in v["one"]),
                )
                for v in th["variants"]
            ],
        )
        w(
            "Compare values measured with the same number of busy cores: the best of the "
            "rounds mostly tells which round found the machine free."
        )
        w("")
        if THREADING_NOTE:
            w(THREADING_NOTE)
            w("")
        w(
            "The batched kernels (`step_batch`, the vector envs) use numba's OpenMP layer. "
            "libgomp's default wait policy lets a thread spin after a parallel region before "
            "it sleeps; on a machine whose other core is busy, the spinning thread and the "
            "other job take turns on that core and each env step waits for the slower thread. "
            "`OMP_WAIT_POLICY=passive` makes idle threads sleep at once. "
            "`dynamics/__init__.py` therefore sets `OMP_WAIT_POLICY=passive` with "
            "`os.environ.setdefault` before numba or OpenMP initialize (a value set by the user "
            "wins; `RODSLEEVE_THREADING_DEFAULTS=0` leaves OpenMP's own default). The workqueue "
            "layer does about as well under contention but is not safe for concurrent parallel "
            "calls from several Python threads, so the OpenMP layer stays."
        )
        w("")
    # ---------------------------------------------------------------- scenes
    se = res.get("speed_error")
    if se:
        w("## Scenes and the converged references")
        w("")
        w(
            "All at `q = 0.3, lhat = 0.5`; the rod starts straight, unloaded and at rest; env "
            "step 0.05 T0. Each scene's converged reference is the Ritz model with many modes "
            "and tiny substeps (`h <= sigma L^2`) and a Newton tolerance of 1e-12 on a 0.025 T0 "
            "grid; its own error is estimated against 4 more modes and half the substep "
            "(full runs)."
        )
        w("")
        srows = []
        for name, sc in se["scenes"].items():
            ref = se["references"][name]
            chk = ref.get("self_check")
            srows.append(
                (
                    f"`{name}`",
                    sc["title"],
                    f"{sc['alpha_deg']:g}",
                    f"{sc['damping']:g}",
                    ref["label"],
                    f"{ref['wall_s']:.1f} s",
                    "-" if not chk else f"{_e(chk['tip'])} / {_e(chk['l_in'])}",
                )
            )
        L += _table(
            (
                "scene",
                "load history",
                "alpha [deg]",
                "c",
                "converged reference",
                "its cost",
                "its error: tip / l_in",
            ),
            srows,
        )
        w(
            "Errors (columns of the tables below): *tip* and *l_in* [lbar] against the "
            "converged reference; *energy* `max |E - E_ref| / max |E_ref|`; *drift* the closed "
            "form's `max |E(t) - E(0)| / |E(0)|` where the energy is conserved (step load: "
            "constant load, no damping); *t_event* the error of the ejection time [T0]. *T0/s* "
            "is simulated time per wall-clock second; *peak kB* the peak traced memory of a "
            "run (tracemalloc: the buffers of the run; the compiled kernels allocate nothing; "
            "process peak RSS "
            + (f"{res['peak_rss_mb']:.0f} MB" if res.get("peak_rss_mb") else "not recorded")
            + " for the whole benchmark, "
            "PyElastica included)."
        )
        w("")
        if figs.get("error_cost"):
            w(f"![error against cost]({figs['error_cost']})")
            w("")
        w(
            "The models: `quasistatic` (the oracle's stable equilibria at each step: no "
            "dynamics; its error is the scene's whole dynamic response); `modal N, sigma, dt` "
            "(the Ritz model with the env integrator: two-stage Gauss with substeps "
            "`h <= sigma L^2`; default `sigma = 0.3`, Newton tolerance 2e-5 per T0, `tol 1e-12` "
            "where tighter); `reference` (scipy's DOP853 at rtol 1e-11 on the N = 12 model, the "
            'project\'s `simulate(method="reference")`, with a wall-clock budget: `>` marks a '
            "lower bound)."
        )
        w("")
        for name in se["scenes"]:
            w(f"### `{name}`")
            w("")
            trs = []
            for r in se["rows"]:
                if r["scene"] != name:
                    continue
                e = r["errors"]
                cost = (">" if r["over_budget"] else "") + f"{r['us_per_step']:,.1f}"
                trs.append(
                    (
                        r["label"],
                        _e(e["tip"]),
                        _e(e["l_in"]),
                        _e(e["energy"]),
                        _e(e["energy_drift"]),
                        _e(e["event_time"]),
                        cost,
                        f"{r['sim_time_per_s']:,.0f}",
                        "-" if r["peak_bytes"] is None else f"{r['peak_bytes'] / 1024:.0f}",
                        f"{r['substeps_per_step']:.1f}",
                    )
                )
            L += _table(
                (
                    "model",
                    "tip",
                    "l_in",
                    "energy",
                    "drift",
                    "t_event",
                    "us/step",
                    "T0/s",
                    "peak kB",
                    "substeps/step",
                ),
                trs,
            )
        # ------------------------------------------------------------ which model
        w("## Which model is good enough for a scene")
        w("")
        w(
            "The cheapest measured configuration (env step 0.05 T0) whose tip error over the "
            "scene is within each tolerance:"
        )
        w("")
        levels = list(next(iter(se["summary"]["cheapest"].values())).keys())
        crs = []
        for name, ch in se["summary"]["cheapest"].items():
            crs.append(
                [f"`{name}`"]
                + [
                    "none measured"
                    if v is None
                    else f"{v['label'].replace('modal ', '')} ({v['us_per_env_step']:,.1f} us)"
                    for v in ch.values()
                ]
            )
        L += _table(["scene"] + [f"tip <= {x}" for x in levels], crs)
        from .base import REFERENCE_MODES, REFERENCE_SUBSTEP_SCALE
        from .fidelity import choose_model

        tab = model_error_rows(se)
        fastest = 1.0 / (math.cos(math.radians(20.0)) * 1.0)  # default env: max_load_rate 1
        picks = []
        for tol in (0.3, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 1e-5):
            c = choose_model(tol, dt=0.05, ramp_time=fastest, rows=tab)
            if c.kind == "reference":  # the fallback: nothing measured meets tol
                picks.append(
                    (
                        f"{tol:g}",
                        "reference (fallback)",
                        c.n_modes,
                        _e(c.substep_scale, "g"),
                        "none measured within",
                        "-",
                    )
                )
                continue
            picks.append(
                (
                    f"{tol:g}",
                    c.kind,
                    c.n_modes if c.kind != "quasistatic" else "-",
                    _e(c.substep_scale, "g") if c.kind != "quasistatic" else "-",
                    _e(c.error),
                    _e(c.cost_us, ".1f"),
                )
            )
        w(
            '`model="auto"` reads these rows from `envs/data/model_errors.json` '
            f"({len(tab)} rows: every quasistatic and modal run at the default Newton "
            "tolerance; the step load's rows have `ramp_time = 0`, a scene no env with a "
            "finite load rate produces). For an env it takes the rows at its `dt` whose ramp "
            "it can produce (every ramp scene here: the default env ramps to full insertion "
            "in 1.06 T0 at full rate), a configuration's worst error and cost over them, "
            "and the cheapest within `tolerance`. Its choices for the default env (dt = 0.05):"
        )
        w("")
        L += _table(
            (
                "tolerance [lbar]",
                "model",
                "N",
                "substep scale",
                "worst tip error",
                "worst cost [us/step]",
            ),
            picks,
        )
        ramps = sorted({r["ramp_time"] for r in tab if r["ramp_time"] > 0})
        qsw = max(
            (r for r in tab if r["model"] == "quasistatic" and r["ramp_time"] >= fastest),
            key=lambda r: r["error"],
            default=None,
        )
        qs_txt = (
            ""
            if qsw is None
            else (
                f"The quasistatic model's worst error over these scenes is {qsw['error']:.2f} "
                f"lbar (`{qsw['scene']}`; its error is the whole dynamic response), so it is "
                "chosen only for a tolerance above that. "
            )
        )
        w(
            "Where no measured configuration meets the tolerance, `auto` falls back to the "
            'env\'s `model="reference"` settings (the modal model with N = '
            f"{REFERENCE_MODES}, substep scale {REFERENCE_SUBSTEP_SCALE:g}), whose own error "
            f"is in the tables above (its row `N={REFERENCE_MODES}, "
            f"sigma={REFERENCE_SUBSTEP_SCALE:g}`): the "
            "fallback is the most accurate env fidelity, not a guarantee of the tolerance. "
            + qs_txt
            + "The measured ramps take "
            + ", ".join(f"{x:g}" for x in ramps)
            + " T0; an env that ramps faster (the default can in 1.06 T0) is judged by these "
            "slower scenes, so its error can exceed the tabulated worst case."
        )
        w("")
        # ------------------------------------------------------------ rates
        from dynamics import bench_speed_error as bse

        cl = bse.RATE_CLAIMS
        w("## Convergence: the rates the tests check")
        w("")
        if figs.get("rates"):
            w(f"![rates]({figs['rates']})")
            w("")
        fac2, facd = [], []
        for k, pts in se["summary"]["rate_modes"].items():
            e_ = {int(N): x for N, x in pts if x}
            if k == "step_load":
                facd += [e_[N] / e_[2 * N] for N in e_ if N >= 4 and 2 * N in e_]
            else:
                above_ = cl["modes_floor"] * cl["modes_factor_per_two"]
                fac2 += [e_[N] / e_[N + 2] for N in e_ if N + 2 in e_ and e_[N] > above_]
        w(
            "**In N** (spatial error alone: each N at the scene's reference substeps and "
            "tolerance against the reference): spectral on the smooth scenes, the tip error "
            f"falls at least {cl['modes_factor_per_two']:g}x for every two added modes, checked "
            f"where the error at N is above {cl['modes_floor'] * cl['modes_factor_per_two']:g} "
            f"lbar (the factor times {cl['modes_floor']:g} lbar, the floor of the comparison: the "
            "references' own error)"
            + (f"; measured in this run {min(fac2):.0f}x to {max(fac2):.0f}x" if fac2 else "")
            + "; algebraic after a step load, which excites every mode "
            f"(at least {cl['modes_step_factor_per_doubling']:g}x per doubling of N from N = 4 "
            "on" + (f"; measured {min(facd):.0f}x to {max(facd):.0f}x" if facd else "") + ")."
        )
        w("")
        rm = se["summary"]["rate_modes"]
        Ns = sorted({N for pts in rm.values() for N, _ in pts})
        L += _table(
            ["scene"] + [f"N={N}" for N in Ns],
            [[f"`{name}`"] + [_e(dict(pts).get(N)) for N in Ns] for name, pts in rm.items() if pts],
        )
        ro_ = {k: dict(v) for k, v in se["summary"]["rate_order"].items() if v}
        smooth_ = [k for k in ro_ if k != "step_load"]
        step_ = ro_.get("step_load", {})
        if all(x in step_ for x in (0.05, 0.025, 0.0125)):
            step_txt = (
                " After the step load the rate is lower, about `h^1.2` (in this run "
                f"{step_[0.05] / step_[0.025]:.1f}x and {step_[0.025] / step_[0.0125]:.1f}x per "
                f"halving, {step_[0.05] / step_[0.0125]:.1f}x for the two): the sudden load "
                "excites every mode, the highest ones are far from resolved, and the claim is "
                "not made there."
            )
        else:
            step_txt = ""
        w(
            "**In the time step** (N = 4, Newton tolerance 1e-12, against N = 4 with substeps "
            "`0.0005 L^2`, so the spatial error cancels): on the smoothly loaded scenes the tip "
            "error falls about like `h^2` (two-stage Gauss is of order 4, but the higher Ritz "
            "modes are stiff, `h omega_N >> 1`, and an implicit Runge-Kutta method then "
            "converges at its stage order, 2; with every mode resolved it is order 4: N = 2 on "
            "`fast_ramp` gains 14x and 15x per halving from sigma = 0.025 to 0.00625, measured "
            "outside this run). Tested on "
            + ", ".join(f"`{k}`" for k in smooth_)
            + f": each halving of `sigma` from 0.05 to 0.0125 gains at least "
            f"{cl['substep_factor_per_halving']:g}x, the two together at least "
            f"{cl['substep_factor_two_halvings']:g}x (`h^1.5`)." + step_txt + " Without "
            "substeps (`h = dt`) the error falls with `dt` only once the ringing of the short "
            "outside part is nearly resolved: tested on `fast_ramp` and `ejecting`, at least "
            f"{cl['dt_factor_last_halving']:g}x from dt = 0.05 to 0.025; on `slow_ramp` it stays "
            "at the ringing's amplitude (`h omega_1 > 2` at L = 0.2) -- the reason the substep "
            "scales with `L^2`."
        )
        w("")
        ro = se["summary"]["rate_order"]
        sig = sorted({s_ for pts in ro.values() for s_, _ in pts}, reverse=True)
        if sig:
            L += _table(
                ["scene"] + [f"sigma={x:g}" for x in sig],
                [
                    [f"`{name}`"] + [_e(dict(pts).get(x)) for x in sig]
                    for name, pts in ro.items()
                    if pts
                ],
            )
        rd = se["summary"]["rate_dt"]
        dts = sorted({d for pts in rd.values() for d, _ in pts}, reverse=True)
        if dts:
            L += _table(
                ["scene (no substeps)"] + [f"dt={x:g}" for x in dts],
                [
                    [f"`{name}`"] + [_e(dict(pts).get(x)) for x in dts]
                    for name, pts in rd.items()
                    if pts
                ],
            )
        # ------------------------------------------------------------ closed form
        w("## Against the closed form: statics and the lowest frequency")
        w("")
        w(
            "At each scene's check load, on the branch its loading follows: the tip of the "
            "N-mode model's own equilibrium (Newton from the projected closed-form shape) "
            "against the closed form, and the lowest `omega^2` of its linearization against "
            "the oracle's vibration method (shooting, accurate to ~1e-7 relative). The "
            "quasistatic model is the closed form (error 0 by construction)."
        )
        w("")
        cf = se["closed_form"]
        Ns = sorted({int(N) for c in cf.values() for N in c["modes"]})
        L += _table(
            ["scene (p, theta_l, omega_1^2)"] + [f"N={N}" for N in Ns],
            [
                [f"`{name}` ({c['check_load']:.3f}, {c['theta_l']:.3f}, {c['omega2_oracle']:.4g})"]
                + [_closed_form_cell(c["modes"].get(N, c["modes"].get(str(N)))) for N in Ns]
                for name, c in cf.items()
            ],
        )
    # ---------------------------------------------------------------- peers
    peers = res.get("peers")
    if peers:
        ivp = peers["solve_ivp"]
        w("## Peers: plain scipy `solve_ivp` on the same equations")
        w("")
        w(
            "The Ritz model's equations `q_ddot = -M^{-1} res(q, q_dot, 0)` (compiled) through "
            f"`solve_ivp` with methods {', '.join(ivp['methods'])}, rtol "
            f"{', '.join(f'{x:g}' for x in ivp['rtols'])} (atol = rtol/10), N = "
            f"{', '.join(str(x) for x in ivp['modes'])}, the load exact, output at the env steps; "
            f"a run over {ivp['budget_s']:g} s is abandoned (its time is a lower bound) and the "
            "method's tighter tolerances are skipped."
        )
        w("")
        prs = []
        for r in ivp["rows"]:
            e = r["errors"]
            prs.append(
                (
                    f"`{r['scene']}`",
                    f"{r['method']} N={r['n_modes']} rtol {r['rtol']:g}",
                    _e(e["tip"]),
                    (">" if r["over_budget"] else "") + f"{r['wall_s']:.2f}",
                    r["nfev"],
                    "-"
                    if r["over_budget"] or not r["nfev"]
                    else f"{r['wall_s'] / r['nfev'] * 1e6:.0f}",
                )
            )
        L += _table(
            ("scene", "solve_ivp", "tip error", "wall [s]", "rhs calls", "us per call"), prs
        )
        w(
            "At equal error: for each tolerance, the fastest `solve_ivp` run within it against "
            "our cheapest configuration within it (dt = 0.05, whole scene); `>`: no `solve_ivp` "
            "run reached the level within its budget, the ratio is a lower bound; `-`: neither "
            "or only ours reached it."
        )
        w("")
        levels = [r["level"] for r in next(iter(ivp["equal_error"].values()), [])]
        ers = []
        for name, lv in ivp["equal_error"].items():
            ers.append(
                [f"`{name}`"]
                + [
                    "-"
                    if r.get("ratio") is None
                    else (">" if r["ratio_is_lower_bound"] else "")
                    + f"{r['ratio']:,.0f}x"
                    + (f" ({r['peer']['label'].split(' ', 1)[-1]})" if r.get("peer") else "")
                    for r in lv
                ]
            )
        L += _table(["scene"] + [f"tip <= {x:g}" for x in levels], ers)
        w(
            "Why `solve_ivp` is slower: the explicit methods (RK45, DOP853) are stability-"
            "limited by the stiffest Ritz mode, whose frequency grows like `N^2 / L^2` as the "
            "outside part shortens, so their step falls far below what the accuracy needs; "
            "the implicit ones (Radau, and LSODA once it switches to BDF) build Jacobians by "
            "finite differences of a right-hand side that crosses from Python into compiled "
            "code at every call (the per-call cost above includes scipy's own Python work). "
            "The env integrator is implicit and A-stable, builds its Newton matrix from the "
            "analytic mass and stiffness matrices once per env step, scales its substep with "
            "`L^2` to keep the ringing's phase, and runs entirely compiled. Where the outside "
            "part stays long (the ejecting scene) explicit methods are not stiff and the "
            "ratio is smallest."
        )
        w("")
        c = peers["cantilever"]
        ref = c["reference"]
        w("## Peers: PyElastica on the cantilever (sleeve locked)")
        w("")
        w(
            f"Scene: length `lbar`, clamped at the origin along `e_x`, dead load "
            f"`P (-cos alpha, sin alpha)` at the tip with `P = 2 B/lbar^2`, `alpha = 20 deg`. "
            f"Closed-form tip ({ref['tip'][0]:.10f}, {ref['tip'][1]:.10f}) lbar (the oracle at "
            f"`q = 1e8`; a direct shooting solution of the clamped elastica agrees to "
            f"{ref['closed_vs_shooting']:.0e}); exact `omega_1^2 = beta^4 B / (gamma L^4) = "
            f"{ref['omega2_exact']:.6f}` at zero load (`beta L = 1.8751`). "
            + (
                f"PyElastica {c['pyelastica_version']}: {c.get('pyelastica')}."
                if c.get("pyelastica_version")
                else f"PyElastica: {c.get('pyelastica')}; the tables below hold our runs only."
            )
        )
        w("")
        w(
            "PyElastica (a Cosserat rod: extensible, shearable, with rotary inertia; radius `r`, "
            "`rho A = 1`, `E I = 1`; `OneEndFixedBC`, `EndpointForces` ramped over 1 T0, "
            "`AnalyticalLinearDamper` with uniform damping `2 omega_1` of the loaded cantilever "
            "(critical), `PositionVerlet` at 0.8 of its largest stable step "
            "`min(0.2 dl r, 0.5 r^2)` (found by trial), 8 T0) reaches a static state by damped "
            "dynamics; its frequency comes from a least-squares fit of the free tip vibration "
            "started with the first clamped-free mode as velocity field (3 periods). The clamp "
            "of `OneEndFixedBC` holds the first element's directors, so its clamped section is "
            "that element's centre: the rod starts at `-dl/2` (without this the tip error is "
            "first order in `dl`: 4.7e-2 at 20 elements). Ours: the model in its locked-sleeve "
            "limit. **The model has no locked-exit option, so the spring is made very stiff** "
            "(`q = 1e8`, `k lbar^3/B = 1.7e9`; the exit moves by `P cos(alpha)/k`, 4e-10 lbar): "
            "its static solve (Newton, continuation in the load), the same damped dynamics "
            "with the env integrator (dt = 0.05, 160 steps), its linearization, and the same "
            "free-vibration fit (dt = 0.05)."
        )
        w("")
        if figs.get("cantilever"):
            w(f"![cantilever]({figs['cantilever']})")
            w("")
        for key, what in (
            ("static", "static tip error [lbar]"),
            ("frequency", "omega_1^2 relative error"),
        ):
            L += _table(
                ("run", "route", what, "wall [ms]", "peak kB (tracemalloc)"),
                [
                    (
                        r["label"],
                        r["route"],
                        _e(r["error"], ".2e"),
                        f"{r['wall_s'] * 1e3:,.2f}",
                        "-" if r.get("peak_bytes") is None else f"{r['peak_bytes'] / 1024:,.0f}",
                    )
                    for r in c[key]
                ],
            )
            eq = c[f"{key}_equal_error"]
            same = c[f"{key}_equal_error_same_route"]
            L += _table(
                (
                    "tolerance",
                    "ours, cheapest route",
                    "PyElastica, cheapest",
                    "ratio",
                    "ratio, ours by the same route (dynamics)",
                ),
                [
                    (
                        f"{a['level']:g}",
                        "-"
                        if not a.get("ours")
                        else f"{a['ours']['label']} ({a['ours']['cost'] * 1e3:.2f} ms)",
                        ("not reached" if c.get("pyelastica_version") else "not installed")
                        if not a.get("peer")
                        else f"{a['peer']['label']} ({a['peer']['cost']:.2f} s)",
                        "-" if a.get("ratio") is None else f"{a['ratio']:,.0f}x",
                        "-" if b.get("ratio") is None else f"{b['ratio']:,.0f}x",
                    )
                    for a, b in zip(eq, same)
                ],
            )
        w(
            "Why the gap: PyElastica integrates a Cosserat rod explicitly; its step is bounded "
            "by the rod's axial and shear waves (`dt <= min(0.2 dl r, 0.5 r^2)`), which the "
            "inextensible Euler-Bernoulli problem does not have, and its error has a floor that "
            "falls only like `r^2` (extension, shear and rotary inertia), so a smaller error "
            "needs a thinner rod and a proportionally smaller step; each step costs tens of "
            "microseconds of Python. Our model is the inextensible elastica itself, with "
            "spectrally convergent Ritz modes, a Newton static solve in a fraction of a "
            "millisecond and an A-stable step of 0.05 T0. The comparison is on the scene "
            "PyElastica can do; the sliding sleeve with its configurational force is not "
            "expressible in it."
        )
        w("")
    # ---------------------------------------------------------------- model (issue 3)
    mod = res.get("model")
    if mod:
        w("## The dynamic model (issue 3's figures)")
        w("")
        w(
            "Standard scene = `slow_ramp`; one rod is the `rollout` kernel loop; batched is "
            "`step_batch` over 256 rods (tilts 19..21 deg) called once per env step from "
            f"Python. Tip errors against {mod['reference']}."
        )
        w("")
        L += _table(
            ("N", "tip error", "steps/s", "us/step", "substeps/step", "Newton sweeps/step"),
            [
                (
                    r["n_modes"],
                    _e(r["tip_error"], ".2e"),
                    f"{r['steps_per_s']:,.0f}",
                    f"{r['us_per_step']:.1f}",
                    f"{r['substeps_per_step']:.2f}",
                    f"{r['newton_per_step']:.2f}",
                )
                for r in mod["single"]
            ],
        )
        b1, b2 = mod["batch_1_thread"], mod["batch"]
        w(
            f"Batched (256 rods, N = {b2['n_modes']}): {b2['rod_steps_per_s']:,.0f} rod-steps/s "
            f"on {b2['threads']} threads, {b1['rod_steps_per_s']:,.0f} on 1 thread."
        )
        w("")
        sv = mod["solve_ivp"]
        L += _table(
            ("solve_ivp (N = 3, standard scene)", "tip error", "wall [s]"),
            [
                (
                    f"{r['method']} rtol {r['rtol']:g}",
                    _e(r["tip_error"]),
                    (">" if r["over_budget"] else "") + f"{r['wall_s']:.2f}",
                )
                for r in sv["runs"]
            ],
        )
        if "hard" in mod:
            L += _table(
                ("hard scene: N", "sigma", "tip error", "us/step", "substeps/step"),
                [
                    (
                        r["n_modes"],
                        r["substep_scale"],
                        _e(r["tip_error"]),
                        f"{r['us_per_step']:.1f}",
                        f"{r['substeps_per_step']:.1f}",
                    )
                    for r in mod["hard"]["runs"]
                ],
            )
    # ---------------------------------------------------------------- envs (issue 4)
    env = res.get("envs")
    if env:
        w("## Environments (issue 4's figures)")
        w("")
        w(
            "`envs/bench_envs.py`: steps per second of one env (raw and through `make`), the "
            "compiled step alone, the Python overhead per step, and rod-steps per second of the "
            "native vector env with 64 and 1024 rods; constant load rate 0.03 (Tilt: also a "
            "tilt rate)."
        )
        w("")
        L += _table(
            (
                "env",
                "model",
                "single",
                "through make",
                "kernel",
                "overhead [us]",
                "batched 64",
                "batched 1024",
                "threads",
            ),
            [
                (
                    r["env"],
                    r["model"],
                    f"{r['single_steps_per_s']:,.0f}",
                    f"{r['wrapped_steps_per_s']:,.0f}",
                    f"{r['kernel_steps_per_s']:,.0f}",
                    f"{r['python_overhead_us']:.1f}",
                    f"{r['batched_64_steps_per_s']:,.0f}",
                    f"{r['batched_1024_steps_per_s']:,.0f}",
                    r["threads"],
                )
                for r in env["rows"]
                if "single_steps_per_s" in r
            ],
        )
        for r in env["rows"]:
            if "render_ms_per_frame_400x400" in r:
                w(
                    f"Render: {r['render_ms_per_frame_400x400']:.2f} ms per 400x400 `rgb_array` "
                    "frame."
                )
                w("")
    # ---------------------------------------------------------------- oracle (issue 2)
    orc = res.get("oracle")
    if orc:
        w("## The oracle (issue 2's figures)")
        w("")
        L += _table(
            ("what", "scene", "measured", "target"),
            [
                (
                    r["name"],
                    r["scene"],
                    _fmt_time(r["seconds"]),
                    "-" if r["target_s"] is None else _fmt_time(r["target_s"]),
                )
                for r in orc["rows"]
            ],
        )
        s = orc["stability"]
        w(
            f"(In a fresh process with OPENBLAS_NUM_THREADS={orc.get('openblas_num_threads')}.) "
            f"Stability oracle on the paper's example states: three lowest `omega^2` "
            f"{s['three_lowest_us']:.0f} us, the lowest only {s['lowest_us']:.0f} us, "
            f"`is_stable` {s['is_stable_us']:.0f} us, the spectral check {s['spectral_us']:.0f} us."
        )
        w("")
    # ---------------------------------------------------------------- reproduce
    w("## Reproduce")
    w("")
    w("    rodsleeve bench --write-docs        # this page, figures, envs/data/model_errors.json")
    w("    rodsleeve bench --quick             # the same code, fewer points (< 2 min)")
    w("    rodsleeve bench --only speed_error peers --json --out /tmp/bench")
    w("    python -m dynamics.bench_speed_error [--quick] [--scenes ...]")
    w("    python -m dynamics.bench_peers [--quick]")
    w("")
    w(
        "PyElastica is an optional extra (`pip install 'rodsleeve[peers]'`); without it the "
        'peers section reports "not installed". `tests/test_bench.py` runs `rodsleeve bench '
        "--quick` in CI and checks the printed error figures (the rates above); it asserts "
        "nothing about times."
    )
    w("")
    return "\n".join(L).rstrip() + "\n"


def _fmt_time(s: float) -> str:
    if s < 1e-3:
        return f"{s * 1e6:.1f} us"
    if s < 1.0:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def _rss_mb() -> float:
    import resource
    import sys

    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2**20
