"""Build once, run many: a study's case patched into the base core config is exactly the
config of the changed scenario compiled the full way, fields with derived consequences go
the full way by themselves, and the patched path gives the same table as the full path."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from contactroll.scenario import ScenarioError
from contactroll.study import load_study, run_study
from contactroll.study.cases import study_cases
from contactroll.study.patch import plan_cases

DATA = Path(__file__).resolve().parent / "data"
ROOT = Path(__file__).resolve().parents[2]

#: Every kind of field the shipped studies and the benchmark vary (an excitation's amplitude
#: and frequency, B_L), and more of the drive, plant, winding and schedule.
SMALL = """
[[parameter]]
name = "excitation[0].amplitude"
values = ["500 N", "2 kN"]
[[parameter]]
name = "excitation[0].frequency"
from = "6 Hz"
to = "16 Hz"
steps = 2
[[parameter]]
name = "drive.damping_constant"
values = ["2000 N*s/m", "2e5 N*s/m"]
[[parameter]]
name = "drive.force_set"
values = ["2 kN", "4 kN"]
[[parameter]]
name = "plant.slider_mass"
values = ["100 kg", "200 kg"]
[[parameter]]
name = "winding.speed"
values = ["300 m/min", "600 m/min"]
[[parameter]]
name = "schedule[0].damping_constant"
values = ["8000 N*s/m", "12000 N*s/m"]
"""

SAMPLED = """
[sampling]
kind = "latin_hypercube"
samples = 12
seed = 4
[[parameter]]
name = "excitation[0].amplitude"
from = "100 N"
to = "5 kN"
[[parameter]]
name = "drive.damping_constant"
from = "1000 N*s/m"
to = "1e5 N*s/m"
[[parameter]]
name = "plant.contact_roll_mass"
from = "1 t"
to = "2 t"
"""


def _study(tmp_path: Path, body: str, scenario: Path | str = DATA / "small-winder.toml") -> Path:
    path = tmp_path / "s.toml"
    path.write_text(f'scenario = "{scenario}"\n' + body)
    return path


def _material_winder(tmp_path: Path) -> Path:
    """The small winder with its nip tables derived from a film (nip.material)."""
    text = (DATA / "small-winder.toml").read_text()
    start, end = text.index("[nip]"), text.index("[plant]")
    path = tmp_path / "material-winder.toml"
    path.write_text(text[:start] + '[nip]\nmaterial = "PET"\n\n' + text[end:])
    return path


@pytest.mark.parametrize(
    "study",
    [ROOT / "studies" / "bouncing-boundary.toml", "small-grid", "small-sampled"],
)
def test_a_patched_case_is_exactly_the_changed_scenario_compiled(tmp_path, study):
    if study == "small-grid":
        study = _study(tmp_path, SMALL)
    elif study == "small-sampled":
        study = _study(tmp_path, SAMPLED)
    spec = load_study(study)
    plan = plan_cases(spec.scenario, spec.parameters)  # (the margins need the full way)
    assert set(plan.fields) == {p.name for p in spec.parameters}  # every field is patched
    for changes in study_cases(spec):
        config, echo = plan.case(changes)
        full = spec.scenario.with_changes(changes)
        assert json.dumps(config, allow_nan=False) == json.dumps(
            full.to_core_config(), allow_nan=False
        )
        assert echo == full.to_si_dict()


def test_fields_with_derived_consequences_go_the_full_way(tmp_path):
    """On a winder whose nip tables are derived from its film, the pressing force, width and
    contact-roll radius change those tables; a start diameter moves every time; a value the
    scenario refuses, or fields of one table that clash at a corner, are not patched."""
    body = """
