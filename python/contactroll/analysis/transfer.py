"""Transfer functions of the winder: estimated from simulations and exact for the linear model.

Two views of the same frequency response, which must agree where the contact holds:

- :func:`estimate_frf` — the H1 estimate ``H1 = Pxy / Pxx`` with its coherence, from the
  recorded columns of a simulated sweep or noise run (``scipy.signal.csd``/``welch``/
  ``coherence``);
- :func:`linear_frf` — the frequency response of the plant linearised in contact at a chosen
  winding time (``Simulator.linearised(t, damping=False)``), with the electronic damper closed
  either as the *sampled* controller of ``crates/control`` (a discrete-time system, see
  :func:`controller_frf`) or as an ideal continuous ``B_L``.

Sign convention (DESIGN.md §2): z points from the mill-roll centre toward the contact-roll
centre; a force input acts on its mass along +z; the motor force pushes the slider −z and the
frame +z.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenario import (  # set_point_at: re-exported for callers
    JSON_INF,
    set_point_at,
    wound_radius,
)
from .stability import _lag_gain

__all__ = [
    "FRFEstimate",
    "estimate_frf",
    "linear_frf",
    "controller_frf",
    "plant_masses",
    "damping_constant_at",
    "analysis_time",
    "compare_frf",
    "core_config_of",
    "INPUT_TARGETS",
    "OUTPUTS",
]

# States of the 8-state linear plant: [x_w, x_cw, x_s, x_p, v_w, v_cw, v_s, v_p].
_MASS_INDEX = {"mill_roll": 0, "contact_roll": 1, "slider": 2, "frame": 3}
INPUT_TARGETS = (*_MASS_INDEX, "surface")
OUTPUTS = (
    "x_w",
    "x_cw",
    "x_s",
    "x_p",
    "v_w",
    "v_cw",
    "v_s",
    "v_p",
    "delta",
    "f_nip",
    "f_mot",
    "f_d",
)


@dataclass(frozen=True)
class FRFEstimate:
    """An estimated frequency response.

    Attributes
    ----------
    frequency : ndarray
        Frequencies, Hz.
    h1 : ndarray of complex
        ``Pxy / Pxx``: output per unit input (e.g. m/N for ``f_exc`` → ``x_cw``).
    coherence : ndarray
        Magnitude-squared coherence, 0…1.
    input, output : str
        Column names.
    """

    frequency: np.ndarray
    h1: np.ndarray
    coherence: np.ndarray
    input: str
    output: str


# -- configs ------------------------------------------------------------------------------


def core_config_of(scenario_or_core_config: Any) -> dict:
    """The core config (dict, SI, inf as 1e300) of a Scenario, a Result or a core config."""
    from contactroll.scenario import json_safe

    obj = scenario_or_core_config
    if hasattr(obj, "to_core_config"):
        return obj.to_core_config()
    if hasattr(obj, "scenario") and isinstance(obj.scenario, dict):
        return json_safe(obj.scenario)
    if isinstance(obj, dict):
        return json_safe(obj)
    raise TypeError(f"expected a Scenario, a Result or a core config dict, got {type(obj)!r}")


def analysis_time(scenario: Any) -> float:
    """Winding time (s) an analysis of a scenario refers to: the middle of its analysis window
    (the whole span if none), or the start of a frozen winding."""
    core_config = core_config_of(scenario)
    tc = core_config["time"]
    if core_config["winding"].get("frozen"):
        return float(tc.get("start", 0.0))
    window = tc.get("analysis_window") or [tc.get("start", 0.0), tc["end"]]
    return 0.5 * (float(window[0]) + float(window[1]))


def plant_masses(core_config: dict, t: float) -> np.ndarray:
    """Masses [M_W(t), M_CW, M_S, M_P] (kg) of the lumped model at winding time ``t`` (s).

    ``M_W(t) = M_W0 + ρ·w·π·(R_W(t)² − R_core²)``, frozen at ``time.start`` if the winding is.
    """
    p, w = core_config["plant"], core_config["winding"]
    film = (
        w["film_density"]
        * w["width"]
        * np.pi
        * (wound_radius(core_config, t) ** 2 - w["core_radius"] ** 2)
    )
    return np.array(
        [p["mill_roll_mass"] + film, p["contact_roll_mass"], p["slider_mass"], p["frame_mass"]],
        dtype=float,
    )


def nip_coefficients(core_config: dict, t: float) -> tuple[float, float]:
    """Nip stiffness C_CW (N/m) and damping b_CW (N·s/m) at R_W(t), tables clamped."""
    nip = core_config["nip"]
    r = wound_radius(core_config, t)
    return (
        float(np.interp(r, nip["radius"], nip["stiffness"])),
        float(np.interp(r, nip["radius"], nip["damping"])),
    )


def damping_constant_at(core_config: dict, t: float) -> float:
    """Total damping constant B_L (N·s/m) in force at time ``t``: the initial value, then the
    schedule entries acting at or before t (:func:`contactroll.scenario.set_point_at`); 0
    while the damping is disabled."""
    value = float(set_point_at(core_config, "damping_constant", t))
    enabled = bool(set_point_at(core_config, "damping_enabled", t, True))
    return value if enabled else 0.0


def _plant_matrix(core_config: dict, t: float) -> np.ndarray:
    from contactroll import _core

    sim = _core.Simulator(json.dumps(core_config, allow_nan=False))
    return np.asarray(sim.linearised(float(t), False), dtype=float)


# -- the sampled controller ---------------------------------------------------------------


def controller_polynomials(
    core_config: dict, damping_constant: float, delay: bool | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete transfer function ``F_d(z) / x_act(z)`` of the speed controller (N/m).

    The recursion of ``crates/control`` (see :mod:`contactroll.analysis.stability`), as
    coefficients of ascending powers of ``z⁻¹`` (the convention of ``scipy.signal.freqz``):
    differencing ``(1 − z⁻¹)/T``, speed filter ``a/(1 − (1−a)z⁻¹)``, suppression of the
    continuous part ``(1−b)(1 − z⁻¹)/(1 − (1−b)z⁻¹)``, gain ``B_L``, optional I part
    ``1 + (T/T_i)/(1 − z⁻¹)`` and the computation delay ``z⁻¹``.

    Parameters
    ----------
    core_config : dict
        Core config (``time.sample_time`` and the ``drive`` section are used).
    damping_constant : float
        Total B_L, N·s/m.
    delay : bool, optional
        Include the one-sample computation delay; default from ``drive.computation_delay``.

    Returns
    -------
    b, a : ndarray
        Numerator and denominator in powers of ``z⁻¹``.
    """
    drive = core_config["drive"]
    T = float(core_config["time"].get("sample_time", 125e-6))
    parts = [(np.array([1.0, -1.0]) / T, np.array([1.0]))]
    af = _lag_gain(T, float(drive.get("speed_filter_time_constant", 0.5e-3)))
    parts.append((np.array([af]), np.array([1.0, -(1.0 - af)])))
    tau_s = float(drive.get("suppression_time_constant", 2.0))
    if tau_s > 0:
        bs = _lag_gain(T, tau_s)
        parts.append(((1.0 - bs) * np.array([1.0, -1.0]), np.array([1.0, -(1.0 - bs)])))
    ti = float(drive.get("integral_time", 0.0))
    if ti > 0:
        parts.append((np.array([1.0 + T / ti, -1.0]), np.array([1.0, -1.0])))
    if drive.get("computation_delay", True) if delay is None else delay:
        parts.append((np.array([0.0, 1.0]), np.array([1.0])))
    b, a = np.array([float(damping_constant)]), np.array([1.0])
    for nb, na in parts:
        # np.convolve, not np.polymul: polymul strips the leading zero of the delay z⁻¹.
        b, a = np.convolve(b, nb), np.convolve(a, na)
    return b, a


