"""The report's figure of the drive's state machine: the state over time (with faults), the
nip force against the rate-limited force set point, the scripted commands marked."""

from __future__ import annotations

import numpy as np

from ..command_section import DRIVE_FAULTS, DRIVE_STATES
from ..result import Result
from .figures import _legend, _png, fit_margins, subplots

__all__ = ["state_figure"]


def state_figure(result: Result) -> bytes | None:
    """Drive state and fault codes over time above nip force and ``f_set`` (PNG); None when
    the drives press all along without a fault (nothing to show)."""
    c = result.columns
    if "drive_state" not in c or not len(c["t"]):
        return None
    state, fault = c["drive_state"], c.get("drive_fault", np.zeros_like(c["drive_state"]))
    pressing = DRIVE_STATES.index("pressing")
    if np.all(state == pressing) and not np.any(fault):
        return None
    t = c["t"]
    fig, (ax, af) = subplots(2, 1, figsize=(10, 5.2), sharex=True, height_ratios=(1, 1.3))
    ax.step(t, state, where="post", color="tab:blue", lw=1.2, label="drive_state")
    if np.any(fault):
        ax.step(
            t,
            np.where(fault > 0, len(DRIVE_STATES) - 1, np.nan),
            where="post",
            color="tab:red",
            lw=3,
            label="fault: "
            + ", ".join(sorted({DRIVE_FAULTS[int(f)] for f in np.unique(fault) if f > 0})),
        )
        _legend(ax, loc="upper left", fontsize=8)
    ax.set_yticks(range(len(DRIVE_STATES)), DRIVE_STATES, fontsize=8)
    ax.set_ylim(-0.5, len(DRIVE_STATES) - 0.5)
    ax.grid(True, alpha=0.3)
    ax.set_title("Drive state machine: state, nip force and the rate-limited set point", y=1.0)
    for name, label, color, lw in (
        ("f_nip", "f_nip nip force", "tab:purple", 0.9),
        ("f_set", "f_set ramped set point (pressing)", "k", 1.1),
        ("f_mot", "f_mot motor force", "tab:red", 0.6),
    ):
        if name in c:
            af.plot(t, c[name] * 1e-3, color=color, lw=lw, label=label)
    af.set_ylabel("force [kN]")
    af.set_xlabel("time t [s]")
    af.grid(True, alpha=0.3)
    _legend(af, loc="best", fontsize=8)
    for entry in result.scenario.get("command", []) or []:
        when = entry.get("time")
        if when is None or not (t[0] <= when <= t[-1]):
            continue
        for a in (ax, af):
            a.axvline(when, color="k", lw=0.8, ls=":")
        ax.annotate(
            entry["command"],
            (when, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -12),
            textcoords="offset points",
            fontsize=8,
        )
    af.ticklabel_format(axis="x", useOffset=False)
    fit_margins(fig, left=1.15)
    return _png(fig)
