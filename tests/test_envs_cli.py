"""``rodsleeve demo`` (training/cli_demo.py): its outputs, the GIF's frames spread over the
episode, its errors (the layering rule, ``envs`` imports nothing from ``training``:
tests/test_cli_package.py)."""

import json

import pytest

import rodsleeve_cli


def test_demo_writes_gif_and_plot(tmp_path, capsys):
    """The GIF has >= 40 frames, lasts >= 2 s and spans the whole episode evenly (the first
    and the last step, gaps that differ by at most one step); nothing else is left in the
    folder (atomic writes)."""
    import numpy as np

    out = tmp_path / "new" / "folder"
    rc = rodsleeve_cli.main(["demo", "--out", str(out), "--model", "quasistatic",
                             "--frames", "40", "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["outcome"] == "success"
    assert summary["policy"].startswith("scripted") or summary["policy"] == "shipped"
    for key in ("gif", "plot"):
        assert (out / summary[key].split("/")[-1]).stat().st_size > 1000
    assert sorted(f.name for f in out.iterdir()) == sorted(
        [summary["gif"].split("/")[-1], summary["plot"].split("/")[-1]])
    from PIL import Image

    im = Image.open(summary["gif"])
    assert im.size == (400, 400) and im.n_frames == summary["gif_frames"] >= 40
    ms = 0
    for k in range(im.n_frames):
        im.seek(k)
        ms += im.info["duration"]
    assert ms >= 2000
    steps = np.array(summary["gif_steps"])
    assert steps[0] == 0 and steps[-1] == summary["steps"] > 80
    gaps = np.diff(steps)
    assert gaps.max() - gaps.min() <= 1


def test_frame_steps_spread_over_any_episode_length():
    from training.cli_demo import frame_steps

    for n_steps in (5, 39, 40, 89, 1500):
        picked = frame_steps(n_steps, 40)
        assert picked[0] == 0 and picked[-1] == n_steps
        assert len(picked) == min(40, n_steps + 1) == len(set(picked))


@pytest.mark.parametrize("env_id, ok", [("RodSleeve/Restabilize-v0", "success"),
                                         ("RodSleeve/Tilt-v0", "success"),
                                         ("RodSleeve/Track-v0", "truncated")])
def test_demo_runs_the_shipped_agent_on_its_scene(env_id, ok, tmp_path, capsys):
    """Without scene flags the demo builds the shipped policy's training scene (Tilt: tilt
    only; Track: fast references), so the trained agent runs, not the scripted fallback;
    Track has no success, it runs to its time limit."""
    rc = rodsleeve_cli.main(["demo", "--env", env_id, "--out", str(tmp_path), "--frames",
                             "40", "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["policy"] == "shipped"
    assert summary["outcome"] == ok


@pytest.mark.parametrize("argv", [["demo", "--q", "2"], ["demo", "--frames", "0"],
                                  ["demo", "--frames", "401"], ["demo", "--seed", "-1"],
                                  ["demo", "--alpha-deg", "40"]])
def test_demo_bad_arguments_exit_2(argv, tmp_path, capsys):
    rc = rodsleeve_cli.main(argv + ["--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "allowed" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_demo_out_is_a_file_exits_2_before_running(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    rc = rodsleeve_cli.main(["demo", "--out", str(afile)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "out" in err[0] and "is a file" in err[0]
    assert afile.read_text() == "x"


def test_registration_is_lightweight():
    import subprocess
    import sys

    code = ("import sys, argparse; import training.cli_demo as c; p = argparse.ArgumentParser(); "
            "c.add_demo_parser(p.add_subparsers()); "
            "print(any(m.startswith(('numba', 'matplotlib', 'PIL')) for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"

