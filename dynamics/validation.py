"""Argument checks shared by every layer.

Every public entry point of the project checks its physical inputs here, so that bad input
always gives the same kind of message: a :class:`ValueError` that names the parameter, its
value and the allowed range, never a NaN, a hang or a silent clip.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

__all__ = ["check_real", "check_int", "check_choice"]


def _interval(low, high, low_open, high_open) -> str:
    if low is None and high is None:
        return "any finite number"
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    if low is None:
        return f"{'<' if high_open else '<='} {high:g}"
    left = "(" if low_open else "["
    right = ")" if high_open else "]"
    return f"in {left}{low:g}, {high:g}{right}"


def check_real(
    name: str,
    value,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and the range.

    ``low``/``high`` are the bounds (``None`` for unbounded); ``low_open``/``high_open``
    exclude the bound itself. NaN and infinities are always rejected.
    """
    # the allowed range is written out only for a message: the common, valid call stays cheap
    # (simulate checks every control value on its output grid)
    suffix = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, Real):
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(
                f"{name} = {value!r} is not a number; allowed: finite, "
                f"{_interval(low, high, low_open, high_open)}{suffix}"
            ) from None
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} = {x} is not finite; allowed: finite, "
                         f"{_interval(low, high, low_open, high_open)}{suffix}")
    bad = (
        (low is not None and (x < low or (low_open and x == low)))
        or (high is not None and (x > high or (high_open and x == high)))
    )
    if bad:
        raise ValueError(f"{name} = {x:g}{suffix} is out of range; allowed: "
                         f"{_interval(low, high, low_open, high_open)}{suffix}")
    return x


def check_int(name: str, value, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int in ``[low, high]`` or raise ``ValueError``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        if isinstance(value, Real) and math.isfinite(float(value)) and float(value).is_integer():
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
