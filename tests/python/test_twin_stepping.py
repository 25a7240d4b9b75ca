"""The stepping front end of the core (`contactroll._core.Simulation`), as the twin uses it."""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest

from contactroll import _core


@pytest.fixture
def config(small_scenario) -> dict:
    cfg = small_scenario.to_core_config()
    cfg["record"] = {"every": 1, "windows": []}
    return cfg


def _json(cfg: dict) -> str:
    return json.dumps(cfg, allow_nan=False)


def test_step_in_pieces_equals_one_run_bit_for_bit(small_scenario):
    config = small_scenario.to_core_config()  # recording every 2nd sample, a schedule entry
    batch = _core.Simulator(_json(config)).run()["columns"]
    n_samples = round((config["time"]["end"] - config["time"]["start"]) / 125e-6)
    sim = _core.Simulation(_json(config), ring_rows=len(batch["t"]))
    pieces = iter([1, 7, 100, 1234] * 1000)
    while sim.sample < n_samples:
        sim.step(min(next(pieces), n_samples - sim.sample))
    cols, cursor = sim.rows_since(0)
    assert cursor == len(batch["t"])
    for name in _core.Simulator.columns():
        np.testing.assert_array_equal(cols[name], batch[name], err_msg=name)


def test_a_ticker_thread_keeps_ticking_while_another_thread_steps(config):
    config["record"] = {"every": 10_000, "windows": []}
    sim = _core.Simulation(_json(config))
    ticks: list[float] = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.01)

    thread = threading.Thread(target=ticker)
    thread.start()
    try:
        started = time.perf_counter()
        sim.step(5_000_000)  # 625 s of simulated time, about half a second of wall time
        stepped = time.perf_counter() - started
    finally:
        stop.set()
        thread.join()
    during = [t for t in ticks if started <= t <= started + stepped]
    gaps = np.diff(during)
    assert stepped > 0.2, "the step must take long enough to see the ticker"
    assert len(during) >= 0.5 * stepped / 0.01
    assert gaps.max() < 0.2, f"the ticker stalled for {gaps.max():.3f} s"


def test_the_ring_keeps_only_the_latest_rows_and_a_cursor_sees_each_row_once(config):
    sim = _core.Simulation(_json(config), ring_rows=100)
    sim.step(250)
    cols, cursor = sim.rows_since(0)
    assert cursor == 250
    assert len(cols["t"]) == 100, "older rows were overwritten"
    np.testing.assert_allclose(cols["t"][-1], config["time"]["start"] + 249 * 125e-6)
    sim.step(10)
    new, cursor2 = sim.rows_since(cursor)
    assert cursor2 == 260 and len(new["t"]) == 10
    assert new["t"][0] > cols["t"][-1]


def test_the_run_is_open_ended(config):
    config["time"]["end"] = config["time"]["start"] + 0.01
    sim = _core.Simulation(_json(config), ring_rows=10)
    sim.step(1000)  # 0.125 s, beyond the end of the span
    assert sim.sample == 1000
    assert sim.t == pytest.approx(config["time"]["start"] + 0.125)


def test_live_set_point_writes_act_from_the_next_sample(config):
    config["drive"]["force_ramp"] = 1e300
    sim = _core.Simulation(_json(config))
    sim.step(800)
    sim.set_force_set(4000.0)
    sim.set_damping_constant(12345.0)
    sim.set_damping_enabled(False)
    sim.step(1)
    snap = sim.snapshot()
    assert snap["force_set"] == 4000.0
    assert snap["f_set_ramped"] == pytest.approx(4000.0)
    assert snap["damping_constant"] == 12345.0
    assert snap["damping_enabled"] == 0.0
    assert snap["f_d"] == 0.0, "damping off: no damping force"


@pytest.mark.parametrize(
    ("method", "value", "field"),
    [
        ("set_force_set", -1.0, "force_set"),
        ("set_force_set", float("nan"), "force_set"),
        ("set_damping_constant", float("inf"), "damping_constant"),
        ("set_damping_constant", -5.0, "damping_constant"),
    ],
)
def test_a_set_point_out_of_range_is_refused_with_its_field(config, method, value, field):
    sim = _core.Simulation(_json(config))
    before = sim.snapshot()
    with pytest.raises(ValueError, match=f"^{field}: .* allowed range"):
        getattr(sim, method)(value)
    assert sim.snapshot()[field] == before[field]


