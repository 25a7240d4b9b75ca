"""The ``[distributed]`` section of a scenario (``model = "distributed"``, docs/distributed.md):
its schema, built from the parameter table's ``distributed.*`` records, and the checks
between its fields and the rest of the scenario (width, node count, excitations).

:mod:`contactroll.scenario` holds :data:`DistributedSection` as its ``distributed`` table and
calls :func:`check_distributed` once the scenario is valid otherwise.
"""

from typing import Any

from pydantic import Field, create_model

from .parameters import section_parameters
from .scenario_fields import FieldError, FieldErrors, Section, field_spec

__all__ = ["DistributedSection", "check_distributed"]


def _table(section: str, name: str, **extra: Any):
    fields = {p.key: field_spec(p) for p in section_parameters(section)}
    return create_model(name, __base__=Section, **fields, **extra)


# Module attributes, so that pickle finds them (studies send scenarios to other processes).
DistributedSegment = _table("distributed.segment", "DistributedSegment")
DistributedRoll = _table(
    "distributed.roll", "DistributedRoll", segments=(list[DistributedSegment], ...)
)
DistributedShaft = _table(
    "distributed.shaft", "DistributedShaft", segments=(list[DistributedSegment], ...)
)
DistributedProfile = _table("distributed.profile", "DistributedProfile")
#: The ``[distributed]`` table: both rolls, the optional inner shaft, the surface profile.
DistributedSection = _table(
    "distributed",
    "DistributedSection",
    contact_roll=(DistributedRoll, ...),
    mill_roll=(DistributedRoll, ...),
    shaft=(DistributedShaft | None, None),
    profile=(DistributedProfile, Field(default_factory=DistributedProfile)),
)


def _segment_problems(name: str, segments, width: float, nodes: int):
    """(reason, field) of each segment outside the width and of a gap in the cover."""
    for i, s in enumerate(segments):
        at = f"distributed.{name}.segments[{i}]"
        if not s.start < width:
            yield f"{s.start:g} m is not inside the width [0, {width:g}) m", f"{at}.start"
        if not s.start < s.end <= width * (1 + 1e-12):
            yield (
                f"{s.end:g} m is outside the allowed range (start, {width:g}] m (the width)",
                f"{at}.end",
            )
        if not s.inner_radius < s.outer_radius:
            yield (
                f"{s.inner_radius:g} m is not below outer_radius = {s.outer_radius:g} m",
                f"{at}.inner_radius",
            )
    h = width / (nodes - 1)
    for e in range(nodes - 1):
        middle = (e + 0.5) * h
        if not any(s.start <= middle <= s.end for s in segments):
            yield (
                f"no segment holds y = {middle:g} m: the segments must cover the width "
                f"[0, {width:g}] m",
                f"distributed.{name}.segments",
            )
            return


def _problems(scenario):
    d = scenario.distributed
    if d is None:
        if scenario.model == "distributed":
            yield (
                'missing (model = "distributed" needs the [distributed] table with '
                "contact_roll and mill_roll)",
                "distributed",
            )
        return
    width = scenario.winding.width
    if scenario.drive.count != 2:
        yield (
            f"{scenario.drive.count} is outside the allowed range {{2}} for model = "
            '"distributed" (one drive at each end)',
            "drive.count",
        )
    for name in ("contact_roll", "mill_roll"):
        yield from _segment_problems(name, getattr(d, name).segments, width, d.nodes)
    if d.shaft is not None:
        yield from _segment_problems("shaft", d.shaft.segments, width, d.nodes)
        lo = min(s.start for s in d.contact_roll.segments)
        hi = max(s.end for s in d.contact_roll.segments)
        for i, y in enumerate(d.shaft.bearings):
            if not lo <= y <= hi:
                yield (
                    f"{y:g} m is outside the shell [{lo:g}, {hi:g}] m",
                    f"distributed.shaft.bearings[{i}]",
                )
    p = d.profile
    if p.thickness_variation is not None and len(p.thickness_variation) != d.nodes:
        yield (
            f"{len(p.thickness_variation)} values, but distributed.nodes = {d.nodes} (one per "
            "node)",
            "distributed.profile.thickness_variation",
        )
    if not p.edge_drop_length <= width / 2:
        yield (
            f"{p.edge_drop_length:g} m is outside the allowed range [0, {width / 2:g}] m "
            "(half the width)",
            "distributed.profile.edge_drop_length",
        )
    for key in ("bump_position", "bump_width"):
        if not getattr(p, key) <= width:
            yield (
                f"{getattr(p, key):g} m is outside the allowed range [0, {width:g}] m",
                f"distributed.profile.{key}",
            )
    yield from _rotating_problems(p, width)
    for key, what in (("excitation_widths", "widths"), ("excitation_positions", "positions")):
        yield from _per_excitation(key, what, getattr(d, key), len(scenario.excitation), width)


def _rotating_problems(p, width: float):
    """(reason, field) of a turning bump without its shape along the width or around the
    roll."""
    if not p.rotating:
        return
    needs = "profile.rotating needs a bump"
    if p.bump_height == 0:
        yield f"0 m: {needs} (a height in (-0.1, 0.1) m, not 0)", "distributed.profile.bump_height"
    if not p.bump_width > 0:
        yield (
            f"{p.bump_width:g} m is outside the allowed range (0, {width:g}] m ({needs})",
            "distributed.profile.bump_width",
        )
    if not p.bump_arc_length > 0:
        yield (
            f"{p.bump_arc_length:g} m is outside the allowed range (0, inf) m (its length "
            "around the roll, profile.rotating)",
            "distributed.profile.bump_arc_length",
        )


def _per_excitation(key: str, what: str, values, excitations: int, width: float):
    """(reason, field) of a per-excitation list of lengths (m) not one per excitation or
    beyond the width."""
    if values is None:
        return
    if len(values) != excitations:
        yield (
            f"{len(values)} {what} for {excitations} excitations (one per excitation)",
            f"distributed.{key}",
        )
    for i, y in enumerate(values):
        if not y <= width:
            yield (
                f"{y:g} m is outside the allowed range [0, {width:g}] m (the width)",
                f"distributed.{key}[{i}]",
            )


def check_distributed(scenario) -> None:
    """Raise every problem of the distributed section at once (a :class:`FieldErrors` of one
    :class:`FieldError` each), or return."""
    problems = [FieldError(reason, at) for reason, at in _problems(scenario)]
    if len(problems) == 1:
        raise problems[0]
    if problems:
        raise FieldErrors(problems)
