"""Benchmark-grade tasks (issue 12): randomization that acts, validity decided at
construction, rewards that rank outcomes, exact action checks, every end state renderable,
truncation reported, action delay and observation noise."""

import math

import gymnasium
import numpy as np
import pytest

import envs
from envs import _kernels as kernels
from envs.base import DEFAULT_REWARD_WEIGHTS, reward_bounds, usable_tilts
from tolerances import (ENV_AUTO_START_VS_QUASISTATIC, ENV_AUTO_START_VS_STATIC,
                        ENV_SCENE_CACHE_GOAL)

RESTABILIZE, TILT, TRACK = envs.ENV_IDS
DEG = math.pi / 180.0


def _run(env, actions, options=None, seed=0):
    """Step ``actions`` (a list) from a reset; returns the infos."""
    env.reset(seed=seed, options=options)
    infos = []
    for a in actions:
        _, _, te, tr, info = env.step(np.asarray(a, dtype=np.float32))
        infos.append(info)
        if te or tr:
            break
    return infos


# ----------------------------------------------------------------------------- randomization
@pytest.mark.parametrize("model", ["quasistatic", "modal"])
def test_drawn_tilt_acts_for_the_whole_episode(model):
    env = gymnasium.make(RESTABILIZE, model=model, alpha_range=(19 * DEG, 21 * DEG))
    drawn = []
    for seed in range(30000, 30004):
        obs, info = env.reset(seed=seed)
        a = info["scene"]["alpha"]
        drawn.append(a)
        scale = np.float32(env.unwrapped.config.obs_scale[2])
        assert obs[2] * scale == np.float32(a)
        for _ in range(40):
            obs, _, te, _, step_info = env.step(np.array([0.02], dtype=np.float32))
            assert step_info["alpha"] == a and step_info["alpha_target"] == a
            assert obs[2] * scale == np.float32(a)
    assert np.ptp(drawn) > 0.2 * DEG


@pytest.mark.parametrize("env_id", [RESTABILIZE, TRACK])
def test_tilt_changes_the_dynamics(env_id):
    env = gymnasium.make(env_id, model="modal", alpha_range=(10 * DEG, 22 * DEG))
    u2 = [_run(env, [[0.05]] * 60, options={"alpha": a})[-1]["u2"] for a in (12 * DEG, 20 * DEG)]
    assert abs(u2[1] - u2[0]) > 1e-2  # a larger tilt bends the rod more, by centimeters


def test_damping_changes_the_dynamics_and_is_reported():
    env = gymnasium.make(RESTABILIZE, model="modal")
    runs = [_run(env, [[0.3]] * 6 + [[0.0]] * 40, options={"damping": c}) for c in (0.0, 2.0)]
    for c, infos in zip((0.0, 2.0), runs):
        assert all(i["damping"] == c for i in infos)
    # the ringing after the ramp decays with damping only
    ring = [np.ptp([i["u2"] - i["u2_eq"] for i in infos[-20:]]) for infos in runs]
    assert ring[1] < 0.5 * ring[0]


@pytest.mark.parametrize("key,values", [("reference_period", (5.0, 30.0)),
                                        ("reference_amplitude", (0.3, 0.8))])
def test_track_reference_parameters_act_and_are_reported(key, values):
    env = gymnasium.make(TRACK, model="quasistatic")
    refs = []
    for v in values:
        infos = _run(env, [[0.0]] * 20, options={key: v})
        refs.append(infos[-1]["u_ref"])
        assert infos[-1][key] == pytest.approx(
            v if key == "reference_period" else v * kernels_u2_max(env), rel=1e-12)
    assert abs(refs[1] - refs[0]) > 1e-3


def kernels_u2_max(env):
    return env.unwrapped._consts[kernels.C_U2_TRACK_MAX]


def test_tilt_task_target_drawn_from_alpha_range_is_held():
    env = gymnasium.make(TILT, model="quasistatic",
                         alpha_range=(28.5 * DEG, 29.7 * DEG))
    seen = set()
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        target = info["scene"]["alpha"]
        seen.add(target)
        infos = _run(env, [[0.0, -1.0]] * 10, seed=seed)
        assert all(i["alpha_target"] == target for i in infos)
        assert infos[-1]["alpha"] < target - 5 * DEG  # the tilt control acts
    assert len(seen) == 3


