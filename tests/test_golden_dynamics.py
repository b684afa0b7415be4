"""Golden outputs of the dynamics layer at EXPLICIT old settings (fixed substeps, sigma 0.3).

Recorded from the code before error control and the #10 refactors (tests/data/golden_dynamics.json,
written by ``python tests/test_golden_dynamics.py --write``). The comparison is bit-for-bit:
``float.hex`` of every number. The old fixed-step behaviour stays reachable through explicit
settings (``n_modes`` given, ``substep_scale`` given, no ``tol``), so this test keeps meaning
something after the integrator gained error control.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).parent / "data" / "golden_dynamics.json"

#: simulate scenes: (q, alpha_deg, lhat, c, p_final, ramp_time, t_end, n_modes)
SIM_SCENES = [
    (0.3, 20.0, 0.5, 0.0, 0.3, 0.0, 1.0, 3),
    (0.3, 20.0, 0.5, 0.05, 0.9, 2.0, 2.5, 4),
    (0.5, 10.0, 1.5, 0.02, 0.6, 1.0, 1.5, 3),
    (0.3, 26.0, 0.05, 0.5, 0.5, 0.0, 1.0, 5),
]


def _simulate_kwargs():
    # the old defaults, spelled out: fixed substeps h <= 0.3 L^2
    return {"settings": {"substep_scale": 0.3}}


def _hex(x):
    return [float(v).hex() for v in np.ravel(np.asarray(x, dtype=float))]


def compute():
    from dynamics import integrators as ig
    from dynamics import model as m
    from dynamics.simulation import ramp, simulate

    out = {"simulate": [], "rollout": [], "static": [], "linearize": []}
    for q, a, lh, c, pf, tr, te, N in SIM_SCENES:
        r = simulate(q, math.radians(a), lh, c, p=ramp(pf, tr), t_end=te, dt=0.05, n_modes=N,
                     **_simulate_kwargs())
        out["simulate"].append({
            "scene": [q, a, lh, c, pf, tr, te, N],
            "u1": _hex(r.u1[-1]), "u2": _hex(r.u2[-1]), "l_in": _hex(r.l_in[-1]),
            "kinetic": _hex(r.kinetic[-1]), "potential": _hex(r.potential[-1]),
            "energy_drift": _hex(r.energy_drift), "status": int(r.status),
            "events": [e.kind for e in r.events], "substeps": int(r.substeps),
        })
    # rollouts of step_rod: a step load, and a turning load
    for N, prm_args, ctrl in [(4, (0.3, 0.5, 0.0), (0.3, 0.3, 0.35, 0.35)),
                              (3, (0.4, 1.0, 0.1), (0.2, 0.6, 0.1, 0.3))]:
        mod = m.make_model(N, substep_scale=0.3)
        prm = m.make_params(*prm_args)
        st = np.zeros(m.state_size(N))
        work = m.make_work(mod)
        K = 20
        controls = np.tile(np.array(ctrl, dtype=float), (K, 1))
        states = np.zeros((K + 1, st.size))
        info = np.zeros(3)
        status, steps = ig.rollout(st, controls, prm, 0.05, mod, work, states, info)
        out["rollout"].append({"N": N, "status": int(status), "steps": int(steps),
                               "states": _hex(states), "info": _hex(info)})
    for N, (q, lh, p, a) in [(4, (0.3, 0.5, 0.3, 20.0)), (8, (0.7, 0.5, 0.29, 5.49))]:
        mod = m.make_model(N)
        prm = m.make_params(q, lh)
        s = m.solve_static(mod, prm, p, math.radians(a))
        out["static"].append({"N": N, "state": _hex(s.state), "u1": _hex(s.u1),
                              "u2": _hex(s.u2), "F_c": _hex(s.F_c)})
        lin = m.linearize(mod, s.state, prm, p, math.radians(a))
        out["linearize"].append({"N": N, "mass": _hex(lin.mass), "stiffness": _hex(lin.stiffness),
                                 "omega2": _hex(lin.omega2)})
    return out


#: Fields whose definition changed on purpose after the recording (issue 11): energy_drift is
#: now the true power balance (work accumulated on the integrator's substeps), not the
#: trapezoid rule on the output grid. Recorded, not compared.
CHANGED_BY_DESIGN = {"energy_drift"}


def test_dynamics_outputs_are_bit_identical_to_the_recorded_ones():
    golden = json.loads(GOLDEN.read_text())
    now = compute()
    for key in ("simulate", "rollout", "static", "linearize"):
        assert len(now[key]) == len(golden[key])
        for i, (a, b) in enumerate(zip(now[key], golden[key])):
            for field in set(b) - CHANGED_BY_DESIGN:
                assert a[field] == b[field], f"{key}[{i}].{field} differs from the golden value"


if __name__ == "__main__":
    if "--write" in sys.argv:
        GOLDEN.write_text(json.dumps(compute(), indent=0) + "\n")
        print("wrote", GOLDEN)
