"""``rodsleeve simulate``: a ramp of the load on the Ritz model, written to a CSV file.

::

    rodsleeve simulate --q Q --alpha-deg A --lhat L --damping C --p-final PF --ramp-time TR \\
        --t-end T [--tol TOL | --substep-scale S] [--modes N] [--dt DT]
        [--method env|converged|reference] --out traj.csv \\
        [--plot FILE] [--gif FILE] [--json]

The load is ramped from 0 to ``PF`` over ``TR`` (then held; ``TR = 0`` is a step load applied
to the rod at rest); time in units of ``T0 = lbar^2 sqrt(gamma/B)``; the rod starts straight,
unloaded and at rest. The CSV has the columns ``t, p, alpha, l_in, u1, u2, theta_tip, F_c,
kinetic, potential``: time [T0], load ``P/(k lbar)``, tilt [rad], exit position, tip
displacements [lbar], tip rotation [rad], configurational force [k lbar] (so that
``l_in + F_c = p cos(alpha)`` in equilibrium), kinetic and potential energy [B/lbar]
(potential = bending + spring + the dead load's potential, so that kinetic + potential is
conserved at constant load without damping). ``--json`` prints one JSON object: the events,
the final state, the energy drift, the wall time. Bad input (a number out of range, more
than :data:`MAX_STEPS` steps, an output path whose folder does not exist) prints one line on
stderr and exits with status 2 before anything is computed; a diverged or failed
integration exits with status 1. The CSV, the plot and the GIF are written atomically and
together (:class:`dynamics.cli_io.OutputSet`): a failure leaves none of them.
"""

from __future__ import annotations

import math
import sys

from dynamics.jsonio import dumps

__all__ = ["add_simulate_parser", "run_simulate", "CSV_COLUMNS"]

#: Columns of the trajectory CSV, in order.
CSV_COLUMNS = ("t", "p", "alpha", "l_in", "u1", "u2", "theta_tip", "F_c", "kinetic",
               "potential")

#: Runs with more env steps than this show a progress bar (on a terminal).
PROGRESS_STEPS = 5000
#: The largest number of output steps ``t_end / dt`` (about 200 MB of memory and of CSV).
MAX_STEPS = 2_000_000


def add_simulate_parser(subparsers) -> None:
    """Register ``simulate`` on an argparse ``subparsers`` object."""
    p = subparsers.add_parser(
        "simulate", help="simulate a load ramp on the dynamic (Ritz) model",
        description="Ramp the load from 0 to --p-final over --ramp-time (then hold) on the Ritz "
        "model of the rod in the sleeve, starting straight, unloaded and at rest. Time in T0, "
        "lengths in lbar, angles in degrees on the command line (radians in the CSV).")
    # numbers are parsed by the validation layer, so that bad input gives one clear line
    p.add_argument("--q", required=True, metavar="Q",
                   help="stiffness ratio 16 k lbar^3/(27 pi^2 B), in [1e-3, 100] (the other "
                   "commands' range)")
    p.add_argument("--alpha-deg", required=True, metavar="A", help="tilt [deg] in [0, 90)")
    p.add_argument("--lhat", default="0.5", metavar="L",
                   help="inside length lhat/lbar, in [0, 100]")
    p.add_argument("--damping", default="0", metavar="C",
                   help="viscous damping c >= 0 per unit length, in sqrt(gamma B)/lbar^2")
    p.add_argument("--p-final", required=True, metavar="PF",
                   help="final load P/(k lbar), in [0, 1e5]")
    p.add_argument("--ramp-time", required=True, metavar="TR",
                   help="ramp duration [T0] >= 0 (0: a step load on the rod at rest)")
    p.add_argument("--t-end", required=True, metavar="T",
                   help=f"end time [T0] > 0 (at most {MAX_STEPS:,} steps of --dt)")
    p.add_argument("--modes", default=None, metavar="N",
                   help="number of rotation modes N in [1, 64] (default for env: chosen by "
                   "the modal error estimate, N = 4, 6, ... <= 12; 12 for converged and "
                   "reference)")
    p.add_argument("--tol", default=None, metavar="TOL",
                   help="error tolerance [lbar] of the exit and tip positions, in [1e-9, 0.1] "
                   "(default 1e-3; env and converged): the integrator's local error control "
                   "and the choice of N")
    p.add_argument("--substep-scale", default=None, metavar="S",
                   help="fixed substeps h <= S (1 - l_in)^2 [T0] instead of the error control "
                   "(the old integrator; method env only: an error with the others)")
    p.add_argument("--dt", default="0.05", metavar="DT",
                   help="env step / output interval [T0], in (0, t_end]")
    p.add_argument("--method", default="env", metavar="{env,converged,reference}",
                   help="env: the environments' Gauss integrator, error-controlled; converged: "
                   "the same at tol 1e-7 and N = 12; reference: scipy solve_ivp (DOP853, "
                   "tight tolerances) on the same equations")
    p.add_argument("--out", required=True, metavar="CSV",
                   help="trajectory CSV file to write (its folder must exist)")
    p.add_argument("--plot", metavar="FILE", help="write a PNG plot of the trajectory (.png)")
    p.add_argument("--gif", metavar="FILE", help="write an animated GIF of the rod (.gif)")
    p.add_argument("--json", action="store_true", help="print a JSON summary (for machines)")
    p.set_defaults(func=run_simulate)


