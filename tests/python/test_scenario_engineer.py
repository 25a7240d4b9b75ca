"""A scenario in the winder engineer's terms: films beyond PET, a user's own stack test, line
load, the final diameter, and a run placed by its diameter."""

import copy
import json
import math
import tomllib

import pytest

from contactroll import ScenarioError
from contactroll.film import MATERIALS, material_law, nip_table
from contactroll.parameters import MATERIAL_NAMES
from contactroll.scenario import PYTHON_ONLY, Scenario


@pytest.fixture
def base(small_toml):
    with open(small_toml, "rb") as fh:
        data = tomllib.load(fh)
    data["nip"] = {"material": "PET"}
    return data


def errors_of(data) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data)
    return str(info.value).splitlines()


def core_accepts(s: Scenario) -> None:
    from contactroll import _core

    _core.Simulator(json.dumps(s.to_core_config(), allow_nan=False))


# -- films ---------------------------------------------------------------------------------


def test_the_material_table_has_the_films_of_real_lines():
    assert set(MATERIALS) >= {"BOPP", "PP", "PE", "PA", "PET", "PAPER"}
    assert tuple(MATERIALS) == MATERIAL_NAMES  # the parameter table offers exactly these
    for name, law in MATERIALS.items():
        assert law.k1 > 0 and law.k2 > 0 and law.depth > 0, name
        assert 0 < law.loss_factor < 1 and law.loss_reference_hz > 0, name
        assert 500 < law.density < 2000, name
        assert law.source, name


def test_pet_keeps_the_paper_winders_constants():
    pet = MATERIALS["PET"]
    assert (pet.k1, pet.k2, pet.loss_factor, pet.loss_reference_hz) == (2.0e3, 150.0, 0.04, 10.0)
    assert pet.depth == 0.0613122
    assert pet.density == 1390.0


@pytest.mark.parametrize("spelling", ["pet", "Pet", "PET"])
def test_material_names_are_read_in_any_case(base, spelling):
    base["nip"]["material"] = spelling
    s = Scenario.from_dict(base)
    assert s.nip.material == "PET"
    ref = Scenario.from_dict(dict(base, nip={"material": "PET"}))
    assert s.nip.stiffness == ref.nip.stiffness
    assert material_law("paper") is MATERIALS["PAPER"]


def test_an_unknown_material_names_the_known_ones(base):
    base["nip"]["material"] = "PVC"
    (line,) = errors_of(base)
    assert line.startswith('nip.material: "PVC" is not one of PET, BOPP, PP, PE, PA, PAPER')


def test_film_density_defaults_to_the_materials(base):
    del base["winding"]["film_density"]
    base["nip"]["material"] = "pe"
    assert Scenario.from_dict(base).winding.film_density == MATERIALS["PE"].density


def test_film_density_is_required_without_a_material(base):
    del base["winding"]["film_density"]
    base["nip"] = {"stack_k1": "2 kPa", "stack_k2": 150}
    (line,) = errors_of(base)
    assert line.startswith("winding.film_density: missing")


def test_a_users_own_stack_test_derives_the_nip_tables(base):
    own = copy.deepcopy(base)
    own["nip"] = {"stack_k1": "2 kPa", "stack_k2": 150, "loss_factor": 0.04}
    s = Scenario.from_dict(own)
    pet = Scenario.from_dict(base)
    assert s.nip.stiffness == pytest.approx(pet.nip.stiffness, rel=1e-12)
    assert s.nip.damping == pytest.approx(pet.nip.damping, rel=1e-12)
    stiffer = Scenario.from_dict(
        dict(own, nip={"stack_k1": "2 kPa", "stack_k2": 300, "loss_factor": 0.04})
    )
    assert all(a > b for a, b in zip(stiffer.nip.stiffness, s.nip.stiffness, strict=True))
    core_accepts(s)


def test_a_materials_constant_can_be_overridden(base):
    base["nip"] = {"material": "PE", "loss_factor": 0.2}
    s = Scenario.from_dict(base)
    pe = MATERIALS["PE"]
    assert s.nip.damping[0] == pytest.approx(
        0.2 * s.nip.stiffness[0] / (2 * math.pi * pe.loss_reference_hz)
    )


def test_half_a_stack_test_names_the_missing_constant(base):
    base["nip"] = {"stack_k1": "2 kPa"}
    (line,) = errors_of(base)
    assert line.startswith("nip.stack_k2: give both nip.stack_k1 and nip.stack_k2")


def test_every_film_simulates(base):
    for name in MATERIALS:
        core_accepts(Scenario.from_dict(dict(base, nip={"material": name.lower()})))


def test_the_core_config_leaves_out_keys_resolved_on_load(base):
    base["nip"] = {"material": "PE", "stack_k2": 90}
    cfg = Scenario.from_dict(base).to_core_config()
    for dotted in PYTHON_ONLY:
        section, _, key = dotted.partition(".")
        assert key not in cfg[section], dotted
    assert cfg["nip"]["stack_k2"] == 90.0  # provenance of the derived tables, kept


