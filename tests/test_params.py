"""The physical parameters dataclass: derived values, presets and bad input."""

import dataclasses
import math

import pytest

from dynamics.params import RodSleeveParameters, q_from_spring_stiffness, spring_stiffness_from_q


def test_prototype_matches_the_paper():
    # paper Sec. III.C: B = 2.70 N m^2, k = 225 N/m, lbar = 0.47 m gives q = 0.52, 0.45 m q = 0.45
    assert RodSleeveParameters.prototype(0.47).q == pytest.approx(0.52, abs=0.005)
    # (0.456 exactly: the paper quotes it as q = 0.45)
    assert RodSleeveParameters.prototype(0.45).q == pytest.approx(0.45, abs=0.01)
    proto = RodSleeveParameters.prototype(0.47, tilt_deg=12.0)
    assert proto.tilt == pytest.approx(math.radians(12.0))
    assert proto.mass_density == pytest.approx(0.3925)


def test_derived_values_are_derived():
    p = RodSleeveParameters(bending_stiffness=2.0, spring_stiffness=300.0, outside_length=0.5,
                            inside_length=0.1, mass_density=0.4, tilt=0.2)
    assert p.q == pytest.approx(16 * 300.0 * 0.5**3 / (27 * math.pi**2 * 2.0), rel=1e-15)
    assert p.T0 == pytest.approx(0.5**2 * math.sqrt(0.4 / 2.0), rel=1e-15)
    assert p.Omega == pytest.approx(2 * math.pi / p.T0, rel=1e-15)
    assert p.lhat == pytest.approx(0.2)
    assert p.full_insertion_load == pytest.approx(1 / math.cos(0.2))
    assert p.force_from_p(p.p_from_force(12.0)) == pytest.approx(12.0)
    # a changed field changes every derived value (nothing is stored)
    stiffer = dataclasses.replace(p, spring_stiffness=600.0)
    assert stiffer.q == pytest.approx(2 * p.q)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.tilt = 0.3


def test_dimensionless_constructor_round_trip():
    for q in (0.05, 0.3, 1.2):
        p = RodSleeveParameters.from_dimensionless(q, math.radians(20), 0.5)
        assert p.q == pytest.approx(q, rel=1e-15) and p.T0 == 1.0 and p.lhat == 0.5
        assert q_from_spring_stiffness(spring_stiffness_from_q(q)) == pytest.approx(q, rel=1e-15)


@pytest.mark.parametrize("field,value", [
    ("bending_stiffness", 0.0), ("spring_stiffness", -1.0), ("outside_length", math.nan),
    ("inside_length", -0.1), ("mass_density", math.inf), ("tilt", math.pi / 2), ("tilt", -0.1),
])
def test_bad_fields_name_the_parameter(field, value):
    kwargs = dict(bending_stiffness=1.0, spring_stiffness=1.0, outside_length=1.0,
                  inside_length=0.5, mass_density=1.0, tilt=0.1)
    kwargs[field] = value
    with pytest.raises(ValueError, match=rf"^{field} = .*allowed"):
        RodSleeveParameters(**kwargs)


def test_bad_dimensionless_input():
    with pytest.raises(ValueError, match="^q = "):
        RodSleeveParameters.from_dimensionless(0.0)
    with pytest.raises(ValueError, match="^alpha = "):
        RodSleeveParameters.from_dimensionless(0.3, 2.0)
    with pytest.raises(ValueError, match="^lhat = "):
        RodSleeveParameters.from_dimensionless(0.3, 0.1, -1.0)
