"""The lumped winder with its sampled controller, written the ordinary way with scipy.

This is the baseline of ``benchmarks/run.py``: the model of ``crates/dynamics/src/lumped.rs``
(paper Fig. 9) and the controller of ``crates/control/src/lib.rs`` (paper Fig. 3), written as
an engineer would without the native core: the controller in plain Python, the plant
integrated between controller samples by ``scipy.integrate.solve_ivp`` restarted at every
sample with the drive commands held (zero-order hold).

Semantics match the core one to one (so the two converge to the same trajectory):

- state ``[x_w, x_cw, x_s, x_p, v_w, v_cw, v_s, v_p, f_1, f_2]``, ``f_i`` the force of drive i
  after its first-order current loop; displacements along z from the unloaded configuration
  at ``t0``; the motor force pushes the slider toward the mill roll (−z) and the frame away;
- ``delta = (R(t) − R(t0)) + x_w − x_cw``, ElastoGap nip
  ``F = C·delta + clamp(b·ddelta, ±C·delta)`` for ``delta > 0``, else 0;
- radius, wound-roll mass and the nip stiffness/damping look-up are refreshed at each sample
  instant, the radius advanced linearly within the sample (as the core does);
- per-drive split: each of the ``count`` drives gets ``1/count`` of the force set point,
  the damping constant and the ramp rate;
- start in static equilibrium under the initial set points, retreating with the roll.

Only what the benchmark needs is supported: sine force excitations; other kinds raise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["DriveController", "Baseline"]


def _first_order_gain(sample_time: float, time_constant: float) -> float:
    return 1.0 if time_constant <= 0.0 else -math.expm1(-sample_time / time_constant)


def _quantise(position: float, resolution: float) -> float:
    if resolution <= 0.0:
        return position
    counts = position / resolution
    # Round half away from zero, as the core (truncation of counts ± 0.5).
    return int(counts + (0.5 if counts >= 0.0 else -0.5)) * resolution


@dataclass
class DriveController:
    """One feeding-drive controller (crates/control/src/lib.rs, integral part off)."""

    sample_time: float
    encoder_resolution: float
    speed_filter_time_constant: float
    suppression_time_constant: float
    force_ramp: float
    peak_force: float
    continuous_force: float
    thermal_time_constant: float
    standstill_derating: float
    standstill_speed: float
    computation_delay: bool
    position_prev: float = 0.0
    speed_filtered: float = 0.0
    speed_continuous: float = 0.0
    force_set_ramped: float = 0.0
    delayed_command: float = 0.0
    mean_square_force: float = 0.0
    gains: tuple = field(default=(), repr=False)

    def __post_init__(self):
        t = self.sample_time
        self.gains = (
            _first_order_gain(t, self.speed_filter_time_constant),
            _first_order_gain(t, self.suppression_time_constant),
            _first_order_gain(t, self.thermal_time_constant),
        )

    def reset(self, position: float, speed: float, force: float) -> None:
        self.position_prev = _quantise(position, self.encoder_resolution)
        self.speed_filtered = speed
        self.speed_continuous = speed if self.suppression_time_constant > 0.0 else 0.0
        self.force_set_ramped = force
        self.delayed_command = force
        self.mean_square_force = force * force

    def step(self, position: float, force_set: float, damping: float, enabled: bool):
        """One sample; returns (applied force command, speed_act, diff_speed)."""
        g_speed, g_supp, g_thermal = self.gains
        x = _quantise(position, self.encoder_resolution)
        speed_raw = (x - self.position_prev) / self.sample_time
        self.position_prev = x
        self.speed_filtered += g_speed * (speed_raw - self.speed_filtered)
        speed_act = self.speed_filtered
        if self.suppression_time_constant > 0.0:
            self.speed_continuous += g_supp * (speed_act - self.speed_continuous)
            diff_speed = speed_act - self.speed_continuous
        else:
            diff_speed = speed_act
        max_change = self.force_ramp * self.sample_time
        change = force_set - self.force_set_ramped
        self.force_set_ramped += min(max(change, -max_change), max_change)
        damping_force = damping * diff_speed if enabled else 0.0
        demanded = self.force_set_ramped + damping_force
        continuous = self.continuous_force
        if abs(speed_act) < self.standstill_speed:
            continuous *= self.standstill_derating
        limit = self.peak_force
        if math.isfinite(continuous) and self.mean_square_force >= continuous * continuous:
            limit = min(limit, continuous)
        command = min(max(demanded, -limit), limit)
        self.mean_square_force += g_thermal * (command * command - self.mean_square_force)
        if self.computation_delay:
            applied, self.delayed_command = self.delayed_command, command
        else:
            applied = command
        return applied, speed_act, diff_speed


class Baseline:
    """The lumped winder of a core config (the JSON tree of docs/scenario-format.md).

    Parameters
    ----------
    config : dict
        Core config (``Scenario.to_core_config()``).
    method : str
        ``solve_ivp`` method, "RK45" or "DOP853".
    rtol, atol : float
        Relative tolerance, and the absolute tolerance *relative to the state's scale*
        (positions 1e-3 m, velocities 1e-2 m/s, drive forces 1e3 N), so one number sets both.
    """

    SCALE = np.array([1e-3] * 4 + [1e-2] * 4 + [1e3] * 2)

    def __init__(self, config: dict, method: str = "DOP853", rtol: float = 1e-8, atol=None):
        self.method = method
        self.rtol = rtol
        self.atol = (rtol if atol is None else atol) * self.SCALE
        tm, w, p, d = config["time"], config["winding"], config["plant"], config["drive"]
        self.t0, self.t_end, self.T = tm["start"], tm["end"], tm["sample_time"]
        self.n_samples = round((self.t_end - self.t0) / self.T)
        self.frozen = w["frozen"]
        self.core_radius = w["core_radius"]
        self.growth = w["film_thickness"] * w["speed"] / math.pi
        self.mass_per_r2 = w["film_density"] * w["width"] * math.pi
        self.nip_r = np.asarray(config["nip"]["radius"])
        self.nip_k = np.asarray(config["nip"]["stiffness"])
        self.nip_b = np.asarray(config["nip"]["damping"])
        self.m_w0 = p["mill_roll_mass"]
        self.m_cw, self.m_s, self.m_p = (
            p["contact_roll_mass"],
            p["slider_mass"],
            p["frame_mass"],
        )
        self.c_w, self.b_w = p["mill_roll_stiffness"], p["mill_roll_damping"]
        self.c_s, self.b_s = p["slider_stiffness"], p["slider_damping"]
        self.c_p, self.b_p = p["frame_stiffness"], p["frame_damping"]
        self.count = d["count"]
        self.omega_cl = 2.0 * math.pi * d["current_loop_bandwidth"]
        if d.get("force_ripple", 0.0) != 0.0 or d.get("integral_time", 0.0) != 0.0:
            raise NotImplementedError("baseline: force ripple and integral part not modelled")
        self.sines = []
        for e in config.get("excitation", []):
            if e["kind"] != "sine" or e["target"] == "surface":
                raise NotImplementedError(f"baseline: excitation {e['kind']}/{e['target']}")
            index = ["mill_roll", "contact_roll", "slider", "frame"].index(e["target"])
            omega = 2.0 * math.pi * e["frequency"]
            self.sines.append((index, e["amplitude"], omega, e["phase"], e["start"], e["stop"]))
        self.schedule = sorted(config.get("schedule", []), key=lambda e: e["time"])
        self.force_set = d["force_set"]
        self.damping_constant = d["damping_constant"]
        self.damping_enabled = d["damping_enabled"]
        self.drives = [
            DriveController(
                sample_time=self.T,
                encoder_resolution=d["encoder_resolution"],
                speed_filter_time_constant=d["speed_filter_time_constant"],
                suppression_time_constant=d["suppression_time_constant"],
                force_ramp=d["force_ramp"] / self.count,
                peak_force=d["peak_force"],
                continuous_force=d["continuous_force"],
                thermal_time_constant=d["thermal_time_constant"],
                standstill_derating=d["standstill_derating"],
                standstill_speed=d["standstill_speed"],
                computation_delay=d["computation_delay"],
            )
            for _ in range(self.count)
        ]
        self.radius0 = self.radius(self.t0)
        self.on_sample(self.t0)
        self.command = [0.0, 0.0]

    # --- winding -------------------------------------------------------------------------
    def _clock(self, t: float) -> float:
        return max(self.t0 if self.frozen else t, 0.0)

    def radius(self, t: float) -> float:
        return math.sqrt(self.core_radius**2 + self.growth * self._clock(t))

    def radius_rate(self, t: float) -> float:
        return 0.0 if self.frozen else self.growth / (2.0 * self.radius(t))

    def on_sample(self, t: float) -> None:
        """Refresh radius, mass and the nip table at the sample instant (as the core)."""
        r = self.radius(t)
        self.t_sample, self.r_sample, self.r_rate = t, r, self.radius_rate(t)
        self.m_w = self.m_w0 + self.mass_per_r2 * self.growth * self._clock(t)
        self.k_cw = float(np.interp(r, self.nip_r, self.nip_k))
        self.b_cw = float(np.interp(r, self.nip_r, self.nip_b))

    # --- plant ---------------------------------------------------------------------------
    # Within a sample the integrator runs on the local time tau = t − t_sample in [0, T]:
    # on the winding clock (t ≈ 3500 s) a span (t, t + T) would be T only to 3.6e-9.
    def excitation(self, tau: float):
        f = [0.0, 0.0, 0.0, 0.0]
        for index, amp, omega, phase, start, stop in self.sines:
            since_start = self.t_sample - start + tau
            if 0.0 <= since_start and self.t_sample + tau < stop:
                f[index] += amp * math.sin(omega * since_start + phase)
        return f

    def penetration(self, tau: float, y) -> tuple[float, float]:
        growth = self.r_sample - self.radius0 + self.r_rate * tau
        return growth + y[0] - y[1], self.r_rate + y[4] - y[5]

    def nip_force(self, tau: float, y) -> float:
        delta, rate = self.penetration(tau, y)
        if delta <= 0.0:
            return 0.0
        spring = self.k_cw * delta
        return spring + min(max(self.b_cw * rate, -spring), spring)

    def rhs(self, tau, y):
        x_w, x_cw, x_s, x_p, v_w, v_cw, v_s, v_p, f1, f2 = y
        f_nip = self.nip_force(tau, y)
        f_s = self.c_s * (x_cw - x_s) + self.b_s * (v_cw - v_s)
        f_mot = f1 + (f2 if self.count > 1 else 0.0)
        e = self.excitation(tau)
        w = self.omega_cl
        return [
            v_w,
            v_cw,
            v_s,
            v_p,
            (-self.c_w * x_w - self.b_w * v_w - f_nip + e[0]) / self.m_w,
            (f_nip - f_s + e[1]) / self.m_cw,
            (f_s - f_mot + e[2]) / self.m_s,
            (-self.c_p * x_p - self.b_p * v_p + f_mot + e[3]) / self.m_p,
            w * (self.command[0] - f1),
            w * (self.command[1] - f2) if self.count > 1 else 0.0,
        ]

    def equilibrium(self, force: float) -> np.ndarray:
        y = np.zeros(10)
        y[3] = force / self.c_p
        y[0] = -force / self.c_w
        y[1] = y[0] - max(force, 0.0) / self.k_cw
        # The slider spring carries the pressing force: x_cw − x_s = F / C_S. (The core's
        # Lumped::equilibrium has + here, i.e. it starts 2F/C_S off; see docs/benchmarks.md.)
        y[2] = y[1] - force / self.c_s
        y[5] = y[6] = self.radius_rate(self.t0)
        y[8] = force / self.count
        if self.count > 1:
            y[9] = force / self.count
        return y

    # --- run -----------------------------------------------------------------------------
    def run(self, every: int = 1) -> dict:
        """Simulate the span; record every ``every``-th sample (after the controller step,
        before the plant step, as the core). Returns columns and stats."""
        if not math.isfinite(self.omega_cl):
            raise NotImplementedError("baseline: ideal current loop not modelled")
        y = self.equilibrium(self.force_set)
        y0 = y.copy()
        x_act = y[2] - y[3]
        for drive in self.drives:
            drive.reset(x_act, self.radius_rate(self.t0), self.force_set / self.count)

        def event(tau, y):
            return self.penetration(tau, y)[0]

        names = ("x_w", "x_cw", "x_s", "x_p", "v_w", "v_cw", "v_s", "v_p")
        cols = {k: [] for k in ("t", *names, "delta", "f_nip", "f_mot", "speed_act")}
        cols["diff_speed"] = []
        crossings = []
        n_rhs = 0
        next_schedule = 0
        for k in range(self.n_samples):
            t = self.t0 + k * self.T
            while next_schedule < len(self.schedule):
                entry = self.schedule[next_schedule]
                if entry["time"] > t + 1e-9 * self.T:
                    break
                self.force_set = entry.get("force_set", self.force_set)
                self.damping_constant = entry.get("damping_constant", self.damping_constant)
                self.damping_enabled = entry.get("damping_enabled", self.damping_enabled)
                next_schedule += 1
            self.on_sample(t)
            x_act = y[2] - y[3]
            speed_act = diff_speed = 0.0
            for i, drive in enumerate(self.drives):
                self.command[i], sa, ds = drive.step(
                    x_act,
                    self.force_set / self.count,
                    self.damping_constant / self.count,
                    self.damping_enabled,
                )
                if i == 0:  # tending side, as the core records
                    speed_act, diff_speed = sa, ds
            if k % every == 0:
                cols["t"].append(t)
                for j, name in enumerate(names):
                    cols[name].append(y[j] - y0[j] if j < 4 else y[j])
                cols["delta"].append(self.penetration(0.0, y)[0])
                cols["f_nip"].append(self.nip_force(0.0, y))
                cols["f_mot"].append(y[8] + (y[9] if self.count > 1 else 0.0))
                cols["speed_act"].append(speed_act)
                cols["diff_speed"].append(diff_speed)
            sol = solve_ivp(
                self.rhs,
                (0.0, self.T),
                y,
                method=self.method,
                rtol=self.rtol,
                atol=self.atol,
                events=event,
            )
            if sol.status < 0:
                raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
            n_rhs += sol.nfev
            crossings.extend((t + sol.t_events[0]).tolist())
            y = sol.y[:, -1]
        columns = {k: np.asarray(v) for k, v in cols.items()}
        stats = {"n_samples": self.n_samples, "n_rhs": n_rhs, "crossings": crossings}
        return {"columns": columns, "stats": stats}
