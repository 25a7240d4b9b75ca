"""Core configs for the physics checks: reference systems with closed-form answers.

The lumped model (paper Fig. 9) reduces to a single mass on a spring when the mill roll and the
C-frame are made rigid (huge mass and stiffness) and the slider is light and stiff: the mass is
M_CW + M_S, the spring is the nip C_CW (preloaded so it never lifts unless a test wants it to),
and the electronic damper B_L acts between slider and ground.
"""

import copy
import json

import numpy as np

from contactroll import _core

SINGLE_MASS_KG = 100.0
SLIDER_MASS_KG = 1.0
SPRING_N_PER_M = 1.0e5


def single_mass(
    *,
    damping_constant: float = 200.0,
    preload: float = 2000.0,
    nip_damping: float = 0.0,
    sample_time: float = 1e-5,
    substeps: int = 1,
    end: float = 10.0,
) -> dict:
    """A mass of 100 kg on a 1e5 N/m nip spring (5.03 Hz), ideal drive, frozen winding."""
    return {
        "name": "single-mass",
        "time": {"start": 0.0, "end": end, "sample_time": sample_time, "substeps": substeps},
        "winding": {
            "frozen": True,
            "core_radius": 0.2,
            "film_thickness": 1e-5,
            "speed": 0.0,
            "width": 1.0,
            "film_density": 1000.0,
        },
        "nip": {"radius": [0.2], "stiffness": [SPRING_N_PER_M], "damping": [nip_damping]},
        "plant": {
            "mill_roll_mass": 1e6,
            "contact_roll_mass": SINGLE_MASS_KG - SLIDER_MASS_KG,
            "slider_mass": SLIDER_MASS_KG,
            "frame_mass": 1e6,
            "mill_roll_stiffness": 1e12,
            "mill_roll_damping": 0.0,
            "slider_stiffness": 4e8,
            "slider_damping": 0.0,
            "frame_stiffness": 1e12,
            "frame_damping": 0.0,
            "contact_roll_radius": 0.1,
        },
        "drive": {
            "count": 1,
            "force_set": preload,
            "damping_constant": damping_constant,
            "encoder_resolution": 0.0,
            "speed_filter_time_constant": 0.0,
            "suppression_time_constant": 0.0,
            "current_loop_bandwidth": 1e300,
            "computation_delay": False,
            "standstill_derating": 1.0,
        },
        "excitation": [],
        "schedule": [],
    }


def winder(**drive) -> dict:
    """A paper-like four-mass winder (stiff slider, C-frame), frozen at 0.4 m radius."""
    cfg = {
        "name": "winder",
        "time": {"start": 3500.0, "end": 3501.0, "sample_time": 125e-6, "substeps": 4},
        "winding": {
            "frozen": True,
            "core_radius": 0.15,
            "film_thickness": 14.8e-6,
            "speed": 500 / 60,
            "width": 10.0,
            "film_density": 1390.0,
        },
        "nip": {"radius": [0.15, 0.8], "stiffness": [7.7e6, 7.7e6], "damping": [2e4, 2e4]},
        "plant": {
            "mill_roll_mass": 2000.0,
            "contact_roll_mass": 1300.0,
            "slider_mass": 300.0,
            "frame_mass": 3000.0,
            "mill_roll_stiffness": 3.4e7,
            "mill_roll_damping": 2e4,
            "slider_stiffness": 1e9,
            "slider_damping": 1e4,
            "frame_stiffness": 1e8,
            "frame_damping": 5e4,
            "contact_roll_radius": 0.2,
        },
        "drive": {
            "force_set": 3000.0,
            "damping_constant": 5000.0,
            "encoder_resolution": 0.0,
            "speed_filter_time_constant": 0.5e-3,
            "suppression_time_constant": 2.0,
            "current_loop_bandwidth": 1000.0,
            "computation_delay": True,
        },
        "excitation": [],
        "schedule": [],
    }
    cfg["drive"].update(drive)
    return cfg


def with_changes(cfg: dict, **sections) -> dict:
    """Deep copy of `cfg` with `section={key: value}` merged in."""
    out = copy.deepcopy(cfg)
    for section, values in sections.items():
        if isinstance(values, dict):
            out[section].update(values)
        else:
            out[section] = values
    return out


def run(cfg: dict) -> dict:
    return _core.Simulator(json.dumps(cfg)).run()


def sine_fit(t: np.ndarray, x: np.ndarray, omega: float) -> tuple[float, float]:
    """Least-squares fit x ≈ a·sin(ωt) + b·cos(ωt) + c; returns (amplitude, phase) with
    x = A·sin(ωt + phase)."""
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return float(np.hypot(a, b)), float(np.arctan2(b, a))
