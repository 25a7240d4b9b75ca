"""The stable operating range: boundaries found by bisection with time simulations, and
confirmed by independent runs through ``contactroll.simulate`` on either side."""

import math

import numpy as np
import pytest

from contactroll import load_scenario, simulate
from contactroll.analysis.operating_range import (
    at_winding_time,
    film_stack_range,
    max_amplitude_without_bouncing,
    max_film_stack_height,
    min_damping_for_contact,
    nip_force_ratio,
    operating_range_map,
    winding_time,
)
from contactroll.analysis.plots_stability import (
    film_stack_range_figure,
    operating_range_figure,
)

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def winder():
    return load_scenario("scenarios/paper-winder.toml")


@pytest.fixture(scope="module")
def film_stack():
    return load_scenario("scenarios/film-stack.toml")


def _bouncing(scenario, changes) -> bool:
    return simulate(scenario.with_changes(changes)).summary["bouncing"]


def test_amplitude_boundary_is_confirmed_by_time_simulations_on_either_side(winder):
    out = max_amplitude_without_bouncing(winder, 10.0, 5000.0, rel_tol=0.005)
    a = out["amplitude"]
    # Table 1: 1000 N keeps contact and 6000 N bounces at this B_L.
    assert 1000.0 < a < 6000.0
    assert out["bouncing_amplitude"] / a - 1 <= 0.005
    base = {"excitation[0].frequency": 10.0, "drive.damping_constant": 5000.0}
    assert not _bouncing(winder, {**base, "excitation[0].amplitude": 0.97 * a})
    assert _bouncing(winder, {**base, "excitation[0].amplitude": 1.03 * a})


def test_linear_seed_lands_near_the_simulated_boundary(winder):
    out = max_amplitude_without_bouncing(winder, 10.0, 5000.0, rel_tol=0.02)
    assert 0.67 < out["seed"] / out["amplitude"] < 1.5


def test_nip_force_ratio_matches_the_calibration(winder):
    # docs/paper-winder.md §11: |F_nip/F_exc| at 10 Hz, 0.628 / 0.623 / 0.348 / 0.147 / 0.094.
    cfg = winder.to_core_config()
    got = [nip_force_ratio(cfg, 3502.0, 10.0, b) for b in (2500, 5000, 1e5, 3e5, 5e5)]
    np.testing.assert_allclose(got, [0.628, 0.623, 0.348, 0.147, 0.094], rtol=0.01)


def test_smallest_damping_for_6000_newton_is_confirmed_on_either_side(winder):
    out = min_damping_for_contact(winder, 6000.0, 10.0, rel_tol=0.005)
    b = out["damping_constant"]
    # docs/paper-winder.md §8: contact from about 3e5 N·s/m, inside the stability limit.
    assert 2e5 < b < 4e5 < out["upper_limit"]
    base = {"excitation[0].amplitude": 6000.0}
    assert _bouncing(winder, {**base, "drive.damping_constant": 0.97 * b})
    assert not _bouncing(winder, {**base, "drive.damping_constant": 1.03 * b})


def test_map_grows_with_damping_and_dips_at_the_resonance(winder):
    m = operating_range_map(winder, [8.5, 10.0], [5000.0, 1e5], rel_tol=0.02, workers=2)
    amp = m["amplitude"]
    assert amp.shape == (2, 2)
    assert np.all(amp[1] > amp[0])  # more damping, more amplitude before bouncing
    assert amp[0, 0] < 0.5 * amp[0, 1]  # 8.5 Hz (wound-roll mode) is the weak spot
    assert np.all(m["bouncing_amplitude"] > amp)
    assert operating_range_figure(m, marks=[(10.0, 1000.0, "Table 1 a")])[:8] == PNG


def test_winding_time_inverts_the_radius_law(film_stack):
    cfg = film_stack.to_core_config()
    w = cfg["winding"]
    t = winding_time(cfg, 0.4)
    assert math.sqrt(w["core_radius"] ** 2 + w["film_thickness"] * w["speed"] * t / math.pi) == (
        pytest.approx(0.4, rel=1e-12)
    )
    moved = at_winding_time(cfg, 100.0, 2.0)
    assert moved["time"]["start"] == 100.0 and moved["time"]["end"] == 102.0
    assert moved["excitation"][0]["start"] == 100.0
    lo, hi = moved["time"]["analysis_window"]
    assert 100.0 <= lo < hi <= 102.0


def test_film_stack_boundary_is_confirmed_on_either_side(film_stack):
    out = max_film_stack_height(film_stack, 500 / 60, 0.4, rel_tol=0.005)
    h = out["height"]
    # The shipped 0.5 mm stack keeps contact (docs/paper-winder.md §10), with a margin.
    assert 0.5e-3 < h < 5e-3
    assert out["revolution_frequency"] == pytest.approx(3.316, rel=1e-3)
    assert not _bouncing(film_stack, {"excitation[0].height": 0.97 * h})
    assert _bouncing(film_stack, {"excitation[0].height": 1.03 * h})


def test_film_stack_range_over_speed_and_diameter(film_stack):
    r = film_stack_range(film_stack, [2.0, 8.0], [0.3, 0.7], rel_tol=0.05, workers=2)
    assert r["height"].shape == (2, 2)
    assert np.all(r["height"] > 0) and np.all(r["bouncing_height"] > r["height"])
    np.testing.assert_allclose(
        r["revolution_frequency"],
        [
            [2 / (2 * np.pi * 0.3), 8 / (2 * np.pi * 0.3)],
            [2 / (2 * np.pi * 0.7), 8 / (2 * np.pi * 0.7)],
        ],
    )
    assert film_stack_range_figure(r)[:8] == PNG
