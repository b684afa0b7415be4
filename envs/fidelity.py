"""``model="auto"``: the cheapest model whose measured error meets a tolerance for the scene.

The choice is read from a table of measured errors: ``envs/data/model_errors.json`` (the
benchmark of issue 6, ``rodsleeve bench``, writes it; its rows are ``{"model": "modal" |
"reference" | "quasistatic", "n_modes": N, "substep_scale": s, "dt": env step [T0],
"ramp_time": T [T0], "error": max tip error over the scene [lbar], "cost_us": microseconds
per env step}``). Until that file exists the built-in table :data:`BUILTIN_TABLE`, measured by
:func:`measure_table` (``python -m envs.fidelity``), is used.

The scene of an env is summarized by its control step and the fastest load ramp its action
allows (the time to ramp ``p`` from 0 to ``1/cos(alpha)`` at ``max_load_rate``). A row
applies when its ``dt`` equals the env's and its ramp is one the env can produce (ramp time
at least the env's fastest); a model's error is its largest over the applicable rows (the
worst measured scene), its cost the largest too. The cheapest model whose error is at most
the tolerance is chosen; when no row applies or none meets the tolerance, the reference.

With the shipped measured table at the default scene (docs/envs.md lists the choices):
``tolerance = 1e-3`` gives N = 4 with ``substep_scale = 0.05``, 1e-2 gives N = 3 with 0.3,
0.5 the quasistatic model. With the built-in table at the default scene: ``tolerance =
1e-3`` gives the modal model with N = 4 and ``substep_scale = 0.05`` (worst error 1.1e-4
lbar); 2e-2 gives N = 3 at the default ``substep_scale = 0.25`` (1.7e-2); 0.3 gives the
quasistatic model (0.24: its error is the whole dynamic response).

Since 2026-12-18 the table serves only the fixed substeps (``time_tol=0``), where a row's
``substep_scale`` is used as measured: with the error control (``time_tol > 0``, the default)
``model="auto"`` takes its dynamic part's N from the spatial control at ``modes_tol =
tolerance`` (:mod:`envs.spatial`: probes of the configuration in front of it, N against
N + 2), as ``model="modal"`` does at ``modes_tol``. ``model="reference"`` is N = 12 at
``time_tol = 1e-4`` (:data:`REFERENCE_TIME_TOL`); the rows of the table were measured
against the earlier reference (N = 16, fixed substeps at 0.05).

Note on the reference of the table: N = 16 with ``substep_scale = 0.05``; the modal rows at
the same ``substep_scale`` share its time-stepping error, which the sequence 0.25 -> 0.1 ->
0.05 (errors 1.3e-2 -> 5.8e-4 -> 1e-4 at N = 4, fourth order) puts near 4e-5 lbar.
"""

from __future__ import annotations

import json
import math
import pathlib
from dataclasses import dataclass

__all__ = [
    "BUILTIN_TABLE",
    "REFERENCE_MODES",
    "REFERENCE_SUBSTEP_SCALE",
    "REFERENCE_TIME_TOL",
    "TABLE_PATH",
    "ModelChoice",
    "choose_model",
    "load_table",
    "measure_table",
]

TABLE_PATH = pathlib.Path(__file__).parent / "data" / "model_errors.json"

#: Settings of ``model="reference"``: the converged end of the modal family, N = 12 modes
#: stepped by the error control at ``REFERENCE_TIME_TOL`` [lbar/T0] (first trial substep from
#: the default ``substep_scale``). Until 2026-12-17 it was N = 16 on fixed substeps
#: ``h <= 0.05 L^2``: on a bang-bang load schedule (full rate 4 steps in every 34) that one is
#: off by 1.5e-2 lbar in the tip deflection and restabilizes at 63.95 T0, where N = 8, 10, 12
#: at time_tol <= 1e-4 agree on 67.35 T0 (its fixed substeps resolve only the first mode; the
#: unresolved stiff modes of N = 16 ring with the wrong phase). This one: 5.8e-4 lbar against
#: N = 12 at time_tol 1e-6 over that 67 T0 episode (docs/dynamics.md section 8).
REFERENCE_MODES = 12
REFERENCE_TIME_TOL = 1e-4
REFERENCE_SUBSTEP_SCALE = 0.3


