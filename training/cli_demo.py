"""``rodsleeve demo``: run a task with the best policy the project ships; GIF, plot, summary.

Registration (:func:`add_env_parsers`) imports nothing heavy; numba, Gymnasium, matplotlib
and pillow are imported when the command runs.
"""

from __future__ import annotations

import argparse

from dynamics.jsonio import dumps

__all__ = ["add_env_parsers", "run_demo"]

_IDS = ("RodSleeve/Restabilize-v0", "RodSleeve/Tilt-v0", "RodSleeve/Track-v0")


def add_env_parsers(subparsers) -> None:
    p = subparsers.add_parser(
        "demo", help="run an environment with the best shipped policy; write a GIF and a plot",
        description="Run a RodSleeve task with the best policy the project ships (a trained "
        "one if shipped, else the oracle-informed scripted schedule); write a GIF of the "
        "rod and a PNG of the trajectory against the oracle's quasi-static path, and print a "
        "summary. Angles in degrees on the command line.")
    p.add_argument("--env", default=_IDS[0], choices=_IDS, help="environment id")
    p.add_argument("--model", default="modal",
                   choices=("quasistatic", "modal", "reference", "auto"), help="fidelity")
    p.add_argument("--alpha-deg", type=float, default=None, help="tilt [deg] (default: the "
                   "scene of the shipped policy, else the task's)")
    p.add_argument("--q", type=float, default=None, help="stiffness ratio q (default: the "
                   "scene of the shipped policy, else 0.3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="demo_out", help="output folder")
    p.add_argument("--frames", type=int, default=80, help="frames in the GIF (at most)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run_demo)


def run_demo(args: argparse.Namespace) -> int:
    import math
    import pathlib
    import time

    import gymnasium
    import numpy as np

    import envs  # noqa: F401
    from dynamics.validation import check_int, check_real

    from .policies import best_policy

    frames_max = check_int("frames", args.frames, 2, 1000)
    # the scene the shipped policy was trained for (e.g. Track's fast references, Tilt's
    # tilt-only control), so that the demo shows the trained agent; the flags override it
    kwargs = _shipped_scene(args.env)
    kwargs["model"] = args.model
    if args.q is not None:
        kwargs["q"] = check_real("q", args.q, 0.0, 1.0, low_open=True, high_open=True)
    if args.alpha_deg is not None:
        kwargs["alpha"] = math.radians(check_real("alpha_deg", args.alpha_deg, 0.0, 90.0,
                                                  unit="deg"))
    t_wall = time.perf_counter()
    env = gymnasium.make(args.env, render_mode="rgb_array", **kwargs)
    policy, policy_name = best_policy(env, args.env)
    obs, info0 = env.reset(seed=args.seed)
    rows, frames = [], []
    total = 0.0
    n_max = env.spec.max_episode_steps
    every = max(1, n_max // frames_max)
    frames.append(env.render())
    i = 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        total += r
        rows.append((info["t"], info["p"], info["alpha"], info["u2"], info["u2_eq"],
                     info["l_in"], info["l_eq"]))
        i += 1
        if i % every == 0 or term or trunc:
            frames.append(env.render())
        if term or trunc:
            break
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    slug = args.env.split("/")[-1].lower()
    gif = out / f"demo_{slug}.gif"
    png = out / f"demo_{slug}.png"
    from PIL import Image

    ims = [Image.fromarray(f) for f in frames[:frames_max + 1]]
    ims[0].save(gif, save_all=True, append_images=ims[1:], duration=60, loop=0)
    _plot(np.array(rows), env, png, args.env)
    cfg = env.unwrapped.config
    summary = dict(env=args.env, model=cfg.model_kind, n_modes=cfg.model_modes, q=cfg.q,
                   alpha_deg=math.degrees(info0["alpha"]), policy=policy_name,
                   outcome=info["outcome"], steps=i, time_T0=info["t"], ret=total,
                   restabilize_time_T0=info["restabilize_time"],
                   max_deflection=info["max_deflection"], tracking_error=info["tracking_error"],
                   gif=str(gif), plot=str(png), wall_s=time.perf_counter() - t_wall)
    if args.json:
        print(dumps(summary, indent=1))
    else:
        print(f"{args.env} ({cfg.model_kind}, q = {cfg.q:g}, alpha = "
              f"{summary['alpha_deg']:.2f} deg), policy: {policy_name}")
        print(f"  outcome: {info['outcome']} after {i} steps ({info['t']:.2f} T0), return "
              f"{total:.3f}")
        if cfg.task != "track":
            rt = info["restabilize_time"]
            print("  time to restabilize: " + (f"{rt:.2f} T0" if rt >= 0 else "not reached"))
        else:
            print(f"  mean tracking error |u2 - u_ref| / A: {info['tracking_error']:.4f}")
        print(f"  largest deflection |u2|: {info['max_deflection']:.4f} lbar")
        print(f"  wrote {gif} and {png} ({summary['wall_s']:.1f} s)")
    env.close()
    return 0


def _shipped_scene(env_id: str) -> dict:
    """The env arguments of the shipped policy's scene, or {} (none shipped, or no
    training package)."""
    try:
        from training.policies import shipped_scene
    except ImportError:
        return {}
    return dict(shipped_scene(env_id) or {})


def _plot(rows, env, path, env_id):
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from dynamics.equilibrium import loading_path

    cfg = env.unwrapped.config
    t, p, a, u2, u2eq, l_in, l_eq = rows.T
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    ax = axs[0]
    for alpha in sorted({round(float(a[0]), 9), round(float(a[-1]), 9),
                         round(float(np.min(a)), 9)}):
        lp = loading_path(cfg.q, alpha, 600, cfg.lhat)
        keep = lp.p <= max(p.max() * 1.1, 0.1)
        ax.plot(lp.u2[keep], lp.p[keep], "--", lw=1,
                label=f"oracle path, alpha = {math.degrees(alpha):.1f} deg")
    ax.plot(u2, p, "-", lw=1.5, label=f"rod ({cfg.model_kind})")
    ax.set_xlabel("tip deflection u2 / lbar")
    ax.set_ylabel("load p = P / (k lbar)")
    ax.legend(fontsize=7)
    ax = axs[1]
    ax.plot(t, u2, label="u2 (rod)")
    ax.plot(t, u2eq, "--", label="u2_eq (oracle at the current load)")
    ax.plot(t, l_in, label="l_in (rod)")
    ax.plot(t, l_eq, ":", label="l_eq (oracle)")
    ax.set_xlabel("t / T0")
    ax.set_ylabel("lbar")
    ax.legend(fontsize=7)
    fig.suptitle(env_id)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
