"""``contactroll twin``: the core paced to the wall clock, the OPC UA server and the HMI in
one process (asyncio for the servers, a thread for the pacer)."""

from __future__ import annotations

import asyncio
import errno
import logging
import socket
import sys
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from .config import TwinConfig
from .pacing import Pacer
from .server import TwinServer
from .twin import Twin
from .users import AuditLog, Users

__all__ = ["TwinStartError", "RunningTwin", "start_twin", "serve"]


class TwinStartError(RuntimeError):
    """The twin could not start (a port in use, say); ``str()`` is one line."""


class RunningTwin:
    """A started twin: its core, pacer and servers (``stop()`` ends them)."""

    def __init__(self, twin: Twin, pacer: Pacer, opcua: TwinServer, hmi: Any = None) -> None:
        self.twin, self.pacer, self.opcua, self.hmi = twin, pacer, opcua, hmi

    async def stop(self) -> None:
        if self.hmi is not None:
            await self.hmi.stop()
        await self.opcua.stop()
        self.pacer.stop()


def _port_error(exc: OSError, what: str, host: str, port: int) -> TwinStartError:
    if exc.errno == errno.EADDRINUSE:
        return TwinStartError(f"{what}: port {port} on {host} is in use")
    return TwinStartError(f"{what}: cannot listen on {host}:{port}: {exc.strerror or exc}")


def _check_port(what: str, host: str, port: int) -> None:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as exc:
            raise _port_error(exc, what, host, port) from None


async def start_twin(core_config: dict[str, Any], config: TwinConfig) -> RunningTwin:
    """Start the twin of a scenario's core config with ``config``'s ports, users and limits."""
    # A port in use is reported before anything is built (asyncua's init takes seconds).
    for what, host, port in (
        ("opcua.port", config.opcua_host, config.opcua_port),
        ("hmi.port", config.hmi_host, config.hmi_port),
    ):
        if port:
            _check_port(what, host, port)
    config.state_dir.mkdir(parents=True, exist_ok=True)
    # The pacer thread waits for the GIL while the servers' thread holds it: hand it over
    # every 0.5 ms instead of Python's 5 ms, so a batch starts within a fraction of a period.
    sys.setswitchinterval(5e-4)
    audit = AuditLog(config.state_dir / "audit.jsonl")
    users = Users(config.users, anonymous_read_only=config.anonymous == "read-only")
    twin = Twin(core_config, audit, config.nip_force_max, config.damping_constant_max)
    if config.winding_acceleration != 1.0:
        twin.sim.set_winding_acceleration(config.winding_acceleration)
    pacer = Pacer(twin.sim, twin.sample_time, config.batch, config.time_scale, config.lead)
    opcua = TwinServer(
        twin,
        users,
        config.state_dir,
        config.opcua_host,
        config.opcua_port,
        config.max_message_size,
        config.max_nodes_per_request,
        pacer,
    )
    try:
        await opcua.start()
    except OSError as exc:
        raise _port_error(exc, "opcua.port", config.opcua_host, config.opcua_port) from None
    hmi = None
    if config.hmi_port:
        from .hmi import HmiServer

        hmi = HmiServer(twin, users, pacer, config.hmi_host, config.hmi_port)
        try:
            await hmi.start()
        except OSError as exc:
            await opcua.stop()
            raise _port_error(exc, "hmi.port", config.hmi_host, config.hmi_port) from None
    pacer.start()
    return RunningTwin(twin, pacer, opcua, hmi)


async def serve(
    core_config: dict[str, Any],
    config: TwinConfig,
    say: Callable[[str], None] = print,
    until: Callable[[], Awaitable[None]] | None = None,
) -> dict[str, Any]:
    """Run the twin until ``until()`` returns (default: forever, Ctrl-C); the pacer's stats."""
    logging.getLogger("asyncua").setLevel(logging.ERROR)
    running = await start_twin(core_config, config)
    if not config.users:
        say("warning: no [users] in the config: nobody can log in (see docs/operate.md)")
    say(f"OPC UA  {running.opcua.url}  (SignAndEncrypt: Basic256Sha256, Aes256_Sha256_RsaPss)")
    if running.hmi is not None:
        say(f"HMI     {running.hmi.url}")
    say(f"state   {Path(config.state_dir).resolve()}  (server certificate, trust list, audit log)")
    try:
        if until is None:
            await asyncio.Event().wait()
        else:
            await until()
    finally:
        stats = running.pacer.stats()
        await running.stop()
    return stats
