"""The summary of a run: the keys of ``summary.json`` (DESIGN.md §4).

``bouncing`` and ``bounce_events`` come from the stepper's located bounce events (not from the
recorded samples, which may miss a short lift-off). The full list goes to ``events.parquet``;
summary.json keeps the first :data:`MAX_LISTED_EVENTS` and a digest (count, time lost, largest
gap, last event, bouncing per diameter band) so it stays a few kB for any run length (see
docs/results.md). Peaks, RMS and the dominant frequencies are
taken over the analysis window; the eigenfrequencies are those of the linearised winder at the
middle of the analysis window with the damping in force there (none while it is disabled).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .analysis.spectrum import (
    aliased_excitations,
    amplitude_spectrum,
    dominant_peaks,
    window_slice,
)
from .scenario import wound_radius

__all__ = [
    "MAIN_SIGNALS",
    "MAX_LISTED_EVENTS",
    "build_summary",
    "bounce_events_after_touch",
    "bounce_event_table",
    "bounce_digest",
    "bouncing_by_diameter",
    "modal_summary",
]

#: Signals whose peak, peak-to-peak and RMS the summary reports (those recorded).
MAIN_SIGNALS = (
    "x_w",
    "x_cw",
    "x_s",
    "x_p",
    "delta",
    "f_nip",
    "f_mot",
    "f_d",
    "f_exc",
    "speed_act",
    "diff_speed",
)

#: How many dominant frequencies the summary lists.
N_DOMINANT = 5

#: How many bounce events summary.json lists (events.parquet holds all of them).
MAX_LISTED_EVENTS = 100

#: Diameter bands of the bouncing digest, from the run's start to its end diameter.
N_DIAMETER_BANDS = 10


def bounce_events_after_touch(
    events: Sequence[dict[str, float]], first_touch: float | None
) -> list[dict[str, float]]:
    """Bounce events (``delta < 0``) that start after the rolls first touched.

    Parameters
    ----------
    events : sequence of dict
        ``{"t_start", "t_end", "min_delta"}`` as located by the core.
    first_touch : float or None
        Time of first contact, s; ``None`` or NaN if the rolls never touched (then nothing
        counts as bouncing).

    Returns
    -------
    list of dict
        The events with ``min_delta < 0`` strictly (touching, ``delta = 0``, is not bouncing).
    """
    if first_touch is None or (isinstance(first_touch, float) and math.isnan(first_touch)):
        return []
    out = []
    for e in events:
        if e["min_delta"] < 0.0 and e["t_end"] >= first_touch:
            out.append(
                {
                    "t_start": float(e["t_start"]),
                    "t_end": float(e["t_end"]),
                    "min_delta": float(e["min_delta"]),
                    # distributed model: where along the width the deepest gap was (m)
                    **({"y_min": float(e["y_min"])} if "y_min" in e else {}),
                }
            )
    return out


def wound_radius_at(scenario: dict[str, Any], t: np.ndarray) -> np.ndarray:
    """Wound-roll radius R_W (m) at times ``t`` (s), :func:`contactroll.scenario.wound_radius`;
    NaN for a result whose scenario echo has no winding section."""
    if "core_radius" not in (scenario.get("winding") or {}):
        return np.full(np.shape(t), np.nan)
    return np.asarray(wound_radius(scenario, np.asarray(t, dtype=float)))


def bounce_event_table(
    events: Sequence[dict[str, float]], first_touch: float | None, scenario: dict[str, Any]
) -> list[dict[str, float]]:
    """The bounce events after first touch (:func:`bounce_events_after_touch`) with the
    wound-roll ``radius`` and ``diameter`` (m) at lift-off: the rows of events.parquet."""
    out = bounce_events_after_touch(events, first_touch)
    if out:
        r = wound_radius_at(scenario, np.array([e["t_start"] for e in out]))
        for e, ri in zip(out, r.tolist(), strict=True):
            e["radius"] = ri
            e["diameter"] = 2.0 * ri
    return out


def bouncing_by_diameter(
    t_start: np.ndarray,
    t_end: np.ndarray,
    time_edges: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Fraction of time bouncing and number of lift-offs in each band of a run.

    Parameters
    ----------
    t_start, t_end : ndarray
        Lift-off and touch-down times of the bounce events, s.
    time_edges : ndarray, shape (n + 1,)
        Increasing band edges in time, s (the times of the band's diameters).

    Returns
    -------
    fraction : ndarray, shape (n,)
        Time with ``delta < 0`` inside the band over the band's duration (0 for an empty band).
    count : ndarray of int, shape (n,)
        Events lifting off inside the band (the last band includes its end).
    """
    edges = np.asarray(time_edges, dtype=float)
    a = np.asarray(t_start, dtype=float)
    b = np.asarray(t_end, dtype=float)
    lo, hi = edges[:-1], edges[1:]
    # Time lost in a band: the overlap of the events with it (10⁵ events: a cumulative sum,
    # not a loop).
    order = np.argsort(a)
    a, b = a[order], b[order]
    cum = np.concatenate([[0.0], np.cumsum(b - a)])

    def lost_before(x: np.ndarray) -> np.ndarray:
        # Bouncing time before x: the events lifting off before x are whole but for the last
        # one, which may still be open at x (events do not overlap).
        i = np.searchsorted(a, x, side="right")
        k = np.maximum(i - 1, 0)
        last = np.clip(np.minimum(b[k], x) - a[k], 0.0, None)
        return np.where(i > 0, cum[k] + last, 0.0)

    lost = lost_before(hi) - lost_before(lo) if a.size else np.zeros(lo.shape)
    span = hi - lo
    fraction = np.divide(lost, span, out=np.zeros_like(span), where=span > 0)
    count = np.histogram(a, bins=edges)[0] if edges.size > 1 else np.zeros(0, dtype=int)
    return fraction, count


