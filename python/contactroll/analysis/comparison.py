"""The comparison of several runs (``contactroll compare``): one row of metrics per case —
fraction of time bouncing, largest gap, nip-force variation, contact-roll vibration, dominant
frequencies, the drive and its play — and the figures that set the cases side by side
(traces overlaid, metrics as bars, metrics against the backlash per drive and place).

Useful for any set of scenarios; the shipped study is ``scenarios/compare-drives/``
(docs/drive-comparison.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Case", "case_of", "METRICS", "metrics_table", "comparison_figures"]

#: Metric columns of the table after the case's identity: (name, unit, description).
METRICS = (
    ("bouncing_fraction", "1", "fraction of the run the rolls were apart (after first touch)"),
    ("bounce_count", "1", "lift-offs"),
    ("largest_gap", "m", "deepest gap of a bounce (0 without bouncing)"),
    ("f_nip_peak_to_peak", "N", "nip-force peak to peak in the analysis window"),
    ("f_nip_rms_variation", "N", "RMS of the nip force less its mean"),
    ("x_cw_amplitude", "m", "contact-roll vibration: amplitude of its strongest spectral line"),
    ("dominant_frequencies_hz", "Hz", "strongest lines of x_cw, strongest first"),
    ("play_open_fraction", "1", "fraction of the run the drive's play was open"),
)

#: Points of a trace kept for the overlaid figures.
TRACE_POINTS = 4000


@dataclass
class Case:
    """One compared run: its name, the drive's identity, its metrics and thinned traces."""

    name: str
    drive: dict[str, Any]
    metrics: dict[str, Any]
    traces: dict[str, np.ndarray] = field(default_factory=dict)
    wall_time_s: float = float("nan")


