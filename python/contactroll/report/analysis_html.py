"""The self-contained HTML page of an analysis (``contactroll analyse ... --report``): a summary
on top, then the figures (embedded, also written beside the page), then the scenario table."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .html import figure_block, write_page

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
    notes_html = "".join(f"<p>{html.escape(n)}</p>" for n in notes)
    blocks = [figure_block(directory, name, caption, png) for name, caption, png in figures]
    return write_page(directory, title, scenario, f"<table>{rows}</table>{notes_html}", blocks)
