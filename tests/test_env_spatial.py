"""The env's spatial error control (issue 11, :mod:`envs.spatial`): ``n_modes`` chosen a
posteriori for each configuration by probe runs at N and N + 2.

Checked: the rule (the smallest candidate whose measured gap is within the share of
``modes_tol``), against a converged run (the chosen default is within 1e-3 lbar where the old
N = 4 is not), that the estimate bounds the chosen N's own modal error, that ``modes_tol``
moves the choice both ways, that the probe sees the user's scene, determinism, the opt-outs
(``n_modes`` given, ``time_tol = 0``) and the argument's errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dynamics.model import SET_TIME_TOL
from envs import spatial
from envs.base import EnvConfig
from tests.test_env_error_control import _pulse_positions
from tests.tolerances import ENVSPACE_DEFAULT_VS_CONVERGED

OTHER_SCENE = {"q": 0.2, "alpha": math.radians(30.0), "lhat": 1.0}


def _rule(choice, modes_tol):
    """The N the documented rule gives for the gaps the choice measured."""
    for N, g in choice.gaps:
        if g <= spatial.MODAL_SHARE * modes_tol:
            return N
    return spatial.MAX_MODES


@pytest.mark.parametrize("task", ["restabilize", "tilt", "track"])
def test_default_n_modes_is_chosen_by_the_rule(task):
    cfg = EnvConfig(task)
    c = cfg.modes_choice
    assert c is not None and c.source == "probe"
    assert cfg.model_modes == c.n_modes == _rule(c, 1e-3)
    # every candidate below the chosen one failed, the chosen one passed
    assert [N for N, _ in c.gaps] == [N for N in spatial.CANDIDATE_MODES if N <= c.n_modes]
    assert c.error_estimate == c.gaps[-1][1] <= 0.5e-3
    assert all(g > 0.5e-3 for _, g in c.gaps[:-1])
    assert cfg.describe()["modes_error_estimate"] == c.error_estimate
    assert cfg.describe()["n_modes"] == c.n_modes


def test_restabilize_default_needs_more_than_four_modes():
    """N = 4 misses 1e-3 on the pulses (g(4) ~ 5e-3): the default is no longer N = 4."""
    c = EnvConfig("restabilize").modes_choice
    assert c.gaps[0][0] == 4 and c.gaps[0][1] > 2e-3
    assert c.n_modes >= 6


@pytest.mark.parametrize("scene", [{}, OTHER_SCENE], ids=["default", "q0.2-a30-l1"])
def test_default_model_within_1e_3_of_converged_where_n4_is_not(scene):
    """10 T0 of full-rate pulses (4 steps in 34): the default env model against N = 12 at
    time_tol 1e-5, exit and tip deflection; the old default N = 4 fails the same bound."""
    default = _pulse_positions(200, model="modal", **scene)
    converged = _pulse_positions(200, model="modal", n_modes=12, time_tol=1e-5, **scene)
    n4 = _pulse_positions(200, model="modal", n_modes=4, **scene)
    err = np.abs(default - converged).max()
    assert err <= ENVSPACE_DEFAULT_VS_CONVERGED, err
    assert np.abs(n4 - converged).max() > ENVSPACE_DEFAULT_VS_CONVERGED


def test_estimate_bounds_the_chosen_modal_error():
    """On the probes themselves, the chosen N against N = 12 (both at the probe's time_tol, so
    the difference is modal): within modes_tol, and the estimate g(N) within a factor 2."""
    c = EnvConfig("restabilize").modes_choice
    tt = 1e-3 * spatial.PROBE_TIME_TOL_FACTOR
    chosen = spatial.probe_positions("restabilize", {}, c.n_modes, tt)
    rich = spatial.probe_positions("restabilize", {}, 12, tt)
    true = spatial.position_gap(chosen, rich)
    assert true <= 1e-3
    assert 0.5 * c.error_estimate <= true <= 2.0 * c.error_estimate, (true, c.error_estimate)


def test_modes_tol_moves_the_choice_both_ways():
    loose = EnvConfig("restabilize", modes_tol=2e-2)
    tight = EnvConfig("restabilize", modes_tol=1e-4)
    default = EnvConfig("restabilize")
    assert loose.model_modes == 4 < default.model_modes < tight.model_modes
    assert tight.model_modes == _rule(tight.modes_choice, 1e-4)


def test_the_probe_runs_the_users_scene():
    a = EnvConfig("restabilize").modes_choice
    b = EnvConfig("restabilize", **OTHER_SCENE).modes_choice
    assert a.gaps[0][1] != b.gaps[0][1]
    # arguments that do not change open-loop dynamics share the cached choice
    c = EnvConfig("restabilize", observation_noise=0.01, action_delay=1,
                  reward_weights={"time": 2.0}).modes_choice
    assert c is a


def test_choice_is_deterministic():
    a = EnvConfig("track").modes_choice
    spatial._choose_cached.cache_clear()
    b = EnvConfig("track").modes_choice
    assert a is not b and a.gaps == b.gaps and a.n_modes == b.n_modes


def test_explicit_n_modes_and_fixed_substeps_skip_the_probe():
    cfg = EnvConfig("restabilize", n_modes=5)
    assert cfg.model_modes == 5 and cfg.modes_choice is None
    assert math.isnan(cfg.describe()["modes_error_estimate"])
    fixed = EnvConfig("restabilize", time_tol=0.0)
    assert fixed.model_modes == spatial.FIXED_SUBSTEP_MODES == 4
    assert fixed.modes_choice.source == "fixed substeps"
    for model in ("quasistatic", "reference"):
        assert EnvConfig("restabilize", model=model).modes_choice is None
    auto = EnvConfig("restabilize", model="auto", n_modes=5)
    assert auto.model_modes == 5 and auto.modes_choice is None


@pytest.mark.parametrize("task", ["restabilize", "tilt", "track"])
def test_auto_dynamic_part_is_chosen_by_the_probes_at_its_tolerance(task):
    """model="auto": the dynamic part's N is the spatial control's choice at ``tolerance``
    (the smallest candidate whose gap to N + 2 is within MODAL_SHARE x tolerance), not the
    static table's (which gave N = 3, gap 3.2e-2 on Restabilize's probes)."""
    cfg = EnvConfig(task, model="auto")
    c = cfg.modes_choice
    budget = spatial.MODAL_SHARE * cfg.tolerance
    assert c.source == "probe" and cfg.model_modes == c.n_modes
    assert c.error_estimate <= budget
    assert all(g > budget for n, g in c.gaps if n < c.n_modes)
    assert cfg.rod_model.settings[SET_TIME_TOL] == cfg.time_tol
    tight = EnvConfig(task, model="auto", tolerance=1e-4)
    assert tight.model_modes >= cfg.model_modes
    assert tight.modes_choice.error_estimate <= spatial.MODAL_SHARE * 1e-4 or (
        tight.model_modes == spatial.MAX_MODES)


def test_auto_on_fixed_substeps_reads_the_measured_table():
    from envs.fidelity import choose_model, load_table

    cfg = EnvConfig("restabilize", model="auto", time_tol=0.0)
    rows = [r for r in load_table()[0] if r["model"] != "quasistatic"]
    choice = choose_model(cfg.tolerance, dt=cfg.dt, ramp_time=cfg._fastest_ramp_time(), rows=rows)
    assert cfg.modes_choice is None
    assert (cfg.model_modes, cfg.substep_scale) == (choice.n_modes, choice.substep_scale)


@pytest.mark.parametrize("bad", [0.0, -1e-3, 0.5, float("nan"), "1e-3"])
def test_modes_tol_errors_name_the_argument(bad):
    with pytest.raises(ValueError, match="modes_tol"):
        EnvConfig("restabilize", modes_tol=bad)


def test_probe_gap_is_infinite_when_episodes_end_differently():
    pos = np.zeros((3, 2, 3))
    a = (pos, np.array([-1, 2]), np.array([0, 2]))
    b = (pos, np.array([-1, 1]), np.array([0, 2]))
    c = (pos, np.array([-1, 2]), np.array([0, 3]))
    assert spatial.position_gap(a, a) == 0.0
    assert spatial.position_gap(a, b) == math.inf == spatial.position_gap(a, c)
    with pytest.raises(ValueError, match="probe kind"):
        spatial.probe_actions("random", 3, 1)


def test_probe_time_tol_has_a_floor(monkeypatch):
    """A tiny time_tol does not make the probes take minutes: they run at
    max(0.3 time_tol, 0.01 modes_tol)."""
    seen = []
    real = spatial.probe_positions

    def spy(task, kwargs, n_modes, time_tol):
        seen.append(time_tol)
        return real(task, kwargs, n_modes, time_tol)

    monkeypatch.setattr(spatial, "probe_positions", spy)
    spatial.choose_modes("tilt", {"q": 0.31}, 1e-3, 1e-12)
    spatial.choose_modes("tilt", {"q": 0.32}, 1e-3, 1e-3)
    assert seen and set(seen) == {1e-5, 3e-4}


def test_an_ended_probe_episode_drops_its_event_row():
    """The full-action probe ejects the rod inside a step (at a time that depends on the
    substeps): that row is not compared, the rows before it are."""
    pos, end, outcome = spatial.probe_positions("restabilize", {}, 4, 3e-4)
    full = 0  # the first rods are the full-action probes
    assert end[full] >= 1 and outcome[full] != 0
    assert np.isnan(pos[end[full]:, full]).all()
    assert np.isfinite(pos[:end[full], full]).all()
