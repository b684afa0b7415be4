"""``rodsleeve demo``: run a task with the best policy the project ships; GIF, plot, summary.

The demo lives in the training layer (the CLI above the environments), because it runs the
trained policies: ``envs`` imports nothing from ``training``. The GIF's frames are spaced
evenly over the episode actually run (at least 40, at least 2 s); the plot shows the rod
against the oracle's quasi-static path, the deflection and insertion over time (on Track
with the reference ``u_ref(t)`` it tracks), and the controls the agent sets (load and tilt)
over time. Both files are written atomically
(nothing is left on a failure). Registration (:func:`add_demo_parser`) imports nothing
heavy; numba, Gymnasium, matplotlib and pillow are imported when the command runs.
"""

from __future__ import annotations

import argparse

from dynamics.jsonio import dumps

from .args import CLI_ENV_IDS

__all__ = ["FRAMES_MAX", "FRAMES_MIN", "add_demo_parser", "best_policy", "run_demo",
           "tilt_range_deg"]

#: Bounds of ``--frames`` (the GIF's frames; fewer when the episode has fewer steps).
FRAMES_MIN, FRAMES_MAX = 40, 400
#: Bounds of ``--seed`` (numpy's seed range).
SEED_MAX = 2**32 - 1
#: The stiffness ratios the envs support (``envs.base.Q_RANGE``, spelled here so that
#: registering the command imports no env; a test checks that they agree).
Q_RANGE = (0.05, 0.95)
#: The tilts [deg] with a goal at q = 0.3 (``envs.base.usable_tilts`` and, for Tilt, (alpha_max,
#: ``usable_working_tilts``]), rounded inward, for the help (a test checks them).
TILTS_AT_Q03 = {"restabilize": (3.53, 26.78), "track": (0.42, 26.78), "tilt": (26.79, 57.12)}
#: Scene entries of a shipped policy that hold the tilt: dropped when ``--alpha-deg`` or
#: ``--q`` is given (the tilts of another q, or a range around another tilt).
_TILT_KEYS = ("alpha", "alpha_range", "tilt_range")