def _parse(args):
    from .validation import check_choice, check_int, check_real

    # the ranges of the oracle's commands (README: bad input on every command)
    q = check_real("q", args.q, 1e-3, 100.0)
    alpha_deg = check_real("alpha_deg", args.alpha_deg, 0.0, 90.0, high_open=True, unit="deg")
    lhat = check_real("lhat", args.lhat, 0.0, 100.0)
    damping = check_real("damping", args.damping, 0.0)
    p_final = check_real("p_final", args.p_final, 0.0, 1e5)
    ramp_time = check_real("ramp_time", args.ramp_time, 0.0, unit="T0")
    t_end = check_real("t_end", args.t_end, 0.0, low_open=True, unit="T0")
    dt = check_real("dt", args.dt, 0.0, low_open=True, unit="T0")
    modes = None if args.modes is None else check_int("modes", _int_like(args.modes), 1, 64)
    check_choice("method", args.method, ("env", "converged", "reference"))
    if t_end / dt > 5e7:
        raise ValueError(f"t_end / dt = {t_end / dt:g} steps is too many; allowed: <= 5e7")
    return q, alpha_deg, lhat, damping, p_final, ramp_time, t_end, dt, modes


def _check_outputs(args, t_end, dt):
    """The sizes and the output paths, checked before anything is computed."""
    from .cli_io import check_output_file

    if dt > t_end:
        raise ValueError(f"dt = {dt:g} T0 is larger than t_end = {t_end:g} T0; allowed: "
                         "0 < dt <= t_end")
    if t_end / dt > MAX_STEPS:
        raise ValueError(f"t_end / dt = {t_end / dt:.3g} steps is too many; allowed: <= "
                         f"{MAX_STEPS:.3g} (about 200 MB): raise --dt or lower --t-end")
    paths = {"out": check_output_file("out", args.out)}
    if args.plot is not None:
        paths["plot"] = check_output_file("plot", args.plot, (".png",))
    if args.gif is not None:
        paths["gif"] = check_output_file("gif", args.gif, (".gif",))
    seen = {}
    for name, path in paths.items():
        key = path.resolve()
        if key in seen:
            raise ValueError(f"{seen[key]} and {name} are the same file {str(path)!r}; "
                             "allowed: distinct files")
        seen[key] = name
    return paths