def controller_frf(
    core_config: dict,
    freqs: np.ndarray,
    damping_constant: float,
    sampled: bool = True,
    stage: str = "motor",
) -> np.ndarray:
    """Frequency response of the damping loop: force per encoder displacement (N/m).

    ``F(jω) = C(jω)·(x_s − x_p)(jω)``, the force pushing the slider toward the mill roll
    (−z) and the frame away (+z).

    With ``sampled=True``: ``C = C_d(e^{jωT}) · (1 − e^{−jωT})/(jωT) · 1/(1 + jω/ω_c)``, the
    discrete controller (:func:`controller_polynomials`), the zero-order hold and the current
    loop. This is the describing response of the sample-and-hold loop *neglecting aliasing*:
    the ZOH output also carries images at ``k/T ± f``, which the plant filters but does not
    remove, so it is valid well below the Nyquist frequency ``1/(2T)`` (here ≤ 40 Hz against
    4 kHz). With ``sampled=False``: the ideal continuous damper ``C = jω·B_L``.

    Parameters
    ----------
    core_config : dict
    freqs : array_like
        Frequencies, Hz.
    damping_constant : float
        Total B_L, N·s/m.
    sampled : bool
    stage : {"motor", "damping_force"}
        ``"motor"``: the motor force after delay, hold and current loop (column ``f_mot``);
        ``"damping_force"``: the controller's ``F_d`` sequence before delay and hold
        (column ``f_d``).

    Returns
    -------
    ndarray of complex
    """
    f = np.asarray(freqs, dtype=float)
    w = 2 * np.pi * f
    if not sampled:
        return 1j * w * float(damping_constant)
    from scipy import signal  # ~0.6 s to import: not on the path of every run's summary

    T = float(core_config["time"].get("sample_time", 125e-6))
    if stage == "damping_force":
        b, a = controller_polynomials(core_config, damping_constant, delay=False)
        _, c = signal.freqz(b, a, worN=w * T)
        return c
    if stage != "motor":
        raise ValueError(f"stage: expected 'motor' or 'damping_force', got {stage!r}")
    b, a = controller_polynomials(core_config, damping_constant)
    _, c = signal.freqz(b, a, worN=w * T)
    wt = w * T
    # (1 − e^{−jωT})/(jωT), written to stay finite at ω = 0.
    zoh = np.exp(-0.5j * wt) * np.sinc(wt / (2 * np.pi))
    bandwidth = float(core_config["drive"].get("current_loop_bandwidth", 1000.0))
    lag = 1.0 if bandwidth >= JSON_INF else 1.0 / (1.0 + 1j * f / bandwidth)
    return c * zoh * lag


