"""Derive and check the calibrated "paper winder" of docs/paper-winder.md.

Run ``python tools/calibrate_paper_winder.py``: it derives every calibrated parameter from the
stated readings of the paper, prints the predicted targets (eigenfrequencies, damping ratios,
dynamic nip-force ratios at 10 Hz, the transient margins of Table 1, the critical damping
constant of the sampled loop, the test-stand amplitudes) and checks that the shipped scenario
files in ``scenarios/`` carry the derived numbers.

The linear models here are written from scratch with numpy/scipy and do not use the native core,
so tests can import these plain functions as an independent cross-check of it:

* :func:`lumped_at` builds the 4-mass model (paper Fig. 9) of a scenario dict at a winding time;
* :func:`mass_damping_stiffness`, :func:`modes`, :func:`nip_force_ratio`,
  :func:`surface_transmissibility` are the continuous model (ideal velocity feedback B_L);
* :func:`sampled_loop` and :func:`critical_damping_constant` are the discrete-time loop (ZOH,
  current-loop lag, speed filter, continuous-part suppression, one sample of delay);
* :func:`simulate_linear` steps that loop in time with contact closed (no bouncing logic: a
  negative penetration in its output *is* the bounce).

Sign convention (DESIGN.md §2): z from the mill-roll centre toward the contact-roll centre,
degrees of freedom ``[x_w, x_cw, x_s, x_p]``, penetration ``delta = u + x_w - x_cw`` (dynamic
part), nip force ``C_CW·delta + b_CW·d(delta)/dt`` (pushes the contact roll +z), motor force
``f_mot`` (pressing positive) pushes the slider -z and the frame +z, ``F_d = B_L·(v_s - v_p)``.
"""

from __future__ import annotations

import math
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import linalg, optimize

TWO_PI = 2.0 * math.pi
REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"

# ------------------------------------------------------------------------------------------
# Readings of the paper and engineering choices (each one explained in docs/paper-winder.md)
# ------------------------------------------------------------------------------------------

#: Winding (paper: 10 m PET, 500 m/min, "at 3500 s, i.e. half of the final winding diameter").
CORE_RADIUS = 0.15  # m, empty core / mill roll
DIAMETER_AT_3500 = 0.80  # m, half of a final 1.6 m diameter (paper Q&A: 1.5-2 m)
T_CALIBRATION = 3500.0  # s on the winding clock
SPEED = 500.0 / 60.0  # m/s
WIDTH = 10.0  # m
FILM_DENSITY = 1390.0  # kg/m^3, PET

#: Eigenfrequencies read from paper Fig. 6 at 3500 s.
F_LOW, F_HIGH = 8.5, 13.5  # Hz

#: Masses (engineering estimates, see the doc).
MILL_ROLL_MASS = 2500.0  # kg, mill roll (steel tube 300 mm, shafts, clamping heads)
CONTACT_ROLL_MASS = 1200.0  # kg, steel shell on shaft, 10 m
SLIDER_MASS = 600.0  # kg, two sliders incl. linear-motor primaries
FRAME_MASS = 4000.0  # kg, two C-frames
FRAME_FREQUENCY = 30.0  # Hz, first eigenfrequency of the C-frame in z
SLIDER_STIFFNESS = 5.0e8  # N/m, slider guides + contact-roll bearings, both sides
CONTACT_ROLL_RADIUS = 0.15  # m

#: Structural damping ratios.
ZETA_MILL_ROLL = 0.02
ZETA_SLIDER = 0.05
ZETA_FRAME = 0.02
NIP_LOSS_FACTOR = 0.04  # loss factor eta of the wound film, b_CW = eta·C_CW/(2π f_ref)
NIP_LOSS_REFERENCE = 10.0  # Hz

#: Pfeiffer stack-test law of the PET film, sigma = K1 (exp(K2 eps) - 1), E_r = K2 (sigma + K1).
PFEIFFER_K1 = 2.0e3  # Pa
PFEIFFER_K2 = 150.0  # 1
NOMINAL_PRESSING_FORCE = 3000.0  # N, the line load the nip table is evaluated at
NIP_TABLE_RADII = tuple(round(0.15 + 0.05 * i, 2) for i in range(14))  # 0.15 ... 0.80 m

#: Drive (paper Fig. 3, DESIGN.md §2), totals over the two drives where it is a force.
DRIVE = {
    "count": 2,
    "sample_time": 125e-6,
    "current_loop_bandwidth": 1000.0,
    "computation_delay": True,
    "encoder_resolution": 1e-6,
    "speed_filter_time_constant": 0.5e-3,
    "suppression_time_constant": 2.0,
    "peak_force": 10e3,  # per drive
    "continuous_force": 6e3,  # per drive
    "standstill_derating": 0.7,
}
TABLE1_PRESSING = 3000.0  # N
TABLE1_FREQUENCY = 10.0  # Hz
TABLE1_RAMP = 1e5  # N/s
HIGH_DAMPING = 5e5  # N·s/m, the "higher damping constant" that keeps contact against 6000 N

#: Test stand (paper Fig. 10-12).
TS_MASS = 60.0  # kg, iron plates (M_CW)
TS_SLIDER_MASS = 8.0  # kg, slider of the damper motor (M_S)
TS_RESONANCE = 8.0  # Hz, "about 8 Hz"
TS_EXCITATION = 0.3e-3  # m
TS_FREQUENCY = 7.95  # Hz
TS_UNDAMPED_TARGET = 1.0e-3  # m
TS_DAMPING = 5.5e3  # N·s/m, Fig. 12 scaling 250 N / 45.3 mm/s, one drive
TS_PRELOAD = 1000.0  # N, pre-stressed springs (force_set of the damper drive)
TS_FRAME_MASS = 300.0  # kg, "the big mass of the C-frame could not be realized"
TS_FRAME_FREQUENCY = 60.0  # Hz
TS_SLIDER_FREQUENCY = 2000.0  # Hz, slider on C_S against the test mass ("C_S neglected")
TS_GROUND_MASS = 1.0e4  # kg, the exciter side made rigid
TS_GROUND_FREQUENCY = 150.0  # Hz

