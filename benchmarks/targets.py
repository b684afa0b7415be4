"""The speed targets of issues 3, 4 and 6 against one run's figures, and the rows of
``envs/data/model_errors.json`` (the table behind ``model="auto"``)."""

from __future__ import annotations

from benchmarks.common import QUICK_LIMIT_S, SECTIONS

# ============================================================================ targets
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
                "target": "standard scene, one rod: >= 50,000 steps/s at tip error <= 1e-3 lbar "
                "(largest tip distance)",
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
            d = h["default"]
            if c is None:
                cheapest = "none"
            elif (c["n_modes"], c["substep_scale"]) == (d["n_modes"], d["substep_scale"]):
                cheapest = (f"the defaults themselves (N = {c['n_modes']}, sigma = "
                            f"{c['substep_scale']:g})")
            else:
                cheapest = (f"N = {c['n_modes']}, sigma = {c['substep_scale']:g}, "
                            f"{c['us_per_step']:.1f} us/step")
            rows.append(
                {
                    "issue": 3,
                    "target": "hard scene: cost of a tip error (largest distance) <= 1e-3 lbar "
                    "over the first 5 T0; the defaults' error",
                    "measured": (
                        f"defaults (N = {d['n_modes']}, sigma = {d['substep_scale']:g}): "
                        f"{d['tip_error']:.1e} lbar at {d['us_per_step']:.1f} us/step; "
                        f"cheapest at 1e-3: {cheapest}"
                    ),
                    "met": None,
                }
            )
    env = res.get("envs")
    if env and env.get("batch"):
        bt = env["batch"]
        cart = bt["cartpole_steps_per_s"]
        peak = bt["peak"]["gflops"] * 1e9
        for r in bt["rows"]:
            if r["B"] != 1024:
                continue
            if r["model"] == "quasistatic" or r["model"] == "auto":
                rows.append({"issue": 14, "target": f"{r['model']}, 1024 rods, random actions: "
                             ">= 3,000,000 rod-steps/s", "measured": f"{r['random']:,.0f}",
                             "met": r["random"] >= 3e6})
            if r["model"] != "quasistatic":
                need = 1e6 * r["flops_per_rod_step"]
                rows.append({"issue": 14, "target": f"{r['model']}, 1024 rods, random actions: "
                             ">= 1,000,000 rod-steps/s and >= 8x CartPole",
                             "measured": f"{r['random']:,.0f} ({r['random'] / cart:.2f}x); "
                             f"1M needs {need / peak:.0%} of the measured peak, reached "
                             f"{r['random_peak_fraction']:.1%}",
                             "met": r["random"] >= 1e6 and r["random"] >= 8 * cart})
        worst = max(r["python_overhead_us"] for r in bt["rows"])
        rows.append({"issue": 14, "target": "Python per vector step <= 20 us, every B",
                     "measured": f"max {worst:.1f} us", "met": worst <= 20.0,
                     "note": "env step with the kernel replaced by a no-op"})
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


