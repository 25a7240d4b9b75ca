"""The report over the winding: figures drawn over the wound-roll DIAMETER, the axis a winder
engineer thinks in (time on the secondary axis), for runs whose diameter changes by more than
:data:`MIN_DIAMETER_CHANGE`.

- :func:`winding_envelope_figure`: min/max per diameter bin of ``delta``, nip force and
  contact-roll displacement, the bouncing bands shaded;
- :func:`bouncing_band_figure`: the fraction of time bouncing per diameter band (summary key
  ``bouncing_by_diameter``);
- :func:`spectrogram_figure`: the amplitude spectrogram of ``x_cw`` over the diameter with the
  linearised model's eigenfrequencies (:func:`contactroll.analysis.modal.modal_over_winding`,
  the Campbell lines), the excitation frequencies and the revolution harmonics ``n·v/(π D)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.spectrum import median
from ..result import Result
from ..summary import bounce_digest, wound_radius_at
from .envelope import PIXELS, bin_starts, merge_intervals, minmax_bins
from .figures import (
    _BOUNCE_COLOR,
    _legend,
    _png,
    bounce_events_of,
    fit_margins,
    shade_intervals,
    subplots,
    title_above,
)

__all__ = [
    "MIN_DIAMETER_CHANGE",
    "spans_winding",
    "diameter_of",
    "winding_envelope_figure",
    "bouncing_band_figure",
    "spectrogram_figure",
    "amplitude_spectrogram",
]

#: A run whose diameter grows by more than this fraction gets the figures over the diameter.
MIN_DIAMETER_CHANGE = 0.03

#: Points of the modal sweep drawn as Campbell lines (the modes drift smoothly).
_CAMPBELL_POINTS = 24

#: Revolution harmonics marked on the spectrogram.
_HARMONICS = (1, 2, 3, 4)


def diameter_of(result: Result) -> np.ndarray:
    """Wound-roll diameter (m) at each recorded row: ``2·radius`` if recorded, else from the
    winding formula of the scenario."""
    c = result.columns
    if "radius" in c:
        return 2.0 * np.asarray(c["radius"], dtype=float)
    return 2.0 * wound_radius_at(result.scenario, c["t"])


def spans_winding(result: Result) -> bool:
    """True if the run's diameter grows by more than :data:`MIN_DIAMETER_CHANGE`."""
    if len(result) < 2:
        return False
    d = diameter_of(result)
    return bool(np.all(np.isfinite(d[[0, -1]])) and d[-1] > d[0] * (1 + MIN_DIAMETER_CHANGE))


def _time_axis(ax, d: np.ndarray, t: np.ndarray) -> None:
    """Time (s) as the secondary x axis of a diameter axis. D² is linear in t
    (``R_W² = R_core² + h·v·t/π``), so the two ends fix the map, also beyond them."""
    d0, d1, t0, t1 = float(d[0]), float(d[-1]), float(t[0]), float(t[-1])
    rate = (d1 * d1 - d0 * d0) / (t1 - t0)

    def d_to_t(x):
        return t0 + (np.asarray(x, dtype=float) ** 2 - d0 * d0) / rate

    def t_to_d(x):
        return np.sqrt(np.maximum(d0 * d0 + rate * (np.asarray(x, dtype=float) - t0), 0.0))

    sec = ax.secondary_xaxis("top", functions=(d_to_t, t_to_d))
    sec.set_xlabel("time t [s]")


