"""The checks of the ``[drive]`` table between its fields: which fields a drive type takes
and whether the conventional drive's geometry is consistent (crates/dynamics/src/drive).

The fields and their ranges are rows of :data:`contactroll.parameters.PARAMETERS` (the
``kinds`` of a drive row are the drive types that take it); :mod:`contactroll.scenario`
turns each problem returned here into a one-line error naming the field.
"""

from __future__ import annotations

from typing import Any

from .parameters import DRIVE_TYPES, section_parameters

__all__ = ["foreign_fields", "drive_problems", "PLACES_OF"]

#: Where the play may sit, per conventional drive type (a cylinder has no nut).
PLACES_OF = {
    "pneumatic": ("drive_slider", "roll_bearing"),
    "hydraulic": ("drive_slider", "roll_bearing"),
    "spindle_spring": ("drive_slider", "roll_bearing", "spindle_nut"),
}


def foreign_fields(data: Any) -> list[tuple[str, str]]:
    """``(key, reason)`` for each field of the raw ``[drive]`` table that belongs to other
    drive types than the one given. A value equal to the field's default passes (it is every
    type's, and a validated scenario written back carries every default)."""
    if not isinstance(data, dict):
        return []
    kind = data.get("type", "linear_motor")
    if kind not in DRIVE_TYPES:
        return []  # the choice validator names the type
    problems = []
    for p in section_parameters("drive"):
        if not p.kinds or kind in p.kinds or p.key not in data:
            continue
        if data[p.key] == p.default:
            continue
        problems.append(
            (
                p.key,
                f"is a field of a {' or '.join(p.kinds)} drive, not of drive.type = '{kind}'",
            )
        )
    return problems


def drive_problems(drive: Any) -> list[tuple[str, str]]:
    """``(key, reason)`` for each inconsistency between the validated drive's fields (SI)."""
    kind = drive.type
    if kind == "linear_motor":
        return []
    problems = []
    if drive.backlash_place not in PLACES_OF[kind]:
        problems.append(
            (
                "backlash_place",
                f"'{drive.backlash_place}' is not a place of a {kind} drive "
                f"(one of {', '.join(PLACES_OF[kind])})",
            )
        )
    if drive.breakaway_friction and drive.breakaway_friction < drive.coulomb_friction:
        problems.append(
            (
                "breakaway_friction",
                f"{drive.breakaway_friction:g} N is below drive.coulomb_friction = "
                f"{drive.coulomb_friction:g} N (allowed range [coulomb_friction, inf) N)",
            )
        )
    if kind in PLACES_OF and kind != "spindle_spring":
        if not drive.rod < drive.bore:
            problems.append(
                (
                    "rod",
                    f"{drive.rod:g} m is not smaller than drive.bore = {drive.bore:g} m "
                    "(allowed range [0, bore) m)",
                )
            )
        if drive.stroke_position > drive.stroke:
            problems.append(
                (
                    "stroke_position",
                    f"{drive.stroke_position:g} m is beyond drive.stroke = {drive.stroke:g} m "
                    "(allowed range [0, stroke] m)",
                )
            )
    return problems
