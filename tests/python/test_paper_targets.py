"""The paper's validation targets (DESIGN.md §5) on the shipped scenarios."""

from pathlib import Path

import numpy as np
import pytest

from contactroll import load_scenario, simulate
from contactroll.analysis.spectrum import amplitude_spectrum

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
# Touching within round-off (the core's BOUNCE_TOLERANCE): a run that starts at zero force
# touches with delta = 0 and the decelerating growth of the radius makes it -1e-17 m.
TOUCHING = 1e-12


def run(name: str, changes: dict | None = None):
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    if changes:
        scenario = scenario.with_changes(changes)
    return simulate(scenario)


def window(result, t0: float, t1: float, column: str):
    t = result.columns["t"]
    keep = (t >= t0) & (t < t1)
    return t[keep], result.columns[column][keep]


@pytest.fixture(scope="module")
def paper_winder():
    return run("paper-winder")


def test_spectrum_peaks_at_excitation_and_near_the_winder_modes(paper_winder):
    """Paper Fig. 6: in 3500–3504 s, peaks at 10 Hz and near 8.5 and 13.5 Hz."""
    t, x = window(paper_winder, 3500.0, 3504.0, "x_cw")
    f, a = amplitude_spectrum(t, x)

    def local_peak_near(f0: float, tol: float) -> float:
        band = np.nonzero((f > f0 - tol) & (f < f0 + tol))[0]
        i = band[np.argmax(a[band])]
        assert a[i - 1] < a[i] > a[i + 1], f"no local maximum near {f0} Hz"
        return f[i]

    assert local_peak_near(10.0, 0.3) == pytest.approx(10.0, abs=0.25)
    assert local_peak_near(8.5, 0.7) == pytest.approx(8.5, abs=0.5)
    assert local_peak_near(13.5, 0.7) == pytest.approx(13.5, abs=0.5)
    # The excitation and the wound-roll mode dominate the band 5–20 Hz.
    dominant = paper_winder.summary["dominant_frequencies_hz"][:2]
    assert sorted(round(x * 2) / 2 for x in dominant) == [8.5, 10.0]


@pytest.mark.parametrize(
    "name, bounces",
    [
        ("paper-table1-a-2500", False),
        ("paper-table1-a-5000", False),
        ("paper-table1-b-2500", True),
        ("paper-table1-b-5000", True),
    ],
)
def test_table1_bouncing_outcomes(name, bounces):
    result = run(name)
    assert result.summary["bouncing"] is bounces
    assert (result.summary["delta_min"] < -TOUCHING) is bounces


def test_a_higher_damping_constant_avoids_the_bounce_at_6000_N():
    """Paper: "The simulation can avoid the loss of contact by increasing the damping factor"."""
    result = run("paper-table1-b-5000", {"drive.damping_constant": 5e5})
    assert result.summary["bouncing"] is False
    assert result.summary["delta_min"] > -TOUCHING


def test_higher_damping_makes_the_initial_oscillation_fade_faster():
    """After the force step at 3500 s and before the excitation at 3502 s: the residual
    oscillation of the contact roll in 3501–3502 s is smaller with 5000 than 2500 N·s/m."""

    def residual(name: str) -> float:
        t, x = window(run(name), 3501.0, 3502.0, "f_nip")
        return float(np.ptp(x - np.polyval(np.polyfit(t, x, 1), t)))

    low, high = residual("paper-table1-a-2500"), residual("paper-table1-a-5000")
    assert high < 0.8 * low


def test_test_stand_about_1_mm_undamped_and_below_0_3_mm_damped():
    """Paper Fig. 12: 0.3 mm at 7.95 Hz gives about 1 mm; with damping on (t = 0) the contact
    roll moves less than the excitation."""
    result = run("test-stand")
    _, undamped = window(result, -1.0, 0.0, "x_cw")
    _, damped = window(result, 2.0, 3.0, "x_cw")
    amp_undamped = 0.5 * np.ptp(undamped)
    amp_damped = 0.5 * np.ptp(damped)
    assert amp_undamped == pytest.approx(1.0e-3, rel=0.1)
    assert amp_damped < 0.3e-3
    assert result.summary["bouncing"] is False
