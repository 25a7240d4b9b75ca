"""The twin against an independent OPC UA client: node-opcua (tests/opcua, from npm)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("asyncua")

from twin_support import PASSWORDS, TwinThread, client_certificate, twin_config  # noqa: E402

from contactroll.twin.users import AuditLog  # noqa: E402

NODE_DIR = Path(__file__).resolve().parents[1] / "opcua"
pytestmark = pytest.mark.skipif(
    shutil.which("node") is None or not (NODE_DIR / "node_modules").is_dir(),
    reason="node-opcua not installed (make twin-deps)",
)
RAMP = 2000.0  # N/s: 3000 -> 3600 N in 0.3 s


@pytest.fixture(scope="module")
def twin(tmp_path_factory, request):
    from contactroll import load_scenario

    tmp = tmp_path_factory.mktemp("node")
    scenario = load_scenario(request.config.rootpath / "tests/python/data/small-winder.toml")
    core = scenario.to_core_config()
    core["excitation"] = []  # a quiet winder: the contact force is the pressing force
    core["drive"]["force_ramp"] = RAMP
    t = TwinThread(core, twin_config(tmp / "state", anonymous="read-only"))
    t.cert = client_certificate(tmp / "certs", "node")
    t.trust(t.cert[0])
    t.tmp = tmp
    yield t
    t.stop()


def _node_client(twin, sessions: dict[str, dict]) -> dict[str, dict]:
    """Run the ``sessions`` one after the other in one node process; their results."""
    cert, key = twin.cert
    spec = {
        "url": twin.url,
        "applicationUri": "urn:contactroll:test:node",
        "cert": str(cert.with_name("node.cert.pem")),
        "key": str(key),
        "pki": str(twin.tmp / "pki-node"),
        "serverCert": str(twin.config.state_dir / "pki/own/cert.der"),
        "sessions": sessions,
    }
    path = twin.tmp / "node-spec.json"
    path.write_text(json.dumps(spec))
    done = subprocess.run(
        ["node", str(NODE_DIR / "client.js"), str(path)],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=NODE_DIR,
    )
    lines = [x for x in done.stdout.splitlines() if x.startswith("{")]
    assert lines, f"node client printed nothing: {done.stdout[-500:]} {done.stderr[-500:]}"
    return json.loads(lines[-1])


def _wait_for(node: str, value: float, tol: float) -> dict:
    return {"op": "waitFor", "node": node, "value": value, "tol": tol, "timeout": 10}


def test_node_opcua_writes_set_points_and_reads_them_followed_others_are_refused(twin):
    alice, victor = PASSWORDS["alice"], PASSWORDS["victor"]
    results = _node_client(
        twin,
        {
            "operator": {
                "user": "alice",
                "password": alice,
                "steps": [
                    {"op": "write", "node": "DampingConstant.SetValue", "value": 9000.0},
                    {"op": "write", "node": "NipForce.SetValue", "value": 3600.0},
                    _wait_for("NipForce.ActualValue", 3600.0, 1e-6),
                    _wait_for("ContactForce", 3600.0, 36.0),
                    {"op": "read", "node": "DampingConstant.ActualValue"},
                    {"op": "write", "node": "NipForce.SetValue", "value": 1e7},
                    {"op": "read", "node": "NipForce.SetValue"},
                ],
            },
            "viewer": {
                "user": "victor",
                "password": victor,
                "steps": [
                    {"op": "read", "node": "ContactForce"},
                    {"op": "write", "node": "NipForce.SetValue", "value": 1000.0},
                ],
            },
            "anonymous": {
                "steps": [
                    {"op": "read", "node": "WoundRollRadius"},
                    {"op": "write", "node": "DampingConstant.SetValue", "value": 1.0},
                ],
            },
            "unsecured": {
                "user": "alice",
                "password": alice,
                "security": "None",
                "forgeNoneEndpoint": True,
                "steps": [{"op": "read", "node": "ContactForce"}],
            },
            "pss": {
                "user": "alice",
                "password": alice,
                "policy": "Aes256_Sha256_RsaPss",
                "steps": [{"op": "read", "node": "State"}],
            },
        },
    )
    operator, viewer, anonymous = results["operator"], results["viewer"], results["anonymous"]
    unsecured, pss = results["unsecured"], results["pss"]
    assert operator["connected"], operator
    s = operator["steps"]
    assert [x["status"] for x in s[:2]] == ["Good", "Good"]
    # The drives ramp 600 N at 2000 N/s: 0.3 s, plus the 20 Hz publishing and the polling.
    assert s[2]["status"] == "Good" and s[2]["after_s"] < 600 / RAMP + 2.0, s[2]
    assert s[3]["status"] == "Good", s[3]
    assert s[4]["value"] == 9000.0
    assert s[5]["status"] == "BadOutOfRange"
    assert s[6]["value"] == 3600.0, "refused, not clamped"

    assert viewer["connected"] and viewer["steps"][0]["status"] == "Good"
    assert viewer["steps"][1]["status"] == "BadUserAccessDenied"
    assert anonymous["connected"] and anonymous["steps"][0]["value"] > 0
    assert anonymous["steps"][1]["status"] == "BadUserAccessDenied"
    assert not unsecured["connected"], unsecured
    assert "End point must exist" not in unsecured["error"], "refused by the server"
    assert pss["connected"] and pss["steps"][0]["value"] == "Pressing", pss

    log = [
        (e["user"], e["node"], e["new"], e["result"])
        for e in AuditLog(twin.config.state_dir / "audit.jsonl").entries()
    ]
    assert ("alice", "NipForce.SetValue", 3600.0, "Good") in log
    assert ("alice", "NipForce.SetValue", 1e7, "BadOutOfRange") in log
    assert ("victor", "NipForce.SetValue", 1000.0, "BadUserAccessDenied") in log
    assert ("anonymous", "DampingConstant.SetValue", 1.0, "BadUserAccessDenied") in log


def _slope(points: list[list[float]], lo: float, hi: float) -> tuple[float, int]:
    """Least-squares rate (per simulated second) of the traced values strictly between lo and
    hi (inside the ramp), and how many distinct samples it rests on."""
    inner = sorted({t: v for t, v in points if lo < v < hi}.items())
    n = len(inner)
    assert n >= 4, f"{n} samples inside the ramp: {points}"
    mt = sum(t for t, _ in inner) / n
    mv = sum(v for _, v in inner) / n
    num = sum((t - mt) * (v - mv) for t, v in inner)
    return num / sum((t - mt) ** 2 for t, _ in inner), n


def test_node_opcua_writes_the_ramps_and_the_actual_force_follows_at_the_written_rates(twin):
    up, down = 5000.0, 1500.0  # N/s; the fixture's drive.force_ramp is 2000 N/s
    results = _node_client(
        twin,
        {
            "operator": {
                "user": "alice",
                "password": PASSWORDS["alice"],
                "steps": [
                    {"op": "write", "node": "NipForce.SetValue", "value": 3600.0},
                    _wait_for("NipForce.ActualValue", 3600.0, 1e-6),
                    {"op": "write", "node": "NipForce.SetRampUp", "value": up},
                    {"op": "write", "node": "NipForce.SetRampDown", "value": down},
                    _wait_for("NipForce.SetRampUp", up, 0.0),
                    {"op": "write", "node": "NipForce.SetValue", "value": 6600.0},
                    {"op": "trace", "node": "NipForce.ActualValue", "seconds": 1.2},
                    {"op": "write", "node": "NipForce.SetValue", "value": 5100.0},
                    {"op": "trace", "node": "NipForce.ActualValue", "seconds": 1.6},
                    {"op": "write", "node": "NipForce.SetRampUp", "value": -1.0},
                    {"op": "read", "node": "NipForce.SetRampUp"},
                ],
            },
            "viewer": {
                "user": "victor",
                "password": PASSWORDS["victor"],
                "steps": [{"op": "write", "node": "NipForce.SetRampDown", "value": 100.0}],
            },
        },
    )
    s = results["operator"]["steps"]
    assert results["operator"]["connected"], results["operator"]
    assert [x["status"] for x in s[2:4]] == ["Good", "Good"], s
    assert s[4]["status"] == "Good" and s[4]["value"] == up, s[4]
    rise, n_rise = _slope(s[6]["points"], 3700.0, 6500.0)
    fall, n_fall = _slope(s[8]["points"], 5200.0, 6500.0)
    print(f"rise {rise:.1f} N/s over {n_rise} samples, fall {fall:.1f} N/s over {n_fall}")
    # rate·t: the ActualValue moves at the written rates (20 Hz publishing: whole samples).
    assert rise == pytest.approx(up, rel=0.02)
    assert fall == pytest.approx(-down, rel=0.02)
    assert s[6]["points"][-1][1] == 6600.0 and s[8]["points"][-1][1] == 5100.0
    assert s[9]["status"] == "BadOutOfRange" and s[10]["value"] == up, "refused, kept"
    assert results["viewer"]["steps"][0]["status"] == "BadUserAccessDenied"
    log = [
        (e["user"], e["node"], e["new"], e["result"])
        for e in AuditLog(twin.config.state_dir / "audit.jsonl").entries()
    ]
    assert ("alice", "NipForce.SetRampUp", up, "Good") in log
    assert ("alice", "NipForce.SetRampUp", -1.0, "BadOutOfRange") in log
    assert ("victor", "NipForce.SetRampDown", 100.0, "BadUserAccessDenied") in log
