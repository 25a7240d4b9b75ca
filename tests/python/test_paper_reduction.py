"""Paper Fig. 12 on the shipped test stand: about 1 mm undamped response to 0.3 mm at
7.95 Hz, below 0.3 mm with damping on, and a reduction of 1:10 reachable."""

import numpy as np
import pytest

from contactroll import load_scenario, simulate
from contactroll.analysis.reduction import (
    damping_for_reduction,
    steady_amplitude,
    vibration_reduction,
)
from contactroll.analysis.stability import critical_damping_constant, sampled_loop

EXCITATION = 0.3e-3  # m, paper Fig. 12


@pytest.fixture(scope="module")
def stand():
    return load_scenario("scenarios/test-stand.toml")


def test_switch_on_in_one_run_takes_the_response_from_1_mm_to_below_excitation(stand):
    result = simulate(stand)
    switch = next(s.time for s in stand.schedule if s.damping_enabled)
    t, x = result.columns["t"], result.columns["x_cw"]
    before = steady_amplitude(t, x, 7.95, (switch - 1.5, switch))
    after = steady_amplitude(t, x, 7.95, (switch + 1.5, stand.time.end))
    assert 0.8e-3 < before < 1.2e-3
    assert after < EXCITATION


def test_reduction_at_the_shipped_damping(stand):
    out = vibration_reduction(stand)
    assert 0.8e-3 < out["undamped_amplitude"] < 1.2e-3
    assert out["damped_amplitude"] < EXCITATION
    # Closed form of docs/paper-winder.md §9: 1.00 mm / 0.164 mm at 5.5 kN·s/m.
    assert out["ratio"] == pytest.approx(1.0 / 0.164, rel=0.03)


def test_one_to_ten_is_reachable_inside_the_stability_limit(stand):
    out = damping_for_reduction(stand, 10.0)
    b = out["damping_constant"]
    # docs/paper-winder.md §9: 9.7 kN·s/m.
    assert b == pytest.approx(9.7e3, rel=0.05)
    cfg = stand.to_core_config()
    assert b < 0.5 * critical_damping_constant(sampled_loop(cfg, cfg["time"]["start"]))
    check = vibration_reduction(stand, damping_constant=b)
    assert check["ratio"] == pytest.approx(10.0, rel=0.01)
    assert vibration_reduction(stand, damping_constant=1.1 * b)["ratio"] > 10.0


def test_sine_fit_recovers_amplitude_under_trend_and_noise():
    t = np.linspace(0, 2, 4001)
    rng = np.random.default_rng(0)
    x = 1e-3 * np.sin(2 * np.pi * 7.95 * t + 0.3) + 1e-4 * t + 1e-5 * rng.standard_normal(t.size)
    assert steady_amplitude(t, x, 7.95, (0.5, 2.0)) == pytest.approx(1e-3, rel=1e-3)
