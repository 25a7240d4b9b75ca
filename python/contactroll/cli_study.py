"""``contactroll study STUDY.toml --out DIR``: run (or resume) a study (docs/studies.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .cli_common import EXIT_FAILED, fail

__all__ = ["study"]


def study(
    study_file: Annotated[Path, typer.Argument(help="A study file (TOML, docs/studies.md).")],
    out: Annotated[Path, typer.Option("--out", help="The study folder (resumed if it exists).")],
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Local worker processes (default: all cores).", min=1),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler", help="A Dask scheduler's address (tcp://HOST:PORT): run there."
        ),
    ] = None,
    chunk: Annotated[
        int | None, typer.Option("--chunk", help="Cases per task (default: automatic).", min=1)
    ] = None,
) -> None:
    """Run every case of a study; rerun the same command to resume after an interruption."""
    from .study import StudyError, load_study, run_study

    try:
        spec = load_study(study_file)
        summary = run_study(spec, out, workers=workers, scheduler=scheduler, chunk=chunk)
    except (StudyError, ValueError) as exc:
        fail(str(exc))
    typer.echo(
        f"study:   {summary['cases']} cases, {summary['ok']} ok, {summary['failed']} failed"
        + (f", {summary['lost']} lost (rerun to finish them)" if summary["lost"] else "")
        + f" ({summary['skipped']} finished before) on {summary['where']}"
        + f" in {summary['wall_time_s']:.1f} s"
    )
    typer.echo(f"table:   {summary['table']}")
    if summary["lost"]:
        raise typer.Exit(EXIT_FAILED)
