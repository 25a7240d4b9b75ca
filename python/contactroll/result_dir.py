"""The folder a contactroll command writes (``simulate``, ``report``, ``analyse ...``).

Every such folder carries ``contactroll-manifest.json``: the command that owns it and every
file that command wrote there (name, size, part). The rules (docs/scenario-format.md, "Files
contactroll writes"):

- A new folder appears complete: it is filled as a temporary sibling, fsynced and renamed into
  place.
- The same command again replaces only the files of its manifest; everything else in the
  folder (a user's notes, another command's subfolder) stays.
- A folder of another contactroll command: the command writes into the subfolder named after
  itself (``analyse stability RESULT --out RESULT`` writes ``RESULT/stability/``).
- A non-empty folder without a manifest is refused, unless it is the output of an earlier
  contactroll (its marker files, ``legacy``), whose files are then contactroll's by name.
- A file the new set would overwrite that the manifest does not list (the user's) is refused.
- One writer at a time: a second command writing the same folder waits for the first (a lock
  in the temporary directory, keyed by the folder's path), then replaces its files as a rerun.

Replacing is crash-safe. The new files are staged in ``<folder>/.contactroll-staging/`` and
fsynced; the staged manifest, written last, is the commit point. Then each file is moved with
``os.replace`` (each name is always a complete old or new file), the old set's files that the
new one lacks are removed, the manifest is moved and the folder fsynced. A kill before the
commit leaves the old set (the staging is discarded); after it, the next contactroll command
that reads or writes the folder completes the move (:func:`recover`). A reader going through
:func:`check_complete` therefore sees the old or the new complete set, never a mix.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "MANIFEST",
    "ResultDirError",
    "Manifest",
    "read_manifest",
    "place",
    "write_folder",
    "recover",
    "check_complete",
    "default_mode",
]

MANIFEST = "contactroll-manifest.json"
STAGING = ".contactroll-staging"
_FORMAT = 1

#: Test hook: the writer exits (``os._exit``) at the n-th step it reaches, to check that every
#: instant leaves the old or the new complete set (tests/python/test_result_dir.py).
_EXIT_AT_ENV = "CONTACTROLL_TEST_EXIT_AT_STEP"
_steps = 0


class ResultDirError(OSError):
    """A result folder that cannot be written or read."""


@dataclass(frozen=True)
class Manifest:
    """What one command wrote into a folder: ``files`` maps a file name to
    ``{"bytes": size, "part": name}`` (part: ``result``, ``report``, an analysis name)."""

    command: str
    files: dict[str, dict]

    def to_json(self) -> str:
        doc = {"format": _FORMAT, "command": self.command, "files": self.files}
        return json.dumps(doc, indent=2, sort_keys=True) + "\n"


def _step() -> None:
    global _steps
    at = os.environ.get(_EXIT_AT_ENV)
    if at:
        _steps += 1
        if _steps == int(at):
            os._exit(75)


def default_mode(base: int) -> int:
    """``base`` (0o777 for directories, 0o666 for files) less the process umask: the mode a
    plain ``mkdir``/``open`` would give, which mkdtemp/mkstemp (0o700/0o600) do not."""
    umask = os.umask(0)
    os.umask(umask)
    return base & ~umask


def read_manifest(folder: Path) -> Manifest | None:
    """The manifest of a folder, or None if it has none.

    Raises
    ------
    ResultDirError
        If the manifest is unreadable.
    """
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        return Manifest(str(doc["command"]), {str(k): dict(v) for k, v in doc["files"].items()})
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ResultDirError(f"{path}: unreadable manifest ({exc})") from None


def subfolder_name(command: str) -> str:
    """The subfolder a command writes into another command's folder: ``analyse stability``
    → ``stability``."""
    return command.split()[-1]


def _entries(folder: Path) -> list[str]:
    return [n for n in os.listdir(folder) if n != STAGING]


def _legacy_owner(folder: Path, legacy: Mapping[str, Sequence[str]]) -> str | None:
    for command, markers in legacy.items():
        if markers and all((folder / m).is_file() for m in markers):
            return command
    return None


def place(target: Path, command: str, legacy: Mapping[str, Sequence[str]] = {}) -> Path:  # noqa: B006
    """The folder ``command`` writes when asked for ``target`` (checked before computing).

    Parameters
    ----------
    target : Path
        The folder asked for (``--out``).
    command : str
        ``simulate`` or ``analyse <name>``.
    legacy : mapping of str to file names
        Per command, the files that mark its output from before manifests.

    Returns
    -------
    Path
        ``target`` if it does not exist, is empty, or belongs to ``command``; the subfolder
        named after ``command`` if it belongs to another contactroll command.

    Raises
    ------
    ResultDirError
        If ``target`` is a file, or a non-empty folder contactroll did not write.
    """
    target = Path(target)
    if not target.exists():
        return target
    if not target.is_dir():
        raise ResultDirError(f"{target}: exists and is not a directory")
    recover(target)
    manifest = read_manifest(target)
    owner = manifest.command if manifest else _legacy_owner(target, legacy)
    if owner is None:
        if not _entries(target):
            return target
        raise ResultDirError(
            f"{target}: exists, is not empty and is not a contactroll result (no {MANIFEST}); "
            "refusing to write into it: choose another --out"
        )
    if owner == command:
        return target
    return place(target / subfolder_name(command), command, legacy)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _stage(
    staging: Path, command: str, writers: Mapping[str, Callable[[Path], None]]
) -> dict[str, str]:
    """Run the writers into ``staging``; the part of each file written."""
    parts: dict[str, str] = {}
    for part, writer in writers.items():
        before = set(os.listdir(staging))
        writer(staging)
        for name in sorted(set(os.listdir(staging)) - before):
            if not (staging / name).is_file():
                raise ResultDirError(f"{staging / name}: a writer of {command} made a non-file")
            parts[name] = part
    for name in parts:
        _fsync(staging / name)
        _step()
    return parts


def _commit(staging: Path, manifest: Manifest) -> None:
    tmp = staging / f".{MANIFEST}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(manifest.to_json())
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, staging / MANIFEST)
    _fsync(staging)


def write_folder(
    folder: Path,
    command: str,
    writers: Mapping[str, Callable[[Path], None]],
    replace_parts: set[str] | None = None,
    legacy: Sequence[str] = (),
) -> Path:
    """Write ``command``'s files into ``folder`` (as given by :func:`place`), crash-safe.

    Parameters
    ----------
    folder : Path
        The folder; created if missing (its parents too).
    command : str
        The owner recorded in the manifest.
    writers : mapping of part name to ``writer(directory)``
        Each writes its files (plain files) into the directory it is given.
    replace_parts : set of str, optional
        Parts of the old set whose files the new set does not rewrite are removed; files of
        other parts are kept. Default: every part (the new set replaces the old one).
    legacy : sequence of str
        Files that mark ``command``'s output from before manifests (its names are then
        contactroll's; nothing is removed).

    Raises
    ------
    ResultDirError
        If a file to be written exists and is not contactroll's, or the file system fails.
        Exceptions of the writers propagate; the folder is then as before.
    """
    folder = Path(folder)
    parent = folder.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ResultDirError(f"{parent}: cannot be created ({exc})") from None
    with _one_writer(folder):
        if folder.exists():
            return _replace(folder, command, writers, replace_parts, legacy)
        return _create(folder, command, writers)


@contextmanager
def _one_writer(folder: Path) -> Iterator[None]:
    """Hold the folder's writer lock: a second command writing the same folder waits until
    the first has finished, then replaces its files as a rerun would. ``flock`` on a file in
    the user's lock directory (:func:`_lock_path`), not in the folder or beside it (no file of
    contactroll's in a folder it does not own); the OS releases it when the process ends, so
    a killed writer leaves no stale lock."""
    import fcntl

    lock = _lock_path(folder)
    try:
        lock.parent.mkdir(mode=0o700, exist_ok=True)
        fd = os.open(lock, os.O_CREAT | os.O_RDWR, 0o600)
    except OSError as exc:
        raise ResultDirError(f"{lock}: the writer lock cannot be created ({exc})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _lock_path(folder: Path) -> Path:
    """The lock file of a folder: named by the hash of its absolute path, in
    ``<tmp>/contactroll-locks-<uid>/``."""
    import hashlib

    key = hashlib.sha256(os.fsencode(os.path.abspath(folder))).hexdigest()[:32]
    return Path(tempfile.gettempdir()) / f"contactroll-locks-{os.getuid()}" / f"{key}.lock"


def _create(folder: Path, command: str, writers: Mapping[str, Callable[[Path], None]]) -> Path:
    parent = folder.parent
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.tmp-", dir=parent))
    try:
        os.chmod(tmp, default_mode(0o777))
        parts = _stage(tmp, command, writers)
        files = {n: {"bytes": (tmp / n).stat().st_size, "part": p} for n, p in parts.items()}
        _commit(tmp, Manifest(command, files))
        _step()
        os.replace(tmp, folder)
        _fsync(parent)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return folder


def _replace(folder, command, writers, replace_parts, legacy) -> Path:
    recover(folder)
    old = read_manifest(folder)
    earlier = old is None and _entries(folder) != []
    if earlier and not _legacy_owner(folder, {command: legacy}):
        raise ResultDirError(
            f"{folder}: exists, is not empty and is not a contactroll result (no {MANIFEST}); "
            "refusing to write into it: choose another --out"
        )
    if old is not None and old.command != command:
        raise ResultDirError(f"{folder}: holds the output of `{old.command}`, not of {command}")
    old = old or Manifest(command, {})
    staging = folder / STAGING
    try:
        staging.mkdir()
        parts = _stage(staging, command, writers)
        foreign = [n for n in parts if n not in old.files and (folder / n).exists() and not earlier]
        if foreign:
            raise ResultDirError(
                f"{folder / foreign[0]}: exists and was not written by contactroll; refusing to "
                "replace it (move it away or choose another --out)"
            )
        replace = replace_parts
        if replace is None:
            replace = {e["part"] for e in old.files.values()}
        kept = {
            n: e
            for n, e in old.files.items()
            if n not in parts and e["part"] not in replace and (folder / n).exists()
        }
        files = dict(kept)
        for name, part in parts.items():
            files[name] = {"bytes": (staging / name).stat().st_size, "part": part}
        _commit(staging, Manifest(command, files))
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    _step()
    _finish(folder)
    return folder


def _finish(folder: Path) -> None:
    """Move a committed staging into the folder (also after a crash: idempotent)."""
    staging = folder / STAGING
    new = read_manifest(staging)
    old = read_manifest(folder)
    for name in new.files:
        if (staging / name).exists():
            os.replace(staging / name, folder / name)
            _step()
    _fsync(folder)
    for name in set(old.files if old else ()) - set(new.files):
        (folder / name).unlink(missing_ok=True)
        _step()
    os.replace(staging / MANIFEST, folder / MANIFEST)
    _fsync(folder)
    _step()
    shutil.rmtree(staging, ignore_errors=True)


def recover(folder: Path) -> None:
    """Finish or discard an interrupted replacement: a committed staging (its manifest
    written) is moved in, an uncommitted one removed. Nothing to do if there is none."""
    staging = Path(folder) / STAGING
    if not staging.is_dir():
        return
    try:
        if (staging / MANIFEST).is_file():
            _finish(Path(folder))
        else:
            shutil.rmtree(staging)
    except OSError as exc:
        raise ResultDirError(f"{folder}: cannot finish an interrupted write ({exc})") from None


def check_complete(folder: Path, parts: set[str] | None = None) -> Manifest | None:
    """Recover an interrupted write, then check that every file of the manifest (of the given
    ``parts``; default all) is there with its size. Returns the manifest (None for a folder
    without one).

    Raises
    ------
    ResultDirError
        If a file is missing or has another size than written.
    """
    folder = Path(folder)
    recover(folder)
    manifest = read_manifest(folder)
    for name, entry in (manifest.files if manifest else {}).items():
        if parts is not None and entry["part"] not in parts:
            continue
        path = folder / name
        if not path.is_file() or path.stat().st_size != entry["bytes"]:
            raise ResultDirError(
                f"{path}: missing or not as written ({entry['bytes']} bytes expected); the "
                "result is incomplete"
            )
    return manifest