def bounce_digest(
    bounces: Sequence[dict[str, float]],
    t: np.ndarray,
    scenario: dict[str, Any],
    bands: int = N_DIAMETER_BANDS,
) -> dict[str, Any]:
    """The compact account of the bounce events kept in summary.json.

    Parameters
    ----------
    bounces : sequence of dict
        All bounce events (:func:`bounce_event_table`), in time order.
    t : ndarray
        Recorded times, s (the span of the run).
    scenario : dict
        The scenario in SI (winding, for the diameter bands).
    bands : int
        Number of diameter bands between the start and end diameter.

    Returns
    -------
    dict
        ``bounce_count``, ``bounce_time_lost`` (s, sum of the durations),
        ``bounce_largest_gap`` (the event with the most negative ``min_delta``, or None),
        ``bounce_last_event`` (or None) and ``bouncing_by_diameter`` (``diameter_edges`` (m),
        ``time_edges`` (s), ``fraction`` of time bouncing and ``count`` of lift-offs per band).
    """
    a = np.array([e["t_start"] for e in bounces], dtype=float)
    b = np.array([e["t_end"] for e in bounces], dtype=float)
    gaps = np.array([e["min_delta"] for e in bounces], dtype=float)
    t0, t1 = (float(t[0]), float(t[-1])) if t.size else (0.0, 0.0)
    d0, d1 = 2.0 * wound_radius_at(scenario, np.array([t0, t1]))
    if np.isfinite(d0) and np.isfinite(d1) and d1 > d0 * (1 + 1e-9):
        # Equal steps in diameter; the times from R² = R_core² + h·v·t/π (linear in R²).
        d_edges = np.linspace(d0, d1, bands + 1)
        frac = ((d_edges / 2) ** 2 - (d0 / 2) ** 2) / ((d1 / 2) ** 2 - (d0 / 2) ** 2)
        t_edges = t0 + frac * (t1 - t0)
        t_edges[-1] = np.nextafter(t1, math.inf)  # an event at the very end counts
    else:  # a frozen winding: one band, the whole run
        d_edges = np.array([d0, d1])
        t_edges = np.array([t0, np.nextafter(t1, math.inf)])
    fraction, count = bouncing_by_diameter(a, b, t_edges)
    t_edges[-1] = t1
    return {
        "bounce_count": len(bounces),
        "bounce_time_lost": float(np.sum(b - a)),
        "bounce_largest_gap": dict(bounces[int(np.argmin(gaps))]) if gaps.size else None,
        "bounce_last_event": dict(bounces[-1]) if bounces else None,
        "bouncing_by_diameter": {
            "diameter_edges": d_edges.tolist(),
            "time_edges": t_edges.tolist(),
            "fraction": fraction.tolist(),
            "count": [int(c) for c in count],
        },
    }