# ----------------------------------------------------------------------------- validity
@pytest.mark.parametrize("env_id,kwargs,name", [
    (RESTABILIZE, dict(alpha_range=(1e-4, 0.46)), "alpha_range"),  # below the usable tilts
    (RESTABILIZE, dict(q=0.001), "q"),
    (RESTABILIZE, dict(q=0.995), "q"),
    (RESTABILIZE, dict(lhat=0.0), "lhat"),
    (RESTABILIZE, dict(alpha=2 * DEG), "alpha"),  # no restabilized goal at q = 0.3
    (RESTABILIZE, dict(tilt_range=(0.1, 0.2)), "tilt_range"),  # a Tilt-only keyword
    (RESTABILIZE, dict(reference_period=5.0), "reference_period"),  # Track only
    (RESTABILIZE, dict(speed=1.0), "speed"),
    (TILT, dict(control_load="False"), "control_load"),
    (TILT, dict(control_load=0), "control_load"),
    (RESTABILIZE, dict(q="0.3"), "q"),
    (RESTABILIZE, dict(alpha_range=("0.3", "0.35")), "alpha_range"),
    (TRACK, dict(reference_period="20"), "reference_period"),
    (RESTABILIZE, dict(n_modes="4"), "n_modes"),
    (RESTABILIZE, dict(action_delay=1.5), "action_delay"),
    (RESTABILIZE, dict(observation_noise=-0.1), "observation_noise"),
    (RESTABILIZE, dict(observation_noise=[0.1, 0.2]), "observation_noise"),
    (TRACK, dict(alpha_range=(0.1 * DEG, 10 * DEG)), "alpha_range"),
])
def test_invalid_configurations_are_refused_at_construction(env_id, kwargs, name):
    with pytest.raises(ValueError, match=name) as exc:
        gymnasium.make(env_id, **kwargs)
    assert "allowed" in str(exc.value)


def test_usable_tilt_range_is_the_set_with_a_goal():
    lo, hi = usable_tilts("restabilize", 0.3)
    assert 3 * DEG < lo < 5 * DEG and hi == pytest.approx(26.788 * DEG, abs=1e-4)
    from dynamics.params import spring_stiffness_from_q

    k = spring_stiffness_from_q(0.3)
    assert math.isfinite(kernels.goal_load(lo, k, 0.01))
    assert not math.isfinite(kernels.goal_load(lo - 1e-4, k, 0.01))
    env = gymnasium.make(RESTABILIZE, alpha_range=(lo, hi), model="quasistatic")
    for seed in range(20):
        env.reset(seed=seed)  # every draw has a goal


def test_scene_cache_interpolates_the_oracle_goal():
    env = gymnasium.make(RESTABILIZE, alpha_range=(15 * DEG, 25 * DEG), model="quasistatic")
    cfg = env.unwrapped.config
    for seed in range(5):
        _, info = env.reset(seed=seed)
        exact = kernels.goal_load(info["scene"]["alpha"], cfg.k_hat, cfg.straight_tol)
        assert info["p_goal"] == pytest.approx(exact, abs=ENV_SCENE_CACHE_GOAL)


# ----------------------------------------------------------------------------- fuzz
def _fuzz_kwargs(rng, task):
    """A configuration drawn across the documented ranges (docs/envs.md)."""
    q = float(rng.uniform(*envs.base.Q_RANGE))
    kw = dict(q=q, lhat=float(rng.uniform(*envs.base.LHAT_RANGE)),
              damping=float(rng.uniform(0.0, 10.0)), dt=float(rng.choice([0.01, 0.05, 0.2, 1.0])),
              max_load_rate=float(10 ** rng.uniform(-2, 2)))
    if task == "tilt":
        from dynamics.equilibrium import alpha_max

        amax = alpha_max(q).alpha_max
        a0 = float(min(amax + rng.uniform(0.2, 5.0) * DEG, 0.5 * math.pi - 0.05))
        kw.update(alpha=a0, tilt_range=(max(1e-4, amax - rng.uniform(0.5, 10) * DEG), a0),
                  alpha_range=(float(0.5 * (amax + a0)), a0),
                  control_load=bool(rng.integers(2)))
    else:
        lo, hi = usable_tilts(task, q)
        a, b = np.sort(rng.uniform(lo, hi, 2))
        kw["alpha_range"] = (float(a), float(b))
        if task == "track":
            kw.update(reference_period=(1.0, 40.0), reference_amplitude=(0.05, 0.95))
    return kw


