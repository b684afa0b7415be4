"""The native vector env's bookkeeping around the kernel (issue 14, the Python per vector
step): the compiled bookkeeping pass (``envs.vector._settle``) against a plain Python
reference over random masks, outcomes and step counts; the compiled action copy
(``_take_actions``) and its finiteness check; the preallocated outputs (rewards, flags,
outcome, observations, info columns) never changed under whoever holds any one of them, and
reused when nobody does; the pending autoresets tracked across partial resets, against
single envs. Speed is measured by ``benchmarks/env_batch.py`` (``python_overhead_us``), not
here."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401  (registration)
from envs import _kernels as kernels
from envs.vector import _settle, _take_actions

ENV = "RodSleeve/Restabilize-v0"


def _settle_reference(steps, outcome, fresh, rewards_in, max_steps):
    """The bookkeeping written out row by row (the module docstring of envs.vector)."""
    B = len(steps)
    out = dict(steps=np.array(steps), outcome=np.array(outcome), rewards=np.zeros(B),
               terminated=np.zeros(B, bool), truncated=np.zeros(B, bool),
               outcome_out=np.zeros(B, np.int64), autoreset=np.zeros(B, bool))
    for b in range(B):
        if fresh[b]:  # reset at this step: a first observation, no reward, no flag
            out["steps"][b] = 0
            out["outcome"][b] = 0
            continue
        s = int(steps[b]) + 1
        out["steps"][b] = s
        o = int(outcome[b])
        terminated = o != kernels.OUTCOME_RUNNING
        truncated = max_steps > 0 and s >= max_steps  # as TimeLimit: also when terminated
        out["rewards"][b] = rewards_in[b]
        out["terminated"][b] = terminated
        out["truncated"][b] = truncated
        out["outcome_out"][b] = kernels.OUTCOME_TRUNCATED if truncated and not terminated else o
        out["autoreset"][b] = terminated or truncated
    return out


@pytest.mark.parametrize("B", [1, 2, 7, 64, 1000])
@pytest.mark.parametrize("max_steps", [0, 1, 5])
def test_settle_equals_the_python_reference(B, max_steps):
    rng = np.random.default_rng(B * 10 + max_steps)
    for trial in range(20):
        steps = rng.integers(0, 8, B).astype(np.int64)
        ended = rng.random(B) < 0.3
        outcome = np.where(ended, rng.integers(1, kernels.OUTCOME_TRUNCATED, B),
                           kernels.OUTCOME_RUNNING).astype(np.int64)
        fresh = rng.random(B) < 0.3
        rewards = rng.normal(size=B)
        rewards[rng.random(B) < 0.1] = -0.0  # a signed zero kept as it is
        ref = _settle_reference(steps, outcome, fresh, rewards, max_steps)
        terminated = np.ones(B, bool)  # outputs prefilled with the wrong values
        truncated = np.ones(B, bool)
        outcome_out = np.full(B, -1, np.int64)
        autoreset = ~fresh
        n = _settle(steps, outcome, fresh.view(np.uint8), max_steps, rewards,
                    terminated.view(np.uint8), truncated.view(np.uint8), outcome_out,
                    autoreset.view(np.uint8))
        for key, got in (("steps", steps), ("outcome", outcome), ("terminated", terminated),
                         ("truncated", truncated), ("outcome_out", outcome_out),
                         ("autoreset", autoreset)):
            np.testing.assert_array_equal(got, ref[key], err_msg=f"{key}, trial {trial}")
        np.testing.assert_array_equal(np.signbit(rewards), np.signbit(ref["rewards"]))
        np.testing.assert_array_equal(rewards, ref["rewards"])
        assert n == ref["autoreset"].sum()
        # the bool outputs hold 0 or 1 only (they are written through uint8 views)
        for a in (terminated, truncated, autoreset):
            assert set(a.view(np.uint8).tolist()) <= {0, 1}


def test_settle_time_limit_and_termination_at_once():
    """A row that terminates on the step that reaches the limit is terminated and truncated
    (as Gymnasium's TimeLimit and the single env through ``make``; before 2026-12-18 it was
    terminated only) and reports its own outcome."""
    steps = np.array([4, 4, 3], np.int64)
    outcome = np.array([kernels.OUTCOME_EJECTED, 0, 0], np.int64)
    fresh = np.zeros(3, bool)
    te, tr, ar = np.zeros(3, bool), np.zeros(3, bool), np.zeros(3, bool)
    oo = np.zeros(3, np.int64)
    n = _settle(steps, outcome, fresh.view(np.uint8), 5, np.ones(3), te.view(np.uint8),
                tr.view(np.uint8), oo, ar.view(np.uint8))
    assert te.tolist() == [True, False, False] and tr.tolist() == [True, True, False]
    assert oo.tolist() == [kernels.OUTCOME_EJECTED, kernels.OUTCOME_TRUNCATED, 0]
    assert ar.tolist() == [True, True, False] and n == 2 and steps.tolist() == [5, 5, 4]


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("B", [1, 5, 300])
def test_take_actions_copies_and_flags_every_non_finite_entry(dim, dtype, B):
    rng = np.random.default_rng(dim * 1000 + B)
    actions = rng.uniform(-3, 3, (B, dim)).astype(dtype)
    act = np.full((B, 3), 7.0)
    assert _take_actions(actions, act)
    np.testing.assert_array_equal(act[:, :dim], actions.astype(np.float64))
    assert (act[:, dim:] == 7.0).all()  # the columns beyond dim are left alone
    for bad in (np.nan, np.inf, -np.inf):
        for b, j in ((0, 0), (B - 1, dim - 1), (B // 2, dim // 2)):
            a = actions.copy()
            a[b, j] = bad
            assert not _take_actions(a, act), (bad, b, j)


def test_vector_env_refuses_a_non_finite_action_naming_it():
    vec = gymnasium.make_vec(ENV, num_envs=300, vectorization_mode="vector_entry_point",
                             model="quasistatic")
    vec.reset(seed=0)
    a = np.zeros((300, 1), np.float32)
    a[211, 0] = np.inf
    with pytest.raises(ValueError, match="action = .* is not finite"):
        vec.step(a)
    vec.step(np.zeros((300, 1), np.float32))  # the env goes on after the refusal


def _outputs(step):
    """Copies of everything one step returned."""
    o, r, te, tr, info = step
    return (o.copy(), r.copy(), te.copy(), tr.copy(),
            {k: np.array(v) for k, v in info.items()})


@pytest.mark.parametrize("what", ["obs", "rewards", "terminated", "truncated", "info",
                                  "info_column", "outcome"])
def test_a_held_output_is_never_changed_by_later_steps(what):
    """Whoever keeps any one returned array (or the info dict) alone keeps its values, while
    episodes end and autoreset (a short time limit and random actions)."""
    B = 6
    vec = gymnasium.make_vec(ENV, num_envs=B, vectorization_mode="vector_entry_point",
                             model="quasistatic", max_episode_steps=3)
    vec.reset(seed=0)
    rng = np.random.default_rng(0)
    pick = dict(obs=lambda s: s[0], rewards=lambda s: s[1], terminated=lambda s: s[2],
                truncated=lambda s: s[3], info=lambda s: s[4],
                info_column=lambda s: s[4]["t"], outcome=lambda s: s[4]["outcome"])[what]
    held, copies = [], []
    for _ in range(8):
        step = vec.step(rng.uniform(-1, 1, (B, 1)).astype(np.float32))
        full = _outputs(step)
        held.append(pick(step))
        copies.append(pick((*full[:4], full[4])))
        del step
    for k, (h, c) in enumerate(zip(held, copies)):
        if what == "info":
            for key, v in c.items():
                np.testing.assert_array_equal(h[key], v, err_msg=f"step {k}, {key}")
        else:
            np.testing.assert_array_equal(h, c, err_msg=f"step {k}")
    assert any(c.any() for c in copies) if what in ("terminated", "truncated") else True


def test_outputs_are_reused_when_nobody_holds_them():
    """Two sets of output arrays, used in turn, when the caller keeps only the last step's
    (the usual loop): no array is allocated per step."""
    B = 5
    vec = gymnasium.make_vec(ENV, num_envs=B, vectorization_mode="vector_entry_point",
                             model="quasistatic", max_episode_steps=4)
    vec.reset(seed=0)
    ids = {k: set() for k in ("obs", "rewards", "terminated", "truncated", "outcome", "t")}
    a = np.full((B, 1), 0.5, np.float32)
    for _ in range(10):
        o, r, te, tr, info = vec.step(a)
        for k, v in (("obs", o), ("rewards", r), ("terminated", te), ("truncated", tr),
                     ("outcome", info["outcome"]), ("t", info["t"])):
            ids[k].add(id(v))
    sets = vec.unwrapped._bufs  # the env's two sets: every returned array is one of theirs
    own = dict(obs={id(b.obs) for b in sets}, rewards={id(b.rewards) for b in sets},
               terminated={id(b.terminated) for b in sets},
               truncated={id(b.truncated) for b in sets}, outcome={id(b.outcome) for b in sets},
               t={id(b.views["t"]) for b in sets})
    assert ids == own and all(len(s) == 2 for s in own.values())


def _singles_step(singles, done, acts):
    """One NEXT_STEP-autoreset vector step done with single envs."""
    rows = []
    for i, e in enumerate(singles):
        if done[i]:
            o, _ = e.reset()
            rows.append((o, 0.0, False, False, 0.0, 0))  # a reset is at t = 0
            done[i] = False
        else:
            o, r, te, tr, info = e.step(acts[i])
            name = "truncated" if tr and not te else info["outcome"]
            rows.append((o, r, te, tr, info["t"], kernels.OUTCOME_NAMES.index(name)))
            done[i] = te or tr
    return rows


def test_pending_autoresets_follow_partial_resets():
    """Rows that ended wait for their autoreset across a partial reset of other rows, and
    a partial reset of a waiting row cancels its autoreset (it is stepped at once): vector
    env against single envs, step by step, with staggered time limits and failures."""
    B, limit = 5, 4
    kw = dict(model="quasistatic", max_episode_steps=limit, alpha_range=(0.2, 0.4))
    vec = gymnasium.make_vec(ENV, num_envs=B, vectorization_mode="vector_entry_point", **kw)
    singles = [gymnasium.make(ENV, **kw) for _ in range(B)]
    vec.reset(seed=2)
    for i, e in enumerate(singles):
        e.reset(seed=2 + i)
    done = [False] * B
    rng = np.random.default_rng(3)
    schedule = {1: [0], 3: [1, 2], 4: [3], 6: [0, 4], 9: [1, 2, 3]}
    waiting_reset = 0
    for k in range(14):
        if k in schedule:
            mask = np.zeros(B, bool)
            mask[schedule[k]] = True
            waiting_reset += sum(done[i] for i in schedule[k])
            o, info = vec.reset(options={"reset_mask": mask})
            for i in schedule[k]:
                oi, _ = singles[i].reset()
                np.testing.assert_array_equal(o[i], oi)
                done[i] = False
        acts = rng.uniform(-1, 1, (B, 1)).astype(np.float32)
        o, r, te, tr, info = vec.step(acts)
        for i, (oi, ri, tei, tri, ti, outc) in enumerate(_singles_step(singles, done, acts)):
            np.testing.assert_array_equal(o[i], oi, err_msg=f"step {k} row {i}")
            assert (r[i], te[i], tr[i]) == (ri, tei, tri), (k, i)
            assert info["t"][i] == ti and info["outcome"][i] == outc, (k, i)
    assert waiting_reset >= 2  # partial resets of rows waiting for their autoreset exercised
