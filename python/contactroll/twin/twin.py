"""The twin's operator path: one place where set points and their ramps (OPC 40083 SetRampUp,
SetRampDown) are written and commands given, for OPC UA and the HMI alike. Every write is
validated (type, finite, within the limits), refused with a Bad status and never clamped, and
goes to the audit log with its result; an accepted write is announced to the listeners as a
parameter change (old, new, user).

Approach, Retract, RollChange and Acknowledge are the drive state machine's commands
(crates/control); one its state does not take is refused with ``BadInvalidState`` naming the
state, nothing changed.

The twin is the line's set-point writer as the drive sees it: an accepted write or command, or
a ``Heartbeat``, feeds the state machine's set-point watchdog (``operation.watchdog_time``);
a writer gone silent that long while pressing trips it (fault ``set_point_watchdog``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .. import _core
from ..command_section import DRIVE_FAULTS, DRIVE_REACTIONS, DRIVE_STATES
from .users import AuditLog, User

__all__ = ["Twin", "Limits", "WRITABLE", "RAMPS", "COMMANDS", "HEARTBEAT"]

#: Writable set points (names in the address space) and the core setter of each.
SET_POINTS = {
    "NipForce.SetValue": "set_force_set",
    "DampingConstant.SetValue": "set_damping_constant",
    "DampingEnabled": "set_damping_enabled",
}
#: Writable ramps (OPC 40083 SetRampUp/SetRampDown, totals over the drives) and the key of
#: each in the core's ``ramps()`` / the argument of ``set_ramps``.
RAMPS = {
    "NipForce.SetRampUp": "force_up",
    "NipForce.SetRampDown": "force_down",
    "DampingConstant.SetRampUp": "damping_up",
    "DampingConstant.SetRampDown": "damping_down",
}
#: Every writable node.
WRITABLE = (*SET_POINTS, *RAMPS)
#: Commands (method names in the address space) and the core's name of each.
COMMANDS = {
    "Approach": "approach",
    "Retract": "retract",
    "RollChange": "roll_change",
    "Acknowledge": "acknowledge",
}
#: The method that only confirms the set points (the watchdog's heartbeat), changing nothing.
HEARTBEAT = "Heartbeat"
#: ``drive_state`` code -> the State node's text (crates/control ``DriveState``).
STATES = tuple(name.title().replace("_", "") for name in DRIVE_STATES)
#: Snapshot key of each writable node (its current value).
_SNAPSHOT_KEY = {
    "NipForce.SetValue": "force_set",
    "DampingConstant.SetValue": "damping_constant",
    "DampingEnabled": "damping_enabled",
}


@dataclass(frozen=True)
class Limits:
    """Allowed range of a controlled parameter (SI) and of its ramps, (0, ``ramp_max``] per
    second: at ``ramp_max`` = (max − min)/T_s the whole range is crossed in one sample."""

    unit: str
    min_value: float
    max_value: float
    ramp_max: float


@dataclass(frozen=True)
class Outcome:
    """Result of a write or a command: an OPC UA status name and a one-line message."""

    status: str
    message: str = ""

    @property
    def good(self) -> bool:
        return self.status == "Good"


def twin_core_config(core_config: dict[str, Any], sample_time: float) -> dict[str, Any]:
    """The scenario's core config for the twin: recorded at about 1 kHz for the trends, the
    schedule dropped (operators drive the twin, a script would overwrite their writes)."""
    cfg = json.loads(json.dumps(core_config))
    cfg["record"] = {"every": max(1, round(1e-3 / sample_time)), "windows": []}
    cfg["schedule"] = []
    return cfg


class Twin:
    """The native core of a scenario, with the operator's write and command path."""

    def __init__(
        self,
        core_config: dict[str, Any],
        audit: AuditLog,
        nip_force_max: float | None = None,
        damping_constant_max: float = 1e6,
        ring_rows: int = 20_000,
    ) -> None:
        self.sample_time = float(core_config["time"]["sample_time"])
        cfg = twin_core_config(core_config, self.sample_time)
        self.core_config = cfg
        self.record_every = cfg["record"]["every"]
        self.sim = _core.Simulation(json.dumps(cfg, allow_nan=False), ring_rows)
        drive = cfg["drive"]
        peak_total = float(drive.get("peak_force", 1e300)) * int(drive.get("count", 2))
        if nip_force_max is None:
            nip_force_max = peak_total if peak_total < 1e299 else 20_000.0
        ts = self.sample_time
        self.limits = {
            "NipForce": Limits("N", 0.0, float(nip_force_max), nip_force_max / ts),
            "DampingConstant": Limits(
                "N·s/m", 0.0, float(damping_constant_max), damping_constant_max / ts
            ),
        }
        # The twin writes the set points live: its writers keep the watchdog alive.
        self.sim.watch_set_point_writer()
        self.audit = audit
        self.listeners: list[Callable[[dict[str, Any]], None]] = []

    def snapshot(self) -> dict[str, Any]:
        return self.sim.snapshot()

    def ramps(self) -> dict[str, float]:
        """The ramps in use by node (``RAMPS``), per second (inf: a step)."""
        rates = self.sim.ramps()
        return {node: rates[key] for node, key in RAMPS.items()}

    def value(self, node: str) -> Any:
        """The current value of a writable node (None for any other)."""
        if node in RAMPS:
            return self.ramps()[node]
        if node not in SET_POINTS:
            return None
        value = self.snapshot()[_SNAPSHOT_KEY[node]]
        return bool(value) if node == "DampingEnabled" else value

    def _apply(self, node: str, value: Any) -> None:
        if node in RAMPS:
            rates = self.sim.ramps()
            rates[RAMPS[node]] = float(value)
            self.sim.set_ramps(
                rates["force_up"], rates["force_down"], rates["damping_up"], rates["damping_down"]
            )
        else:
            getattr(self.sim, SET_POINTS[node])(value)

    def _announce(self, event: dict[str, Any]) -> None:
        for listener in list(self.listeners):
            listener(event)

    def check(self, node: str, value: Any) -> Outcome:
        """Whether ``value`` may be written to ``node`` (type, finite, range), no side effect."""
        if node not in WRITABLE:
            return Outcome("BadNotWritable", f"{node}: not writable")
        if node == "DampingEnabled":
            if not isinstance(value, bool):
                return Outcome("BadTypeMismatch", f"{node}: {value!r} is not a Boolean")
            return Outcome("Good")
        if isinstance(value, bool) or not isinstance(value, int | float):
            return Outcome("BadTypeMismatch", f"{node}: {value!r} is not a number")
        lim = self.limits[node.split(".")[0]]
        if node in RAMPS:
            if not (math.isfinite(value) and 0.0 < value <= lim.ramp_max):
                return Outcome(
                    "BadOutOfRange",
                    f"{node}: {value!r} is outside the allowed range "
                    f"(0, {lim.ramp_max:g}] {lim.unit}/s",
                )
            return Outcome("Good")
        if not (math.isfinite(value) and lim.min_value <= value <= lim.max_value):
            return Outcome(
                "BadOutOfRange",
                f"{node}: {value!r} is outside the allowed range "
                f"[{lim.min_value:g}, {lim.max_value:g}] {lim.unit}",
            )
        return Outcome("Good")

    def write(self, node: str, value: Any, user: User, via: str) -> Outcome:
        """Write a set point or a ramp for ``user``: role, type and range checked; audited."""
        old = self.value(node)
        if not user.may_write:
            outcome = Outcome(
                "BadUserAccessDenied", f"{node}: {user.label} ({user.role}) may not write"
            )
        else:
            outcome = self.check(node, value)
        if outcome.good:
            self._apply(node, value)
            self.sim.set_point_heartbeat()
        self.audit.write(user, via, node, old, value, outcome.status)
        if outcome.good:
            self._announce(
                {
                    "kind": "parameter_change",
                    "node": node,
                    "old": old,
                    "new": value,
                    "user": user.label,
                }
            )
        return outcome

    def command(self, name: str, user: User, via: str) -> Outcome:
        """Give a command (``COMMANDS`` or ``HEARTBEAT``) for ``user``: the one path of OPC UA
        and the HMI. An accepted command is a heartbeat of the set-point watchdog; an accepted
        ``Heartbeat`` changes nothing else and is not logged (a line sends one a second)."""
        if name not in COMMANDS and name != HEARTBEAT:
            known = ", ".join((*COMMANDS, HEARTBEAT))
            outcome = Outcome("BadMethodInvalid", f"{name}: not a command ({known})")
        elif not user.may_write:
            outcome = Outcome(
                "BadUserAccessDenied", f"{name}: {user.label} ({user.role}) may not command"
            )
        elif name == HEARTBEAT:
            self.sim.set_point_heartbeat()
            return Outcome("Good")
        else:
            try:
                self.sim.command(COMMANDS[name])
                self.sim.set_point_heartbeat()
                outcome = Outcome("Good")
            except ValueError:  # the state does not take it: nothing changed
                state = drive_state(self.sim.snapshot())
                outcome = Outcome("BadInvalidState", f"{name}: refused in the state {state}")
        self.audit.write(user, via, name, None, None, outcome.status)
        return outcome