FUZZ_CONFIGS = 8  # per task; 1.0e5 random-action steps over the three tasks


@pytest.mark.parametrize("task", ["restabilize", "tilt", "track"])
def test_fuzz_random_configurations_never_raise(task):
    rng = np.random.default_rng({"restabilize": 1, "tilt": 2, "track": 3}[task])
    env_id = {"restabilize": RESTABILIZE, "tilt": TILT, "track": TRACK}[task]
    steps = 0
    for i in range(FUZZ_CONFIGS):
        model = ("quasistatic", "modal", "auto", "reference")[i % 4]
        kw = _fuzz_kwargs(rng, task)
        if model in ("modal", "auto"):  # fixed substeps: a bounded cost per step whatever the
            kw["time_tol"] = 0.0        # unseeded random actions (the control: test_error_control)
        vec = gymnasium.make_vec(env_id, num_envs=32, vectorization_mode="vector_entry_point",
                                 model=model, max_episode_steps=40, **kw)
        vec.reset(seed=i)
        n = 150 if model != "reference" else 20
        for _ in range(n):
            obs, r, te, tr, info = vec.step(vec.action_space.sample())
            assert np.isfinite(r).all() and np.isfinite(obs).all()
        steps += 32 * n
        env = gymnasium.make(env_id, model=model, max_episode_steps=40, **kw)
        env.reset(seed=i)
        env.action_space.seed(i)
        for _ in range(n * 4):
            _, r, te, tr, _ = env.step(env.action_space.sample())
            assert math.isfinite(r)
            if te or tr:
                env.reset()
        steps += 4 * n
    assert steps >= 3.3e4  # 1e5 over the three tasks


# A corner the fixed-substep fuzz above cannot reach: the error control at the substep floor
# (dynamics.integrators._step_controlled). Before 2026-12-18 this env's step 54 never
# returned (one rod 1.8 % outside with modal velocities ~5e4: a pair an ulp above the floor
# retried unchanged for ever; docs/dynamics.md, "The floor").
_FLOOR_CORNER = dict(q=0.95, lhat=4.0, dt=0.014519264081771642,
                     max_load_rate=10.79501991857572, model="auto", action_delay=1,
                     observation_noise=1.0,
                     alpha_range=(0.0028167203073052195, 0.003902593280097055))


@pytest.mark.parametrize("task", ["restabilize", "tilt", "track"])
def test_fuzz_error_controlled_models_end_every_step(task):
    """The default (error-controlled) dynamic models under random actions across the
    documented ranges: every step returns, finite, including undamped scenes."""
    rng = np.random.default_rng({"restabilize": 11, "tilt": 12, "track": 13}[task])
    env_id = {"restabilize": RESTABILIZE, "tilt": TILT, "track": TRACK}[task]
    configs = [(_fuzz_kwargs(rng, task), ("modal", "auto")[i % 2], i) for i in range(4)]
    if task == "restabilize":
        configs.append((dict(_FLOOR_CORNER), None, 15))
    for kw, model, seed in configs:
        if model is not None:
            kw["model"] = model
        damping = (0.0, 0.0) if model is None else (0.0, float(rng.uniform(0.0, 0.5)))
        vec = gymnasium.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point",
                                 **kw)
        vec.reset(seed=seed, options={"damping": damping})
        vec.action_space.seed(seed)
        for _ in range(80):
            obs, r, te, tr, info = vec.step(vec.action_space.sample())
            assert np.isfinite(r).all() and np.isfinite(obs).all()


# ----------------------------------------------------------------------------- rewards
@pytest.mark.parametrize("env_id,model", [(RESTABILIZE, "modal"), (RESTABILIZE, "quasistatic"),
                                          (TILT, "quasistatic")])
