"""``rodsleeve alpha-max | path | equilibria | map | figures``: the oracle on the command line.

Angles are in degrees, lengths in units of ``lbar``, loads ``p = P/(k lbar)``, the
configurational force ``F_c`` in units of ``k lbar`` (so that ``l_eq + F_c = p cos(alpha)``)
and frequencies as ``omega^2 / Omega^2`` with ``Omega = 2 pi / T0``.

Every number is checked before anything is computed, against the bounds of :data:`BOUNDS`
(sizes have upper bounds, so that no command runs for hours or fills the memory), and every
output path too (:mod:`dynamics.cli_io`); files are written atomically.
"""

from __future__ import annotations

import json
import math
import sys

from dynamics.jsonio import dumps

__all__ = ["BOUNDS", "add_oracle_parsers", "print_table", "emit"]

#: The command line's bounds: (low, high) of each number (sizes included). The physics
#: functions accept more; these keep a command's time and memory bounded (measured on the
#: project's 2-core machine, warm cache: ``path --points 10000`` 3 s; ``map`` 1000 x 1000
#: 6 s and a 7 MB JSON file).
BOUNDS = {
    "q": (1e-3, 100.0),
    "lhat": (0.0, 100.0),
    "p": (0.0, 1e5),
    "points": (4, 10_000),  # two on each side of a snap (equilibrium.MIN_PATH_POINTS)
    "q_points": (2, 1000),  # a map is a grid: two values at least on each axis
    "alpha_points": (2, 1000),
}


# --------------------------------------------------------------------------- output helpers
def _fmt(v):
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def print_table(rows, headers, file=None):
    """Print ``rows`` (sequences) under ``headers`` as an aligned text table."""
    file = file or sys.stdout
    cells = [[_fmt(v) for v in r] for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h)
              for i, h in enumerate(headers)]
    print("  ".join(h.rjust(w) for h, w in zip(headers, widths)), file=file)
    for c in cells:
        print("  ".join(x.rjust(w) for x, w in zip(c, widths)), file=file)


def emit(payload: dict, as_json: bool, table=None):
    """Print ``payload`` as one JSON object, or call ``table()`` for the readable form."""
    if as_json:
        print(dumps(payload))
    elif table is not None:
        table()


def _add_common(p, plot=True):
    p.add_argument("--json", action="store_true", help="print one JSON object (for machines)")
    if plot:
        p.add_argument("--plot", metavar="FILE", help="write a PNG figure (its folder must exist)")


def _num(name, value, **kw):
    """``value`` checked against :data:`BOUNDS` [name]."""
    from .validation import check_real

    low, high = BOUNDS[name]
    return check_real(name, value, low, high, **kw)


def _count(name, value):
    from .validation import check_int

    low, high = BOUNDS[name]
    return check_int(name, value, low, high)


def _png(name, path):
    from .cli_io import check_output_file

    return None if path is None else check_output_file(name, path, (".png",))


# --------------------------------------------------------------------------- commands
def _run_alpha_max(args) -> int:
    from .equilibrium import alpha_max

    r = alpha_max(_num("q", args.q))
    none = r.status == 2  # q >= 1: no restabilization, so no alpha_max and no deflection
    payload = {"q": r.q, "alpha_max_deg": None if none else r.alpha_max_deg,
               "max_deflection": None if none else r.max_deflection,
               "p_at_max_deflection": None if none else r.p_at_max_deflection,
               "restabilizes": not none, "status": r.status, "message": r.message}

    def table():
        if r.status == 2:  # no restabilization: no loop, no largest deflection
            print(f"q = {r.q:g}: alpha_max = none: no restabilization for q >= 1 "
                  "(the perfect system buckles)")
            return
        print_table([[r.q, r.alpha_max_deg, r.max_deflection, r.p_at_max_deflection]],
                    ["q", "alpha_max [deg]", "max u2/lbar", "at p"])
        if r.status:
            print(r.message)

    emit(payload, args.json, table)
    return 0


