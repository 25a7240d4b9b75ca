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
