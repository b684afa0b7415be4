"""The quasi-static fidelity (dynamics/quasistatic.py) against the oracle."""

import math

import numpy as np
import pytest
from tolerances import QS_RESIDUAL_REL, QS_SNAP_THETA, QS_THETA_VS_ORACLE

from dynamics import _closed_form as cf
from dynamics import quasistatic as qs
from dynamics.equilibrium import equilibria, loading_path
from dynamics.params import spring_stiffness_from_q
from dynamics.stability import lowest_omega2


def _first_root(q, alpha, p):
    k = spring_stiffness_from_q(q)
    out = np.empty(64)
    n = cf.equilibrium_angles(alpha, k, p, cf.theta_grid(alpha, 400, 40), out)
    return out[:n]


@pytest.mark.parametrize("q,alpha_deg", [(0.3, 20.0), (0.3, 26.7), (0.7, 5.0), (0.45, 15.0)])
def test_restabilizing_path_is_the_oracles_first_equilibrium(q, alpha_deg):
    a = math.radians(alpha_deg)
    ps = np.linspace(0.0, 0.97 / math.cos(a), 150)
    tr = qs.follow(q, ps, a)
    assert tr.success and not tr.events  # no snap below alpha_max
    k = spring_stiffness_from_q(q)
    for i in range(1, len(ps), 7):
        th = tr.theta_l[i]
        D = cf.geometry(th, a)[4]
        assert abs(cf.load_residual(th, a, k, ps[i])) <= QS_RESIDUAL_REL * D
        roots = _first_root(q, a, ps[i])
        assert abs(th - roots[0]) <= QS_THETA_VS_ORACLE
        l_eq, u1, u2, kap = cf.tip_state(roots[0], a, k, ps[i])
        assert tr.states[i, qs.QS_U2] == pytest.approx(u2, abs=1e-9)
        assert tr.states[i, qs.QS_L] == pytest.approx(l_eq, abs=1e-9)


@pytest.mark.parametrize("q,alpha_deg", [(0.3, 28.0), (0.7, 6.0)])
def test_snap_where_the_oracle_snaps(q, alpha_deg):
    a = math.radians(alpha_deg)
    lp = loading_path(q, a, 400)
    snap = lp.event("snap")
    ps = np.linspace(0.0, 0.999 * snap.p * 1.1, 300)
    tr = qs.follow(q, ps, a)
    ev = [e for e in tr.events if e.kind == "snap"]
    assert len(ev) == 1
    e = ev[0]
    i = e.index
    assert ps[i - 1] <= snap.p <= ps[i]  # detected within one schedule step
    far = _first_root(q, a, e.p)
    # after the snap the rod is at the first root beyond the vanished pair: the far one
    assert abs(e.theta_after - far[0]) <= QS_SNAP_THETA
    assert e.theta_after > 2.0 * e.theta_before
    # and the oracle's jump at p_snap lands near it (the far root moves with the load)
    assert e.theta_after == pytest.approx(snap.theta_l_after, abs=0.05)


def test_unloading_hysteresis_snaps_back_at_a_lower_load():
    q, a = 0.3, math.radians(28.0)
    up = np.linspace(0.0, 0.52, 200)
    down = np.linspace(0.52, 0.0, 200)[1:]
    tr = qs.follow(q, np.concatenate([up, down]), a)
    snaps = [e for e in tr.events if e.kind == "snap"]
    assert len(snaps) == 2
    fwd, back = snaps
    assert back.p < fwd.p  # hysteresis
    assert back.theta_after < back.theta_before
    assert abs(back.theta_after - _first_root(q, a, back.p)[0]) <= QS_SNAP_THETA
    assert tr.theta_l[-1] == 0.0


def test_ejection_event():
    q, a = 0.3, math.radians(35.0)
    lp = loading_path(q, a, 400)
    ej = lp.event("ejection")
    ps = np.linspace(0.0, ej.p * 1.05, 250)
    tr = qs.follow(q, ps, a)
    assert not tr.success and tr.events[-1].kind == "ejection"
    i = tr.events[-1].index
    assert ps[i - 1] <= ej.p * (1 + 1e-9) and ej.p <= ps[i] * (1 + 1e-9)


@pytest.mark.parametrize("q,alpha_deg,p", [(0.7, 5.49, 0.29), (0.3, 20.0, 0.51), (0.3, 28.0, 0.45),
                                           (0.45, 15.0, 0.5)])
