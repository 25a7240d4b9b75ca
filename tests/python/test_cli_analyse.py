"""`contactroll analyse ...`: each command writes its JSON (and figures, and report.html with
--report) atomically, with the numbers of the analysis functions; bad input exits 2."""

import json
import math
from pathlib import Path

import pytest

from contactroll.cli import main

DATA = Path(__file__).resolve().parent / "data"


def analyse(tmp_path, *args):
    out = tmp_path / "out"
    code = main(["analyse", *args, "--out", str(out)])
    return code, out


def test_stability_writes_the_critical_damping_constant_and_a_report(tmp_path):
    code, out = analyse(tmp_path, "stability", "paper-winder", "--report")
    assert code == 0
    data = json.loads((out / "stability.json").read_text())
    assert 1e6 < data["critical_damping_constant"] < 3e6
    assert data["margins"]["gain_margin_db"] == pytest.approx(
        20 * math.log10(data["critical_damping_constant"] / 5000.0), abs=0.05
    )
    assert data["phase_margin_45_limit"] < data["critical_damping_constant"]
    assert len(data["table"]) == 3 * 2 * 4
    assert (out / "stability.png").stat().st_size > 10_000
    html = (out / "report.html").read_text()
    assert "critical damping constant" in html and "data:image/png;base64," in html


def test_spectrum_of_the_paper_winder_peaks_at_the_excitation(tmp_path):
    code, out = analyse(tmp_path, "spectrum", "paper-winder")
    assert code == 0
    data = json.loads((out / "spectrum.json").read_text())
    assert data["peaks"][0]["frequency_hz"] == pytest.approx(10.0, abs=0.25)
    assert not (out / "report.html").exists()


def test_transfer_h1_agrees_with_the_linear_model(tmp_path, capsys):
    code, out = analyse(tmp_path, "transfer", "paper-winder")
    assert code == 0
    data = json.loads((out / "transfer.json").read_text())
    assert data["coherent_fraction"] > 0.95
    assert data["max_deviation_db"] < 1.0 and data["max_deviation_deg"] < 5.0
    # ... and says where the worst deviation lies.
    assert 3.0 <= data["max_deviation_db_at_hz"] <= 45.0
    assert f"dB at {data['max_deviation_db_at_hz']:.3g} Hz" in capsys.readouterr().out


def test_modal_lists_the_winder_modes_and_the_crossings(tmp_path):
    code, out = analyse(tmp_path, "modal", "paper-winder", "--points", "12")
    assert code == 0
    data = json.loads((out / "modal.json").read_text())
    freqs = sorted(m["frequency_hz"] for m in data["modes_at_time"])
    assert freqs[0] == pytest.approx(8.5, abs=0.05) and freqs[1] == pytest.approx(13.5, abs=0.05)
    assert data["crossings"], "harmonics of the revolution cross the modes during the winding"


def test_reduction_on_the_test_stand_reaches_1_to_10(tmp_path):
    code, out = analyse(tmp_path, "reduction", "test-stand")
    assert code == 0
    data = json.loads((out / "reduction.json").read_text())
    assert data["at_scenario_damping"]["undamped_amplitude"] == pytest.approx(1e-3, rel=0.1)
    assert data["for_ratio"]["ratio"] >= 10.0
    assert data["for_ratio"]["damping_constant"] == pytest.approx(9.7e3, rel=0.05)


def test_tune_recommends_a_damping_constant_within_the_margins(tmp_path):
    code, out = analyse(tmp_path, "tune", "paper-table1-b-5000")
    assert code == 0
    data = json.loads((out / "tune.json").read_text())
    b = data["recommended_damping_constant"]
    assert 1e5 < b <= data["admissible_limit"]
    assert all(r["gain_margin_db"] >= 6 and r["phase_margin_deg"] >= 45 for r in data["margins"])


def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    code, out = analyse(tmp_path, "stability", "no-such-scenario")
    assert code == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


def test_operating_range_of_a_film_stack_maps_height_over_speed_and_diameter(tmp_path):
    code, out = analyse(tmp_path, "operating-range", "film-stack")
    assert code == 0
    data = json.loads((out / "operating_range.json").read_text())
    heights = data["max_height_m"]
    assert len(heights) == len(data["radius_m"]) and len(heights[0]) == len(data["speed_m_per_s"])
    # The shipped 0.5 mm stack at 500 m/min keeps contact (film-stack.toml, paper Fig. 14).
    i = data["speed_m_per_s"].index(min(data["speed_m_per_s"], key=lambda v: abs(v - 500 / 60)))
    assert all(row[i] > 0.5e-3 for row in heights)


