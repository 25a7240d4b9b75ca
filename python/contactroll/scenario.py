"""Scenarios: a TOML file validated into SI, and the core config handed to the native core.

The models here are generated from the parameter table in :mod:`contactroll.parameters`, so the
schema, the docs and the checks cannot drift apart. Every value is converted to SI once, on
load (:mod:`contactroll.units`); a :class:`Scenario` holds plain floats.

Every problem with a scenario is a :class:`ScenarioError`, whose text is one line per problem
naming the field, the value and what is allowed; all problems of a file are reported at once
(up to :data:`.scenario_errors.MAX_ERRORS`), and a misspelt key names the closest valid one::

    plant.contact_roll_mass: -5 is outside the allowed range (0, inf) kg
    plant.slider_mas: unknown key; did you mean slider_mass?
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    create_model,
    model_validator,
)

from .command_section import command_warnings, operation_problems
from .distributed_section import DistributedSection, check_distributed
from .drive_section import drive_problems, foreign_fields
from .json_codec import JSON_INF, from_json_safe, json_safe, json_text, plain_lists
from .parameters import (
    EXCITATION_KINDS,
    FORCE_TARGETS,
    MATERIAL_NAMES,
    ROLL_KINDS,
    ROLL_TARGETS,
    SURFACE_ONLY_KINDS,
    Parameter,
    excitation_parameters,
    section_parameters,
)
from .scenario_errors import ScenarioError, Tables, scenario_error
from .scenario_fields import (
    FieldError,
    FieldErrors,
    Section,
    check_range,
    choice_validator,
    field_spec,
    preconverted_validator,
)
from .schedule import SAMPLE_SNAP, sample_in_force, schedule_sample, set_point_at
from .signals import SIGNALS
from .units import UnitError, show, to_si, to_si_list
from .winding_clock import final_radius, winding_growth, winding_time, wound_radius

__all__ = [
    "ScenarioError",
    "Scenario",
    "load_scenario",
    "final_radius",
    "winding_growth",
    "winding_time",
    "wound_radius",
    "JSON_INF",
    "json_safe",
    "json_text",
    "from_json_safe",
    "SAMPLE_SNAP",
    "schedule_sample",
    "sample_in_force",
    "set_point_at",
    "field_of",
]


def _section_model(section: str, base: type[BaseModel] = Section) -> type[BaseModel]:
    """The pydantic model of a table from its parameter records (made here: pickle finds a
    model by its name in the module that created it)."""
    fields = {p.key: field_spec(p) for p in section_parameters(section)}
    return create_model(f"{section.capitalize()}Section", __base__=base, **fields)


TimeSection = _section_model("time")
RecordSection = _section_model("record")
WindingSection = _section_model("winding")
PlantSection = _section_model("plant")


class _DriveBase(Section):
    """The drive's checks between fields (:mod:`contactroll.drive_section`)."""

    @model_validator(mode="before")
    @classmethod
    def _fields_of_its_type(cls, data: Any) -> Any:
        _raise_all(foreign_fields(data))
        return data

    @model_validator(mode="after")
    def _consistent(self):
        _raise_all(drive_problems(self))
        return self


def _raise_all(problems: list[tuple[str, str]]) -> None:
    errors = [FieldError(reason, key) for key, reason in problems]
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise FieldErrors(errors)


DriveSection = _section_model("drive", _DriveBase)
InitialSection = _section_model("initial")


class _NipBase(Section):
    @model_validator(mode="before")
    @classmethod
    def _material_in_any_case(cls, data: Any) -> Any:
        # "pet" is PET: film names are matched without regard to case.
        if isinstance(data, dict) and isinstance(data.get("material"), str):
            canonical = {m.lower(): m for m in MATERIAL_NAMES}.get(data["material"].lower())
            if canonical is not None:
                data = dict(data, material=canonical)
        return data

    @model_validator(mode="after")
    def _tables_consistent(self):
        own_law = self.stack_k1 is not None and self.stack_k2 is not None
        if self.material is None and (self.stack_k1 is None) != (self.stack_k2 is None):
            raise FieldError(
                "give both nip.stack_k1 and nip.stack_k2 for your own film's stack test (or "
                f"nip.material, one of {', '.join(MATERIAL_NAMES)})",
                "stack_k2" if self.stack_k2 is None else "stack_k1",
            )
        if self.stiffness is None or self.damping is None:
            if self.material is None and not own_law:
                missing = "stiffness" if self.stiffness is None else "damping"
                raise FieldError(
                    "missing: give the tables nip.radius, nip.stiffness and nip.damping, or "
                    f"nip.material (one of {', '.join(MATERIAL_NAMES)}) or nip.stack_k1 and "
                    "nip.stack_k2 to derive them",
                    missing,
                )
            if (self.stiffness is None) != (self.damping is None):
                raise FieldError(
                    "give both nip.stiffness and nip.damping, or neither with nip.material",
                    "damping" if self.damping is None else "stiffness",
                )
            return self  # derived by the scenario, which knows the geometry and the force
        radius = self.radius or []
        for i in range(1, len(radius)):
            if not radius[i] > radius[i - 1]:
                raise FieldError(
                    f"{radius[i]:g} m after {radius[i - 1]:g} m: the radii must be strictly "
                    "increasing",
                    f"radius[{i}]",
                )
        for key in ("stiffness", "damping"):
            n = len(getattr(self, key))
            if n != len(radius):
                raise FieldError(
                    f"{n} values, but nip.radius has {len(radius)} (tables must have equal "
                    "lengths)",
                    key,
                )
        return self


