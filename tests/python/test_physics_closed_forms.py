"""The native core against closed forms: single-DOF forced response and free decay, energy
balance, the stepper's convergence order, and the lift-off threshold of the unilateral nip."""

import numpy as np
import pytest
from physics_configs import (
    SINGLE_MASS_KG,
    SPRING_N_PER_M,
    run,
    sine_fit,
    single_mass,
    winder,
    with_changes,
)
from scipy.signal import find_peaks

M, K = SINGLE_MASS_KG, SPRING_N_PER_M
OMEGA_N = np.sqrt(K / M)


def receptance(omega: float, c: float) -> complex:
    """x/F of the single mass: 1 / (k − mω² + icω)."""
    return 1.0 / (K - M * omega**2 + 1j * c * omega)


@pytest.mark.parametrize("ratio", [0.8, 1.0, 1.3])
def test_forced_response_matches_single_dof_amplitude_and_phase(ratio):
    c, force = 200.0, 100.0
    omega = ratio * OMEGA_N
    f_hz = omega / (2 * np.pi)
    cfg = with_changes(
        single_mass(damping_constant=c, end=12.0),
        excitation=[
            {"kind": "sine", "target": "contact_roll", "amplitude": force, "frequency": f_hz}
        ],
    )
    cols = run(cfg)["columns"]
    t, x = cols["t"], cols["x_cw"]
    n_periods = np.floor(2.0 * f_hz)
    window = t >= t[-1] - n_periods / f_hz
    amplitude, phase = sine_fit(t[window], x[window], omega)
    h = force * receptance(omega, c)
    assert amplitude == pytest.approx(abs(h), rel=5e-3)
    # x = |H|F sin(ωt + arg H): the displacement lags the force by −arg H.
    assert phase == pytest.approx(np.angle(h), abs=5e-3)


def test_free_decay_matches_damping_ratio_from_damping_constant():
    c = 300.0
    zeta = c / (2 * np.sqrt(K * M))
    cfg = with_changes(
        single_mass(damping_constant=c, end=6.0),
        excitation=[
            {
                "kind": "impulse",
                "target": "contact_roll",
                "impulse": 5.0,
                "start": 0.1,
                "duration": 1e-3,
            }
        ],
    )
    cols = run(cfg)["columns"]
    t, x = cols["t"], cols["x_cw"]
    after = t > 0.3
    peaks, _ = find_peaks(x[after])
    tp, xp = t[after][peaks], x[after][peaks]
    slope, _ = np.polyfit(tp, np.log(xp), 1)
    omega_d = 2 * np.pi / np.mean(np.diff(tp))
    assert -slope / OMEGA_N == pytest.approx(zeta, rel=1e-2)
    assert omega_d == pytest.approx(OMEGA_N * np.sqrt(1 - zeta**2), rel=1e-3)


def test_energy_balance_closes():
    """Work of the excitation and of the motor = change of kinetic + potential energy."""
    preload, c = 2000.0, 400.0
    cfg = with_changes(
        single_mass(damping_constant=c, preload=preload, end=3.0),
        excitation=[
            {"kind": "sine", "target": "contact_roll", "amplitude": 300.0, "frequency": 4.0}
        ],
    )
    p = cfg["plant"]
    cols = run(cfg)["columns"]
    m_w, m_cw, m_s, m_p = (
        p["mill_roll_mass"],
        p["contact_roll_mass"],
        p["slider_mass"],
        p["frame_mass"],
    )
    kinetic = 0.5 * (
        m_w * cols["v_w"] ** 2
        + m_cw * cols["v_cw"] ** 2
        + m_s * cols["v_s"] ** 2
        + m_p * cols["v_p"] ** 2
    )
    # Recorded displacements are from the equilibrium; springs need absolute elongations.
    x_w = cols["x_w"] - preload / p["mill_roll_stiffness"]
    slider_gap = cols["x_cw"] - cols["x_s"] - preload / p["slider_stiffness"]
    x_p = cols["x_p"] + preload / p["frame_stiffness"]
    potential = 0.5 * (
        K * cols["delta"] ** 2
        + p["mill_roll_stiffness"] * x_w**2
        + p["slider_stiffness"] * slider_gap**2
        + p["frame_stiffness"] * x_p**2
    )
    energy = kinetic + potential
    # Motor force is held over each sample (ideal current loop): its work is exact.
    stroke = cols["x_p"] - cols["x_s"]
    w_motor = np.sum(cols["f_mot"][:-1] * np.diff(stroke))
    power_exc = cols["f_exc"] * cols["v_cw"]
    w_exc = np.trapezoid(power_exc, cols["t"])
    dissipated = -np.sum(cols["f_d"][:-1] * np.diff(stroke))
    balance = energy[-1] - energy[0] - (w_exc + w_motor)
    assert dissipated > 0.1 * np.trapezoid(np.abs(power_exc), cols["t"])
    assert abs(balance) < 1e-3 * np.trapezoid(np.abs(power_exc), cols["t"])


