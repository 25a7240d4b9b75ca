"""OPC UA security of the twin, closing what stock asyncua 2.1 leaves open.

asyncua's settings (only SignAndEncrypt endpoints, username tokens) are necessary but not
enough; :class:`GuardedProcessor` replaces its per-connection processor and closes each hole
an independent probe found:

1. A SecurityPolicy#None channel carries discovery only (GetEndpoints, FindServers, as OPC UA
   Part 4 allows and clients use to fetch the endpoints): CreateSession, ActivateSession or any
   other request on it is refused (``BadSecurityPolicyRejected``) and the connection closed;
   stock asyncua opens a None channel although no None endpoint exists and lets a user log in
   over it. An OpenSecureChannel for any other policy not configured (or mode Sign) is
   answered with an Error message and the connection closed; stock asyncua never answers it.
2. The client certificate is checked against the trust list when the channel opens, on the
   certificate that secures the channel; CreateSession must carry that same certificate.
   Untrusted certificates are refused (``BadCertificateUntrusted``), logged and copied to
   ``pki/rejected`` so an administrator can trust them (``contactroll twin trust``).
3. Message sizes are bounded (the transport limits) and every request listing nodes is
   refused beyond ``max_nodes_per_request`` (``BadTooManyOperations``), before any work.
4. Writes never reach asyncua: contactroll answers every Write itself, refusing arrays, a
   written status, NaN and ±inf, wrong types and out-of-range values with a Bad
   status; every Call goes through the twin's one command path. Only an activated session may
   use any service but the session and discovery ones.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import logging
import os
import socket
from pathlib import Path
from typing import Any

from asyncua import ua
from asyncua.common.connection import TransportLimits
from asyncua.common.utils import ServiceError
from asyncua.crypto.security_policies import (
    SecurityPolicyAes256Sha256RsaPss,
    SecurityPolicyBasic256Sha256,
    SecurityPolicyNone,
)
from asyncua.server.internal_session import SessionState
from asyncua.server.uaprocessor import UaProcessor
from asyncua.ua.ua_binary import struct_from_binary, uatcp_to_binary
from cryptography import x509
from cryptography.hazmat.primitives import serialization
from cryptography.x509.oid import ExtendedKeyUsageOID

from .users import User

__all__ = [
    "ALLOWED_POLICIES",
    "TrustList",
    "ensure_server_certificate",
    "GuardedProcessor",
    "transport_limits",
    "certificate_der",
]

_log = logging.getLogger("contactroll.twin.security")

ALLOWED_POLICIES = (SecurityPolicyBasic256Sha256.URI, SecurityPolicyAes256Sha256RsaPss.URI)
APPLICATION_URI = "urn:contactroll:twin"
_OFFERED = ", ".join(p.rsplit("#")[-1] for p in ALLOWED_POLICIES)

_OID = ua.ObjectIds


def _request_id(name: str) -> ua.NodeId:
    """The binary encoding id of service request ``name`` (``"Read"``)."""
    return ua.NodeId(getattr(_OID, f"{name}Request_Encoding_DefaultBinary"))


def _request_ids(*names: str) -> set[ua.NodeId]:
    return {_request_id(n) for n in names}


_SESSIONLESS = _request_ids(
    "CreateSession",
    "ActivateSession",
    "CloseSession",
    "GetEndpoints",
    "FindServers",
    "CloseSecureChannel",
)
#: What an unsecured (None) channel may carry: discovery, nothing else.
_DISCOVERY = _request_ids("GetEndpoints", "FindServers", "CloseSecureChannel")
#: Requests that list nodes (or items): the field counted against the per-request limit.
_LISTS = {
    "Read": (ua.ReadParameters, "NodesToRead"),
    "Write": (ua.WriteParameters, "NodesToWrite"),
    "Browse": (ua.BrowseParameters, "NodesToBrowse"),
    "BrowseNext": (ua.BrowseNextParameters, "ContinuationPoints"),
    "TranslateBrowsePathsToNodeIds": (ua.TranslateBrowsePathsToNodeIdsParameters, "BrowsePaths"),
    "RegisterNodes": (ua.RegisterNodesParameters, "NodesToRegister"),
    "UnregisterNodes": (ua.UnregisterNodesParameters, "NodesToUnregister"),
    "Call": (ua.CallParameters, "MethodsToCall"),
    "CreateMonitoredItems": (ua.CreateMonitoredItemsParameters, "ItemsToCreate"),
    "ModifyMonitoredItems": (ua.ModifyMonitoredItemsParameters, "ItemsToModify"),
    "DeleteMonitoredItems": (ua.DeleteMonitoredItemsParameters, "MonitoredItemIds"),
    "SetMonitoringMode": (ua.SetMonitoringModeParameters, "MonitoredItemIds"),
    "HistoryRead": (ua.HistoryReadParameters, "NodesToRead"),
    "DeleteSubscriptions": (ua.DeleteSubscriptionsParameters, "SubscriptionIds"),
}
_LIST_IDS = {_request_id(n): (n, *v) for n, v in _LISTS.items()}
#: Services that change the address space or history: refused to everyone.
_REFUSED = _request_ids(
    "AddNodes",
    "DeleteNodes",
    "AddReferences",
    "DeleteReferences",
    "HistoryUpdate",
    "RegisterServer",
    "RegisterServer2",
    "TransferSubscriptions",
)
_CREATE_SESSION, _WRITE, _CALL = (_request_id(n) for n in ("CreateSession", "Write", "Call"))
#: Standard methods asyncua answers itself: ConditionRefresh replays the active alarms to a
#: subscription (it reads, changes nothing).
_REFRESH = {
    ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh),
    ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh2),
}


def transport_limits(max_message_size: int) -> TransportLimits:
    """Chunks of 64 KiB, messages of at most ``max_message_size`` bytes (asyncua: 100 MiB)."""
    chunk = 65535
    return TransportLimits(
        max_recv_buffer=chunk,
        max_send_buffer=chunk,
        max_chunk_count=max(1, -(-max_message_size // chunk)),
        max_message_size=max_message_size,
    )


def _write_atomic(path: Path, data: bytes, mode: int = 0o644) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, mode)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def certificate_der(data: bytes) -> bytes:
    """A certificate given as PEM or DER, as DER; ValueError if it is neither."""
    try:
        if b"-----BEGIN" in data:
            return x509.load_pem_x509_certificate(data).public_bytes(serialization.Encoding.DER)
        return x509.load_der_x509_certificate(data).public_bytes(serialization.Encoding.DER)
    except ValueError as exc:
        raise ValueError(f"not a PEM or DER X.509 certificate ({exc})") from None


def leaf_certificate(blob: bytes) -> bytes:
    """The first certificate of a DER chain (a client may send its CA certificates after its
    own): the DER SEQUENCE header gives its length."""
    if len(blob) > 4 and blob[0] == 0x30 and blob[1] & 0x80:
        n = blob[1] & 0x7F
        if 1 <= n <= 4 and len(blob) >= 2 + n:
            return blob[: 2 + n + int.from_bytes(blob[2 : 2 + n], "big")]
    return blob


def thumbprint(der: bytes) -> str:
    return hashlib.sha256(der).hexdigest()


class TrustList:
    """Trusted client certificates: DER files under ``pki/trusted`` (read at every check, so
    a certificate trusted while the twin runs counts at the next connection)."""

    def __init__(self, state_dir: Path) -> None:
        self.trusted = Path(state_dir) / "pki" / "trusted"
        self.rejected = Path(state_dir) / "pki" / "rejected"

    def trust(self, cert: bytes) -> Path:
        der = certificate_der(cert)
        path = self.trusted / f"{thumbprint(der)}.der"
        _write_atomic(path, der)
        return path

    def is_trusted(self, der: bytes | None) -> bool:
        if not der:
            return False
        return (self.trusted / f"{thumbprint(leaf_certificate(der))}.der").is_file()

    def reject(self, der: bytes) -> Path:
        path = self.rejected / f"{thumbprint(der)}.der"
        _write_atomic(path, der)
        return path


def ensure_server_certificate(state_dir: Path, host: str) -> tuple[Path, Path]:
    """The server's certificate (DER) and key (PEM) under ``pki/own``, made on first start."""
    from asyncua.crypto.cert_gen import (
        dump_private_key_as_pem,
        generate_private_key,
        generate_self_signed_app_certificate,
    )

    own = Path(state_dir) / "pki" / "own"
    cert_path, key_path = own / "cert.der", own / "key.pem"
    if cert_path.is_file() and key_path.is_file():
        return cert_path, key_path
    key = generate_private_key()
    names = [x509.UniformResourceIdentifier(APPLICATION_URI), x509.DNSName(socket.gethostname())]
    if host not in ("0.0.0.0", "::"):
        names.append(x509.DNSName(host))
    cert = generate_self_signed_app_certificate(
        key,
        APPLICATION_URI,
        {"commonName": "contactroll twin", "organizationName": "contactroll"},
        names,
        extended=[ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH],
        days=3650,
    )
    _write_atomic(key_path, dump_private_key_as_pem(key), 0o600)
    _write_atomic(cert_path, cert.public_bytes(serialization.Encoding.DER))
    _log.info(
        "server certificate made: %s (valid until %s)",
        cert_path,
        (_dt.datetime.now(_dt.UTC) + _dt.timedelta(days=3650)).date(),
    )
    return cert_path, key_path


