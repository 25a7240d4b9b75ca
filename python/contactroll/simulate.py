"""Run a scenario on the native core and collect a :class:`~contactroll.result.Result`.

Python owns no hot loop: the whole run is one call into ``contactroll._core``. This module
turns the scenario into the core config, maps the core's errors onto contactroll's, and builds
the summary (which needs the compiled model for the eigenvalues).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

# numpy, the scenario (pydantic), the result and the summary are imported where used: the
# package imports this module, and `contactroll --help` must not wait for them.
if TYPE_CHECKING:
    import numpy as np

    from .result import Result
    from .scenario import Scenario

__all__ = ["simulate", "SimulationError", "compile_scenario", "result_of", "run_error"]


class SimulationError(RuntimeError):
    """The core could not finish a run (a non-finite state, say); ``str()`` is one line."""


def _core():
    try:
        from . import _core
    except ImportError as exc:  # pragma: no cover - depends on the build
        raise SimulationError(
            "the native core contactroll._core is not built "
            f"(run `maturin develop --release`): {exc}"
        ) from None
    return _core


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def damping_loop_summary(
    scenario: Scenario, t: float, linearised: Callable[[float, bool], np.ndarray]
) -> dict[str, Any]:
    """Stability of the sampled damping loop at winding time ``t``: the critical damping
    constant and the gain and phase margins at the scenario's B_L there (see
    :mod:`contactroll.analysis.stability`). A failure is reported, not raised: the run stays."""
    import numpy as np

    from .analysis.stability import (
        critical_damping_constant,
        margins,
        sampled_loop,
        spectral_radius,
    )
    from .analysis.transfer import damping_constant_at

    try:
        cfg = scenario.to_core_config()
        loop = sampled_loop(cfg, t, np.asarray(linearised(t, False)))
        b = damping_constant_at(cfg, t)
        m = margins(loop, b if b > 0 else 1.0)
        # The loop gain is proportional to B_L, so the gain margin gives the critical B_L
        # (stability.margins). Two eigenvalue checks confirm it is the stability boundary;
        # else (several crossings, say) it is bisected as before, ~200 eigenvalue problems.
        crit = (b if b > 0 else 1.0) * 10 ** (m["gain_margin_db"] / 20)
        if not (
            np.isfinite(crit)
            and spectral_radius(loop, crit * (1 - 1e-6))
            < 1.0
            <= spectral_radius(loop, crit * (1 + 1e-6))
        ):
            crit = critical_damping_constant(loop)
        out: dict[str, Any] = {
            "time": t,
            "damping_constant": b,
            "critical_damping_constant": crit,
        }
        if b > 0:
            out["gain_margin_db"] = m["gain_margin_db"]
            out["phase_margin_deg"] = m["phase_margin_deg"]
        return out
    except Exception as exc:  # noqa: BLE001 - keep the run; say why the margins are missing
        return {"error": _one_line(f"{type(exc).__name__}: {exc}")}


def distributed_damping_loop(scenario: Scenario, t: float) -> dict[str, Any]:
    """:func:`damping_loop_summary` of a distributed run (in-phase loop, and the rocking
    loop's margins beside); a failure is reported, not raised."""
    from .analysis.distributed_loop import damping_loop_summary as of_distributed

    try:
        return of_distributed(scenario, t)
    except Exception as exc:  # noqa: BLE001 - keep the run; say why the margins are missing
        return {"error": _one_line(f"{type(exc).__name__}: {exc}")}


def tuning_summary(scenario: Scenario, workers: int = 2) -> dict[str, Any]:
    """The recommended damping constant for the scenario's disturbance (gain margin ≥ 6 dB,
    phase margin ≥ 45° over the winding; :func:`contactroll.analysis.tuning.
    recommend_damping_constant`), compact for the summary. A failure (no sine or film-stack
    disturbance, say) is reported, not raised."""
    from .analysis.tuning import recommend_damping_constant

    try:
        rec = recommend_damping_constant(scenario, workers=workers)
    except Exception as exc:  # noqa: BLE001 - the run stands; say why there is no tuning
        return {"error": _one_line(f"{type(exc).__name__}: {exc}")}
    return {
        "recommended_damping_constant": rec["recommended_damping_constant"],
        "bouncing_margin": rec["bouncing_margin"],
        "admissible_limit": rec["admissible_limit"],
        "binding": rec["binding"],
        "binding_diameter": rec["binding_diameter"],
        "reasoning": rec.get("reasoning", ""),
    }


def compile_scenario(scenario: Scenario):
    """Build the native simulator for a scenario (``contactroll._core.Simulator``).

    Raises
    ------
    ScenarioError
        If the core rejects the config (its ``ValueError("field: reason")``).
    """
    from .native import native_simulator
    from .scenario import ScenarioError

    core = _core()  # a clear error when the native core is not built
    try:
        return native_simulator(scenario.to_core_config(), core)
    except ValueError as exc:
        field, sep, reason = _one_line(str(exc)).partition(": ")
        if not sep:
            field, reason = "scenario", field
        raise ScenarioError(field, reason, scenario.source) from None


def simulate(
    scenario: Scenario | str | os.PathLike[str],
    progress: Callable[[float], Any] | None = None,
) -> Result:
    """Simulate a scenario.

    Parameters
    ----------
    scenario : Scenario or path
        A validated scenario, or a scenario file to load.
    progress : callable, optional
        ``progress(fraction)`` called about 100 times during the run.

    Returns
    -------
    Result
        Columns, bounce events, statistics, the scenario in SI and the summary.

    Raises
    ------
    ScenarioError
        If the scenario is invalid (here or in the core's own checks).
    SimulationError
        If the run fails numerically (``contactroll._core.NumericalError``).
    """
    from .scenario import Scenario, load_scenario

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    core = _core()
    sim = compile_scenario(scenario)
    try:
        out = sim.run(progress)
    except (core.NumericalError, ValueError) as exc:
        raise run_error(exc) from None
    return result_of(scenario, sim, out)


def run_error(exc: Exception) -> SimulationError:
    """The core's error of a run (``NumericalError``, ``ValueError``) as one line."""
    if isinstance(exc, _core().NumericalError):
        return SimulationError(f"numerical failure: {_one_line(str(exc))}")
    return SimulationError(f"the core refused to run: {_one_line(str(exc))}")


def result_of(scenario: Scenario, sim: Any, out: dict[str, Any]) -> Result:
    """The :class:`~contactroll.result.Result` of a finished core run ``out`` (what
    ``Simulator.run`` or ``_core.run_many`` gives) of ``sim``, compiled from ``scenario``:
    the summary with its eigenvalues and damping-loop margins."""
    import numpy as np

    from .result import Result
    from .summary import bounce_event_table, build_summary

    columns = {k: np.asarray(v) for k, v in out["columns"].items()}
    stats = dict(out.get("stats", {}))
    echo = scenario.to_si_dict()
    # The bounce events after first touch, with the radius at lift-off (events.parquet).
    events = bounce_event_table(out.get("events", []), stats.get("first_touch"), echo)

    def linearised(t: float, damping: bool) -> np.ndarray:
        return np.asarray(sim.linearised(t, damping))

    if scenario.drive.type != "linear_motor":
        # The linearised plant (modes, damping loop) is the linear motor's; a conventional
        # drive (friction, play, its own states) has none of its own yet.
        summary = build_summary(columns, events, stats, echo, None)
        summary["damping_loop"] = {"error": f"no damping loop: drive.type = {scenario.drive.type}"}
        return Result(columns=columns, events=events, stats=stats, scenario=echo, summary=summary)
    summary = build_summary(columns, events, stats, echo, linearised)
    nodes = out.get("nodes")
    if nodes is None:
        summary["damping_loop"] = damping_loop_summary(scenario, summary["eigen_time"], linearised)
    else:  # the two drives' in-phase and rocking loops (analysis/distributed_jobs.py)
        summary["damping_loop"] = distributed_damping_loop(scenario, summary["eigen_time"])
        nodes = {k: np.asarray(v) for k, v in nodes.items()}
    return Result(
        columns=columns, events=events, stats=stats, scenario=echo, summary=summary, nodes=nodes
    )
