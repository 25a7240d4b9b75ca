"""Gain limit of the sampled damping loop: the open loop broken at the force command, its
margins, and the critical B_L versus sample time, delay and current-loop bandwidth."""

import numpy as np
import pytest
from physics_configs import winder

from contactroll import load_scenario
from contactroll.analysis.plots_stability import critical_damping_figure
from contactroll.analysis.stability import (
    closed_loop_matrix,
    controller_transfer,
    critical_damping_constant,
    critical_damping_constant_table,
    loop_response,
    loop_transfer,
    margins,
    phase_margin_limit,
    plant_transfer,
    sampled_loop,
)

T_OP = 3500.0


@pytest.fixture(scope="module")
def loop():
    return sampled_loop(winder(), T_OP)


@pytest.fixture(scope="module")
def b_crit(loop):
    return critical_damping_constant(loop)


@pytest.mark.parametrize("integral_time", [0.0, 0.05])
def test_controller_state_space_matches_the_independent_transfer_function(integral_time):
    """Two derivations of the controller of crates/control: the state space of stability.py
    (closed into the loop matrix) and the polynomials of transfer.py give the same C(z)."""
    from contactroll.analysis.transfer import controller_polynomials

    cfg = winder(integral_time=integral_time)
    loop = sampled_loop(cfg, T_OP)
    b = 2e5
    # From 1 Hz: nearer z = 1 the poles of differencing, suppression and I part nearly cancel
    # and both evaluations lose digits to that, not to a difference of the recursions.
    f = np.geomspace(1.0, 0.45 / loop.sample_time, 60)
    z_inv = np.exp(-2j * np.pi * f * loop.sample_time)
    num, den = controller_polynomials(cfg, b)
    c_poly = np.polyval(num[::-1], z_inv) / np.polyval(den[::-1], z_inv)
    np.testing.assert_allclose(controller_transfer(loop, b, f), c_poly, rtol=1e-6)
    # The closed-loop matrix carries the plant and that controller: its eigenvalues are the
    # roots of 1 + L(z) = 0 (here: |1 + L| vanishes at an eigenvalue on the unit circle at
    # the limit, checked in test_gain_margin_is_the_factor_to_the_eigenvalue_limit).
    assert closed_loop_matrix(loop, b).shape == (loop.phi.shape[0] + 5,) * 2


@pytest.mark.parametrize(
    "drive",
    [{}, {"integral_time": 0.05}, {"suppression_time_constant": 0.0}, {"computation_delay": False}],
)
def test_the_margins_loop_response_equals_the_loop_transfer(drive):
    """The margins evaluate the loop through loop_response (modes once, the controller's
    factors): the same L(z) as the state-space loop_transfer, from the grid's 0.01 Hz to
    Nyquist."""
    loop = sampled_loop(winder(**drive), T_OP)
    f = np.geomspace(0.01, 0.5 / loop.sample_time, 400)
    for b in (5000.0, 2e5):
        response = loop_response(loop, b)
        np.testing.assert_allclose(response(f), loop_transfer(loop, b, f), rtol=1e-9, atol=0)
        # One frequency at a time (the root finding) takes the scalar path: the same values.
        np.testing.assert_allclose(
            [response(x)[0] for x in f[::37]], response(f[::37]), rtol=1e-12, atol=0
        )


def test_plant_pulse_transfer_equals_the_resolvent(loop):
    f = np.geomspace(0.5, 0.5 / loop.sample_time, 40)
    z = np.exp(2j * np.pi * f * loop.sample_time)
    n = loop.phi.shape[0]
    direct = [loop.measure @ np.linalg.solve(zz * np.eye(n) - loop.phi, loop.gamma) for zz in z]
    np.testing.assert_allclose(plant_transfer(loop, f), direct, rtol=1e-8)


