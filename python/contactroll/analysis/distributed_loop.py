"""The sampled damping loop of the distributed model (docs/distributed.md, "Analyses"): two
drives, one at each end, each with its encoder, around the distributed plant linearised in
contact (``DistributedSimulator.linearised_plant``: the reduced model of the exact
closed-line step, inputs the two motor forces).

The drives' controllers combine as the core's (``distributed/simulation.rs``):

- coupled: a common-mode controller on the mean encoder position x̄ = (x₀ + x₁)/2 with B_L,
  a differential one on the rocking coordinate r = (x₀ − x₁)/2 with the rocking damping
  B_r; f_r = F_diff + k_r·r, drive s gets F_common/2 ± f_r/2;
- independent: one controller per drive on its own encoder with B_L/2. The controller is
  linear in its damping constant, so this is exactly the coupled arrangement with B_r = B_L
  and k_r = 0 (drive 0: ½·C(B_L)·x̄ + ½·C(B_L)·r = C(B_L/2)·x₀).

So both have an in-phase loop (x̄ → common force) and a rocking loop (r → differential
force). Each is analysed as the lumped one (:mod:`.stability`) with the other loop closed:
its :class:`~.stability.SampledLoop` has the plant, the current loops and the other
controller as its "plant" (:func:`open_at`), so the spectral radius, the critical damping
constant and the margins are the lumped functions' (loop-at-a-time margins). With one drive
and no other loop, :func:`open_at` gives the lumped loop back unchanged.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenario import JSON_INF
from .stability import (
    SampledLoop,
    _lag_gain,
    controller,
    critical_damping_constant,
    sampled_loop,
    spectral_radius,
)

__all__ = [
    "LOOPS",
    "DriveLoops",
    "linearised_plant",
    "open_at",
    "drive_loops",
    "critical_damping_constants",
    "loop_margins",
    "damping_loop_summary",
    "critical_damping_constant_of",
    "binding_loop",
    "closed_loop_frf",
    "static_penetration",
    "steady_threshold",
    "nip_force_ratio",
]

#: The two loops of the two drives, by the motion they damp.
LOOPS = ("in_phase", "rocking")
# Rows of the in-phase (mean) and rocking (half difference) coordinates over the two
# encoders, and the split of the common and the differential force onto the two drives.
_MEASURE = np.array([[0.5, 0.5], [0.5, -0.5]])
_SPLIT = np.array([[0.5, 0.5], [0.5, -0.5]])


def is_distributed(core_config: dict) -> bool:
    """Whether a core config is of ``model = "distributed"``."""
    return core_config.get("model", "lumped") == "distributed"


@functools.lru_cache(maxsize=8)
def _simulator(config_json: str):
    from contactroll import _core

    return _core.DistributedSimulator(config_json)


def linearised_plant(core_config: dict, t: float) -> dict:
    """The distributed plant linearised with the whole line closed at winding time ``t`` (s):
    the dict of ``DistributedSimulator.linearised_plant`` (``a``, ``b``, ``e``, ``encoder``,
    ``gap``, ``line_force``, ``gap_input``, ...) as NumPy arrays."""
    sim = _simulator(json.dumps(core_config, allow_nan=False, sort_keys=True))
    return {k: np.asarray(v) for k, v in sim.linearised_plant(float(t)).items()}


def _with_current_loop(a: np.ndarray, b: np.ndarray, bandwidth: float):
    """Plant + current loops (first-order lag per drive, ω_c = 2π·bandwidth) from the force
    commands: states [x, f₀, f₁]; an ideal current loop (bandwidth ≥ 1e300) adds none."""
    if bandwidth >= JSON_INF:
        return a, b
    n, m = b.shape
    wc = 2 * np.pi * bandwidth
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a, b
    big[n:, n:] = -wc * np.eye(m)
    inputs = np.zeros((n + m, m))
    inputs[n:] = wc * np.eye(m)
    return big, inputs


def _zoh(a: np.ndarray, b: np.ndarray, sample_time: float):
    """Exact ZOH discretisation: expm of [[A, B], [0, 0]]·T."""
    from scipy.linalg import expm  # the core's expm is for the lumped plant's size (≤ 12)

    n, m = b.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n], aug[:n, n:] = a, b
    e = np.asarray(expm(aug * sample_time))
    return e[:n, :n], e[:n, n:]


def _constants(core_config: dict) -> dict:
    """The controller's constants of a SampledLoop (the filters of ``crates/control``)."""
    drive = core_config["drive"]
    T = float(core_config["time"].get("sample_time", 125e-6))
    tau_s = float(drive.get("suppression_time_constant", 2.0))
    return {
        "sample_time": T,
        "speed_gain": _lag_gain(T, float(drive.get("speed_filter_time_constant", 0.5e-3))),
        "suppression_gain": _lag_gain(T, tau_s) if tau_s > 0 else None,
        "integral_time": float(drive.get("integral_time", 0.0)),
        "delay": bool(drive.get("computation_delay", True)),
    }


