"""Shared helpers of the command-line tests: run ``rodsleeve`` in-process and read its
one-line errors; train the tiny run that the evaluation tests evaluate."""

from __future__ import annotations

import os
import subprocess
import sys

import rodsleeve_cli


def cli(argv, capsys):
    """``(rc, stdout, stderr lines)`` of ``rodsleeve argv`` (argparse's exit as its status)."""
    try:
        rc = rodsleeve_cli.main(argv)
    except SystemExit as exc:
        rc = exc.code
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if ln.strip()
             and not ln.startswith("rodsleeve: compiling")]
    return rc, cap.out, lines


def refused(argv, capsys, *words, out_dir=None):
    """Assert ``rodsleeve argv`` is refused: exit 2, one stderr line holding every word, no
    traceback, and (``out_dir``) nothing written there; returns the line."""
    rc, _, err = cli(argv, capsys)
    assert rc == 2, (argv, rc, err)
    assert len(err) == 1, (argv, err)
    for w in words:
        assert w in err[0], (argv, w, err[0])
    assert "Traceback" not in err[0]
    if out_dir is not None and out_dir.exists():
        assert not any(out_dir.iterdir()), (argv, list(out_dir.iterdir()))
    return err[0]


def train_tiny_run(root):
    """Train the tiny quasistatic run ``root / "tiny"`` (512 steps, 4 envs, one thread) in a
    subprocess, as a user would; returns its folder."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    r = subprocess.run(
        [sys.executable, "-m", "rodsleeve_cli", "train", "--timesteps", "512", "--n-envs", "4",
         "--model", "quasistatic", "--out", str(root), "--run-name", "tiny", "--eval-freq", "0",
         "--eval-episodes", "2", "--checkpoint-freq", "0", "--no-progress"],
        check=False, capture_output=True, text=True, timeout=600, env=env,
    )
    assert r.returncode == 0, r.stderr
    return root / "tiny"
