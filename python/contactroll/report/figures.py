"""The report's figures, drawn with matplotlib's Agg backend into PNG bytes.

Displacements are shown in mm and forces in kN, as in the paper's figures; the bouncing
intervals (``delta < 0`` after first touch, as located by the stepper) are shaded.
"""

from __future__ import annotations

import io
import math
import sys
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")  # for pyplot where other figures use it (the report's do not)
import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..analysis.spectrum import amplitude_spectrum, window_slice  # noqa: E402
from ..result import Result  # noqa: E402
from .envelope import PIXELS, merge_intervals, plot_envelope  # noqa: E402

__all__ = [
    "subplots",
    "displacement_figure",
    "window_figure",
    "force_figure",
    "drive_figure",
    "spectrum_figure",
    "plot_envelope",
    "retreat",
    "retreat_hides_vibration",
]

_BOUNCE_COLOR = "#d62728"


def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], **kwargs):
    """``pyplot.subplots`` on a Figure drawn by Agg directly: without pyplot's import (0.03 s)
    and the figure manager it makes for every figure; the same pixels."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def _legend(ax, **kwargs) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kwargs)


def title_above(fig, text: str) -> None:
    """A figure title in the top margin: above a secondary (time) axis, where an axes title
    would be placed by measuring every tick label of that axis on each draw."""
    fig.suptitle(text, fontsize=10, y=1.0 - 0.08 / fig.get_figheight(), va="top")


def fit_margins(
    fig,
    top: float = 0.35,
    bottom: float = 0.55,
    left: float = 0.85,
    right: float = 0.2,
    gap: float = 0.15,
) -> None:
    """Place the axes with fixed margins in inches (title, tick labels and axis labels of the
    report's figures fit in them) instead of ``tight_layout``, which measures every text and
    took 40 % of the drawing time of a report. ``gap`` separates stacked panels."""
    w, h = fig.get_size_inches()
    rows = fig.axes[0].get_subplotspec().get_gridspec().nrows if fig.axes else 1
    height = (h - top - bottom - (rows - 1) * gap) / rows
    fig.subplots_adjust(
        left=left / w,
        right=1 - right / w,
        bottom=bottom / h,
        top=1 - top / h,
        hspace=gap / height if rows > 1 else 0.2,
    )


def _fewer_ticks(fig, bins: int = 5) -> None:
    """At most ``bins`` + 1 major ticks on each axis with matplotlib's automatic locator
    (about 9 on a 10-inch axis otherwise): creating and drawing the ticks and their labels is
    half of a figure's drawing time, and this makes a report's figures 25 % faster."""
    from matplotlib.ticker import AutoLocator

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            locator = axis.get_major_locator()
            if type(locator) is AutoLocator:
                locator.set_params(nbins=bins)


def _png(fig) -> bytes:
    _fewer_ticks(fig)
    buf = io.BytesIO()
    # zlib level 1: a third of the encoding time of the default 6, files ~25 % larger.
    fig.savefig(buf, format="png", dpi=110, pil_kwargs={"compress_level": 1})
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:  # a figure of pyplot's (an analysis's): let it go
        pyplot.close(fig)
    return buf.getvalue()


def bounce_events_of(result: Result) -> list[dict]:
    """Every bounce event of a result (events.parquet), else the summary's list."""
    return result.events or result.summary.get("bounce_events", [])


def _shade_bounces(ax, events: Sequence[dict], label: bool, span: float | None = None) -> None:
    """Shade the bouncing intervals as one collection, events closer than a pixel of the axis
    joined (a winding has 10⁴ of them)."""
    if not events:
        return
    a = np.array([e["t_start"] for e in events], dtype=float)
    b = np.array([e["t_end"] for e in events], dtype=float)
    shade_intervals(ax, a, b, label="bouncing (delta < 0)" if label else None, span=span)


def shade_intervals(
    ax, a: np.ndarray, b: np.ndarray, label: str | None, span: float | None = None
) -> None:
    """Shade x-intervals ``[a, b]`` over the full height of ``ax``, those closer than a pixel
    of ``span`` (default: the x range drawn) joined."""
    if span is None:
        lo, hi = ax.get_xlim() if ax.has_data() else (float(np.min(a)), float(np.max(b)))
        span = hi - lo
    a, b = merge_intervals(a, b, min_gap=span / PIXELS)
    ax.broken_barh(
        list(zip(a, b - a, strict=True)),
        (0.0, 1.0),
        transform=ax.get_xaxis_transform(),
        color=_BOUNCE_COLOR,
        alpha=0.18,
        lw=0,
        label=label,
    )


def _shade_window(ax, result: Result) -> None:
    w = result.summary.get("analysis_window")
    if w and result.t.size and (w[0] > result.t[0] or w[1] < result.t[-1]):
        ax.axvspan(w[0], w[1], color="0.5", alpha=0.08, lw=0, label="analysis window")


def retreat(columns: dict[str, np.ndarray]) -> np.ndarray | None:
    """The retreat of the contact roll as the wound roll grows, ``R_W(t) − R_W(t0)`` (m), from
    the recorded ``radius``; ``None`` if not recorded."""
    r = columns.get("radius")
    return None if r is None or r.size == 0 else np.asarray(r, dtype=float) - float(r[0])


def retreat_hides_vibration(columns: dict[str, np.ndarray]) -> bool:
    """Whether the retreat of the growing roll is larger than the vibration of ``x_cw``
    around it, so a plot of ``x_cw`` shows the retreat and hides the vibration."""
    back = retreat(columns)
    if back is None or "x_cw" not in columns or columns["x_cw"].size < 2:
        return False
    return float(np.ptp(back)) > float(np.ptp(columns["x_cw"] - back))


def displacement_figure(result: Result) -> bytes:
    """Displacements ``x_w``, ``x_cw`` and penetration ``delta`` over time, in mm (PNG). When
    the retreat of the growing roll outweighs the vibration, a middle panel shows the
    dynamic part ``x_cw − (R_W − R_W0)`` as well."""
    c = result.columns
    events = bounce_events_of(result)
    dynamic = retreat_hides_vibration(c)
    if dynamic:
        fig, (ax1, axd, ax2) = subplots(3, 1, figsize=(10, 8.6), sharex=True)
        t, x = plot_envelope(c["t"], c["x_cw"] - retreat(c))
        axd.plot(t, x * 1e3, lw=0.8, color="tab:orange", label="x_cw − ΔR_W")
        _shade_bounces(axd, events, label=False)
        axd.set_ylabel("x_cw − ΔR_W [mm]")
        axd.set_title("Contact-roll vibration: the retreat of the growing roll removed", y=1.0)
        axd.grid(True, alpha=0.3)
    else:
        fig, (ax1, ax2) = subplots(2, 1, figsize=(10, 6.2), sharex=True)
    for name, label, color in (
        ("x_w", "x_w wound roll", "tab:blue"),
        ("x_cw", "x_cw contact roll", "tab:orange"),
    ):
        if name in c:
            t, x = plot_envelope(c["t"], c[name])
            ax1.plot(t, x * 1e3, lw=0.8, color=color, label=label)
    if "u_surface" in c and np.any(c["u_surface"] != 0.0):
        t, x = plot_envelope(c["t"], c["u_surface"])
        ax1.plot(t, x * 1e3, lw=0.7, color="0.45", label="u_surface roll-surface input")
    _shade_bounces(ax1, events, label=True)
    _shade_window(ax1, result)
    ax1.set_ylabel("displacement [mm]")
    ax1.set_title("Displacements from the initial equilibrium", y=1.0)
    ax1.grid(True, alpha=0.3)
    _legend(ax1, loc="best", fontsize=8)
    if "delta" in c:
        t, x = plot_envelope(c["t"], c["delta"])
        ax2.plot(t, x * 1e3, lw=0.8, color="tab:green", label="delta penetration")
    ax2.axhline(0.0, color="k", lw=0.8, ls="--", label="delta = 0 (touching)")
    _shade_bounces(ax2, events, label=True)
    ax2.set_ylabel("delta [mm]")
    ax2.set_xlabel("time t [s]")
    ax2.set_title("Penetration delta = (R_W + R_CW) - A_d  (> 0 pressing, < 0 bouncing)", y=1.0)
    ax2.grid(True, alpha=0.3)
    _legend(ax2, loc="best", fontsize=8)
    ax2.ticklabel_format(axis="x", useOffset=False)
    fit_margins(fig, gap=0.45)  # the lower panel has a title
    return _png(fig)


def window_figure(result: Result) -> bytes | None:
    """``x_cw`` and ``delta`` inside the analysis window, in mm (PNG), as paper Fig. 6.

    Drawn only when the window is a small part of the recorded span (a long winding), where the
    overview hides the oscillation; returns ``None`` otherwise.
    """
    c = result.columns
    w = result.summary.get("analysis_window")
    t_all = c["t"]
    if not w or t_all.size < 2 or "x_cw" not in c:
        return None
    if (w[1] - w[0]) > 0.6 * (t_all[-1] - t_all[0]):
        return None
    sl = window_slice(t_all, w[0], w[1])
    if t_all[sl].size < 2:
        return None
    t = t_all[sl]
    events = [e for e in bounce_events_of(result) if e["t_end"] >= w[0] and e["t_start"] <= w[1]]
    fig, ax = subplots(figsize=(10, 4.2))
    for name, label, color in (
        ("x_cw", "x_cw contact roll", "tab:orange"),
        ("x_w", "x_w wound roll", "tab:blue"),
        ("delta", "delta penetration", "tab:green"),
    ):
        if name in c:
            tt, x = plot_envelope(t, c[name][sl])
            ax.plot(tt, x * 1e3, lw=0.9, color=color, label=label)
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    _shade_bounces(ax, events, label=True)
    ax.set_xlim(w[0], w[1])
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("displacement [mm]")
    ax.set_title(f"Analysis window {w[0]:g} to {w[1]:g} s", y=1.0)
    ax.grid(True, alpha=0.3)
    _legend(ax, loc="best", fontsize=8)
    ax.ticklabel_format(axis="x", useOffset=False)
    fit_margins(fig)
    return _png(fig)


def force_figure(result: Result) -> bytes:
    """Motor force, nip force, damping and excitation force over time, in kN (PNG)."""
    c = result.columns
    events = bounce_events_of(result)
    fig, ax = subplots(figsize=(10, 4.2))
    for name, label, color, lw in (
        ("f_nip", "f_nip nip force", "tab:purple", 1.0),
        ("f_mot", "f_mot motor force (total)", "tab:red", 0.9),
        ("f_d", "f_d damping force", "tab:cyan", 0.7),
        ("f_exc", "f_exc excitation", "0.45", 0.7),
    ):
        if name in c:
            t, x = plot_envelope(c["t"], c[name])
            ax.plot(t, x * 1e-3, lw=lw, color=color, label=label)
    _shade_bounces(ax, events, label=True)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("force [kN]")
    ax.set_title("Forces", y=1.0)
    ax.grid(True, alpha=0.3)
    _legend(ax, loc="best", fontsize=8, ncol=2)
    ax.ticklabel_format(axis="x", useOffset=False)
    fit_margins(fig)
    return _png(fig)


def _mark_schedule(axes, result: Result) -> None:
    """Vertical lines at the set-point changes of the schedule (force, B_L, damping on/off)."""
    t = result.columns["t"]
    for entry in result.scenario.get("schedule", []) or []:
        when = entry.get("time")
        if when is None or not (t[0] < when <= t[-1]):
            continue
        what = []
        if entry.get("damping_enabled") is not None:
            what.append("damping " + ("ON" if entry["damping_enabled"] else "OFF"))
        if entry.get("damping_constant") is not None:
            what.append(f"B_L {entry['damping_constant']:.3g} N·s/m")
        if entry.get("force_set") is not None:
            what.append(f"F_set {entry['force_set']:.4g} N")
        for i, ax in enumerate(axes):
            ax.axvline(when, color="k", lw=0.8, ls=":")
            if i == 0 and what:
                ax.annotate(
                    ", ".join(what),
                    (when, 1.0),
                    xycoords=("data", "axes fraction"),
                    xytext=(3, -12),
                    textcoords="offset points",
                    fontsize=8,
                )


def drive_figure(result: Result) -> bytes:
    """What the drive sees, as paper Fig. 12 and 14: contact-roll displacement (mm), the
    measured speed ``speed_act`` and its continuous part removed ``diff_speed`` (mm/s, each in
    its own panel: they differ by the slow retreat only, so drawn together they cannot be told
    apart) and the motor force (N) over time, set-point changes marked. One signal per panel,
    named on its axis, so no legend covers a curve."""
    c = result.columns
    events = bounce_events_of(result)
    panels = [
        p
        for p in (
            ("x_cw", 1e3, "x_cw contact roll\n[mm]", "tab:orange"),
            ("speed_act", 1e3, "speed_act encoder,\nfiltered [mm/s]", "tab:blue"),
            ("diff_speed", 1e3, "diff_speed continuous\npart removed [mm/s]", "tab:cyan"),
            ("f_mot", 1.0, "f_mot motor force,\ntotal [N]", "tab:red"),
        )
        if p[0] in c
    ]
    fig, axes = subplots(len(panels), 1, figsize=(10, 1.9 * len(panels) + 1.0), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (name, scale, ylabel, color) in zip(axes, panels, strict=True):
        t, x = plot_envelope(c["t"], c[name])
        ax.plot(t, x * scale, lw=0.8, color=color)
        _shade_bounces(ax, events, label=False)
        ax.set_ylabel(ylabel, fontsize=9)
        ax.grid(True, alpha=0.3)
    _mark_schedule(axes, result)
    axes[0].set_title("Drive signals: displacement, speed, force (paper Fig. 12, 14)", y=1.0)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].ticklabel_format(axis="x", useOffset=False)
    fit_margins(fig, left=1.15)
    return _png(fig)


def spectrum_figure(result: Result, fmax: float | None = None) -> bytes | None:
    """Amplitude spectrum of ``x_cw`` in the analysis window, in mm (as paper Fig. 6).

    Returns ``None`` when the window holds too few uniformly spaced samples.
    """
    c = result.columns
    w = result.summary.get("analysis_window") or [float(result.t[0]), float(result.t[-1])]
    sl = window_slice(c["t"], w[0], w[1])
    if "x_cw" not in c or c["t"][sl].size < 16:
        return None
    try:
        f, a = amplitude_spectrum(c["t"][sl], c["x_cw"][sl])
    except ValueError:
        return None
    peaks = result.summary.get("dominant_frequencies_hz", [])
    if fmax is None:  # the band of the peaks, with room on the right, in steps of 5 Hz
        fmax = 5.0 * math.ceil(max(25.0, 2.0 * max(peaks, default=0.0)) / 5.0)
    fmax = min(fmax, float(f[-1]))
    keep = f <= fmax
    fig, ax = subplots(figsize=(10, 4.2))
    ax.plot(f[keep], a[keep] * 1e3, lw=1.0, color="tab:orange", label="x_cw amplitude")
    amps = result.summary.get("dominant_amplitudes_m", [])
    for fp, ap in zip(peaks, amps, strict=False):
        if fp <= fmax:
            ax.plot(fp, ap * 1e3, "v", color="k", ms=5)
            ax.annotate(
                f"{fp:.2f} Hz",
                (fp, ap * 1e3),
                textcoords="offset points",
                xytext=(4, 6),
                fontsize=8,
            )
    ax.set_xlim(0.0, fmax)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("frequency f [Hz]")
    ax.set_ylabel("amplitude of x_cw [mm]")
    ax.set_title(
        f"Amplitude spectrum of the contact-roll displacement, window {w[0]:g} to {w[1]:g} s "
        f"(Hann, resolution {f[1] - f[0]:.3g} Hz)",
        y=1.0,
    )
    ax.grid(True, alpha=0.3)
    _legend(ax, loc="upper right", fontsize=8)
    fit_margins(fig)
    return _png(fig)