# ------------------------------------------------------------------------------------------
# Winding process
# ------------------------------------------------------------------------------------------


def film_thickness_for(core_radius: float, radius: float, time: float, speed: float) -> float:
    """Film thickness h that winds from ``core_radius`` to ``radius`` in ``time``."""
    return math.pi * (radius**2 - core_radius**2) / (speed * time)


def wound_radius(t: float, core_radius: float, film_thickness: float, speed: float) -> float:
    """R_W(t) = sqrt(R_core^2 + h v t / π), t on the winding clock."""
    return math.sqrt(core_radius**2 + film_thickness * speed * max(t, 0.0) / math.pi)


def winding_time(radius: float, core_radius: float, film_thickness: float, speed: float) -> float:
    """Winding-clock time at which the roll reaches ``radius``."""
    return math.pi * (radius**2 - core_radius**2) / (film_thickness * speed)


def wound_film_mass(radius: float, core_radius: float, width: float, density: float) -> float:
    """Mass of the wound film, ρ w π (R^2 - R_core^2)."""
    return density * width * math.pi * (radius**2 - core_radius**2)


# ------------------------------------------------------------------------------------------
# Two-mass chain ground - C_W - M_W - C_CW - M2 (M2 = M_CW + M_S)
# ------------------------------------------------------------------------------------------


def mass_ratio_limit(f1: float, f2: float) -> float:
    """Largest mu = M2/M_W for which the chain can have eigenfrequencies f1 and f2."""
    w1, w2 = (TWO_PI * f1) ** 2, (TWO_PI * f2) ** 2
    return (w1 + w2) ** 2 / (4.0 * w1 * w2) - 1.0


def two_mass_split(f1: float, f2: float, mu: float, mill_roll_higher: bool = True):
    """Uncoupled squared frequencies (C_W/M_W, C_CW/M2) giving eigenfrequencies f1, f2.

    The characteristic equation is λ² - (a + μc + c)λ + a c = 0 with a = C_W/M_W and
    c = C_CW/M2, so a and (1+μ)c are the roots of y² - S y + P (1+μ) = 0 (S, P sum and product
    of the squared eigen-circular-frequencies). ``mill_roll_higher`` picks the root with the mill
    roll alone on C_W above the contact roll alone on the nip.
    """
    s = (TWO_PI * f1) ** 2 + (TWO_PI * f2) ** 2
    p = (TWO_PI * f1) ** 2 * (TWO_PI * f2) ** 2
    disc = s * s - 4.0 * p * (1.0 + mu)
    if disc < 0.0:
        raise ValueError(f"mu={mu:.3f} above the limit {mass_ratio_limit(f1, f2):.3f}")
    lo, hi = (s - math.sqrt(disc)) / 2.0, (s + math.sqrt(disc)) / 2.0
    a, y = (hi, lo) if mill_roll_higher else (lo, hi)
    return a, y / (1.0 + mu)


# ------------------------------------------------------------------------------------------
# Wound film: Pfeiffer stack-test law and the nip (Winkler layer under a cylinder)
# ------------------------------------------------------------------------------------------


def pfeiffer_stress(strain, k1: float, k2: float):
    """Stack-test stress σ = K1 (exp(K2 ε) - 1) (Pa)."""
    return k1 * np.expm1(k2 * np.asarray(strain))


def pfeiffer_modulus(stress, k1: float, k2: float):
    """Radial (stack) modulus E_r = dσ/dε = K2 (σ + K1) (Pa)."""
    return k2 * (np.asarray(stress) + k1)


def nip_contact(line_load: float, r_eff: float, k1: float, k2: float, depth: float):
    """Contact of a rigid cylinder on a Winkler layer of wound film.

    Layer modulus k_f = E_r(p)/depth with E_r from the Pfeiffer law at the mean contact
    pressure p = q/(2a); half width a = (3 q R_eff / (2 k_f))^(1/3) (Winkler-Hertz); tangent
    stiffness per unit width 2 k_f a. Returns (a, p, E_r, stiffness per width).
    """
    a = 0.01
    for _ in range(200):
        p = line_load / (2.0 * a)
        kf = float(pfeiffer_modulus(p, k1, k2)) / depth
        a_new = (1.5 * line_load * r_eff / kf) ** (1.0 / 3.0)
        if abs(a_new - a) < 1e-13:
            break
        a = 0.5 * (a + a_new)
    p = line_load / (2.0 * a)
    er = float(pfeiffer_modulus(p, k1, k2))
    return a, p, er, 2.0 * er / depth * a


def nip_stiffness(
    radius_w: float,
    depth: float,
    *,
    radius_cw: float = CONTACT_ROLL_RADIUS,
    width: float = WIDTH,
    force: float = NOMINAL_PRESSING_FORCE,
    k1: float = PFEIFFER_K1,
    k2: float = PFEIFFER_K2,
) -> float:
    """C_CW(R_W) = w · 2 a E_r / depth (N/m), geometric factor 2a/depth."""
    r_eff = radius_w * radius_cw / (radius_w + radius_cw)
    return width * nip_contact(force / width, r_eff, k1, k2, depth)[3]


def calibrate_depth(target: float, radius_w: float) -> float:
    """Effective compressed depth of the wound film that gives C_CW(radius_w) = target."""
    return optimize.brentq(lambda h: nip_stiffness(radius_w, h) - target, 1e-5, 10.0, xtol=1e-14)


# ------------------------------------------------------------------------------------------
# The lumped model (paper Fig. 9), continuous
# ------------------------------------------------------------------------------------------


@dataclass
class Lumped:
    """The lumped model at one winding time, SI."""

    masses: np.ndarray  # [M_W (incl. film), M_CW, M_S, M_P]
    c_w: float
    b_w: float
    c_cw: float
    b_cw: float
    c_s: float
    b_s: float
    c_p: float
    b_p: float
    radius: float


