"""The drive's state machine in a scenario: the ``[operation]`` table's checks between fields
and the scripted ``[[command]]`` entries (docs/scenario-format.md, docs/controller.md).

The fields themselves come from the parameter table (``operation.*``, ``command.*``); the
core's ``DriveStateMachine`` runs them. The recorded ``drive_state`` and ``drive_fault``
columns hold the codes named by :data:`DRIVE_STATES` and :data:`DRIVE_FAULTS`.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "DRIVE_STATES",
    "DRIVE_FAULTS",
    "DRIVE_REACTIONS",
    "operation_problems",
    "command_warnings",
    "state_name",
]

#: ``drive_state`` code -> name (crates/control ``DriveState``).
DRIVE_STATES = (
    "disabled",
    "standstill",
    "approach",
    "pressing",
    "retract",
    "roll_change",
    "fault",
)

#: ``drive_fault`` code -> name (crates/control ``Fault``).
DRIVE_FAULTS = (
    "none",
    "encoder_jump",
    "encoder_frozen",
    "following_error",
    "force_at_limit",
    "bouncing",
    "set_point_watchdog",
    "controller",
)

#: ``Reaction`` code -> name (crates/control ``Reaction``): what the drive does about a fault.
DRIVE_REACTIONS = ("none", "hold_force", "retract", "torque_off")


def state_name(code: float) -> str:
    """The name of a recorded ``drive_state`` code."""
    i = int(code)
    return DRIVE_STATES[i] if 0 <= i < len(DRIVE_STATES) else f"state {i}"


def operation_problems(operation: Any) -> list[tuple[str, str]]:
    """(key, reason) for each position of ``[operation]`` out of order: the approach ends
    below the park position (toward the mill roll), the roll change waits between them."""
    park = operation.park_position
    approach = operation.approach_position
    wait = operation.roll_change_position
    out = []
    if not approach < park:
        out.append(
            (
                "approach_position",
                f"{approach:g} m is not below operation.park_position = {park:g} m (the "
                "approach moves toward the mill roll)",
            )
        )
    elif not approach < wait <= park:
        out.append(
            (
                "roll_change_position",
                f"{wait:g} m is outside (approach_position, park_position] = "
                f"({approach:g}, {park:g}] m",
            )
        )
    return out


def command_warnings(commands: list[Any], start: float, end: float) -> list[str]:
    """Commands that never act inside [start, end), one line each."""
    span = f"the simulated span [{start:g}, {end:g}] s"
    out = []
    for i, c in enumerate(commands):
        if c.time >= end:
            out.append(f"command[{i}].time: {c.time:g} s is after {span}; never given")
        elif c.time < start:
            out.append(
                f"command[{i}].time: {c.time:g} s is before {span}; given at the first sample"
            )
    return out
