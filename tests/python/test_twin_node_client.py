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
