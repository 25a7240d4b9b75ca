"""Scenario validation: SI values, defaults, cross-field checks and one-line errors."""

import copy
import json
import math
import tomllib

import pytest

from contactroll import ScenarioError, load_scenario
from contactroll.scenario import JSON_INF, Scenario


@pytest.fixture
def base(small_toml):
    with open(small_toml, "rb") as fh:
        return tomllib.load(fh)


def error_of(data) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data)
    err = info.value
    assert "\n" not in str(err)
    assert str(err).startswith(f"{err.field}: ")
    return err


def test_unit_strings_load_as_si(small_scenario):
    s = small_scenario
    assert s.name == "small-winder"  # the file stem
    assert s.winding.speed == pytest.approx(500 / 60)
    assert s.winding.film_thickness == pytest.approx(23e-6)
    assert s.plant.mill_roll_mass == 3000.0
    assert s.drive.force_set == 3000.0
    assert s.time.sample_time == 125e-6
    assert s.schedule[0].damping_constant == 10000.0


def test_core_config_is_json_with_defaults_filled_and_inf_as_1e300(small_scenario):
    cfg = small_scenario.to_core_config()
    json.dumps(cfg, allow_nan=False)  # JSON has no inf or NaN
    assert cfg["drive"]["force_ramp"] == JSON_INF
    assert cfg["drive"]["continuous_force"] == JSON_INF
    assert cfg["excitation"][0]["stop"] == JSON_INF
    assert cfg["drive"]["current_loop_bandwidth"] == 1000.0
    assert cfg["initial"] == {"equilibrium": True}
    assert cfg["record"] == {"every": 2, "windows": []}
    assert cfg["time"]["analysis_window"] == [3500.1, 3500.5]
    assert cfg["schedule"] == [{"time": 3500.3, "damping_constant": 10000.0}]
    assert set(cfg) == {
        "name",
        "description",
        "model",
        "time",
        "record",
        "winding",
        "nip",
        "plant",
        "drive",
        "initial",
        "excitation",
        "schedule",
    }


def test_analysis_window_defaults_to_the_whole_span(base):
    del base["time"]["analysis_window"]
    s = Scenario.from_dict(base)
    assert s.to_core_config()["time"]["analysis_window"] == [3500.0, 3500.5]


def test_with_changes_replaces_and_revalidates(small_scenario):
    s = small_scenario.with_changes(
        {"drive.damping_constant": "2.5 kN*s/m", "excitation[0].amplitude": "6 kN"}
    )
    assert s.drive.damping_constant == 2500.0
    assert s.excitation[0].amplitude == 6000.0
    assert small_scenario.drive.damping_constant == 5000.0  # the original is unchanged
    with pytest.raises(ScenarioError, match="drive.damping_constant"):
        small_scenario.with_changes({"drive.damping_constant": -1})
    with pytest.raises(ScenarioError, match="no such parameter"):
        small_scenario.with_changes({"drive.dampnig_constant": 1})