# -- frequency responses ------------------------------------------------------------------


def estimate_frf(
    result_or_columns: Any,
    input: str = "f_exc",
    output: str = "x_cw",
    window: str | tuple | np.ndarray | None = None,
    nperseg: int | None = None,
    noverlap: int | None = None,
    t_range: tuple[float, float] | None = None,
    detrend: str = "linear",
) -> FRFEstimate:
    """H1 estimate of the frequency response between two recorded columns.

    ``H1(f) = Pxy(f) / Pxx(f)`` (cross spectrum over input auto spectrum, Welch averaging) and
    the coherence ``|Pxy|² / (Pxx·Pyy)``. H1 is unbiased by noise on the output; coherence
    below 1 marks noise, nonlinearity (bouncing, force limits, encoder quantisation) or
    leakage of lightly damped resonances within a segment.

    Parameters
    ----------
    result_or_columns : Result or dict of str to ndarray
        A simulated sweep, multi-sine or noise run; needs ``t``, ``input`` and ``output``.
    input, output : str
        Column names, e.g. ``"f_exc"`` (N) and ``"x_cw"`` (m).
    window : str, tuple or ndarray, optional
        Window of ``scipy.signal.get_window``; default ``"hann"``.
    nperseg : int, optional
        Samples per segment; default the largest power of two giving about 8 segments
        (with 50 % overlap: about 15 averages).
    noverlap : int, optional
        Default ``nperseg // 2``.
    t_range : (float, float), optional
        Time span (s) to use, e.g. the span of the excitation; default all samples.
    detrend : str
        Per-segment detrending (``"linear"`` removes the slow retreat of a growing roll).

    Returns
    -------
    FRFEstimate
    """
    columns = getattr(result_or_columns, "columns", result_or_columns)
    if not isinstance(columns, dict):
        raise TypeError(
            f"estimate_frf needs recorded columns (a Result or a dict of arrays), got "
            f"{type(result_or_columns).__name__}: simulate it first (contactroll.simulate)"
        )
    for name in ("t", input, output):
        if name not in columns:
            raise KeyError(f"column {name!r} not recorded (have: {', '.join(sorted(columns))})")
    t = np.asarray(columns["t"], dtype=float)
    x = np.asarray(columns[input], dtype=float)
    y = np.asarray(columns[output], dtype=float)
    if t_range is not None:
        keep = (t >= t_range[0]) & (t <= t_range[1])
        t, x, y = t[keep], x[keep], y[keep]
    if t.size < 16:
        raise ValueError(f"too few samples ({t.size}) for a transfer-function estimate")
    dt = np.diff(t)
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > 1e-6 * step:
        raise ValueError("samples are not evenly spaced (recording windows?): pass t_range")
    fs = 1.0 / step
    if nperseg is None:
        nperseg = int(2 ** np.floor(np.log2(max(t.size / 4.5, 16))))
    nperseg = min(int(nperseg), t.size)
    noverlap = nperseg // 2 if noverlap is None else int(noverlap)
    window = "hann" if window is None else window
    kw = dict(fs=fs, window=window, nperseg=nperseg, noverlap=noverlap, detrend=detrend)
    from scipy import signal

    f, pxx = signal.welch(x, **kw)
    _, pxy = signal.csd(x, y, **kw)
    _, coh = signal.coherence(x, y, **kw)
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = np.where(pxx > 0, pxy / pxx, np.nan)
    return FRFEstimate(frequency=f, h1=h1, coherence=coh, input=input, output=output)


