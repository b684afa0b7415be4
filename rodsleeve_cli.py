"""The ``rodsleeve`` command line: a thin dispatcher over the subcommands of each layer.

Each layer registers its subcommands with an ``add_*_parser(s)(subparsers)`` function that
imports nothing heavy; the work (numba kernels, Gymnasium, torch) is imported when a
command runs. Every subcommand's parser is a :class:`CommandParser`, so that

- every help shows the defaults (argparse's ``ArgumentDefaultsHelpFormatter``);
- a usage error (unknown option, bad choice, missing argument) is one line on stderr,
  exit status 2;
- a ``ValueError`` from argument validation (a bad number, a bad path, a size over its bound)
  is one line naming the parameter, exit status 2 (``RODSLEEVE_DEBUG=1`` shows the
  traceback); an ``OSError`` while writing (a full disk, a permission change) is one line,
  exit status 2;
- a closed output pipe (``rodsleeve path ... | head -3``) ends quietly, exit status 141
  (128 + SIGPIPE, as a shell tool killed by SIGPIPE);
- on the first run after an install or an edit of a kernel, a one-line notice says that the
  numba kernels are being compiled, with the count of kernels compiled so far on a terminal
  (:mod:`dynamics._numba_cache`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

#: (module, function) pairs that register subcommands; missing modules are skipped so that a
#: partial installation still serves the commands it has.
_REGISTRARS = (
    ("dynamics.cli_oracle", "add_oracle_parsers"),
    ("dynamics.cli_simulate", "add_simulate_parser"),
    ("training.cli_demo", "add_demo_parser"),
    ("training.cli_training", "add_training_parsers"),
    ("training.cli_experiments", "add_experiment_parsers"),
    ("benchmarks.cli", "add_bench_parser"),
    ("dynamics.cli_cache", "add_cache_parser"),
)

#: Commands that compile no kernel (no compile notice).
_NO_KERNELS = ("cache",)

from dynamics.cli_parser import (  # noqa: E402,F401  (re-exported: rodsleeve_cli.X)
    EXIT_BROKEN_PIPE,
    CommandParser,
    HelpFormatter,
)
from dynamics.cli_parser import quiet_broken_pipe as _quiet_broken_pipe  # noqa: E402


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("rodsleeve")
    except Exception:  # not installed (a source checkout on PYTHONPATH)
        import re
        from pathlib import Path

        toml = Path(__file__).resolve().parent / "pyproject.toml"
        m = re.search(r'^version = "([^"]+)"', toml.read_text(), re.M) if toml.exists() else None
        return m.group(1) if m else "unknown"


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(
        prog="rodsleeve",
        description="An elastic rod pushed into a tilted sliding sleeve (Bosi et al., PRE 2016): "
        "closed-form equilibria and stability, dynamics, environments and agents. Angles in "
        "degrees, lengths in units of lbar, loads p = P/(k lbar), time in T0 = lbar^2 sqrt(gamma/B).",
    )
    parser.add_argument("--version", action="version", version=f"rodsleeve {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=CommandParser)
    for module, func in _REGISTRARS:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:  # a layer not present in this checkout
            if exc.name != module:
                raise
            continue
        getattr(mod, func)(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except BrokenPipeError:  # --help into a closed pipe
        return _quiet_broken_pipe()
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    notice = None
    if args.command not in _NO_KERNELS:
        from dynamics import _numba_cache

        notice = _numba_cache.first_run_notice()
    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's final flush
        return rc
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except (ValueError, OSError) as exc:
        if os.environ.get("RODSLEEVE_DEBUG"):
            raise
        what = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if isinstance(exc, OSError) and exc.filename and str(exc.filename) not in what:
            what += f": {exc.filename}"
        print(f"rodsleeve {args.command}: {what}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rodsleeve {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if notice is not None:
            notice.stop()


if __name__ == "__main__":
    sys.exit(main())
