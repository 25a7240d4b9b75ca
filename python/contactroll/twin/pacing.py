"""Pacing the native core to the wall clock.

The core steps in batches of ``n`` controller samples (the sample time stays exact in
simulated time: the batch only groups samples). Batch ``i`` covers the simulated interval
``[i·n·Ts, (i+1)·n·Ts]`` (on the wall clock scaled by ``time_scale``); it may be computed up
to ``lead`` ahead (default 50 ms, one period of the servers' 20 Hz publishing: the simulated
time runs at most that much ahead of the wall clock) and must be done when the wall clock
reaches the end of its own interval: its deadline. The pacer sleeps until a batch is due, steps
it with the GIL released, and measures

- the lateness of each batch: how long after its due instant it started (scheduler jitter,
  the GIL held by the servers' thread),
- a missed deadline: a batch finished after the end of its interval, with the number of its
  controller samples that were late (``missed_samples``).

A pacer more than ``resync_after`` behind (a suspended process) starts a new time base instead
of racing to catch up, and counts it.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["Pacer"]


class Pacer:
    """Steps ``sim`` (a ``contactroll._core.Simulation``) in real time in a thread of its own."""

    def __init__(
        self,
        sim: Any,
        sample_time: float,
        batch: float = 0.002,
        time_scale: float = 1.0,
        lead: float = 0.05,
        resync_after: float = 1.0,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        if not (math.isfinite(time_scale) and time_scale > 0):
            raise ValueError(f"time_scale: {time_scale} is outside the allowed range (0, inf)")
        self.sim = sim
        self.sample_time = sample_time
        self.samples_per_batch = max(1, round(batch / sample_time))
        self.time_scale = time_scale
        #: Batches that may be computed ahead of their interval (wall-clock stalls shorter
        #: than the lead, a GIL held by the servers, cost no deadline).
        self.lead_batches = max(1, round(lead / (self.samples_per_batch * sample_time)))
        self.resync_after = resync_after
        self._clock = clock
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.batches = 0
        self.missed_deadlines = 0
        self.missed_samples = 0
        self.resyncs = 0
        self.error: str | None = None
        self._lateness: deque[float] = deque(maxlen=100_000)
        self._lock = threading.Lock()

    @property
    def batch_wall_time(self) -> float:
        """Wall-clock seconds one batch covers."""
        return self.samples_per_batch * self.sample_time / self.time_scale

    def start(self) -> None:
        self._thread = threading.Thread(target=self.run, name="contactroll-pacer", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def run(self) -> None:
        n, period = self.samples_per_batch, self.batch_wall_time
        base, done = self._clock(), 0
        while not self._stop.is_set():
            # Batch `done` may start once the wall clock is within the lead of its end (the
            # simulated time then runs at most `lead` ahead); its deadline is its end.
            due = base + max(0, done + 1 - self.lead_batches) * period
            wait = due - self._clock()
            if wait > 0 and self._stop.wait(wait):
                break
            woke = self._clock()
            if woke - due > self.resync_after + self.lead_batches * period:
                base, done, due = woke, 0, woke
                self.resyncs += 1
            try:
                self.sim.step(n)
            except Exception as exc:  # a diverging state: stop stepping, keep serving
                self.error = " ".join(str(exc).split())
                break
            done += 1
            finished = self._clock()
            late_by = finished - (base + done * period)
            with self._lock:
                self.batches += 1
                self._lateness.append(woke - due)
                if late_by > 0:
                    self.missed_deadlines += 1
                    self.missed_samples += min(n, math.ceil(late_by / (period / n)))

    def reset_stats(self) -> None:
        """Start a new measurement window (after clients connected, say)."""
        with self._lock:
            self.missed_deadlines = self.missed_samples = 0
            self._lateness.clear()

    def stats(self) -> dict[str, Any]:
        """Counts and lateness percentiles (ms) so far."""
        with self._lock:
            late = np.array(self._lateness) * 1e3
            out: dict[str, Any] = {
                "batches": self.batches,
                "samples_per_batch": self.samples_per_batch,
                "missed_deadlines": self.missed_deadlines,
                "missed_samples": self.missed_samples,
                "resyncs": self.resyncs,
                "error": self.error,
            }
        for p in (50, 90, 99, 100):
            out[f"lateness_p{p}_ms"] = float(np.percentile(late, p)) if late.size else 0.0
        return out
