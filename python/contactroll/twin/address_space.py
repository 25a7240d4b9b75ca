"""The twin's OPC UA address space (namespace ``urn:contactroll``, DESIGN.md §4), after the
patterns of OPC 40083 (ControlledParameterType) and OPC 40084-1 (GapType.ContactForce).

Node ids are strings in the contactroll namespace, the browse path with dots:
``ns=<urn:contactroll>;s=ContactRollDrive.NipForce.SetValue``. :data:`VALUES` says which
latest value of the core each readable node shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from asyncua import Server, ua
from asyncua.server.event_generator import EventGenerator

from .twin import ALARMS, COMMANDS, HEARTBEAT, RAMPS, WRITABLE, Twin, drive_state

__all__ = ["NAMESPACE", "ROOT", "AddressSpace", "build_address_space", "VALUES"]

NAMESPACE = "urn:contactroll"
ROOT = "ContactRollDrive"
_D, _B, _S, _U = (
    ua.VariantType.Double,
    ua.VariantType.Boolean,
    ua.VariantType.String,
    ua.VariantType.UInt64,
)

#: Readable nodes under ContactRollDrive: (name, variant type, unit, value from a snapshot).
VALUES: list[tuple[str, ua.VariantType, str, Any]] = [
    ("NipForce.ActualValue", _D, "N", lambda s: s["f_set_ramped"]),
    (
        "DampingConstant.ActualValue",
        _D,
        "N·s/m",
        lambda s: s["damping_constant_ramped"] if s["damping_enabled"] else 0.0,
    ),
    ("ContactForce", _D, "N", lambda s: s["f_nip"]),
    ("MotorForce", _D, "N", lambda s: s["f_mot"]),
    ("DampingForce", _D, "N", lambda s: s["f_d"]),
    ("Position", _D, "m", lambda s: s["x_cw"]),
    ("Speed", _D, "m/s", lambda s: s["v_cw"]),
    ("Penetration", _D, "m", lambda s: s["delta"]),
    ("Bouncing", _B, "", lambda s: bool(s["bouncing"])),
    ("WoundRollRadius", _D, "m", lambda s: s["radius"]),
    ("State", _S, "", drive_state),
    ("SimulatedTime", _D, "s", lambda s: s["t"]),
]
#: Per-drive values under TendingSide (drive 0) and DriveSide (drive 1).
SIDES = ("TendingSide", "DriveSide")
SIDE_VALUES: list[tuple[str, ua.VariantType, str, str]] = [
    ("MotorForce", _D, "N", "motor_forces"),
    ("Position", _D, "m", "positions"),
    ("Speed", _D, "m/s", "speeds"),
    ("Error", _B, "", "errors"),
]
#: The pacer's counts under ContactRollDrive.Twin.
PACING = [
    ("MissedDeadlines", "missed_deadlines"),
    ("MissedSamples", "missed_samples"),
    ("Batches", "batches"),
]


@dataclass
class AddressSpace:
    idx: int
    writable: dict[ua.NodeId, str] = field(default_factory=dict)
    methods: dict[ua.NodeId, str] = field(default_factory=dict)
    readable: dict[str, tuple[ua.NodeId, ua.VariantType]] = field(default_factory=dict)
    drive: Any = None
    change_events: Any = None
    #: One event generator per alarm (``ALARMS``): each its own condition (ConditionId).
    alarms: dict[str, Any] = field(default_factory=dict)

    def nodeid(self, path: str) -> ua.NodeId:
        return ua.NodeId(f"{ROOT}.{path}", self.idx)


def _eu(unit: str) -> ua.EUInformation:
    return ua.EUInformation(
        NamespaceUri="http://www.opcfoundation.org/UA/units/un/cefact",
        UnitId=-1,
        DisplayName=ua.LocalizedText(unit),
        Description=ua.LocalizedText(unit),
    )


async def _variable(
    space: AddressSpace, parent: Any, path: str, value: Any, vtype: ua.VariantType, unit: str = ""
) -> Any:
    name = path.rsplit(".", 1)[-1]
    node = await parent.add_variable(
        space.nodeid(path), ua.QualifiedName(name, space.idx), ua.Variant(value, vtype)
    )
    if unit:
        await node.add_property(
            ua.NodeId(f"{ROOT}.{path}.EngineeringUnits", space.idx),
            "EngineeringUnits",
            _eu(unit),
            ua.VariantType.ExtensionObject,
        )
    return node


async def build_address_space(server: Server, twin: Twin) -> AddressSpace:
    """Add ContactRollDrive with its controlled parameters, values, sides, methods and event
    types to ``server``."""
    idx = await server.register_namespace(NAMESPACE)
    space = AddressSpace(idx)
    objects = server.nodes.objects
    drive = await objects.add_object(ua.NodeId(ROOT, idx), ua.QualifiedName(ROOT, idx))
    space.drive = drive
    snap = twin.snapshot()
    ramps = twin.ramps()
    for name, limits, initial in (
        ("NipForce", twin.limits["NipForce"], snap["force_set"]),
        ("DampingConstant", twin.limits["DampingConstant"], snap["damping_constant"]),
    ):
        param = await drive.add_object(space.nodeid(name), ua.QualifiedName(name, idx))
        set_value = await _variable(
            space, param, f"{name}.SetValue", float(initial), _D, limits.unit
        )
        await set_value.set_writable()
        space.writable[space.nodeid(f"{name}.SetValue")] = f"{name}.SetValue"
        for key, value in (
            ("MinValue", limits.min_value),
            ("MaxValue", limits.max_value),
            ("SetRampUp", ramps[f"{name}.SetRampUp"]),
            ("SetRampDown", ramps[f"{name}.SetRampDown"]),
        ):
            unit = limits.unit if key.endswith("Value") else f"{limits.unit}/s"
            node = await _variable(space, param, f"{name}.{key}", float(value), _D, unit)
            if f"{name}.{key}" in RAMPS:  # OPC 40083: the ramps are set points too
                await node.set_writable()
                space.writable[space.nodeid(f"{name}.{key}")] = f"{name}.{key}"
    enabled = await _variable(space, drive, "DampingEnabled", bool(snap["damping_enabled"]), _B)
    await enabled.set_writable()
    space.writable[space.nodeid("DampingEnabled")] = "DampingEnabled"
    assert set(space.writable.values()) == set(WRITABLE)
    for path, vtype, unit, get in VALUES:
        if path.count(".") == 0:
            await _variable(space, drive, path, get(snap), vtype, unit)
        else:
            parent = server.get_node(space.nodeid(path.split(".")[0]))
            await _variable(space, parent, path, get(snap), vtype, unit)
        space.readable[path] = (space.nodeid(path), vtype)
    for side in SIDES:
        obj = await drive.add_object(space.nodeid(side), ua.QualifiedName(side, idx))
        for name, vtype, unit, _ in SIDE_VALUES:
            path = f"{side}.{name}"
            await _variable(space, obj, path, False if vtype == _B else 0.0, vtype, unit)
            space.readable[path] = (space.nodeid(path), vtype)
    pacing = await drive.add_object(space.nodeid("Twin"), ua.QualifiedName("Twin", idx))
    for name, _ in PACING:
        await _variable(space, pacing, f"Twin.{name}", 0, _U)
        space.readable[f"Twin.{name}"] = (space.nodeid(f"Twin.{name}"), _U)

    def _refuse(parent: Any) -> list[ua.Variant]:  # Calls are answered by the processor
        raise ua.uaerrors.BadUserAccessDenied

    for name in (*COMMANDS, HEARTBEAT):
        await drive.add_method(space.nodeid(name), ua.QualifiedName(name, idx), _refuse, [], [_S])
        space.methods[space.nodeid(name)] = name

    change_type = await server.create_custom_event_type(
        idx,
        "ParameterChangeEventType",
        ua.ObjectIds.BaseEventType,
        [("Parameter", _S), ("OldValue", _D), ("NewValue", _D), ("User", _S)],
    )
    # The alarms are conditions (AlarmConditionType) with the drive fault's name and reaction.
    alarm_type = await server.create_custom_event_type(
        idx,
        "DriveAlarmConditionType",
        ua.ObjectIds.AlarmConditionType,
        [("Fault", _S), ("Reaction", _S)],
    )
    await drive.set_event_notifier([ua.EventNotifier.SubscribeToEvents])
    space.change_events = await server.get_event_generator(change_type, drive)
    for i, name in enumerate(ALARMS):
        gen = EventGenerator(server.iserver.isession)
        # The drive generates the type once (a second HasGeneratesEvent would be a duplicate).
        await gen.init(alarm_type, drive, add_generates_event=i == 0)
        gen.event.NodeId = space.nodeid(f"Alarms.{name}")  # the ConditionId
        gen.event.ConditionName = name
        space.alarms[name] = gen
    return space


async def trigger_alarm(space: AddressSpace, event: dict[str, Any]) -> None:
    """Report an alarm event (``AlarmWatch``) as its condition's new state: active and
    retained while raised (ConditionRefresh replays it), inactive once cleared. The drive's
    Acknowledge method clears a fault; the condition's own methods are not offered."""
    gen = space.alarms[event["name"]]
    e, on = gen.event, bool(event["active"])
    e.Severity = int(event["severity"])
    e.Fault = event.get("fault", "")
    e.Reaction = event.get("reaction", "")
    e.Retain = on
    for state, value, true, false in (
        ("EnabledState", True, "Enabled", "Disabled"),
        ("ActiveState", on, "Active", "Inactive"),
        ("AckedState", not on, "Acknowledged", "Unacknowledged"),
        ("ConfirmedState", not on, "Confirmed", "Unconfirmed"),
    ):
        setattr(e, state, ua.LocalizedText(true if value else false))
        setattr(e, f"{state}/Id", value)
    await gen.trigger(message=event["message"])


