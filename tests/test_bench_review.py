"""The benchmark surface after an outside review (ten defects): ``--out`` with ``~``, the
output paths checked before any measurement and a failed write rolled back, cost on a common
basis of 0.05 T0, the flops of the error-controlled kernel, interleaved timing windows, the
module names in the docs, strict JSON from every ``python -m benchmarks.*`` main, the entry
points' argument checks, the threading paragraph's sampling interval, and the tip error as a
distance. No assertion on measured times (the machine is shared)."""

import argparse
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import types

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _strict(text):
    def bad(tok):
        raise ValueError(f"not JSON: {tok}")

    return json.loads(text, parse_constant=bad)


FAKE_ORACLE = {
    "rows": [
        {"name": "loading path, 1000 points, no stability", "seconds": 0.0015,
         "target_s": 0.005, "scene": "q = 0.3, alpha = 20 deg"},
    ],
    "stability": {"three_lowest_us": 274.0, "lowest_us": 55.0, "is_stable_us": 28.0,
                  "spectral_us": 34847.0},
    "openblas_num_threads": "1",
}


def _args(**kw):
    a = dict(json=False, quick=True, only=["oracle"], out=None, write_docs=False)
    a.update(kw)
    return argparse.Namespace(**a)


@pytest.fixture
def fake_oracle(monkeypatch):
    """The oracle section replaced by canned figures; the list records each measurement."""
    from benchmarks import cli

    calls = []

    def fake(quick, say):
        calls.append(quick)
        return json.loads(json.dumps(FAKE_ORACLE))

    monkeypatch.setattr(cli, "_section_oracle", fake)
    return calls


def _fake_res():
    from benchmarks.speed_error import machine_info
    from benchmarks.targets import targets_table

    mi = machine_info()
    res = {"quick": True, "sections": ["oracle"], "command": "rodsleeve bench --quick",
           "machine_start": mi, "machine_end": mi, "wall_s": 1.0, "peak_rss_mb": 100.0,
           "oracle": json.loads(json.dumps(FAKE_ORACLE))}
    res["targets"] = targets_table(res)
    return res


# ============================================================ 1. --out with ~
def test_out_with_tilde_writes_into_the_checked_folder(tmp_path, monkeypatch, fake_oracle):
    from benchmarks.cli import run_bench

    home = tmp_path / "home"
    home.mkdir()
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(cwd)
    assert run_bench(_args(out="~/rs_x")) == 0
    out = home / "rs_x"
    assert (out / "bench.json").is_file() and (out / "benchmarks.md").is_file()
    assert (out / "figures").is_dir()
    _strict((out / "bench.json").read_text())
    assert not (cwd / "~").exists() and os.listdir(cwd) == []


# ============================================================ 2. outputs checked, rolled back
@pytest.mark.parametrize(
    "bad, kind",
    [("figures", "file"), ("bench.json", "dir"), ("benchmarks.md", "dir"),
     ("model_errors.json", "dir"), ("figures/bench_rates.png", "dir")],
)
def test_output_paths_of_the_wrong_kind_fail_before_any_measurement(tmp_path, fake_oracle,
                                                                    bad, kind):
    from benchmarks.cli import run_bench

    d = tmp_path / "d"
    p = d / bad
    p.parent.mkdir(parents=True)
    if kind == "file":
        p.write_text("")
    else:
        p.mkdir()
    before = sorted(str(x.relative_to(d)) for x in d.rglob("*"))
    with pytest.raises(ValueError) as exc:
        run_bench(_args(out=str(d)))
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("--out = ") and str(p) in msg
    assert "allowed" in msg
    assert fake_oracle == []  # nothing measured
    assert sorted(str(x.relative_to(d)) for x in d.rglob("*")) == before


def test_command_line_names_out_and_the_path_in_one_line(tmp_path):
    d = tmp_path / "d1"
    d.mkdir()
    (d / "figures").write_text("")
    proc = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "bench", "--only", "oracle", "--out", str(d)],
        capture_output=True, text=True, timeout=300, check=False, cwd=ROOT,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rodsleeve bench: --out = ")
    assert str(d / "figures") in lines[0]
    assert "[oracle]" not in proc.stderr  # no section started


