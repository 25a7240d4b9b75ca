"""The operating range for a persistent disturbance (steady threshold of the linearised
sampled loop) against the closed form and a faded-in time simulation, and how it differs
from a suddenly applied one."""

from __future__ import annotations

import numpy as np
import pytest
from physics_configs import SINGLE_MASS_KG, SPRING_N_PER_M, run, single_mass

from contactroll import load_scenario
from contactroll.analysis import jobs
from contactroll.analysis.operating_range import (
    _faded_case,
    max_amplitude_without_bouncing,
    steady_threshold,
)


def test_steady_threshold_is_the_single_mass_closed_form():
    """m·x'' + (B_L + c)·x' + k·x = F sin ωt in contact; lift-off when the dynamic
    penetration |x| reaches the static F_press/k: A* = (F_press/k)·|k − mω² + jω(B_L + c)|."""
    b, c, preload = 2000.0, 300.0, 2000.0
    cfg = single_mass(damping_constant=b, preload=preload, nip_damping=c)
    cfg["excitation"] = [
        {"kind": "sine", "target": "contact_roll", "amplitude": 1.0, "frequency": 3.0, "start": 1.0}
    ]
    f = np.array([1.0, 3.0, 5.03, 7.0])
    w = 2 * np.pi * f
    closed = (
        preload / SPRING_N_PER_M * np.abs(SPRING_N_PER_M - SINGLE_MASS_KG * w**2 + 1j * w * (b + c))
    )
    np.testing.assert_allclose(steady_threshold(cfg, f), closed, rtol=1e-3)


@pytest.mark.parametrize(
    "scenario, frequency, damping_constant",
    [("paper-winder", 10.0, 5000.0), ("paper-winder", 8.5, 1e5), ("test-stand", 7.95, 5500.0)],
)
def test_faded_in_simulation_agrees_with_the_steady_threshold_within_1_percent(
    scenario, frequency, damping_constant
):
    cfg = load_scenario(scenario).to_core_config()
    check = _faded_case((cfg, frequency, damping_constant))
    assert check["amplitude"] < check["bouncing_amplitude"] <= 1.005 * check["amplitude"]
    assert abs(check["deviation"]) < 0.01, check
    # At 8 time constants of the least damped mode the fade leaves no trace (≥ 40 periods).
    assert check["fade_in_s"] >= 40 / frequency


def test_a_suddenly_applied_sine_bounces_far_below_the_persistent_threshold():
    """Switched on at once, the free vibration adds to the forced one: at 10 Hz on the paper
    winder the rolls bounce at about a third of the steady threshold."""
    winder = load_scenario("paper-winder")
    steady = steady_threshold(winder, [10.0], 5000.0)[0]
    sudden = max_amplitude_without_bouncing(winder, 10.0, 5000.0, rel_tol=0.01)
    assert sudden["disturbance"] == "suddenly applied disturbance"
    assert 0.25 < sudden["amplitude"] / steady < 0.45


def test_a_faded_in_sine_rises_as_a_raised_cosine():
    cfg = single_mass(end=2.0)
    cfg["excitation"] = [
        {
            "kind": "sine",
            "target": "contact_roll",
            "amplitude": 50.0,
            "frequency": 4.0,
            "start": 0.5,
            "fade_in": 1.0,
        }
    ]
    out = run(cfg)
    t, f = out["columns"]["t"], out["columns"]["f_exc"]
    since = np.clip(t - 0.5, 0.0, None)
    w = np.where(since < 1.0, 0.5 * (1 - np.cos(np.pi * np.minimum(since, 1.0))), 1.0)
    expected = np.where(t >= 0.5, 50.0 * w * np.sin(2 * np.pi * 4.0 * since), 0.0)
    np.testing.assert_allclose(f, expected, atol=1e-6)


def test_a_negative_fade_in_is_refused_naming_the_field():
    from contactroll import ScenarioError

    with pytest.raises(ScenarioError, match=r"excitation\[0\]\.fade_in"):
        load_scenario("paper-winder").with_changes({"excitation[0].fade_in": -1.0})


def test_the_map_names_both_disturbances():
    a = jobs.operating_range(
        load_scenario("paper-winder"), frequencies=(10.0,), damping_constants=(5000.0,), workers=1
    )
    assert a.numbers["persistent"]["disturbance"] == "persistent disturbance"
    assert a.numbers["suddenly_applied"]["disturbance"] == "suddenly applied disturbance"
    steady = a.numbers["persistent"]["max_amplitude"][0][0]
    assert a.numbers["suddenly_applied"]["max_amplitude"][0][0] < 0.5 * steady
    lines = dict(a.summary)
    assert "B_L = 5e+03 N·s/m, persistent disturbance" in lines
    assert "faded-in simulation" in lines["B_L = 5e+03 N·s/m, persistent disturbance"]


def test_a_faded_in_sine_is_stepped_exactly_once_its_amplitude_is_constant():
    """RK4 while the amplitude fades in, the exact in-contact stepper after: the same run as
    RK4 throughout, to the exact stepper's tolerance."""
    import json

    from contactroll import _core

    scenario = load_scenario("paper-winder").with_changes({"excitation[0].fade_in": 1.5})
    runs = {}
    for stepper in ("auto", "rk4"):
        cfg = scenario.with_changes({"time.stepper": stepper}).to_core_config()
        runs[stepper] = _core.Simulator(json.dumps(cfg)).run()
    exact = runs["auto"]["stats"]["exact_samples"]
    assert 0 < exact < runs["auto"]["stats"]["n_samples"]
    a, b = runs["auto"]["columns"]["x_cw"], runs["rk4"]["columns"]["x_cw"]
    assert np.max(np.abs(a - b)) < 1e-9 * np.ptp(b)
