"""Charts of the stability limit, the operating range, the tuning and the vibration reduction
(PNG bytes, as the report's figures). Each takes the dict returned by the analysis function of
the same name."""

from __future__ import annotations

import io
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..scenario import JSON_INF  # noqa: E402

__all__ = [
    "critical_damping_figure",
    "operating_range_figure",
    "film_stack_range_figure",
    "tuning_figure",
    "reduction_figure",
]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def _bandwidth_label(bw: float) -> str:
    return "ideal current loop" if not math.isfinite(bw) or bw >= JSON_INF else f"{bw:g} Hz"


#: The computation delay is told by line style and marker both (a dashed line with markers
#: looks solid in a short legend handle).
_DELAY_STYLE = {1: ("-", "o", "one-sample delay"), 0: ("--", "s", "no delay")}


def _current_loop_label(bw: float) -> str:
    label = _bandwidth_label(bw)
    return label if label.startswith("ideal") else f"current loop {label}"


def critical_damping_figure(
    table: dict,
    marks: dict[str, float] | None = None,
    drive: tuple[float, int, float] | None = None,
) -> bytes:
    """Critical total B_L versus controller sample time, one curve per current-loop bandwidth
    (colour) and computation delay (solid with filled circles: one sample; dashed with open
    squares: none), with one legend for the colours and one for the delays.

    Parameters
    ----------
    table : dict
        From :func:`~contactroll.analysis.stability.critical_damping_constant_table`.
    marks : dict, optional
        Horizontal reference lines, label → B_L (N·s/m), e.g. the Table-1 values.
    drive : (sample_time, delay, bandwidth), optional
        The scenario's own drive, marked with a star.
    """
    from matplotlib.lines import Line2D

    ts = np.asarray(table["sample_time"]) * 1e6
    crit = np.asarray(table["critical_damping_constant"])
    fig, ax = plt.subplots(figsize=(9.5, 4.8))
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(table["bandwidth"])))
    for k, _bw in enumerate(table["bandwidth"]):
        for j, d in enumerate(table["delay"]):
            ls, marker, _ = _DELAY_STYLE[int(bool(d))]
            ax.plot(
                ts,
                crit[:, j, k],
                marker=marker,
                mfc=colours[k] if d else "white",
                color=colours[k],
                ls=ls,
            )
    others = []
    if drive is not None:
        T, d, bw = drive
        i = int(np.argmin(np.abs(np.asarray(table["sample_time"]) - T)))
        j = list(table["delay"]).index(int(d))
        bws = [min(b, 1e300) for b in table["bandwidth"]]
        k = int(np.argmin(np.abs(np.log(bws) - np.log(min(bw, 1e300)))))
        (star,) = ax.plot(
            ts[i],
            crit[i, j, k],
            marker="*",
            ms=16,
            color="C3",
            ls="none",
            label=f"this scenario's drive: {crit[i, j, k]:.3g} N·s/m",
        )
        others.append(star)
    for n, (label, value) in enumerate((marks or {}).items()):
        line = ax.axhline(
            value, color=f"C{n + 4}", lw=1, ls=":", label=f"{label}: {value:.3g} N·s/m"
        )
        others.append(line)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(ts)
    ax.set_xticklabels([f"{x:g}" for x in ts])
    ax.minorticks_off()
    ax.set_xlabel("controller sample time (µs)")
    ax.set_ylabel("critical damping constant B_L (N·s/m)")
    ax.set_title(f"Stability limit of the sampled damping loop (t = {table['t']:g} s)")
    ax.grid(True, which="both", alpha=0.3)
    colour_handles = [
        Line2D([], [], color=colours[k], lw=2, label=_current_loop_label(bw))
        for k, bw in enumerate(table["bandwidth"])
    ]
    delay_handles = [
        Line2D([], [], color="0.3", ls=ls, marker=m, mfc="0.3" if d else "white", label=text)
        for d, (ls, m, text) in _DELAY_STYLE.items()
        if d in {int(bool(x)) for x in table["delay"]}
    ]
    # Beside the axes, so no legend covers a curve or a reference line.
    first = ax.legend(
        handles=colour_handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0)
    )
    ax.add_artist(first)
    ax.legend(
        handles=delay_handles + others,
        fontsize=7,
        loc="lower left",
        bbox_to_anchor=(1.01, 0.0),
        handlelength=4.0,
    )
    fig.subplots_adjust(left=0.09, right=0.66, bottom=0.11, top=0.92)
    return _png(fig)