def linear_frf(
    scenario_or_core_config: Any,
    t: float,
    freqs: np.ndarray,
    input_target: str = "contact_roll",
    output: str = "x_cw",
    sampled: bool = True,
    damping_constant: float | None = None,
) -> np.ndarray:
    """Frequency response of the linearised winder in contact at winding time ``t``.

    The plant is ``Simulator.linearised(t, damping=False)`` (8 states, nip closed), with the
    masses of the config (``M_W(t) = M_W0 + ρ·w·π·(R_W(t)² − R_core²)``, or frozen). The
    damping loop closes around it as the force ``F = C(jω)·(x_s − x_p)`` pushing the slider −z
    and the frame +z, with ``C`` from :func:`controller_frf`:

    - ``sampled=True``: the sampled controller of ``crates/control`` as a discrete-time system
      (differencing, speed filter, suppression high-pass, ``B_L``, optional I part,
      computation delay) times the zero-order hold ``(1 − e^{−jωT})/(jωT)`` times the current
      loop ``1/(1 + jω/ω_c)``. This **neglects aliasing** (the images of the held force at
      ``k/T ± f``): valid well below the Nyquist frequency ``1/(2T)``;
    - ``sampled=False``: the ideal continuous damper ``B_L·(v_s − v_p)``.

    Parameters
    ----------
    scenario_or_core_config : Scenario, Result or dict
    t : float
        Winding time (s) at which to linearise.
    freqs : array_like
        Frequencies, Hz.
    input_target : {"mill_roll", "contact_roll", "slider", "frame", "surface"}
        A force (N) on that mass along +z, or a displacement (m) of the wound-roll surface
        toward the contact roll.
    output : str
        ``x_w``, ``x_cw``, ``x_s``, ``x_p`` (m), ``v_*`` (m/s), ``delta`` (m, the dynamic part
        ``u + x_w − x_cw``; the slow retreat of the growing roll is left out), ``f_nip`` (N,
        ``C_CW·delta + b_CW·d(delta)/dt``), ``f_mot`` (N, dynamic motor force toward the mill
        roll), ``f_d`` (N, the controller's damping force before delay and hold).
    sampled : bool
    damping_constant : float, optional
        Total B_L (N·s/m); default the value in force at ``t`` (0 if damping is disabled).

    Returns
    -------
    ndarray of complex
        Output per unit input, e.g. m/N.
    """
    if input_target not in INPUT_TARGETS:
        raise ValueError(f"input_target: expected one of {INPUT_TARGETS}, got {input_target!r}")
    if output not in OUTPUTS:
        raise ValueError(f"output: expected one of {OUTPUTS}, got {output!r}")
    cfg = core_config_of(scenario_or_core_config)
    f = np.atleast_1d(np.asarray(freqs, dtype=float))
    w = 2 * np.pi * f
    a = _plant_matrix(cfg, t)
    m = plant_masses(cfg, t)
    kn, bn = nip_coefficients(cfg, t)
    bl = damping_constant_at(cfg, t) if damping_constant is None else float(damping_constant)

    b_motor = np.zeros(8)
    b_motor[6], b_motor[7] = -1.0 / m[2], 1.0 / m[3]
    measure = np.zeros(8)
    measure[2], measure[3] = 1.0, -1.0
    c_loop = controller_frf(cfg, f, bl, sampled=sampled)

    out = np.empty(f.size, dtype=complex)
    eye = np.eye(8)
    for i, (wi, ci) in enumerate(zip(w, c_loop, strict=True)):
        s = 1j * wi
        b_in = np.zeros(8, dtype=complex)
        u = 0.0
        if input_target == "surface":
            # u raises delta: the nip pushes the contact roll +z and the mill roll −z.
            u = 1.0
            f_u = kn + s * bn
            b_in[4], b_in[5] = -f_u / m[0], f_u / m[1]
        else:
            b_in[4 + _MASS_INDEX[input_target]] = 1.0 / m[_MASS_INDEX[input_target]]
        x = np.linalg.solve(s * eye - a - ci * np.outer(b_motor, measure), b_in)
        out[i] = _output(output, x, s, u, kn, bn, ci, measure, cfg, bl, f[i], sampled)
    return out


