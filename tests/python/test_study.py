"""Studies: the study file checked at the edge, the same table on the local pool and on a
Dask cluster, resume after a kill, a lost Dask worker's case retried, a failing case
recorded."""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from contactroll import Result
from contactroll.cli import main
from contactroll.study import load_study, run_study

DATA = Path(__file__).resolve().parent / "data"


def _study(tmp_path: Path, body: str, name: str = "s.toml", scenario: Path | None = None) -> Path:
    path = tmp_path / name
    path.write_text(f'scenario = "{scenario or DATA / "small-winder.toml"}"\n' + body)
    return path


GRID = """
metrics = ["bouncing", "largest_gap", "nip_force_variation", "amplitudes", "margins"]
[[parameter]]
name = "excitation[0].amplitude"
values = ["500 N", "2 kN", "5 kN"]
[[parameter]]
name = "drive.damping_constant"
from = "2000 N*s/m"
to = "2e5 N*s/m"
steps = 3
spacing = "log"
"""


def _chunk_files(folder: Path) -> dict[str, int]:
    """The finished chunks' files of a study folder and their modification times."""
    return {p.name: p.stat().st_mtime_ns for p in (folder / "cases").glob("chunk-*.json")}


def _table(folder: Path) -> pd.DataFrame:
    return pd.read_parquet(folder / "study.parquet").drop(columns=["wall_time_s"])


