"""A long lumped run split in time over threads (`time.threads`): the same result as the
sequential run to round-off, the split reported in the stats and summary.json, the field
validated at the edge (docs/design.md, "Split runs")."""

import copy
import json
import tomllib

import numpy as np
import pytest
from physics_configs import run, winder

import contactroll
from contactroll import ScenarioError
from contactroll.scenario import Scenario


def growing_winder(threads: int) -> dict:
    """The four-mass winder growing from 3000 to 3200 s with a 10 Hz sine: long enough for
    two segments of the plant's 60 s warm-up (no finite continuous force limit)."""
    cfg = winder()
    cfg["winding"]["frozen"] = False
    cfg["time"].update(start=3000.0, end=3200.0, stepper="auto", threads=threads)
    cfg["record"] = {"every": 80, "windows": []}
    cfg["excitation"] = [
        {"kind": "sine", "target": "contact_roll", "amplitude": 1000.0, "frequency": 10.0}
    ]
    return cfg


def test_a_split_run_equals_the_sequential_run_and_says_how_it_was_split():
    seq = run(growing_winder(1))
    split = run(growing_winder(2))
    s = split["stats"]
    assert seq["stats"]["threads"] == 1 and seq["stats"]["joins"] == []
    assert s["threads"] == 2 and s["joins_refused"] == 0
    (join,) = s["joins"]
    assert 3100.0 < join < 3140.0, join  # balanced: (200 + 60) / 2 s into the run
    assert 0.0 <= s["join_difference"] <= 1e-12
    assert seq["events"] == split["events"]
    t = seq["columns"]["t"]
    before = t < join
    for name in ("x_cw", "x_s", "delta", "f_nip", "f_mot", "speed_act"):
        a, b = seq["columns"][name], split["columns"][name]
        assert np.array_equal(a[before], b[before]), name
        assert np.max(np.abs(a - b)) <= 1e-9 * np.ptp(a), name
    for key in ("delta_min", "delta_max", "n_samples", "first_touch", "exact_samples"):
        assert split["stats"][key] == pytest.approx(seq["stats"][key], rel=1e-9, abs=1e-15), key


def test_summary_json_carries_how_the_run_was_split(small_toml):
    with open(small_toml, "rb") as fh:
        data = tomllib.load(fh)
    doc = contactroll.simulate(Scenario.from_dict(data)).summary_document()
    stats = json.loads(json.dumps(doc))["stats"]
    assert stats["threads"] == 1
    assert stats["joins"] == [] and stats["joins_refused"] == 0
    assert stats["join_difference"] == 0.0


@pytest.mark.parametrize("threads", [-1, 65, 1.5])
def test_time_threads_outside_its_range_is_refused_naming_the_field(small_toml, threads):
    with open(small_toml, "rb") as fh:
        data = tomllib.load(fh)
    data = copy.deepcopy(data)
    data.setdefault("time", {})["threads"] = threads
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data)
    assert info.value.field == "time.threads"
    assert str(threads) in str(info.value)


def test_time_threads_reaches_the_core():
    cfg = growing_winder(0)
    cfg["time"]["end"] = 3001.0  # a second: too short to split, sequential
    out = run(cfg)
    assert out["stats"]["threads"] == 1
