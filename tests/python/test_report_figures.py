"""The report's figures say what they show: no legend over a curve, signals that differ told
apart, the vibration of a growing roll visible beside its retreat."""

from __future__ import annotations

import numpy as np
import pytest

from contactroll import Result
from contactroll.report import figures


@pytest.fixture
def drawn(monkeypatch):
    """The matplotlib figures a figure function draws, kept instead of encoded."""
    kept = []

    def keep(fig):
        fig.canvas.draw()
        kept.append(fig)
        return b""

    monkeypatch.setattr(figures, "_png", keep)
    return kept


def _winding_result(seconds: float = 200.0) -> Result:
    """A growing roll: the contact roll retreats 5 mm and vibrates ±0.05 mm at 10 Hz."""
    t = np.arange(0.0, seconds, 1e-3)
    radius = 0.3 + 5e-3 * t / seconds
    vib = 5e-5 * np.sin(2 * np.pi * 10 * t)
    cols = {
        "t": t,
        "radius": radius,
        "x_cw": radius - radius[0] + vib,
        "x_w": 0 * t,
        "delta": 2e-5 + 0 * t,
        "speed_act": 5e-3 / seconds + 2 * np.pi * 10 * 5e-5 * np.cos(2 * np.pi * 10 * t),
        "diff_speed": 2 * np.pi * 10 * 5e-5 * np.cos(2 * np.pi * 10 * t),
        "f_mot": 3000 + 50 * np.sin(2 * np.pi * 10 * t),
    }
    return Result(cols, summary={"analysis_window": [0.0, seconds]}, scenario={})


def _overlaps(bbox, boxes) -> bool:
    return any(bbox.overlaps(b) for b in boxes)


def test_drive_figure_has_no_legend_over_a_curve_and_tells_the_speeds_apart(drawn):
    figures.drive_figure(_winding_result())
    (fig,) = drawn
    axes = fig.axes
    for ax in axes:
        legend = ax.get_legend()
        if legend is not None:  # a legend may only sit where no axes draws
            box = legend.get_window_extent()
            assert not _overlaps(box, [a.get_window_extent() for a in axes])
    # speed_act and diff_speed differ by the slow retreat only: each gets its own panel.
    speed = [ax for ax in axes if "speed_act" in ax.get_ylabel()]
    diff = [ax for ax in axes if "diff_speed" in ax.get_ylabel()]
    assert len(speed) == len(diff) == 1 and speed[0] is not diff[0]
    assert any("f_mot" in ax.get_ylabel() for ax in axes)


def test_displacement_figure_of_a_growing_roll_shows_the_vibration_beside_the_retreat(drawn):
    figures.displacement_figure(_winding_result())
    (fig,) = drawn
    dynamic = [ax for ax in fig.axes if "ΔR_W" in ax.get_ylabel()]
    assert len(dynamic) == 1
    (line,) = dynamic[0].get_lines()
    # The plotted dynamic part is the ±0.05 mm vibration, not the 5 mm retreat.
    assert np.ptp(line.get_ydata()) == pytest.approx(0.1, rel=0.05)


def test_displacement_figure_at_one_diameter_has_no_dynamic_panel(drawn):
    t = np.arange(0.0, 4.0, 1e-3)
    cols = {"t": t, "radius": 0.3 + 0 * t, "x_cw": 1e-4 * np.sin(62.8 * t), "delta": 1e-5 + 0 * t}
    figures.displacement_figure(Result(cols, summary={}, scenario={}))
    (fig,) = drawn
    assert len(fig.axes) == 2


def test_stability_figure_tells_the_delays_apart_and_names_the_users_drive(monkeypatch):
    from contactroll.analysis import plots_stability

    kept = []
    monkeypatch.setattr(plots_stability, "_png", lambda fig: kept.append(fig) or b"")
    table = {
        "t": 3502.0,
        "sample_time": [62.5e-6, 125e-6, 250e-6],
        "delay": [0, 1],
        "bandwidth": [1000.0, float("inf")],
        "critical_damping_constant": np.geomspace(1e6, 2e7, 12).reshape(3, 2, 2),
    }
    plots_stability.critical_damping_figure(
        table, marks={"scenario B_L": 5000.0}, drive=(125e-6, 1, 1000.0)
    )
    (fig,) = kept
    fig.canvas.draw()
    (ax,) = fig.axes
    legends = [a for a in ax.get_children() if a.__class__.__name__ == "Legend"]
    texts = {
        t.get_text(): h
        for leg in legends
        for t, h in zip(leg.texts, leg.legend_handles, strict=True)
    }
    assert not any("shipped" in t for t in texts)
    assert any(t.startswith("this scenario's drive") for t in texts)
    one, none = texts["one-sample delay"], texts["no delay"]
    assert one.get_linestyle() != none.get_linestyle()
    assert one.get_marker() != none.get_marker()  # a short handle shows the marker, not dashes
    for leg in legends:  # beside the axes: over no curve and no reference line
        assert not leg.get_window_extent().overlaps(ax.get_window_extent())
