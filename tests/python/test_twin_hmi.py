"""The twin's web HMI: login, roles, the one write path; in Debian's chromium (driven by
playwright with the system executable) the trends and values update and a damping change
shows."""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
httpx = pytest.importorskip("httpx")

from twin_support import PASSWORDS, TwinThread, twin_config  # noqa: E402

from contactroll.twin.hmi import UPLOT  # noqa: E402
from contactroll.twin.users import AuditLog  # noqa: E402

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
DOCS = Path(__file__).resolve().parents[2] / "docs" / "images"


@pytest.fixture(scope="module")
def twin(tmp_path_factory, request):
    from contactroll import load_scenario

    tmp = tmp_path_factory.mktemp("hmi")
    scenario = load_scenario(request.config.rootpath / "tests/python/data/small-winder.toml")
    core = scenario.to_core_config()
    core["excitation"][0]["start"] = core["time"]["start"]  # trends that move from the start
    t = TwinThread(core, twin_config(tmp / "state", hmi=True))
    yield t
    t.stop()


def _login(twin, user: str | None) -> httpx.Client:
    c = httpx.Client(base_url=twin.running.hmi.url, timeout=20)
    if user is not None:
        r = c.post("/api/login", json={"username": user, "password": PASSWORDS[user]})
        assert r.status_code == 200, r.text
    return c


def test_without_a_session_only_the_login_page_is_served(twin):
    assert twin.running.hmi.url.startswith("http://127.0.0.1:"), "127.0.0.1 unless configured"
    c = _login(twin, None)
    assert 'id="login"' in c.get("/").text
    r = c.post("/api/write", json={"node": "DampingConstant.SetValue", "value": 1.0})
    assert r.status_code == 401
    assert c.post("/api/login", json={"username": "alice", "password": "no"}).status_code == 401


def test_a_viewer_may_not_write_and_the_refusal_is_logged(twin):
    c = _login(twin, "victor")
    r = c.post("/api/write", json={"node": "NipForce.SetValue", "value": 2500.0})
    assert r.json()["status"] == "BadUserAccessDenied"
    last = AuditLog(twin.config.state_dir / "audit.jsonl").entries()[-1]
    assert (last["user"], last["via"], last["result"]) == ("victor", "hmi", "BadUserAccessDenied")


def test_an_operator_write_out_of_range_and_a_command_the_state_refuses_are_refused(twin):
    c = _login(twin, "alice")
    r = c.post("/api/write", json={"node": "DampingConstant.SetValue", "value": -3.0})
    assert r.json()["status"] == "BadOutOfRange"
    r = c.post("/api/command", json={"name": "Approach"})
    assert r.json() == {
        "status": "BadInvalidState",
        "message": "Approach: refused in the state Pressing",
    }
    form = c.post("/api/write", data={"node": "NipForce.SetValue", "value": "1"})
    assert form.status_code == 415, "only JSON: a cross-site form cannot write"


def test_the_chart_library_is_served_locally():
    assert (UPLOT / "uPlot.iife.min.js").is_file(), "uPlot missing: make hmi-assets"
    html = (UPLOT.parents[2] / "index.html").read_text()
    assert 'src="/static/uPlot.iife.min.js"' in html and "http" not in html


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="chromium not installed (make twin-deps)")
def test_the_hmi_shows_the_state_the_fault_with_its_reaction_its_alarm_and_the_ramps(
    small_scenario, tmp_path
):
    import json

    from contactroll.twin.hmi import HmiServer
    from contactroll.twin.twin import Twin
    from contactroll.twin.users import User, Users

    core = small_scenario.to_core_config()
    core["operation"] = {"watchdog_time": 0.05}  # a silent writer trips it after 50 ms
    twin = Twin(core, AuditLog(tmp_path / "audit.jsonl"))
    hmi = HmiServer(twin, Users({}))
    operator = User("alice", "operator")
    assert twin.write("NipForce.SetRampDown", 1500.0, operator, "test").good
    twin.sim.step(round(0.1 / twin.sample_time))
    m = json.loads(hmi.message())
    assert (m["state"], m["fault"], m["reaction"]) == ("Fault", "set_point_watchdog", "hold_force")
    assert m["alarms"] == ["DriveFault set_point_watchdog raised (reaction hold_force)"]
    assert m["ramps"]["NipForce.SetRampDown"] == 1500.0
    assert m["ramps"]["DampingConstant.SetRampUp"] is None, "inf (a step) is sent as null"
    assert twin.command("Acknowledge", operator, "test").good
    twin.sim.step(8)
    m = json.loads(hmi.message())
    assert (m["state"], m["fault"], m["alarms"]) == ("Pressing", "none", [])
    assert "DriveFault set_point_watchdog cleared (reaction hold_force)" in [
        e["message"] for e in m["events"]
    ]


def test_in_chromium_an_operator_logs_in_changes_the_damping_and_sees_it(twin, tmp_path):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.set_default_timeout(30_000)
            page.goto(twin.running.hmi.url)
            page.fill("#username", "alice")
            page.fill("#password", PASSWORDS["alice"])
            page.click("#submit")
            page.wait_for_selector("#chart-delta canvas")
            page.wait_for_function("charts.delta.data[0].length > 20")
            first_t = float(page.inner_text("#v-t"))
            points = page.evaluate("charts.force.data[0].length")
            page.select_option("#in-ramp-node", "NipForce.SetRampUp")
            page.fill("#in-ramp", "5000")
            page.click("#set-ramp")
            page.wait_for_function(
                "document.getElementById('r-NipForce.SetRampUp').textContent === '5000'"
            )
            page.fill("#in-damping", "15000")
            page.click("#set-damping")
            page.wait_for_function(
                "document.getElementById('v-damping_constant').textContent === '15000'"
            )
            assert "done" in page.inner_text("#message")
            time.sleep(1.0)
            assert float(page.inner_text("#v-t")) > first_t, "the values update"
            last_t = page.evaluate("charts.force.data[0].at(-1)")
            assert last_t > first_t and page.evaluate("charts.force.data[0].length") >= points
            # 10–20 Hz: the latest time shown advances at least 10 times in a second.
            seen = set()
            started = time.monotonic()
            while time.monotonic() - started < 1.0:
                seen.add(page.inner_text("#v-t"))
                time.sleep(0.02)
            assert len(seen) >= 10, f"{len(seen)} updates in a second"
            shot = tmp_path / "twin-hmi.png"
            page.screenshot(path=str(shot))
            assert shot.stat().st_size > 10_000
            if os.environ.get("CONTACTROLL_DOCS_SCREENSHOT"):
                DOCS.mkdir(parents=True, exist_ok=True)
                shutil.copy(shot, DOCS / "twin-hmi.png")
        finally:
            browser.close()
    entry = AuditLog(twin.config.state_dir / "audit.jsonl").entries()[-1]
    assert (entry["user"], entry["via"], entry["node"], entry["new"], entry["result"]) == (
        "alice",
        "hmi",
        "DampingConstant.SetValue",
        15000,
        "Good",
    )