NipSection = _section_model("nip", _NipBase)


class _OperationBase(Section):
    @model_validator(mode="after")
    def _positions_in_order(self):
        problems = operation_problems(self)
        if problems:
            raise FieldErrors([FieldError(reason, key) for key, reason in problems])
        return self


OperationSection = _section_model("operation", _OperationBase)
CommandEntry = _section_model("command")


class _ScheduleBase(Section):
    @model_validator(mode="after")
    def _changes_something(self):
        if (
            self.force_set is None
            and self.damping_constant is None
            and self.damping_enabled is None
            and not self.acknowledge
        ):
            raise FieldError(
                "changes nothing (give force_set, damping_constant, damping_enabled or "
                "acknowledge = true)"
            )
        return self


ScheduleEntry = _section_model("schedule", _ScheduleBase)
# pickle finds a class by its name in its module (studies send scenarios to other processes).
ScheduleSection = ScheduleEntry


# -- excitations: a discriminated union over `kind` ---------------------------------------

_TARGET_UNITS = {"N|m": ("N", "m"), "N*s|m*s": ("N*s", "m*s")}


class _ExcitationBase(Section):
    @model_validator(mode="before")
    @classmethod
    def _convert_target_units(cls, data: Any) -> Any:
        # Amplitudes take the unit of the target (N on a mass, m on the surface), so they are
        # converted here, where the target is known, before the fields are validated.
        if not isinstance(data, dict):
            return data
        kind = data.get("kind")
        target = data.get("target", "surface" if kind in SURFACE_ONLY_KINDS else "contact_roll")
        if target not in FORCE_TARGETS + ("surface",) or (
            kind in SURFACE_ONLY_KINDS and target != "surface"
        ):
            return data  # the target's own check reports it
        data = dict(data)
        for p in excitation_parameters(kind):
            if p.unit not in _TARGET_UNITS or p.key not in data or data[p.key] is None:
                continue
            force_unit, surface_unit = _TARGET_UNITS[p.unit]
            unit = surface_unit if target == "surface" else force_unit
            raw = data[p.key]
            if isinstance(raw, float) or (
                p.kind == "float_list"
                and isinstance(raw, list)
                and all(isinstance(v, float) for v in raw)
            ):
                continue  # already SI (a dump being re-validated)
            if p.kind == "float_list":
                try:
                    values = to_si_list(raw, unit)
                except UnitError as exc:
                    raise FieldError(
                        f"{exc.reason} for target {target}", p.key + exc.field
                    ) from None
                for i, (r, v) in enumerate(zip(raw, values, strict=True)):
                    check_range(p, r, v, unit, f"{p.key}[{i}]")
                data[p.key] = values
            else:
                try:
                    value = to_si(raw, unit)
                except UnitError as exc:
                    raise FieldError(f"{exc.reason} for target {target}", p.key) from None
                check_range(p, raw, value, unit, p.key)
                data[p.key] = value
        return data

    @model_validator(mode="after")
    def _kind_consistent(self):
        if self.kind != "impulse" and not self.stop > self.start:
            raise FieldError(
                f"{self.stop:g} s is not after excitation start {self.start:g} s", "stop"
            )
        kind = self.kind
        if kind == "sweep" and math.isinf(self.stop):
            raise FieldError("inf: a sweep needs a finite stop time (s)", "stop")
        if kind == "noise" and self.amplitude < 0:
            raise FieldError(
                f"{self.amplitude:g} is a negative RMS value (allowed range [0, inf))",
                "amplitude",
            )
        if kind == "multisine":
            n = len(self.frequencies)
            if len(self.amplitudes) != n:
                raise FieldError(
                    f"{len(self.amplitudes)} values, but frequencies has {n}", "amplitudes"
                )
            if self.phases is not None and len(self.phases) != n:
                raise FieldError(f"{len(self.phases)} values, but frequencies has {n}", "phases")
        return self


