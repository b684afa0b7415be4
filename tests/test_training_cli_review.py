"""The training command line after review: every bad argument of ``sweep``, ``optimize``,
``train``, ``evaluate``, ``compare``, ``demo`` and ``python -m training.measure_shipped`` is
one line naming the option as typed, before any training and before any folder is made;
``--json`` output is strict JSON (null where a value does not apply); a failed optimization
says so; every help shows each default once."""

from __future__ import annotations

import json
import math

import pytest

import rodsleeve_cli
from cli_helpers import cli, refused


def _strict(text: str):
    """``json.loads`` that refuses NaN and infinities."""
    def bad(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=bad)


_cli, _refused = cli, refused


SMALL_SWEEP = ["sweep", "--backend", "serial", "--timesteps", "256", "--n-envs", "2",
               "--eval-episodes", "1", "--eval-freq", "0", "--seeds", "0"]


# ------------------------------------------------------------------ 1. sweep --grid


@pytest.mark.parametrize("item, word", [
    ("learning_rate=", "empty"),
    ("learning_rate=1e-4,", "empty"),
    ("=3", "KEY="),
    ("learning_rat=1e-4", "learning_rat"),
    ("n_epochs=abc", "integer"),
    ("n_epochs=1.5", "integer"),
    ("n_epochs=1,1", "twice"),
    ("ent_coef=nan", "finite"),
    ("gamma=true", "number"),
    ("normalize_advantage=3", "true or false"),
    ("learning_rate=lin_x", "lin_"),
    ("learning_rate=null", "null"),
])
def test_sweep_grid_entries_are_checked_before_any_trial(item, word, tmp_path, capsys):
    _refused(SMALL_SWEEP + ["--out", str(tmp_path), "--grid", item], capsys, "--grid", word,
             out_dir=tmp_path)


def test_sweep_grid_repeated_key_is_refused(tmp_path, capsys):
    _refused(SMALL_SWEEP + ["--out", str(tmp_path), "--grid", "n_epochs=1", "--grid",
                            "n_epochs=2"], capsys, "--grid", "twice", out_dir=tmp_path)


def test_sweep_grid_numbers_are_numbers():
    """``learning_rate=1e-4,3e-4`` (the documented example; YAML 1.1 reads 1e-4 as a string)
    gives floats; an integral float for an integer key becomes an int."""
    from training.cli_experiments import _grid
    from training.sweep import check_grid

    grid = _grid(["learning_rate=1e-4,3e-4,lin_3e-4", "n_steps=1e3,256", "ent_coef=0,0.005"])
    assert grid["learning_rate"] == [1e-4, 3e-4, "lin_3e-4"]
    checked = check_grid(grid, "ppo", "--grid")
    assert checked["n_steps"] == [1000, 256] and all(type(v) is int for v in checked["n_steps"])
    assert checked["ent_coef"] == [0, 0.005]
    with pytest.raises(ValueError, match="grid n_epochs"):
        check_grid({"n_epochs": ["abc"]}, "ppo")


# ------------------------------------------------------------------ 2. seed options


OPT = ["optimize", "--no-progress", "--iterations", "1", "--population", "4"]


@pytest.mark.parametrize("argv, option, word", [
    (SMALL_SWEEP + ["--eval-seed=-1"], "--eval-seed", "out of range"),
    (SMALL_SWEEP[:-2] + ["--seeds=-1"], "--seeds", "not a seed"),
    (["train", "--timesteps", "64", "--seed=-1"], "--seed", "out of range"),
    (["train", "--timesteps", "64", "--seed", "2147483648"], "--seed", "out of range"),
    (OPT + ["--seed=-1"], "--seed", "out of range"),
    (OPT + ["--seed", "2147483648"], "--seed", "out of range"),
    (OPT + ["--scene-seed=-1"], "--scene-seed", "out of range"),
    (["demo", "--model", "quasistatic", "--seed=-1"], "--seed", "out of range"),
])
def test_seed_options_are_checked_before_anything(argv, option, word, tmp_path, capsys):
    out = tmp_path / ("o.json" if argv[0] == "optimize" else "o")
    line = _refused(argv + ["--out", str(out)], capsys, option, word, "allowed")
    assert "seed =" not in line.replace(f"{option} =", "")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("command", ["evaluate", "compare"])
def test_evaluate_and_compare_seed_names_the_option(command, tmp_path, capsys):
    _refused([command, str(tmp_path), "--seed=-1"], capsys, "--seed", "out of range")


# ------------------------------------------------------------------ 3. sweep --seeds


