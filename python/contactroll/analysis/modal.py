"""Modal analysis over the winding: eigenfrequencies, damping ratios and mode names of the
closed loop versus wound-roll diameter, the revolution frequency and its harmonics (a
Campbell-style chart) and the crossings of the two.

The plant is ``Simulator.linearised`` (lumped model, nip closed) at the winding time of each
diameter, ``t = π·((D/2)² − R_core²)/(h·v)``. The electronic damper is closed either as the
ideal continuous ``B_L`` (default) or as the sampled loop of
:mod:`contactroll.analysis.stability` (``closed_loop_matrix``), whose eigenvalues ``z`` are
mapped to ``s = ln(z)/T``.

Mode names come from the share of the modal **strain** energy in each spring: ``C_W`` (mill
roll and bearing to ground) → "wound roll", ``C_CW`` (the nip) → "contact roll", ``C_S`` →
"slider", ``C_P`` → "frame". At half diameter the two low modes are strongly coupled
(docs/paper-winder.md §3); by kinetic energy the heavy wound roll (8.5 t) would dominate both,
whereas the strain energy separates them as the paper does: 8.5 Hz loads the bearing spring
(wound roll), 13.5 Hz the nip (contact roll). The kinetic-energy shares are returned too.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenario import winding_growth, wound_radius
from .transfer import (
    core_config_of,
    damping_constant_at,
    nip_coefficients,
    plant_masses,
)

__all__ = [
    "MODE_NAMES",
    "Modes",
    "ModalSweep",
    "modes_at",
    "modal_over_winding",
    "time_at_diameter",
    "diameter_at_time",
    "revolution_frequency",
    "crossings",
]

MODE_NAMES = ("wound roll", "contact roll", "slider", "frame")


@dataclass(frozen=True)
class Modes:
    """Oscillatory modes of the closed loop at one winding time, sorted by frequency.

    Attributes
    ----------
    frequency : ndarray
        Natural frequencies ``|λ|/2π``, Hz (the convention of docs/paper-winder.md).
    damped_frequency : ndarray
        ``Im(λ)/2π``, Hz.
    damping_ratio : ndarray
        ``−Re(λ)/|λ|``.
    name : list of str
        Mode names (:data:`MODE_NAMES`) by dominant strain energy.
    strain : ndarray, shape (n, 4)
        Shares of the modal strain energy in C_W, C_CW, C_S, C_P.
    kinetic : ndarray, shape (n, 4)
        Shares of the modal kinetic energy of M_W, M_CW, M_S, M_P.
    shape : ndarray of complex, shape (n, 4)
        Displacements [x_w, x_cw, x_s, x_p], the largest scaled to 1.
    """

    frequency: np.ndarray
    damped_frequency: np.ndarray
    damping_ratio: np.ndarray
    name: list[str]
    strain: np.ndarray
    kinetic: np.ndarray
    shape: np.ndarray


@dataclass(frozen=True)
class ModalSweep:
    """Modes over the winding; mode ``j`` is the ``j``-th lowest at every point (a branch).

    Arrays of shape ``(points, branches)``, NaN where a point has fewer oscillatory modes.

    Attributes
    ----------
    diameter, time, radius, revolution_frequency : ndarray, shape (points,)
        Wound-roll diameter (m), winding time (s), radius (m), ``v/(2π R_W)`` (Hz).
    frequency, damped_frequency, damping_ratio : ndarray
    name : ndarray of str (object)
    strain, kinetic : ndarray, shape (points, branches, 4)
    speed : float
        Web speed, m/s.
    sampled : bool
        True: eigenvalues of the sampled loop (``s = ln z / T``).
    damping_constant : ndarray, shape (points,)
        Total B_L used at each point, N·s/m.
    """

    diameter: np.ndarray
    time: np.ndarray
    radius: np.ndarray
    revolution_frequency: np.ndarray
    frequency: np.ndarray
    damped_frequency: np.ndarray
    damping_ratio: np.ndarray
    name: np.ndarray
    strain: np.ndarray
    kinetic: np.ndarray
    speed: float
    sampled: bool
    damping_constant: np.ndarray


# -- winding geometry ---------------------------------------------------------------------


def _winding_config(scenario: Any) -> dict:
    """Core config with the winding running (a modal sweep over diameters needs it)."""
    cfg = core_config_of(scenario)
    cfg = dict(cfg)
    cfg["winding"] = dict(cfg["winding"], frozen=False)
    return cfg


def _growth(cfg: dict) -> float:
    growth = winding_growth(cfg)
    if growth <= 0:
        raise ValueError("winding.speed: must be > 0 for a modal analysis over the winding")
    return growth


def time_at_diameter(scenario: Any, diameter: float | np.ndarray) -> np.ndarray:
    """Winding time (s) at which the wound roll reaches ``diameter`` (m):
    ``t = π·((D/2)² − R_core²)/(h·v)``."""
    cfg = core_config_of(scenario)
    d = np.asarray(diameter, dtype=float)
    r_core = cfg["winding"]["core_radius"]
    if np.any(d < 2 * r_core * (1 - 1e-12)):
        raise ValueError(f"diameter: must be >= the core diameter {2 * r_core} m")
    return np.maximum((0.25 * d**2 - r_core**2) / _growth(cfg), 0.0)


def diameter_at_time(scenario: Any, t: float | np.ndarray) -> np.ndarray:
    """Wound-roll diameter (m) at winding time ``t`` (s), the winding running."""
    return 2.0 * np.asarray(wound_radius(_winding_config(scenario), np.asarray(t, dtype=float)))


def revolution_frequency(scenario: Any, t: float | np.ndarray) -> np.ndarray:
    """Revolution frequency of the mill roll ``v / (2π R_W(t))`` (Hz) at winding time ``t``."""
    cfg = core_config_of(scenario)
    return cfg["winding"]["speed"] / (np.pi * diameter_at_time(cfg, t))


# -- modes at one point -------------------------------------------------------------------


def _energies(cfg: dict, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Strain and kinetic energy shares of displacement vectors ``x`` (n, 4)."""
    p = cfg["plant"]
    kn, _ = nip_coefficients(cfg, t)
    stretch = np.column_stack([x[:, 0], x[:, 0] - x[:, 1], x[:, 1] - x[:, 2], x[:, 3]])
    k = np.array([p["mill_roll_stiffness"], kn, p["slider_stiffness"], p["frame_stiffness"]])
    strain = k * np.abs(stretch) ** 2
    kinetic = plant_masses(cfg, t) * np.abs(x) ** 2
    return (
        strain / strain.sum(axis=1, keepdims=True),
        kinetic / kinetic.sum(axis=1, keepdims=True),
    )


