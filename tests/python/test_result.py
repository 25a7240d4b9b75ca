"""Results round-trip through their directory, and saving is atomic."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from contactroll import Result
from contactroll.result import ResultDirError


def fake_result() -> Result:
    t = np.linspace(0.0, 1.0, 1001)
    cols = {
        "t": t,
        "x_cw": 1e-4 * np.sin(2 * np.pi * 10 * t),
        "delta": 2e-5 + 1e-5 * np.cos(2 * np.pi * 10 * t),
        "f_nip": 3000.0 + 100 * np.sin(t),
    }
    events = [
        {
            "t_start": 0.2,
            "t_end": 0.25,
            "min_delta": -1e-6,
            "radius": 0.4,
            "diameter": 0.8,
            "open": False,
        }
    ]
    stats = {"delta_min": -1e-6, "delta_max": 3e-5, "first_touch": 0.0, "n_samples": 1001}
    scenario = {"name": "fake", "drive": {"peak_force": math.inf, "force_set": 3000.0}}
    summary = {"bouncing": True, "bounce_events": events, "dominant_frequencies_hz": [10.0]}
    return Result(cols, events, stats, scenario, summary)


def test_save_load_round_trip(tmp_path):
    r = fake_result()
    out = r.save(tmp_path / "run")
    assert sorted(p.name for p in out.iterdir()) == [
        "contactroll-manifest.json",
        "events.parquet",
        "summary.json",
        "timeseries.parquet",
    ]
    back = Result.load(out)
    assert set(back.columns) == set(r.columns)
    for k in r.columns:
        np.testing.assert_array_equal(back.columns[k], r.columns[k])
    assert back.events == r.events
    assert back.stats == r.stats
    assert back.scenario["drive"]["peak_force"] == math.inf  # 1e300 in JSON, inf again
    assert back.summary["bouncing"] is True
    doc = json.loads((out / "summary.json").read_text())
    assert doc["scenario"]["drive"]["peak_force"] == 1e300
    assert {"bouncing", "bounce_events", "stats", "scenario"} <= set(doc)


def test_to_pandas_has_t_first():
    df = fake_result().to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns)[0] == "t" and len(df) == 1001


def test_failure_mid_write_leaves_no_directory(tmp_path):
    def crash(result, tmp):
        assert (tmp / "timeseries.parquet").exists()  # half written at this point
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        fake_result().save(tmp_path / "run", extra_writers=[crash])
    assert list(tmp_path.iterdir()) == []  # neither the result nor a temporary sibling


def test_failure_keeps_an_earlier_result_intact(tmp_path):
    fake_result().save(tmp_path / "run")
    before = (tmp_path / "run" / "summary.json").read_text()

    def crash(result, tmp):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        fake_result().save(tmp_path / "run", extra_writers=[crash])
    assert (tmp_path / "run" / "summary.json").read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_an_earlier_result_is_replaced(tmp_path):
    fake_result().save(tmp_path / "run")
    r = fake_result()
    r.summary["bouncing"] = False
    r.save(tmp_path / "run")
    assert Result.load(tmp_path / "run").summary["bouncing"] is False
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_a_directory_that_is_not_a_result_is_not_replaced(tmp_path):
    (tmp_path / "home").mkdir()
    (tmp_path / "home" / "thesis.tex").write_text("precious")
    with pytest.raises(ResultDirError, match="not a contactroll result"):
        fake_result().save(tmp_path / "home")
    assert (tmp_path / "home" / "thesis.tex").read_text() == "precious"


def test_load_of_a_non_result_is_a_clear_error(tmp_path):
    with pytest.raises(ResultDirError, match="not a contactroll result"):
        Result.load(tmp_path)


def test_a_result_without_events_parquet_still_loads_with_the_summary_events(tmp_path):
    out = fake_result().save(tmp_path / "run")
    # A result of an earlier contactroll: neither events.parquet nor a manifest.
    (out / "events.parquet").unlink()
    (out / "contactroll-manifest.json").unlink()
    back = Result.load(out)
    assert [e["t_start"] for e in back.events] == [0.2]


def test_events_parquet_holds_every_event_with_si_columns(tmp_path):
    import pyarrow.parquet as pq

    r = fake_result()
    r.events = [
        {
            "t_start": 0.1 * i,
            "t_end": 0.1 * i + 0.01,
            "min_delta": -1e-6 * i,
            "radius": 0.4,
            "diameter": 0.8,
        }
        for i in range(1, 501)
    ]
    out = r.save(tmp_path / "run")
    table = pq.read_table(out / "events.parquet")
    assert table.column_names[:5] == ["t_start", "t_end", "min_delta", "radius", "diameter"]
    assert table.num_rows == 500
    assert len(json.loads((out / "summary.json").read_text())["bounce_events"]) == 1
    assert Result.load(out).events == r.events
