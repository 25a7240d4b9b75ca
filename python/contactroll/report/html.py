"""``report.html``: one self-contained page (figures embedded as base64, PNGs also beside it)."""

from __future__ import annotations

import base64
import html
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..parameters import PARAMETERS, display_unit
from ..result import Result, default_mode
from ..signals import SIGNALS

# The figure modules (matplotlib, 0.3 s to import) load where figures are drawn: in the
# drawer process of `contactroll simulate` (report/drawer.py), not in the command's own.
if TYPE_CHECKING:
    from .drawer import Drawer

__all__ = ["write_report", "REPORT", "figure_specs", "draw_figures"]

REPORT = "report.html"
_UNITS = {p.name: p.unit for p in PARAMETERS}

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1150px; color: #222; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
.sub { color: #666; margin-top: 0; }
.verdict { display: inline-block; padding: 0.3em 0.8em; border-radius: 4px; font-weight: 600; }
.bounce { background: #fde0e0; color: #a00; } .contact { background: #e0f5e0; color: #060; }
table { border-collapse: collapse; font-size: 0.9em; margin: 0.5em 0; }
td, th { border-bottom: 1px solid #ddd; padding: 0.25em 0.8em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.grid { display: flex; flex-wrap: wrap; gap: 2em; } img { max-width: 100%; }
"""


def _num(x: Any, scale: float = 1.0, digits: int = 4) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        x = float(x) * scale
        if math.isinf(x):
            return "inf"
        return f"{x:.{digits}g}"
    return html.escape(str(x))


def _flatten(tree: Any, prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _flatten(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(tree, list) and tree and all(isinstance(v, dict) for v in tree):
        for i, v in enumerate(tree):
            out += _flatten(v, f"{prefix}[{i}]")
    else:
        out.append((prefix, tree))
    return out


def _unit_of(name: str, scenario: dict[str, Any]) -> str:
    import re

    base = re.sub(r"\[\d+\]", "", name)
    unit = _UNITS.get(base, "")
    if "|" in unit:  # excitation amplitude: the unit of its target
        m = re.match(r"(excitation\[\d+\])", name)
        target = None
        if m:
            idx = int(m.group(1)[len("excitation[") : -1])
            exc = scenario.get("excitation", [])
            target = exc[idx].get("target") if idx < len(exc) else None
        unit = unit.split("|")[1 if target == "surface" else 0]
    return "" if unit == "1" else display_unit(unit)


def _value(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, float):
        return _num(v, digits=6)
    if isinstance(v, bool):
        return "true" if v else "false"
    return html.escape(str(v))


def _margins_text(damping: Any, critical: float, gm: Any, pm: Any) -> str:
    text = f"B_L {_num(damping)} of critical {_num(critical)} N·s/m"
    if gm is not None:
        pm_text = "no gain crossover" if pm is None or math.isinf(pm) else f"{_num(pm, digits=3)}°"
        text += f"; gain margin {_num(gm, digits=3)} dB, phase margin {pm_text}"
    return text


def _loop_rows(loop: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Summary rows of the sampled damping loop's stability: one, or for the distributed
    model's two drives the in-phase loop and the rocking loop."""
    if "critical_damping_constant" not in loop:
        return [("damping loop", html.escape(loop.get("error", "—")), "")]
    at = f"at t = {_num(loop.get('time'), digits=8)} s"
    rows = [
        (
            f"{'in-phase ' if 'critical_rocking_damping' in loop else ''}damping loop {at}",
            _margins_text(
                loop.get("damping_constant"),
                loop["critical_damping_constant"],
                loop.get("gain_margin_db"),
                loop.get("phase_margin_deg"),
            ),
            "",
        )
    ]
    if "critical_rocking_damping" in loop:
        rows.append(
            (
                f"rocking damping loop {at}",
                _margins_text(
                    loop.get("rocking_damping"),
                    loop["critical_rocking_damping"],
                    loop.get("rocking_gain_margin_db"),
                    loop.get("rocking_phase_margin_deg"),
                ),
                "",
            )
        )
    return rows


def _tuning_rows(tuning: dict[str, Any] | None) -> list[tuple[str, str, str]]:
    """Summary row of the recommended damping constant, if the run was tuned."""
    if not tuning:
        return []
    if "recommended_damping_constant" not in tuning:
        return [("recommended damping constant", html.escape(tuning.get("error", "—")), "")]
    text = (
        f"{_num(tuning['recommended_damping_constant'])} "
        f"(bouncing margin {_num(tuning.get('bouncing_margin'), digits=3)}; limit "
        f"{_num(tuning.get('admissible_limit'))} N·s/m by {html.escape(str(tuning.get('binding')))}"
        f" at D = {_num(tuning.get('binding_diameter'), digits=3)} m)"
    )
    return [("recommended damping constant", text, "N·s/m")]


def _summary_html(result: Result) -> str:
    s = result.summary
    bouncing = bool(s.get("bouncing"))
    n_bounces = s.get("bounce_count", len(s.get("bounce_events", [])))
    verdict = (
        f'<span class="verdict bounce">bouncing: contact lost {n_bounces} time(s), '
        f"{_num(s.get('bounce_time_lost'), digits=3)} s in all</span>"
        if bouncing
        else '<span class="verdict contact">no bouncing: contact held</span>'
    )
    rows = [
        (
            "delta min / max (whole run, loaded)",
            f"{_num(s.get('delta_min'), 1e3)} / {_num(s.get('delta_max'), 1e3)}",
            "mm",
        ),
        ("delta min in the analysis window", _num(s.get("delta_min_window"), 1e3), "mm"),
        ("first touch", _num(s.get("first_touch"), digits=8), "s"),
        (
            "analysis window",
            " – ".join(_num(x, digits=8) for x in s.get("analysis_window", [])),
            "s",
        ),
        (
            "dominant frequencies of x_cw",
            ", ".join(
                f"{_num(f)} ({_num(a, 1e3, 3)} mm)"
                for f, a in zip(
                    s.get("dominant_frequencies_hz", []),
                    s.get("dominant_amplitudes_m", []),
                    strict=False,
                )
            )
            or "—",
            "Hz",
        ),
        (
            f"eigenfrequencies (damped, at t = {_num(s.get('eigen_time'), digits=8)} s)",
            ", ".join(
                f"{_num(f)} (ζ = {_num(z, digits=3)})"
                for f, z in zip(
                    s.get("eigenfrequencies_hz", []), s.get("damping_ratios", []), strict=False
                )
            )
            or html.escape(s.get("eigen_error", "—")),
            "Hz",
        ),
        *_loop_rows(s.get("damping_loop", {})),
        *_tuning_rows(s.get("tuning")),
        *(("warning", html.escape(w), "") for w in s.get("warnings", [])),
        ("time with the force limited", _num(s.get("force_limited_time")), "s"),
        ("wall time of the run", _num(result.stats.get("wall_time_s"), digits=3), "s"),
    ]
    body = "".join(
        f"<tr><th>{html.escape(k)}</th><td>{v}</td><td>{u}</td></tr>" for k, v, u in rows
    )
    sig_rows = []
    for name in s.get("peak", {}):
        row = SIGNALS.get(name)
        unit, scale = (row.shown, row.scale) if row else ("", 1.0)
        sig_rows.append(
            f"<tr><td>{name}</td><td class=num>{_num(s['peak'][name], scale)}</td>"
            f"<td class=num>{_num(s['peak_to_peak'].get(name), scale)}</td>"
            f"<td class=num>{_num(s['rms'].get(name), scale)}</td>"
            f"<td class=num>{_num(s.get('peak_dynamic', {}).get(name), scale)}</td>"
            f"<td class=num>{_num(s.get('rms_dynamic', {}).get(name), scale)}</td>"
            f"<td>{unit}</td></tr>"
        )
    events = "".join(
        f"<tr><td class=num>{_num(e['t_start'], digits=9)}</td>"
        f"<td class=num>{_num(e['t_end'], digits=9)}</td>"
        f"<td class=num>{_num(e['min_delta'], 1e3)}</td></tr>"
        for e in s.get("bounce_events", [])[:50]
    )
    more = n_bounces - min(50, len(s.get("bounce_events", [])))
    events_html = (
        "<h2>Bounce events</h2><table><tr><th>t_start [s]</th><th>t_end [s]</th>"
        f"<th>min delta [mm]</th></tr>{events}</table>"
        + (f"<p>… and {more} more (events.parquet lists all).</p>" if more > 0 else "")
        if events
        else ""
    )
    return (
        f"<p>{verdict}</p><div class=grid><table>{body}</table>"
        "<table><tr><th>signal (analysis window)</th><th>peak</th><th>peak-to-peak</th>"
        "<th>RMS</th><th>peak, mean removed</th><th>RMS, mean removed</th><th></th></tr>"
        f"{''.join(sig_rows)}</table></div>{events_html}"
    )


def _scenario_html(scenario: dict[str, Any]) -> str:
    rows = "".join(
        f"<tr><td><code>{html.escape(k)}</code></td><td class=num>{_value(v)}</td>"
        f"<td>{_unit_of(k, scenario)}</td></tr>"
        for k, v in _flatten(scenario)
    )
    return f"<table><tr><th>parameter</th><th>value (SI)</th><th>unit</th></tr>{rows}</table>"


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        os.fchmod(fd, default_mode(0o666))
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def figure_block(directory: Path, name: str, caption: str, png: bytes) -> str:
    """Write one figure beside the page and return its embedded ``<h2>``/``<img>`` block."""
    _atomic_write(directory / name, png)
    return _embedded(name, caption, png)


def _embedded(name: str, caption: str, png: bytes) -> str:
    b64 = base64.b64encode(png).decode("ascii")
    cap = html.escape(caption)
    return f'<h2>{cap}</h2><img alt="{cap}" title="{name}" src="data:image/png;base64,{b64}">'


def write_page(
    directory: Path, kind: str, scenario: dict[str, Any], summary_html: str, blocks: list[str]
) -> Path:
    """``report.html``: title, summary on top, the figure blocks, the scenario table (SI)."""
    name = html.escape(str(scenario.get("name", "scenario")))
    desc = html.escape(str(scenario.get("description", "")))
    kind = html.escape(kind)
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>contactroll {kind} — {name}</title><style>{_CSS}</style></head><body>"
        f"<h1>contactroll {kind}: {name}</h1><p class=sub>{desc}</p>"
        f"<h2>Summary</h2>{summary_html}"
        + "".join(blocks)
        + f"<h2>Scenario (SI)</h2>{_scenario_html(scenario)}</body></html>\n"
    )
    out = directory / REPORT
    _atomic_write(out, page.encode("utf-8"))
    return out


def figure_specs(result: Result) -> list[tuple[str, str, Callable[[Result], bytes | None]]]:
    """The report's figures of a result in page order: ``(file, title, draw)``, where
    ``draw(result)`` gives the PNG, or None where the figure does not apply."""
    from .figures import (
        displacement_figure,
        drive_figure,
        force_figure,
        spectrum_figure,
        window_figure,
    )
    from .state import state_figure
    from .winding import (
        bouncing_band_figure,
        spans_winding,
        spectrogram_figure,
        winding_envelope_figure,
    )

    specs = [
        ("displacements.png", "Displacements and penetration", displacement_figure),
        ("window.png", "The analysis window", window_figure),
        ("forces.png", "Forces", force_figure),
        ("drive.png", "Drive signals: displacement, speed, force", drive_figure),
        ("state.png", "Drive state machine", state_figure),
        ("spectrum.png", "Amplitude spectrum of x_cw (paper Fig. 6)", spectrum_figure),
    ]
    if spans_winding(result):  # over the diameter, the winder engineer's axis
        specs += [
            (
                "winding_envelope.png",
                "Over the winding: envelope of delta, nip force, x_cw",
                winding_envelope_figure,
            ),
            (
                "winding_bouncing.png",
                "Over the winding: time bouncing per diameter band",
                bouncing_band_figure,
            ),
            (
                "winding_spectrogram.png",
                "Over the winding: spectrogram of x_cw against the eigenfrequencies (Campbell)",
                spectrogram_figure,
            ),
        ]
    if result.nodes is not None:  # the distributed model: along the width
        from .distributed import distributed_figure_specs

        specs += distributed_figure_specs()
    return specs


def draw_figures(
    result: Result,
    directory: Path,
    specs: list[tuple[str, str, Callable[[Result], bytes | None]]] | None = None,
) -> list[tuple[str, str, bool]]:
    """Draw the figures (default: :func:`figure_specs`) into ``directory`` as PNG files;
    ``(file, title, drawn)`` of each, in order."""
    out = []
    for name, title, draw in figure_specs(result) if specs is None else specs:
        png = draw(result)
        if png is not None:
            _atomic_write(Path(directory) / name, png)
        out.append((name, title, png is not None))
    return out


def write_report(
    result: Result, directory: str | os.PathLike[str], drawer: Drawer | None = None
) -> Path:
    """Write ``report.html`` and its PNGs into a directory.

    Parameters
    ----------
    result : Result
        A result with its summary.
    directory : path
        Existing directory (a result directory, or the temporary one of an atomic save).
    drawer : Drawer, optional
        Draws the figures in processes of its own (:mod:`contactroll.report.drawer`); without
        it, or if it fails, the figures are drawn here.

    Returns
    -------
    Path
        The path of ``report.html``.
    """
    from .drawer import DrawerError

    d = Path(directory)
    drawn = None
    if drawer is not None:
        try:
            drawn = drawer.draw(d, result)
        except DrawerError:
            drawn = None  # drawn here instead: the same figures, or the error they raise
    if drawn is None:
        drawn = draw_figures(result, d)
    blocks = []
    for name, title, ok in drawn:
        if not ok:
            if name == "spectrum.png":
                blocks.append(f"<h2>{title}</h2><p>No spectrum: too few uniform samples.</p>")
            continue
        blocks.append(_embedded(name, title, (d / name).read_bytes()))
    return write_page(d, "report", result.scenario, _summary_html(result), blocks)
