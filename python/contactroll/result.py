"""The result of a simulation: recorded columns, bounce events, statistics, summary.

A :class:`Result` is plain data: NumPy arrays keyed by column name (``t``, ``x_cw``, ``delta``,
... in SI, docs/scenario-format.md), the bounce events located by the stepper, the core's
statistics, the scenario echoed in SI and the summary of DESIGN.md §4. ``save`` writes a result
directory atomically; ``load`` reads one back.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .scenario import from_json_safe, json_safe

__all__ = ["Result", "ResultDirError", "TIMESERIES", "SUMMARY", "EVENTS", "atomic_directory"]

TIMESERIES = "timeseries.parquet"
SUMMARY = "summary.json"
#: Every bounce event (summary.json lists the first 100): t_start, t_end, min_delta, radius,
#: diameter (s, s, m, m, m).
EVENTS = "events.parquet"
_EVENT_COLUMNS = ("t_start", "t_end", "min_delta", "radius", "diameter")
_LISTED_EVENTS = 100  # summary.MAX_LISTED_EVENTS (result does not import the summary)
# Files that mark a directory as a contactroll result (so it may be replaced by a new one).
_RESULT_MARKERS = (TIMESERIES, SUMMARY)


class ResultDirError(OSError):
    """A result directory that cannot be written or read."""


@dataclass
class Result:
    """Recorded time series and what was found in them.

    Attributes
    ----------
    columns : dict of str to ndarray
        Recorded signals, SI, all of the same length; ``t`` is time in s.
    events : list of dict
        Bounce events ``{"t_start", "t_end", "min_delta"}`` (s, s, m) located by the stepper;
        :func:`contactroll.simulate` keeps those after first touch and adds ``radius`` and
        ``diameter`` (m) at lift-off. All of them are written to ``events.parquet``.
    stats : dict
        The core's statistics (``delta_min``, ``delta_max``, ``first_touch``, ``n_samples``,
        ``force_limited_time``, ``wall_time_s``).
    scenario : dict
        The scenario echoed in SI (the core config, ``inf`` as float inf).
    summary : dict
        The keys of summary.json (see :func:`contactroll.summary.build_summary`); empty until
        built.
    """

    columns: dict[str, np.ndarray]
    events: list[dict[str, float]] = field(default_factory=list)
    stats: dict[str, Any] = field(default_factory=dict)
    scenario: dict[str, Any] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.columns = {k: np.asarray(v) for k, v in self.columns.items()}
        lengths = {k: v.shape[0] for k, v in self.columns.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"columns of unequal length: {lengths}")

    @property
    def t(self) -> np.ndarray:
        """Recorded times, s."""
        return self.columns["t"]

    def __len__(self) -> int:
        return len(self.columns["t"]) if "t" in self.columns else 0

    def to_pandas(self):
        """The columns as a :class:`pandas.DataFrame` (one column per signal, ``t`` first)."""
        import pandas as pd

        names = sorted(self.columns, key=lambda k: (k != "t", k))
        return pd.DataFrame({k: self.columns[k] for k in names})

    # -- files ----------------------------------------------------------------------------

    def summary_document(self) -> dict[str, Any]:
        """The JSON document of summary.json: the summary plus events, stats and scenario."""
        doc = dict(self.summary)
        doc.setdefault("bounce_events", self.events[:_LISTED_EVENTS])
        doc["stats"] = self.stats
        doc["scenario"] = self.scenario
        return json_safe(_plain(doc))

    def save(
        self,
        directory: str | os.PathLike[str],
        extra_writers: Iterable[Callable[[Result, Path], None]] = (),
    ) -> Path:
        """Write ``timeseries.parquet`` and ``summary.json`` into a directory, atomically.

        Everything is written into a temporary sibling directory which is renamed to
        ``directory`` only when complete; a failure leaves no half-written directory (and an
        earlier result at that place untouched).

        Parameters
        ----------
        directory : path
            The result directory. It may exist if it is empty or holds an earlier result,
            which is replaced.
        extra_writers : iterable of callables, optional
            ``writer(result, tmpdir)`` called before the rename, for files that belong to the
            same atomic unit (the report).

        Returns
        -------
        Path
            The directory written.

        Raises
        ------
        ResultDirError
            If ``directory`` exists and is not an earlier result, or writing fails.
        """
        target = Path(directory)

        def write(tmp: Path) -> None:
            self._write_timeseries(tmp / TIMESERIES)
            self._write_events(tmp / EVENTS)
            with open(tmp / SUMMARY, "w", encoding="utf-8") as fh:
                json.dump(self.summary_document(), fh, indent=2, allow_nan=False)
                fh.write("\n")
            for writer in extra_writers:
                writer(self, tmp)

        atomic_directory(target, write)
        return target

    def write_summary(self, directory: str | os.PathLike[str]) -> Path:
        """Rewrite ``summary.json`` of an existing result directory (atomically: a temporary
        file renamed over it), e.g. after adding a tuning."""
        path = Path(directory) / SUMMARY
        fd, tmp = tempfile.mkstemp(prefix=f".{SUMMARY}.", dir=path.parent)
        try:
            os.fchmod(fd, default_mode(0o666))
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                json.dump(self.summary_document(), fh, indent=2, allow_nan=False)
                fh.write("\n")
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    def _write_timeseries(self, path: Path) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        names = sorted(self.columns, key=lambda k: (k != "t", k))
        table = pa.table({k: np.ascontiguousarray(self.columns[k]) for k in names})
        meta = {b"contactroll.units": json.dumps(_units(names)).encode()}
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
        # No dictionary encoding: float signals hardly repeat, and trying it makes writing and
        # reading 2.5x slower (720 000 rows x 20: 0.86 -> 0.34 s each way).
        pq.write_table(table, path, use_dictionary=False)

    def _write_events(self, path: Path) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        # The documented columns first (NaN where an event lacks one), then any other key.
        names = list(_EVENT_COLUMNS)
        names += sorted({k for e in self.events for k in e} - set(names))
        cols = {
            k: pa.array([e.get(k, math.nan) for e in self.events], type=_event_type(k, self.events))
            for k in names
        }
        pq.write_table(pa.table(cols), path)

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> Result:
        """Read a result directory written by :meth:`save`.

        Raises
        ------
        ResultDirError
            If the directory or one of its files is missing or unreadable.
        """
        import pyarrow.parquet as pq

        d = Path(directory)
        if not (d / TIMESERIES).is_file() or not (d / SUMMARY).is_file():
            raise ResultDirError(f"{d}: not a contactroll result (needs {TIMESERIES}, {SUMMARY})")
        try:
            # ParquetFile, not read_table: the same table without importing pyarrow.dataset
            table = pq.ParquetFile(d / TIMESERIES).read()
            with open(d / SUMMARY, encoding="utf-8") as fh:
                doc = from_json_safe(json.load(fh))
        except (OSError, ValueError) as exc:
            raise ResultDirError(f"{d}: cannot be read ({exc})") from None
        columns = {name: table.column(name).to_numpy() for name in table.column_names}
        stats = doc.pop("stats", {})
        scenario = doc.pop("scenario", {})
        events = doc.get("bounce_events", [])
        if (d / EVENTS).is_file():  # every event; an older result has only the summary's list
            try:
                ev = pq.ParquetFile(d / EVENTS).read().to_pydict()
            except (OSError, ValueError) as exc:
                raise ResultDirError(f"{d / EVENTS}: cannot be read ({exc})") from None
            events = [dict(zip(ev, row, strict=True)) for row in zip(*ev.values(), strict=True)]
        return cls(columns=columns, events=events, stats=stats, scenario=scenario, summary=doc)


def _event_type(key: str, events: list[dict[str, Any]]):
    """Arrow type of an event column: bool if every event has a bool there, else float64."""
    import pyarrow as pa

    if events and all(isinstance(e.get(key), bool) for e in events):
        return pa.bool_()
    return pa.float64()


def default_mode(base: int) -> int:
    """``base`` (0o777 for directories, 0o666 for files) less the process umask: the mode a
    plain ``mkdir``/``open`` would give, which mkdtemp/mkstemp (0o700/0o600) do not."""
    umask = os.umask(0)
    os.umask(umask)
    return base & ~umask


def atomic_directory(target: Path, write: Callable[[Path], None]) -> None:
    """Create ``target`` by filling a temporary sibling with ``write(tmp)`` and renaming it.

    An existing ``target`` that is empty or an earlier result is replaced only after the new
    one is complete; anything else there is refused.

    Raises
    ------
    ResultDirError
        If ``target`` holds something other than a result, or the rename fails. Exceptions of
        ``write`` propagate after the temporary directory is removed.
    """
    target = Path(target)
    if target.exists():
        if not target.is_dir():
            raise ResultDirError(f"{target}: exists and is not a directory")
        entries = list(target.iterdir())
        if entries and not any((target / m).exists() for m in _RESULT_MARKERS):
            raise ResultDirError(
                f"{target}: exists and is not a contactroll result; refusing to replace it"
            )
    parent = target.parent if str(target.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ResultDirError(f"{parent}: cannot be created ({exc})") from None
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=parent))
    try:
        os.chmod(tmp, default_mode(0o777))
        write(tmp)
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=parent))
            os.replace(target, old / "prev")
            try:
                os.replace(tmp, target)
            except OSError:
                os.replace(old / "prev", target)  # put the earlier result back
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


_COLUMN_UNITS = {
    "t": "s",
    "radius": "m",
    "delta": "m",
    "u_surface": "m",
    "limited": "1",
}


def _units(names: Iterable[str]) -> dict[str, str]:
    out = {}
    for n in names:
        if n in _COLUMN_UNITS:
            out[n] = _COLUMN_UNITS[n]
        elif n.startswith("x_"):
            out[n] = "m"
        elif n.startswith("v_") or n in ("speed_act", "diff_speed"):
            out[n] = "m/s"
        elif n.startswith("f_"):
            out[n] = "N"
    return out


def _plain(x: Any) -> Any:
    """NumPy scalars and arrays to plain Python for JSON."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return None if np.isnan(x) else float(x)  # JSON has no NaN
    return x