def test_the_result_echo_is_a_core_config(base):
    from contactroll import _core
    from contactroll.analysis.transfer import core_config_of
    from contactroll.simulate import simulate

    data = diameter_first(base)
    data["nip"] = {"stack_k1": "2 kPa", "stack_k2": 150}
    data["time"]["duration"] = "0.2 s"
    data["time"]["analysis_window"] = [0.0, 0.2]
    result = simulate(Scenario.from_dict(data))
    _core.Simulator(json.dumps(core_config_of(result), allow_nan=False))
    again = Scenario.from_dict(result.scenario)
    assert again.time.start == result.scenario["time"]["start"]


def test_nip_table_takes_a_name_in_any_case():
    a = nip_table("pa", [0.2, 0.4], width=6.0, contact_roll_radius=0.15, pressing_force=2000.0)
    b = nip_table("PA", [0.2, 0.4], width=6.0, contact_roll_radius=0.15, pressing_force=2000.0)
    assert a == b


# -- line load and final diameter -----------------------------------------------------------


def test_line_load_is_the_force_per_width(base):
    del base["drive"]["force_set"]
    base["drive"]["line_load"] = "300 N/m"
    s = Scenario.from_dict(base)
    assert s.drive.force_set == pytest.approx(300.0 * 10.0)
    assert s.nip.pressing_force == pytest.approx(3000.0)
    core_accepts(s)


def test_line_load_and_force_set_together_are_refused(base):
    base["drive"]["line_load"] = "300 N/m"
    (line,) = errors_of(base)
    assert line.startswith("drive.line_load: give drive.force_set (total, N) or drive.line_load")


def test_final_diameter_ends_the_derived_nip_table(base):
    base["winding"]["final_diameter"] = "1.2 m"
    s = Scenario.from_dict(base)
    assert s.nip.radius[-1] == pytest.approx(0.6)
    assert s.to_core_config()["winding"]["final_diameter"] == 1.2
    core_accepts(s)


def test_final_diameter_must_be_larger_than_the_core(base):
    base["winding"]["final_diameter"] = "0.2 m"
    (line,) = errors_of(base)
    assert line.startswith("winding.final_diameter: 0.2 m is not larger than the core diameter")


def test_a_run_beyond_the_final_diameter_is_a_warning(base):
    base["winding"]["final_diameter"] = "0.5 m"  # reached before 3500 s at 23 um, 500 m/min
    w = Scenario.from_dict(base).warnings
    assert len(w) == 1 and w[0].startswith("time.end: at 3500.5 s the wound roll is D = ")
    assert "beyond winding.final_diameter = 0.5 m" in w[0]


def test_analyses_over_the_winding_stop_at_the_final_diameter(base):
    from contactroll.analysis.jobs import modal
    from contactroll.analysis.tuning import admissible_damping_limit

    base["winding"]["final_diameter"] = "1.2 m"
    s = Scenario.from_dict(base)
    assert max(admissible_damping_limit(s)["rows"], key=lambda r: r["diameter"])[
        "diameter"
    ] == pytest.approx(1.2)
    assert modal(s, points=6).numbers["diameter_m"][-1] == pytest.approx(1.2)


# -- diameter first -------------------------------------------------------------------------


def growth(data) -> float:
    return 23e-6 * (500 / 60) / math.pi


def diameter_first(base, d0="0.6 m"):
    data = copy.deepcopy(base)
    data["time"] = {
        "start_diameter": d0,
        "duration": "0.5 s",
        "sample_time": "125 us",
        "analysis_window": [0.1, "0.5 s"],
    }
    data["excitation"][0]["start"] = "0.1 s"
    data["schedule"][0]["time"] = 0.3
    return data


def test_diameter_first_places_the_run_on_the_winding_clock(base):
    s = Scenario.from_dict(diameter_first(base))
    t0 = (0.3**2 - 0.15**2) / growth(base)
    assert s.time.start == pytest.approx(t0)
    assert s.time.end == pytest.approx(t0 + 0.5)
    assert s.analysis_window == pytest.approx((t0 + 0.1, t0 + 0.5))
    assert s.excitation[0].start == pytest.approx(t0 + 0.1)
    assert s.schedule[0].time == pytest.approx(t0 + 0.3)
    assert s.warnings == []
    core_accepts(s)


def test_one_value_moves_a_diameter_first_scenario(base):
    a = Scenario.from_dict(diameter_first(base, "0.6 m"))
    b = Scenario.from_dict(diameter_first(base, "0.9 m"))
    shift = b.time.start - a.time.start
    assert shift == pytest.approx((0.45**2 - 0.3**2) / growth(base))
    assert b.excitation[0].start - a.excitation[0].start == pytest.approx(shift)
    assert b.schedule[0].time - a.schedule[0].time == pytest.approx(shift)
    assert b.time.end - b.time.start == pytest.approx(0.5)


