"""``simulate`` on inputs and events an outside review tried (2026-12-18): the ejection time
located inside the step, the reference route's events before an output time and its checked
control functions, and the output grid's bounds."""

import math

import numpy as np
import pytest

from dynamics.simulation import MAX_OUTPUT_STEPS, ramp, simulate
from tolerances import SIMULATE_EVENT_EXIT, SIMULATE_EVENT_TIME

EJECTING = [((0.6, 0.35, 0.3, 0.0), dict(p=ramp(0.8, 1.0), t_end=4.0)),
            ((0.5918, 0.17174, 0.70761, 0.0), dict(p=ramp(0.75, 1.8835), t_end=5.0))]


@pytest.mark.parametrize("args, kw", EJECTING)
def test_the_ejection_is_located_inside_the_step(args, kw):
    """The kernel stops at the end of the first substep past ``-lhat``; simulate locates the
    crossing by bisection on the step's own integration. The defaults' event time and last
    row against solve_ivp's located event on the same equations (N = 10, rtol 1e-9)."""
    got = simulate(*args, **kw)
    ref = simulate(*args, **kw, n_modes=10, method="reference", rtol=1e-9, atol=1e-10)
    lhat = args[2]
    assert got.events[0].kind == ref.events[0].kind == "ejected"
    assert abs(got.events[0].t - ref.events[0].t) <= SIMULATE_EVENT_TIME
    assert got.t[-1] == got.events[0].t
    assert 0.0 <= -(got.l_in[-1] + lhat) <= SIMULATE_EVENT_EXIT  # at -lhat, just past it
    assert abs(got.u2[-1] - ref.u2[-1]) <= 1e-3
    assert got.time_check_met and got.modal_check_met


def test_reference_event_before_a_segments_first_output_time():
    """A breakpoint at the ramp's kink (or a coarse dt) puts the ejection before the
    segment's first output time: solve_ivp then returns lists (an AttributeError before)."""
    for kw in (dict(breakpoints=(1.0,)), dict(dt=2.0)):
        r = simulate(0.6, 0.35, 0.3, 0.0, p=ramp(0.8, 1.0), t_end=4.0, n_modes=4,
                     method="reference", **kw)
        assert r.events[0].kind == "ejected" and abs(r.events[0].t - 1.02007) < 1e-4, kw
        assert r.t[-1] == r.events[0].t


@pytest.mark.parametrize("kw, match", [
    (dict(p=lambda t: 0.3 - t), r"^p = -.* is out of range; allowed: >= 0 \(at t = "),
    (dict(p=0.3, alpha=lambda t: 0.3 + 3 * t), r"^alpha = 1.57.* is out of range; allowed: "
                                               r"in \[0, 1.5708\) \(at t = "),
    (dict(p=lambda t: 0.3 if t < 0.5 else math.nan), r"^p = nan is not finite"),
])
def test_the_reference_route_checks_its_control_functions(kw, match):
    """solve_ivp evaluates the controls at its own times: a value out of range there is the
    same ValueError as on the env route's grid (before: p < 0 and alpha > pi/2 were used
    silently, a NaN reported as a divergence)."""
    alpha = kw.pop("alpha", 0.3)
    with pytest.raises(ValueError, match=match):
        simulate(0.3, alpha, 0.5, 0.0, t_end=1.0, n_modes=3, method="reference", **kw)


def test_output_grid_bounds():
    r = simulate(0.3, 0.3, 0.5, 0.0, p=0.3, t_end=1e-12)  # shorter than dt: one step
    assert r.success and np.array_equal(r.t, [0.0, 1e-12])
    for kw, name in ((dict(t_end=1e13), "t_end / dt"), (dict(t_end=1.0, dt=1e-13), "t_end / dt")):
        with pytest.raises(ValueError, match=f"^{name} = .* allowed: at most "
                                             f"{MAX_OUTPUT_STEPS:,}"):
            simulate(0.3, 0.3, 0.5, 0.0, p=0.3, **kw)
    with pytest.raises(ValueError, match=r"^breakpoints = 0.1 is not allowed"):
        simulate(0.3, 0.3, 0.5, 0.0, p=0.3, t_end=1.0, breakpoints=0.1)


@pytest.mark.parametrize("extra, message", [
    (["--q", "1e6"], "q = 1e+06 is out of range; allowed: in [0.001, 100]"),
    (["--q", "0.3", "--lhat", "1e6"], "lhat = 1e+06 is out of range; allowed: in [0, 100]"),
    (["--q", "0.3", "--method", "reference", "--substep-scale", "0.01"],
     "--substep-scale applies to --method env, not 'reference'"),
])
def test_simulate_command_ranges_are_the_other_commands(extra, message, tmp_path, capsys):
    """README: q outside [1e-3, 100] and lhat outside [0, 100] are bad input on every command
    (``simulate`` took any q > 0 and lhat >= 0, and ignored --substep-scale on reference)."""
    from rodsleeve_cli import main

    rc = main(["simulate", "--alpha-deg", "20", "--p-final", "0.5", "--ramp-time", "2",
               "--t-end", "0.2", "--out", str(tmp_path / "s.csv")] + extra)
    err = capsys.readouterr().err
    assert rc == 2 and message in err and "Traceback" not in err, err
