"""``contactroll analyse spectrum|transfer|modal|stability|... SCENARIO_OR_DIR --out DIR``.

Each writes ``<name>.json`` with its numbers and its figures into DIR, atomically; with
``--report`` also one self-contained ``report.html``. Errors as in :mod:`contactroll.cli`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

from .cli_common import EXIT_FAILED, fail, out_folder, replacing_note

__all__ = ["analyse_app"]

analyse_app = typer.Typer(
    help="Analyse and tune: spectra, transfer functions, modes over the winding, gain limit.",
    no_args_is_help=True,
    rich_markup_mode=None,
)

Source = Annotated[
    str,
    typer.Argument(help="Scenario file (TOML), a shipped name like paper-winder, or a result DIR."),
]
Out = Annotated[Path | None, typer.Option("--out", "-o", help="Output directory.")]
Report = Annotated[bool, typer.Option("--report/--no-report", help="Also write report.html.")]
Workers = Annotated[int, typer.Option(help="Processes for the time simulations.", min=1)]
Scheduler = Annotated[
    str | None,
    typer.Option(help="A Dask scheduler's address (tcp://HOST:PORT): run the simulations there."),
]
Time = Annotated[
    str | None, typer.Option(help="Winding time to analyse, s or a unit string ('1889 s').")
]
AtDiameter = Annotated[
    str | None,
    typer.Option(help="Wound-roll diameter to analyse instead of --time, e.g. '0.9 m'."),
]


def _time(time: str | None, at_diameter: str | None) -> Callable[[Any], float | None]:
    """The winding time an analysis is asked for, from ``--time`` or ``--at-diameter`` (unit
    strings as in a file), resolved against the scenario once it is loaded."""
    from .cli_common import quantity

    t = quantity("--time", time, "s")
    d = quantity("--at-diameter", at_diameter, "m")
    if t is not None and d is not None:
        fail("--time and --at-diameter: give one of them, not both")

    def of(scenario) -> float | None:
        if d is None:
            return t
        from .analysis.jobs import diameter_time_arg

        return diameter_time_arg(scenario.to_core_config(), d)

    return of


def _load(source: str):
    """(scenario, result): a result DIR gives both (scenario rebuilt from its SI echo), a
    scenario file or name gives (scenario, None)."""
    from .cli import load_scenario_arg
    from .result import Result, ResultDirError
    from .scenario import Scenario, ScenarioError

    path = Path(source)
    if path.is_dir():
        try:
            result = Result.load(path)
            scenario = Scenario.from_dict(result.scenario, str(path))
        except (ResultDirError, ScenarioError) as exc:
            fail(str(exc))
        return scenario, result
    return load_scenario_arg(source), None


def _run(
    name: str,
    source: str,
    out: Path | None,
    report: bool,
    job: Callable[[Any, Any], Any],
    need_result: bool = False,
) -> None:
    """Load SOURCE, check the output folder (before any computing), run ``job(scenario,
    result)`` (a scenario is simulated first if ``need_result``) and write what it found."""
    from .scenario import ScenarioError
    from .simulate import SimulationError, simulate

    scenario, result = _load(source)
    command = f"analyse {name}"
    asked = out if out is not None else Path("runs") / f"{scenario.name}-{name}"
    target = out_folder(asked, command)
    try:
        if need_result and result is None:
            result = simulate(scenario)
        analysis = job(scenario, result)
    except (ScenarioError, ValueError) as exc:
        fail(str(exc))
    except (SimulationError, ArithmeticError) as exc:
        fail(f"simulation failed: {exc}", EXIT_FAILED)
    _write(analysis, scenario, target, command, report)


def _write(analysis, scenario, target: Path, command: str, report: bool) -> None:
    from .report.analysis_html import write_analysis_report
    from .result_dir import ResultDirError, write_folder
    from .scenario import json_safe, json_text

    si = scenario.to_si_dict()
    note = replacing_note(target)

    def write(tmp: Path) -> None:
        numbers = {"analysis": analysis.name, **analysis.numbers, "scenario": si}
        (tmp / f"{analysis.name}.json").write_text(json_text(numbers), encoding="utf-8")
        for name, _, png in analysis.figures:
            (tmp / name).write_bytes(png)
        if report:
            write_analysis_report(
                tmp,
                command.replace("_", "-"),  # the CLI's name: analyse operating-range
                analysis.summary,
                analysis.figures,
                json_safe(si),
                analysis.notes,
            )

    try:
        write_folder(target, command, {analysis.name: write}, legacy=(f"{analysis.name}.json",))
    except ResultDirError as exc:
        fail(str(exc), EXIT_FAILED)
    width = max((len(k) for k, _ in analysis.summary), default=0)
    for k, v in analysis.summary:
        typer.echo(f"{k:<{width}}  {v}")
    for w in analysis.warnings:
        typer.echo(f"warning: {w}", err=True)
    typer.echo(f"results: {target / (analysis.name + '.json')}{note}")
    if report:
        typer.echo(f"report:  {target / 'report.html'}")


@analyse_app.command()
def spectrum(
    source: Source,
    out: Out = None,
    report: Report = False,
    signal: Annotated[str, typer.Option(help="Recorded column, e.g. x_cw, delta, f_nip.")] = "x_cw",
    window: Annotated[
        str, typer.Option(help="Window function: hann, flattop (amplitudes), boxcar.")
    ] = "hann",
    t_from: Annotated[
        str | None,
        typer.Option("--from", help="Start of the span, s (default: analysis window)."),
    ] = None,
    t_to: Annotated[str | None, typer.Option("--to", help="End of the span, s.")] = None,
) -> None:
    """Amplitude spectrum of SIGNAL over the analysis window, dominant peaks (paper Fig. 6)."""
    from .analysis import jobs
    from .cli_common import quantity

    t_from = quantity("--from", t_from, "s")
    t_to = quantity("--to", t_to, "s")

    if window not in ("hann", "flattop", "boxcar", "hamming", "blackman"):
        fail(f"--window: '{window}' is not one of hann, flattop, boxcar, hamming, blackman")

    def job(scenario, result):
        t = result.columns["t"]
        span = None
        if t_from is not None or t_to is not None:
            span = (
                t_from if t_from is not None else float(t[0]),
                t_to if t_to is not None else float(t[-1]),
            )
        return jobs.spectrum(result, signal, window=window, span=span)

    _run("spectrum", source, out, report, job, need_result=True)


@analyse_app.command()
def transfer(
    source: Source,
    out: Out = None,
    report: Report = False,
    output: Annotated[
        str,
        typer.Option(
            help="x_cw, x_w, x_s, delta, f_nip, f_mot, ... (lumped; a distributed scenario "
            "gives the nip force and the rocking line load)."
        ),
    ] = "x_cw",
    target: Annotated[
        str,
        typer.Option(
            help="Where the sweep acts: contact_roll, mill_roll, slider, frame, surface "
            "(distributed: a force at the first excitation's position)."
        ),
    ] = "contact_roll",
    f_start: Annotated[str, typer.Option(help="Sweep start frequency, Hz.")] = "3",
    f_stop: Annotated[str, typer.Option(help="Sweep stop frequency, Hz.")] = "45",
    time: Time = None,
    at_diameter: AtDiameter = None,
) -> None:
    """H1 transfer function from a simulated sweep against the linearised model (Bode); on a
    distributed scenario the nip force (in-phase) and the rocking line load."""
    from .analysis import jobs
    from .cli_common import quantity

    band = (quantity("--f-start", f_start, "Hz"), quantity("--f-stop", f_stop, "Hz"))
    when = _time(time, at_diameter)

    _run(
        "transfer",
        source,
        out,
        report,
        lambda sc, _: jobs.transfer(sc, output, target, band, t=when(sc)),
    )


@analyse_app.command()
def modal(
    source: Source,
    out: Out = None,
    report: Report = False,
    points: Annotated[int, typer.Option(help="Diameters over the winding.", min=5)] = 40,
) -> None:
    """Eigenfrequencies and damping over the winding, Campbell chart, harmonic crossings."""
    from .analysis import jobs

    _run("modal", source, out, report, lambda sc, _: jobs.modal(sc, points))


@analyse_app.command()
def stability(
    source: Source,
    out: Out = None,
    report: Report = False,
    time: Time = None,
    at_diameter: AtDiameter = None,
) -> None:
    """Critical damping constant of the sampled loop (discrete-time eigenvalues); on a
    distributed scenario the two drives' in-phase and rocking loops."""
    from .analysis import jobs

    when = _time(time, at_diameter)
    _run("stability", source, out, report, lambda sc, _: jobs.stability(sc, when(sc)))