def test_simulate_summary_reports_the_damping_loop_margins():
    from contactroll import load_scenario, simulate
    from contactroll.cli import resolve_scenario

    s = simulate(load_scenario(resolve_scenario("paper-table1-a-5000"))).summary
    loop = s["damping_loop"]
    assert loop["damping_constant"] == 5000.0
    assert loop["gain_margin_db"] == pytest.approx(
        20 * math.log10(loop["critical_damping_constant"] / 5000.0), abs=0.05
    )


def test_simulate_and_report_with_tune_put_the_recommended_b_l_on_top(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "paper-table1-b-5000", "--out", str(out), "-q", "--tune"]) == 0
    tuning = json.loads((out / "summary.json").read_text())["tuning"]
    assert 1e5 < tuning["recommended_damping_constant"] <= tuning["admissible_limit"]
    # ... and on the console too.
    b = tuning["recommended_damping_constant"]
    assert f"tuning: recommended B_L {b:.3g} N·s/m" in capsys.readouterr().out
    assert "recommended damping constant" in (out / "report.html").read_text()
    # Rebuilding the report of a run that cannot be tuned (no disturbance) says why.
    small = (DATA / "small-winder.toml").read_text()
    calm = tmp_path / "calm.toml"
    calm.write_text(small[: small.index("[[excitation]]")] + small[small.index("[[schedule]]") :])
    quiet = tmp_path / "quiet"
    assert main(["simulate", str(calm), "--out", str(quiet), "-q"]) == 0
    capsys.readouterr()
    assert main(["report", str(quiet), "--tune"]) == 0
    assert "error" in json.loads((quiet / "summary.json").read_text())["tuning"]
    assert "tuning: no recommendation (" in capsys.readouterr().out


def test_spectrum_window_function_and_span_are_chosen(tmp_path):
    code, out = analyse(
        tmp_path,
        "spectrum",
        "paper-winder",
        "--window",
        "flattop",
        "--from",
        "3503",
        "--to",
        "3506",
    )
    assert code == 0
    data = json.loads((out / "spectrum.json").read_text())
    assert data["window_function"] == "flattop" and data["window_s"] == [3503.0, 3506.0]
    # The forced response at 10 Hz after the switch-on transient: the excitation dominates.
    assert data["peaks"][0]["frequency_hz"] == pytest.approx(10.0, abs=0.4)
    assert data["peaks"][0]["amplitude"] > 5 * data["peaks"][1]["amplitude"]


def test_operating_range_of_the_test_stand_with_default_damping_constants_completes(tmp_path):
    """The default B_L grid used to reach above the critical B_L: the run diverged and the
    NumericalError (unpicklable from a worker) ended the command with every case lost."""
    code, out = analyse(tmp_path, "operating-range", "test-stand", "--frequencies", "7.95,9")
    assert code == 0
    data = json.loads((out / "operating_range.json").read_text())
    assert data["frequency_hz"] == [7.95, 9.0]
    sudden, persistent = data["suddenly_applied"], data["persistent"]
    assert sudden["disturbance"] == "suddenly applied disturbance"
    assert persistent["disturbance"] == "persistent disturbance"
    assert data["failed"] == [] and not any(any(row) for row in sudden["unstable"])
    assert all(a > 0 for row in sudden["max_amplitude"] for a in row)
    assert all(a > 0 for row in persistent["max_amplitude"] for a in row)
    # The faded-in time simulations agree with the steady threshold (persistent).
    assert all(abs(c["deviation"]) < 0.01 for c in persistent["faded_in_checks"])


def test_operating_range_takes_the_damping_constants_and_reports_unstable_ones(tmp_path, capsys):
    code, out = analyse(
        tmp_path,
        "operating-range",
        "test-stand",
        "--frequencies",
        "7.95",
        "--damping-constants",
        "5500,7e5",
    )
    assert code == 0
    data = json.loads((out / "operating_range.json").read_text())
    assert data["damping_constant"] == [5500.0, 7e5]
    assert data["suddenly_applied"]["unstable"] == [[False], [True]]
    assert data["persistent"]["max_amplitude"][1] == [None]  # no steady state: unstable
    assert "unstable" in capsys.readouterr().out