def test_any_success_returns_more_than_any_failure_or_timeout(env_id, model):
    env = gymnasium.make(env_id, model=model)
    w = DEFAULT_REWARD_WEIGHTS["tilt" if env_id == TILT else "restabilize"]
    success_min, other_max = reward_bounds(w, "tilt" if env_id == TILT else "restabilize")
    assert success_min > other_max == gymnasium.spec(env_id).reward_threshold
    returns = {"success": [], "other": []}
    rng = np.random.default_rng(0)
    policies = [np.full(2000, r) for r in np.geomspace(0.005, 1.0, 25)]  # constant ramps
    policies += [rng.uniform(-1, 1, 2000) for _ in range(6)]  # random policies
    policies += [np.clip(rng.normal(0.03, 0.05, 2000), -1, 1) for _ in range(6)]
    for seq in policies:
        env.reset(seed=0)
        total, info = 0.0, None
        for a in seq:
            act = [a] if env_id != TILT else [a, -0.3 if info is None or info["p"] < 0.5 else 0.2]
            _, r, te, tr, info = env.step(np.asarray(act, dtype=np.float32))
            total += r
            if te or tr:
                break
        key = "success" if info["outcome"] == "success" else "other"
        returns[key].append(total)
        assert (total >= success_min) if key == "success" else (total <= other_max)
    if returns["success"] and returns["other"]:
        assert min(returns["success"]) > max(returns["other"])
    assert env_id == TILT or returns["success"]  # ramps restabilize Restabilize


def _terms_against_formula(env_id, model, actions):
    env = gymnasium.make(env_id, model=model)
    raw = env.unwrapped
    cfg = raw.config
    w = cfg.reward_weights
    env.reset(seed=0)
    H, dt = cfg.reward_horizon, cfg.dt
    n_act = cfg.action_dim
    p_prev, a_prev = 0.0, raw._episode[kernels.E_ALPHA]
    acc = dict(time=0.0, deviation=0.0, action=0.0, tracking=0.0)
    for act in actions:
        act = np.asarray(act, dtype=np.float32)
        _, r, te, tr, info = env.step(act)
        pg = info["p_goal"]
        u = np.clip(act.astype(float), -1, 1)

        def capped(term, x):
            take = min(x, max(1.0 - acc[term], 0.0))
            acc[term] += take
            return take

        if env_id != TRACK:
            assert info["reward_time"] == pytest.approx(-w["time"] * capped("time", dt / H),
                                                        rel=1e-12, abs=1e-15)
            assert info["reward_progress"] == pytest.approx(
                w["progress"] * (min(info["p"], pg) - min(p_prev, pg)) / pg, rel=1e-9,
                abs=1e-15)
        dev = capped("deviation", min(info["deviation"] / cfg.deviation_scale, 1.0) * dt / H)
        assert info["reward_deviation"] == pytest.approx(-w["deviation"] * dev, rel=1e-9,
                                                         abs=1e-15)
        assert info["reward_deviation"] <= 0.0
        assert info["reward_action"] == pytest.approx(
            -w["action"] * capped("action", float(np.sum(u[:n_act] ** 2)) / n_act * dt / H),
            rel=1e-9, abs=1e-15)
        if env_id == TILT:
            span = cfg.tilt_hi - cfg.tilt_lo
            at = info["alpha_target"]
            assert info["reward_tilt"] == pytest.approx(
                -w["tilt"] * (abs(info["alpha"] - at) - abs(a_prev - at)) / span, rel=1e-9,
                abs=1e-15)
        if env_id == TRACK:
            err = abs(info["u2"] - info["u_ref"]) / info["reference_amplitude"]
            assert info["reward_tracking"] == pytest.approx(
                -w["tracking"] * capped("tracking", min(err, 1.0) * dt / H), rel=1e-9,
                abs=1e-15)
        assert info["reward_success"] == (w["success"] if info["outcome"] == "success" else 0)
        failed = info["outcome"] not in ("running", "success", "truncated")
        assert info["reward_failure"] == (-w["failure"] if failed else 0.0)
        total = sum(v for k, v in info.items() if k.startswith("reward_"))
        assert r == pytest.approx(total, abs=1e-12)
        p_prev, a_prev = info["p"], info["alpha"]
        if te or tr:
            return info
    return info


