"""Observations scaled to order one (issue 12): exact powers of two of the raw values, which
stay in ``info``; the shipped policies (trained on raw observations) act as before."""

import gymnasium
import numpy as np
import pytest

import envs
from envs import _kernels as kernels
from envs.base import observation_scales

RAW_IN_INFO = {0: "p", 2: "alpha", 4: "l_in", 5: "u1", 6: "u2", 7: "theta_tip", 10: "l_eq",
               11: "u2_eq", 12: "omega2_1"}


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
@pytest.mark.parametrize("model", ["quasistatic", "modal"])
def test_observation_is_the_raw_value_over_its_scale_exactly(env_id, model):
    env = gymnasium.make(env_id, model=model)
    raw = env.unwrapped
    scale = raw.config.obs_scale
    assert np.all(np.log2(scale) == np.round(np.log2(scale)))  # powers of two
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(60):
        obs, _, te, tr, info = env.step(rng.uniform(0.0, 0.08, env.action_space.shape)
                                        .astype(np.float32))
        assert env.observation_space.contains(obs)
        for i, key in RAW_IN_INFO.items():
            lo, hi = raw.config.bounds[0, i], raw.config.bounds[1, i]
            assert obs[i] * np.float32(scale[i]) == np.float32(min(max(info[key], lo), hi))
        if te or tr:
            break


def test_scales_bring_a_typical_episode_to_order_one():
    """Over random-action episodes of the adaptive model, every entry's largest magnitude
    is between 1/8 and 8 (except the tilt rate, constant 0 in Restabilize, and the settling
    hold's progress, 0 unless the rod settles at the goal)."""
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="auto")
    env.action_space.seed(0)
    seen = []
    for ep in range(5):
        obs, _ = env.reset(seed=ep)
        seen.append(obs)
        while True:
            obs, _, te, tr, _ = env.step(env.action_space.sample())
            seen.append(obs)
            if te or tr:
                break
    peak = np.abs(np.array(seen)).max(axis=0)
    peak = np.delete(peak, [3, 14])
    assert np.all(peak <= 8.0) and np.all(peak >= 1 / 8), peak


def test_observation_scales_follow_the_rate_arguments():
    s = observation_scales("tilt", max_load_rate=3.0, max_tilt_rate=0.2)
    assert (s[1], s[3]) == (4.0, 0.25)
    assert observation_scales("restabilize", reward_horizon=100.0)[15] == 128.0


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_shipped_policies_see_the_raw_observations_they_were_trained_on(env_id):
    from training.policies import load_shipped_policy, shipped_scene

    env = gymnasium.make(env_id, **shipped_scene(env_id))
    pol = load_shipped_policy(env_id)
    obs, _ = env.reset(seed=0)
    if not pol.raw_obs:  # a policy exported from the scaled observations reads them as they are
        assert pol.obs_scale is None
        action = pol(obs)
        assert env.action_space.contains(np.asarray(action, dtype=np.float32))
        return
    for _ in range(30):
        raw = obs * env.unwrapped.config.obs_scale.astype(np.float32)
        scale, pol.obs_scale = pol.obs_scale, None
        want = pol(raw)  # the policy on raw observations, as trained
        pol.obs_scale = scale
        np.testing.assert_array_equal(pol(obs), want)
        obs, _, te, tr, _ = env.step(want)
        if te or tr:
            break


