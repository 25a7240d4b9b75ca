"""Run a study: its cases in chunks on the pool (local processes or Dask), each finished
chunk written to the study folder as it arrives (one file), the table and ``study.json`` at the end.
Rerunning the same study into the same folder runs only the cases not finished yet."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

from .case import FAILED, run_chunk
from .cases import case_threads, study_cases
from .metrics import metric_columns
from .patch import plan_cases
from .pool import LostTask, Pool, workers_for
from .progress import Progress
from .spec import Study
from .store import StudyFolder

__all__ = ["run_study", "chunk_size"]


def chunk_size(pending: int, workers: int) -> int:
    """Cases per task: a few tasks per worker to balance the load, at most 16 cases (a
    killed run loses at most a chunk per worker)."""
    return max(1, min(16, math.ceil(pending / (4 * max(workers, 1)))))


def run_study(
    study: Study,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    progress: bool = True,
    patch: bool = True,
) -> dict[str, Any]:
    """Run (or resume) ``study`` into the folder ``out``.

    Parameters
    ----------
    study : Study
        From :func:`~contactroll.study.load_study`.
    out : path
        The study folder (``study.parquet``, ``study.json``, ``cases/``).
    workers : int, optional
        Local processes (default: all cores, or as many as leave each case the threads its
        ``time.threads`` splits it over); ignored with ``scheduler``.
    scheduler : str, optional
        A Dask scheduler's address: the cases run on its workers.
    chunk : int, optional
        Cases per task (default :func:`chunk_size`).
    progress : bool
        Show the progress line on stderr.
    patch : bool
        Build the cases by patching the base config where that gives exactly the compiled
        scenario (:mod:`.patch`); ``False``: every case's scenario validated and compiled
        (the same table, slower; for comparison).

    Returns
    -------
    dict
        ``cases``, ``ok``, ``failed``, ``lost``, ``skipped`` (finished before), ``table``
        (path), ``wall_time_s``, ``where``.

    Raises
    ------
    StudyError
        If ``out`` holds something else than this study (checked before writing).
    """
    started = time.perf_counter()
    folder = StudyFolder.check(out, study)
    cases = study_cases(study)
    finished = folder.finished()
    pending = [(i, c) for i, c in enumerate(cases) if i not in finished]
    if workers is None and scheduler is None:
        workers = workers_for(case_threads(study))
    counts = {"ok": 0, "failed": 0, "lost": 0}
    where = "nothing to run"
    with Pool(workers, scheduler) as pool:  # a scheduler that does not answer: nothing written
        folder.write_study_json({"status": "running", "cases": len(cases)})
        bar = Progress(len(cases), already=len(finished)) if progress else None
        size = chunk or chunk_size(len(pending), pool.workers)
        chunks = [pending[k : k + size] for k in range(0, len(pending), size)]
        keep = study.keep == "results"
        plan = plan_cases(study.scenario, study.parameters if patch else (), study.metrics, keep)
        tasks = [(study.scenario, plan, c, study.metrics, keep) for c in chunks]
        where = pool.where
        try:
            for i, rows in pool.as_completed(run_chunk, tasks):
                if isinstance(rows, Exception):
                    status = "lost" if isinstance(rows, LostTask) else FAILED
                    error = " ".join(f"{type(rows).__name__}: {rows}".split())
                    rows = [
                        {"index": j, "status": status, "error": error, "wall_time_s": math.nan}
                        for j, _ in chunks[i]
                    ]
                folder.write_chunk(rows, cases)
                for row in rows:
                    counts[row["status"]] += 1
                    if bar:
                        bar.case(row["status"])
        finally:
            if bar:
                bar.close()
    names = [p.name for p in study.parameters]
    columns = ["index", "case", *names, "status", "error", "wall_time_s"]
    table = folder.write_table(columns + metric_columns(study.metrics))
    wall = time.perf_counter() - started
    all_rows = folder.finished()
    summary = {
        "cases": len(cases),
        "ok": sum(r["status"] == "ok" for r in all_rows.values()),
        "failed": sum(r["status"] == "failed" for r in all_rows.values()),
        "lost": len(cases) - len(all_rows),
        "skipped": len(finished),
        "run_now": counts["ok"] + counts["failed"],
        "table": str(table),
        "wall_time_s": wall,
        "where": where,
    }
    folder.write_study_json(
        {"status": "complete" if summary["lost"] == 0 else "incomplete", **summary}
    )
    return summary
