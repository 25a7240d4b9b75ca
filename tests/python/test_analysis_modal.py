"""Modal analysis over the winding: eigenfrequencies against closed forms, the sampled loop's
eigenvalues against the continuous ones, and crossings that really are crossings."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
from physics_configs import single_mass, winder

from contactroll import load_scenario
from contactroll.analysis.modal import (
    crossings,
    diameter_at_time,
    modal_over_winding,
    modes_at,
    revolution_frequency,
    time_at_diameter,
)

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def paper():
    return load_scenario(ROOT / "scenarios" / "paper-winder.toml")


def _two_mass_chain() -> dict:
    """The four-mass winder reduced to ground–C_W–M_W–C_CW–(M_CW+M_S): a very stiff slider,
    a very heavy and stiff frame, no damping; the winding grows (mass and a sloped nip)."""
    cfg = copy.deepcopy(winder())
    cfg["winding"]["frozen"] = False
    cfg["time"]["substeps"] = 16  # the core checks RK4 stability against the stiff slider
    cfg["nip"] = {
        "radius": [0.15, 0.8],
        "stiffness": [7.0e6, 9.0e6],
        "damping": [0.0, 0.0],
    }
    p = cfg["plant"]
    p.update(
        slider_stiffness=1e12,
        frame_mass=1e7,
        frame_stiffness=1e15,
        mill_roll_damping=0.0,
        slider_damping=0.0,
        frame_damping=0.0,
    )
    return cfg


def _closed_form(cfg: dict, t: float) -> np.ndarray:
    """Roots of λ² − (a + μc + c)λ + ac = 0 with a = C_W/M_W, c = C_CW/M2, μ = M2/M_W."""
    w, p = cfg["winding"], cfg["plant"]
    r2 = w["core_radius"] ** 2 + w["film_thickness"] * w["speed"] * t / np.pi
    m_w = p["mill_roll_mass"] + w["film_density"] * w["width"] * np.pi * (
        r2 - w["core_radius"] ** 2
    )
    k_n = np.interp(np.sqrt(r2), cfg["nip"]["radius"], cfg["nip"]["stiffness"])
    m2 = p["contact_roll_mass"] + p["slider_mass"]
    a, c, mu = p["mill_roll_stiffness"] / m_w, k_n / m2, m2 / m_w
    lam = np.roots([1.0, -(a + mu * c + c), a * c])
    return np.sort(np.sqrt(lam.real)) / (2 * np.pi)


@pytest.mark.parametrize("diameter", [0.3, 0.8, 1.2, 1.6])
def test_eigenfrequencies_match_the_closed_form_two_mass_chain(diameter):
    cfg = _two_mass_chain()
    t = float(time_at_diameter(cfg, diameter))
    m = modes_at(cfg, t, damping=False)
    expected = _closed_form(cfg, t)
    np.testing.assert_allclose(m.frequency[:2], expected, rtol=1e-5)  # brief: 0.1 %; seen 2e-7
    assert np.all(m.damping_ratio[:2] < 1e-9)


def test_damping_ratio_of_the_single_mass_is_b_over_2_sqrt_km():
    cfg = single_mass(damping_constant=200.0)
    cfg["winding"]["speed"] = 1.0  # the winding must run; mass and nip stay (tiny film mass)
    cfg["winding"]["film_density"] = 1e-6
    m = modes_at(cfg, 0.0)
    lowest = int(np.argmin(m.frequency))
    k, mass = 1e5, 100.0
    assert m.frequency[lowest] == pytest.approx(np.sqrt(k / mass) / (2 * np.pi), rel=1e-3)
    assert m.damping_ratio[lowest] == pytest.approx(200.0 / (2 * np.sqrt(k * mass)), rel=1e-3)
    assert m.name[lowest] == "contact roll"


def test_paper_winder_at_half_diameter_has_the_calibrated_pair(paper):
    m = modes_at(paper, 3500.0)
    np.testing.assert_allclose(m.frequency[:2], [8.5, 13.5], atol=0.01)
    assert m.name[:4] == ["wound roll", "contact roll", "frame", "slider"]
    assert m.frequency[2] == pytest.approx(30.0, abs=0.05)
    assert m.frequency[3] == pytest.approx(178.0, abs=1.0)


def test_sampled_loop_eigenvalues_approach_the_continuous_ones(paper):
    # At B_L = 5000 N·s/m the loop's delays hardly move the structural modes.
    cont = modes_at(paper, 3500.0)
    samp = modes_at(paper, 3500.0, sampled=True)
    np.testing.assert_allclose(samp.frequency[:3], cont.frequency[:3], rtol=2e-3)
    np.testing.assert_allclose(samp.damping_ratio[:3], cont.damping_ratio[:3], rtol=0.02)
    assert samp.name[:3] == cont.name[:3]


def test_revolution_frequency_is_speed_over_circumference(paper):
    v = 500.0 / 60.0
    assert revolution_frequency(paper, 3500.0) == pytest.approx(v / (2 * np.pi * 0.4), rel=1e-5)
    assert diameter_at_time(paper, time_at_diameter(paper, 1.3)) == pytest.approx(1.3)


def test_crossings_are_where_the_harmonic_line_meets_the_eigenfrequency(paper):
    grid = np.linspace(0.3, 1.6, 14)  # coarse: crossings fall between grid points
    found = crossings(paper, grid)
    assert len(found) >= 3
    for c in found:
        assert not np.any(np.isclose(grid, c["diameter_m"], rtol=0, atol=1e-6))
        t = c["time_s"]
        assert t == pytest.approx(float(time_at_diameter(paper, c["diameter_m"])))
        line = c["harmonic"] * float(revolution_frequency(paper, t))
        eig = modes_at(paper, t).frequency[c["branch"]]
        assert eig == pytest.approx(line, rel=1e-6)
        assert c["frequency_hz"] == pytest.approx(eig, rel=1e-9)
        assert c["speed_m_per_s"] == pytest.approx(500.0 / 60.0)
    # A finer grid finds the same crossings.
    fine = crossings(paper, np.linspace(0.3, 1.6, 60))
    assert [c["harmonic"] for c in fine] == [c["harmonic"] for c in found]
    np.testing.assert_allclose(
        [c["diameter_m"] for c in fine], [c["diameter_m"] for c in found], rtol=1e-7
    )


def test_modal_sweep_branches_are_sorted_and_follow_the_winding(paper):
    d = np.linspace(0.3, 1.6, 8)
    sweep = modal_over_winding(paper, d)
    assert np.all(np.diff(sweep.frequency, axis=1) > 0)
    # The wound roll gets heavier: the lowest mode falls.
    assert np.all(np.diff(sweep.frequency[:, 0]) < 0)
    np.testing.assert_allclose(sweep.diameter, d)
    by_time = modal_over_winding(paper, sweep.time, by="time")
    np.testing.assert_allclose(by_time.frequency, sweep.frequency)
