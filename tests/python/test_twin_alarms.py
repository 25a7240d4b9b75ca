"""The drive's faults over OPC UA: the state machine's latched fault as an AlarmConditionType
condition received over a subscription (raised with its fault and reaction, retained for
ConditionRefresh, cleared by Acknowledge), fed here by the set-point watchdog that a silent
writer trips and a Heartbeat keeps alive."""

from __future__ import annotations

import asyncio
import time

import pytest

pytest.importorskip("asyncua")

from asyncua import Client, ua  # noqa: E402
from twin_support import PASSWORDS, TwinThread, client_certificate, twin_config  # noqa: E402

WATCHDOG = 0.5  # s: operation.watchdog_time of the twin's scenario


@pytest.fixture(scope="module")
def twin(tmp_path_factory, request):
    from contactroll import load_scenario

    tmp = tmp_path_factory.mktemp("alarms")
    scenario = load_scenario(request.config.rootpath / "tests/python/data/small-winder.toml")
    core = scenario.to_core_config()
    core["operation"] = {"watchdog_time": WATCHDOG}
    t = TwinThread(core, twin_config(tmp / "state"))
    t.cert = client_certificate(tmp / "certs", "alarms")
    t.trust(t.cert[0])
    yield t
    t.stop()


async def _operator(twin) -> Client:
    cert, key = twin.cert
    c = Client(twin.url, timeout=10)
    c.application_uri = "urn:contactroll:test:alarms"
    c.set_user("alice")
    c.set_password(PASSWORDS["alice"])
    await c.set_security_string(f"Basic256Sha256,SignAndEncrypt,{cert},{key}")
    await c.connect()
    return c


async def _until(predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        await asyncio.sleep(0.02)
    return predicate()


def test_a_watchdog_fault_arrives_as_an_alarm_condition_and_acknowledge_clears_it(twin):
    async def go():
        c = await _operator(twin)
        idx = await c.get_namespace_index("urn:contactroll")
        drive = c.get_node(ua.NodeId("ContactRollDrive", idx))
        state = c.get_node(ua.NodeId("ContactRollDrive.State", idx))
        alarm_type = await c.nodes.base_event_type.get_child(
            [
                "0:ConditionType",
                "0:AcknowledgeableConditionType",
                "0:AlarmConditionType",
                f"{idx}:DriveAlarmConditionType",
            ]
        )
        events = []

        class Handler:
            def event_notification(self, event):
                events.append(event.get_event_props_as_fields_dict())

        def faults(active):
            return [
                e
                for e in events
                if e["ConditionName"].Value == "DriveFault" and e["ActiveState/Id"].Value is active
            ]

        sub = await c.create_subscription(50, Handler())
        try:
            await sub.subscribe_alarms_and_conditions(drive, alarm_type)
            # Nobody wrote since the start: the watchdog has tripped; ConditionRefresh replays
            # the retained condition.
            assert await _until(lambda: twin.running.twin.snapshot()["drive_fault"] == 6, 10)
            await c.nodes.server.call_method(
                ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh),
                ua.Variant(sub.subscription_id, ua.VariantType.UInt32),
            )
            assert await _until(lambda: faults(True), 5), events
            raised = faults(True)[-1]
            assert await state.read_value() == "Fault"
            await drive.call_method(ua.NodeId("ContactRollDrive.Acknowledge", idx))
            assert await _until(lambda: faults(False), 5), events
            # A heartbeat every 0.1 s holds the drive pressing for 3 watchdog times.
            count = len(faults(True))
            for _ in range(round(3 * WATCHDOG / 0.1)):
                await drive.call_method(ua.NodeId("ContactRollDrive.Heartbeat", idx))
                await asyncio.sleep(0.1)
            assert await state.read_value() == "Pressing"
            assert len(faults(True)) == count, "no fault while the heartbeat beats"
            # Silent again: raised after the watchdog time.
            silent = time.monotonic()
            assert await _until(lambda: len(faults(True)) > count, 10 * WATCHDOG), events
            after = time.monotonic() - silent
        finally:
            await c.disconnect()
        return raised, faults(True)[-1], after

    refreshed, raised, after = asyncio.run(asyncio.wait_for(go(), 60))
    for e in (refreshed, raised):
        assert e["Fault"].Value == "set_point_watchdog"
        assert e["Reaction"].Value == "hold_force"
        assert e["Retain"].Value is True
        assert e["Severity"].Value == 700
        assert "set_point_watchdog" in e["Message"].Value.Text
    assert after >= WATCHDOG * 0.8, f"raised {after:.2f} s after the last heartbeat"
