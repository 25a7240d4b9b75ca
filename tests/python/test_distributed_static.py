"""`model = "distributed"`: the [distributed] section is validated at the edge (one line
naming the field, exit 2, nothing written) and `contactroll analyse static` writes the bending
lines, the line load and the drive forces (paper Fig. 8)."""

import copy
import json
import math
import tomllib

import pytest

from contactroll.cli import main
from contactroll.scenario import Scenario, ScenarioError
from contactroll.shipped import scenario_path

WIDTH = 10.0


def tube(outer, inner, **extra):
    return {"start": 0.0, "end": WIDTH, "outer_radius": outer, "inner_radius": inner, **extra}


@pytest.fixture(scope="module")
def distributed_data():
    """The lumped paper winder with its rolls as steel tubes of its masses (1200 kg contact
    roll, 2500 kg mill roll without film)."""
    data = tomllib.loads(scenario_path("paper-winder").read_text(encoding="utf-8"))
    data["model"] = "distributed"
    data["distributed"] = {
        "contact_roll": {"segments": [tube(0.15, 0.1328)]},
        "mill_roll": {"segments": [tube(0.15, 0.13, added_mass_per_length=112.0)]},
    }
    return data


def toml_value(v):
    """A value as TOML (tables inline)."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return json.dumps(v)


def write(tmp_path, data):
    """The paper winder's file with model and [distributed] of ``data``."""
    text = scenario_path("paper-winder").read_text(encoding="utf-8")
    text = text.replace('model = "lumped"', f"model = {json.dumps(data['model'])}")
    text += "\n[distributed]\n" + "".join(
        f"{k} = {toml_value(v)}\n" for k, v in data["distributed"].items()
    )
    path = tmp_path / "d.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_analyse_static_writes_bending_lines_line_load_and_equal_drive_forces(
    tmp_path, distributed_data
):
    path = write(tmp_path, distributed_data)
    out = tmp_path / "out"
    assert main(["analyse", "static", str(path), "--out", str(out)]) == 0
    data = json.loads((out / "static.json").read_text())
    assert data["pressing_force_n"] == 3000.0
    forces = data["drive_forces_n"]
    assert forces["tending"] == pytest.approx(forces["drive"], rel=1e-12)
    assert data["nip_force_n"] == pytest.approx(3000.0, rel=1e-9)
    assert len(data["y_m"]) == len(data["line_load_n_per_m"]) == 51
    assert data["contact_roll_mass_kg"] == pytest.approx(1200.0, rel=0.01)
    # Thin 10 m tubes pushed at their ends: the line opens in the middle (paper: the reason
    # for a "low bending" contact roll), a stretch located between nodes.
    [[a, b]] = data["open_stretches_m"]
    assert a + b == pytest.approx(WIDTH, abs=1e-6)
    assert data["opened_length_m"] == pytest.approx(b - a)
    assert (out / "static.png").stat().st_size > 10_000


