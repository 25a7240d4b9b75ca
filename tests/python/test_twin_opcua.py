"""The twin's OPC UA server: the address space, roles, the audit log and one test per hole
that stock asyncua 2.1 leaves open (probed here with asyncua's own client, which can be made
to misbehave; the independent client is node-opcua, test_twin_node_client.py)."""

from __future__ import annotations

import asyncio
import math
import time

import pytest

pytest.importorskip("asyncua")

from asyncua import Client, ua  # noqa: E402
from asyncua.crypto import security_policies as sp  # noqa: E402
from twin_support import PASSWORDS, TwinThread, client_certificate, twin_config  # noqa: E402

from contactroll.twin.users import AuditLog  # noqa: E402

TIMEOUT = 20


@pytest.fixture(scope="module")
def twin(tmp_path_factory, request):
    from contactroll import load_scenario

    tmp = tmp_path_factory.mktemp("twin")
    scenario = load_scenario(request.config.rootpath / "tests/python/data/small-winder.toml")
    t = TwinThread(scenario.to_core_config(), twin_config(tmp / "state", max_nodes_per_request=500))
    t.certs = {name: client_certificate(tmp / "certs", name) for name in ("trusted", "other")}
    t.trust(t.certs["trusted"][0])
    yield t
    t.stop()


def _run(coro):
    return asyncio.run(asyncio.wait_for(coro, TIMEOUT))


def _client(
    twin,
    user="alice",
    cert="trusted",
    policy=sp.SecurityPolicyBasic256Sha256,
    mode=ua.MessageSecurityMode.SignAndEncrypt,
    secure=True,
):
    c = Client(twin.url, timeout=10)
    c.application_uri = f"urn:contactroll:test:{cert}"
    if user is not None:
        c.set_user(user)
        c.set_password(PASSWORDS.get(user, "wrong"))
    return c, (policy, cert, mode) if secure else None


async def _connect(twin, **kw):
    c, sec = _client(twin, **kw)
    if sec is not None:
        policy, cert, mode = sec
        cert_path, key_path = twin.certs[cert]
        server_cert = (twin.config.state_dir / "pki/own/cert.der").read_bytes()
        await c.set_security(
            policy, str(cert_path), str(key_path), server_certificate=server_cert, mode=mode
        )
    await c.connect()
    return c


def _node(c, idx, path):
    return c.get_node(ua.NodeId(f"ContactRollDrive.{path}", idx))


def _audit(twin):
    return AuditLog(twin.config.state_dir / "audit.jsonl").entries()


def test_the_endpoints_are_only_sign_and_encrypt_with_the_two_policies(twin):
    async def go():
        c = Client(twin.url, timeout=10)
        return await c.connect_and_get_server_endpoints()

    endpoints = _run(go())
    assert {(e.SecurityPolicyUri, e.SecurityMode) for e in endpoints} == {
        (sp.SecurityPolicyBasic256Sha256.URI, ua.MessageSecurityMode.SignAndEncrypt),
        (sp.SecurityPolicyAes256Sha256RsaPss.URI, ua.MessageSecurityMode.SignAndEncrypt),
    }
    tokens = {t.TokenType for e in endpoints for t in e.UserIdentityTokens}
    assert tokens == {ua.UserTokenType.UserName}, "anonymous off by default"


def test_the_server_listens_on_127_0_0_1_unless_configured(twin):
    sockets = twin.running.opcua.server.bserver._server.sockets
    assert {s.getsockname()[0] for s in sockets} == {"127.0.0.1"}
    assert twin.url.startswith("opc.tcp://127.0.0.1:")


def test_a_login_over_a_none_channel_is_refused(twin):
    async def go():
        c, _ = _client(twin, secure=False)
        await c.connect()

    with pytest.raises(ua.uaerrors.BadSecurityPolicyRejected):
        _run(go())


@pytest.mark.parametrize(
    ("policy", "mode"),
    [
        (sp.SecurityPolicyAes128Sha256RsaOaep, ua.MessageSecurityMode.SignAndEncrypt),
        (sp.SecurityPolicyBasic256Sha256, ua.MessageSecurityMode.Sign),
    ],
)
def test_an_unconfigured_policy_is_answered_and_refused_at_once(twin, policy, mode):
    started = time.monotonic()
    with pytest.raises(ua.uaerrors.BadSecurityPolicyRejected):
        _run(_connect(twin, policy=policy, mode=mode))
    assert time.monotonic() - started < 5, "answered, not left to time out"


