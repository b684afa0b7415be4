"""``rodsleeve alpha-max | path | equilibria | map | figures``: the oracle on the command line.

Angles are in degrees, lengths in units of ``lbar``, loads ``p = P/(k lbar)``, the
configurational force ``F_c`` in units of ``k lbar`` (so that ``l_eq + F_c = p cos(alpha)``)
and frequencies as ``omega^2 / Omega^2`` with ``Omega = 2 pi / T0``.
"""

from __future__ import annotations

import json
import math
import sys

from dynamics.jsonio import dumps

__all__ = ["add_oracle_parsers", "print_table", "emit"]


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
        p.add_argument("--plot", metavar="FILE", help="write a PNG figure")


# --------------------------------------------------------------------------- commands
def _run_alpha_max(args) -> int:
    from .equilibrium import alpha_max

    r = alpha_max(args.q)
    payload = {"q": r.q, "alpha_max_deg": r.alpha_max_deg, "max_deflection": r.max_deflection,
               "p_at_max_deflection": r.p_at_max_deflection, "message": r.message}

    def table():
        print_table([[r.q, r.alpha_max_deg, r.max_deflection, r.p_at_max_deflection]],
                    ["q", "alpha_max [deg]", "max u2/lbar", "at p"])
        if r.status:
            print(r.message)

    emit(payload, args.json, table)
    return 0