def _interp(x, xs, ys):
    return float(np.interp(x, np.asarray(xs, float), np.asarray(ys, float)))


def lumped_at(scenario: dict, t: float | None = None) -> Lumped:
    """The lumped model of a scenario dict (plain SI numbers) at winding time ``t``.

    ``t`` defaults to ``time.start``; a frozen winding uses ``time.start`` always.
    """
    w, pl, nip = scenario["winding"], scenario["plant"], scenario["nip"]
    t0 = scenario.get("time", {}).get("start", 0.0)
    t = t0 if (t is None or w.get("frozen", False)) else t
    r = wound_radius(t, w["core_radius"], w["film_thickness"], w["speed"])
    m_w = pl["mill_roll_mass"] + wound_film_mass(r, w["core_radius"], w["width"], w["film_density"])
    return Lumped(
        masses=np.array([m_w, pl["contact_roll_mass"], pl["slider_mass"], pl["frame_mass"]]),
        c_w=pl["mill_roll_stiffness"],
        b_w=pl["mill_roll_damping"],
        c_cw=_interp(r, nip["radius"], nip["stiffness"]),
        b_cw=_interp(r, nip["radius"], nip["damping"]),
        c_s=pl["slider_stiffness"],
        b_s=pl["slider_damping"],
        c_p=pl["frame_stiffness"],
        b_p=pl["frame_damping"],
        radius=r,
    )


def _couple(mat, i, j, k):
    mat[i, i] += k
    mat[j, j] += k
    mat[i, j] -= k
    mat[j, i] -= k


def mass_damping_stiffness(lp: Lumped, damping_constant: float = 0.0):
    """M, D, K (4x4) with the electronic damper as ideal velocity feedback B_L (slider-frame)."""
    m = np.diag(lp.masses)
    d = np.zeros((4, 4))
    k = np.zeros((4, 4))
    k[0, 0] += lp.c_w
    d[0, 0] += lp.b_w
    _couple(k, 0, 1, lp.c_cw)
    _couple(d, 0, 1, lp.b_cw)
    _couple(k, 1, 2, lp.c_s)
    _couple(d, 1, 2, lp.b_s)
    k[3, 3] += lp.c_p
    d[3, 3] += lp.b_p
    _couple(d, 2, 3, damping_constant)
    return m, d, k


def state_matrix(lp: Lumped, damping_constant: float = 0.0) -> np.ndarray:
    """Continuous state matrix (8x8), state [x_w, x_cw, x_s, x_p, v_w, v_cw, v_s, v_p]."""
    m, d, k = mass_damping_stiffness(lp, damping_constant)
    mi = np.linalg.inv(m)
    return np.block([[np.zeros((4, 4)), np.eye(4)], [-mi @ k, -mi @ d]])


def modes(lp: Lumped, damping_constant: float = 0.0):
    """Eigenfrequencies |λ|/2π (Hz), damping ratios, and mode shapes (columns), sorted."""
    lam, vec = np.linalg.eig(state_matrix(lp, damping_constant))
    keep = lam.imag > 1e-9
    lam, vec = lam[keep], vec[:4, keep]
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    freq = np.abs(lam) / TWO_PI
    zeta = -lam.real / np.abs(lam)
    shapes = vec / vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])]
    return freq, zeta, shapes


TARGET_INDEX = {"mill_roll": 0, "contact_roll": 1, "slider": 2, "frame": 3}


def receptance(lp: Lumped, f: float, damping_constant: float, target: str = "contact_roll"):
    """Complex displacements of the 4 masses per newton of force on ``target`` at f (Hz)."""
    m, d, k = mass_damping_stiffness(lp, damping_constant)
    w = TWO_PI * f
    rhs = np.zeros(4, complex)
    rhs[TARGET_INDEX[target]] = 1.0
    return np.linalg.solve(k - w * w * m + 1j * w * d, rhs)


def nip_force_ratio(
    lp: Lumped, f: float, damping_constant: float, target: str = "contact_roll"
) -> float:
    """|F_nip / F_exc| at f (Hz): dynamic nip-force amplitude per unit excitation force."""
    x = receptance(lp, f, damping_constant, target)
    return abs((lp.c_cw + 1j * TWO_PI * f * lp.b_cw) * (x[0] - x[1]))


def drive_force_ratio(
    lp: Lumped, f: float, damping_constant: float, target: str = "contact_roll"
) -> float:
    """|F_d / F_exc| at f (Hz): total damping force per unit excitation force."""
    x = receptance(lp, f, damping_constant, target)
    return abs(1j * TWO_PI * f * damping_constant * (x[2] - x[3]))


def surface_transmissibility(lp: Lumped, f: float, damping_constant: float) -> complex:
    """x_cw / u for a displacement u of the wound-roll surface at f (Hz)."""
    m, d, k = mass_damping_stiffness(lp, damping_constant)
    w = TWO_PI * f
    z = lp.c_cw + 1j * w * lp.b_cw
    rhs = np.array([-z, z, 0.0, 0.0], complex)
    return np.linalg.solve(k - w * w * m + 1j * w * d, rhs)[1]


def sdof_base_transmissibility(m: float, k: float, c: float, b_l: float, f: float) -> complex:
    """Closed form x/u: mass on a spring-damper (k, c) to a moving base, B_L to ground."""
    w = TWO_PI * f
    return (k + 1j * w * c) / (k - m * w * w + 1j * w * (c + b_l))


# ------------------------------------------------------------------------------------------
# The sampled damping loop (paper Fig. 3): ZOH, current loop, filter, suppression, delay
# ------------------------------------------------------------------------------------------


def _zoh(a: np.ndarray, b: np.ndarray, h: float):
    n, m = a.shape[0], b.shape[1]
    big = np.zeros((n + m, n + m))
    big[:n, :n] = a * h
    big[:n, n:] = b * h
    e = linalg.expm(big)
    return e[:n, :n], e[:n, n:]