@pytest.mark.parametrize(
    ("mutate", "field", "words"),
    [
        (
            lambda d: d["drive"].update(force_set="3 kg"),
            "drive.force_set",
            '"3 kg" is not a force (expected N)',
        ),
        (
            lambda d: d["plant"].update(contact_roll_mass=-5),
            "plant.contact_roll_mass",
            "-5 is outside the allowed range (0, inf) kg",
        ),
        (
            lambda d: d["plant"].update(frame_mass=0),
            "plant.frame_mass",
            "outside the allowed range (0, inf) kg",
        ),
        (lambda d: d["plant"].update(slider_mass=math.nan), "plant.slider_mass", "is not a number"),
        (lambda d: d["plant"].update(slider_mass="nan kg"), "plant.slider_mass", "is not a number"),
        (lambda d: d["plant"].pop("frame_mass"), "plant.frame_mass", "missing (required in kg"),
        (lambda d: d["plant"].update(colour="red"), "plant.colour", "unknown key (allowed:"),
        (lambda d: d.update(extra=1), "extra", "unknown key"),
        (
            lambda d: d["time"].update(end=3500.005, sample_time=0.009),
            "time.sample_time",
            "is not smaller than the simulated span",
        ),
        (lambda d: d["time"].update(end=3400.0), "time.end", "is not after time.start"),
        (
            lambda d: d["time"].update(analysis_window=[3400, 3500.2]),
            "time.analysis_window",
            "is not inside [time.start, time.end]",
        ),
        (
            lambda d: d["record"].update(windows=[[3500.1, 3600]]),
            "record.windows[0]",
            "is not inside",
        ),
        (
            lambda d: d["nip"].update(radius=[0.15, 0.1, 1.0]),
            "nip.radius[1]",
            "strictly increasing",
        ),
        (lambda d: d["nip"].update(damping=[1.0, 2.0]), "nip.damping", "equal lengths"),
        (
            lambda d: d["excitation"][0].update(amplitude="1 mm"),
            "excitation[0].amplitude",
            "is not a force (expected N) for target contact_roll",
        ),
        (
            lambda d: d["excitation"][0].update(target="surface"),
            "excitation[0].amplitude",
            "is not a length (expected m) for target surface",
        ),
        (
            lambda d: d["excitation"][0].update(kind="wobble"),
            "excitation[0].kind",
            '"wobble" is not one of sine',
        ),
        (lambda d: d["excitation"][0].pop("frequency"), "excitation[0].frequency", "missing"),
        (
            lambda d: d["excitation"][0].update(duty=0.3),
            "excitation[0].duty",
            "unknown key for kind sine",
        ),
        (
            lambda d: d["excitation"].append(
                {"kind": "sweep", "amplitude": 1, "f_start": 1, "f_stop": 20}
            ),
            "excitation[1].stop",
            "a sweep needs a finite stop",
        ),
        (
            lambda d: d["excitation"].append(
                {"kind": "runout", "target": "frame", "amplitude": "1 mm"}
            ),
            "excitation[1].target",
            '"frame" is not one of surface',
        ),
        (lambda d: d["drive"].update(count=3), "drive.count", "outside the allowed range [1, 2]"),
        (
            lambda d: d["drive"].update(damping_constant="inf"),
            "drive.damping_constant",
            "outside the allowed range [0, inf)",
        ),
        (
            lambda d: d["drive"].update(damping_enabled="yes"),
            "drive.damping_enabled",
            "is not true or false",
        ),
        (lambda d: d.update(time=5), "time", "is not a table"),
        (lambda d: d["schedule"].append({"time": 1.0}), "schedule[1]", "changes nothing"),
    ],
)
def test_bad_input_is_one_line_naming_field_value_and_range(base, mutate, field, words):
    data = copy.deepcopy(base)
    mutate(data)
    err = error_of(data)
    assert err.field == field
    assert words in str(err)


def test_inf_is_allowed_where_the_range_includes_it(base):
    base["drive"]["peak_force"] = "inf"
    assert Scenario.from_dict(base).drive.peak_force == math.inf


def test_surface_excitations_take_metres(base):
    base["excitation"] = [
        {"kind": "film_stack", "height": "0.2 mm", "arc_length": "5 cm", "start": 3500.2},
        {"kind": "runout", "amplitude": "20 um", "harmonic": 2},
        {"kind": "impulse", "target": "slider", "impulse": "50 N*s"},
        {
            "kind": "multisine",
            "target": "frame",
            "frequencies": [8.5, "13.5 Hz"],
            "amplitudes": ["1 kN", 500],
        },
        {
            "kind": "noise",
            "target": "mill_roll",
            "amplitude": "100 N",
            "band": [1, "50 Hz"],
            "seed": 7,
        },
    ]
    s = Scenario.from_dict(base)
    cfg = s.to_core_config()["excitation"]
    assert cfg[0] == {
        "kind": "film_stack",
        "target": "surface",
        "start": 3500.2,
        "stop": JSON_INF,
        "height": 2e-4,
        "arc_length": 0.05,
    }
    assert cfg[1]["amplitude"] == pytest.approx(20e-6) and cfg[1]["harmonic"] == 2
    assert cfg[2]["duration"] == 125e-6 and "stop" not in cfg[2]  # default: one sample
    assert cfg[3]["amplitudes"] == [1000.0, 500.0] and cfg[3]["phases"] == [0.0, 0.0]
    assert cfg[4]["band"] == [1.0, 50.0]


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.toml")


