"""The analyses behind ``contactroll analyse``: each takes a scenario (or a result) and returns
an :class:`Analysis` — the numbers for ``<name>.json``, the figures, and the summary lines of
the report. Writing is the CLI's business (atomic, like ``simulate``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..result import Result
from ..scenario import JSON_INF, Scenario, final_radius
from .plots_transfer_modal import figure_png
from .transfer import analysis_time

__all__ = [
    "Analysis",
    "analysis_time",
    "diameter_time_arg",
    "winding_time_arg",
    "spectrum",
    "transfer",
    "modal",
    "stability",
    "operating_range",
    "tune",
    "reduction",
]


@dataclass
class Analysis:
    """What one analysis found."""

    name: str
    numbers: dict[str, Any]
    figures: list[tuple[str, str, bytes]] = field(default_factory=list)
    summary: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def winding_time_arg(core_config: dict, t: float | None, option: str = "--time") -> float:
    """The winding time an analysis is asked for (default :func:`analysis_time`), checked:
    on a winding (not frozen) it must lie between the empty core (t = 0) and the time the
    roll reaches the last radius of the nip table (the end of the winding the scenario
    describes).

    Raises
    ------
    ValueError
        One line naming the option, the value and the allowed range.
    """
    from .operating_range import winding_time

    if t is None:
        return analysis_time(core_config)
    t = float(t)
    if core_config["winding"].get("frozen") or float(core_config["winding"]["speed"]) <= 0:
        return t
    r_end = float(max(core_config["nip"]["radius"]))
    t_end = winding_time(core_config, r_end)
    if not (math.isfinite(t) and 0.0 <= t <= t_end):
        raise ValueError(
            f"{option}: {t:g} s is outside the winding: allowed [0, {t_end:.6g}] s (from the "
            f"empty core to the last nip-table radius {r_end:g} m, D = {2 * r_end:g} m)"
        )
    return t


def diameter_time_arg(core_config: dict, diameter: float, option: str = "--at-diameter") -> float:
    """The winding time (s) at which the wound roll reaches ``diameter`` (m), checked: the
    winding must run and the diameter lie between the core and the last nip-table radius.

    Raises
    ------
    ValueError
        One line naming the option, the value and the allowed range.
    """
    from .modal import time_at_diameter

    w = core_config["winding"]
    if w.get("frozen") or float(w["speed"]) <= 0:
        raise ValueError(f"{option}: the winding is frozen (one diameter only): give --time")
    d_core, d_end = 2 * float(w["core_radius"]), 2 * float(max(core_config["nip"]["radius"]))
    if not (math.isfinite(diameter) and d_core <= diameter <= d_end):
        raise ValueError(
            f"{option}: {diameter:g} m is outside the winding: allowed [{d_core:g}, {d_end:g}] m "
            "(from the core to the last nip-table radius)"
        )
    return float(time_at_diameter(core_config, diameter))


def _hz(x: float) -> str:
    return f"{x:.3g} Hz"


# -- spectrum ------------------------------------------------------------------------------


def spectrum(
    result: Result,
    signal: str = "x_cw",
    n_peaks: int = 5,
    window: str = "hann",
    span: tuple[float, float] | None = None,
) -> Analysis:
    """Amplitude spectrum of a recorded signal over the analysis window (or ``span``, s) with
    the given window function (``hann``; ``flattop`` for amplitudes between bins; ``boxcar``
    for periodic signals), and its dominant peaks (paper Fig. 6)."""
    import matplotlib.pyplot as plt

    from ..signals import signal as signal_row
    from .spectrum import aliased_excitations, amplitude_spectrum, dominant_peaks, sample_rate

    if signal not in result.columns:
        raise ValueError(
            f"signal: '{signal}' is not a recorded column ({', '.join(result.columns)})"
        )
    t = result.columns["t"]
    taper = window
    window = (
        list(span)
        if span
        else (result.summary.get("analysis_window") or [float(t[0]), float(t[-1])])
    )
    keep = (t >= window[0]) & (t <= window[1])
    if keep.sum() < 16:
        raise ValueError(
            f"window: [{window[0]:g}, {window[1]:g}] s holds fewer than 16 recorded samples"
        )
    aliased = aliased_excitations(
        result.scenario.get("excitation", []), sample_rate(t[keep]), tuple(window)
    )
    if aliased:
        raise ValueError(aliased[0])
    f, amp = amplitude_spectrum(t[keep], result.columns[signal][keep], window=taper)
    df = float(f[1] - f[0]) if f.size > 1 else math.inf
    peaks = dominant_peaks(f, amp, n=n_peaks, min_separation_hz=3 * df, fmin=4 * df)
    row = signal_row(signal)
    unit, scale = row.shown, row.scale
    fig, ax = plt.subplots(figsize=(9, 3.8))
    shown = f <= max(30.0, 2.0 * max((p[0] for p in peaks), default=15.0))
    ax.plot(f[shown], scale * amp[shown], color="C1", lw=1.2, label=f"{signal} amplitude")
    for fp, ap in peaks:
        ax.plot(fp, scale * ap, "v", color="k")
        ax.annotate(f"{fp:.2f} Hz", (fp, scale * ap), textcoords="offset points", xytext=(4, 4))
    ax.set_xlabel("frequency f [Hz]")
    ax.set_ylabel(f"amplitude of {signal} [{unit}]")
    ax.set_title(f"Amplitude spectrum, {window[0]:g} to {window[1]:g} s ({taper} window)")
    ax.grid(alpha=0.3)
    ax.legend()
    png = figure_png(fig)
    plt.close(fig)
    numbers = {
        "signal": signal,
        "unit": row.unit,
        "description": row.description,
        "window_s": list(window),
        "window_function": taper,
        "resolution_hz": df,
        "peaks": [{"frequency_hz": fp, "amplitude": ap} for fp, ap in peaks],
        "frequency_hz": f.tolist(),
        "amplitude": amp.tolist(),
    }
    summary = [
        ("signal", f"{signal} ({row.description}) [{unit}]"),
        ("window", f"{window[0]:g} – {window[1]:g} s"),
    ]
    summary += [
        (f"peak {i + 1}", f"{fp:.3f} Hz, {scale * ap:.4g} {unit}")
        for i, (fp, ap) in enumerate(peaks)
    ]
    return Analysis(
        "spectrum", numbers, [("spectrum.png", "Amplitude spectrum (paper Fig. 6)", png)], summary
    )


# -- transfer function ---------------------------------------------------------------------


def sweep_scenario(
    scenario: Scenario,
    target: str,
    band_hz: tuple[float, float],
    amplitude: float,
    periods: int,
    period_s: float,
    t: float,
    every: int,
    changes: dict | None = None,
) -> Scenario:
    """The scenario for a transfer-function sweep: the winding frozen at ``t``, the pressing
    force and B_L in force there applied from the start, ``periods`` periodic log sweeps
    of ``period_s`` over ``band_hz`` on ``target`` replacing the excitations, recorded every
    ``every`` samples; ``changes`` added."""
    from .transfer import core_config_of, damping_constant_at, set_point_at

    cfg = core_config_of(scenario)
    sweeps = [
        {
            "kind": "sweep",
            "target": target,
            "amplitude": amplitude,
            "f_start": band_hz[0],
            "f_stop": band_hz[1],
            "law": "log",
            "start": t + i * period_s,
            "stop": t + (i + 1) * period_s,
        }
        for i in range(periods)
    ]
    return scenario.with_changes(
        {
            "winding.frozen": True,
            "time.start": t,
            "time.end": t + periods * period_s,
            "time.analysis_window": None,
            "record.every": every,
            "record.windows": [],
            "drive.force_set": float(set_point_at(cfg, "force_set", t)),
            # The nip of the scenario as simulated (a material's tables stay at its force).
            "nip.pressing_force": scenario.nip.pressing_force,
            "drive.damping_constant": damping_constant_at(cfg, t),
            "schedule": [],
            "excitation": sweeps,
            **(changes or {}),
        }
    )


def transfer(
    scenario: Scenario,
    output: str = "x_cw",
    target: str = "contact_roll",
    band_hz: tuple[float, float] = (3.0, 45.0),
    amplitude: float | None = None,
    periods: int = 5,
    period_s: float = 10.0,
    t: float | None = None,
) -> Analysis:
    """H1 estimate from a simulated periodic log sweep against the linearised model's exact
    frequency response (sampled controller), on one Bode plot.

    The winding is frozen at ``t`` (default :func:`analysis_time`), the pressing force of the
    scenario at that time is applied from the start, and the sweep replaces the scenario's
    excitations; the first sweep period is the run-in, the others are averaged.
    """
    if scenario.model == "distributed":  # both drives' loops; in-phase and rocking outputs
        from .distributed_jobs import transfer as distributed_transfer

        if output != "x_cw":
            raise ValueError(
                f"--output: '{output}' is the lumped model's; a distributed scenario gives the "
                "nip force and the rocking line load"
            )
        return distributed_transfer(scenario, target, band_hz, amplitude, periods, period_s, t)
    from ..simulate import simulate
    from .plots_transfer_modal import bode_figure
    from .transfer import (
        compare_frf,
        core_config_of,
        estimate_frf,
        linear_frf,
        set_point_at,
    )

    cfg = core_config_of(scenario)
    t = winding_time_arg(cfg, t)
    force = float(set_point_at(cfg, "force_set", t))
    if amplitude is None:
        amplitude = 1e-4 if target == "surface" else 0.1 * max(force, 1000.0)
    every = max(1, int(round(1.0 / (float(cfg["time"]["sample_time"]) * 20 * band_hz[1]))))
    sc = sweep_scenario(scenario, target, band_hz, amplitude, periods, period_s, t, every)
    result = simulate(sc)
    fs = 1.0 / (float(cfg["time"]["sample_time"]) * every)
    est = estimate_frf(
        result,
        "f_exc" if target != "surface" else "u_surface",
        output,
        window="boxcar",
        nperseg=int(round(period_s * fs)),
        noverlap=0,
        t_range=(t + period_s, t + periods * period_s),
        detrend=False,
    )
    h_lin = linear_frf(sc, t, est.frequency, target, output, sampled=True)
    deviation = compare_frf(est.frequency, est.h1, est.coherence, h_lin, band_hz)
    fig = bode_figure(
        est, linear=[(est.frequency, h_lin, "linearised model, sampled loop")], band=band_hz
    )
    png = figure_png(fig)
    numbers = {
        "input": est.input,
        "output": output,
        "target": target,
        "time_s": t,
        "band_hz": list(band_hz),
        "sweep_amplitude": amplitude,
        "bouncing_during_sweep": bool(result.summary.get("bouncing")),
        **deviation,
        "frequency_hz": est.frequency.tolist(),
        "h1_magnitude": np.abs(est.h1).tolist(),
        "h1_phase_deg": np.degrees(np.angle(est.h1)).tolist(),
        "coherence": est.coherence.tolist(),
        "linear_magnitude": np.abs(h_lin).tolist(),
        "linear_phase_deg": np.degrees(np.angle(h_lin)).tolist(),
    }
    summary = [
        ("transfer", f"{est.input} → {output} at t = {t:g} s"),
        (
            "H1 vs linear model (coherence > 0.95)",
            f"{deviation['max_deviation_db']:.2f} dB at "
            f"{_hz(deviation['max_deviation_db_at_hz'])}, {deviation['max_deviation_deg']:.1f}° "
            f"at {_hz(deviation['max_deviation_deg_at_hz'])}",
        ),
        ("coherent part of the band", f"{100 * numbers['coherent_fraction']:.0f} %"),
    ]
    if deviation["points_below_floor"]:
        summary.append(
            (
                "left out (|H| > 120 dB below its peak: round-off)",
                f"{deviation['points_below_floor']} points",
            )
        )
    if numbers["bouncing_during_sweep"]:
        summary.append(("warning", "contact was lost during the sweep: lower the amplitude"))
    return Analysis(
        "transfer", numbers, [("transfer.png", "Transfer function (Bode)", png)], summary
    )


# -- modal analysis over the winding ----------------------------------------------------


def modal(
    scenario: Scenario, points: int = 40, harmonics: tuple[int, ...] = (1, 2, 3, 4)
) -> Analysis:
    """Closed-loop eigenfrequencies and damping ratios over the wound-roll diameter (core to
    ``winding.final_diameter``, else to the end of the nip table), with the
    revolution-frequency harmonics and their crossings."""
    if scenario.model == "distributed":  # mode shapes along the width, in-phase or rocking
        from .distributed_modal import modal as distributed_modal

        return distributed_modal(scenario)
    from .modal import crossings, modal_over_winding, modes_at
    from .plots_transfer_modal import campbell_figure
    from .transfer import core_config_of

    cfg = core_config_of(scenario)
    r_core = float(cfg["winding"]["core_radius"])
    r_end = final_radius(cfg) or max(float(max(cfg["nip"]["radius"])), 1.5 * r_core)
    diameters = np.linspace(2 * r_core * 1.02, 2 * r_end, points)
    sweep = modal_over_winding(scenario, diameters, by="diameter")
    found = crossings(scenario, diameters, harmonics=harmonics, sweep=sweep)
    t = analysis_time(cfg)
    at = modes_at(scenario, t)
    png = figure_png(campbell_figure(sweep, found, harmonics=harmonics))
    numbers = {
        "time_s": t,
        "modes_at_time": [
            {"name": n, "frequency_hz": float(f), "damping_ratio": float(z)}
            for n, f, z in zip(at.name, at.frequency, at.damping_ratio, strict=False)
        ],
        "diameter_m": diameters.tolist(),
        "frequency_hz": np.asarray(sweep.frequency).tolist(),
        "damping_ratio": np.asarray(sweep.damping_ratio).tolist(),
        "crossings": found,
    }
    summary = [
        (f"{n} mode at t = {t:g} s", f"{f:.3f} Hz, ζ = {100 * z:.2f} %")
        for n, f, z in zip(at.name, at.frequency, at.damping_ratio, strict=False)
    ]
    summary += [
        (
            f"{c['harmonic']}× revolution crosses {c['mode']}",
            f"D = {c['diameter_m']:.3f} m, t = {c['time_s']:.0f} s, {c['frequency_hz']:.2f} Hz",
        )
        for c in found
    ]
    return Analysis(
        "modal",
        numbers,
        [("campbell.png", "Eigenfrequencies over the winding (Campbell chart)", png)],
        summary,
    )


# -- gain limit of the sampled damping loop ---------------------------------------------


def drive_timing(cfg: dict) -> tuple[float, int, float]:
    """The drive's (sample time s, computation delay in samples, current-loop bandwidth Hz,
    ``inf`` for an ideal one): the scenario's mark on the stability chart."""
    drive = cfg["drive"]
    bandwidth = float(drive.get("current_loop_bandwidth", 1000.0))
    return (
        float(cfg["time"]["sample_time"]),
        int(bool(drive.get("computation_delay", True))),
        bandwidth if bandwidth < JSON_INF else math.inf,
    )


