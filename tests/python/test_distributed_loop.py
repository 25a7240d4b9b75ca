"""The sampled damping loop of the distributed model (analysis/distributed_loop.py): the two
drives' in-phase and rocking loops around the plant linearised in contact, against the lumped
loop (one drive, stiff rolls) and against time simulations of the distributed model."""

import numpy as np
import pytest

from contactroll import load_scenario, simulate
from contactroll.analysis import distributed_loop as dl
from contactroll.analysis import stability as st

T_ANALYSIS = 3502.0


def stiff(scenario, factor: float = 100.0):
    """The scenario with both rolls' Young's modulus times ``factor``."""
    d = scenario.to_si_dict()["distributed"]

    def segments(name):
        return [dict(s, youngs_modulus=factor * s["youngs_modulus"]) for s in d[name]["segments"]]

    return scenario.with_changes(
        {
            "distributed.contact_roll.segments": segments("contact_roll"),
            "distributed.mill_roll.segments": segments("mill_roll"),
        }
    )


@pytest.fixture(scope="module")
def paper():
    return load_scenario("paper-winder-distributed")


@pytest.fixture(scope="module")
def stiff_paper(paper):
    return stiff(paper)


def test_one_drive_without_other_loops_is_the_lumped_sampled_loop_unchanged():
    loop = st.sampled_loop(load_scenario("paper-winder"), T_ANALYSIS)
    constants = {
        k: getattr(loop, k)
        for k in ("sample_time", "speed_gain", "suppression_gain", "integral_time", "delay")
    }
    same = dl.open_at(
        loop.phi, loop.gamma, loop.measure[None, :], np.eye(1), (5000.0,), 0, constants
    )
    np.testing.assert_array_equal(same.phi, loop.phi)
    np.testing.assert_array_equal(same.gamma, loop.gamma)
    np.testing.assert_array_equal(same.measure, loop.measure)
    assert st.critical_damping_constant(same) == st.critical_damping_constant(loop)


def test_with_stiff_rolls_the_linearised_plant_has_the_lumped_eigenvalues_within_1_percent(
    stiff_paper,
):
    import json

    from contactroll import _core

    lin = dl.linearised_plant(stiff_paper.to_core_config(), T_ANALYSIS)
    ev = np.linalg.eigvals(lin["a"])
    lumped = load_scenario("paper-winder").to_core_config()
    a8 = np.asarray(_core.Simulator(json.dumps(lumped)).linearised(T_ANALYSIS, False))
    for lam in np.linalg.eigvals(a8):
        nearest = ev[np.argmin(np.abs(ev - lam))]
        assert abs(nearest - lam) <= 0.01 * abs(lam), (lam, nearest)


def test_with_stiff_rolls_the_in_phase_loop_has_the_lumped_margins_within_1_percent(stiff_paper):
    lumped = load_scenario("paper-winder")
    loop = st.sampled_loop(lumped, T_ANALYSIS)
    loops = dl.drive_loops(stiff_paper, T_ANALYSIS)
    b_lumped = st.critical_damping_constant(loop)
    b_in_phase = dl.critical_damping_constants(loops)["in_phase"]
    assert b_in_phase == pytest.approx(b_lumped, rel=0.01)
    m_lumped = st.margins(loop, 5000.0)
    m = dl.loop_margins(loops)["in_phase"]
    assert m["gain_margin_db"] == pytest.approx(m_lumped["gain_margin_db"], rel=0.01)
    assert m["gain_margin_frequency_hz"] == pytest.approx(
        m_lumped["gain_margin_frequency_hz"], rel=0.01
    )


def _knocked(scenario, damping_constant: float, end: float = 3500.6):
    """Pressed from the start (no ramp), B_L for the whole run, a small knock off the middle
    at 3500.05 s: the small-signal response of both loops."""
    return scenario.with_changes(
        {
            "time.start": 3500.0,
            "time.end": end,
            "time.analysis_window": [3500.0, end],
            "drive.force_set": 3000.0,
            "drive.damping_constant": damping_constant,
            "drive.peak_force": 1e6,
            "drive.continuous_force": 1e6,
            "drive.encoder_resolution": 1e-12,
            "schedule": [],
            "excitation": [
                {
                    "kind": "impulse",
                    "target": "contact_roll",
                    "impulse": 0.5,
                    "duration": 0.002,
                    "start": 3500.05,
                }
            ],
            "distributed.excitation_positions": [2.0],
        }
    )


def _growth(result) -> float:
    """RMS of the motor force's oscillation in the last tenth of the run over that in the
    tenth after the knock."""
    t, f = result.columns["t"], result.columns["f_mot"]
    span = t[-1] - 3500.06

    def rms(a, b):
        x = f[(t >= a) & (t < b)]
        return float(np.sqrt(np.mean((x - x.mean()) ** 2)))

    return rms(t[-1] - 0.1 * span, t[-1]) / rms(3500.06, 3500.06 + 0.1 * span)