def test_toml_syntax_error_names_the_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[time]\nend = 1.0\nstart = = 2\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(p)
    assert "TOML syntax error" in str(info.value) and "line 3" in str(info.value)
    assert "\n" not in str(info.value)


def test_a_recording_that_would_not_fit_in_memory_is_refused(base):
    """A two-hour winding recorded at every 8 kHz sample is 9 GB: refused at load time, with
    the decimation that would fit; decimated or windowed it loads."""
    d = copy.deepcopy(base)
    d["time"].update(start=0.0, end=7200.0, sample_time=125e-6)
    d["time"].pop("analysis_window", None)
    d["record"] = {"every": 1}
    err = error_of(d)
    assert str(err).startswith("record.every: 1 records 5.76e+07 rows")
    assert "record every >= 3 samples" in str(err)
    d["record"] = {"every": 800}
    Scenario.from_dict(d)
    d["record"] = {"every": 1, "windows": [[3500.0, 3504.0]]}
    Scenario.from_dict(d)


def test_force_ripple_of_one_is_refused_naming_the_field(base):
    # One range, from the parameter table, for Python and the core: [0, 1).
    base["drive"]["force_ripple"] = 1.0
    err = error_of(base)
    assert err.field == "drive.force_ripple"
    assert "[0, 1)" in str(err)


@pytest.mark.parametrize("section", ["winding", "plant", "drive"])
def test_every_closed_end_python_accepts_the_core_accepts(base, section):
    # A value at a closed end of a table range passes Python; the core must take it too.
    from contactroll.parameters import section_parameters
    from contactroll.simulate import compile_scenario

    for p in section_parameters(section):
        if p.kind != "float" or p.range is None:
            continue
        ends = [
            v
            for v, is_closed in (
                (p.range.min, p.range.min_closed),
                (p.range.max, p.range.max_closed),
            )
            if is_closed and math.isfinite(v)
        ]
        for v in ends:
            data = copy.deepcopy(base)
            data.setdefault(section, {})[p.key] = v
            if p.name == "drive.line_load":  # the alternative to force_set, never both
                data["drive"].pop("force_set", None)
            if section == "drive" and p.kinds:  # a field of some drive types: one of them
                data["drive"]["type"] = p.kinds[0]
            if p.name == "drive.stroke_position":  # within the stroke
                data["drive"]["stroke"] = max(v, 0.1)
            compile_scenario(Scenario.from_dict(data))  # raises ScenarioError if refused


def test_unbalance_sits_on_the_wound_roll_by_default_and_takes_kg_m(base):
    base["excitation"] = [
        {"kind": "unbalance", "unbalance": "20 g*m"},
        {"kind": "unbalance", "target": "contact_roll", "unbalance": 0.01, "phase": "90 deg"},
    ]
    wound, contact = Scenario.from_dict(base).to_core_config()["excitation"]
    assert (wound["target"], wound["unbalance"], wound["phase"]) == ("mill_roll", 0.02, 0.0)
    assert contact["target"] == "contact_roll"
    assert contact["phase"] == pytest.approx(math.pi / 2)


@pytest.mark.parametrize(
    "entry, field, words",
    [
        (
            {"kind": "unbalance", "target": "slider", "unbalance": 0.01},
            "excitation[0].target",
            '"slider" is not one of mill_roll, contact_roll',
        ),
        (
            {"kind": "unbalance", "unbalance": "-1 g*m"},
            "excitation[0].unbalance",
            "outside the allowed range [0, inf) kg·m",
        ),
        ({"kind": "unbalance"}, "excitation[0].unbalance", "missing"),
    ],
)
def test_a_bad_unbalance_names_its_field(base, entry, field, words):
    base["excitation"] = [entry]
    err = error_of(base)
    assert err.field == field
    assert words in str(err)