def test_loop_is_velocity_feedback_on_the_static_compliance_at_low_frequency():
    # Without the continuous-part suppression, L ≈ B_L·jω·(1/C_S + 1/C_CW + 1/C_W + 1/C_P)
    # well below the first mode (the motor force acts between slider and frame).
    cfg = winder(suppression_time_constant=0.0)
    loop = sampled_loop(cfg, T_OP)
    p = cfg["plant"]
    compliance = (
        1 / p["slider_stiffness"]
        + 1 / cfg["nip"]["stiffness"][0]
        + 1 / p["mill_roll_stiffness"]
        + 1 / p["frame_stiffness"]
    )
    f, b = 0.2, 1e4
    value = loop_transfer(loop, b, f)[0]
    assert abs(value) == pytest.approx(b * 2 * np.pi * f * compliance, rel=0.01)
    assert np.degrees(np.angle(value)) == pytest.approx(90.0, abs=1.0)


@pytest.mark.parametrize("damping_constant", [5000.0, 1e5, 5e5])
def test_gain_margin_is_the_factor_to_the_eigenvalue_limit(loop, b_crit, damping_constant):
    m = margins(loop, damping_constant)
    assert m["gain_margin_db"] == pytest.approx(20 * np.log10(b_crit / damping_constant), abs=0.01)
    # At the limit the open loop passes through −1 at the gain-margin frequency.
    at_limit = loop_transfer(loop, b_crit, m["gain_margin_frequency_hz"])[0]
    assert abs(at_limit + 1.0) < 1e-3
    # The unstable mode is the slider's, far above the winder modes.
    assert m["gain_margin_frequency_hz"] > 100.0


def test_gain_margin_tracks_the_limit_with_an_integral_part():
    loop = sampled_loop(winder(integral_time=0.05), T_OP)
    b_crit = critical_damping_constant(loop)
    m = margins(loop, 1e5)
    assert m["gain_margin_db"] == pytest.approx(20 * np.log10(b_crit / 1e5), abs=0.01)


def test_low_gain_has_no_gain_crossover(loop):
    assert margins(loop, 100.0)["phase_margin_deg"] == float("inf")


def test_phase_margin_limit_is_where_the_phase_margin_reaches_the_minimum(loop, b_crit):
    b_pm = phase_margin_limit(loop, 45.0)
    assert 1e3 < b_pm < b_crit
    assert margins(loop, b_pm)["phase_margin_deg"] == pytest.approx(45.0, abs=0.05)
    assert margins(loop, 0.98 * b_pm)["phase_margin_deg"] > 45.0
    assert margins(loop, 1.02 * b_pm)["phase_margin_deg"] < 45.0


def test_margins_reject_a_non_positive_gain(loop):
    with pytest.raises(ValueError, match="damping_constant"):
        margins(loop, 0.0)


@pytest.fixture(scope="module")
def table():
    cfg = load_scenario("scenarios/paper-winder.toml").to_core_config()
    return cfg, critical_damping_constant_table(cfg, T_OP)


def test_table_holds_the_shipped_drive_and_the_expected_trends(table):
    cfg, tab = table
    crit = tab["critical_damping_constant"]
    assert crit.shape == (3, 2, 4)
    assert len(tab["rows"]) == 24
    # The shipped drive (125 µs, one sample delay, 1 kHz) is the scenario's own limit.
    shipped = critical_damping_constant(sampled_loop(cfg, T_OP))
    assert crit[1, 1, 1] == pytest.approx(shipped, rel=1e-6)
    assert 1e6 < shipped < 3e6  # docs/paper-winder.md §7: 1.58e6 N·s/m
    # Slower sampling, a computation delay or a slower current loop all lower the limit.
    assert np.all(np.diff(crit, axis=0) < 0)
    assert np.all(crit[:, 1, :] < crit[:, 0, :])
    assert np.all(np.diff(crit, axis=2) > 0)
    # Every limit stays far above the Table-1 gains and above the 6000 N contact level.
    assert crit.min() > 100 * 5000.0
    assert crit.min() > 3e5


def test_table_rejects_a_delay_the_controller_does_not_have():
    with pytest.raises(ValueError, match="delays"):
        critical_damping_constant_table(winder(), T_OP, delays=[2])


def test_critical_damping_chart_renders(table):
    _, tab = table
    png = critical_damping_figure(tab, marks={"Table 1": 5000.0}, drive=(125e-6, 1, 1000.0))
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
