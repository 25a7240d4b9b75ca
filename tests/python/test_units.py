"""Unit strings are parsed once into SI floats of the expected dimension."""

import math

import pytest

from contactroll.units import UnitError, to_si, to_si_list


@pytest.mark.parametrize(
    ("value", "unit", "expected"),
    [
        ("500 m/min", "m/s", 500 / 60),
        ("3 kN", "N", 3000.0),
        ("125 us", "s", 125e-6),
        ("14.8 um", "m", 14.8e-6),
        ("5 kN*s/m", "N*s/m", 5000.0),
        ("5 kN s/m", "N*s/m", 5000.0),
        ("1.2 t", "kg", 1200.0),
        ("1.39 g/cm^3", "kg/m^3", 1390.0),
        ("90 deg", "rad", math.pi / 2),
        ("70 %", "1", 0.7),
        (3000, "N", 3000.0),
        (2.5, "m", 2.5),
        ("3000", "N", 3000.0),
    ],
)
def test_numbers_and_unit_strings_become_si(value, unit, expected):
    assert to_si(value, unit) == pytest.approx(expected, rel=1e-12)


def test_angular_frequencies_are_divided_by_two_pi():
    assert to_si("60 rpm", "Hz") == pytest.approx(1.0)
    assert to_si(f"{2 * math.pi} rad/s", "Hz") == pytest.approx(1.0)
    assert to_si("10 Hz", "Hz") == 10.0


def test_wrong_dimension_names_field_value_and_expected_unit():
    with pytest.raises(UnitError) as info:
        to_si("3 kg", "N", "drive.force_set")
    assert str(info.value) == 'drive.force_set: "3 kg" is not a force (expected N)'


@pytest.mark.parametrize("value", ["nan", float("nan"), "nan N"])
def test_nan_is_refused(value):
    with pytest.raises(UnitError, match="is not a number"):
        to_si(value, "N", "drive.force_set")


@pytest.mark.parametrize("value", [True, None, [1.0], {"a": 1}])
def test_non_numbers_are_refused(value):
    with pytest.raises(UnitError, match="is not a number or a unit string"):
        to_si(value, "N", "f")


@pytest.mark.parametrize("value", ["3 foo", "3 +", "kN kN ("])
def test_unreadable_strings_are_refused_in_one_line(value):
    with pytest.raises(UnitError) as info:
        to_si(value, "N", "f")
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(f'f: "{value}" is not a quantity')


def test_infinity_passes_through_for_the_range_check():
    assert to_si("inf", "N") == math.inf
    assert to_si(math.inf, "N") == math.inf


def test_lists_convert_element_by_element_and_name_the_element():
    assert to_si_list(["150 mm", 0.5, "1 m"], "m", "nip.radius") == [0.15, 0.5, 1.0]
    with pytest.raises(UnitError) as info:
        to_si_list(["150 mm", "2 s"], "m", "nip.radius")
    assert str(info.value).startswith('nip.radius[1]: "2 s" is not a length')
    with pytest.raises(UnitError, match="is not a list"):
        to_si_list("1 m", "m", "nip.radius")