def stability(scenario: Scenario, t: float | None = None) -> Analysis:
    """Critical damping constant of the sampled loop at the scenario's sample time, delay and
    current-loop bandwidth (discrete-time closed-loop eigenvalues, the stiff slider resonance
    included), gain and phase margins at the scenario's B_L, and the limit versus sample time,
    delay and current-loop bandwidth (paper Q&A: "can a higher gain drive the system
    unstable?")."""
    if scenario.model == "distributed":  # two drives: in-phase and rocking loop
        from .distributed_jobs import stability as distributed_stability

        return distributed_stability(scenario, t)
    from .plots_stability import critical_damping_figure
    from .stability import (
        critical_damping_constant,
        critical_damping_constant_table,
        margins,
        phase_margin_limit,
        sampled_loop,
    )
    from .transfer import core_config_of, damping_constant_at

    cfg = core_config_of(scenario)
    t = winding_time_arg(cfg, t)
    loop = sampled_loop(cfg, t)
    b_crit = critical_damping_constant(loop)
    b = damping_constant_at(cfg, t) or float(cfg["drive"].get("damping_constant", 0.0))
    m = margins(loop, b) if b > 0 else {}
    b_pm45 = phase_margin_limit(loop, 45.0)
    table = critical_damping_constant_table(cfg, t)
    own_drive = drive_timing(cfg)
    png = critical_damping_figure(
        table, marks={"scenario B_L": b} if b > 0 else None, drive=own_drive
    )
    numbers = {
        "time_s": t,
        "critical_damping_constant": b_crit,
        "damping_constant": b,
        "margins": m,
        "phase_margin_45_limit": b_pm45,
        "sample_time_s": own_drive[0],
        "computation_delay": bool(own_drive[1]),
        "current_loop_bandwidth_hz": own_drive[2],
        "table": table["rows"],
    }
    gm, pm = m.get("gain_margin_db"), m.get("phase_margin_deg")
    summary = [
        ("critical damping constant", f"{b_crit:.4g} N·s/m"),
        ("scenario damping constant", f"{b:.4g} N·s/m"),
        ("gain margin", "-" if gm is None else f"{gm:.1f} dB"),
        (
            "phase margin",
            "-" if pm is None else ("no gain crossover" if math.isinf(pm) else f"{pm:.1f}°"),
        ),
        ("largest B_L with phase margin ≥ 45°", f"{b_pm45:.4g} N·s/m"),
        (
            "sample time, delay, current loop",
            f"{1e6 * own_drive[0]:.1f} µs, {'1 sample' if own_drive[1] else 'none'}, "
            f"{own_drive[2]:g} Hz",
        ),
    ]
    notes = [
        "Yes, a higher gain drives the loop unstable: above the critical damping constant the "
        "sampled loop (zero-order hold, computation delay, current loop, speed filter) has an "
        "eigenvalue outside the unit circle. The limit falls with a longer sample time, a "
        "computation delay and a slower current loop (chart below)."
    ]
    return Analysis(
        "stability",
        numbers,
        [
            (
                "stability.png",
                "Critical damping constant versus sample time, delay and current loop",
                png,
            )
        ],
        summary,
        notes,
    )


