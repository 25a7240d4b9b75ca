"""The report is one self-contained HTML page with its PNGs beside it."""

import re

import pytest

from contactroll import simulate
from contactroll.report import write_report

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def bouncing_result(tmp_path_factory):
    from conftest import DATA

    from contactroll import load_scenario

    sc = load_scenario(DATA / "small-winder.toml").with_changes({"excitation[0].amplitude": "8 kN"})
    return simulate(sc)


def test_report_is_self_contained_with_pngs_beside_it(tmp_path, bouncing_result):
    path = write_report(bouncing_result, tmp_path)
    html = path.read_text(encoding="utf-8")
    for name in ("displacements.png", "forces.png", "drive.png", "spectrum.png"):
        assert (tmp_path / name).read_bytes().startswith(PNG_MAGIC)
    srcs = re.findall(r'src="([^"]*)"', html)
    assert len(srcs) == 4 and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert not re.search(r'(href|src)="(https?:|//)', html)  # nothing fetched from outside


def test_report_shows_summary_and_scenario(tmp_path, bouncing_result):
    html = write_report(bouncing_result, tmp_path).read_text(encoding="utf-8")
    assert "bouncing: contact lost" in html
    assert "Bounce events" in html
    assert "<code>drive.damping_constant</code>" in html and "N·s/m" in html
    assert "<code>excitation[0].amplitude</code>" in html
    assert "eigenfrequencies" in html


def test_a_short_analysis_window_of_a_long_run_gets_its_own_figure(tmp_path):
    import numpy as np

    from contactroll import Result

    t = np.arange(0.0, 100.0, 1e-2)
    cols = {"t": t, "x_cw": 1e-4 * np.sin(2 * np.pi * 10 * t), "delta": 2e-5 + 0 * t}
    summary = {"analysis_window": [10.0, 14.0], "bounce_events": []}
    write_report(Result(cols, summary=summary, scenario={"name": "long"}), tmp_path)
    assert (tmp_path / "window.png").read_bytes().startswith(PNG_MAGIC)
    write_report(Result(cols, summary={"analysis_window": [0.0, 100.0]}), tmp_path / "")


