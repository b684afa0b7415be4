"""The default ``simulate(...)`` on the speed-vs-error front of benchmarks/error_control.py
(issue 11): on the ramp at 0.98 alpha_max and on the ejecting scene, no row of that table is
both cheaper and more accurate than the default; the chosen N's ``modal_error_estimate`` is
an upper estimate of that run's modal error; the N-selected rows keep error <= 3 tol.

Cost here is deterministic (no timed test): Newton sweeps times ``(N + 1)^2`` (the work of one
sweep grows with the modes; the verdicts below are the same with the exponent 0 or 3). The
default's cost is that of every run of its N selection (the lower N are rerun at fixed N:
the same runs, bit for bit); each other row is given only the cost of its final run, a lower
bound, so a row that dominates with that bound would dominate with its full cost too.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.error_control import DEFAULT_LABEL, SCENES, _gap, pareto_check
from dynamics.simulation import DEFAULT_TOL, ramp, simulate
from tests.tolerances import ERRCTL_PROPORTIONALITY

_SCENES = {s[0]: s[1:] for s in SCENES}


def _work(r):
    return r.newton_sweeps * (r.n_modes + 1) ** 2


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ramp_0.98_alpha_max_lhat2", "ejecting"])
def test_default_is_on_the_pareto_front(name):
    q, a, lh, c, (pf, tr), T = _SCENES[name]
    kw = dict(p=ramp(pf, tr), t_end=T, dt=0.05)
    ref = simulate(q, a, lh, c, method="converged", **kw)
    default = simulate(q, a, lh, c, **kw)
    lower = [simulate(q, a, lh, c, n_modes=N, tol=DEFAULT_TOL, **kw)
             for N in default.modes_tried[:-1]]
    again = simulate(q, a, lh, c, n_modes=default.n_modes, tol=DEFAULT_TOL, **kw)
    assert np.array_equal(again.state, default.state)        # the rerun is the same run
    rows = [(name, DEFAULT_LABEL, default.n_modes, _gap(default, ref),
             _work(default) + sum(_work(r) for r in lower), 0.0)]
    for label, extra in [("tol 0.01", dict(tol=1e-2)), ("tol 0.0001", dict(tol=1e-4)),
                         ("old fixed N=3", dict(n_modes=3, settings={"substep_scale": 0.3})),
                         ("old fixed N=4", dict(n_modes=4, settings={"substep_scale": 0.3}))]:
        r = simulate(q, a, lh, c, **kw, **extra)
        assert r.status == ref.status, label
        err = _gap(r, ref)
        if "tol" in extra:        # tolerance proportionality with N chosen
            assert err <= ERRCTL_PROPORTIONALITY * extra["tol"], (label, err)
        rows.append((name, label, r.n_modes, err, _work(r), 0.0))
    (_, on_front, dominating), = pareto_check(rows)
    assert default.status == ref.status
    assert rows[0][3] <= DEFAULT_TOL, rows[0]
    assert on_front, (rows, dominating)
    # the estimate that chose N bounds the returned run's modal error: N at a converged time
    # step (tol 1e-7) against the converged route (N = 12, tol 1e-7)
    modal = simulate(q, a, lh, c, n_modes=default.n_modes, tol=1e-7, **kw)
    true_modal = _gap(modal, ref)
    assert true_modal <= default.modal_error_estimate, (true_modal,
                                                       default.modal_error_estimate)