def operating_range_figure(
    result: dict, marks: list[tuple[float, float, str]] | None = None
) -> bytes:
    """Largest excitation amplitude without bouncing versus frequency, one curve per B_L.

    Parameters
    ----------
    result : dict
        From :func:`~contactroll.analysis.operating_range.operating_range_map`.
    marks : list of (frequency, amplitude, label), optional
        Points to mark (e.g. Table 1's 1000 N and 6000 N at 10 Hz).
    """
    f = np.asarray(result["frequency"])
    amp = np.asarray(result["amplitude"])
    surface = result.get("target") == "surface"
    scale, unit = (1e3, "mm") if surface else (1e-3, "kN")
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    colours = plt.cm.plasma(np.linspace(0.0, 0.8, len(result["damping_constant"])))
    persistent = result.get("persistent_amplitude")
    for i, b in enumerate(result["damping_constant"]):
        if persistent is not None:  # solid: persistent disturbance; dashed: suddenly applied
            ax.plot(
                f,
                np.asarray(persistent)[i] * scale,
                color=colours[i],
                lw=1.6,
                label=f"B_L = {b:.3g} N·s/m, persistent",
            )
        ax.plot(
            f,
            amp[i] * scale,
            marker="o",
            ms=3,
            color=colours[i],
            ls="--" if persistent is not None else "-",
            label=f"B_L = {b:.3g} N·s/m" + (", suddenly applied" if persistent is not None else ""),
        )
        ax.fill_between(f, 0, amp[i] * scale, color=colours[i], alpha=0.05)
    for fx, ax_amp, label in marks or []:
        ax.plot(fx, ax_amp * scale, marker="x", ms=9, mew=2, ls="none", label=label)
    ax.set_yscale("log")
    ax.set_xlabel("excitation frequency (Hz)")
    ax.set_ylabel(f"largest amplitude without bouncing ({unit})")
    force = result.get("pressing_force")
    title = "Stable operating range: contact kept below each curve"
    if force:
        title += f" ({force:g} N pressing)"
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def film_stack_range_figure(result: dict) -> bytes:
    """Largest film-stack height without bouncing versus web speed, one curve per wound-roll
    diameter (from :func:`~contactroll.analysis.operating_range.film_stack_range`)."""
    v = np.asarray(result["speed"]) * 60.0
    h = np.asarray(result["height"]) * 1e3
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    colours = plt.cm.cividis(np.linspace(0.0, 0.85, len(result["radius"])))
    for i, r in enumerate(result["radius"]):
        ax.plot(v, h[i], marker="o", ms=3, color=colours[i], label=f"diameter {2 * r:.2f} m")
    ax.set_xlabel("web speed (m/min)")
    ax.set_ylabel("largest film-stack height without bouncing (mm)")
    b = result.get("damping_constant")
    ax.set_title(
        "Per-revolution disturbance over the winding"
        + (f" (B_L = {b:.3g} N·s/m)" if b is not None else "")
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def tuning_figure(recommendation: dict, margins_over_b: dict | None = None) -> bytes:
    """The reasoning of :func:`~contactroll.analysis.tuning.recommend_damping_constant`:
    bouncing margin of the candidates (top), and the admissible B_L per diameter with the
    gain- and phase-margin limits (bottom).

    Parameters
    ----------
    recommendation : dict
        From ``recommend_damping_constant``.
    margins_over_b : dict, optional
        ``{"damping_constant": [...], "gain_margin_db": [...], "phase_margin_deg": [...]}``
        at the binding diameter, drawn as a third panel when given.
    """
    rows = 3 if margins_over_b else 2
    fig, axes = plt.subplots(rows, 1, figsize=(7.5, 3.0 * rows), constrained_layout=True)
    rec = recommendation["recommended_damping_constant"]
    limit = recommendation["admissible_limit"]
    ax = axes[0]
    cand = recommendation["candidates"]
    b = np.array([c["damping_constant"] for c in cand])
    m = np.array([c["bouncing_margin"] for c in cand])
    ax.plot(b, m, marker="o", color="C0", label="bouncing margin (time simulations)")
    ax.axhline(1.0, color="C3", lw=1, ls="--", label="contact lost below 1")
    ax.axvline(limit, color="0.3", lw=1.5, ls=":", label=f"admissible limit {limit:.3g} N·s/m")
    ax.axvline(rec, color="C2", lw=2, label=f"recommended {rec:.3g} N·s/m")
    ax.set_xscale("log")
    ax.set_xlabel("damping constant B_L (N·s/m)")
    ax.set_ylabel("disturbance factor to bounce (1)")
    d = recommendation["disturbance"]
    what = (
        f"{d['amplitude']:g} N sine at {d['frequency']:g} Hz"
        if d["kind"] == "sine" and d.get("target") != "surface"
        else ("film stack" if d["kind"] == "film_stack" else "surface sine")
    )
    ax.set_title(f"Tuning against {what}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)

    ax = axes[1]
    lim = recommendation["limits"]
    dia = np.array([r["diameter"] for r in lim])
    ax.plot(
        dia,
        [r["critical_damping_constant"] for r in lim],
        "k-o",
        ms=3,
        label="stability limit (0 dB)",
    )
    ax.plot(
        dia,
        [r["gain_limit"] for r in lim],
        "-o",
        ms=3,
        color="C1",
        label=f"gain margin {recommendation['min_gain_margin_db']:g} dB",
    )
    ax.plot(
        dia,
        [r["phase_limit"] for r in lim],
        "-o",
        ms=3,
        color="C4",
        label=f"phase margin {recommendation['min_phase_margin_deg']:g}°",
    )
    ax.axhline(rec, color="C2", lw=2, label="recommended")
    ax.set_yscale("log")
    top = max(r["critical_damping_constant"] for r in lim)
    ax.set_ylim(0.5 * min(rec, min(r["limit"] for r in lim)), 2.5 * top)
    ax.set_xlabel("wound-roll diameter (m)")
    ax.set_ylabel("largest B_L (N·s/m)")
    ax.set_title(f"Admissible B_L over the winding (binding: {recommendation['binding']})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=4, loc="upper center")

    if margins_over_b:
        ax = axes[2]
        bb = np.asarray(margins_over_b["damping_constant"])
        ax.plot(bb, margins_over_b["gain_margin_db"], color="C1", label="gain margin (dB)")
        ax.plot(bb, margins_over_b["phase_margin_deg"], color="C4", label="phase margin (deg)")
        ax.axhline(recommendation["min_gain_margin_db"], color="C1", ls=":", lw=1)
        ax.axhline(recommendation["min_phase_margin_deg"], color="C4", ls=":", lw=1)
        ax.axvline(rec, color="C2", lw=2, label="recommended")
        ax.set_xscale("log")
        ax.set_xlabel("damping constant B_L (N·s/m)")
        ax.set_ylabel("margin (dB or deg)")
        ax.set_ylim(0, 100)
        ax.set_title("Margins at the binding diameter (phase margin ∞ without gain crossover)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    return _png(fig)


def reduction_figure(reduction: dict) -> bytes:
    """The undamped and the damped response in the settled window, as paper Fig. 12 shows
    the test stand before and after the damping is switched on.

    Parameters
    ----------
    reduction : dict
        From :func:`~contactroll.analysis.reduction.vibration_reduction` with
        ``responses=True``.
    """
    from ..signals import SIGNALS

    r = reduction["responses"]
    sig = SIGNALS.get(reduction["signal"])
    scale, unit = (sig.scale, sig.shown) if sig else (1.0, "SI")
    t = np.asarray(r["t"])
    fig, ax = plt.subplots(figsize=(9.5, 4.2))
    ax.plot(t, np.asarray(r["undamped"]) * scale, lw=0.9, color="0.45", label="undamped")
    b = reduction["damping_constant"]
    ax.plot(
        t,
        np.asarray(r["damped"]) * scale,
        lw=1.1,
        color="tab:blue",
        label=f"damped, B_L = {b:.3g} N·s/m",
    )
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(f"{reduction['signal']} ({unit})")
    off, on = reduction["undamped_amplitude"] * scale, reduction["damped_amplitude"] * scale
    ax.set_title(
        f"Vibration reduction 1:{reduction['ratio']:.3g} of {reduction['signal']}: amplitude "
        f"{off:.3g} → {on:.3g} {unit}"
    )
    ax.grid(True, alpha=0.3)
    ax.ticklabel_format(axis="x", useOffset=False)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.subplots_adjust(left=0.09, right=0.75, bottom=0.13, top=0.9)
    return _png(fig)
