"""Scenario errors: one line per problem naming the field, the value and what is allowed.

:func:`scenario_error` turns pydantic's ValidationError into a :class:`ScenarioError`: every
problem of a file at once (up to :data:`MAX_ERRORS`), dotted field names as the file writes
them (``excitation[0].amplitude``), and an unknown key close to a valid one of its table
reported as a misspelling of it. The tables' valid keys come from the scenario's section
models, handed in as :class:`Tables` (the models are built from this module's errors).
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ValidationError

from .parameters import EXCITATION_KINDS, Parameter, display_unit, section_parameters
from .scenario_fields import NO_TARGET, FieldError, FieldErrors
from .units import show


@dataclass(frozen=True)
class Tables:
    """The scenario's tables by dotted section name (``""`` the top level), and the
    excitation models by kind: where an unknown key's valid neighbours are looked up."""

    sections: dict[str, type[BaseModel]]
    excitations: dict[str, type[BaseModel]]


class ScenarioError(ValueError):
    """A scenario that cannot be used; ``str()`` is one line naming field, value and range.

    Attributes
    ----------
    field : str
        Dotted name of the offending field (``"excitation[0].amplitude"``), or the file path
        for errors of the file as a whole.
    reason : str
        What is wrong and what is allowed.
    source : str or None
        The scenario file, when known.
    """

    def __init__(
        self,
        field: str,
        reason: str,
        source: str | None = None,
        *,
        more: tuple[ScenarioError, ...] = (),
        omitted: int = 0,
    ) -> None:
        self.field = field
        self.reason = reason
        self.source = source
        #: Every problem found in the file, this one first (one line each in ``str()``).
        self.errors: tuple[ScenarioError, ...] = (self, *more)
        #: Problems found but not listed (beyond :data:`MAX_ERRORS`).
        self.omitted = omitted
        lines = [f"{e.field}: {e.reason}" if e.field else e.reason for e in self.errors]
        if omitted:
            lines.append(f"... and {omitted} more")
        super().__init__("\n".join(lines))

    @classmethod
    def of(cls, errors: list[ScenarioError]) -> ScenarioError:
        """One error carrying several: the first names the field, ``errors`` holds all (at
        most :data:`MAX_ERRORS`; ``str()`` has one line per error)."""
        if not errors:
            return cls("scenario", "is not valid")
        if len(errors) == 1:
            return errors[0]
        first, shown = errors[0], errors[:MAX_ERRORS]
        return cls(
            first.field,
            first.reason,
            first.source,
            more=tuple(shown[1:]),
            omitted=len(errors) - len(shown),
        )


#: The most problems of one file listed at once.
MAX_ERRORS = 20


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    prev_index = False
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
            prev_index = True
            continue
        if prev_index and part in EXCITATION_KINDS:
            prev_index = False  # the discriminator's own level in pydantic's location
            continue
        prev_index = False
        out += f".{part}" if out else str(part)
    return out


def _join(field: str, sub: str) -> str:
    if not sub:
        return field
    if sub.startswith("[") or not field:
        return field + sub
    return f"{field}.{sub}"


def _lookup(data: Any, loc: tuple[Any, ...]) -> Any:
    node = data
    for part in loc:
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            continue  # the discriminator level
    return node


def _param_for(field: str) -> Parameter | None:
    name = re.sub(r"\[\d+\]", "", field)
    for p in section_parameters(name.rpartition(".")[0]):
        if p.name == name:
            return p
    return None


def _section_keys(
    field: str, data: Any, loc: tuple[Any, ...], tables: Tables
) -> tuple[str, list[str]] | None:
    """(what the table is, its valid keys) for the table holding ``field``, or None."""
    section = re.sub(r"\[\d+\]", "", field).rpartition(".")[0]
    if section == "excitation":
        entry = _lookup(data, loc[:2])
        kind = entry.get("kind") if isinstance(entry, dict) else None
        if kind in tables.excitations:
            return f" for kind {kind}", list(tables.excitations[kind].model_fields)
    model = tables.sections.get(section)
    return None if model is None else ("", list(model.model_fields))


def _allowed_keys(field: str, data: Any, loc: tuple[Any, ...], tables: Tables) -> str:
    found = _section_keys(field, data, loc, tables)
    if found is None:
        return "unknown key"
    what, keys = found
    return f"unknown key{what} (allowed: {', '.join(keys)})"


