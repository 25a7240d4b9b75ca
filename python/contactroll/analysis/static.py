"""``contactroll analyse static``: the static equilibrium of a distributed scenario under its
pressing force (paper Fig. 8): the bending lines of both rolls, the line load q(y) at the
nodes, the two drive forces and where the line opens (located between nodes)."""

from __future__ import annotations

import json

import numpy as np

from ..scenario import Scenario
from .jobs import Analysis
from .plots_transfer_modal import figure_png

__all__ = ["pressing_force", "static_equilibrium", "static"]


def pressing_force(scenario: Scenario) -> float:
    """The pressing force (N) the winder runs at: the largest force set point of the drive
    and the schedule (the paper winder ramps from 0 N to it)."""
    forces = [scenario.drive.force_set] + [
        e.force_set for e in scenario.schedule if e.force_set is not None
    ]
    return float(max(forces))


def static_equilibrium(scenario: Scenario, force: float | None = None, t: float | None = None):
    """The core's static solution (dict of lists, SI) at winding time ``t`` (default
    ``time.start``) under ``force`` (N, default :func:`pressing_force`).

    Raises
    ------
    ValueError
        If the scenario is not distributed, the force not positive, or there is no equilibrium.
    """
    from .. import _core

    if scenario.model != "distributed":
        raise ValueError(
            f"model: '{scenario.model}' has no bending lines (analyse static needs "
            'model = "distributed" and its [distributed] table)'
        )
    force = pressing_force(scenario) if force is None else float(force)
    if not force > 0:
        raise ValueError(
            f"drive.force_set: {force:g} N: analyse static needs a positive pressing force "
            "(drive.force_set or a schedule entry)"
        )
    config = json.dumps(scenario.to_core_config(), allow_nan=False)
    return _core.distributed_static(config, force, t)


def _figure(s: dict, force: float):
    import matplotlib.pyplot as plt

    y = np.asarray(s["y"])
    fig, (ax, aq) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    # Paper Fig. 8 shows the displacement unloaded -> pressed of the nodes at the contact line.
    ax.plot(y, 1e6 * np.asarray(s["contact_roll"]), "o-", ms=3, label="contact roll")
    ax.plot(y, 1e6 * np.asarray(s["mill_roll"]), "s-", ms=3, label="mill roll")
    if s.get("shaft") is not None:
        ax.plot(y, 1e6 * np.asarray(s["shaft"]), "--", label="contact-roll shaft")
    ax.set_ylabel("static displacement z (µm)")
    ax.set_title(f"Bending lines under {force:g} N (z: mill roll → contact roll)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    aq.plot(y, s["line_load"], "o-", ms=3, color="C2")
    for a, b in s["open_stretches"]:
        aq.axvspan(a, b, color="C3", alpha=0.15, lw=0)
    aq.set_xlabel("position along the width y (m), tending side at 0")
    aq.set_ylabel("line load q (N/m)")
    aq.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def static(scenario: Scenario, t: float | None = None) -> Analysis:
    """The static equilibrium as an :class:`Analysis` (``static.json``, ``static.png``)."""
    force = pressing_force(scenario)
    s = static_equilibrium(scenario, force, t)
    q = np.asarray(s["line_load"])
    closed = q > 0
    variation = float((q.max() - q[closed].min()) / q.mean()) if closed.any() else None
    numbers = {
        "time_s": scenario.time.start if t is None else t,
        "pressing_force_n": force,
        "y_m": s["y"],
        "contact_roll_m": s["contact_roll"],
        "mill_roll_m": s["mill_roll"],
        "shaft_m": s["shaft"],
        "penetration_m": s["penetration"],
        "line_load_n_per_m": s["line_load"],
        "drive_forces_n": {"tending": s["drive_forces"][0], "drive": s["drive_forces"][1]},
        "nip_force_n": s["nip_force"],
        "open_stretches_m": s["open_stretches"],
        "opened_length_m": s["opened_length"],
        "line_load_variation": variation,
        "iterations": s["iterations"],
        "contact_roll_mass_kg": s["contact_roll_mass"],
        "mill_roll_mass_kg": s["mill_roll_mass"],
    }
    summary = [
        ("pressing force", f"{force:g} N"),
        (
            "drive forces",
            f"tending {s['drive_forces'][0]:.1f} N, drive {s['drive_forces'][1]:.1f} N",
        ),
        ("line load", f"{q.min():.1f} … {q.max():.1f} N/m (mean {q.mean():.1f} N/m)"),
        ("opened length", f"{s['opened_length']:.4f} m of {s['y'][-1]:g} m"),
    ]
    png = figure_png(_figure(s, force))
    return Analysis(
        "static",
        numbers,
        [("static.png", "Static bending lines and line load (paper Fig. 8)", png)],
        summary,
    )
