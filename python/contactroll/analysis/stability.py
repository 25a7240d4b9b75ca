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
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

__all__ = [
    "SampledLoop",
    "sampled_loop",
    "closed_loop_matrix",
    "spectral_radius",
    "critical_damping_constant",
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


def sampled_loop(core_config: dict, t: float, a_plant: np.ndarray | None = None) -> SampledLoop:
    """Discretise the plant of a core config at winding time ``t`` (s).

    ``a_plant`` is the 8×8 state matrix without electronic damping; by default it is taken
    from the native core (``Simulator.linearised(t, damping=False)``).
    """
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
    if bandwidth < 1e299:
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

    State: [plant (n), x[k−1], v_f[k−1], lp[k−1], I[k−1], u_delayed].
    """
    n = loop.phi.shape[0]
    i_xprev, i_vf, i_lp, i_int, i_u = n, n + 1, n + 2, n + 3, n + 4
    size = n + 5
    T = loop.sample_time

    def unit(i: int) -> np.ndarray:
        r = np.zeros(size)
        r[i] = 1.0
        return r

    x_now = np.zeros(size)
    x_now[:n] = loop.measure
    v_raw = (x_now - unit(i_xprev)) / T
    v_f = unit(i_vf) + loop.speed_gain * (v_raw - unit(i_vf))
    if loop.suppression_gain is None:
        lp = np.zeros(size)
    else:
        lp = unit(i_lp) + loop.suppression_gain * (v_f - unit(i_lp))
    diff = v_f - lp
    integral = unit(i_int)
    if loop.integral_time > 0:
        integral = integral + damping_constant * T / loop.integral_time * diff
    else:
        integral = np.zeros(size)
    command = damping_constant * diff + integral
    applied = unit(i_u) if loop.delay else command

    m = np.zeros((size, size))
    m[:n, :n] = loop.phi
    m[:n] += np.outer(loop.gamma, applied)
    m[i_xprev] = x_now
    m[i_vf] = v_f
    m[i_lp] = lp
    m[i_int] = integral
    m[i_u] = command
    return m


def spectral_radius(loop: SampledLoop, damping_constant: float) -> float:
    """Largest eigenvalue magnitude of the closed loop (< 1: stable)."""
    return float(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(loop, damping_constant)))))


def critical_damping_constant(
    loop: SampledLoop, low: float = 1.0, high: float = 1e10, points: int = 200
) -> float:
    """Smallest total damping constant (N·s/m) at which the sampled loop becomes unstable;
    ``inf`` if it stays stable up to ``high``."""
    gains = np.geomspace(low, high, points)
    radii = np.array([spectral_radius(loop, g) for g in gains])
    unstable = np.nonzero(radii >= 1.0)[0]
    if unstable.size == 0:
        return float("inf")
    j = int(unstable[0])
    if j == 0:
        return float(gains[0])
    return float(
        brentq(lambda g: spectral_radius(loop, g) - 1.0, gains[j - 1], gains[j], xtol=1e-6)
    )