def modes_at(
    scenario: Any,
    t: float,
    damping: bool = True,
    sampled: bool = False,
    damping_constant: float | None = None,
) -> Modes:
    """Oscillatory closed-loop modes at winding time ``t`` (s).

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        The winding runs (``winding.frozen`` is ignored).
    t : float
        Winding time, s.
    damping : bool
        Close the damping loop (False: the plant alone, B_L = 0).
    sampled : bool
        False: ideal continuous damper ``B_L·(v_s − v_p)``. True: the sampled loop of
        :func:`contactroll.analysis.stability.closed_loop_matrix` (ZOH plant, current loop,
        filters, delay), eigenvalues mapped by ``s = ln(z)/T``; eigenvalues at ``z = 0``
        (pure delays) and real ones are dropped.
    damping_constant : float, optional
        Total B_L (N·s/m); default the value in force at ``t``.

    Returns
    -------
    Modes
    """
    from contactroll import _core

    cfg = _winding_config(scenario)
    bl = damping_constant_at(cfg, t) if damping_constant is None else float(damping_constant)
    if not damping:
        bl = 0.0
    sim = _core.Simulator(json.dumps(cfg, allow_nan=False))
    if sampled:
        from .stability import closed_loop_matrix, sampled_loop

        a_plant = np.asarray(sim.linearised(float(t), False), dtype=float)
        loop = sampled_loop(cfg, float(t), a_plant)
        z, v = np.linalg.eig(closed_loop_matrix(loop, bl))
        keep = np.abs(z) > 1e-12
        z, v = z[keep], v[:, keep]
        lam = np.log(z.astype(complex)) / loop.sample_time
    else:
        a = np.asarray(sim.linearised(float(t), True, bl), dtype=float)
        lam, v = np.linalg.eig(a)
    osc = lam.imag > 1e-9 * np.maximum(np.abs(lam), 1.0)
    lam, v = lam[osc], v[:, osc]
    order = np.argsort(np.abs(lam))
    lam, x = lam[order], v[:4, order].T
    x = x / x[np.arange(x.shape[0]), np.argmax(np.abs(x), axis=1)][:, None]
    strain, kinetic = _energies(cfg, float(t), x)
    return Modes(
        frequency=np.abs(lam) / (2 * np.pi),
        damped_frequency=lam.imag / (2 * np.pi),
        damping_ratio=-lam.real / np.abs(lam),
        name=[MODE_NAMES[i] for i in np.argmax(strain, axis=1)],
        strain=strain,
        kinetic=kinetic,
        shape=x,
    )


# -- over the winding ---------------------------------------------------------------------


