"""The stable operating range: how large a disturbance the nip survives without bouncing.

Every answer here comes from time simulations on the native core (the nonlinear plant with
the unilateral nip, the sampled controller, force limits and encoder): a case is "bouncing"
when the stepper located a lift-off (``delta < 0``) after the rolls first touched, exactly the
``bouncing`` of ``summary.json``. Boundaries are found by bisection on the excitation
amplitude (or on B_L), each step one core call. A linear shortcut (the steady nip-force ratio
of the linearised model, times the switch-on transient factor) only seeds the bracket.

The Table-1 set-up of the shipped paper winder is assumed for sine disturbances: pressing force
ramped up at 3500 s, sine from 3502 s, window to 3506 s (docs/paper-winder.md §8); any scenario
with a ``sine`` excitation works. Per-revolution disturbances (``film_stack``) are scanned
over the winding: web speed and wound-roll radius, at the winding time where the roll has that
radius.

Two disturbances, two answers, both named wherever they appear:

- **persistent disturbance**: the sine has acted for long; the rolls lift off when the
  steady dynamic penetration reaches the static one, ``A* = (F_press / C_CW) / |H_δ(jω)|``
  with ``H_δ`` the penetration per unit excitation of the linearised sampled loop
  (:func:`.transfer.linear_frf`, exact for the linear in-contact system), instant
  (:func:`steady_threshold`). A time simulation whose sine fades in over many periods
  (``fade_in``: no switch-on transient) checks it (:func:`max_amplitude_without_bouncing`
  with ``fade_in``);
- **suddenly applied disturbance**: the scenario's sine switched on at its start; the free
  vibration excited at switch-on adds to the forced one (up to ~3× the steady nip force,
  :data:`TRANSIENT_FACTOR`), found by bisection of time simulations.

Many independent cases run on :class:`contactroll.study.Pool` (``workers`` local processes
or a Dask ``scheduler``); each case is a whole bisection, Python only steers it.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..native import native_simulator
from ..scenario import JSON_INF, Scenario, winding_time

if TYPE_CHECKING:
    from ..result import Result
from ..summary import bounce_events_after_touch
from .distributed_loop import critical_damping_constant_of
from .transfer import core_config_of, set_point_at

__all__ = [
    "TRANSIENT_FACTOR",
    "bounces",
    "nip_force_ratio",
    "max_amplitude_without_bouncing",
    "steady_threshold",
    "fade_in_time",
    "PERSISTENT",
    "SUDDEN",
    "operating_range_map",
    "frequency_grid",
    "damping_grid",
    "verdict",
    "min_damping_for_contact",
    "winding_time",
    "at_winding_time",
    "max_film_stack_height",
    "film_stack_range",
]

#: Peak over steady dynamic nip force when a zero-phase sine switches on: the free modes beat
#: against the excitation, and at high B_L the contact roll's mean position shifts by
#: A/(B_L·ω) in the first half cycle. PW §8 gives 2.1 kN in the first cycles against 0.63 kN
#: steady at 1000 N (3.3); the simulated boundaries of the paper winder at 10 Hz give 3.1 at
#: B_L = 5000 and 3.3 at 3e5 N·s/m. Used only to seed brackets.
TRANSIENT_FACTOR = 3.0

#: The names of the two disturbances in maps, json and reports.
PERSISTENT = "persistent disturbance"
SUDDEN = "suddenly applied disturbance"

#: Record so sparsely that a bisection step costs only the stepping (events are located by the
#: stepper, not from the recorded samples).
_SPARSE_RECORD = 1_000_000


def _config(scenario: Scenario | Result | dict) -> dict:
    cfg = core_config_of(scenario)
    cfg["record"] = {"every": _SPARSE_RECORD, "windows": []}
    return cfg


#: What one time simulation gives: contact kept, lift-off after the first touch, or a run that
#: diverged (a non-finite state: the damping loop is unstable, e.g. B_L above the critical one).
CONTACT, BOUNCING, UNSTABLE = "contact", "bouncing", "unstable"


def verdict(core_config: dict) -> str:
    """:data:`CONTACT`, :data:`BOUNCING` or :data:`UNSTABLE` for one time simulation.

    Parameters
    ----------
    core_config : dict
        Core config (:meth:`Scenario.to_core_config`).
    """
    from contactroll import _core

    try:
        out = native_simulator(core_config).run()
    except _core.NumericalError:
        return UNSTABLE
    touch = out["stats"].get("first_touch")
    return BOUNCING if bounce_events_after_touch(out["events"], touch) else CONTACT


def bounces(core_config: dict) -> bool:
    """Whether one time simulation loses contact: ``summary.json``'s ``bouncing`` (a located
    lift-off after the first touch), or a run that diverged."""
    return verdict(core_config) != CONTACT


def _sine_index(cfg: dict, excitation: int | None, kinds=("sine",)) -> int:
    exc = cfg["excitation"]
    if excitation is None:
        for i, e in enumerate(exc):
            if e["kind"] in kinds:
                return i
        raise ValueError(f"excitation: the scenario has no {' or '.join(kinds)} excitation")
    if not 0 <= excitation < len(exc) or exc[excitation]["kind"] not in kinds:
        raise ValueError(f"excitation[{excitation}]: is not a {' or '.join(kinds)} excitation")
    return excitation


def _pressing_force(cfg: dict) -> float:
    """The total pressing force at the end of the schedule, N."""
    return float(set_point_at(cfg, "force_set"))


def _damping_constant(cfg: dict) -> float:
    """The total damping constant at the end of the schedule, N·s/m."""
    return float(set_point_at(cfg, "damping_constant"))


def _set_damping(cfg: dict, damping_constant: float) -> None:
    """B_L for the whole run: the drive's initial value and every scheduled one."""
    cfg["drive"]["damping_constant"] = float(damping_constant)
    for entry in cfg["schedule"]:
        if "damping_constant" in entry:
            entry["damping_constant"] = float(damping_constant)


