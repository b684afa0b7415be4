"""The shared argument checks (dynamics/validation.py): what is a number, and messages that
show the value and the range as they are."""

import numpy as np
import pytest

from dynamics.validation import check_int, check_real


@pytest.mark.parametrize("value", [True, False, np.True_, b"0.3", bytearray(b"0.3")])
def test_flags_and_bytes_are_not_numbers(value):
    with pytest.raises(ValueError, match=r"^q = .* is not a number; allowed: finite, in \[0, 1\]"):
        check_real("q", value, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"^n = .* is not an integer"):
        check_int("n", value, 0, 5)


def test_numbers_of_every_kind_and_command_line_text_are_read():
    assert check_real("q", np.float32(0.5), 0.0, 1.0) == 0.5
    assert check_real("q", np.array(0.25), 0.0, 1.0) == 0.25
    assert check_real("q", "0.3", 0.0, 1.0) == 0.3  # the command line's arguments
    assert check_int("n", np.int64(3), 0, 5) == 3 and check_int("n", 4.0, 0, 5) == 4


@pytest.mark.parametrize("value, shown", [(100.0001, "100.0001"), (0.0009999999, "0.0009999999"),
                                          (1e6, "1e+06")])
def test_a_value_just_outside_is_not_rounded_into_the_range(value, shown):
    with pytest.raises(ValueError) as exc:
        check_real("q", value, 1e-3, 100.0)
    assert str(exc.value) == f"q = {shown} is out of range; allowed: in [0.001, 100]"


def test_integer_bounds_are_written_in_full():
    with pytest.raises(ValueError, match=r"allowed: integer in \[0, 2147483647\]$"):
        check_int("seed", -1, 0, 2 ** 31 - 1)


def test_the_python_api_takes_no_text_for_a_number():
    """``check_number`` (the Python API: simulate, the oracle, the envs) refuses text that
    ``check_real`` (the command line's parsers) reads; before 2026-12-18 ``simulate("0.3",
    ...)`` and ``equilibria("0.7", ...)`` ran."""
    from dynamics.equilibrium import alpha_max, equilibria
    from dynamics.simulation import simulate
    from dynamics.validation import check_number

    with pytest.raises(ValueError, match=r"^q = '0.3' is a string; allowed: a number$"):
        check_number("q", "0.3", 0.0, 1.0)
    assert check_number("q", 0.3, 0.0, 1.0) == 0.3
    with pytest.raises(ValueError, match=r"^q = '0.7' is a string"):
        equilibria("0.7", 0.0958, 0.29)
    with pytest.raises(ValueError, match=r"^q = '0.3' is a string"):
        alpha_max("0.3")
    with pytest.raises(ValueError, match=r"^t_end = '0.2' is a string"):
        simulate(0.3, 0.3, 0.5, 0.0, p=0.3, t_end="0.2", n_modes=3)
    with pytest.raises(ValueError, match=r"^p = '0.3' is a string; allowed: a number \(at t = 0"):
        simulate(0.3, 0.3, 0.5, 0.0, p=lambda t: "0.3", t_end=0.2, n_modes=3)