def _row(model, n_modes, substep_scale, dt, ramp_time, error, cost_us):
    return {
        "model": model,
        "n_modes": n_modes,
        "substep_scale": substep_scale,
        "dt": dt,
        "ramp_time": ramp_time,
        "error": error,
        "cost_us": cost_us,
    }


#: Measured by ``measure_table(modes=(3, 4, 6))`` (see docs/envs.md for the machine and run):
#: q = 0.3, alpha = 20 deg, lhat = 0.5, c = 0.05, ramps of p from 0 to 0.95/cos(alpha) over
#: ``ramp_time`` then held to 1.5 ramp times; error = max |tip - tip_reference| [lbar] with the
#: reference N = 16, substep_scale = 0.05.
#: Columns: (model, n_modes, substep_scale, dt [T0], ramp_time [T0], error [lbar], cost_us).
BUILTIN_TABLE: list = [
    _row("quasistatic", 0, 0, 0.05, 5, 0.242, 2.6),
    _row("modal", 3, 0.25, 0.05, 5, 0.0166, 22.3),
    _row("modal", 3, 0.1, 0.05, 5, 0.00419, 35.8),
    _row("modal", 3, 0.05, 0.05, 5, 0.00355, 53),
    _row("modal", 4, 0.25, 0.05, 5, 0.0131, 23.8),
    _row("modal", 4, 0.1, 0.05, 5, 0.000576, 39.2),
    _row("modal", 4, 0.05, 0.05, 5, 0.000106, 64.6),
    _row("modal", 6, 0.25, 0.05, 5, 0.0132, 30.7),
    _row("modal", 6, 0.1, 0.05, 5, 0.000588, 51.8),
    _row("modal", 6, 0.05, 0.05, 5, 4.63e-06, 85.3),
    _row("quasistatic", 0, 0, 0.05, 10, 0.11, 2.71),
    _row("modal", 3, 0.25, 0.05, 10, 0.0123, 38.6),
    _row("modal", 3, 0.1, 0.05, 10, 0.00467, 83.7),
    _row("modal", 3, 0.05, 0.05, 10, 0.00349, 136),
    _row("modal", 4, 0.25, 0.05, 10, 0.0119, 45.4),
    _row("modal", 4, 0.1, 0.05, 10, 0.00185, 80.7),
    _row("modal", 4, 0.05, 0.05, 10, 6.07e-05, 168),
    _row("modal", 6, 0.25, 0.05, 10, 0.0119, 77.1),
    _row("modal", 6, 0.1, 0.05, 10, 0.00182, 123),
    _row("modal", 6, 0.05, 0.05, 10, 4.17e-06, 176),
    _row("quasistatic", 0, 0, 0.05, 20, 0.0516, 2.3),
    _row("modal", 3, 0.25, 0.05, 20, 0.00285, 70.7),
    _row("modal", 3, 0.1, 0.05, 20, 0.00288, 135),
    _row("modal", 3, 0.05, 0.05, 20, 0.00267, 259),
    _row("modal", 4, 0.25, 0.05, 20, 0.00312, 79),
    _row("modal", 4, 0.1, 0.05, 20, 0.00194, 158),
    _row("modal", 4, 0.05, 0.05, 20, 8.52e-05, 307),
    _row("modal", 6, 0.25, 0.05, 20, 0.00312, 114),
    _row("modal", 6, 0.1, 0.05, 20, 0.00193, 212),
    _row("modal", 6, 0.05, 0.05, 20, 9.63e-05, 372),
]


@dataclass(frozen=True)
class ModelChoice:
    kind: str
    n_modes: int
    substep_scale: float
    error: float
    cost_us: float
    source: str


def load_table():
    """The measured table: the JSON file if present, else the built-in one."""
    if TABLE_PATH.exists():
        with open(TABLE_PATH) as fh:
            rows = json.load(fh)
        return rows, str(TABLE_PATH)
    return list(BUILTIN_TABLE), "builtin"


