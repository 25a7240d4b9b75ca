"""Transfer functions: the H1 estimate of simulated runs against the linearised model with the
sampled controller (issue 3: within 1 dB and 5° where coherence > 0.95), and the linear model
against exact steady-state sine responses of the native core."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from physics_configs import sine_fit

from contactroll import _core, load_scenario, simulate
from contactroll.analysis.transfer import (
    controller_frf,
    estimate_frf,
    linear_frf,
    plant_masses,
)

ROOT = Path(__file__).resolve().parents[2]
T0 = 3500.0  # s, half the final diameter
FS_RECORDED = 2000.0  # Hz: 8 kHz controller, every 4th sample recorded


@pytest.fixture(scope="module")
def winder():
    return load_scenario(ROOT / "scenarios" / "paper-winder.toml")


def _frozen(winder, excitation, end, **changes):
    """The paper winder frozen at 3500 s, pressing 3000 N from the start (equilibrium)."""
    base = {
        "winding.frozen": True,
        "time.start": T0,
        "time.end": end,
        "record.every": 4,
        "drive.force_set": 3000.0,
        "schedule": [],
        "excitation": excitation,
    }
    base.update(changes)
    return winder.with_changes(base)


def _errors(est, h, band, coherence=0.95):
    f = est.frequency
    inside = (f >= band[0]) & (f <= band[1])
    good = inside & (est.coherence > coherence)
    ratio = est.h1[good] / h[good]
    return (
        good.sum() / inside.sum(),
        np.abs(20 * np.log10(np.abs(ratio))),
        np.abs(np.degrees(np.angle(ratio))),
    )


def test_h1_of_a_swept_sine_matches_the_sampled_linear_model_within_1_db_and_5_deg(winder):
    # Five log sweeps 3 → 45 Hz of 10 s each (a periodic chirp); the first is the run-in.
    # Rectangular segments of one period: the periodic steady state has no leakage.
    period, count = 10.0, 5
    sweeps = [
        {
            "kind": "sweep",
            "target": "contact_roll",
            "amplitude": 250.0,
            "f_start": 3.0,
            "f_stop": 45.0,
            "law": "log",
            "start": T0 + i * period,
            "stop": T0 + (i + 1) * period,
        }
        for i in range(count)
    ]
    scenario = _frozen(winder, sweeps, T0 + count * period)
    result = simulate(scenario)
    assert not result.summary["bouncing"]
    est = estimate_frf(
        result,
        "f_exc",
        "x_cw",
        window="boxcar",
        nperseg=int(period * FS_RECORDED),
        noverlap=0,
        t_range=(T0 + period, T0 + count * period),
        detrend=False,
    )
    h = linear_frf(scenario, T0, est.frequency, "contact_roll", "x_cw", sampled=True)
    covered, db, deg = _errors(est, h, (4.0, 40.0))
    assert covered > 0.95  # coherent over (nearly) the whole band, both resonances included
    assert db.max() < 1.0
    assert deg.max() < 5.0


@pytest.mark.parametrize("output", ["x_cw", "f_nip"])
def test_h1_of_band_limited_noise_matches_the_sampled_linear_model(winder, output):
    noise = [
        {
            "kind": "noise",
            "target": "contact_roll",
            "amplitude": 150.0,
            "band": [2.0, 50.0],
            "seed": 3,
            "start": T0,
        }
    ]
    scenario = _frozen(winder, noise, T0 + 120.0)
    result = simulate(scenario)
    assert not result.summary["bouncing"]
    est = estimate_frf(result, "f_exc", output, nperseg=16384)  # 8.2 s Hann segments
    h = linear_frf(scenario, T0, est.frequency, "contact_roll", output)
    covered, db, deg = _errors(est, h, (4.0, 40.0))
    assert covered > 0.8
    assert db.max() < 1.0
    assert deg.max() < 5.0


@pytest.mark.parametrize(
    ("target", "output", "frequency"),
    [
        ("contact_roll", "x_cw", 12.0),
        ("contact_roll", "f_nip", 25.0),
        ("mill_roll", "delta", 9.0),
        ("frame", "x_p", 30.0),
        ("surface", "f_nip", 15.0),
        ("contact_roll", "f_mot", 10.0),
    ],
)
def test_sampled_linear_frf_is_the_steady_state_sine_response_of_the_core(
    winder, target, output, frequency
):
    # A high damping constant makes the sampled loop (delay, hold, filter, current loop)
    # matter: the continuous B_L is then visibly wrong, the sampled model is not.
    amplitude = 1e-5 if target == "surface" else 200.0
    sine = [
        {
            "kind": "sine",
            "target": target,
            "amplitude": amplitude,
            "frequency": frequency,
            "start": T0,
        }
    ]
    scenario = _frozen(
        winder,
        sine,
        T0 + 14.0,
        **{"record.every": 1, "drive.damping_constant": 5e5, "drive.encoder_resolution": 0.0},
    )
    result = simulate(scenario)
    t = result.columns["t"]
    late = t > T0 + 8.0  # transients (incl. the 2 s suppression filter) gone
    a, phase = sine_fit(t[late] - T0, result.columns[output][late], 2 * np.pi * frequency)
    measured = a * np.exp(1j * phase) / amplitude
    sampled = linear_frf(scenario, T0, [frequency], target, output)[0]
    continuous = linear_frf(scenario, T0, [frequency], target, output, sampled=False)[0]
    # f_mot is the held, lagged force sampled at the sample instants: its ZOH images alias
    # back (the documented limit of the model), about 5e-5 per Hz.
    tol = 1e-3 if output == "f_mot" else 1e-4
    assert abs(measured / sampled - 1) < tol
    assert abs(measured / continuous - 1) > 5 * tol


def test_continuous_frf_equals_the_cores_damped_state_matrix(winder):
    cfg = winder.to_core_config()
    sim = _core.Simulator(json.dumps(cfg))
    a = np.asarray(sim.linearised(T0, True, 2e5))
    m = plant_masses(cfg, T0)
    b = np.zeros(8)
    b[5] = 1.0 / m[1]
    freqs = np.array([2.0, 8.5, 13.5, 40.0])
    direct = [np.linalg.solve(2j * np.pi * f * np.eye(8) - a, b)[1] for f in freqs]
    ours = linear_frf(cfg, T0, freqs, sampled=False, damping_constant=2e5)
    np.testing.assert_allclose(ours, direct, rtol=1e-10)


def test_force_on_the_contact_roll_reaches_the_nip_one_to_one_at_low_frequency(winder):
    # The drive is a force source (DESIGN.md §5 calibration facts).
    h = linear_frf(winder, T0, [0.05], "contact_roll", "f_nip")[0]
    assert abs(h) == pytest.approx(1.0, abs=0.01)


def test_sampled_controller_is_the_ideal_damper_with_the_loop_delays(winder):
    cfg = winder.to_core_config()
    f = np.array([5.0, 20.0])
    w = 2 * np.pi * f
    ratio = controller_frf(cfg, f, 1e4) / controller_frf(cfg, f, 1e4, sampled=False)
    np.testing.assert_allclose(np.abs(ratio), 1.0, atol=0.01)
    # Lag: differencing and hold (half a sample each), the computation delay (one sample),
    # the 0.5 ms speed filter (which uses the current sample: τ − T/2) and the 1 kHz current
    # loop; lead: the 2 s suppression high-pass.
    T = 125e-6
    lag = w * (1.5 * T + 0.5e-3 + 1 / (2 * np.pi * 1000.0)) - np.arctan(1 / (w * 2.0))
    np.testing.assert_allclose(-np.angle(ratio), lag, rtol=0.02)


def test_estimate_frf_names_a_missing_column():
    with pytest.raises(KeyError, match="f_exc"):
        estimate_frf({"t": np.arange(100.0), "x_cw": np.zeros(100)})


def test_compare_frf_says_where_the_worst_deviation_lies_and_skips_round_off():
    from contactroll.analysis.transfer import compare_frf

    f = np.linspace(1.0, 50.0, 50)
    model = 1e-6 / (1 + 1j * f / 10.0)
    h1 = model.copy()
    h1[20] *= 10 ** (0.5 / 20) * np.exp(1j * np.radians(3.0))  # 0.5 dB, 3° off at f[20]
    h1[30] *= 10 ** (0.2 / 20) * np.exp(1j * np.radians(7.0))  # 7° off at f[30]
    # Hundreds of dB down both are round-off: their ratio is meaningless and left out.
    model[40], h1[40] = 1e-6 * 1e-15, 1e-6 * 1e-13
    coherence = np.ones_like(f)
    d = compare_frf(f, h1, coherence, model, (3.0, 45.0))
    assert d["max_deviation_db"] == pytest.approx(0.5)
    assert d["max_deviation_db_at_hz"] == f[20]
    assert d["max_deviation_deg"] == pytest.approx(7.0)
    assert d["max_deviation_deg_at_hz"] == f[30]
    assert d["points_below_floor"] == 1
    inside = int(((f >= 3) & (f <= 45)).sum())
    assert d["points_compared"] == inside - 1