def _accuracy_options(args) -> dict:
    """``tol``/``settings`` keywords of :func:`dynamics.simulation.simulate` from ``--tol`` and
    ``--substep-scale`` (checked there and here)."""
    from .validation import check_real

    kw = {}
    tol = getattr(args, "tol", None)
    scale = getattr(args, "substep_scale", None)
    if tol is not None and scale is not None:
        raise ValueError("give --tol (error control) or --substep-scale (fixed substeps), "
                         "not both")
    method = getattr(args, "method", "env")
    if scale is not None and method != "env":
        raise ValueError(f"--substep-scale applies to --method env, not {method!r} (which "
                         "chooses its own steps); allowed: --method env")
    if tol is not None:
        kw["tol"] = check_real("tol", tol, 1e-9, 0.1, unit="lbar")
    if scale is not None:
        kw["settings"] = {"substep_scale": check_real("substep_scale", scale, 0.0,
                                                      low_open=True, unit="T0")}
    return kw


def _int_like(text):
    try:
        return int(text)
    except (TypeError, ValueError):
        try:
            return float(text)
        except (TypeError, ValueError):
            return text


def _write_csv(path, res):
    import numpy as np

    cols = np.column_stack([res.t, res.p, res.alpha, res.l_in, res.u1, res.u2, res.theta_tip,
                            res.F_c, res.kinetic, res.potential])
    np.savetxt(path, cols, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
               fmt="%.10g")


def _plot(path, res, q, alpha, lhat):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    ax[0].plot(res.t, res.p, label="p")
    ax[0].plot(res.t, res.l_in, label="l_in")
    ax[0].plot(res.t, res.u2, label="u2")
    ax[0].set_xlabel("t [T0]")
    ax[0].legend()
    ax[1].plot(res.t, res.kinetic, label="kinetic")
    ax[1].plot(res.t, res.potential - res.potential[0], label="potential - potential(0)")
    ax[1].set_xlabel("t [T0]")
    ax[1].set_ylabel("[B/lbar]")
    ax[1].legend()
    ax[2].plot(res.u2, res.p, label="dynamic")
    if alpha > 0:
        try:
            from .equilibrium import loading_path

            path_ = loading_path(q, alpha, n_points=400, lhat=lhat)
            ax[2].plot(path_.u2, path_.p, "k--", lw=1, label="oracle path")
        except (ValueError, RuntimeError):   # no path to draw: the plot goes without it
            ax[2].set_title("(no oracle path)")
    ax[2].set_xlabel("u2 [lbar]")
    ax[2].set_ylabel("p")
    ax[2].legend()
    fig.suptitle(f"q = {q:g}, alpha = {math.degrees(alpha):g} deg, lhat = {lhat:g}: {res.message}")
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)


def _gif(path, res, frames=80):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.animation import FuncAnimation, PillowWriter

    from . import model as _m

    N = res.n_modes
    model = _m.make_model(N)
    xi = np.linspace(0.0, 1.0, 41)
    th, x, y = np.empty(41), np.empty(41), np.empty(41)
    idx = np.unique(np.linspace(0, res.t.size - 1, min(frames, res.t.size)).astype(int))
    lhat = float(res.params[1])
    fig, ax = plt.subplots(figsize=(4, 4))
    span = 1.2 + lhat
    ax.set_xlim(-0.5 - lhat, 1.3)
    ax.set_ylim(-0.6 * span, 0.6 * span)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.8", lw=0.5)
    ax.fill_between([-0.5 - lhat, 0.0], -0.03, 0.03, color="0.6")
    line, = ax.plot([], [], "b-", lw=2)
    title = ax.set_title("")

    def draw(k):
        i = idx[k]
        s = np.ascontiguousarray(res.state[i])
        _m.outside_shape(s, model, xi, th, x, y)
        line.set_data(np.concatenate([[-s[0] - lhat, 0.0], x]), np.concatenate([[0.0, 0.0], y]))
        title.set_text(f"t = {res.t[i]:.2f} T0, p = {res.p[i]:.3f}")
        return line, title

    anim = FuncAnimation(fig, draw, frames=idx.size, blit=False)
    anim.save(path, writer=PillowWriter(fps=15))
    plt.close(fig)


