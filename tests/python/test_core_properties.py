"""Properties of the core over the parameter table's ranges (hypothesis): the noise and the
schedule count samples in integers at any winding time, and a lift-off is a bounce event
whatever the diameter and however the contact starts (pressing or exactly touching)."""

import json
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from physics_configs import winder, with_changes

from contactroll import _core
from contactroll.scenario import set_point_at

PROPERTY = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Winding times from the empty core to well past a two-hour winding.
START = st.floats(0.0, 5e4, allow_nan=False)
#: Controller sample times of the parameter table's range [1e-6, 0.01] s that a unit test
#: can afford to run a few hundred of.
SAMPLE_TIME = st.floats(5e-5, 1e-3, allow_nan=False)


def frozen_winder(start: float, sample_time: float, samples: int, **drive) -> dict:
    cfg = winder(**drive)
    cfg["time"] = {
        "start": start,
        "end": start + samples * sample_time,
        "sample_time": sample_time,
        "substeps": 4,
    }
    return cfg


def columns(cfg: dict) -> dict:
    return _core.Simulator(json.dumps(cfg)).run()["columns"]


@PROPERTY
@given(start=START, sample_time=SAMPLE_TIME, seed=st.integers(0, 2**32))
def test_noise_is_the_same_function_of_its_samples_at_any_winding_time(start, sample_time, seed):
    # The noise started at the run start is sample for sample the one started at 0 s: its
    # interval is counted, not derived from a float time whose round-off exceeds 1e-9 of a
    # sample after ~1000 s.
    def exc(t0):
        return {
            "kind": "noise",
            "target": "contact_roll",
            "amplitude": 100.0,
            "band": [5.0, 0.4 / sample_time],
            "seed": seed,
            "start": t0,
        }

    late = columns(with_changes(frozen_winder(start, sample_time, 300), excitation=[exc(start)]))
    ref = columns(with_changes(frozen_winder(0.0, sample_time, 300), excitation=[exc(0.0)]))
    scale = float(np.sqrt(np.mean(ref["f_exc"] ** 2)))
    # Up to the round-off of t within the interval (rate · ulp(t)).
    np.testing.assert_allclose(late["f_exc"], ref["f_exc"], rtol=0, atol=1e-6 * scale)


@PROPERTY
@given(
    start=START,
    sample_time=SAMPLE_TIME,
    sample=st.integers(1, 150),
    fraction=st.one_of(st.just(0.0), st.floats(1e-3, 1 - 1e-3)),
    ulps=st.integers(-2, 2),
)
def test_a_schedule_entry_acts_at_the_first_sample_at_or_after_its_time(
    start, sample_time, sample, fraction, ulps
):
    # An entry on a sample instant (up to a few ulps of the float time) acts at that sample;
    # between two instants, at the next one. Core, its set_points() and Python's set_point_at
    # agree sample for sample.
    time = start + (sample + fraction) * sample_time
    for _ in range(abs(ulps)):
        time = math.nextafter(time, math.copysign(math.inf, ulps))
    cfg = frozen_winder(start, sample_time, sample + 5, force_set=3000.0)
    cfg["schedule"] = [{"time": time, "force_set": 4000.0}]
    sim = _core.Simulator(json.dumps(cfg))
    cols = sim.run()["columns"]
    acts = sample if fraction == 0.0 else sample + 1
    f_set = cols["f_set"]
    assert f_set[acts - 1] == 3000.0 and f_set[acts] == 4000.0, (acts, f_set[: acts + 2])
    for t, f in zip(cols["t"], f_set, strict=True):
        assert set_point_at(cfg, "force_set", float(t)) == f
        assert sim.set_points(float(t))["force_set"] == f


@PROPERTY
@given(
    start=st.floats(0.0, 1e4, allow_nan=False),
    core_radius=st.floats(0.05, 1.0),
    mill_roll_mass=st.floats(500.0, 2e4),
    force_set=st.one_of(st.just(0.0), st.floats(100.0, 3000.0)),
    pull=st.floats(1.5, 5.0),
)
def test_a_lift_off_is_a_bounce_event_from_pressing_or_exact_touching(
    start, core_radius, mill_roll_mass, force_set, pull
):
    # A pull on the contact roll beyond the pressing force opens the nip. Whether the run
    # starts pressing or exactly touching (no force: delta = 0), every recorded sample with
    # delta below the round-off band lies inside a located bounce event.
    sample_time = 125e-6
    cfg = frozen_winder(start, sample_time, 1200, force_set=force_set, damping_constant=0.0)
    cfg["winding"]["core_radius"] = core_radius
    cfg["plant"]["mill_roll_mass"] = mill_roll_mass
    t_pull = start + 200 * sample_time
    cfg["excitation"] = [
        {
            "kind": "step",
            "target": "contact_roll",
            "amplitude": pull * max(force_set, 1000.0),
            "start": t_pull,
            "stop": t_pull + 0.05,
        }
    ]
    out = _core.Simulator(json.dumps(cfg)).run()
    t, delta = out["columns"]["t"], out["columns"]["delta"]
    events = out["events"]
    assert events, "the pull opens the nip"
    assert t_pull - sample_time <= events[0]["t_start"] <= t_pull + 0.05
    for ti in t[delta < -1e-9]:
        assert any(e["t_start"] <= ti <= e["t_end"] for e in events), ti
    assert out["stats"]["delta_min"] <= min(e["min_delta"] for e in events)