# -- operating range -------------------------------------------------------------------


def operating_range(
    scenario: Scenario,
    frequencies: tuple[float, ...] | None = None,
    damping_constants: tuple[float, ...] | None = None,
    workers: int | None = 2,
    scheduler: str | None = None,
) -> Analysis:
    """Largest excitation amplitude without bouncing versus frequency for several B_L, for a
    persistent disturbance (steady threshold of the linearised sampled loop, checked at the
    scenario's frequency by a faded-in time simulation) and a suddenly applied one (time
    simulations of the sine switched on at once, bisection on the amplitude), and the
    smallest B_L that keeps contact against the scenario's own (suddenly applied) disturbance.

    ``frequencies`` (Hz) default to :func:`.operating_range.frequency_grid` (dense around the
    scenario's eigenfrequencies and its excitation), ``damping_constants`` (N·s/m) to
    :func:`.operating_range.damping_grid` (below half the critical B_L). A case whose run
    diverges is reported as unstable, a case that fails is left out with its reason; neither
    loses the others.
    """
    from .operating_range import (
        PERSISTENT,
        SUDDEN,
        damping_grid,
        frequency_grid,
        min_damping_for_contact,
        operating_range_map,
    )
    from .plots_stability import operating_range_figure
    from .transfer import core_config_of

    cfg = core_config_of(scenario)
    kinds = {e["kind"] for e in cfg["excitation"]}
    if "sine" not in kinds and "film_stack" in kinds:
        return _film_stack_operating_range(scenario, cfg, workers, scheduler)
    if "sine" not in kinds:
        raise ValueError(
            "excitation: the operating range needs a 'sine' (force map over frequency) or a "
            "'film_stack' (height map over speed and diameter) excitation in the scenario"
        )
    if frequencies is None:
        frequencies = tuple(frequency_grid(cfg))
    if damping_constants is None:
        damping_constants = tuple(damping_grid(cfg))
    rng = operating_range_map(
        scenario, list(frequencies), list(damping_constants), workers=workers, scheduler=scheduler
    )
    need = min_damping_for_contact(scenario)
    exc = next(e for e in cfg["excitation"] if e["kind"] == "sine")
    f_exc = float(exc["frequency"])
    checks = _faded_in_checks(scenario, f_exc, rng["damping_constant"], workers, scheduler)
    png = operating_range_figure(
        rng, marks=[(f_exc, float(exc["amplitude"]), "scenario disturbance")]
    )
    amp = np.asarray(rng["amplitude"])
    unstable = np.asarray(rng["unstable"])
    unit = "m" if rng["target"] == "surface" else "N"
    persistent = np.asarray(rng["persistent_amplitude"])
    numbers = {
        "frequency_hz": rng["frequency"],
        "damping_constant": rng["damping_constant"],
        "persistent": {
            "disturbance": PERSISTENT,
            "method": (
                "steady penetration of the linearised sampled loop reaches the static one "
                "at some node (distributed: min_i delta_i,static / |H_delta_i(jω)|, both "
                "drives' loops closed)"
                if scenario.model == "distributed"
                else "steady penetration of the linearised sampled loop reaches the static "
                "one: (F_press / C_CW) / |H_delta(jω)|"
            )
            + "; checked by faded-in time simulations",
            "max_amplitude": np.where(np.isfinite(persistent), persistent, None).tolist(),
            "faded_in_checks": checks,
        },
        "suddenly_applied": {
            "disturbance": SUDDEN,
            "method": "bisection of time simulations, the sine switched on at its start "
            "(switch-on transient included)",
            "max_amplitude": amp.tolist(),
            "bouncing_amplitude": np.asarray(rng["bouncing_amplitude"]).tolist(),
            "unstable": unstable.tolist(),
        },
        "failed": rng["failed"],
        "target": rng["target"],
        "pressing_force": rng["pressing_force"],
        "simulations": rng["simulations"],
        "min_damping_for_contact": need,
    }
    freqs = rng["frequency"]
    summary = [
        (
            "smallest B_L keeping contact against the scenario's disturbance (suddenly applied)",
            _need(need),
        )
    ]
    for b, row, steady, bad, check in zip(
        rng["damping_constant"], amp, persistent, unstable, checks, strict=True
    ):
        summary.append(
            (
                f"B_L = {b:.3g} N·s/m, {PERSISTENT}",
                _range_line(freqs, steady, bad, f_exc, unit) + _check_line(check, unit),
            )
        )
        summary.append(
            (f"B_L = {b:.3g} N·s/m, {SUDDEN}", _range_line(freqs, row, bad, f_exc, unit))
        )
    runs = rng["simulations"] + need.get("simulations", 0) + sum(c["simulations"] for c in checks)
    summary.append(("time simulations", str(runs)))
    warnings = [f"a case failed and is left out: {f}" for f in rng["failed"]]
    return Analysis(
        "operating_range",
        numbers,
        [("operating_range.png", "Operating range: largest excitation without bouncing", png)],
        summary,
        warnings=warnings,
    )


