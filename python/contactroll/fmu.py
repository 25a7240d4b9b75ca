"""FMI 2.0 (and 3.0) Co-Simulation FMUs of a scenario: the controller, the plant, the winder.

The binary is the Rust crate ``crates/fmu`` (``libcontactroll_fmu.so``, built by ``make
install``): the same code ``contactroll simulate`` runs. This module only packs it: a zip laid
out like the FMI Reference FMUs::

    modelDescription.xml
    binaries/linux64/contactroll_<kind>.so       (FMI 3.0: binaries/x86_64-linux/)
    resources/fmu.json        the kind, the scenario's core config, the parameter records
    documentation/index.html

The inputs and outputs come from the library itself (``cr_fmu_describe``, with the scenario's
start values); the parameters from the parameter table (:mod:`contactroll.parameters`) with
their SI units, declared in ``UnitDefinitions``, and ranges (the FMU refuses a value outside
its range with ``fmi2Error`` naming the variable).
"""

from __future__ import annotations

import ctypes
import datetime
import html
import json
import math
import os
import platform
import sys
import tempfile
import uuid
import zipfile
from functools import cache
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .parameters import PARAMETERS, Parameter
from .scenario import JSON_INF, Scenario, json_safe

__all__ = ["KINDS", "FmuError", "export_fmu", "fmu_library", "describe", "fmu_parameters"]

#: The FMUs: kind -> one line.
KINDS = {
    "controller": "one drive's feeding-drive controller (paper Fig. 3), at its sample time",
    "plant": "the lumped winder (paper Fig. 9) with the drives' force command as input",
    "winder": "plant and drive controllers, the scenario's schedule acting inside",
}

#: Value reference of the first parameter (crates/fmu/src/variables.rs FIRST_PARAMETER).
FIRST_PARAMETER = 1000

#: Parameters of each kind, by section (drive keys split: the controller's and the plant's).
_PLANT_DRIVE_KEYS = ("current_loop_bandwidth", "force_ripple", "ripple_period")
_INPUT_KEYS = ("force_set", "damping_constant")


class FmuError(ValueError):
    """An FMU cannot be built (no library, a bad kind, a scenario the core refuses)."""


def fmu_library() -> Path:
    """The FMU shared library: ``$CONTACTROLL_FMU_LIBRARY``, else the one ``make install``
    places beside this package."""
    env = os.environ.get("CONTACTROLL_FMU_LIBRARY")
    path = Path(env) if env else Path(__file__).with_name("libcontactroll_fmu.so")
    if not path.is_file():
        raise FmuError(
            f"FMU library {path} not found: build it with `make install` (cargo build "
            "--release -p contactroll-fmu) or set CONTACTROLL_FMU_LIBRARY"
        )
    return path


@cache
def _library(path: str) -> ctypes.CDLL:
    lib = ctypes.CDLL(path)
    lib.cr_fmu_describe.restype = ctypes.c_void_p
    lib.cr_fmu_describe.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
    lib.cr_fmu_free_text.argtypes = [ctypes.c_void_p]
    return lib


def describe(kind: str, core_config: dict) -> dict:
    """The inputs and outputs of FMU ``kind`` for ``core_config``, from the library (with the
    inputs' start values), and the scenario's times."""
    lib = _library(str(fmu_library()))
    ptr = lib.cr_fmu_describe(kind.encode(), json.dumps(core_config, allow_nan=False).encode())
    try:
        answer = json.loads(ctypes.string_at(ptr).decode())
    finally:
        lib.cr_fmu_free_text(ptr)
    if "error" in answer:
        raise FmuError(f"{kind} FMU: {answer['error']}")
    return answer


def _in_kind(p: Parameter, kind: str) -> bool:
    if p.kind != "float":
        return False
    section, key = p.section, p.key
    plant_side = section in ("plant", "winding") or (
        section == "drive" and key in _PLANT_DRIVE_KEYS
    )
    controller_side = section == "operation" or (
        section == "drive" and key not in _PLANT_DRIVE_KEYS and key not in _INPUT_KEYS
    )
    return {"plant": plant_side, "controller": controller_side}.get(
        kind, plant_side or controller_side
    )


