"""The envs' default dynamic model is error-controlled (issue 11, env side): the keyword
``time_tol``, the old fixed substeps behind ``time_tol=0`` (bit for bit with the values recorded
before the change), determinism, and a bang-bang open-loop load schedule that gives the same
outcome and restabilize time on the default model and on ``model="reference"``."""

from __future__ import annotations

import json
import math
import pathlib

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401
from dynamics.model import SET_SUBSTEP_SCALE, SET_TIME_TOL
from envs.base import EnvConfig
from envs.fidelity import REFERENCE_MODES, REFERENCE_TIME_TOL
from tests.test_golden_envs import rollout as golden_rollout
from tests.tolerances import ENVERR_REFERENCE_CONVERGED, ENVERR_RESTABILIZE_TIME_REL

FIXED_GOLDEN = pathlib.Path(__file__).parent / "data" / "golden_envs_fixed_substeps.json"


@pytest.mark.parametrize("model,expected", [("modal", 1e-3), ("auto", 1e-3),
                                            ("reference", REFERENCE_TIME_TOL)])
def test_default_dynamic_models_use_the_error_control(model, expected):
    cfg = EnvConfig("restabilize", model=model)
    assert cfg.rod_model.settings[SET_TIME_TOL] == expected
    assert cfg.describe()["time_tol"] == expected


def test_time_tol_keyword_and_its_errors():
    cfg = EnvConfig("restabilize", time_tol=1e-4)
    assert cfg.rod_model.settings[SET_TIME_TOL] == 1e-4
    fixed = EnvConfig("restabilize", time_tol=0.0)
    assert fixed.rod_model.settings[SET_TIME_TOL] == 0.0
    assert fixed.rod_model.settings[SET_SUBSTEP_SCALE] == 0.3
    for bad in (-1e-3, 0.2, 1e-13, float("nan"), "1e-3"):
        with pytest.raises(ValueError, match="time_tol"):
            EnvConfig("restabilize", time_tol=bad)


def _rollout(task, model, **kw):
    """tests/test_golden_envs.py's rollout, with env keywords, as the JSON file holds it."""
    return json.loads(json.dumps(golden_rollout(task, model, **kw)))


@pytest.mark.parametrize("key", sorted(json.loads(FIXED_GOLDEN.read_text())))
def test_time_tol_zero_is_the_old_fixed_substep_model_bit_for_bit(key):
    """``time_tol=0``: the rollouts recorded in tests/data/golden_envs.json before the error
    control became the env default (copied to golden_envs_fixed_substeps.json)."""
    task, model = key.split("/")
    golden = json.loads(FIXED_GOLDEN.read_text())[key]
    assert _rollout(task, model, time_tol=0.0) == golden


def test_the_default_model_is_deterministic_and_differs_from_the_fixed_one():
    a = _rollout("Restabilize", "modal")
    assert a == _rollout("Restabilize", "modal")
    assert a != _rollout("Restabilize", "modal", time_tol=0.0)


def _pulse_infos(k, period, seed=0, **kw):
    """Bang-bang open loop on Restabilize: full load rate (a = 1) for the first ``k`` steps
    of every ``period`` steps, zero otherwise. Yields ``(info, ended)`` per step until the
    episode ends (the load saturates at p_max)."""
    env = gymnasium.make("RodSleeve/Restabilize-v0", **kw)
    env.reset(seed=seed)
    on = np.array([1.0], np.float32)
    off = np.array([0.0], np.float32)
    i = 0
    try:
        while True:
            _, _, te, tr, info = env.step(on if i % period < k else off)
            i += 1
            yield info, te or tr
            if te or tr:
                return
    finally:
        env.close()


def pulse_schedule(model, k, period, seed=0, **kw):
    """The bang-bang open loop (:func:`_pulse_infos`) to the end of the episode. Returns
    ``(outcome, restabilize_time [T0], steps)``."""
    steps = 0
    for info, _ in _pulse_infos(k, period, seed, model=model, **kw):
        steps += 1
    return info["outcome"], float(info["restabilize_time"]), steps