def _plant_with_current_loop(lp: Lumped, bandwidth: float):
    """Continuous plant with the motor force as a state (first-order current loop).

    States [x(4), v(4), f_mot]; inputs [force command, F on w, cw, s, p, surface u, surface u'].
    With infinite bandwidth the force state follows the command within a negligible lag.
    """
    m, d, k = mass_damping_stiffness(lp, 0.0)
    mi = np.linalg.inv(m)
    wc = TWO_PI * bandwidth if math.isfinite(bandwidth) else 1e7
    a = np.zeros((9, 9))
    a[:4, 4:8] = np.eye(4)
    a[4:8, :4] = -mi @ k
    a[4:8, 4:8] = -mi @ d
    a[4:8, 8] = mi @ np.array([0.0, 0.0, -1.0, 1.0])  # pressing: slider -z, frame +z
    a[8, 8] = -wc
    b = np.zeros((9, 7))
    b[8, 0] = wc
    b[4:8, 1:5] = mi
    b[4:8, 5] = mi @ np.array([-lp.c_cw, lp.c_cw, 0.0, 0.0])
    b[4:8, 6] = mi @ np.array([-lp.b_cw, lp.b_cw, 0.0, 0.0])
    return a, b


def _gain(t: float, tau: float) -> float:
    return 1.0 if tau <= 0.0 else -math.expm1(-t / tau)


def sampled_loop(lp: Lumped, damping_constant: float, drive: dict):
    """Discrete closed loop z[k+1] = Φ z[k] + Γ w[k] over one controller sample.

    z = [plant(9), y_prev, v_filtered, v_continuous, delayed_command]; w = [force_set_ramped,
    F on w, cw, s, p, u, u'] held over the sample. The controller per sample: y = x_s - x_p,
    v_raw = (y - y_prev)/T, first-order filter (exact gain 1-exp(-T/τ)), diff = v_f - LP(v_f),
    command = force_set + B_L·diff, applied one sample later if ``computation_delay``.
    Encoder quantisation and force limits are left out (nonlinear).
    """
    t = drive["sample_time"]
    g1 = _gain(t, drive.get("speed_filter_time_constant", 0.0))
    g2 = (
        _gain(t, drive.get("suppression_time_constant", 0.0))
        if drive.get("suppression_time_constant", 0.0) > 0
        else 0.0
    )
    delay = bool(drive.get("computation_delay", False))
    a, b = _plant_with_current_loop(lp, drive.get("current_loop_bandwidth", math.inf))
    phi, gam = _zoh(a, b, t)
    n = 9
    cy = np.zeros(n)
    cy[2], cy[3] = 1.0, -1.0
    nz = n + 4
    iy, ivf, ivc, idl = n, n + 1, n + 2, n + 3
    # Rows of the controller, as linear maps of the old state z and input w.
    vf_z = np.zeros(nz)
    vf_z[:n] = g1 / t * cy
    vf_z[iy] = -g1 / t
    vf_z[ivf] = 1.0 - g1
    vc_z = g2 * vf_z
    vc_z[ivc] += 1.0 - g2
    diff_z = vf_z - vc_z
    cmd_z = damping_constant * diff_z
    cmd_w = np.zeros(7)
    cmd_w[0] = 1.0
    if delay:
        app_z = np.zeros(nz)
        app_z[idl] = 1.0
        app_w = np.zeros(7)
    else:
        app_z, app_w = cmd_z, cmd_w
    big_phi = np.zeros((nz, nz))
    big_gam = np.zeros((nz, 7))
    big_phi[:n, :n] = phi
    big_phi[:n, :] += np.outer(gam[:, 0], app_z)
    big_gam[:n, :] = gam.copy()
    big_gam[:n, 0] = 0.0
    big_gam[:n, :] += np.outer(gam[:, 0], app_w)
    big_phi[iy, :n] = cy
    big_phi[ivf] = vf_z
    big_phi[ivc] = vc_z
    big_phi[idl] = cmd_z
    big_gam[idl] = cmd_w
    return big_phi, big_gam


def spectral_radius(lp: Lumped, damping_constant: float, drive: dict) -> float:
    """Largest |eigenvalue| of the sampled closed loop."""
    return float(np.max(np.abs(np.linalg.eigvals(sampled_loop(lp, damping_constant, drive)[0]))))


def critical_damping_constant(lp: Lumped, drive: dict, upper: float = 1e9) -> float:
    """Smallest total B_L at which the sampled loop becomes unstable (spectral radius 1)."""
    grid = np.geomspace(1e2, upper, 141)
    prev = grid[0]
    if spectral_radius(lp, prev, drive) >= 1.0:
        raise ValueError("unstable already at the smallest gain")
    for g in grid[1:]:
        if spectral_radius(lp, g, drive) >= 1.0:
            return optimize.brentq(
                lambda x: spectral_radius(lp, x, drive) - 1.0, prev, g, rtol=1e-6
            )
        prev = g
    return math.inf


def simulate_linear(
    lp: Lumped,
    drive: dict,
    t0: float,
    t1: float,
    *,
    force_set,
    damping,
    excitation=None,
    surface=None,
    ramp: float = math.inf,
):
    """Step the sampled loop in time, contact closed, all states zero (touching) at t0.

    ``force_set(t)`` and ``damping(t)`` give the total set points (piecewise constant);
    ``excitation(t)`` -> (target index, force) or None; ``surface(t)`` -> (u, du/dt) or None.
    Inputs are sampled at the middle of each controller sample. Returns a dict of arrays:
    t, delta (dynamic penetration, m), f_nip_dyn, f_mot (total), x_cw.
    """
    t_s = drive["sample_time"]
    n_steps = int(round((t1 - t0) / t_s))
    cache = {}
    z = np.zeros(13)
    ramped = 0.0
    out = {k: np.empty(n_steps) for k in ("t", "delta", "f_nip_dyn", "f_mot", "x_cw")}
    for i in range(n_steps):
        t = t0 + i * t_s
        bl = damping(t)
        if bl not in cache:
            cache[bl] = sampled_loop(lp, bl, drive)
        phi, gam = cache[bl]
        step = ramp * t_s
        ramped += min(max(force_set(t) - ramped, -step), step)
        w = np.zeros(7)
        w[0] = ramped
        tm = t + 0.5 * t_s
        if excitation is not None:
            e = excitation(tm)
            if e is not None:
                w[1 + e[0]] = e[1]
        if surface is not None:
            w[5], w[6] = surface(tm)
        delta = w[5] + z[0] - z[1]
        out["t"][i] = t
        out["delta"][i] = delta
        out["f_nip_dyn"][i] = lp.c_cw * delta + lp.b_cw * (w[6] + z[4] - z[5])
        out["f_mot"][i] = z[8]
        out["x_cw"][i] = z[1]
        z = phi @ z + gam @ w
    return out