def modal_summary(a: np.ndarray) -> dict[str, list[float]]:
    """Damped eigenfrequencies and damping ratios of a continuous state matrix.

    Parameters
    ----------
    a : ndarray, shape (n, n)
        State matrix (``contactroll._core.Simulator.linearised``).

    Returns
    -------
    dict
        ``eigenfrequencies_hz``: imaginary parts / 2π of the underdamped pairs, ascending;
        ``damping_ratios``: ``-Re(λ) / |λ|`` of the same pairs;
        ``natural_frequencies_hz``: ``|λ| / 2π``.
    """
    lam = np.linalg.eigvals(np.asarray(a, dtype=float))
    scale = max(1.0, float(np.max(np.abs(lam)))) if lam.size else 1.0
    pairs = sorted((float(x.imag), float(x.real)) for x in lam if x.imag > 1e-9 * scale)
    return {
        "eigenfrequencies_hz": [im / (2 * math.pi) for im, _ in pairs],
        "damping_ratios": [-re / math.hypot(re, im) for im, re in pairs],
        "natural_frequencies_hz": [math.hypot(re, im) / (2 * math.pi) for im, re in pairs],
    }


def _analysis_window(scenario: dict[str, Any], t: np.ndarray) -> tuple[float, float]:
    w = (scenario.get("time") or {}).get("analysis_window")
    if w:
        return float(w[0]), float(w[1])
    return (float(t[0]), float(t[-1])) if t.size else (0.0, 0.0)


def _record_rate(scenario: dict[str, Any]) -> float:
    """Sample rate of the recording, Hz: 1 / (record.every · time.sample_time)."""
    try:
        return 1.0 / (float(scenario["time"]["sample_time"]) * int(scenario["record"]["every"]))
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return math.inf


def _delta_min_window(
    delta: np.ndarray, bounces: Sequence[dict[str, float]], t0: float, t1: float
) -> float | None:
    """The smallest penetration (m) inside the analysis window: of the recorded samples
    there and of the located bounce events overlapping it (a short lift-off between two
    samples counts too). ``None`` without samples or events there."""
    values = [float(e["min_delta"]) for e in bounces if e["t_end"] >= t0 and e["t_start"] <= t1]
    if delta.size:
        values.append(float(np.min(delta)))
    return min(values) if values else None


def _play_open_fraction(stats: dict[str, Any], scenario: dict[str, Any]) -> float | None:
    """Fraction of the simulated span the play of a conventional drive was open (the core
    counts it per sample); ``None`` without the count."""
    open_time = stats.get("play_open_time")
    t = scenario.get("time", {})
    if open_time is None or "end" not in t:
        return None
    return float(open_time) / (t["end"] - t.get("start", 0.0))


def dominant_frequencies(
    columns: dict[str, np.ndarray], scenario: dict[str, Any]
) -> tuple[list[float], list[float], list[str]]:
    """``summary.json``'s ``dominant_frequencies_hz`` and ``dominant_amplitudes_m`` (of
    ``x_cw`` in the analysis window, strongest first) and its aliasing ``warnings``."""
    t = np.asarray(columns.get("t", np.empty(0)), dtype=float)
    t0, t1 = _analysis_window(scenario, t)
    sl = window_slice(t, t0, t1)
    # Peaks closer than 3 bins are one Hann lobe; below 4 bins sits the leakage of the removed
    # trend (the retreat of the growing roll), not a vibration.
    freqs_hz: list[float] = []
    amps_m: list[float] = []
    tw = t[sl]
    # An excitation above the recording's Nyquist frequency folds into a false peak: no
    # dominant frequencies then, and a warning that says why.
    warnings = aliased_excitations(scenario.get("excitation", []), _record_rate(scenario), (t0, t1))
    if "x_cw" in columns and tw.size >= 16 and not warnings:
        try:
            f, a = amplitude_spectrum(tw, np.asarray(columns["x_cw"], dtype=float)[sl])
        except ValueError:
            f = a = None  # gaps between recording windows: no spectrum of this window
        if f is not None:
            df = float(f[1] - f[0])
            peaks = dominant_peaks(
                f, a, n=N_DOMINANT, min_separation_hz=3 * df, fmin=4 * df, rel_height=0.02
            )
            freqs_hz = [p[0] for p in peaks]
            amps_m = [p[1] for p in peaks]
    return freqs_hz, amps_m, warnings