@pytest.mark.parametrize("bad", ["7.95,x", "-3", ""])
def test_operating_range_refuses_a_bad_frequency_list(tmp_path, capsys, bad):
    code, out = analyse(tmp_path, "operating-range", "test-stand", "--frequencies", bad)
    assert code == 2 and not out.exists()
    assert capsys.readouterr().err.startswith("error: --frequencies")


def test_tune_of_the_test_stand_works_at_its_one_diameter(tmp_path):
    code, out = analyse(tmp_path, "tune", "test-stand")
    assert code == 0
    data = json.loads((out / "tune.json").read_text())
    assert len(data["limits"]) == 1 and data["limits"][0]["diameter"] == pytest.approx(0.3)


def _aliasing_scenario(tmp_path):
    """10 s recorded at 8 Hz (every 1000th sample) with a 9 Hz sine: it folds to 1 Hz."""
    text = (DATA / "small-winder.toml").read_text()
    for old, new in (
        ("end = 3500.5", "end = 3510.0"),
        ("analysis_window = [3500.1, 3500.5]", "analysis_window = [3500.0, 3510.0]"),
        ("every = 2", "every = 1000"),
        ('frequency = "10 Hz"', 'frequency = "9 Hz"'),
    ):
        assert old in text, old
        text = text.replace(old, new, 1)
    p = tmp_path / "aliasing.toml"
    p.write_text(text)
    return p


def test_an_aliased_excitation_gives_no_dominant_frequency_but_a_warning(tmp_path, capsys):
    from contactroll import load_scenario, simulate

    s = simulate(load_scenario(_aliasing_scenario(tmp_path))).summary
    assert s["dominant_frequencies_hz"] == []  # not the false 1 Hz
    assert any("9 Hz" in w and "1 Hz" in w for w in s["warnings"]), s["warnings"]
    out = tmp_path / "run"
    assert main(["simulate", str(_aliasing_scenario(tmp_path)), "--out", str(out), "-q"]) == 0
    err = capsys.readouterr().err
    assert "warning: record.every" in err


def test_the_spectrum_of_an_aliased_recording_is_refused_in_one_line(tmp_path, capsys):
    code, out = analyse(tmp_path, "spectrum", str(_aliasing_scenario(tmp_path)))
    assert code == 2 and not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: record.every:") and "9 Hz" in err[0]


@pytest.mark.parametrize("time", ["-5", "1e6", "nan"])
def test_stability_at_a_time_outside_the_winding_is_a_one_line_error(tmp_path, capsys, time):
    code, out = analyse(tmp_path, "stability", "paper-winder", "--time", time)
    assert code == 2 and not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --time:") and "outside the winding" in err[0]


def test_infinity_is_written_as_1e300_in_analysis_files_as_in_summary_json(tmp_path):
    from contactroll.scenario import JSON_INF

    code, out = analyse(tmp_path, "stability", "paper-winder")
    assert code == 0
    text = (out / "stability.json").read_text()
    assert '"inf"' not in text and "Infinity" not in text
    data = json.loads(text)
    assert data["margins"]["phase_margin_deg"] == JSON_INF  # no gain crossover
    assert data["scenario"]["drive"]["force_ramp"] != "inf"


@pytest.mark.parametrize(
    ("command", "heavy"),
    [
        (["tune", "paper-winder"], "contactroll.analysis.jobs.tune"),
        (["spectrum", "paper-winder"], "contactroll.simulate.simulate"),
    ],
)
def test_a_bad_out_is_refused_before_anything_is_computed(
    tmp_path, monkeypatch, capsys, command, heavy
):
    import importlib

    module, name = heavy.rsplit(".", 1)

    def forbidden(*args, **kwargs):
        raise AssertionError(f"{heavy} ran before --out was checked")

    monkeypatch.setattr(importlib.import_module(module), name, forbidden)
    home = tmp_path / "home"
    home.mkdir()
    (home / "thesis.tex").write_text("precious")
    assert main(["analyse", *command, "--out", str(home)]) == 2
    assert "not a contactroll result" in capsys.readouterr().err
    assert [p.name for p in home.iterdir()] == ["thesis.tex"]