def nip_force_ratio(
    core_config: dict,
    t: float,
    frequency: float,
    damping_constant: float,
    target: str = "contact_roll",
) -> float:
    """Steady dynamic nip force per unit excitation of the linearised winder (in contact,
    ideal velocity feedback): N/N for a force target, N/m for ``surface``.

    Parameters
    ----------
    core_config : dict
        Core config.
    t : float
        Winding time, s.
    frequency : float
        Excitation frequency, Hz.
    damping_constant : float
        Total B_L, N·s/m.
    target : str
        ``contact_roll``, ``mill_roll``, ``slider``, ``frame`` or ``surface``.
    """
    from .distributed_loop import is_distributed
    from .distributed_loop import nip_force_ratio as distributed_ratio

    if is_distributed(core_config):  # both drives' sampled loops, the excitation's place
        return distributed_ratio(core_config, t, frequency, damping_constant)
    from contactroll import _core

    sim = _core.Simulator(json.dumps(core_config, allow_nan=False))
    a = np.asarray(sim.linearised(t, True, float(damping_constant)))
    plant = core_config["plant"]
    m_cw = plant["contact_roll_mass"]
    # Row of the contact-roll acceleration: C_CW/M_CW and b_CW/M_CW on the mill-roll states.
    c_cw, b_cw = a[5, 0] * m_cw, a[5, 4] * m_cw
    m_w = c_cw / a[4, 1]
    w = 2 * np.pi * frequency
    b = np.zeros(8, dtype=complex)
    if target == "surface":
        k = c_cw + 1j * w * b_cw
        b[5], b[4] = k / m_cw, -k / m_w
    else:
        index = {"mill_roll": 4, "contact_roll": 5, "slider": 6, "frame": 7}[target]
        mass = {
            "mill_roll": m_w,
            "contact_roll": m_cw,
            "slider": plant["slider_mass"],
            "frame": plant["frame_mass"],
        }[target]
        b[index] = 1.0 / mass
    x = np.linalg.solve(1j * w * np.eye(8) - a, b)
    nip = (c_cw + 1j * w * b_cw) * (x[0] - x[1])
    if target == "surface":
        nip += c_cw + 1j * w * b_cw
    return float(abs(nip))