def _faded_in_checks(scenario, frequency, damping_constants, workers, scheduler) -> list[dict]:
    """Per B_L: the steady threshold at ``frequency`` and the faded-in time simulation's
    bracket around it (they agree within ~1 % where the loop is linear in contact)."""
    from .operating_range import _faded_case, _pool_map

    cfg = scenario.to_core_config()
    cases = [(cfg, float(frequency), float(b)) for b in damping_constants]
    return [
        {"damping_constant": float(b), "error": f"{type(r).__name__}: {r}"}
        if isinstance(r, Exception)
        else r
        for b, r in zip(
            damping_constants, _pool_map(_faded_case, cases, workers, scheduler), strict=True
        )
    ]


def _check_line(check: dict, unit: str) -> str:
    if "error" in check:
        return f" (faded-in check failed: {check['error']})"
    if check.get("steady") is None or not math.isfinite(check["steady"]):
        return ""
    return (
        f"; faded-in simulation at {check['frequency']:g} Hz: contact kept at "
        f"{check['amplitude']:.4g} {unit}, bounces at {check['bouncing_amplitude']:.4g} {unit} "
        f"({100 * check['deviation']:+.2f} % from the steady threshold)"
    )


def _need(need: dict) -> str:
    """The smallest B_L keeping contact, in words: never the search floor as if a result."""
    b = need.get("damping_constant")
    if need.get("kept_without_damping"):
        return "contact is kept even without damping (B_L = 0)"
    if b is None or not math.isfinite(b):
        return f"none up to {need.get('upper_limit', math.nan):.4g} N·s/m (half the critical B_L)"
    if need.get("bouncing_damping_constant") == 0.0:
        return f"≤ {b:.4g} N·s/m (the search floor; without damping the rolls bounce)"
    return f"{b:.4g} N·s/m"


