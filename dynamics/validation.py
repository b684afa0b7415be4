"""Argument checks shared by every layer.

Every public entry point of the project checks its physical inputs here, so that bad input
always gives the same kind of message: a :class:`ValueError` that names the parameter, its
value and the allowed range, never a NaN, a hang or a silent clip.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

__all__ = ["check_real", "check_number", "check_int", "check_choice"]

#: Values that Python's ``float``/``int`` would read as numbers but that are not: a flag
#: (``True`` is not 1.0 here) and bytes. Text (``"0.3"``) is parsed here, for the command
#: line's arguments; the envs refuse it (``envs.arguments.check_number``).
_NOT_NUMBERS = (bool, np.bool_, bytes, bytearray)


def _value(x) -> str:
    """``x`` for a message: ``%g``, or every digit where ``%g`` would round it (``q =
    100.0001`` is out of [0.001, 100]; ``%g`` would print ``q = 100``)."""
    short = f"{x:g}"
    return short if float(short) == x else repr(float(x))


def _bound(x) -> str:
    """A range's end for a message: ``%g``, an integer in full (``2147483647``, not
    ``2.14748e+09``)."""
    if float(x).is_integer() and abs(x) < 1e16 and float(f"{x:g}") != x:
        return str(int(x))
    return f"{x:g}"


def _interval(low, high, low_open, high_open) -> str:
    if low is None and high is None:
        return "any finite number"
    if high is None:
        return f"{'>' if low_open else '>='} {_bound(low)}"
    if low is None:
        return f"{'<' if high_open else '<='} {_bound(high)}"
    left = "(" if low_open else "["
    right = ")" if high_open else "]"
    return f"in {left}{_bound(low)}, {_bound(high)}{right}"


def check_real(
    name: str,
    value,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
    note: str = "",
) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and the range.

    ``low``/``high`` are the bounds (``None`` for unbounded); ``low_open``/``high_open``
    exclude the bound itself. NaN and infinities are always rejected. ``unit`` follows the
    value and the range; ``note`` (what the range is) is written once, at the end.
    """
    # the allowed range is written out only for a message: the common, valid call stays cheap
    # (simulate checks every control value on its output grid)
    suffix = f" {unit}" if unit else ""
    tail = suffix + (f" ({note})" if note else "")
    if isinstance(value, _NOT_NUMBERS):
        raise ValueError(
            f"{name} = {value!r} is not a number; allowed: finite, "
            f"{_interval(low, high, low_open, high_open)}{tail}")
    if not isinstance(value, Real):
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(
                f"{name} = {value!r} is not a number; allowed: finite, "
                f"{_interval(low, high, low_open, high_open)}{tail}"
            ) from None
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} = {x} is not finite; allowed: finite, "
                         f"{_interval(low, high, low_open, high_open)}{tail}")
    bad = (
        (low is not None and (x < low or (low_open and x == low)))
        or (high is not None and (x > high or (high_open and x == high)))
    )
    if bad:
        raise ValueError(f"{name} = {_value(x)}{suffix} is out of range; allowed: "
                         f"{_interval(low, high, low_open, high_open)}{tail}")
    return x


def check_number(name: str, value, *args, **kwargs) -> float:
    """:func:`check_real` for the Python API, where text is not a number (``"0.3"`` is a
    ``ValueError``; the command line's parsers call :func:`check_real`, which reads it)."""
    if isinstance(value, (str, bytes, bytearray)):
        raise ValueError(f"{name} = {value!r} is a string; allowed: a number")
    return check_real(name, value, *args, **kwargs)


def check_int(name: str, value, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int in ``[low, high]`` or raise ``ValueError``."""
    if isinstance(value, _NOT_NUMBERS) or not isinstance(value, Integral):
        if not isinstance(value, _NOT_NUMBERS) and isinstance(value, Real) and math.isfinite(float(value)) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(
                f"{name} = {value!r} is not an integer; allowed: integer "
                f"{_interval(low, high, False, False)}"
            )
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        raise ValueError(
            f"{name} = {v} is out of range; allowed: integer {_interval(low, high, False, False)}"
        )
    return v


def check_choice(name: str, value, choices) -> str:
    """Return ``value`` if it is one of ``choices``, or raise ``ValueError`` listing them."""
    if value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: one of {listed}")
    return value
