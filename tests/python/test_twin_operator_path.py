"""The twin's operator path without a server: writes validated and audited, commands, alarms."""

from __future__ import annotations

import math

import pytest

from contactroll.twin.twin import AlarmWatch, Twin, drive_fault, drive_state
from contactroll.twin.users import ANONYMOUS, AuditLog, User


@pytest.fixture
def twin(small_scenario, tmp_path):
    return Twin(
        small_scenario.to_core_config(),
        AuditLog(tmp_path / "audit.jsonl"),
        nip_force_max=8000.0,
        damping_constant_max=50_000.0,
    )


OPERATOR = User("alice", "operator")


@pytest.mark.parametrize(
    ("node", "value", "status"),
    [
        ("NipForce.SetValue", 8000.0, "Good"),
        ("NipForce.SetValue", 8000.5, "BadOutOfRange"),
        ("NipForce.SetValue", math.nan, "BadOutOfRange"),
        ("NipForce.SetValue", True, "BadTypeMismatch"),
        ("DampingConstant.SetValue", 0.0, "Good"),
        ("DampingConstant.SetValue", -0.1, "BadOutOfRange"),
        ("DampingEnabled", 1.0, "BadTypeMismatch"),
        ("DampingEnabled", False, "Good"),
        ("ContactForce", 1.0, "BadNotWritable"),
    ],
)
def test_a_write_is_checked_against_type_and_limits_and_logged(twin, node, value, status):
    before = twin.snapshot()
    outcome = twin.write(node, value, OPERATOR, "test")
    assert outcome.status == status
    entry = twin.audit.entries()[-1]
    assert (entry["user"], entry["node"], entry["result"]) == ("alice", node, status)
    if status != "Good":
        assert twin.snapshot()["force_set"] == before["force_set"], "refused, not clamped"


def test_an_accepted_write_is_announced_with_old_new_and_user(twin):
    seen = []
    twin.listeners.append(seen.append)
    twin.write("DampingConstant.SetValue", 7000.0, OPERATOR, "test")
    assert seen == [
        {
            "kind": "parameter_change",
            "node": "DampingConstant.SetValue",
            "old": 5000.0,
            "new": 7000.0,
            "user": "alice",
        }
    ]
    twin.write("DampingConstant.SetValue", 7000.0, ANONYMOUS, "test")
    assert len(seen) == 1, "a refused write is not a change"


def test_commands_go_through_one_path_and_the_state_machine_judges_them(twin):
    assert twin.command("Acknowledge", OPERATOR, "test").good
    outcome = twin.command("Approach", OPERATOR, "test")
    assert (outcome.status, outcome.message) == (
        "BadInvalidState",
        "Approach: refused in the state Pressing",
    )
    assert twin.command("Retract", User("victor", "viewer"), "test").status == "BadUserAccessDenied"
    assert drive_state(twin.sim.snapshot()) == "Pressing"
    assert twin.command("Retract", OPERATOR, "test").good
    twin.sim.step(8)
    assert drive_state(twin.sim.snapshot()) == "Retract"
    assert twin.command("Approach", OPERATOR, "test").good, "from Retract the approach is taken"
    assert twin.command("Explode", OPERATOR, "test").status == "BadMethodInvalid"


#: A snapshot's alarm keys without any alarm.
CALM = {
    "error": 0.0,
    "bouncing": 0.0,
    "error_codes": [0, 0],
    "drive_fault": 0.0,
    "drive_reaction": 0.0,
    "t": 1.0,
}


def test_alarms_are_raised_and_cleared_once_per_transition():
    watch = AlarmWatch()
    calm = dict(CALM)
    tripped = dict(calm, error=1.0, error_codes=[3, 3], t=2.0)
    assert watch.update(calm) == []
    raised = watch.update(tripped)
    assert [(e["name"], e["active"]) for e in raised] == [("DriveError", True)]
    assert watch.update(tripped) == []
    assert [(e["name"], e["active"]) for e in watch.update(calm)] == [("DriveError", False)]


