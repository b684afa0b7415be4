"""The ``rodsleeve`` command line (placeholder; subcommands are wired in by each layer)."""
import sys


def main(argv=None):
    print("rodsleeve: command line under construction", file=sys.stderr)
    return 0
