"""What the commands of :mod:`contactroll.cli` and :mod:`contactroll.cli_analyse` share: the
one-line failure and the output folder, checked before anything is computed."""

from __future__ import annotations

from pathlib import Path

import typer

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "fail",
    "quantity",
    "quantities",
    "out_folder",
    "legacy_markers",
    "replacing_note",
]

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1


def fail(message: str, code: int = EXIT_BAD_INPUT):
    """End the command: ``error: <message>`` on one line of stderr, exit ``code``."""
    typer.echo(f"error: {' '.join(str(message).split())}", err=True)
    raise typer.Exit(code)


def quantity(option: str, text: str | None, unit: str) -> float | None:
    """An option's value as the file takes it: a number in SI or a unit string (``"1889 s"``,
    ``"0.9m"``, ``"400 mpm"``), converted to ``unit``; None if not given. Bad input ends the
    command naming the option, the value and the unit expected."""
    if text is None:
        return None
    try:
        return float(text)  # a plain number is SI (nan and inf too: the caller checks ranges)
    except ValueError:
        pass
    from .units import UnitError, to_si

    try:
        return to_si(text, unit, option)
    except UnitError as exc:
        fail(str(exc))


def quantities(option: str, text: str | None, unit: str) -> tuple[float, ...] | None:
    """A comma-separated list of positive :func:`quantity` values; None if not given."""
    if text is None:
        return None
    import math

    values = tuple(quantity(option, x.strip(), unit) for x in text.split(",") if x.strip())
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        fail(f"{option}: '{text}' must list values > 0 ({unit})")
    return values


def legacy_markers(command: str) -> dict[str, tuple[str, ...]]:
    """Files that mark the output of ``simulate`` and of ``command`` written before
    manifests (contactroll-manifest.json) existed."""
    from .result import LEGACY_MARKERS, SIMULATE

    out = {SIMULATE: LEGACY_MARKERS}
    if command.startswith("analyse "):
        out[command] = (f"{command.split()[-1]}.json",)
    return out


def out_folder(target: Path, command: str) -> Path:
    """The folder ``command`` writes for ``--out target``, checked before computing (see
    :func:`contactroll.result_dir.place`): ``target``, or its subfolder named after the
    command if another contactroll command wrote ``target``. Bad input ends the command."""
    from .result_dir import ResultDirError, place

    try:
        folder = place(Path(target), command, legacy_markers(command))
    except ResultDirError as exc:
        fail(str(exc))
    if folder != Path(target):
        typer.echo(
            f"note: {target} holds the output of another contactroll command; writing into "
            f"its subfolder {folder.relative_to(target)}/ instead",
            err=True,
        )
    return folder


def replacing_note(folder: Path) -> str:
    """`` (replaced ...)`` for the ``results:`` line when ``folder`` holds earlier output."""
    from .result_dir import MANIFEST, read_manifest

    if not Path(folder).is_dir() or not any(Path(folder).iterdir()):
        return ""
    what = "earlier result" if read_manifest(folder) is None else f"files listed in {MANIFEST}"
    return f" (replaced the {what}; files contactroll did not write are kept)"
