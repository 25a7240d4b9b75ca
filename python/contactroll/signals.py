"""The recorded signals: one table naming each column of ``timeseries.parquet`` with its SI
unit, the unit it is shown in and what it is (crates/dynamics/src/recorder.rs ``COLUMNS``).

The CLI, the figures, the parquet metadata and docs/scenario-format.md take units from here;
a new recorded column is one more row.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Signal", "SIGNALS", "signal", "unit_label"]


@dataclass(frozen=True)
class Signal:
    """One recorded column: ``unit`` SI, shown as ``shown`` = ``scale`` × the SI value."""

    name: str
    unit: str
    description: str
    shown: str
    scale: float = 1.0


def _m(name: str, description: str) -> Signal:
    return Signal(name, "m", description, "mm", 1e3)


def _ms(name: str, description: str) -> Signal:
    return Signal(name, "m/s", description, "mm/s", 1e3)


def _n(name: str, description: str) -> Signal:
    return Signal(name, "N", description, "N")


SIGNALS: dict[str, Signal] = {
    s.name: s
    for s in (
        Signal("t", "s", "time on the winding clock", "s"),
        _m("x_w", "wound-roll (mill-roll) displacement from the initial equilibrium"),
        _m("x_cw", "contact-roll displacement from the initial equilibrium"),
        _m("x_s", "slider displacement from the initial equilibrium"),
        _m("x_p", "frame (C-frame) displacement from the initial equilibrium"),
        _ms("v_w", "wound-roll velocity"),
        _ms("v_cw", "contact-roll velocity"),
        _ms("v_s", "slider velocity"),
        _ms("v_p", "frame velocity"),
        _m("delta", "penetration of the nip (> 0 in contact, < 0 lifted off)"),
        _n("f_nip", "nip force, total"),
        _n("f_mot", "motor force, total of the drives"),
        _n("f_d", "damping part of the force command, total"),
        _n("f_exc", "excitation force"),
        _n("f_set", "ramped pressing-force set point, total"),
        _m("u_surface", "surface excitation of the wound roll (runout, film stack, ...)"),
        Signal("radius", "m", "wound-roll radius R_W", "m"),
        _ms("speed_act", "measured speed of the tending-side drive (encoder, filtered)"),
        _ms("diff_speed", "speed_act less its continuous part, the input of F_d = B_L·diff_speed"),
        Signal("limited", "1", "1 while a force limit was active", "1"),
        Signal("drive_error", "1", "1 while a drive is in its error state (a trip: no force)", "1"),
    )
}


def signal(name: str) -> Signal:
    """The table row of a recorded column.

    Raises
    ------
    ValueError
        For a name that is not a recorded column, naming the columns.
    """
    try:
        return SIGNALS[name]
    except KeyError:
        raise ValueError(
            f"signal: '{name}' is not a recorded column ({', '.join(SIGNALS)})"
        ) from None


def unit_label(name: str) -> str:
    """``x_cw [mm]``: the name with the unit it is shown in (unknown columns: no unit)."""
    s = SIGNALS.get(name)
    return f"{name} [{s.shown}]" if s and s.shown != "1" else name
