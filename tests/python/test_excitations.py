"""Every excitation kind through the core: the recorded excitation (f_exc for forces,
u_surface for the wound-roll surface) is the analytic signal at the sample times."""

import re

import numpy as np
import pytest
from physics_configs import run, single_mass, with_changes
from scipy.signal import welch


def signal(excitation, end=2.0, column="f_exc"):
    # No electronic damping: at 10 kHz the sampled B_L loop is unstable on the 3.2 kHz slider
    # mode of the single mass (RK4 with 2 substeps hid it by its numerical damping; 8
    # substeps and the exact stepper diverge), and only the excitation is under test here.
    model = single_mass(end=end, sample_time=1e-4, substeps=2, damping_constant=0.0)
    cfg = with_changes(model, excitation=[excitation])
    cols = run(cfg)["columns"]
    return cols["t"], cols[column]


def test_sine_multisine_rectangle_triangle_step_match_their_formulas():
    t, f = signal(
        {
            "kind": "sine",
            "amplitude": 3.0,
            "frequency": 7.0,
            "phase": 0.5,
            "start": 0.25,
            "stop": 1.5,
        }
    )
    expected = np.where(
        (t >= 0.25) & (t < 1.5), 3.0 * np.sin(2 * np.pi * 7.0 * (t - 0.25) + 0.5), 0
    )
    np.testing.assert_allclose(f, expected, atol=1e-9)

    t, f = signal(
        {
            "kind": "multisine",
            "frequencies": [3.0, 11.0],
            "amplitudes": [1.0, 0.5],
            "phases": [0.0, 1.0],
        }
    )
    np.testing.assert_allclose(
        f, np.sin(2 * np.pi * 3 * t) + 0.5 * np.sin(2 * np.pi * 11 * t + 1.0), atol=1e-9
    )

    t, f = signal({"kind": "rectangle", "amplitude": 2.0, "frequency": 4.0, "duty": 0.25})
    frac = np.mod(4.0 * t, 1.0)
    # Away from the switching instants (frac = 0 and frac = duty), where round-off decides.
    inside = (np.abs(frac - np.round(frac)) > 1e-6) & (np.abs(frac - 0.25) > 1e-6)
    np.testing.assert_allclose(f[inside], np.where(frac < 0.25, 2.0, -2.0)[inside])

    t, f = signal({"kind": "triangle", "amplitude": 2.0, "frequency": 4.0})
    expected = 2.0 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * 4.0 * t))
    np.testing.assert_allclose(f, expected, atol=1e-9)

    t, f = signal({"kind": "step", "amplitude": 5.0, "start": 1.0})
    np.testing.assert_array_equal(f, np.where(t >= 1.0 - 1e-9, 5.0, 0.0))


def test_log_sweep_passes_through_its_band_in_time():
    t, f = signal(
        {
            "kind": "sweep",
            "amplitude": 1.0,
            "f_start": 5.0,
            "f_stop": 50.0,
            "law": "log",
            "start": 0.0,
            "stop": 2.0,
        }
    )
    # Frequency from the zero crossings against f(t) = 5·10^(t/2 s): 5 Hz at the start, 50 at
    # the end.
    crossings = t[:-1][np.diff(np.signbit(f)) != 0]
    measured = 1 / (2 * np.diff(crossings))
    mid = 0.5 * (crossings[1:] + crossings[:-1])
    np.testing.assert_allclose(measured, 5.0 * 10 ** (mid / 2.0), rtol=0.03)
    assert measured[0] < 6.0 and measured[-1] > 45.0
    assert np.max(np.abs(f)) == pytest.approx(1.0, abs=1e-3)


def test_impulse_has_the_given_area():
    t, f = signal({"kind": "impulse", "impulse": 2.0, "start": 0.5, "duration": 0.01})
    assert np.sum(f) * 1e-4 == pytest.approx(2.0, rel=1e-9)
    assert np.all(f[(t < 0.5 - 1e-9) | (t > 0.51 + 1e-9)] == 0.0)


def test_noise_is_seeded_band_limited_and_has_the_rms():
    exc = {"kind": "noise", "amplitude": 4.0, "band": [10.0, 100.0], "seed": 3}
    t, f = signal(exc, end=20.0)
    _, again = signal(exc, end=20.0)
    np.testing.assert_array_equal(f, again)
    _, other = signal({**exc, "seed": 4}, end=20.0)
    assert not np.array_equal(f, other)
    assert np.sqrt(np.mean(f**2)) == pytest.approx(4.0, rel=0.05)
    freqs, psd = welch(f, fs=1e4, nperseg=16384)
    in_band = psd[(freqs > 20) & (freqs < 80)].mean()
    assert psd[(freqs > 400) & (freqs < 1000)].mean() < 1e-2 * in_band
    assert psd[(freqs > 0.3) & (freqs < 2.0)].mean() < 1e-2 * in_band