def test_the_drive_fault_alarm_names_its_fault_and_reaction_when_raised_and_cleared():
    watch = AlarmWatch()
    calm = dict(CALM)
    at_limit = dict(calm, drive_fault=4.0, drive_reaction=2.0)  # force_at_limit: retract
    frozen = dict(calm, drive_fault=2.0, drive_reaction=3.0)  # encoder_frozen: torque off
    raised = watch.update(at_limit)
    assert [(e["name"], e["active"], e["fault"], e["reaction"]) for e in raised] == [
        ("DriveFault", True, "force_at_limit", "retract")
    ]
    assert raised[0]["message"] == "DriveFault force_at_limit raised (reaction retract)"
    assert watch.update(at_limit) == []
    replaced = watch.update(frozen)
    assert [(e["active"], e["fault"], e["severity"]) for e in replaced] == [
        (False, "force_at_limit", 800),
        (True, "encoder_frozen", 900),
    ]
    cleared = watch.update(calm)
    assert [(e["active"], e["fault"], e["reaction"]) for e in cleared] == [
        (False, "encoder_frozen", "torque_off")
    ]


def _step_until(twin, seconds: float) -> None:
    twin.sim.step(round(seconds / twin.sample_time))


def test_a_ramp_write_changes_how_fast_the_actual_force_follows_a_new_set_point(twin):
    _step_until(twin, 0.01)
    seen = []
    twin.listeners.append(seen.append)
    assert twin.write("NipForce.SetRampUp", 5000.0, OPERATOR, "test").good
    assert (seen[0]["node"], seen[0]["new"]) == ("NipForce.SetRampUp", 5000.0), "announced"
    assert twin.write("NipForce.SetRampDown", 1000.0, OPERATOR, "test").good
    assert twin.ramps()["NipForce.SetRampUp"] == 5000.0
    start = twin.snapshot()
    twin.write("NipForce.SetValue", start["force_set"] + 1000.0, OPERATOR, "test")
    _step_until(twin, 0.1)
    up = twin.snapshot()
    # rate·t: 5000 N/s over 0.1 s (the set point not reached: 1000 N take 0.2 s).
    assert up["f_set_ramped"] - start["f_set_ramped"] == pytest.approx(500.0, rel=1e-6)
    twin.write("NipForce.SetValue", start["force_set"], OPERATOR, "test")
    _step_until(twin, 0.1)
    down = twin.snapshot()
    assert down["f_set_ramped"] - up["f_set_ramped"] == pytest.approx(-100.0, rel=1e-6)
    entries = [(e["node"], e["new"], e["result"]) for e in twin.audit.entries()]
    assert ("NipForce.SetRampDown", 1000.0, "Good") in entries


def test_the_damping_constant_in_use_follows_its_written_ramps(twin):
    _step_until(twin, 0.01)
    start = twin.snapshot()["damping_constant_ramped"]
    assert start == 5000.0, "steps until a ramp is written"
    assert twin.write("DampingConstant.SetRampUp", 20_000.0, OPERATOR, "test").good
    assert twin.write("DampingConstant.SetRampDown", 40_000.0, OPERATOR, "test").good
    twin.write("DampingConstant.SetValue", 9000.0, OPERATOR, "test")
    _step_until(twin, 0.1)
    assert twin.snapshot()["damping_constant_ramped"] == pytest.approx(start + 2000.0, rel=1e-9)
    _step_until(twin, 0.2)
    assert twin.snapshot()["damping_constant_ramped"] == 9000.0
    twin.write("DampingConstant.SetValue", 5000.0, OPERATOR, "test")
    _step_until(twin, 0.05)
    assert twin.snapshot()["damping_constant_ramped"] == pytest.approx(7000.0, rel=1e-9)


