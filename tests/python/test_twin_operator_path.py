"""The twin's operator path without a server: writes validated and audited, commands, alarms."""

from __future__ import annotations

import math

import pytest

from contactroll.twin.twin import AlarmWatch, Twin, drive_state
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


def test_alarms_are_raised_and_cleared_once_per_transition():
    watch = AlarmWatch()
    calm = {"error": 0.0, "bouncing": 0.0, "error_codes": [0, 0], "t": 1.0}
    tripped = dict(calm, error=1.0, error_codes=[3, 3], t=2.0)
    assert watch.update(calm) == []
    raised = watch.update(tripped)
    assert [(e["name"], e["active"]) for e in raised] == [("DriveError", True)]
    assert watch.update(tripped) == []
    assert [(e["name"], e["active"]) for e in watch.update(calm)] == [("DriveError", False)]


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