def _bands_in_diameter(result: Result, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bouncing intervals mapped to diameter, joined where closer than a pixel (once here,
    not per panel)."""
    events = bounce_events_of(result)
    if not events:
        return np.empty(0), np.empty(0)
    t = result.columns["t"]
    a = np.interp([e["t_start"] for e in events], t, d)
    b = np.interp([e["t_end"] for e in events], t, d)
    return merge_intervals(a, b, min_gap=(d[-1] - d[0]) / PIXELS)


def winding_envelope_figure(result: Result) -> bytes:
    """Min/max per diameter bin of ``delta`` (mm), ``f_nip`` (kN) and ``x_cw`` (mm) over the
    diameter, bouncing shaded (PNG)."""
    c = result.columns
    d = diameter_of(result)
    # Bins of equal width in diameter (the diameter grows as √t: equal time bins would crowd
    # the full roll), one per pixel column.
    starts = bin_starts(d.size, 1, np.searchsorted(d, np.linspace(d[0], d[-1], PIXELS + 1)))
    ends = np.append(starts[1:], d.size) - 1
    mid = 0.5 * (d[starts] + d[ends])
    a, b = _bands_in_diameter(result, d)
    signals = dict(c)
    if "x_cw" in c:  # the retreat of the growing roll (≈ ΔR_W) hides the vibration
        signals["x_cw"] = c["x_cw"] - (0.5 * (d - d[0]))
    panels = [
        (n, scale, label, color)
        for n, scale, label, color in (
            ("delta", 1e3, "delta [mm]", "tab:green"),
            ("f_nip", 1e-3, "nip force f_nip [kN]", "tab:purple"),
            ("x_cw", 1e3, "x_cw − ΔR_W [mm]", "tab:orange"),
        )
        if n in c
    ]
    fig, axes = subplots(len(panels), 1, figsize=(10, 2.4 * len(panels) + 1.0), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (name, scale, label, color) in zip(axes, panels, strict=True):
        lo, hi = minmax_bins(signals[name], starts)
        ax.fill_between(
            mid,
            lo * scale,
            hi * scale,
            color=color,
            lw=0.6,
            alpha=0.8,
            label=f"{name} min/max per bin"
            + (" (retreat of the growing roll removed)" if name == "x_cw" else ""),
        )
        if name == "delta":
            ax.axhline(0.0, color="k", lw=0.8, ls="--", label="delta = 0 (touching)")
        if a.size:
            shade_intervals(ax, a, b, label="bouncing (delta < 0)", span=d[-1] - d[0])
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        _legend(ax, loc="upper right", fontsize=8)
    axes[0].set_xlim(d[0], d[-1])
    _time_axis(axes[0], d, c["t"])
    title_above(fig, "Envelope over the winding (min/max per diameter bin)")
    axes[-1].set_xlabel("wound-roll diameter D [m]")
    fit_margins(fig, top=0.8)  # title above the time axis
    return _png(fig)


def bouncing_band_figure(result: Result) -> bytes:
    """Fraction of time bouncing per diameter band (bars) with the lift-offs counted (PNG)."""
    band = result.summary.get("bouncing_by_diameter")
    if not band:
        band = bounce_digest(bounce_events_of(result), result.t, result.scenario)[
            "bouncing_by_diameter"
        ]
    edges = np.asarray(band["diameter_edges"], dtype=float)
    frac = np.asarray(band["fraction"], dtype=float)
    fig, ax = subplots(figsize=(10, 3.4))
    ax.bar(
        edges[:-1],
        100 * frac,
        width=np.diff(edges),
        align="edge",
        color=_BOUNCE_COLOR,
        alpha=0.6,
        edgecolor="k",
        lw=0.5,
    )
    for x0, x1, f, n in zip(edges[:-1], edges[1:], frac, band["count"], strict=True):
        ax.annotate(
            f"{100 * f:.3g} %\n{n} lift-offs",
            (0.5 * (x0 + x1), 100 * f),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            fontsize=7,
        )
    ax.set_xlim(edges[0], edges[-1])
    ax.set_ylim(0.0, max(10.0, 125 * float(np.max(frac, initial=0.0))))
    ax.set_xlabel("wound-roll diameter D [m]")
    ax.set_ylabel("time bouncing [%]")
    t = np.asarray(band["time_edges"], dtype=float)
    if np.all(np.diff(edges) > 0):
        _time_axis(ax, edges, t)
    title_above(fig, "Fraction of time bouncing per diameter band")
    ax.grid(True, axis="y", alpha=0.3)
    fit_margins(fig, top=0.8)
    return _png(fig)


def amplitude_spectrogram(
    x: np.ndarray, fs: float, segment: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Amplitude spectrogram of consecutive, non-overlapping segments (Hann window, linear
    trend removed per segment), scaled so a sine of amplitude A shows a peak of A.

    Returns
    -------
    centre : ndarray, shape (segments,)
        Index of each segment's middle sample.
    freqs : ndarray, shape (segment // 2 + 1,)
        Hz.
    amps : ndarray, shape (segments, freqs)
        Amplitude, unit of ``x``.
    """
    x = np.asarray(x, dtype=float)
    m = x.size // segment
    seg = x[: m * segment].reshape(m, segment)
    k = np.arange(segment) - 0.5 * (segment - 1)
    seg = seg - seg.mean(axis=1, keepdims=True)
    seg = seg - np.outer(seg @ k / (k @ k), k)  # the retreat of the growing roll
    w = np.hanning(segment + 1)[:-1]  # periodic Hann
    amps = np.abs(np.fft.rfft(seg * w, axis=1)) * (2.0 / w.sum())
    amps[:, 0] *= 0.5
    centre = np.arange(m) * segment + segment // 2
    return centre, np.fft.rfftfreq(segment, 1.0 / fs), amps


def _uniform_rate(t: np.ndarray) -> float | None:
    dt = np.diff(t)
    step = median(dt) if dt.size else 0.0
    if step <= 0 or np.max(np.abs(dt - step)) > 1e-3 * step + 1e-12:
        return None
    return 1.0 / step


def _excitation_frequencies(scenario: dict) -> list[float]:
    out: list[float] = []
    for e in scenario.get("excitation", []) or []:
        if e.get("kind") in ("sine", "rectangle", "triangle") and e.get("frequency"):
            out.append(float(e["frequency"]))
        elif e.get("kind") == "multisine":
            out += [float(f) for f in e.get("frequencies", [])]
    return sorted(set(out))


def spectrogram_figure(result: Result, signal: str = "x_cw") -> bytes | None:
    """Spectrogram of ``signal`` over the diameter with the predicted eigenfrequencies
    (Campbell lines), the excitation frequencies and the revolution harmonics (PNG); ``None``
    without uniformly sampled data long enough for it."""
    from matplotlib.colors import LogNorm

    c = result.columns
    t = c["t"]
    fs = _uniform_rate(t) if signal in c and t.size > 64 else None
    if fs is None:
        return None
    # Segments of about 10 s (0.1 Hz resolution) but at least 32 per run.
    segment = 2 ** int(round(math.log2(max(16.0, min(10.0 * fs, t.size / 32)))))
    centre, f, amp = amplitude_spectrogram(c[signal], fs, segment)
    d = diameter_of(result)
    fmax = min(0.5 * fs, 50.0)
    keep = f <= fmax
    # Resample the segments onto columns of equal diameter width (nearest segment).
    d_seg = d[centre]
    cols = np.linspace(d_seg[0], d_seg[-1], min(PIXELS, 4 * len(centre)))
    idx = np.clip(np.searchsorted(d_seg, cols), 0, len(centre) - 1)
    img = amp[idx][:, keep].T * 1e3
    positive = img[img > 0]
    fig, ax = subplots(figsize=(10, 5.0))
    if positive.size:
        top = float(positive.max())
        norm = LogNorm(vmin=max(float(np.percentile(positive, 5)), top * 1e-4), vmax=top)
        im = ax.imshow(
            np.maximum(img, norm.vmin),
            origin="lower",
            aspect="auto",
            norm=norm,
            extent=(d_seg[0], d_seg[-1], 0.0, float(f[keep][-1])),
            cmap="viridis",
            interpolation="nearest",
        )
        fig.colorbar(im, ax=ax, pad=0.01, label=f"amplitude of {signal} [mm]")
    dd = np.linspace(d[0], d[-1], 200)
    speed = float((result.scenario.get("winding") or {}).get("speed", 0.0))
    for n in _HARMONICS if speed > 0 else ():
        ax.plot(
            dd,
            n * speed / (np.pi * dd),
            color="w",
            lw=0.8,
            ls=":",
            label="revolution harmonics n·v/(πD), n = 1…4" if n == 1 else None,
        )
    for i, fe in enumerate(_excitation_frequencies(result.scenario)):
        ax.axhline(
            fe, color="tab:red", lw=0.9, ls="--", label="excitation frequency" if i == 0 else None
        )
    note = _campbell_lines(ax, result, d[0], d[-1], fmax)
    ax.set_xlim(d_seg[0], d_seg[-1])
    ax.set_ylim(0.0, float(f[keep][-1]))
    ax.set_xlabel("wound-roll diameter D [m]")
    ax.set_ylabel("frequency f [Hz]")
    _time_axis(ax, d, t)
    title_above(
        fig,
        f"Spectrogram of {signal} ({segment / fs:.3g} s segments, Hann) against the "
        f"linearised model's eigenfrequencies{note}",
    )
    _legend(ax, loc="upper right", fontsize=8, framealpha=0.8)
    fit_margins(fig, top=0.8, right=0.25)  # the colour bar takes its room from the axes
    return _png(fig)


def _campbell_lines(ax, result: Result, d0: float, d1: float, fmax: float) -> str:
    """Draw the closed-loop eigenfrequencies (|λ|/2π, ideal B_L) over the diameter; returns
    a note for the title if the modal sweep failed."""
    try:
        from ..analysis.modal import modal_over_winding

        sweep = modal_over_winding(result, np.linspace(d0, d1, _CAMPBELL_POINTS))
    except Exception as exc:  # noqa: BLE001 - the figure stands without the lines
        return f" (no modal sweep: {type(exc).__name__}: {' '.join(str(exc).split())})"
    first = True
    for j in range(sweep.frequency.shape[1]):
        fj = sweep.frequency[:, j]
        if not np.any(fj <= fmax):
            continue
        ax.plot(
            sweep.diameter,
            fj,
            color="w",
            lw=1.6,
            alpha=0.9,
            label="eigenfrequencies (linearised, Campbell)" if first else None,
        )
        ax.plot(sweep.diameter, fj, color="k", lw=0.6)
        first = False
        i = len(fj) // 2
        if sweep.name[i, j] and np.isfinite(fj[i]) and fj[i] <= fmax:
            ax.annotate(
                str(sweep.name[i, j]),
                (sweep.diameter[i], fj[i]),
                xytext=(3, 3),
                textcoords="offset points",
                fontsize=7,
                color="w",
            )
    return ""