def test_failed_commit_rolls_back_and_leaves_no_temporary_file(tmp_path):
    from dynamics.cli_io import OutputSet

    d = tmp_path
    old = d / "old.txt"
    old.write_text("old")
    (d / "blocker").mkdir()  # a folder where a file is to go: its rename fails
    with pytest.raises(OSError):
        with OutputSet() as outs:
            sub = outs.folder(d / "new_folder")
            outs.temp(old).write_text("new")
            outs.temp(sub / "b.txt").write_text("b")
            outs.temp(d / "blocker").write_text("x")
            sc = outs.scratch(pathlib.Path(tempfile.mkdtemp(prefix=".scratch.", dir=d)))
            (sc / "f").write_text("")
    assert old.read_text() == "old"  # the renamed file has its old content again
    assert sorted(os.listdir(d)) == ["blocker", "old.txt"]  # no temp, scratch, new folder
    assert os.listdir(d / "blocker") == []


def test_commit_success_replaces_and_drops_backups(tmp_path):
    from dynamics.cli_io import OutputSet

    a = tmp_path / "a.txt"
    a.write_text("old")
    with OutputSet() as outs:
        outs.temp(a).write_text("new")
        outs.temp(tmp_path / "b.txt").write_text("b")
    assert a.read_text() == "new" and (tmp_path / "b.txt").read_text() == "b"
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt"]


def test_a_write_that_fails_leaves_the_out_folder_as_it_was(tmp_path):
    """write_outputs past the up-front check (a folder appears at bench.json meanwhile): no
    benchmarks.md renamed into place, no temporary file, no scratch folder of figures."""
    from benchmarks.report import write_outputs

    d = tmp_path / "d2"
    (d / "bench.json").mkdir(parents=True)
    with pytest.raises(OSError):
        write_outputs(_fake_res(), d, False)
    assert sorted(str(x.relative_to(d)) for x in d.rglob("*")) == ["bench.json"]


# ============================================================ 3. cost per 0.05 T0
def test_figure_cost_is_per_005_t0_of_simulated_time():
    from benchmarks.common import us_per_005_t0
    from benchmarks.report import figure_cost

    # the review's slow_ramp rows: us/step 4.87 at dt 0.05, 7.07 at 0.1, 7.79 at 0.025
    rows = [dict(model="modal", us_per_step=u, dt=dt, wall_s=0.0)
            for u, dt in ((4.87, 0.05), (7.07, 0.1), (7.79, 0.025))]
    got = [figure_cost(r, 400) for r in rows]
    assert got == pytest.approx([4.87, 3.535, 15.58])
    assert got[1] < got[0]  # dt = 0.1 is cheaper per unit of simulated time
    assert us_per_005_t0(7.07, 0.1) == pytest.approx(3.535)
    ivp = dict(model="solve_ivp", us_per_step=1.0, dt=0.05, wall_s=0.5)
    assert figure_cost(ivp, 400) == pytest.approx(0.5e6 / 400)


@pytest.fixture(scope="module")
def speed_error_json():
    """``python -m benchmarks.speed_error --quick --json --scenes ejecting`` (about 10 s)."""
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks.speed_error", "--quick", "--json", "--scenes",
         "ejecting"],
        capture_output=True, text=True, timeout=600, check=False, cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


@pytest.mark.slow
def test_speed_error_json_is_strict_and_rows_carry_the_common_cost(speed_error_json):
    se = _strict(speed_error_json)  # 7: no NaN token
    rows = [r for r in se["rows"] if r["model"] in ("modal", "quasistatic")]
    assert {r["dt"] for r in rows} >= {0.025, 0.05, 0.1}
    for r in rows:
        assert r["us_per_005_T0"] == pytest.approx(r["us_per_step"] * 0.05 / r["dt"])
    assert any(r["rtol"] is None for r in se["rows"])  # the modal rows' NaN became null


