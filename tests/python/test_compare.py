"""``contactroll compare`` and the shipped drive comparison (issue 12)."""

import re
import time

import pandas as pd
import pytest
from test_cli import ROOT, assert_bad_input, run, write_variant

STUDY = ROOT / "scenarios" / "compare-drives"
CASE = re.compile(r"^(?P<set>[^-]+)-(?P<drive>[^-]+)-(?:(?P<place>[a-z_]+)-)?(?P<mm>[\d.]+)mm$")
METRICS = ["bouncing_fraction", "f_nip_peak_to_peak", "f_nip_rms_variation"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare") / "drives"
    started = time.monotonic()
    proc = run("compare", STUDY, "--out", out, "--report")
    wall = time.monotonic() - started
    assert proc.returncode == 0, proc.stderr
    return out, pd.read_csv(out / "metrics.csv").set_index("case"), wall


def test_the_shipped_study_runs_end_to_end_under_a_minute_with_table_and_report(study):
    out, table, wall = study
    assert wall < 60.0, f"compare of the shipped study took {wall:.1f} s"
    assert len(table) == len(list(STUDY.glob("*.toml")))
    assert (out / "metrics.parquet").exists() and (out / "report.html").exists()
    for png in ("traces.png", "metrics.png", "backlash.png"):
        assert (out / png).stat().st_size > 1000
    parquet = pd.read_parquet(out / "metrics.parquet").set_index("case")
    assert parquet["bouncing_fraction"].to_dict() == pytest.approx(
        table["bouncing_fraction"].to_dict()
    )


def _backlash_cases(table):
    """(case row, its backlash-free twin) for every conventional case with a play."""
    for name, row in table.iterrows():
        m = CASE.match(name)
        if not m or float(m["mm"]) == 0 or m["drive"] == "linear":
            continue
        yield name, row, table.loc[f"{m['set']}-{m['drive']}-0.00mm"]


def test_a_play_that_never_opens_changes_nothing_and_every_change_has_an_open_play(study):
    _, table, _ = study
    changed = 0
    for name, row, free in _backlash_cases(table):
        same = all(row[k] == pytest.approx(free[k], rel=1e-9, abs=1e-12) for k in METRICS)
        if row["play_open_fraction"] == 0:
            assert same, f"{name}: the play never opened, yet the result moved"
        elif not same:
            changed += 1
    assert changed > 0, "no case where the play matters"


def test_a_play_that_opens_in_steady_operation_sits_in_the_roll_bearing(study):
    # The preloaded link of drive and slider, and the spindle nut under its spring package,
    # stay closed under the rolls' vibration; only the bearing of the heavy roll opens.
    _, table, _ = study
    for name, row, _ in _backlash_cases(table):
        if name.startswith("presson"):
            continue
        if row["backlash_place"] != "roll_bearing":
            assert row["play_open_fraction"] == 0, name


def test_at_press_on_every_play_is_crossed_and_bouncing_grows_with_it(study):
    _, table, _ = study
    for drive in ("pneu", "hydr", "spin"):
        free, worn = table.loc[f"presson-{drive}-0.00mm"], table.loc[f"presson-{drive}-0.50mm"]
        assert worn["play_open_fraction"] > 0, drive
        assert worn["bouncing_fraction"] > free["bouncing_fraction"], drive


def test_only_the_linear_drives_damping_is_adjustable(study):
    _, table, _ = study
    for level in ("a1k", "a6k"):
        pneu = table.loc[[f"{level}-pneu-0.00mm", f"{level}-pneu-0.00mm-BL2500"]]
        assert pneu["f_nip_rms_variation"].nunique() == 1, level
    lin = table.loc[["a6k-linear-BL2500", "a6k-linear-BL5000", "a6k-linear-BL40000"]]
    assert lin["bouncing_fraction"].is_monotonic_decreasing
    assert lin["bouncing_fraction"].nunique() == 3


def test_compare_reads_result_directories_without_simulating(tmp_path, small_toml):
    res = tmp_path / "run"
    assert run("simulate", small_toml, "--out", res, "--no-report").returncode == 0
    out = tmp_path / "cmp"
    proc = run("compare", res, res, "--out", out)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(out / "metrics.csv")
    assert list(table["case"]) == ["run (1)", "run (2)"]
    assert table["bouncing_fraction"].nunique() == 1


def test_compare_of_a_bad_scenario_exits_2_naming_the_field_and_writes_nothing(
    tmp_path, small_toml
):
    folder = tmp_path / "cases"
    folder.mkdir()
    write_variant(folder, small_toml, 'peak_force = "10 kN"', 'peak_force = "10 kN"\nrod = 0.3')
    out = tmp_path / "out"
    assert_bad_input(run("compare", folder, "--out", out), out, "drive.rod", "linear_motor")
    assert_bad_input(run("compare", tmp_path / "nope", "--out", out), out, "nope")