@analyse_app.command("operating-range")
def operating_range(
    source: Source,
    out: Out = None,
    report: Report = False,
    workers: Workers = 2,
    scheduler: Scheduler = None,
    frequencies: Annotated[
        str | None,
        typer.Option(
            help="Excitation frequencies, Hz, comma-separated (default: dense around the "
            "scenario's eigenfrequencies and its excitation)."
        ),
    ] = None,
    damping_constants: Annotated[
        str | None,
        typer.Option(
            help="Total B_L values, N·s/m, comma-separated (default: from the scenario's B_L, "
            "below the critical B_L of the sampled loop)."
        ),
    ] = None,
) -> None:
    """Largest excitation without bouncing versus frequency for several B_L; smallest B_L
    keeping contact against the scenario's sine disturbance (time simulations). A case whose
    run diverges (B_L above the critical one) is reported as unstable."""
    from .analysis import jobs
    from .cli_common import quantities

    freqs = quantities("--frequencies", frequencies, "Hz")
    bls = quantities("--damping-constants", damping_constants, "N*s/m")
    _run(
        "operating_range",
        source,
        out,
        report,
        lambda sc, _: jobs.operating_range(
            sc, frequencies=freqs, damping_constants=bls, workers=workers, scheduler=scheduler
        ),
    )


@analyse_app.command()
def tune(
    source: Source,
    out: Out = None,
    report: Report = False,
    workers: Workers = 2,
    scheduler: Scheduler = None,
) -> None:
    """Recommend B_L: largest bouncing margin with gain margin ≥ 6 dB and phase margin ≥ 45°
    at every diameter of the winding."""
    from .analysis import jobs

    _run(
        "tune",
        source,
        out,
        report,
        lambda sc, _: jobs.tune(sc, workers=workers, scheduler=scheduler),
    )


@analyse_app.command()
def reduction(
    source: Source,
    out: Out = None,
    report: Report = False,
    ratio: Annotated[float, typer.Option(help="Reduction undamped/damped to reach.")] = 10.0,
) -> None:
    """Vibration reduction undamped/damped of the contact roll and the B_L for 1:RATIO."""
    from .analysis import jobs

    _run("reduction", source, out, report, lambda sc, _: jobs.reduction(sc, ratio))


@analyse_app.command("static")
def static_(source: Source, out: Out = None, report: Report = False) -> None:
    """Static bending lines, line load and drive forces of a distributed scenario (paper Fig. 8)."""
    from .analysis.static import static

    _run("static", source, out, report, lambda sc, _: static(sc))
