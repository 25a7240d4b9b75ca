"""Figures of the transfer-function and modal analyses (matplotlib, Agg backend).

- :func:`bode_figure`: the H1 estimate of a simulation and the linear frequency response on
  one Bode plot (magnitude in dB, phase in degrees) with the coherence below;
- :func:`campbell_figure`: eigenfrequencies over the wound-roll diameter with the revolution
  frequency and its harmonics as excitation lines, the crossings marked, damping ratios below.

Each returns a :class:`matplotlib.figure.Figure`; :func:`figure_png` turns one into PNG bytes.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..signals import SIGNALS  # noqa: E402
from .modal import MODE_NAMES, ModalSweep  # noqa: E402
from .transfer import FRFEstimate  # noqa: E402

__all__ = ["bode_figure", "campbell_figure", "figure_png"]

_MODE_COLORS = dict(zip(MODE_NAMES, ("#1f77b4", "#d62728", "#9467bd", "#2ca02c"), strict=True))


def figure_png(fig, dpi: int = 110) -> bytes:
    """PNG bytes of a figure (the figure is closed)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def _unit_ratio(output: str, input: str) -> str:
    units = {n: row.unit for n, row in SIGNALS.items()}
    out, inp = units.get(output, "1"), units.get(input, "1")
    return "1" if out == inp else f"{out}/{inp}"


