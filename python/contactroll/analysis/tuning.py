"""Tuning the damping constant B_L: the largest bouncing margin that the sampled loop allows
with gain margin ≥ 6 dB and phase margin ≥ 45° at every diameter of the winding.

Two kinds of numbers meet here:

- the stability side, from the exact discrete-time model (:mod:`.stability`) at each wound-roll
  radius of the winding (the core linearises at the winding time of that radius, with its mass
  and nip stiffness): the largest B_L with the required margins, per diameter;
- the bouncing side, from time simulations (:mod:`.operating_range`): the bouncing margin of
  a candidate B_L is the factor by which the disturbance may grow before the rolls lose
  contact, at the scenario's own operating point and over the winding: the same disturbance
  and span moved to each diameter of the stability check (a winder that keeps contact at
  D = 0.6 m may bounce at 0.9 m). Every candidate is scored at the operating point; the
  recommendation is then checked at every diameter, and if one is worse, every candidate is
  scored there too: a candidate's margin is the smaller of the two.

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
    SUDDEN,
    _config,
    _pool_map,
    at_winding_time,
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
    from ..scenario import wound_radius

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

    from .distributed_loop import binding_loop, is_distributed

    t = _time_at_radius(cfg, radius)
    if is_distributed(cfg):  # the two drives: the loop B_L tunes that binds first
        return t, binding_loop(cfg, t)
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


def _best(scores: list[float], at_operating_point: list[float]) -> int:
    """The candidate with the largest score; among equal scores (a diameter where every
    candidate bounces, even without the disturbance: all 0) the largest margin at the
    operating point. NaN (not simulated) last."""

    def key(i: int) -> tuple[float, float]:
        s, o = scores[i], at_operating_point[i]
        return (-math.inf if math.isnan(s) else s, -math.inf if math.isnan(o) else o)

    return max(range(len(scores)), key=key)


def _scores(results: list) -> list[float]:
    return [math.nan if isinstance(r, Exception) else float(r) for r in results]


def _score_over_winding(
    cfg, kind, index, size, grid, at_operating_point, rows, rel_tol, workers, scheduler=None
):
    """Candidate scores over the winding. A candidate's score is the smallest of its bouncing
    margins at the operating point and at the diameters of ``rows`` where it was simulated
    (the scenario's span and disturbance moved there). The best candidate is simulated at
    every diameter; where it is worse than at the operating point, every candidate is
    simulated at that diameter too; repeated until the best is checked everywhere. The other
    scores are then upper bounds of their own minimum over the winding, so the best is the
    best. Returns the scores and, per candidate, its margin at each diameter (NaN where not
    simulated)."""
    span = float(cfg["time"]["end"] - cfg["time"]["start"])
    moved = [at_winding_time(cfg, float(r["winding_time"]), span) for r in rows]
    per_diameter = [[math.nan] * len(rows) for _ in grid]

    def scores() -> list[float]:
        return [
            min([o] + [m for m in d if not math.isnan(m)])
            for o, d in zip(at_operating_point, per_diameter, strict=True)
        ]

    if len(rows) < 2:  # a frozen winding: the operating point is its one diameter
        return scores(), per_diameter
    checked: set[int] = set()
    while (best := _best(scores(), at_operating_point)) not in checked:
        checked.add(best)
        cases = [(c, kind, index, size, grid[best], rel_tol) for c in moved]
        per_diameter[best] = _scores(_pool_map(_margin_case, cases, workers, scheduler))
        worst = int(np.nanargmin(per_diameter[best]))
        if not per_diameter[best][worst] < at_operating_point[best]:
            break
        others = [i for i in range(len(grid)) if math.isnan(per_diameter[i][worst])]
        cases = [(moved[worst], kind, index, size, grid[i], rel_tol) for i in others]
        for i, m in zip(
            others, _scores(_pool_map(_margin_case, cases, workers, scheduler)), strict=True
        ):
            per_diameter[i][worst] = m
    return scores(), per_diameter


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
    workers: int | None = 2,
    scheduler: str | None = None,
) -> dict:
    """Recommend the total damping constant B_L for a scenario and a disturbance.

    The bouncing margins judge the disturbance as the scenario applies it: suddenly applied
    (its sine switched on at its start, the switch-on transient included; ``disturbance_model``
    in the result says so).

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
    scheduler : str, optional
        A Dask scheduler's address: the time simulations run there.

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
    results = _pool_map(
        _margin_case, [(cfg, kind, index, size, b, rel_tol) for b in grid], workers, scheduler
    )
    at_operating_point = _scores(results)
    if all(math.isnan(x) for x in at_operating_point):
        raise ValueError(f"no candidate B_L could be simulated: {results[0]}")
    scores, over_winding = _score_over_winding(
        cfg,
        kind,
        index,
        size,
        grid,
        at_operating_point,
        limits["rows"],
        rel_tol,
        workers,
        scheduler,
    )
    best = _best(scores, at_operating_point)
    recommended = grid[best]
    rows = []
    for row, winding_margin in zip(limits["rows"], over_winding[best], strict=True):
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
                "bouncing_margin": winding_margin,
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
    worst_bounce = min(
        (r for r in rows if not math.isnan(r["bouncing_margin"])),
        key=lambda r: r["bouncing_margin"],
        default=None,
    )
    over = (
        f" Over the winding the same disturbance is kept {worst_bounce['bouncing_margin']:.3g}"
        f" × from the bounce at worst, at D = {worst_bounce['diameter']:.3g} m (at the operating"
        f" point {at_operating_point[best]:.3g} ×)"
        + (
            "; the rolls bounce there even without the disturbance (another excitation, or the "
            "set-up itself), whatever the B_L."
            if worst_bounce is not None and worst_bounce["bouncing_margin"] == 0
            else "; the rolls bounce there with every admissible B_L."
            if scores[best] <= 1
            else "."
        )
        if worst_bounce is not None and len(rows) > 1
        else ""
    )
    where = (
        f"all {len(rows)} diameters up to B_L = {limit:.4g} N·s/m; the {limits['binding']} "
        f"binds first, at diameter {limits['binding_diameter']:.3g} m (the limit varies by "
        f"{100 * spread:.2g} % over the winding)"
        if len(rows) > 1
        else f"the one diameter {rows[0]['diameter']:.3g} m of the frozen winding up to B_L = "
        f"{limit:.4g} N·s/m, where the {limits['binding']} binds"
    )
    model = (
        f"{SUDDEN} (the scenario's sine switched on at {exc['start']:g} s, switch-on "
        "transient included)"
        if kind == "sine"
        else "the scenario's film stack, once per revolution from its start"
    )
    reasoning = (
        f"Bouncing is judged for the {model}. "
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
        f"{worst_pm['diameter']:.3g} m." + over
    )
    return {
        "recommended_damping_constant": float(recommended),
        "bouncing_margin": float(scores[best]),
        "bouncing_margin_operating_point": float(at_operating_point[best]),
        "worst_bouncing_diameter": None if worst_bounce is None else worst_bounce["diameter"],
        "admissible_limit": float(limit),
        "binding": limits["binding"],
        "binding_diameter": limits["binding_diameter"],
        "min_gain_margin_db": float(min_gain_margin_db),
        "min_phase_margin_deg": float(min_phase_margin_deg),
        "margins": rows,
        "limits": limits["rows"],
        "candidates": [
            {
                "damping_constant": float(b),
                "bouncing_margin": float(s),
                "bouncing_margin_operating_point": float(o),
            }
            for b, s, o in zip(grid, scores, at_operating_point, strict=True)
        ],
        "disturbance": {"kind": kind, **{k: exc[k] for k in exc if k not in ("kind",)}},
        "disturbance_model": model,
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