def open_at(
    phi: np.ndarray,
    gamma: np.ndarray,
    measures: np.ndarray,
    split: np.ndarray,
    dampings,
    k: int,
    constants: dict,
    direct: np.ndarray | None = None,
) -> SampledLoop:
    """The loop of controller ``k`` as a :class:`SampledLoop`, the other controllers closed.

    The sampled plant ``w[k+1] = Φ·w + Γ·u`` has the inputs ``u = split·F + direct·w``
    (``F``: the controllers' applied forces, ``direct``: a position feedback outside the
    controllers, e.g. the rocking stiffness); controller j reads ``measures[j]·w`` with the
    damping constant ``dampings[j]``. The other controllers' states join the plant's:
    ``[w, c_j …]``. One controller (``split = [[1]]``, no ``direct``) gives Φ, Γ and the
    measure row back unchanged: the lumped loop.
    """
    gamma = np.atleast_2d(gamma.T).T
    n = phi.shape[0]
    others = [j for j in range(len(dampings)) if j != k]
    base = SampledLoop(phi=phi, gamma=gamma[:, 0], measure=measures[k], **constants)
    size = n + 5 * len(others)
    m = np.zeros((size, size))
    m[:n, :n] = phi if direct is None else phi + gamma @ direct
    for i, j in enumerate(others):
        ctl = controller(base, float(dampings[j]))
        g = gamma @ split[:, j]
        at = slice(n + 5 * i, n + 5 * i + 5)
        m[:n, :n] += ctl.d * np.outer(g, measures[j])
        m[:n, at] = np.outer(g, ctl.c_out)
        m[at, :n] = np.outer(ctl.b, measures[j])
        m[at, at] = ctl.a
    g_k = np.zeros(size)
    g_k[:n] = gamma @ split[:, k]
    row = np.zeros(size)
    row[:n] = measures[k]
    return SampledLoop(phi=m, gamma=g_k, measure=row, **constants)


@dataclass(frozen=True)
class DriveLoops:
    """The in-phase and the rocking loop of the two drives at one operating point."""

    coupling: str  # "independent" or "coupled"
    damping_constant: float  # B_L of the in-phase loop, N·s/m
    rocking_damping: float  # B_r of the rocking loop (independent: = B_L), N·s/m
    rocking_stiffness: float  # k_r, N/m (independent: 0)
    phi: np.ndarray
    gamma: np.ndarray  # n × 2: the two drives' force commands
    measures: np.ndarray  # 2 × n: x̄ and r
    direct: np.ndarray  # 2 × n: the rocking stiffness's forces on the drives
    constants: dict

    def loop(self, name: str, dampings: tuple[float, float] | None = None) -> SampledLoop:
        """The :class:`SampledLoop` of ``name`` (``in_phase``, ``rocking``), the other loop
        closed with its damping (``dampings``: (B_L, B_r), default the scenario's)."""
        if name not in LOOPS:
            raise ValueError(f"loop: {name!r} is not one of {', '.join(LOOPS)}")
        if dampings is None:
            dampings = (self.damping_constant, self.rocking_damping)
        k = LOOPS.index(name)
        return open_at(
            self.phi, self.gamma, self.measures, _SPLIT, dampings, k, self.constants, self.direct
        )

    def spectral_radius(self, dampings: tuple[float, float] | None = None) -> float:
        """Largest eigenvalue magnitude of the whole sampled loop (both drives)."""
        d = dampings or (self.damping_constant, self.rocking_damping)
        return spectral_radius(self.loop("in_phase", d), d[0])


