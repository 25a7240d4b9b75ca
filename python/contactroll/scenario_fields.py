"""Scenario fields from parameter records: the pydantic field of each record, with the
validator that converts its value to SI and checks its range.

A validator raises :class:`FieldError` (one problem, ``sub`` appended to pydantic's location of
the field) or :class:`FieldErrors` (several, from the checks between fields); the scenario turns
them into one line each naming the field, the value and what is allowed.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from .parameters import REQUIRED, Parameter, display_unit
from .units import UnitError, show, to_si, to_si_list

#: The reason of a value whose unit depends on another field that is itself invalid.
NO_TARGET = "cannot be checked without a valid target"


class FieldError(ValueError):
    """Raised inside validators; ``sub`` is appended to pydantic's location of the error."""

    def __init__(self, reason: str, sub: str = "") -> None:
        self.reason = reason
        self.sub = sub
        super().__init__(reason)


class FieldErrors(ValueError):
    """Several :class:`FieldError` of one validator (the checks between fields), each
    reported on its own line."""

    def __init__(self, errors: list[FieldError]) -> None:
        self.errors = errors
        super().__init__("; ".join(e.reason for e in errors))


# -- value validators built from parameter records ----------------------------------------


def _unit_text(unit: str) -> str:
    return "" if unit in ("", "1") else f" {display_unit(unit)}"


def check_range(p: Parameter, raw: Any, value: float, unit: str, sub: str = "") -> None:
    if p.range is not None and not p.range.contains(value):
        extra = ""
        if isinstance(raw, str):
            extra = f" (= {value:g}{_unit_text(unit)})"
        raise FieldError(
            f"{show(raw)}{extra} is outside the allowed range {p.range}{_unit_text(unit)}", sub
        )


def to_float(p: Parameter, raw: Any, unit: str, sub: str = "") -> float:
    try:
        value = to_si(raw, unit)
    except UnitError as exc:
        raise FieldError(exc.reason + _range_hint(p, unit), sub) from None
    check_range(p, raw, value, unit, sub)
    return value


def _range_hint(p: Parameter, unit: str) -> str:
    if p.range is None or p.range.unbounded:
        return ""
    return f"; allowed range {p.range}{_unit_text(unit)}"


def _float_validator(p: Parameter, unit: str | None = None):
    u = p.unit if unit is None else unit

    def check(raw: Any) -> Any:
        if raw is None and p.default is None:
            return None
        return to_float(p, raw, u)

    return check


def preconverted_validator(p: Parameter):
    """For target-dependent units: the model validator has already converted the value."""

    def check(raw: Any) -> Any:
        if raw is None and p.default is None:
            return None
        if p.kind == "float_list":
            if isinstance(raw, (list, tuple)) and all(
                isinstance(v, float) and not isinstance(v, bool) for v in raw
            ):
                return list(raw)
        elif isinstance(raw, float):
            return raw
        raise FieldError(f"{show(raw)} {NO_TARGET}")

    return check


def _int_validator(p: Parameter):
    def check(raw: Any) -> Any:
        if isinstance(raw, float) and raw.is_integer():
            raw = int(raw)
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise FieldError(f"{show(raw)} is not an integer (allowed range {p.range})")
        check_range(p, raw, float(raw), "1")
        return raw

    return check


def _bool_validator(p: Parameter):
    def check(raw: Any) -> Any:
        if raw is None and p.default is None:
            return None
        if not isinstance(raw, bool):
            raise FieldError(f"{show(raw)} is not true or false")
        return raw

    return check


def _str_validator(p: Parameter):
    def check(raw: Any) -> Any:
        if not isinstance(raw, str):
            raise FieldError(f"{show(raw)} is not a string")
        return raw

    return check


def choice_validator(p: Parameter, choices: tuple[str, ...] | None = None):
    allowed = p.choices if choices is None else choices

    def check(raw: Any) -> Any:
        if raw is None and p.default is None:
            return None
        if raw not in allowed:
            raise FieldError(f"{show(raw)} is not one of {', '.join(allowed)}")
        return raw

    return check


def _list_validator(p: Parameter):
    def check(raw: Any) -> Any:
        if raw is None and p.default is None:
            return None
        try:
            values = to_si_list(raw, p.unit)
        except UnitError as exc:
            raise FieldError(exc.reason + _range_hint(p, p.unit), exc.field) from None
        if not values:
            raise FieldError("is empty (give at least one value)")
        for i, (r, v) in enumerate(zip(raw, values, strict=True)):
            check_range(p, r, v, p.unit, f"[{i}]")
        return values

    return check


def _pair(p: Parameter, raw: Any, sub: str = "") -> tuple[float, float]:
    if isinstance(raw, (str, bytes)) or not isinstance(raw, (list, tuple)) or len(raw) != 2:
        raise FieldError(f"{show(raw)} is not a pair [lo, hi] in {display_unit(p.unit)}", sub)
    lo = to_float(p, raw[0], p.unit, f"{sub}[0]")
    hi = to_float(p, raw[1], p.unit, f"{sub}[1]")
    if not hi > lo:
        raise FieldError(
            f"[{lo:g}, {hi:g}] {display_unit(p.unit)} is empty (the second value must be larger)",
            sub,
        )
    return (lo, hi)


def _window_validator(p: Parameter):
    def check(raw: Any) -> Any:
        if raw is None and p.default is None:
            return None
        return _pair(p, raw)

    return check


def _windows_validator(p: Parameter):
    def check(raw: Any) -> Any:
        if isinstance(raw, (str, bytes)) or not isinstance(raw, (list, tuple)):
            raise FieldError(f"{show(raw)} is not a list of [t0, t1] windows")
        return [_pair(p, w, f"[{i}]") for i, w in enumerate(raw)]

    return check


_TYPES = {
    "float": float,
    "int": int,
    "bool": bool,
    "str": str,
    "choice": str,
    "float_list": list[float],
    "window": tuple[float, float],
    "windows": list[tuple[float, float]],
    "band": tuple[float, float],
}


def field_spec(p: Parameter, *, validator=None, annotation=None, required: bool | None = None):
    """(annotation, default) for ``create_model`` from a parameter record."""
    if validator is None:
        validator = {
            "float": _float_validator,
            "int": _int_validator,
            "bool": _bool_validator,
            "str": _str_validator,
            "choice": choice_validator,
            "float_list": _list_validator,
            "window": _window_validator,
            "band": _window_validator,
            "windows": _windows_validator,
        }[p.kind](p)
    ann = annotation if annotation is not None else _TYPES[p.kind]
    if p.default is None:
        ann = ann | None
    is_required = (p.default is REQUIRED) if required is None else required
    default: Any = ... if is_required else p.default
    if isinstance(default, tuple) and p.kind == "windows":
        default = []
    return (
        Annotated[ann, BeforeValidator(validator), Field(description=p.description)],
        default,
    )


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