def fmu_config(scenario: Scenario) -> dict:
    """The core config the FMUs are built from: the scenario's, the ``[operation]`` table (the
    drive's state machine) always written out, with its defaults where the scenario leaves
    it out, so that its parameters are FMI parameters."""
    cfg = scenario.to_core_config()
    if "operation" not in cfg:
        cfg["operation"] = json_safe(scenario.operation.model_dump(mode="python"))
    return cfg


def fmu_parameters(kind: str, core_config: dict) -> list[Parameter]:
    """The FMI parameters of FMU ``kind``: the float records of the parameter table the core
    config holds as a number (tables, switches and the time base are not parameters)."""

    def held(p: Parameter) -> bool:
        section = core_config.get(p.section)
        return isinstance(section, dict) and isinstance(section.get(p.key), int | float)

    return [p for p in PARAMETERS if _in_kind(p, kind) and held(p)]


def _bound(x: float) -> float | None:
    return None if math.isinf(x) else float(x)


def _record(p: Parameter) -> dict:
    r = p.range
    return {
        "name": p.name,
        "unit": p.unit,
        "min": _bound(r.min) if r else None,
        "max": _bound(r.max) if r else None,
        "min_closed": bool(r.min_closed) if r else True,
        "max_closed": bool(r.max_closed) if r else True,
    }


# -- modelDescription.xml -------------------------------------------------------------------

_BASE = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[current]": "A", "[temperature]": "K"}


def _base_unit(unit: str) -> str:
    """The ``BaseUnit`` attributes of an SI unit string (``"N*s/m"`` -> ``kg="1" s="-1"``)."""
    from .units import ureg

    dims = ureg.Unit(unit).dimensionality
    attrs = []
    for dim, exponent in sorted(dims.items()):
        if dim not in _BASE:
            raise FmuError(f"unit {unit}: dimension {dim} has no FMI base unit")
        attrs.append(f'{_BASE[dim]}="{int(exponent)}"')
    return " ".join(attrs)


def _number(x: float) -> str:
    return repr(float(min(max(x, -JSON_INF), JSON_INF)))


def _unit_attr(unit: str) -> str:
    return f" unit={quoteattr(unit)}" if unit not in ("", "1") else ""


#: FMI type names of the library's types, per FMI version.
_TYPES = {
    "2.0": {"real": "Real", "integer": "Integer", "boolean": "Boolean"},
    "3.0": {"real": "Float64", "integer": "Int32", "boolean": "Boolean"},
}


def _platform(version: str) -> str:
    """The binaries folder of this machine's library: FMI 2.0 names only x86-64 Linux
    (``linux64``); FMI 3.0 names the architecture (``x86_64-linux``, ``aarch64-linux``)."""
    machine = platform.machine().lower().replace("amd64", "x86_64").replace("arm64", "aarch64")
    if not sys.platform.startswith("linux"):
        raise FmuError(f"the FMU library is built for Linux only, not {sys.platform}")
    if version == "3.0":
        return f"{machine}-linux"
    if machine != "x86_64":
        raise FmuError(f"FMI 2.0 names no platform for {machine} Linux: export with --fmi 3")
    return "linux64"


def _variable(
    version: str,
    name: str,
    vr: int,
    causality: str,
    variability: str,
    kind: str,
    attrs: str,
    description: str,
) -> str:
    """One variable: FMI 2.0 a ScalarVariable holding a type element, FMI 3.0 the type
    element itself."""
    head = (
        f'name={quoteattr(name)} valueReference="{vr}" causality="{causality}"'
        f' variability="{variability}" description={quoteattr(description)}'
    )
    if version == "3.0":
        return f"    <{kind} {head}{attrs}/>"
    initial = ' initial="exact"' if causality == "parameter" else ""
    return f"    <ScalarVariable {head}{initial}>\n      <{kind}{attrs}/>\n    </ScalarVariable>"