def run_simulate(args) -> int:
    """Run ``rodsleeve simulate``; returns the exit status (2 on bad input)."""
    try:
        q, alpha_deg, lhat, damping, p_final, ramp_time, t_end, dt, modes = _parse(args)
        paths = _check_outputs(args, t_end, dt)
        from .cli_io import OutputSet
        from .simulation import TIME_CHECK_RATIO, ramp, simulate

        alpha = math.radians(alpha_deg)
        n_steps = int(math.ceil(t_end / dt))
        res = simulate(q, alpha, lhat, damping, p=ramp(p_final, ramp_time), t_end=t_end, dt=dt,
                       n_modes=modes, method=args.method, **_accuracy_options(args),
                       breakpoints=(ramp_time,) if ramp_time > 0 else (),
                       progress=n_steps > PROGRESS_STEPS and sys.stderr.isatty())
        with OutputSet() as outs:
            _write_csv(outs.temp(paths["out"]), res)
            if "plot" in paths:
                _plot(outs.temp(paths["plot"]), res, q, alpha, lhat)
            if "gif" in paths:
                _gif(outs.temp(paths["gif"]), res)
    except ValueError as exc:
        print(f"rodsleeve simulate: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"rodsleeve simulate: cannot write output: {exc}", file=sys.stderr)
        return 2
    summary = {
        "q": q, "alpha_deg": alpha_deg, "lhat": lhat, "damping": damping, "p_final": p_final,
        "ramp_time": ramp_time, "t_end": t_end, "dt": dt, "modes": res.n_modes,
        "method": res.method, "status": res.status, "success": res.success,
        "message": res.message,
        "events": [{"kind": e.kind, "t": e.t, "message": e.message} for e in res.events],
        "final_state": res.final_state(), "energy_drift": res.energy_drift,
        "wall_time": res.wall_time, "steps": res.steps, "substeps": res.substeps,
        "tol": res.tol, "modes_tried": list(res.modes_tried),
        "modal_error_estimate": res.modal_error_estimate,
        "time_error_estimate": res.time_error_estimate,
        "time_error_check": res.time_error_check, "time_tol_used": res.time_tol_used,
        "time_check_met": res.time_check_met, "modal_check_met": res.modal_check_met,
        "max_substeps_per_step": res.max_substeps_per_step,
        "rejected_pairs": res.rejected_pairs,
        "out": args.out,
    }
    if args.json:
        print(dumps(summary))
    else:
        fs = res.final_state()
        print(f"{res.message} {res.steps} steps of {dt:g} T0 in {res.wall_time:.3g} s "
              f"(N = {res.n_modes}, {res.method}).")
        for e in res.events:
            print(f"event: {e.kind} at t = {e.t:.6g} T0")
        print("final: " + ", ".join(f"{k} = {v:.6g}" for k, v in fs.items()))
        if res.tol is not None and not math.isnan(res.time_error_check):
            used = res.time_tol_used
            pair = ((used, used / TIME_CHECK_RATIO) if res.time_check_met
                    else (used * TIME_CHECK_RATIO, used))
            print(f"error estimates [lbar]: modes {res.modal_error_estimate:.2g} (N - 2 against "
                  f"N); time {res.time_error_check:.2g} (time_tol {pair[0]:g} against "
                  f"{pair[1]:g}; the run returned: {used:g})"
                  + ("" if res.time_check_met else ", still above the time budget"))
            if not res.modal_check_met:
                print(f"warning: the modal estimate {res.modal_error_estimate:.2g} lbar is above "
                      f"its budget at N = {res.n_modes}, the largest the selection tries: give "
                      f"--modes above {res.n_modes} or --method converged for more accuracy",
                      file=sys.stderr)
        print(f"energy drift (power balance): {res.energy_drift:.3g}; CSV: {args.out}")
    return 0 if res.success else 1