def test_sweep_seeds_are_distinct_and_bounded(tmp_path, capsys):
    from training.cli_experiments import SEEDS_MAX, _seeds
    from training.sweep import SweepSpec, run_sweep

    assert _seeds("0-4,7") == (0, 1, 2, 3, 4, 7)
    assert _seeds(f"0-{SEEDS_MAX - 1}") == tuple(range(SEEDS_MAX))
    for text, word in (("0,0", "twice"), ("0-3,2", "twice"), ("0-100000", str(SEEDS_MAX)),
                       ("5-2", "empty"), ("0-3000000000", "out of range"), ("-1", "not a seed"),
                       ("", "no seed"), ("1.5", "not a seed")):
        with pytest.raises(ValueError, match="--seeds") as exc:
            _seeds(text)
        assert word in str(exc.value), (text, str(exc.value))
    _refused(SMALL_SWEEP[:-2] + ["--seeds", "0,0", "--out", str(tmp_path)], capsys, "--seeds",
             "twice", out_dir=tmp_path)
    _refused(SMALL_SWEEP[:-2] + ["--seeds", "0-100000", "--out", str(tmp_path)], capsys,
             "--seeds", out_dir=tmp_path)
    # the library refuses them too
    with pytest.raises(ValueError, match="repeats"):
        run_sweep(SweepSpec(seeds=(0, 0), out=str(tmp_path), backend="serial"))
    with pytest.raises(ValueError, match="at most"):
        run_sweep(SweepSpec(seeds=tuple(range(SEEDS_MAX + 1)), out=str(tmp_path),
                            backend="serial"))
    with pytest.raises(ValueError, match="trials"):
        run_sweep(SweepSpec(seeds=tuple(range(1000)), grid={"n_epochs": list(range(1, 12))},
                            out=str(tmp_path), backend="serial"))
    assert not any(tmp_path.iterdir())


# ------------------------------------------------------------------ 4. optimize


def test_optimize_without_a_success_says_so(tmp_path, capsys):
    """A schedule that holds a tiny load never restabilizes: success false, a message that
    says so, exit status 1 with a warning; the text shows 'none', the JSON null."""
    base = ["optimize", "--no-progress", "--iterations", "1", "--population", "4", "--knots",
            "2", "--horizon", "0.1", "--tail", "0"]
    rc, out, err = _cli(base + ["--json", "--out", str(tmp_path / "o.json")], capsys)
    assert rc == 1, err
    res = _strict(out)
    assert res["success"] is False and res["status"] == 1
    assert "no schedule succeeded" in res["message"]
    assert res["time"] is None and res["check_time"] is None
    assert res["success_rate"] == 0.0 and res["check_success_rate"] == 0.0
    assert len(err) == 1 and "warning" in err[0] and "no schedule succeeded" in err[0]
    assert _strict((tmp_path / "o.json").read_text())["success"] is False

    from training.optimize import OptimizeResult

    text = "\n".join(OptimizeResult(**{**res, "time": math.nan, "check_time": math.nan,
                                       "best_ramp_time": math.nan,
                                       "history": (math.inf,)}).summary_lines())
    assert "nan" not in text and "time none" in text and "no optimum" in text


@pytest.mark.parametrize("knots", ["5", "12"])
def test_optimize_raw_and_knots_conflict(knots, capsys):
    line = _refused(["optimize", "--raw", "--knots", knots], capsys, "--raw", "--knots")
    assert "not allowed with" in line


# ------------------------------------------------------------------ 5. demo JSON


@pytest.mark.parametrize("env, null_key, value_key", [
    ("RodSleeve/Track-v0", "restabilize_time_T0", "tracking_error"),
    ("RodSleeve/Restabilize-v0", "tracking_error", "restabilize_time_T0"),
])
def test_demo_json_has_null_where_a_value_does_not_apply(env, null_key, value_key, tmp_path,
                                                         capsys):
    rc, out, _ = _cli(["demo", "--env", env, "--model", "quasistatic", "--frames", "40",
                       "--out", str(tmp_path), "--json"], capsys)
    assert rc == 0
    res = _strict(out)
    assert res[null_key] is None
    if env.endswith("Track-v0") or res["outcome"] == "success":
        assert isinstance(res[value_key], float)
    else:
        assert res[value_key] is None  # not restabilized: no time (not -1)


# ------------------------------------------------------------------ 6. demo ranges


@pytest.mark.parametrize("argv, words", [
    (["--alpha-deg", "90"], ["--alpha-deg = 90", "[3.53, 26.78] deg", "q = 0.3"]),
    (["--env", "RodSleeve/Tilt-v0", "--alpha-deg", "20"], ["--alpha-deg = 20",
                                                          "(26.79, 57.12] deg"]),
    (["--env", "RodSleeve/Track-v0", "--alpha-deg", "30"], ["--alpha-deg", "[0.42, 26.78]"]),
    (["--q", "0.9", "--alpha-deg", "5"], ["--alpha-deg = 5", "q = 0.9", "deg"]),
    (["--q", "0.99"], ["--q = 0.99", "[0.05, 0.95]"]),
    (["--q", "0"], ["--q = 0", "[0.05, 0.95]"]),
    (["--alpha-deg", "nan"], ["--alpha-deg"]),
])
def test_demo_tilt_and_q_errors_name_the_option_in_degrees(argv, words, tmp_path, capsys):
    line = _refused(["demo", "--model", "quasistatic", "--out", str(tmp_path / "d"), *argv],
                    capsys, *words)
    assert " rad" not in line and "alpha =" not in line
    assert line.count("q = ") <= 1 and line.count("allowed") == 1  # said once
    assert not (tmp_path / "d").exists()