@pytest.mark.parametrize(
    "body, named",
    [
        (
            '[[parameter]]\nname = "drive.dampin_constant"\nvalues = [1.0]\n',
            "drive.dampin_constant",
        ),
        ('[[parameter]]\nname = "drive.damping_constant"\nvalues = ["3 kN"]\n', "values[0]"),
        ('[[parameter]]\nname = "drive.damping_constant"\nvalues = []\n', "values"),
        (
            '[[parameter]]\nname = "drive.force_set"\nfrom = "3 kN"\nto = "1 kN"\nsteps = 3\n',
            "parameter[0].to",
        ),
        (
            'metrics = ["bounce"]\n[[parameter]]\nname = "drive.force_set"\nvalues = [1e3]\n',
            "metrics[0]",
        ),
        ('colour = 1\n[[parameter]]\nname = "drive.force_set"\nvalues = [1e3]\n', "colour"),
    ],
)
def test_invalid_study_file_is_one_line_naming_it_exit_2_nothing_written(
    tmp_path, capsys, body, named
):
    out = tmp_path / "out"
    code = main(["study", str(_study(tmp_path, body)), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("error: ") and "\n" not in err and named in err, err
    assert not out.exists()


def test_a_grid_gives_a_row_per_combination_with_parameters_in_si(tmp_path):
    out = tmp_path / "out"
    summary = run_study(load_study(_study(tmp_path, GRID)), out, workers=1, progress=False)
    table = pd.read_parquet(out / "study.parquet")
    assert summary["ok"] == len(table) == 9 and (table["status"] == "ok").all()
    assert sorted(set(table["excitation[0].amplitude"])) == [500.0, 2000.0, 5000.0]
    assert sorted(set(table["drive.damping_constant"])) == pytest.approx([2e3, 2e4, 2e5])
    assert table["bouncing"].dtype == "bool"
    # More disturbance, more nip-force variation (B_L fixed).
    row = table[table["drive.damping_constant"] == table["drive.damping_constant"].min()]
    assert row["nip_force_variation_n"].is_monotonic_increasing
    info = json.loads((out / "study.json").read_text())
    assert info["kind"] == "contactroll-study" and info["status"] == "complete"
    assert info["study"]["parameters"][0]["values"] == [500.0, 2000.0, 5000.0]
    assert {"core", "python", "contactroll"} <= set(info["versions"])


def test_latin_hypercube_is_seeded_and_fills_every_stratum(tmp_path):
    body = """
[sampling]
kind = "latin_hypercube"
samples = 8
seed = 3
[[parameter]]
name = "excitation[0].amplitude"
from = "100 N"
to = "900 N"
"""
    from contactroll.study.cases import study_cases

    a = study_cases(load_study(_study(tmp_path, body)))
    b = study_cases(load_study(_study(tmp_path, body)))
    assert a == b and len(a) == 8
    strata = sorted(int((c["excitation[0].amplitude"] - 100) // 100) for c in a)
    assert strata == list(range(8))


def test_a_case_with_an_invalid_value_is_recorded_as_failed_and_the_study_goes_on(tmp_path):
    body = '[[parameter]]\nname = "plant.slider_mass"\nvalues = ["150 kg", "-3 kg", "200 kg"]\n'
    out = tmp_path / "out"
    summary = run_study(load_study(_study(tmp_path, body)), out, workers=1, progress=False)
    table = pd.read_parquet(out / "study.parquet")
    assert list(table["status"]) == ["ok", "failed", "ok"]
    assert summary["failed"] == 1
    error = table["error"][1]
    assert "plant.slider_mass" in error and "-3" in error and "\n" not in error


def test_keep_results_writes_each_case_result_folder_and_the_metrics_are_its_summary(tmp_path):
    body = (
        'keep = "results"\nmetrics = ["bouncing", "bouncing_fraction", "largest_gap", '
        '"nip_force_variation", "amplitudes", "dominant_frequencies", "margins"]\n'
        '[[parameter]]\nname = "excitation[0].amplitude"\nvalues = ["1 kN", "8 kN"]\n'
    )
    out = tmp_path / "out"
    run_study(load_study(_study(tmp_path, body)), out, workers=1, progress=False)
    from contactroll import Result

    table = pd.read_parquet(out / "study.parquet")
    assert list(table["bouncing"]) == [False, True]
    for _, row in table.iterrows():
        s = Result.load(out / "cases" / row["case"]).summary
        assert row["bouncing"] == s["bouncing"] and row["bounce_count"] == s["bounce_count"]
        gap = s["bounce_largest_gap"]
        assert row["largest_gap_m"] == (0.0 if gap is None else -gap["min_delta"])
        assert row["nip_force_variation_n"] == pytest.approx(s["peak_dynamic"]["f_nip"])
        assert row["amplitude_x_cw_m"] == pytest.approx(s["peak_dynamic"]["x_cw"])
        assert row["dominant_frequency_1_hz"] == s["dominant_frequencies_hz"][0]
        assert row["gain_margin_db"] == pytest.approx(s["damping_loop"]["gain_margin_db"])
        after_touch = 3500.5 - s["first_touch"]  # small-winder ends at 3500.5 s
        assert row["bouncing_fraction"] == pytest.approx(s["bounce_time_lost"] / after_touch)


def test_a_study_of_the_distributed_model_on_two_workers_measures_what_its_runs_summarise(
    tmp_path,
):
    """The distributed scenario goes to the workers (it pickles) and its cases run in the
    distributed simulator: each row is the summary of the same case simulated on its own,
    the margins the in-phase loop's of the two drives."""
    from contactroll import load_scenario, simulate

    body = (
        'keep = "results"\nmetrics = ["bouncing", "largest_gap", "nip_force_variation", '
        '"margins"]\n[[parameter]]\nname = "drive.damping_constant"\n'
        'values = ["2000 N*s/m", "50000 N*s/m"]\n'
    )
    path = tmp_path / "d.toml"
    path.write_text('scenario = "paper-winder-rocking"\n' + body)
    out = tmp_path / "out"
    run_study(load_study(path), out, workers=2, progress=False)
    table = pd.read_parquet(out / "study.parquet").sort_values("drive.damping_constant")
    assert list(table["status"]) == ["ok", "ok"]
    assert list(table["bouncing"]) == [True, False]  # docs/distributed.md: the knock at y = 2 m
    base = load_scenario("paper-winder-rocking")
    for _, row in table.iterrows():
        alone = simulate(
            base.with_changes({"drive.damping_constant": row["drive.damping_constant"]})
        )
        s = alone.summary
        assert row["bounce_count"] == s["bounce_count"]
        gap = s["bounce_largest_gap"]
        assert row["largest_gap_m"] == (0.0 if gap is None else -gap["min_delta"])
        assert row["nip_force_variation_n"] == pytest.approx(s["peak_dynamic"]["f_nip"])
        assert row["gain_margin_db"] == pytest.approx(s["damping_loop"]["gain_margin_db"])
        kept = Result.load(out / "cases" / row["case"])
        assert kept.nodes is not None and kept.summary["bounce_count"] == s["bounce_count"]


SLOW = """
[[parameter]]
name = "excitation[0].amplitude"
from = "100 N"
to = "1 kN"
steps = 24
"""


def test_resume_after_the_runner_is_killed_runs_each_case_exactly_once(tmp_path):
    scenario = tmp_path / "slow.toml"
    text = (DATA / "small-winder.toml").read_text()
    scenario.write_text(
        text.replace("end = 3500.5", "end = 3530.0").replace("every = 2", "every = 200")
    )
    study = _study(tmp_path, SLOW, scenario=scenario)
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "contactroll",
        "study",
        str(study),
        "--out",
        str(out),
        "--workers",
        "1",
        "--chunk",
        "1",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(_chunk_files(out)) < 4:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = _chunk_files(out)  # a case per chunk (--chunk 1)
    assert 4 <= len(before) < 24, len(before)
    assert not (out / "study.parquet").exists()
    summary = run_study(load_study(study), out, workers=1, progress=False)
    table = pd.read_parquet(out / "study.parquet")
    assert sorted(table["index"]) == list(range(24)) and (table["status"] == "ok").all()
    assert summary["skipped"] == len(before) and summary["run_now"] == 24 - len(before)
    after = _chunk_files(out)
    assert all(after[n] == t for n, t in before.items())  # no finished case recomputed


def test_another_study_into_the_same_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    run_study(load_study(_study(tmp_path, GRID)), out, workers=1, progress=False)
    other = _study(tmp_path, GRID.replace('"5 kN"', '"6 kN"'), name="other.toml")
    assert main(["study", str(other), "--out", str(out)]) == 2
    assert "holds another study" in capsys.readouterr().err


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=40,
    ) as c:
        yield c


def test_local_pool_and_dask_give_identical_tables(tmp_path, cluster):
    spec = load_study(_study(tmp_path, GRID))
    run_study(spec, tmp_path / "local", workers=2, progress=False)
    run_study(spec, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    pd.testing.assert_frame_equal(_table(tmp_path / "local"), _table(tmp_path / "dask"))
    where = json.loads((tmp_path / "dask" / "study.json").read_text())["where"]
    assert "Dask scheduler" in where


def test_a_dask_worker_killed_mid_case_loses_no_case(tmp_path, cluster):
    from distributed import Client

    scenario = tmp_path / "slow.toml"
    text = (DATA / "small-winder.toml").read_text()
    scenario.write_text(
        text.replace("end = 3500.5", "end = 3560.0").replace("every = 2", "every = 500")
    )
    body = SLOW.replace("steps = 24", "steps = 6")
    spec = load_study(_study(tmp_path, body, scenario=scenario))
    out = tmp_path / "out"
    result: dict = {}
    runner = threading.Thread(
        target=lambda: result.update(
            run_study(spec, out, scheduler=cluster.scheduler_address, chunk=1, progress=False)
        )
    )
    with Client(cluster.scheduler_address) as client:
        pids = client.run(os.getpid)
        runner.start()
        killed = None
        deadline = time.monotonic() + 60
        while killed is None and time.monotonic() < deadline:
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy and (out / "cases").is_dir():  # one case finished: the others are mid-run
                killed = pids[busy[0]]
                os.kill(killed, signal.SIGKILL)
            time.sleep(0.01)
        runner.join(120)
    assert killed is not None
    table = pd.read_parquet(out / "study.parquet")
    assert sorted(table["index"]) == list(range(6)) and (table["status"] == "ok").all()
    assert result["lost"] == 0


def test_the_operating_range_runs_on_the_dask_cluster_and_inside_its_workers(cluster):
    """Through --scheduler the bisections go to the cluster; an analysis run inside a Dask
    worker (daemonic: it may not start processes) runs its cases in that worker."""
    from distributed import Client

    from contactroll import load_scenario
    from contactroll.analysis.operating_range import operating_range_map

    cfg = load_scenario("paper-winder").to_core_config()
    args = (cfg, [10.0], [5000.0, 1e5])
    here = operating_range_map(*args, workers=1)
    there = operating_range_map(*args, scheduler=cluster.scheduler_address)
    with Client(cluster.scheduler_address) as client:
        # (submit's own ``workers`` picks Dask workers: bind the analysis's through partial)
        inside = client.submit(functools.partial(operating_range_map, workers=2), *args).result()
    for got in (there, inside):
        for key in ("amplitude", "bouncing_amplitude", "persistent_amplitude"):
            np.testing.assert_array_equal(got[key], here[key])


def test_report_on_a_study_draws_a_map_of_every_metric(tmp_path, capsys):
    out = tmp_path / "out"
    run_study(load_study(_study(tmp_path, GRID)), out, workers=1, progress=False)
    assert main(["report", str(out)]) == 0
    page = (out / "study.html").read_text()
    for metric in ("largest_gap_m", "nip_force_variation_n", "gain_margin_db", "bouncing"):
        png = out / "maps" / f"{metric}.png"
        assert png.read_bytes().startswith(b"\x89PNG") and f"maps/{metric}.png" in page
    assert "study.html" in capsys.readouterr().out


def test_report_on_a_one_parameter_study_draws_lines(tmp_path):
    from contactroll.report.study_maps import study_map

    body = '[[parameter]]\nname = "drive.force_set"\nvalues = [2e3, 3e3, 4e3]\n'
    out = tmp_path / "out"
    run_study(load_study(_study(tmp_path, body)), out, workers=1, progress=False)
    table = pd.read_parquet(out / "study.parquet")
    table.attrs["parameters"] = ["drive.force_set"]
    fig = study_map(table, "nip_force_variation_n", "drive.force_set")
    (line,) = fig.axes[0].get_lines()
    assert list(line.get_xdata()) == [2e3, 3e3, 4e3]
    assert main(["report", str(out)]) == 0 and (out / "maps" / "bouncing.png").is_file()


def test_a_scheduler_that_does_not_answer_is_one_line_exit_2_nothing_written(tmp_path, capsys):
    out = tmp_path / "out"
    study = _study(tmp_path, GRID)
    code = main(["study", str(study), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("error: --scheduler:") and "\n" not in err, err
    assert not out.exists()


def test_a_local_worker_killed_mid_study_loses_cases_a_rerun_finishes(tmp_path):
    """A killed local worker breaks the process pool: the cases it had not finished are
    recorded as lost (exit 1 from the CLI), and the rerun runs exactly those."""
    import multiprocessing

    scenario = tmp_path / "slow.toml"
    text = (DATA / "small-winder.toml").read_text()
    scenario.write_text(
        text.replace("end = 3500.5", "end = 3530.0").replace("every = 2", "every = 200")
    )
    spec = load_study(_study(tmp_path, SLOW, scenario=scenario))
    out = tmp_path / "out"
    result: dict = {}
    runner = threading.Thread(
        target=lambda: result.update(run_study(spec, out, workers=2, chunk=1, progress=False))
    )
    others = {p.pid for p in multiprocessing.active_children()}  # a Dask cluster's, say
    runner.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(_chunk_files(out)) < 2:
        time.sleep(0.01)
    workers = [p for p in multiprocessing.active_children() if p.pid not in others]
    assert workers
    os.kill(workers[0].pid, signal.SIGKILL)
    runner.join(120)
    table = pd.read_parquet(out / "study.parquet")
    lost = set(table.loc[table["status"] == "lost", "index"])
    assert result["lost"] == len(lost) > 0 and "worker process died" in table["error"].max()
    done = _chunk_files(out)
    again = run_study(spec, out, workers=1, progress=False)
    assert again["lost"] == 0 and again["run_now"] == len(lost)
    table = pd.read_parquet(out / "study.parquet")
    assert sorted(table["index"]) == list(range(24)) and (table["status"] == "ok").all()
    assert all(_chunk_files(out)[n] == t for n, t in done.items())  # none rewritten


def test_a_study_of_split_runs_starts_no_more_threads_than_there_are_cores(tmp_path):
    from contactroll.study.cases import case_threads
    from contactroll.study.pool import default_workers, workers_for

    # Each case split over k threads: the cores shared out among whole cases.
    assert workers_for(1, available=8) == 8
    assert workers_for(2, available=8) == 4
    assert workers_for(3, available=8) == 2
    assert workers_for(0, available=8) == 1  # 0: each case takes every core
    assert workers_for(4, available=2) == 1
    one = _study(
        tmp_path,
        '[[parameter]]\nname = "drive.damping_constant"\nvalues = ["2000 N*s/m", "5 kN*s/m"]\n',
        name="one.toml",
    )
    assert case_threads(load_study(one)) == 1
    varied = _study(
        tmp_path, '[[parameter]]\nname = "time.threads"\nvalues = [1, 2]\n', name="varied.toml"
    )
    study = load_study(varied)
    assert case_threads(study) == 2
    summary = run_study(study, tmp_path / "out", progress=False)
    assert summary["ok"] == 2
    n = workers_for(2)
    assert n == max(1, default_workers() // 2)
    assert summary["where"] == ("this process" if n == 1 else f"{n} local processes")
