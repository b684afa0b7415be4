"""Error-controlled env integrator (issue 11): order, tolerance proportionality on the scene
kinds, batch = single, determinism, power balance, the converged route, the CLI fields."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from benchmarks.error_proportionality import ALPHA_MAX_03, SCENES
from benchmarks.error_proportionality import position_gap as _gap
from benchmarks.error_proportionality import rollout_positions as _rollout
from dynamics import integrators as ig
from dynamics import model as m
from dynamics import simulation as sim
from tests.tolerances import (ERRCTL_CONVERGED_VS_IVP, ERRCTL_ENERGY_SPREAD,
                              ERRCTL_ORDER_RATIO_HIGH,
                              ERRCTL_ORDER_RATIO_LOW, ERRCTL_POWER_BALANCE,
                              ERRCTL_PROPORTIONALITY, ERRCTL_REFERENCE_SELF)

A20 = math.radians(20.0)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCENES))
def test_error_is_proportional_to_tol_on_each_scene_kind(name):
    """At tol = 1e-2, 1e-3, 1e-4 the exit and tip errors (N = 4, against the same model at
    tol = 1e-9, itself checked against 1e-10 on the step load) are at most 3 tol."""
    q, a, lh, c, p, T = SCENES[name]
    prm = m.make_params(q, lh, c)
    alpha = np.full(p.size, a)
    ref, s_ref, _ = _rollout(4, prm, p, alpha, 0.05, T, time_tol=1e-9)
    if name == "ejecting":
        assert s_ref == ig.STATUS_EJECTED
    for tol in (1e-2, 1e-3, 1e-4):
        pos, s, _ = _rollout(4, prm, p, alpha, 0.05, T, time_tol=tol)
        assert s == s_ref
        err = _gap(pos, ref, event=s_ref != 0)
        assert err <= ERRCTL_PROPORTIONALITY * tol, (name, tol, err)


def test_the_temporal_reference_is_converged():
    q, a, lh, c, p, T = SCENES["step_at_rest"]
    prm = m.make_params(q, lh, c)
    alpha = np.full(p.size, a)
    r9, _, _ = _rollout(4, prm, p[:21], alpha[:21], 0.05, 1.0, time_tol=1e-9)
    r10, _, _ = _rollout(4, prm, p[:21], alpha[:21], 0.05, 1.0, time_tol=1e-10)
    assert _gap(r9, r10) <= ERRCTL_REFERENCE_SELF


def _order_errors(coef_dt=(0.004, 0.002, 0.001, 0.0005)):
    """Fixed substeps h = dt (one per env step), N = 2, a free vibration about the static
    state at p = 0.3 (every mode resolved: h omega_max <= 0.16), at t = 1 T0 against h/16.
    Steps this small make the fourth-order error small enough that a broken order condition
    shows (A_12 of the Gauss tableau changed by 1e-4 gives the ratios 15.9, 4.4, 1.24; the
    true method 15.95, 15.99, 16.00)."""
    N = 2
    mod = m.make_model(N)
    prm = m.make_params(0.3, 0.5, 0.0)
    eq = m.solve_static(mod, prm, 0.3, A20)
    y0 = eq.state.copy()
    y0[1] += 0.05
    y0[2] -= 0.02
    finals = {}
    for dt in coef_dt + (coef_dt[-1] / 16,):
        model = m.make_model(N, substep_scale=100.0, newton_tol=1e-14, max_newton=50)
        st = y0.copy()
        work = m.make_work(model)
        K = int(round(1.0 / dt))
        for _ in range(K):
            assert ig.step_rod(st, 0.3, 0.3, A20, A20, prm, dt, model, work) == 0
        finals[dt] = st.copy()
    ref = finals[coef_dt[-1] / 16]
    return [np.abs(finals[dt][:N + 1] - ref[:N + 1]).max() for dt in coef_dt]


def test_gauss_integrator_is_fourth_order():
    """Halving the step divides the position error by ~16 (three halvings measured)."""
    e = _order_errors()
    for a, b in zip(e[:-1], e[1:]):
        assert ERRCTL_ORDER_RATIO_LOW <= a / b <= ERRCTL_ORDER_RATIO_HIGH, e


def test_batch_equals_single_and_is_deterministic():
    """The error-controlled kernel gives bit-identical results for one rod and in a batch,
    and the same substeps on a repeated call from the same state (no hidden memory)."""
    N = 4
    mod = m.make_model(N, time_tol=1e-3)
    B = 3
    prms = np.array([m.make_params(0.3, 0.5, 0.0), m.make_params(0.5, 0.05, 0.5),
                     m.make_params(0.3, 2.0, 0.05)])
    states = np.zeros((B, m.state_size(N)))
    controls = np.array([[0.3, 0.3, A20, A20], [0.2, 0.4, 0.1, 0.2], [0.9, 0.9, 0.4, 0.4]])
    single = states.copy()
    wb = m.make_work(mod, B)
    ws = m.make_work(mod)
    out = np.zeros(B, dtype=np.int64)
    for _ in range(10):
        ig.step_batch(states, controls, prms, 0.05, out, mod, wb)
        for b in range(B):
            ig.step_rod(single[b], *controls[b], prms[b], 0.05, mod, ws)
    assert np.array_equal(states, single)
    s1 = single[0].copy()
    s2 = single[0].copy()
    ig.step_rod(s1, 0.3, 0.3, A20, A20, prms[0], 0.05, mod, ws)
    n1 = ws[ig.INFO_SUBSTEPS]
    ig.step_rod(s2, 0.3, 0.3, A20, A20, prms[0], 0.05, mod, m.make_work(mod))
    assert np.array_equal(s1, s2) and n1 == ws[ig.INFO_SUBSTEPS]


@pytest.mark.parametrize("damping, turning", [(0.0, False), (0.05, True)])
def test_energy_drift_is_the_power_balance(damping, turning):
    """After a ramp (and with damping and a turning load) E(t) - E(0) - W(t), with W on the
    integrator's substeps, stays at the integrator's error: <= 1e-5 of max |E|."""
    alpha = (lambda t: 0.2 + 0.1 * min(t / 2.0, 1.0)) if turning else A20
    r = sim.simulate(0.3, alpha, 0.5, damping, p=sim.ramp(0.6, 2.0), t_end=3.0, n_modes=4)
    assert r.status == 0 and r.tol == sim.DEFAULT_TOL
    assert r.energy_drift <= ERRCTL_POWER_BALANCE


def test_converged_route_matches_solve_ivp_on_a_short_window():
    """method="converged" (Gauss, tol 1e-7) against DOP853 (rtol 1e-11) on 0.5 T0 of a step
    load, N = 6 (the check of the reference route on a short window)."""
    kw = dict(p=0.3, t_end=0.5, n_modes=6)
    a = sim.simulate(0.3, A20, 0.5, 0.0, method="converged", **kw)
    b = sim.simulate(0.3, A20, 0.5, 0.0, method="reference", **kw)
    for name in ("l_in", "u1", "u2"):
        assert np.abs(getattr(a, name) - getattr(b, name)).max() <= ERRCTL_CONVERGED_VS_IVP


def test_simulate_defaults_choose_n_and_report_estimates():
    r = sim.simulate(0.3, A20, 0.5, 0.05, p=sim.ramp(0.5, 1.0), t_end=1.5)
    assert r.tol == 1e-3 and r.modes_tried[0] == sim.MODES_START
    assert r.n_modes == r.modes_tried[-1]
    assert r.n_modes < sim.MODES_MAX and r.modal_check_met   # the budget was met
    # the global time check (at the first N): one run at tol / 10 was enough here
    assert r.time_check_met and r.time_tol_used == r.tol
    assert 0.0 <= r.time_error_check <= sim.TIME_SHARE * r.tol
    assert r.modal_error_estimate <= max(sim.MODAL_SHARE * r.tol, r.tol - r.time_error_check)
    assert 0.0 <= r.time_error_estimate < r.tol
    fixed = sim.simulate(0.3, A20, 0.5, 0.05, p=sim.ramp(0.5, 1.0), t_end=1.5,
                         settings={"substep_scale": 0.3})
    assert fixed.tol is None and fixed.n_modes == sim.DEFAULT_MODES_ENV
    with pytest.raises(ValueError, match="tol"):
        sim.simulate(0.3, A20, p=0.3, t_end=1.0, tol=0.5)
    with pytest.raises(ValueError, match="rtol/atol"):
        sim.simulate(0.3, A20, p=0.3, t_end=1.0, tol=1e-3, method="reference")
    with pytest.raises(ValueError, match="time_tol"):
        m.make_model(4, time_tol=1e-13)


def test_a_modal_estimate_left_above_its_budget_is_flagged(tmp_path, capsys):
    # undamped, lhat 2, loaded to 0.95 in 0.5 T0: the rod swings past 2 rad at the tip and the
    # gap of N = 12 to N = 10 stays above the budget, so the selection stops at MODES_MAX
    # (its run is 8e-4 lbar off N = 16-20 at tol 1e-5: the estimate is of N = 10's error)
    r = sim.simulate(0.5, math.radians(10), 2.0, 0.0, p=sim.ramp(0.95, 0.5), t_end=5.0)
    assert r.n_modes == sim.MODES_MAX and r.time_check_met and not r.modal_check_met
    assert r.modal_error_estimate > max(sim.MODAL_SHARE * r.tol, r.tol - r.time_error_check)
    from rodsleeve_cli import main

    args = ["simulate", "--q", "0.5", "--alpha-deg", "10", "--lhat", "2", "--p-final", "0.95",
            "--ramp-time", "0.5", "--t-end", "5", "--out", str(tmp_path / "s.csv")]
    assert main(args + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["modal_check_met"] is False
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "warning: the modal estimate" in err and "--modes above 12" in err


def test_cli_tol_and_json_fields(tmp_path, capsys):
    from rodsleeve_cli import main

    out = tmp_path / "t.csv"
    rc = main(["simulate", "--q", "0.3", "--alpha-deg", "20", "--p-final", "0.3",
               "--ramp-time", "1", "--t-end", "1", "--tol", "1e-2", "--modes", "4",
               "--out", str(out), "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["tol"] == 1e-2 and d["modes"] == 4 and d["substeps"] >= d["steps"]
    for key in ("time_error_estimate", "time_error_check", "time_tol_used", "time_check_met",
                "max_substeps_per_step", "rejected_pairs"):
        assert key in d
    assert d["time_error_check"] is None and d["time_tol_used"] == 1e-2   # N given: no check
    # the default path (no --modes): the global time check's fields, and one text line
    rc = main(["simulate", "--q", "0.3", "--alpha-deg", "20", "--p-final", "0.3",
               "--ramp-time", "1", "--t-end", "1", "--out", str(out), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["time_check_met"] is True and d["time_tol_used"] <= d["tol"]
    assert 0.0 <= d["time_error_check"] <= sim.TIME_SHARE * d["tol"]
    rc = main(["simulate", "--q", "0.3", "--alpha-deg", "20", "--p-final", "0.3",
               "--ramp-time", "1", "--t-end", "1", "--out", str(out)])
    assert rc == 0 and "error estimates [lbar]: modes" in capsys.readouterr().out
    rc = main(["simulate", "--q", "0.3", "--alpha-deg", "20", "--p-final", "0.3",
               "--ramp-time", "1", "--t-end", "1", "--tol", "1e-2", "--substep-scale", "0.3",
               "--out", str(out)])
    assert rc == 2


# a fast ramp (rate 0.32 / T0) to p = 0.752, then held: the rod goes deep (L = 0.29) and snaps
# back out (unstable motion: errors made early grow ~e^(1.9 t)); found by a fresh-scene audit
SNAP = (0.744, math.radians(3.4816), 1.1276, 0.05, 0.7524, 0.7524 / 0.3215, 5.35)

# scene kinds for simulate at its defaults (tol 1e-3, N chosen), against method="converged"
DEFAULT_SCENES = {
    "step_at_rest": (0.3, A20, 0.5, 0.0, 0.3, 0.0, 1.0),
    "step_heavy_damping_lhat0.05": (0.5, math.radians(10.0), 0.05, 0.5, 0.3, 0.0, 1.0),
    "ramp_to_0.98_insertion_then_ring": (0.3, A20, 0.5, 0.0, 0.98 / math.cos(A20), 2.0, 3.0),
    "ramp_0.98_alpha_max_lhat2": (0.3, 0.98 * ALPHA_MAX_03, 2.0, 0.0, 0.9, 2.0, 3.0),
    "snap_after_fast_ramp": SNAP,
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(DEFAULT_SCENES))
def test_defaults_are_within_tol_of_the_converged_route(name):
    """No accuracy flag: exit and tip within 1e-3 lbar of method="converged" (N = 12, tol
    1e-7; that route is checked against solve_ivp above)."""
    q, a, lh, c, pf, tr, T = DEFAULT_SCENES[name]
    kw = dict(p=sim.ramp(pf, tr), t_end=T)
    ref = sim.simulate(q, a, lh, c, method="converged", **kw)
    res = sim.simulate(q, a, lh, c, **kw)
    assert res.status == ref.status
    k = min(res.t.size, ref.t.size) - (1 if ref.status else 0)
    err = max(np.abs(res.l_in[:k] - ref.l_in[:k]).max(),
              np.hypot(res.u1[:k] - ref.u1[:k], res.u2[:k] - ref.u2[:k]).max())
    assert err <= sim.DEFAULT_TOL, (name, err)


@pytest.mark.slow
def test_energy_is_conserved_over_200_periods_deep_in_the_sleeve_at_the_defaults():
    """Undamped, constant load after a 3 T0 ramp (q 0.3, alpha 10 deg, p 0.9: the outside
    part down to L = 0.21), 200 T0 at the defaults: total energy spread <= 1e-4 of the peak
    kinetic energy (measured 3.6e-5; 5.9e-3 without the energy criterion)."""
    r = sim.simulate(0.3, math.radians(10.0), 0.5, 0.0, p=sim.ramp(0.9, 3.0), t_end=203.0)
    assert r.status == 0
    hold = r.t >= 3.0
    E = (r.kinetic + r.potential)[hold]
    assert (1.0 - r.l_in).min() < 0.25          # deep in the sleeve
    assert (E.max() - E.min()) <= ERRCTL_ENERGY_SPREAD * r.kinetic[hold].max()


@pytest.mark.slow
def test_the_global_time_check_holds_the_tolerance_where_errors_grow():
    """On the snap-through scene the local control alone ends 6.4x over tol (N = 8, tol
    1e-3: 6.4e-3 lbar; 5.7x with the modal selection before the check): errors made before
    the snap are amplified, and the sum of the local estimates sees 1/100 of it. The default
    path's check (N = 4, tol against tol / 4) tightens the time tolerance until the two agree
    within TIME_SHARE tol; then each of tol = 1e-2, 1e-3, 1e-4 is met within 3 tol, and the
    reported estimates understate the error by at most that factor (measured: 2.4x at 1e-2,
    over it at 1e-3 and 1e-4)."""
    q, a, lh, c, pf, tr, T = SNAP
    kw = dict(p=sim.ramp(pf, tr), t_end=T)
    ref = sim.simulate(q, a, lh, c, method="converged", **kw)
    local = sim.simulate(q, a, lh, c, tol=1e-3, n_modes=8, **kw)
    assert sim.position_gap(local, ref) > ERRCTL_PROPORTIONALITY * 1e-3      # the defect
    assert local.time_error_estimate < 1e-4      # the sum of local estimates does not see it
    for tol in (1e-2, 1e-3, 1e-4):
        res = sim.simulate(q, a, lh, c, tol=tol, **kw)
        err = sim.position_gap(res, ref)
        assert res.status == ref.status and res.time_check_met
        assert err <= ERRCTL_PROPORTIONALITY * tol, (tol, err)
        assert res.time_tol_used < tol           # the check tightened it
        assert ERRCTL_PROPORTIONALITY * (res.time_error_check + res.modal_error_estimate) >= err


def test_fresh_scene_audit_draws_reproducible_scenes_and_checks_one():
    """benchmarks/fresh_scenes.py: the same seed draws the same scenes, an unknown kind is a
    ValueError naming it, and one drawn scene (a ramp at 0.98 alpha_max, 0.3 s) is within tol
    of the converged route at the defaults, with the same status."""
    from benchmarks.fresh_scenes import KINDS, audit_scene, draw_scene

    for kind in KINDS:
        assert draw_scene(kind, np.random.default_rng(7)) == draw_scene(kind,
                                                                         np.random.default_rng(7))
    with pytest.raises(ValueError, match="kind"):
        draw_scene("sideways", np.random.default_rng(7))
    row = audit_scene(draw_scene("amax", np.random.default_rng(3)))
    assert row["status"] == row["status_converged"]
    assert row["error"] <= sim.DEFAULT_TOL and row["time_check_met"]
    assert row["time_error_check"] <= sim.TIME_SHARE * sim.DEFAULT_TOL


# A state met by a random-action fuzz of the adaptive Restabilize vector env (q 0.95, lhat 4,
# undamped, N = 6, time_tol 1e-3): 1.8 % of the rod outside, modal velocities ~5e4. At
# max_substeps 19000 a pair reaches the floor H_min = 2 dt / max_substeps with H = remaining
# / npairs one ulp above it; before 2026-12-18 it was rejected and retried with the same
# npairs for ever (a hang of `env.step`). Run in a child process so that a regression fails
# on the timeout instead of hanging the suite.
_FLOOR_STATE = [0.9822482153987341, 0.07187808534922778, 0.47637939506777294,
                -0.4356246724931747, 0.15899253604082744, -0.1728433102949563,
                -0.0431436605668601, -5.248925408203214, 27476.614258575548,
                -12041.072079885136, -55911.90080667853, 54291.499133147154,
                20633.403108845676, -27099.35661579646]
_FLOOR_SCRIPT = """
import json, sys
import numpy as np
from dynamics import integrators as ig
from dynamics import model as m
state, max_sub = np.array(json.loads(sys.argv[1])), int(sys.argv[2])
model = m.make_model(6, time_tol=1e-3, max_substeps=max_sub)
work = m.make_work(model)
dt = 0.014519264081771642
status = ig.step_rod(state, 0.5774167756792613, 0.5975728370578541, 0.003849646670565768,
                     0.003849646670565768, np.array([15.822209555496375, 4.0, 0.0]), dt, model,
                     work)
print(json.dumps({"status": int(status), "t": work[ig.INFO_TIME] / dt,
                  "substeps": work[ig.INFO_SUBSTEPS], "rejected": work[ig.INFO_HALVINGS]}))
"""


@pytest.mark.parametrize("max_substeps", [19000, 20000])
def test_a_pair_at_the_substep_floor_ends_the_step(max_substeps):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _FLOOR_SCRIPT, json.dumps(_FLOOR_STATE),
                           str(max_substeps)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["status"] == ig.STATUS_OK and out["t"] == 1.0
    # thousands of substeps (the stiff state), a bounded number of rejected pairs
    assert 1000 < out["substeps"] <= max_substeps and out["rejected"] < out["substeps"]