def test_layout_constants_are_what_numba_compiles():
    import numba

    for prefix, fields in (("C_", kernels.CONSTS_FIELDS), ("E_", kernels.EPISODE_FIELDS),
                           ("I_", kernels.INFO_FIELDS)):
        for i, name in enumerate(fields):
            assert getattr(kernels, prefix + name) == i
    assert len(set(kernels.CONSTS_FIELDS)) == kernels.NC
    assert kernels.E_QS == len(kernels.EPISODE_FIELDS) and kernels.NI == len(kernels.INFO_FIELDS)

    @numba.njit
    def seen():
        return (kernels.C_P_GOAL, kernels.C_SETTLE_HOLD, kernels.E_QS_SAVE0, kernels.E_QS,
                kernels.I_SWITCHES, kernels.OUTCOME_TRUNCATED)

    assert seen() == (kernels.CONSTS_FIELDS.index("P_GOAL"),
                      kernels.CONSTS_FIELDS.index("SETTLE_HOLD"),
                      kernels.EPISODE_FIELDS.index("QS_SAVE0"), len(kernels.EPISODE_FIELDS),
                      kernels.INFO_FIELDS.index("SWITCHES"), int(kernels.Outcome.TRUNCATED))
    # a kernel reads its fields by these constants: the reset writes p_goal where C_P_GOAL is
    env = gymnasium.make("RodSleeve/Restabilize-v0", model="quasistatic")
    _, info = env.reset(seed=0)
    assert env.unwrapped._consts[kernels.C_P_GOAL] == info["p_goal"]


def test_positions_are_inside_their_bounds_for_a_long_rod():
    """The tip's bounds follow ``lhat`` (docs/envs.md: ``u1`` in [-4 - lhat, max(1, lhat)],
    ``|u2| <= max(2, 1 + lhat)``): with 2 lbar in the sleeve, random actions take the tip
    past the old bounds (``u1`` 1, ``|u2|`` 2) while the rod is still in the sleeve, and the
    observation then was clipped."""
    env = gymnasium.make("RodSleeve/Restabilize-v0", q=0.6, lhat=2.0, alpha=0.12, dt=0.25)
    cfg = env.unwrapped.config
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    peak = {"u1": -np.inf, "u2": 0.0}
    for _ in range(6000):
        obs, _, te, tr, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        if info["outcome"] == "running":
            for i, key in RAW_IN_INFO.items():
                if key in ("l_in", "u1", "u2", "l_eq", "u2_eq"):
                    assert cfg.bounds[0, i] <= info[key] <= cfg.bounds[1, i], (key, info[key])
            peak["u1"] = max(peak["u1"], info["u1"])
            peak["u2"] = max(peak["u2"], abs(info["u2"]))
        if te or tr:
            env.reset()
    assert peak["u1"] > 1.0 and peak["u2"] > 2.0, peak  # the old bounds would have clipped


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_the_load_bound_covers_the_tilts_a_reset_option_may_ask_for(env_id):
    """A reset option's tilt at the usable tilts' end (Tilt: ``tilt_range[1]``) is inside the
    space fixed at construction: its goal load (obs 13 or 14) is not clipped."""
    env = gymnasium.make(env_id, model="quasistatic", q=0.05)
    cfg = env.unwrapped.config
    top = cfg.tilt_hi if cfg.task == "tilt" else cfg.usable_alpha[1]
    obs, info = env.reset(seed=0, options={"alpha": top})
    assert env.observation_space.contains(obs)
    if cfg.task != "track":
        i = 13 if cfg.task == "restabilize" else 14
        assert obs[i] * np.float32(cfg.obs_scale[i]) == np.float32(info["p_goal"])
        assert info["p_goal"] < cfg.bounds[1, i]


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
@pytest.mark.parametrize("model", ["quasistatic", "modal"])
def test_every_info_value_is_finite_but_a_missing_saddle(env_id, model):
    """``info["saddle"]`` is ``+inf`` where the load has no saddle (dynamic models) and 0 on
    the quasi-static model, which does not use it; every other value is finite
    (docs/envs.md, Observation)."""
    env = gymnasium.make(env_id, model=model)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    saw_inf = False
    for _ in range(200):
        _, _, te, tr, info = env.step(rng.uniform(-1, 1, env.action_space.shape)
                                      .astype(np.float32))
        for key, value in info.items():
            if isinstance(value, float) and key != "saddle":
                assert np.isfinite(value), (key, value)
        s = info["saddle"]
        assert (s == 0.0) if model == "quasistatic" else (np.isfinite(s) or s == np.inf), s
        saw_inf |= s == np.inf
        if te or tr:
            env.reset()
    assert saw_inf == (model != "quasistatic")
