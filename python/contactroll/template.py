"""A scenario to start from: a commented TOML template written from the parameter table.

``contactroll new my-winder.toml --width "6 m" --speed "400 m/min" ...`` writes every
parameter of :data:`contactroll.parameters.PARAMETERS` with its meaning, unit, range and
default as a comment. The values the user gave are written as given (unit strings stay unit
strings); the values a file must have but the user did not give are the calibrated paper
winder's (docs/paper-winder.md), each marked ``PLACEHOLDER`` so it is not mistaken for a
property of the user's machine. The template is diameter first (``time.start_diameter``,
``time.duration``) and derives the nip tables from ``nip.material``.
"""

from __future__ import annotations

import math
import os
import tempfile
import textwrap
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .parameters import REQUIRED, SECTIONS, Parameter, display_unit, section_parameters
from .units import UnitError, show, to_si

__all__ = ["TemplateOption", "OPTIONS", "TemplateError", "scenario_template", "write_template"]


@dataclass(frozen=True)
class TemplateOption:
    """One option of ``contactroll new``: the parameter it fills and the paper winder's value
    used when it is not given."""

    name: str  # option without the dashes, with underscores ("core_diameter")
    parameter: str  # dotted parameter it sets
    unit: str  # SI unit the option is read in
    placeholder: Any  # the paper winder's value (docs/paper-winder.md)
    help: str
    diameter: bool = False  # given as a diameter, written as the radius parameter
    machine: bool = True  # a property of the machine (else a choice of the run)


#: The options of ``contactroll new``; their placeholders are the paper winder's.
OPTIONS: tuple[TemplateOption, ...] = (
    TemplateOption("width", "winding.width", "m", "10 m", "film width"),
    TemplateOption("speed", "winding.speed", "m/s", "500 m/min", "web speed"),
    TemplateOption("thickness", "winding.film_thickness", "m", "14.8 um", "film thickness"),
    TemplateOption(
        "core_diameter", "winding.core_radius", "m", "0.3 m", "core diameter", diameter=True
    ),
    TemplateOption("final_diameter", "winding.final_diameter", "m", "1.6 m", "full roll"),
    TemplateOption(
        "material", "nip.material", "", "PET", "film (PET, BOPP, PP, PE, PA, PAPER)", machine=False
    ),
    TemplateOption(
        "start_diameter",
        "time.start_diameter",
        "m",
        None,
        "diameter the run starts at (default: half the final diameter)",
    ),
    TemplateOption("duration", "time.duration", "s", "6 s", "length of the run", machine=False),
    TemplateOption("contact_roll_mass", "plant.contact_roll_mass", "kg", "1200 kg", "M_CW"),
    TemplateOption(
        "contact_roll_diameter",
        "plant.contact_roll_radius",
        "m",
        "0.3 m",
        "contact-roll diameter",
        diameter=True,
    ),
    TemplateOption("mill_roll_mass", "plant.mill_roll_mass", "kg", "2500 kg", "M_W without film"),
    TemplateOption("force", "drive.force_set", "N", "3 kN", "total pressing force"),
    TemplateOption(
        "line_load", "drive.line_load", "N/m", None, "pressing force per width (not with force)"
    ),
    TemplateOption(
        "damping_constant",
        "drive.damping_constant",
        "N*s/m",
        "5000 N*s/m",
        "total B_L",
        machine=False,
    ),
)

# Required plant values no option sets: the paper winder's (docs/paper-winder.md §2-5).
_PLANT_PLACEHOLDERS = {
    "plant.slider_mass": "600 kg",
    "plant.frame_mass": "4000 kg",
    "plant.mill_roll_stiffness": "3.74753e7 N/m",
    "plant.mill_roll_damping": "22581.5 N*s/m",
    "plant.slider_stiffness": "5e8 N/m",
    "plant.slider_damping": "44721.4 N*s/m",
    "plant.frame_stiffness": "1.42122e8 N/m",
    "plant.frame_damping": "30159.3 N*s/m",
    "drive.peak_force": "10 kN",
    "drive.continuous_force": "6 kN",
}

_PLACEHOLDER = "PLACEHOLDER: the paper winder's (docs/paper-winder.md), replace with yours"


class TemplateError(ValueError):
    """An option value that cannot be used; ``str()`` is one line naming the option."""


def _read(option: TemplateOption, raw: Any) -> Any:
    """The option's value checked against its unit; unit strings are kept as written."""
    if option.unit == "":
        return raw
    try:
        value = to_si(raw, option.unit)
    except UnitError as exc:
        raise TemplateError(f"--{option.name.replace('_', '-')}: {exc.reason}") from None
    if not (value > 0 and math.isfinite(value)):
        raise TemplateError(
            f"--{option.name.replace('_', '-')}: {show(raw)} must be positive and finite"
        )
    if option.diameter:
        return 0.5 * value
    return raw


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return str(value)


def _about(p: Parameter) -> str:
    """The parameter's comment: meaning [unit; range; default]."""
    bits = []
    if p.unit and p.unit != "1":
        bits.append(display_unit(p.unit))
    if p.choices:
        bits.append("one of " + ", ".join(p.choices))
    elif p.range is not None and not p.range.unbounded:
        bits.append(f"range {p.range}")
    if p.default is REQUIRED:
        bits.append("required")
    text = p.description + (f" [{'; '.join(bits)}]" if bits else "")
    return "\n".join(textwrap.wrap(text, 97, initial_indent="# ", subsequent_indent="#   "))