#: Found by a search over k = 1..8 full-rate steps every 17, 34 or 69 steps (a quarter, half
#: and the whole axial period 2 pi sqrt((1 + lhat)/k_hat) = 3.44 T0 = 69 steps at the
#: defaults), see docs/dynamics.md section 8: the schedules that restabilize on the default
#: model. k = 4 every 34 steps is the sensitive one: its restabilize time is a threshold
#: crossing of a slowly decaying ringing, and the reference before 2026-12-17 (N = 16 on fixed
#: substeps) put it at 63.95 T0 where the converged runs (N = 8, 10, 12 at time_tol <= 1e-4)
#: and the default model give 67.35 T0.
#: Since the env's N is chosen (N = 6 here, envs/spatial.py), k = 4 every 34 steps lands one
#: axial period (3.4 T0, 5.05 %) early at the default time_tol 1e-3: the ring-down peak of
#: |l_in - l_eq| at 64.85 T0 is 0.00999 lbar there against 0.01004 on the converged runs, on
#: either side of settle_tol = 0.01; a 5e-5 lbar difference, 20x below the tolerance, moves
#: the threshold crossing by a whole period (N = 4 landed on the converged side). It is checked
#: at time_tol 3e-4 (:func:`test_knife_edge_pulses_agree_at_a_tighter_time_tol`).
PULSES = [(1, 17, {}), (1, 34, {}),
          # a scene neither model was tuned on (71.45 T0 on both)
          (2, 34, {"q": 0.2, "alpha": math.radians(30.0), "lhat": 1.0})]


@pytest.mark.parametrize("k,period,kw", PULSES)
def test_bang_bang_pulses_restabilize_alike_on_default_and_reference(k, period, kw):
    out_d, t_d, _ = pulse_schedule("modal", k, period, **kw)
    out_r, t_r, _ = pulse_schedule("reference", k, period, **kw)
    assert out_d == out_r == "success"
    assert abs(t_d - t_r) <= ENVERR_RESTABILIZE_TIME_REL * t_r, (t_d, t_r)


def test_knife_edge_pulses_agree_at_a_tighter_time_tol():
    """k = 4 every 34 steps (see :data:`PULSES`): at the default time_tol one period early
    (a threshold crossing within 5e-5 lbar), at 3e-4 the converged 67.35 T0."""
    out_r, t_r, _ = pulse_schedule("reference", 4, 34)
    out_d, t_d, _ = pulse_schedule("modal", 4, 34)
    out_t, t_t, _ = pulse_schedule("modal", 4, 34, time_tol=3e-4)
    assert out_d == out_t == out_r == "success"
    assert abs(t_t - t_r) <= ENVERR_RESTABILIZE_TIME_REL * t_r, (t_t, t_r)
    assert abs(t_d - t_r) <= 3.5, (t_d, t_r)  # at most one axial period (3.44 T0) apart


def test_reference_model_is_the_converged_route():
    """``model="reference"`` is N = 12 on the error control at 1e-4, whatever ``time_tol``."""
    for kw in ({}, {"time_tol": 0.0}, {"time_tol": 1e-2}):
        cfg = EnvConfig("restabilize", model="reference", **kw)
        assert cfg.model_modes == REFERENCE_MODES == 12
        assert cfg.rod_model.settings[SET_TIME_TOL] == REFERENCE_TIME_TOL == 1e-4


def _pulse_positions(steps, k=4, period=34, **kw):
    """Exit and tip deflection [lbar] over the first ``steps`` steps of the bang-bang loop."""
    rec = []
    for info, ended in _pulse_infos(k, period, **kw):
        rec.append((info["l_in"], info["u2"]))
        assert not ended
        if len(rec) == steps:
            break
    return np.array(rec)


def test_reference_model_agrees_with_a_converged_run_on_bang_bang_pulses():
    """10 T0 of full-rate pulses (4 steps in 34) from rest: ``model="reference"`` within
    ENVERR_REFERENCE_CONVERGED of N = 12 at time_tol 1e-5 on the exit and the tip deflection
    (the reference before, N = 16 on fixed substeps, was 6x outside)."""
    ref = _pulse_positions(200, model="reference")
    converged = _pulse_positions(200, model="modal", n_modes=12, time_tol=1e-5)
    err = np.abs(ref - converged).max(axis=0)
    assert err.max() <= ENVERR_REFERENCE_CONVERGED, err
