"""The twin's OPC UA server: asyncua with contactroll's processor (:mod:`.security`), the
address space (:mod:`.address_space`) and a publisher that copies the core's latest values
into the nodes at ``rate`` Hz and turns parameter changes and alarms into events."""

from __future__ import annotations

import asyncio
import logging
from typing import Any

from asyncua import Server, ua
from asyncua.crypto.permission_rules import User as UaUser
from asyncua.crypto.permission_rules import UserRole
from asyncua.server.binary_server_asyncio import BinaryServer, OPCUAProtocol

from .address_space import AddressSpace, build_address_space, snapshot_values, trigger_alarm
from .security import (
    APPLICATION_URI,
    Guard,
    TrustList,
    ensure_server_certificate,
    processor_class,
    transport_limits,
)
from .twin import AlarmWatch, Twin
from .users import Users

__all__ = ["TwinServer"]

_log = logging.getLogger("contactroll.twin.opcua")
#: Connections the server accepts at once (a bound on what clients can make it hold).
MAX_CONNECTIONS = 64


class _UserManager:
    """asyncua's user hook: contactroll's users decide who logs in (roles: :class:`Users`)."""

    def __init__(self, users: Users) -> None:
        self.users = users

    def get_user(
        self,
        iserver: Any,
        username: str | None = None,
        password: str | None = None,
        certificate: Any = None,
    ) -> UaUser | None:
        user = self.users.login(username, password)
        if user is None:
            _log.warning("login refused for %r", username or "anonymous")
            return None
        return UaUser(role=UserRole.User, name=user.name)


def _guarded_binary_server(processor_cls: type) -> type[BinaryServer]:
    class Protocol(OPCUAProtocol):
        def connection_made(self, transport: Any) -> None:
            super().connection_made(transport)
            if self.processor is not None:  # replace asyncua's processor before any message
                self.processor = processor_cls(self.iserver, self.transport, self.limits)
                self.processor.set_policies(self.policies)

    class Guarded(BinaryServer):
        def _make_protocol(self) -> OPCUAProtocol:
            return Protocol(
                iserver=self.iserver,
                policies=self._policies,
                clients=self.clients,
                closing_tasks=self.closing_tasks,
                limits=self.limits,
            )

    return Guarded


class _Server(Server):
    """asyncua's Server whose binary server uses contactroll's processor."""

    processor_cls: type

    async def start(self) -> None:  # asyncua.Server.start with the guarded binary server
        await self._setup_server_nodes()
        await self.iserver.start()
        try:
            host, port = self._get_bind_socket_info()
            self.bserver = _guarded_binary_server(self.processor_cls)(
                self.iserver, host, port, self.limits
            )
            self.bserver.set_policies(self._policies)
            await self.bserver.start()
        except Exception:
            await self.iserver.stop()
            raise


class TwinServer:
    """The OPC UA server of a :class:`Twin`."""

    def __init__(
        self,
        twin: Twin,
        users: Users,
        state_dir: Any,
        host: str = "127.0.0.1",
        port: int = 4840,
        max_message_size: int = 1 << 20,
        max_nodes_per_request: int = 1000,
        pacer: Any = None,
        rate: float = 20.0,
    ) -> None:
        self.twin, self.users, self.pacer = twin, users, pacer
        self.state_dir, self.host, self.port = state_dir, host, port
        self.max_message_size, self.max_nodes = max_message_size, max_nodes_per_request
        self.rate = rate
        self.trust = TrustList(state_dir)
        self.server: _Server | None = None
        self.space: AddressSpace | None = None
        self.guard: Guard | None = None
        self._events: asyncio.Queue[dict[str, Any]] = asyncio.Queue(maxsize=10_000)
        self._task: asyncio.Task[None] | None = None
        self.alarms = AlarmWatch()

    @property
    def url(self) -> str:
        return f"opc.tcp://{self.host}:{self.port}/contactroll"

    async def start(self) -> None:
        cert, key = ensure_server_certificate(self.state_dir, self.host)
        server = _Server(user_manager=_UserManager(self.users))
        # ConditionRefresh (and its Refresh Start/End events) for the alarm conditions.
        server.iserver.bind_condition_methods = True
        await server.init()
        server.iserver.max_connections = MAX_CONNECTIONS  # asyncua: 1000
        server.set_endpoint(self.url)
        server.set_server_name("contactroll twin")
        await server.set_application_uri(APPLICATION_URI)
        server.set_security_policy(
            [
                ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt,
                ua.SecurityPolicyType.Aes256Sha256RsaPss_SignAndEncrypt,
            ]
        )
        tokens: list[type] = [ua.UserNameIdentityToken]
        if self.users.anonymous_read_only:
            tokens.append(ua.AnonymousIdentityToken)
        server.set_identity_tokens(tokens)
        await server.load_certificate(str(cert))
        await server.load_private_key(str(key))
        server.limits = transport_limits(self.max_message_size)
        self.space = await build_address_space(server, self.twin)
        await self._advertise_limits(server)
        self.guard = Guard(
            self.twin,
            self.users,
            self.trust,
            self.space.writable,
            self.space.methods,
            self.max_nodes,
        )
        server.processor_cls = processor_class(self.guard)
        self.server = server
        await server.start()
        loop = asyncio.get_running_loop()
        self.twin.listeners.append(lambda e: loop.call_soon_threadsafe(self._events.put_nowait, e))
        self._task = asyncio.create_task(self._publish())

    async def _advertise_limits(self, server: _Server) -> None:
        """OperationLimits say what the processor enforces."""
        limits = server.get_node(ua.ObjectIds.Server_ServerCapabilities_OperationLimits)
        for child in await limits.get_children():
            name = (await child.read_browse_name()).Name
            if name.startswith("MaxNodesPer"):
                await server.write_attribute_value(
                    child.nodeid, ua.DataValue(ua.Variant(self.max_nodes, ua.VariantType.UInt32))
                )

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            try:
                await self._task
            except asyncio.CancelledError:
                pass
        if self.server is not None:
            await self.server.stop()

    async def _publish(self) -> None:
        assert self.server is not None and self.space is not None
        period = 1.0 / self.rate
        while True:
            try:
                snap = self.twin.snapshot()
                pacing = (
                    self.pacer.stats()
                    if self.pacer is not None
                    else {"missed_deadlines": 0, "missed_samples": 0, "batches": 0}
                )
                for nodeid, dv in snapshot_values(self.space, snap, pacing, self.twin):
                    await self.server.write_attribute_value(nodeid, dv)
                for event in self.alarms.update(snap):
                    await self._emit(event)
                while not self._events.empty():
                    await self._emit(self._events.get_nowait())
            except asyncio.CancelledError:
                raise
            except Exception:  # the twin keeps serving whatever one cycle did
                _log.exception("publishing the latest values failed")
            await asyncio.sleep(period)

    async def _emit(self, event: dict[str, Any]) -> None:
        assert self.space is not None
        if event["kind"] == "parameter_change":
            gen = self.space.change_events
            gen.event.Parameter = event["node"]
            gen.event.OldValue = float(event["old"]) if event["old"] is not None else float("nan")
            gen.event.NewValue = float(event["new"])
            gen.event.User = event["user"]
            gen.event.Severity = 100
            await gen.trigger(
                message=f"{event['node']}: {event['old']} -> {event['new']} by {event['user']}"
            )
        else:
            await trigger_alarm(self.space, event)