def _bisect(is_bad, low: float, high: float, rel_tol: float, limit: float) -> dict:
    """Geometric bisection of a monotone predicate: ``is_bad(low)`` False, ``is_bad(high)``
    True; the bracket is widened first if the seed is wrong."""
    runs = 0

    def bad(x):
        nonlocal runs
        runs += 1
        return is_bad(x)

    while bad(low):
        high = low
        low /= 4.0
        if low < limit * 1e-12:
            return {"low": 0.0, "high": high, "simulations": runs}
    while not bad(high):
        low = high
        high *= 4.0
        if high > limit:
            return {"low": low, "high": math.inf, "simulations": runs}
    while high / low - 1.0 > rel_tol:
        mid = math.sqrt(low * high)
        if bad(mid):
            high = mid
        else:
            low = mid
    return {"low": low, "high": high, "simulations": runs}


def _amplitude_case(cfg: dict, index: int, seed: float, rel_tol: float, limit: float) -> dict:
    """Bisection on the amplitude. A run that diverges makes the case unstable: the loop is
    (B_L above the critical one), so any disturbance grows; its amplitudes are 0."""
    diverged = False

    def is_bad(amplitude: float) -> bool:
        nonlocal diverged
        cfg["excitation"][index]["amplitude"] = float(amplitude)
        v = verdict(cfg)
        diverged = diverged or v == UNSTABLE
        return v != CONTACT

    cfg = copy.deepcopy(cfg)
    if is_bad(0.0):  # the set-up bounces (or diverges) without the disturbance
        return {"low": 0.0, "high": 0.0, "simulations": 1, "unstable": diverged}
    out = _bisect(is_bad, seed / 1.5, seed * 1.5, rel_tol, limit)
    out["simulations"] += 1
    out["unstable"] = diverged
    if diverged:
        out["low"] = out["high"] = 0.0
    return out


def max_amplitude_without_bouncing(
    scenario: Scenario | Result | dict,
    frequency: float | None = None,
    damping_constant: float | None = None,
    *,
    excitation: int | None = None,
    rel_tol: float = 0.01,
    max_amplitude: float = 1e7,
    fade_in: float | None = None,
) -> dict:
    """Largest amplitude of a sine disturbance that keeps the rolls in contact: suddenly
    applied (the scenario's sine as it is), or persistent with ``fade_in``.

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        A scenario (or core config) with a ``sine`` excitation, e.g. ``paper-winder.toml``
        (the Table-1 set-up).
    frequency : float, optional
        Excitation frequency, Hz (default: the scenario's).
    damping_constant : float, optional
        Total B_L, N·s/m, for the whole run (default: the scenario's).
    excitation : int, optional
        Index of the sine excitation to scale (default: the first sine).
    rel_tol : float
        Relative width of the final bracket.
    max_amplitude : float
        Give up (``inf``) above this amplitude (N, or m on the surface).
    fade_in : float, optional
        Fade the sine in over this time (s, raised cosine; :func:`fade_in_time` is long
        enough to leave no switch-on transient) and run on for as long again after it: the
        time-simulation check of the persistent threshold (:func:`steady_threshold`), which
        then seeds the bracket. None: the sine switches on at once.

    Returns
    -------
    dict
        ``amplitude``: the largest simulated amplitude without bouncing (N or m);
        ``bouncing_amplitude``: the smallest simulated one that bounces (within ``rel_tol``);
        ``seed``: the linear estimate that seeded the bracket; ``frequency``,
        ``damping_constant``, ``simulations``; ``unstable``: a run diverged (the damping loop
        is unstable at this B_L: any disturbance grows; amplitudes 0).
    """
    cfg = _config(scenario)
    index = _sine_index(cfg, excitation)
    exc = cfg["excitation"][index]
    if frequency is not None:
        exc["frequency"] = float(frequency)
    if damping_constant is not None:
        _set_damping(cfg, damping_constant)
    b = _damping_constant(cfg)
    if fade_in:
        _settled(cfg)
        exc["fade_in"] = float(fade_in)
        settle = max(float(fade_in), 2.0)
        cfg["time"]["end"] = float(exc["start"]) + float(fade_in) + settle
        exc["stop"] = min(float(exc.get("stop", JSON_INF)), cfg["time"]["end"] + 1.0)
        cfg["time"]["analysis_window"] = [cfg["time"]["start"], cfg["time"]["end"]]
        seed = float(steady_threshold(cfg, [exc["frequency"]], b, excitation=index)[0])
    else:
        ratio = nip_force_ratio(cfg, float(exc["start"]), exc["frequency"], b, exc["target"])
        seed = _pressing_force(cfg) / (TRANSIENT_FACTOR * ratio)
    out = _amplitude_case(cfg, index, seed, rel_tol, max_amplitude)
    return {
        "frequency": float(exc["frequency"]),
        "damping_constant": b,
        "amplitude": out["low"],
        "bouncing_amplitude": out["high"],
        "unstable": out["unstable"],
        "seed": float(seed),
        "simulations": out["simulations"],
        "disturbance": PERSISTENT if fade_in else SUDDEN,
        "fade_in": float(fade_in or 0.0),
    }