@pytest.mark.parametrize(
    ("value", "status"),
    [
        (0.0, "BadOutOfRange"),
        (-5.0, "BadOutOfRange"),
        (math.inf, "BadOutOfRange"),
        (math.nan, "BadOutOfRange"),
        (8000.0 / 0.000125 * 1.01, "BadOutOfRange"),
        (True, "BadTypeMismatch"),
    ],
)
def test_a_ramp_out_of_range_is_refused_logged_and_the_rate_kept(twin, value, status):
    before = twin.ramps()
    outcome = twin.write("NipForce.SetRampUp", value, OPERATOR, "test")
    assert outcome.status == status, outcome
    entry = twin.audit.entries()[-1]
    assert (entry["node"], entry["result"]) == ("NipForce.SetRampUp", status)
    assert twin.ramps() == before, "refused, not clamped"


def test_a_viewers_ramp_write_is_refused_and_logged(twin):
    before = twin.ramps()
    viewer = User("victor", "viewer")
    outcome = twin.write("DampingConstant.SetRampDown", 100.0, viewer, "test")
    assert outcome.status == "BadUserAccessDenied"
    assert twin.audit.entries()[-1]["user"] == "victor"
    assert twin.ramps() == before


@pytest.fixture
def watched(small_scenario, tmp_path):
    """A twin whose state machine trips when its set points are 50 ms old while pressing."""
    core = small_scenario.to_core_config()
    core["operation"] = {"watchdog_time": 0.05}
    return Twin(core, AuditLog(tmp_path / "audit.jsonl"))


def _fault_after(twin, seconds: float, every: float, feed) -> str:
    """Step ``seconds`` in pieces of ``every``, calling ``feed()`` before each piece; the
    latched fault's name then."""
    for _ in range(round(seconds / every)):
        feed()
        _step_until(twin, every)
    return drive_fault(twin.snapshot())[0]


def test_a_silent_writer_trips_the_set_point_watchdog_holding_the_force(watched):
    assert _fault_after(watched, 0.2, 0.01, lambda: None) == "set_point_watchdog"
    snap = watched.snapshot()
    assert drive_state(snap) == "Fault" and drive_fault(snap)[1] == "hold_force"


def test_writes_commands_and_heartbeats_keep_the_set_point_watchdog_alive(watched):
    force = watched.snapshot()["force_set"]
    for feed in (
        lambda: watched.write("NipForce.SetValue", force, OPERATOR, "test"),
        lambda: watched.command("Heartbeat", OPERATOR, "test"),
        lambda: watched.write("NipForce.SetRampUp", 5000.0, OPERATOR, "test"),
    ):
        assert _fault_after(watched, 0.2, 0.02, feed) == "none"
    entries = len(watched.audit.entries())
    watched.command("Heartbeat", OPERATOR, "test")
    assert len(watched.audit.entries()) == entries, "an accepted heartbeat is not logged"


def test_a_viewers_heartbeat_is_refused_and_does_not_keep_the_watchdog_alive(watched):
    viewer = User("victor", "viewer")
    outcomes = []
    fault = _fault_after(
        watched, 0.2, 0.02, lambda: outcomes.append(watched.command("Heartbeat", viewer, "t"))
    )
    assert fault == "set_point_watchdog"
    assert {o.status for o in outcomes} == {"BadUserAccessDenied"}
    assert watched.audit.entries()[-1]["result"] == "BadUserAccessDenied"


def test_a_certificate_sent_with_its_chain_is_judged_by_its_own_certificate(tmp_path):
    from twin_support import client_certificate

    from contactroll.twin.security import TrustList

    own, _ = client_certificate(tmp_path, "leaf")
    ca, _ = client_certificate(tmp_path, "ca")
    trust = TrustList(tmp_path / "state")
    chain = own.read_bytes() + ca.read_bytes()
    assert not trust.is_trusted(chain)
    trust.trust(own.read_bytes())
    assert trust.is_trusted(chain) and trust.is_trusted(own.read_bytes())
    assert not trust.is_trusted(ca.read_bytes() + own.read_bytes())
