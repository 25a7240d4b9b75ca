"""What a study collects per case, from the case's :class:`~contactroll.result.Result`
(its ``summary.json`` numbers): a metric name gives one or more table columns, each named
with its unit."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..result import Result

__all__ = ["METRICS", "metric_columns", "measure"]


def _bouncing(r: Result) -> dict[str, Any]:
    return {"bouncing": bool(r.summary["bouncing"]), "bounce_count": int(r.summary["bounce_count"])}


def _bouncing_fraction(r: Result) -> dict[str, Any]:
    """Time without contact over the time after the first touch."""
    t = r.scenario["time"]
    touch = r.summary.get("first_touch")
    span = t["end"] - (t["start"] if touch is None else touch)
    lost = float(r.summary["bounce_time_lost"])
    return {"bouncing_fraction": lost / span if span > 0 else math.nan}


def _largest_gap(r: Result) -> dict[str, Any]:
    event = r.summary.get("bounce_largest_gap")  # the event with the most negative delta
    return {"largest_gap_m": 0.0 if event is None else -float(event["min_delta"])}


def _nip_force_variation(r: Result) -> dict[str, Any]:
    """Largest deviation of the nip force from its mean in the analysis window."""
    return {"nip_force_variation_n": float(r.summary["peak_dynamic"]["f_nip"])}


def _amplitudes(r: Result) -> dict[str, Any]:
    """Largest dynamic displacement of the wound and contact roll in the analysis window."""
    peak = r.summary["peak_dynamic"]
    return {"amplitude_x_w_m": float(peak["x_w"]), "amplitude_x_cw_m": float(peak["x_cw"])}


def _dominant_frequencies(r: Result) -> dict[str, Any]:
    """The three strongest spectral peaks of x_cw in the analysis window (NaN if fewer)."""
    f = list(r.summary.get("dominant_frequencies_hz") or [])[:3]
    f += [math.nan] * (3 - len(f))
    return {f"dominant_frequency_{i + 1}_hz": float(x) for i, x in enumerate(f)}


def _margins(r: Result) -> dict[str, Any]:
    """The sampled damping loop's margins at the scenario's B_L (summary ``damping_loop``)."""
    loop = r.summary.get("damping_loop", {})
    return {
        "gain_margin_db": float(loop.get("gain_margin_db", math.nan)),
        "phase_margin_deg": float(loop.get("phase_margin_deg", math.nan)),
        "critical_damping_constant_n_s_per_m": float(
            loop.get("critical_damping_constant", math.nan)
        ),
    }


#: Metric name → (columns of a case, what they are).
METRICS: dict[str, tuple[Callable[[Result], dict[str, Any]], str]] = {
    "bouncing": (_bouncing, "lift-off after the first touch (bool) and the bounce count"),
    "bouncing_fraction": (_bouncing_fraction, "time without contact / time after first touch"),
    "largest_gap": (_largest_gap, "largest gap of a bounce, m (0 without bouncing)"),
    "nip_force_variation": (_nip_force_variation, "largest nip force less its mean, N"),
    "amplitudes": (_amplitudes, "largest dynamic x_w and x_cw in the analysis window, m"),
    "dominant_frequencies": (_dominant_frequencies, "three strongest peaks of x_cw, Hz"),
    "margins": (_margins, "gain and phase margin, critical B_L of the sampled damping loop"),
}


def measure(result: Result, metrics: tuple[str, ...]) -> dict[str, Any]:
    """The table columns of ``metrics`` for one case."""
    row: dict[str, Any] = {}
    for name in metrics:
        row.update(METRICS[name][0](result))
    return row


def metric_columns(metrics: tuple[str, ...]) -> list[str]:
    """The column names ``metrics`` give (for the rows of failed cases)."""
    from types import SimpleNamespace

    blank = SimpleNamespace(
        summary={
            "bouncing": False,
            "bounce_count": 0,
            "first_touch": 0.0,
            "bounce_time_lost": 0.0,
            "peak_dynamic": {"x_w": 0.0, "x_cw": 0.0, "f_nip": 0.0},
        },
        scenario={"time": {"start": 0.0, "end": 1.0}},
    )
    return [c for m in metrics for c in METRICS[m][0](blank)]  # type: ignore[arg-type]