def test_the_snapshot_holds_the_latest_values_of_the_drive(config):
    sim = _core.Simulation(_json(config))
    sim.step(4000)
    snap = sim.snapshot()
    cols, _ = sim.rows_since(0)
    assert snap["t"] == pytest.approx(config["time"]["start"] + 0.5)
    for key in ("delta", "f_nip", "f_mot", "x_cw", "v_cw", "radius", "bouncing", "error"):
        assert np.isfinite(snap[key]), key
    assert snap["delta"] > 0 and snap["bouncing"] == 0.0
    assert snap["f_nip"] == pytest.approx(cols["f_nip"][-1], rel=0.05)
    assert len(snap["motor_forces"]) == config["drive"]["count"]
    assert sum(snap["motor_forces"]) == pytest.approx(snap["f_mot"])
    assert snap["errors"] == [0] * config["drive"]["count"]


def test_acknowledge_clears_a_drive_trip_and_the_drives_press_again(config):
    # An 80 kN pull for 50 ms flings the contact roll away past the velocity limit of 1 m/s
    # (the drives trip, force 0); an equal push stops it; acknowledge, and they press again.
    t0 = config["time"]["start"]
    config["drive"]["velocity_limit"] = 1.0
    config["schedule"] = []
    config["excitation"] = [
        {"kind": "step", "target": "contact_roll", "amplitude": a, "start": t0 + s, "stop": t0 + e}
        for a, s, e in ((80000.0, 0.1, 0.15), (-80000.0, 0.15, 0.2))
    ]
    sim = _core.Simulation(_json(config))
    sim.step(2400)  # 0.3 s
    tripped = sim.snapshot()
    assert tripped["error"] == 1.0 and tripped["error_codes"][0] != 0
    assert abs(tripped["f_mot"]) < 1e-6, "no force while tripped"
    sim.step(800)
    assert sim.snapshot()["error"] == 1.0, "the trip holds until acknowledged"
    sim.acknowledge()
    sim.step(800)
    snap = sim.snapshot()
    assert snap["error"] == 0.0 and snap["error_codes"] == [0, 0]
    assert snap["f_mot"] > 1000.0, "pressing again"


def test_an_accelerated_winding_grows_the_roll_that_many_times_faster(config):
    from contactroll.scenario import wound_radius

    sim = _core.Simulation(_json(config))
    t0 = config["time"]["start"]
    sim.set_winding_acceleration(100.0)
    sim.step(8000)  # 1 s simulated: 100 s of winding
    assert sim.snapshot()["radius"] == pytest.approx(wound_radius(config, t0 + 100.0), rel=1e-12)
    assert sim.snapshot()["delta"] > 0, "the contact roll follows the faster retreat"
    with pytest.raises(ValueError, match="^winding_acceleration: .* allowed range"):
        sim.set_winding_acceleration(0.0)


def test_the_ramps_are_set_and_read_back_as_totals_and_refused_out_of_range(config):
    config["drive"]["force_ramp"] = 2000.0
    sim = _core.Simulation(_json(config))
    assert sim.ramps() == {
        "force_up": 2000.0,
        "force_down": 2000.0,
        "damping_up": float("inf"),
        "damping_down": float("inf"),
    }
    sim.set_ramps(8000.0, 4000.0, 1e4, 5e3)
    assert sim.ramps() == {
        "force_up": 8000.0,
        "force_down": 4000.0,
        "damping_up": 1e4,
        "damping_down": 5e3,
    }
    with pytest.raises(ValueError, match=r"damping_ramp_down: -1 is outside .*\(0, inf\]"):
        sim.set_ramps(8000.0, 4000.0, 1e4, -1.0)
    assert sim.ramps()["damping_down"] == 5e3, "refused, the old rates kept"


def test_a_watched_writer_keeps_the_set_point_watchdog_alive_by_its_heartbeats(config):
    config["operation"] = {"watchdog_time": 0.01}
    fed, silent, scenario = (_core.Simulation(_json(config)) for _ in range(3))
    fed.watch_set_point_writer()
    silent.watch_set_point_writer()
    for _ in range(40):  # 0.2 s in pieces of 5 ms
        fed.set_point_heartbeat()
        for sim in (fed, silent, scenario):
            sim.step(40)
    assert [s.snapshot()["drive_fault"] for s in (fed, silent, scenario)] == [0.0, 6.0, 0.0]
