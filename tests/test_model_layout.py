"""The packed layouts of dynamics/model.py are declared once (PARAMS_LAYOUT,
SETTINGS_LAYOUT); the generated index constants are what the numba kernels see, and every
make_model keyword lands in its own slot."""

from __future__ import annotations

import numba
import numpy as np

from dynamics import integrators as ig
from dynamics import model as m


def test_generated_constants_follow_the_declared_order():
    for i, row in enumerate(m.PARAMS_LAYOUT):
        assert getattr(m, "PARAM_" + row[0]) == i
    for i, row in enumerate(m.SETTINGS_LAYOUT):
        assert getattr(m, "SET_" + row[0]) == i
    assert m.N_PARAMS == len(m.PARAMS_LAYOUT) and m.N_SETTINGS == len(m.SETTINGS_LAYOUT)
    assert list(m.DEFAULT_SETTINGS) == [row[1] for row in m.SETTINGS_LAYOUT]


@numba.njit(cache=False)
def _seen_by_numba():
    return (m.SET_SUBSTEP_SCALE, m.SET_MIN_OUTSIDE, m.SET_NEWTON_TOL, m.SET_MAX_NEWTON,
            m.SET_MAX_SUBSTEPS, m.SET_MAX_HALVINGS, m.SET_ENERGY_LIMIT, m.SET_TIME_TOL,
            m.SET_TRACK_POWER, m.PARAM_SPRING, m.PARAM_INSIDE_LENGTH, m.PARAM_DAMPING,
            ig.STATUS_OK, ig.STATUS_INVALID_INPUT)


def test_numba_sees_the_generated_constants():
    names = ([("SET_" + r[0]) for r in m.SETTINGS_LAYOUT]
             + [("PARAM_" + r[0]) for r in m.PARAMS_LAYOUT])
    seen = _seen_by_numba()
    assert list(seen[:len(names)]) == [getattr(m, n) for n in names]
    assert seen[-2:] == (int(ig.Status.OK), int(ig.Status.INVALID_INPUT))


def test_every_keyword_lands_in_its_slot():
    odd = {"substep_scale": 0.123, "min_outside_length": 0.0234, "newton_tol": 3.5e-6,
           "max_newton": 17, "max_substeps": 777, "max_halvings": 3, "energy_limit": 55.5,
           "time_tol": 2.5e-4, "track_power": True}
    assert set(odd) == set(m.DEFAULT_SETTINGS)
    mod = m.make_model(3, **odd)
    for row in m.SETTINGS_LAYOUT:
        assert mod.settings[getattr(m, "SET_" + row[0])] == float(odd[row[1]]), row[1]
    prm = m.make_params(0.3, 0.7, 0.05)
    assert prm[m.PARAM_INSIDE_LENGTH] == 0.7 and prm[m.PARAM_DAMPING] == 0.05
    assert np.isclose(prm[m.PARAM_SPRING], 27 * np.pi**2 * 0.3 / 16)
