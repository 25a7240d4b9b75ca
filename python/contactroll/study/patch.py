"""Build once, run many: the base scenario is validated and compiled once, and a case whose
varied fields change nothing but their own place in the core config is that config with the
values patched in (a copy of the containers on the way, the rest shared), instead of the
whole scenario validated and compiled again (``Scenario.with_changes``, ~0.3 ms a case).

Which fields may be patched is found out, not listed: a field is patched if every value tried
(each distinct value of a grid or list; the ends and the middle of a sampled range) compiles,
on its own, to exactly the base config with that value at the field's path, and the varied
fields of one table (``drive``, ``excitation[0]``) together at every corner of their values.
A field with derived consequences (``nip.pressing_force``, from which the nip tables are
derived; a ``time.start_diameter`` that moves every time; a schedule entry that sorts
elsewhere) or a value the scenario refuses goes the full way, automatically, as do:

- fields of ``time`` and ``record`` (checked against each other and the windows) and
  non-numbers (a material, a kind);
- studies that need the case's :class:`~contactroll.scenario.Scenario` (``keep = "results"``,
  the ``margins`` metric) and scenarios of the distributed model.

Per case a patched value is checked against the field's range in the parameter table (a
sampled value between two tried ends); the core checks every config in full, so a
combination it refuses is a failed case naming the field.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from typing import Any

from ..json_codec import json_safe
from ..parameters import Range
from ..scenario import Scenario, ScenarioError, _parse_dotted, field_of
from ..units import show
from .spec import StudyParameter

__all__ = ["CasePlan", "plan_cases", "patched", "WHOLE_SECTIONS", "NEEDS_SCENARIO"]

#: Sections whose fields are always compiled the full way (checked against each other).
WHOLE_SECTIONS = ("", "time", "record")
#: Metrics that need the case's Scenario (the sampled damping loop is built from it).
NEEDS_SCENARIO = ("margins",)
#: Up to this many distinct values of a field each is tried; more (a sampled range): the ends
#: and the middle.
_TRY_EACH = 64
#: Fields of one table patched together at most (their corners are tried: 2ⁿ compilations).
_MOST_TOGETHER = 6


def patched(tree: dict[str, Any], changes: dict[tuple, Any]) -> dict[str, Any]:
    """``tree`` with each path (``("excitation", 0, "amplitude")``) set to its value: the
    containers on the way copied, everything else shared with ``tree`` (never changed)."""
    out = dict(tree)
    for path, value in changes.items():
        node: Any = out
        for part in path[:-1]:
            child = node[part]
            child = dict(child) if isinstance(child, dict) else list(child)
            node[part] = child
            node = child
        node[path[-1]] = value
    return out


@dataclass(frozen=True)
class PatchedField:
    """A field patched into the base config: its path and the range of the parameter table
    (``None``: every value was tried)."""

    path: tuple
    unit: str
    range: Range | None


@dataclass(frozen=True)
class CasePlan:
    """How the cases of a study are built: ``config`` (the base's core config), ``echo``
    (its scenario in SI, as ``to_si_dict``) and the fields patched into them by name; the
    others compile the case's scenario (:meth:`Scenario.with_changes`)."""

    config: dict[str, Any]
    echo: dict[str, Any]
    fields: dict[str, PatchedField]

    def patches(self, changes: dict[str, Any]) -> bool:
        """Whether the case ``changes`` is built by patching (every varied field is)."""
        return all(name in self.fields for name in changes)

    def case(self, changes: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
        """The core config and the SI echo of a patched case.

        Raises
        ------
        ScenarioError
            A value outside its field's range, naming the field, value and range.
        """
        core, si = {}, {}
        for name, value in changes.items():
            f = self.fields[name]
            if f.range is not None and isinstance(value, int | float):
                if not f.range.contains(float(value)):
                    raise ScenarioError(
                        name, f"{show(value)} is outside the allowed range {f.range} {f.unit}"
                    )
            core[f.path], si[f.path] = json_safe(value), value
        return patched(self.config, core), patched(self.echo, si)


def _text(config: dict[str, Any]) -> str:
    """The JSON the core reads (what equal configs must give, character for character)."""
    return json.dumps(config, allow_nan=False)


def _tried_values(values: tuple | None, low: float | None, high: float | None) -> list:
    if values is not None and len(set(values)) <= _TRY_EACH:
        return list(dict.fromkeys(values))
    if values is not None:
        low, high = min(values), max(values)
    return [low, 0.5 * (low + high), high]


def _compiles_to_patched(base: Scenario, config: dict, changes: dict[str, Any], paths) -> bool:
    """Whether the scenario with ``changes`` compiles to exactly the base config with the
    values at their ``paths`` (nothing derived from them, nothing refused)."""
    try:
        full = base.with_changes(changes).to_core_config()
    except (ScenarioError, ValueError):
        return False
    patch = {paths[name]: json_safe(v) for name, v in changes.items()}
    return _text(full) == _text(patched(config, patch))


def _corners(tried: dict[str, list]) -> list[dict[str, Any]]:
    """Every combination of the lowest and highest value tried of each field."""
    ends = [sorted({min(v), max(v)}) for v in tried.values()]
    return [dict(zip(tried, combo, strict=True)) for combo in itertools.product(*ends)]


def plan_cases(
    base: Scenario,
    parameters: tuple,
    metrics: tuple[str, ...] = (),
    keep_results: bool = False,
) -> CasePlan:
    """The plan of a study's cases: which of ``parameters`` (``StudyParameter``) are
    patched into the base config (see the module doc)."""
    config, echo = base.to_core_config(), base.to_si_dict()
    whole_study = (
        keep_results or base.model != "lumped" or any(m in NEEDS_SCENARIO for m in metrics)
    )
    candidates: dict[str, tuple[StudyParameter, Any, str]] = {}
    for p in () if whole_study else parameters:
        record, unit = field_of(base, p.name)
        if record.kind in ("float", "int") and record.section not in WHOLE_SECTIONS:
            candidates[p.name] = (p, record, unit)
    paths = {name: tuple(_parse_dotted(name)) for name in candidates}
    tried = {name: _tried_values(p.values, p.low, p.high) for name, (p, _, _) in candidates.items()}
    # Each value on its own ...
    clean = [
        name
        for name in candidates
        if all(_compiles_to_patched(base, config, {name: v}, paths) for v in tried[name])
    ]
    # ... and the fields of one table together, at the corners of their values: the checks
    # between fields of a table (an excitation's stop after its start, a drive's limits) are
    # inequalities, broken at a corner if anywhere; the checks across tables involve the
    # time and record sections, never patched.
    tables: dict[tuple, list[str]] = {}
    for name in clean:
        tables.setdefault(paths[name][:-1], []).append(name)
    fields: dict[str, PatchedField] = {}
    for names in tables.values():
        if len(names) > 1 and (
            len(names) > _MOST_TOGETHER
            or not all(
                _compiles_to_patched(base, config, corner, paths)
                for corner in _corners({n: tried[n] for n in names})
            )
        ):
            continue
        for name in names:
            p, record, unit = candidates[name]
            every_value_tried = p.values is not None and len(tried[name]) == len(set(p.values))
            fields[name] = PatchedField(
                paths[name], unit, None if every_value_tried else record.range
            )
    return CasePlan(config, echo, fields)