def _output(name, x, s, u, kn, bn, c_motor, measure, cfg, bl, f, sampled) -> complex:
    idx = {"x_w": 0, "x_cw": 1, "x_s": 2, "x_p": 3, "v_w": 4, "v_cw": 5, "v_s": 6, "v_p": 7}
    if name in idx:
        return complex(x[idx[name]])
    delta = u + x[0] - x[1]
    if name == "delta":
        return complex(delta)
    if name == "f_nip":
        return complex((kn + s * bn) * delta)
    x_act = measure @ x
    if name == "f_mot":
        return complex(c_motor * x_act)
    # f_d: the controller's damping force sequence (before delay, hold, current loop).
    c_d = controller_frf(cfg, np.array([f]), bl, sampled=sampled, stage="damping_force")[0]
    return complex(c_d * x_act)


#: Below this many dB under the largest |H| of the band a response is round-off, not a
#: measurement: such points are left out of a comparison.
FLOOR_DB = 120.0


def compare_frf(
    frequency: np.ndarray,
    h1: np.ndarray,
    coherence: np.ndarray,
    h_model: np.ndarray,
    band_hz: tuple[float, float],
    min_coherence: float = 0.95,
    floor_db: float = FLOOR_DB,
) -> dict:
    """How far an estimated frequency response lies from a model's, and where.

    Points count inside ``band_hz`` with coherence above ``min_coherence``, and only where the
    model's |H| is within ``floor_db`` of its largest value in the band (hundreds of dB down,
    both are round-off and their ratio means nothing).

    Returns
    -------
    dict
        ``max_deviation_db`` (|20·log10|H1/H||, dB) and ``max_deviation_db_at_hz`` (Hz),
        ``max_deviation_deg`` (|∠H1/H|, deg) and ``max_deviation_deg_at_hz``,
        ``coherent_fraction`` (of the band's points), ``points_compared``,
        ``points_below_floor`` (left out as round-off); NaN where nothing is compared.
    """
    f = np.asarray(frequency, dtype=float)
    h1, h_model = np.asarray(h1), np.asarray(h_model)
    inside = (f >= band_hz[0]) & (f <= band_hz[1])
    mag = np.abs(h_model)
    peak = float(np.max(mag[inside])) if inside.any() else 0.0
    above_floor = mag >= peak * 10 ** (-floor_db / 20) if peak > 0 else np.zeros(f.shape, bool)
    coherent = inside & (np.asarray(coherence) > min_coherence)
    good = coherent & above_floor & (np.abs(h1) > 0)
    out = {
        "coherent_fraction": float(coherent.sum() / max(inside.sum(), 1)),
        "points_compared": int(good.sum()),
        "points_below_floor": int((coherent & ~above_floor).sum()),
        "max_deviation_db": math.nan,
        "max_deviation_db_at_hz": math.nan,
        "max_deviation_deg": math.nan,
        "max_deviation_deg_at_hz": math.nan,
    }
    if good.any():
        ratio = h1[good] / h_model[good]
        db = np.abs(20 * np.log10(np.abs(ratio)))
        deg = np.abs(np.degrees(np.angle(ratio)))
        i, j = int(np.argmax(db)), int(np.argmax(deg))
        out.update(
            max_deviation_db=float(db[i]),
            max_deviation_db_at_hz=float(f[good][i]),
            max_deviation_deg=float(deg[j]),
            max_deviation_deg_at_hz=float(f[good][j]),
        )
    return out
