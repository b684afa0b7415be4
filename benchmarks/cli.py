"""``rodsleeve bench``: every benchmark of the project in one run, with the targets.

``rodsleeve bench [--json] [--quick] [--only SECTION ...] [--out DIR] [--write-docs]``

Sections (in this order):

- ``oracle``: :mod:`benchmarks.oracle` and ``benchmarks.oracle.benchmark_stability``
  (issue 2's speed figures);
- ``model``: issue 3's figures with the functions of :mod:`benchmarks.model` (the
  standard scene, one rod and batched, against ``solve_ivp``; the hard scene in full runs),
  the tip errors against the converged reference of ``speed_error`` when that section runs;
- ``speed_error``: :mod:`benchmarks.speed_error`, error against cost for every model on
  the fixed scenes (the table behind ``model="auto"``);
- ``peers``: :mod:`benchmarks.peers`, plain ``solve_ivp`` on every scene and PyElastica on
  the cantilever, at equal error;
- ``envs``: :mod:`benchmarks.env_speed`, env steps per second (single, batched 64 and 1024, the
  Python overhead); ``--quick`` times Restabilize only; then :mod:`benchmarks.env_batch`, the
  vector env's rod-steps/s against batch size (1 ... 4096) for each fidelity, constant and
  random actions, the Python per vector step, flops per rod-step and the fraction of the
  measured matmul peak, CartPole-v1 as yardstick;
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

from benchmarks.common import (FULL_BUSY_INTERVAL_S, QUICK_BUSY_INTERVAL_S, QUICK_LIMIT_S,
                               SECTIONS, json_default, rss_mb)
from benchmarks.report import print_all, write_outputs
from benchmarks.targets import model_error_rows, targets_table

__all__ = [
    "QUICK_LIMIT_S",
    "SECTIONS",
    "add_bench_parser",
    "model_error_rows",
    "run_bench",
    "targets_table",
    "write_outputs",
]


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
        help="write bench.json, model_errors.json, benchmarks.md and figures/ into DIR "
        "(created if missing; DIR and those paths checked before any measurement; the files "
        "renamed into place together at the end: a failure leaves DIR as it was)",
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
from benchmarks import oracle as bench_oracle
quick = sys.argv[1] == "1"
rows = bench_oracle.bench_oracle(quick=quick)
stab = bench_oracle.benchmark_stability(repeat=20 if quick else 200, verbose=False)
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


#: ``solve_ivp`` methods of the quick model section: DOP853 alone, the fastest of the three at
#: the issue's error bound in the full run of docs/benchmarks.md (0.48 s; LSODA 0.57 s, RK45
#: 1.27 s) and in the quick runs that timed it with RK45 (1.2 s against 2.9 s); the full run
#: keeps all three.
QUICK_IVP_METHODS = ("DOP853",)


def _section_model(quick, say, speed_error=None):
    import time

    import numpy as np

    from benchmarks import model as bm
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
        out["reference"] = "benchmarks.model.reference_tip()"
        out["reference_wall_s"] = time.perf_counter() - t0
    modes = (sim.DEFAULT_MODES_ENV,) if quick else sorted({sim.DEFAULT_MODES_ENV, 3, 4, 6})
    say("[model] one rod, standard scene")
    # the N timed together: interleaved rounds of windows of tens of ms (benchmarks.model)
    out["single"] = bm.bench_single_many(
        ref, modes, rounds=bm.QUICK_TIMING_ROUNDS if quick else bm.TIMING_ROUNDS)
    say("[model] batched, 256 rods")
    out["batch"] = bm.bench_batch(reps=2 if quick else 3)
    out["batch_1_thread"] = bm.bench_batch(reps=2 if quick else 3, threads=1)
    default = next(r for r in out["single"] if r["n_modes"] == sim.DEFAULT_MODES_ENV)
    say("[model] solve_ivp on the standard scene")
    out["solve_ivp"] = bm.bench_solve_ivp(
        ref,
        bm.TIP_ERROR_BOUND,
        budget_s=10.0 if quick else 120.0,
        methods=QUICK_IVP_METHODS if quick else ("RK45", "DOP853", "LSODA"),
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
    from benchmarks import speed_error as bse

    return bse.run_all(quick=quick, progress=say, keep_references=True)


def _section_peers(quick, say, speed_error=None):
    from benchmarks import peers as bp

    refs = speed_error.get("_reference_runs") if speed_error else None
    rows = speed_error["rows"] if speed_error else None
    return bp.run_all(quick=quick, refs=refs, speed_rows=rows, progress=say)


def _section_envs(quick, say):
    import envs
    from benchmarks import env_speed as bench_envs

    ids = (envs.ENV_IDS[0],) if quick else envs.ENV_IDS
    say(f"[envs] {', '.join(ids)}: quasistatic and modal, single and batched")
    rows = bench_envs.bench(ids=ids, quick=quick)
    from benchmarks import env_batch

    say("[envs] vector env rod-steps/s against batch size, each fidelity; matmul peak; CartPole")
    batch = env_batch.bench(quick=quick)
    return {"rows": rows, "ids": list(ids), "batch": batch}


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
from benchmarks import model as bm
import numba
reps = int(sys.argv[1])
r2 = bm.bench_batch(threads=2, reps=reps)
r1 = bm.bench_batch(threads=1, reps=reps)
print(json.dumps(dict(layer=numba.threading_layer(), two=r2["rod_steps_per_s"],
                      one=r1["rod_steps_per_s"],
                      omp_wait_policy=os.environ.get("OMP_WAIT_POLICY"))))
"""


def _busy_cores(interval=FULL_BUSY_INTERVAL_S):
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
    interval = QUICK_BUSY_INTERVAL_S if quick else FULL_BUSY_INTERVAL_S
    out = {
        "variants": [],
        "rounds": rounds,
        "busy_interval_s": interval,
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
            busy = _busy_cores(interval)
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


# ============================================================================ running
def run_bench(args: argparse.Namespace) -> int:
    import sys
    import time

    from benchmarks.speed_error import machine_info

    # every output path checked before any measurement; from here on ``out`` (``~``
    # expanded) is the folder written, the one that was checked
    out = None
    if args.out is not None:
        from dynamics.cli_io import check_output_dir

        out = check_output_dir("--out", args.out)
    from benchmarks.report import check_outputs

    check_outputs(out, args.write_docs)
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
    res["peak_rss_mb"] = round(rss_mb(), 1)
    res["targets"] = targets_table(res)
    if se:
        se.pop("_reference_runs", None)
    if args.json:
        from dynamics.jsonio import dumps

        print(dumps(res, default=json_default))
    else:
        print_all(res)
    if out is not None or args.write_docs:
        write_outputs(res, out, args.write_docs)
    sys.stdout.flush()
    return 0


def _command(args) -> str:
    parts = ["rodsleeve bench"]
    if args.quick:
        parts.append("--quick")
    if args.only:
        parts.append("--only " + " ".join(args.only))
    if args.write_docs:
        parts.append("--write-docs")
    return " ".join(parts)


