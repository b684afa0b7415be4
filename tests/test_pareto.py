"""The default ``simulate(...)`` on the speed-vs-error front of benchmarks/error_control.py
(issue 11): on the ramp at 0.98 alpha_max and on the ejecting scene, no row of that table is
clearly cheaper and at least as accurate as the default (:func:`pareto_check`, its stated
resolutions); the chosen N's ``modal_error_estimate`` is an upper estimate of that run's
modal error; the N-selected rows keep error <= 3 tol. With the N selection before 2026-12-17
(gap <= 0.5 tol) the alpha_max case fails: tol 1e-2 gives the same error at half the work.

Cost here is deterministic (no timed test): Newton sweeps times ``(N + 1)^2`` (the work of one
sweep grows with the modes; the verdicts below are the same with the exponent 0 or 3),
summed over every run of a row's global time check and N selection (rerun at fixed N and
tolerance: the same runs, bit for bit, as checked on the default's returned one).
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.error_control import DEFAULT_LABEL, SCENES, _gap, pareto_check
from dynamics.simulation import DEFAULT_TOL, TIME_CHECK_RATIO, ramp, simulate
from tests.tolerances import ERRCTL_PROPORTIONALITY

_SCENES = {s[0]: s[1:] for s in SCENES}


def _work(r):
    return r.newton_sweeps * (r.n_modes + 1) ** 2


def _selection_work(args, kw, res, tol, check=False):
    """Work of every run that returned ``res``: the global time check at the first N (tol,
    tol / 10, ... down to the run that verified ``time_tol_used``) and the N selection at
    ``time_tol_used`` (each rerun at fixed N). ``check``: rerun the returned run too and
    check it is the same run."""
    used = res.time_tol_used
    if check:
        again = simulate(*args, n_modes=res.n_modes, tol=used, **kw)
        assert np.array_equal(again.state, res.state)
    work = _work(res) + sum(_work(simulate(*args, n_modes=N, tol=used, **kw))
                            for N in res.modes_tried[:-1])
    t, n_runs = tol, 0
    last = used / TIME_CHECK_RATIO if res.time_check_met else used
    while t >= last * (1.0 - 1e-9):
        if t != used:
            work += _work(simulate(*args, n_modes=res.modes_tried[0], tol=t, **kw))
        n_runs += 1
        t = max(t / TIME_CHECK_RATIO, 1e-12)
    assert n_runs >= 2                  # the check ran at least once
    return work


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ramp_0.98_alpha_max_lhat2", "ejecting"])
def test_default_is_on_the_pareto_front(name):
    q, a, lh, c, (pf, tr), T = _SCENES[name]
    args = (q, a, lh, c)
    kw = dict(p=ramp(pf, tr), t_end=T, dt=0.05)
    ref = simulate(*args, method="converged", **kw)
    default = simulate(*args, **kw)
    rows = [(name, DEFAULT_LABEL, default.n_modes, _gap(default, ref),
             _selection_work(args, kw, default, DEFAULT_TOL, check=True), 0.0)]
    for label, extra in [("tol 0.01", dict(tol=1e-2)), ("tol 0.0001", dict(tol=1e-4)),
                         ("old fixed N=3", dict(n_modes=3, settings={"substep_scale": 0.3})),
                         ("old fixed N=4", dict(n_modes=4, settings={"substep_scale": 0.3}))]:
        r = simulate(*args, **kw, **extra)
        assert r.status == ref.status, label
        err = _gap(r, ref)
        work = _work(r)
        if "tol" in extra:        # tolerance proportionality with N chosen
            assert err <= ERRCTL_PROPORTIONALITY * extra["tol"], (label, err)
            work = _selection_work(args, kw, r, extra["tol"])
        rows.append((name, label, r.n_modes, err, work, 0.0))
    (_, on_front, dominating), = pareto_check(rows)
    assert default.status == ref.status
    assert rows[0][3] <= DEFAULT_TOL, rows[0]
    assert on_front, (rows, dominating)
    # the estimate that chose N bounds the returned run's modal error: N at a converged time
    # step (tol 1e-7) against the converged route (N = 12, tol 1e-7)
    modal = simulate(*args, n_modes=default.n_modes, tol=1e-7, **kw)
    true_modal = _gap(modal, ref)
    assert true_modal <= default.modal_error_estimate, (true_modal,
                                                       default.modal_error_estimate)