def _run_path(args) -> int:
    from .equilibrium import loading_path

    q, lhat, points = _num("q", args.q), _num("lhat", args.lhat), _count("points", args.points)
    alpha = math.radians(_deg(args.alpha_deg))
    plot = _png("plot", args.plot)
    try:
        path = loading_path(q, alpha, points, lhat, stability=not args.no_stability)
    except ValueError as exc:  # a path of several pieces needs more points: name the option
        msg = str(exc)
        if msg.startswith("n_points = "):
            raise ValueError("--points" + msg[len("n_points"):]) from None
        raise
    stable = None
    if path.stable is not None:  # null where omega2_1 could not be computed (status 3)
        stable = [bool(s) if math.isfinite(w) else None
                  for s, w in zip(path.stable, path.omega2_1)]
    payload = {
        "q": path.q, "alpha_deg": math.degrees(path.alpha), "lhat": path.lhat,
        "restabilizes": path.restabilizes, "p": path.p, "theta_l": path.theta_l, "u1": path.u1,
        "u2": path.u2, "l_eq": path.l_eq, "F_c": path.F_c,
        "stable": stable,
        "omega2_1": None if path.omega2_1 is None else path.omega2_1,
        "success": path.success, "status": path.status, "message": path.message,
        "events": [{"kind": e.kind, "p": e.p, "theta_l": e.theta_l, "index": e.index,
                    "theta_l_after": e.theta_l_after} for e in path.events],
    }

    def table():
        print(f"q = {path.q:g}, alpha = {math.degrees(path.alpha):g} deg: "
              f"{'restabilizes' if path.restabilizes else 'does not restabilize'}")
        step = max(1, len(path.p) // 20)
        rows = []
        for i in sorted(set(range(0, len(path.p), step)) | {len(path.p) - 1}):
            rows.append([path.p[i], path.theta_l[i], path.u1[i], path.u2[i], path.l_eq[i],
                         None if stable is None else stable[i]])
        print_table(rows, ["p", "theta_l [rad]", "u1", "u2", "l_eq", "stable"])
        for e in path.events:
            after = "" if e.theta_l_after is None else f" -> theta_l = {e.theta_l_after:.6g}"
            print(f"event {e.kind}: p = {e.p:.6g}, theta_l = {e.theta_l:.6g}{after}")
        if path.status:
            print(path.message)

    if plot:
        from .cli_io import OutputSet
        from .figures import plot_path

        with OutputSet() as outs:
            plot_path(path, outs.temp(plot))
    emit(payload, args.json, table)
    return 0


def _run_equilibria(args) -> int:
    from .equilibrium import equilibria

    q, p, lhat = _num("q", args.q), _num("p", args.p), _num("lhat", args.lhat)
    alpha = math.radians(_deg(args.alpha_deg))
    plot = _png("plot", args.plot)
    res = equilibria(q, alpha, p, lhat)
    eqs = [e.as_dict() for e in res]
    payload = {"q": res.q, "alpha_deg": math.degrees(res.alpha), "p": res.p, "lhat": res.lhat,
               "equilibria": eqs, "message": res.message}

    def table():
        print(f"q = {res.q:g}, alpha = {math.degrees(res.alpha):g} deg, p = {res.p:g}, "
              f"lhat = {res.lhat:g}: {len(eqs)} first-mode equilibri{'um' if len(eqs) == 1 else 'a'}")
        print_table([[e["theta_l"], e["u1"], e["u2"], e["l_eq"], e["F_c"], e["omega2"], e["stable"]]
                     for e in eqs],
                    ["theta_l [rad]", "u1", "u2", "l_eq", "F_c [k lbar]", "omega2 [Omega^2]", "stable"])
        if res.status:
            print(res.message)

    if plot:
        from .cli_io import OutputSet
        from .figures import plot_equilibria

        with OutputSet() as outs:
            plot_equilibria(res, outs.temp(plot))
    emit(payload, args.json, table)
    return 0


def _run_map(args) -> int:
    import numpy as np

    from .cli_io import OutputSet, check_output_file
    from .equilibrium import restabilization_map
    from .validation import check_real

    q_min = check_real("q_min", args.q_min, *BOUNDS["q"])
    q_max = check_real("q_max", args.q_max, q_min, BOUNDS["q"][1])
    q_points, alpha_points = _count("q_points", args.q_points), _count("alpha_points",
                                                                      args.alpha_points)
    alpha_top = _deg(args.alpha_max_deg, "alpha_max_deg")
    plot = check_output_file("plot", args.plot, (".png",))
    out_json = check_output_file("out_json", args.out_json)
    if plot.resolve() == out_json.resolve():
        raise ValueError(f"plot and out_json are the same file {str(plot)!r}; allowed: two files")
    qs = np.linspace(q_min, q_max, q_points)
    als = np.radians(np.linspace(0.0, alpha_top, alpha_points))
    m = restabilization_map(qs, als)
    payload = {"q": m.q, "alpha_deg": np.degrees(m.alpha), "alpha_max_deg": np.degrees(m.alpha_max),
               "max_deflection": m.max_deflection, "restabilizes": m.restabilizes}
    from .figures import plot_map

    with OutputSet() as outs:
        outs.temp(out_json).write_text(dumps(payload))
        plot_map(m, outs.temp(plot))

    def table():
        step = max(1, len(qs) // 15)
        print_table([[m.q[i], math.degrees(m.alpha_max[i]), m.max_deflection[i]]
                     for i in range(0, len(qs), step)],
                     ["q", "alpha_max [deg]", "max u2/lbar at alpha_max"])
        print(f"wrote {args.plot} and {args.out_json}")

    emit(payload, args.json, table)
    return 0


def _run_figures(args) -> int:
    from .figures import paper_figures

    written = paper_figures(args.out, lhat=_num("lhat", args.lhat))
    if args.json:
        print(json.dumps({"figures": written}))
    else:
        for w in written:
            print(w)
    return 0


def _deg(value, name="alpha_deg"):
    """Validate a tilt in degrees (the command line's unit) before converting; ``name`` is
    the option's (``alpha_max_deg`` for ``--alpha-max-deg``)."""
    from .validation import check_real

    return check_real(name, value, 0.0, 90.0, high_open=True, unit="deg")


def add_oracle_parsers(subparsers) -> None:
    """Register the oracle's subcommands on an ``argparse`` subparsers object."""
    p = subparsers.add_parser("alpha-max", help="largest tilt with restabilization, alpha_max(q)",
                              description="alpha_max(q) to 1e-12 rad and the largest tip deflection "
                              "u2/lbar along the loading path there (paper Fig. 5).")
    p.add_argument("--q", type=float, required=True,
                   help="stiffness ratio 16 k lbar^3/(27 pi^2 B), in [1e-3, 100]")
    _add_common(p, plot=False)
    p.set_defaults(func=_run_alpha_max)

    p = subparsers.add_parser("path", help="the loading path under increasing load",
                              description="The equilibrium path from p = 0 under a monotonically "
                              "increasing load: restabilizing loop, or ejection (paper Fig. 4).")
    p.add_argument("--q", type=float, required=True, help="stiffness ratio q, in [1e-3, 100]")
    p.add_argument("--alpha-deg", type=float, required=True, help="tilt [deg] in [0, 90)")
    p.add_argument("--lhat", type=float, default=0.5,
                   help="inside length lhat/lbar, in [0, 100]: the rod is ejected where "
                   "l_eq = -lhat (so lhat moves the ejection point); also the frequencies")
    p.add_argument("--points", type=int, default=200,
                   help=f"number of points along the path, exactly, in [{BOUNDS['points'][0]}, "
                   f"{BOUNDS['points'][1]}]; the events are points of the path (a snap is two "
                   "points at the same load)")
    p.add_argument("--no-stability", action="store_true", help="skip the vibration analysis")
    _add_common(p)
    p.set_defaults(func=_run_path)

    p = subparsers.add_parser("equilibria", help="every first-mode equilibrium at one load",
                              description="All first-mode equilibria at (q, alpha, p) with the three "
                              "lowest omega^2/Omega^2 and stability (paper Secs. III.A-B).")
    p.add_argument("--q", type=float, required=True, help="stiffness ratio q, in [1e-3, 100]")
    p.add_argument("--alpha-deg", type=float, required=True, help="tilt [deg] in [0, 90)")
    p.add_argument("--p", type=float, required=True, help="load P/(k lbar), in [0, 1e5]")
    p.add_argument("--lhat", type=float, default=0.5,
                   help="inside length lhat/lbar, in [0, 100]: equilibria with l_eq <= -lhat "
                   "(out of the sleeve) are not listed; also the frequencies")
    _add_common(p)
    p.set_defaults(func=_run_equilibria)

    p = subparsers.add_parser("map", help="the (q, alpha) restabilization region (paper Fig. 5)",
                              description="The restabilization region with alpha_max(q) and the "
                              "inset of the largest deflection; writes a PNG and a JSON file.")
    p.add_argument("--q-min", type=float, default=0.01,
                   help="smallest q of the grid, in [1e-3, 100]")
    p.add_argument("--q-max", type=float, default=1.0, help="largest q of the grid, in [q-min, 100]")
    p.add_argument("--q-points", type=int, default=100,
                   help=f"number of q values, in [{BOUNDS['q_points'][0]}, {BOUNDS['q_points'][1]}]")
    p.add_argument("--alpha-max-deg", type=float, default=90.0 - 1e-9,
                   help="largest tilt of the grid [deg], in [0, 90)")
    p.add_argument("--alpha-points", type=int, default=100,
                   help=f"number of tilts, in [{BOUNDS['alpha_points'][0]}, "
                   f"{BOUNDS['alpha_points'][1]}]")
    p.add_argument("--plot", metavar="FILE", default="restabilization_map.png",
                   help="PNG figure to write (its folder must exist)")
    p.add_argument("--out-json", metavar="FILE", default="restabilization_map.json",
                   help="JSON file of the map to write (its folder must exist)")
    p.add_argument("--json", action="store_true", help="also print the JSON object")
    p.set_defaults(func=_run_map)

    p = subparsers.add_parser("figures", help="regenerate the paper's theory figures as PNGs",
                              description="Regenerate the paper's theory figures (Figs. 2-6, 8) "
                              "from the oracle as PNG files in one folder (a minute or two).")
    p.add_argument("--out", metavar="DIR", default="figures",
                   help="output folder (created if missing)")
    p.add_argument("--lhat", type=float, default=0.5,
                   help="inside length lhat/lbar of the stability analysis, in [0, 100]")
    p.add_argument("--json", action="store_true", help="print the list of files as JSON")
    p.set_defaults(func=_run_figures)
