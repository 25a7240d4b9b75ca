"""Tuning: the recommended B_L keeps GM ≥ 6 dB and PM ≥ 45° at every diameter of the
winding, a B_L just above the binding limit breaks one of them, and among the admissible
values the recommendation has the largest bouncing margin."""

import pytest

from contactroll import load_scenario
from contactroll.analysis.operating_range import winding_time
from contactroll.analysis.plots_stability import tuning_figure
from contactroll.analysis.stability import margins, sampled_loop
from contactroll.analysis.tuning import (
    admissible_damping_limit,
    bouncing_margin,
    margins_over_damping,
    recommend_damping_constant,
)

DIAMETERS = [0.3, 0.8, 1.6]  # empty core, half and full diameter of the paper winder


@pytest.fixture(scope="module")
def winder():
    return load_scenario("scenarios/paper-winder.toml")


@pytest.fixture(scope="module")
def recommendation(winder):
    return recommend_damping_constant(
        winder, {"amplitude": 6000.0}, DIAMETERS, candidates=5, rel_tol=0.02, workers=2
    )


def _margins_at(winder, diameter, b):
    cfg = winder.to_core_config()
    return margins(sampled_loop(cfg, winding_time(cfg, diameter / 2)), b)


def test_recommendation_meets_the_margins_at_every_diameter(winder, recommendation):
    b = recommendation["recommended_damping_constant"]
    assert b <= recommendation["admissible_limit"]
    assert [r["diameter"] for r in recommendation["margins"]] == pytest.approx(DIAMETERS)
    for row in recommendation["margins"]:
        assert row["gain_margin_db"] >= 6.0
        assert row["phase_margin_deg"] >= 45.0
        # Recomputed independently of the function's own table.
        again = _margins_at(winder, row["diameter"], b)
        assert again["gain_margin_db"] >= 6.0 and again["phase_margin_deg"] >= 45.0


def test_just_above_the_binding_limit_a_margin_is_violated(winder, recommendation):
    above = 1.02 * recommendation["admissible_limit"]
    m = _margins_at(winder, recommendation["binding_diameter"], above)
    if recommendation["binding"] == "phase margin":
        assert m["phase_margin_deg"] < 45.0
    else:
        assert m["gain_margin_db"] < 6.0
    # ... while just below it both hold at every diameter.
    below = 0.98 * recommendation["admissible_limit"]
    for d in DIAMETERS:
        m = _margins_at(winder, d, below)
        assert m["gain_margin_db"] >= 6.0 and m["phase_margin_deg"] >= 45.0


def test_recommendation_has_the_largest_bouncing_margin_and_keeps_contact(recommendation):
    scores = [c["bouncing_margin"] for c in recommendation["candidates"]]
    assert recommendation["bouncing_margin"] == max(scores)
    # 6000 N at 10 Hz needs about 3e5 N·s/m (docs/paper-winder.md §8); the margins allow it.
    assert recommendation["bouncing_margin_operating_point"] > 1.0
    # Over the winding the margin is the worst of the operating point and every diameter
    # (near the full roll, 1.6 m, the same disturbance comes within a few per cent of a bounce).
    rows = [r["bouncing_margin"] for r in recommendation["margins"]]
    assert recommendation["bouncing_margin"] == min(
        [recommendation["bouncing_margin_operating_point"], *rows]
    )
    assert recommendation["worst_bouncing_diameter"] == pytest.approx(1.6)
    assert 2.5e5 < recommendation["recommended_damping_constant"] < 8e5
    assert recommendation["binding"] in recommendation["reasoning"]


def test_bouncing_margin_at_table_one_damping_is_below_one_for_6000_newton(winder):
    # Table 1 b: 6000 N bounces at 5000 N·s/m.
    assert bouncing_margin(winder, 5000.0, {"amplitude": 6000.0}, rel_tol=0.02) < 1.0


def test_limits_cover_the_winding_by_default(winder):
    out = admissible_damping_limit(winder)
    radii = [r["radius"] for r in out["rows"]]
    assert radii[0] == pytest.approx(0.15) and radii[-1] == pytest.approx(0.8)
    assert out["limit"] == min(r["limit"] for r in out["rows"])