def _scalar_value(dv: ua.DataValue) -> tuple[Any, str | None]:
    """The Python value of a written DataValue, or why it is refused."""
    if dv is None or dv.Value is None:
        return None, "BadTypeMismatch"
    # A written status (asyncua accepts and stores a Bad one) is refused; timestamps are
    # ignored (the twin stamps its own values).
    if dv.StatusCode is not None and not dv.StatusCode.is_good():
        return None, "BadWriteNotSupported"
    var = dv.Value
    if var.is_array or var.Dimensions or isinstance(var.Value, list | tuple):
        return None, "BadTypeMismatch"
    numeric = {
        ua.VariantType.Double,
        ua.VariantType.Float,
        ua.VariantType.Int16,
        ua.VariantType.Int32,
        ua.VariantType.Int64,
        ua.VariantType.UInt16,
        ua.VariantType.UInt32,
        ua.VariantType.UInt64,
        ua.VariantType.Byte,
        ua.VariantType.SByte,
    }
    if var.VariantType == ua.VariantType.Boolean:
        return bool(var.Value), None
    if var.VariantType in numeric:
        return float(var.Value), None
    return None, "BadTypeMismatch"


class Guard:
    """What every GuardedProcessor of one server shares: the twin, users, trust list, node
    maps and limits."""

    def __init__(
        self,
        twin: Any,
        users: Any,
        trust: TrustList,
        nodes: dict[ua.NodeId, str],
        methods: dict[ua.NodeId, str],
        max_nodes: int,
    ) -> None:
        self.twin = twin
        self.users = users
        self.trust = trust
        self.nodes = nodes
        self.methods = methods
        self.max_nodes = max_nodes
        self.refusals: list[str] = []

    def refused(self, reason: str) -> None:
        _log.warning("refused: %s", reason)
        self.refusals.append(reason)
        del self.refusals[:-1000]


