"""Vibration reduction by the electronic damping: the ratio undamped/damped of the steady
contact-roll amplitude for a disturbance (the paper reports 1:10 or more).

Each ratio comes from two time simulations of the same scenario on the native core: one with
the speed controller off for the whole run, one with it on (at the scenario's or a given
B_L). The amplitude is the least-squares sine fit at the disturbance frequency over the
settled end of the run (robust against the encoder's quantisation noise); for a disturbance
without a single frequency it is half the peak-to-peak value there.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from ..scenario import Scenario

if TYPE_CHECKING:
    from ..result import Result

__all__ = [
    "steady_amplitude",
    "vibration_reduction",
    "damping_for_reduction",
]


def steady_amplitude(
    t: np.ndarray, x: np.ndarray, frequency: float | None, window: tuple[float, float]
) -> float:
    """Amplitude of a signal in a window: the sine fit ``a·sin ωt + b·cos ωt + c + d·t`` at
    ``frequency`` (Hz), or half the peak-to-peak value if ``frequency`` is ``None``."""
    sel = (t >= window[0]) & (t <= window[1])
    if np.count_nonzero(sel) < 8:
        raise ValueError(f"window: [{window[0]:g}, {window[1]:g}] s holds too few samples")
    ts, xs = t[sel], x[sel]
    if frequency is None:
        return 0.5 * float(np.ptp(xs))
    w = 2 * np.pi * frequency
    tc = ts - ts.mean()
    basis = np.column_stack([np.sin(w * ts), np.cos(w * ts), np.ones_like(ts), tc])
    (a, b, _, _), *_ = np.linalg.lstsq(basis, xs, rcond=None)
    return float(np.hypot(a, b))


def _disturbance_frequency(cfg: dict) -> float | None:
    for e in cfg["excitation"]:
        if e["kind"] == "sine":
            return float(e["frequency"])
    return None


def _with_damping(cfg: dict, enabled: bool, damping_constant: float | None) -> dict:
    cfg = copy.deepcopy(cfg)
    cfg["drive"]["damping_enabled"] = bool(enabled)
    for entry in cfg["schedule"]:
        if "damping_enabled" in entry:
            entry["damping_enabled"] = bool(enabled)
        if damping_constant is not None and "damping_constant" in entry:
            entry["damping_constant"] = float(damping_constant)
    cfg["schedule"] = [e for e in cfg["schedule"] if set(e) - {"time"}]
    if damping_constant is not None:
        cfg["drive"]["damping_constant"] = float(damping_constant)
    return cfg


def _response(cfg: dict, signal: str, window) -> tuple[np.ndarray, np.ndarray]:
    """One time simulation recorded in ``window`` only: (t in s, ``signal`` in SI)."""
    from contactroll.native import native_simulator

    cfg = copy.deepcopy(cfg)
    cfg["record"] = {"every": 1, "windows": [list(window)]}
    out = native_simulator(cfg).run()
    cols = out["columns"]
    if signal not in cols:
        raise ValueError(f"signal: {signal!r} is not a recorded column ({', '.join(cols)})")
    return np.asarray(cols["t"]), np.asarray(cols[signal])


def _amplitude(cfg: dict, signal: str, frequency: float | None, window) -> float:
    return steady_amplitude(*_response(cfg, signal, window), frequency, window)


def _settled_window(cfg: dict, window) -> tuple[float, float]:
    if window is not None:
        return (float(window[0]), float(window[1]))
    t0, t1 = cfg["time"]["start"], cfg["time"]["end"]
    return (0.5 * (t0 + t1), t1)


def _prepare(scenario: Scenario | Result | dict) -> dict:
    from .transfer import core_config_of

    return core_config_of(scenario)


def vibration_reduction(
    scenario_damped: Scenario | Result | dict,
    *,
    damping_constant: float | None = None,
    signal: str = "x_cw",
    frequency: float | None = None,
    window: tuple[float, float] | None = None,
    responses: bool = False,
) -> dict:
    """Ratio of the undamped to the damped steady amplitude of a signal.

    Parameters
    ----------
    scenario_damped : Scenario, Result or core config dict
        The winder or test stand with its disturbance (e.g. ``test-stand.toml``); any schedule
        switching the damping is overridden: off for the whole undamped run, on for the whole
        damped run.
    damping_constant : float, optional
        Total B_L of the damped run, N·s/m (default: the scenario's).
    signal : str
        Recorded column, default the contact-roll displacement ``x_cw`` (m).
    frequency : float, optional
        Frequency of the sine fit, Hz (default: the first sine excitation's; none: half the
        peak-to-peak value).
    window : (float, float), optional
        Settled window, s (default: the second half of the run).
    responses : bool
        Also return the two recorded responses in the window (for a figure).

    Returns
    -------
    dict
        ``ratio`` (undamped/damped), ``undamped_amplitude``, ``damped_amplitude`` (in the unit
        of ``signal``), ``damping_constant`` (N·s/m), ``frequency`` (Hz), ``window`` (s); with
        ``responses``, ``responses``: ``{"t", "undamped", "damped"}`` (arrays, s and SI).
    """
    cfg = _prepare(scenario_damped)
    if frequency is None:
        frequency = _disturbance_frequency(cfg)
    window = _settled_window(cfg, window)
    t, x_off = _response(_with_damping(cfg, False, None), signal, window)
    undamped = steady_amplitude(t, x_off, frequency, window)
    damped_cfg = _with_damping(cfg, True, damping_constant)
    t_on, x_on = _response(damped_cfg, signal, window)
    damped = steady_amplitude(t_on, x_on, frequency, window)
    extra = {"responses": {"t": t, "undamped": x_off, "damped": x_on}} if responses else {}
    return {
        **extra,
        "ratio": undamped / damped if damped > 0 else math.inf,
        "undamped_amplitude": undamped,
        "damped_amplitude": damped,
        "damping_constant": float(damped_cfg["drive"]["damping_constant"]),
        "frequency": frequency,
        "window": list(window),
        "signal": signal,
    }


def damping_for_reduction(
    scenario: Scenario | Result | dict,
    ratio: float = 10.0,
    *,
    signal: str = "x_cw",
    frequency: float | None = None,
    window: tuple[float, float] | None = None,
    low: float = 10.0,
    high: float | None = None,
    rel_tol: float = 1e-3,
) -> dict:
    """Smallest total B_L whose damped amplitude is ``1/ratio`` of the undamped one.

    Root finding on ``log B_L`` with one damped time simulation per step (the undamped run is
    done once). ``high`` defaults to half the sampled loop's critical B_L (6 dB gain margin).

    Returns
    -------
    dict
        ``damping_constant`` (N·s/m; ``inf`` if not reachable below ``high``), ``ratio``
        reached there, ``undamped_amplitude``, ``damped_amplitude``, ``target_ratio``,
        ``upper_limit`` (N·s/m).
    """
    from .distributed_loop import critical_damping_constant_of

    cfg = _prepare(scenario)
    if frequency is None:
        frequency = _disturbance_frequency(cfg)
    window = _settled_window(cfg, window)
    if high is None:
        high = 0.5 * critical_damping_constant_of(cfg, cfg["time"]["start"])
    undamped = _amplitude(_with_damping(cfg, False, None), signal, frequency, window)

    def excess(log_b: float) -> float:
        damped = _amplitude(_with_damping(cfg, True, math.exp(log_b)), signal, frequency, window)
        return math.log(undamped / damped) - math.log(ratio)

    lo, hi = math.log(low), math.log(high)
    out = {"target_ratio": float(ratio), "undamped_amplitude": undamped, "upper_limit": high}
    if excess(hi) < 0:
        return {**out, "damping_constant": math.inf, "ratio": math.nan, "damped_amplitude": None}
    if excess(lo) >= 0:
        b = low
    else:
        b = math.exp(brentq(excess, lo, hi, xtol=rel_tol))
    damped = _amplitude(_with_damping(cfg, True, b), signal, frequency, window)
    if undamped / damped < ratio and b < high:
        # The root is within rel_tol of b on either side: take the side that reaches the ratio.
        b = min(b * math.exp(2 * rel_tol), high)
        damped = _amplitude(_with_damping(cfg, True, b), signal, frequency, window)
    return {**out, "damping_constant": b, "ratio": undamped / damped, "damped_amplitude": damped}
