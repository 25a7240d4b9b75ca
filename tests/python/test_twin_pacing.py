"""Pacing the core to the wall clock, and a short load test of the whole twin (the long one
is `make bench-twin`)."""

from __future__ import annotations

import asyncio
import json
import threading
import time

import pytest

from contactroll import _core
from contactroll.twin.pacing import Pacer


@pytest.fixture
def sim(small_scenario):
    cfg = small_scenario.to_core_config()
    cfg["record"] = {"every": 100, "windows": []}
    return _core.Simulation(json.dumps(cfg)), cfg["time"]["start"]


def _run_for(pacer: Pacer, seconds: float) -> float:
    started = time.perf_counter()
    pacer.start()
    time.sleep(seconds)
    pacer.stop()
    return time.perf_counter() - started


def test_simulated_time_follows_the_wall_clock_in_whole_batches(sim):
    core, t0 = sim
    pacer = Pacer(core, 125e-6, batch=0.002)
    wall = _run_for(pacer, 1.5)
    stats = pacer.stats()
    assert core.sample == stats["batches"] * 16, "every sample of every batch stepped"
    assert core.t == pytest.approx(t0 + core.sample * 125e-6, abs=1e-9)
    simulated = core.t - t0
    # At most `lead` ahead of the wall clock; behind only by what a loaded machine stalls.
    assert simulated <= wall + pacer.lead_batches * pacer.batch_wall_time + 1e-6
    assert simulated >= 0.8 * wall - 0.1, (simulated, wall, stats)


def test_time_scale_runs_the_simulated_time_faster(sim):
    core, t0 = sim
    pacer = Pacer(core, 125e-6, batch=0.002, time_scale=4.0)
    wall = _run_for(pacer, 1.0)
    assert 4.0 * wall * 0.7 - 0.1 <= core.t - t0 <= 4.0 * wall + 0.05


class _SlowCore:
    """Takes 3 ms of wall time per call: every 2 ms batch misses its deadline."""

    def __init__(self) -> None:
        self.sample = 0

    def step(self, n: int) -> int:
        time.sleep(0.003)
        self.sample += n
        return self.sample


def test_a_batch_finishing_after_its_interval_counts_as_missed():
    core = _SlowCore()
    pacer = Pacer(core, 125e-6, batch=0.002, lead=0.0)
    _run_for(pacer, 0.5)
    stats = pacer.stats()
    assert stats["missed_deadlines"] >= 0.5 * stats["batches"] > 0
    assert 0 < stats["missed_samples"] <= 16 * stats["missed_deadlines"]
    assert core.sample == 16 * stats["batches"], "late, but no sample skipped"


def test_a_diverging_core_stops_the_pacer_with_its_reason():
    class Diverging:
        def step(self, n):
            raise ArithmeticError("non-finite state at t = 1 s")

    pacer = Pacer(Diverging(), 125e-6)
    _run_for(pacer, 0.2)
    assert pacer.stats()["error"] == "non-finite state at t = 1 s"
    assert not pacer.running


def test_a_short_load_holds_every_controller_sample(small_scenario, tmp_path):
    """Four OPC UA clients subscribed at 10 Hz and an HMI websocket for 4 s once connected:
    no controller sample is dropped in simulated time; the wall-clock lateness is measured
    (printed with `pytest -s`); a shared 2-core machine may miss wall deadlines, counted."""
    pytest.importorskip("asyncua")
    httpx = pytest.importorskip("httpx")
    import websockets
    from twin_support import (
        PASSWORDS,
        TwinThread,
        client_certificate,
        subscribed_viewer,
        twin_config,
    )

    twin = TwinThread(small_scenario.to_core_config(), twin_config(tmp_path / "s", hmi=True))
    cert, key = client_certificate(tmp_path / "c", "load")
    twin.trust(cert)
    received = {"opcua": 0, "hmi": 0}
    stop = threading.Event()
    connected: list[str] = []

    async def opcua_client():
        def count():
            received["opcua"] += 1

        async def until_stopped():
            while not stop.is_set():
                await asyncio.sleep(0.1)

        await subscribed_viewer(
            twin.url, cert, key, count, lambda: connected.append("opcua"), until_stopped
        )

    async def hmi_client():
        http = httpx.AsyncClient(base_url=twin.running.hmi.url)
        await http.post("/api/login", json={"username": "victor", "password": PASSWORDS["victor"]})
        cookie = "; ".join(f"{k}={v}" for k, v in http.cookies.items())
        url = twin.running.hmi.url.replace("http", "ws") + "ws"
        async with websockets.connect(url, additional_headers={"Cookie": cookie}) as ws:
            connected.append("hmi")
            while not stop.is_set():
                await asyncio.wait_for(ws.recv(), 5)
                received["hmi"] += 1
        await http.aclose()

    async def load():
        tasks = [asyncio.create_task(opcua_client()) for _ in range(4)]
        tasks.append(asyncio.create_task(hmi_client()))
        while len(connected) < len(tasks):  # the handshakes (RSA) are not the steady load
            await asyncio.sleep(0.05)
        twin.running.pacer.reset_stats()
        await asyncio.sleep(4.0)
        stop.set()
        await asyncio.gather(*tasks)

    try:
        t0, s0 = twin.running.twin.sim.t, twin.running.twin.sim.sample
        asyncio.run(asyncio.wait_for(load(), 60))
    finally:
        twin.stop()
    stats = twin.running.pacer.stats()
    sim = twin.running.twin.sim
    print("short load:", json.dumps(stats))
    assert stats["error"] is None
    assert sim.sample == stats["batches"] * stats["samples_per_batch"]
    assert sim.t == pytest.approx(
        twin.running.twin.core_config["time"]["start"] + sim.sample * 125e-6, abs=1e-9
    ), "the controller sample time exact in simulated time"
    assert sim.sample - s0 > 0 and sim.t > t0
    assert received["opcua"] > 4 * 4 * 10, received  # 4 clients x 4 nodes x 10 Hz x 4 s, most
    assert received["hmi"] >= 40, received  # 10-20 Hz for 4 s
    assert stats["lateness_p50_ms"] < 5.0, stats