class GuardedProcessor(UaProcessor):
    """asyncua's processor with contactroll's checks in front (see the module doc)."""

    guard: Guard  # set on a subclass per server (`processor_class`)

    def _refuse_connection(self, status: int, reason: str) -> bool:
        self.guard.refused(f"{self.name}: {reason}")
        err = ua.ErrorMessage(ua.StatusCode(status), reason)
        self._transport.write(uatcp_to_binary(ua.MessageType.Error, err))
        return False

    async def process(self, header, body):
        if header.MessageType == ua.MessageType.SecureOpen and not self._connection.is_open():
            try:
                algo = struct_from_binary(ua.AsymmetricAlgorithmHeader, body.copy(header.body_size))
            except Exception:
                return self._refuse_connection(
                    ua.StatusCodes.BadDecodingError, "malformed OpenSecureChannel"
                )
            if algo.SecurityPolicyURI == SecurityPolicyNone.URI:
                # Discovery only (OPC UA Part 4 §5.4: GetEndpoints needs no security; clients
                # fetch the endpoints so): any other request on it closes the connection.
                self._discovery_only = True
                return await super().process(header, body)
            if algo.SecurityPolicyURI not in ALLOWED_POLICIES:
                return self._refuse_connection(
                    ua.StatusCodes.BadSecurityPolicyRejected,
                    f"security policy {algo.SecurityPolicyURI} is not offered "
                    f"(only {_OFFERED}, SignAndEncrypt)",
                )
            cert = algo.SenderCertificate
            if not self.guard.trust.is_trusted(cert):
                if cert:
                    try:
                        self.guard.trust.reject(certificate_der(leaf_certificate(cert)))
                    except ValueError:
                        pass
                return self._refuse_connection(
                    ua.StatusCodes.BadCertificateUntrusted,
                    "client certificate not trusted (trust it with `contactroll twin trust`)",
                )
        try:
            return await super().process(header, body)
        except ua.UaError as exc:  # asyncua's select_policy: mode Sign of an allowed policy
            return self._refuse_connection(
                ua.StatusCodes.BadSecurityPolicyRejected, " ".join(str(exc).split())
            )

    def _user(self) -> User:
        user = getattr(self.session, "user", None)
        name = getattr(user, "name", None)
        return self.guard.users.of(name)

    _discovery_only = False

    async def _process_message(self, typeid, requesthdr, seqhdr, body):
        if self._discovery_only and typeid not in _DISCOVERY:
            self.guard.refused(f"{self.name}: request on an unsecured (None) channel")
            response = ua.ServiceFault()
            response.ResponseHeader.ServiceResult = ua.StatusCode(
                ua.StatusCodes.BadSecurityPolicyRejected
            )
            self.send_response(requesthdr.RequestHandle, seqhdr, response)
            return False
        if typeid in _REFUSED:
            raise ServiceError(ua.StatusCodes.BadServiceUnsupported)
        if typeid not in _SESSIONLESS and (
            self.session is None or self.session.state != SessionState.Activated
        ):
            raise ServiceError(ua.StatusCodes.BadSessionNotActivated)
        if typeid == _CREATE_SESSION:
            params = struct_from_binary(ua.CreateSessionParameters, body.copy())
            channel_cert = self._connection.security_policy.peer_certificate
            if not params.ClientCertificate or params.ClientCertificate != channel_cert:
                self.guard.refused(
                    f"{self.name}: CreateSession certificate differs from the channel's"
                )
                raise ServiceError(ua.StatusCodes.BadCertificateInvalid)
        listed = _LIST_IDS.get(typeid)
        if listed is not None:
            name, cls, attr = listed
            params = struct_from_binary(cls, body.copy())
            count = len(getattr(params, attr) or [])
            if count > self.guard.max_nodes:
                self.guard.refused(
                    f"{self.name}: {name} of {count} items (limit {self.guard.max_nodes})"
                )
                raise ServiceError(ua.StatusCodes.BadTooManyOperations)
            if typeid == _WRITE:
                return self._write(params, requesthdr, seqhdr)
            if typeid == _CALL and not all(c.MethodId in _REFRESH for c in params.MethodsToCall):
                return self._call(params, requesthdr, seqhdr)
        return await super()._process_message(typeid, requesthdr, seqhdr, body)

    def _write(self, params: ua.WriteParameters, requesthdr, seqhdr) -> bool:
        user, twin = self._user(), self.guard.twin
        results = []
        for wv in params.NodesToWrite:
            node = self.guard.nodes.get(wv.NodeId)
            if node is None or wv.AttributeId != ua.AttributeIds.Value:
                status = "BadNotWritable"
                twin.audit.write(user, "opcua", str(wv.NodeId), None, None, status)
            elif wv.IndexRange:
                status = "BadWriteNotSupported"
                twin.audit.write(user, "opcua", node, None, None, status)
            else:
                value, why = _scalar_value(wv.Value)
                if why is not None:
                    status = why
                    raw = getattr(getattr(wv.Value, "Value", None), "Value", None)
                    twin.audit.write(user, "opcua", node, None, raw, status)
                else:
                    status = twin.write(node, value, user, "opcua").status
            results.append(ua.StatusCode(getattr(ua.StatusCodes, status)))
        response = ua.WriteResponse()
        response.Results = results
        self.send_response(requesthdr.RequestHandle, seqhdr, response)
        return True

    def _call(self, params: ua.CallParameters, requesthdr, seqhdr) -> bool:
        user, twin = self._user(), self.guard.twin
        results = []
        for call in params.MethodsToCall:
            result = ua.CallMethodResult()
            name = self.guard.methods.get(call.MethodId)
            if name is None:
                result.StatusCode = ua.StatusCode(ua.StatusCodes.BadMethodInvalid)
            elif call.InputArguments:
                result.StatusCode = ua.StatusCode(ua.StatusCodes.BadTooManyArguments)
            else:
                outcome = twin.command(name, user, "opcua")
                result.StatusCode = ua.StatusCode(getattr(ua.StatusCodes, outcome.status))
                result.OutputArguments = [
                    ua.Variant(outcome.message or "done", ua.VariantType.String)
                ]
            results.append(result)
        response = ua.CallResponse()
        response.Results = results
        self.send_response(requesthdr.RequestHandle, seqhdr, response)
        return True


def processor_class(guard: Guard) -> type[GuardedProcessor]:
    return type("ContactrollProcessor", (GuardedProcessor,), {"guard": guard})
