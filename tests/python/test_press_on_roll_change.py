"""The drive's state machine in a simulation: the shipped press-on-roll-change scenario goes
through its states in order with the nip force following the rate-limited set point, and the
[operation] / [[command]] tables are validated by name."""

import numpy as np
import pytest

from contactroll import ScenarioError, load_scenario, simulate
from contactroll.command_section import DRIVE_FAULTS, DRIVE_STATES, state_name
from contactroll.report.state import state_figure


@pytest.fixture(scope="module")
def operated():
    return simulate(load_scenario("press-on-roll-change"))


def _runs(states: np.ndarray) -> list[str]:
    """The state names in order, repeats dropped."""
    keep = np.r_[True, np.diff(states) != 0]
    return [state_name(s) for s in states[keep]]


def test_press_on_roll_change_goes_through_the_states_in_order(operated):
    c = operated.columns
    assert _runs(c["drive_state"]) == [
        "standstill",
        "approach",
        "pressing",
        "retract",
        "standstill",
        "roll_change",
        "approach",
        "pressing",
    ]
    assert not np.any(c["drive_fault"])
    # The nip is opened on purpose (retract, roll change): no bounce.
    assert operated.summary["bouncing"] is False
    t, state = c["t"], c["drive_state"]
    for when, name in ((3500.1, "approach"), (3503.6, "retract"), (3504.8, "roll_change")):
        k = np.searchsorted(t, when - 1e-9)
        assert state_name(state[k]) == name and state_name(state[k - 1]) != name, when


def test_the_set_point_is_rate_limited_and_the_nip_force_follows_it(operated):
    c = operated.columns
    t, f_set, f_nip = c["t"], c["f_set"], c["f_nip"]
    pressing = c["drive_state"] == DRIVE_STATES.index("pressing")
    both = pressing[1:] & pressing[:-1]
    rate = np.diff(f_set)[both] / np.diff(t)[both]
    # Rise 20 kN/s (drive.force_ramp), fall 10 kN/s (operation.force_ramp_down): both reached.
    assert rate.max() == pytest.approx(20000.0, rel=1e-6)
    assert rate.min() == pytest.approx(-10000.0, rel=1e-6)
    # The writes to 4500 N at 3502.5 s and 2000 N at 3503.0 s take 0.075 s and 0.25 s.
    for start, end, value in ((3502.5, 3502.575, 4500.0), (3503.0, 3503.25, 2000.0)):
        assert f_set[np.searchsorted(t, start + 0.01)] != value, "not a step"
        assert f_set[np.searchsorted(t, end - 0.01)] != value, "not before the ramp time"
        assert f_set[np.searchsorted(t, end + 0.002)] == value
    # Averaged over the settled spans, the nip force is the set point within 1.5 %.
    for a, b, value in (
        (3501.5, 3502.5, 3000.0),
        (3502.7, 3503.0, 4500.0),
        (3503.35, 3503.6, 2000.0),
    ):
        m = (t >= a) & (t < b)
        assert np.all(f_set[m] == value)
        assert f_nip[m].mean() == pytest.approx(value, rel=0.015), (a, b)


def test_the_report_shows_the_state_over_time(operated):
    png = state_figure(operated)
    assert png is not None and png.startswith(b"\x89PNG")


def test_an_approach_beyond_park_is_refused_by_name():
    s = load_scenario("press-on-roll-change")
    with pytest.raises(ScenarioError, match=r"operation\.approach_position.*park_position"):
        s.with_changes({"operation.approach_position": "30 mm"})


def test_an_unknown_command_and_a_late_one_are_reported():
    s = load_scenario("press-on-roll-change")
    with pytest.raises(ScenarioError, match=r"command\[0\]\.command"):
        s.with_changes({"command[0].command": "jump"})
    late = s.with_changes({"command[0].time": 3600.0})
    assert any(w.startswith("command[0].time") and "never given" in w for w in late.warnings)


def test_state_and_fault_names_match_the_core_codes():
    # The recorded codes (crates/control DriveState, Fault) and their names.
    assert DRIVE_STATES.index("pressing") == 3 and DRIVE_STATES[-1] == "fault"
    assert DRIVE_FAULTS.index("controller") == 7


def test_the_core_defaults_of_operation_are_the_parameter_tables(small_scenario):
    # A scenario without [operation] leaves the table out of the core config: the core's own
    # defaults must then be the table's. A retract and a new approach mid-run use the
    # position-mode ones and the contact force.
    import json

    from contactroll import _core
    from contactroll.parameters import section_parameters
    from contactroll.scenario import json_safe

    commands = [{"time": 3500.1, "command": "retract"}, {"time": 3500.2, "command": "approach"}]
    s = small_scenario.with_changes({"command": commands})
    cfg = s.to_core_config()
    assert "operation" not in cfg
    explicit = dict(
        cfg, operation=json_safe({p.key: p.default for p in section_parameters("operation")})
    )
    a = _core.Simulator(json.dumps(cfg)).run()["columns"]
    b = _core.Simulator(json.dumps(explicit)).run()["columns"]
    assert _runs(a["drive_state"]) == ["pressing", "retract", "approach", "pressing"]
    for name in ("x_cw", "f_mot", "drive_state"):
        assert np.array_equal(a[name], b[name]), name
    # And the comparison sees a changed default: half the contact force switches earlier.
    explicit["operation"]["contact_force"] *= 0.5
    c = _core.Simulator(json.dumps(explicit)).run()["columns"]
    assert not np.array_equal(a["drive_state"], c["drive_state"])
