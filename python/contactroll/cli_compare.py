"""``contactroll compare RESULT_OR_SCENARIO ... --out DIR [--report]``: run (or read) several
cases and write one table of metrics per case (``metrics.parquet``, ``metrics.csv``) and, with
``--report``, ``report.html`` with the traces overlaid and the metrics as bars
(:mod:`contactroll.analysis.comparison`). A directory of scenario files stands for all of
them (``scenarios/compare-drives``). Errors as in :mod:`contactroll.cli`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from .cli_common import EXIT_FAILED, fail, out_folder, replacing_note

__all__ = ["compare", "expand_sources"]

COMMAND = "compare"


def expand_sources(sources: list[str]) -> list[tuple[str, str]]:
    """``(kind, path)`` per case: ``"result"`` for a result directory, ``"scenario"`` for a
    scenario file or shipped name; a directory of ``*.toml`` files gives each of them, in name
    order. Bad input ends the command naming the argument."""
    from .cli import resolve_scenario
    from .result_dir import read_manifest

    out: list[tuple[str, str]] = []
    for s in sources:
        p = Path(s)
        if p.is_dir():
            if read_manifest(p) is not None or (p / "summary.json").exists():
                out.append(("result", str(p)))
                continue
            files = sorted(p.glob("*.toml"))
            if not files:
                fail(f"{s}: neither a result directory nor a folder of scenario files (*.toml)")
            out += [("scenario", str(f)) for f in files]
        else:
            out.append(("scenario", str(resolve_scenario(s))))
    if len(out) < 1:
        fail("compare: give at least one result or scenario")
    return out


def _simulate_case(path: str):
    """A scenario file's :class:`~contactroll.analysis.comparison.Case` (in a worker)."""
    from .analysis.comparison import case_of
    from .scenario import load_scenario
    from .simulate import simulate

    scenario = load_scenario(path)
    return case_of(scenario.name, simulate(scenario))


def _cases(sources: list[tuple[str, str]], workers: int) -> list[Any]:
    from concurrent.futures import ProcessPoolExecutor

    from .analysis.comparison import case_of
    from .result import Result, ResultDirError
    from .scenario import ScenarioError, load_scenario
    from .simulate import SimulationError

    # Check every scenario before running any (bad input: nothing run, nothing written).
    for kind, path in sources:
        if kind == "scenario":
            try:
                load_scenario(path)
            except ScenarioError as exc:
                from .cli import _fail_scenario

                _fail_scenario(exc, Path(path))
    cases: list[Any] = [None] * len(sources)
    todo = [(i, p) for i, (k, p) in enumerate(sources) if k == "scenario"]
    for i, (kind, path) in enumerate(sources):
        if kind == "result":
            try:
                cases[i] = case_of(Path(path).name, Result.load(path))
            except ResultDirError as exc:
                fail(str(exc))
    try:
        if workers > 1 and len(todo) > 1:
            with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
                done = list(pool.map(_simulate_case, [p for _, p in todo]))
        else:
            done = [_simulate_case(p) for _, p in todo]
    except SimulationError as exc:
        fail(f"simulation failed: {' '.join(str(exc).split())}", EXIT_FAILED)
    for (i, _), case in zip(todo, done, strict=True):
        cases[i] = case
    names = [c.name for c in cases]
    for i, c in enumerate(cases):  # equal names (two results of one scenario) stay apart
        if names.count(c.name) > 1:
            c.name = f"{c.name} ({i + 1})"
    return cases


def _write_table(directory: Path, table: dict[str, list[Any]]) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from .analysis.comparison import METRICS

    units = {k: u for k, u, _ in METRICS} | {"backlash": "m", "damping_constant": "N*s/m"}
    t = pa.table(table)
    meta = {f"unit:{k}": v for k, v in units.items()}
    pq.write_table(t.replace_schema_metadata(meta), directory / "metrics.parquet")
    pacsv.write_csv(t, directory / "metrics.csv")


def compare(
    sources: Annotated[
        list[str],
        typer.Argument(
            help="Result directories, scenario files, shipped names, or folders of scenarios."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")],
    report: Annotated[
        bool, typer.Option("--report/--no-report", help="Also write report.html.")
    ] = False,
    workers: Annotated[int, typer.Option(help="Processes for the simulations.", min=1)] = 2,
) -> None:
    """Compare runs: one row of metrics per case (bouncing fraction, largest gap, nip-force
    variation, contact-roll vibration, dominant frequencies, play open) in metrics.parquet and
    metrics.csv; with --report the traces overlaid and the metrics as bars."""
    from .analysis.comparison import comparison_figures, metrics_table
    from .report.html import figure_block, write_page
    from .result_dir import ResultDirError, write_folder

    expanded = expand_sources(sources)
    target = out_folder(out, COMMAND)
    cases = _cases(expanded, workers)
    table = metrics_table(cases)
    note = replacing_note(target)

    def write(tmp: Path) -> None:
        _write_table(tmp, table)
        if report:
            import html

            head = "".join(f"<th>{html.escape(k)}</th>" for k in table)
            rows = "".join(
                "<tr>" + "".join(f"<td>{html.escape(_cell(v))}</td>" for v in row) + "</tr>"
                for row in zip(*table.values(), strict=True)
            )
            blocks = [figure_block(tmp, n, cap, png) for n, cap, png in comparison_figures(cases)]
            info = {"name": "comparison", "description": f"{len(cases)} cases"}
            write_page(tmp, COMMAND, info, f"<table><tr>{head}</tr>{rows}</table>", blocks)

    try:
        write_folder(target, COMMAND, {COMMAND: write}, legacy=("metrics.csv",))
    except ResultDirError as exc:
        fail(str(exc), EXIT_FAILED)
    for c in cases:
        m = c.metrics
        typer.echo(
            f"{c.name}: bouncing {100 * m['bouncing_fraction']:.1f} %, nip force p-p "
            f"{m['f_nip_peak_to_peak']:.0f} N, play open {100 * m['play_open_fraction']:.1f} %"
        )
    typer.echo(f"results: {target / 'metrics.parquet'}{note}")
    if report:
        typer.echo(f"report:  {target / 'report.html'}")


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