def _settled(cfg: dict) -> None:
    """The drive as the schedule leaves it (force, B_L, damping on or off), for the whole
    run: a persistent disturbance acts on the winder in that state."""
    from .transfer import damping_constant_at

    drive = cfg["drive"]
    drive["force_set"] = _pressing_force(cfg)
    drive["damping_constant"] = damping_constant_at(cfg, math.inf)
    drive["damping_enabled"] = True
    cfg["schedule"] = []


def fade_in_time(core_config: dict, frequency: float, periods: float = 40.0) -> float:
    """A fade-in (s) long enough that the start leaves no trace: ``periods`` of the sine,
    and at least 8 time constants 1/(ζω) of the least damped mode below 2.5× the
    excitation frequency (the free vibration a fade excites falls as the fade grows), at
    most 60 s."""
    from ..summary import modal_summary

    cfg = _config(core_config)
    exc = cfg["excitation"][_sine_index(cfg, None)]
    a = native_simulator(cfg).linearised(float(exc["start"]), True)
    modes = modal_summary(np.asarray(a))
    slowest = max(
        (
            1.0 / (z * 2 * math.pi * f)
            for f, z in zip(modes["natural_frequencies_hz"], modes["damping_ratios"], strict=False)
            if f <= 2.5 * frequency and z > 0
        ),
        default=0.0,
    )
    return float(min(60.0, max(periods / frequency, 8.0 * slowest)))


def steady_threshold(
    scenario: Scenario | Result | dict,
    frequencies: Sequence[float],
    damping_constant: float | None = None,
    *,
    excitation: int | None = None,
    t: float | None = None,
) -> np.ndarray:
    """Persistent disturbance: the sine amplitude at which the steady dynamic penetration of
    the linearised sampled loop reaches the static one, ``(F_press / C_CW) / |H_δ(jω)|``
    (``H_δ``: penetration per unit excitation, :func:`.transfer.linear_frf`).

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        With a ``sine`` excitation (its target is used).
    frequencies : sequence of float
        Hz.
    damping_constant : float, optional
        Total B_L, N·s/m (default: the scenario's, at the end of its schedule). The drive
        is taken as the schedule leaves it (damping on or off, pressing force).
    excitation : int, optional
        Index of the sine (default: the first).
    t : float, optional
        Winding time of the linearisation, s (default: the sine's start).

    Returns
    -------
    ndarray
        N (or m for a ``surface`` target); ``inf`` where the nip force does not respond,
        NaN where the sampled loop is unstable at this B_L (no steady state).
    """
    from .distributed_loop import is_distributed
    from .distributed_loop import steady_threshold as distributed_threshold
    from .stability import sampled_loop, spectral_radius
    from .transfer import damping_constant_at, linear_frf, nip_coefficients

    cfg = _config(scenario)
    exc = cfg["excitation"][_sine_index(cfg, excitation)]
    if damping_constant is not None:
        _set_damping(cfg, damping_constant)
    _settled(cfg)
    b = damping_constant_at(cfg, math.inf)
    t = float(exc["start"]) if t is None else float(t)
    f = np.asarray(frequencies, dtype=float)
    if is_distributed(cfg):  # the node whose penetration first reaches its static one
        return distributed_threshold(cfg, f, _sine_index(cfg, excitation), b, t)
    if spectral_radius(sampled_loop(cfg, t), b) >= 1.0:
        return np.full(f.shape, math.nan)
    # Lift-off is delta < 0 (summary.json's bouncing): the dynamic penetration reaches the
    # static one, F_press / C_CW. (The nip force reaches 0 a little earlier, by
    # |1 + jω·b_CW/C_CW|: the core clamps the nip damping there, it does not lift off.)
    stiffness, _ = nip_coefficients(cfg, t)
    h = np.abs(linear_frf(cfg, t, f, exc["target"], "delta", sampled=True, damping_constant=b))
    with np.errstate(divide="ignore"):
        return _pressing_force(cfg) / stiffness / h