def test_tuning_chart_renders(winder, recommendation):
    over = margins_over_damping(winder, recommendation["binding_diameter"], [1e3, 1e5, 1e6])
    assert tuning_figure(recommendation, over)[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_frozen_winding_is_tuned_at_its_one_diameter():
    """The test stand (speed 0, winding frozen) used to fail: `0 m/s never winds the roll up`."""
    from contactroll.analysis.tuning import recommend_damping_constant

    stand = load_scenario("scenarios/test-stand.toml")
    rec = recommend_damping_constant(stand, candidates=4, workers=1)
    assert [r["diameter"] for r in rec["limits"]] == [pytest.approx(0.3)]
    b = rec["recommended_damping_constant"]
    assert 0 < b <= rec["admissible_limit"]
    assert rec["margins"][0]["gain_margin_db"] >= 6 and rec["margins"][0]["phase_margin_deg"] >= 45
    assert "frozen winding" in rec["reasoning"]


def test_tune_notices_a_bounce_at_another_diameter_of_the_winding(winder):
    # The first-day friction: contact kept at the scenario's diameter (D = 0.8 m, 1000 N at
    # 10 Hz, B_L of order 5000 N·s/m as in Table 1 a), bouncing at D = 0.4 m, where the light
    # roll's mode sits near 10 Hz. A 50 dB gain-margin demand keeps every candidate that low.
    from contactroll.analysis.operating_range import BOUNCING, at_winding_time, verdict

    rec = recommend_damping_constant(
        winder, None, [0.4, 0.8], min_gain_margin_db=50.0, candidates=2, rel_tol=0.05
    )
    b = rec["recommended_damping_constant"]
    assert 1e3 < b < 1e4
    assert rec["bouncing_margin_operating_point"] > 1.0  # the old verdict: all is well
    assert rec["bouncing_margin"] < 1.0  # over the winding: it is not
    assert rec["worst_bouncing_diameter"] == pytest.approx(0.4)
    assert "D = 0.4 m" in rec["reasoning"] and "bounce there" in rec["reasoning"]
    by_d = {round(r["diameter"], 3): r["bouncing_margin"] for r in rec["margins"]}
    assert by_d[0.4] < 1.0 < by_d[0.8]
    # Independently: the scenario moved to D = 0.4 m with that B_L bounces.
    cfg = winder.to_core_config()
    span = cfg["time"]["end"] - cfg["time"]["start"]
    moved = at_winding_time(cfg, winding_time(cfg, 0.2), span)
    moved["drive"]["damping_constant"] = b
    moved["schedule"] = [
        {**s, "damping_constant": b} if "damping_constant" in s else s for s in moved["schedule"]
    ]
    assert verdict(moved) == BOUNCING


def test_a_diameter_that_bounces_without_the_disturbance_does_not_choose_the_b_l(winder):
    # A wound-roll unbalance of 4 kg·m shakes the mill roll with m·e·(v/R)² = 12 kN at 8.8 Hz
    # at the empty core (D = 0.3 m; 1.7 kN at 0.8 m): there every candidate bounces without
    # the sine (margin 0). The choice then falls to the operating point, not to the first
    # candidate.
    unbalanced = winder.with_changes(
        {
            "excitation": [
                *winder.to_si_dict()["excitation"],
                {"kind": "unbalance", "unbalance": 4.0},
            ]
        }
    )
    rec = recommend_damping_constant(unbalanced, None, [0.3, 0.8], candidates=3, rel_tol=0.05)
    by_d = {round(r["diameter"], 3): r["bouncing_margin"] for r in rec["margins"]}
    assert by_d[0.3] == 0.0 < 1.0 < by_d[0.8]
    at_point = [c["bouncing_margin_operating_point"] for c in rec["candidates"]]
    assert rec["bouncing_margin_operating_point"] == max(at_point)
    assert rec["recommended_damping_constant"] > rec["candidates"][0]["damping_constant"]
    assert "even without the disturbance" in rec["reasoning"]


def test_tune_states_which_disturbance_it_judged(recommendation):
    """The bouncing margins are those of the scenario's sine switched on at its start."""
    assert recommendation["disturbance_model"].startswith("suddenly applied disturbance")
    assert "suddenly applied disturbance" in recommendation["reasoning"]
