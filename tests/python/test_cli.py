"""The command line: bad input exits 2 with one line naming the field, and writes nothing."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(*args, cwd=None, env=None):
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT / "python") + os.pathsep + e.get("PYTHONPATH", "")
    if env:
        e.update(env)
    return subprocess.run(
        [sys.executable, "-m", "contactroll", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=e,
        timeout=300,
    )


def write_variant(tmp_path, small_toml, old, new, name="bad.toml"):
    text = small_toml.read_text()
    assert old in text, old
    p = tmp_path / name
    p.write_text(text.replace(old, new, 1))
    return p


def assert_bad_input(proc, out_dir, *words):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in proc.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert not out_dir.exists()
    assert not any(p.name.startswith(f".{out_dir.name}") for p in out_dir.parent.iterdir())


BAD_CASES = [
    ('force_set = "3 kN"', 'force_set = "3 kg"', ["drive.force_set", '"3 kg"', "expected N"]),
    (
        'contact_roll_mass = "1.5 t"',
        "contact_roll_mass = -1500",
        ["plant.contact_roll_mass", "-1500", "(0, inf) kg"],
    ),
    (
        'contact_roll_mass = "1.5 t"',
        "contact_roll_mass = 0",
        ["plant.contact_roll_mass", "(0, inf) kg"],
    ),
    ('frame_mass = "2 t"', "frame_mass = nan", ["plant.frame_mass", "not a number"]),
    (
        'frame_mass = "2 t"',
        'frame_mass = "2 t"\nframe_colour = "blue"',
        ["plant.frame_colour", "unknown key"],
    ),
    (
        'end = 3500.5\nsample_time = "125 us"',
        'end = 3500.005\nsample_time = "10 ms"',
        ["time.sample_time", "smaller than the simulated span"],
    ),
    ("[time]", "[time\n", ["TOML syntax error", "line"]),
]


@pytest.mark.parametrize(("old", "new", "words"), BAD_CASES)
def test_bad_scenarios_exit_2_naming_the_field_and_write_nothing(
    tmp_path, small_toml, old, new, words
):
    p = write_variant(tmp_path, small_toml, old, new)
    out = tmp_path / "out"
    assert_bad_input(run("simulate", p, "--out", out), out, *words)


def test_missing_file_exits_2(tmp_path):
    out = tmp_path / "out"
    assert_bad_input(run("simulate", tmp_path / "nope.toml", "--out", out), out, "nope.toml")


def test_unknown_shipped_name_exits_2(tmp_path):
    out = tmp_path / "out"
    assert_bad_input(
        run("simulate", "no-such-scenario", "--out", out), out, "no-such-scenario", "shipped"
    )


def test_usage_errors_are_one_line_too(tmp_path):
    proc = run("simulate", "--frobnicate")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert proc.stderr.startswith("error: ")


def test_an_out_dir_that_is_not_a_result_is_refused_before_running(tmp_path, small_toml):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep")
    proc = run("simulate", small_toml, "--out", out)
    assert proc.returncode == 2 and "not a contactroll result" in proc.stderr
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize("cmd", [[], ["simulate"], ["report"], ["scenarios"], ["parameters"]])
def test_help_everywhere(cmd):
    proc = run(*cmd, "--help")
    assert proc.returncode == 0 and "Usage" in proc.stdout


def test_scenarios_lists_name_and_description_one_line_each(tmp_path, small_toml):
    d = tmp_path / "shipped"
    d.mkdir()
    (d / "alpha.toml").write_text(small_toml.read_text())
    (d / "beta.toml").write_text('description = "the second one"\n')
    proc = run("scenarios", env={"CONTACTROLL_SCENARIOS": str(d)})
    assert proc.returncode == 0, proc.stderr
    lines = {ln.split()[0]: ln for ln in proc.stdout.splitlines()}
    assert "test fixture: lumped winder" in lines["alpha"]
    assert "the second one" in lines["beta"]


def test_simulate_writes_the_result_and_report_and_report_rebuilds(tmp_path, small_toml):
    out = tmp_path / "run"
    proc = run("simulate", small_toml, "--out", out)
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in out.iterdir()}
    assert {
        "timeseries.parquet",
        "summary.json",
        "report.html",
        "displacements.png",
        "forces.png",
        "spectrum.png",
    } <= names
    assert str(out / "report.html") in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "bouncing",
        "bounce_events",
        "delta_min",
        "delta_max",
        "dominant_frequencies_hz",
        "eigenfrequencies_hz",
        "scenario",
    ):
        assert key in summary
    (out / "report.html").unlink()
    proc = run("report", out)
    assert proc.returncode == 0, proc.stderr
    assert (out / "report.html").is_file()


def test_a_shipped_name_resolves_via_the_scenarios_dir(tmp_path, small_toml):
    d = tmp_path / "shipped"
    d.mkdir()
    (d / "tiny.toml").write_text(small_toml.read_text())
    out = tmp_path / "run"
    proc = run(
        "simulate", "tiny", "--out", out, "--no-report", env={"CONTACTROLL_SCENARIOS": str(d)}
    )
    assert proc.returncode == 0, proc.stderr
    assert not (out / "report.html").exists() and (out / "summary.json").exists()


def test_report_of_a_non_result_exits_2(tmp_path):
    proc = run("report", tmp_path)
    assert proc.returncode == 2 and proc.stderr.startswith("error: ")


SHIPPED = [
    "paper-winder",
    "paper-table1-a-2500",
    "paper-table1-a-5000",
    "paper-table1-b-2500",
    "paper-table1-b-5000",
    "test-stand",
    "film-stack",
    "paper-winder-full",
    "press-on-roll-change",
]


def test_the_shipped_scenarios_of_the_design_are_listed_and_load():
    from contactroll import load_scenario
    from contactroll.cli import shipped_scenarios

    proc = run("scenarios", env={"CONTACTROLL_SCENARIOS": ""})
    assert proc.returncode == 0, proc.stderr
    listed = {ln.split()[0]: ln for ln in proc.stdout.splitlines()}
    shipped = shipped_scenarios()
    for name in SHIPPED:
        assert name in listed and len(listed[name].split()) > 1  # with a description
        load_scenario(shipped[name])


def test_the_full_winding_scenario_runs_from_the_empty_core_with_the_disturbance_throughout():
    from contactroll import load_scenario
    from contactroll.cli import shipped_scenarios

    sc = load_scenario(shipped_scenarios()["paper-winder-full"]).to_core_config()
    paper = load_scenario(shipped_scenarios()["paper-winder"]).to_core_config()
    assert sc["time"]["start"] == 0.0 and sc["time"]["end"] == 7200.0
    assert sc["plant"] == paper["plant"] and sc["nip"] == paper["nip"]
    assert sc["winding"] == paper["winding"] and not sc["winding"]["frozen"]
    (exc,) = sc["excitation"]
    assert (exc["kind"], exc["frequency"], exc["start"]) == ("sine", 10.0, 0.0)
    assert exc["amplitude"] == paper["excitation"][0]["amplitude"]
    assert sc["schedule"][0]["time"] == 0.0 and sc["schedule"][0]["force_set"] == 3000.0
    rows = (sc["time"]["end"] - sc["time"]["start"]) / sc["time"]["sample_time"]
    assert rows / sc["record"]["every"] <= 1e6  # recording decimated for the report


def test_parameters_prints_the_table_without_the_generators_html_comment():
    proc = run("parameters")
    assert proc.returncode == 0, proc.stderr
    assert "<!--" not in proc.stdout and "Do not edit" not in proc.stdout
    assert proc.stdout.startswith("# Scenario parameters\n\nEvery quantity")
    assert "damping_constant" in proc.stdout