def _drive_constants(
    cfg: dict, t: float, damping_constant: float | None, rocking_damping: float | None
) -> tuple[bool, float, float, float]:
    """(coupled, B_L, B_r, k_r) of the two drives at ``t``: B_L default the one in force,
    B_r default ``distributed.rocking_damping`` (coupled) or B_L (independent), k_r the
    coupled drives' rocking stiffness (independent: 0)."""
    from .transfer import damping_constant_at

    b = damping_constant_at(cfg, t) if damping_constant is None else float(damping_constant)
    d = cfg.get("distributed", {})
    coupled = d.get("drives", "independent") == "coupled"
    if rocking_damping is None:
        rocking_damping = float(d.get("rocking_damping", 0.0)) if coupled else b
    k_r = float(d.get("rocking_stiffness", 0.0)) if coupled else 0.0
    return coupled, b, float(rocking_damping), k_r


def drive_loops(
    scenario: Any,
    t: float | None = None,
    damping_constant: float | None = None,
    rocking_damping: float | None = None,
) -> DriveLoops:
    """The two drives' sampled loops of a distributed Scenario, Result or core config at
    winding time ``t`` (s; default the middle of the analysis window), with B_L (default the
    one in force at ``t``) and the rocking damping (default ``distributed.rocking_damping``
    for coupled drives, B_L for independent ones)."""
    from .transfer import analysis_time, core_config_of

    cfg = core_config_of(scenario)
    if not is_distributed(cfg):
        raise ValueError("model: the two drives' loops are the distributed model's")
    t = analysis_time(cfg) if t is None else float(t)
    coupled, b, rocking_damping, k_r = _drive_constants(cfg, t, damping_constant, rocking_damping)
    constants = _constants(cfg)
    if constants["integral_time"] > 0:
        # Each I part adds a structural eigenvalue at z = 1 (stability.spectral_radius leaves
        # out one); with two controllers one would remain and read as unstable.
        raise ValueError(
            f"drive.integral_time: {constants['integral_time']!r} s, but the distributed "
            "drives' loops are analysed without an I part only (allowed: 0)"
        )
    lin = linearised_plant(cfg, t)
    bandwidth = float(cfg["drive"].get("current_loop_bandwidth", 1000.0))
    a, inputs = _with_current_loop(lin["a"], lin["b"], bandwidth)
    phi, gamma = _zoh(a, inputs, constants["sample_time"])
    n = phi.shape[0]
    encoder = np.zeros((2, n))
    encoder[:, : lin["encoder"].shape[1]] = lin["encoder"]
    measures = _MEASURE @ encoder
    # f_r gains k_r·r: drive s gets ±k_r·r/2.
    direct = k_r * np.outer(_SPLIT[:, 1], measures[1])
    return DriveLoops(
        coupling="coupled" if coupled else "independent",
        damping_constant=float(b),
        rocking_damping=float(rocking_damping),
        rocking_stiffness=k_r,
        phi=phi,
        gamma=gamma,
        measures=measures,
        direct=direct,
        constants=constants,
    )


def critical_damping_constants(loops: DriveLoops) -> dict:
    """Critical damping constants (N·s/m) of the two drives: ``in_phase`` (B_L, the rocking
    loop closed at its B_r), ``rocking`` (B_r, the in-phase loop at its B_L), and for
    independent drives ``both`` (B_L of both ends together, the arrangement as it is);
    ``inf`` where the loop stays stable up to 1e10."""
    out = {name: critical_damping_constant(loops.loop(name)) for name in LOOPS}
    if loops.coupling == "independent":
        out["both"] = _tied_critical(loops)
    return out


def _tied_critical(loops: DriveLoops, low: float = 1.0, high: float = 1e10) -> float:
    """Smallest B_L at which the loop with B_r = B_L (independent drives) turns unstable."""
    from .numerics import bracketed_root

    def radius(b: float) -> float:
        return loops.spectral_radius((b, b)) - 1.0

    gains = np.geomspace(low, high, 120)
    for g0, g1 in zip(gains[:-1], gains[1:], strict=True):
        if radius(g1) >= 0.0:
            if radius(g0) >= 0.0:
                return float(g0)
            return float(bracketed_root(radius, g0, g1, xtol=1e-6 * g0, rtol=1e-9))
    return math.inf


