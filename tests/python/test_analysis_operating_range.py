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


@pytest.fixture(scope="module")
def stand():
    return load_scenario("scenarios/test-stand.toml")


def test_the_numerical_error_of_the_core_pickles_for_the_worker_pool():
    import pickle

    from contactroll import _core

    err = pickle.loads(pickle.dumps(_core.NumericalError("t = 1 s: x_cw is NaN")))
    assert type(err) is _core.NumericalError and "x_cw" in str(err)


def test_a_diverging_case_is_unstable_and_the_finished_cases_are_kept(stand):
    from contactroll.analysis.stability import critical_damping_constant, sampled_loop
    from contactroll.analysis.transfer import core_config_of

    cfg = core_config_of(stand)
    b_crit = critical_damping_constant(sampled_loop(cfg, 0.0))
    rng = operating_range_map(stand, [7.95], [5500.0, 3.0 * b_crit], workers=2)
    assert rng["unstable"].tolist() == [[False], [True]]
    assert rng["amplitude"][0, 0] > 0.3e-3  # the shipped 0.3 mm keeps contact
    assert rng["failed"] == []


def test_the_default_damping_grid_stays_below_the_critical_damping_constant(stand, winder):
    from contactroll.analysis.operating_range import damping_grid
    from contactroll.analysis.stability import critical_damping_constant, sampled_loop
    from contactroll.analysis.transfer import core_config_of

    for sc, t in ((stand, -3.0), (winder, 3502.0)):
        cfg = core_config_of(sc)
        grid = damping_grid(cfg)
        assert len(grid) >= 3
        assert max(grid) <= 0.5 * critical_damping_constant(sampled_loop(cfg, t))
    assert damping_grid(core_config_of(winder)) == [2500.0, 5000.0, 1e5, 3e5]  # docs/analyses


def test_the_frequency_grid_is_dense_around_the_scenarios_own_modes(winder):
    """A stiffer mill roll puts the contact-roll mode at ~16.8 Hz, between the paper's 15 and
    20 Hz grid points."""
    from contactroll.analysis.operating_range import frequency_grid
    from contactroll.analysis.transfer import core_config_of
    from contactroll.simulate import compile_scenario
    from contactroll.summary import modal_summary

    light = winder.with_changes({"plant.mill_roll_stiffness": 8.0e7})
    cfg = core_config_of(light)
    grid = np.array(frequency_grid(cfg))
    modes = modal_summary(compile_scenario(light).linearised(3502.0, True))["eigenfrequencies_hz"]
    assert 16.5 < modes[1] < 17.0
    for f in [10.0, *modes[:2]]:
        assert np.min(np.abs(grid - f)) < 1e-3 * f, (f, grid)
        assert np.any((grid < f) & (grid > 0.94 * f)) and np.any((grid > f) & (grid < 1.06 * f))


def test_contact_kept_without_damping_is_said_so_not_the_search_floor(winder):
    from contactroll.analysis.jobs import _need

    need = min_damping_for_contact(winder, amplitude=300.0)
    assert need["kept_without_damping"] and need["damping_constant"] == 0.0
    assert _need(need) == "contact is kept even without damping (B_L = 0)"
    assert "100" not in _need(need)
