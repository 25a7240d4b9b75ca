"""Benchmark of the distributed model (issue 11, docs/benchmarks.md "Distributed model"),
measured side by side in one run:

(a) the core: the 51-node distributed paper winder (``scenarios/paper-winder-distributed.toml``,
    both 8 kHz drive controllers) over a span of winding from 3500 s, recording every 80
    samples: wall and CPU time, real-time factor;
(b) the same model written the way a user would without the core: the full FE model (both
    beams, Hermite elements, consistent mass, every DOF), the contact law per node, the
    controllers in plain Python (``baseline_scipy.DriveController``), the plant integrated
    between samples by ``scipy.integrate.solve_ivp`` restarted at every sample (BDF with the
    linear part as its Jacobian: an explicit method is bound by the element modes
    above 1 MHz), on a short window;
(c) the reduction's accuracy: the core against that full FE model on the window (largest
    difference of the smallest gap, the nip force and the contact roll's middle);
(d) with ``--winding``: the whole two-hour winding (``paper-winder-full`` with the distributed
    section: 0 → 7200 s, the sine throughout, recording every 800 samples).

    python benchmarks/distributed.py [--span 120] [--window 0.01] [--winding] [--out FILE]

Timings are on one core of a shared machine (the load average is recorded); nothing here is a
pass/fail test.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as la
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from baseline_scipy import DriveController  # noqa: E402

import contactroll  # noqa: E402
from contactroll import _core  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper-winder-distributed.toml"
RTOL = 1e-6


def benchmark_config(t0: float, span: float, every: int) -> dict:
    """The distributed paper winder pressing 3000 N from ``t0`` (static equilibrium), the
    1000 N 10 Hz sine in the middle of the contact roll from ``t0`` + 2 ms."""
    s = contactroll.load_scenario(SCENARIO)
    cfg = s.to_core_config()
    cfg["time"].update(start=t0, end=t0 + span, analysis_window=[t0, t0 + span])
    cfg["record"] = {"every": every, "windows": []}
    cfg["drive"]["force_set"] = 3000.0
    cfg["schedule"] = []
    cfg["excitation"][0]["start"] = t0 + 0.002
    return cfg


def winding_config() -> dict:
    """The two-hour winding of ``paper-winder-full`` with the distributed paper winder's
    section (docs/distributed.md), recording every 800 samples."""
    import tomllib

    from contactroll.scenario import Scenario
    from contactroll.shipped import scenario_path

    full = tomllib.loads(scenario_path("paper-winder-full").read_text(encoding="utf-8"))
    dist = tomllib.loads(SCENARIO.read_text(encoding="utf-8"))
    full.update(model="distributed", distributed=dist["distributed"], record={"every": 800})
    return Scenario.from_dict(full).to_core_config()


# -- (b) the full FE model written with numpy/scipy ----------------------------------------


def beam(nodes: int, length: float, ei: float, mu: float):
    """Stiffness and consistent mass of a uniform Hermite beam (w, θ per node)."""
    h = length / (nodes - 1)
    ke = ei / h**3 * np.array(
        [[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
         [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]]
    )  # fmt: skip
    me = mu * h / 420 * np.array(
        [[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
         [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]]
    )  # fmt: skip
    n = 2 * nodes
    k, m = np.zeros((n, n)), np.zeros((n, n))
    for e in range(nodes - 1):
        s = slice(2 * e, 2 * e + 4)
        k[s, s] += ke
        m[s, s] += me
    return k, m


def modal_damping(k: np.ndarray, m: np.ndarray, zeta: float) -> np.ndarray:
    """C = M·Φ·diag(2ζω)·Φᵀ·M over the flexible free-free modes."""
    w2, phi = la.eigh(k, m)
    keep = w2 > 1e-10 * w2.max()
    mp = m @ phi[:, keep]
    return mp @ np.diag(2 * zeta * np.sqrt(w2[keep])) @ mp.T


class FullFE:
    """The distributed winder of a core config with every FE degree of freedom."""

    def __init__(self, cfg: dict):
        d, p, w, tm = cfg["distributed"], cfg["plant"], cfg["winding"], cfg["time"]
        self.n = n = d["nodes"]
        width = w["width"]
        self.t0, self.T = tm["start"], tm["sample_time"]
        t0 = self.t0
        r2 = w["core_radius"] ** 2 + w["film_thickness"] * w["speed"] / math.pi * max(t0, 0)
        self.radius_rate = w["film_thickness"] * w["speed"] / math.pi / (2 * math.sqrt(r2))
        film_mu = w["film_density"] * math.pi * (r2 - w["core_radius"] ** 2)

        def section(roll):
            (s,) = roll["segments"]
            ro, ri = s["outer_radius"], s["inner_radius"]
            ei = s["youngs_modulus"] * math.pi / 4 * (ro**4 - ri**4)
            mu = s["density"] * math.pi * (ro**2 - ri**2) + s["added_mass_per_length"]
            return ei, mu

        ei_c, mu_c = section(d["contact_roll"])
        ei_m, mu_m = section(d["mill_roll"])
        kc, mc = beam(n, width, ei_c, mu_c)
        km, mm = beam(n, width, ei_m, mu_m + film_mu)
        cc = modal_damping(kc, mc, d["contact_roll"]["damping_ratio"])
        cm = modal_damping(km, beam(n, width, ei_m, mu_m)[1], d["mill_roll"]["damping_ratio"])
        self.dofs = N = 4 * n + 4
        c_at, m_at = 0, 2 * n
        self.slider, self.frame = [4 * n, 4 * n + 1], [4 * n + 2, 4 * n + 3]
        K, M, C = np.zeros((N, N)), np.zeros((N, N)), np.zeros((N, N))
        K[: 2 * n, : 2 * n], M[: 2 * n, : 2 * n], C[: 2 * n, : 2 * n] = kc, mc, cc
        K[2 * n : 4 * n, 2 * n : 4 * n] = km
        M[2 * n : 4 * n, 2 * n : 4 * n] = mm
        C[2 * n : 4 * n, 2 * n : 4 * n] = cm

        def spring(mat, i, j, value):
            mat[i, i] += value
            if j is not None:
                mat[j, j] += value
                mat[i, j] -= value
                mat[j, i] -= value

        for end, s in ((0, 0), (n - 1, 1)):
            spring(K, m_at + 2 * end, None, p["mill_roll_stiffness"] / 2)
            spring(C, m_at + 2 * end, None, p["mill_roll_damping"] / 2)
            spring(K, c_at + 2 * end, self.slider[s], p["slider_stiffness"] / 2)
            spring(C, c_at + 2 * end, self.slider[s], p["slider_damping"] / 2)
            spring(K, self.frame[s], None, p["frame_stiffness"] / 2)
            spring(C, self.frame[s], None, p["frame_damping"] / 2)
            M[self.slider[s], self.slider[s]] = p["slider_mass"] / 2
            M[self.frame[s], self.frame[s]] = p["frame_mass"] / 2
        self.contact_w = c_at + 2 * np.arange(n)
        self.mill_w = m_at + 2 * np.arange(n)
        trib = np.full(n, width / (n - 1))
        trib[[0, -1]] /= 2
        radius = math.sqrt(r2)
        nip = cfg["nip"]
        self.k_node = np.interp(radius, nip["radius"], nip["stiffness"]) / width * trib
        self.b_node = np.interp(radius, nip["radius"], nip["damping"]) / width * trib
        self.K, self.C = K, C
        self.Minv = np.linalg.inv(M)
        (e,) = cfg["excitation"]
        self.sine = (e["amplitude"], 2 * math.pi * e["frequency"], e["start"])
        self.mid = c_at + 2 * (n // 2)
        dr = cfg["drive"]
        self.omega_cl = 2 * math.pi * dr["current_loop_bandwidth"]
        self.drives = [
            DriveController(
                sample_time=self.T,
                encoder_resolution=dr["encoder_resolution"],
                speed_filter_time_constant=dr["speed_filter_time_constant"],
                suppression_time_constant=dr["suppression_time_constant"],
                force_ramp=dr["force_ramp"] / 2,
                peak_force=dr["peak_force"],
                continuous_force=dr["continuous_force"],
                thermal_time_constant=dr["thermal_time_constant"],
                standstill_derating=dr["standstill_derating"],
                standstill_speed=dr["standstill_speed"],
                computation_delay=dr["computation_delay"],
            )
            for _ in range(2)
        ]
        self.force, self.damping = dr["force_set"], dr["damping_constant"]
        # The linear part with every node closed: the BDF Jacobian, and the equilibrium.
        Kc = K.copy()
        Cc = C.copy()
        for i in range(n):
            a, b = self.mill_w[i], self.contact_w[i]
            spring(Kc, a, b, self.k_node[i])
            spring(Cc, a, b, self.b_node[i])
        f = np.zeros(N)
        for s in range(2):
            f[self.slider[s]] -= self.force / 2
            f[self.frame[s]] += self.force / 2
        u0 = np.linalg.solve(Kc, f)
        v0 = np.zeros(N)
        v0[self.contact_w] = self.radius_rate
        v0[self.slider] = self.radius_rate
        self.y = np.concatenate([u0, v0, [self.force / 2, self.force / 2]])
        jac = np.zeros((2 * N + 2, 2 * N + 2))
        jac[:N, N : 2 * N] = np.eye(N)
        jac[N : 2 * N, :N] = -self.Minv @ Kc
        jac[N : 2 * N, N : 2 * N] = -self.Minv @ Cc
        for s in range(2):
            col = np.zeros(N)
            col[self.slider[s]], col[self.frame[s]] = -1.0, 1.0
            jac[N : 2 * N, 2 * N + s] = self.Minv @ col
            jac[2 * N + s, 2 * N + s] = -self.omega_cl
        self.jac = jac
        x_act = [u0[self.slider[s]] - u0[self.frame[s]] for s in range(2)]
        for s, dc in enumerate(self.drives):
            dc.reset(x_act[s], self.radius_rate, self.force / 2)
        self.command = [self.force / 2] * 2
        # Absolute tolerance relative to the state's scale (1 mm, 1 cm/s, 1 kN), as the
        # lumped baseline: rtol sets both.
        scale = np.concatenate([np.full(N, 1e-3), np.full(N, 1e-2), [1e3, 1e3]])
        self.atol = RTOL * scale

    def gaps(self, t, u, v):
        growth = self.radius_rate * (t - self.t0)
        d = growth + u[self.mill_w] - u[self.contact_w]
        rate = self.radius_rate + v[self.mill_w] - v[self.contact_w]
        return d, rate

    def rhs(self, t, y):
        N = self.dofs
        u, v, f = y[:N], y[N : 2 * N], y[2 * N :]
        d, rate = self.gaps(t, u, v)
        spring = self.k_node * d
        nip = np.where(d > 0, spring + np.clip(self.b_node * rate, -spring, spring), 0.0)
        force = -self.K @ u - self.C @ v
        force[self.contact_w] += nip
        force[self.mill_w] -= nip
        for s in range(2):
            force[self.slider[s]] -= f[s]
            force[self.frame[s]] += f[s]
        amp, omega, start = self.sine
        if t >= start:
            force[self.mid] += amp * math.sin(omega * (t - start))
        dy = np.empty_like(y)
        dy[:N] = v
        dy[N : 2 * N] = self.Minv @ force
        dy[2 * N :] = self.omega_cl * (np.asarray(self.command) - f)
        return dy

    def run(self, samples: int):
        """Step ``samples`` controller samples; rows of (t, smallest gap, nip force, x_cw mid)."""
        N, rows = self.dofs, []
        y = self.y.copy()
        for k in range(samples):
            t = self.t0 + k * self.T
            u, v = y[:N], y[N : 2 * N]
            d, rate = self.gaps(t, u, v)
            spring = self.k_node * d
            nip = np.where(d > 0, spring + np.clip(self.b_node * rate, -spring, spring), 0.0)
            rows.append((t, d.min(), nip.sum(), u[self.mid] - self.y[self.mid]))
            for s, dc in enumerate(self.drives):
                x = u[self.slider[s]] - u[self.frame[s]]
                self.command[s] = dc.step(x, self.force / 2, self.damping / 2, True)[0]
            sol = solve_ivp(
                self.rhs, (t, t + self.T), y, method="BDF", jac=self.jac, rtol=RTOL,
                atol=self.atol,
            )  # fmt: skip
            if not sol.success:
                raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
            y = sol.y[:, -1]
        return np.array(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--span", type=float, default=120.0, help="core span, s")
    ap.add_argument("--window", type=float, default=0.02, help="baseline window, s")
    ap.add_argument("--winding", action="store_true", help="also the two-hour winding")
    ap.add_argument("--out", type=Path, default=HERE / "results_distributed.json")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    t0 = 3500.0

    # (a) the core over the span
    cfg = benchmark_config(t0, args.span, 80)
    sim = _core.DistributedSimulator(json.dumps(cfg, allow_nan=False))
    wall0, cpu0 = time.perf_counter(), time.process_time()
    out = sim.run()
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    st = out["stats"]
    samples = st["n_samples"]
    core = {
        "span_s": args.span,
        "samples": samples,
        "reduced_coordinates": st["reduced_coordinates"],
        "exact_samples": st["exact_samples"],
        "wall_s": wall,
        "cpu_s": cpu,
        "real_time_factor_wall": args.span / wall,
        "real_time_factor_cpu": args.span / cpu,
        "ns_per_sample_cpu": 1e9 * cpu / samples,
        "two_hour_winding_cpu_s": 7200.0 / args.span * cpu,
    }

    # (b) + (c) the full FE baseline on the window, the core on the same window
    wcfg = benchmark_config(t0, args.window, 1)
    full = FullFE(wcfg)
    n = round(args.window / wcfg["time"]["sample_time"])
    b0, c0 = time.perf_counter(), time.process_time()
    rows = full.run(n)
    b_wall, b_cpu = time.perf_counter() - b0, time.process_time() - c0
    ref = _core.DistributedSimulator(json.dumps(wcfg, allow_nan=False)).run()["columns"]
    errors = {}
    for j, name in ((1, "delta"), (2, "f_nip"), (3, "x_cw")):
        a, b = rows[:, j], np.asarray(ref[name])[:n]
        errors[name] = {
            "max_abs_difference": float(np.max(np.abs(a - b))),
            "range_of_the_signal": float(np.ptp(a)) if name != "delta" else float(np.max(a)),
        }
    baseline = {
        "window_s": args.window,
        "samples": n,
        "method": f"solve_ivp BDF, linear part as Jacobian, rtol {RTOL:g}, restarted every sample",
        "dofs": full.dofs,
        "wall_s": b_wall,
        "cpu_s": b_cpu,
        "real_time_factor_cpu": args.window / b_cpu,
    }
    ratio = baseline["cpu_s"] / n / (cpu / samples)
    result = {
        "machine": {"nproc": os.cpu_count(), "load_start": load0, "load_end": os.getloadavg()[0]},
        "core": core,
        "full_fe_baseline": baseline,
        "core_vs_baseline_per_sample_cpu": ratio,
        "reduction_vs_full_fe": errors,
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    if args.winding:
        wsim = _core.DistributedSimulator(json.dumps(winding_config(), allow_nan=False))
        wall0, cpu0 = time.perf_counter(), time.process_time()
        st = wsim.run()["stats"]
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        result["two_hour_winding"] = {
            "samples": st["n_samples"],
            "exact_samples": st["exact_samples"],
            "wall_s": wall,
            "cpu_s": cpu,
            "real_time_factor_cpu": 7200.0 / cpu,
            "real_time_factor_wall": 7200.0 / wall,
        }
        result["machine"]["load_end"] = os.getloadavg()[0]
    args.out.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
