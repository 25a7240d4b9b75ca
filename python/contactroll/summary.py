"""The summary of a run: the keys of ``summary.json`` (DESIGN.md §4).

``bouncing`` and ``bounce_events`` come from the stepper's located bounce events (not from the
recorded samples, which may miss a short lift-off); peaks, RMS and the dominant frequencies are
taken over the analysis window; the eigenfrequencies are those of the linearised winder at the
middle of the analysis window with the damping in force there (none while it is disabled).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .analysis.spectrum import amplitude_spectrum, dominant_peaks, window_slice

__all__ = ["MAIN_SIGNALS", "build_summary", "bounce_events_after_touch", "modal_summary"]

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
                }
            )
    return out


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
        ``bouncing``, ``bounce_events``, ``first_touch``, ``delta_min``, ``delta_max`` (m),
        ``analysis_window`` (s), ``peak``, ``peak_to_peak``, ``rms`` (per signal, in the
        analysis window, SI), ``dominant_frequencies_hz`` and ``dominant_amplitudes_m`` (of
        ``x_cw`` in the analysis window, strongest first), ``eigenfrequencies_hz``,
        ``damping_ratios``, ``natural_frequencies_hz``, ``eigen_time`` (s),
        ``force_limited_time`` (s), ``drive_tripped`` (a drive went into its error state) and
        ``drive_trip_time`` (s, its first sample there; ``None`` without a trip).
    """
    t = np.asarray(columns.get("t", np.empty(0)), dtype=float)
    first_touch = stats.get("first_touch")
    bounces = bounce_events_after_touch(events, first_touch)
    delta = np.asarray(columns.get("delta", np.empty(0)), dtype=float)
    delta_min = stats.get("delta_min", float(delta.min()) if delta.size else None)
    delta_max = stats.get("delta_max", float(delta.max()) if delta.size else None)

    t0, t1 = _analysis_window(scenario, t)
    sl = window_slice(t, t0, t1)
    peak, p2p, rms = {}, {}, {}
    for name in MAIN_SIGNALS:
        if name not in columns:
            continue
        x = np.asarray(columns[name], dtype=float)[sl]
        if x.size == 0:
            continue
        peak[name] = float(np.max(np.abs(x)))
        p2p[name] = float(np.ptp(x))
        rms[name] = float(np.sqrt(np.mean(x * x)))

    # Peaks closer than 3 bins are one Hann lobe; below 4 bins sits the leakage of the removed
    # trend (the retreat of the growing roll), not a vibration.
    freqs_hz: list[float] = []
    amps_m: list[float] = []
    tw = t[sl]
    if "x_cw" in columns and tw.size >= 16:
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

    summary: dict[str, Any] = {
        "bouncing": bool(bounces),
        "bounce_events": bounces,
        "first_touch": first_touch,
        "delta_min": delta_min,
        "delta_max": delta_max,
        "analysis_window": [t0, t1],
        "peak": peak,
        "peak_to_peak": p2p,
        "rms": rms,
        "dominant_frequencies_hz": freqs_hz,
        "dominant_amplitudes_m": amps_m,
        "eigenfrequencies_hz": [],
        "damping_ratios": [],
        "natural_frequencies_hz": [],
        "eigen_time": 0.5 * (t0 + t1),
        "force_limited_time": stats.get("force_limited_time"),
        # A drive in its error state delivers no force: the run is a trip, not a bounce.
        "drive_tripped": stats.get("drive_trip_time") is not None,
        "drive_trip_time": stats.get("drive_trip_time"),
    }
    if linearised is not None:
        try:
            summary.update(modal_summary(linearised(0.5 * (t0 + t1), True)))
        except Exception as exc:  # noqa: BLE001 - keep the run; say why the modes are missing
            summary["eigen_error"] = " ".join(f"{type(exc).__name__}: {exc}".split())
    return summary