def test_binned_envelope_keeps_every_min_and_max_of_the_raw_data():
    import numpy as np

    from contactroll.report.envelope import bin_starts, minmax_bins, plot_envelope

    rng = np.random.default_rng(7)
    for n in (10_001, 123_457):
        t = np.arange(n) * 0.01
        t[n // 3 :] += 50.0  # a gap between two recording windows
        x = rng.standard_normal(n)
        x[-1] = 9.0  # the very last sample is the largest
        x[0] = -9.0
        breaks = np.array([n // 3])
        starts = bin_starts(n, 997, breaks)
        lo, hi = minmax_bins(x, starts)
        bounds = np.append(starts, n)
        for i in range(len(starts)):
            chunk = x[bounds[i] : bounds[i + 1]]
            assert lo[i] == chunk.min() and hi[i] == chunk.max()
        assert n // 3 in starts  # no bin spans the gap
        tp, xp = plot_envelope(t, x, bins=997)
        assert xp.size <= 2 * 997 + 4
        assert np.nanmax(xp) == 9.0 and np.nanmin(xp) == -9.0
        assert np.isnan(xp).sum() == 1  # the line breaks once, at the gap
        # the drawn line is the bins' minima and maxima, in order
        assert np.array_equal(xp[~np.isnan(xp)], np.column_stack([lo, hi]).ravel())


def test_thousands_of_bounce_events_shade_as_a_few_merged_bands():
    import numpy as np

    from contactroll.report.envelope import merge_intervals

    a = np.arange(0.0, 100.0, 0.1)
    b = a + 0.05
    s, e = merge_intervals(a, b, min_gap=0.06)  # gaps of 0.05 are below a pixel
    assert list(s) == [0.0] and e[0] == pytest.approx(99.95)
    s, e = merge_intervals(a, b, min_gap=0.0)
    assert s.size == 1000


@pytest.fixture(scope="module")
def winding_result():
    """A fast-growing roll: 8 s from the empty core, D 0.30 -> 0.54 m."""
    from conftest import DATA

    from contactroll import load_scenario

    sc = load_scenario(DATA / "small-winder.toml").with_changes(
        {
            "time.start": 0.0,
            "time.end": 8.0,
            "time.analysis_window": [4.0, 8.0],
            "winding.film_thickness": "1 mm",
            "winding.speed": "20 m/s",
            "excitation[0].start": 0.0,
            "excitation[0].amplitude": "9 kN",
            "schedule[0].time": 4.0,
        }
    )
    return simulate(sc)


def test_report_of_a_run_spanning_a_diameter_change_draws_it_over_the_diameter(
    tmp_path, winding_result
):
    from contactroll.report.winding import spans_winding

    assert spans_winding(winding_result)
    assert winding_result.summary["bounce_count"] > 0
    html = write_report(winding_result, tmp_path).read_text(encoding="utf-8")
    for name in ("winding_envelope.png", "winding_bouncing.png", "winding_spectrogram.png"):
        assert (tmp_path / name).read_bytes().startswith(PNG_MAGIC), name
        assert f'title="{name}"' in html
    assert "no modal sweep" not in html


def test_a_run_at_one_diameter_has_no_winding_figures(tmp_path, bouncing_result):
    from contactroll.report.winding import spans_winding

    assert not spans_winding(bouncing_result)
    write_report(bouncing_result, tmp_path)
    assert not (tmp_path / "winding_envelope.png").exists()


def test_report_gives_the_dynamic_part_and_delta_min_of_the_window(tmp_path, bouncing_result):
    write_report(bouncing_result, tmp_path)
    page = (tmp_path / "report.html").read_text()
    assert "delta min in the analysis window" in page
    assert "peak, mean removed" in page and "RMS, mean removed" in page


def test_the_drawer_draws_the_same_report_as_the_command_s_own_process(tmp_path, bouncing_result):
    """`contactroll simulate` draws the figures in a forked drawer (two processes): the page
    and every PNG equal those drawn in process, byte for byte."""
    from contactroll.report.drawer import Drawer

    here, there = tmp_path / "here", tmp_path / "there"
    bouncing_result.save(here, extra_writers=[write_report])
    drawer = Drawer()
    try:
        bouncing_result.save(there, extra_writers=[lambda r, d: write_report(r, d, drawer)])
    finally:
        drawer.close()
    names = sorted(p.name for p in here.iterdir() if p.suffix in (".png", ".html"))
    assert "drive.png" in names and "report.html" in names
    assert sorted(p.name for p in there.iterdir() if p.suffix in (".png", ".html")) == names
    for name in names:
        assert (there / name).read_bytes() == (here / name).read_bytes(), name


def test_a_failed_drawer_leaves_the_figures_to_the_command(tmp_path, bouncing_result):
    """A drawer that cannot draw (here: into a folder that is not there) says so; the report
    is then drawn in process, complete."""
    from contactroll.report.drawer import Drawer, DrawerError

    drawer = Drawer()
    try:
        with pytest.raises(DrawerError, match="No such file or directory"):
            drawer.draw(tmp_path / "missing", bouncing_result)
    finally:
        drawer.close()
    with pytest.raises(DrawerError, match="used or closed"):
        drawer.draw(tmp_path, bouncing_result)
    write_report(bouncing_result, tmp_path, drawer)
    assert (tmp_path / "drive.png").read_bytes().startswith(PNG_MAGIC)


def test_an_unused_drawer_is_ended_by_close():
    import os
    import time

    from contactroll.report.drawer import Drawer

    drawer = Drawer()
    pid = drawer._pid
    started = time.perf_counter()
    drawer.close()
    assert time.perf_counter() - started < 5.0
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)  # ended and reaped: no zombie left


def test_the_report_of_two_drives_gives_the_in_phase_and_the_rocking_loop(tmp_path):
    import math

    import numpy as np

    from contactroll import Result

    loop = {
        "time": 3502.0,
        "damping_constant": 5000.0,
        "critical_damping_constant": 1.62e6,
        "gain_margin_db": 50.2,
        "phase_margin_deg": math.inf,
        "rocking_damping": 50000.0,
        "critical_rocking_damping": 1.6e6,
        "rocking_gain_margin_db": 30.1,
        "rocking_phase_margin_deg": 88.7,
    }
    t = np.linspace(3500.0, 3501.0, 50)
    cols = {"t": t, "x_cw": 1e-5 * np.sin(20 * t), "delta": np.full(50, 1e-4)}
    write_report(Result(cols, summary={"damping_loop": loop}, scenario={"name": "two"}), tmp_path)
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "in-phase damping loop at t = 3502 s" in page
    assert "rocking damping loop at t = 3502 s" in page
    assert "B_L 5e+04 of critical 1.6e+06 N·s/m; gain margin 30.1 dB, phase margin 88.7°" in page
