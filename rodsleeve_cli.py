"""The ``rodsleeve`` command line: a thin dispatcher over the subcommands of each layer.

Each layer registers its subcommands with an ``add_*_parser(s)(subparsers)`` function that
imports nothing heavy; the work (numba kernels, Gymnasium, torch) is imported when a
command runs. A ``ValueError`` from argument validation prints one line on stderr and exits
with status 2, like argparse's own usage errors (set ``RODSLEEVE_DEBUG=1`` for the traceback).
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
    ("envs.cli_envs", "add_env_parsers"),
    ("training.cli_training", "add_training_parsers"),
    ("benchmarks.cli", "add_bench_parser"),
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rodsleeve",
        description="An elastic rod pushed into a tilted sliding sleeve (Bosi et al., PRE 2016): "
        "closed-form equilibria and stability, dynamics, environments and agents. Angles in "
        "degrees, lengths in units of lbar, loads p = P/(k lbar), time in T0 = lbar^2 sqrt(gamma/B).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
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
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:
        if os.environ.get("RODSLEEVE_DEBUG"):
            raise
        print(f"rodsleeve {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
