"""Strict JSON for every ``--json`` output and every JSON file the project writes.

Python's ``json`` writes ``NaN`` and ``Infinity``, which are not JSON (RFC 8259) and which
strict parsers (``jq``, JavaScript, ``json.loads(..., parse_constant=...)``) reject. Here a
non-finite float becomes ``null``, numpy arrays become lists and numpy scalars Python
numbers; ``dumps`` then refuses any NaN left (``allow_nan=False``).
"""

from __future__ import annotations

import json
import math

__all__ = ["jsonable", "dumps"]


def jsonable(obj):
    """``obj`` with dict keys as strings, tuples and arrays as lists, numpy scalars as Python
    numbers and non-finite floats as ``None``; other objects are returned unchanged."""
    import numpy as np  # here, so that the command line's registration stays light

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def dumps(obj, **kwargs) -> str:
    """``json.dumps(jsonable(obj), allow_nan=False, **kwargs)``; objects JSON cannot hold
    are written as their ``str`` (override with ``default=``)."""
    kwargs.setdefault("default", str)
    return json.dumps(jsonable(obj), allow_nan=False, **kwargs)