# ------------------------------------------------------------------------------------------
# Derivation of the paper winder
# ------------------------------------------------------------------------------------------


def derive_paper_winder() -> dict:
    """All derived numbers of the paper winder, as a flat dict (SI)."""
    r_cal = DIAMETER_AT_3500 / 2.0
    h = film_thickness_for(CORE_RADIUS, r_cal, T_CALIBRATION, SPEED)
    m_film = wound_film_mass(r_cal, CORE_RADIUS, WIDTH, FILM_DENSITY)
    m_w = MILL_ROLL_MASS + m_film
    m2 = CONTACT_ROLL_MASS + SLIDER_MASS
    mu = m2 / m_w
    a, c = two_mass_split(F_LOW, F_HIGH, mu, mill_roll_higher=False)
    c_p = FRAME_MASS * (TWO_PI * FRAME_FREQUENCY) ** 2
    b_p = 2.0 * ZETA_FRAME * math.sqrt(c_p * FRAME_MASS)
    m_s_eff = SLIDER_MASS * CONTACT_ROLL_MASS / m2
    b_s = 2.0 * ZETA_SLIDER * math.sqrt(SLIDER_STIFFNESS * m_s_eff)
    eta_w = NIP_LOSS_FACTOR / (TWO_PI * NIP_LOSS_REFERENCE)

    def model(c_w, c_cw):
        return Lumped(
            np.array([m_w, CONTACT_ROLL_MASS, SLIDER_MASS, FRAME_MASS]),
            c_w,
            2.0 * ZETA_MILL_ROLL * math.sqrt(c_w * m_w),
            c_cw,
            eta_w * c_cw,
            SLIDER_STIFFNESS,
            b_s,
            c_p,
            b_p,
            r_cal,
        )

    # Correct the two-mass split so that the full closed-loop model (B_L = 5000 N·s/m, frame,
    # slider compliance, damping) has exactly the 8.5/13.5 Hz pair.
    def resid(logs):
        f, _, _ = modes(model(*np.exp(logs)), 5000.0)
        return [f[0] / F_LOW - 1.0, f[1] / F_HIGH - 1.0]

    x0 = np.log([a * m_w, c * m2])
    sol = optimize.fsolve(resid, x0, xtol=1e-13)
    c_w, c_cw = np.exp(sol)
    lp = model(c_w, c_cw)
    depth = calibrate_depth(c_cw, r_cal)
    radii = np.array(NIP_TABLE_RADII)
    k_tab = np.array([nip_stiffness(r, depth) for r in radii])
    return {
        "radius_3500": r_cal,
        "film_thickness": h,
        "final_radius": 2 * r_cal,
        "final_time": winding_time(2 * r_cal, CORE_RADIUS, h, SPEED),
        "film_mass_3500": m_film,
        "mill_roll_mass_3500": m_w,
        "mu": mu,
        "mu_limit": mass_ratio_limit(F_LOW, F_HIGH),
        "two_mass_f_w": math.sqrt(a) / TWO_PI,
        "two_mass_f_c": math.sqrt(c) / TWO_PI,
        "mill_roll_stiffness": c_w,
        "mill_roll_damping": lp.b_w,
        "nip_stiffness_3500": c_cw,
        "nip_depth": depth,
        "nip_contact": nip_contact(
            NOMINAL_PRESSING_FORCE / WIDTH,
            r_cal * CONTACT_ROLL_RADIUS / (r_cal + CONTACT_ROLL_RADIUS),
            PFEIFFER_K1,
            PFEIFFER_K2,
            depth,
        ),
        "nip_radius": radii,
        "nip_stiffness": k_tab,
        "nip_damping": eta_w * k_tab,
        "slider_stiffness": SLIDER_STIFFNESS,
        "slider_damping": b_s,
        "frame_stiffness": c_p,
        "frame_damping": b_p,
        "lumped_3500": lp,
    }


