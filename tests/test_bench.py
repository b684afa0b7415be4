"""``rodsleeve bench --quick`` (issue 6): it runs, prints its figures, writes its outputs, and
the error figures it prints are consistent with the rates docs/benchmarks.md claims.

No assertion on times (the machine is shared; speed goals are reported, not tested). The
quick benchmark runs once, in a subprocess (fresh numba threading state), for the module.
"""

import itertools
import json
import math
import pathlib
import subprocess
import sys

import pytest

from benchmarks import speed_error as bse
from tests.tolerances import (
    BENCH_DT_FACTOR_LAST_HALVING,
    BENCH_MODES_FACTOR_PER_TWO,
    BENCH_MODES_FLOOR,
    BENCH_MODES_STEP_FACTOR_PER_DOUBLING,
    BENCH_SUBSTEP_FACTOR_PER_HALVING,
    BENCH_SUBSTEP_FACTOR_TWO_HALVINGS,
    CLOSED_FORM_VS_BVP,
    MODEL_STATICS_TIP_N16,
)

pytestmark = pytest.mark.slow

SMOOTH = ("slow_ramp", "fast_ramp", "ejecting", "near_insertion")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    proc = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "bench", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    print(proc.stdout)  # the figures, in the test log
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = json.loads((out / "bench.json").read_text())
    return {"dir": out, "stdout": proc.stdout, "res": res}