def test_stable_side_is_the_sign_of_omega1(q, alpha_deg, p):
    """The kernel's stability rule (df/dtheta < 0) against the vibration method."""
    a = math.radians(alpha_deg)
    k = spring_stiffness_from_q(q)
    res = equilibria(q, a, p, stability=True)
    assert len(res) >= 2
    for e in res:
        assert bool(qs.stable_side(e.theta_l, p, a, k)) == e.stable
        assert (lowest_omega2(q, a, p, e.l_eq, e.exit_curvature) > 0) == e.stable


def test_one_big_step_equals_many_small_ones():
    q, a = 0.3, math.radians(20.0)
    prm = qs.make_params(q)
    info = np.empty(qs.QS_N_INFO)
    big = qs.initial_state(a)
    assert qs.qs_step(big, 0.6, a, prm, info) == qs.STATUS_OK
    small = qs.follow(q, np.linspace(0, 0.6, 100), a).states[-1]
    assert big[qs.QS_THETA] == pytest.approx(small[qs.QS_THETA], abs=QS_THETA_VS_ORACLE)


def test_tilt_change_at_fixed_load_is_continuation_in_alpha():
    q = 0.3
    p = 0.9
    a_lo, a_hi = math.radians(23.0), math.radians(29.5)
    sched_p = np.concatenate([np.linspace(0, p, 200), np.full(100, p)])
    sched_a = np.concatenate([np.full(200, a_lo), np.linspace(a_lo, a_hi, 100)])
    tr = qs.follow(q, sched_p, sched_a)
    assert tr.success and not tr.events
    # at the end: the oracle's first equilibrium at (p, a_hi), straight-ish, on the high root
    roots = _first_root(q, a_hi, p)
    assert abs(tr.theta_l[-1] - roots[0]) <= QS_THETA_VS_ORACLE
    assert p * math.cos(roots[0] + a_hi) > 1.0 / 3.0
    # while a monotone load at a_hi alone snaps (a_hi > alpha_max(0.3))
    tr2 = qs.follow(q, np.linspace(0, p, 300), a_hi)
    assert any(e.kind in ("snap", "ejection") for e in tr2.events)


def test_batch_equals_single():
    q, a = 0.3, math.radians(27.5)
    prm = qs.make_params(q)
    B = 5
    states = np.tile(qs.initial_state(a), (B, 1))
    singles = [qs.initial_state(a) for _ in range(B)]
    status = np.zeros(B, dtype=np.int64)
    info = np.zeros((B, qs.QS_N_INFO))
    inf1 = np.zeros(qs.QS_N_INFO)
    for step in range(1, 80):
        targets = np.array([[0.008 * step * (1 + 0.1 * b), a] for b in range(B)])
        qs.qs_step_batch(states, targets, np.tile(prm, (B, 1)), status, info)
        for b in range(B):
            s = qs.qs_step(singles[b], targets[b, 0], targets[b, 1], prm, inf1)
            assert s == status[b]
            np.testing.assert_array_equal(singles[b], states[b])


def test_bad_input():
    with pytest.raises(ValueError, match="p\\[1\\]"):
        qs.follow(0.3, [0.0, float("nan")], 0.3)
    with pytest.raises(ValueError, match="alpha"):
        qs.follow(0.3, [0.0, 0.1], 2.0)
    with pytest.raises(ValueError, match="q"):
        qs.make_params(-1.0)
    st = qs.initial_state(0.3)
    before = st.copy()
    assert qs.qs_step(st, -0.1, 0.3, qs.make_params(0.3), np.empty(4)) == qs.STATUS_INVALID_INPUT
    np.testing.assert_array_equal(st, before)


