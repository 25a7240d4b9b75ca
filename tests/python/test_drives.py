"""Conventional feeding drives from the scenario file (issue 12): bad input, the pressures
and the play in the results."""

import pytest
from test_cli import assert_bad_input, run, write_variant

DRIVE = 'peak_force = "10 kN"'

BAD_DRIVES = [
    (
        'type = "pneumatic"\nbore = "50 mm"\nrod = "60 mm"',
        ["drive.rod", "not smaller than drive.bore"],
    ),
    ('type = "hydraulic"\ndead_volume_a = -1e-5', ["drive.dead_volume_a", "(0, inf)"]),
    ('type = "pneumatic"\nbacklash = "-0.1 mm"', ["drive.backlash", "[0, 0.01]"]),
    (
        'type = "hydraulic"\npolytropic_index = 1.4',
        ["drive.polytropic_index", "pneumatic drive", "'hydraulic'"],
    ),
    (
        'type = "pneumatic"\nbacklash_place = "spindle_nut"',
        ["drive.backlash_place", "not a place of a pneumatic drive"],
    ),
    ('type = "gearbox"', ["drive.type", "gearbox"]),
]


@pytest.mark.parametrize(("fields", "words"), BAD_DRIVES)
def test_inconsistent_drive_parameters_exit_2_naming_the_field_and_write_nothing(
    tmp_path, small_toml, fields, words
):
    p = write_variant(tmp_path, small_toml, DRIVE, f"{DRIVE}\n{fields}")
    out = tmp_path / "out"
    assert_bad_input(run("simulate", p, "--out", out), out, *words)


def _run(small_scenario, changes):
    from contactroll import simulate

    return simulate(small_scenario.with_changes(changes))


def test_a_pneumatic_run_records_its_chamber_pressures_and_the_play_open_fraction(
    small_scenario,
):
    r = _run(
        small_scenario,
        {"drive.type": "pneumatic", "drive.bore": "63 mm", "drive.backlash": "0.2 mm"},
    )
    p_a = r.columns["p_a"]
    area = 3.14159265 / 4 * 0.063**2
    # Chamber A holds the pressure that presses with half the force each (2 drives).
    assert p_a[0] == pytest.approx(101325 + 1500 / area, rel=1e-6)
    assert abs(r.columns["p_b"] - 101325).max() < 1e-2 * 101325  # rod side: back pressure
    assert r.summary["play_open_fraction"] == pytest.approx(
        r.stats["play_open_time"] / (r.scenario["time"]["end"] - r.scenario["time"]["start"]),
        abs=1e-12,
    )
    assert "eigenfrequencies_hz" in r.summary and r.summary["eigenfrequencies_hz"] == []


def test_the_linear_motor_has_no_play_and_no_pressures(small_scenario):
    r = _run(small_scenario, {})
    assert r.summary["play_open_fraction"] == 0.0
    assert not r.columns["p_a"].any() and not r.columns["play_open"].any()
    assert r.columns["f_link"] == pytest.approx(r.columns["f_mot"])


def test_the_linearised_analyses_refuse_a_conventional_drive_naming_it(tmp_path, small_toml):
    # The state matrix is the linear motor's plant: modes, stability and tuning of a
    # pneumatic drive would silently be the linear drive's.
    p = write_variant(tmp_path, small_toml, DRIVE, f'{DRIVE}\ntype = "pneumatic"')
    out = tmp_path / "out"
    proc = run("analyse", "stability", p, "--out", out)
    assert proc.returncode == 2, proc.stderr
    assert "drive.type" in proc.stderr and "pneumatic" in proc.stderr
    assert not out.exists()


def test_a_conventional_drive_refuses_the_linear_motors_state_machine(small_scenario):
    """Position modes and scripted commands are the linear motor's state machine: a pneumatic
    drive presses through its own physics from the start, named at the edge (and in the core)."""
    from contactroll import ScenarioError

    with pytest.raises(ScenarioError, match=r"operation\.initial_state: .*pneumatic drive"):
        small_scenario.with_changes(
            {"drive.type": "pneumatic", "operation.initial_state": "standstill"}
        )
    data = small_scenario.to_core_config()
    data["drive"]["type"] = "pneumatic"
    data["operation"] = {"initial_state": "standstill"}
    import json

    from contactroll import _core

    with pytest.raises(ValueError, match="a conventional drive.type presses from the start"):
        _core.Simulator(json.dumps(data))