def bode_figure(
    estimate: FRFEstimate | None = None,
    linear: Sequence[tuple[np.ndarray, np.ndarray, str]] = (),
    band: tuple[float, float] | None = None,
    coherence_threshold: float = 0.95,
    title: str | None = None,
    output: str | None = None,
    input: str | None = None,
):
    """Bode plot of an H1 estimate and linear frequency responses.

    Parameters
    ----------
    estimate : FRFEstimate, optional
        From :func:`contactroll.analysis.transfer.estimate_frf`; its points below the
        coherence threshold are drawn faded.
    linear : sequence of (freqs, H, label)
        Frequency responses from :func:`contactroll.analysis.transfer.linear_frf`.
    band : (float, float), optional
        Frequency range shown (Hz); default the range of the linear responses.
    coherence_threshold : float
        Drawn as a line on the coherence panel.
    title : str, optional
    output, input : str, optional
        Signal names for the axis labels; default those of ``estimate``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    output = output or (estimate.output if estimate else "output")
    input = input or (estimate.input if estimate else "input")
    unit = _unit_ratio(output, input)
    rows = 3 if estimate is not None else 2
    fig, axes = plt.subplots(
        rows,
        1,
        sharex=True,
        figsize=(8.0, 7.5 if rows == 3 else 6.0),
        gridspec_kw={"height_ratios": [3, 2, 1.3][:rows]},
    )
    ax_mag, ax_ph = axes[0], axes[1]
    if band is None:
        if linear:
            band = (min(f.min() for f, _, _ in linear), max(f.max() for f, _, _ in linear))
        else:
            band = (estimate.frequency[1], estimate.frequency[-1])
    styles = ["-", "--", ":", "-."]
    for k, (f, h, label) in enumerate(linear):
        ax_mag.plot(f, 20 * np.log10(np.abs(h)), styles[k % 4], color="k", lw=1.4, label=label)
        ax_ph.plot(f, np.degrees(np.unwrap(np.angle(h))), styles[k % 4], color="k", lw=1.4)
    if estimate is not None:
        f, h, coh = estimate.frequency, estimate.h1, estimate.coherence
        sel = (f >= band[0]) & (f <= band[1]) & np.isfinite(h) & (np.abs(h) > 0)
        good = sel & (coh > coherence_threshold)
        poor = sel & ~(coh > coherence_threshold)
        # Phase of the estimate: unwrapped so that it follows the first linear response.
        ph = np.degrees(np.angle(h))
        if linear:
            f0, h0, _ = linear[0]
            ref = np.interp(f, f0, np.degrees(np.unwrap(np.angle(h0))))
            ph = ph + 360.0 * np.round((ref - ph) / 360.0)
        mag = 20 * np.log10(np.abs(np.where(sel, h, np.nan)))
        lab = f"H1 estimate (coherence > {coherence_threshold:g})"
        ax_mag.plot(f[good], mag[good], "o", ms=3, color="#1f77b4", label=lab)
        ax_mag.plot(
            f[poor],
            mag[poor],
            "o",
            ms=3,
            color="#1f77b4",
            alpha=0.25,
            label="H1 estimate (low coherence)" if poor.any() else None,
        )
        ax_ph.plot(f[good], ph[good], "o", ms=3, color="#1f77b4")
        ax_ph.plot(f[poor], ph[poor], "o", ms=3, color="#1f77b4", alpha=0.25)
        ax_c = axes[2]
        ax_c.plot(f[sel], coh[sel], color="#1f77b4", lw=1.2, label="coherence")
        ax_c.axhline(
            coherence_threshold,
            color="0.5",
            ls="--",
            lw=0.8,
            label=f"threshold {coherence_threshold:g}",
        )
        ax_c.set_ylim(max(0.0, min(0.9, float(np.nanmin(coh[sel])) - 0.02)), 1.01)
        ax_c.set_ylabel("coherence (1)")
        ax_c.legend(loc="lower right", fontsize=8)
        ax_c.grid(True, alpha=0.3)
    # Scale the magnitude axis to the band shown, not to the far end of the linear response.
    in_band = [20 * np.log10(np.abs(h[(f >= band[0]) & (f <= band[1])])) for f, h, _ in linear]
    in_band = np.concatenate([v[np.isfinite(v)] for v in in_band]) if in_band else np.array([])
    if in_band.size:
        pad = 0.08 * max(float(np.ptp(in_band)), 6.0)
        ax_mag.set_ylim(float(in_band.min()) - pad, float(in_band.max()) + pad)
    ax_mag.set_ylabel(f"|{output}/{input}| (dB re 1 {unit})")
    ax_ph.set_ylabel("phase (deg)")
    axes[-1].set_xlabel("frequency (Hz)")
    axes[-1].set_xlim(*band)
    for ax in (ax_mag, ax_ph):
        ax.grid(True, alpha=0.3)
    ax_mag.legend(loc="best", fontsize=8)
    if title:
        ax_mag.set_title(title)
    fig.tight_layout()
    return fig


def campbell_figure(
    sweep: ModalSweep,
    crossing_list: Sequence[dict[str, Any]] = (),
    harmonics: Sequence[int] = (1, 2, 3, 4),
    fmax: float | None = None,
    title: str | None = None,
):
    """Campbell-style chart: eigenfrequencies over the wound-roll diameter.

    Parameters
    ----------
    sweep : ModalSweep
        From :func:`contactroll.analysis.modal.modal_over_winding` (diameter grid).
    crossing_list : sequence of dict
        From :func:`contactroll.analysis.modal.crossings`; marked and labelled.
    harmonics : sequence of int
        Orders of the excitation lines ``n·v/(2π R_W)``.
    fmax : float, optional
        Upper frequency limit (Hz); default a little above the highest harmonic line, so a
        stiff slider mode far above does not squash the chart (modes above are listed in the
        title instead).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    d = sweep.diameter
    fig, (ax, ax_z) = plt.subplots(
        2, 1, sharex=True, figsize=(8.0, 7.5), gridspec_kw={"height_ratios": [3, 1.3]}
    )
    top = max(harmonics) * float(np.nanmax(sweep.revolution_frequency)) if harmonics else 0.0
    if fmax is None:
        low = sweep.frequency[:, np.nanmin(sweep.frequency, axis=0) < 1.25 * max(top, 1.0)]
        fmax = 1.15 * max(top, float(np.nanmax(low)) if low.size else top)
    above, shown = [], set()
    for j in range(sweep.frequency.shape[1]):
        f = sweep.frequency[:, j]
        if np.nanmin(f) > fmax:
            lo, hi = np.nanmin(f), np.nanmax(f)
            span = f"{lo:.0f} Hz" if hi - lo < 0.5 else f"{lo:.0f}–{hi:.0f} Hz"
            names = sorted({n for n in sweep.name[:, j] if n is not None})
            above.append(f"{'/'.join(names)} mode {span}")
            continue
        ax.plot(d, f, color="k", lw=1.0, zorder=2)
        ax_z.plot(d, 100 * sweep.damping_ratio[:, j], color="k", lw=0.8, zorder=2)
        for name, color in _MODE_COLORS.items():
            sel = sweep.name[:, j] == name
            if sel.any():
                shown.add(name)
            ax.plot(d[sel], f[sel], "o", ms=3.5, color=color, zorder=3)
            ax_z.plot(d[sel], 100 * sweep.damping_ratio[sel, j], "o", ms=3, color=color)
    for name, color in _MODE_COLORS.items():
        if name in shown:
            ax.plot([], [], "o-", ms=3.5, lw=1.0, color=color, label=f"{name} mode")
    dashes = [(None, None), (6, 3), (3, 2), (1, 2), (6, 2, 1, 2)]
    for k, n in enumerate(harmonics):
        ax.plot(
            d,
            n * sweep.revolution_frequency,
            color="#ff7f0e",
            lw=1.1,
            dashes=dashes[k % len(dashes)],
            label=f"{n}× revolution frequency",
            zorder=1,
        )
    for c in crossing_list:
        if c["frequency_hz"] > fmax:
            continue
        ax.plot(
            c["diameter_m"], c["frequency_hz"], "s", ms=8, mfc="none", mec="k", mew=1.5, zorder=4
        )
        ax.annotate(
            f"{c['harmonic']}×, D={c['diameter_m']:.3f} m\n{c['frequency_hz']:.2f} Hz",
            (c["diameter_m"], c["frequency_hz"]),
            textcoords="offset points",
            xytext=(6, 6),
            fontsize=7.5,
        )
    if crossing_list:
        ax.plot([], [], "s", ms=8, mfc="none", mec="k", mew=1.5, label="crossing")
    ax.set_ylim(0, fmax)
    ax.set_xlim(d[0], d[-1])
    ax.set_ylabel("frequency (Hz)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    loop = "sampled loop" if sweep.sampled else "continuous B_L"
    bl = np.unique(sweep.damping_constant)
    bl_text = f"B_L = {bl[0]:g} N·s/m" if bl.size == 1 else "B_L from the schedule"
    head = (
        title or f"Eigenfrequencies over the winding ({loop}, {bl_text}, v = {sweep.speed:.3g} m/s)"
    )
    if above:
        head += "\nabove the chart: " + ", ".join(above)
    fig.suptitle(head, fontsize=10)
    ax_z.set_ylabel("damping ratio (%)")
    ax_z.set_xlabel("wound-roll diameter (m)")
    ax_z.grid(True, alpha=0.3)
    ax_z.set_ylim(bottom=0)
    # Winding time on a top axis: t is linear in D² (R_W² = R_core² + h·v·t/π).
    if d.size > 1 and np.all(np.diff(sweep.time) > 0):
        slope, offset = np.polyfit(d**2, sweep.time / 60.0, 1)

        def forward(x):
            return slope * np.asarray(x) ** 2 + offset

        def inverse(x):
            return np.sqrt(np.maximum((np.asarray(x) - offset) / slope, 0.0))

        sec = ax.secondary_xaxis("top", functions=(forward, inverse))
        sec.set_xlabel("winding time (min)")
    fig.tight_layout()
    return fig