def _run_path(args) -> int:
    from .equilibrium import loading_path

    path = loading_path(args.q, math.radians(_deg(args.alpha_deg)), args.points, args.lhat,
                        stability=not args.no_stability)
    payload = {
        "q": path.q, "alpha_deg": math.degrees(path.alpha), "lhat": path.lhat,
        "restabilizes": path.restabilizes, "p": path.p, "theta_l": path.theta_l, "u1": path.u1,
        "u2": path.u2, "l_eq": path.l_eq, "F_c": path.F_c,
        "stable": None if path.stable is None else path.stable,
        "omega2_1": None if path.omega2_1 is None else path.omega2_1,
        "events": [{"kind": e.kind, "p": e.p, "theta_l": e.theta_l, "index": e.index,
                    "theta_l_after": e.theta_l_after} for e in path.events],
    }

    def table():
        print(f"q = {path.q:g}, alpha = {math.degrees(path.alpha):g} deg: "
              f"{'restabilizes' if path.restabilizes else 'does not restabilize'}")
        step = max(1, len(path.p) // 20)
        rows = []
        for i in list(range(0, len(path.p), step)) + [len(path.p) - 1]:
            rows.append([path.p[i], path.theta_l[i], path.u1[i], path.u2[i], path.l_eq[i],
                         None if path.stable is None else bool(path.stable[i])])
        print_table(rows, ["p", "theta_l [rad]", "u1", "u2", "l_eq", "stable"])
        for e in path.events:
            after = "" if e.theta_l_after is None else f" -> theta_l = {e.theta_l_after:.6g}"
            print(f"event {e.kind}: p = {e.p:.6g}, theta_l = {e.theta_l:.6g}{after}")

    emit(payload, args.json, table)
    if args.plot:
        from .figures import plot_path

        plot_path(path, args.plot)
    return 0


def _run_equilibria(args) -> int:
    from .equilibrium import equilibria

    res = equilibria(args.q, math.radians(_deg(args.alpha_deg)), args.p, args.lhat)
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

    emit(payload, args.json, table)
    if args.plot:
        from .figures import plot_equilibria

        plot_equilibria(res, args.plot)
    return 0


def _run_map(args) -> int:
    import numpy as np

    from .equilibrium import restabilization_map
    from .validation import check_int, check_real

    check_real("q_min", args.q_min, 0.0, low_open=True)
    check_real("q_max", args.q_max, args.q_min)
    check_int("q_points", args.q_points, 1, 100_000)
    check_int("alpha_points", args.alpha_points, 1, 100_000)
    _deg(args.alpha_max_deg)
    qs = np.linspace(args.q_min, args.q_max, args.q_points)
    als = np.radians(np.linspace(0.0, args.alpha_max_deg, args.alpha_points))
    m = restabilization_map(qs, als)
    payload = {"q": m.q, "alpha_deg": np.degrees(m.alpha), "alpha_max_deg": np.degrees(m.alpha_max),
               "max_deflection": m.max_deflection, "restabilizes": m.restabilizes}
    with open(args.out_json, "w") as fh:
        fh.write(dumps(payload))
    from .figures import plot_map

    plot_map(m, args.plot)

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

    written = paper_figures(args.out, lhat=args.lhat)
    if args.json:
        print(json.dumps({"figures": written}))
    else:
        for w in written:
            print(w)
    return 0


def _deg(value):
    """Validate a tilt in degrees (the command line's unit) before converting."""
    from .validation import check_real

    return check_real("alpha_deg", value, 0.0, 90.0, high_open=True, unit="deg")


def add_oracle_parsers(subparsers) -> None:
    """Register the oracle's subcommands on an ``argparse`` subparsers object."""
    p = subparsers.add_parser("alpha-max", help="largest tilt with restabilization, alpha_max(q)",
                              description="alpha_max(q) to 1e-12 rad and the largest tip deflection "
                              "u2/lbar along the loading path there (paper Fig. 5).")
    p.add_argument("--q", type=float, required=True, help="stiffness ratio 16 k lbar^3/(27 pi^2 B) > 0")
    _add_common(p, plot=False)
    p.set_defaults(func=_run_alpha_max)

    p = subparsers.add_parser("path", help="the loading path under increasing load",
                              description="The equilibrium path from p = 0 under a monotonically "
                              "increasing load: restabilizing loop, or ejection (paper Fig. 4).")
    p.add_argument("--q", type=float, required=True, help="stiffness ratio > 0")
    p.add_argument("--alpha-deg", type=float, required=True, help="tilt [deg] in [0, 90)")
    p.add_argument("--lhat", type=float, default=0.5, help="inside length lhat/lbar >= 0 (default 0.5)")
    p.add_argument("--points", type=int, default=200, help="number of points (default 200)")
    p.add_argument("--no-stability", action="store_true", help="skip the vibration analysis")
    _add_common(p)
    p.set_defaults(func=_run_path)

    p = subparsers.add_parser("equilibria", help="every first-mode equilibrium at one load",
                              description="All first-mode equilibria at (q, alpha, p) with the three "
                              "lowest omega^2/Omega^2 and stability (paper Secs. III.A-B).")
    p.add_argument("--q", type=float, required=True, help="stiffness ratio > 0")
    p.add_argument("--alpha-deg", type=float, required=True, help="tilt [deg] in [0, 90)")
    p.add_argument("--p", type=float, required=True, help="load P/(k lbar) >= 0")
    p.add_argument("--lhat", type=float, default=0.5, help="inside length lhat/lbar >= 0 (default 0.5)")
    _add_common(p)
    p.set_defaults(func=_run_equilibria)

    p = subparsers.add_parser("map", help="the (q, alpha) restabilization region (paper Fig. 5)",
                              description="The restabilization region with alpha_max(q) and the "
                              "inset of the largest deflection; writes a PNG and a JSON file.")
    p.add_argument("--q-min", type=float, default=0.01)
    p.add_argument("--q-max", type=float, default=1.0)
    p.add_argument("--q-points", type=int, default=100)
    p.add_argument("--alpha-max-deg", type=float, default=90.0 - 1e-9,
                   help="largest tilt of the grid [deg] (default just below 90)")
    p.add_argument("--alpha-points", type=int, default=100)
    p.add_argument("--plot", metavar="FILE", default="restabilization_map.png")
    p.add_argument("--out-json", metavar="FILE", default="restabilization_map.json")
    p.add_argument("--json", action="store_true", help="also print the JSON object")
    p.set_defaults(func=_run_map)

    p = subparsers.add_parser("figures", help="regenerate the paper's theory figures as PNGs")
    p.add_argument("--out", metavar="DIR", default="figures", help="output folder (default figures)")
    p.add_argument("--lhat", type=float, default=0.5, help="inside length for the stability analysis")
    p.add_argument("--json", action="store_true", help="print the list of files as JSON")
    p.set_defaults(func=_run_figures)