def test_the_critical_damping_constant_from_the_eigenvalues_is_the_time_simulations_limit(paper):
    # Both ends together (independent drives): 3 % below it a knock dies out, 3 % above it
    # grows (no encoder quantisation, no force limit: the linear loop).
    loops = dl.drive_loops(_knocked(paper, 5000.0), 3500.0)
    b_crit = dl.critical_damping_constants(loops)["both"]
    below = simulate(_knocked(paper, 0.97 * b_crit))
    above = simulate(_knocked(paper, 1.03 * b_crit))
    assert _growth(below) < 0.5, _growth(below)
    assert _growth(above) > 2.0, _growth(above)


def _sine_amplitude(t, x, frequency):
    """Amplitude of the sine of ``frequency`` in ``x(t)`` (least squares with an offset)."""
    w = 2 * np.pi * frequency
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    return float(np.hypot(coef[0], coef[1]))


def test_the_linearised_loop_predicts_the_simulated_line_load_of_a_small_sine_within_2_percent(
    paper,
):
    # 100 N at 10 Hz, 2 m from the tending side, faded in over 6 s: the steady line load at
    # both ends and in the middle against closed_loop_frf (sampled controllers, ZOH, current
    # loop).
    scenario = _knocked(paper, 5000.0, end=3509.0).with_changes(
        {
            "excitation": [
                {
                    "kind": "sine",
                    "target": "contact_roll",
                    "amplitude": 100.0,
                    "frequency": 10.0,
                    "start": 3500.1,
                    "fade_in": 6.0,
                }
            ],
        }
    )
    result = simulate(scenario)
    # The summary's damping-loop margins of a distributed run: both loops'.
    loop = result.summary["damping_loop"]
    assert loop["gain_margin_db"] > 40.0 and loop["rocking_gain_margin_db"] > 40.0
    assert loop["critical_damping_constant"] > 1e6
    nodes = result.nodes
    t = np.asarray(nodes["t"])
    keep = t >= 3507.0
    cfg = scenario.to_core_config()
    h = dl.closed_loop_frf(cfg, 3500.0, [10.0], 0)
    width = np.diff(nodes["y"]).mean()
    # nodes.parquet's line load: the film spring's part k_i·δ_i over the node's width.
    spring = np.abs(h["gap"][0]) * h["node_stiffness"] / np.where(h["edge"], width / 2, width)
    for i in (0, len(spring) // 2, len(spring) - 1):
        simulated = _sine_amplitude(t[keep], np.asarray(nodes["line_load"])[keep, i], 10.0)
        assert simulated == pytest.approx(100.0 * spring[i], rel=0.02), i


def test_coupled_rocking_damping_damps_the_rocking_loop_of_paper_winder_rocking_more():
    # docs/distributed.md: independent (B_L/2 per end) vs coupled with 50 000 N·s/m rocking
    # damping; tools/distributed_rocking.py simulates the same pair (rocking RMS 289 vs
    # 122 µm). Linear: the peak of the rocking gap (half the end difference) per newton
    # of the sine at y = 2 m, 5 to 15 Hz.
    independent = load_scenario("paper-winder-rocking")
    coupled = independent.with_changes(
        {"distributed.drives": "coupled", "distributed.rocking_damping": 50000.0}
    )
    f = np.linspace(5.0, 15.0, 201)

    def rocking_peak(scenario):
        h = dl.closed_loop_frf(scenario, T_ANALYSIS, f, 0)["gap"]
        return float(np.max(np.abs(0.5 * (h[:, 0] - h[:, -1]))))

    assert rocking_peak(coupled) < 0.5 * rocking_peak(independent)
    for scenario in (independent, coupled):
        assert dl.drive_loops(scenario, T_ANALYSIS).spectral_radius() < 1.0


def test_analyse_stability_of_a_distributed_scenario_gives_the_in_phase_and_rocking_limits(
    tmp_path,
):
    import json

    from contactroll.cli import main

    out = tmp_path / "stability"
    assert main(["analyse", "stability", "paper-winder-rocking", "--out", str(out)]) == 0
    data = json.loads((out / "stability.json").read_text())
    crit = data["critical_damping_constants"]
    assert data["model"] == "distributed" and data["drives"] == "independent"
    assert 1e6 < crit["in_phase"] < 1e7 and 1e6 < crit["rocking"] < 1e7
    assert crit["both"] <= min(crit["in_phase"], crit["rocking"]) * (1 + 1e-6)
    assert set(data["margins_by_loop"]) == {"in_phase", "rocking"}
    assert (out / "stability.png").stat().st_size > 10_000


def test_analyse_transfer_off_the_middle_matches_the_linear_in_phase_and_rocking_responses(
    tmp_path,
):
    import json

    from contactroll.cli import main

    out = tmp_path / "transfer"
    assert main(["analyse", "transfer", "paper-winder-rocking", "--out", str(out)]) == 0
    data = json.loads((out / "transfer.json").read_text())
    assert not data["bouncing_during_sweep"]
    for name in ("f_nip", "rocking_line_load"):
        o = data["outputs"][name]
        assert o["coherent_fraction"] > 0.95, name
        assert o["max_deviation_db"] < 0.5 and o["max_deviation_deg"] < 3.0, name


def test_the_persistent_threshold_off_the_middle_is_the_faded_in_simulations_within_1_percent():
    # paper-winder-rocking's 10 Hz sine at y = 2 m alone (the knock left out), B_L = 5000:
    # the steady threshold min_i δ_i,static / |H_δi| against a faded-in time simulation of
    # the distributed model; below the 1000 N that lift an end in the shipped run.
    from contactroll.analysis.operating_range import _faded_case

    scenario = load_scenario("paper-winder-rocking")
    sine = scenario.to_si_dict()["excitation"][0]
    cfg = scenario.with_changes(
        {"excitation": [sine], "distributed.excitation_positions": [2.0]}
    ).to_core_config()
    check = _faded_case((cfg, 10.0, 5000.0))
    assert check["amplitude"] <= check["steady"] * 1.01
    assert abs(check["deviation"]) < 0.01, check
    assert 500.0 < check["steady"] < 1000.0


def test_tune_bounds_independent_drives_by_the_loop_that_turns_unstable_first(paper):
    # B_L damps both loops of independent drives: the admissible limit (gain margin ≥ 6 dB,
    # phase margin ≥ 45°) is the tighter loop's, here the rocking loop's phase margin.
    from contactroll.analysis.stability import phase_margin_limit
    from contactroll.analysis.tuning import admissible_damping_limit
    from contactroll.scenario import wound_radius

    cfg = paper.to_core_config()
    radius = wound_radius(cfg, T_ANALYSIS)
    limit = admissible_damping_limit(paper, [radius])
    loops = dl.drive_loops(paper, limit["rows"][0]["winding_time"])
    rocking = loops.loop("rocking")
    expected = min(phase_margin_limit(rocking, 45.0), 0.5 * st.critical_damping_constant(rocking))
    assert limit["limit"] == pytest.approx(expected, rel=1e-9)
    assert limit["limit"] < phase_margin_limit(loops.loop("in_phase"), 45.0)


def test_an_i_part_is_refused_by_the_distributed_loops_naming_the_field(paper):
    with pytest.raises(ValueError, match=r"drive\.integral_time: 0\.5 s.*allowed: 0"):
        dl.drive_loops(paper.with_changes({"drive.integral_time": 0.5}), T_ANALYSIS)


def test_a_line_open_in_the_static_equilibrium_has_no_persistent_threshold(paper):
    # Steel tubes of the paper winder's size bend open in the middle under 3000 N.
    from contactroll.analysis.operating_range import steady_threshold

    steel = stiff(paper, 0.01)
    with pytest.raises(ValueError, match="the line is open in the static equilibrium"):
        steady_threshold(steel, [10.0])


def test_with_stiff_rolls_the_vibration_reduction_is_the_lumped_one_within_1_percent(stiff_paper):
    from contactroll.analysis.reduction import vibration_reduction

    lumped = vibration_reduction(load_scenario("paper-winder"))
    beams = vibration_reduction(stiff_paper)
    for key in ("undamped_amplitude", "damped_amplitude", "ratio"):
        assert beams[key] == pytest.approx(lumped[key], rel=0.01), key


def test_the_margins_fast_loop_response_is_the_loop_transfer_on_both_drives_loops(paper):
    """The summary's margins sum the plant's modes although the other loop's poles at z = 0
    leave its eigenvectors ill-conditioned (cond ≈ 1e8): the sum stays within 1e-6."""
    loops = dl.drive_loops(paper, T_ANALYSIS)
    f = np.geomspace(0.01, 0.5 / loops.loop("in_phase").sample_time, 3000)
    for name in dl.LOOPS:
        loop = loops.loop(name)
        fast = st.loop_response(loop, 5000.0)
        ref = st.loop_transfer(loop, 5000.0, f)
        assert np.max(np.abs(fast(f) - ref) / np.abs(ref)) < 1e-6, name
        for one in (0.3, 8.4, 1234.5):
            assert abs(fast(one)[0] - st.loop_transfer(loop, 5000.0, one)[0]) < 1e-6 * abs(
                st.loop_transfer(loop, 5000.0, one)[0]
            ), name
