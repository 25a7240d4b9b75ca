"""The ``contactroll`` command line (typer).

Bad input ends with exit code 2 and one line ``error: <reason>`` on stderr, no traceback, and
nothing written; a run that fails numerically ends with exit code 1 the same way.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from .cli_common import EXIT_BAD_INPUT, EXIT_FAILED, fail, out_folder, replacing_note
from .interrupt import EXIT_INTERRUPTED, Interrupted, interrupted

__all__ = ["app", "main", "scenario_dirs", "shipped_scenarios", "resolve_scenario"]


class _App(typer.Typer):
    """A Typer app that, called without arguments (as a console script), goes through
    :func:`main`, so usage errors are one line too. The ``contactroll`` script itself is
    ``contactroll.__main__:main``, which catches Ctrl-C from its first line on."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if args or kwargs:
            return super().__call__(*args, **kwargs)
        sys.exit(main())


app = _App(
    name="contactroll",
    help="Simulate, analyse and tune the mechatronic feeding drive of a winder's contact roll.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


class _Fail(Exception):
    def __init__(self, message: str, code: int = EXIT_BAD_INPUT) -> None:
        self.message = " ".join(str(message).split())
        self.code = code
        super().__init__(self.message)


_fail = fail


# -- shipped scenarios --------------------------------------------------------------------


def scenario_dirs() -> list[Path]:
    """Where shipped scenarios are looked for (:func:`contactroll.shipped.scenario_dirs`)."""
    from .shipped import scenario_dirs as dirs

    return dirs()


def shipped_scenarios() -> dict[str, Path]:
    """Shipped scenario names to their files (:func:`contactroll.shipped.shipped_scenarios`)."""
    from .shipped import shipped_scenarios as shipped

    return shipped()


def resolve_scenario(arg: str) -> Path:
    """A scenario argument as a file: an existing path, or a shipped name like
    ``paper-winder`` (:func:`contactroll.shipped.scenario_path`)."""
    from .shipped import UnknownScenario, scenario_path

    try:
        return scenario_path(arg)
    except UnknownScenario as exc:
        raise _Fail(str(exc)) from None


def _description(path: Path) -> str:
    import tomllib

    try:
        with open(path, "rb") as fh:
            return str(tomllib.load(fh).get("description", "")).strip()
    except (OSError, tomllib.TOMLDecodeError) as exc:
        return f"(unreadable: {' '.join(str(exc).split())})"


# -- progress -----------------------------------------------------------------------------


class _Progress:
    """A rich progress bar that appears only once a run has taken more than a second."""

    def __init__(self, label: str, enabled: bool) -> None:
        self.label = label
        self.enabled = enabled and sys.stderr.isatty()
        self.t0 = time.monotonic()
        self.bar: Any = None
        self.task: Any = None

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            if time.monotonic() - self.t0 < 1.0:
                return
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f} %"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
                transient=False,
            )
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=1.0)
        self.bar.update(self.task, completed=min(max(float(fraction), 0.0), 1.0))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.update(self.task, completed=1.0)
            self.bar.stop()
            self.bar = None
            self.enabled = False


# -- commands -----------------------------------------------------------------------------


@app.command()
def simulate(
    scenario: Annotated[
        str, typer.Argument(help="Scenario file (TOML) or a shipped name like paper-winder.")
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            help="Result directory (default: runs/<name>). An earlier result there is "
            "replaced: only the files contactroll wrote (contactroll-manifest.json); your "
            "own files stay.",
        ),
    ] = None,
    report: Annotated[
        bool, typer.Option("--report/--no-report", help="Write report.html with its PNGs.")
    ] = True,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    tune: Annotated[
        bool, typer.Option("--tune", help="Also recommend B_L (adds a few seconds).")
    ] = False,
) -> None:
    """Simulate SCENARIO and write timeseries.parquet, summary.json and report.html to DIR.

    A new directory appears only when complete; a failed run leaves nothing behind. Onto an
    earlier result, only the files contactroll wrote there are replaced (listed in
    contactroll-manifest.json); other files stay. Into another command's folder, the result
    goes to its subfolder simulate/.
    """
    from .result import SIMULATE

    sc = load_scenario_arg(scenario)
    target = out_folder(out if out is not None else Path("runs") / sc.name, SIMULATE)
    drawer = None
    if report:  # imports matplotlib from here on, beside the run; draws on two CPUs
        from .report.drawer import start_drawer

        drawer = start_drawer()
    try:
        _simulate(sc, target, report, quiet, tune, drawer)
    finally:
        if drawer is not None:
            drawer.close()


