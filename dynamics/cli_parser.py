"""The command line's parser classes, shared by ``rodsleeve`` (rodsleeve_cli.py) and the
packages' own ``python -m`` entry points (which may not import the top-level CLI: the layers
import downward only, tests/test_cli_package.py)."""

from __future__ import annotations

import argparse
import os
import re
import sys

__all__ = ["EXIT_BROKEN_PIPE", "HelpFormatter", "CommandParser", "quiet_broken_pipe"]

#: Exit status after a closed output pipe (128 + SIGPIPE).
EXIT_BROKEN_PIPE = 141


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults in every help (``(default: X)``), except for flags and unset options."""

    def _get_help_string(self, action):
        # identity, not ==: a default of 0 (== False) is shown
        d = action.default
        if d is None or d is False or d is argparse.SUPPRESS or isinstance(
            action, (argparse._StoreTrueAction, argparse._VersionAction, argparse._HelpAction)
        ):
            return action.help
        return super()._get_help_string(action)


class CommandParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (``rodsleeve path: error: ...``)
    and whose help shows the defaults."""

    #: what counts as a negative number (a value, not an option): argparse's own pattern
    #: (``-1``, ``-.5``) misses exponents and the IEEE words, so that ``--q -inf`` or
    #: ``--q -1e-3`` was "expected one argument" instead of the option's own range error
    NEGATIVE_NUMBER = re.compile(
        r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)
        # (no rodsleeve option looks like a negative number, so argparse takes these as values)
        self._negative_number_matcher = self.NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def quiet_broken_pipe() -> int:
    """After EPIPE: point stdout at /dev/null so that the interpreter's final flush does
    not raise again, and return :data:`EXIT_BROKEN_PIPE`."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return EXIT_BROKEN_PIPE
