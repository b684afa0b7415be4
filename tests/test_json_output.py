"""Every ``--json`` output is strict JSON (RFC 8259): no ``NaN`` or ``Infinity``, which
strict parsers reject; a quantity that does not apply is ``null``."""

import json
import math

import numpy as np
import pytest

import rodsleeve_cli
from dynamics.jsonio import dumps, jsonable


def _strict_loads(text):
    def refuse(name):
        raise ValueError(f"non-JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_jsonable_maps_numpy_and_non_finite_values():
    obj = {1: np.float64("nan"), "a": (np.int64(3), np.array([1.5, np.inf])), "b": np.bool_(1),
           "c": -math.inf, "d": "text"}
    assert jsonable(obj) == {"1": None, "a": [3, [1.5, None]], "b": True, "c": None,
                             "d": "text"}
    assert _strict_loads(dumps(obj)) == jsonable(obj)
    with pytest.raises(ValueError):  # what jsonable does not map is still refused
        _strict_loads(json.dumps({"x": float("nan")}))


@pytest.mark.parametrize("argv", [
    ["demo", "--frames", "40"],  # Restabilize: no tracking error
    ["demo", "--env", "RodSleeve/Track-v0", "--frames", "40"],  # Track: no restabilize time
    ["simulate", "--q", "0.3", "--alpha-deg", "35", "--p-final", "0.9", "--ramp-time", "5",
     "--t-end", "30"],  # ends at an ejection event
    ["equilibria", "--q", "0.7", "--alpha-deg", "5.49", "--p", "0.29"],
    ["alpha-max", "--q", "0.3"],
])
def test_json_outputs_are_strict(argv, tmp_path, capsys):
    extra = ["--out", str(tmp_path / "out")] if argv[0] == "demo" else []
    if argv[0] == "simulate":
        extra = ["--out", str(tmp_path / "traj.csv")]
    rc = rodsleeve_cli.main(argv + extra + ["--json"])
    assert rc == 0
    out = capsys.readouterr().out
    payload = _strict_loads(out)
    assert isinstance(payload, dict) and payload