def _simulate(sc, target: Path, report: bool, quiet: bool, tune: bool, drawer) -> None:
    """The rest of :func:`simulate`, ``drawer`` drawing the report's figures (or None)."""
    from .result import ResultDirError
    from .scenario import ScenarioError
    from .simulate import SimulationError
    from .simulate import simulate as run

    progress = _Progress(f"simulating {sc.name}", enabled=not quiet)
    try:
        result = run(sc, progress=progress)
    except ScenarioError as exc:
        progress.close()
        _fail(_located(exc, sc.source))
    except SimulationError as exc:
        progress.close()
        _fail(f"simulation failed: {' '.join(str(exc).split())}", EXIT_FAILED)
    finally:
        progress.close()
    if tune:
        from .simulate import tuning_summary

        result.summary["tuning"] = tuning_summary(sc)
    writers = []
    if report:
        from .report import write_report

        writers.append(lambda result, d: write_report(result, d, drawer))
    note = replacing_note(target)
    try:
        result.save(target, extra_writers=writers)
    except ResultDirError as exc:
        _fail(str(exc), EXIT_FAILED)
    s = result.summary
    typer.echo(
        f"{sc.name}: {'BOUNCING' if s.get('bouncing') else 'no bouncing'}, "
        f"delta min {_mm(s.get('delta_min'))} mm, dominant frequencies "
        f"{', '.join(f'{f:.3g}' for f in s.get('dominant_frequencies_hz', [])) or '-'} Hz"
    )
    for w in s.get("warnings", []):
        typer.echo(f"warning: {w}", err=True)
    if tune:
        typer.echo(_tuning_line(s["tuning"]))
    typer.echo(f"results: {target}{note}")
    if report:
        typer.echo(f"report:  {target / 'report.html'}")


def _tuning_line(tuning: dict[str, Any]) -> str:
    """The console line of ``--tune``: the recommended B_L and what limits it."""
    if "error" in tuning:
        return f"tuning: no recommendation ({tuning['error']})"
    b = tuning["recommended_damping_constant"]
    line = f"tuning: recommended B_L {b:.3g} N·s/m (bouncing margin {tuning['bouncing_margin']:.3g}"
    if tuning.get("binding"):
        where = tuning.get("binding_diameter")
        at = f" at D = {where:.3g} m" if where is not None else ""
        limit = tuning["admissible_limit"]
        line += f"; admissible limit {limit:.3g} N·s/m by the {tuning['binding']}{at}"
    return line + ")"


def _mm(x: Any) -> str:
    if x is None:
        return "-"
    # Below 1 pm the rolls touch within round-off (the core's bounce tolerance).
    return "0" if abs(float(x)) < 1e-12 else f"{1e3 * float(x):.4g}"


def load_scenario_arg(arg: str):
    """The Scenario named on the command line (a file or a shipped name); bad input ends the
    command with exit code 2 and one line."""
    from .scenario import ScenarioError, load_scenario

    try:
        path = resolve_scenario(arg)
    except _Fail as exc:
        _fail(exc.message)
    try:
        scenario = load_scenario(path)
    except ScenarioError as exc:
        _fail_scenario(exc, path)
    for line in scenario.warnings:
        typer.echo(f"warning: {path}: {line}", err=True)
    return scenario


def _fail_scenario(exc: Any, path: Path) -> None:
    """Every problem of a scenario file, one ``error:`` line each, then exit code 2."""
    for e in exc.errors:
        line = f"{e.field}: {e.reason}" if e.field else e.reason
        src = e.source or path
        if not line.startswith(str(src)):
            line = f"{src}: {line}"
        typer.echo(f"error: {' '.join(line.split())}", err=True)
    if exc.omitted:
        typer.echo(f"error: {path}: ... and {exc.omitted} more", err=True)
    raise typer.Exit(EXIT_BAD_INPUT)


def _located(exc: Exception, path: Path | None) -> str:
    src = getattr(exc, "source", None)
    text = str(exc)
    if src and not text.startswith(str(src)):
        return f"{src}: {text}"
    return text


@app.command()
def report(
    directory: Annotated[Path, typer.Argument(help="A result directory written by simulate.")],
    tune: Annotated[
        bool,
        typer.Option("--tune", help="Also recommend B_L and add it to summary.json and report."),
    ] = False,
) -> None:
    """Rebuild report.html (and its PNGs) from a result DIR; the other files stay. On a
    study folder: maps of every metric over the varied parameters (study.html)."""
    from .report import REPORT, write_report
    from .result import Result, ResultDirError
    from .study.store import is_study_folder

    if is_study_folder(directory):
        from .report.study_maps import write_study_report

        typer.echo(f"report:  {write_study_report(directory)}")
        return

    try:
        result = Result.load(directory)
    except ResultDirError as exc:
        _fail(str(exc))
    if tune:
        from .scenario import Scenario, ScenarioError
        from .simulate import tuning_summary

        try:
            scenario = Scenario.from_dict(result.scenario, str(directory))
        except ScenarioError as exc:
            _fail(str(exc))
        result.summary["tuning"] = tuning_summary(scenario)
    try:
        result.update(directory, summary=tune, extra_writers=[write_report])
    except ResultDirError as exc:
        _fail(str(exc), EXIT_FAILED)
    if tune:
        typer.echo(_tuning_line(result.summary["tuning"]))
    typer.echo(f"report:  {Path(directory) / REPORT}")


