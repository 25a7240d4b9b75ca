"""summary.json keys: bouncing from located events, dominant and eigenfrequencies."""

import math

import numpy as np
import pytest

from contactroll.summary import bounce_events_after_touch, build_summary, modal_summary


def test_only_lift_offs_after_first_touch_count_and_touching_is_not_bouncing():
    events = [
        {"t_start": 0.0, "t_end": 0.1, "min_delta": -1e-3},  # approach, before first touch
        {"t_start": 0.5, "t_end": 0.6, "min_delta": 0.0},  # exact touching
        {"t_start": 1.0, "t_end": 1.2, "min_delta": -2e-6},
    ]
    assert bounce_events_after_touch(events, 0.3) == [events[2]]
    assert bounce_events_after_touch(events, None) == []
    assert bounce_events_after_touch(events, math.nan) == []


def test_modal_summary_of_a_damped_oscillator():
    fn, zeta = 8.5, 0.05
    w = 2 * np.pi * fn
    a = np.array([[0.0, 1.0], [-(w**2), -2 * zeta * w]])
    m = modal_summary(a)
    assert m["natural_frequencies_hz"] == pytest.approx([fn])
    assert m["damping_ratios"] == pytest.approx([zeta])
    assert m["eigenfrequencies_hz"] == pytest.approx([fn * math.sqrt(1 - zeta**2)])


def test_overdamped_modes_are_not_eigenfrequencies():
    a = np.array([[0.0, 1.0], [-1.0, -10.0]])
    assert modal_summary(a)["eigenfrequencies_hz"] == []


def test_build_summary_from_columns():
    t = np.arange(0.0, 8.0, 1e-3)
    x = 1e-3 * np.sin(2 * np.pi * 10 * t) + 0.3e-3 * np.sin(2 * np.pi * 13.5 * t)
    cols = {"t": t, "x_cw": x, "delta": 2e-5 + 0 * t, "f_nip": 3000 + 0 * t}
    scenario = {"time": {"analysis_window": [4.0, 8.0]}}
    w = 2 * np.pi * 8.5
    a = np.array([[0.0, 1.0], [-(w**2), -0.1 * w]])
    s = build_summary(
        cols,
        [],
        {"first_touch": 0.0, "delta_min": 2e-5, "delta_max": 2e-5},
        scenario,
        linearised=lambda t, damping: a,
    )
    assert s["bouncing"] is False and s["bounce_events"] == []
    assert s["dominant_frequencies_hz"][:2] == pytest.approx([10.0, 13.5], abs=0.25)
    assert s["dominant_amplitudes_m"][0] == pytest.approx(1e-3, rel=0.01)
    assert s["eigen_time"] == 6.0
    assert s["eigenfrequencies_hz"] == pytest.approx([8.5 * math.sqrt(1 - 0.05**2)])
    assert s["peak"]["x_cw"] == pytest.approx(1.3e-3, rel=0.02)
    assert s["rms"]["f_nip"] == pytest.approx(3000.0)
    assert s["delta_min"] == 2e-5


def test_a_failing_linearisation_keeps_the_summary():
    t = np.arange(0.0, 1.0, 1e-3)

    def broken(t, damping):
        raise RuntimeError("not linearisable")

    s = build_summary({"t": t, "x_cw": 0 * t}, [], {}, {}, linearised=broken)
    assert s["eigenfrequencies_hz"] == [] and "not linearisable" in s["eigen_error"]


def test_modes_before_the_damping_switch_on_are_those_without_the_damper():
    # The test stand runs undamped until the schedule switches the damping on at 0 s: the
    # linearised winder (and so the summary's modes) has no damper before, B_L after.
    from contactroll import load_scenario
    from contactroll.simulate import compile_scenario

    sim = compile_scenario(load_scenario("scenarios/test-stand.toml"))
    before, undamped = sim.linearised(-1.0, True), sim.linearised(-1.0, False)
    np.testing.assert_array_equal(before, undamped)
    assert not np.array_equal(sim.linearised(1.0, True), sim.linearised(1.0, False))
    zeta_before = modal_summary(before)["damping_ratios"]
    zeta_after = modal_summary(sim.linearised(1.0, True))["damping_ratios"]
    assert max(zeta_before) < max(zeta_after)


def test_a_drive_trip_is_a_summary_key():
    t = np.arange(0.0, 1.0, 1e-3)
    cols = {"t": t, "x_cw": 0 * t}
    tripped = build_summary(cols, [], {"drive_trip_time": 0.25}, {})
    assert tripped["drive_tripped"] is True and tripped["drive_trip_time"] == 0.25
    normal = build_summary(cols, [], {"drive_trip_time": None}, {})
    assert normal["drive_tripped"] is False and normal["drive_trip_time"] is None
