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


@pytest.mark.parametrize("kw", [dict(damping=True), dict(observation_noise=True),
                                dict(action_delay=True), dict(q=bytearray(b"0.3")),
                                dict(q=np.True_)])
def test_flags_and_bytes_are_not_numbers(kw):
    (name, value), = kw.items()
    with pytest.raises(ValueError, match=f"^{name}"):
        EnvConfig("restabilize", model="quasistatic", **kw)


@pytest.mark.parametrize("task", ["restabilize", "tilt"])
def test_tracks_reset_options_are_refused_by_the_other_tasks(task):
    cfg = EnvConfig(task, model="quasistatic")
    for key in ("reference_period", "reference_amplitude"):
        with pytest.raises(ValueError, match=f"reset option '{key}' is not allowed for task "
                                             f"'{task}'"):
            cfg.draw_scene(np.random.default_rng(0), {key: 5.0})
    scene = EnvConfig("track", model="quasistatic").draw_scene(
        np.random.default_rng(0), {"reference_period": 5.0, "reference_amplitude": 0.2})
    assert scene["reference_period"] == 5.0 and scene["reference_amplitude"] == 0.2


@pytest.mark.parametrize("q", [0.05, 0.3])
def test_every_working_tilt_of_tilts_range_constructs_and_resets(q):
    """Tilt's working tilt: (alpha_max(q), the highest with a goal below full insertion]
    (``usable_working_tilts``; 57.1 deg at q 0.3). Before 2026-12-18 the range said pi/2:
    above that tilt the reset raised RuntimeError ("has no goal"), and more than 10 deg above
    alpha_max the default tilt range was refused naming ``tilt_range``."""
    from dynamics.equilibrium import alpha_max
    from envs.base import usable_working_tilts
    from envs.tilt import TiltEnv

    amax = alpha_max(q).alpha_max
    hi = usable_working_tilts(q)
    assert amax + math.radians(10) < hi < math.pi / 2
    for a in np.linspace(amax + 1e-4, hi, 5):
        env = TiltEnv(model="quasistatic", q=q, alpha=a)
        env.reset(seed=0)
        env.step(np.zeros(2, np.float32))
        assert env.unwrapped.config.tilt_lo < amax
    with pytest.raises(ValueError, match=r"^alpha = .* is out of range; allowed: in \(.*\] rad "
                                         r"\(the working tilts with a goal .*\)$"):
        TiltEnv(model="quasistatic", q=q, alpha=hi + 1e-3)


def test_a_tilt_message_says_what_the_range_is_once():
    with pytest.raises(ValueError) as exc:
        EnvConfig("restabilize", model="quasistatic", alpha=1.5)
    assert str(exc.value).count("the tilts with a goal") == 1, exc.value
    assert str(exc.value).startswith("alpha = 1.5 rad is out of range; allowed: in [")


def test_a_fixed_load_ramp_that_breaks_quasistatic_validity_is_refused():
    """Tilt, ``control_load=False``, quasi-static: at q 0.055 and 64.5 deg the default 20 T0
    ramp ended every episode on its first step, whatever the action; now refused, naming the
    ramp time that works (25.3 T0)."""
    kw = dict(model="quasistatic", control_load=False, q=0.055, alpha=1.125)
    with pytest.raises(ValueError, match=r"^load_ramp_time = 20 T0 .* allowed: "
                                         r"load_ramp_time > 25.3 T0, or model='auto'$"):
        gymnasium.make("RodSleeve/Tilt-v0", **kw)
    env = gymnasium.make("RodSleeve/Tilt-v0", load_ramp_time=26.0, **kw)
    for a in (-1.0, 0.0, 1.0):
        env.reset(seed=0)
        assert env.step(np.array([a], np.float32))[4]["outcome"] == "running"