def test_runout_and_film_stack_are_surface_displacements_per_revolution():
    # A frozen roll of R = 0.2 m at 2 m/s turns at 1.59 Hz.
    f_rev = 2.0 / (2 * np.pi * 0.2)
    base = single_mass(end=3.0, sample_time=1e-4, substeps=2)
    base["winding"]["speed"] = 2.0
    cfg = with_changes(base, excitation=[{"kind": "runout", "amplitude": 1e-5, "harmonic": 2}])
    cols = run(cfg)["columns"]
    t, u = cols["t"], cols["u_surface"]
    np.testing.assert_allclose(u, 1e-5 * np.sin(2 * 2 * np.pi * f_rev * t), atol=1e-12)
    cfg = with_changes(
        base, excitation=[{"kind": "film_stack", "height": 1e-4, "arc_length": 0.05}]
    )
    u = run(cfg)["columns"]["u_surface"]
    assert u.max() == pytest.approx(1e-4, rel=1e-3)
    starts = np.nonzero((u[1:] > 0) & (u[:-1] == 0))[0]
    assert np.mean(np.diff(starts)) * 1e-4 == pytest.approx(1 / f_rev, rel=1e-3)
    # Each bump lasts arc / speed = 25 ms (the first starts at t = 0, from u = 0).
    assert np.sum(u > 0) * 1e-4 / len(starts) == pytest.approx(0.05 / 2.0, rel=0.01)


def _upward_zero_crossing_frequency(t: np.ndarray, f: np.ndarray) -> float:
    i = np.nonzero((f[:-1] < 0) & (f[1:] >= 0))[0]
    crossings = t[i] - f[i] * (t[i + 1] - t[i]) / (f[i + 1] - f[i])
    assert crossings.size >= 3
    return (crossings.size - 1) / (crossings[-1] - crossings[0])


@pytest.mark.parametrize("target", ["mill_roll", "contact_roll"])
def test_unbalance_is_m_e_omega_squared_at_the_revolution_frequency_of_its_roll(target):
    # A growing roll (core R 0.2 m, 10 µm film at 2 m/s), recorded at two diameters: the
    # empty core and R_W = 0.4 m; the contact roll keeps R_CW = 0.1 m.
    me, speed, core, h, r_cw = 0.05, 2.0, 0.2, 1e-5, 0.1
    base = single_mass(sample_time=1e-4, substeps=2)
    base["winding"].update(frozen=False, core_radius=core, film_thickness=h, speed=speed)
    base["excitation"] = [{"kind": "unbalance", "target": target, "unbalance": me, "phase": 0.4}]
    growth = h * speed / np.pi
    for radius in (core, 0.4):
        t0 = (radius**2 - core**2) / growth
        cols = run(with_changes(base, time={"start": t0, "end": t0 + 4.0}))["columns"]
        t, f, r_w = cols["t"], cols["f_exc"], cols["radius"]
        r = r_w if target == "mill_roll" else np.full_like(t, r_cw)
        omega = speed / r
        # The analytic value, θ the angle of its roll: 2π(R_W − R_core)/h, or v·t/R_CW.
        theta = 2 * speed * (r_w - core) / growth if target == "mill_roll" else omega * t
        peak = me * np.max(omega) ** 2
        np.testing.assert_allclose(f, me * omega**2 * np.sin(theta + 0.4), atol=1e-9 * peak)
        want = me * (speed / r.mean()) ** 2
        assert np.max(np.abs(f)) == pytest.approx(want, rel=1e-3)
        f_rev = speed / (2 * np.pi * r.mean())
        assert _upward_zero_crossing_frequency(t, f) == pytest.approx(f_rev, rel=1e-3)


@pytest.mark.parametrize(
    "entry, words",
    [
        ({"target": "slider", "unbalance": 0.01}, "excitation[0].target: slider is not one of"),
        ({"unbalance": -0.01}, "excitation[0].unbalance: -0.01 is outside the allowed range"),
    ],
)
def test_the_core_refuses_an_unbalance_off_a_roll_or_negative(entry, words):
    import json

    from contactroll import _core

    cfg = with_changes(single_mass(), excitation=[{"kind": "unbalance", **entry}])
    with pytest.raises(ValueError, match=re.escape(words)):
        _core.Simulator(json.dumps(cfg))
