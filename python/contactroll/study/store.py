"""The study folder: ``study.json`` (the study echoed in SI, versions, timing),
``cases/chunk-NNNNNN-XXXXXXXX.json`` (the rows of one finished chunk of cases, written
atomically as it finishes; NNNNNN its first case),
``cases/case-NNNNNN/`` (its result folder, with ``keep = "results"``) and ``study.parquet``
(a row per case). A rerun of the same study into the same folder skips the cases already
there; another study is refused."""

from __future__ import annotations

import json
import math
import os
import tempfile
import uuid
from pathlib import Path
from typing import Any

from .cases import case_id
from .spec import Study, StudyError

__all__ = [
    "StudyFolder",
    "STUDY_JSON",
    "TABLE",
    "CASES",
    "KIND",
    "is_study_folder",
    "write_atomic",
]

STUDY_JSON = "study.json"
TABLE = "study.parquet"
CASES = "cases"
#: ``study.json``'s ``kind``: how ``contactroll report`` tells a study folder.
KIND = "contactroll-study"
#: Statuses of a finished case (a rerun skips them); a ``lost`` case (its worker died and the
#: pool gave up) is run again.
FINISHED = ("ok", "failed")


def is_study_folder(folder: str | os.PathLike[str]) -> bool:
    """Whether ``folder`` holds a study's output."""
    path = Path(folder) / STUDY_JSON
    try:
        return json.loads(path.read_text(encoding="utf-8")).get("kind") == KIND
    except (OSError, ValueError, AttributeError):
        return False


def write_atomic(path: Path, data: str | bytes, durable: bool = True) -> None:
    """``data`` (text as UTF-8) into ``path``: a complete old or new file at every instant.

    ``durable=False`` skips the fsync: still atomic against a killed process (the rename is),
    but a power cut may lose the file; the chunk files of a study take that (the cases of a
    lost or unreadable chunk file run again), since an fsync costs more than a 4 s case's
    run."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode("utf-8") if isinstance(data, str) else data)
            if durable:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _json_value(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if hasattr(x, "item"):  # numpy scalars
        return _json_value(x.item())
    return x


def _canonical(x: Any) -> str:
    return json.dumps(x, sort_keys=True, default=str, allow_nan=True)


class StudyFolder:
    """The output folder of one study (see the module doc)."""

    def __init__(self, folder: Path, study: Study) -> None:
        self.folder = Path(folder)
        self.study = study
        self.cases_dir = self.folder / CASES

    @classmethod
    def check(cls, folder: str | os.PathLike[str], study: Study) -> StudyFolder:
        """The folder for ``study``, checked before anything is written: missing, empty, or
        holding the same study (resumed).

        Raises
        ------
        StudyError
            If the folder holds something else or another study.
        """
        folder = Path(folder)
        if folder.exists() and not folder.is_dir():
            raise StudyError("--out", f"{folder} is a file, not a folder")
        if folder.is_dir() and any(folder.iterdir()):
            if not is_study_folder(folder):
                raise StudyError(
                    "--out", f"{folder} is not empty and holds no study (give a new folder)"
                )
            echo = json.loads((folder / STUDY_JSON).read_text(encoding="utf-8"))["study"]
            if _canonical(echo) != _canonical(json.loads(_canonical(study.echo()))):
                raise StudyError(
                    "--out",
                    f"{folder} holds another study ({echo.get('name')}): give a new folder, "
                    "or the same study file to resume it",
                )
        return cls(folder, study)

    def finished(self) -> dict[int, dict[str, Any]]:
        """The rows of the cases already finished, by case index."""
        return {i: r for i, r in self._rows().items() if r.get("status") in FINISHED}

    def _rows(self) -> dict[int, dict[str, Any]]:
        """Every case's row in the chunk files, by case index; a finished row wins over a
        ``lost`` one of the same case (run again later)."""
        rows: dict[int, dict[str, Any]] = {}
        if not self.cases_dir.is_dir():
            return rows
        for path in sorted(self.cases_dir.glob("chunk-*.json")):
            try:
                chunk = json.loads(path.read_text(encoding="utf-8"))
                for row in chunk:
                    i = int(row["index"])
                    if i not in rows or row.get("status") in FINISHED:
                        rows[i] = row
            except (OSError, ValueError, TypeError, KeyError):
                continue  # not ours or unreadable: its cases run again
        return rows

    def write_study_json(self, extra: dict[str, Any]) -> None:
        """``study.json``: the study echoed, versions and ``extra`` (timing, counts)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        data = {"kind": KIND, "study": self.study.echo(), "versions": _versions(), **extra}
        write_atomic(self.folder / STUDY_JSON, _canonical(json.loads(_canonical(data))))

    def write_chunk(self, rows: list[dict[str, Any]], cases: list[dict[str, Any]]) -> None:
        """The rows of one finished chunk (``cases[index]`` their parameters): each kept
        result folder first, then all the rows in one file, atomically (a killed runner
        leaves the whole chunk or none of it; a rerun runs the missing cases)."""
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        data = []
        for row in rows:
            result = row.pop("result", None)
            name = case_id(int(row["index"]))
            if result is not None:
                result.save(self.cases_dir / name)
            case = {"index": int(row["index"]), "case": name, **cases[int(row["index"])], **row}
            data.append({k: _json_value(v) for k, v in case.items()})
        first = min(int(r["index"]) for r in rows)
        path = self.cases_dir / f"chunk-{first:06d}-{uuid.uuid4().hex[:8]}.json"
        write_atomic(path, json.dumps(data, allow_nan=False), durable=False)

    def write_table(self, columns: list[str]) -> Path:
        """``study.parquet`` from the case files: a row per case (case order), parameters,
        status, error, wall time and metrics (NaN where a case failed)."""
        import pandas as pd

        rows = sorted(self._all_rows(), key=lambda r: r["index"])
        table = pd.DataFrame(rows, columns=columns)
        for c in table.columns:
            if table[c].dtype == object and c not in ("case", "status", "error"):
                table[c] = _numeric_or_as_is(table[c])
        fd, tmp = tempfile.mkstemp(prefix=f".{TABLE}.", dir=self.folder)
        os.close(fd)
        try:
            table.to_parquet(tmp, index=False)
            os.replace(tmp, self.folder / TABLE)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return self.folder / TABLE

    def _all_rows(self) -> list[dict[str, Any]]:
        return [
            {k: (math.nan if v is None else v) for k, v in row.items()}
            for row in self._rows().values()
        ]


def _numeric_or_as_is(col):
    import pandas as pd

    present = col.dropna()
    if len(present) and all(isinstance(v, bool) for v in present):
        return col.astype("boolean")  # bouncing: True/False, <NA> where a case failed
    converted = col.replace({"inf": math.inf, "-inf": -math.inf})
    try:
        return pd.to_numeric(converted)
    except (ValueError, TypeError):
        return col


def _versions() -> dict[str, str]:
    import platform

    from .. import _core

    out = {"python": platform.python_version(), "core": _core.__version__}
    for name in ("contactroll", "numpy", "pandas", "dask", "distributed"):
        try:
            from importlib.metadata import version

            out[name] = version(name)
        except Exception:  # noqa: BLE001 - a missing distribution is just not listed
            pass
    return out
