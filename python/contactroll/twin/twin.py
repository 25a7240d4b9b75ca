"""The twin's operator path: one place where set points are written and commands given, for
OPC UA and the HMI alike. Every write is validated (type, finite, within the limits), refused
with a Bad status and never clamped, and goes to the audit log with its result; an accepted
write is announced to the listeners as a parameter change (old, new, user).

Approach, Retract, RollChange and Acknowledge are the drive state machine's commands
(crates/control); one its state does not take is refused with ``BadInvalidState`` naming the
state, nothing changed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .. import _core
from .users import AuditLog, User

__all__ = ["Twin", "Limits", "WRITABLE", "COMMANDS"]

#: Writable nodes (names in the address space) and the core setter of each.
WRITABLE = {
    "NipForce.SetValue": "set_force_set",
    "DampingConstant.SetValue": "set_damping_constant",
    "DampingEnabled": "set_damping_enabled",
}
#: Commands (method names in the address space) and the core's name of each.
COMMANDS = {
    "Approach": "approach",
    "Retract": "retract",
    "RollChange": "roll_change",
    "Acknowledge": "acknowledge",
}
#: ``drive_state`` code -> the State node's text (crates/control ``DriveState``).
STATES = ("Disabled", "Standstill", "Approach", "Pressing", "Retract", "RollChange", "Fault")
#: Snapshot key of each writable node (its current value).
_SNAPSHOT_KEY = {
    "NipForce.SetValue": "force_set",
    "DampingConstant.SetValue": "damping_constant",
    "DampingEnabled": "damping_enabled",
}


@dataclass(frozen=True)
class Limits:
    """Allowed range of a controlled parameter (SI) and its ramps (per second)."""

    unit: str
    min_value: float
    max_value: float
    ramp_up: float
    ramp_down: float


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
        ramp = float(drive.get("force_ramp", 1e300))
        ramp = math.inf if ramp >= 1e299 else ramp
        self.limits = {
            "NipForce": Limits("N", 0.0, float(nip_force_max), ramp, ramp),
            # The damping constant acts at the next sample (no ramp): it scales the damping
            # force F_d = B_L·diff_speed, whose mean is zero, so it never steps the pressing force.
            "DampingConstant": Limits(
                "N·s/m", 0.0, float(damping_constant_max), math.inf, math.inf
            ),
        }
        self.audit = audit
        self.listeners: list[Callable[[dict[str, Any]], None]] = []

    def snapshot(self) -> dict[str, Any]:
        return self.sim.snapshot()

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
        if not (math.isfinite(value) and lim.min_value <= value <= lim.max_value):
            return Outcome(
                "BadOutOfRange",
                f"{node}: {value!r} is outside the allowed range "
                f"[{lim.min_value:g}, {lim.max_value:g}] {lim.unit}",
            )
        return Outcome("Good")

    def write(self, node: str, value: Any, user: User, via: str) -> Outcome:
        """Write a set point for ``user``: role, type and range checked; audited."""
        old = self.snapshot().get(_SNAPSHOT_KEY.get(node, ""), None)
        if node == "DampingEnabled" and old is not None:
            old = bool(old)
        if not user.may_write:
            outcome = Outcome(
                "BadUserAccessDenied", f"{node}: {user.label} ({user.role}) may not write"
            )
        else:
            outcome = self.check(node, value)
        if outcome.good:
            getattr(self.sim, WRITABLE[node])(value)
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
        """Give a command (``COMMANDS``) for ``user``: the one path of OPC UA and the HMI."""
        if name not in COMMANDS:
            outcome = Outcome("BadMethodInvalid", f"{name}: not a command ({', '.join(COMMANDS)})")
        elif not user.may_write:
            outcome = Outcome(
                "BadUserAccessDenied", f"{name}: {user.label} ({user.role}) may not command"
            )
        else:
            try:
                self.sim.command(COMMANDS[name])
                outcome = Outcome("Good")
            except ValueError:  # the state does not take it: nothing changed
                state = drive_state(self.sim.snapshot())
                outcome = Outcome("BadInvalidState", f"{name}: refused in the state {state}")
        self.audit.write(user, via, name, None, None, outcome.status)
        return outcome


def drive_state(snapshot: dict[str, Any]) -> str:
    """The drive state machine's state in words (``STATES``)."""
    return STATES[int(snapshot["drive_state"])]


class AlarmWatch:
    """Alarms from successive snapshots: raised and cleared transitions of the drive error
    and of bouncing, as events for the listeners."""

    def __init__(self) -> None:
        self.active: dict[str, bool] = {"DriveError": False, "Bouncing": False}

    def update(self, snapshot: dict[str, Any]) -> list[dict[str, Any]]:
        now = {"DriveError": bool(snapshot["error"]), "Bouncing": bool(snapshot["bouncing"])}
        events = []
        for name, on in now.items():
            if on != self.active[name]:
                severity = 800 if name == "DriveError" else 600
                text = f"{name} {'raised' if on else 'cleared'}"
                if name == "DriveError" and on:
                    text += f" (error codes {snapshot['error_codes']})"
                events.append(
                    {
                        "kind": "alarm",
                        "name": name,
                        "active": on,
                        "severity": severity,
                        "message": text,
                        "t": snapshot["t"],
                    }
                )
                self.active[name] = on
        return events