def derive_test_stand() -> dict:
    """Derived numbers of the test stand (paper Fig. 10-12)."""
    m = TS_MASS + TS_SLIDER_MASS
    k = m * (TWO_PI * TS_RESONANCE) ** 2
    # Intrinsic damping c so that |x/u| = 1 mm / 0.3 mm undamped at 7.95 Hz.
    target = TS_UNDAMPED_TARGET / TS_EXCITATION
    c = optimize.brentq(
        lambda c: abs(sdof_base_transmissibility(m, k, c, 0.0, TS_FREQUENCY)) - target, 1.0, 1e5
    )
    zeta = c / (2.0 * math.sqrt(k * m))
    c_s = (TWO_PI * TS_SLIDER_FREQUENCY) ** 2 / (1.0 / TS_SLIDER_MASS + 1.0 / TS_MASS)
    m_s_eff = TS_SLIDER_MASS * TS_MASS / m
    b_s = 2.0 * 0.02 * math.sqrt(c_s * m_s_eff)
    c_p = TS_FRAME_MASS * (TWO_PI * TS_FRAME_FREQUENCY) ** 2
    b_p = 2.0 * 0.02 * math.sqrt(c_p * TS_FRAME_MASS)
    c_g = TS_GROUND_MASS * (TWO_PI * TS_GROUND_FREQUENCY) ** 2
    b_g = 2.0 * 0.02 * math.sqrt(c_g * TS_GROUND_MASS)
    lp = Lumped(
        np.array([TS_GROUND_MASS, TS_MASS, TS_SLIDER_MASS, TS_FRAME_MASS]),
        c_g,
        b_g,
        k,
        c,
        c_s,
        b_s,
        c_p,
        b_p,
        CORE_RADIUS,
    )
    b_10 = optimize.brentq(
        lambda b: abs(sdof_base_transmissibility(m, k, c, b, TS_FREQUENCY)) - target / 10.0,
        0.0,
        1e6,
    )
    b_03 = optimize.brentq(
        lambda b: abs(sdof_base_transmissibility(m, k, c, b, TS_FREQUENCY)) - 1.0, 0.0, 1e6
    )
    return {
        "moving_mass": m,
        "spring": k,
        "intrinsic_damping": c,
        "zeta": zeta,
        "slider_stiffness": c_s,
        "slider_damping": b_s,
        "frame_stiffness": c_p,
        "frame_damping": b_p,
        "ground_stiffness": c_g,
        "ground_damping": b_g,
        "damping_for_1_to_10": b_10,
        "damping_for_equal_amplitude": b_03,
        "lumped": lp,
    }


# ------------------------------------------------------------------------------------------
# Scenario files
# ------------------------------------------------------------------------------------------


def load_toml(path: Path) -> dict:
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def _close(a, b, rtol=2e-3):
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=rtol, atol=0.0))


def check_scenarios(d: dict, ts: dict) -> list[str]:
    """Differences between the shipped scenario files and the derived numbers."""
    problems = []
    names = [
        "paper-winder",
        "paper-table1-a-2500",
        "paper-table1-a-5000",
        "paper-table1-b-2500",
        "paper-table1-b-5000",
        "film-stack",
    ]
    expect_plant = {
        "mill_roll_mass": MILL_ROLL_MASS,
        "contact_roll_mass": CONTACT_ROLL_MASS,
        "slider_mass": SLIDER_MASS,
        "frame_mass": FRAME_MASS,
        "mill_roll_stiffness": d["mill_roll_stiffness"],
        "mill_roll_damping": d["mill_roll_damping"],
        "slider_stiffness": d["slider_stiffness"],
        "slider_damping": d["slider_damping"],
        "frame_stiffness": d["frame_stiffness"],
        "frame_damping": d["frame_damping"],
        "contact_roll_radius": CONTACT_ROLL_RADIUS,
    }
    expect_winding = {
        "core_radius": CORE_RADIUS,
        "film_thickness": d["film_thickness"],
        "speed": SPEED,
        "width": WIDTH,
        "film_density": FILM_DENSITY,
    }
    for name in names:
        path = SCENARIOS / f"{name}.toml"
        if not path.exists():
            problems.append(f"{name}: missing")
            continue
        s = load_toml(path)
        for key, val in expect_plant.items():
            if not _close(s["plant"][key], val):
                problems.append(f"{name}: plant.{key} = {s['plant'][key]} != {val:.6g}")
        for key, val in expect_winding.items():
            if not _close(s["winding"][key], val):
                problems.append(f"{name}: winding.{key} = {s['winding'][key]} != {val:.6g}")
        for key in ("radius", "stiffness", "damping"):
            if not _close(s["nip"][key], d[f"nip_{key}"]):
                problems.append(f"{name}: nip.{key} differs from the derived table")
    path = SCENARIOS / "test-stand.toml"
    if path.exists():
        s = load_toml(path)
        lp = ts["lumped"]
        pairs = {
            "mill_roll_mass": lp.masses[0],
            "contact_roll_mass": lp.masses[1],
            "slider_mass": lp.masses[2],
            "frame_mass": lp.masses[3],
            "mill_roll_stiffness": lp.c_w,
            "mill_roll_damping": lp.b_w,
            "slider_stiffness": lp.c_s,
            "slider_damping": lp.b_s,
            "frame_stiffness": lp.c_p,
            "frame_damping": lp.b_p,
        }
        for key, val in pairs.items():
            if not _close(s["plant"][key], val):
                problems.append(f"test-stand: plant.{key} = {s['plant'][key]} != {val:.6g}")
        if not (
            _close(s["nip"]["stiffness"][0], lp.c_cw) and _close(s["nip"]["damping"][0], lp.b_cw)
        ):
            problems.append("test-stand: nip table differs from the derived spring")
    else:
        problems.append("test-stand: missing")
    return problems


# ------------------------------------------------------------------------------------------
# Report
# ------------------------------------------------------------------------------------------


def table1_transient(lp: Lumped, amplitude: float, damping_constant: float, t_end: float = 3506.0):
    """Linear sampled-loop run of a Table 1 case; returns (min delta after the ramp, static
    delta, min dynamic nip force, max per-drive motor force, RMS per-drive force)."""
    drive = DRIVE
    out = simulate_linear(
        lp,
        drive,
        3500.0,
        t_end,
        force_set=lambda t: TABLE1_PRESSING,
        damping=lambda t: damping_constant,
        excitation=lambda t: (
            (1, amplitude * math.sin(TWO_PI * TABLE1_FREQUENCY * (t - 3502.0)))
            if t >= 3502.0
            else None
        ),
        ramp=TABLE1_RAMP,
    )
    # The excitation phase decides bouncing; before it (after the ramp) delta only rises
    # toward its static value, slowly with a high B_L that resists the compression.
    after = out["t"] >= min(3502.0, out["t"][-1])
    static = TABLE1_PRESSING / lp.c_cw
    fm = out["f_mot"] / drive["count"]
    return {
        "delta_min": float(out["delta"][after].min()),
        "delta_static": static,
        "nip_min": float(out["f_nip_dyn"][after].min()),
        "drive_peak": float(np.abs(fm).max()),
        "drive_rms": float(np.sqrt(np.mean(fm[out["t"] >= min(3502.0, out["t"][-1])] ** 2))),
        "out": out,
    }