@pytest.mark.parametrize("env_id,model,actions", [
    (RESTABILIZE, "modal", [[0.3]] * 20 + [[-0.2]] * 5 + [[0.05]] * 40),
    (RESTABILIZE, "quasistatic", [[0.02]] * 60 + [[1.0]] * 5),  # ends quasistatic_invalid
    (TILT, "quasistatic", [[0.05, -0.5]] * 30 + [[0.02, 0.4]] * 30),
    (TRACK, "modal", [[0.1]] * 30 + [[-0.1]] * 30),
])
def test_each_reward_term_is_its_formula(env_id, model, actions):
    info = _terms_against_formula(env_id, model, actions)
    assert info is not None


def test_deviation_term_is_a_penalty_that_grows_with_the_deviation():
    # the same steps with a larger deviation (fast ramp, ringing) cost more
    env = gymnasium.make(RESTABILIZE, model="modal")
    dev = []
    for rate in (0.02, 0.3):
        infos = _run(env, [[rate]] * 10)
        dev.append((sum(i["reward_deviation"] for i in infos), sum(i["deviation"] for i in infos)))
    assert dev[1][1] > dev[0][1] and dev[1][0] < dev[0][0] < 0.0


def test_accumulated_penalties_are_capped_at_their_weight():
    env = gymnasium.make(TRACK, model="quasistatic", reward_horizon=0.5)
    infos = _run(env, [[-1.0]] * 200)  # the load stays at 0: no failure
    assert sum(i["reward_action"] for i in infos) == pytest.approx(-0.1, rel=1e-12)


# ----------------------------------------------------------------------------- API edges
def test_actions_are_checked_exactly():
    env = gymnasium.make(TILT, model="quasistatic")
    env.reset(seed=0)
    for bad in ("0.5", {"a": 1}, np.zeros(3), np.zeros((2, 1)), np.zeros(1), [0.1],
                np.array(["a", "b"]), np.array([True, False])):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    env.step([0.1, 0.2])  # a list of the right length is an action
    vec = gymnasium.make_vec(TILT, num_envs=3, vectorization_mode="vector_entry_point",
                             model="quasistatic")
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((3, 2)))
    vec.reset(seed=0)
    for bad in (np.zeros((2, 3)), np.zeros(6), np.zeros((3, 1)), "0", np.zeros((3, 2, 1))):
        with pytest.raises(ValueError, match="action"):
            vec.step(bad)
    vec.step(np.zeros((3, 2)))


def test_step_before_reset_is_a_clear_error():
    from envs.restabilize import RestabilizeEnv

    env = RestabilizeEnv(model="quasistatic")
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(1, dtype=np.float32))


@pytest.mark.parametrize("env_id,model,action,outcome", [
    (RESTABILIZE, "modal", [1.0], "ejected"),
    (RESTABILIZE, "quasistatic", [1.0], "quasistatic_invalid"),
    (RESTABILIZE, "quasistatic", [0.05], "success"),
    (TILT, "modal", [1.0, -1.0], "ejected"),  # render() raised here (issue 12)
    (TILT, "modal", [0.5, 0.0], "jumped"),
    (TILT, "quasistatic", [0.02, 0.0], "quasistatic_invalid"),
    (TRACK, "modal", [0.0], "truncated"),
])
def test_render_works_at_every_end_state(env_id, model, action, outcome):
    env = gymnasium.make(env_id, model=model, render_mode="rgb_array")
    env.reset(seed=0)
    while True:
        _, _, te, tr, info = env.step(np.asarray(action, dtype=np.float32))
        if te or tr:
            break
    assert info["outcome"] == outcome
    frame = env.render()
    assert frame.shape == (400, 400, 3)


def test_fully_inserted_and_diverged_end_states_render():
    env = gymnasium.make(RESTABILIZE, model="modal", render_mode="rgb_array")
    env.reset(seed=0)
    raw = env.unwrapped
    for y0 in (0.995, -0.9, np.nan):  # near full insertion, ejected, diverged states
        raw._episode[kernels.E_DYN] = y0
        raw._episode[kernels.E_QS + 0] = y0
        assert env.render().shape == (400, 400, 3)