def frequency_grid(
    core_config: dict,
    t: float | None = None,
    *,
    around: Sequence[float] = (0.96, 1.0, 1.04),
    coarse: int = 4,
) -> list[float]:
    """Excitation frequencies (Hz) for the operating-range map of a scenario: dense around
    each eigenfrequency of the linearised winder (damping loop closed, at ``t``, default the
    sine's start) up to 2.5× the excitation frequency (at least the two lowest modes), the
    excitation frequency itself, and ``coarse`` log-spaced ones from 0.6× the lowest to 1.3×
    the highest of these. The nip-force dips sit at the modes (ζ of a few %, so ±4 % spans the
    half-power band); frequencies closer than 1.5 % are merged.
    """
    from ..summary import modal_summary

    cfg = _config(core_config)
    exc = cfg["excitation"][_sine_index(cfg, None)]
    f_exc = float(exc["frequency"])
    t = float(exc["start"]) if t is None else float(t)
    a = native_simulator(cfg).linearised(t, True)
    modes = modal_summary(np.asarray(a))["eigenfrequencies_hz"]
    relevant = [f for i, f in enumerate(modes) if f <= 2.5 * f_exc or i < 2]
    points = [f_exc] + [f * k for f in relevant for k in around]
    lo, hi = 0.6 * min(points), 1.3 * max(points)
    points += list(np.geomspace(lo, hi, coarse)) if coarse > 1 else []
    grid: list[float] = []
    for f in sorted(points):
        if grid and f < grid[-1] * 1.015:
            if abs(f - f_exc) < 1e-12 or any(abs(f - m) < 1e-12 for m in relevant):
                grid[-1] = f  # keep the excitation and the modes themselves
            continue
        grid.append(float(f))
    return [round(f, 4) for f in grid]


def damping_grid(core_config: dict, damping_constant: float | None = None) -> list[float]:
    """Total B_L values (N·s/m) for the operating-range map: ½, 1, 20 and 60 times the
    scenario's B_L (5000 N·s/m if it has none), kept below half the critical B_L of the
    sampled loop at the sine's start (6 dB gain margin), which replaces those above it."""
    cfg = _config(core_config)
    exc = cfg["excitation"][_sine_index(cfg, None)]
    b0 = float(damping_constant or _damping_constant(cfg) or 5000.0)
    upper = 0.5 * critical_damping_constant_of(cfg, float(exc["start"]))
    grid = sorted({min(k * b0, upper) for k in (0.5, 1.0, 20.0, 60.0)})
    return sorted({round_down(b, 3) for b in grid})


def round_down(x: float, digits: int = 2) -> float:
    """``x`` rounded down to ``digits`` significant digits (a value one types into an HMI)."""
    if not (x > 0 and math.isfinite(x)):
        return x
    scale = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return math.floor(x / scale * (1 + 1e-12)) * scale


def _faded_case(args) -> dict:
    """The persistent threshold at one frequency and B_L, and its faded-in check."""
    cfg, frequency, damping_constant = args
    steady = float(steady_threshold(cfg, [frequency], damping_constant)[0])
    out = {"frequency": frequency, "damping_constant": damping_constant, "steady": steady}
    if not math.isfinite(steady):
        return {**out, "steady": None, "simulations": 0}
    fade = fade_in_time(cfg, frequency)
    sim = max_amplitude_without_bouncing(
        cfg, frequency, damping_constant, rel_tol=0.004, fade_in=fade
    )
    middle = math.sqrt(sim["amplitude"] * sim["bouncing_amplitude"])
    return {
        **out,
        "fade_in_s": fade,
        "amplitude": sim["amplitude"],
        "bouncing_amplitude": sim["bouncing_amplitude"],
        "deviation": middle / steady - 1.0,
        "simulations": sim["simulations"],
    }