def case_of(name: str, result: Any) -> Case:
    """The :class:`Case` of a result (:class:`contactroll.result.Result`): metrics from its
    summary and events, traces of delta and nip force."""
    s = result.summary
    sc = result.scenario
    t = np.asarray(result.columns["t"], dtype=float)
    span = float(sc["time"]["end"] - sc["time"]["start"])
    gaps = [e["min_delta"] for e in (s.get("bounce_events") or [])]
    largest = s.get("bounce_largest_gap")
    if largest:
        gaps.append(largest["min_delta"])
    amps = s.get("dominant_amplitudes_m") or []
    metrics = {
        "bouncing_fraction": float(s.get("bounce_time_lost", 0.0)) / span,
        "bounce_count": int(s.get("bounce_count", 0)),
        "largest_gap": max(0.0, -min(gaps)) if gaps else 0.0,
        "f_nip_peak_to_peak": float(s["peak_to_peak"].get("f_nip", float("nan"))),
        "f_nip_rms_variation": float(s["rms_dynamic"].get("f_nip", float("nan"))),
        "x_cw_amplitude": float(amps[0]) if amps else float("nan"),
        "dominant_frequencies_hz": ", ".join(
            f"{f:.3g}" for f in (s.get("dominant_frequencies_hz") or [])[:3]
        ),
        "play_open_fraction": float(s.get("play_open_fraction") or 0.0),
    }
    d = sc["drive"]
    kind = d.get("type", "linear_motor")
    drive = {
        "drive_type": kind,
        "backlash": float(d.get("backlash", 0.0)) if kind != "linear_motor" else 0.0,
        "backlash_place": d.get("backlash_place", "") if kind != "linear_motor" else "",
        "damping_constant": float(d.get("damping_constant", 0.0)),
        "excitation": _excitation_label(sc.get("excitation", [])),
    }
    step = max(1, t.size // TRACE_POINTS)
    traces = {
        k: np.asarray(result.columns[k], dtype=float)[::step] for k in ("t", "delta", "f_nip")
    }
    wall = float(result.stats.get("wall_time_s", float("nan"))) if result.stats else float("nan")
    return Case(name, drive, metrics, traces, wall)


def _excitation_label(excitations: list[dict[str, Any]]) -> str:
    """Short text of a run's excitations (kind and amplitude or height)."""
    parts = []
    for e in excitations:
        size = e.get("amplitude", e.get("height"))
        parts.append(f"{e['kind']} {size:g}" if size is not None else e["kind"])
    return " + ".join(parts)


def metrics_table(cases: list[Case]) -> dict[str, list[Any]]:
    """The table, column by column: case, drive identity, metrics, wall time."""
    cols: dict[str, list[Any]] = {"case": [c.name for c in cases]}
    for key in ("drive_type", "backlash", "backlash_place", "damping_constant", "excitation"):
        cols[key] = [c.drive[key] for c in cases]
    for key, _, _ in METRICS:
        cols[key] = [c.metrics[key] for c in cases]
    cols["wall_time_s"] = [c.wall_time_s for c in cases]
    return cols


def _png(fig) -> bytes:
    from .plots_transfer_modal import figure_png

    return figure_png(fig)


def _traces_figure(cases: list[Case]) -> bytes:
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for i, c in enumerate(cases):
        kw = {"lw": 0.8, "color": f"C{i % 10}", "ls": ("-", "--", ":", "-.")[(i // 10) % 4]}
        a1.plot(c.traces["t"], 1e3 * c.traces["delta"], label=c.name, **kw)
        a2.plot(c.traces["t"], c.traces["f_nip"], **kw)
    a1.axhline(0.0, color="k", lw=0.6)
    a1.set_ylabel("penetration delta [mm]")
    a2.set_ylabel("nip force f_nip [N]")
    a2.set_xlabel("time t [s]")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a1.legend(fontsize=6, ncol=3, loc="lower left")
    fig.tight_layout()
    png = _png(fig)
    plt.close(fig)
    return png


def _bars_figure(cases: list[Case]) -> bytes:
    import matplotlib.pyplot as plt

    shown = [
        ("bouncing_fraction", "bouncing fraction [%]", 100.0),
        ("f_nip_peak_to_peak", "nip force peak to peak [N]", 1.0),
        ("f_nip_rms_variation", "nip force RMS variation [N]", 1.0),
        ("play_open_fraction", "play open [%]", 100.0),
    ]
    fig, axes = plt.subplots(1, len(shown), figsize=(12, 0.28 * len(cases) + 1.6), sharey=True)
    y = np.arange(len(cases))
    for ax, (key, label, scale) in zip(axes, shown, strict=True):
        ax.barh(y, [scale * c.metrics[key] for c in cases], color="C0")
        ax.set_xlabel(label, fontsize=8)
        ax.grid(axis="x", alpha=0.3)
    axes[0].set_yticks(y, [c.name for c in cases], fontsize=7)
    axes[0].invert_yaxis()
    fig.tight_layout()
    png = _png(fig)
    plt.close(fig)
    return png


def backlash_groups(cases: list[Case]) -> dict[tuple[str, str, str], list[Case]]:
    """Conventional-drive cases that differ only in the backlash: (excitation, type, place)
    → cases by growing backlash; a backlash-free case (0) joins every place of its type."""
    groups: dict[tuple[str, str, str], list[Case]] = {}
    conventional = [c for c in cases if c.drive["drive_type"] != "linear_motor"]
    places = {
        (c.drive["excitation"], c.drive["drive_type"], c.drive["backlash_place"])
        for c in conventional
        if c.drive["backlash"] > 0
    }
    for key in sorted(places):
        exc, kind, place = key
        members = [
            c
            for c in conventional
            if c.drive["excitation"] == exc
            and c.drive["drive_type"] == kind
            and (c.drive["backlash_place"] == place or c.drive["backlash"] == 0)
        ]
        # One case per backlash: the first of equal ones (the drive's damping constant, for
        # one, changes nothing on a conventional drive).
        by_backlash: dict[float, Case] = {}
        for c in members:
            by_backlash.setdefault(c.drive["backlash"], c)
        if len(by_backlash) > 1:
            groups[key] = [by_backlash[b] for b in sorted(by_backlash)]
    return groups


def _backlash_figure(groups: dict[tuple[str, str, str], list[Case]]) -> bytes:
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2 + 0.2 * len(groups)))
    for i, ((exc, kind, place), members) in enumerate(groups.items()):
        b = [1e3 * c.drive["backlash"] for c in members]
        label = f"{kind}, {place} ({exc})"
        kw = {"marker": "o", "color": f"C{i % 10}", "ls": ("-", "--")[(i // 10) % 2]}
        a1.plot(b, [100 * c.metrics["bouncing_fraction"] for c in members], label=label, **kw)
        a2.plot(b, [c.metrics["f_nip_rms_variation"] for c in members], **kw)
    a1.set_ylabel("bouncing fraction [%]")
    a2.set_ylabel("nip force RMS variation [N]")
    for a in (a1, a2):
        a.set_xlabel("backlash [mm]")
        a.grid(alpha=0.3)
    rows = (len(groups) + 1) // 2
    fig.legend(loc="lower center", ncol=2, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0.0, min(0.5, 0.045 * rows + 0.02), 1.0, 1.0))
    png = _png(fig)
    plt.close(fig)
    return png


def comparison_figures(cases: list[Case]) -> list[tuple[str, str, bytes]]:
    """(file name, caption, PNG) of the comparison report."""
    figures = [
        (
            "traces.png",
            "Penetration and nip force, every case on one time axis",
            _traces_figure(cases),
        ),
        ("metrics.png", "Metrics per case", _bars_figure(cases)),
    ]
    groups = backlash_groups(cases)
    if groups:
        figures.append(
            (
                "backlash.png",
                "Bouncing fraction and nip-force variation against backlash, per drive and place",
                _backlash_figure(groups),
            )
        )
    return figures
