"""The Python API mirrors the CLI: shipped names load, every analysis takes a Scenario and a
Result alike, parameters change with pint quantities, the DataFrame knows its units."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import contactroll
from contactroll import analysis
from contactroll.scenario import ScenarioError, json_safe

# The analyses of recorded arrays (spectra): not documented as taking a scenario.
ON_ARRAYS = {"amplitude_spectrum", "welch_psd", "dominant_peaks"}
# The analyses of a recording: a Result, not a Scenario (which has nothing recorded).
ON_RECORDINGS = {"estimate_frf"}

T = 3500.2  # s, inside the small winder's span
# Cheap arguments for each analysis of a scenario (the first argument is the scenario).
CALLS = {
    "crossings": lambda s: analysis.crossings(s, np.array([0.5, 0.8, 1.1]), harmonics=(1,)),
    "modal_over_winding": lambda s: analysis.modal_over_winding(s, np.array([0.5, 0.9])),
    "modes_at": lambda s: analysis.modes_at(s, T),
    "revolution_frequency": lambda s: analysis.revolution_frequency(s, T),
    "damping_grid": lambda s: analysis.damping_grid(s),
    "frequency_grid": lambda s: analysis.frequency_grid(s, coarse=2),
    "film_stack_range": lambda s: analysis.film_stack_range(
        s, [8.0], [0.5], revolutions=1.0, rel_tol=0.3, workers=1
    ),
    "max_amplitude_without_bouncing": lambda s: analysis.max_amplitude_without_bouncing(
        s, rel_tol=0.3
    ),
    "min_damping_for_contact": lambda s: analysis.min_damping_for_contact(s, rel_tol=0.3),
    "operating_range_map": lambda s: analysis.operating_range_map(
        s, [10.0], [5000.0], rel_tol=0.3, workers=1
    ),
    "steady_threshold": lambda s: analysis.steady_threshold(s, [8.0, 10.0]),
    "damping_for_reduction": lambda s: analysis.damping_for_reduction(s, 1.5, rel_tol=0.1),
    "vibration_reduction": lambda s: analysis.vibration_reduction(s),
    "critical_damping_constant": lambda s: analysis.critical_damping_constant(s, points=40),
    "critical_damping_constant_table": lambda s: analysis.critical_damping_constant_table(
        s, T, sample_times=(125e-6,), delays=(1,), bandwidths=(1000.0,)
    ),
    "margins": lambda s: analysis.margins(s, points=500),
    "sampled_loop": lambda s: analysis.sampled_loop(s, T),
    "linear_frf": lambda s: analysis.linear_frf(s, T, np.array([5.0, 10.0])),
    "recommend_damping_constant": lambda s: analysis.recommend_damping_constant(
        s, diameters=[0.8], candidates=2, rel_tol=0.3, workers=1
    ),
}


def _plain(x):
    """A result as comparable plain data (dataclasses and arrays flattened)."""
    if dataclasses.is_dataclass(x):
        x = dataclasses.asdict(x)
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items() if k != "wall_time_s"}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return json_safe(np.asarray(x).tolist() if isinstance(x, np.ndarray) else x)


@pytest.fixture(scope="module")
def scenario_and_result():
    from pathlib import Path

    s = contactroll.load_scenario(Path(__file__).parent / "data" / "small-winder.toml")
    return s, contactroll.simulate(s)


def test_every_public_analysis_is_classified():
    """A new analysis must say here whether it takes a scenario, a recording or arrays."""
    assert set(analysis.__all__) == set(CALLS) | ON_ARRAYS | ON_RECORDINGS


@pytest.mark.parametrize("name", sorted(CALLS))
def test_every_analysis_of_a_scenario_takes_a_result_alike(name, scenario_and_result):
    scenario, result = scenario_and_result
    from_scenario = CALLS[name](scenario)
    from_result = CALLS[name](result)
    from_core_config = CALLS[name](scenario.to_core_config())
    assert _plain(from_result) == _plain(from_scenario)
    assert _plain(from_core_config) == _plain(from_scenario)


def test_estimate_frf_takes_a_result_and_explains_a_scenario(scenario_and_result):
    scenario, result = scenario_and_result
    est = analysis.estimate_frf(result, "f_exc", "x_cw")
    assert est.frequency.size == est.h1.size > 0
    with pytest.raises(TypeError, match="simulate"):
        analysis.estimate_frf(scenario)


def test_stability_functions_take_a_scenario_without_a_loop(scenario_and_result):
    """The friction point: critical_damping_constant(scenario) raised AttributeError and
    sampled_loop(scenario, t) a JSON TypeError."""
    from contactroll.analysis import stability

    scenario, _ = scenario_and_result
    loop = stability.sampled_loop(scenario, T)
    assert stability.critical_damping_constant(scenario, t=T) == pytest.approx(
        stability.critical_damping_constant(loop)
    )
    m = stability.margins(scenario, t=T)
    assert m["damping_constant"] == 5000.0  # the scenario's B_L in force at T
    assert m == stability.margins(loop, 5000.0)


def test_load_scenario_accepts_a_shipped_name_as_the_cli_does():
    s = contactroll.load_scenario("paper-winder")
    assert s.name == "paper-winder"
    with pytest.raises(ScenarioError, match="no shipped scenario of that name.*paper-winder"):
        contactroll.load_scenario("paper-windr")


def test_with_changes_takes_pint_quantities_of_the_callers_registry(small_scenario):
    import pint

    u = pint.UnitRegistry()
    s = small_scenario.with_changes(
        {
            "drive.damping_constant": 6 * u("kN*s/m"),
            "winding.speed": u.Quantity(400, "m/min"),
            "nip.radius": np.array([150.0, 500.0, 1000.0]) * u.mm,
        }
    )
    assert s.drive.damping_constant == pytest.approx(6000.0)
    assert s.winding.speed == pytest.approx(400 / 60)
    assert s.nip.radius == pytest.approx([0.15, 0.5, 1.0])
    with pytest.raises(ScenarioError, match="drive.damping_constant.*not a damping constant"):
        small_scenario.with_changes({"drive.damping_constant": 6 * u.kg})


def test_mpm_is_metres_per_minute_as_the_paper_writes_it(small_scenario):
    s = small_scenario.with_changes({"winding.speed": "500 mpm"})
    assert s.winding.speed == pytest.approx(500 / 60)


def test_the_dataframe_carries_the_unit_of_every_column(scenario_and_result):
    from contactroll.signals import SIGNALS

    _, result = scenario_and_result
    df = result.to_pandas()
    assert set(df.attrs["units"]) == set(df.columns)
    assert df.attrs["units"]["x_cw"] == "m" and df.attrs["units"]["f_nip"] == "N"
    assert all(df.attrs["units"][c] == SIGNALS[c].unit for c in df.columns)
    assert df.attrs["descriptions"]["delta"] == SIGNALS["delta"].description
