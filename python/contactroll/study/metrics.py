"""What a study collects per case: a metric name gives one or more table columns, each named
with its unit. Each is the number ``summary.json`` would hold, computed from what the core
hands back for the case (``_core.run_measured``: the bounce events, the statistics and the
peaks of the columns in the analysis window, computed in the core as numpy would), so a case
pays only for the metrics asked for: only the spectrum decodes recorded columns (t, x_cw),
and the damping-loop margins build the case's sampled loop (several runs' worth)."""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cached_property
from typing import Any

import numpy as np

__all__ = ["METRICS", "CaseRun", "measure", "metric_columns", "core_request"]


class CaseRun:
    """One finished case: its core config and scenario in SI (``echo``, as
    ``Scenario.to_si_dict``), the core's output (what ``_core.run_measured`` gives) and, for
    a case built the full way, its :class:`~contactroll.scenario.Scenario` and compiled
    simulator (the margins need them)."""

    def __init__(
        self,
        echo: dict[str, Any],
        out: dict[str, Any],
        scenario: Any = None,
        sim: Any = None,
    ) -> None:
        self.echo, self.out, self.scenario, self.sim = echo, out, scenario, sim

    @cached_property
    def columns(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.out["columns"].items()}

    @cached_property
    def bounces(self) -> list[dict[str, Any]]:
        from ..summary import bounce_events_after_touch

        return bounce_events_after_touch(self.out["events"], self.out["stats"].get("first_touch"))

    def dynamic_peak(self, name: str) -> float:
        """Largest deviation from the mean in the analysis window (``peak_dynamic``), from
        the core."""
        return float(self.out["peaks"][name])

    @cached_property
    def damping_loop(self) -> dict[str, Any]:
        from ..simulate import damping_loop_summary, distributed_damping_loop

        t0, t1 = self.echo["time"]["analysis_window"]
        if self.scenario.model == "distributed":  # the two drives' in-phase and rocking loops
            return distributed_damping_loop(self.scenario, 0.5 * (t0 + t1))

        def linearised(t: float, damping: bool) -> np.ndarray:
            return np.asarray(self.sim.linearised(t, damping))

        return damping_loop_summary(self.scenario, 0.5 * (t0 + t1), linearised)


def _bouncing(r: CaseRun) -> dict[str, Any]:
    return {"bouncing": bool(r.bounces), "bounce_count": len(r.bounces)}


def _bouncing_fraction(r: CaseRun) -> dict[str, Any]:
    """Time without contact over the time after the first touch."""
    t = r.echo["time"]
    touch = r.out["stats"].get("first_touch")
    span = t["end"] - (t["start"] if touch is None else touch)
    lost = sum(e["t_end"] - e["t_start"] for e in r.bounces)
    return {"bouncing_fraction": float(lost / span) if span > 0 else math.nan}


def _largest_gap(r: CaseRun) -> dict[str, Any]:
    gap = max((-float(e["min_delta"]) for e in r.bounces), default=0.0)
    return {"largest_gap_m": gap}


def _nip_force_variation(r: CaseRun) -> dict[str, Any]:
    """Largest deviation of the nip force from its mean in the analysis window."""
    return {"nip_force_variation_n": r.dynamic_peak("f_nip")}


def _amplitudes(r: CaseRun) -> dict[str, Any]:
    """Largest dynamic displacement of the wound and contact roll in the analysis window."""
    return {"amplitude_x_w_m": r.dynamic_peak("x_w"), "amplitude_x_cw_m": r.dynamic_peak("x_cw")}


def _dominant_frequencies(r: CaseRun) -> dict[str, Any]:
    """The three strongest spectral peaks of x_cw in the analysis window (NaN if fewer)."""
    from ..summary import dominant_frequencies

    f = dominant_frequencies(r.columns, r.echo)[0][:3]
    f += [math.nan] * (3 - len(f))
    return {f"dominant_frequency_{i + 1}_hz": float(x) for i, x in enumerate(f)}


def _margins(r: CaseRun) -> dict[str, Any]:
    """The sampled damping loop's margins at the scenario's B_L (summary ``damping_loop``)."""
    loop = r.damping_loop
    return {
        "gain_margin_db": float(loop.get("gain_margin_db", math.nan)),
        "phase_margin_deg": float(loop.get("phase_margin_deg", math.nan)),
        "critical_damping_constant_n_s_per_m": float(
            loop.get("critical_damping_constant", math.nan)
        ),
    }


#: Metric name → (columns of a case, what they are).
METRICS: dict[str, tuple[Callable[[CaseRun], dict[str, Any]], str]] = {
    "bouncing": (_bouncing, "lift-off after the first touch (bool) and the bounce count"),
    "bouncing_fraction": (_bouncing_fraction, "time without contact / time after first touch"),
    "largest_gap": (_largest_gap, "largest gap of a bounce, m (0 without bouncing)"),
    "nip_force_variation": (_nip_force_variation, "largest nip force less its mean, N"),
    "amplitudes": (_amplitudes, "largest dynamic x_w and x_cw in the analysis window, m"),
    "dominant_frequencies": (_dominant_frequencies, "three strongest peaks of x_cw, Hz"),
    "margins": (_margins, "gain and phase margin, critical B_L of the sampled damping loop"),
}

#: The columns of each metric (the rows of failed cases hold NaN there).
_COLUMNS = {
    "bouncing": ["bouncing", "bounce_count"],
    "bouncing_fraction": ["bouncing_fraction"],
    "largest_gap": ["largest_gap_m"],
    "nip_force_variation": ["nip_force_variation_n"],
    "amplitudes": ["amplitude_x_w_m", "amplitude_x_cw_m"],
    "dominant_frequencies": [f"dominant_frequency_{i}_hz" for i in (1, 2, 3)],
    "margins": ["gain_margin_db", "phase_margin_deg", "critical_damping_constant_n_s_per_m"],
}


#: What each metric needs from the core: peaks of columns (computed there) and columns.
_PEAKS = {"nip_force_variation": ("f_nip",), "amplitudes": ("x_w", "x_cw")}
_READS = {"dominant_frequencies": ("t", "x_cw")}


def core_request(metrics: tuple[str, ...]) -> tuple[list[str], list[str]]:
    """The peaks and the columns ``_core.run_measured`` must give for ``metrics``."""
    peaks = [c for m in metrics for c in _PEAKS.get(m, ())]
    reads = [c for m in metrics for c in _READS.get(m, ())]
    return list(dict.fromkeys(peaks)), list(dict.fromkeys(reads))


def measure(run: CaseRun, metrics: tuple[str, ...]) -> dict[str, Any]:
    """The table columns of ``metrics`` for one case."""
    row: dict[str, Any] = {}
    for name in metrics:
        row.update(METRICS[name][0](run))
    return row


def metric_columns(metrics: tuple[str, ...]) -> list[str]:
    """The column names ``metrics`` give, in order."""
    return [c for m in metrics for c in _COLUMNS[m]]