@app.command()
def scenarios() -> None:
    """List the shipped scenarios: name and description, one line each."""
    shipped = shipped_scenarios()
    if not shipped:
        dirs = ", ".join(str(d) for d in scenario_dirs())
        _fail(f"no scenarios found (looked in {dirs}; set CONTACTROLL_SCENARIOS)", EXIT_FAILED)
    width = max(len(n) for n in shipped)
    for name, path in shipped.items():
        typer.echo(f"{name:<{width}}  {_description(path)}")


@app.command()
def parameters() -> None:
    """Print the reference table of all scenario parameters (Markdown)."""
    import re

    from .parameters import parameters_markdown

    # The generator's note is for docs/parameters.md, not for a reader.
    text = re.sub(r"<!--.*?-->\n*", "", parameters_markdown(), flags=re.S)
    typer.echo(text, nl=False)


def _opt(help_text: str) -> Any:
    return typer.Option(help=f"{help_text} (SI number or unit string).")


@app.command(name="new")
def new_scenario(
    path: Annotated[Path, typer.Argument(help="The scenario file to write, e.g. my-winder.toml.")],
    width: Annotated[str | None, _opt("Film width, e.g. '6 m'")] = None,
    speed: Annotated[str | None, _opt("Web speed, e.g. '400 m/min'")] = None,
    thickness: Annotated[str | None, _opt("Film thickness, e.g. '12 um'")] = None,
    core_diameter: Annotated[str | None, _opt("Core diameter, e.g. '0.1 m'")] = None,
    final_diameter: Annotated[str | None, _opt("Diameter of the full roll")] = None,
    material: Annotated[
        str | None, typer.Option(help="Film: PET, BOPP, PP, PE, PA or PAPER (any case).")
    ] = None,
    start_diameter: Annotated[
        str | None, _opt("Diameter the run starts at (default: half the final)")
    ] = None,
    duration: Annotated[str | None, _opt("Length of the run, e.g. '6 s'")] = None,
    contact_roll_mass: Annotated[str | None, _opt("Contact-roll mass, e.g. '700 kg'")] = None,
    contact_roll_diameter: Annotated[str | None, _opt("Contact-roll diameter")] = None,
    mill_roll_mass: Annotated[str | None, _opt("Mill-roll mass without film")] = None,
    force: Annotated[str | None, _opt("Total pressing force, e.g. '2 kN'")] = None,
    line_load: Annotated[str | None, _opt("Pressing force per width, e.g. '350 N/m'")] = None,
    damping_constant: Annotated[str | None, _opt("Total damping constant B_L")] = None,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Replace PATH if it exists.")
    ] = False,
) -> None:
    """Write a commented scenario template to PATH, with the values given filled in.

    Every parameter is listed with its meaning, unit, range and default; values not given
    are the paper winder's, marked PLACEHOLDER. The file loads and simulates as written.
    """
    import tomllib

    from .scenario import Scenario, ScenarioError
    from .template import TemplateError, scenario_template, write_template

    given = {k: v for k, v in locals().items() if k not in ("path", "overwrite", "tomllib")}
    given = {k: v for k, v in given.items() if isinstance(v, str)}
    try:
        text = scenario_template(path.stem, given)
    except TemplateError as exc:
        _fail(str(exc))
    try:
        Scenario.from_dict(tomllib.loads(text), str(path))
    except ScenarioError as exc:
        _fail_scenario(exc, path)
    try:
        write_template(path, text, overwrite=overwrite)
    except (FileExistsError, OSError) as exc:
        _fail(str(exc))
    typer.echo(f"scenario: {path}")
    typer.echo(f"next:     contactroll simulate {path}")


def _register_analyse() -> None:
    from .cli_analyse import analyse_app

    app.add_typer(analyse_app, name="analyse")
    from .cli_twin import twin_command

    app.command(name="twin")(twin_command)


_register_analyse()


def _register_fmu() -> None:
    from .cli_fmu import export_fmu

    app.command("export-fmu")(export_fmu)


_register_fmu()


def _register_compare() -> None:
    from .cli_compare import compare

    app.command(name="compare")(compare)


_register_compare()


def _register_study() -> None:
    from .cli_study import study

    app.command(name="study")(study)


_register_study()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``contactroll`` script; usage errors become one line too.

    Returns
    -------
    int
        The exit code: 0 success, 1 a failed run, 2 bad input or usage, 130 interrupted
        (Ctrl-C: one line on stderr; a result being written is removed, see
        :mod:`contactroll.interrupt`).
    """
    try:
        code = app(args=argv, prog_name="contactroll", standalone_mode=False)
    except (Interrupted, KeyboardInterrupt):
        return interrupted()
    except typer.TyperException as exc:  # click's usage errors, vendored by typer
        if type(exc).__name__ == "NoArgsIsHelpError":
            typer.echo(exc.format_message())
            return 0
        typer.echo(f"error: {' '.join(exc.format_message().split())}", err=True)
        return int(getattr(exc, "exit_code", EXIT_BAD_INPUT))
    except typer.Abort:
        typer.echo("error: aborted", err=True)
        return 130
    if code == EXIT_INTERRUPTED:  # typer's answer to a KeyboardInterrupt inside a command
        return interrupted()
    return code if isinstance(code, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