def _excitation_model(kind: str) -> type[BaseModel]:
    fields: dict[str, Any] = {}
    for p in excitation_parameters(kind):
        if p.key == "kind":
            fields["kind"] = (Literal[kind], ...)
        elif p.key == "target":
            if kind in SURFACE_ONLY_KINDS:
                fields["target"] = field_spec(
                    p,
                    validator=choice_validator(p, ("surface",)),
                    annotation=Literal["surface"],
                    required=False,
                )
                fields["target"] = (fields["target"][0], "surface")
            elif kind in ROLL_KINDS:  # the roll it sits on, the wound roll by default
                annotation = Literal[ROLL_TARGETS]  # type: ignore[valid-type]
                validator = choice_validator(p, ROLL_TARGETS)
                fields["target"] = (
                    field_spec(p, validator=validator, annotation=annotation)[0],
                    "mill_roll",
                )
            else:
                fields["target"] = field_spec(p)
        elif p.unit in _TARGET_UNITS:
            fields[p.key] = field_spec(
                p, validator=preconverted_validator(p), required=kind in p.required_for
            )
        else:
            fields[p.key] = field_spec(p, required=kind in p.required_for)
    name = "".join(w.capitalize() for w in kind.split("_")) + "Excitation"
    return create_model(name, __base__=_ExcitationBase, **fields)


EXCITATION_MODELS: dict[str, type[BaseModel]] = {k: _excitation_model(k) for k in EXCITATION_KINDS}
globals().update({m.__name__: m for m in EXCITATION_MODELS.values()})  # for pickle, as above

Excitation = Annotated[
    Union[tuple(EXCITATION_MODELS.values())],  # noqa: UP007 - a runtime-built union
    Field(discriminator="kind"),
]


# -- the scenario -------------------------------------------------------------------------


def _top(key: str):
    return field_spec(next(p for p in section_parameters("") if p.key == key))[0]


_Name = _top("name")
_Description = _top("description")
_Model = _top("model")


