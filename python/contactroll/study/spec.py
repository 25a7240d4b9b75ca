"""The study file (TOML, docs/studies.md): a base scenario, the parameters to vary, how they
are sampled, the metrics to collect per case and what to keep. Checked whole when it loads:
an unknown field, a unit that does not fit or an empty range is one line naming it."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..scenario import Scenario, ScenarioError, field_of, load_scenario
from ..units import UnitError, show, to_si
from .metrics import METRICS

__all__ = ["StudyError", "Study", "StudyParameter", "load_study", "SAMPLINGS", "KEEP"]

#: How the parameters are combined into cases.
SAMPLINGS = ("grid", "list", "latin_hypercube", "random")
#: What is kept per case: the metrics only (one table row), or the whole result folder too.
KEEP = ("metrics", "results")

_TOP = {"name", "description", "scenario", "metrics", "keep", "sampling", "parameter"}
_SAMPLING = {"kind", "samples", "seed"}
_PARAMETER = {"name", "values", "from", "to", "steps", "spacing"}


class StudyError(ValueError):
    """An invalid study file; ``str()`` is one line naming the field."""

    def __init__(self, field: str, reason: str, source: str | None = None) -> None:
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {reason}")


@dataclass(frozen=True)
class StudyParameter:
    """One varied scenario field: its dotted name, SI unit and either the values (SI) or a
    range (``low``, ``high``, SI) with ``spacing`` (``linear`` or ``log``)."""

    name: str
    unit: str
    values: tuple[Any, ...] | None = None
    low: float | None = None
    high: float | None = None
    spacing: str = "linear"


@dataclass(frozen=True)
class Study:
    """A validated study: everything in SI, the base scenario loaded."""

    name: str
    description: str
    scenario: Scenario
    scenario_ref: str
    parameters: tuple[StudyParameter, ...]
    sampling: str
    samples: int | None
    seed: int | None
    metrics: tuple[str, ...]
    keep: str
    source: str | None = None

    def echo(self) -> dict[str, Any]:
        """The study in SI, as ``study.json`` records it (and a rerun compares)."""
        return {
            "name": self.name,
            "description": self.description,
            "scenario": self.scenario_ref,
            "base_scenario": self.scenario.to_core_config(),
            "sampling": {"kind": self.sampling, "samples": self.samples, "seed": self.seed},
            "parameters": [
                {
                    "name": p.name,
                    "unit": p.unit,
                    "values": None if p.values is None else list(p.values),
                    "from": p.low,
                    "to": p.high,
                    "spacing": p.spacing,
                }
                for p in self.parameters
            ],
            "metrics": list(self.metrics),
            "keep": self.keep,
        }


def _unknown(table: dict, allowed: set[str], where: str, source: str | None) -> None:
    for key in table:
        if key not in allowed:
            raise StudyError(
                f"{where}{key}" if where else key,
                f"unknown key (allowed: {', '.join(sorted(allowed))})",
                source,
            )


def _value(raw: Any, unit: str, field: str, kind: str, source: str | None) -> Any:
    """One value of a parameter in SI; booleans and words as given for fields without a
    unit (``drive.computation_delay = [true, false]``, ``nip.material = ["PET", "PE"]``)."""
    if kind in ("bool", "str", "choice") or (isinstance(raw, str | bool) and unit in ("", "1")):
        if kind not in ("bool", "str", "choice"):
            raise StudyError(field, f"{show(raw)} is not a number", source)
        return raw
    try:
        value = to_si(raw, unit if unit else "1", field)
    except UnitError as exc:
        raise StudyError(field, exc.reason, source) from None
    if not math.isfinite(value):
        raise StudyError(field, f"{show(raw)} is not a finite number", source)
    if kind == "int":
        if value != int(value):
            raise StudyError(field, f"{show(raw)} is not a whole number", source)
        return int(value)
    return float(value)


def _parameter(
    raw: Any, i: int, scenario: Scenario, sampling: str, source: str | None
) -> StudyParameter:
    where = f"parameter[{i}]"
    if not isinstance(raw, dict):
        raise StudyError(where, "is not a table (write [[parameter]])", source)
    _unknown(raw, _PARAMETER, f"{where}.", source)
    name = raw.get("name")
    if not isinstance(name, str) or not name:
        raise StudyError(f"{where}.name", "missing (a scenario field by its dotted name)", source)
    try:
        record, unit = field_of(scenario, name)
    except ScenarioError as exc:
        raise StudyError(f"{where}.name", str(exc), source) from None
    spacing = raw.get("spacing", "linear")
    if spacing not in ("linear", "log"):
        raise StudyError(f"{where}.spacing", f"{show(spacing)} is not linear or log", source)
    kind = record.kind
    if "values" in raw:
        if any(k in raw for k in ("from", "to", "steps")):
            raise StudyError(where, "give values or a range (from, to), not both", source)
        values = raw["values"]
        if not isinstance(values, list) or not values:
            raise StudyError(f"{where}.values", "is empty (give at least one value)", source)
        if sampling in ("latin_hypercube", "random"):
            raise StudyError(
                f"{where}.values",
                f"{sampling} sampling takes a range (from, to), not values",
                source,
            )
        out = tuple(
            _value(v, unit, f"{where}.values[{j}]", kind, source) for j, v in enumerate(values)
        )
        return StudyParameter(name, unit, values=out)
    if "from" not in raw or "to" not in raw:
        raise StudyError(where, "missing: give values, or a range with from and to", source)
    if kind not in ("float", "int"):
        raise StudyError(f"{where}.from", f"{name} is not a number: give values", source)
    low = _value(raw["from"], unit, f"{where}.from", "float", source)
    high = _value(raw["to"], unit, f"{where}.to", "float", source)
    if not high > low:
        raise StudyError(
            f"{where}.to", f"{high:g} is not above from = {low:g}: the range is empty", source
        )
    if spacing == "log" and not low > 0:
        raise StudyError(f"{where}.from", f"{low:g} must be > 0 for log spacing", source)
    if sampling in ("grid", "list"):
        steps = raw.get("steps")
        if not isinstance(steps, int) or isinstance(steps, bool) or steps < 2:
            raise StudyError(
                f"{where}.steps", f"{show(steps)}: a range on a grid needs steps ≥ 2", source
            )
        grid = (
            [low * (high / low) ** (k / (steps - 1)) for k in range(steps)]
            if spacing == "log"
            else [low + (high - low) * k / (steps - 1) for k in range(steps)]
        )
        if kind == "int":
            grid = sorted({round(g) for g in grid})
        return StudyParameter(name, unit, values=tuple(grid))
    if "steps" in raw:
        raise StudyError(f"{where}.steps", f"{sampling} sampling takes samples, not steps", source)
    return StudyParameter(name, unit, low=low, high=high, spacing=spacing)


def parse_study(data: dict, source: str | None = None, base_dir: Path | None = None) -> Study:
    """A :class:`Study` from the TOML table of a study file.

    Raises
    ------
    StudyError
        One line naming the first problem.
    """
    _unknown(data, _TOP, "", source)
    ref = data.get("scenario")
    if not isinstance(ref, str) or not ref:
        raise StudyError("scenario", "missing (a shipped scenario's name or a file)", source)
    path = Path(ref)
    if base_dir is not None and not path.is_absolute() and (base_dir / path).is_file():
        path = base_dir / path
    try:
        scenario = load_scenario(path if path.is_file() else ref)
    except ScenarioError as exc:
        raise StudyError("scenario", str(exc), source) from None
    sampling_table = data.get("sampling", {})
    if not isinstance(sampling_table, dict):
        raise StudyError("sampling", "is not a table", source)
    _unknown(sampling_table, _SAMPLING, "sampling.", source)
    sampling = sampling_table.get("kind", "grid")
    if sampling not in SAMPLINGS:
        raise StudyError(
            "sampling.kind", f"{show(sampling)} is not one of {', '.join(SAMPLINGS)}", source
        )
    samples = sampling_table.get("samples")
    seed = sampling_table.get("seed")
    if sampling in ("latin_hypercube", "random"):
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
            raise StudyError("sampling.samples", f"{show(samples)}: give a count ≥ 1", source)
        if seed is None:
            seed = 0
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise StudyError("sampling.seed", f"{show(seed)} is not a whole number ≥ 0", source)
    elif samples is not None or seed is not None:
        key = "samples" if samples is not None else "seed"
        raise StudyError(f"sampling.{key}", "only for latin_hypercube or random sampling", source)
    raw_parameters = data.get("parameter", [])
    if not isinstance(raw_parameters, list) or not raw_parameters:
        raise StudyError("parameter", "missing (give at least one [[parameter]])", source)
    parameters = tuple(
        _parameter(p, i, scenario, sampling, source) for i, p in enumerate(raw_parameters)
    )
    names = [p.name for p in parameters]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise StudyError(f"parameter[{i}].name", f"{n} is varied twice", source)
    if sampling == "list":
        counts = {len(p.values) for p in parameters}
        if len(counts) > 1:
            raise StudyError(
                "parameter",
                f"list sampling needs equally many values per parameter, got "
                f"{', '.join(str(len(p.values)) for p in parameters)}",
                source,
            )
    metrics = data.get("metrics", ["bouncing", "largest_gap", "nip_force_variation"])
    if not isinstance(metrics, list) or not metrics:
        raise StudyError("metrics", f"is empty (one or more of {', '.join(METRICS)})", source)
    for i, m in enumerate(metrics):
        if m not in METRICS:
            raise StudyError(
                f"metrics[{i}]", f"{show(m)} is not one of {', '.join(METRICS)}", source
            )
    keep = data.get("keep", "metrics")
    if keep not in KEEP:
        raise StudyError("keep", f"{show(keep)} is not one of {', '.join(KEEP)}", source)
    name = data.get("name", Path(source).stem if source else "study")
    return Study(
        name=str(name),
        description=str(data.get("description", "")),
        scenario=scenario,
        scenario_ref=ref,
        parameters=parameters,
        sampling=sampling,
        samples=samples if sampling in ("latin_hypercube", "random") else None,
        seed=seed if sampling in ("latin_hypercube", "random") else None,
        metrics=tuple(dict.fromkeys(metrics)),
        keep=keep,
        source=source,
    )


def load_study(path: str | Path) -> Study:
    """Read and check a study file (docs/studies.md).

    Raises
    ------
    StudyError
        For a missing file, a TOML syntax error or any invalid entry, in one line.
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise StudyError(src, "no such file", None)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(src, f"cannot be read ({exc})", None) from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(src, f"TOML syntax error: {exc}", None) from None
    return parse_study(data, src, path.parent)