def _map_case(args) -> dict:
    cfg, frequency, damping_constant, rel_tol = args
    return max_amplitude_without_bouncing(cfg, frequency, damping_constant, rel_tol=rel_tol)


def _pool_map(fun, cases: list, workers: int | None, scheduler: str | None = None) -> list:
    """``fun`` of every case, in order, on :class:`contactroll.study.Pool` (``workers``
    local processes, or the Dask cluster at ``scheduler``). A case that raises gives its
    exception in its place; the finished cases are kept."""
    from ..study.pool import Pool

    if len(cases) <= 1 and scheduler is None:
        workers = 1
    with Pool(workers, scheduler) as pool:
        return pool.map(fun, [(c,) for c in cases])


def _failed(results: list) -> list[str]:
    """One line per case that raised."""
    return [
        " ".join(f"{type(r).__name__}: {r}".split()) for r in results if isinstance(r, Exception)
    ]


def operating_range_map(
    scenario: Scenario | Result | dict,
    frequencies: Sequence[float],
    damping_constants: Sequence[float],
    *,
    rel_tol: float = 0.02,
    workers: int | None = 2,
    scheduler: str | None = None,
) -> dict:
    """The largest sine amplitude without bouncing over frequency, for several B_L: for a
    suddenly applied disturbance (time simulations) and a persistent one (steady threshold).

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        A scenario with a ``sine`` excitation (the Table-1 set-up, ``paper-winder.toml``).
    frequencies : sequence of float
        Excitation frequencies, Hz.
    damping_constants : sequence of float
        Total B_L values, N·s/m.
    rel_tol : float
        Relative width of each bisection bracket.
    workers : int
        Processes running the cases (1: in this process).
    scheduler : str, optional
        A Dask scheduler's address: the cases run there.

    Returns
    -------
    dict
        ``persistent_amplitude``: ndarray ``(len(damping_constants), len(frequencies))``,
        :func:`steady_threshold` (NaN where the loop is unstable); and for the suddenly
        applied disturbance: ``frequency`` (Hz), ``damping_constant`` (N·s/m),
        ``amplitude``: same shape (N, or m on the surface), the largest
        amplitude that kept contact (NaN for a case that failed); ``bouncing_amplitude``, same
        shape, the smallest that bounced; ``unstable``, same shape: the run diverged at that
        B_L; ``failed``: one line per case that raised (the others are kept); ``target`` of
        the excitation; ``simulations`` in all.
    """
    cfg = _config(scenario)
    index = _sine_index(cfg, None)
    cases = [(cfg, float(f), float(b), rel_tol) for b in damping_constants for f in frequencies]
    results = _pool_map(_map_case, cases, workers, scheduler)
    shape = (len(damping_constants), len(frequencies))
    persistent = np.array([steady_threshold(cfg, frequencies, b) for b in damping_constants])

    def grid(key, failed):
        return np.array([failed if isinstance(r, Exception) else r[key] for r in results]).reshape(
            shape
        )

    return {
        "frequency": [float(f) for f in frequencies],
        "damping_constant": [float(b) for b in damping_constants],
        "persistent_amplitude": persistent.reshape(shape),
        "amplitude": grid("amplitude", math.nan),
        "bouncing_amplitude": grid("bouncing_amplitude", math.nan),
        "unstable": grid("unstable", False).astype(bool),
        "failed": _failed(results),
        "target": cfg["excitation"][index]["target"],
        "pressing_force": _pressing_force(cfg),
        "simulations": int(sum(r["simulations"] for r in results if isinstance(r, dict))),
    }