class Scenario(BaseModel):
    """A validated scenario, every quantity an SI float.

    Build one with :func:`load_scenario` or :meth:`from_dict`; derive variants with
    :meth:`with_changes`; hand it to the core with :meth:`to_core_config`.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: _Name = ""
    description: _Description = ""
    model: _Model = "lumped"
    time: TimeSection  # type: ignore[valid-type]
    record: RecordSection = Field(default_factory=RecordSection)  # type: ignore[valid-type]
    winding: WindingSection  # type: ignore[valid-type]
    nip: NipSection  # type: ignore[valid-type]
    plant: PlantSection  # type: ignore[valid-type]
    drive: DriveSection = Field(default_factory=DriveSection)  # type: ignore[valid-type]
    initial: InitialSection = Field(default_factory=InitialSection)  # type: ignore[valid-type]
    excitation: list[Excitation] = Field(default_factory=list)
    schedule: list[ScheduleEntry] = Field(default_factory=list)  # type: ignore[valid-type]
    operation: OperationSection = Field(default_factory=OperationSection)  # type: ignore[valid-type]
    command: list[CommandEntry] = Field(default_factory=list)  # type: ignore[valid-type]
    distributed: DistributedSection | None = None  # type: ignore[valid-type]

    _source: str | None = PrivateAttr(default=None)
    # The fields derived from nip.material (the nip tables, and the radii and pressing force
    # when not given; the film density when not given), as (section, key): with_changes
    # derives them again, so they follow the changed material, force, width and radii.
    _derived: tuple[tuple[str, str], ...] = PrivateAttr(default=())

    @model_validator(mode="before")
    @classmethod
    def _in_engineer_terms(cls, data: Any) -> Any:
        """Line load and diameter first, rewritten into the total force and the winding-clock
        times the core takes (the validated scenario holds only those)."""
        if not isinstance(data, dict):
            return data
        return _resolve_start_diameter(_resolve_line_load(data))

    @model_validator(mode="after")
    def _film_density_from_material(self):
        w = self.winding
        if w.film_density is None:
            from .film import material_law

            if self.nip.material is None:
                raise FieldError(
                    "missing (required in kg/m³, range (0, 5000], unless nip.material gives it)",
                    "winding.film_density",
                )
            density = material_law(self.nip.material).density
            object.__setattr__(self, "winding", w.model_copy(update={"film_density": density}))
        return self

    @model_validator(mode="after")
    def _distributed_consistent(self):
        check_distributed(self)
        return self

    @model_validator(mode="after")
    def _final_diameter_beyond_core(self):
        w = self.winding
        if w.final_diameter is not None and not w.final_diameter > 2 * w.core_radius:
            raise FieldError(
                f"{w.final_diameter:g} m is not larger than the core diameter "
                f"{2 * w.core_radius:g} m (2 winding.core_radius)",
                "winding.final_diameter",
            )
        return self

    @model_validator(mode="after")
    def _derive_nip_tables(self):
        """``nip.material`` without tables: derive them (film.nip_table) from the winding
        width, the contact-roll radius and the pressing force."""
        nip = self.nip
        if nip.stiffness is not None:
            return self
        from .film import custom_law, material_law, nip_table

        radii = nip.radius
        if not radii:
            r0 = self.winding.core_radius
            r1 = max(1.0, 2 * r0)
            if self.winding.final_diameter is not None:
                r1 = max(0.5 * self.winding.final_diameter, r0 * (1 + 1e-6))
            radii = [r0 + (r1 - r0) * i / 17 for i in range(18)]
        force = nip.pressing_force
        if force is None:
            forces = [self.drive.force_set] + [
                e.force_set for e in self.schedule if e.force_set is not None
            ]
            force = max(forces)
            if not force > 0:
                raise FieldError(
                    "no positive force set point to derive the table at: set nip.pressing_force",
                    "nip.pressing_force",
                )
        law = custom_law(
            None if nip.material is None else material_law(nip.material),
            k1=nip.stack_k1,
            k2=nip.stack_k2,
            loss_factor=nip.loss_factor,
            loss_reference_hz=nip.loss_reference_frequency,
        )
        r, k, b = nip_table(
            law,
            radii,
            width=self.winding.width,
            contact_roll_radius=self.plant.contact_roll_radius,
            pressing_force=force,
            depth=nip.depth,
        )
        derived = nip.model_copy(
            update={"radius": r, "stiffness": k, "damping": b, "pressing_force": force}
        )
        object.__setattr__(self, "nip", derived)  # frozen model: set once, while validating
        return self

    @model_validator(mode="after")
    def _cross_checks(self):
        """The checks between fields, every problem at once (:class:`FieldErrors`); those
        that need a valid span only once the span is valid."""
        t = self.time
        problems: list[FieldError] = []

        def check(test) -> None:
            try:
                test()
            except FieldError as e:
                problems.append(e)

        if t.start < 0 and not self.winding.frozen:
            problems.append(
                FieldError(
                    f"{t.start:g} s is before the empty core (t = 0 on the winding clock); "
                    "allowed range [0, inf) s unless winding.frozen = true",
                    "time.start",
                )
            )
        span = t.end - t.start
        if not t.end > t.start:
            problems.append(
                FieldError(f"{t.end:g} s is not after time.start = {t.start:g} s", "time.end")
            )
        elif span > MAX_SPAN:
            problems.append(
                FieldError(
                    f"{t.end:g} s is more than {MAX_SPAN:g} s after time.start = {t.start:g} s "
                    "(allowed span (0, 1e6] s)",
                    "time.end",
                )
            )
        elif not t.sample_time < span:
            problems.append(
                FieldError(
                    f"{t.sample_time:g} s is not smaller than the simulated span {span:g} s "
                    "(time.end - time.start)",
                    "time.sample_time",
                )
            )
        if not problems:  # the windows and the recording are judged against a valid span
            if t.analysis_window is not None:
                check(lambda: _inside(t.analysis_window, t.start, t.end, "time.analysis_window"))
            for i, w in enumerate(self.record.windows):
                check(lambda w=w, i=i: _inside(w, t.start, t.end, f"record.windows[{i}]"))
            if not problems:
                check(lambda: _check_recording_size(self))
        nyquist = 0.5 / t.sample_time
        for i, e in enumerate(self.excitation):
            if e.kind == "noise" and e.band[1] > nyquist:
                problems.append(
                    FieldError(
                        f"{e.band[1]:g} Hz is above the controller Nyquist frequency "
                        f"{nyquist:g} Hz (1 / (2 time.sample_time))",
                        f"excitation[{i}].band[1]",
                    )
                )
        if self.model == "distributed":
            # The beams carry two linear motors pressing from the start.
            for field, value, allowed in (
                ("drive.type", self.drive.type, "linear_motor"),
                ("operation.initial_state", self.operation.initial_state, "pressing"),
            ):
                if value != allowed:
                    problems.append(
                        FieldError(
                            f'"{value}" is not available with model = "distributed" '
                            f'(allowed: "{allowed}")',
                            field,
                        )
                    )
            if self.command:
                problems.append(
                    FieldError('not available with model = "distributed"', "command[0]")
                )
        if self.drive.type != "linear_motor":
            # Position modes and scripted commands are the linear motor's state machine.
            why = (
                "is the linear motor's state machine; a "
                f"{self.drive.type} drive presses from the start"
            )
            if self.operation.initial_state != "pressing":
                problems.append(
                    FieldError(
                        f'"{self.operation.initial_state}" {why} (allowed: "pressing")',
                        "operation.initial_state",
                    )
                )
            if self.command:
                problems.append(FieldError(f"{why} (no commands)", "command[0]"))
        if len(problems) == 1:
            raise problems[0]
        if problems:
            raise FieldErrors(problems)
        return self

    # -- construction ---------------------------------------------------------------------

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str | None = None) -> Scenario:
        """Validate a scenario tree (as read from TOML) into SI.

        Parameters
        ----------
        data : dict
            The tree of tables; quantities as numbers or unit strings.
        source : str, optional
            File the tree came from, kept for messages.

        Raises
        ------
        ScenarioError
            On the first problem found, with a one-line message.
        """
        if not isinstance(data, dict):
            raise ScenarioError(source or "scenario", "is not a table of sections", source)
        try:
            scenario = cls.model_validate(data)
        except ValidationError as exc:
            raise scenario_error(exc, data, source, _TABLES) from None
        scenario._source = source
        nip, winding = data.get("nip"), data.get("winding")
        derived: list[tuple[str, str]] = []
        if isinstance(nip, dict) and nip.get("stiffness") is None:
            derived += [("nip", "stiffness"), ("nip", "damping")]
            derived += [("nip", k) for k in ("radius", "pressing_force") if nip.get(k) is None]
        if isinstance(winding, dict) and winding.get("film_density") is None:
            derived.append(("winding", "film_density"))
        scenario._derived = tuple(derived)
        return scenario

    @property
    def source(self) -> str | None:
        """The file the scenario was loaded from, if any."""
        return self._source

    def with_changes(self, changes: dict[str, Any]) -> Scenario:
        """A copy with some parameters replaced, validated again; what is derived (the nip
        tables of ``nip.material``, from force, width and contact-roll radius; the film
        density of the material) is derived again from the changed values.

        Parameters
        ----------
        changes : dict
            Dotted names to new values (numbers or unit strings), e.g.
            ``{"drive.damping_constant": "5000 N*s/m", "excitation[0].amplitude": 6000}``.

        Returns
        -------
        Scenario

        Raises
        ------
        ScenarioError
            If a name does not exist or a value is not allowed.
        """
        data = self.model_dump(mode="python")
        for section, key in self._derived:
            data[section][key] = None
        for dotted, value in changes.items():
            _set_dotted(data, dotted, value)
        data = _back_to_diameter_first(data, set(changes))
        return Scenario.from_dict(data, self._source)

    # -- output ---------------------------------------------------------------------------

    def to_si_dict(self) -> dict[str, Any]:
        """The scenario with every default filled in, in SI (``inf`` kept as float inf)."""
        data = self.model_dump(mode="python")
        for dotted in PYTHON_ONLY:
            section, _, key = dotted.partition(".")
            data[section].pop(key, None)
        if data["distributed"] is None:  # a lumped scenario's tree as before
            del data["distributed"]
        t = data["time"]
        if t["analysis_window"] is None:
            t["analysis_window"] = [t["start"], t["end"]]
        for e in data["excitation"]:
            if e["kind"] == "impulse" and e.get("duration") is None:
                e["duration"] = t["sample_time"]
            if e["kind"] == "multisine" and e.get("phases") is None:
                e["phases"] = [0.0] * len(e["frequencies"])
        data["schedule"] = [
            {k: v for k, v in entry.items() if v is not None}
            for entry in sorted(data["schedule"], key=lambda s: s["time"])
        ]
        # A scenario that does not operate the drive (pressing from the start, no commands)
        # keeps the tree it had before the state machine.
        if not data["command"]:
            del data["command"]
        if self.operation == OperationSection():
            del data["operation"]
        return plain_lists(data)

    def to_core_config(self) -> dict[str, Any]:
        """The JSON tree for ``contactroll._core.Simulator``: SI floats, inf as 1e300.

        Returns
        -------
        dict
            Same field names as the scenario file (docs/scenario-format.md), every default
            filled in; safe for ``json.dumps(..., allow_nan=False)``.
        """
        return json_safe(self.to_si_dict())

    @property
    def warnings(self) -> list[str]:
        """Things that are allowed but probably not meant, one line each (the CLI prints
        them as ``warning: ...``): excitations and schedule entries outside the simulated
        span, a run beyond ``winding.final_diameter``."""
        return _span_warnings(self) + command_warnings(self.command, self.time.start, self.time.end)

    @property
    def analysis_window(self) -> tuple[float, float]:
        """The analysis window, defaulting to the whole span."""
        t = self.time
        return tuple(t.analysis_window) if t.analysis_window else (t.start, t.end)


#: Scenario keys resolved on load into the ones the core takes (diameter first into times,
#: line load into the total force): always empty once loaded, and left out of
#: :meth:`Scenario.to_si_dict` and :meth:`Scenario.to_core_config`.
PYTHON_ONLY = ("time.start_diameter", "time.duration", "drive.line_load")


def _resolve_line_load(data: dict[str, Any]) -> dict[str, Any]:
    """``drive.line_load`` (N/m) into ``drive.force_set`` = line load × ``winding.width``."""
    drive = data.get("drive")
    if not isinstance(drive, dict) or drive.get("line_load") is None:
        return data
    if drive.get("force_set") is not None:
        raise FieldError(
            "give drive.force_set (total, N) or drive.line_load (N/m), not both",
            "drive.line_load",
        )
    try:
        q = to_si(drive["line_load"], "N/m")
        width = to_si(data["winding"]["width"], "m")
    except (UnitError, KeyError, TypeError):
        return data  # the fields' own checks name the problem
    if not (0 <= q < math.inf and 0 < width < math.inf):
        return data
    return dict(data, drive=dict(drive, force_set=q * width, line_load=None))


def _seconds(raw: Any) -> float | None:
    try:
        return to_si(raw, "s")
    except UnitError:
        return None  # left as given: the field's own check reports it


def _shifted(raw: Any, offset: float) -> Any:
    t = _seconds(raw)
    return raw if t is None else t + offset


def _resolve_start_diameter(data: dict[str, Any]) -> dict[str, Any]:
    """``time.duration`` into ``time.end``; with ``time.start_diameter`` also the start on the
    winding clock, ``t0 = π((D0/2)² − R_core²)/(h·v)``, and every other time of the file
    (analysis and record windows, excitation start and stop, schedule times) from t0 on."""
    t = data.get("time")
    if not isinstance(t, dict) or (t.get("duration") is None and t.get("start_diameter") is None):
        return data
    if t.get("start_diameter") is None:
        if t.get("end") is not None:
            raise FieldError("give time.end or time.duration, not both", "time.duration")
        start, duration = _seconds(t.get("start", 0.0)), _seconds(t["duration"])
        if start is None or duration is None:
            return data
        return dict(data, time=dict(t, end=start + duration, duration=None))
    for key in ("start", "end"):
        if t.get(key) is not None:
            raise FieldError(
                f"give time.start_diameter and time.duration, not time.{key} (diameter first: "
                "every time of the file counts from the start)",
                f"time.{key}",
            )
    if t.get("duration") is None:
        raise FieldError("missing (required with time.start_diameter, in s)", "time.duration")
    duration = _seconds(t["duration"])
    t0 = _time_at_start_diameter(t["start_diameter"], data.get("winding"))
    if duration is None or t0 is None:
        return data
    data = dict(data, time=dict(t, start=t0, end=t0 + duration, start_diameter=None, duration=None))
    return _shift_times(data, t0)


def _shift_times(data: dict[str, Any], offset: float) -> dict[str, Any]:
    """Every time of the file but ``time.start``/``time.end`` (analysis and record windows,
    excitation start and stop, schedule times) moved by ``offset`` (s)."""
    data = dict(data, time=dict(data["time"]))
    time = data["time"]
    if isinstance(time.get("analysis_window"), (list, tuple)):
        time["analysis_window"] = [_shifted(v, offset) for v in time["analysis_window"]]
    record = data.get("record")
    if isinstance(record, dict) and isinstance(record.get("windows"), (list, tuple)):
        windows = [
            [_shifted(v, offset) for v in w] if isinstance(w, (list, tuple)) else w
            for w in record["windows"]
        ]
        data["record"] = dict(record, windows=windows)
    if isinstance(data.get("excitation"), list):
        data["excitation"] = [
            dict(e, start=_shifted(e.get("start", 0.0), offset))
            | ({"stop": _shifted(e["stop"], offset)} if e.get("stop") is not None else {})
            if isinstance(e, dict)
            else e
            for e in data["excitation"]
        ]
    for key in ("schedule", "command"):
        if isinstance(data.get(key), list):
            data[key] = [
                dict(e, time=_shifted(e["time"], offset))
                if isinstance(e, dict) and "time" in e
                else e
                for e in data[key]
            ]
    return data


def _back_to_diameter_first(data: dict[str, Any], changed: set[str]) -> dict[str, Any]:
    """A loaded scenario holds absolute times; a change of ``time.start_diameter`` or
    ``time.duration`` takes it back to the form the file would have: the span as a duration
    and, with a start diameter, every other time counted from the start again."""
    t = data["time"]
    if "time.start_diameter" in changed:
        start = t["start"]
        duration = t["duration"] if "time.duration" in changed else t["end"] - start
        data = _shift_times(data, -start)
        data["time"].update(start=None, end=None, duration=duration)
    elif "time.duration" in changed:
        data = dict(data, time=dict(t, end=None))
    return data


def _time_at_start_diameter(raw: Any, winding: Any) -> float | None:
    """Winding time (s) at which the roll reaches diameter ``raw``; None if the winding's own
    values are unreadable (their checks report that)."""
    try:
        d0 = to_si(raw, "m")
    except UnitError:
        return None
    try:
        r_core = to_si(winding["core_radius"], "m")
        h = to_si(winding["film_thickness"], "m")
        v = to_si(winding["speed"], "m/s")
    except (UnitError, KeyError, TypeError):
        return None
    if not (h > 0 and v > 0):
        raise FieldError(
            f"{show(raw)} cannot be placed on the winding clock: it needs winding.speed and "
            "winding.film_thickness > 0 (give time.start instead)",
            "time.start_diameter",
        )
    if d0 < 2 * r_core:
        raise FieldError(
            f"{show(raw)} is smaller than the core diameter {2 * r_core:g} m "
            "(2 winding.core_radius)",
            "time.start_diameter",
        )
    clock = {"winding": {"core_radius": r_core, "film_thickness": h, "speed": v}}
    return winding_time(clock, 0.5 * d0)


# The longest span the core simulates (crates/dynamics/src/config.rs MAX_SPAN), s.
MAX_SPAN = 1e6
# Recorded columns of the core (crates/dynamics/src/recorder.rs) and the most a run may record.
RECORDED_COLUMNS = len(SIGNALS)
MAX_RECORDED_BYTES = 4 * 1024**3


def _span_warnings(s: Scenario) -> list[str]:
    """Excitations and schedule entries that never act inside [time.start, time.end)."""
    t0, t1 = s.time.start, s.time.end
    span = f"the simulated span [{t0:g}, {t1:g}] s"
    out = []
    w = s.winding
    if w.final_diameter is not None and not w.frozen:
        clock = {"winding": w.model_dump()}
        d_end = 2.0 * math.sqrt(w.core_radius**2 + winding_growth(clock) * t1)
        if d_end > w.final_diameter * (1 + 1e-9):
            t_full = winding_time(clock, 0.5 * w.final_diameter)
            out.append(
                f"time.end: at {t1:g} s the wound roll is D = {d_end:.4g} m, beyond "
                f"winding.final_diameter = {w.final_diameter:g} m (reached at {t_full:.6g} s)"
            )
    for i, e in enumerate(s.excitation):
        stop = e.start + (e.duration or s.time.sample_time) if e.kind == "impulse" else e.stop
        if e.start >= t1:
            out.append(
                f"excitation[{i}].start: {e.start:g} s ({e.start - t0:g} s after time.start) is "
                f"after {span}; it never acts"
            )
        elif stop <= t0:
            field = "start" if e.kind == "impulse" else "stop"
            out.append(f"excitation[{i}].{field}: it ends at {stop:g} s, before {span}")
    for i, entry in enumerate(s.schedule):
        if entry.time >= t1:
            out.append(
                f"schedule[{i}].time: {entry.time:g} s ({entry.time - t0:g} s after time.start) "
                f"is after {span}; never applied"
            )
        elif entry.time < t0:
            out.append(
                f"schedule[{i}].time: {entry.time:g} s is before {span}; applied at the first "
                "sample"
            )
    return out


def _check_recording_size(s: Scenario) -> None:
    """Refuse a recording that would not fit in memory (a whole winding at every sample)."""
    t, r = s.time, s.record
    samples = (t.end - t.start) / t.sample_time
    if r.windows:
        samples = sum(min(w[1], t.end) - max(w[0], t.start) for w in r.windows) / t.sample_time
    rows = samples / r.every
    size = rows * RECORDED_COLUMNS * 8
    if size > MAX_RECORDED_BYTES:
        need = math.ceil(samples * RECORDED_COLUMNS * 8 / MAX_RECORDED_BYTES)
        raise FieldError(
            f"{r.every} records {rows:.3g} rows ({size / 1e9:.3g} GB), more than the "
            f"{MAX_RECORDED_BYTES / 1e9:.3g} GB allowed: record every >= {need} samples or "
            "give record.windows",
            "record.every",
        )


def _inside(w: tuple[float, float], start: float, end: float, field: str) -> None:
    if w[0] < start or w[1] > end:
        raise FieldError(
            f"[{w[0]:g}, {w[1]:g}] s is not inside [time.start, time.end] = [{start:g}, {end:g}] s",
            field,
        )


_PATH_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def _parse_dotted(dotted: str) -> list[str | int]:
    parts: list[str | int] = []
    for piece in dotted.split("."):
        if piece.isdigit():
            parts.append(int(piece))
            continue
        pos = 0
        for m in _PATH_PART.finditer(piece):
            if m.start() != pos:
                raise ScenarioError(dotted, "is not a parameter name")
            parts.append(m.group(1) if m.group(1) else int(m.group(2)))
            pos = m.end()
        if pos != len(piece) or not piece:
            raise ScenarioError(dotted, "is not a parameter name")
    return parts


def _set_dotted(data: dict[str, Any], dotted: str, value: Any) -> None:
    parts = _parse_dotted(dotted)
    node: Any = data
    for i, part in enumerate(parts[:-1]):
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            where = dotted if i == len(parts) - 2 else str(part)
            raise ScenarioError(dotted, f"no such parameter ({where} does not exist)") from None
    last = parts[-1]
    if isinstance(node, dict):
        if last not in node:
            allowed = ", ".join(sorted(k for k in node))
            raise ScenarioError(dotted, f"no such parameter (allowed here: {allowed})")
        node[last] = copy.deepcopy(value)
    elif isinstance(node, list) and isinstance(last, int) and last < len(node):
        node[last] = copy.deepcopy(value)
    else:
        raise ScenarioError(dotted, "no such parameter")


def field_of(scenario: Scenario, dotted: str) -> tuple[Parameter, str]:
    """The record of a field of ``scenario`` by its dotted name (``drive.damping_constant``,
    ``excitation[0].amplitude``) and the unit its values take there (an amplitude's unit
    follows its excitation's target: N on a mass, m on the surface).

    Raises
    ------
    ScenarioError
        If the scenario has no such field.
    """
    data = scenario.model_dump(mode="python")
    _set_dotted(data, dotted, None)  # raises for a name the scenario does not have
    parts = _parse_dotted(dotted)
    name = ".".join(str(x) for x in parts if not isinstance(x, int))
    section = name.rpartition(".")[0]
    records = [p for p in section_parameters(section) if p.name == name]
    if section == "excitation" and isinstance(parts[1], int):
        exc = data["excitation"][parts[1]]
        records = [p for p in records if exc["kind"] in p.kinds] or records
        for p in records:
            if p.unit in _TARGET_UNITS:
                units = _TARGET_UNITS[p.unit]
                return p, units[1] if exc.get("target") == "surface" else units[0]
    if not records:
        raise ScenarioError(dotted, "is not a parameter of its own (name a field inside it)")
    return records[0], records[0].unit


# -- ValidationError -> one line ----------------------------------------------------------


#: Where a misspelt key's valid neighbours are looked up (:mod:`.scenario_errors`).
_TABLES = Tables(
    sections={
        "": Scenario,
        "time": TimeSection,
        "record": RecordSection,
        "winding": WindingSection,
        "nip": NipSection,
        "plant": PlantSection,
        "drive": DriveSection,
        "initial": InitialSection,
        "schedule": ScheduleEntry,
        "operation": OperationSection,
        "command": CommandEntry,
    },
    excitations=EXCITATION_MODELS,
)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        A TOML scenario file (docs/scenario-format.md), or a shipped name like
        ``"paper-winder"`` (``contactroll scenarios`` lists them), as on the command line.

    Returns
    -------
    Scenario
        Validated, in SI; ``name`` defaults to the file stem.

    Raises
    ------
    ScenarioError
        For a missing or unreadable file, a TOML syntax error (with its line) or any invalid
        value, with a one-line message.
    """
    from .shipped import UnknownScenario, scenario_path

    try:
        path = scenario_path(path)
    except UnknownScenario as exc:
        raise ScenarioError(str(path), str(exc).split(": ", 1)[1], str(path)) from None
    src = str(path)
    if not path.is_file():
        what = "is a directory, not a scenario file" if path.is_dir() else "no such file"
        raise ScenarioError(src, what, src)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(src, f"cannot be read ({exc})", src) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(src, f"TOML syntax error: {exc}", src) from None
    data.setdefault("name", path.stem)
    return Scenario.from_dict(data, src)
