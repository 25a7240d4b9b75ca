"""A run is deterministic (seeded noise included), and a saved result carries its scenario:
loading it and simulating again reproduces the time series bit for bit."""

from pathlib import Path

import numpy as np

from contactroll import Result, Scenario, load_scenario, simulate

ROOT = Path(__file__).resolve().parents[2]


def noisy_winder():
    sc = load_scenario(ROOT / "scenarios" / "paper-winder.toml")
    return sc.with_changes(
        {
            "time.end": 3503.0,
            "time.analysis_window": [3500.0, 3503.0],
            "excitation": [
                {
                    "kind": "noise",
                    "target": "contact_roll",
                    "amplitude": "300 N",
                    "band": ["2 Hz", "60 Hz"],
                    "seed": 42,
                    "start": "3500.5 s",
                },
                {
                    "kind": "sine",
                    "target": "contact_roll",
                    "amplitude": "500 N",
                    "frequency": "10 Hz",
                    "start": "3502 s",
                },
            ],
        }
    )


def test_same_scenario_same_result_and_a_saved_result_reruns_identically(tmp_path):
    first = simulate(noisy_winder())
    second = simulate(noisy_winder())
    for name, values in first.columns.items():
        np.testing.assert_array_equal(values, second.columns[name], err_msg=name)
    first.save(tmp_path / "run")
    loaded = Result.load(tmp_path / "run")
    again = simulate(Scenario.from_dict(loaded.scenario))
    for name, values in loaded.columns.items():
        np.testing.assert_array_equal(values, again.columns[name], err_msg=name)
    assert loaded.summary["bouncing"] == again.summary["bouncing"]