def min_damping_for_contact(
    scenario: Scenario | Result | dict,
    amplitude: float | None = None,
    frequency: float | None = None,
    *,
    excitation: int | None = None,
    low: float = 100.0,
    high: float | None = None,
    rel_tol: float = 0.01,
) -> dict:
    """Smallest total damping constant that keeps contact against a sine disturbance.

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        A scenario with a ``sine`` excitation (the Table-1 set-up).
    amplitude, frequency : float, optional
        The disturbance (N or m; Hz); default: the scenario's.
    excitation : int, optional
        Index of the sine excitation (default: the first sine).
    low : float
        Start of the search, N·s/m.
    high : float, optional
        Upper end, N·s/m; default: half the sampled loop's critical B_L (6 dB gain margin).
        Above it the loop is too close to instability to count.
    rel_tol : float
        Relative width of the final bracket.

    Returns
    -------
    dict
        ``damping_constant``: the smallest simulated B_L that kept contact (N·s/m; 0 if
        contact is kept even without damping, ``low`` if it is kept at the search floor but
        not without damping, ``inf`` if even ``high`` bounces); ``bouncing_damping_constant``:
        the largest that bounced (``nan`` if contact is kept without damping);
        ``kept_without_damping`` (bool); ``upper_limit`` used; ``simulations``.
    """
    cfg = _config(scenario)
    index = _sine_index(cfg, excitation)
    exc = cfg["excitation"][index]
    if amplitude is not None:
        exc["amplitude"] = float(amplitude)
    if frequency is not None:
        exc["frequency"] = float(frequency)
    if high is None:
        high = 0.5 * critical_damping_constant_of(cfg, float(exc["start"]))

    runs = 0

    def bad(b: float) -> bool:
        nonlocal runs
        runs += 1
        _set_damping(cfg, b)
        return bounces(cfg)

    if not bad(0.0):
        result = {"low": math.nan, "high": 0.0}  # contact is kept even without damping
    elif not bad(low):
        result = {"low": 0.0, "high": low}  # kept at the search floor, lost without damping
    elif bad(high):
        result = {"low": high, "high": math.inf}
    else:
        # Here "bad" (bouncing) is at small B_L: bisect on the inverted predicate.
        lo, hi = low, high
        while hi / lo - 1.0 > rel_tol:
            mid = math.sqrt(lo * hi)
            if bad(mid):
                lo = mid
            else:
                hi = mid
        result = {"low": lo, "high": hi}
    return {
        "amplitude": float(exc["amplitude"]),
        "frequency": float(exc["frequency"]),
        "damping_constant": float(result["high"]),
        "bouncing_damping_constant": float(result["low"]),
        "kept_without_damping": result["high"] == 0.0,
        "upper_limit": float(high),
        "simulations": runs,
    }


# -- per-revolution disturbances over the winding -----------------------------------------


def at_winding_time(core_config: dict, start: float, span: float) -> dict:
    """The config moved to start at winding time ``start`` and run for ``span`` s: the
    time span, analysis window, record windows, excitations and schedule all shifted."""
    cfg = copy.deepcopy(core_config)
    t = cfg["time"]
    shift = start - t["start"]
    t["start"], t["end"] = start, start + span

    def moved(x: float) -> float:
        return x + shift if x < JSON_INF else x

    def clamp(w):
        lo, hi = max(moved(w[0]), t["start"]), min(moved(w[1]), t["end"])
        return [lo, hi] if hi > lo else [t["start"], t["end"]]

    if t.get("analysis_window"):
        t["analysis_window"] = clamp(t["analysis_window"])
    cfg["record"]["windows"] = [clamp(w) for w in cfg["record"].get("windows", [])]
    for e in cfg["excitation"]:
        e["start"] = max(moved(e["start"]), start)
        if "stop" in e:
            e["stop"] = moved(e["stop"])
    for s in cfg["schedule"]:
        s["time"] = moved(s["time"])
    return cfg


def _film_stack_config(
    cfg: dict, speed: float, radius: float, damping_constant: float | None, revolutions: float
) -> tuple[dict, int]:
    index = _sine_index(cfg, None, kinds=("film_stack",))
    cfg = copy.deepcopy(cfg)
    cfg["winding"]["speed"] = float(speed)
    cfg["winding"]["frozen"] = False
    if damping_constant is not None:
        _set_damping(cfg, damping_constant)
    period = 2 * math.pi * radius / speed
    span = max(2.0, revolutions * period)
    t0 = winding_time(cfg, radius, speed)
    return at_winding_time(cfg, t0, span), index