def drive_state(snapshot: dict[str, Any]) -> str:
    """The drive state machine's state in words (``STATES``)."""
    return STATES[int(snapshot["drive_state"])]


def drive_fault(snapshot: dict[str, Any]) -> tuple[str, str]:
    """The latched fault of the state machine and its reaction, in words (``DRIVE_FAULTS``,
    ``DRIVE_REACTIONS``; ``("none", "none")`` without a fault)."""
    return (
        DRIVE_FAULTS[int(snapshot["drive_fault"])],
        DRIVE_REACTIONS[int(snapshot["drive_reaction"])],
    )


#: Alarm severities (OPC UA 1–1000): the drive's fault by its reaction, the controller's
#: error, bouncing.
FAULT_SEVERITY = {"hold_force": 700, "retract": 800, "torque_off": 900}
SEVERITY = {"DriveError": 800, "Bouncing": 600}
#: The alarms (condition names), in the order their events are made.
ALARMS = ("DriveFault", "DriveError", "Bouncing")


class AlarmWatch:
    """Alarms from successive snapshots: raised and cleared transitions of the state
    machine's latched fault (with its name and reaction), of the controller's error and of
    bouncing, as events for the listeners."""

    def __init__(self) -> None:
        #: Per alarm: what is active (the fault's name and reaction) or None.
        self.active: dict[str, tuple[str, str] | None] = dict.fromkeys(ALARMS)
        #: The raised event of each active alarm.
        self.raised: dict[str, dict[str, Any]] = {}

    @staticmethod
    def _now(snapshot: dict[str, Any]) -> dict[str, tuple[str, str] | None]:
        fault, reaction = drive_fault(snapshot)
        return {
            "DriveFault": None if fault == "none" else (fault, reaction),
            "DriveError": ("error", "") if snapshot["error"] else None,
            "Bouncing": ("bouncing", "") if snapshot["bouncing"] else None,
        }

    def update(self, snapshot: dict[str, Any]) -> list[dict[str, Any]]:
        events = []
        for name, now in self._now(snapshot).items():
            was = self.active[name]
            if now == was:
                continue
            if was is not None:  # a fault replaced by another: the old one clears first
                events.append(_alarm_event(name, False, was, snapshot))
                del self.raised[name]
            if now is not None:
                events.append(_alarm_event(name, True, now, snapshot))
                self.raised[name] = events[-1]
            self.active[name] = now
        return events


def _alarm_event(
    name: str, on: bool, what: tuple[str, str], snapshot: dict[str, Any]
) -> dict[str, Any]:
    """One raised or cleared alarm; a DriveFault names its fault and reaction."""
    event: dict[str, Any] = {"kind": "alarm", "name": name, "active": on, "t": snapshot["t"]}
    change = "raised" if on else "cleared"
    if name == "DriveFault":
        fault, reaction = what
        event.update(fault=fault, reaction=reaction, severity=FAULT_SEVERITY.get(reaction, 900))
        event["message"] = f"DriveFault {fault} {change} (reaction {reaction})"
    else:
        event["severity"] = SEVERITY[name]
        event["message"] = f"{name} {change}"
        if name == "DriveError" and on:
            event["message"] += f" (error codes {snapshot['error_codes']})"
    return event
