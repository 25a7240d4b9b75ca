"""Where many independent tasks run: local processes (all cores by default) or a Dask
cluster (``scheduler``, e.g. ``tcp://10.0.0.5:8786``; a ``LocalCluster``'s address in the
tests goes the same way). Studies, the operating range and tuning all run through here, so
``--scheduler`` speeds each of them up.

Inside a process that may not start others (a pool's or a Dask worker, which are daemonic)
the tasks run one after the other in that process instead of failing.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

__all__ = ["Pool", "LostTask", "default_workers", "workers_for"]


class LostTask(RuntimeError):
    """A task whose worker died and that the pool could not finish (a local worker process
    killed); a rerun of a study runs it again."""


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def workers_for(threads_per_task: int, available: int | None = None) -> int:
    """Local workers whose tasks each run ``threads_per_task`` threads (a scenario's
    ``time.threads``; 0: all cores) within the ``available`` cores (default: all of them),
    so that a study of split runs does not start more threads than there are cores."""
    cores = default_workers() if available is None else max(1, available)
    per_task = cores if threads_per_task <= 0 else threads_per_task
    return max(1, cores // per_task)


def _in_worker() -> bool:
    """Whether this process is a pool's or a Dask worker (it may not start processes)."""
    if multiprocessing.current_process().daemon:
        return True
    try:
        from distributed import get_worker

        get_worker()
        return True
    except (ImportError, ValueError):
        return False


class Pool:
    """Run ``fn(*task)`` for many tasks.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (default: all cores; 1 runs the tasks in this process).
        Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask scheduler; the tasks go to its workers (a task whose worker dies
        is rerun on another, as Dask does).
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        if workers is not None and workers < 1:
            raise ValueError(f"workers: {workers} must be ≥ 1")
        self.scheduler = scheduler
        self.workers = default_workers() if workers is None else int(workers)
        self._client = None
        self._executor = None

    def __enter__(self) -> Pool:
        if self.scheduler is not None:
            from distributed import Client

            try:
                self._client = Client(self.scheduler, timeout="5s")
            except OSError as exc:
                raise ValueError(
                    f"--scheduler: no Dask scheduler answers at {self.scheduler} ({exc})"
                ) from None
        elif self.workers > 1 and not _in_worker():
            from concurrent.futures import ProcessPoolExecutor

            self._executor = ProcessPoolExecutor(max_workers=self.workers)
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._client is not None:
            self._client.close()
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)

    @property
    def where(self) -> str:
        """Where the tasks run, in words (for the progress line and study.json)."""
        if self._client is not None:
            n = len(self._client.scheduler_info().get("workers", {}))
            return f"Dask scheduler {self.scheduler} ({n} workers)"
        if self._executor is not None:
            return f"{self.workers} local processes"
        return "this process"

    def as_completed(
        self, fn: Callable[..., Any], tasks: Sequence[tuple]
    ) -> Iterator[tuple[int, Any]]:
        """``(i, fn(*tasks[i]))`` as the tasks finish; a task that raised gives its
        exception (a lost one :class:`LostTask`) in place of the result."""
        if self._client is not None:
            yield from self._dask(fn, tasks)
        elif self._executor is not None:
            yield from self._local(fn, tasks)
        else:
            for i, task in enumerate(tasks):
                try:
                    yield i, fn(*task)
                except Exception as exc:  # noqa: BLE001 - one task must not lose the others
                    yield i, exc

    def map(self, fn: Callable[..., Any], tasks: Sequence[tuple]) -> list[Any]:
        """Every task's result in task order (exceptions in place)."""
        out: list[Any] = [None] * len(tasks)
        for i, r in self.as_completed(fn, tasks):
            out[i] = r
        return out

    def _local(self, fn, tasks) -> Iterator[tuple[int, Any]]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        futures = {self._executor.submit(fn, *t): i for i, t in enumerate(tasks)}
        try:
            for f in as_completed(futures):
                try:
                    yield futures[f], f.result()
                except BrokenProcessPool as exc:
                    yield futures[f], LostTask(f"a worker process died ({exc})")
                except Exception as exc:  # noqa: BLE001 - as above
                    yield futures[f], exc
        finally:
            for f in futures:
                f.cancel()

    def _dask(self, fn, tasks) -> Iterator[tuple[int, Any]]:
        import uuid

        from distributed import as_completed

        batch = uuid.uuid4().hex[:12]
        futures = {
            self._client.submit(fn, *t, pure=False, key=f"{fn.__name__}-{batch}-{i}"): i
            for i, t in enumerate(tasks)
        }
        try:
            for f in as_completed(futures):
                i = futures[f]
                try:
                    yield i, f.result()
                except Exception as exc:  # noqa: BLE001 - as above (KilledWorker too)
                    if type(exc).__name__ == "KilledWorker":
                        exc = LostTask(f"Dask lost the task with its workers ({exc})")
                    yield i, exc
        finally:
            self._client.cancel(list(futures))
