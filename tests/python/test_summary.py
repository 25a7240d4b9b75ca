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


def _winding_scenario(t_end: float) -> dict:
    return {
        "time": {"start": 0.0, "end": t_end, "analysis_window": [0.0, t_end]},
        "winding": {
            "frozen": False,
            "core_radius": 0.15,
            "film_thickness": 14.8104e-6,
            "speed": 8.333333333,
        },
    }


def _bouncing_run(n_events: int, t_end: float = 7200.0):
    """A two-hour winding that bounces in its first half: ``n_events`` lift-offs of 10 ms."""
    t = np.linspace(0.0, t_end, 72001)
    cols = {"t": t, "x_cw": 1e-5 * np.sin(2 * np.pi * 10 * t), "delta": 2e-5 + 0 * t}
    starts = np.linspace(1.0, 0.5 * t_end, n_events)
    events = [
        {"t_start": float(a), "t_end": float(a) + 0.01, "min_delta": -1e-6 * (1 + (i % 7))}
        for i, a in enumerate(starts)
    ]
    return cols, events


def test_summary_of_thousands_of_bounce_events_stays_a_few_kb_and_events_parquet_holds_all(
    tmp_path,
):
    import json

    import pyarrow.parquet as pq

    from contactroll import Result
    from contactroll.summary import MAX_LISTED_EVENTS, bounce_event_table

    sizes = {}
    for n in (150, 20000):
        cols, raw = _bouncing_run(n)
        scenario = _winding_scenario(7200.0)
        stats = {"first_touch": 0.0}
        events = bounce_event_table(raw, 0.0, scenario)
        s = build_summary(cols, events, stats, scenario)
        out = Result(cols, events, stats, scenario, s).save(tmp_path / f"run{n}")
        doc = json.loads((out / "summary.json").read_text())
        sizes[n] = (out / "summary.json").stat().st_size
        assert len(doc["bounce_events"]) == MAX_LISTED_EVENTS
        assert doc["bounce_count"] == n
        assert doc["bounce_time_lost"] == pytest.approx(0.01 * n, rel=1e-9)
        assert doc["bounce_last_event"]["t_start"] == raw[-1]["t_start"]
        assert doc["bounce_largest_gap"]["min_delta"] == pytest.approx(-7e-6)
        table = pq.read_table(out / "events.parquet")
        assert table.num_rows == n
        assert table.column("t_start").to_pylist() == [e["t_start"] for e in raw]
        # radius at lift-off from R² = R_core² + h·v·t/π
        r = np.sqrt(0.15**2 + 14.8104e-6 * 8.333333333 / np.pi * np.array([raw[-1]["t_start"]]))
        assert table.column("radius").to_pylist()[-1] == pytest.approx(r[0], rel=1e-12)
        assert len(Result.load(out).events) == n
    assert sizes[20000] < 16_000  # 100 events listed, about 110 bytes each
    assert abs(sizes[20000] - sizes[150]) < 200  # does not grow with the number of events


def test_bouncing_per_diameter_band_adds_up_to_the_time_lost():
    cols, raw = _bouncing_run(3000)
    scenario = _winding_scenario(7200.0)
    s = build_summary(cols, raw, {"first_touch": 0.0}, scenario)
    band = s["bouncing_by_diameter"]
    edges = np.array(band["time_edges"])
    d = np.array(band["diameter_edges"])
    assert len(band["fraction"]) == len(band["count"]) == 10 and sum(band["count"]) == 3000
    assert d[0] == pytest.approx(0.3) and d[-1] == pytest.approx(1.10518, rel=1e-4)
    assert np.diff(d) == pytest.approx(np.full(10, (d[-1] - d[0]) / 10))
    lost = float(np.sum(np.array(band["fraction"]) * np.diff(edges)))
    assert lost == pytest.approx(s["bounce_time_lost"], rel=1e-9)
    # Bouncing stops at half time (D = 0.81 m): the bands above hold none.
    assert all(f == 0.0 for f, lo in zip(band["fraction"], d[:-1], strict=True) if lo > 0.82)


def test_bouncing_by_diameter_splits_an_event_across_two_bands():
    from contactroll.summary import bouncing_by_diameter

    frac, count = bouncing_by_diameter(
        np.array([0.5, 1.8]), np.array([0.7, 2.4]), np.array([0.0, 1.0, 2.0, 3.0])
    )
    assert frac == pytest.approx([0.2, 0.2, 0.4])
    assert list(count) == [1, 1, 0]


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


def test_the_summary_gives_the_dynamic_part_beside_the_totals():
    """A contact roll pressed 2 mm in and vibrating ±1 mm: the total peak is 3 mm, the
    vibration (mean removed) 1 mm peak and 1/√2 mm RMS."""
    t = np.arange(0.0, 8.0, 1e-3)
    x = 2e-3 + 1e-3 * np.sin(2 * np.pi * 10 * t)
    cols = {"t": t, "x_cw": x, "delta": 1e-4 + 0 * t}
    s = build_summary(cols, [], {"first_touch": 0.0}, {"time": {"analysis_window": [4.0, 8.0]}})
    assert s["peak"]["x_cw"] == pytest.approx(3e-3, rel=1e-3)
    assert s["mean"]["x_cw"] == pytest.approx(2e-3, rel=1e-3)
    assert s["peak_dynamic"]["x_cw"] == pytest.approx(1e-3, rel=1e-3)
    assert s["rms_dynamic"]["x_cw"] == pytest.approx(1e-3 / math.sqrt(2), rel=1e-3)
    assert s["rms_dynamic"]["delta"] == pytest.approx(0.0, abs=1e-15)


def test_delta_min_window_is_the_smallest_delta_inside_the_analysis_window():
    """The whole-run minimum (the load ramp at 1 s) is not the number inside the window; a
    lift-off located between two samples in the window counts."""
    t = np.arange(0.0, 8.0, 1e-2)
    delta = 1e-4 + 0 * t
    delta[(t > 0.9) & (t < 1.1)] = 1e-6
    delta[(t > 5.0) & (t < 5.05)] = 5e-5
    cols = {"t": t, "x_cw": 0 * t, "delta": delta}
    scenario = {"time": {"analysis_window": [4.0, 8.0]}}
    stats = {"first_touch": 0.0, "delta_min": 1e-6}
    s = build_summary(cols, [], stats, scenario)
    assert s["delta_min"] == 1e-6
    assert s["delta_min_window"] == pytest.approx(5e-5)
    event = {"t_start": 6.001, "t_end": 6.002, "min_delta": -2e-7}
    s = build_summary(cols, [event], stats, scenario)
    assert s["delta_min_window"] == pytest.approx(-2e-7)