def _io_variable(v: dict, version: str) -> str:
    kind = _TYPES[version][v["type"]]
    variability = "continuous" if v["type"] == "real" else "discrete"
    attrs = ""
    if v["causality"] == "input":
        start = v["start"]
        boolean = v["type"] == "boolean"
        attrs = (
            f' start="{"true" if start else "false"}"' if boolean else f' start="{_number(start)}"'
        )
    if v["type"] == "real":
        attrs += _unit_attr(v["unit"])
    return _variable(
        version,
        v["name"],
        v["value_reference"],
        v["causality"],
        variability,
        kind,
        attrs,
        v["description"],
    )


def _parameter_variable(p: Parameter, vr: int, value: float, version: str) -> str:
    r = p.range
    limits = ""
    if r is not None:
        if not math.isinf(r.min):
            limits += f' min="{_number(r.min)}"'
        if not math.isinf(r.max):
            limits += f' max="{_number(r.max)}"'
    description = f"{p.description}; allowed {r}" if r else p.description
    attrs = f' start="{_number(value)}"{_unit_attr(p.unit)}{limits}'
    kind = _TYPES[version]["real"]
    return _variable(version, p.name, vr, "parameter", "fixed", kind, attrs, description)


def model_description(
    kind: str,
    scenario: Scenario,
    described: dict,
    params: list[Parameter],
    guid: str,
    version: str = "2.0",
) -> str:
    """The ``modelDescription.xml`` of FMU ``kind`` for ``scenario``, FMI ``version``
    (``"2.0"`` or ``"3.0"``)."""
    from . import __version__

    cfg = fmu_config(scenario)
    variables = described["variables"]
    units = sorted(
        {v["unit"] for v in variables if v["type"] == "real"} | {p.unit for p in params} - {"", "1"}
    )
    rows = [_io_variable(v, version) for v in variables]
    if version == "3.0":  # FMI 3.0 names its independent variable (the FMU answers vr 0)
        units = sorted(set(units) | {"s"})
        rows.insert(
            0,
            '    <Float64 name="time" valueReference="0" causality="independent"'
            ' variability="continuous" unit="s" description="winding time"/>',
        )
    unit_xml = "\n".join(
        f"    <Unit name={quoteattr(u)}>\n      <BaseUnit {_base_unit(u)}/>\n    </Unit>"
        for u in units
    )
    rows += [
        _parameter_variable(p, FIRST_PARAMETER + i, cfg[p.section][p.key], version)
        for i, p in enumerate(params)
    ]
    outputs = [
        (i + 1, v["value_reference"]) for i, v in enumerate(variables) if v["causality"] == "output"
    ]
    if version == "3.0":
        structure = "\n".join(f'    <Output valueReference="{vr}"/>' for _, vr in outputs)
        structure += "\n" + "\n".join(
            f'    <InitialUnknown valueReference="{vr}"/>' for _, vr in outputs
        )
    else:
        unknowns = "\n".join(f'      <Unknown index="{i}"/>' for i, _ in outputs)
        structure = (
            f"    <Outputs>\n{unknowns}\n    </Outputs>\n"
            f"    <InitialUnknowns>\n{unknowns}\n    </InitialUnknowns>"
        )
    step = _number(described["sample_time"])
    fixed_step = kind == "controller"
    variable_step = "false" if fixed_step else "true"
    ident = f"contactroll_{kind}"
    if version == "3.0":
        token = f'instantiationToken="{guid}"'
        co_simulation = f"""<CoSimulation
    modelIdentifier="{ident}"
    canHandleVariableCommunicationStepSize="{variable_step}"
    fixedInternalStepSize="{step}"
    canGetAndSetFMUState="true"
    canSerializeFMUState="false"
    providesIntermediateUpdate="false"
    hasEventMode="false"/>"""
    else:
        token = f'guid="{guid}"\n  numberOfEventIndicators="0"'
        co_simulation = f"""<CoSimulation
    modelIdentifier="{ident}"
    canHandleVariableCommunicationStepSize="{variable_step}"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>"""
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="{version}"
  modelName="{ident}"
  description={quoteattr(f"{KINDS[kind]}; scenario {scenario.name}")}
  generationTool="contactroll {__version__}"
  generationDateAndTime="{now}"
  {token}
  variableNamingConvention="flat">

  {co_simulation}

  <UnitDefinitions>
{unit_xml}
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="Errors: refused values, failed steps"/>
    <Category name="logStatusWarning" description="Warnings: refused commands"/>
    <Category name="logAll" description="Everything else (with debug logging on)"/>
  </LogCategories>

  <DefaultExperiment startTime="{_number(described["start_time"])}" \
