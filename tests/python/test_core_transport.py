"""What a study needs from the core and the scenario to spread cases over processes, threads
and Dask workers: scenarios travel by pickle, a run lets other threads run,
and many small cases go to the core in one call."""

from __future__ import annotations

import functools
import json
import pickle
import threading
import time

import pytest
from physics_configs import winder

from contactroll import _core, load_scenario
from contactroll.analysis.stability import critical_damping_constant, sampled_loop


def _long_run_config(seconds: float = 60.0) -> str:
    s = load_scenario("paper-winder")
    s = s.with_changes(
        {"time.end": s.time.start + seconds, "time.analysis_window": None, "record.every": 100}
    )
    return json.dumps(s.to_core_config(), allow_nan=False)


def _largest_stall_while(work) -> float:
    """The longest this thread waited between two loop turns while ``work`` ran in another
    thread (s): the whole of ``work`` if it holds the GIL throughout."""
    go, done = threading.Event(), threading.Event()

    def run():
        go.wait()
        work()
        done.set()

    worker = threading.Thread(target=run)
    worker.start()
    go.set()
    last, gap = time.perf_counter(), 0.0
    while not done.is_set():
        now = time.perf_counter()
        gap, last = max(gap, now - last), now
    worker.join()
    return gap


def test_scenario_with_excitation_and_schedule_survives_pickle(small_scenario):
    assert small_scenario.excitation and small_scenario.schedule
    back = pickle.loads(pickle.dumps(small_scenario))
    assert back.to_core_config() == small_scenario.to_core_config()
    assert back.source == small_scenario.source
    # What with_changes derives again (the nip tables of a material) still is derived.
    changed = back.with_changes({"drive.force_set": 4000.0})
    assert changed.drive.force_set == 4000.0


def test_a_distributed_scenario_with_a_shaft_and_a_profile_survives_pickle():
    from contactroll import load_scenario

    rocking = load_scenario("paper-winder-rocking")  # a taper and an off-middle knock
    back = pickle.loads(pickle.dumps(rocking))
    assert back == rocking
    assert back.to_core_config() == rocking.to_core_config()


def test_a_run_lets_other_threads_run():
    # Taking and giving back the GIL around the run stalls this loop for up to two of the
    # interpreter's switch intervals (5 ms each, `sys.getswitchinterval`): the run must be
    # far longer than that (600 s of winding, about 0.2 s; 60 s took 19 ms, too short).
    sim = _core.Simulator(_long_run_config(600.0))
    started = time.perf_counter()
    sim.run()
    alone = time.perf_counter() - started
    assert _largest_stall_while(sim.run) < 0.3 * alone
    # Holding the GIL for the run would stall this loop for the whole run.


def test_run_many_gives_what_run_gives_and_keeps_going_past_a_failure():
    good = _core.Simulator(_long_run_config(2.0))
    # Far above the sampled loop's limit, kicked: the run diverges (NumericalError).
    b_crit = critical_damping_constant(sampled_loop(winder(), 3500.0))
    cfg = winder(damping_constant=3 * b_crit)
    cfg["time"]["end"] = 3520.0
    cfg["excitation"] = [
        {"kind": "impulse", "target": "slider", "impulse": 1.0, "start": 3500.01, "duration": 1e-3}
    ]
    bad = _core.Simulator(json.dumps(cfg))
    out = _core.run_many([good, bad, good])
    single = good.run()
    assert isinstance(out[1], _core.NumericalError)
    for one in (out[0], out[2]):
        assert one["stats"]["n_samples"] == single["stats"]["n_samples"]
        assert (one["columns"]["delta"] == single["columns"]["delta"]).all()
        assert len(one["events"]) == len(single["events"])


@pytest.mark.parametrize("entry", ["run_many", "run_measured"])
def test_the_batch_entries_let_other_threads_run(entry):
    # Runs long enough (3 × 60 s of the winder, ~0.1 s) that a loaded machine's scheduling
    # stalls stay well below the bound; a held GIL would stall this thread for all of it.
    configs = [_long_run_config(60.0) for _ in range(3)]
    if entry == "run_many":
        sims = [_core.Simulator(c) for c in configs]
        work = functools.partial(_core.run_many, sims)
    else:
        work = functools.partial(_core.run_measured, configs, ["x_cw"], [])
    started = time.perf_counter()
    work()
    alone = time.perf_counter() - started
    assert _largest_stall_while(work) < 0.3 * alone


@pytest.mark.parametrize("bad", [[1], ["x"]])
def test_run_many_takes_simulators_only(bad):
    with pytest.raises(TypeError):
        _core.run_many(bad)


def test_a_distributed_run_lets_other_threads_run():
    from contactroll import load_scenario

    s = load_scenario("paper-winder-distributed")  # 6 s with the 10 Hz disturbance
    sim = _core.DistributedSimulator(json.dumps(s.to_core_config(), allow_nan=False))
    started = time.perf_counter()
    sim.run()
    alone = time.perf_counter() - started
    assert _largest_stall_while(sim.run) < 0.3 * alone