def test_the_fast_path_is_the_reference_path_to_round_off():
    """residual_fast and _tip_state (four trigonometric calls, no atan2) against the reference
    residual and the oracle's tip state on random points; qs_step(fast=True) against the
    default path along random load walks at three scenes (snaps and full insertion included):
    the same statuses and equilibria. The default path is the closed form bit for bit."""
    from tolerances import QS_FAST_RESIDUAL_REL, QS_FAST_WALK_THETA

    rng = np.random.default_rng(11)
    for _ in range(20000):
        a = rng.uniform(1e-4, 1.5)
        th = rng.uniform(0.0, math.pi - a)
        k = rng.uniform(0.5, 20.0)
        p = rng.uniform(1e-6, 2.0)
        ref = qs.residual(th, a, k, p)
        assert ref == cf.load_residual(th, a, k, p)
        assert abs(qs.residual_fast(th, a, k, p) - ref) <= QS_FAST_RESIDUAL_REL * (1 + abs(ref))
        fast_tip = np.array(qs._tip_state(th, a, k, p))
        ref_tip = np.array(cf.tip_state(th, a, k, p))
        assert np.all(np.abs(fast_tip - ref_tip) <= QS_FAST_RESIDUAL_REL * (1 + np.abs(ref_tip)))
    info = np.zeros(qs.QS_N_INFO)
    n_snaps = 0
    for q, alpha_deg in [(0.3, 20.0), (0.3, 28.0), (0.7, 6.0)]:
        a = math.radians(alpha_deg)
        prm = qs.make_params(q, 0.5)
        s_ref, s_fast = qs.initial_state(a), qs.initial_state(a)
        p = 0.0
        for _ in range(3000):
            p = float(np.clip(p + rng.uniform(-1, 1) * 0.05, 0.0, 1.02 / math.cos(a)))
            st_ref = qs.qs_step(s_ref, p, a, prm, info)
            n_snaps += st_ref == qs.STATUS_SNAPPED
            st_fast = qs.qs_step(s_fast, p, a, prm, info, True)
            assert st_fast == st_ref
            assert abs(s_fast[qs.QS_THETA] - s_ref[qs.QS_THETA]) <= QS_FAST_WALK_THETA
            assert abs(s_fast[qs.QS_L] - s_ref[qs.QS_L]) <= QS_FAST_WALK_THETA
            if st_ref not in (qs.STATUS_OK, qs.STATUS_SNAPPED):
                s_ref, s_fast, p = qs.initial_state(a), qs.initial_state(a), 0.0
    assert n_snaps > 0          # the walks crossed folds


def _fine_steps(state, p1, p2, a1, a2, prm, info, n=100):
    """The reference path from ``(p1, a1)`` to ``(p2, a2)`` in ``n`` small steps along the
    line: the continuation's answer (a fold between them shows as a snap). Returns the status
    (``SNAPPED`` if any small step snapped and none ended the run)."""
    snapped = False
    for lam in np.linspace(0.0, 1.0, n + 1)[1:]:
        st = qs.qs_step(state, p1 + lam * (p2 - p1), a1 + lam * (a2 - a1), prm, info)
        snapped |= st == qs.STATUS_SNAPPED
        if st not in (qs.STATUS_OK, qs.STATUS_SNAPPED):
            return st
    return qs.STATUS_SNAPPED if snapped else qs.STATUS_OK


def test_the_tilt_derivative_of_the_residual():
    """The identity the fast predictor uses when the tilt moves: at a fixed theta_l,
    df/dalpha = df/dtheta_l + 1/(2 sqrt(g)), g = sin(theta_l/2) sin(theta_l/2 + alpha),
    against central differences of the reference residual (1e-6 steps: 8e-9 measured)."""
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(2000):
        a = rng.uniform(0.01, 1.2)
        th = rng.uniform(0.01, math.pi - a - 0.05)
        k, p = rng.uniform(1.0, 20.0), rng.uniform(0.05, 1.5)
        f_a = (qs.residual(th, a + h, k, p) - qs.residual(th, a - h, k, p)) / (2 * h)
        f_t = (qs.residual(th + h, a, k, p) - qs.residual(th - h, a, k, p)) / (2 * h)
        g = math.sin(th / 2) * math.sin(th / 2 + a)
        assert abs(f_t + 0.5 / math.sqrt(g) - f_a) <= 1e-7 * (1 + abs(f_a))