def test_time_limit_reports_truncated():
    env = gymnasium.make(TRACK, model="quasistatic")  # the registered limit, 800 steps
    infos = _run(env, [[0.0]] * 1000)
    assert len(infos) == 800 and infos[-1]["outcome"] == "truncated"
    assert {i["outcome"] for i in infos[:-1]} == {"running"}
    env = gymnasium.make(TRACK, model="quasistatic", max_episode_steps=15)
    infos = _run(env, [[0.0]] * 100)
    assert len(infos) == 15 and infos[-1]["outcome"] == "truncated"
    vec = gymnasium.make_vec(TRACK, num_envs=2, vectorization_mode="vector_entry_point",
                             model="quasistatic", max_episode_steps=15)
    vec.reset(seed=0)
    for _ in range(15):
        _, _, te, tr, info = vec.step(np.zeros((2, 1)))
    assert tr.all() and not te.any()
    assert (info["outcome"] == kernels.Outcome.TRUNCATED).all()
    assert kernels.OUTCOME_NAMES[kernels.Outcome.TRUNCATED] == "truncated"


# ----------------------------------------------------------------------------- robustness
@pytest.mark.parametrize("delay", [1, 3])
def test_action_delay_shifts_the_actions_by_whole_steps(delay):
    actions = [[a] for a in np.linspace(0.0, 0.5, 30)]
    base = _run(gymnasium.make(RESTABILIZE, model="modal"), actions)
    late = _run(gymnasium.make(RESTABILIZE, model="modal", action_delay=delay), actions)
    for i in range(delay):
        assert late[i]["p"] == 0.0
    # the delayed env applies action i - delay at step i: same load path, shifted
    shifted = _run(gymnasium.make(RESTABILIZE, model="modal"), [[0.0]] * delay + actions)
    for a, b in zip(late, shifted):
        assert a["p"] == b["p"] and a["u2"] == b["u2"]
    assert base[10]["p"] != late[10]["p"]


def test_action_delay_vector_equals_single():
    kw = dict(model="quasistatic", action_delay=2, max_episode_steps=12)
    vec = gymnasium.make_vec(RESTABILIZE, num_envs=3, vectorization_mode="vector_entry_point",
                             **kw)
    singles = [gymnasium.make(RESTABILIZE, **kw) for _ in range(3)]
    vo, _ = vec.reset(seed=5)
    so = [e.reset(seed=5 + i)[0] for i, e in enumerate(singles)]
    rng = np.random.default_rng(0)
    for _ in range(40):
        acts = rng.uniform(0, 0.1, (3, 1)).astype(np.float32)
        vo, vr, vte, vtr, _ = vec.step(acts)
        for i, e in enumerate(singles):
            if so[i] is None:
                so[i], _ = e.reset()
                np.testing.assert_array_equal(vo[i], so[i])
                continue
            o, r, te, tr, _ = e.step(acts[i])
            np.testing.assert_array_equal(vo[i], o)
            assert (r, te, tr) == (vr[i], vte[i], vtr[i])
            so[i] = None if (te or tr) else o


def test_observation_noise_is_seeded_and_has_its_standard_deviation():
    sigma = np.zeros(16)
    sigma[6] = 0.01  # tip deflection only
    env = gymnasium.make(RESTABILIZE, model="modal", observation_noise=sigma)
    clean = gymnasium.make(RESTABILIZE, model="modal")
    obs = []
    for e in (env, env, clean):
        e.reset(seed=4)
        rows = [e.step(np.array([0.02], dtype=np.float32))[0] for _ in range(400)]
        obs.append(np.array(rows))
    np.testing.assert_array_equal(obs[0], obs[1])  # same seed, same noise
    d = obs[0] - obs[2]
    assert np.all(d[:, np.arange(16) != 6] == 0.0)
    assert d[:, 6].std() == pytest.approx(0.01, rel=0.15)  # in observation units
    assert abs(d[:, 6].mean()) < 3 * 0.01 / math.sqrt(400)


