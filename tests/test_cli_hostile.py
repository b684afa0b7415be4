"""Every subcommand under hostile arguments (hypothesis): exit 0 or 2, never a traceback,
never a partial file; one line on stderr for a refusal; quiet broken pipes; --version;
defaults in every help.

Arguments are drawn per command from cheap valid values and hostile ones (NaN, infinities,
1e308, negative and huge sizes, words, empty strings, missing folders, a file where a folder
is wanted and the reverse, wrong suffixes, NUL bytes). The expensive commands (``figures``,
``train``, ``bench``) always get at least one bad argument, so that they refuse before any
work; the others run for real when every drawn value is valid (small sizes). Each example
runs in a fresh folder that holds one file ``afile`` and one folder ``adir``; after a refusal
the folder must hold nothing else (not even a temporary file).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess
import sys
import tempfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rodsleeve_cli

BAD_FLOATS = ["nan", "inf", "-inf", "-1", "1e308", "-1e308", "1e400", "abc", "", "0x10"]
BAD_INTS = ["-1", "0", "99999999999999999999", "1.5", "abc", "", "1e3"]
BAD_FILES = ["nodir/x.png", "afile/x.png", "adir", "", "x.txt", "a\x00b.png"]
BAD_DIRS = ["afile", "afile/sub", "", "a\x00b"]


def _opt(name, good, bad):
    """(name, value) with value from the good or the bad list."""
    return st.tuples(st.just(name), st.sampled_from(good + bad))


def _argv(command, required, optional=(), must_fail=False):
    """A strategy of argv lists: the required options always, a subset of the optional."""

    @st.composite
    def build(draw):
        pairs = [draw(s) for s in required]
        for s in optional:
            if draw(st.booleans()):
                pairs.append(draw(s))
        if must_fail:
            pairs.append(draw(st.sampled_from(must_fail)))
        argv = list(command)
        for name, value in pairs:
            argv += [name] if value is None else [name, value]
        return argv

    return build()


Q = _opt("--q", ["0.3", "0.7"], BAD_FLOATS + ["0", "1000"])
ALPHA = _opt("--alpha-deg", ["20", "5.49"], BAD_FLOATS + ["90", "400"])
LHAT = _opt("--lhat", ["0.5"], BAD_FLOATS)
PNG = _opt("--plot", ["ok.png"], BAD_FILES)
JSON = st.just(("--json", None))

COMMANDS = {
    "alpha-max": _argv(["alpha-max"], [Q], [JSON]),
    "path": _argv(["path"], [Q, ALPHA, _opt("--points", ["5"], BAD_INTS + ["100000"])],
                  [LHAT, PNG, JSON, st.just(("--no-stability", None))]),
    "equilibria": _argv(["equilibria"], [Q, ALPHA, _opt("--p", ["0.3"], BAD_FLOATS)],
                        [LHAT, PNG, JSON]),
    "map": _argv(["map"], [_opt("--q-points", ["2"], BAD_INTS + ["5000"]),
                           _opt("--alpha-points", ["2"], BAD_INTS),
                           _opt("--plot", ["m.png"], BAD_FILES),
                           _opt("--out-json", ["m.json"], BAD_FILES[:4] + ["m.png"])],
                 [_opt("--q-min", ["0.2"], BAD_FLOATS), _opt("--q-max", ["0.5"], BAD_FLOATS),
                  _opt("--alpha-max-deg", ["30"], BAD_FLOATS + ["90"])]),
    "figures": _argv(["figures"], [], [_opt("--lhat", ["0.5"], BAD_FLOATS)],
                     must_fail=[("--out", d) for d in BAD_DIRS] + [("--lhat", "nan")]),
    "simulate": _argv(["simulate"], [Q, ALPHA, _opt("--p-final", ["0.3"], BAD_FLOATS),
                                     _opt("--ramp-time", ["0.5"], BAD_FLOATS),
                                     _opt("--t-end", ["0.5"], BAD_FLOATS + ["1e7"]),
                                     _opt("--out", ["t.csv"], BAD_FILES[:4])],
                      [_opt("--dt", ["0.05"], BAD_FLOATS + ["1e308"]),
                       _opt("--modes", ["2"], BAD_INTS + ["65"]), LHAT,
                       _opt("--damping", ["0.1"], BAD_FLOATS), PNG,
                       _opt("--gif", ["g.gif"], BAD_FILES), JSON]),
    "demo": _argv(["demo", "--model", "quasistatic"],
                  [_opt("--out", ["d"], BAD_DIRS)],
                  [_opt("--seed", ["3"], BAD_INTS[:-1] + ["-5", "4294967296"]),
                   _opt("--frames", ["40"], BAD_INTS + ["39", "401"]),
                   _opt("--q", ["0.3"], BAD_FLOATS), _opt("--alpha-deg", ["20"], BAD_FLOATS),
                   JSON]),
    "train": _argv(["train"], [], [_opt("--seed", ["0"], BAD_INTS)],
                   must_fail=[("--out", d) for d in BAD_DIRS] + [("--timesteps", v) for v in
                                                                 BAD_INTS]
                   + [("--n-envs", "5000"), ("--env", "nope"), ("--config", "nofile.yaml")]),
    "evaluate": _argv(["evaluate"], [_opt("--episodes", ["1"], BAD_INTS)],
                      must_fail=[("adir", None), ("afile", None), ("nodir", None)]),
    "compare": _argv(["compare"], [_opt("--out", ["c.png"], BAD_FILES)],
                     must_fail=[("adir", None), ("afile", None), ("nodir", None)]),
    "sweep": _argv(["sweep", "--backend", "serial"], [],
                   must_fail=[("--out", d) for d in BAD_DIRS] + [("--seeds", "x-y"),
                                                                 ("--env", "nope")]),
    "optimize": _argv(["optimize"], [],
                      must_fail=[("--out", f) for f in BAD_FILES] + [("--population", "0")]),
    "bench": _argv(["bench", "--quick"], [],
                   must_fail=[("--out", d) for d in BAD_DIRS] + [("--only", "nope")]),
    "cache": _argv(["cache"], [st.sampled_from([("info", None), ("clear", None),
                                                ("nope", None), ("--json", None)])]),
}

#: Commands that may exit 1: simulate's documented status of a failed integration.
MAY_EXIT_1 = {"simulate"}


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = rodsleeve_cli.main(argv)
        except SystemExit as exc:  # argparse's usage errors and --help
            rc = exc.code if isinstance(exc.code, int) else 2
    return rc, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_hostile_arguments(command, monkeypatch):
    monkeypatch.delenv("RODSLEEVE_DEBUG", raising=False)
    cache_root = tempfile.mkdtemp()
    monkeypatch.setenv("RODSLEEVE_CACHE_DIR", cache_root)  # `cache clear` clears this one

    @settings(max_examples=12, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(argv=COMMANDS[command])
    def check(argv):
        here = os.getcwd()
        with tempfile.TemporaryDirectory() as tmp:
            os.chdir(tmp)
            try:
                with open("afile", "w") as fh:
                    fh.write("x")
                os.mkdir("adir")
                rc, out, err = _run(argv)
                left = sorted(os.listdir("."))
                in_adir = os.listdir("adir")
                kept = open("afile").read()
            finally:
                os.chdir(here)
        allowed = {0, 2} | ({1} if command in MAY_EXIT_1 else set())
        assert rc in allowed, (argv, rc, err)
        assert "Traceback" not in err, (argv, err)
        assert kept == "x", argv  # an input file is never overwritten by a failed command
        if rc == 2:
            lines = [ln for ln in err.splitlines() if not ln.startswith("rodsleeve: compiling")]
            assert len(lines) == 1 and lines[0].startswith("rodsleeve"), (argv, err)
            assert left == ["adir", "afile"] and in_adir == [], (argv, left, in_adir)
        else:
            assert not any(name.startswith(".") for name in left), (argv, left)

    check()


def test_version_and_defaults_in_help(capsys):
    with pytest.raises(SystemExit) as exc:
        rodsleeve_cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("rodsleeve 0.")
    for command in ("path", "map", "simulate", "demo", "train", "evaluate", "compare",
                    "figures"):
        with pytest.raises(SystemExit):
            rodsleeve_cli.main([command, "--help"])
        text = capsys.readouterr().out
        assert "(default: " in text, command
    parser = rodsleeve_cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        for action in p._actions:
            if action.dest != "help" and not action.help:
                if getattr(action, "choices", None) and action.dest.endswith("_command"):
                    continue
                pytest.fail(f"{name} {action.option_strings or action.dest}: no help text")


def test_every_help_formats(capsys):
    """``rodsleeve --help`` and every (nested) subcommand's ``--help`` print and exit 0: a
    bare ``%`` in a help string (argparse %-formats them) broke the top-level help once."""
    parser = rodsleeve_cli.build_parser()
    argvs, todo = [[]], [([], parser)]
    while todo:
        prefix, p = todo.pop()
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, child in action.choices.items():
                    argvs.append(prefix + [name])
                    todo.append((prefix + [name], child))
    assert len(argvs) > 15, argvs
    for argv in argvs:
        with pytest.raises(SystemExit) as exc:
            rodsleeve_cli.main(argv + ["--help"])
        assert exc.value.code == 0, argv
        assert capsys.readouterr().out.startswith("usage: rodsleeve"), argv


def test_broken_pipe_ends_quietly(tmp_path):
    """The reader closes the pipe before the command writes: no traceback, status 141."""
    env = dict(os.environ, PYTHONPATH=os.getcwd() + os.pathsep + os.environ.get("PYTHONPATH",
                                                                                  ""))
    r, w = os.pipe()
    os.close(r)
    proc = subprocess.run([sys.executable, "-m", "rodsleeve_cli", "path", "--q", "0.3",
                           "--alpha-deg", "20", "--points", "2000", "--json"], stdout=w,
                          stderr=subprocess.PIPE, text=True, timeout=300, env=env,
                          cwd=tmp_path)
    os.close(w)
    assert proc.returncode == rodsleeve_cli.EXIT_BROKEN_PIPE, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception" not in proc.stderr, proc.stderr
