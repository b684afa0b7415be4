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
