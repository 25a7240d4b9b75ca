"""One chunk of a study's cases, run where the pool puts it (a local process, a Dask
worker): each case's core config is the base config with its values patched in, or, for a
field the plan does not patch, its scenario validated and compiled the full way
(:mod:`.patch`); all the chunk's cases run in one call into the core
(``_core.run_measured``, GIL released, each config checked in full there), which hands back
only what the metrics read. A case that fails gives a row with its error; the others go on."""

from __future__ import annotations

import json
import time
from typing import Any

from ..scenario import Scenario
from .patch import CasePlan

__all__ = ["run_chunk", "OK", "FAILED"]

#: A case's status in the table.
OK, FAILED = "ok", "failed"


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def run_chunk(
    base: Scenario,
    plan: CasePlan,
    chunk: list[tuple[int, dict[str, Any]]],
    metrics: tuple[str, ...],
    keep_results: bool = False,
) -> list[dict[str, Any]]:
    """Run the cases ``(index, {dotted name: SI value})`` of a chunk.

    Returns
    -------
    list of dict
        Per case, in order: ``index``, ``status`` (``ok`` or ``failed``), ``error`` (one
        line, empty if ok), ``wall_time_s`` (this case's building, run and metrics), the
        metrics' columns; with ``keep_results`` also ``result`` (the
        :class:`~contactroll.result.Result`, for the runner to write).
    """
    from .. import _core
    from ..simulate import compile_scenario, result_of, run_error
    from .metrics import CaseRun, core_request, measure

    peaks, reads = core_request(metrics)
    if keep_results:
        reads = list(_core.Simulator.columns())
    margins = "margins" in metrics
    rows: list[dict[str, Any]] = []
    built: list[tuple[dict[str, Any], dict[str, Any], Scenario | None]] = []
    configs: list[str] = []
    for index, changes in chunk:
        started = time.perf_counter()
        row: dict[str, Any] = {"index": index, "status": OK, "error": ""}
        rows.append(row)
        try:
            if plan.patches(changes):
                config, echo = plan.case(changes)
                scenario = None
            else:
                scenario = base.with_changes(changes)
                config, echo = scenario.to_core_config(), scenario.to_si_dict()
            configs.append(json.dumps(config, allow_nan=False))
            built.append((row, echo, scenario))
        except Exception as exc:  # noqa: BLE001 - an invalid case is recorded, not fatal
            row.update(status=FAILED, error=_one_line(exc))
        row["wall_time_s"] = time.perf_counter() - started
    outs = _core.run_measured(configs, peaks, reads, nodes=keep_results)
    for (row, echo, scenario), out in zip(built, outs, strict=True):
        started = time.perf_counter()
        try:
            if isinstance(out, Exception):
                raise run_error(out)
            # The lumped margins linearise the compiled simulator; the distributed ones build
            # their own linearisation from the scenario (``distributed_damping_loop``).
            needs_sim = keep_results or (margins and scenario.model != "distributed")
            sim = compile_scenario(scenario) if needs_sim else None
            row.update(measure(CaseRun(echo, out, scenario, sim), metrics))
            if keep_results:
                row["result"] = result_of(scenario, sim, out)
        except Exception as exc:  # noqa: BLE001 - as above
            row.update(status=FAILED, error=_one_line(exc))
        core = 0.0 if isinstance(out, Exception) else float(out["stats"]["wall_time_s"])
        row["wall_time_s"] += core + time.perf_counter() - started
    return rows
