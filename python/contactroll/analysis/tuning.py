"""Tuning the damping constant B_L: the largest bouncing margin that the sampled loop allows
with gain margin ≥ 6 dB and phase margin ≥ 45° at every diameter of the winding.

Two kinds of numbers meet here:

- the stability side, from the exact discrete-time model (:mod:`.stability`) at each wound-roll
  radius of the winding (the core linearises at the winding time of that radius, with its mass
  and nip stiffness): the largest B_L with the required margins, per diameter;
- the bouncing side, from time simulations (:mod:`.operating_range`) at the scenario's own
  operating point: the bouncing margin of a candidate B_L is the factor by which the
  disturbance may grow before the rolls lose contact.

The recommendation is the candidate with the largest bouncing margin inside the admissible
range, rounded down to two significant digits (a value one types into an HMI).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..scenario import Scenario, final_radius

if TYPE_CHECKING:
    from ..result import Result
from .operating_range import (
    _config,
    _pool_map,
    max_amplitude_without_bouncing,
    max_film_stack_height,
    round_down,
    winding_time,
)
from .stability import critical_damping_constant, margins, phase_margin_limit, sampled_loop

__all__ = [
    "admissible_damping_limit",
    "bouncing_margin",
    "margins_over_damping",
    "recommend_damping_constant",
]


def _frozen_radius(cfg: dict) -> float | None:
    """The one wound-roll radius (m) of a frozen winding (a test stand), else None."""
    from .transfer import wound_radius

    if not cfg["winding"].get("frozen"):
        return None
    return wound_radius(cfg, float(cfg["time"]["start"]))


def _time_at_radius(cfg: dict, radius: float) -> float:
    """Winding time (s) of a radius; a frozen winding has one radius, at ``time.start``."""
    frozen = _frozen_radius(cfg)
    if frozen is None:
        return winding_time(cfg, radius)
    if not math.isclose(radius, frozen, rel_tol=1e-9):
        raise ValueError(
            f"diameter: {2 * radius:g} m, but the winding is frozen at D = {2 * frozen:g} m"
        )
    return float(cfg["time"]["start"])


def _loop_at(cfg: dict, radius: float):
    from contactroll import _core

    t = _time_at_radius(cfg, radius)
    a = np.asarray(_core.Simulator(json.dumps(cfg, allow_nan=False)).linearised(t, False))
    return t, sampled_loop(cfg, t, a)


def admissible_damping_limit(
    scenario: Scenario | Result | dict,
    radii: Sequence[float] | None = None,
    *,
    min_gain_margin_db: float = 6.0,
    min_phase_margin_deg: float = 45.0,
) -> dict:
    """The largest total B_L with the required gain and phase margins, per wound-roll radius.

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        Scenario (or core config) of the winder; its drive sets the loop.
    radii : sequence of float, optional
        Wound-roll radii, m; default 8 radii from the core radius to the final diameter's
        (``winding.final_diameter``), else to the end of the nip table; the one radius of a
        frozen winding.
    min_gain_margin_db, min_phase_margin_deg : float
        Required margins, dB and degrees.

    Returns
    -------
    dict
        ``rows``: per radius ``{radius, diameter, winding_time, critical_damping_constant,
        gain_limit, phase_limit, limit, binding}``; ``limit`` (N·s/m, the smallest over the
        winding), ``binding`` (``"gain margin"`` or ``"phase margin"``) and
        ``binding_diameter`` (m).
    """
    cfg = _config(scenario)
    if radii is None and _frozen_radius(cfg) is not None:
        radii = [_frozen_radius(cfg)]
    if radii is None:
        r0 = float(cfg["winding"]["core_radius"])
        r1 = final_radius(cfg) or max(max(cfg["nip"]["radius"]), r0)
        radii = np.linspace(r0, r1, 8) if r1 > r0 else [r0]
    rows = []
    for r in radii:
        t, loop = _loop_at(cfg, float(r))
        b_crit = critical_damping_constant(loop)
        gain_limit = b_crit * 10.0 ** (-min_gain_margin_db / 20.0)
        phase_limit = min(phase_margin_limit(loop, min_phase_margin_deg), gain_limit)
        binding = "phase margin" if phase_limit < gain_limit else "gain margin"
        rows.append(
            {
                "radius": float(r),
                "diameter": 2.0 * float(r),
                "winding_time": float(t),
                "critical_damping_constant": float(b_crit),
                "gain_limit": float(gain_limit),
                "phase_limit": float(phase_limit),
                "limit": float(min(gain_limit, phase_limit)),
                "binding": binding,
            }
        )
    worst = min(rows, key=lambda row: row["limit"])
    return {
        "rows": rows,
        "limit": worst["limit"],
        "binding": worst["binding"],
        "binding_diameter": worst["diameter"],
        "min_gain_margin_db": float(min_gain_margin_db),
        "min_phase_margin_deg": float(min_phase_margin_deg),
    }


def _disturbance_kind(cfg: dict) -> tuple[str, int]:
    for i, e in enumerate(cfg["excitation"]):
        if e["kind"] in ("sine", "film_stack"):
            return e["kind"], i
    raise ValueError("excitation: tuning needs a sine or film_stack disturbance in the scenario")


def _apply_disturbance(cfg: dict, disturbance: dict | None) -> tuple[dict, str, int, float]:
    kind, index = _disturbance_kind(cfg)
    exc = cfg["excitation"][index]
    for key, value in (disturbance or {}).items():
        if key not in ("amplitude", "frequency", "height", "arc_length"):
            raise ValueError(
                f"disturbance.{key}: not a disturbance field (amplitude, frequency for a "
                "sine; height, arc_length for a film stack)"
            )
        exc[key] = float(value)
    size = float(exc["height"] if kind == "film_stack" else exc["amplitude"])
    if not size > 0:
        raise ValueError(f"disturbance: the size must be > 0, not {size:g}")
    return cfg, kind, index, size


def _margin_case(args) -> float:
    cfg, kind, index, size, b, rel_tol = args
    if kind == "sine":
        exc = cfg["excitation"][index]
        out = max_amplitude_without_bouncing(cfg, exc["frequency"], b, rel_tol=rel_tol)
        return out["amplitude"] / size
    radius = math.sqrt(
        cfg["winding"]["core_radius"] ** 2
        + cfg["winding"]["film_thickness"]
        * cfg["winding"]["speed"]
        * cfg["time"]["start"]
        / math.pi
    )
    out = max_film_stack_height(cfg, cfg["winding"]["speed"], radius, b, rel_tol=rel_tol)
    return out["height"] / size


def bouncing_margin(
    scenario: Scenario | Result | dict,
    damping_constant: float,
    disturbance: dict | None = None,
    *,
    rel_tol: float = 0.01,
) -> float:
    """Factor by which the scenario's disturbance may grow before the rolls bounce, at a
    total B_L (time simulations; > 1: contact kept).

    The disturbance is the scenario's first ``sine`` (amplitude) or ``film_stack`` (height)
    excitation, with the fields of ``disturbance`` (``amplitude``, ``frequency``,
    ``height``, ``arc_length``) replaced.
    """
    cfg, kind, index, size = _apply_disturbance(_config(scenario), disturbance)
    return _margin_case((cfg, kind, index, size, float(damping_constant), rel_tol))


def recommend_damping_constant(
    scenario: Scenario | Result | dict,
    disturbance: dict | None = None,
    diameters: Sequence[float] | None = None,
    *,
    min_gain_margin_db: float = 6.0,
    min_phase_margin_deg: float = 45.0,
    candidates: int = 8,
    lowest: float | None = None,
    rel_tol: float = 0.01,
    workers: int = 2,
) -> dict:
    """Recommend the total damping constant B_L for a scenario and a disturbance.

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        The winder and its disturbance (a ``sine`` as in ``paper-winder.toml``, or a
        ``film_stack`` as in ``film-stack.toml``).
    disturbance : dict, optional
        Replaces fields of the disturbance: ``amplitude`` and ``frequency`` of a sine,
        ``height`` and ``arc_length`` of a film stack, e.g. ``{"amplitude": 6000.0}``.
    diameters : sequence of float, optional
        Wound-roll diameters, m, at which the margins must hold; default: 8 from the core to
        ``winding.final_diameter``, else to the end of the nip table (the whole winding; radius
        0.15 → 0.8 m for the paper winder), or the one diameter of a frozen winding (a test
        stand).
    min_gain_margin_db, min_phase_margin_deg : float
        Required margins at every diameter.
    candidates : int
        Candidate B_L values, log-spaced from ``lowest`` to the admissible limit.
    lowest : float, optional
        Smallest candidate, N·s/m (default: limit/300).
    rel_tol : float
        Relative accuracy of each bouncing-margin bisection.
    workers : int
        Processes for the candidates' time simulations.

    Returns
    -------
    dict
        ``recommended_damping_constant`` (N·s/m), ``bouncing_margin`` there (disturbance
        factor to the bounce), ``admissible_limit`` (N·s/m) with ``binding`` constraint and
        ``binding_diameter`` (m), ``margins``: a row per diameter at the recommendation
        (``diameter``, ``gain_margin_db``, ``phase_margin_deg``, …), ``limits``: a row per
        diameter of :func:`admissible_damping_limit`, ``candidates``: the scanned
        ``{damping_constant, bouncing_margin}``, ``disturbance`` and ``reasoning`` (text).
    """
    cfg, kind, index, size = _apply_disturbance(_config(scenario), disturbance)
    radii = None if diameters is None else [0.5 * float(d) for d in diameters]
    limits = admissible_damping_limit(
        cfg,
        radii,
        min_gain_margin_db=min_gain_margin_db,
        min_phase_margin_deg=min_phase_margin_deg,
    )
    limit = limits["limit"]
    if not limit > 0:
        raise ValueError("no B_L > 0 meets the margins at every diameter")
    lo = limit / 300.0 if lowest is None else float(lowest)
    grid = np.geomspace(lo, limit, candidates) if candidates > 1 else np.array([limit])
    grid = [round_down(float(b)) for b in grid]
    cases = [(cfg, kind, index, size, b, rel_tol) for b in grid]
    results = _pool_map(_margin_case, cases, workers)
    scores = [math.nan if isinstance(r, Exception) else float(r) for r in results]
    if all(math.isnan(x) for x in scores):
        raise ValueError(f"no candidate B_L could be simulated: {results[0]}")
    best = int(np.nanargmax(scores))
    recommended = grid[best]
    rows = []
    for row in limits["rows"]:
        _, loop = _loop_at(cfg, row["radius"])
        m = margins(loop, recommended)
        rows.append(
            {
                "diameter": row["diameter"],
                "radius": row["radius"],
                "winding_time": row["winding_time"],
                "gain_margin_db": m["gain_margin_db"],
                "gain_margin_frequency_hz": m["gain_margin_frequency_hz"],
                "phase_margin_deg": m["phase_margin_deg"],
                "phase_margin_frequency_hz": m["phase_margin_frequency_hz"],
            }
        )
    exc = cfg["excitation"][index]
    described = (
        f"{exc['amplitude']:g} {'m' if exc['target'] == 'surface' else 'N'} sine at "
        f"{exc['frequency']:g} Hz on {exc['target']}"
        if kind == "sine"
        else f"film stack {exc['height'] * 1e3:g} mm high, {exc['arc_length'] * 1e3:g} mm arc"
    )
    spread = max(r["limit"] for r in limits["rows"]) / limit - 1.0
    worst_gm = min(rows, key=lambda r: r["gain_margin_db"])
    worst_pm = min(rows, key=lambda r: r["phase_margin_deg"])
    at_limit = best == len(grid) - 1
    where = (
        f"all {len(rows)} diameters up to B_L = {limit:.4g} N·s/m; the {limits['binding']} "
        f"binds first, at diameter {limits['binding_diameter']:.3g} m (the limit varies by "
        f"{100 * spread:.2g} % over the winding)"
        if len(rows) > 1
        else f"the one diameter {rows[0]['diameter']:.3g} m of the frozen winding up to B_L = "
        f"{limit:.4g} N·s/m, where the {limits['binding']} binds"
    )
    reasoning = (
        f"Margins (GM ≥ {min_gain_margin_db:g} dB, PM ≥ {min_phase_margin_deg:g}°) hold at "
        f"{where}. Against the {described}, the "
        f"bouncing margin over {len(grid)} candidates is largest at {recommended:.3g} N·s/m "
        f"(factor {scores[best]:.3g} on the disturbance"
        + (", contact kept)" if scores[best] > 1 else ", the rolls still bounce)")
        + (
            ", at the admissible limit: more damping would help, the loop forbids it."
            if at_limit
            else ", inside the range: more damping would reduce the margin."
        )
        + f" There the smallest margins are GM {worst_gm['gain_margin_db']:.3g} dB at "
        f"{worst_gm['diameter']:.3g} m and PM {worst_pm['phase_margin_deg']:.3g}° at "
        f"{worst_pm['diameter']:.3g} m."
    )
    return {
        "recommended_damping_constant": float(recommended),
        "bouncing_margin": float(scores[best]),
        "admissible_limit": float(limit),
        "binding": limits["binding"],
        "binding_diameter": limits["binding_diameter"],
        "min_gain_margin_db": float(min_gain_margin_db),
        "min_phase_margin_deg": float(min_phase_margin_deg),
        "margins": rows,
        "limits": limits["rows"],
        "candidates": [
            {"damping_constant": float(b), "bouncing_margin": float(s)}
            for b, s in zip(grid, scores, strict=True)
        ],
        "disturbance": {"kind": kind, **{k: exc[k] for k in exc if k not in ("kind",)}},
        "reasoning": reasoning,
    }


def margins_over_damping(
    scenario: Scenario | Result | dict, diameter: float, damping_constants: Sequence[float]
) -> dict:
    """Gain and phase margin versus B_L at one wound-roll diameter (m), for the tuning chart.

    Returns
    -------
    dict
        ``damping_constant`` (N·s/m), ``gain_margin_db``, ``phase_margin_deg`` (lists),
        ``diameter`` (m).
    """
    _, loop = _loop_at(_config(scenario), 0.5 * float(diameter))
    rows = [margins(loop, float(b)) for b in damping_constants]
    return {
        "diameter": float(diameter),
        "damping_constant": [float(b) for b in damping_constants],
        "gain_margin_db": [r["gain_margin_db"] for r in rows],
        "phase_margin_deg": [r["phase_margin_deg"] for r in rows],
    }