def add_demo_parser(subparsers) -> None:
    """Register ``demo`` on an argparse ``subparsers`` object."""
    p = subparsers.add_parser(
        "demo", help="run an environment with the best shipped policy; write a GIF and a plot",
        description="Run a RodSleeve task with the best policy the project ships (a trained "
        "one if shipped, else the oracle-informed scripted schedule); write a GIF of the "
        "rod (frames spread over the whole episode) and a PNG of the trajectory against the "
        "oracle's quasi-static path with the controls over time, and print a summary. "
        "Angles in degrees on the command line.")
    p.add_argument("--env", default=CLI_ENV_IDS[0], choices=CLI_ENV_IDS, help="environment id")
    p.add_argument("--model", default="modal",
                   choices=("quasistatic", "modal", "reference", "auto"),
                   help="fidelity of the rod model")
    r, k, t = (TILTS_AT_Q03[x] for x in ("restabilize", "track", "tilt"))
    p.add_argument("--alpha-deg", type=float, default=None,
                   help="tilt [deg] (Tilt: the working tilt); allowed: the tilts with a goal, "
                   "which depend on the task and on --q: at q = 0.3 Restabilize "
                   f"[{r[0]}, {r[1]}], Track [{k[0]}, {k[1]}], Tilt ({t[0]}, {t[1]}] (above "
                   "alpha_max(q)); a tilt outside is refused with the range at its q "
                   "(default: the scene of the shipped policy, else the task's)")
    p.add_argument("--q", type=float, default=None,
                   help=f"stiffness ratio q in [{Q_RANGE[0]}, {Q_RANGE[1]}] (default: the scene "
                   "of the shipped policy, else 0.3; given, the shipped scene's tilt is "
                   "replaced by the task's default tilt at q unless --alpha-deg)")
    p.add_argument("--seed", type=int, default=0,
                   help=f"seed of the episode's reset, in [0, {SEED_MAX}]")
    p.add_argument("--out", default="demo_out", metavar="DIR",
                   help="output folder (created if missing)")
    p.add_argument("--frames", type=int, default=80,
                   help=f"frames in the GIF, in [{FRAMES_MIN}, {FRAMES_MAX}] (all steps when "
                   "the episode is shorter)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run_demo)


def best_policy(env, env_id: str):
    """``(policy, name)``: the shipped trained policy
    (:func:`training.policies.load_shipped_policy`) if the project has one for ``env_id``,
    else the oracle-informed scripted policy (:func:`envs.policies.scripted_policy`)."""
    from envs.policies import scripted_policy

    from .policies import load_shipped_policy

    pol = load_shipped_policy(env_id, env=env)
    if pol is not None:
        return pol, "shipped"
    return scripted_policy(env, "oracle"), "scripted (oracle)"


def frame_steps(n_steps: int, n_frames: int) -> list:
    """The steps to draw (0 = the reset state): ``n_frames`` evenly spaced from the first to
    the last step ``n_steps`` (all of them when the episode is shorter)."""
    import numpy as np

    return sorted({int(k) for k in np.round(np.linspace(0, n_steps, min(n_frames,
                                                                          n_steps + 1)))})


def _episode(env, policy, seed, draw_steps=None):
    """One episode from ``reset(seed)``; returns (rows, total, steps, info0, info, frames),
    drawing the steps in ``draw_steps`` (and the last one) when given."""
    obs, info0 = env.reset(seed=seed)
    policy_reset = getattr(policy, "reset", None)
    if callable(policy_reset):
        policy_reset()
    rows, frames, total, i = [], [], 0.0, 0
    draw = set(draw_steps or ())
    if 0 in draw:
        frames.append((0, env.render()))
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        total += r
        rows.append((info["t"], info["p"], info["alpha"], info["u2"], info["u2_eq"],
                     info["l_in"], info["l_eq"], info["u_ref"]))
        i += 1
        if draw_steps is not None and (i in draw or term or trunc):
            frames.append((i, env.render()))
        if term or trunc:
            return rows, total, i, info0, info, frames


def gif_frame_ms(n_frames: int) -> int:
    """Duration of one GIF frame [ms]: the whole GIF lasts 50 ms per frame, at least 2 s and
    at most 6 s (at least 20 ms a frame)."""
    total = max(2000, min(6000, 50 * n_frames))
    return max(20, round(total / max(n_frames, 1)))


def run_demo(args: argparse.Namespace) -> int:
    import math
    import time

    import gymnasium
    import numpy as np

    import envs  # noqa: F401
    from dynamics.cli_io import OutputSet, check_output_dir
    from dynamics.validation import check_int, check_real

    frames_max = check_int("--frames", args.frames, FRAMES_MIN, FRAMES_MAX)
    seed = check_int("--seed", args.seed, 0, SEED_MAX)
    out = check_output_dir("--out", args.out)
    # the scene the shipped policy was trained for (e.g. Track's fast references, Tilt's
    # tilt-only control), so that the demo shows the trained agent; the flags override it
    kwargs = _shipped_scene(args.env)
    kwargs["model"] = args.model
    if args.q is not None:
        kwargs["q"] = check_real("--q", args.q, *Q_RANGE)
    if args.alpha_deg is not None:
        kwargs["alpha"] = math.radians(check_real("--alpha-deg", args.alpha_deg, 0.0, 90.0,
                                                  unit="deg"))
    if args.q is not None or args.alpha_deg is not None:
        for key in _TILT_KEYS:  # the shipped tilts belong to its own q and tilt
            if key != "alpha" or args.alpha_deg is None:
                kwargs.pop(key, None)
    t_wall = time.perf_counter()
    try:
        env = gymnasium.make(args.env, render_mode="rgb_array", **kwargs)
    except ValueError:
        if args.alpha_deg is not None:
            _check_tilt(args.env, args.alpha_deg, kwargs)  # the env's refusal, in degrees
        raise
    policy, policy_name = best_policy(env, args.env)
    # the episode is deterministic (seeded reset, deterministic policies): a first pass finds
    # its length, a second draws frames evenly over it
    n_steps = _episode(env, policy, seed)[2]
    policy, policy_name = best_policy(env, args.env)  # a fresh policy (scripted ones keep state)
    rows, total, i, info0, info, picked = _episode(env, policy, seed,
                                                  frame_steps(n_steps, frames_max))
    slug = args.env.split("/")[-1].lower()
    gif = out / f"demo_{slug}.gif"
    png = out / f"demo_{slug}.png"
    from PIL import Image

    ims = [Image.fromarray(f) for _, f in picked]
    frame_ms = gif_frame_ms(len(ims))
    with OutputSet() as outs:
        outs.folder(out)
        ims[0].save(outs.temp(gif), format="GIF", save_all=True, append_images=ims[1:],
                    duration=frame_ms, loop=0)
        _plot(np.array(rows), env, outs.temp(png), args.env)
    cfg = env.unwrapped.config
    summary = dict(env=args.env, model=cfg.model_kind, n_modes=cfg.model_modes, q=cfg.q,
                   alpha_deg=math.degrees(info0["alpha"]), policy=policy_name,
                   outcome=info["outcome"], steps=i, time_T0=info["t"], ret=total,
                   # null where not applicable: no time on Track or when not restabilized,
                   # no tracking error off Track
                   restabilize_time_T0=(info["restabilize_time"] if cfg.task != "track"
                                        and info["restabilize_time"] >= 0 else None),
                   max_deflection=info["max_deflection"],
                   tracking_error=info["tracking_error"] if cfg.task == "track" else None,
                   gif=str(gif), plot=str(png), gif_frames=len(ims),
                   gif_seconds=len(ims) * frame_ms / 1000.0,
                   gif_steps=[int(k) for k, _ in picked],
                   wall_s=time.perf_counter() - t_wall)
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
        print(f"  wrote {gif} ({len(ims)} frames over the {i} steps, "
              f"{summary['gif_seconds']:.1f} s) and {png} ({summary['wall_s']:.1f} s)")
    env.close()
    return 0


def tilt_range_deg(env_id: str, q: float = 0.3, straight_tol: float = 0.01) -> tuple:
    """``(lo, hi, low_open)``: the tilts [deg] with a goal for ``env_id`` at ``q`` (the
    env's own: Restabilize and Track ``envs.base.usable_tilts``; Tilt's working tilts above
    ``alpha_max(q)`` up to ``envs.base.usable_working_tilts``), rounded inward to 0.01 deg;
    None where there is none."""
    import math

    from dynamics.equilibrium import alpha_max
    from envs.base import usable_tilts, usable_working_tilts

    task = env_id.split("/")[-1].split("-v")[0].lower()
    if task == "tilt":
        hi = usable_working_tilts(q, straight_tol)
        if hi is None:
            return None
        lo, low_open = alpha_max(q).alpha_max, True
    else:
        usable = usable_tilts(task, q, straight_tol)
        if usable is None:
            return None
        (lo, hi), low_open = usable, False
    return (math.ceil(math.degrees(lo) * 100) / 100, math.floor(math.degrees(hi) * 100) / 100,
            low_open)


def _check_tilt(env_id: str, alpha_deg: float, kwargs: dict) -> None:
    """The env refused the scene: if ``--alpha-deg`` is outside the tilts with a goal, a
    ``ValueError`` naming the option and the range in degrees (else it returns, and the
    env's own error stands)."""
    q = float(kwargs.get("q", 0.3))
    tol = float(kwargs.get("straight_tol", 0.01))
    rng = tilt_range_deg(env_id, q, tol)
    if rng is None:
        return
    lo, hi, low_open = rng
    inside = (alpha_deg > lo if low_open else alpha_deg >= lo) and alpha_deg <= hi
    if not inside:
        what = ("the working tilts above alpha_max(q) with a goal" if low_open
                else "the tilts with a goal")
        raise ValueError(f"--alpha-deg = {alpha_deg:g} is out of range; allowed: in "
                         f"{'(' if low_open else '['}{lo:g}, {hi:g}] deg ({env_id} at q = "
                         f"{q:g}: {what})") from None


def _shipped_scene(env_id: str) -> dict:
    """The env arguments of the shipped policy's scene, or {} (none shipped)."""
    from .policies import shipped_scene

    return dict(shipped_scene(env_id) or {})


def _plot(rows, env, path, env_id):
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from dynamics.equilibrium import loading_path
    from dynamics.figures import _plot_path_curve, _snap_legend_entry

    cfg = env.unwrapped.config
    t, p, a, u2, u2eq, l_in, l_eq, u_ref = rows.T
    fig, axs = plt.subplots(1, 3, figsize=(15, 4))
    ax = axs[0]
    snapped = False
    tilts = sorted({round(float(a[0]), 9), round(float(a[-1]), 9), round(float(np.min(a)), 9)})
    for k, alpha in enumerate(tilts):
        lp = loading_path(cfg.q, alpha, 600, cfg.lhat)
        keep = int(np.count_nonzero(lp.p <= max(p.max() * 1.1, 0.1)))  # p rises along a path
        # dashed, and a snap a jump (a gap and an arrow), not a line of equilibria
        snapped |= _plot_path_curve(ax, lp, lp.u2[:keep], lp.p[:keep], f"C{k}",
                                    stable=np.ones(keep, dtype=bool),
                                    label=f"oracle path, alpha = {math.degrees(alpha):.1f} deg",
                                    stable_style=dict(ls="--", lw=1))
    if snapped:
        _snap_legend_entry(ax)
    ax.plot(u2, p, "-", lw=1.5, color=f"C{len(tilts)}", label=f"rod ({cfg.model_kind})")
    ax.set_xlabel("tip deflection u2 / lbar")
    ax.set_ylabel("load p = P / (k lbar)")
    ax.legend(fontsize=7)
    ax = axs[1]
    ax.plot(t, u2, label="u2 (rod)")
    ax.plot(t, u2eq, "--", label="u2_eq (oracle at the current load)")
    ax.plot(t, l_in, label="l_in (rod)")
    ax.plot(t, l_eq, ":", label="l_eq (oracle)")
    if cfg.task == "track":  # the reference the agent tracks, u_ref(t), on the same axes as u2
        # a wide grey band behind u2, so that both stay visible where they agree
        ax.plot(t, u_ref, "-", color="0.6", lw=4.0, alpha=0.6, zorder=1,
                label="u_ref (Track reference)")
    ax.set_xlabel("t / T0")
    ax.set_ylabel("lbar")
    ax.legend(fontsize=7)
    # the controls the agent sets: the tilt (Tilt's action) and the load (Restabilize's)
    ax = axs[2]
    ax.plot(t, np.degrees(a), color="C3", label="tilt alpha [deg]")
    ax.set_xlabel("t / T0")
    ax.set_ylabel("tilt alpha [deg]", color="C3")
    ax.set_title("controls", fontsize=9)
    ax2 = ax.twinx()
    ax2.plot(t, p, color="C0", lw=1, label="load p")
    ax2.set_ylabel("load p = P / (k lbar)", color="C0")
    fig.suptitle(env_id)
    fig.tight_layout()
    fig.savefig(path, dpi=90, format="png")
    plt.close(fig)