def test_diameter_first_validates_again_unchanged(base):
    s = Scenario.from_dict(diameter_first(base))
    again = s.with_changes({"drive.damping_constant": 6000.0})
    assert again.time.start == s.time.start and again.excitation[0].start == s.excitation[0].start


def test_duration_without_start_diameter_counts_from_time_start(base):
    del base["time"]["end"]
    base["time"]["duration"] = "0.5 s"
    assert Scenario.from_dict(base).time.end == pytest.approx(3500.5)


def test_diameter_first_refuses_absolute_times(base):
    data = diameter_first(base)
    data["time"]["start"] = 3500.0
    (line,) = errors_of(data)
    assert line.startswith("time.start: give time.start_diameter and time.duration, not time.start")


def test_diameter_first_needs_a_duration(base):
    data = diameter_first(base)
    del data["time"]["duration"]
    (line,) = errors_of(data)
    assert line == "time.duration: missing (required with time.start_diameter, in s)"


def test_a_start_diameter_inside_the_core_is_refused(base):
    (line,) = errors_of(diameter_first(base, "0.2 m"))
    assert line.startswith('time.start_diameter: "0.2 m" is smaller than the core diameter 0.3 m')


def test_diameter_first_agrees_with_the_analyses_winding_clock(base):
    from contactroll.analysis.modal import diameter_at_time, time_at_diameter

    s = Scenario.from_dict(diameter_first(base, "0.6 m"))
    assert float(time_at_diameter(s, 0.6)) == pytest.approx(s.time.start, rel=1e-12)
    assert float(diameter_at_time(s, s.time.start)) == pytest.approx(0.6, rel=1e-12)


def test_diameter_first_shifts_record_windows_and_every_excitation(base):
    data = diameter_first(base)
    data["record"]["windows"] = [[0.1, "0.2 s"]]
    data["excitation"].append({"kind": "impulse", "impulse": "5 N*s", "start": "0.2 s"})
    data["excitation"].append({"kind": "step", "amplitude": 10.0, "stop": 0.4})
    s = Scenario.from_dict(data)
    t0 = s.time.start
    assert s.record.windows == [pytest.approx((t0 + 0.1, t0 + 0.2))]
    assert s.excitation[1].start == pytest.approx(t0 + 0.2)
    assert s.excitation[2].start == pytest.approx(t0)  # no start: the start of the run
    assert s.excitation[2].stop == pytest.approx(t0 + 0.4)


def test_with_changes_moves_a_loaded_scenario_by_its_diameter(base):
    """The API moves a loaded (absolute-time) scenario by one value, as the file does: every
    time keeps its offset from the start."""
    a = Scenario.from_dict(diameter_first(base, "0.6 m"))
    b = a.with_changes({"time.start_diameter": "0.9 m"})
    direct = Scenario.from_dict(diameter_first(base, "0.9 m"))
    assert b.time.start == pytest.approx(direct.time.start, rel=1e-12)
    assert b.time.end == pytest.approx(direct.time.end, rel=1e-12)
    assert b.analysis_window == pytest.approx(direct.analysis_window, rel=1e-12)
    assert b.excitation[0].start == pytest.approx(direct.excitation[0].start, rel=1e-12)
    assert b.schedule[0].time == pytest.approx(direct.schedule[0].time, rel=1e-12)
    # a time-based scenario moves the same way (its times count from its own start)
    timed = Scenario.from_dict(base)
    moved = timed.with_changes({"time.start_diameter": "0.9 m"})
    assert moved.time.start == pytest.approx(direct.time.start, rel=1e-12)
    assert moved.time.end - moved.time.start == pytest.approx(timed.time.end - timed.time.start)
    assert moved.excitation[0].start - moved.time.start == pytest.approx(
        timed.excitation[0].start - timed.time.start
    )


def test_with_changes_of_the_duration_keeps_the_start(base):
    s = Scenario.from_dict(diameter_first(base, "0.6 m"))
    longer = s.with_changes({"time.duration": "2 s"})
    assert longer.time.start == s.time.start
    assert longer.time.end == pytest.approx(s.time.start + 2.0)
    both = s.with_changes({"time.start_diameter": "0.9 m", "time.duration": "2 s"})
    assert both.time.end - both.time.start == pytest.approx(2.0)


def test_with_changes_of_the_start_diameter_follows_a_changed_speed(base):
    s = Scenario.from_dict(base)
    fast = s.with_changes({"time.start_diameter": "0.6 m", "winding.speed": "1000 mpm"})
    slow = s.with_changes({"time.start_diameter": "0.6 m"})
    assert fast.time.start == pytest.approx(slow.time.start * base_speed(base) / (1000 / 60))


def base_speed(base) -> float:
    from contactroll.units import to_si

    return to_si(base["winding"]["speed"], "m/s")