def test_an_untrusted_client_certificate_is_refused_and_kept_for_trusting(twin, tmp_path):
    twin.certs["stranger"] = client_certificate(tmp_path, "stranger")
    with pytest.raises(ua.uaerrors.BadCertificateUntrusted):
        _run(_connect(twin, cert="stranger"))
    rejected = list((twin.config.state_dir / "pki/rejected").glob("*.der"))
    assert any(p.read_bytes() == twin.certs["stranger"][0].read_bytes() for p in rejected)
    twin.trust(twin.certs["stranger"][0])

    async def go():
        c = await _connect(twin, cert="stranger")
        await c.disconnect()

    _run(go())


@pytest.mark.parametrize("session_cert", ["empty", "another"])
def test_create_session_must_carry_the_certificate_of_the_channel(twin, session_cert):
    async def go():
        c, (policy, cert, mode) = _client(twin)
        cert_path, key_path = twin.certs[cert]
        server_cert = (twin.config.state_dir / "pki/own/cert.der").read_bytes()
        await c.set_security(
            policy, str(cert_path), str(key_path), server_certificate=server_cert, mode=mode
        )
        other = twin.certs["other"][0].read_bytes()
        create = c.uaclient.create_session

        async def forged(params):
            params.ClientCertificate = b"" if session_cert == "empty" else other
            return await create(params)

        c.uaclient.create_session = forged
        await c.connect()

    with pytest.raises(ua.uaerrors.BadCertificateInvalid):
        _run(go())


def test_a_request_beyond_the_node_limit_is_refused_and_others_keep_being_served(twin):
    async def go():
        c = await _connect(twin)
        idx = await c.get_namespace_index("urn:contactroll")
        try:
            many = [ua.ReadValueId() for _ in range(20_000)]
            for r in many:
                r.NodeId = ua.NodeId(ua.ObjectIds.Server)
                r.AttributeId = ua.AttributeIds.BrowseName
            params = ua.ReadParameters()
            params.NodesToRead = many
            started = time.monotonic()
            with pytest.raises(ua.uaerrors.BadTooManyOperations):
                await c.uaclient.read(params)
            browse = ua.BrowseParameters()
            browse.NodesToBrowse = [
                ua.BrowseDescription(NodeId=ua.NodeId(ua.ObjectIds.Server)) for _ in range(20_000)
            ]
            with pytest.raises(ua.uaerrors.BadTooManyOperations):
                await c.uaclient.browse(browse)
            assert time.monotonic() - started < 5
            assert await _node(c, idx, "WoundRollRadius").read_value() > 0
        finally:
            await c.disconnect()

    _run(go())


def test_a_message_beyond_the_size_limit_is_refused(twin):
    async def go():
        c = await _connect(twin)
        idx = await c.get_namespace_index("urn:contactroll")
        # The client would refuse to send it; lift its own limit to reach the server's.
        limits = c.uaclient.protocol._connection._limits
        limits.max_message_size, limits.max_chunk_count = 0, 0
        big = ua.DataValue(ua.Variant(b"x" * (2 << 20), ua.VariantType.ByteString))
        with pytest.raises((ua.UaError, ConnectionError, asyncio.TimeoutError)):
            await asyncio.wait_for(_node(c, idx, "DampingEnabled").write_value(big), 8)
        try:
            await c.disconnect()
        except Exception:
            pass
        c2 = await _connect(twin)
        await c2.disconnect()

    _run(go())


@pytest.mark.parametrize(
    ("variant", "status"),
    [
        (ua.Variant([3000.0, 3000.0], ua.VariantType.Double), "BadTypeMismatch"),
        (ua.Variant(math.nan, ua.VariantType.Double), "BadOutOfRange"),
        (ua.Variant(math.inf, ua.VariantType.Double), "BadOutOfRange"),
        (ua.Variant(-math.inf, ua.VariantType.Double), "BadOutOfRange"),
        (ua.Variant("3000", ua.VariantType.String), "BadTypeMismatch"),
        (ua.Variant(True, ua.VariantType.Boolean), "BadTypeMismatch"),
        (ua.Variant(1e9, ua.VariantType.Double), "BadOutOfRange"),
        (ua.Variant(-1.0, ua.VariantType.Double), "BadOutOfRange"),
    ],
)
def test_a_bad_write_is_refused_with_a_bad_status_not_clamped_and_logged(twin, variant, status):
    async def go():
        c = await _connect(twin)
        idx = await c.get_namespace_index("urn:contactroll")
        node = _node(c, idx, "NipForce.SetValue")
        before = await node.read_value()
        try:
            with pytest.raises(getattr(ua.uaerrors, status)):
                await node.write_value(ua.DataValue(variant))
            await asyncio.sleep(0.2)
            assert await node.read_value() == before
        finally:
            await c.disconnect()

    _run(go())
    last = _audit(twin)[-1]
    assert (last["user"], last["node"], last["result"]) == ("alice", "NipForce.SetValue", status)