def _misspelt(
    field: str, data: Any, loc: tuple[Any, ...], missing: set[str], tables: Tables
) -> str | None:
    """The valid key an unknown key was probably meant to be: a missing one of its table
    first, else any key of the table not given (difflib's closest match), or None."""
    found = _section_keys(field, data, loc, tables)
    if found is None:
        return None
    table, _, key = field.rpartition(".")
    keys = found[1]
    wanted = [k for k in keys if _join(table, k) in missing]
    given = _lookup(data, loc[:-1])
    unused = [k for k in keys if not (isinstance(given, dict) and k in given)]
    for pool in (wanted, unused):
        match = difflib.get_close_matches(key, pool, n=1, cutoff=0.75)
        if match:
            return match[0]
    return None


def scenario_error(
    exc: ValidationError, data: Any, source: str | None, tables: Tables
) -> ScenarioError:
    """Every problem pydantic found, one :class:`ScenarioError` each, combined (file order).

    An unknown key close to a valid one is reported as a misspelling of it, and the missing
    key it was meant to be is then not reported again."""
    errs = exc.errors()
    missing = {_dotted(tuple(e["loc"])) for e in errs if e["type"] == "missing"}
    found: list[ScenarioError] = []
    meant: set[str] = set()
    for err in errs:
        loc = tuple(err["loc"])
        if err["type"] == "extra_forbidden":
            field = _dotted(loc)
            match = _misspelt(field, data, loc, missing, tables)
            if match is not None:
                meant.add(_join(field.rpartition(".")[0], match))
                found.append(ScenarioError(field, f"unknown key; did you mean {match}?", source))
                continue
        cause = err.get("ctx", {}).get("error") if err["type"] == "value_error" else None
        if isinstance(cause, FieldErrors):
            field = _dotted(loc)
            found += [ScenarioError(_join(field, e.sub), e.reason, source) for e in cause.errors]
            continue
        found.append(_one_error(err, data, source, tables))
    found = [e for e in found if not (e.field in meant and e.reason.startswith("missing"))]
    # An amplitude cannot be checked while its target is wrong: the target's error says it.
    entries = [e.field.partition(".")[0] for e in found if not e.reason.endswith(NO_TARGET)]
    found = [
        e
        for e in found
        if not (e.reason.endswith(NO_TARGET) and e.field.partition(".")[0] in entries)
    ]
    return ScenarioError.of(found)


def _one_error(err: Any, data: Any, source: str | None, tables: Tables) -> ScenarioError:
    loc = tuple(err["loc"])
    field = _dotted(loc)
    kind = err["type"]
    given = err.get("input")
    if kind == "value_error":
        cause = err.get("ctx", {}).get("error")
        if isinstance(cause, FieldError):
            return ScenarioError(_join(field, cause.sub), cause.reason, source)
        return ScenarioError(field or "scenario", str(cause), source)
    if kind == "missing":
        p = _param_for(field)
        if p is not None:
            unit = f" in {display_unit(p.unit)}" if p.unit not in ("", "1") else ""
            rng = (
                f", allowed range {p.range}"
                if p.range is not None and not p.range.unbounded
                else ""
            )
            choices = f", one of {', '.join(p.choices)}" if p.choices else ""
            return ScenarioError(field, f"missing (required{unit}{rng}{choices})", source)
        return ScenarioError(field, f"missing (the [{field}] table is required)", source)
    if kind == "extra_forbidden":
        return ScenarioError(field, _allowed_keys(field, data, loc, tables), source)
    if kind == "union_tag_not_found":
        return ScenarioError(
            _join(field, "kind"), f"missing (one of {', '.join(EXCITATION_KINDS)})", source
        )
    if kind == "union_tag_invalid":
        tag = err.get("ctx", {}).get("tag")
        return ScenarioError(
            _join(field, "kind"),
            f"{show(tag)} is not one of {', '.join(EXCITATION_KINDS)}",
            source,
        )
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return ScenarioError(field, f"{show(given)} is not a table", source)
    if kind == "list_type":
        return ScenarioError(
            field, f"{show(given)} is not an array of tables (write [[{field}]])", source
        )
    if kind == "literal_error":
        return ScenarioError(field, f"{show(given)} is not allowed ({err['msg']})", source)
    return ScenarioError(field or "scenario", f"{show(given)}: {err['msg']}", source)
