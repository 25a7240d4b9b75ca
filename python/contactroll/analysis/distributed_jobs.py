"""``contactroll analyse stability|transfer`` on a distributed scenario, and the summary's
damping-loop margins of a distributed run: the two drives' in-phase and rocking loops
(:mod:`.distributed_loop`) as :class:`.jobs.Analysis` objects (docs/distributed.md,
"Analyses")."""

from __future__ import annotations

import math

import numpy as np

from ..scenario import Scenario
from .distributed_loop import (
    LOOPS,
    closed_loop_frf,
    critical_damping_constants,
    drive_loops,
    loop_margins,
)
from .jobs import Analysis, drive_timing, sweep_scenario, winding_time_arg
from .plots_transfer_modal import figure_png

__all__ = ["stability", "transfer", "critical_damping_constant_table"]

_NAMES = {"in_phase": "in-phase", "rocking": "rocking", "both": "both ends (independent)"}


def critical_damping_constant_table(core_config: dict, t: float) -> dict:
    """The in-phase loop's critical B_L versus sample time, computation delay and current
    loop (the rocking loop closed at its B_r): :func:`.stability.critical_damping_constant_table`
    with the distributed drives' loop."""
    from .stability import critical_damping_constant
    from .stability import critical_damping_constant_table as table

    def in_phase(cfg: dict) -> float:
        return critical_damping_constant(drive_loops(cfg, t).loop("in_phase"))

    return table(core_config, t, critical_of=in_phase)


def _margin_text(m: dict) -> str:
    if not m:
        return "- (no damping)"
    gm, pm = m["gain_margin_db"], m["phase_margin_deg"]
    return f"gain {gm:.1f} dB, phase " + (
        "no gain crossover"
        if math.isinf(pm)
        else f"{pm:.1f}° at {m['phase_margin_frequency_hz']:.2f} Hz"
    )


def stability(scenario: Scenario, t: float | None = None) -> Analysis:
    """Critical damping constants of the two drives' sampled loops (in-phase, rocking, and for
    independent drives both ends together), their gain and phase margins at the scenario's
    B_L and B_r, the largest B with phase margin ≥ 45°, and the in-phase limit versus sample
    time, delay and current loop."""
    from .plots_stability import critical_damping_figure
    from .stability import phase_margin_limit
    from .transfer import core_config_of

    cfg = core_config_of(scenario)
    t = winding_time_arg(cfg, t)
    loops = drive_loops(cfg, t)
    crit = critical_damping_constants(loops)
    m = loop_margins(loops)
    pm45 = {name: phase_margin_limit(loops.loop(name), 45.0) for name in LOOPS}
    table = critical_damping_constant_table(cfg, t)
    own_drive = drive_timing(cfg)
    b, b_r = loops.damping_constant, loops.rocking_damping
    png = critical_damping_figure(
        table, marks={"scenario B_L": b} if b > 0 else None, drive=own_drive
    )
    numbers = {
        "time_s": t,
        "model": "distributed",
        "drives": loops.coupling,
        "critical_damping_constant": crit["in_phase"],
        "critical_damping_constants": crit,
        "damping_constant": b,
        "rocking_damping": b_r,
        "rocking_stiffness": loops.rocking_stiffness,
        "spectral_radius": loops.spectral_radius(),
        "margins": m["in_phase"],
        "margins_by_loop": m,
        "phase_margin_45_limit": pm45["in_phase"],
        "phase_margin_45_limits": pm45,
        "sample_time_s": own_drive[0],
        "computation_delay": bool(own_drive[1]),
        "current_loop_bandwidth_hz": own_drive[2],
        "table": table["rows"],
    }
    summary = [
        (f"critical {_NAMES[k]} damping constant", f"{v:.4g} N·s/m") for k, v in crit.items()
    ]
    summary += [
        ("drives", loops.coupling),
        ("scenario B_L, rocking B_r", f"{b:.4g}, {b_r:.4g} N·s/m"),
        ("in-phase loop margins", _margin_text(m["in_phase"])),
        ("rocking loop margins", _margin_text(m["rocking"])),
        (
            "largest B with phase margin ≥ 45° (in-phase, rocking)",
            f"{pm45['in_phase']:.4g}, {pm45['rocking']:.4g} N·s/m",
        ),
        (
            "sample time, delay, current loop",
            f"{1e6 * own_drive[0]:.1f} µs, {'1 sample' if own_drive[1] else 'none'}, "
            f"{own_drive[2]:g} Hz",
        ),
    ]
    notes = [
        "Two drives, one at each end: the in-phase loop (mean encoder position → common force, "
        "B_L) and the rocking loop (half the encoder difference → differential force, B_r; "
        "independent drives are this with B_r = B_L). Each loop's limit and margins hold with "
        "the other loop closed at its scenario value; the chart is the in-phase loop's."
    ]
    return Analysis(
        "stability",
        numbers,
        [
            (
                "stability.png",
                "Critical in-phase damping constant versus sample time, delay and current loop",
                png,
            )
        ],
        summary,
        notes,
    )


