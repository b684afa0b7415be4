"""The envs' fast seeding (envs/seeding.py) builds Gymnasium's generator, draw for draw."""

import pickle

import gymnasium
import numpy as np
import pytest
from gymnasium import error
from gymnasium.utils import seeding as gym_seeding

import envs  # noqa: F401
from envs import seeding
from envs.seeding import _pcg64_words

EDGE_SEEDS = [0, 1, 2, 3, 2 ** 31 - 1, 2 ** 31, 2 ** 32 - 1, 2 ** 32, 2 ** 32 + 1, 2 ** 63 - 1,
              2 ** 63, 2 ** 64 - 2, 2 ** 64 - 1]


def _random_seeds():
    rng = np.random.default_rng(2026)
    return ([int(s) for s in rng.integers(0, 2 ** 32, 300)]
            + [int(s) for s in rng.integers(0, 2 ** 63, 300, dtype=np.int64)]
            + [int(s) | (1 << 63) for s in rng.integers(0, 2 ** 63, 100, dtype=np.int64)])


def test_words_equal_numpys_seed_sequence():
    for s in EDGE_SEEDS + list(range(2000)) + _random_seeds():
        want = np.random.SeedSequence(s).generate_state(4, np.uint64)
        got = _pcg64_words(s if s < 2 ** 63 else np.uint64(s))
        assert got.dtype == np.uint64 and got.tolist() == want.tolist(), s


@pytest.mark.parametrize("seed", EDGE_SEEDS + [2 ** 64, 2 ** 70, 10 ** 30])
def test_generator_equals_gymnasiums(seed):
    ours, s1 = seeding.np_random(seed)
    theirs, s2 = gym_seeding.np_random(seed)
    assert s1 == s2 == seed
    assert ours.bit_generator.state == theirs.bit_generator.state
    assert ours.random(7).tolist() == theirs.random(7).tolist()
    assert ours.integers(0, 1000, 7).tolist() == theirs.integers(0, 1000, 7).tolist()
    # the seed sequence behaves as numpy's: entropy, a second generate_state, spawn, pickle
    ss_o, ss_t = ours.bit_generator.seed_seq, theirs.bit_generator.seed_seq
    assert ss_o.entropy == ss_t.entropy == seed
    assert (ss_o.generate_state(4, np.uint64).tolist()
            == ss_t.generate_state(4, np.uint64).tolist())
    assert [c.random() for c in ours.spawn(2)] == [c.random() for c in theirs.spawn(2)]
    again = pickle.loads(pickle.dumps(ours))
    assert again.random() == ours.random()


def test_unseeded_and_bad_seeds_as_gymnasium():
    rng, s = seeding.np_random(None)
    assert isinstance(rng, np.random.Generator) and isinstance(s, int)
    for bad, match in [(-1, "greater or equal to zero"), (1.5, "python integer"),
                       ("3", "python integer"), (np.int64(3), "python integer")]:
        with pytest.raises(error.Error, match=match):
            seeding.np_random(bad)
        with pytest.raises(error.Error, match=match):
            gym_seeding.np_random(bad)


@pytest.mark.parametrize("env_id", ["RodSleeve/Restabilize-v0", "RodSleeve/Track-v0"])
def test_seeded_env_resets_unchanged(env_id):
    """A seeded reset leaves the env with Gymnasium's generator: the same draws of the scene,
    the same generator state afterwards, single env and every row of the vector env."""
    kw = dict(model="quasistatic", alpha_range=(np.radians(16), np.radians(24)))
    env = gymnasium.make(env_id, **kw)
    for seed in (0, 7, 2 ** 40 + 3):
        obs, info = env.reset(seed=seed)
        rng, _ = gym_seeding.np_random(seed)
        n_draws = env.unwrapped.config.n_draws
        rng.random(n_draws)
        assert env.unwrapped.np_random.bit_generator.state == rng.bit_generator.state
        assert env.unwrapped.np_random_seed == seed
    vec = gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **kw)
    vobs, _ = vec.reset(seed=11)
    for i in range(3):
        o, _ = env.reset(seed=11 + i)
        assert np.array_equal(o, vobs[i])


def test_vector_reset_refuses_seeds_that_are_not_ints():
    """A string, a float, a flag or a negative seed is a ``ValueError`` naming ``seed``, not
    parsed or truncated (before 2026-12-18 ``"7"`` and ``7.9`` were read as 7); numpy ints
    are ints."""
    vec = gymnasium.make_vec("RodSleeve/Restabilize-v0", num_envs=2,
                             vectorization_mode="vector_entry_point", model="quasistatic")
    vec.reset(seed=0)  # a partial reset needs a full one first
    for bad in ("7", 7.9, True, -1, [1, "2"], [1, 2.5]):
        with pytest.raises(ValueError, match=r"^seed(\[1\])? = .* allowed: a non-negative int"):
            vec.reset(seed=bad)
        with pytest.raises(ValueError, match=r"^seed(\[1\])? = "):
            vec.reset(seed=bad, options={"reset_mask": np.array([True, False])})
    o1, _ = vec.reset(seed=np.int64(3))
    o2, _ = vec.reset(seed=[3, 4])
    assert np.array_equal(o1, o2)