def modal_over_winding(
    scenario: Any,
    values: np.ndarray,
    damping: bool = True,
    *,
    by: str = "diameter",
    sampled: bool = False,
    damping_constant: float | None = None,
) -> ModalSweep:
    """Closed-loop eigenfrequencies and damping ratios versus wound-roll diameter.

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
    values : array_like
        Wound-roll diameters (m, ``by="diameter"``) or winding times (s, ``by="time"``).
    damping, sampled, damping_constant
        As :func:`modes_at`.
    by : {"diameter", "time"}

    Returns
    -------
    ModalSweep
        Branches sorted by frequency at every point.
    """
    cfg = _winding_config(scenario)
    values = np.atleast_1d(np.asarray(values, dtype=float))
    if by == "diameter":
        times = time_at_diameter(cfg, values)
    elif by == "time":
        times = np.maximum(values, 0.0)
    else:
        raise ValueError(f"by: expected 'diameter' or 'time', got {by!r}")
    diam = diameter_at_time(cfg, times)
    points = [modes_at(cfg, t, damping, sampled, damping_constant) for t in times]
    width = max(len(m.frequency) for m in points)
    shape = (len(points), width)

    def pad(attr: str, fill: Any = np.nan, extra: tuple = ()) -> np.ndarray:
        out = np.full(shape + extra, fill, dtype=object if fill is None else float)
        for i, m in enumerate(points):
            val = getattr(m, attr)
            out[i, : len(val)] = val
        return out

    bls = np.array(
        [
            0.0
            if not damping
            else (damping_constant_at(cfg, t) if damping_constant is None else damping_constant)
            for t in times
        ],
        dtype=float,
    )
    return ModalSweep(
        diameter=diam,
        time=times,
        radius=diam / 2,
        revolution_frequency=revolution_frequency(cfg, times),
        frequency=pad("frequency"),
        damped_frequency=pad("damped_frequency"),
        damping_ratio=pad("damping_ratio"),
        name=pad("name", None),
        strain=pad("strain", extra=(4,)),
        kinetic=pad("kinetic", extra=(4,)),
        speed=float(cfg["winding"]["speed"]),
        sampled=bool(sampled),
        damping_constant=bls,
    )


def crossings(
    scenario: Any,
    diameters: np.ndarray,
    harmonics: tuple[int, ...] = (1, 2, 3, 4),
    damping: bool = True,
    *,
    sampled: bool = False,
    damping_constant: float | None = None,
    sweep: ModalSweep | None = None,
    xtol: float = 1e-9,
) -> list[dict[str, Any]]:
    """Crossings of the eigenfrequencies with the harmonics of the revolution frequency.

    On each interval of the diameter grid where ``f_j(D) − n·f_rev(D)`` changes sign, the
    crossing is located by Brent's method on a fresh eigen-analysis at each trial diameter
    (not by picking grid points), so the grid only has to be fine enough to bracket it.

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
    diameters : array_like
        Increasing grid of wound-roll diameters (m) that brackets the crossings.
    harmonics : tuple of int
        Orders n of the excitation lines ``n·v/(2π R_W)``.
    damping, sampled, damping_constant
        As :func:`modes_at`.
    sweep : ModalSweep, optional
        The modal sweep on ``diameters`` if already computed.
    xtol : float
        Diameter tolerance of the root finder, m.

    Returns
    -------
    list of dict
        Sorted by diameter, each with ``harmonic``, ``mode`` (name at the crossing),
        ``branch`` (index from the lowest mode), ``diameter_m``, ``radius_m``, ``time_s``,
        ``speed_m_per_s`` (web speed), ``frequency_hz`` (the eigenfrequency there),
        ``revolution_frequency_hz``, ``damping_ratio``.
    """
    from scipy.optimize import brentq  # imported where used: the report draws modes only

    cfg = _winding_config(scenario)
    d = np.asarray(diameters, dtype=float)
    if d.ndim != 1 or d.size < 2 or np.any(np.diff(d) <= 0):
        raise ValueError("diameters: need an increasing grid of at least two diameters")
    if sweep is None:
        sweep = modal_over_winding(
            cfg, d, damping, sampled=sampled, damping_constant=damping_constant
        )

    def branch_at(dia: float, j: int) -> tuple[float, Modes]:
        m = modes_at(cfg, float(time_at_diameter(cfg, dia)), damping, sampled, damping_constant)
        return (float(m.frequency[j]) if j < len(m.frequency) else np.nan), m

    def rev(dia: float) -> float:
        return cfg["winding"]["speed"] / (np.pi * dia)

    found = []
    for n in harmonics:
        g = sweep.frequency - n * sweep.revolution_frequency[:, None]
        for j in range(g.shape[1]):
            for i in np.nonzero(np.sign(g[:-1, j]) * np.sign(g[1:, j]) < 0)[0]:
                lo, hi = d[i], d[i + 1]
                dia = brentq(lambda x, j=j, n=n: branch_at(x, j)[0] - n * rev(x), lo, hi, xtol=xtol)
                freq, m = branch_at(dia, j)
                found.append(
                    {
                        "harmonic": int(n),
                        "mode": m.name[j],
                        "branch": int(j),
                        "diameter_m": float(dia),
                        "radius_m": float(dia / 2),
                        "time_s": float(time_at_diameter(cfg, dia)),
                        "speed_m_per_s": float(cfg["winding"]["speed"]),
                        "frequency_hz": freq,
                        "revolution_frequency_hz": rev(dia),
                        "damping_ratio": float(m.damping_ratio[j]),
                    }
                )
    return sorted(found, key=lambda c: (c["diameter_m"], c["harmonic"]))
