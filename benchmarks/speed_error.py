r"""Error against cost for every model of the rod-sleeve system, on a fixed set of scenes.

``python -m benchmarks.speed_error [--quick] [--json]`` (also ``rodsleeve bench --only
speed_error``). No Gymnasium: this module measures the physics layer only.

Units: lengths in ``lbar``, time in ``T0 = lbar^2 sqrt(gamma/B)``, loads ``p = P/(k lbar)``,
energies in ``B/lbar``, frequencies as ``omega^2 / Omega^2`` with ``Omega = 2 pi / T0``.

Scenes (:data:`SCENES`; all at ``q = 0.3, lhat = 0.5``, the rod starting straight, unloaded,
at rest, ``l_in = 0``):

==================  ==========================================================================
``slow_ramp``       ``alpha = 20 deg``, ``c = 0.05``, ``p`` 0 -> 0.9 over 20 T0, 20 T0 (issue
                    3's standard scene: it restabilizes)
``fast_ramp``       the same ramp over 5 T0, 5 T0 (issue 3's hard scene: the outside part ends
                    short, ``L = 0.16``, and rings at ~130 rad/T0)
``step_load``       ``alpha = 20 deg``, no damping, ``p = 0.3`` applied at rest, 10 T0 (a
                    constant load without damping: the total energy is conserved exactly)
``near_insertion``  ``alpha = 20 deg``, ``c = 0.05``, ``p`` 0 -> ``0.97/cos(alpha)`` over 20 T0,
                    held to 30 T0 (the outside part shortens to ``L = 0.054``)
``ejecting``        ``alpha = 35 deg > alpha_max(0.3) = 26.79 deg``, ``c = 0.05``, ``p`` 0 ->
                    0.9 over 20 T0, until the ejection event (~11.7 T0)
==================  ==========================================================================

Models:

- ``quasistatic``: :func:`dynamics.quasistatic.qs_step` (the oracle's stable equilibria) at
  every env step;
- ``modal``: the Ritz model with ``N`` modes (:func:`dynamics.model.make_model`) and the
  environments' two-stage Gauss integrator (:func:`dynamics.integrators.rollout`) at env step
  ``dt`` with substeps ``h <= substep_scale L^2`` and Newton tolerance ``newton_tol``;
- ``reference``: the project's reference integrator, scipy's ``solve_ivp`` (DOP853, ``rtol =
  1e-11``, ``atol = 1e-12``, N = 12) on the same equations, as ``simulate(method="reference")``,
  with a wall-clock budget (a run over it is reported as a lower bound).

Errors against the **converged reference** of each scene (the Ritz model with
``Scene.reference_modes`` modes -- 16, 12 near full insertion -- substeps
``h <= Scene.reference_substep_scale L^2`` -- 0.003, 0.001 after the step load, 0.01 near full
insertion, chosen from convergence studies -- and Newton tolerance ``1e-12``, on a 0.025 T0
output grid; its own error is estimated against 4 more modes and half the substep in full
runs): the largest tip distance ``max_t |r_tip - r_tip,ref|`` [lbar], the largest
``|l_in - l_in,ref|`` [lbar], the energy ``max_t |E - E_ref| / max_t |E_ref|``, the event time
[T0]. Against the **closed form** where it exists: the energy drift
``max_t |E(t) - E(0)| / |E(0)|`` of the scene that conserves energy (``step_load``); the tip of
the N-mode model's own equilibrium at the scene's check load against the closed-form
equilibrium (:mod:`dynamics.equilibrium`) and its lowest frequency ``omega_1^2``
(linearization, :func:`dynamics.model.linearize`) against the oracle's vibration method
(:func:`dynamics.stability.vibration_frequencies`).

Cost: microseconds per env step of the compiled loop (best of repeats), simulated time per
wall-clock second, and peak memory (``tracemalloc``: Python and numpy allocations; the numba
kernels allocate nothing) of one run, measured in a separate untimed run.

Timings on a shared machine are noisy: compare figures of one run (ratios), best of repeats.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import asdict

import numba
import numpy as np

from benchmarks.common import json_default, us_per_005_t0
from benchmarks.scenes import (  # noqa: F401  (re-exported: the scenes and runners)
    ENV_DT,
    REFERENCE_DT,
    REFERENCE_IVP,
    REFERENCE_NEWTON_TOL,
    SCENES,
    Run,
    Scene,
    peak_bytes,
    run_ivp,
    run_modal,
    run_quasistatic,
    scene_controls,
    tip_positions,
)
from dynamics import model as m
from dynamics import quasistatic as qs
from dynamics.validation import check_choice

__all__ = [
    "ENV_DT",
    "RATE_CLAIMS",
    "REFERENCE_IVP",
    "SCENES",
    "TOLERANCE_LEVELS",
    "Run",
    "Scene",
    "closed_form_checks",
    "compare",
    "converged_reference",
    "main",
    "peak_bytes",
    "print_report",
    "reference_label",
    "run_all",
    "run_ivp",
    "run_modal",
    "run_quasistatic",
    "scene_controls",
    "summarize",
    "sweep_plan",
    "tip_positions",
]

#: The convergence rates docs/benchmarks.md states and tests/test_bench.py checks (the
#: tolerances there must equal these; measured values in the docs):
#: - ``modes_factor_per_two``: the tip error (fine series) falls at least this factor per two
#:   added modes on the smooth scenes while above ``modes_floor`` times the factor;
#: - ``modes_step_factor_per_doubling``: after a step load, per doubling of N;
#: - ``substep_factor_per_halving`` / ``substep_factor_two_halvings``: N = 4, each halving of
#:   the substep scale from 0.05 to 0.0125 / the two together;
#: - ``dt_factor_last_halving``: no substeps, dt 0.05 -> 0.025, fast_ramp and ejecting.
RATE_CLAIMS = {
    "modes_factor_per_two": 10.0,
    "modes_floor": 3e-6,
    "modes_step_factor_per_doubling": 4.0,
    "substep_factor_per_halving": 1.5,
    "substep_factor_two_halvings": 8.0,
    "dt_factor_last_halving": 4.0,
}
#: Tolerances on the tip [lbar] for the "cheapest model that is good enough" table.
TOLERANCE_LEVELS = (3e-2, 1e-2, 1e-3, 1e-4, 1e-5)



# ============================================================================ references
def converged_reference(scene: Scene, refine: bool = False) -> Run:
    """The converged reference of ``scene`` on the ``REFERENCE_DT`` grid: the Ritz model with
    ``scene.reference_modes`` modes, substeps ``h <= scene.reference_substep_scale L^2`` and
    Newton tolerance ``1e-12``; ``refine``: its check, 4 more modes and half the substep.
    Timed once (no repeats, no memory)."""
    N, sig = scene.reference_modes, scene.reference_substep_scale
    if refine:
        N, sig = N + 4, sig / 2.0
    return run_modal(
        scene, N, sig, REFERENCE_DT, REFERENCE_NEWTON_TOL, reps=1, time_budget_s=0.0, memory=False
    )


def reference_label(scene: Scene, refine: bool = False) -> str:
    N, sig = scene.reference_modes, scene.reference_substep_scale
    if refine:
        N, sig = N + 4, sig / 2.0
    return f"Ritz N={N}, sigma={sig:g}, Newton tol {REFERENCE_NEWTON_TOL:g}"


def compare(run: Run, ref: Run, scene: Scene) -> dict:
    """Errors of ``run`` against the converged reference ``ref`` (module docstring): on the
    grid points both have before either one's event. ``None`` where not defined."""
    if run.over_budget:
        return {
            "tip": None,
            "l_in": None,
            "energy": None,
            "energy_drift": None,
            "event_time": None,
            "compared_until": None,
        }
    stride = run.dt / ref.dt
    k = round(stride)
    if abs(k - stride) > 1e-9:
        raise ValueError(f"dt = {run.dt:g} is not a multiple of the reference grid {ref.dt:g}")
    n_run = int(np.count_nonzero(run.on_grid))
    n_ref = int(np.count_nonzero(ref.on_grid))
    n = min(n_run, (n_ref - 1) // k + 1)
    idx = np.arange(n) * k
    d_tip = np.hypot(*(run.tip[:n] - ref.tip[idx]).T)
    out = {
        "tip": float(d_tip.max()),
        "l_in": float(np.abs(run.l_in[:n] - ref.l_in[idx]).max()),
        "compared_until": float(run.t[n - 1]),
    }
    if run.energy is not None:
        scale = float(np.abs(ref.energy).max())
        out["energy"] = float(np.abs(run.energy[:n] - ref.energy[idx]).max() / scale)
    else:
        out["energy"] = None
    if scene.conserves_energy and run.energy is not None:
        E = run.energy[run.on_grid]
        out["energy_drift"] = float(np.abs(E - E[0]).max() / abs(E[0]))
    else:
        out["energy_drift"] = None
    if ref.event or run.event:
        if ref.event == run.event and math.isfinite(run.event_time):
            out["event_time"] = float(abs(run.event_time - ref.event_time))
        else:
            out["event_time"] = math.inf  # one has the event and the other not
    else:
        out["event_time"] = None
    return out


def _closed_form_equilibrium(scene: Scene):
    """The closed-form equilibrium the quasi-static rod reaches at ``scene.check_load``
    along the scene's loading (the stable branch followed from the unloaded rod)."""
    from dynamics import equilibrium as eqm

    loads = np.linspace(0.0, scene.check_load, 400)[1:]
    traj = qs.follow(scene.q, loads, scene.alpha, scene.lhat)
    if not traj.success:
        raise RuntimeError(
            f"scene {scene.name}: the quasi-static path ends before the check load ({traj.message})"
        )
    theta = float(traj.theta_l[-1])
    res = eqm.equilibria(scene.q, scene.alpha, scene.check_load, scene.lhat, stability=False)
    return min(res.equilibria, key=lambda e: abs(e.theta_l - theta))


def closed_form_checks(scene: Scene, modes) -> dict:
    """For each ``N``: the tip error [lbar] of the N-mode model's own equilibrium at the
    scene's check load against the closed form, and the relative error of its lowest
    ``omega^2`` (linearization) against the oracle's vibration method (shooting)."""
    from dynamics import equilibrium as eqm
    from dynamics import stability as stb

    eq = _closed_form_equilibrium(scene)
    vib = stb.vibration_frequencies(
        scene.q, scene.alpha, eq.p, eq.l_eq, eq.exit_curvature, scene.lhat, n_roots=1
    )
    w_oracle = float(vib.omega2[0])
    params = m.make_params(scene.q, scene.lhat, scene.damping)
    rows = {}
    for N in modes:
        model = m.make_model(N)

        def theta(xi):
            return eqm.shape(eq, eq.l_eq + xi * (1.0 - eq.l_eq))[0]

        a = m.project_rotation(model, theta)
        res = m.solve_static(model, params, eq.p, eq.alpha, guess=np.r_[eq.l_eq, a])
        if not res.success:
            rows[N] = {"static_tip": None, "omega2_rel": None}
            continue
        tip_err = math.hypot(res.u1 - eq.u1, res.u2 - eq.u2)
        lin = m.linearize(model, res.state, params, eq.p, eq.alpha)
        rows[N] = {
            "static_tip": float(tip_err),
            "omega2_rel": float(abs(lin.omega2[0] - w_oracle) / abs(w_oracle)),
        }
    return {
        "check_load": float(scene.check_load),
        "theta_l": float(eq.theta_l),
        "l_eq": float(eq.l_eq),
        "u2": float(eq.u2),
        "omega2_oracle": w_oracle,
        "modes": rows,
    }


# ============================================================================ the sweep
_SIG0 = m.DEFAULT_SETTINGS["substep_scale"]
_TOL0 = m.DEFAULT_SETTINGS["newton_tol"]
#: marker in a configuration: the scene's reference substep scale
REF_SIGMA = "reference"
#: a substep scale so large that the substep is the env step (``h = dt``) everywhere
NO_SUBSTEPS = 1e6
#: substep scale of the same-N reference of the order series
ORDER_REFERENCE_SUBSTEP_SCALE = 0.0005


def sweep_plan(quick: bool = False) -> dict:
    """The configurations ``(N, substep_scale, dt, newton_tol)`` measured, per series, and the
    scenes each series runs on (``quick``: fewer points and fewer scenes for the costly
    series; the same code).

    - ``modes_default``: each N at the env integrator's default substep scale and dt;
    - ``modes_fine``: each N at the scene's reference substep scale and Newton tolerance
      (its spatial error alone: the rate in N);
    - ``substeps``: each ``substep_scale`` for a few N (the default Newton tolerance), and the
      env's ``model="reference"`` settings before 2026-12-17 (N = 16, 0.05);
    - ``steps``: each env step ``dt`` at the default substep scale;
    - ``order``: N = 4 at a tight Newton tolerance against the same N with substeps
      ``h <= 0.0005 L^2`` (the time-stepping error alone): the order in the substep scale,
      and in ``dt`` without substeps (``substep_scale = NO_SUBSTEPS``, ``h = dt``).
    """
    everywhere = tuple(SCENES)
    cheap = ("slow_ramp", "fast_ramp", "ejecting")
    if quick:
        return {
            "modes_default": {
                "scenes": everywhere,
                "configs": [(N, _SIG0, 0.05, _TOL0) for N in (2, 4, 8, 16, 32)],
            },
            "modes_fine": {
                "scenes": cheap + ("step_load",),
                "configs": [(N, REF_SIGMA, 0.05, REFERENCE_NEWTON_TOL) for N in (2, 4, 6, 8)],
            },
            "substeps": {
                "scenes": everywhere,
                "configs": [(4, s, 0.05, _TOL0) for s in (0.1, 0.03)] + [(16, 0.05, 0.05, _TOL0)],
            },
            "steps": {
                "scenes": everywhere,
                "configs": [(4, _SIG0, dt, _TOL0) for dt in (0.1, 0.025)],
            },
            "order": {
                "scenes": cheap,
                "configs": [(4, s, 0.05, REFERENCE_NEWTON_TOL) for s in (0.05, 0.025, 0.0125)]
                + [(4, NO_SUBSTEPS, dt, REFERENCE_NEWTON_TOL) for dt in (0.1, 0.05, 0.025)],
            },
            # a lower bound either way: the full run's 30 s budget is exceeded on every scene
            "ivp_reference": {"scenes": ("ejecting",), "budget_s": 2.0},
            "reference_check": {"scenes": ()},
        }
    return {
        "modes_default": {
            "scenes": everywhere,
            "configs": [(N, _SIG0, 0.05, _TOL0) for N in (2, 3, 4, 6, 8, 12, 16, 24, 32)],
        },
        "modes_fine": {
            "scenes": everywhere,
            "configs": [
                (N, REF_SIGMA, 0.05, REFERENCE_NEWTON_TOL) for N in (2, 3, 4, 5, 6, 8, 10, 12)
            ],
        },
        "substeps": {
            "scenes": everywhere,
            "configs": [
                (N, s, 0.05, _TOL0) for N in (3, 4, 6, 8) for s in (1.0, 0.1, 0.05, 0.03, 0.01)
            ]
            + [(16, 0.05, 0.05, _TOL0)],
        },
        "steps": {
            "scenes": everywhere,
            "configs": [(N, _SIG0, dt, _TOL0) for N in (3, 4) for dt in (0.2, 0.1, 0.025)],
        },
        "order": {
            "scenes": cheap + ("step_load",),
            "configs": [
                (4, s, 0.05, REFERENCE_NEWTON_TOL) for s in (0.4, 0.2, 0.1, 0.05, 0.025, 0.0125)
            ]
            + [(4, NO_SUBSTEPS, dt, REFERENCE_NEWTON_TOL) for dt in (0.2, 0.1, 0.05, 0.025)],
        },
        "ivp_reference": {"scenes": everywhere, "budget_s": 30.0},
        "reference_check": {"scenes": everywhere},
    }


def _configs(plan, scene: Scene) -> list:
    seen = []
    for key in ("modes_default", "modes_fine", "substeps", "steps"):
        if scene.name not in plan[key]["scenes"]:
            continue
        for N, sig, dt, tol in plan[key]["configs"]:
            c = (N, scene.reference_substep_scale if sig == REF_SIGMA else sig, dt, tol)
            if c not in seen:
                seen.append(c)
    return seen


def _row(run: Run, err: dict) -> dict:
    return {
        "scene": run.scene,
        "model": run.model,
        "label": run.label(),
        "n_modes": run.n_modes,
        "substep_scale": run.substep_scale,
        "dt": run.dt,
        "newton_tol": run.newton_tol,
        "method": run.method,
        "rtol": run.rtol,
        "event": run.event,
        "event_time": None if not math.isfinite(run.event_time) else run.event_time,
        "steps": run.steps,
        "wall_s": run.wall_s,
        "us_per_step": run.us_per_step,
        "us_per_005_T0": run.us_per_005_t0,
        "sim_time_per_s": run.sim_time_per_s,
        "peak_bytes": run.peak_bytes,
        "substeps_per_step": run.substeps_per_step,
        "newton_per_step": run.newton_per_step,
        "nfev": run.nfev,
        "over_budget": run.over_budget,
        "success": run.success,
        "message": run.message,
        "errors": err,
    }


def run_all(quick: bool = False, scenes=None, progress=None, keep_references: bool = False) -> dict:
    """Every model on every scene (``quick``: fewer configurations, same code path).

    Returns a JSON-ready dict: ``scenes`` (definitions), ``rows`` (one per model run, with
    ``errors``), ``references`` (cost and, in full runs, the reference's own error against
    its refinement), ``closed_form`` (statics and frequency per N), ``order`` (time-stepping
    rows against the same-N reference), ``summary`` (:func:`summarize`), ``machine``,
    ``wall_s``. ``keep_references``: also return the converged reference runs (not JSON) under
    ``"_reference_runs"`` (the peers' benchmark reuses them).
    """
    plan = sweep_plan(quick)
    names = [check_choice("scene", n, tuple(SCENES)) for n in (scenes or SCENES)]
    reps = 2 if quick else 3
    tb = 0.3 if quick else 1.0
    out = {
        "quick": bool(quick),
        "plan": plan,
        "scenes": {},
        "rows": [],
        "references": {},
        "closed_form": {},
        "order": [],
        "machine": machine_info(),
    }
    refs = {}
    say = progress or (lambda msg: None)
    t_start = time.perf_counter()
    for name in names:
        sc = SCENES[name]
        out["scenes"][name] = asdict(sc)
        say(f"[speed_error] {name}: converged reference")
        t0 = time.perf_counter()
        ref = converged_reference(sc)
        refs[name] = ref
        rinfo = {
            "label": reference_label(sc),
            "wall_s": time.perf_counter() - t0,
            "event": ref.event,
            "event_time": None if not math.isfinite(ref.event_time) else ref.event_time,
            "substeps_per_step": ref.substeps_per_step,
            "outside_length_min": float((1.0 - ref.l_in).min()),
            "outside_length_end": float(1.0 - ref.l_in[-1]),
        }
        if name in plan["reference_check"]["scenes"]:
            say(f"[speed_error] {name}: the reference's refinement")
            chk = converged_reference(sc, refine=True)
            rinfo["self_check"] = compare(ref, chk, sc)
            rinfo["self_check_label"] = "against " + reference_label(sc, refine=True)
        out["references"][name] = rinfo
        say(f"[speed_error] {name}: quasistatic")
        r = run_quasistatic(sc, reps=2 * reps, time_budget_s=tb)
        out["rows"].append(_row(r, compare(r, ref, sc)))
        for N, sig, dt, tol in _configs(plan, sc):
            say(f"[speed_error] {name}: modal N={N} sigma={sig:g} dt={dt:g} tol={tol:g}")
            r = run_modal(sc, N, sig, dt, tol, reps=reps, time_budget_s=tb)
            out["rows"].append(_row(r, compare(r, ref, sc)))
        if name in plan["order"]["scenes"]:
            say(f"[speed_error] {name}: time-stepping order")
            N0 = plan["order"]["configs"][0][0]
            oref = run_modal(
                sc,
                N0,
                ORDER_REFERENCE_SUBSTEP_SCALE,
                REFERENCE_DT,
                REFERENCE_NEWTON_TOL,
                reps=1,
                time_budget_s=0.0,
                memory=False,
            )
            for N, sig, dt, tol in plan["order"]["configs"]:
                r = run_modal(sc, N, sig, dt, tol, reps=1, time_budget_s=0.0, memory=False)
                e = compare(r, oref, sc)
                out["order"].append(
                    {
                        "scene": name,
                        "n_modes": N,
                        "substep_scale": sig,
                        "dt": dt,
                        "newton_tol": tol,
                        "tip": e["tip"],
                        "l_in": e["l_in"],
                        "substeps_per_step": r.substeps_per_step,
                    }
                )
        if name in plan["ivp_reference"]["scenes"]:
            say(f"[speed_error] {name}: reference (solve_ivp DOP853, rtol 1e-11, N = 12)")
            r = run_ivp(
                sc,
                REFERENCE_IVP["n_modes"],
                REFERENCE_IVP["method"],
                REFERENCE_IVP["rtol"],
                REFERENCE_IVP["atol"],
                budget_s=plan["ivp_reference"]["budget_s"],
                label="reference",
            )
            out["rows"].append(_row(r, compare(r, ref, sc)))
        say(f"[speed_error] {name}: closed-form checks")
        modes = sorted(
            {c[0] for c in plan["modes_default"]["configs"]}
            | {c[0] for c in plan["modes_fine"]["configs"]}
        )
        out["closed_form"][name] = closed_form_checks(sc, modes)
    out["wall_s"] = time.perf_counter() - t_start
    out["summary"] = summarize(out)
    if keep_references:
        out["_reference_runs"] = refs
    return out


def machine_info() -> dict:
    """The machine and the versions, and the load average now."""
    import platform

    import scipy

    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover
        load = (math.nan,) * 3
    try:
        layer = numba.threading_layer()
    except ValueError:
        layer = "not initialized"
    return {
        "cpu": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "numba_threads": numba.get_num_threads(),
        "threading_layer": layer,
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
        "load_average": [round(x, 2) for x in load],
    }


# ============================================================================ summaries
def _err(row):
    e = row["errors"]["tip"]
    return math.inf if e is None else e


def summarize(out: dict) -> dict:
    """Derived tables: for each scene and tolerance, the cheapest model whose tip error is
    within it; the error of the env defaults; the rates in N and in the substep."""
    summ = {"cheapest": {}, "defaults": {}, "rate_modes": {}, "rate_order": {}, "rate_dt": {}}
    sig0 = m.DEFAULT_SETTINGS["substep_scale"]
    tol0 = m.DEFAULT_SETTINGS["newton_tol"]
    for name in out["scenes"]:
        rows = [
            r
            for r in out["rows"]
            if r["scene"] == name
            and r["success"]
            and not r["over_budget"]
            and r["errors"]["tip"] is not None
            and (r["errors"]["event_time"] is None or math.isfinite(r["errors"]["event_time"]))
        ]
        ch = {}
        for tol in TOLERANCE_LEVELS:
            ok = [r for r in rows if _err(r) <= tol and r["dt"] == ENV_DT]
            best = min(ok, key=lambda r: r["us_per_step"]) if ok else None
            ch[f"{tol:g}"] = (
                None
                if best is None
                else {
                    "label": best["label"],
                    "model": best["model"],
                    "n_modes": best["n_modes"],
                    "substep_scale": best["substep_scale"],
                    "newton_tol": best["newton_tol"],
                    "tip": best["errors"]["tip"],
                    "us_per_env_step": best["us_per_step"],
                }
            )
        summ["cheapest"][name] = ch
        for N in (3, 4):
            d = [
                r
                for r in out["rows"]
                if r["scene"] == name
                and r["model"] == "modal"
                and r["n_modes"] == N
                and r["substep_scale"] == sig0
                and r["dt"] == 0.05
                and r["newton_tol"] == tol0
            ]
            if d:
                summ["defaults"].setdefault(name, {})[N] = {
                    "tip": d[0]["errors"]["tip"],
                    "us_per_step": d[0]["us_per_step"],
                }
        sig_ref = out["scenes"][name]["reference_substep_scale"]
        fine = sorted(
            (
                r
                for r in out["rows"]
                if r["scene"] == name
                and r["model"] == "modal"
                and r["substep_scale"] == sig_ref
                and r["dt"] == 0.05
                and r["newton_tol"] == REFERENCE_NEWTON_TOL
            ),
            key=lambda r: r["n_modes"],
        )
        summ["rate_modes"][name] = [(r["n_modes"], r["errors"]["tip"]) for r in fine]
        order = sorted(
            (o for o in out["order"] if o["scene"] == name and o["substep_scale"] != NO_SUBSTEPS),
            key=lambda o: -o["substep_scale"],
        )
        summ["rate_order"][name] = [(o["substep_scale"], o["tip"]) for o in order]
        order = sorted(
            (o for o in out["order"] if o["scene"] == name and o["substep_scale"] == NO_SUBSTEPS),
            key=lambda o: -o["dt"],
        )
        summ["rate_dt"][name] = [(o["dt"], o["tip"]) for o in order]
    return summ


# ============================================================================ printing
def _fmt(x, spec=".2e"):
    if x is None:
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return format(x, spec)


def print_report(out: dict) -> None:
    """The tables, on stdout."""
    mi = out["machine"]
    print(
        f"Error against cost ({'quick' if out['quick'] else 'full'} run; {mi['cores']} cores, "
        f"load average {mi['load_average']}, numba {mi['numba']}, "
        f"{mi['threading_layer']} layer)"
    )
    for name, sc in out["scenes"].items():
        ref = out["references"][name]
        print(f"\n== {name}: {sc['title']}")
        line = f"   converged reference: {ref['label']}, {ref['wall_s']:.1f} s"
        if "self_check" in ref:
            sc_ = ref["self_check"]
            line += f"; {ref['self_check_label']}: tip {_fmt(sc_['tip'])}, l_in {_fmt(sc_['l_in'])}"
        print(line)
        print(
            f"   {'model':48s} {'tip':>9s} {'l_in':>9s} {'energy':>9s} {'drift':>9s} "
            f"{'t_event':>8s} {'us/step':>9s} {'us/.05T0':>9s} {'T0/s':>9s} {'peak kB':>8s} "
            f"{'sub/st':>6s}"
        )
        for r in out["rows"]:
            if r["scene"] != name:
                continue
            e = r["errors"]
            c005 = us_per_005_t0(r["us_per_step"], r["dt"])
            cost = (
                f"{r['us_per_step']:9.1f} {c005:9.1f}"
                if not r["over_budget"]
                else f">{r['us_per_step']:8.0f} >{c005:8.0f}"
            )
            mem = "-" if r["peak_bytes"] is None else f"{r['peak_bytes'] / 1024:8.0f}"
            print(
                f"   {r['label'][:48]:48s} {_fmt(e['tip']):>9s} {_fmt(e['l_in']):>9s} "
                f"{_fmt(e['energy']):>9s} {_fmt(e['energy_drift']):>9s} "
                f"{_fmt(e['event_time'], '.1e'):>8s} {cost} {r['sim_time_per_s']:9.0f} "
                f"{mem:>8s} {r['substeps_per_step']:6.2f}"
            )
        cf = out["closed_form"][name]
        print(
            f"   closed form at p = {cf['check_load']:.4f} (theta_l = {cf['theta_l']:.4f}, "
            f"omega_1^2 = {cf['omega2_oracle']:.6g} Omega^2): N: static tip error / "
            "omega_1^2 relative error"
        )
        print(
            "     "
            + "  ".join(
                f"{N}: {_fmt(v['static_tip'], '.1e')}/{_fmt(v['omega2_rel'], '.1e')}"
                for N, v in cf["modes"].items()
            )
        )
        ch = out["summary"]["cheapest"][name]
        print(
            "   cheapest within tip tolerance: "
            + "; ".join(
                f"{t}: "
                + ("none" if v is None else f"{v['label']} ({v['us_per_env_step']:.1f} us)")
                for t, v in ch.items()
            )
        )
        ro = out["summary"]["rate_order"][name]
        rd = out["summary"]["rate_dt"][name]
        if ro or rd:
            print(
                "   time stepping alone (N = 4, tol 1e-12, vs N = 4 at sigma 0.0005): "
                + ", ".join(f"sigma {s:g}: {_fmt(e)}" for s, e in ro)
                + "; no substeps: "
                + ", ".join(f"dt {d:g}: {_fmt(e)}" for d, e in rd)
            )
        rm = out["summary"]["rate_modes"][name]
        if rm:
            print(
                "   spatial error alone (reference substeps and tolerance): "
                + ", ".join(f"N={N}: {_fmt(e)}" for N, e in rm)
            )
    print(f"\n(speed_error wall time {out['wall_s']:.1f} s; us/step: per step of the row's own "
          "dt; us/.05T0: per 0.05 T0 of simulated time)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.speed_error", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--quick", action="store_true", help="fewer configurations")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--scenes", nargs="*", choices=list(SCENES), help="a subset of scenes")
    args = ap.parse_args(argv)
    if args.scenes is not None and not args.scenes:
        ap.error(f"--scenes with no scene is not allowed; allowed: one or more of "
                 f"{', '.join(SCENES)} (or leave --scenes out: every scene)")
    out = run_all(quick=args.quick, scenes=args.scenes)
    if args.json:
        from dynamics.jsonio import dumps

        print(dumps(out, default=json_default))
    else:
        print_report(out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