stopTime="{_number(described["stop_time"])}" stepSize="{step}"/>

  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>

  <ModelStructure>
{structure}
  </ModelStructure>

</fmiModelDescription>
"""


def _documentation(kind: str, scenario: Scenario, described: dict, params: list) -> str:
    rows = "".join(
        f"<tr><td>{v['value_reference']}</td><td>{html.escape(v['name'])}</td>"
        f"<td>{v['causality']}</td><td>{html.escape(v['unit'])}</td>"
        f"<td>{html.escape(v['description'])}</td></tr>"
        for v in described["variables"]
    )
    prows = "".join(
        f"<tr><td>{FIRST_PARAMETER + i}</td><td>{p.name}</td><td>parameter</td>"
        f"<td>{html.escape(p.unit)}</td><td>{html.escape(p.description)}; allowed "
        f"{html.escape(str(p.range))}</td></tr>"
        for i, p in enumerate(params)
    )
    step = described["sample_time"]
    stepping = (
        f"The communication step is the controller's sample time, {step} s, and no other: "
        "the inputs are sampled at the start of a step and the outputs are the response "
        "(a master feeding them to the plant for the same step reproduces the sampled loop)."
        if kind == "controller"
        else f"Communication steps are whole numbers of controller samples of {step} s; "
        "another step is refused with fmi2Error. Inputs are held over a step."
    )
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>contactroll_{kind}</title></head><body>
<h1>contactroll_{kind}</h1>
<p>{html.escape(KINDS[kind])}. Scenario <code>{html.escape(scenario.name)}</code>: its core
config is in <code>resources/fmu.json</code>. FMI 2.0 Co-Simulation, built from the Rust crates
of contactroll (the code <code>contactroll simulate</code> runs). See docs/embed.md of
contactroll.</p>
<p>{html.escape(stepping)} A parameter outside its range, or a NaN, is refused with fmi2Error
and a logged message naming it; the FMU state can be got and set (not serialised).</p>
<table border="1"><tr><th>vr</th><th>name</th><th>causality</th><th>unit</th>
<th>description</th></tr>{rows}{prows}</table>
</body></html>
"""


def export_fmu(kind: str, scenario: Scenario, out: str | Path, fmi_version: str = "2.0") -> Path:
    """Write the FMU ``kind`` (``controller``, ``plant``, ``winder``) of ``scenario`` to
    ``out`` (atomically: a failed export leaves no file), for FMI ``fmi_version`` (``"2.0"``,
    or ``"3.0"``: Co-Simulation without event mode or clocks)."""
    if kind not in KINDS:
        raise FmuError(f"kind: '{kind}' is not one of {', '.join(KINDS)}")
    if fmi_version not in _TYPES:
        raise FmuError(f"fmi version: '{fmi_version}' is not one of {', '.join(_TYPES)}")
    if scenario.to_core_config().get("model", "lumped") != "lumped":
        raise FmuError(f"model: the FMUs hold the lumped model, not '{scenario.model}'")
    cfg = fmu_config(scenario)
    described = describe(kind, cfg)
    params = fmu_parameters(kind, cfg)
    guid = "{" + str(uuid.uuid4()) + "}"
    resources = {
        "kind": kind,
        "guid": guid,
        "config": cfg,
        "parameters": [_record(p) for p in params],
    }
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".fmu-", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(
                "modelDescription.xml",
                model_description(kind, scenario, described, params, guid, fmi_version),
            )
            z.write(fmu_library(), f"binaries/{_platform(fmi_version)}/contactroll_{kind}.so")
            z.writestr("resources/fmu.json", json.dumps(resources, indent=1, allow_nan=False))
            z.writestr(
                "documentation/index.html", _documentation(kind, scenario, described, params)
            )
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out
