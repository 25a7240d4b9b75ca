"""Validation that teaches: every problem of a file at once, misspelt keys named with the key
they were probably meant to be, and warnings for entries outside the simulated span."""

import tomllib

import pytest

from contactroll import ScenarioError
from contactroll.scenario import Scenario
from contactroll.scenario_errors import MAX_ERRORS


@pytest.fixture
def base(small_toml):
    with open(small_toml, "rb") as fh:
        return tomllib.load(fh)


def errors_of(data) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data)
    err = info.value
    assert str(err).splitlines() == [f"{e.field}: {e.reason}" for e in err.errors]
    return str(err).splitlines()


def test_all_errors_of_a_file_are_reported_at_once(base):
    base["plant"]["contact_roll_mass"] = -5
    base["drive"]["force_set"] = "3 kg"
    base["time"]["sample_time"] = 1.0
    lines = errors_of(base)
    assert len(lines) == 3
    assert any(line.startswith("plant.contact_roll_mass: -5 is outside") for line in lines)
    assert any(line.startswith('drive.force_set: "3 kg" is not a force') for line in lines)
    assert any(line.startswith("time.sample_time: 1.0 is outside") for line in lines)


def test_problems_between_fields_are_reported_at_once_too(base):
    # A start before the empty core and a noise band above the controller's Nyquist
    # frequency are independent: both are named in one run of the validation.
    base["time"]["start"] = -5.0
    base["time"]["end"] = 1.0
    base["time"].pop("analysis_window", None)
    base["excitation"] = [
        {"kind": "noise", "target": "contact_roll", "amplitude": 10.0, "band": [1.0, 1e5]}
    ]
    lines = errors_of(base)
    assert len(lines) == 2
    assert lines[0].startswith("time.start: -5 s is before the empty core")
    assert lines[1].startswith("excitation[0].band[1]: 100000 Hz is above the controller Nyquist")


def test_a_single_error_is_still_one_line(base):
    base["plant"]["contact_roll_mass"] = -5
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(base)
    assert "\n" not in str(info.value)
    assert info.value.field == "plant.contact_roll_mass"
    assert info.value.errors == (info.value,)


def test_a_misspelt_key_names_itself_and_the_closest_valid_key(base):
    base["plant"]["contact_rol_mass"] = base["plant"].pop("contact_roll_mass")
    assert errors_of(base) == [
        "plant.contact_rol_mass: unknown key; did you mean contact_roll_mass?"
    ]


def test_a_misspelt_optional_key_is_named_too(base):
    base["drive"]["damping_constnt"] = base["drive"].pop("damping_constant")
    assert errors_of(base) == ["drive.damping_constnt: unknown key; did you mean damping_constant?"]


def test_misspellings_in_excitations_and_table_names(base):
    base["excitation"][0]["amplitud"] = base["excitation"][0].pop("amplitude")
    base["plnt"] = base.pop("plant")
    lines = errors_of(base)
    assert "excitation[0].amplitud: unknown key; did you mean amplitude?" in lines
    assert "plnt: unknown key; did you mean plant?" in lines
    assert len(lines) == 2


def test_an_unknown_key_unlike_any_lists_the_allowed_keys(base):
    base["plant"]["colour"] = "red"
    (line,) = errors_of(base)
    assert line.startswith("plant.colour: unknown key (allowed: mill_roll_mass, ")


def test_at_most_max_errors_are_listed(base):
    for i in range(MAX_ERRORS + 5):
        base["drive"][f"zz{i}"] = 1
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(base)
    err = info.value
    assert len(err.errors) == MAX_ERRORS
    assert err.omitted == 5
    assert str(err).splitlines()[-1] == "... and 5 more"


def test_excitation_and_schedule_outside_the_span_are_warnings(base):
    base["excitation"].append(
        {"kind": "step", "amplitude": 100.0, "start": 4000.0, "target": "contact_roll"}
    )
    base["excitation"].append({"kind": "impulse", "impulse": 1.0, "start": 10.0})
    base["schedule"].append({"time": 3600.0, "force_set": 100.0})
    base["schedule"].append({"time": 3000.0, "force_set": 100.0})
    s = Scenario.from_dict(base)
    w = s.warnings
    assert len(w) == 4
    assert w[0].startswith("excitation[1].start: 4000 s (500 s after time.start) is after the")
    assert w[1].startswith("excitation[2].start: it ends at 10.0001")
    assert w[2].startswith("schedule[1].time: 3600 s (100 s after time.start) is after")
    assert w[3].startswith("schedule[2].time: 3000 s is before")


def test_a_scenario_inside_its_span_has_no_warnings(small_scenario):
    assert small_scenario.warnings == []


def test_cli_lists_every_error_on_its_own_line_and_exits_2(tmp_path, small_toml, capsys):
    from contactroll.cli import main

    text = small_toml.read_text()
    text = text.replace('contact_roll_mass = "1.5 t"', 'contact_rol_mass = "1.5 t"')
    text = text.replace('force_set = "3 kN"', 'force_set = "3 kg"')
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    out = tmp_path / "out"
    assert main(["simulate", str(bad), "--out", str(out), "--no-report", "-q"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [
        f"error: {bad}: plant.contact_rol_mass: unknown key; did you mean contact_roll_mass?",
        f'error: {bad}: drive.force_set: "3 kg" is not a force (expected N); allowed range '
        "[0, inf) N",
    ]
    assert not out.exists()


def test_cli_prints_warnings_and_still_runs(tmp_path, small_toml, capsys):
    from contactroll.cli import main

    text = small_toml.read_text().replace("time = 3500.3", "time = 3600.0")
    f = tmp_path / "late.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--out", str(out), "--no-report", "-q"]) == 0
    err = capsys.readouterr().err
    assert f"warning: {f}: schedule[0].time: 3600 s (100 s after time.start) is after" in err
    assert (out / "summary.json").exists()
