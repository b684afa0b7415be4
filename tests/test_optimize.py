"""The optimized open-loop schedule (issue 13): schedule parameterization, the batched runs
against the evaluation's rollouts, and a short CEM run that is seeded and never gets worse."""

from __future__ import annotations

import numpy as np
import pytest

from training.optimize import OptimizeSpec, optimize, run_schedule, schedule_actions

RESTAB = "RodSleeve/Restabilize-v0"


def test_piecewise_linear_and_raw_schedules():
    # knots 0, 1, 0 over 2 T0 at dt 0.5: t = 0, 0.5, 1, 1.5 -> 0, 0.5, 1, 0.5; then the tail
    a = schedule_actions(np.array([[0.0, 1.0, 0.0]]), 6, 0.5, 3, 2.0, tail=1.0)
    assert a.tolist() == [[0.0, 0.5, 1.0, 0.5, 1.0, 1.0]]
    a = schedule_actions(np.array([[2.0, -3.0, 0.25, 0.5]]), 5, 0.5, None, 2.0, tail=0.0)
    assert a.tolist() == [[1.0, -1.0, 0.25, 0.5, 0.0]]  # clipped to [-1, 1]


def test_a_constant_schedule_gives_the_constant_ramp_of_the_evaluation():
    from training.evaluate import ramp_sweep

    rates = [0.0766, 0.12]
    sweep, _ = ramp_sweep(RESTAB, {}, {}, [10_000], rates=rates, refine=0)
    assert sweep.success_rates[0] == 1.0  # the best constant ramp of the nominal scene
    acts = np.repeat(np.array(rates)[:, None], 40, axis=1)
    for j, r in enumerate(rates):  # 40 steps of the rate, then the same rate as the tail
        t, o, cost = run_schedule(RESTAB, {}, {}, acts[j : j + 1], [10_000], 60.0, tail=r)
        assert cost.shape == (1, 1)
        if sweep.success_rates[j] == 1.0:
            assert o[0, 0] and t[0, 0] == sweep.mean_times[j]
            assert sweep.mean_times[j] <= cost[0, 0] < sweep.mean_times[j] + 0.05
        else:
            assert not o[0, 0] and cost[0, 0] > 60.0


@pytest.mark.slow
def test_short_cem_is_seeded_and_never_worse():
    spec = OptimizeSpec(population=12, iterations=6, knots=8, progress=False, ramp_rates=8,
                        check_model="modal")
    a = optimize(spec)
    b = optimize(spec)
    assert a.best_params == b.best_params and a.history == b.history
    h = [np.inf if x is None or not np.isfinite(x) else x for x in a.history]
    assert all(x >= y for x, y in zip(h, h[1:]))
    assert a.evaluations == 72
    if a.success_rate == 1.0:  # the reported time is the best schedule's, re-run
        assert a.time == pytest.approx(h[-1])
        assert a.check_time == a.time  # check_model = model: the same run


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ValueError, match="env id"):
        optimize(OptimizeSpec(env_id="RodSleeve/Track-v0"))
    with pytest.raises(ValueError, match="knots"):
        optimize(OptimizeSpec(knots=1))
    with pytest.raises(ValueError, match="check_model"):
        optimize(OptimizeSpec(check_model="exact"))