def build_summary(
    columns: dict[str, np.ndarray],
    events: Sequence[dict[str, float]],
    stats: dict[str, Any],
    scenario: dict[str, Any],
    linearised: Callable[[float, bool], np.ndarray] | None = None,
) -> dict[str, Any]:
    """The summary of a run (the keys of summary.json apart from the scenario echo).

    Parameters
    ----------
    columns : dict of ndarray
        Recorded signals (``t`` and at least ``x_cw`` and ``delta``).
    events : sequence of dict
        Bounce events located by the core.
    stats : dict
        The core's statistics (``delta_min``, ``delta_max``, ``first_touch``, ...).
    scenario : dict
        The scenario in SI (for the analysis window).
    linearised : callable, optional
        ``linearised(t, damping)`` returning the state matrix; without it the eigenfrequency
        keys are empty lists.

    Returns
    -------
    dict
        ``bouncing``, ``bounce_events`` (the first :data:`MAX_LISTED_EVENTS`), the keys of
        :func:`bounce_digest`, ``first_touch``, ``delta_min``, ``delta_max`` (m),
        ``delta_min_window`` (m, inside the analysis window), ``analysis_window`` (s),
        ``peak``, ``peak_to_peak``, ``rms``, ``mean``, ``peak_dynamic``, ``rms_dynamic`` (per
        signal, in the analysis window, SI; the last two of the signal less its mean),
        ``dominant_frequencies_hz`` and ``dominant_amplitudes_m`` (of ``x_cw`` in the
        analysis window, strongest first), ``eigenfrequencies_hz``,
        ``damping_ratios``, ``natural_frequencies_hz``, ``eigen_time`` (s),
        ``force_limited_time`` (s), ``warnings`` (lines: an excitation aliased by the
        recording leaves the dominant frequencies empty and says so here), ``drive_tripped``
        (a drive went into its error state) and ``drive_trip_time`` (s, its first sample
        there; ``None`` without a trip), ``play_open_fraction`` (of the simulated span, the
        play of a conventional drive open; 0 for the linear motor).
    """
    t = np.asarray(columns.get("t", np.empty(0)), dtype=float)
    first_touch = stats.get("first_touch")
    bounces = bounce_event_table(events, first_touch, scenario)
    delta = np.asarray(columns.get("delta", np.empty(0)), dtype=float)
    delta_min = stats.get("delta_min", float(delta.min()) if delta.size else None)
    delta_max = stats.get("delta_max", float(delta.max()) if delta.size else None)

    t0, t1 = _analysis_window(scenario, t)
    sl = window_slice(t, t0, t1)
    peak, p2p, rms, mean, peak_dyn, rms_dyn = {}, {}, {}, {}, {}, {}
    for name in MAIN_SIGNALS:
        if name not in columns:
            continue
        x = np.asarray(columns[name], dtype=float)[sl]
        if x.size == 0:
            continue
        peak[name] = float(np.max(np.abs(x)))
        p2p[name] = float(np.ptp(x))
        rms[name] = float(np.sqrt(np.mean(x * x)))
        # The dynamic part, the mean removed: the vibration beside the static load.
        mean[name] = float(np.mean(x))
        peak_dyn[name] = float(np.max(np.abs(x - mean[name])))
        rms_dyn[name] = float(np.std(x))

    freqs_hz, amps_m, warnings = dominant_frequencies(columns, scenario)

    summary: dict[str, Any] = {
        "bouncing": bool(bounces),
        # The first events as DESIGN.md §4 lists them; radius and diameter are in events.parquet.
        "bounce_events": [
            {k: e[k] for k in ("t_start", "t_end", "min_delta")}
            for e in bounces[:MAX_LISTED_EVENTS]
        ],
        **bounce_digest(bounces, t, scenario),
        "first_touch": first_touch,
        "delta_min": delta_min,
        "delta_max": delta_max,
        "delta_min_window": _delta_min_window(delta[sl], bounces, t0, t1),
        "analysis_window": [t0, t1],
        "peak": peak,
        "peak_to_peak": p2p,
        "rms": rms,
        "mean": mean,
        "peak_dynamic": peak_dyn,
        "rms_dynamic": rms_dyn,
        "dominant_frequencies_hz": freqs_hz,
        "dominant_amplitudes_m": amps_m,
        "eigenfrequencies_hz": [],
        "damping_ratios": [],
        "natural_frequencies_hz": [],
        "eigen_time": 0.5 * (t0 + t1),
        "force_limited_time": stats.get("force_limited_time"),
        "warnings": warnings,
        # A drive in its error state delivers no force: the run is a trip, not a bounce.
        "drive_tripped": stats.get("drive_trip_time") is not None,
        "drive_trip_time": stats.get("drive_trip_time"),
        # A play that never opens cannot matter: the share of the run it was open.
        "play_open_fraction": _play_open_fraction(stats, scenario),
    }
    if linearised is not None:
        try:
            summary.update(modal_summary(linearised(0.5 * (t0 + t1), True)))
        except Exception as exc:  # noqa: BLE001 - keep the run; say why the modes are missing
            summary["eigen_error"] = " ".join(f"{type(exc).__name__}: {exc}".split())
    return summary
