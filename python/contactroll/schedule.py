"""The schedule rule, shared with the core (crates/dynamics/src/simulation.rs): at which
sample a timed entry acts, and the set point in force at a time."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["SAMPLE_SNAP", "schedule_sample", "sample_in_force", "set_point_at"]

#: An instant within this fraction of a sample of a sample instant is that instant.
SAMPLE_SNAP = 1e-6


def schedule_sample(time: float, start: float, sample_time: float) -> int:
    """Sample (counted from ``start``) at which a schedule entry at ``time`` acts: the first
    sample instant at or after it, an entry within :data:`SAMPLE_SNAP` of a sample acting at
    that sample. Entries before ``start`` act at sample 0."""
    return max(0, math.ceil((time - start) / sample_time - SAMPLE_SNAP))


def sample_in_force(t: float, start: float, sample_time: float) -> float:
    """The last sample at or before time ``t`` (within :data:`SAMPLE_SNAP`): its set points
    are those in force at t (``inf`` for ``t = inf``)."""
    if math.isinf(t):
        return t
    return math.floor((t - start) / sample_time + SAMPLE_SNAP)


def set_point_at(core_config: dict, key: str, t: float = math.inf, default: Any = 0.0) -> Any:
    """The value of ``drive.<key>`` (``force_set``, ``damping_constant``, ``damping_enabled``)
    in force at time ``t`` (default: after the whole schedule): the drive's initial value,
    then every schedule entry acting at or before the sample of t (:func:`schedule_sample`,
    the core's rule), in time order."""
    value = core_config["drive"].get(key, default)
    time = core_config.get("time", {})
    start, ts = float(time.get("start", 0.0)), float(time.get("sample_time", 125e-6))
    k = sample_in_force(t, start, ts)
    for entry in sorted(core_config.get("schedule", []), key=lambda e: e["time"]):
        if schedule_sample(entry["time"], start, ts) <= k and entry.get(key) is not None:
            value = entry[key]
    return value