def spectrum_peaks(t, x, t0: float, t1: float, fmax: float = 30.0, count: int = 4):
    """Local maxima of the Hann-windowed amplitude spectrum of x in [t0, t1], strongest first."""
    sel = (t >= t0) & (t < t1)
    y = x[sel] - x[sel].mean()
    n = len(y)
    win = np.hanning(n)
    nfft = 16 * n
    amp = 2.0 * np.abs(np.fft.rfft(y * win, nfft)) / win.sum()
    f = np.fft.rfftfreq(nfft, t[1] - t[0])
    keep = (f > 2.0) & (f < fmax)
    f, amp = f[keep], amp[keep]
    idx = [i for i in range(1, len(f) - 1) if amp[i] > amp[i - 1] and amp[i] >= amp[i + 1]]
    idx.sort(key=lambda i: -amp[i])
    return [(float(f[i]), float(amp[i])) for i in idx[:count]]


#: Film stack of the industrial trial (paper Fig. 14), at half diameter.
FS_HEIGHT = 0.5e-3  # m
FS_ARC = 0.08  # m
FS_DAMPING = 5000.0  # N·s/m


def film_stack_check(lp: Lumped, t_span: float = 3.0) -> dict:
    """Linear run of the film-stack scenario: pressing force present from the start."""
    r = lp.radius
    k = TWO_PI / FS_ARC

    def surface(t):
        s = (SPEED * t) % (TWO_PI * r)
        if s >= FS_ARC:
            return 0.0, 0.0
        return 0.5 * FS_HEIGHT * (1.0 - math.cos(k * s)), 0.5 * FS_HEIGHT * k * SPEED * math.sin(
            k * s
        )

    pre = simulate_linear(
        lp,
        DRIVE,
        -2.0,
        0.0,
        force_set=lambda t: TABLE1_PRESSING,
        damping=lambda t: FS_DAMPING,
        ramp=TABLE1_RAMP,
    )
    del pre  # the settling run only shows the preload; the bump run starts from rest below
    out = simulate_linear(
        lp,
        DRIVE,
        0.0,
        t_span,
        force_set=lambda t: TABLE1_PRESSING,
        damping=lambda t: FS_DAMPING,
        ramp=math.inf,
        surface=lambda t: surface(t + 1.0) if t >= 1.0 else (0.0, 0.0),
    )
    sel = out["t"] >= 1.0
    x0 = out["x_cw"][sel][0]
    return {
        "delta_min": float(out["delta"][sel].min()),
        "delta_static": TABLE1_PRESSING / lp.c_cw,
        "nip_max": float(out["f_nip_dyn"][sel].max()),
        "x_max": float(np.abs(out["x_cw"][sel] - x0).max()),
    }


def _fade(out, t_from=3500.03, t_to=3502.0):
    """Peak |nip force - pressing force| in two halves of the pre-excitation span."""
    t, f = out["t"], out["f_nip_dyn"] - TABLE1_PRESSING
    mid = 0.5 * (t_from + t_to)
    a = np.abs(f[(t >= t_from) & (t < mid)]).max()
    b = np.abs(f[(t >= mid) & (t < t_to)]).max()
    return a, b


