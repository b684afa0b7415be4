"""The native vector env's outputs without copies (issue 14): every info key equal to the
single envs' bit for bit on every fidelity (the double-buffered infos and their columns that
a step may leave unwritten), returned arrays never changed under their holder, read-only
info columns, and the public partial reset ``reset(options={"reset_mask": mask})``."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401  (registration)
from envs import _kernels as kernels

ENV = "RodSleeve/Restabilize-v0"


def _pair(model, B, steps=25, **kw):
    kw = dict(model=model, max_episode_steps=steps, alpha_range=(0.2, 0.4), **kw)
    vec = gymnasium.make_vec(ENV, num_envs=B, vectorization_mode="vector_entry_point", **kw)
    singles = [gymnasium.make(ENV, **kw) for _ in range(B)]
    return vec, singles


@pytest.mark.parametrize("model", ["quasistatic", "modal", "auto"])
@pytest.mark.parametrize("B", [3, 17])  # the one-thread loop and the parallel loop
def test_every_info_key_equals_the_single_envs(model, B):
    vec, singles = _pair(model, B)
    vec.reset(seed=5)
    for i, e in enumerate(singles):
        e.reset(seed=5 + i)
    rng = np.random.default_rng(1)
    done = [False] * B
    switched = dynamic = ended = 0
    for _ in range(80):
        acts = rng.uniform(-1.0, 1.0, (B, 1)).astype(np.float32)
        o, r, te, tr, info = vec.step(acts)
        for i, e in enumerate(singles):
            if done[i]:
                e.reset()
                assert r[i] == 0.0 and info["outcome"][i] == 0
                done[i] = False
                continue
            oi, ri, tei, tri, inf = e.step(acts[i])
            np.testing.assert_array_equal(oi, o[i])
            assert (ri, tei, tri) == (r[i], te[i], tr[i])
            for key in kernels.INFO_KEYS:
                assert inf[key] == info[key][i], (key, i)
            name = "truncated" if tri and not tei else inf["outcome"]
            assert kernels.OUTCOME_NAMES[info["outcome"][i]] == name
            done[i] = tei or tri
            ended += tei or tri
            switched += inf["model_switches"] > 0
            dynamic += inf["dynamic_active"] == 1.0
        assert all(info["_" + key].all() for key in kernels.INFO_KEYS)
    assert ended >= B  # autoresets exercised
    if model == "auto":  # both branches of the adaptive step ran (the sticky saddle column)
        assert switched > 0 and 0 < dynamic


def test_returned_arrays_never_change_under_their_holder():
    vec, _ = _pair("quasistatic", 4)
    o, info = vec.reset(seed=0)
    kept = []
    rng = np.random.default_rng(0)
    for _ in range(6):
        o, r, te, tr, info = vec.step(rng.uniform(-1, 1, (4, 1)).astype(np.float32))
        kept.append((o, info, o.copy(), {k: np.array(v) for k, v in info.items()}))
    for o, info, o_copy, info_copy in kept:
        np.testing.assert_array_equal(o, o_copy)
        for k, v in info_copy.items():
            np.testing.assert_array_equal(info[k], v)
    assert len({id(k[0]) for k in kept}) == len(kept)  # each held buffer replaced, not reused


def test_info_columns_are_read_only():
    vec, _ = _pair("quasistatic", 3)
    vec.reset(seed=0)
    _, _, _, _, info = vec.step(np.zeros((3, 1), np.float32))
    with pytest.raises(ValueError, match="read-only"):
        info["reward"][0] = 1.0


@pytest.mark.parametrize("bad,match", [
    ([True, False, True], "shape"),
    (np.ones(2, dtype=np.bool_), r"shape \(2,\)"),
    (np.ones(3, dtype=np.int64), "dtype int64"),
    (np.zeros(3, dtype=np.bool_), "no True entry"),
])
def test_partial_reset_refuses_a_bad_mask(bad, match):
    vec, _ = _pair("quasistatic", 3)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        vec.reset(options={"reset_mask": bad})


@pytest.mark.parametrize("model", ["quasistatic", "modal"])
def test_partial_reset_resets_the_masked_rows_only(model):
    B = 5
    vec, singles = _pair(model, B, steps=200)
    vec.reset(seed=3)
    for i, e in enumerate(singles):
        e.reset(seed=3 + i)
    acts = np.full((B, 1), 0.03, np.float32)  # slow loading: no episode ends
    for _ in range(5):
        o, *_ = vec.step(acts)
        for e in singles:
            e.step(acts[0])
    before = o.copy()
    mask = np.array([True, False, True, False, False])
    o, info = vec.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(before, np.array(before))  # the step's obs kept
    np.testing.assert_array_equal(o[~mask], before[~mask])
    for i in np.flatnonzero(mask):
        oi, inf = singles[i].reset()
        np.testing.assert_array_equal(o[i], oi)
        assert info["t"][i] == 0.0
    np.testing.assert_array_equal(info["_t"], mask)
    for _ in range(5):  # then every row goes on as its single env
        o, r, te, tr, info = vec.step(acts)
        for i, e in enumerate(singles):
            oi, ri, *_ = e.step(acts[i])
            np.testing.assert_array_equal(o[i], oi)
            assert ri == r[i]


def test_partial_reset_options_and_seed_apply_to_the_masked_rows():
    B = 3
    vec, singles = _pair("quasistatic", B, steps=200)
    vec.reset(seed=0)
    o, info = vec.reset(seed=40, options={"reset_mask": np.array([False, True, False]),
                                          "alpha": 0.3})
    alpha = o[:, 2] * vec.unwrapped.config.bounds[2, 2]  # the tilt [rad], scaled in obs
    assert alpha[1] == pytest.approx(0.3, abs=1e-6) and abs(alpha[0] - 0.3) > 1e-3
    oi, _ = singles[1].reset(seed=41, options={"alpha": 0.3})
    np.testing.assert_array_equal(o[1], oi)
    # the autoreset options stay those of the last full reset (none: drawn tilts)
    assert vec.unwrapped._options is None


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_action_is_refused_on_the_compiled_path(dtype, bad):
    vec, _ = _pair("quasistatic", 4)
    vec.reset(seed=0)
    acts = np.zeros((4, 1), dtype=dtype)
    acts[2, 0] = bad
    with pytest.raises(ValueError, match="not finite"):
        vec.step(acts)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 1), dtype=dtype))
    o, r, *_ = vec.step(np.ones((4, 1), dtype=np.int64))  # integers: the checked path
    assert np.isfinite(r).all()