def snapshot_values(
    space: AddressSpace, snap: dict[str, Any], pacing: dict[str, Any], twin: Twin
) -> list[tuple[ua.NodeId, ua.DataValue]]:
    """The (node id, value) of every readable node for the latest snapshot."""
    out: list[tuple[ua.NodeId, ua.DataValue]] = []

    def put(path: str, value: Any) -> None:
        nodeid, vtype = space.readable[path]
        if vtype == _D and not math.isfinite(value):
            value = float("nan")
        out.append((nodeid, ua.DataValue(ua.Variant(value, vtype))))

    for path, _, _, get in VALUES:
        put(path, get(snap))
    count = len(snap["motor_forces"])
    for i, side in enumerate(SIDES):
        k = min(i, count - 1)
        for name, vtype, _, key in SIDE_VALUES:
            value = snap[key][k]
            put(f"{side}.{name}", bool(value) if vtype == _B else float(value))
    for name, key in PACING:
        put(f"Twin.{name}", int(pacing[key]))
    for path, key in (
        ("NipForce.SetValue", "force_set"),
        ("DampingConstant.SetValue", "damping_constant"),
    ):
        out.append((space.nodeid(path), ua.DataValue(ua.Variant(float(snap[key]), _D))))
    for path, rate in twin.ramps().items():
        out.append((space.nodeid(path), ua.DataValue(ua.Variant(float(rate), _D))))
    out.append(
        (
            space.nodeid("DampingEnabled"),
            ua.DataValue(ua.Variant(bool(snap["damping_enabled"]), _B)),
        )
    )
    return out
