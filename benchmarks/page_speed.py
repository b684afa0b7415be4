"""The sections of ``benchmarks.md`` on the model scenes (error against cost, which model
for which scene, convergence, closed form) and on the peers (solve_ivp, PyElastica)."""

from __future__ import annotations

from benchmarks.common import closed_form_cell, fmt_e, md_table, us_per_005_t0
from benchmarks.targets import model_error_rows

def scenes_section(res: dict, figs: dict, L: list) -> None:
    """The speed_error sections, appended to the lines ``L``."""
    import math

    w = L.append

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
                    "-" if not chk else f"{fmt_e(chk['tip'])} / {fmt_e(chk['l_in'])}",
                )
            )
        L += md_table(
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
            "constant load, no damping); *t_event* the error of the ejection time [T0]. "
            "*us/step* is the wall time of a run divided by its steps, each of the row's own "
            "env step `dt` (the `dt` in its label: 0.05 T0 unless stated); *us/0.05 T0* the "
            "same per 0.05 T0 of simulated time (`us/step * 0.05 / dt`), the cost on which "
            "rows of different `dt` compare (the figure's axis). *T0/s* "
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
                over = ">" if r["over_budget"] else ""
                cost = over + f"{r['us_per_step']:,.1f}"
                cost_005 = over + f"{us_per_005_t0(r['us_per_step'], r['dt']):,.1f}"
                trs.append(
                    (
                        r["label"],
                        fmt_e(e["tip"]),
                        fmt_e(e["l_in"]),
                        fmt_e(e["energy"]),
                        fmt_e(e["energy_drift"]),
                        fmt_e(e["event_time"]),
                        cost,
                        cost_005,
                        f"{r['sim_time_per_s']:,.0f}",
                        "-" if r["peak_bytes"] is None else f"{r['peak_bytes'] / 1024:.0f}",
                        f"{r['substeps_per_step']:.1f}",
                    )
                )
            L += md_table(
                (
                    "model",
                    "tip",
                    "l_in",
                    "energy",
                    "drift",
                    "t_event",
                    "us/step",
                    "us/0.05 T0",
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
        L += md_table(["scene"] + [f"tip <= {x}" for x in levels], crs)
        from envs.base import REFERENCE_MODES, REFERENCE_SUBSTEP_SCALE, REFERENCE_TIME_TOL
        from envs.fidelity import choose_model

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
                        fmt_e(c.substep_scale, "g"),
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
                    fmt_e(c.substep_scale, "g") if c.kind != "quasistatic" else "-",
                    fmt_e(c.error),
                    fmt_e(c.cost_us, ".1f"),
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
        L += md_table(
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
            'env\'s `model="reference"` modes (N = '
            f"{REFERENCE_MODES}, first trial substep scale {REFERENCE_SUBSTEP_SCALE:g}, "
            "stepped by the error control at the env's `time_tol`; `model=\"reference\"` "
            f"itself runs at time_tol {REFERENCE_TIME_TOL:g}): the "
            "fallback is the most accurate env fidelity, not a guarantee of the tolerance. "
            + qs_txt
            + "The measured ramps take "
            + ", ".join(f"{x:g}" for x in ramps)
            + " T0; an env that ramps faster (the default can in 1.06 T0) is judged by these "
            "slower scenes, so its error can exceed the tabulated worst case."
        )
        w("")
        # ------------------------------------------------------------ rates
        from benchmarks import speed_error as bse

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
        L += md_table(
            ["scene"] + [f"N={N}" for N in Ns],
            [[f"`{name}`"] + [fmt_e(dict(pts).get(N)) for N in Ns] for name, pts in rm.items() if pts],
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
            L += md_table(
                ["scene"] + [f"sigma={x:g}" for x in sig],
                [
                    [f"`{name}`"] + [fmt_e(dict(pts).get(x)) for x in sig]
                    for name, pts in ro.items()
                    if pts
                ],
            )
        rd = se["summary"]["rate_dt"]
        dts = sorted({d for pts in rd.values() for d, _ in pts}, reverse=True)
        if dts:
            L += md_table(
                ["scene (no substeps)"] + [f"dt={x:g}" for x in dts],
                [
                    [f"`{name}`"] + [fmt_e(dict(pts).get(x)) for x in dts]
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
        L += md_table(
            ["scene (p, theta_l, omega_1^2)"] + [f"N={N}" for N in Ns],
            [
                [f"`{name}` ({c['check_load']:.3f}, {c['theta_l']:.3f}, {c['omega2_oracle']:.4g})"]
                + [closed_form_cell(c["modes"].get(N, c["modes"].get(str(N)))) for N in Ns]
                for name, c in cf.items()
            ],
        )


def peers_section(res: dict, figs: dict, L: list) -> None:
    """The peers sections, appended to the lines ``L``."""
    w = L.append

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
                    fmt_e(e["tip"]),
                    (">" if r["over_budget"] else "") + f"{r['wall_s']:.2f}",
                    r["nfev"],
                    "-"
                    if r["over_budget"] or not r["nfev"]
                    else f"{r['wall_s'] / r['nfev'] * 1e6:.0f}",
                )
            )
        L += md_table(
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
        L += md_table(["scene"] + [f"tip <= {x:g}" for x in levels], ers)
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
            L += md_table(
                ("run", "route", what, "wall [ms]", "peak kB (tracemalloc)"),
                [
                    (
                        r["label"],
                        r["route"],
                        fmt_e(r["error"], ".2e"),
                        f"{r['wall_s'] * 1e3:,.2f}",
                        "-" if r.get("peak_bytes") is None else f"{r['peak_bytes'] / 1024:,.0f}",
                    )
                    for r in c[key]
                ],
            )
            eq = c[f"{key}_equal_error"]
            same = c[f"{key}_equal_error_same_route"]
            L += md_table(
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