def test_the_spectrum_of_a_force_names_its_unit(tmp_path, capsys):
    code, out = analyse(tmp_path, "spectrum", str(DATA / "small-winder.toml"), "--signal", "f_nip")
    assert code == 0
    data = json.loads((out / "spectrum.json").read_text())
    assert data["unit"] == "N" and data["description"].startswith("nip force")
    printed = capsys.readouterr().out
    assert "f_nip (nip force, total) [N]" in printed and " N" in printed.split("peak 1")[1]
    assert "[SI]" not in printed


def test_every_recorded_column_has_its_unit_in_the_one_table(tmp_path):
    import pyarrow.parquet as pq

    from contactroll.signals import SIGNALS

    run = tmp_path / "run"
    assert main(["simulate", str(DATA / "small-winder.toml"), "--out", str(run), "-q"]) == 0
    meta = pq.read_schema(run / "timeseries.parquet").metadata[b"contactroll.units"]
    units = json.loads(meta)
    columns = pq.read_schema(run / "timeseries.parquet").names
    assert set(columns) == set(SIGNALS)
    assert units == {n: SIGNALS[n].unit for n in columns}


def test_reduction_writes_the_undamped_and_damped_response_as_a_figure(tmp_path):
    code, out = analyse(tmp_path, "reduction", "test-stand", "--report")
    assert code == 0
    assert (out / "reduction.png").read_bytes().startswith(b"\x89PNG")
    page = (out / "report.html").read_text()
    assert "reduction.png" in page and "undamped and damped response" in page
    assert (
        "responses" not in json.loads((out / "reduction.json").read_text())["at_scenario_damping"]
    )


def test_an_analysis_report_is_titled_with_the_cli_name_of_its_command(tmp_path):
    from contactroll import load_scenario
    from contactroll.analysis.jobs import Analysis
    from contactroll.cli_analyse import _write

    analysis = Analysis("operating_range", {"x": 1}, [], [("contact kept up to", "1445 N")])
    _write(analysis, load_scenario("test-stand"), tmp_path / "o", "analyse operating_range", True)
    page = (tmp_path / "o" / "report.html").read_text()
    assert "contactroll analyse operating-range: test-stand" in page
    assert "operating_range" not in page.split("<h2>Scenario")[0]


def test_cli_options_take_unit_strings_like_the_file(tmp_path):
    """--time "3502 s" is --time 3502; "0.05 min" is 3 s; --frequencies in rpm or Hz."""
    code, out = analyse(tmp_path, "stability", "paper-winder", "--time", "58.3667 min")
    assert code == 0
    assert json.loads((out / "stability.json").read_text())["time_s"] == pytest.approx(3502.0)
    code, out = analyse(
        tmp_path / "2", "spectrum", "paper-winder", "--from", "3503 s", "--to", "58.4 min"
    )
    assert code == 0
    assert json.loads((out / "spectrum.json").read_text())["window_s"] == pytest.approx(
        [3503, 3504]
    )


def test_at_diameter_places_an_analysis_on_the_winding_by_diameter(tmp_path):
    from contactroll import load_scenario
    from contactroll.analysis.modal import time_at_diameter

    code, out = analyse(tmp_path, "stability", "paper-winder", "--at-diameter", "0.9m")
    assert code == 0
    t = float(time_at_diameter(load_scenario("paper-winder"), 0.9))
    assert json.loads((out / "stability.json").read_text())["time_s"] == pytest.approx(t)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--time", "3 kN"], '--time: "3 kN" is not a time (expected s)'),
        (["--at-diameter", "9 m"], "--at-diameter: 9 m is outside the winding"),
        (["--at-diameter", "0.9 m", "--time", "3502"], "give one of them"),
    ],
)
def test_a_bad_unit_option_is_one_line_naming_it(tmp_path, capsys, args, message):
    code, out = analyse(tmp_path, "stability", "paper-winder", *args)
    assert code == 2 and not out.exists()
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_at_diameter_on_a_frozen_test_stand_says_to_give_a_time(tmp_path, capsys):
    code, _ = analyse(tmp_path, "stability", "test-stand", "--at-diameter", "0.3 m")
    assert code == 2 and "frozen" in capsys.readouterr().err