def _values(options: dict[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
    """(parameter -> value to write, parameter -> trailing comment)."""
    given = {k: v for k, v in options.items() if v is not None}
    unknown = set(given) - {o.name for o in OPTIONS}
    if unknown:
        raise TemplateError(f"unknown option(s): {', '.join(sorted(unknown))}")
    if "force" in given and "line_load" in given:
        raise TemplateError("--force and --line-load: give one of them (total N or N/m)")
    values: dict[str, Any] = {}
    notes: dict[str, str] = {}
    for o in OPTIONS:
        if o.name in given:
            values[o.parameter] = _read(o, given[o.name])
            if o.diameter:
                notes[o.parameter] = f"m, from --{o.name.replace('_', '-')} {given[o.name]}"
        elif o.placeholder is not None and not (o.name == "force" and "line_load" in given):
            values[o.parameter] = _read(o, o.placeholder)
            option = f"--{o.name.replace('_', '-')}"
            notes[o.parameter] = _PLACEHOLDER if o.machine else f"default of {option}"
    if "time.start_diameter" not in values:
        final = to_si(values["winding.final_diameter"], "m")
        values["time.start_diameter"] = f"{0.5 * final:g} m"
        notes["time.start_diameter"] = "half the final diameter (the paper's 3500 s)"
    for name, value in _PLANT_PLACEHOLDERS.items():
        values[name] = value
        notes[name] = _PLACEHOLDER
    return values, notes


def scenario_template(name: str, options: dict[str, Any] | None = None) -> str:
    """The commented TOML text of a new scenario.

    Parameters
    ----------
    name : str
        Scenario name (the file stem).
    options : dict, optional
        Option name (:data:`OPTIONS`, e.g. ``"core_diameter"``) to a number in SI or a unit
        string; missing ones get the paper winder's placeholder.

    Returns
    -------
    str
        A scenario file that loads and simulates as written.

    Raises
    ------
    TemplateError
        For an unknown option or a value that is not a positive quantity of its unit.
    """
    values, notes = _values(options or {})
    force = values.get("drive.force_set") or f"{values.get('drive.line_load')} line load"
    lines = [
        f"# {name}: written by `contactroll new`; every parameter with its meaning, unit, range",
        "# and default (docs/parameters.md). Lines starting with `# key =` are optional: remove",
        "# the `# ` to set them. Values marked PLACEHOLDER are not your machine's but the",
        "# paper winder's (docs/paper-winder.md): replace them with yours.",
        "# Diameter first: the run starts where the roll has time.start_diameter, and every",
        "# time below (excitation start, schedule time, windows) counts from there.",
        "",
    ]
    for section in SECTIONS:
        if section in ("excitation", "schedule", "command"):
            continue
        if section:
            # The distributed tables only for model = "distributed": left commented out.
            header = f"# [{section}]" if section.startswith("distributed") else f"[{section}]"
            lines += ["", header]
        for p in section_parameters(section):
            if p.name == "name":
                value: Any = name
            elif p.name == "description":
                value = (
                    f"{values['winding.width']} {values['nip.material']} at "
                    f"{values['winding.speed']}, {force}"
                )
            else:
                value = values.get(p.name)
            lines.append(_about(p))
            if value is None:
                shown = "" if p.default in (None, REQUIRED) else _toml(p.default)
                lines.append(f"# {p.key} = {shown}".rstrip())
            else:
                note = notes.get(p.name)
                lines.append(f"{p.key} = {_toml(value)}" + (f"  # {note}" if note else ""))
    lines += _excitation_example(values)
    return "\n".join(lines) + "\n"


def _excitation_example(values: dict[str, Any]) -> list[str]:
    """A sine force on the contact roll of a tenth of the pressing force, a third into the
    run, and a commented schedule entry: the paper's Table 1 experiment (docs/paper-winder.md
    §8) on the user's winder."""
    force = to_si(values["drive.force_set"], "N") if "drive.force_set" in values else None
    if force is None:
        force = to_si(values["drive.line_load"], "N/m") * to_si(values["winding.width"], "m")
    start = to_si(values["time.duration"], "s") / 3.0
    return [
        "",
        "# A disturbance (any number of [[excitation]] tables; they add). Kinds, targets and",
        "# keys: docs/scenario-format.md. Times count from the start of the run.",
        "[[excitation]]",
        'kind = "sine"',
        'target = "contact_roll"',
        f"amplitude = {_toml(round(0.1 * force, 6))}  # N, a tenth of the pressing force",
        "frequency = 10.0  # Hz",
        f"start = {_toml(round(start, 6))}  # s after the start of the run",
        "",
        "# Set-point changes while running (any number of [[schedule]] tables):",
        "# [[schedule]]",
        "# time = 1.0  # s after the start of the run",
        "# damping_constant = 10000.0  # N*s/m",
        "",
        "# Commands to the drives' state machine (any number of [[command]] tables; with",
        '# operation.initial_state = "standstill" the run starts parked):',
        "# [[command]]",
        "# time = 0.1  # s after the start of the run",
        '# command = "approach"  # enable, disable, approach, retract, roll_change, acknowledge',
    ]


def write_template(path: Path, text: str, overwrite: bool = False) -> None:
    """Write ``text`` to ``path`` atomically (a temporary file renamed into place).

    Raises
    ------
    FileExistsError
        If ``path`` exists and ``overwrite`` is false.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists (give --overwrite to replace it)")
    tomllib.loads(text)  # never write a file that is not TOML
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