@pytest.mark.slow
def test_scene_tables_label_both_costs(speed_error_json):
    from benchmarks.common import us_per_005_t0
    from benchmarks.page import markdown
    from benchmarks.page_speed import scenes_section

    se = _strict(speed_error_json)
    L = []
    scenes_section({"speed_error": se}, {}, L)
    text = "\n".join(L)
    assert "| us/step | us/0.05 T0 |" in text
    assert "each of the row's own env step `dt`" in text
    r = next(x for x in se["rows"] if x["dt"] == 0.1)
    line = next(x for x in L if x.startswith(f"| {r['label']} |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[6] == f"{r['us_per_step']:,.1f}"
    assert cells[7] == f"{us_per_005_t0(r['us_per_step'], r['dt']):,.1f}"
    page = markdown(_fake_res(), {})
    assert "*cost* is microseconds of the compiled loop for one rod per 0.05 T0 of simulated" \
        " time" in page
    assert "per env step of 0.05 T0" not in page


# ============================================================ 4. flops of the kernels
def test_flops_terms_against_a_hand_count():
    from benchmarks import flops as F

    assert F.TRANSCENDENTAL == 15
    N, G = 2, 3  # n = 3
    assert F.residual_flops(N, G) == 526
    assert F.mass_and_stiffness_flops(N, G) == 396
    assert F.newton_matrix_flops(N) == pytest.approx(360)  # 24 * 9 + (2/3) 6^3
    assert F.jacobian_flops(N, G) == pytest.approx(756)
    assert F.jacobian_flops(N, G, controlled=True) == pytest.approx(1116)  # two matrices
    assert F.sweep_flops(N, G) == 1166
    # _total_energy: 8 G^2 + G (4N + 23) + 2N + 23 + 2 (G + 1) 15 = 72 + 93 + 4 + 23 + 120
    assert F.energy_flops(N, G) == 312
    assert F.pair_flops(N, G) == 2 * 312 + 36 * 3 + 20 + 3 * 15
    ctl = F.step_flops(N, G, newton=4, jacobians=1, substeps=2, rejected=1, controlled=True)
    fix = F.step_flops(N, G, newton=4, jacobians=1, substeps=2, rejected=1, controlled=False)
    # error control: two tried pairs (one accepted, one rejected), energies twice each
    assert ctl["pair_energies"] == 2 * 2 * 312
    assert ctl["newton_matrices"] == pytest.approx(720)
    assert ctl["total"] == pytest.approx(4664 + 396 + 720 + 1248 + 346 + 526)
    assert "pair_energies" not in fix and fix["substep_points"] == 2 * 12 * 3
    assert fix["total"] == pytest.approx(4664 + 396 + 360 + 72 + 526)


def test_flops_count_follows_the_envs_time_tol(monkeypatch):
    """``count`` picks the kernel from the env model's settings (SET_TIME_TOL) and reads the
    rejected pairs (INFO_HALVINGS); a fake vector env gives fixed counters."""
    import gymnasium

    from benchmarks import flops as F
    from dynamics import integrators as integ
    from dynamics.model import SET_TIME_TOL, make_model

    made = []

    def fake_make_vec(env_id, num_envs, vectorization_mode, model, time_tol=1e-3):
        mod = make_model(3, time_tol=time_tol)
        work = np.zeros((num_envs, 16))
        work[:, integ.INFO_NEWTON] = 6.0
        work[:, integ.INFO_JACOBIANS] = 2.0
        work[:, integ.INFO_SUBSTEPS] = 4.0
        work[:, integ.INFO_HALVINGS] = 1.0
        u = types.SimpleNamespace(_margs=(mod.xi, mod.weights, mod.integ, mod.phi,
                                          mod.dphi_exit, mod.phi_tip, mod.settings),
                                  _work=work)
        made.append(float(mod.settings[SET_TIME_TOL]))
        return types.SimpleNamespace(
            unwrapped=u, reset=lambda seed=None: None, close=lambda: None,
            step=lambda a: (None, None, None, None, {"dynamic_active": np.ones(num_envs)}))

    monkeypatch.setattr(gymnasium, "make_vec", fake_make_vec)
    on = F.count("modal", n_steps=2, B=3)
    off = F.count("modal", n_steps=2, B=3, time_tol=0.0)
    assert made == [1e-3, 0.0]
    N, G = on["N"], on["G"]
    assert on["kernel"] == "error-controlled" and off["kernel"] == "fixed substeps"
    assert on["rejected_per_step"] == 1.0
    want_on = F.step_flops(N, G, 6.0, 2.0, 4.0, 1.0, controlled=True)["total"]
    want_off = F.step_flops(N, G, 6.0, 2.0, 4.0, 1.0, controlled=False)["total"]
    assert on["flops"] == pytest.approx(want_on) and off["flops"] == pytest.approx(want_off)
    # the difference is the kernels': a second Newton matrix per Jacobian, the pairs' work
    diff = 2.0 * F.newton_matrix_flops(N) + 3.0 * F.pair_flops(N, G) - 4.0 * 12 * (N + 1)
    assert on["flops"] - off["flops"] == pytest.approx(diff)
    assert sum(on["components"].values()) == pytest.approx(on["flops"])


# ============================================================ 5. timing windows, interleaved
def test_interleaved_best_survives_a_disturbance_of_a_few_ms():
    """A fake clock: three configurations of 50, 40 and 70 us per rollout, windows of 3 ms,
    and a disturbance (+60 %) over the first round's first two windows and a part of the
    third, which in one window per configuration would make the 40 us one look dearer than
    the 50 us one: the best of the interleaved rounds keeps the true values and order, and
    each window is at least ``window_s`` long."""
    from benchmarks.model import interleaved_best

    clock = [0.0]
    costs = [50e-6, 40e-6, 70e-6]
    disturbed = []

    def make(c):
        def run():
            t = clock[0]
            extra = 0.6 * c if any(a <= t < b for a, b in disturbed) else 0.0
            clock[0] += c + extra

        return run

    runs = [make(c) for c in costs]
    window = 0.003
    # calibration takes ~ window / 4 per configuration; disturb the first round's first two
    t_cal = sum(0.25 * window + c for c in costs)
    disturbed.append((t_cal, t_cal + 2.2 * window))
    best, counts = interleaved_best(runs, rounds=3, window_s=window, clock=lambda: clock[0])
    assert best == pytest.approx(costs, rel=1e-9)
    assert min(range(3), key=lambda i: best[i]) == 1
    assert all(n * c >= window * (1 - 1e-9) for n, c in zip(counts, costs))


def test_model_tables_time_in_long_interleaved_windows(monkeypatch):
    from benchmarks import model as bm

    assert bm.TIMING_WINDOW_S >= 0.02 and bm.TIMING_ROUNDS >= 3
    seen = {}
    real = bm.interleaved_best

    def spy(runs, rounds=bm.TIMING_ROUNDS, window_s=bm.TIMING_WINDOW_S, clock=None):
        seen.setdefault("calls", []).append((len(runs), rounds, window_s))
        return real(runs, rounds=rounds, window_s=0.001)

    monkeypatch.setattr(bm, "interleaved_best", spy)
    ctl = bm.standard_controls()
    tips, _ = bm._prepared_run(3, ctl)(want_tips=True)
    rows = bm.bench_single_many(tips, (3, 4), rounds=2)
    assert seen["calls"] == [(2, 2, bm.TIMING_WINDOW_S)]  # both N in one interleaved timing
    assert [r["n_modes"] for r in rows] == [3, 4] and rows[0]["tip_error"] == 0.0


# ============================================================ 6. module names in the docs
def test_docs_name_only_existing_project_modules():
    import importlib.util

    texts = {f.name: f.read_text() for f in [*(ROOT / "docs").glob("*.md"), ROOT / "README.md"]}
    missing = []
    for name, text in texts.items():
        for mod in set(re.findall(r"python -m ([A-Za-z_][\w.]*)", text)):
            if mod.split(".")[0] not in ("benchmarks", "dynamics", "envs", "training"):
                continue
            try:
                ok = importlib.util.find_spec(mod) is not None
            except ModuleNotFoundError:
                ok = False
            if not ok:
                missing.append((name, mod))
    assert missing == []
    assert "bench_model" not in texts["dynamics.md"] and "bench_envs" not in texts["envs.md"]


# ============================================================ 7. strict JSON of every main
_NASTY = {"nan": math.nan, "inf": np.float64(np.inf), "arr": np.arange(2), "n": np.int64(3)}


@pytest.mark.parametrize(
    "module, patch, argv",
    [
        ("speed_error", "run_all", ["--json"]),
        ("model", "run_all", ["--json"]),
        ("peers", "run_all", ["--json"]),
        ("env_speed", "bench", ["--json"]),
        ("env_batch", "bench", ["--json"]),
        ("env_batch", "overhead_table", ["--json", "--overhead"]),
        ("qs_step", "measure", ["--json", "--calls", "10"]),
    ],
)
def test_every_json_main_prints_strict_json(monkeypatch, capsys, module, patch, argv):
    import importlib

    mod = importlib.import_module(f"benchmarks.{module}")
    monkeypatch.setattr(mod, patch, lambda *a, **k: dict(_NASTY))
    assert mod.main(argv) == 0
    got = _strict(capsys.readouterr().out)
    assert got == {"nan": None, "inf": None, "arr": [0, 1], "n": 3}


def test_fresh_scenes_json_file_is_strict(monkeypatch, tmp_path, capsys):
    from benchmarks import fresh_scenes

    def audit(sc):
        return dict(sc, error=1e-4, status=0, status_converged=0, n_modes=3,
                    time_tol_used=1e-3, time_error_check=math.nan, time_check_met=False,
                    modal_error_estimate=math.nan, min_outside=0.5, default_s=0.1,
                    converged_s=1.0)

    monkeypatch.setattr(fresh_scenes, "audit_scene", audit)
    out = tmp_path / "rows.json"
    fresh_scenes.main(["--per-kind", "1", "--kinds", "step", "--json", str(out)])
    rows = _strict(out.read_text())
    assert rows[0]["time_error_check"] is None and rows[0]["kind"] == "step"


# ============================================================ 8. argument checks
@pytest.mark.parametrize(
    "module, argv, words",
    [
        ("env_speed", ["--models", "bogus", "--quick"], ["--models = 'bogus'", "quasistatic"]),
        ("env_speed", ["--models", ""], ["--models = ''", "modal"]),
        ("fresh_scenes", ["--per-kind", "0"], ["--per-kind = 0", ">= 1"]),
        ("fresh_scenes", ["--per-kind", "1", "--kinds", "bogus"],
         ["--kinds = 'bogus'", "step"]),
        ("fresh_scenes", ["--seed", "-1"], ["--seed = -1", "non-negative"]),
        ("fresh_env_scenes", ["--seed", "-1", "--scenes", "1"], ["--seed = -1", "non-negative"]),
        ("fresh_env_scenes", ["--scenes", "-3"], ["--scenes = -3", ">= 1"]),
        ("fresh_env_scenes", ["--scenes", "0"], ["--scenes = 0", ">= 1"]),
        ("speed_error", ["--scenes"], ["--scenes", "slow_ramp"]),
    ],
)
def test_entry_points_refuse_bad_values_in_one_line(monkeypatch, capsys, module, argv, words):
    import importlib

    mod = importlib.import_module(f"benchmarks.{module}")

    def boom(*a, **k):
        raise AssertionError("measured despite a bad argument")

    for name in ("bench", "run_all", "audit_scene", "rollout"):
        if hasattr(mod, name):
            monkeypatch.setattr(mod, name, boom)
    with pytest.raises(SystemExit) as exc:
        mod.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "error: " in err and "allowed" in err
    for w in words:
        assert w in err


# ============================================================ 9. the threading interval
def test_threading_paragraph_states_the_interval_sampled(monkeypatch):
    from benchmarks import cli
    from benchmarks.common import QUICK_BUSY_INTERVAL_S
    from benchmarks.page import markdown

    intervals = []
    monkeypatch.setattr(cli, "_busy_cores", lambda interval: intervals.append(interval) or 1.0)

    def fake_run(cmd, env=None, **kw):
        out = json.dumps(dict(layer="omp", two=1e5, one=9e4,
                              omp_wait_policy=env.get("OMP_WAIT_POLICY")))
        return types.SimpleNamespace(returncode=0, stdout=out + "\n", stderr="")

    monkeypatch.setattr(subprocess, "run", fake_run)
    th = cli._section_threading(True, lambda msg: None)
    assert th["busy_interval_s"] == QUICK_BUSY_INTERVAL_S
    assert set(intervals) == {QUICK_BUSY_INTERVAL_S}
    res = _fake_res()
    res["threading"] = th
    page = markdown(res, {})
    assert f"over the {QUICK_BUSY_INTERVAL_S:g} s before each measurement" in page
    assert "half second" not in page
    res["quick"] = False
    res["threading"] = dict(th, busy_interval_s=0.5)
    assert "over the 0.5 s before each measurement" in markdown(res, {})


# ============================================================ 10. tip error, a distance
def test_model_section_tip_error_is_the_largest_distance(monkeypatch):
    from benchmarks import model as bm

    assert bm.tip_error(np.array([[3.0, 4.0], [0.0, 1.0]]), np.zeros((2, 2))) == 5.0
    ctl = bm.standard_controls()
    tips, _ = bm._prepared_run(3, ctl)(want_tips=True)
    shift = np.array([3e-4, 4e-4])  # 4e-4 by the largest coordinate, 5e-4 as a distance
    r = bm.bench_single(tips + shift, 3, reps=1)
    assert r["tip_error"] == pytest.approx(5e-4, rel=1e-9)
    # the hard scene: its default row against the default's own tips, shifted
    ctl5 = bm.standard_controls(ramp_time=5.0, t_end=5.0)
    tips5, _ = bm._prepared_run(3, ctl5)(want_tips=True)
    monkeypatch.setattr(bm, "reference_tip", lambda **kw: tips5 + shift)
    h = bm.bench_hard_scene(n_modes_list=(3,), sigmas=(0.3,), reps=1, window_s=0.001)
    assert h["default"]["tip_error"] == pytest.approx(5e-4, rel=1e-9)
    # solve_ivp against a far reference: a distance is ~sqrt(2) times the largest coordinate
    far = np.full((401, 2), 100.0)
    s = bm.bench_solve_ivp(far, 1e9, methods=("DOP853",), rtols=(1e-3,), budget_s=30.0)
    assert s["runs"][0]["tip_error"] > 130.0


def test_hard_scene_target_says_when_the_defaults_are_the_cheapest():
    from benchmarks.targets import targets_table

    d = {"n_modes": 3, "substep_scale": 0.3, "tip_error": 7.2e-4, "us_per_step": 3.9}
    mod = {"single": [{"n_modes": 3, "steps_per_s": 2.5e5, "tip_error": 1.26e-4}],
           "default_n_modes": 3,
           "batch": {"rod_steps_per_s": 3e5, "threads": 2},
           "batch_1_thread": {"rod_steps_per_s": 2e5},
           "speedup_vs_solve_ivp_lower_bound": 100.0,
           "hard": {"runs": [d], "default": d, "cheapest_1e-3": d}}
    rows = targets_table({"model": mod})
    hard = next(r for r in rows if r["target"].startswith("hard scene"))
    assert "largest distance" in hard["target"]
    assert "cheapest at 1e-3: the defaults themselves (N = 3, sigma = 0.3)" in hard["measured"]
    one = next(r for r in rows if r["target"].startswith("standard scene"))
    assert "largest tip distance" in one["target"]