def test_demo_help_states_the_real_ranges(capsys):
    from envs.base import Q_RANGE
    from training.cli_demo import Q_RANGE as CLI_Q_RANGE
    from training.cli_demo import TILTS_AT_Q03, tilt_range_deg

    assert CLI_Q_RANGE == Q_RANGE
    for task, env_id in (("restabilize", "RodSleeve/Restabilize-v0"),
                         ("track", "RodSleeve/Track-v0"), ("tilt", "RodSleeve/Tilt-v0")):
        assert TILTS_AT_Q03[task] == tilt_range_deg(env_id, 0.3)[:2], task
    with pytest.raises(SystemExit):
        rodsleeve_cli.main(["demo", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "[0, 90]" not in text and "(0, 1)" not in text
    assert "[0.05, 0.95]" in text and "[3.53, 26.78]" in text and "(26.79, 57.12]" in text


def test_demo_q_alone_replaces_the_shipped_tilt(tmp_path, capsys):
    """``--q 0.9`` is in the documented range: the demo runs at the task's default tilt there
    instead of refusing the shipped scene's 20 deg tilt."""
    rc, out, err = _cli(["demo", "--model", "quasistatic", "--frames", "40", "--q", "0.9",
                         "--out", str(tmp_path), "--json"], capsys)
    assert rc == 0, err
    res = _strict(out)
    assert res["q"] == 0.9 and res["alpha_deg"] < 1.0


# ------------------------------------------------------------------ 7. defaults once


def _subparsers():
    parser = rodsleeve_cli.build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return sub.choices


def _defaults_once(parser):
    fmt = parser._get_formatter()
    for action in parser._actions:
        if not action.option_strings or not action.help or action.default in (None, False):
            continue
        if action.default is not False and action.option_strings[0] in ("-h", "--help"):
            continue
        text = fmt._expand_help(action)
        assert text.count("(default") == 1, (parser.prog, action.option_strings, text)


@pytest.mark.parametrize("command", ["train", "evaluate", "compare", "sweep", "optimize",
                                     "demo"])
def test_every_training_help_shows_each_default_once(command):
    _defaults_once(_subparsers()[command])


def test_defaults_of_zero_are_shown(capsys):
    for command in ("train", "optimize", "demo"):
        with pytest.raises(SystemExit):
            rodsleeve_cli.main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "(default: 0)" in text, command


# ------------------------------------------------------------------ 8. measure_shipped


@pytest.mark.parametrize("argv, option", [
    (["--episodes", "0"], "--episodes"),
    (["--episodes=-1"], "--episodes"),
    (["--reference-episodes=-1"], "--reference-episodes"),
    (["--seed=-1"], "--seed"),
    (["--out", "x.txt"], "--out"),
    (["--policy", "no_such.npz"], "--policy"),
    (["--sweep", "no_such_folder"], "--sweep"),
    (["--sweep", ".", "--seeds", "0,0"], "--seeds"),
])
def test_measure_shipped_refuses_bad_arguments(argv, option, capsys):
    from training.measure_shipped import main

    rc = main(["--task", "track", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and option in err[0], err


def test_measure_shipped_help_shows_defaults(capsys):
    from training.measure_shipped import _parser, main

    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for default in ("(default: 300)", "(default: 100)", "(default: 30000)", "(default: 0-4)"):
        assert default in text
    _defaults_once(_parser())


def test_measure_shipped_writes_strict_json(tmp_path, capsys):
    """Track has no time to restabilize: null in every printed line and in --out, not NaN."""
    from training.measure_shipped import main

    out = tmp_path / "rows.json"
    rc = main(["--task", "track", "--episodes", "1", "--reference-episodes", "0", "--out",
               str(out)])
    lines = capsys.readouterr().out.strip().splitlines()
    assert rc == 0 and lines
    rows = [_strict(ln) for ln in lines]
    assert all(r["mean_restabilize_time"] is None for r in rows)
    assert _strict(out.read_text()) == rows
    assert "NaN" not in out.read_text()


# ------------------------------------------------------------------ 9. --name, --run-name


def test_sweep_name_and_train_run_name_errors_name_the_option(tmp_path, capsys):
    line = _refused(SMALL_SWEEP + ["--out", str(tmp_path), "--name", "{bogus}"], capsys,
                    "--name", "bogus", out_dir=tmp_path)
    assert "run_name" not in line
    line = _refused(SMALL_SWEEP + ["--out", str(tmp_path), "--name", "{seed}"], capsys,
                    "--name", "seed", out_dir=tmp_path)
    line = _refused(["train", "--timesteps", "64", "--out", str(tmp_path), "--run-name",
                     "{nope}"], capsys, "--run-name", "nope", out_dir=tmp_path)
    assert "run_name" not in line
