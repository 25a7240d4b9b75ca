"""The winding clock: R_W(t)² = R_core² + h·v·t/π (t = 0 at the empty core), on a scenario's
core config (SI)."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["winding_growth", "wound_radius", "winding_time", "final_radius"]


def winding_growth(core_config: dict[str, Any], speed: float | None = None) -> float:
    """Growth rate of R_W² (m²/s): ``h·v/π`` (one film layer per revolution); ``speed``
    (m/s) defaults to the scenario's."""
    w = core_config["winding"]
    return w["film_thickness"] * (w["speed"] if speed is None else speed) / math.pi


def wound_radius(core_config: dict[str, Any], t):
    """Wound-roll radius R_W (m) at winding time(s) ``t`` (s), as the core computes it:
    ``R_W² = R_core² + h·v·t/π`` on the winding clock (not before the empty core, t ≥ 0; a
    frozen winding at ``time.start``). A float for a float ``t``, an array for an array."""
    import numpy as np

    w = core_config["winding"]
    clock = np.asarray(t, dtype=float)
    if w.get("frozen", False):
        clock = np.full(clock.shape, float(core_config["time"]["start"]))
    r = np.sqrt(float(w["core_radius"]) ** 2 + winding_growth(core_config) * np.maximum(clock, 0.0))
    return float(r) if r.ndim == 0 else r


def winding_time(core_config: dict[str, Any], radius: float, speed: float | None = None) -> float:
    """Winding time at which the wound roll has ``radius`` (m),
    ``t = π(R² − R_core²)/(h·v)``; ``speed`` (m/s) defaults to the scenario's.

    Raises
    ------
    ValueError
        For a radius below the core radius, or a roll that does not grow (speed 0).
    """
    w = core_config["winding"]
    v = float(w["speed"] if speed is None else speed)
    r0 = float(w["core_radius"])
    if radius < r0:
        raise ValueError(f"radius: {radius:g} m is below the core radius {r0:g} m")
    if radius > r0 and v <= 0:
        raise ValueError("winding.speed: 0 m/s never winds the roll up to the radius")
    return 0.0 if radius == r0 else (radius**2 - r0**2) / winding_growth(core_config, v)


def final_radius(core_config: dict[str, Any]) -> float | None:
    """Radius (m) of the full roll, ``winding.final_diameter / 2``, or None when not given;
    analyses "over the winding" stop there."""
    d = core_config["winding"].get("final_diameter")
    return None if d is None else 0.5 * float(d)