def _height_case(args) -> dict:
    cfg, speed, radius, damping_constant, revolutions, rel_tol = args
    return max_film_stack_height(
        cfg, speed, radius, damping_constant, revolutions=revolutions, rel_tol=rel_tol
    )


def max_film_stack_height(
    scenario: Scenario | Result | dict,
    speed: float,
    radius: float,
    damping_constant: float | None = None,
    *,
    revolutions: float = 6.0,
    rel_tol: float = 0.02,
    max_height: float = 0.05,
) -> dict:
    """Largest film-stack height (one bump per revolution) that keeps contact, at a web
    speed and a wound-roll radius.

    Parameters
    ----------
    scenario : Scenario, Result or core config dict
        A scenario with a ``film_stack`` excitation (``film-stack.toml``); its arc length,
        pressing force and drive are kept.
    speed : float
        Web speed, m/s (the revolution frequency is ``v/(2πR)``).
    radius : float
        Wound-roll radius, m; the run starts at the winding time of this radius.
    damping_constant : float, optional
        Total B_L, N·s/m (default: the scenario's).
    revolutions : float
        Simulated revolutions (at least 2 s).
    rel_tol : float
        Relative width of the final bracket.
    max_height : float
        Give up (``inf``) above this height, m.

    Returns
    -------
    dict
        ``height`` (m, largest without bouncing), ``bouncing_height`` (m), ``speed``,
        ``radius``, ``revolution_frequency`` (Hz), ``damping_constant``, ``simulations``.
    """
    cfg, index = _film_stack_config(_config(scenario), speed, radius, damping_constant, revolutions)

    def is_bad(height: float) -> bool:
        cfg["excitation"][index]["height"] = float(height)
        return bounces(cfg)

    seed = float(cfg["excitation"][index]["height"])
    cfg["excitation"][index]["height"] = 0.0
    out = {"low": 0.0, "high": 0.0, "simulations": 1}
    if not bounces(cfg):
        out = _bisect(is_bad, seed / 1.5, seed * 1.5, rel_tol, max_height)
        out["simulations"] += 1
    return {
        "speed": float(speed),
        "radius": float(radius),
        "revolution_frequency": speed / (2 * math.pi * radius),
        "damping_constant": _damping_constant(cfg),
        "height": out["low"],
        "bouncing_height": out["high"],
        "simulations": out["simulations"],
    }


def film_stack_range(
    scenario: Scenario | Result | dict,
    speeds: Sequence[float],
    radii: Sequence[float],
    damping_constant: float | None = None,
    *,
    revolutions: float = 6.0,
    rel_tol: float = 0.03,
    workers: int | None = 2,
    scheduler: str | None = None,
) -> dict:
    """Largest film-stack height without bouncing versus web speed, at several radii of the
    winding (per-revolution disturbance).

    Returns
    -------
    dict
        ``speed`` (m/s), ``radius`` (m), ``height``: ndarray ``(len(radii), len(speeds))``
        (m), ``bouncing_height`` (same shape), ``revolution_frequency`` (Hz, same shape),
        ``damping_constant`` (N·s/m), ``simulations``.
    """
    cfg = _config(scenario)
    cases = [
        (cfg, float(v), float(r), damping_constant, revolutions, rel_tol)
        for r in radii
        for v in speeds
    ]
    results = _pool_map(_height_case, cases, workers, scheduler)
    shape = (len(radii), len(speeds))

    def grid(key):
        return np.array(
            [math.nan if isinstance(r, Exception) else r[key] for r in results]
        ).reshape(shape)

    return {
        "speed": [float(v) for v in speeds],
        "radius": [float(r) for r in radii],
        "height": grid("height"),
        "bouncing_height": grid("bouncing_height"),
        "revolution_frequency": grid("revolution_frequency"),
        "damping_constant": next(
            (r["damping_constant"] for r in results if isinstance(r, dict)), None
        ),
        "failed": _failed(results),
        "simulations": int(sum(r["simulations"] for r in results if isinstance(r, dict))),
    }