def binding_loop(scenario: Any, t: float) -> SampledLoop:
    """The loop whose margins bound B_L (``analyse tune``): coupled drives, the in-phase
    loop (B_r is set apart); independent drives, where B_L damps both loops, the one that
    turns unstable first, the other closed at the scenario's B_L (for tuning, an
    approximation: the other loop's B_L stays there)."""
    loops = drive_loops(scenario, t)
    if loops.coupling == "coupled":
        return loops.loop("in_phase")
    pair = [loops.loop(name) for name in LOOPS]
    return min(pair, key=critical_damping_constant)


def loop_margins(loops: DriveLoops) -> dict:
    """Gain and phase margins of each loop at its damping constant, the other closed
    (:func:`.stability.margins`; a loop without damping has none: ``{}``)."""
    from .stability import margins

    out = {}
    for name, b in zip(LOOPS, (loops.damping_constant, loops.rocking_damping), strict=True):
        out[name] = margins(loops.loop(name), b) if b > 0 else {}
    return out


def damping_loop_summary(scenario: Any, t: float) -> dict[str, Any]:
    """The summary's ``damping_loop`` of a distributed run: as the lumped one (critical
    damping constant, gain and phase margins at the scenario's B_L: the in-phase loop's),
    plus the rocking loop's."""
    cfg = scenario.to_core_config()
    loops = drive_loops(cfg, t)
    crit = critical_damping_constants(loops)
    m = loop_margins(loops)
    out: dict[str, Any] = {
        "time": t,
        "damping_constant": loops.damping_constant,
        "critical_damping_constant": crit["in_phase"],
        "rocking_damping": loops.rocking_damping,
        "critical_rocking_damping": crit["rocking"],
    }
    if "both" in crit:
        out["critical_damping_constant_both_ends"] = crit["both"]
    for name, key in (("in_phase", ""), ("rocking", "rocking_")):
        if m[name]:
            out[f"{key}gain_margin_db"] = m[name]["gain_margin_db"]
            out[f"{key}phase_margin_deg"] = m[name]["phase_margin_deg"]
    return out


# -- frequency responses and the persistent threshold -------------------------------------


def closed_loop_frf(
    scenario: Any,
    t: float,
    freqs,
    excitation: int = 0,
    damping_constant: float | None = None,
    rocking_damping: float | None = None,
) -> dict:
    """Frequency response of the distributed winder with both drives' loops closed to the
    scenario's excitation ``excitation`` at its place (a force, N, or a surface
    displacement, m), at winding time ``t``.

    The sampled controllers enter as in :func:`.transfer.linear_frf`: the discrete
    controller times the zero-order hold and the current loop (aliasing neglected, valid
    well below Nyquist). Returns ``gap`` and ``line_force`` (freqs × nodes: penetration in
    m and node force k_i·δ_i + b_i·δ̇_i in N per unit excitation), ``encoder`` (freqs × 2),
    ``y`` (m), ``node_stiffness`` (N/m), ``edge`` (the two end nodes, half an element wide).
    """
    from .transfer import controller_frf, core_config_of

    cfg = core_config_of(scenario)
    f = np.atleast_1d(np.asarray(freqs, dtype=float))
    _, b, b_r, k_r = _drive_constants(cfg, t, damping_constant, rocking_damping)
    lin = linearised_plant(cfg, t)
    ne = lin["gap_input"].shape[1]
    if not 0 <= excitation < ne:
        raise ValueError(f"excitation: {excitation!r} is not one of the scenario's {ne}")
    a, bm, enc = lin["a"], lin["b"], lin["encoder"]
    e_value, e_rate = lin["e"][:, excitation], lin["e"][:, ne + excitation]
    n = a.shape[0]
    # The controllers per unit B (linear in B: discrete controller, hold, current loop), and
    # the hold and current loop alone for the rocking stiffness's force.
    c_unit = controller_frf(cfg, f, 1.0, sampled=True)
    wt = 2 * np.pi * f * float(cfg["time"].get("sample_time", 125e-6))
    bandwidth = float(cfg["drive"].get("current_loop_bandwidth", 1000.0))
    lag = 1.0 if bandwidth >= JSON_INF else 1.0 / (1.0 + 1j * f / bandwidth)
    hold = np.exp(-0.5j * wt) * np.sinc(wt / (2 * np.pi)) * lag
    dampings = (b, b_r)
    nodes = lin["gap"].shape[0]
    gap = np.empty((f.size, nodes), complex)
    line_force = np.empty((f.size, nodes), complex)
    encoder = np.empty((f.size, 2), complex)
    eye = np.eye(n)
    for i, fi in enumerate(f):
        s = 2j * np.pi * fi
        k = _SPLIT @ np.diag([c_unit[i] * dampings[0], c_unit[i] * dampings[1]]) @ _MEASURE
        k = k + hold[i] * k_r * np.outer(_SPLIT[:, 1], _MEASURE[1])
        x = np.linalg.solve(s * eye - a - bm @ k @ enc, e_value + s * e_rate)
        g = lin["gap"] @ x + lin["gap_input"][:, excitation]
        gap[i] = g
        line_force[i] = (lin["node_stiffness"] + s * lin["node_damping"]) * g
        encoder[i] = enc @ x
    edge = np.zeros(nodes, dtype=bool)
    edge[[0, -1]] = True
    return {
        "frequency": f,
        "gap": gap,
        "line_force": line_force,
        "encoder": encoder,
        "y": lin["y"],
        "node_stiffness": lin["node_stiffness"],
        "edge": edge,
    }


