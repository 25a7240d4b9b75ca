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
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .nodes import NODES, read_nodes, write_nodes
from .result_dir import ResultDirError, check_complete, default_mode, write_folder
from .scenario import from_json_safe, json_safe, json_text
from .signals import SIGNALS

__all__ = [
    "Result",
    "ResultDirError",
    "TIMESERIES",
    "SUMMARY",
    "EVENTS",
    "SIMULATE",
    "RESULT_FILES",
    "default_mode",
]

TIMESERIES = "timeseries.parquet"
SUMMARY = "summary.json"
#: Every bounce event (summary.json lists the first 100): t_start, t_end, min_delta, radius,
#: diameter (s, s, m, m, m).
EVENTS = "events.parquet"
_EVENT_COLUMNS = ("t_start", "t_end", "min_delta", "radius", "diameter")
_LISTED_EVENTS = 100  # summary.MAX_LISTED_EVENTS (result does not import the summary)
#: The command that owns a result folder (contactroll-manifest.json, docs/scenario-format.md).
SIMULATE = "simulate"
#: Files that mark a result written before manifests existed.
LEGACY_MARKERS = (TIMESERIES, SUMMARY)


@dataclass
class Result:
    """Recorded time series and what was found in them.

    Attributes
    ----------
    columns : dict of str to ndarray
        Recorded signals, SI, all of the same length; ``t`` is time in s.
    events : list of dict
        Bounce events ``{"t_start", "t_end", "min_delta"}`` (s, s, m) located by the stepper.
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
    #: Distributed model: the decimated node data (:mod:`contactroll.nodes`), else None.
    nodes: dict[str, np.ndarray] | None = None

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
        """The columns as a :class:`pandas.DataFrame` (one column per signal, ``t`` first, SI).

        ``df.attrs["units"]`` maps each column to its SI unit and ``df.attrs["descriptions"]``
        to what it is (the signal table, :data:`contactroll.signals.SIGNALS`)."""
        import pandas as pd

        names = sorted(self.columns, key=lambda k: (k != "t", k))
        df = pd.DataFrame({k: self.columns[k] for k in names})
        df.attrs["units"] = _units(names)
        df.attrs["descriptions"] = {n: SIGNALS[n].description for n in names if n in SIGNALS}
        return df

    # -- files ----------------------------------------------------------------------------

    def summary_document(self) -> dict[str, Any]:
        """The JSON document of summary.json: the summary plus events, stats and scenario."""
        doc = dict(self.summary)
        doc.setdefault("bounce_events", self.events[:_LISTED_EVENTS])
        doc["stats"] = self.stats
        doc["scenario"] = self.scenario
        return json_safe(doc)

    def save(
        self,
        directory: str | os.PathLike[str],
        extra_writers: Iterable[Callable[[Result, Path], None]] = (),
    ) -> Path:
        """Write the result files (:data:`RESULT_FILES`) into a directory, crash-safe.

        A new directory appears only when complete; an earlier result there is replaced
        file by file (:mod:`contactroll.result_dir`): every file it wrote is replaced or
        removed, anything else in the directory (a user's notes, an analysis subfolder) is
        kept, and an interruption leaves the old or the new complete result.

        Parameters
        ----------
        directory : path
            The result directory. It may exist if it is empty or holds an earlier result.
        extra_writers : iterable of callables, optional
            ``writer(result, tmpdir)`` for files that belong to the same unit (the report,
            recorded as the manifest's ``report`` part).

        Returns
        -------
        Path
            The directory written.

        Raises
        ------
        ResultDirError
            If ``directory`` exists and is not an earlier result, or writing fails.
        """
        return self._write(directory, summary_only=False, extra_writers=extra_writers)

    def update(
        self,
        directory: str | os.PathLike[str],
        *,
        summary: bool = False,
        extra_writers: Iterable[Callable[[Result, Path], None]] = (),
    ) -> Path:
        """Rewrite ``summary.json`` (if ``summary``) and the report of an existing result
        directory, keeping its other files (``contactroll report``).

        Raises
        ------
        ResultDirError
            If the directory is not a result, or writing fails.
        """
        return self._write(
            directory, summary_only=True, extra_writers=extra_writers, summary=summary
        )

    def _write(self, directory, *, summary_only, extra_writers, summary=True) -> Path:
        writers: dict[str, Callable[[Path], None]] = {}
        if summary:
            names = (SUMMARY,) if summary_only else tuple(RESULT_FILES)
            writers["result"] = lambda d: (
                [RESULT_FILES[n](self, d / n) for n in names]
                + (
                    []
                    if summary_only or self.nodes is None
                    else [write_nodes(self.nodes, d / NODES)]
                )
            )
        extra = list(extra_writers)
        if extra:
            writers["report"] = lambda d: [w(self, d) for w in extra]
        return write_folder(
            Path(directory),
            SIMULATE,
            writers,
            replace_parts={"report"} if summary_only else None,
            legacy=LEGACY_MARKERS,
        )

    def _write_summary(self, path: Path) -> None:
        path.write_text(json_text(self.summary_document()), encoding="utf-8")

    def _write_timeseries(self, path: Path) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        names = sorted(self.columns, key=lambda k: (k != "t", k))
        table = pa.Table.from_arrays([_arrow_column(self.columns[k]) for k in names], names=names)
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
        cols = [
            _arrow_column(
                np.array(
                    [e.get(k, math.nan) for e in self.events], dtype=_event_dtype(k, self.events)
                )
            )
            for k in names
        ]
        pq.write_table(pa.Table.from_arrays(cols, names=names), path)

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
        if d.is_dir():
            check_complete(d, {"result"})
        if not (d / TIMESERIES).is_file() or not (d / SUMMARY).is_file():
            raise ResultDirError(f"{d}: not a contactroll result (needs {TIMESERIES}, {SUMMARY})")
        try:
            # ParquetFile, not read_table: the same table without importing pyarrow.dataset
            table = pq.ParquetFile(d / TIMESERIES).read()
            with open(d / SUMMARY, encoding="utf-8") as fh:
                doc = from_json_safe(json.load(fh))
        except (OSError, ValueError) as exc:
            raise ResultDirError(f"{d}: cannot be read ({exc})") from None
        columns = {name: _numpy_column(table.column(name)) for name in table.column_names}
        stats = doc.pop("stats", {})
        scenario = doc.pop("scenario", {})
        events = doc.get("bounce_events", [])
        if (d / EVENTS).is_file():  # every event; an older result has only the summary's list
            try:
                ev = pq.ParquetFile(d / EVENTS).read().to_pydict()
            except (OSError, ValueError) as exc:
                raise ResultDirError(f"{d / EVENTS}: cannot be read ({exc})") from None
            events = [dict(zip(ev, row, strict=True)) for row in zip(*ev.values(), strict=True)]
        nodes = read_nodes(d / NODES) if (d / NODES).is_file() else None
        return cls(
            columns=columns, events=events, stats=stats, scenario=scenario, summary=doc, nodes=nodes
        )


#: The files of a result and the function writing each one: the one list to extend when a
#: result gains a file (save, update and the manifest take their names from here).
RESULT_FILES: dict[str, Callable[[Result, Path], None]] = {
    TIMESERIES: Result._write_timeseries,
    EVENTS: Result._write_events,
    SUMMARY: Result._write_summary,
}


def _event_dtype(key: str, events: list[dict[str, Any]]) -> type:
    """Type of an event column: bool if every event has a bool there, else float64."""
    if events and all(isinstance(e.get(key), bool) for e in events):
        return bool
    return float


def _arrow_column(values: Any):
    """A column as an Arrow array. Float64 columns (every column the core records) are wrapped
    without a copy: ``pa.array``/``pa.table`` probe the input for pandas, and that probe
    imports pandas, 0.2 s of every ``simulate``."""
    import pyarrow as pa

    x = np.ascontiguousarray(values)
    if x.ndim == 1 and x.dtype == np.float64:
        return pa.Array.from_buffers(pa.float64(), len(x), [None, pa.py_buffer(x)])
    if x.ndim == 1 and x.dtype == np.bool_:  # Arrow packs booleans into bits, LSB first
        bits = np.packbits(x, bitorder="little")
        return pa.Array.from_buffers(pa.bool_(), len(x), [None, pa.py_buffer(bits)])
    return pa.array(x)


def _numpy_column(column: Any) -> np.ndarray:
    """A float64 Arrow column without nulls as a numpy array, from its buffers: pyarrow's
    ``to_numpy`` imports pandas (0.2 s of every ``contactroll report``)."""
    import pyarrow as pa

    if column.type == pa.float64() and column.null_count == 0:
        parts = [
            np.frombuffer(c.buffers()[1], dtype=np.float64)[c.offset : c.offset + len(c)]
            for c in column.chunks
        ]
        return np.concatenate(parts) if parts else np.empty(0)  # a writable copy, as before
    return column.to_numpy()


def _units(names: Iterable[str]) -> dict[str, str]:
    """SI unit of each recorded column (the signal table), for the parquet metadata."""
    return {n: SIGNALS[n].unit for n in names if n in SIGNALS}
