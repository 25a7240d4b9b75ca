"""Stability of the sampled damping loop (paper Q&A: "can a higher gain drive the system
unstable?" — "It depends on the resolution in time inside the inverter and the resonances").

The plant, linearised in contact (``Simulator.linearised``), is discretised exactly with a
zero-order hold at the controller sample time, together with the current loop (first-order
lag). The controller of ``crates/control`` is written out as the same linear recursion:

    v_raw[k]  = (x[k] − x[k−1]) / T                      differenced encoder position
    v_f[k]    = v_f[k−1] + a·(v_raw[k] − v_f[k−1])        speed filter, a = 1 − e^(−T/τ_f)
    lp[k]     = lp[k−1] + b·(v_f[k] − lp[k−1])            continuous-part estimate
    F_d[k]    = B_L·(v_f[k] − lp[k])  (+ I part)          paper eq. {1}
    u[k]      = F_d[k−1] with computation delay, else F_d[k]

The closed loop is one matrix; its spectral radius crosses 1 at the critical damping
constant. Encoder quantisation and force limits are nonlinear and left out here.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenario import JSON_INF

__all__ = [
    "SampledLoop",
    "sampled_loop",
    "closed_loop_matrix",
    "spectral_radius",
    "critical_damping_constant",
    "Controller",
    "controller",
    "plant_transfer",
    "controller_transfer",
    "loop_transfer",
    "loop_response",
    "margins",
    "phase_margin_limit",
    "critical_damping_constant_table",
]

# State indices of the 8-state linear plant: [x_w, x_cw, x_s, x_p, v_w, v_cw, v_s, v_p].
_XS, _XP, _VS, _VP = 2, 3, 6, 7


def _lag_gain(sample_time: float, time_constant: float) -> float:
    return 1.0 if time_constant <= 0 else -np.expm1(-sample_time / time_constant)


@dataclass(frozen=True)
class SampledLoop:
    """The discretised plant (ZOH) and the controller constants of one operating point."""

    phi: np.ndarray  # plant (+ current loop) transition over one sample
    gamma: np.ndarray  # response to the held force command
    measure: np.ndarray  # row: encoder position x_act = x_s − x_p
    sample_time: float
    speed_gain: float
    suppression_gain: float | None
    integral_time: float
    delay: bool


def sampled_loop(
    scenario: Any, t: float | None = None, a_plant: np.ndarray | None = None
) -> SampledLoop:
    """Discretise the plant of a Scenario, a Result or a core config at winding time ``t``
    (s; default the middle of the analysis window, :func:`.transfer.analysis_time`).

    ``a_plant`` is the 8×8 state matrix without electronic damping; by default it is taken
    from the native core (``Simulator.linearised(t, damping=False)``).
    """
    from .transfer import analysis_time, core_config_of

    core_config = core_config_of(scenario)
    t = analysis_time(core_config) if t is None else float(t)
    if a_plant is None:
        from contactroll import _core

        a_plant = np.asarray(_core.Simulator(json.dumps(core_config)).linearised(t, False))
    drive, plant = core_config["drive"], core_config["plant"]
    T = float(core_config["time"].get("sample_time", 125e-6))
    b_force = np.zeros(8)
    # Motor force pushes the slider toward the mill roll (−z) and the frame away (+z).
    b_force[_VS] = -1.0 / plant["slider_mass"]
    b_force[_VP] = 1.0 / plant["frame_mass"]
    bandwidth = float(drive.get("current_loop_bandwidth", 1000.0))
    if bandwidth < JSON_INF:
        wc = 2 * np.pi * bandwidth
        a = np.zeros((9, 9))
        a[:8, :8] = a_plant
        a[:8, 8] = b_force
        a[8, 8] = -wc
        b = np.zeros(9)
        b[8] = wc
    else:
        a, b = a_plant, b_force
    n = a.shape[0]
    # Exact ZOH discretisation: expm of [[A, B], [0, 0]]·T.
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[:n, n] = b
    from contactroll._core import expm  # the core's Padé: no scipy import on every run's summary

    e = expm(aug * T)
    measure = np.zeros(n)
    measure[_XS], measure[_XP] = 1.0, -1.0
    tau_s = float(drive.get("suppression_time_constant", 2.0))
    return SampledLoop(
        phi=e[:n, :n],
        gamma=e[:n, n],
        measure=measure,
        sample_time=T,
        speed_gain=_lag_gain(T, float(drive.get("speed_filter_time_constant", 0.5e-3))),
        suppression_gain=_lag_gain(T, tau_s) if tau_s > 0 else None,
        integral_time=float(drive.get("integral_time", 0.0)),
        delay=bool(drive.get("computation_delay", True)),
    )


def closed_loop_matrix(loop: SampledLoop, damping_constant: float) -> np.ndarray:
    """One-sample transition of plant + controller for a total damping constant (N·s/m).

    State: [plant (n), x[k−1], v_f[k−1], lp[k−1], I[k−1], u_delayed]; the controller is
    :func:`controller` closed around the ZOH plant: ``w[k+1] = Φ·w + Γ·u``,
    ``u = c_out·c + d·x_act``, ``x_act = measure·w``.
    """
    ctrl = controller(loop, damping_constant)
    n = loop.phi.shape[0]
    m = np.zeros((n + 5, n + 5))
    m[:n, :n] = loop.phi + ctrl.d * np.outer(loop.gamma, loop.measure)
    m[:n, n:] = np.outer(loop.gamma, ctrl.c_out)
    m[n:, :n] = np.outer(ctrl.b, loop.measure)
    m[n:, n:] = ctrl.a
    return m


def spectral_radius(loop: SampledLoop, damping_constant: float) -> float:
    """Largest eigenvalue magnitude of the closed loop (< 1: stable).

    With an I part the loop has one structural eigenvalue at exactly z = 1: the integral of
    the measured speed is a position the controller cannot observe absolutely, so any
    constant integral state balanced by a static deflection is an equilibrium (the drive's
    anti-windup bounds it). That eigenvalue is left out; it does not grow.
    """
    ev = np.linalg.eigvals(closed_loop_matrix(loop, damping_constant))
    if loop.integral_time > 0:
        i = int(np.argmin(np.abs(ev - 1.0)))
        if abs(ev[i] - 1.0) < 1e-9:
            ev = np.delete(ev, i)
    return float(np.max(np.abs(ev)))


def _loop_of(loop_or_scenario: Any, t: float | None) -> SampledLoop:
    """A SampledLoop as given, or the one of a Scenario, Result or core config at ``t``."""
    if isinstance(loop_or_scenario, SampledLoop):
        return loop_or_scenario
    return sampled_loop(loop_or_scenario, t)


def critical_damping_constant(
    loop: Any,
    low: float = 1.0,
    high: float = 1e10,
    points: int = 200,
    *,
    t: float | None = None,
) -> float:
    """Smallest total damping constant (N·s/m) at which the sampled loop becomes unstable;
    ``inf`` if it stays stable up to ``high``.

    ``loop`` is a :class:`SampledLoop` or a Scenario, Result or core config, discretised at
    winding time ``t`` (s; default the middle of its analysis window)."""
    loop = _loop_of(loop, t)
    gains = np.geomspace(low, high, points)
    radii = np.array([spectral_radius(loop, g) for g in gains])
    unstable = np.nonzero(radii >= 1.0)[0]
    if unstable.size == 0:
        return float("inf")
    j = int(unstable[0])
    if j == 0:
        return float(gains[0])
    from scipy.optimize import brentq

    return float(
        brentq(lambda g: spectral_radius(loop, g) - 1.0, gains[j - 1], gains[j], xtol=1e-6)
    )


# -- the open loop, broken at the force command -------------------------------------------


@dataclass(frozen=True)
class Controller:
    """The sampled controller as a discrete state-space system from the encoder position
    ``x_act[k]`` (m) to the force command applied to the current loop ``u[k]`` (N).

    ``c[k+1] = a·c[k] + b·x_act[k]``, ``u[k] = c_out·c[k] + d·x_act[k]``, with the state
    ``c = [x[k−1], v_f[k−1], lp[k−1], I[k−1], u_delayed]`` of :func:`closed_loop_matrix`.
    """

    a: np.ndarray
    b: np.ndarray
    c_out: np.ndarray
    d: float


def controller(loop: SampledLoop, damping_constant: float) -> Controller:
    """The controller of ``crates/control`` as a linear state-space system (see
    :class:`Controller`), written out as its recursion:

        v_raw[k] = (x[k] − x[k−1]) / T,   v_f[k] = v_f[k−1] + a·(v_raw[k] − v_f[k−1]),
        lp[k] = lp[k−1] + b·(v_f[k] − lp[k−1]),   F_d[k] = B_L·(v_f[k] − lp[k]) (+ I part),
        u[k] = F_d[k−1] with computation delay, else F_d[k].
    """
    # Row vectors over [x_prev, v_f, lp, I, u_d, x_act]: the controller state and its input.
    size = 6
    i_xprev, i_vf, i_lp, i_int, i_u, i_in = range(size)
    T = loop.sample_time

    def unit(i: int) -> np.ndarray:
        r = np.zeros(size)
        r[i] = 1.0
        return r

    v_raw = (unit(i_in) - unit(i_xprev)) / T
    v_f = unit(i_vf) + loop.speed_gain * (v_raw - unit(i_vf))
    if loop.suppression_gain is None:
        lp = np.zeros(size)
    else:
        lp = unit(i_lp) + loop.suppression_gain * (v_f - unit(i_lp))
    diff = v_f - lp
    if loop.integral_time > 0:
        integral = unit(i_int) + damping_constant * T / loop.integral_time * diff
    else:
        integral = np.zeros(size)
    command = damping_constant * diff + integral
    applied = unit(i_u) if loop.delay else command
    new_state = np.vstack([unit(i_in), v_f, lp, integral, command])
    return Controller(a=new_state[:, :5], b=new_state[:, 5], c_out=applied[:5], d=float(applied[5]))


def _unit_circle(freqs: np.ndarray, sample_time: float) -> np.ndarray:
    return np.exp(1j * 2 * np.pi * np.asarray(freqs, dtype=float) * sample_time)


def plant_transfer(loop: SampledLoop, freqs) -> np.ndarray:
    """Pulse transfer ``P_d(z)`` of the ZOH plant (current loop included) from the held force
    command (N) to the encoder position ``x_act = x_s − x_p`` (m), at ``z = e^{jωT}``.

    Exact at the sample instants. A positive command presses (slider toward the mill roll),
    so ``P_d`` is negative at low frequency.
    """
    z = _unit_circle(freqs, loop.sample_time)
    n = loop.phi.shape[0]
    lam, vec = np.linalg.eig(loop.phi)
    if np.linalg.cond(vec) < 1e8:
        # Modal sum: P(z) = Σ (c·v_i)(w_i·Γ) / (z − λ_i), O(n) per frequency.
        residues = (loop.measure @ vec) * np.linalg.solve(vec, loop.gamma)
        return (residues[None, :] / (z[:, None] - lam[None, :])).sum(axis=1)
    resolvent = z[:, None, None] * np.eye(n) - loop.phi[None]
    x = np.linalg.solve(resolvent, np.broadcast_to(loop.gamma, (z.size, n))[..., None])
    return x[..., 0] @ loop.measure


def controller_transfer(loop: SampledLoop, damping_constant: float, freqs) -> np.ndarray:
    """Pulse transfer ``C(z)`` of the controller from encoder position (m) to the applied
    force command (N), computation delay included."""
    ctl = controller(loop, damping_constant)
    z = _unit_circle(freqs, loop.sample_time)
    resolvent = z[:, None, None] * np.eye(5) - ctl.a[None]
    x = np.linalg.solve(resolvent, np.broadcast_to(ctl.b, (z.size, 5))[..., None])
    return x[..., 0] @ ctl.c_out + ctl.d


def loop_transfer(loop: SampledLoop, damping_constant: float, freqs) -> np.ndarray:
    """Open loop of the damping loop broken at the force command, ``L = −P_d(z)·C(z)``.

    The closed loop of :func:`closed_loop_matrix` has the characteristic equation
    ``1 + L(z) = 0``, so the usual Nyquist reading applies (the open loop is stable: the
    plant is passive, the controller's filters are stable). At low frequency the loop is a
    velocity feedback, ``L ≈ B_L·jω/k``: phase +90°.

    Parameters
    ----------
    loop : SampledLoop
        The discretised plant and controller constants (:func:`sampled_loop`).
    damping_constant : float
        Total damping constant B_L, N·s/m.
    freqs : array_like
        Frequencies, Hz, in (0, 1/(2T)].

    Returns
    -------
    ndarray of complex
        ``L(e^{j2πfT})``, dimensionless.
    """
    freqs = np.atleast_1d(np.asarray(freqs, dtype=float))
    return -plant_transfer(loop, freqs) * controller_transfer(loop, damping_constant, freqs)


#: The largest condition number of the plant's eigenvectors for which :func:`loop_response`
#: sums the modes (relative error ≲ 1e10·ε ≈ 2e-6; the margins are read to 1e-3 dB).
MODAL_SUM_CONDITION = 1e10


def loop_response(loop: SampledLoop, damping_constant: float):
    """``f ↦ loop_transfer(loop, damping_constant, f)`` for many evaluations of one loop (the
    margins' grid and their root finding, every run's summary): the plant's modes are found
    once, and the controller is evaluated as the product of its recursion's factors
    (:func:`controller`; the same C(z) as ``transfer.controller_polynomials``) instead of a
    5×5 solve per frequency:

        C(z) = B_L · (1 − z⁻¹)/T · a/(1 − (1−a)z⁻¹) · (1−b)(1 − z⁻¹)/(1 − (1−b)z⁻¹)
               · (1 + (T/T_i)/(1 − z⁻¹)) · z⁻¹,

    suppression, I part and delay where the drive has them; ``1 − z⁻¹ = −expm1(−jωT)`` keeps
    its digits near z = 1. The modal sum's relative error is about cond(V)·ε for the plant's
    eigenvectors V: the distributed drives' loops have cond(V) ≈ 1e8 from the held other loop's
    structural poles at z = 0 (measured 1e-8 against :func:`loop_transfer`); beyond
    :data:`MODAL_SUM_CONDITION` it falls back to :func:`loop_transfer`.
    """
    T = loop.sample_time
    lam, vec = np.linalg.eig(loop.phi)
    if not np.linalg.cond(vec) < MODAL_SUM_CONDITION:
        return lambda freqs: loop_transfer(loop, damping_constant, freqs)
    residues = (loop.measure @ vec) * np.linalg.solve(vec, loop.gamma)
    a, b, ti = loop.speed_gain, loop.suppression_gain, loop.integral_time
    modes = list(zip(residues.tolist(), lam.tolist(), strict=True))

    def at(f: float) -> complex:
        # One frequency in Python complex arithmetic (the root finding's ~60 calls): a tenth
        # of the cost of the same expression on arrays of one element.
        theta = 2 * math.pi * T * f
        z_inv = complex(math.cos(theta), -math.sin(theta))
        diff = complex(2 * math.sin(0.5 * theta) ** 2, math.sin(theta))  # 1 − z⁻¹, accurately
        c = (damping_constant / T * a) * diff / (1.0 - (1.0 - a) * z_inv)
        if b is not None:
            c *= (1.0 - b) * diff / (1.0 - (1.0 - b) * z_inv)
        if ti > 0:
            c *= 1.0 + (T / ti) / diff
        if loop.delay:
            c *= z_inv
        z = z_inv.conjugate()
        return -sum(r / (z - pole) for r, pole in modes) * c

    def response(freqs) -> np.ndarray:
        if np.ndim(freqs) == 0:
            return np.array([at(float(freqs))])
        wt = 2 * np.pi * T * np.atleast_1d(np.asarray(freqs, dtype=float))
        z_inv = np.exp(-1j * wt)
        diff = -np.expm1(-1j * wt)  # 1 − z⁻¹
        c = (damping_constant / T * a) * diff / (1.0 - (1.0 - a) * z_inv)
        if b is not None:
            c = c * ((1.0 - b) * diff / (1.0 - (1.0 - b) * z_inv))
        if ti > 0:
            c = c * (1.0 + (T / ti) / diff)
        if loop.delay:
            c = c * z_inv
        p = (residues[None, :] / (np.conj(z_inv)[:, None] - lam[None, :])).sum(axis=1)
        return -p * c

    return response


def _frequency_grid(loop: SampledLoop, points: int = 6000, f_min: float = 0.01) -> np.ndarray:
    nyquist = 0.5 / loop.sample_time
    return np.concatenate([np.geomspace(f_min, nyquist * (1 - 1e-9), points - 1), [nyquist]])


def _refine(fun, f0: float, f1: float) -> float:
    from .numerics import bracketed_root  # not scipy.optimize (0.15 s) on every run's summary

    try:
        return float(bracketed_root(fun, f0, f1, xtol=1e-9, rtol=1e-12))
    except ValueError:
        return 0.5 * (f0 + f1)


def margins(
    loop: Any,
    damping_constant: float | None = None,
    points: int = 6000,
    *,
    t: float | None = None,
) -> dict:
    """Gain and phase margin of the damping loop at a damping constant.

    The loop gain is proportional to B_L (the whole speed controller, I part included, is
    scaled by it), so the gain margin is the factor by which B_L may grow before the sampled
    loop turns unstable: ``gain_margin_db = 20·log10(B_crit/B_L)``.

    Parameters
    ----------
    loop : SampledLoop, or a Scenario, Result or core config
        The discretised plant and controller constants (:func:`sampled_loop`, for a scenario
        at winding time ``t``, default the middle of its analysis window).
    damping_constant : float, optional
        Total damping constant B_L, N·s/m (> 0); default, for a scenario, its B_L in force at
        ``t``.
    points : int
        Frequency grid from 0.01 Hz to Nyquist on which crossings are located before each is
        refined by root finding.

    Returns
    -------
    dict
        ``gain_margin_db`` (dB; ``inf`` if the loop never reaches −180°),
        ``gain_margin_frequency_hz`` (Hz, the −180° crossing that sets it),
        ``phase_margin_deg`` (deg; ``inf`` if |L| < 1 everywhere),
        ``phase_margin_frequency_hz`` (Hz, the gain crossover that sets it),
        ``damping_constant`` (N·s/m) and ``sample_time`` (s).
    """
    if damping_constant is None and not isinstance(loop, SampledLoop):
        from .transfer import analysis_time, core_config_of, damping_constant_at

        cfg = core_config_of(loop)
        t = analysis_time(cfg) if t is None else float(t)
        damping_constant = damping_constant_at(cfg, t)
    loop = _loop_of(loop, t)
    if damping_constant is None or not damping_constant > 0:
        raise ValueError(f"damping_constant: {damping_constant!r} must be > 0 N·s/m")
    f = _frequency_grid(loop, points)
    L = loop_response(loop, damping_constant)
    values = L(f)
    gm, f_gm = np.inf, np.nan
    # −180° crossings: Im L changes sign where Re L < 0 (and Nyquist, where L is real).
    im = values.imag
    idx = np.nonzero(np.sign(im[:-1]) != np.sign(im[1:]))[0]
    candidates = [_refine(lambda x: L(x)[0].imag, f[i], f[i + 1]) for i in idx]
    candidates.append(float(f[-1]))
    for fc in candidates:
        lc = L(fc)[0]
        if lc.real < 0 and abs(lc.imag) <= 1e-6 * abs(lc) + 1e-300:
            g = 1.0 / abs(lc)
            if g < gm:
                gm, f_gm = g, fc
    pm, f_pm = np.inf, np.nan
    mag = np.abs(values) - 1.0
    idx = np.nonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))[0]
    for i in idx:
        fc = _refine(lambda x: abs(L(x)[0]) - 1.0, f[i], f[i + 1])
        p = 180.0 - abs(np.degrees(np.angle(L(fc)[0])))
        if p < pm:
            pm, f_pm = p, fc
    return {
        "damping_constant": float(damping_constant),
        "sample_time": loop.sample_time,
        "gain_margin_db": float(20 * np.log10(gm)) if np.isfinite(gm) else float("inf"),
        "gain_margin_frequency_hz": float(f_gm),
        "phase_margin_deg": float(pm),
        "phase_margin_frequency_hz": float(f_pm),
    }


def phase_margin_limit(
    loop: SampledLoop, min_phase_margin_deg: float = 45.0, points: int = 6000
) -> float:
    """Largest total damping constant (N·s/m) whose phase margin is at least the minimum.

    The phase of ``L`` does not depend on B_L (the loop gain is proportional to it), so the
    frequencies where the phase is within ``min_phase_margin_deg`` of −180° are fixed; the
    phase margin stays above the minimum while ``|L| < 1`` on all of them, i.e. up to
    ``B_L = 1 / max |L₁|`` over those frequencies, with ``L₁`` the loop at B_L = 1 N·s/m.
    Returns ``inf`` if the phase never comes that close to −180°.
    """
    f = _frequency_grid(loop, points)
    unit_loop = loop_response(loop, 1.0)

    def distance(x):  # degrees from −180°, minus the required margin
        return 180.0 - np.abs(np.degrees(np.angle(unit_loop(x)))) - (min_phase_margin_deg)

    d = distance(f)
    mag = np.abs(unit_loop(f))
    peak = float(np.max(mag[d < 0], initial=0.0))
    # The zone's edges (phase exactly at the margin), located by root finding.
    for i in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]:
        fc = _refine(lambda x: float(distance(x)[0]), f[i], f[i + 1])
        peak = max(peak, float(np.abs(unit_loop(fc))[0]))
    return 1.0 / peak if peak > 0 else float("inf")


# -- the limit versus sample time, delay and current-loop bandwidth -----------------------


def _drive_variant(core_config: dict, sample_time: float, delay: int, bandwidth: float) -> dict:
    if delay not in (0, 1):
        raise ValueError(f"delays: {delay!r} is not 0 or 1 (the controller delays one sample)")
    if not sample_time > 0:
        raise ValueError(f"sample_times: {sample_time!r} must be > 0 s")
    if not bandwidth > 0:
        raise ValueError(f"bandwidths: {bandwidth!r} must be > 0 Hz")
    cfg = json.loads(json.dumps(core_config))
    cfg["time"]["sample_time"] = float(sample_time)
    cfg["drive"]["computation_delay"] = bool(delay)
    cfg["drive"]["current_loop_bandwidth"] = float(min(bandwidth, 1e300))
    return cfg


def critical_damping_constant_table(
    scenario: Any,
    t: float | None = None,
    sample_times=(62.5e-6, 125e-6, 250e-6),
    delays=(0, 1),
    bandwidths=(500.0, 1000.0, 2000.0, float("inf")),
    critical_of=None,
) -> dict:
    """Critical total damping constant versus sample time, computation delay and current-loop
    bandwidth, from the discrete-time closed-loop eigenvalues (slider resonance included);
    ``critical_of(core_config)`` gives it per drive variant (default: the lumped loop's).

    Answers the paper's Q&A "can a higher gain drive the system unstable?": yes, above this
    B_L, and the limit depends "on the resolution in time inside the inverter and the
    resonances in the system".

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        Its drive gives the filters.
    t : float, optional
        Winding time of the operating point, s (default the middle of the analysis window).
    sample_times : sequence of float
        Controller sample times, s.
    delays : sequence of int
        Computation delay in samples, 0 or 1.
    bandwidths : sequence of float
        Current-loop bandwidths, Hz (``inf``: ideal current loop).

    Returns
    -------
    dict
        ``sample_time``, ``delay``, ``bandwidth`` (the axes as lists) and
        ``critical_damping_constant``: ndarray of shape
        ``(len(sample_times), len(delays), len(bandwidths))``, N·s/m; plus ``rows``, the same
        as a list of ``{sample_time, delay, bandwidth, critical_damping_constant}``.
    """
    from contactroll import _core

    from .transfer import analysis_time, core_config_of

    core_config = core_config_of(scenario)
    t = analysis_time(core_config) if t is None else float(t)
    if critical_of is None:
        a_plant = np.asarray(_core.Simulator(json.dumps(core_config)).linearised(t, False))

        def critical_of(cfg: dict) -> float:
            return critical_damping_constant(sampled_loop(cfg, t, a_plant))

    table = np.empty((len(sample_times), len(delays), len(bandwidths)))
    rows = []
    for i, T in enumerate(sample_times):
        for j, d in enumerate(delays):
            for k, bw in enumerate(bandwidths):
                cfg = _drive_variant(core_config, T, d, bw)
                b = critical_of(cfg)
                table[i, j, k] = b
                rows.append(
                    {
                        "sample_time": float(T),
                        "delay": int(d),
                        "bandwidth": float(bw),
                        "critical_damping_constant": float(b),
                    }
                )
    return {
        "t": float(t),
        "sample_time": [float(x) for x in sample_times],
        "delay": [int(x) for x in delays],
        "bandwidth": [float(x) for x in bandwidths],
        "critical_damping_constant": table,
        "rows": rows,
    }
