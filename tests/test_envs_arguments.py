"""The argument table (envs/arguments.py, issue 10): each row's bounds are what the env
enforces, at both ends, with the argument's name, value and range in the message."""

import math

import gymnasium
import numpy as np
import pytest

import envs
from envs.arguments import COMMON
from envs.base import ARGUMENTS, TASK_ARGUMENTS, EnvConfig

gymnasium.register_envs(envs)

BOUNDED = [a for a in ARGUMENTS.values() if a.kind in ("real", "int", "pair")
           and a.high is not None]


def _task_of(name):
    return next((t for t, args in TASK_ARGUMENTS.items() if name in args), "restabilize")


@pytest.mark.parametrize("row", BOUNDED, ids=lambda a: a.name)
def test_each_row_bounds_are_enforced_at_both_ends(row):
    step = 1 if row.kind == "int" else 1e-9 * max(1.0, abs(row.high))
    for bad in (row.low - step, row.high + step):
        with pytest.raises(ValueError) as exc:
            row.check(bad)
        msg = str(exc.value)
        assert row.name in msg and "allowed" in msg and f"{row.high:g}" in msg
    inside = row.high if not row.high_open else row.high - step
    got = row.check(inside)
    assert (got == (inside, inside)) if row.kind == "pair" else (got == inside)


@pytest.mark.parametrize("name", ["q", "lhat", "dt", "time_tol", "settle_tol", "hold_time",
                                  "reward_horizon", "action_delay", "max_tilt_rate",
                                  "reference_amplitude"])
def test_env_config_refuses_what_the_row_refuses(name):
    row = ARGUMENTS[name]
    bad = row.high + (1 if row.kind == "int" else 1e-6)
    with pytest.raises(ValueError, match=name) as exc:
        EnvConfig(_task_of(name), model="quasistatic", **{name: bad})
    assert "allowed" in str(exc.value)


def test_or_zero_rows_and_derived_defaults():
    row = ARGUMENTS["time_tol"]
    assert row.check(0) == 0.0 and row.check(1e-12) == 1e-12
    with pytest.raises(ValueError, match=r"time_tol = 1e-13 .*0 or \[1e-12, 0.1\]"):
        row.check(1e-13)
    cfg = EnvConfig("restabilize", model="quasistatic")
    assert cfg.hold_time == pytest.approx(math.pi * math.sqrt(1.5 / cfg.k_hat), rel=1e-15)
    assert cfg.reward_horizon == 75.0
    for a in COMMON:  # each checked attribute holds its default
        if a.kind in ("real", "int", "choice") and not a.none and a.name != "model":
            assert getattr(cfg, a.name) == a.default, a.name


def test_strings_and_weights_and_noise_use_the_rows():
    with pytest.raises(ValueError, match="q = '0.3' is a string"):
        EnvConfig("restabilize", q="0.3")
    with pytest.raises(ValueError, match=r"reward_weights\['time'\] = 2e\+06 is out of range"):
        EnvConfig("restabilize", reward_weights={"time": 2e6})
    with pytest.raises(ValueError, match=r"observation_noise\[3\] = 11 is out of range"):
        EnvConfig("restabilize", observation_noise=[0.0] * 3 + [11.0] + [0.0] * 12)
    cfg = EnvConfig("track", model="quasistatic")
    with pytest.raises(ValueError, match=r"damping\[1\] = 20 is out of range"):
        cfg.draw_scene(np.random.default_rng(0), {"damping": (0.1, 20.0)})