# ----------------------------------------------------------------------------- adaptive auto
def test_auto_on_a_slow_schedule_is_the_quasistatic_model_bit_for_bit():
    from envs.policies import scripted_policy

    runs = []
    for model in ("quasistatic", "auto"):
        env = gymnasium.make(RESTABILIZE, model=model)
        pol = scripted_policy(env)
        obs, _ = env.reset(seed=0)
        rows = []
        while True:
            obs, r, te, tr, info = env.step(pol(obs))
            rows.append(np.concatenate([obs, [r]]))
            if te or tr:
                break
        runs.append((np.array(rows), info))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[1][1]["outcome"] == "success" and runs[1][1]["model_switches"] == 0


def test_auto_switches_to_the_dynamic_model_and_back():
    env = gymnasium.make(RESTABILIZE, model="auto")
    infos = _run(env, [[0.02]] * 20 + [[0.6]] * 6 + [[0.0]] * 400, options={"damping": 1.0})
    active = np.array([i["dynamic_active"] for i in infos])
    assert not active[:20].any()  # slow: quasistatic
    assert active[20:26].all()  # too fast for it: the dynamic model runs
    assert infos[-1]["model_switches"] == 1
    back = int(np.argmax(active[26:] == 0)) + 26
    assert back > 26 and not active[back:].any()  # settled: quasistatic again
    # while dynamic, the rod rings about the oracle's state; before the hand-back it settled
    assert max(i["deviation"] for i in infos[20:back]) > 0.01
    assert infos[back - 1]["deviation"] <= env.unwrapped.config.settle_tol


def test_auto_starts_the_dynamic_model_at_the_equilibrium():
    from dynamics.model import make_params, solve_static

    env = gymnasium.make(RESTABILIZE, model="auto")
    raw = env.unwrapped
    cfg = raw.config
    _run(env, [[0.02]] * 20)  # quasistatic to p = 0.02
    p, alpha = raw._episode[kernels.E_P], raw._episode[kernels.E_ALPHA]
    n = cfg.model_modes + 1
    q = np.empty(n)
    model = cfg.rod_model
    kernels._equilibrium_coordinates(q, raw._episode, p, alpha, raw._consts, model, cfg.projection,
                                     np.zeros(cfg.work_size))
    ref = solve_static(model, make_params(cfg.q, cfg.lhat, cfg.damping), p, alpha)
    np.testing.assert_allclose(q, ref.state[:n], atol=ENV_AUTO_START_VS_STATIC)
    qst = raw.quasistatic_state()
    from dynamics import quasistatic as qs

    # and it is the quasi-static state, in the Ritz basis
    assert abs(q[0] - qst[qs.QS_L]) < ENV_AUTO_START_VS_QUASISTATIC


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_random_actions_on_auto_last_as_long_as_on_modal(env_id):
    lengths = {}
    for model in ("auto", "quasistatic"):
        env = gymnasium.make(env_id, model=model)
        env.action_space.seed(1)
        n_steps = []
        for ep in range(15):
            env.reset(seed=ep)
            n = 0
            while True:
                _, _, te, tr, _ = env.step(env.action_space.sample())
                n += 1
                if te or tr:
                    break
            n_steps.append(n)
        lengths[model] = np.median(n_steps)
    assert lengths["auto"] >= 20 and lengths["auto"] >= 20 * lengths["quasistatic"]


def test_argument_tables_document_every_argument():
    from envs.base import ARGUMENT_DOCS, COMMON_ARGUMENTS, TASK_ARGUMENTS
    from envs.restabilize import RestabilizeEnv
    from envs.tilt import TiltEnv
    from envs.track import TrackEnv

    every = set(COMMON_ARGUMENTS).union(*TASK_ARGUMENTS.values())
    assert set(ARGUMENT_DOCS) == every
    for cls, task in ((RestabilizeEnv, "restabilize"), (TiltEnv, "tilt"), (TrackEnv, "track")):
        names = set(COMMON_ARGUMENTS) | set(TASK_ARGUMENTS[task])
        for name in names:
            assert f"\n    {name} " in cls.__doc__, (task, name)
        for other in every - names:
            assert f"\n    {other} " not in cls.__doc__, (task, other)