def test_quick_bench_runs_every_section_and_writes_its_outputs(quick):
    res, out = quick["res"], quick["dir"]
    assert res["quick"] and res["sections"] == [
        "oracle",
        "model",
        "speed_error",
        "peers",
        "envs",
        "threading",
    ]
    for word in ("Error against cost", "solve_ivp", "cantilever", "targets", "threading"):
        assert word in quick["stdout"]
    md = (out / "benchmarks.md").read_text()
    assert "## The speed targets" in md and "bench_error_cost.png" in md
    for name in ("bench_error_cost.png", "bench_rates.png", "bench_cantilever.png"):
        data = (out / "figures" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    # every scene, every model family, a cost and an error for each run that finished
    se = res["speed_error"]
    assert set(se["scenes"]) == set(bse.SCENES)
    for name in bse.SCENES:
        rows = [r for r in se["rows"] if r["scene"] == name]
        assert {r["model"] for r in rows} >= {"quasistatic", "modal"}
        assert {r["n_modes"] for r in rows if r["model"] == "modal"} >= {2, 32}
        for r in rows:
            if not r["over_budget"]:
                assert r["us_per_step"] > 0 and r["sim_time_per_s"] > 0
                assert r["errors"]["tip"] is not None and math.isfinite(r["errors"]["tip"])
                assert r["peak_bytes"] is None or r["peak_bytes"] > 0


def test_docs_claims_are_the_tested_tolerances():
    assert bse.RATE_CLAIMS == {
        "modes_factor_per_two": BENCH_MODES_FACTOR_PER_TWO,
        "modes_floor": BENCH_MODES_FLOOR,
        "modes_step_factor_per_doubling": BENCH_MODES_STEP_FACTOR_PER_DOUBLING,
        "substep_factor_per_halving": BENCH_SUBSTEP_FACTOR_PER_HALVING,
        "substep_factor_two_halvings": BENCH_SUBSTEP_FACTOR_TWO_HALVINGS,
        "dt_factor_last_halving": BENCH_DT_FACTOR_LAST_HALVING,
    }
    # the shipped page states these very factors (it is generated from RATE_CLAIMS)
    md = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md").read_text()
    for text in (
        f"falls at least {BENCH_MODES_FACTOR_PER_TWO:g}x for every two added modes",
        f"at least {BENCH_MODES_STEP_FACTOR_PER_DOUBLING:g}x per doubling of N",
        (
            f"gains at least {BENCH_SUBSTEP_FACTOR_PER_HALVING:g}x, the two together at "
            f"least {BENCH_SUBSTEP_FACTOR_TWO_HALVINGS:g}x"
        ),
        f"at least {BENCH_DT_FACTOR_LAST_HALVING:g}x from dt = 0.05 to 0.025",
    ):
        assert text in md, text


def test_error_falls_spectrally_with_modes_on_smooth_scenes(quick):
    """The fine series (spatial error alone): at least the stated factor per two modes
    while above the floor, on every smooth scene the quick run measures."""
    rm = quick["res"]["speed_error"]["summary"]["rate_modes"]
    checked = 0
    for name in SMOOTH:
        err = {int(N): e for N, e in rm.get(name, [])}
        for N in sorted(err):
            if N + 2 in err and err[N] > BENCH_MODES_FLOOR * BENCH_MODES_FACTOR_PER_TWO:
                assert err[N + 2] <= err[N] / BENCH_MODES_FACTOR_PER_TWO, (name, err)
                checked += 1
    assert checked >= 4


def test_error_falls_algebraically_with_modes_after_a_step_load(quick):
    err = {int(N): e for N, e in quick["res"]["speed_error"]["summary"]["rate_modes"]["step_load"]}
    pairs = [(N, 2 * N) for N in sorted(err) if 2 * N in err and N >= 4]
    assert pairs
    for a, b in pairs:
        assert err[b] <= err[a] / BENCH_MODES_STEP_FACTOR_PER_DOUBLING, err


def test_error_falls_as_the_substep_shrinks(quick):
    ro = quick["res"]["speed_error"]["summary"]["rate_order"]
    checked = 0
    for name, pts in ro.items():
        # a scene without the series (quick runs measure three); the step load's rate is
        # lower and the docs do not claim this one for it
        if not pts or name == "step_load":
            continue
        err = dict(pts)
        seq = [err[s] for s in (0.05, 0.025, 0.0125)]
        for a, b in itertools.pairwise(seq):
            assert b <= a / BENCH_SUBSTEP_FACTOR_PER_HALVING, (name, err)
        assert seq[2] <= seq[0] / BENCH_SUBSTEP_FACTOR_TWO_HALVINGS, (name, err)
        checked += 1
    assert checked >= 2


def test_error_falls_as_dt_shrinks_without_substeps(quick):
    rd = quick["res"]["speed_error"]["summary"]["rate_dt"]
    for name in ("fast_ramp", "ejecting"):
        err = dict(rd[name])
        assert err[0.025] <= err[0.05] / BENCH_DT_FACTOR_LAST_HALVING, (name, err)


def test_closed_form_figures_are_consistent(quick):
    """The printed closed-form checks: statics converge to the closed form (at the issue 3
    bound from N = 8 on) and the cantilever reference agrees with a shooting solution."""
    for name, c in quick["res"]["speed_error"]["closed_form"].items():
        modes = {int(N): v for N, v in c["modes"].items()}
        for N, v in modes.items():
            if N >= 8:
                assert v["static_tip"] <= MODEL_STATICS_TIP_N16, (name, N, v)
        assert modes[8]["static_tip"] <= modes[2]["static_tip"]
    ref = quick["res"]["peers"]["cantilever"]["reference"]
    assert ref["closed_vs_shooting"] <= CLOSED_FORM_VS_BVP


def test_cantilever_errors_fall_with_modes(quick):
    c = quick["res"]["peers"]["cantilever"]
    for key, route in (("static", "static solve"), ("frequency", "linearization")):
        err = {
            r["n_modes"]: r["error"] for r in c[key] if r["tool"] == "ours" and r["route"] == route
        }
        for N in sorted(err):
            if N + 2 in err and err[N] > BENCH_MODES_FLOOR * BENCH_MODES_FACTOR_PER_TWO:
                assert err[N + 2] <= err[N] / BENCH_MODES_FACTOR_PER_TWO, (key, err)
    assert c["pyelastica"] in ("installed",) or c["pyelastica"].startswith("not installed")


def test_without_pyelastica_the_peers_report_not_installed(quick, monkeypatch, tmp_path):
    """The CI installs ``.[train,test]`` only: with ``elastica`` unimportable (``None`` in
    ``sys.modules`` makes ``find_spec`` return None and ``import elastica`` fail, as when the
    package is absent) the cantilever runs ours only, the target is reported "not
    installed", undecided, and the page and figures are still written."""
    from benchmarks import peers as bp
    from benchmarks import cli as cb

    monkeypatch.setitem(sys.modules, "elastica", None)
    assert not bp.pyelastica_available()
    c = bp.cantilever_peers(quick=True)
    assert c["pyelastica"].startswith("not installed") and c["pyelastica_version"] is None
    assert c["static"] and all(r["tool"] == "ours" for r in c["static"] + c["frequency"])
    for key in ("static", "frequency"):
        assert all(r.get("ratio") is None for r in c[f"{key}_equal_error"])
    res = dict(quick["res"], peers=dict(quick["res"]["peers"], cantilever=c))
    rows = [t for t in cb.targets_table(res) if "PyElastica" in t["target"]]
    assert len(rows) == 1 and rows[0]["met"] is None
    assert rows[0]["measured"].startswith("not installed")
    res["targets"] = cb.targets_table(res)
    cb.write_outputs(res, tmp_path, False)
    md = (tmp_path / "benchmarks.md").read_text()
    assert "PyElastica not installed" in md and "bench_cantilever.png" in md
    assert (tmp_path / "figures" / "bench_cantilever.png").stat().st_size > 5000


def test_model_errors_table_feeds_auto(quick):
    """The written table has envs.fidelity's row format, and ``model="auto"`` picks from it
    the cheapest model whose worst error over the env's scenes is within the tolerance."""
    from envs.fidelity import choose_model

    rows = json.loads((quick["dir"] / "model_errors.json").read_text())
    keys = {"model", "n_modes", "substep_scale", "dt", "ramp_time", "error", "cost_us"}
    assert rows and all(keys <= set(r) for r in rows)
    assert {r["model"] for r in rows} == {"quasistatic", "modal"}
    fastest = 1.0 / math.cos(math.radians(20.0))
    applicable = [r for r in rows if r["dt"] == 0.05 and r["ramp_time"] >= fastest]
    for tol in (0.5, 1e-2, 1e-3):
        c = choose_model(tol, dt=0.05, ramp_time=fastest, rows=rows)
        assert c.kind in ("quasistatic", "modal") and c.error <= tol
        worst = {}
        for r in applicable:
            k = (r["model"], r["n_modes"], r["substep_scale"])
            e, cost = worst.get(k, (0.0, 0.0))
            worst[k] = (max(e, r["error"]), max(cost, r["cost_us"]))
        ok = [v[1] for v in worst.values() if v[0] <= tol]
        assert c.cost_us == min(ok)
    assert choose_model(0.5, dt=0.05, ramp_time=fastest, rows=rows).kind == "quasistatic"
    assert choose_model(1e-12, dt=0.05, ramp_time=fastest, rows=rows).kind == "reference"


def test_bench_bad_section_exits_2():
    proc = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "bench", "--only", "nope"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2 and "invalid choice" in proc.stderr


def test_registration_is_lightweight():
    code = (
        "import sys, argparse; import benchmarks.cli as c; p = argparse.ArgumentParser(); "
        "c.add_bench_parser(p.add_subparsers()); "
        "print(any(m.startswith(('numba', 'matplotlib', 'scipy', 'dynamics')) "
        "for m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_quick_bench_has_the_vector_batch_table(quick):
    """Issue 14: rod-steps/s against batch size for each fidelity (constant and random
    actions), the Python per vector step, flops per rod-step, the peak fraction consistent
    with them, and CartPole's rate of the same run, in the JSON and the page."""
    from benchmarks import env_batch, flops

    bt = quick["res"]["envs"]["batch"]
    assert bt["peak"]["gflops"] > 0 and bt["cartpole_steps_per_s"] > 0
    got = {(r["model"], r["B"]) for r in bt["rows"]}
    assert got == set(itertools.product(env_batch.MODELS, env_batch.QUICK_BATCHES))
    for r in bt["rows"]:
        assert r["constant"] > 0 and r["random"] > 0 and r["python_overhead_us"] > 0
        if r["model"] == "quasistatic":
            assert r["flops_per_rod_step"] is None
        else:
            fl = bt["flops"][r["model"]]
            assert fl["newton_per_step"] >= 1 and fl["jacobians_per_step"] > 0
            # the count: at least the residuals of the Newton sweeps and one Jacobian
            floor = 2 * fl["newton_per_step"] * flops.residual_flops(fl["N"], fl["G"])
            assert r["flops_per_rod_step"] >= floor * fl["dynamic_share"]
            assert r["random_peak_fraction"] == pytest.approx(
                r["random"] * r["flops_per_rod_step"] / (bt["peak"]["gflops"] * 1e9))
    page = (quick["dir"] / "benchmarks.md").read_text()
    assert "Vector env throughput against batch size" in page
    assert "CartPole-v1" in quick["stdout"]



def test_qs_step_benchmark_times_both_paths(capsys):
    """``python -m benchmarks.qs_step`` (docs/envs.md's table of the quasi-static step's
    cost): both paths, every pattern, a positive time per call; bad counts are refused."""
    from benchmarks import qs_step

    res = qs_step.measure(calls=200, repeats=1)
    assert set(res) == {"reference", "fast"}
    for row in res.values():
        assert set(row) == set(qs_step.PATTERNS)
        assert all(0.0 < v < 1e4 for v in row.values())
    assert qs_step.main(["--calls", "50", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "reference" in out and "fast" in out and "first and second step" in out
    with pytest.raises(SystemExit):
        qs_step.main(["--calls", "1"])
