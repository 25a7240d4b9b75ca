"""The report's figures of a distributed result: the line-load distribution along the width,
the envelope of the node displacements, and the mode shapes (in-phase and rocking)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..result import Result
from .figures import _png, subplots

__all__ = ["distributed_figure_specs"]


def _window(result: Result) -> np.ndarray:
    """Rows of the node data inside the analysis window (all if it holds none)."""
    t = result.nodes["t"]
    w = (result.scenario.get("time") or {}).get("analysis_window")
    if not w:
        return np.ones(len(t), dtype=bool)
    m = (t >= w[0]) & (t <= w[1])
    return m if m.any() else np.ones(len(t), dtype=bool)


def line_load_figure(result: Result) -> bytes:
    n = result.nodes
    m = _window(result)
    q = n["line_load"][m]
    fig, ax = subplots(figsize=(7.5, 3.2))
    ax.fill_between(n["y"], q.min(axis=0), q.max(axis=0), alpha=0.3, label="range")
    ax.plot(n["y"], q.mean(axis=0), label="mean")
    ax.set_xlabel("y (m), tending side at 0")
    ax.set_ylabel("line load q (N/m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def envelope_figure(result: Result) -> bytes:
    n = result.nodes
    m = _window(result)
    fig, ax = subplots(figsize=(7.5, 3.4))
    for key, label in (("contact_roll", "contact roll"), ("mill_roll", "mill roll")):
        x = 1e3 * n[key][m]
        ax.fill_between(n["y"], x.min(axis=0), x.max(axis=0), alpha=0.3, label=label)
    ax.set_xlabel("y (m), tending side at 0")
    ax.set_ylabel("displacement from the start (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def _mode_shapes_figure(result: Result) -> bytes | None:
    """The mode shapes (in-phase and rocking) of the echoed scenario; None if the modes
    cannot be computed from it."""
    from ..analysis.distributed_modal import _figure, distributed_modes
    from ..scenario import Scenario, ScenarioError

    try:
        return _png(_figure(distributed_modes(Scenario.from_dict(result.scenario))))
    except (ScenarioError, ValueError, ArithmeticError):
        return None


def distributed_figure_specs() -> list[tuple[str, str, Callable[[Result], bytes | None]]]:
    """(file, title, draw) of the distributed figures (:func:`..html.figure_specs`)."""
    return [
        ("line_load.png", "Line load along the width (analysis window)", line_load_figure),
        ("node_envelope.png", "Envelope of the node displacements", envelope_figure),
        ("mode_shapes.png", "Mode shapes: in-phase and rocking", _mode_shapes_figure),
    ]