def choose_model(tolerance: float, *, dt: float, ramp_time: float, rows=None) -> ModelChoice:
    """The cheapest model within ``tolerance`` (module docstring); ``rows``: a table to use
    instead of :func:`load_table`'s (the benchmark uses it to document the choices)."""
    if rows is None:
        rows, source = load_table()
    else:
        source = "given"
    groups: dict = {}
    for r in rows:
        if abs(r["dt"] - dt) > 1e-12 * max(dt, 1.0) or r["ramp_time"] < ramp_time - 1e-12:
            continue
        key = (r["model"], int(r["n_modes"]), float(r["substep_scale"]))
        err, cost = groups.get(key, (0.0, 0.0))
        groups[key] = (max(err, r["error"]), max(cost, r["cost_us"]))
    ok = [(cost, key, err) for key, (err, cost) in groups.items() if err <= tolerance]
    if not ok:
        return ModelChoice(
            "reference", REFERENCE_MODES, REFERENCE_SUBSTEP_SCALE, math.nan, math.nan, source
        )
    cost, key, err = min(ok)
    return ModelChoice(key[0], key[1], key[2], err, cost, source)


def measure_table(
    dt: float = 0.05,
    ramp_times=(5.0, 10.0, 20.0),
    modes=(2, 3, 4, 6, 8),
    substep_scales=(0.25, 0.1, 0.05),
    q: float = 0.3,
    alpha_deg: float = 20.0,
    lhat: float = 0.5,
    damping: float = 0.05,
):
    """Measure the error table (printed as JSON rows): every model against the reference."""
    import time

    import numpy as np

    from dynamics import quasistatic as qs
    from dynamics.integrators import step_rod
    from dynamics.model import make_model, make_params, make_work, tip_position

    a = math.radians(alpha_deg)
    prm = make_params(q, lhat, damping)
    rows = []

    def run(N, sigma, T):
        mod = make_model(N, substep_scale=sigma)
        st = np.zeros(2 * (N + 1))
        w = make_work(mod)
        pg = 0.95 / math.cos(a)
        n = round(1.5 * T / dt)
        tips = np.full((n, 2), np.nan)
        buf = np.empty(2)
        t0 = time.perf_counter()
        for i in range(n):
            p0 = min(pg, pg * i * dt / T)
            p1 = min(pg, pg * (i + 1) * dt / T)
            s = step_rod(st, p0, p1, a, a, prm, dt, mod, w)
            tip_position(st, mod, w, buf)
            tips[i] = buf
            if s != 0:
                break
        return tips, (time.perf_counter() - t0) / n * 1e6

    for T in ramp_times:
        ref, _ = run(REFERENCE_MODES, REFERENCE_SUBSTEP_SCALE, T)
        # quasistatic against the same reference
        qp = qs.make_params(q, lhat)
        st = qs.initial_state(a)
        info = np.empty(qs.QS_N_INFO)
        pg = 0.95 / math.cos(a)
        n = ref.shape[0]
        qtips = np.empty((n, 2))
        qs.qs_step(qs.initial_state(a), 0.01, a, qp, info)  # compile
        t0 = time.perf_counter()
        for i in range(n):
            qs.qs_step(st, min(pg, pg * (i + 1) * dt / T), a, qp, info)
            qtips[i] = (1.0 + st[qs.QS_U1], st[qs.QS_U2])
        cost = (time.perf_counter() - t0) / n * 1e6
        err = float(np.nanmax(np.hypot(*(qtips - ref).T)))
        rows.append(
            {
                "model": "quasistatic",
                "n_modes": 0,
                "substep_scale": 0.0,
                "dt": dt,
                "ramp_time": T,
                "error": err,
                "cost_us": cost,
            }
        )
        for N in modes:
            for sigma in substep_scales:
                run(N, sigma, T)  # compile and warm up
                tips, cost = run(N, sigma, T)
                err = float(np.nanmax(np.hypot(*(tips - ref).T)))
                rows.append(
                    {
                        "model": "modal",
                        "n_modes": N,
                        "substep_scale": sigma,
                        "dt": dt,
                        "ramp_time": T,
                        "error": err,
                        "cost_us": cost,
                    }
                )
    return rows


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(measure_table(), indent=1))
