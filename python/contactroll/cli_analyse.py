"""``contactroll analyse spectrum|transfer|modal|stability|... SCENARIO_OR_DIR --out DIR``.

Each writes ``<name>.json`` with its numbers and its figures into DIR, atomically; with
``--report`` also one self-contained ``report.html``. Errors as in :mod:`contactroll.cli`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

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
Time = Annotated[float | None, typer.Option(help="Winding time to analyse, s.")]


def _load(source: str, need_result: bool = False):
    """(scenario, result): a result DIR gives both (scenario rebuilt from its SI echo); a
    scenario is simulated only if a result is needed."""
    from .cli import _fail, load_scenario_arg
    from .result import Result, ResultDirError
    from .scenario import Scenario, ScenarioError
    from .simulate import SimulationError, simulate

    path = Path(source)
    if path.is_dir():
        try:
            result = Result.load(path)
            scenario = Scenario.from_dict(result.scenario, str(path))
        except (ResultDirError, ScenarioError) as exc:
            _fail(str(exc))
        return scenario, result
    scenario = load_scenario_arg(source)
    result = None
    if need_result:
        try:
            result = simulate(scenario)
        except SimulationError as exc:
            _fail(f"simulation failed: {exc}", 1)
    return scenario, result


def _json_safe(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_json_safe(v) for v in x]
    if hasattr(x, "item") and callable(x.item):
        x = x.item()
    if isinstance(x, float) and (x != x or x in (float("inf"), float("-inf"))):
        return None if x != x else ("inf" if x > 0 else "-inf")
    return x


def _write(analysis, scenario, out: Path | None, report: bool) -> None:
    from .cli import _check_target, _fail
    from .report.analysis_html import write_analysis_report
    from .result import ResultDirError, atomic_directory

    target = out if out is not None else Path("runs") / f"{scenario.name}-{analysis.name}"
    _check_target(target)
    si = scenario.to_si_dict()

    def write(tmp: Path) -> None:
        numbers = {"analysis": analysis.name, **analysis.numbers, "scenario": si}
        text = json.dumps(_json_safe(numbers), indent=2, allow_nan=False)
        (tmp / f"{analysis.name}.json").write_text(text + "\n", encoding="utf-8")
        for name, _, png in analysis.figures:
            (tmp / name).write_bytes(png)
        if report:
            write_analysis_report(
                tmp,
                analysis.name,
                analysis.summary,
                analysis.figures,
                _json_safe(si),
                analysis.notes,
            )

    try:
        atomic_directory(target, write)
    except ResultDirError as exc:
        _fail(str(exc), 1)
    width = max((len(k) for k, _ in analysis.summary), default=0)
    for k, v in analysis.summary:
        typer.echo(f"{k:<{width}}  {v}")
    typer.echo(f"results: {target / (analysis.name + '.json')}")
    if report:
        typer.echo(f"report:  {target / 'report.html'}")


def _run(job: Callable[[], Any], scenario, out, report) -> None:
    from .cli import _fail
    from .scenario import ScenarioError
    from .simulate import SimulationError

    try:
        analysis = job()
    except (ScenarioError, ValueError) as exc:
        _fail(str(exc))
    except SimulationError as exc:
        _fail(f"simulation failed: {exc}", 1)
    _write(analysis, scenario, out, report)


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
        float | None,
        typer.Option("--from", help="Start of the span, s (default: analysis window)."),
    ] = None,
    t_to: Annotated[float | None, typer.Option("--to", help="End of the span, s.")] = None,
) -> None:
    """Amplitude spectrum of SIGNAL over the analysis window, dominant peaks (paper Fig. 6)."""
    from .analysis import jobs

    if window not in ("hann", "flattop", "boxcar", "hamming", "blackman"):
        from .cli import _fail

        _fail(f"--window: '{window}' is not one of hann, flattop, boxcar, hamming, blackman")
    scenario, result = _load(source, need_result=True)
    t = result.columns["t"]
    span = None
    if t_from is not None or t_to is not None:
        span = (
            t_from if t_from is not None else float(t[0]),
            t_to if t_to is not None else float(t[-1]),
        )
    _run(lambda: jobs.spectrum(result, signal, window=window, span=span), scenario, out, report)


@analyse_app.command()
def transfer(
    source: Source,
    out: Out = None,
    report: Report = False,
    output: Annotated[str, typer.Option(help="x_cw, x_w, x_s, delta, f_nip, f_mot, ...")] = "x_cw",
    target: Annotated[
        str,
        typer.Option(help="Where the sweep acts: contact_roll, mill_roll, slider, frame, surface."),
    ] = "contact_roll",
    f_start: Annotated[float, typer.Option(help="Sweep start frequency, Hz.")] = 3.0,
    f_stop: Annotated[float, typer.Option(help="Sweep stop frequency, Hz.")] = 45.0,
    time: Time = None,
) -> None:
    """H1 transfer function from a simulated sweep against the linearised model (Bode)."""
    from .analysis import jobs

    scenario, _ = _load(source)
    _run(
        lambda: jobs.transfer(scenario, output, target, (f_start, f_stop), t=time),
        scenario,
        out,
        report,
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

    scenario, _ = _load(source)
    _run(lambda: jobs.modal(scenario, points), scenario, out, report)


@analyse_app.command()
def stability(
    source: Source,
    out: Out = None,
    report: Report = False,
    time: Time = None,
) -> None:
    """Critical damping constant of the sampled loop (discrete-time eigenvalues)."""
    from .analysis import jobs

    scenario, _ = _load(source)
    _run(lambda: jobs.stability(scenario, time), scenario, out, report)


@analyse_app.command("operating-range")
def operating_range(
    source: Source,
    out: Out = None,
    report: Report = False,
    workers: Workers = 2,
) -> None:
    """Largest excitation without bouncing versus frequency for several B_L; smallest B_L
    keeping contact against the scenario's sine disturbance (time simulations)."""
    from .analysis import jobs

    scenario, _ = _load(source)
    _run(lambda: jobs.operating_range(scenario, workers=workers), scenario, out, report)


@analyse_app.command()
def tune(
    source: Source,
    out: Out = None,
    report: Report = False,
    workers: Workers = 2,
) -> None:
    """Recommend B_L: largest bouncing margin with gain margin ≥ 6 dB and phase margin ≥ 45°
    at every diameter of the winding."""
    from .analysis import jobs

    scenario, _ = _load(source)
    _run(lambda: jobs.tune(scenario, workers=workers), scenario, out, report)


@analyse_app.command()
def reduction(
    source: Source,
    out: Out = None,
    report: Report = False,
    ratio: Annotated[float, typer.Option(help="Reduction undamped/damped to reach.")] = 10.0,
) -> None:
    """Vibration reduction undamped/damped of the contact roll and the B_L for 1:RATIO."""
    from .analysis import jobs

    scenario, _ = _load(source)
    _run(lambda: jobs.reduction(scenario, ratio), scenario, out, report)
