"""The sampled damping loop: the critical damping constant from the discrete-time closed-loop
eigenvalues (ZOH plant + current loop + filters + delay) is where the simulation turns from
decaying to growing."""

import numpy as np
import pytest
from physics_configs import run, winder

from contactroll.analysis.stability import (
    closed_loop_matrix,
    critical_damping_constant,
    sampled_loop,
    spectral_radius,
)


@pytest.fixture(scope="module")
def critical():
    loop = sampled_loop(winder(), 3500.0)
    return loop, critical_damping_constant(loop)


def _growth(damping_constant: float) -> float:
    """RMS of diff_speed late / early after a small impulse on the slider."""
    cfg = winder(damping_constant=damping_constant)
    cfg["time"]["end"] = 3503.0
    cfg["excitation"] = [
        {"kind": "impulse", "target": "slider", "impulse": 1.0, "start": 3500.01, "duration": 1e-3}
    ]
    out = run(cfg)
    assert not out["events"], "the perturbation must stay small (contact kept)"
    t = out["columns"]["t"] - 3500.0
    s = out["columns"]["diff_speed"]

    def rms(a, b):
        return np.sqrt(np.mean(s[(t > a) & (t < b)] ** 2))

    return rms(2.7, 3.0) / rms(0.2, 0.5)


def test_critical_gain_is_finite_and_above_the_paper_gains(critical):
    loop, b_crit = critical
    assert 1e4 < b_crit < 1e8
    assert spectral_radius(loop, 5000.0) < 1.0
    # The mode that goes unstable is the stiff slider resonance, not the winder modes.
    ev = np.linalg.eigvals(closed_loop_matrix(loop, b_crit))
    f = abs(np.angle(ev[np.argmax(abs(ev))])) / (2 * np.pi * loop.sample_time)
    assert f > 100.0


@pytest.mark.parametrize("factor, grows", [(0.98, False), (1.02, True)])
def test_simulation_decays_below_and_grows_above_the_eigenvalue_limit(critical, factor, grows):
    _, b_crit = critical
    g = _growth(factor * b_crit)
    assert (g > 2.0) if grows else (g < 0.5), g


def test_a_diverging_loop_stops_with_the_time_and_the_last_state(critical):
    """Above the limit the oscillation grows; the core stops when the state leaves any
    winder's range and names when and where, instead of integrating to 1e300 or NaN."""
    from contactroll import _core

    _, b_crit = critical
    cfg = winder(damping_constant=3 * b_crit)
    cfg["time"]["end"] = 3520.0
    cfg["excitation"] = [
        {"kind": "impulse", "target": "slider", "impulse": 1.0, "start": 3500.01, "duration": 1e-3}
    ]
    with pytest.raises(
        _core.NumericalError, match=r"diverged .* after t = 35\d\d\.\d+ s; last state: x_w = "
    ):
        run(cfg)