def transfer(
    scenario: Scenario,
    target: str = "contact_roll",
    band_hz: tuple[float, float] = (3.0, 45.0),
    amplitude: float | None = None,
    periods: int = 5,
    period_s: float = 10.0,
    t: float | None = None,
) -> Analysis:
    """Frequency response of the distributed winder to a force on ``target`` (contact_roll,
    mill_roll, slider, frame) at the position of the scenario's first excitation (default
    the middle): the nip force (in-phase) and the rocking line load (half the difference of
    the end nodes' line loads), the H1 estimate of a simulated periodic log sweep there
    against :func:`.distributed_loop.closed_loop_frf`."""
    from ..simulate import simulate
    from .plots_transfer_modal import bode_figure
    from .transfer import (
        compare_frf,
        core_config_of,
        estimate_frf,
        set_point_at,
    )

    cfg = core_config_of(scenario)
    t = winding_time_arg(cfg, t)
    if target not in ("contact_roll", "mill_roll", "slider", "frame"):
        raise ValueError(
            f"--target: '{target}' is not one of contact_roll, mill_roll, slider, frame (a "
            "force at the excitation's place on the distributed model)"
        )
    positions = cfg["distributed"].get("excitation_positions") or []
    y = float(positions[0]) if positions else 0.5 * float(cfg["winding"]["width"])
    force = float(set_point_at(cfg, "force_set", t))
    if amplitude is None:
        # A fifth of the lumped sweep's: off the middle the rocking mode (ζ of a few %)
        # amplifies it at the ends.
        amplitude = 0.02 * max(force, 1000.0)
    sc = sweep_scenario(
        scenario,
        target,
        band_hz,
        amplitude,
        periods,
        period_s,
        t,
        1,
        {"distributed.excitation_positions": [y] * periods, "distributed.excitation_widths": None},
    )
    result = simulate(sc)
    nodes = result.nodes
    t_nodes = np.asarray(nodes["t"])
    load = np.asarray(nodes["line_load"])
    columns = {
        "t": t_nodes,
        "f_exc": np.interp(t_nodes, result.columns["t"], result.columns["f_exc"]),
        "f_nip": np.interp(t_nodes, result.columns["t"], result.columns["f_nip"]),
        "rocking_line_load": 0.5 * (load[:, 0] - load[:, -1]),
    }
    fs = 1.0 / float(np.median(np.diff(t_nodes)))
    kw = dict(
        window="boxcar",
        nperseg=int(round(period_s * fs)),
        noverlap=0,
        t_range=(t + period_s, t + periods * period_s),
        detrend=False,
    )
    # A force in the middle of a symmetric winder does not rock it: the nip force only.
    middle = abs(y - 0.5 * float(cfg["winding"]["width"])) < 1e-6
    outputs = ("f_nip",) if middle else ("f_nip", "rocking_line_load")
    est = {out: estimate_frf(columns, "f_exc", out, **kw) for out in outputs}
    f = est["f_nip"].frequency
    h = closed_loop_frf(sc, t, f, 0)
    width = float(np.diff(h["y"]).mean())
    # nodes.parquet's line load is the film's spring part k'·δ (the ElastoGap spring), N/m;
    # the end nodes carry half an element.
    spring = h["gap"] * (h["node_stiffness"] / np.where(h["edge"], 0.5 * width, width))[None, :]
    linear = {
        "f_nip": h["line_force"].sum(axis=1),
        "rocking_line_load": 0.5 * (spring[:, 0] - spring[:, -1]),
    }
    deviation = {
        out: compare_frf(f, est[out].h1, est[out].coherence, linear[out], band_hz) for out in est
    }
    figures = []
    labels = {"f_nip": "nip force (in-phase)", "rocking_line_load": "rocking line load"}
    for out in est:
        fig = bode_figure(
            est[out],
            linear=[(f, linear[out], "linearised model, both drives' sampled loops")],
            band=band_hz,
            title=f"f_exc at y = {y:g} m → {labels[out]}",
            output=out,
        )
        if out == "rocking_line_load":  # not a recorded column: its unit by hand
            fig.axes[0].set_ylabel("|rocking line load / f_exc| (dB re 1 (N/m)/N)")
        figures.append(
            (f"transfer_{out}.png", f"Transfer function to the {labels[out]}", figure_png(fig))
        )
    numbers = {
        "model": "distributed",
        "input": "f_exc",
        "target": target,
        "position_m": y,
        "time_s": t,
        "band_hz": list(band_hz),
        "sweep_amplitude": amplitude,
        "bouncing_during_sweep": bool(result.summary.get("bouncing")),
        "frequency_hz": f.tolist(),
        "outputs": {
            out: {
                **deviation[out],
                "h1_magnitude": np.abs(est[out].h1).tolist(),
                "h1_phase_deg": np.degrees(np.angle(est[out].h1)).tolist(),
                "coherence": est[out].coherence.tolist(),
                "linear_magnitude": np.abs(linear[out]).tolist(),
                "linear_phase_deg": np.degrees(np.angle(linear[out])).tolist(),
            }
            for out in est
        },
    }
    summary = [("transfer", f"f_exc on the {target} at y = {y:g} m, t = {t:g} s")]
    for out in est:
        d = deviation[out]
        summary.append(
            (
                f"H1 vs linear model, {labels[out]}",
                f"{d['max_deviation_db']:.2f} dB at {d['max_deviation_db_at_hz']:.2f} Hz, "
                f"{d['max_deviation_deg']:.1f}° at {d['max_deviation_deg_at_hz']:.2f} Hz "
                f"({100 * d['coherent_fraction']:.0f} % coherent)",
            )
        )
    if numbers["bouncing_during_sweep"]:
        summary.append(("warning", "contact was lost during the sweep: lower the amplitude"))
    return Analysis("transfer", numbers, figures, summary)