def main() -> int:
    d = derive_paper_winder()
    ts = derive_test_stand()
    lp = d["lumped_3500"]
    p = print
    p("== Paper winder: winding ==")
    p(f"film thickness h          {d['film_thickness'] * 1e6:.3f} um")
    p(
        f"R_W(3500 s)               {d['radius_3500']:.3f} m; final R {d['final_radius']:.2f} m "
        f"at {d['final_time']:.0f} s ({d['final_time'] / 3600:.2f} h)"
    )
    p(
        f"wound film at 3500 s      {d['film_mass_3500']:.0f} kg; "
        f"M_W = {d['mill_roll_mass_3500']:.0f} kg"
    )
    p(f"mass ratio mu             {d['mu']:.4f} (limit {d['mu_limit']:.4f})")
    p(
        f"two-mass split            mill roll alone {d['two_mass_f_w']:.2f} Hz, "
        f"contact roll alone {d['two_mass_f_c']:.2f} Hz"
    )
    p("== Paper winder: stiffness ==")
    p(
        f"C_W                       {d['mill_roll_stiffness']:.5g} N/m, "
        f"b_W {d['mill_roll_damping']:.5g} N s/m"
    )
    p(f"C_CW(R 3500 s)            {d['nip_stiffness_3500']:.5g} N/m")
    a, pc, er, _ = d["nip_contact"]
    p(
        f"nip contact               half width {a * 1e3:.2f} mm, mean pressure {pc / 1e3:.2f} kPa, "
        f"E_r {er / 1e6:.3f} MPa, effective depth {d['nip_depth'] * 1e3:.2f} mm"
    )
    p(
        "C_CW table (R m: N/m)     "
        + ", ".join(
            f"{r:.2f}: {k:.4g}" for r, k in zip(d["nip_radius"], d["nip_stiffness"], strict=True)
        )
    )
    p(
        f"C_S {d['slider_stiffness']:.4g}, b_S {d['slider_damping']:.4g}; "
        f"C_P {d['frame_stiffness']:.5g}, b_P {d['frame_damping']:.5g}"
    )
    p("== Paper winder: modes at 3500 s (ideal velocity feedback) ==")
    for bl in (0.0, 2500.0, 5000.0, 1e5, HIGH_DAMPING):
        f, z, sh = modes(lp, bl)
        p(
            f"B_L {bl:>8.0f}: "
            + "; ".join(f"{fi:.2f} Hz z={zi * 100:.2f}%" for fi, zi in zip(f, z, strict=True))
        )
    f, z, sh = modes(lp, 5000.0)
    p("mode shapes (x_w, x_cw, x_s, x_p) at B_L 5000:")
    for i in range(2):
        p(f"  {f[i]:.2f} Hz: " + ", ".join(f"{abs(v):.2f}" for v in sh[:, i]))
    p("== Paper winder: dynamic nip force per excitation force at 10 Hz ==")
    for bl in (2500.0, 5000.0, 2e4, 5e4, 1e5, 3e5, HIGH_DAMPING):
        p(
            f"B_L {bl:>8.0f}: |F_nip/F_exc| = {nip_force_ratio(lp, 10.0, bl):.3f}, "
            f"|F_d/F_exc| = {drive_force_ratio(lp, 10.0, bl):.3f}"
        )
    p("== Sampled loop ==")
    crit = critical_damping_constant(lp, DRIVE)
    p(f"critical total B_L (8 kHz, delay, 1 kHz current loop, 0.5 ms filter): {crit:.4g} N s/m")
    ideal = dict(
        DRIVE,
        current_loop_bandwidth=math.inf,
        speed_filter_time_constant=0.0,
        computation_delay=False,
    )
    p(
        f"critical total B_L with ideal drive elements (ZOH only): "
        f"{critical_damping_constant(lp, ideal):.4g} N s/m"
    )
    p("== Table 1: linear sampled loop 3500-3506 s, ramp 1e5 N/s, sine from 3502 s ==")
    for amp in (1000.0, 6000.0):
        for bl in (2500.0, 5000.0, 1e5, 3e5, 4e5, HIGH_DAMPING):
            r = table1_transient(lp, amp, bl)
            margin = r["delta_min"]
            verdict = "BOUNCE" if margin < 0 else "contact"
            p(
                f"F_exc {amp:>5.0f} N, B_L {bl:>7.0f}: min delta {margin * 1e3:+.4f} mm "
                f"(static {r['delta_static'] * 1e3:.4f} mm), min nip force {r['nip_min']:.0f} N, "
                f"per drive peak {r['drive_peak']:.0f} N, RMS {r['drive_rms']:.0f} N -> {verdict}"
            )
    r = table1_transient(lp, 1000.0, 5000.0, t_end=3504.0)
    peaks = spectrum_peaks(r["out"]["t"], r["out"]["x_cw"], 3500.0, 3504.0)
    p(
        "x_cw spectrum 3500-3504 s (default scenario), local peaks: "
        + ", ".join(f"{f:.2f} Hz ({a * 1e6:.2f} um)" for f, a in peaks)
    )
    for bl in (2500.0, 5000.0):
        r = table1_transient(lp, 0.0, bl, t_end=3502.0)
        a1, a2 = _fade(r["out"])
        p(
            f"fading after the force step, B_L {bl:.0f}: peak |F_nip - 3000| {a1:.0f} N in "
            f"3500-3501 s, {a2:.0f} N in 3501-3502 s"
        )
    p("== Film stack (linear check, contact closed) ==")
    fs = film_stack_check(lp)
    p(
        f"bump {FS_HEIGHT * 1e3:.2f} mm x {FS_ARC * 1e3:.0f} mm at R {lp.radius:.2f} m, "
        f"{SPEED / (TWO_PI * lp.radius):.2f} rev/s, bump duration {FS_ARC / SPEED * 1e3:.1f} ms: "
        f"min delta {fs['delta_min'] * 1e3:+.4f} mm (static {fs['delta_static'] * 1e3:.4f} mm), "
        f"peak nip force {fs['nip_max']:.0f} N, peak |x_cw| {fs['x_max'] * 1e6:.1f} um"
    )
    p("== Test stand ==")
    m, k, c = ts["moving_mass"], ts["spring"], ts["intrinsic_damping"]
    tl = ts["lumped"]
    p(
        f"moving mass {m:.0f} kg, spring {k:.5g} N/m, intrinsic c {c:.5g} N s/m "
        f"(zeta {ts['zeta']:.3f})"
    )
    for bl in (0.0, TS_DAMPING, ts["damping_for_1_to_10"]):
        cf = abs(sdof_base_transmissibility(m, k, c, bl, TS_FREQUENCY)) * TS_EXCITATION
        lm = abs(surface_transmissibility(tl, TS_FREQUENCY, bl)) * TS_EXCITATION
        p(f"B_L {bl:>7.0f}: closed form {cf * 1e3:.4f} mm, 4-mass model {lm * 1e3:.4f} mm")
    p(
        f"B_L for 1:10 of the undamped amplitude: {ts['damping_for_1_to_10']:.4g} N s/m; "
        f"for an amplitude equal to the excitation: {ts['damping_for_equal_amplitude']:.4g} N s/m"
    )
    ts_drive = dict(DRIVE, count=1, peak_force=math.inf, continuous_force=math.inf)
    p(f"test stand critical B_L (one drive): {critical_damping_constant(tl, ts_drive):.4g} N s/m")
    out = simulate_linear(
        tl,
        ts_drive,
        0.0,
        6.0,
        force_set=lambda t: TS_PRELOAD,
        damping=lambda t: TS_DAMPING if t >= 3.0 else 0.0,
        surface=lambda t: (
            TS_EXCITATION * math.sin(TWO_PI * TS_FREQUENCY * t),
            TS_EXCITATION * TWO_PI * TS_FREQUENCY * math.cos(TWO_PI * TS_FREQUENCY * t),
        ),
    )
    tt, x = out["t"], out["x_cw"]
    und = np.ptp(x[(tt > 2.0) & (tt < 3.0)]) / 2.0
    dam = np.ptp(x[(tt > 5.0)]) / 2.0
    p(
        f"time run: undamped amplitude {und * 1e3:.4f} mm (2-3 s), damped {dam * 1e3:.4f} mm "
        f"(5-6 s), min delta after 1 s {out['delta'][tt > 1.0].min() * 1e3:+.3f} mm "
        f"(static {TS_PRELOAD / k * 1e3:.3f} mm)"
    )
    p("== Scenario files ==")
    problems = check_scenarios(d, ts)
    for pr in problems:
        p("  " + pr)
    p("all scenario files match the derivation" if not problems else f"{len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
