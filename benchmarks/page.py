"""``docs/benchmarks.md`` from the results of one run (the model scenes and the peers:
:mod:`benchmarks.page_speed`)."""

from __future__ import annotations

from benchmarks.common import fmt_e, fmt_rate, fmt_time, md_table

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
#: jobs): warm numba cache, PyElastica installed, the quick plan of this version and, in runs
#: interleaved with those, the plan before it (``before_s``); and the CI case: cold cache
#: (``NUMBA_CACHE_DIR`` pointed at an empty folder) without PyElastica, measured on
#: ``cold_date`` with the plan of then. Update when re-measured.
QUICK_TIMINGS = {
    "warm_s": (66.5, 89.2),
    "warm_load": "4.0-5.9",
    "before_s": (87.2, 120.9),
    "date": "2026-12-17",
    "cold_no_pyelastica_s": 115.7,
    "cold_load": "2.6 -> 1.9",
    "cold_date": "2026-12-14",
}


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


def _flops_kernels(bt: dict) -> str:
    """`` (the error-controlled step ...)`` for the kernels the flops rows were counted on."""
    fl = [f for f in (bt.get("flops") or {}).values() if f.get("flops") is not None]
    kinds = sorted({f.get("kernel") for f in fl if f.get("kernel")})
    if not kinds:
        return ""
    parts = []
    for k in kinds:
        tols = sorted({f["time_tol"] for f in fl if f.get("kernel") == k})
        if k == "error-controlled":
            parts.append(
                f"the error-controlled step at time_tol {', '.join(f'{t:g}' for t in tols)}: "
                "two Newton matrices per Jacobian, two total energies per tried substep pair"
            )
        else:
            parts.append("the fixed substeps")
    return " (" + "; ".join(parts) + ")"