def _range_line(freqs, row, unstable, f_exc: float, unit: str) -> str:
    """One B_L's row of the map: unstable, or the amplitude at the excitation frequency and
    the smallest over the grid (the dip at a mode)."""
    row = np.asarray(row, dtype=float)
    if np.all(unstable) or not np.any(np.isfinite(row) | np.isinf(row)):
        return "unstable: the run diverges (B_L above the loop's limit)"
    parts = []
    if f_exc in freqs:
        parts.append(f"{row[freqs.index(f_exc)]:.4g} {unit} at {f_exc:g} Hz")
    if np.any(np.isfinite(row)):
        i = int(np.nanargmin(row))
        if freqs[i] == f_exc:
            parts.append("the smallest over the frequencies")
        else:
            parts.append(f"smallest {row[i]:.4g} {unit} at {freqs[i]:g} Hz")
    return "largest amplitude without bouncing " + ", ".join(parts)


def _film_stack_operating_range(
    scenario: Scenario, cfg: dict, workers: int | None, scheduler: str | None
) -> Analysis:
    """Per-revolution disturbance: the largest film-stack height without bouncing versus web
    speed at several wound-roll diameters over the winding."""
    from .operating_range import film_stack_range
    from .plots_stability import film_stack_range_figure

    v0 = float(cfg["winding"]["speed"])
    r_core = float(cfg["winding"]["core_radius"])
    r_end = final_radius(cfg) or max(float(max(cfg["nip"]["radius"])), 1.5 * r_core)
    speeds = [v0 * k for k in (0.4, 0.6, 0.8, 1.0, 1.2)]
    radii = list(np.linspace(1.5 * r_core, r_end, 4))
    rng = film_stack_range(scenario, speeds, radii, workers=workers, scheduler=scheduler)
    png = film_stack_range_figure(rng)
    h = np.asarray(rng["height"])
    numbers = {
        "speed_m_per_s": rng["speed"],
        "radius_m": rng["radius"],
        "max_height_m": h.tolist(),
        "damping_constant": rng.get("damping_constant"),
        "simulations": rng.get("simulations"),
    }
    summary = [
        (
            f"D = {2 * r:.2f} m",
            "largest film stack without bouncing "
            + ", ".join(
                f"{1e3 * hh:.3g} mm at {60 * v:.0f} m/min"
                for v, hh in zip(rng["speed"], row, strict=True)
            ),
        )
        for r, row in zip(rng["radius"], h, strict=True)
    ]
    return Analysis(
        "operating_range",
        numbers,
        [("operating_range.png", "Operating range: film stack over speed and diameter", png)],
        summary,
    )


