"""``rodsleeve demo`` and the env benchmark's entry points."""

import json

import pytest

import rodsleeve_cli


def test_demo_writes_gif_and_plot(tmp_path, capsys):
    rc = rodsleeve_cli.main(["demo", "--out", str(tmp_path), "--model", "quasistatic",
                             "--frames", "10", "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["outcome"] == "success"
    assert summary["policy"].startswith("scripted") or summary["policy"] == "shipped"
    for key in ("gif", "plot"):
        assert (tmp_path / summary[key].split("/")[-1]).stat().st_size > 1000
    from PIL import Image

    im = Image.open(summary["gif"])
    assert im.size == (400, 400) and im.n_frames >= 2


@pytest.mark.parametrize("env_id, ok", [("RodSleeve/Restabilize-v0", "success"),
                                         ("RodSleeve/Tilt-v0", "success"),
                                         ("RodSleeve/Track-v0", "running")])
def test_demo_runs_the_shipped_agent_on_its_scene(env_id, ok, tmp_path, capsys):
    """Without scene flags the demo builds the shipped policy's training scene (Tilt: tilt
    only; Track: fast references), so the trained agent runs, not the scripted fallback;
    Track has no success, it runs to its time limit."""
    rc = rodsleeve_cli.main(["demo", "--env", env_id, "--out", str(tmp_path), "--frames",
                             "4", "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["policy"] == "shipped"
    assert summary["outcome"] == ok


@pytest.mark.parametrize("argv", [["demo", "--q", "2"], ["demo", "--frames", "0"],
                                  ["demo", "--alpha-deg", "40"]])
def test_demo_bad_arguments_exit_2(argv, tmp_path, capsys):
    rc = rodsleeve_cli.main(argv + ["--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "allowed" in err[0]


def test_registration_is_lightweight():
    import subprocess
    import sys

    code = ("import sys, argparse; import envs.cli_envs as c; p = argparse.ArgumentParser(); "
            "c.add_env_parsers(p.add_subparsers()); "
            "print(any(m.startswith(('numba', 'matplotlib', 'PIL')) for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
