"""Result folders: rerunning a command replaces only what contactroll wrote, an analysis into a
result folder keeps the result, and an interrupted replacement leaves the old or the new
complete result (contactroll-manifest.json, docs/scenario-format.md)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from contactroll.cli import main
from contactroll.result import Result
from contactroll.result_dir import MANIFEST, STAGING, check_complete, read_manifest

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"
SMALL = DATA / "small-winder.toml"


def files(folder: Path) -> dict[str, bytes]:
    """Every file under a folder (relative name to content), staging excluded."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and STAGING not in p.parts
    }


def simulate(out, *extra, scenario=SMALL):
    assert main(["simulate", str(scenario), "--out", str(out), "-q", *extra]) == 0


def test_an_analysis_into_a_result_folder_keeps_the_result(tmp_path):
    run = tmp_path / "run"
    simulate(run)
    before = files(run)
    assert main(["analyse", "stability", str(run), "--out", str(run), "--report"]) == 0
    after = files(run)
    for name, data in before.items():  # nothing of the result is lost or changed
        assert after[name] == data, name
    assert (run / "stability" / "stability.json").is_file()
    assert (run / "stability" / "report.html").is_file()
    assert Result.load(run).summary["analysis_window"] == [3500.1, 3500.5]


def test_an_analysis_reruns_into_its_own_folder_and_the_default_one(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for _ in range(2):
        assert main(["analyse", "stability", str(SMALL)]) == 0
    default = tmp_path / "runs" / "small-winder-stability"
    assert (default / "stability.json").is_file()
    out = tmp_path / "mine"
    for _ in range(2):
        assert main(["analyse", "stability", str(SMALL), "--out", str(out)]) == 0
    assert read_manifest(out).command == "analyse stability"


def test_simulate_onto_an_earlier_result_keeps_the_users_files(tmp_path, capsys):
    run = tmp_path / "run"
    simulate(run)
    (run / "notes.txt").write_text("the operator's notes")
    (run / "mine").mkdir()
    (run / "mine" / "plot.py").write_text("print(1)")
    capsys.readouterr()
    simulate(run, "--no-report")
    assert (run / "notes.txt").read_text() == "the operator's notes"
    assert (run / "mine" / "plot.py").read_text() == "print(1)"
    assert not (run / "report.html").exists()  # the old report went with the old result
    assert "files contactroll did not write are kept" in capsys.readouterr().out
    assert set(read_manifest(run).files) == {"timeseries.parquet", "events.parquet", "summary.json"}


def test_a_user_file_in_the_way_of_a_new_file_is_refused_and_nothing_changes(tmp_path, capsys):
    run = tmp_path / "run"
    simulate(run, "--no-report")
    (run / "report.html").write_text("my own page")
    before = files(run)
    assert main(["simulate", str(SMALL), "--out", str(run), "-q"]) == 1
    assert "was not written by contactroll" in capsys.readouterr().err
    assert files(run) == before


def test_every_command_reruns_without_losing_what_others_wrote(tmp_path):
    run = tmp_path / "run"
    simulate(run)
    (run / "notes.txt").write_text("keep me")
    commands = [
        ["simulate", str(SMALL), "--out", str(run), "-q"],
        ["report", str(run)],
        ["analyse", "stability", str(run), "--out", str(run)],
        ["analyse", "modal", str(run), "--out", str(run), "--points", "5"],
        ["analyse", "spectrum", str(run), "--out", str(run), "--report"],
    ]
    for _ in range(2):
        for cmd in commands:
            assert main(cmd) == 0, cmd
            assert (run / "notes.txt").read_text() == "keep me"
            assert Result.load(run).summary  # the result is still complete
    for sub in ("stability", "modal", "spectrum"):
        manifest = read_manifest(run / sub)
        assert manifest.command == f"analyse {sub}"
        for name in manifest.files:
            assert (run / sub / name).is_file()
    # The spectrum analysis's figure and page did not overwrite the result's report.
    assert read_manifest(run).files["report.html"]["part"] == "report"
    assert "contactroll report" in (run / "report.html").read_text()


def test_report_rebuild_keeps_the_result_and_the_users_files(tmp_path):
    run = tmp_path / "run"
    simulate(run)
    (run / "notes.txt").write_text("keep me")
    series = (run / "timeseries.parquet").read_bytes()
    (run / "report.html").unlink()
    assert main(["report", str(run)]) == 0
    assert (run / "report.html").is_file()
    assert (run / "timeseries.parquet").read_bytes() == series
    assert (run / "notes.txt").read_text() == "keep me"
    check_complete(run)


def _simulate_process(out: Path, scenario: Path, exit_at: int | None) -> int:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "python") + os.pathsep + env.get("PYTHONPATH", "")
    if exit_at is not None:
        env["CONTACTROLL_TEST_EXIT_AT_STEP"] = str(exit_at)
    proc = subprocess.run(
        [sys.executable, "-m", "contactroll", "simulate", scenario, "--out", out, "-q"]
        + ["--no-report"],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return proc.returncode


def test_a_kill_at_any_step_of_a_replacement_leaves_the_old_or_the_new_result(tmp_path):
    """The writer is made to exit at its n-th step (n = 1, 2, ...) until it completes; after
    every kill the folder reads as the old result or the new one, whole, with the user's file."""
    variant = tmp_path / "new.toml"
    variant.write_text(SMALL.read_text().replace('force_set = "3 kN"', 'force_set = "4 kN"', 1))
    run = tmp_path / "run"
    simulate(run, "--no-report")
    (run / "notes.txt").write_text("keep me")
    old = files(run)
    seen = {"old": 0, "new": 0}
    for n in range(1, 60):
        code = _simulate_process(run, variant, n)
        now = files(run)
        assert now["notes.txt"] == b"keep me"
        check_complete(run)  # finishes a committed replacement, like every reader
        now = files(run)
        doc = json.loads(now["summary.json"])
        which = "new" if doc["scenario"]["drive"]["force_set"] == 4000.0 else "old"
        seen[which] += 1
        if which == "old":
            assert now == old, f"kill at step {n}: a mix of old and new files"
        else:
            manifest = read_manifest(run)
            assert set(now) == set(manifest.files) | {"notes.txt", MANIFEST}
            assert Result.load(run).scenario["drive"]["force_set"] == 4000.0
        if code == 0:
            break
        assert code == 75, f"step {n}: exit {code}"
        # Put the old result back for the next kill.
        simulate(run, "--no-report")
        old = files(run)
    else:
        pytest.fail("the writer never completed")
    assert seen["old"] > 0 and seen["new"] > 1, seen


def test_simulate_into_an_analysis_folder_writes_its_subfolder(tmp_path):
    out = tmp_path / "study"
    assert main(["analyse", "stability", str(SMALL), "--out", str(out)]) == 0
    before = files(out)
    simulate(out, "--no-report")
    assert {k: v for k, v in files(out).items() if not k.startswith("simulate/")} == before
    assert Result.load(out / "simulate").summary["analysis_window"] == [3500.1, 3500.5]


@pytest.mark.parametrize("exists", [False, True], ids=["new folder", "rerun"])
def test_two_commands_writing_one_folder_take_turns_and_leave_a_complete_result(tmp_path, exists):
    # Two writers of the same folder at once (two shells, a study and a user): the second
    # waits for the first, then replaces its files as a rerun; never a half-mixed folder or
    # a FileExistsError from the other's staging.
    import threading
    import time

    from contactroll.result_dir import write_folder

    folder = tmp_path / "run"
    if exists:
        write_folder(folder, "simulate", {"result": lambda d: (d / "a.txt").write_text("0")})
    inside = threading.Event()
    order = []

    def slow(d):
        inside.set()
        time.sleep(0.3)  # the second writer arrives meanwhile
        (d / "a.txt").write_text("1")
        order.append(1)

    def fast(d):
        (d / "a.txt").write_text("2")
        order.append(2)

    first = threading.Thread(target=write_folder, args=(folder, "simulate", {"result": slow}))
    first.start()
    assert inside.wait(5)
    write_folder(folder, "simulate", {"result": fast})
    first.join()
    assert order == [1, 2]
    assert (folder / "a.txt").read_text() == "2"
    assert check_complete(folder).files.keys() == {"a.txt"}
    assert not (folder / STAGING).exists()
