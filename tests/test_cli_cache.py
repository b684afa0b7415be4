"""numba's cache keyed by the kernel sources (dynamics/_numba_cache.py) and ``rodsleeve cache``.

numba's own cache checks only the decorated function's file: after an edit of a kernel that
another file's kernel calls, the caller's cached code still runs the old callee (shown below
on a two-file package). The project's key (a hash of every kernel file) moves the cache to a
new folder on any such edit.
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

import rodsleeve_cli
from dynamics import _numba_cache as nc

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _copy_sources(dst):
    for pkg in nc.KERNEL_PACKAGES:
        (dst / pkg).mkdir(parents=True)
        for f in (ROOT / pkg).glob("*.py"):
            shutil.copy(f, dst / pkg / f.name)


def test_editing_a_called_kernel_changes_the_cache_folder(tmp_path, monkeypatch):
    """elliptic.carlson_rf is called by the closed-form and quasi-static kernels of other
    files: editing its body changes the key; undoing the edit restores it; editing a file
    without kernels (the CLI) does not."""
    monkeypatch.setenv("RODSLEEVE_CACHE_DIR", str(tmp_path / "cache"))
    _copy_sources(tmp_path)
    files = [f.relative_to(tmp_path).as_posix() for f in nc.kernel_sources(tmp_path)]
    assert {"dynamics/elliptic.py", "dynamics/model.py", "envs/_kernels.py"} <= set(files)
    # every module of the split Ritz model (dynamics/model.py re-exports them) keys it, once
    model_files = sorted(p.relative_to(tmp_path).as_posix()
                         for p in (tmp_path / "dynamics").glob("model_*.py"))
    assert len(model_files) >= 5 and set(model_files) <= set(files)
    assert len(files) == len(set(files))
    assert "dynamics/cli_oracle.py" not in files
    key0 = nc.source_key(tmp_path)
    assert nc.cache_dir(tmp_path) == tmp_path / "cache" / "numba" / key0
    ell = tmp_path / "dynamics" / "elliptic.py"
    text = ell.read_text()
    assert "def carlson_rf" in text
    ell.write_text(text.replace("def carlson_rf", "def carlson_rf", 1) + "\n# an edit\n")
    key1 = nc.source_key(tmp_path)
    assert key1 != key0
    ell.write_text(text)
    assert nc.source_key(tmp_path) == key0
    cli = tmp_path / "dynamics" / "cli_oracle.py"
    cli.write_text(cli.read_text() + "\n# an edit\n")
    assert nc.source_key(tmp_path) == key0


def test_the_model_facade_and_layout_key_the_cache(tmp_path):
    """dynamics/model.py decorates no kernel but binds the names the integrator's kernels
    call; the layout module holds the constants they freeze. Editing either changes the key."""
    _copy_sources(tmp_path)
    facade = tmp_path / "dynamics" / "model.py"
    assert "@numba" not in facade.read_text()
    key0 = nc.source_key(tmp_path)
    for name in ("model.py", "model_layout.py"):
        f = tmp_path / "dynamics" / name
        text = f.read_text()
        f.write_text(text + "\n# an edit\n")
        assert nc.source_key(tmp_path) != key0, name
        f.write_text(text)
    assert nc.source_key(tmp_path) == key0


_PROBE = """
import os, sys
sys.path.insert(0, os.getcwd())
if sys.argv[1] == "keyed":
    sys.path.insert(0, sys.argv[2])
    from dynamics import _numba_cache as nc
    nc.configure(root=os.getcwd(), packages=("pkg",))
from pkg.b import f
print(f())
"""


def _run(tmp_path, mode):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_CACHE_DIR",
                                                                    "RODSLEEVE_NUMBA"))}
    env["RODSLEEVE_CACHE_DIR"] = str(tmp_path / "cache")
    out = subprocess.run([sys.executable, "-c", _PROBE, mode, str(ROOT)], cwd=tmp_path,
                         env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.slow
def test_keyed_cache_never_runs_a_stale_callee(tmp_path):
    """b.f calls a.g, both cached; a.g is edited. numba's in-tree cache keeps running the
    old a.g inside b.f (recorded, not asserted: that is numba's behaviour); the keyed cache
    runs the new one."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text(
        "import numba\n\n\n@numba.njit(cache=True)\ndef g():\n    return 1\n")
    (tmp_path / "pkg" / "b.py").write_text(
        "import numba\n\nfrom pkg.a import g\n\n\n@numba.njit(cache=True)\ndef f():\n"
        "    return g()\n")
    assert _run(tmp_path, "plain") == "1" and _run(tmp_path, "keyed") == "1"
    a = tmp_path / "pkg" / "a.py"
    a.write_text(a.read_text().replace("return 1", "return 2"))
    stale = _run(tmp_path, "plain")
    print(f"numba's in-tree cache after the edit: f() = {stale} (1 = stale)")
    assert _run(tmp_path, "keyed") == "2"


def test_configure_leaves_a_users_numba_cache_dir_alone(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.delenv(nc._MARK, raising=False)
    assert nc.configure() is None
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")


def test_this_process_uses_the_keyed_folder():
    """dynamics/__init__.py configured numba before any kernel was decorated."""
    import numba

    from dynamics import elliptic  # noqa: F401  (a kernel module)

    if os.environ.get("RODSLEEVE_NUMBA_CACHE") == "0":
        # turned off by the user: the module leaves numba's own setting alone
        assert nc.configure() is None
        return
    assert numba.config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"] == str(nc.cache_dir())


def test_cache_info_and_clear(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("RODSLEEVE_CACHE_DIR", str(tmp_path))
    folder = nc.cache_dir()
    folder.mkdir(parents=True)
    (folder / "x.nbi").write_bytes(b"0" * 10)
    assert rodsleeve_cli.main(["cache", "info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["folder"] == str(folder) and info["kernels_cached"] == 1
    assert info["key"] == nc.source_key()
    assert rodsleeve_cli.main(["cache", "clear", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["bytes"] == 10
    assert not (tmp_path / "numba").exists()
    # again: nothing there, and it says so (it said "removed ..." before 2026-12-18)
    assert rodsleeve_cli.main(["cache", "clear"]) == 0
    assert capsys.readouterr().out.startswith("nothing to remove: ")
    assert rodsleeve_cli.main(["cache", "clear", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"removed": None, "bytes": 0}


def test_first_run_notice_after_the_delay_only(tmp_path):
    """The notice is one line, printed only when the command is still running after the
    delay (a refusal in the first second prints nothing)."""
    import io
    import time

    quick = io.StringIO()
    n = nc._Notice(tmp_path, delay_s=0.5, stream=quick)
    n.stop()
    assert quick.getvalue() == ""
    slow = io.StringIO()
    n = nc._Notice(tmp_path, delay_s=0.05, stream=slow)
    time.sleep(0.3)
    n.stop()
    assert slow.getvalue() == "rodsleeve: compiling kernels (first run only, about a minute)\n"
