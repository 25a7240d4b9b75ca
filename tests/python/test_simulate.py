"""Runs on the native core: the Python side collects, summarises and maps errors."""

import importlib
import json
import math

import numpy as np
import pytest

from contactroll import Result, ScenarioError, SimulationError, simulate
from contactroll.simulate import compile_scenario

# `contactroll.simulate` is the function; the module is reached through importlib.
simulate_module = importlib.import_module("contactroll.simulate")

REQUIRED_COLUMNS = [
    "t",
    "x_w",
    "x_cw",
    "x_s",
    "x_p",
    "delta",
    "f_nip",
    "f_mot",
    "f_d",
    "f_exc",
    "radius",
    "speed_act",
    "diff_speed",
]


def test_simulate_returns_columns_stats_and_summary(small_scenario):
    calls = []
    r = simulate(small_scenario, progress=calls.append)
    for c in REQUIRED_COLUMNS:
        assert c in r.columns and r.columns[c].shape == r.t.shape
    assert calls and 0.0 <= min(calls) and max(calls) <= 1.0
    s = r.summary
    assert s["bouncing"] is False
    assert s["delta_min"] > 0
    assert s["eigenfrequencies_hz"] and s["eigenfrequencies_hz"] == sorted(s["eigenfrequencies_hz"])
    assert all(0 < z < 1 for z in s["damping_ratios"])
    assert r.scenario["drive"]["force_ramp"] == math.inf
    assert r.scenario["time"]["analysis_window"] == [3500.1, 3500.5]


def test_a_large_excitation_bounces_with_located_events(small_scenario):
    sc = small_scenario.with_changes({"excitation[0].amplitude": "8 kN"})
    r = simulate(sc)
    s = r.summary
    assert s["bouncing"] is True and s["bounce_events"]
    assert s["delta_min"] < 0
    for e in s["bounce_events"]:
        assert e["t_end"] >= e["t_start"] and e["min_delta"] < 0


def test_a_real_result_round_trips(tmp_path, small_scenario):
    r = simulate(small_scenario)
    back = Result.load(r.save(tmp_path / "run"))
    np.testing.assert_array_equal(back.columns["x_cw"], r.columns["x_cw"])
    assert back.summary["eigenfrequencies_hz"] == pytest.approx(r.summary["eigenfrequencies_hz"])


def test_simulate_accepts_a_path(small_toml):
    assert simulate(small_toml).summary["bouncing"] is False


class _FakeCore:
    """Stands in for contactroll._core to drive the error mapping."""

    class NumericalError(ArithmeticError):
        pass

    def __init__(self, on_new=None, on_run=None):
        self.on_new, self.on_run = on_new, on_run

    def Simulator(self, config_json):  # noqa: N802 - mirrors the class of the core
        json.loads(config_json)
        if self.on_new:
            raise self.on_new
        core = self

        class Sim:
            def run(self, progress=None):
                raise core.on_run

        return Sim()


def test_core_value_errors_become_scenario_errors(monkeypatch, small_scenario):
    fake = _FakeCore(on_new=ValueError("drive.peak_force: 0 is outside the allowed\nrange"))
    monkeypatch.setattr(simulate_module, "_core", lambda: fake)
    with pytest.raises(ScenarioError) as info:
        compile_scenario(small_scenario)
    assert info.value.field == "drive.peak_force"
    assert str(info.value) == "drive.peak_force: 0 is outside the allowed range"


def test_core_numerical_errors_become_simulation_errors(monkeypatch, small_scenario):
    fake = _FakeCore(on_run=_FakeCore.NumericalError("non-finite state at t = 3500.2 s"))
    monkeypatch.setattr(simulate_module, "_core", lambda: fake)
    with pytest.raises(SimulationError, match="numerical failure: non-finite state"):
        simulate(small_scenario)


def test_invalid_scenarios_are_refused_before_the_core(small_toml, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(small_toml.read_text().replace('mill_roll_mass = "3 t"', "mill_roll_mass = 0"))
    with pytest.raises(ScenarioError, match="plant.mill_roll_mass"):
        simulate(p)


def test_a_run_of_a_scenario_in_si_numbers_imports_neither_scipy_signal_nor_pint():
    """Import time is a third of a short run: the summary's spectrum is NumPy and pint reads
    only unit strings (the shipped scenarios are plain SI)."""
    import subprocess
    import sys

    code = (
        "import sys, contactroll.cli\n"
        "from contactroll import simulate\n"
        "from contactroll.cli import resolve_scenario\n"
        "s = simulate(resolve_scenario('paper-winder')).summary\n"
        "assert s['dominant_frequencies_hz'] and 'critical_damping_constant' in s['damping_loop']\n"
        "print(sorted(m for m in ('scipy.signal', 'pint', 'matplotlib') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_summary_critical_damping_constant_is_the_stability_boundary():
    import numpy as np

    from contactroll import load_scenario
    from contactroll.analysis.stability import critical_damping_constant, sampled_loop
    from contactroll.cli import resolve_scenario
    from contactroll.simulate import compile_scenario, damping_loop_summary

    for name in ("paper-winder", "test-stand"):
        sc = load_scenario(resolve_scenario(name))
        sim = compile_scenario(sc)
        t = sc.to_core_config()["time"]["start"] + 1.0
        loop = damping_loop_summary(sc, t, lambda t, d, sim=sim: np.asarray(sim.linearised(t, d)))
        bisected = critical_damping_constant(
            sampled_loop(sc.to_core_config(), t, np.asarray(sim.linearised(t, False)))
        )
        assert loop["critical_damping_constant"] == pytest.approx(bisected, rel=1e-9)


def test_delta_min_of_the_default_scenario_is_the_margin_under_load():
    # The paper winder starts just touching (delta = 0 up to round-off) and ramps the
    # pressing force up: delta_min is the smallest penetration once pressed, not 0 or -9e-23.
    r = simulate("scenarios/paper-winder.toml")
    assert r.summary["bouncing"] is False
    assert 0.1e-3 < r.summary["delta_min"] < 0.2e-3


def test_a_drive_trip_is_visible_and_a_schedule_entry_acknowledges_it(small_toml):
    # An 80 kN pull for 50 ms flings the contact roll past the velocity limit: the drives
    # trip (no force); an equal push stops the roll, the entry at 3500.35 s acknowledges.
    import tomllib

    from contactroll.scenario import Scenario

    with open(small_toml, "rb") as fh:
        data = tomllib.load(fh)
    data["drive"]["velocity_limit"] = "1 m/s"
    data["excitation"] = [
        {"kind": "step", "amplitude": "80 kN", "start": 3500.2, "stop": 3500.25},
        {"kind": "step", "amplitude": "-80 kN", "start": 3500.25, "stop": 3500.3},
    ]
    data["schedule"] = [{"time": 3500.35, "acknowledge": True}]
    r = simulate(Scenario.from_dict(data))
    s = r.summary
    assert s["drive_tripped"] is True and 3500.2 < s["drive_trip_time"] < 3500.3
    err, t = r.columns["drive_error"], r.columns["t"]
    assert err[t < s["drive_trip_time"]].max() == 0.0
    assert err[(t > s["drive_trip_time"]) & (t < 3500.35 - 1e-9)].min() == 1.0
    assert err[t >= 3500.35 - 1e-9].max() == 0.0