def test_a_write_carrying_a_bad_status_is_refused(twin):
    async def go():
        c = await _connect(twin)
        idx = await c.get_namespace_index("urn:contactroll")
        dv = ua.DataValue(
            ua.Variant(2000.0, ua.VariantType.Double),
            StatusCode=ua.StatusCode(ua.StatusCodes.BadSensorFailure),
        )
        try:
            with pytest.raises(ua.uaerrors.BadWriteNotSupported):
                await _node(c, idx, "DampingConstant.SetValue").write_value(dv)
        finally:
            await c.disconnect()

    _run(go())
    assert _audit(twin)[-1]["result"] == "BadWriteNotSupported"


def test_an_operator_writes_and_the_actual_value_follows_a_viewer_may_only_read(twin):
    async def go():
        op = await _connect(twin, user="alice")
        viewer = await _connect(twin, user="victor", cert="trusted")
        idx = await op.get_namespace_index("urn:contactroll")
        try:
            await _node(op, idx, "DampingConstant.SetValue").write_value(7000.0)
            await _node(op, idx, "NipForce.SetValue").write_value(3500.0)
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline:
                actual = await _node(viewer, idx, "NipForce.ActualValue").read_value()
                if actual == pytest.approx(3500.0):
                    break
                await asyncio.sleep(0.05)
            assert actual == pytest.approx(3500.0)
            assert await _node(viewer, idx, "DampingConstant.ActualValue").read_value() == 7000.0
            with pytest.raises(ua.uaerrors.BadUserAccessDenied):
                await _node(viewer, idx, "NipForce.SetValue").write_value(1000.0)
            drive = op.get_node(ua.NodeId("ContactRollDrive", idx))
            with pytest.raises(ua.uaerrors.BadUserAccessDenied):
                await viewer.get_node(drive.nodeid).call_method(
                    ua.NodeId("ContactRollDrive.Acknowledge", idx)
                )
            assert await drive.call_method(ua.NodeId("ContactRollDrive.Acknowledge", idx))
            with pytest.raises(ua.uaerrors.BadInvalidState):  # pressing: no approach
                await drive.call_method(ua.NodeId("ContactRollDrive.Approach", idx))
        finally:
            await op.disconnect()
            await viewer.disconnect()

    _run(go())
    results = [(e["user"], e["node"], e["result"]) for e in _audit(twin)[-5:]]
    assert ("victor", "NipForce.SetValue", "BadUserAccessDenied") in results


def test_a_wrong_password_and_an_anonymous_login_are_refused(twin):
    with pytest.raises(ua.uaerrors.BadUserAccessDenied):
        _run(_connect(twin, user="mallory"))
    with pytest.raises(ua.uaerrors.BadIdentityTokenRejected):
        _run(_connect(twin, user=None))


def test_an_accepted_write_raises_a_parameter_change_event_with_old_new_and_user(twin):
    async def go():
        c = await _connect(twin)
        idx = await c.get_namespace_index("urn:contactroll")
        events = []

        class Handler:
            def event_notification(self, event):
                events.append(event)

        drive = c.get_node(ua.NodeId("ContactRollDrive", idx))
        etype = await c.nodes.base_event_type.get_child(f"{idx}:ParameterChangeEventType")
        sub = await c.create_subscription(50, Handler())
        try:
            await sub.subscribe_events(drive, etype)
            await asyncio.sleep(0.3)
            await _node(c, idx, "DampingConstant.SetValue").write_value(8000.0)
            for _ in range(100):
                if events:
                    break
                await asyncio.sleep(0.05)
        finally:
            await c.disconnect()
        return events

    events = _run(go())
    assert events, "no parameter-change event"
    e = events[-1]
    assert (e.Parameter, e.NewValue, e.User) == ("DampingConstant.SetValue", 8000.0, "alice")
    assert math.isfinite(e.OldValue)
