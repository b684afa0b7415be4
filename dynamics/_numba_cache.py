"""numba's on-disk cache, keyed by a hash of the kernel sources (never stale code).

numba's ``cache=True`` checks only the modification time of the file that holds the
decorated function: after an edit of a kernel that another file's kernel calls (or inlines),
the caller's cached machine code still contains the old callee. So the project does not use
numba's in-tree cache (``__pycache__/*.nbi, *.nbc``): :func:`configure`, run by
``dynamics/__init__.py`` before any kernel is decorated, points numba's cache at a folder
keyed by a SHA-256 of every kernel source file (:func:`kernel_sources`: the ``.py`` files of
``dynamics/``, ``envs/`` and ``benchmarks/`` that decorate a numba function). An edit of any
of them (a kernel, or a constant of a kernel file) gives a new folder, so every kernel is
compiled afresh; undoing the edit finds the old folder again.

The folder is ``$RODSLEEVE_CACHE_DIR/numba/<key>`` (default ``$XDG_CACHE_HOME/rodsleeve``,
else ``~/.cache/rodsleeve``). How numba picks it: the first cache locator numba tries,
``UserProvidedCacheLocator`` (``numba/core/caching.py``), is used whenever
``numba.config.CACHE_DIR`` is set when the function is *decorated* (numba reads
``NUMBA_CACHE_DIR`` into it when numba is imported and when its config is reloaded), so
:func:`configure` sets the environment variable (numba not yet imported; child processes
inherit it and compute the same key) and, if numba is already imported, its config too.
A ``NUMBA_CACHE_DIR`` set by the user wins (no key then: the user owns staleness);
``RODSLEEVE_NUMBA_CACHE=0`` turns this module off (numba's defaults).

Rule for contributors: a constant that a kernel reads must live in a kernel file (numba
freezes globals at compile time), or its file must be added to :data:`EXTRA_SOURCES`.
``rodsleeve cache info`` shows the folder and the key; ``rodsleeve cache clear`` removes
every cached kernel. Imports nothing heavy.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import re
import sys
import threading
import time

__all__ = [
    "KERNEL_PACKAGES",
    "cache_dir",
    "cache_root",
    "configure",
    "first_run_notice",
    "kernel_sources",
    "source_key",
]

#: The packages whose kernel files key the cache.
KERNEL_PACKAGES = ("dynamics", "envs", "benchmarks")
#: Files that key the cache although they need not decorate a kernel (relative to the project
#: root): the facade ``dynamics/model.py`` decorates none but decides which kernel each name
#: that ``dynamics/integrators.py`` and ``envs/_kernels.py`` import from it is; the model's
#: layout module holds the index constants (``SET_*``, ``PARAM_*``, ``_NODE_ROWS``) that the
#: kernels of other files freeze at compile time, listed here so that it keys the cache even
#: if its one kernel (``_work_size``) moves.
EXTRA_SOURCES: tuple = ("dynamics/model.py", "dynamics/model_layout.py")
#: A numba decorator at the start of a line (``@numba.njit``, ``@nb.njit``, ``@njit``, ...).
_DECORATOR = re.compile(
    r"^\s*@\s*(?:numba\.|nb\.)?(?:njit|jit|vectorize|guvectorize|cfunc|stencil)\b", re.M
)
#: Environment variable that marks a ``NUMBA_CACHE_DIR`` set by this module.
_MARK = "RODSLEEVE_NUMBA_CACHE_DIR_SET"
_ROOT = pathlib.Path(__file__).resolve().parents[1]


def kernel_sources(root=None, packages=KERNEL_PACKAGES) -> list:
    """The kernel source files (sorted paths): every ``.py`` file of ``packages`` under
    ``root`` (default: the project root) with a numba decorator, and :data:`EXTRA_SOURCES`."""
    root = pathlib.Path(root) if root is not None else _ROOT
    out = []
    for pkg in packages:
        for f in sorted((root / pkg).glob("*.py")):
            try:
                text = f.read_text(encoding="utf-8", errors="replace")
            except OSError:
                continue
            if _DECORATOR.search(text):
                out.append(f)
    out += [root / p for p in EXTRA_SOURCES if (root / p).is_file() and root / p not in out]
    return sorted(out)


def source_key(root=None, packages=KERNEL_PACKAGES) -> str:
    """16 hex digits of the SHA-256 of the kernel sources (their names and contents)."""
    root = pathlib.Path(root) if root is not None else _ROOT
    h = hashlib.sha256()
    for f in kernel_sources(root, packages):
        h.update(str(f.relative_to(root)).encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def cache_root() -> pathlib.Path:
    """The folder that holds one subfolder per key."""
    base = os.environ.get("RODSLEEVE_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = os.path.join(xdg, "rodsleeve")
    return pathlib.Path(base) / "numba"


def cache_dir(root=None, packages=KERNEL_PACKAGES) -> pathlib.Path:
    """The cache folder of the current kernel sources."""
    return cache_root() / source_key(root, packages)


def configure(root=None, packages=KERNEL_PACKAGES) -> pathlib.Path | None:
    """Point numba's cache at :func:`cache_dir` (see the module docstring); return the folder,
    or None when the user's ``NUMBA_CACHE_DIR`` or ``RODSLEEVE_NUMBA_CACHE=0`` rules.
    ``root``/``packages``: the sources that key it (default: this project's)."""
    if os.environ.get("RODSLEEVE_NUMBA_CACHE", "1") == "0":
        return None
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user and os.environ.get(_MARK) != user:
        return None
    try:
        folder = cache_dir(root, packages)
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # unwritable home: numba's defaults
        return None
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    os.environ[_MARK] = str(folder)
    numba = sys.modules.get("numba")
    if numba is not None:  # numba imported first: its config was already read
        numba.config.CACHE_DIR = str(folder)
    return folder


def cached_kernels(folder=None) -> int:
    """The number of kernels with an index file in ``folder`` (default: the current one)."""
    folder = pathlib.Path(folder) if folder is not None else cache_dir()
    if not folder.is_dir():
        return 0
    return sum(1 for _ in folder.rglob("*.nbi"))


class _Notice:
    """Prints the first-run notice after ``delay_s`` if the command is still running, and on a
    terminal the count of kernels compiled so far."""

    def __init__(self, folder, delay_s=2.0, stream=None):
        self.folder = folder
        self.stream = stream or sys.stderr
        self.t0 = time.monotonic()
        self.shown = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(delay_s,), daemon=True)
        self._thread.start()

    def _run(self, delay_s):
        if self._stop.wait(delay_s):
            return
        tty = getattr(self.stream, "isatty", lambda: False)()
        try:
            self.stream.write("rodsleeve: compiling kernels (first run only, about a minute)"
                              + ("" if tty else "\n"))
            self.stream.flush()
        except (OSError, ValueError):
            return
        self.shown = True
        while tty and not self._stop.wait(1.0):
            n = cached_kernels(self.folder)
            try:
                self.stream.write(f"\rrodsleeve: compiling kernels (first run only, about a "
                                  f"minute): {n} compiled, {time.monotonic() - self.t0:.0f} s")
                self.stream.flush()
            except (OSError, ValueError):
                return

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=2.0)
        if self.shown and getattr(self.stream, "isatty", lambda: False)():
            try:
                self.stream.write("\n")
                self.stream.flush()
            except (OSError, ValueError):
                pass


def first_run_notice(delay_s: float = 2.0):
    """A running :class:`_Notice` when the current cache folder holds no compiled kernel
    (the first run after an install or an edit of a kernel), else None. Call ``stop()`` on
    it when the command ends."""
    folder = pathlib.Path(os.environ.get("NUMBA_CACHE_DIR") or cache_dir())
    if os.environ.get("RODSLEEVE_NUMBA_CACHE", "1") == "0" or cached_kernels(folder):
        return None
    return _Notice(folder, delay_s)