def test_the_fast_path_follows_the_reference_path_when_the_tilt_moves():
    """Random walks in load and tilt (the Tilt task's controls: load steps up to 0.05, tilt
    steps up to 10 deg/T0 x 0.05 T0), where the fast path's predictor also uses the analytic
    df/dalpha = df/dtheta_l + 1/(2 sqrt(g)): the same statuses and equilibria as the
    reference path, across alpha_max (snaps and ejections included). Where the two differ,
    200 small steps of the reference path decide: the fast path must agree with them (one
    step of these 9000 differs: at q 0.5, 18.3 deg, p 0.282 -> 0.329, the fast path finds a
    small snap, theta_l 0.97 -> 1.19, that the small steps find too and the reference path's
    homotopy steps over; both end on the same equilibrium)."""
    from tolerances import QS_FAST_WALK_THETA

    rng = np.random.default_rng(12)
    info = np.zeros(qs.QS_N_INFO)
    n_snaps = n_decided = 0
    for q, lo, hi in [(0.3, 15.0, 30.0), (0.7, 2.0, 8.0), (0.5, 5.0, 20.0)]:
        prm = qs.make_params(q, 0.5)
        a = math.radians(0.5 * (lo + hi))
        s_ref, s_fast = qs.initial_state(a), qs.initial_state(a)
        p = 0.0
        for _ in range(3000):
            p0, a0, before = p, a, s_ref.copy()
            p = float(np.clip(p + rng.uniform(-1, 1) * 0.05, 0.0, 1.02 / math.cos(a)))
            a = float(np.clip(a + rng.uniform(-1, 1) * math.radians(0.5), math.radians(lo),
                              math.radians(hi)))
            st_ref = qs.qs_step(s_ref, p, a, prm, info)
            n_snaps += st_ref == qs.STATUS_SNAPPED
            st_fast = qs.qs_step(s_fast, p, a, prm, info, True)
            if st_fast != st_ref:
                n_decided += 1
                assert st_fast == _fine_steps(before, p0, p, a0, a, prm, info, 200)
                assert abs(before[qs.QS_THETA] - s_fast[qs.QS_THETA]) <= QS_FAST_WALK_THETA
            if st_ref in (qs.STATUS_OK, qs.STATUS_SNAPPED):
                assert abs(s_fast[qs.QS_THETA] - s_ref[qs.QS_THETA]) <= QS_FAST_WALK_THETA
                assert abs(s_fast[qs.QS_L] - s_ref[qs.QS_L]) <= QS_FAST_WALK_THETA
            else:
                s_ref, s_fast, p = qs.initial_state(a), qs.initial_state(a), 0.0
    assert n_snaps > 0 and n_decided <= 3


def test_the_first_and_second_steps_follow_the_branch():
    """The fast path's first step from the straight rod (the secant from the small-load
    estimate, not Newton) and both paths' second step (the fast one with the tangent
    predictor in theta_l; the fold check) on random scenes over the documented ranges (q,
    tilt up to 1.2 alpha_max, lhat, loads up to full insertion, second load steps up to 0.1,
    twice the env's largest at the default rate): the same status and equilibrium as 100
    small steps of the reference path.

    Without the fold check the reference path's single step misses one of these 3000 (q 0.70,
    5.65 deg, p 0.349 -> 0.440: its secant lands on a disconnected pair of roots beyond a
    fold; docs/envs.md)."""
    from dynamics.equilibrium import alpha_max
    from tolerances import QS_FAST_WALK_THETA

    rng = np.random.default_rng(23)
    info = np.zeros(qs.QS_N_INFO)
    n_secant_first = n_folds = 0
    for _ in range(3000):
        q = rng.uniform(0.02, 0.98)
        a = rng.uniform(qs.ALPHA_MIN, min(1.2 * alpha_max(q).alpha_max, 1.5))
        prm = qs.make_params(q, rng.uniform(0.0, 2.0))
        p_full = 1.0 / math.cos(a)
        p1 = rng.uniform(0.0, 1.0) ** 2 * p_full
        p2 = float(np.clip(p1 + rng.uniform(-0.1, 0.1), 0.0, p_full))
        n_secant_first += 0.5 * prm[0] * p1 * math.sin(a) < 0.2
        ref, fast = qs.initial_state(a), qs.initial_state(a)
        st_ref = qs.qs_step(ref, p1, a, prm, info)
        st_fast = qs.qs_step(fast, p1, a, prm, info, True)
        assert st_fast == st_ref, (q, a, p1)
        if st_ref not in (qs.STATUS_OK, qs.STATUS_SNAPPED):
            continue   # ejected or fully inserted: where it happened is not a state to compare
        assert abs(fast[qs.QS_THETA] - ref[qs.QS_THETA]) <= QS_FAST_WALK_THETA
        single = ref.copy()
        st_single = qs.qs_step(single, p2, a, prm, info)
        st_ref = _fine_steps(ref, p1, p2, a, a, prm, info)
        n_folds += st_ref == qs.STATUS_SNAPPED
        st_fast = qs.qs_step(fast, p2, a, prm, info, True)
        assert st_fast == st_ref and st_single == st_ref, (q, a, p1, p2)
        if st_ref in (qs.STATUS_OK, qs.STATUS_SNAPPED):
            assert abs(fast[qs.QS_THETA] - ref[qs.QS_THETA]) <= QS_FAST_WALK_THETA
            assert abs(single[qs.QS_THETA] - ref[qs.QS_THETA]) <= QS_FAST_WALK_THETA
    assert n_secant_first > 500 and n_folds >= 5   # both cases were met often enough