def static_penetration(core_config: dict, t: float) -> np.ndarray:
    """Penetration (m) at the nodes in the static equilibrium under the pressing force at the
    end of the schedule (``analyse static``'s), at winding time ``t``."""
    from contactroll import _core

    from ..scenario import set_point_at

    force = float(set_point_at(core_config, "force_set"))
    s = _core.distributed_static(json.dumps(core_config, allow_nan=False), force, float(t))
    return np.asarray(s["penetration"], dtype=float)


def steady_threshold(
    cfg: dict, freqs, excitation: int, damping_constant: float, t: float
) -> np.ndarray:
    """Persistent disturbance on the distributed winder: the sine amplitude at which the
    steady dynamic penetration first reaches the static one at some node,
    ``min_i δ_i,static / |H_δi(jω)|`` (N, or m on the surface); NaN where the sampled loop
    is unstable, ``inf`` where no node responds."""
    f = np.atleast_1d(np.asarray(freqs, dtype=float))
    if drive_loops(cfg, t, damping_constant).spectral_radius() >= 1.0:
        return np.full(f.shape, math.nan)
    static = static_penetration(cfg, t)
    if not np.all(static > 0):
        # The linearisation holds every node closed; an open stretch has no such threshold.
        raise ValueError(
            f"distributed: the line is open in the static equilibrium at t = {t:g} s "
            f"(smallest penetration {static.min():.3g} m): no persistent threshold of the "
            "closed line"
        )
    h = np.abs(closed_loop_frf(cfg, t, f, excitation, damping_constant)["gap"])
    with np.errstate(divide="ignore"):
        return np.min(static[None, :] / h, axis=1)


def nip_force_ratio(cfg: dict, t: float, frequency: float, damping_constant: float) -> float:
    """Steady dynamic nip force (sum over the nodes) per unit of the first sine excitation,
    both loops closed (N/N, or N/m on the surface)."""
    from .operating_range import _sine_index

    j = _sine_index(cfg, None)
    h = closed_loop_frf(cfg, t, [frequency], j, damping_constant)["line_force"]
    return float(abs(h.sum()))


def critical_damping_constant_of(core_config: dict, t: float) -> float:
    """Critical B_L (N·s/m) of a core config's sampled loop at ``t`` (s), either model: the
    lumped loop's, or the distributed drives' as B_L scales them (independent: both ends
    together; coupled: in-phase)."""
    if not is_distributed(core_config):
        return critical_damping_constant(sampled_loop(core_config, t))
    crit = critical_damping_constants(drive_loops(core_config, t))
    return crit.get("both", crit["in_phase"])
