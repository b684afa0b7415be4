"""``rodsleeve compare``: learning curves of runs and one episode of each policy (PNG).

Top row: the validation curves of every run folder (``evaluations.csv``: mean return, and
the success rate with the mean time to restabilize, or the tracking error, against the
environment steps). Bottom row: one episode (the same seed and scene for all) of each run's
agent, of the best constant ramp (from the run's ``evaluation_<scene>.json`` when
``rodsleeve evaluate`` wrote it, else from a sweep over ``COMPARE_SWEEP_EPISODES`` episodes),
of the scripted oracle policy and (Tilt, tilt-only env) of the constant-tilt policy: the
trajectory in the load-deflection plane against the oracle's quasi-static loading path
(Restabilize, Tilt), or the tip deflection against the reference (Track), and the time
series of the load (Tilt: the tilt) and the deflection.
"""

from __future__ import annotations

import csv
import json
import math
import pathlib

import numpy as np

__all__ = ["COMPARE_SWEEP_EPISODES", "compare", "read_curve"]

#: Episodes of the ramp sweep when a run has no evaluation file.
COMPARE_SWEEP_EPISODES = 10


def read_curve(run_dir) -> dict:
    """The validation curve of a run folder as arrays (empty if none)."""
    path = pathlib.Path(run_dir) / "evaluations.csv"
    cols: dict[str, list] = {}
    if path.is_file():
        with open(path, newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                for k, v in row.items():
                    cols.setdefault(k, []).append(float(v) if v not in ("", "nan") else math.nan)
    return {k: np.array(v) for k, v in cols.items()}


def _best_ramp(run, scene, seed):
    """The best constant ramp's rate: from the run's evaluation file, else a small sweep."""
    from .evaluate import ramp_sweep, scene_settings

    path = pathlib.Path(run.run_dir) / f"evaluation_{scene}.json"
    if path.is_file():
        data = json.loads(path.read_text())
        sw = data.get("sweep")
        if sw and sw.get("best", -1) >= 0:
            return float(sw["best_rate"]), "evaluation file"
    env_kwargs, options = scene_settings(run.config, scene)
    sweep, _ = ramp_sweep(
        run.env_id,
        env_kwargs,
        options,
        [seed + e for e in range(COMPARE_SWEEP_EPISODES)],
        rates=24,
        refine=4,
    )
    if sweep.best < 0:
        return None, "no ramp qualifies"
    return float(sweep.best_rate), f"sweep over {COMPARE_SWEEP_EPISODES} episodes"


def compare(
    run_dirs, out="compare.png", seed: int = 10_000, scene: str = "config", dpi: int = 90
) -> dict:
    """Write the comparison plot of ``run_dirs`` to ``out`` (``dpi``: resolution of the
    PNG, 12 x 8.5 inches); returns a summary dict."""
    from dynamics.validation import check_int

    from .factory import numba_threads

    dpi = check_int("dpi", dpi, 20, 600)
    with numba_threads(1):
        return _compare(run_dirs, out, seed, scene, dpi)


def _compare(run_dirs, out, seed, scene, dpi):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from envs.policies import ConstantRampPolicy

    from .evaluate import (
        _TASKS,
        ConstantRows,
        PerRow,
        agent_policy,
        baseline_policies,
        load_run,
        rollout,
        scene_settings,
    )

    if not run_dirs:
        raise ValueError("compare needs at least one run folder")
    runs = [load_run(d) for d in run_dirs]
    env_ids = {r.env_id for r in runs}
    if len(env_ids) != 1:
        raise ValueError(
            f"the run folders are of different envs {sorted(env_ids)}; allowed: runs of one env id"
        )
    env_id = runs[0].env_id
    task = _TASKS[env_id]
    env_kwargs, options = scene_settings(runs[0].config, scene)
    episodes = []
    for r in runs:
        episodes.append(
            (
                f"agent {r.algo} ({pathlib.Path(r.run_dir).name[:28]})",
                agent_policy(r.model, r.vecnormalize),
            )
        )
    if task != "track":
        rate, _ = _best_ramp(runs[0], scene, seed)
        if rate is not None:
            episodes.append(
                (
                    f"best constant ramp {rate:.4g}",
                    lambda v, rate=rate: PerRow(v, lambda e: ConstantRampPolicy(e, load=rate)),
                )
            )
    for name, _, _, factory in baseline_policies(env_id):
        if name != "full throttle":
            episodes.append((name, factory))
    if task == "tilt" and not env_kwargs.get("control_load", True):
        # the agent's env steers the tilt only: tilt rate 0 is the constant-tilt policy
        # (with the env's automatic load ramp), which fails from tilts above alpha_max
        episodes.append(
            (
                "constant tilt (automatic load ramp)",
                lambda v: ConstantRows(np.zeros((v.num_envs, 1))),
            )
        )
    results = []
    for name, factory in episodes:
        b = rollout(env_id, env_kwargs, options, factory, [seed], trace_row=0)
        results.append((name, b))

    fig, axs = plt.subplots(2, 2, figsize=(12, 8.5))
    ax = axs[0, 0]
    for r in runs:
        c = read_curve(r.run_dir)
        if c:
            ax.plot(
                c["timesteps"],
                c["mean_return"],
                "o-",
                ms=3,
                label=pathlib.Path(r.run_dir).name[:40],
            )
    ax.set_xlabel("environment steps")
    ax.set_ylabel("validation mean return")
    ax.legend(fontsize=7)
    ax.set_title("learning curves")
    ax = axs[0, 1]
    for r in runs:
        c = read_curve(r.run_dir)
        if not c:
            continue
        if task == "track":
            ax.plot(c["timesteps"], c["mean_tracking_error"], "o-", ms=3)
            ax.set_ylabel("validation tracking error |u2 - u_ref| / A")
        else:
            ax.plot(
                c["timesteps"],
                c["mean_restabilize_time"],
                "o-",
                ms=3,
                label="mean time to restabilize [T0]",
            )
            ax2 = ax.twinx()
            ax2.plot(
                c["timesteps"],
                100 * c["success_rate"],
                "s--",
                ms=3,
                color="gray",
                label="success rate [%]",
            )
            ax2.set_ylabel("success rate [%]")
            ax2.set_ylim(0, 105)
            ax.set_ylabel("mean time to restabilize [T0]")
    ax.set_xlabel("environment steps")
    ax = axs[1, 0]
    if task == "track":
        tr = results[0][1].trace
        ax.plot(tr["t"], tr["u_ref"], "k--", lw=1, label="reference u_ref")
        for name, b in results:
            ax.plot(
                b.trace["t"],
                b.trace["u2"],
                lw=1.2,
                label=f"{name}: error {b.tracking_error[0]:.3g}",
            )
        ax.set_xlabel("t / T0")
        ax.set_ylabel("tip deflection u2 / lbar")
    else:
        from dynamics.equilibrium import loading_path

        cfg = runs[0].config
        q = (cfg.get("env_kwargs") or {}).get("q", 0.3)
        lhat = (cfg.get("env_kwargs") or {}).get("lhat", 0.5)
        alphas = sorted(
            {round(float(results[0][1].trace["alpha"][0]), 9)}
            | {round(float(np.min(b.trace["alpha"])), 9) for _, b in results}
        )
        for alpha in alphas:
            lp = loading_path(q, alpha, 600, lhat)
            keep = lp.p <= 1.0 / math.cos(alpha)
            ax.plot(lp.u2[keep], lp.p[keep], "k--", lw=0.8, alpha=0.7)
        ax.plot([], [], "k--", lw=0.8, label="oracle loading path")
        for name, b in results:
            rt = b.restabilize_time[0]
            lab = f"{name}: {b.outcomes[0]}" + (f" at {rt:.2f} T0" if rt >= 0 else "")
            ax.plot(b.trace["u2"], b.trace["p"], lw=1.2, label=lab)
        ax.set_xlabel("tip deflection u2 / lbar")
        ax.set_ylabel("load p = P / (k lbar)")
    ax.legend(fontsize=7)
    ax.set_title(f"one episode, seed {seed}")
    ax = axs[1, 1]
    if task == "tilt":  # the tilt is the agent's action: tilt against time, deflection dotted
        ax2 = ax.twinx()
        for name, b in results:
            (line,) = ax.plot(
                b.trace["t"], np.degrees(b.trace["alpha"]), lw=1.2, label=f"tilt: {name}"
            )
            ax2.plot(b.trace["t"], b.trace["u2"], ":", lw=1.0, color=line.get_color())
        from dynamics.equilibrium import alpha_max

        q = (runs[0].config.get("env_kwargs") or {}).get("q", 0.3)
        ax.axhline(
            math.degrees(alpha_max(q).alpha_max), color="k", lw=0.8, ls="--", label="alpha_max(q)"
        )
        ax.plot([], [], "k:", label="u2 (dotted, right axis)")
        ax.set_ylabel("tilt alpha [deg]")
        ax2.set_ylabel("tip deflection u2 / lbar")
    else:
        for name, b in results:
            (line,) = ax.plot(b.trace["t"], b.trace["p"], lw=1.2, label=f"p: {name}")
            ax.plot(b.trace["t"], b.trace["u2"], ":", lw=1.2, color=line.get_color())
        ax.plot([], [], "k:", label="u2 (dotted)")
        ax.set_ylabel("load p (solid), tip deflection u2 / lbar (dotted)")
    ax.set_xlabel("t / T0")
    ax.legend(fontsize=7)
    fig.suptitle(f"{env_id} ({scene} scene)")
    fig.tight_layout()
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    rows = []
    for name, b in results:
        rt = float(b.restabilize_time[0])
        rows.append(
            {
                "name": name,
                "outcome": b.outcomes[0],
                "restabilize_time": rt if (task != "track" and rt >= 0) else None,
                "tracking_error": float(b.tracking_error[0]) if task == "track" else None,
                "max_deflection": float(b.max_deflection[0]),
                "ret": float(b.returns[0]),
            }
        )
    return {"plot": str(out), "env_id": env_id, "seed": seed, "scene": scene, "episodes": rows}
