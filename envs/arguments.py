"""The envs' constructor arguments, each declared once: name, default, allowed values, meaning.

One :class:`Argument` row per keyword. The rows drive :class:`envs.base.EnvConfig`'s checks
(:meth:`Argument.check`: a ``ValueError`` naming the argument, its value and the allowed
range, through :mod:`dynamics.validation`), its signature and the argument tables of the task
classes' docstrings. The common rows are :data:`COMMON`; each task's own rows are in its
:class:`envs.tasks.TaskSpec`. Allowed values that depend on other arguments (the tilts
``alpha`` and ``alpha_range``: the usable tilts of ``q``; ``tilt_range`` against
``alpha_max(q)``) are derived by ``EnvConfig``; their rows state what the table can.

Imports nothing from :mod:`envs` (no cycle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dynamics.quasistatic import ALPHA_MIN
from dynamics.validation import check_choice, check_int, check_number

__all__ = ["Argument", "COMMON", "MODELS", "TILT_MIN", "TILT_MAX", "check_bool",
           "check_number", "check_pair"]

MODELS = ("quasistatic", "modal", "reference", "auto")
#: The tilts [rad] a tilt range may name: the quasi-static solver's smallest, and just below
#: a quarter turn.
TILT_MIN = ALPHA_MIN
TILT_MAX = 0.5 * math.pi - 1e-6




def check_pair(name, value, low, high, unit="", note=""):
    """A (lo, hi) pair or a scalar (lo = hi), each in [low, high]; strings are refused.
    ``note`` (what the range is) ends the message once."""
    if np.ndim(value) == 0:
        v = check_number(name, value, low, high, unit=unit, note=note)
        return v, v
    vals = list(value)
    if len(vals) != 2:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: a number or a pair "
                         f"(low, high) in [{low:g}, {high:g}] {unit}".rstrip()
                         + (f" ({note})" if note else ""))
    lo = check_number(f"{name}[0]", vals[0], low, high, unit=unit, note=note)
    hi = check_number(f"{name}[1]", vals[1], lo, high, unit=unit, note=note)
    return lo, hi


def _short(x):
    """``x`` for a docstring: ``1e-4``, ``1e4``, ``0.05``."""
    if x != 0 and not 1e-3 <= abs(x) < 1e4:
        mantissa, exponent = f"{x:e}".split("e")
        return f"{float(mantissa):g}e{int(exponent)}"
    return f"{x:g}"


def check_bool(name, value):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} = {value!r} is not allowed; allowed: True or False")


@dataclass(frozen=True)
class Argument:
    """One constructor argument.

    ``kind``: ``"real"`` (a number in ``[low, high]``, ``low_open``/``high_open`` excluding a
    bound; ``or_zero``: 0 is allowed too), ``"int"``, ``"pair"`` (a number or a range
    ``(lo, hi)`` in ``[low, high]``), ``"choice"`` (one of ``choices``), ``"bool"``,
    ``"weights"`` (a dict of numbers in ``[low, high]``, keys checked by ``EnvConfig``),
    ``"noise"`` (a number or one per observed entry, each in ``[low, high]``), or
    ``"derived"`` (checked by ``EnvConfig``; ``low``/``high`` the outer bounds, if any).
    ``none``: ``None`` is allowed (``EnvConfig`` derives the value; ``meaning`` says how).
    ``allowed``: the docstring's text where the bounds do not say it all.
    """

    name: str
    default: Any
    meaning: str
    kind: str = "real"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    or_zero: bool = False
    none: bool = False
    choices: tuple = ()
    allowed: str = ""

    def check(self, value, name: str | None = None):
        """``value`` checked (and converted) by the row, or ``ValueError``; ``name``
        overrides the argument's name in the message (an entry ``noise[3]``, an option)."""
        name = self.name if name is None else name
        if value is None and self.none:
            return None
        kind = self.kind
        if kind == "real" and self.or_zero:  # 0, or in [low, high]
            x = check_number(name, value, 0.0, self.high, high_open=self.high_open,
                             unit=self.unit)
            if 0.0 < x < self.low:
                raise ValueError(f"{name} = {x!r} {self.unit} is not allowed; allowed: "
                                 f"{self.bounds_text()}")
            return x
        if kind == "real":
            return self.check_entry(name, value)
        if kind == "int":
            return check_int(name, value, self.low, self.high)
        if kind == "pair":
            return check_pair(name, value, self.low, self.high, self.unit)
        if kind == "choice":
            return check_choice(name, value, self.choices)
        if kind == "bool":
            return check_bool(name, value)
        raise TypeError(f"argument {self.name!r} ({kind}) is checked by EnvConfig")

    def check_entry(self, name: str, value) -> float:
        """One number in the row's bounds (an argument, a weight, a noise entry)."""
        return check_number(name, value, self.low, self.high, low_open=self.low_open,
                     high_open=self.high_open, unit=self.unit)

    def bounds_text(self) -> str:
        """The allowed values from the bounds, e.g. ``"[0.05, 4] lbar"``, ``"> 0 lbar"``."""
        lo, hi = self.low, self.high
        if self.kind == "int":
            text = f"{lo}..{hi}"
        elif hi is None:
            text = f"{'>' if self.low_open else '>='} {_short(lo)}"
        else:
            text = (f"{'(' if self.low_open else '['}{_short(lo)}, {_short(hi)}"
                    f"{')' if self.high_open else ']'}")
        if self.or_zero:
            text = f"0 or {text}"
        return f"{text} {self.unit}".rstrip()

    def allowed_text(self) -> str:
        """The docstring's "allowed" column."""
        if self.allowed:
            return self.allowed
        if self.kind == "choice":
            return "|".join(self.choices)
        if self.kind == "bool":
            return "True|False"
        if self.kind == "pair":
            return self.bounds_text() + " or pair"
        if self.kind == "weights":
            return "dict of " + self.bounds_text()
        if self.kind == "noise":
            return self.bounds_text() + ", one or one per entry"
        return self.bounds_text()