[[parameter]]
name = "nip.pressing_force"
values = ["2 kN", "4 kN"]
[[parameter]]
name = "winding.width"
values = ["8 m", "10 m"]
[[parameter]]
name = "plant.contact_roll_radius"
values = ["150 mm", "250 mm"]
[[parameter]]
name = "time.start_diameter"
values = ["0.6 m", "0.7 m"]
[[parameter]]
name = "plant.slider_mass"
values = ["150 kg", "-3 kg"]
[[parameter]]
name = "excitation[0].start"
values = [3500.1, 3500.3]
[[parameter]]
name = "excitation[0].stop"
values = [3500.2, 3500.4]
[[parameter]]
name = "drive.damping_constant"
values = ["2000 N*s/m", "2e5 N*s/m"]
"""
    spec = load_study(_study(tmp_path, body, _material_winder(tmp_path)))
    plan = plan_cases(spec.scenario, spec.parameters, spec.metrics)
    assert list(plan.fields) == ["drive.damping_constant"]
    # The tables really move with the pressing force (the full way is needed).
    a = spec.scenario.with_changes({"nip.pressing_force": 2e3}).to_core_config()
    assert a["nip"]["stiffness"] != spec.scenario.to_core_config()["nip"]["stiffness"]


def test_a_study_needing_the_cases_scenario_is_not_patched(tmp_path):
    spec = load_study(_study(tmp_path, SMALL))
    assert not plan_cases(spec.scenario, spec.parameters, ("margins",)).fields
    assert not plan_cases(spec.scenario, spec.parameters, ("bouncing",), keep_results=True).fields


def test_a_patched_value_outside_its_range_is_refused_naming_it(tmp_path):
    spec = load_study(_study(tmp_path, SAMPLED))
    plan = plan_cases(spec.scenario, spec.parameters, spec.metrics)
    with pytest.raises(ScenarioError, match=r"plant\.contact_roll_mass.*-5.*allowed range"):
        plan.case({"plant.contact_roll_mass": -5.0})


def test_the_patched_path_gives_the_same_table_as_the_full_path(tmp_path):
    metrics = [
        "bouncing",
        "bouncing_fraction",
        "largest_gap",
        "nip_force_variation",
        "amplitudes",
        "dominant_frequencies",
    ]
    body = f"metrics = {json.dumps(metrics)}\n" + SMALL.split('[[parameter]]\nname = "drive.f')[0]
    spec = load_study(_study(tmp_path, body))
    assert set(plan_cases(spec.scenario, spec.parameters, spec.metrics).fields) == {
        p.name for p in spec.parameters
    }
    run_study(spec, tmp_path / "patched", workers=1, progress=False)
    run_study(spec, tmp_path / "full", workers=1, progress=False, patch=False)
    tables = [
        pd.read_parquet(tmp_path / f / "study.parquet").drop(columns=["wall_time_s"])
        for f in ("patched", "full")
    ]
    assert len(tables[0]) == 8 and (tables[0]["status"] == "ok").all()
    assert tables[0]["bouncing"].any() or tables[0]["nip_force_variation_n"].gt(0).all()
    pd.testing.assert_frame_equal(*tables)


def test_the_core_refuses_a_config_as_a_value_in_its_place_naming_the_field(tmp_path):
    """The core checks every config it is handed in full (a patched one too): a refused
    case is its error naming the field, the other cases of the call still run."""
    from contactroll import _core

    config = load_study(_study(tmp_path, SMALL)).scenario.to_core_config()
    bad = json.loads(json.dumps(config))
    bad["drive"]["force_ripple"] = 1.5
    out = _core.run_measured([json.dumps(bad), json.dumps(config)], ["f_nip"], ["x_cw"])
    assert isinstance(out[0], ValueError) and "drive.force_ripple" in str(out[0])
    assert out[1]["peaks"]["f_nip"] > 0 and list(out[1]["columns"]) == ["x_cw"]


def test_the_cores_peaks_are_the_summarys_bit_for_bit(tmp_path):
    """``run_measured``'s peaks are ``summary.json``'s ``peak_dynamic``, max |x − mean| over
    the analysis window with numpy's mean, to the last bit (the same number either way)."""
    import numpy as np

    from contactroll import _core
    from contactroll.analysis.spectrum import window_slice

    config = load_study(_study(tmp_path, SMALL)).scenario.to_core_config()
    text = json.dumps(config)
    names = ["f_nip", "x_w", "x_cw", "delta"]
    (measured,) = _core.run_measured([text], names, [])
    columns = _core.Simulator(text).run()["columns"]
    window = window_slice(columns["t"], *config["time"]["analysis_window"])
    for name in names:
        x = np.asarray(columns[name])[window]
        assert x.size > 1000
        assert measured["peaks"][name] == float(np.max(np.abs(x - np.mean(x)))), name


def test_consecutive_cases_do_not_fault_their_recording_in_afresh():
    """A case's recording (7 MB for 4 s) freed and faulted in again by the next case cost a
    quarter of its CPU time; the core keeps the freed memory for the next case (a fresh
    process: nothing else has tuned its allocator)."""
    import subprocess
    import sys

    code = """
import json, resource
from contactroll import _core, load_scenario
s = load_scenario("paper-winder")
cfg = s.to_core_config()
cfg["time"].update(end=3504.0, analysis_window=[3500.0, 3504.0])
text = json.dumps(cfg)
_core.run_measured([text], [], [])
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
_core.run_measured([text] * 8, ["f_nip"], [])
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 8)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert float(out.stdout) < 100  # a 4 s recording is ~1700 pages