def test_analyse_static_of_a_lumped_scenario_is_a_one_line_error(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyse", "static", "paper-winder", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "model" in err
    assert not out.exists()


def _broken(data, change):
    data = copy.deepcopy(data)
    change(data["distributed"])
    return data


BAD = {
    "distributed.nodes": lambda d: d.update(nodes=2),
    "distributed.contact_roll.segments[0].end": lambda d: d["contact_roll"]["segments"][0].update(
        end=11.0
    ),
    "distributed.shaft.bearings[1]": lambda d: d.update(
        shaft={
            "segments": [tube(0.1, 0.0)],
            "bearings": [2.0, 10.5],
            "bearing_stiffness": 1e9,
        }
    ),
    "distributed.profile.thickness_variation": lambda d: d.update(
        profile={"thickness_variation": [0.01] * 7}
    ),
    "distributed.excitation_widths": lambda d: d.update(excitation_widths=[1.0, 2.0]),
    "distributed.profile.bump_arc_length": lambda d: d.update(
        profile={"rotating": True, "bump_height": -1e-4, "bump_position": 2.0, "bump_width": 1.0}
    ),
    "distributed.profile.bump_width": lambda d: d.update(
        profile={"rotating": True, "bump_height": -1e-4, "bump_arc_length": 0.05}
    ),
}


@pytest.mark.parametrize("field", list(BAD))
def test_bad_distributed_input_is_one_line_naming_the_field(distributed_data, field):
    with pytest.raises(ScenarioError) as exc:
        Scenario.from_dict(_broken(distributed_data, BAD[field]))
    assert exc.value.field == field
    assert "\n" not in str(exc.value)


def test_bad_distributed_input_exits_2_and_writes_nothing(tmp_path, distributed_data, capsys):
    path = write(tmp_path, _broken(distributed_data, BAD["distributed.nodes"]))
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "distributed.nodes" in err
    assert not out.exists()


def test_a_distributed_model_without_its_section_names_it(distributed_data):
    data = copy.deepcopy(distributed_data)
    del data["distributed"]
    with pytest.raises(ScenarioError) as exc:
        Scenario.from_dict(data)
    assert exc.value.field == "distributed"


def test_simulate_a_distributed_scenario_writes_the_usual_files_the_node_data_and_report(
    tmp_path, distributed_data
):
    from contactroll.result import Result

    data = copy.deepcopy(distributed_data)
    data["time"].update(end=3500.3, analysis_window=[3500.0, 3500.3])
    data["excitation"][0]["start"] = 3500.1
    path = write(tmp_path, data)
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 0
    result = Result.load(out)
    assert (out / "nodes.parquet").is_file() and (out / "events.parquet").is_file()
    for name in ("x_cw", "delta", "f_nip", "f_mot", "open_fraction"):
        assert len(result.columns[name]) == len(result.t)
    nodes = result.nodes
    assert nodes["contact_roll"].shape == (len(nodes["t"]), 51)
    assert len(nodes["t"]) < len(result.t)  # decimated
    # delta is the smallest gap along the line: the line load is 0 where it is open.
    q = nodes["line_load"]
    assert q.min() >= 0.0 and q.max() > 0.0
    assert result.summary["eigenfrequencies_hz"]
    # The report adds the line load, the envelope along the width and the mode shapes.
    for png in ("line_load.png", "node_envelope.png", "mode_shapes.png"):
        assert (out / png).stat().st_size > 5_000, png
    fraction = result.columns["open_fraction"]
    assert 0.0 <= fraction.min() <= fraction.max() <= 1.0


def test_a_rotating_bump_of_the_scenario_lifts_the_line_at_its_place_once_per_revolution():
    """`distributed.profile.rotating` from the scenario file to the core: a 0.6 mm dip at
    y = 3 m turning with the roll opens the line there, one revolution apart."""
    from contactroll import _core

    data = tomllib.loads(scenario_path("paper-winder-distributed").read_text(encoding="utf-8"))
    data["time"]["end"] = data["time"]["start"] + 0.6
    data["time"].pop("analysis_window", None)
    data["excitation"] = []
    for key in ("excitation_positions", "excitation_widths"):
        data["distributed"].pop(key, None)
    data["distributed"]["profile"] = {
        "rotating": True,
        "bump_height": -6e-4,
        "bump_position": 3.0,
        "bump_width": 1.0,
        "bump_arc_length": 0.05,
    }
    s = Scenario.from_dict(data)
    out = _core.DistributedSimulator(json.dumps(s.to_core_config(), allow_nan=False)).run()
    events = out["events"]
    assert len(events) == 2 and all(e["y_min"] == 3.0 for e in events)
    w = s.winding
    radius = (
        w.core_radius**2 + w.film_thickness * w.speed * data["time"]["start"] / math.pi
    ) ** 0.5
    period = 2 * math.pi * radius / w.speed
    # One revolution apart to 1 % (the opening's instant within the 6 ms passage depends on
    # the rolls' motion at each passage; here 0.1 %).
    assert abs(events[1]["t_start"] - events[0]["t_start"] - period) < 1e-2 * period