# -- tuning ----------------------------------------------------------------------------


def tune(scenario: Scenario, workers: int | None = 2, scheduler: str | None = None) -> Analysis:
    """Recommended B_L: the largest bouncing margin against the scenario's disturbance while
    gain margin ≥ 6 dB and phase margin ≥ 45° hold at every diameter of the winding."""
    from .plots_stability import tuning_figure
    from .tuning import margins_over_damping, recommend_damping_constant

    rec = recommend_damping_constant(scenario, workers=workers, scheduler=scheduler)
    b = rec["recommended_damping_constant"]
    curve = margins_over_damping(
        scenario, rec["binding_diameter"], np.geomspace(b / 100, rec["admissible_limit"] * 3, 40)
    )
    png = tuning_figure(rec, curve)
    summary = [
        ("recommended damping constant", f"{b:.4g} N·s/m"),
        ("disturbance judged as", rec["disturbance_model"]),
        ("bouncing margin there", f"{rec['bouncing_margin']:.3g} × the disturbance")
        if rec["worst_bouncing_diameter"] is None
        else (
            "bouncing margin there",
            f"{rec['bouncing_margin']:.3g} × the disturbance over the winding (worst at "
            f"D = {rec['worst_bouncing_diameter']:.2f} m; "
            f"{rec['bouncing_margin_operating_point']:.3g} × at the operating point)",
        ),
        (
            "admissible limit",
            f"{rec['admissible_limit']:.4g} N·s/m ({rec['binding']} at "
            f"D = {rec['binding_diameter']:.2f} m)",
        ),
    ]
    worst = min(rec["margins"], key=lambda r: r["phase_margin_deg"])
    summary.append(
        (
            "worst margins over the winding",
            f"{min(r['gain_margin_db'] for r in rec['margins']):.1f} dB, "
            f"{worst['phase_margin_deg']:.1f}°",
        )
    )
    return Analysis(
        "tune",
        rec,
        [("tune.png", "Tuning: bouncing margin and admissible B_L", png)],
        summary,
        [rec.get("reasoning", "")],
    )


def reduction(scenario: Scenario, ratio: float = 10.0) -> Analysis:
    """Vibration reduction undamped/damped of the contact roll under the scenario's
    disturbance, and the B_L that reaches 1:``ratio`` (paper: "1-10 or more")."""
    from .plots_stability import reduction_figure
    from .reduction import damping_for_reduction, vibration_reduction

    now = vibration_reduction(scenario, responses=True)
    png = reduction_figure(now)
    now.pop("responses")
    target = damping_for_reduction(scenario, ratio=ratio)
    numbers = {"at_scenario_damping": now, "for_ratio": target, "ratio": ratio}
    summary = [
        ("undamped amplitude", f"{1e3 * now['undamped_amplitude']:.4g} mm"),
        (
            f"damped amplitude at {now['damping_constant']:.4g} N·s/m",
            f"{1e3 * now['damped_amplitude']:.4g} mm (1:{now['ratio']:.3g})",
        ),
        (f"B_L for 1:{ratio:g}", f"{target['damping_constant']:.4g} N·s/m"),
    ]
    figure = ("reduction.png", "Vibration reduction: undamped and damped response", png)
    return Analysis("reduction", numbers, [figure], summary)
