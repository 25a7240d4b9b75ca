"""``contactroll export-fmu controller|plant|winder --out FILE.fmu [--fmi 2|3] [SCENARIO]``.

Writes an FMI 2.0 (or 3.0) Co-Simulation FMU of the scenario (:mod:`contactroll.fmu`),
atomically.
Errors as in :mod:`contactroll.cli`: one line, exit code 2 for bad input.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .cli_common import EXIT_FAILED, fail

__all__ = ["export_fmu"]


def export_fmu(
    kind: Annotated[str, typer.Argument(help="Which FMU: controller, plant or winder.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The FMU file to write (.fmu).")],
    scenario: Annotated[
        str,
        typer.Argument(help="Scenario file (TOML) or a shipped name; paper-winder if omitted."),
    ] = "paper-winder",
    fmi: Annotated[
        str, typer.Option("--fmi", help="FMI version: 2 (2.0) or 3 (3.0, without clocks).")
    ] = "2",
) -> None:
    """Export an FMI Co-Simulation FMU of SCENARIO: the drive controller, the plant or the
    whole winder, built from the Rust core (see docs/embed.md)."""
    from .cli import load_scenario_arg
    from .fmu import KINDS, FmuError
    from .fmu import export_fmu as export

    if kind not in KINDS:
        fail(f"kind: '{kind}' is not one of {', '.join(KINDS)}")
    if out.suffix != ".fmu":
        fail(f"--out: '{out}' must end in .fmu")
    version = {"2": "2.0", "2.0": "2.0", "3": "3.0", "3.0": "3.0"}.get(fmi)
    if version is None:
        fail(f"--fmi: '{fmi}' is not one of 2, 3")
    sc = load_scenario_arg(scenario)
    try:
        path = export(kind, sc, out, version)
    except FmuError as exc:
        fail(str(exc), EXIT_FAILED)
    except OSError as exc:
        fail(f"--out: {out}: {exc}", EXIT_FAILED)
    typer.echo(f"fmu: {path} ({kind} of {sc.name}, FMI {version} Co-Simulation)")
