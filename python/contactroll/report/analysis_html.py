"""The self-contained HTML page of an analysis (``contactroll analyse ... --report``): a summary
on top, then the figures (embedded, also written beside the page), then the scenario table."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .html import _CSS, _atomic_write, _scenario_html

__all__ = ["write_analysis_report"]


def write_analysis_report(
    directory: Path,
    title: str,
    summary: Sequence[tuple[str, str]],
    figures: Sequence[tuple[str, str, bytes]],
    scenario: dict[str, Any],
    notes: Sequence[str] = (),
) -> Path:
    """Write ``report.html`` into ``directory``.

    Parameters
    ----------
    summary : sequence of (label, value)
        The lines of the summary block, most important first.
    figures : sequence of (file name, caption, PNG bytes)
    scenario : dict
        The scenario in SI, shown as a table.
    notes : sequence of str
        Paragraphs of reasoning shown under the summary (e.g. why a B_L is recommended).
    """
    rows = "".join(
        f"<tr><td>{html.escape(k)}</td><td class=num>{html.escape(v)}</td></tr>" for k, v in summary
    )
    blocks = []
    for name, caption, png in figures:
        _atomic_write(directory / name, png)
        b64 = base64.b64encode(png).decode("ascii")
        cap = html.escape(caption)
        blocks.append(
            f'<h2>{cap}</h2><img alt="{cap}" title="{name}" src="data:image/png;base64,{b64}">'
        )
    notes_html = "".join(f"<p>{html.escape(n)}</p>" for n in notes)
    name = html.escape(str(scenario.get("name", "scenario")))
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>contactroll — {html.escape(title)} — {name}</title><style>{_CSS}</style></head>"
        f"<body><h1>contactroll {html.escape(title)}: {name}</h1>"
        f"<p class=sub>{html.escape(str(scenario.get('description', '')))}</p>"
        f"<h2>Summary</h2><table>{rows}</table>{notes_html}"
        + "".join(blocks)
        + f"<h2>Scenario (SI)</h2>{_scenario_html(scenario)}</body></html>\n"
    )
    out = directory / "report.html"
    _atomic_write(out, page.encode("utf-8"))
    return out