def _winder_with_sine(substeps: int, force: float, stepper: str = "auto") -> dict:
    cfg = winder()
    cfg["time"].update(substeps=substeps, end=3500.5, stepper=stepper)
    cfg["excitation"] = [
        {"kind": "sine", "target": "contact_roll", "amplitude": force, "frequency": 10.0}
    ]
    return cfg


def test_stepper_is_fourth_order_in_the_substep():
    # The RK4 stepper itself (`auto` steps this in-contact run exactly, substeps unused).
    reference = run(_winder_with_sine(64, 1000.0, "rk4"))["columns"]
    errors = []
    for n in (1, 2, 4):
        cols = run(_winder_with_sine(n, 1000.0, "rk4"))["columns"]
        errors.append(np.max(np.abs(cols["x_s"] - reference["x_s"])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.6) & (orders < 4.4)), (errors, orders)


def test_halving_the_step_through_bouncing_changes_events_below_tolerance():
    """6000 N at 10 Hz against 3000 N pressing force bounces; the located lift-off and
    touch-down times and the deepest gap agree between 4 and 8 substeps."""
    coarse = run(_winder_with_sine(4, 6000.0))
    fine = run(_winder_with_sine(8, 6000.0))
    assert len(coarse["events"]) == len(fine["events"]) > 0
    for a, b in zip(coarse["events"], fine["events"], strict=True):
        assert a["t_start"] == pytest.approx(b["t_start"], abs=1e-6)
        assert a["t_end"] == pytest.approx(b["t_end"], abs=1e-6)
        assert a["min_delta"] == pytest.approx(b["min_delta"], rel=1e-3, abs=1e-9)


@pytest.mark.parametrize("factor, bounces", [(0.97, False), (1.03, True)])
def test_lift_off_exactly_when_dynamic_nip_force_exceeds_preload(factor, bounces):
    """Nip force F0 − k·x; the steady amplitude k·|x| exceeds F0 exactly at
    F* = F0·|k − mω² + icω| / k."""
    preload, zeta = 2000.0, 0.1
    c = 2 * zeta * np.sqrt(K * M)
    omega = 0.8 * OMEGA_N
    threshold = preload / (K * abs(receptance(omega, c)))
    cfg = with_changes(
        single_mass(damping_constant=c, preload=preload, end=6.0),
        excitation=[
            {
                "kind": "sine",
                "target": "contact_roll",
                "amplitude": factor * threshold,
                "frequency": omega / (2 * np.pi),
            }
        ],
    )
    out = run(cfg)
    settled = [e for e in out["events"] if e["t_start"] > 3.0]  # transient gone (1/ζω ≈ 0.3 s)
    assert bool(settled) is bounces
    if bounces:
        # Lift-off once per period at steady state.
        assert len(settled) == pytest.approx(3.0 * omega / (2 * np.pi), abs=1.5)
