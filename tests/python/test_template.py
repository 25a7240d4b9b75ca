"""`contactroll new`: a commented scenario template from the parameter table that loads and
simulates, with the user's values filled in as written."""

import math
import tomllib

import pytest

from contactroll import load_scenario
from contactroll.cli import main
from contactroll.parameters import PARAMETERS
from contactroll.simulate import simulate
from contactroll.template import TemplateError, scenario_template

ENGINEER = [
    "--width",
    "6 m",
    "--speed",
    "400 m/min",
    "--core-diameter",
    "0.1 m",
    "--final-diameter",
    "1.2 m",
    "--contact-roll-mass",
    "700 kg",
    "--force",
    "2 kN",
]


def test_new_writes_the_engineers_winder_which_loads_and_simulates(tmp_path, capsys):
    path = tmp_path / "engineer.toml"
    assert main(["new", str(path), *ENGINEER, "--duration", "0.6 s"]) == 0
    assert f"scenario: {path}" in capsys.readouterr().out
    data = tomllib.loads(path.read_text())
    assert data["winding"]["width"] == "6 m"  # written as given
    assert data["winding"]["speed"] == "400 m/min"
    assert data["winding"]["core_radius"] == 0.05
    assert data["plant"]["contact_roll_mass"] == "700 kg"
    assert data["drive"]["force_set"] == "2 kN"
    s = load_scenario(path)
    assert s.winding.final_diameter == 1.2
    assert s.time.end - s.time.start == pytest.approx(0.6)
    w = s.winding
    d0 = 2 * math.sqrt(w.core_radius**2 + w.film_thickness * w.speed * s.time.start / math.pi)
    assert d0 == pytest.approx(0.6)  # half the final diameter by default
    assert s.warnings == []
    result = simulate(s)
    assert result.t[-1] - result.t[0] == pytest.approx(0.6, abs=2 * s.time.sample_time)
    assert "bouncing" in result.summary


def test_every_parameter_of_the_table_is_in_the_template():
    text = scenario_template("x")
    for p in PARAMETERS:
        if p.section in ("excitation", "schedule"):
            continue
        assert f"\n{p.key} =" in text or f"\n# {p.key} =" in text, p.name
        assert p.description.split()[0] in text, p.name


def test_values_not_given_are_marked_as_placeholders(tmp_path):
    text = scenario_template("x", {"width": "6 m"})
    line = next(ln for ln in text.splitlines() if ln.startswith("speed ="))
    assert "PLACEHOLDER" in line
    line = next(ln for ln in text.splitlines() if ln.startswith("width ="))
    assert "PLACEHOLDER" not in line


def test_line_load_replaces_the_force(tmp_path):
    path = tmp_path / "q.toml"
    assert main(["new", str(path), "--width", "6 m", "--line-load", "350 N/m"]) == 0
    s = load_scenario(path)
    assert s.drive.force_set == pytest.approx(2100.0)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--width", "6 kg"], ["--width", '"6 kg" is not a length']),
        (["--force", "2 kN", "--line-load", "300 N/m"], ["--force and --line-load"]),
        (["--material", "PVC"], ["nip.material", '"PVC" is not one of']),
        (["--start-diameter", "0.1 m"], ["time.start_diameter", "smaller than the core"]),
    ],
)
def test_bad_options_exit_2_and_write_nothing(tmp_path, capsys, args, words):
    path = tmp_path / "bad.toml"
    assert main(["new", str(path), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    for w in words:
        assert w in err
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []


def test_an_existing_file_is_kept_unless_overwrite(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text("# my own\n")
    assert main(["new", str(path)]) == 2
    assert "exists" in capsys.readouterr().err
    assert path.read_text() == "# my own\n"
    assert main(["new", str(path), "--overwrite"]) == 0
    assert load_scenario(path).name == "mine"


def test_unknown_template_option_is_refused():
    with pytest.raises(TemplateError, match="unknown option"):
        scenario_template("x", {"colour": "red"})
