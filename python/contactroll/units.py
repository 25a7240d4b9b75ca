"""Unit strings in, SI floats out.

A scenario quantity is a plain number (already SI) or a unit string read by pint
(``"500 m/min"``, ``"3 kN"``, ``"125 us"``). Each is converted once, when the file loads, into
an SI float of the expected dimension. Errors are :class:`UnitError` with one line naming the
field, the value and the expected unit::

    drive.force_set: "3 kg" is not a force (expected N)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pint

__all__ = ["UnitError", "to_si", "to_si_list", "dimension_name"]


@cache
def _registry() -> pint.UnitRegistry:
    # pint takes ~0.3 s to import and build its registry: only unit strings need it, so a
    # scenario in plain SI numbers (every shipped one) never loads it.
    import pint

    ureg = pint.UnitRegistry()
    for alias in ALIASES:
        ureg.define(alias)
    return ureg


def __getattr__(name: str) -> Any:
    if name == "ureg":  # the registry, built on first use
        return _registry()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Units the paper and the trade write that pint does not know (definitions in pint's syntax).
ALIASES = ("mpm = meter / minute",)

# Names used in messages: "is not a force (expected N)".
_DIMENSION_NAMES = {
    "N": "a force",
    "m": "a length",
    "s": "a time",
    "Hz": "a frequency",
    "kg": "a mass",
    "m/s": "a speed",
    "kg/m^3": "a density",
    "N/m": "a stiffness or line load",
    "Pa": "a pressure",
    "N*s/m": "a damping constant",
    "N/s": "a force rate",
    "N*s": "an impulse",
    "m*s": "a displacement impulse",
    "rad": "an angle",
    "1": "a pure number",
}


class UnitError(ValueError):
    """A value that is not a number of the expected dimension.

    Attributes
    ----------
    field : str
        Dotted name of the field (may be empty when the caller adds it).
    value : Any
        The value as given.
    reason : str
        What is wrong, without the field name.
    """

    def __init__(self, field: str, value: Any, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{field}: {reason}" if field else reason)


def dimension_name(unit: str) -> str:
    """Human name of the dimension of an SI unit string (``"N"`` -> ``"a force"``)."""
    return _DIMENSION_NAMES.get(unit, f"in {unit}")


def show(value: Any) -> str:
    """A value as it would be written in the scenario file."""
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


@cache
def _expected(unit: str) -> pint.Unit:
    return _registry().parse_units("dimensionless" if unit == "1" else unit)


def _has_angle(q: pint.Quantity) -> bool:
    # pint treats the radian as 1, so "rad/s" and "rpm" would pass as Hz with a factor 2*pi
    # missing; detect angle units so frequencies can be divided by 2*pi.
    ureg = _registry()
    return any("radian" in str(ureg.get_root_units(name)[1]) for name, _ in q.unit_items())


def _is_quantity(value: Any) -> bool:
    # Duck-typed: checking isinstance(pint.Quantity) would import pint for every number.
    return hasattr(value, "magnitude") and hasattr(value, "units") and hasattr(value, "to")


def to_si(value: Any, unit: str, field: str = "") -> float:
    """Convert a number or a unit string into an SI float of the expected unit.

    Parameters
    ----------
    value : float, int, str or pint.Quantity
        A plain number (taken as SI), a string such as ``"3 kN"`` or ``"500 mpm"``
        (:data:`ALIASES`), or a pint Quantity of any registry. A string with a bare number
        (``"3"``) is taken as SI too. ``inf``/``"inf"`` pass through (range checks are
        the caller's); booleans are refused.
    unit : str
        Expected SI unit as pint reads it (``"N*s/m"``; ``"1"`` for a pure number).
    field : str, optional
        Dotted field name used in error messages.

    Returns
    -------
    float
        The value in ``unit``.

    Raises
    ------
    UnitError
        If the value is not a number, cannot be parsed, has the wrong dimension or is NaN.

    Notes
    -----
    Angular frequencies are converted to frequencies: ``"60 rpm"`` and ``"6.283 rad/s"`` are
    both 1 Hz for a field in Hz.
    """
    shown_unit = "1 (a pure number)" if unit == "1" else unit.replace("*", "·")
    if _is_quantity(value):  # from the caller's own registry: through its text
        value = f"{float(value.magnitude)!r} {value.units:D}"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UnitError(
            field, value, f"{show(value)} is not a number or a unit string (expected {shown_unit})"
        )
    if isinstance(value, (int, float)):
        result = float(value)
    else:
        import pint

        ureg = _registry()
        expected = _expected(unit)
        text = value.strip()
        try:
            q = ureg.Quantity(text)
        except Exception as exc:  # pint raises many kinds for bad strings
            reason = str(exc).strip() or "cannot be read"
            raise UnitError(
                field,
                value,
                f"{show(value)} is not a quantity ({reason}; expected {shown_unit})",
            ) from None
        if not isinstance(q, pint.Quantity):  # a bare number
            q = ureg.Quantity(q)
        if q.unitless and not list(q.unit_items()):
            result = float(q.magnitude)  # a number given as text: SI
        elif unit == "Hz" and _has_angle(q) and q.check("1/[time]"):
            result = float(q.to("rad/s").magnitude) / (2.0 * math.pi)
        else:
            try:
                result = float(q.to(expected).magnitude)
            except pint.DimensionalityError:
                raise UnitError(
                    field,
                    value,
                    f"{show(value)} is not {dimension_name(unit)} (expected {shown_unit})",
                ) from None
    if math.isnan(result):
        raise UnitError(field, value, f"{show(value)} is not a number (expected {shown_unit})")
    return result


def to_si_list(values: Any, unit: str, field: str = "") -> list[float]:
    """Convert a list of numbers or unit strings element by element.

    Parameters
    ----------
    values : sequence or pint.Quantity
        Numbers, unit strings or Quantities, or one Quantity of an array; each is converted
        with :func:`to_si`.
    unit : str
        Expected SI unit.
    field : str, optional
        Dotted field name; elements are reported as ``field[i]``.

    Returns
    -------
    list of float

    Raises
    ------
    UnitError
        If ``values`` is not a list or an element fails.
    """
    if _is_quantity(values) and hasattr(values.magnitude, "__len__"):
        values = list(values)  # an array Quantity: one Quantity per element
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise UnitError(field, values, f"{show(values)} is not a list (expected a list in {unit})")
    return [to_si(v, unit, f"{field}[{i}]" if field else f"[{i}]") for i, v in enumerate(values)]