#: The arguments of every task (each task's own rows: ``TaskSpec.arguments``).
COMMON = (
    Argument("q", 0.3, "stiffness ratio 16 k lbar^3 / (27 pi^2 B)", low=0.05, high=0.95),
    Argument("alpha", None, "tilt (Tilt: working tilt > alpha_max(q)); None: default",
             kind="derived", none=True, allowed="usable tilts [rad]"),
    Argument("lhat", 0.5, "inside length lhat / lbar", low=0.05, high=4.0, unit="lbar"),
    Argument("damping", 0.05, "viscous damping c [sqrt(gamma B)/lbar^2]", low=0.0, high=10.0),
    Argument("dt", 0.05, "control step", low=0.0, high=1.0, low_open=True, unit="T0"),
    Argument("model", "modal", "fidelity (auto: adaptive)", kind="choice", choices=MODELS),
    Argument("n_modes", None, "modes of the modal model; None: chosen for modes_tol "
             "(envs/spatial.py; 4 with time_tol = 0)", kind="int", low=1, high=32, none=True),
    Argument("modes_tol", 1e-3, "modal truncation error the chosen n_modes must meet",
             low=1e-6, high=0.1, unit="lbar"),
    Argument("time_tol", 1e-3, "error control of modal / auto's dynamic part; 0: fixed substeps",
             low=1e-12, high=0.1, or_zero=True, unit="lbar/T0"),
    Argument("tolerance", 1e-2, "tip error the dynamic part of model='auto' must meet",
             low=0.0, low_open=True, unit="lbar"),
    Argument("max_load_rate", 1.0, "load rate at a = 1", low=0.0, high=100.0, low_open=True,
             unit="1/T0"),
    Argument("reward_weights", None, "weights overriding the defaults (keys: the reward terms)",
             kind="weights", none=True, low=0.0, high=1e6),
    Argument("straight_tol", 0.01, "straightness of success", low=1e-4, high=0.1, unit="lbar"),
    Argument("settle_tol", 0.01, "vibration of success", low=1e-5, high=0.5, unit="lbar"),
    Argument("hold_time", None, "settling hold; None: half the axial period", low=0.0,
             high=1000.0, none=True, unit="T0"),
    Argument("validity_tol", 0.05, "quasistatic validity bound (auto: switch)", low=1e-4,
             high=10.0, unit="lbar"),
    Argument("jump_dwell", 1.0, "time beyond the saddle that counts as a jump", low=0.0,
             high=100.0, unit="T0"),
    Argument("load_margin", 0.25, "p_max as a fraction from p_goal to full insertion",
             low=0.0, high=0.9),
    Argument("alpha_range", None, "per-episode tilt range (lo, hi) [rad]", kind="derived",
             none=True, allowed="pair in the usable tilts"),
    Argument("reward_horizon", None, "H of the penalties; None: the registered time limit",
             low=0.0, high=1e6, low_open=True, none=True, unit="T0"),
    Argument("deviation_scale", 0.1, "deviation at which its penalty saturates", low=1e-4,
             high=10.0, unit="lbar"),
    Argument("action_delay", 0, "whole control steps between an action and its effect",
             kind="int", low=0, high=100, unit="steps"),
    Argument("observation_noise", 0.0, "std of Gaussian noise per observed entry",
             kind="noise", low=0.0, high=10.0),
)