def markdown(res: dict, figs: dict) -> str:
    """``docs/benchmarks.md`` from the results of one run."""
    import datetime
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
        "by hand: rerun the command (`benchmarks/` writes this page, the figures "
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
        "converged reference's over the scene [lbar] (every table of this page, the model "
        "section's included); *cost* is microseconds of the compiled loop for one rod per "
        "0.05 T0 of simulated time, the default env step (an env adds its Python overhead, "
        "section Environments). A run at another env step `dt` takes `dt / 0.05` times as "
        "many or as few steps: the scene tables give its microseconds per step of its own "
        "`dt` (*us/step*) and, to compare, per 0.05 T0 (*us/0.05 T0*); the error-cost "
        "figure plots the latter."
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
    L += md_table(("issue", "target", "measured", ""), rows)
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
            "command on the 2 shared cores, warm numba cache, PyElastica installed): "
            f"{qt['warm_s'][0]:.0f}-{qt['warm_s'][1]:.0f} s under a load average of "
            f"{qt['warm_load']}; the quick plan before took {qt['before_s'][0]:.0f}-"
            f"{qt['before_s'][1]:.0f} s in runs interleaved with these (the quick plan now: "
            "batch sizes 1, 256, 1024, 4096 in the vector-env table, 0.1 s per rate; the model "
            "section's solve_ivp with DOP853 alone, the fastest method at the error bound; the "
            "speed-error reference solve_ivp cut at 2 s, a lower bound either way). The CI case, "
            f"a cold numba cache and no PyElastica: {qt['cold_no_pyelastica_s']:.0f} s "
            f"({qt['cold_date']}, load average {qt['cold_load']}, the plan of then). Compiling "
            "the project's numba kernels takes about 60-90 s of a cold run, so on a cold and busy "
            "machine the two minutes can be exceeded (the speed-error and peer runs compile their "
            "kernels before they are timed; a cold run's timings are still noisier)."
        )
        w("")
    # ---------------------------------------------------------------- threading
    th = res.get("threading")
    if th:
        from benchmarks.common import FULL_BUSY_INTERVAL_S, QUICK_BUSY_INTERVAL_S

        # the interval the run sampled (recorded since 2026-12; before, quick 0.2 s, full 0.5)
        interval = th.get("busy_interval_s") or (
            QUICK_BUSY_INTERVAL_S if res["quick"] else FULL_BUSY_INTERVAL_S
        )
        w("## Threading: numba's layer and OpenMP's wait policy")
        w("")
        w(
            "256 rods, N = 3, the standard scene's 400 steps, `step_batch` called once per env "
            f"step, each setting in a fresh process; rod-steps per second in {th['rounds']} "
            "round(s), the settings interleaved; *cores busy* is the CPU use of other processes "
            f"over the {interval:g} s before each measurement (2 = both cores taken)."
        )
        w("")
        L += md_table(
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
                        f"{fmt_rate(x)} ({b})"
                        for x, b in zip(
                            v["two"], v.get("busy_cores_before") or [None] * len(v["two"])
                        )
                    ),
                    "; ".join(fmt_rate(x) for x in v["one"]),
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
    from benchmarks.page_speed import peers_section, scenes_section

    scenes_section(res, figs, L)
    peers_section(res, figs, L)
    # ---------------------------------------------------------------- model (issue 3)
    mod = res.get("model")
    if mod:
        w("## The dynamic model (issue 3's figures)")
        w("")
        w(
            "Standard scene = `slow_ramp`; one rod is the `rollout` kernel loop; batched is "
            "`step_batch` over 256 rods (tilts 19..21 deg) called once per env step from "
            f"Python. Tip errors (the largest tip distance, as everywhere on this page) against "
            f"{mod['reference']}; one-rod times: the best of interleaved rounds of windows of "
            "tens of ms (a rollout repeated)."
        )
        w("")
        L += md_table(
            ("N", "tip error", "steps/s", "us/step", "substeps/step", "Newton sweeps/step"),
            [
                (
                    r["n_modes"],
                    fmt_e(r["tip_error"], ".2e"),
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
        L += md_table(
            ("solve_ivp (N = 3, standard scene)", "tip error", "wall [s]"),
            [
                (
                    f"{r['method']} rtol {r['rtol']:g}",
                    fmt_e(r["tip_error"]),
                    (">" if r["over_budget"] else "") + f"{r['wall_s']:.2f}",
                )
                for r in sv["runs"]
            ],
        )
        if "hard" in mod:
            L += md_table(
                ("hard scene: N", "sigma", "tip error", "us/step", "substeps/step"),
                [
                    (
                        r["n_modes"],
                        r["substep_scale"],
                        fmt_e(r["tip_error"]),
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
            "`benchmarks/env_speed.py`: steps per second of one env (raw and through `make`), the "
            "compiled step alone, the Python overhead per step, and rod-steps per second of the "
            "native vector env with 64 and 1024 rods; constant load rate 0.03 (Tilt: also a "
            "tilt rate)."
        )
        w("")
        L += md_table(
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
        bt = env.get("batch")
        if bt:
            peak = bt["peak"]["gflops"]
            w("## Vector env throughput against batch size (issue 14)")
            w("")
            w(
                f"`benchmarks/env_batch.py` (made by `{res.get('command', 'rodsleeve bench')}`): "
                f"rod-steps per second of the native vector env ({bt['env']}, "
                f"{bt['threads']} numba threads) under a constant action (load rate 0.03) and "
                "under uniform random actions (episodes end and autoreset: resets included), "
                f"timed after {bt.get('random_warmup_steps', 0)} untimed random steps from the "
                "seeded reset (the first steps of an episode, near zero load, run about 3x "
                "faster than the later ones: a window from the reset overstates the rate, the "
                "more the larger B; the flops are counted after the same warm-up); "
                "the Python around the kernel per vector step (the env step with its compiled "
                "step kernel replaced by a no-op, best of a few rounds); flops per rod-step "
                "counted from the loops of the kernel the env runs"
                + _flops_kernels(bt)
                + " with the measured Newton sweeps, Jacobians, substeps and rejected pairs "
                "(`benchmarks/flops.py`; the quasistatic step is not counted) and the "
                "random-action rate's fraction of the measured "
                f"peak, a numpy float64 matmul: {peak:.1f} GFLOP/s (n = {bt['peak']['n']}; "
                f"{bt['peak_again']['gflops']:.1f} at the end). CartPole-v1 (unwrapped, "
                f"pure Python) in the same run: {bt['cartpole_steps_per_s']:,.0f} steps/s. "
                f"Load average {bt['load_average_start']:.2f} -> {bt['load_average_end']:.2f}; "
                f"cores busy with other work before {bt['busy_cores_start']}, after "
                f"{bt['busy_cores_end']}."
            )
            w("")

            def frac(x):
                return "-" if x is None else f"{x:.1%}"

            L += md_table(
                ("model", "B", "constant [rod-steps/s]", "random [rod-steps/s]",
                 "random / CartPole", "Python per step [us]", "flops per rod-step",
                 "peak fraction (random)"),
                [
                    (
                        r["model"],
                        r["B"],
                        f"{r['constant']:,.0f}",
                        f"{r['random']:,.0f}",
                        f"{r['random'] / bt['cartpole_steps_per_s']:.2f}",
                        f"{r['python_overhead_us']:.1f}",
                        "-" if r["flops_per_rod_step"] is None
                        else f"{r['flops_per_rod_step']:,.0f}",
                        frac(r["random_peak_fraction"]),
                    )
                    for r in bt["rows"]
                ],
            )
    # ---------------------------------------------------------------- oracle (issue 2)
    orc = res.get("oracle")
    if orc:
        w("## The oracle (issue 2's figures)")
        w("")
        L += md_table(
            ("what", "scene", "measured", "target"),
            [
                (
                    r["name"],
                    r["scene"],
                    fmt_time(r["seconds"]),
                    "-" if r["target_s"] is None else fmt_time(r["target_s"]),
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
    w("    python -m benchmarks.speed_error [--quick] [--scenes ...]")
    w("    python -m benchmarks.peers [--quick]")
    w("")
    w(
        "PyElastica is an optional extra (`pip install 'rodsleeve[peers]'`); without it the "
        'peers section reports "not installed". `tests/test_bench.py` runs `rodsleeve bench '
        "--quick` in CI and checks the printed error figures (the rates above); it asserts "
        "nothing about times."
    )
    w("")
    return "\n".join(L).rstrip() + "\n"

