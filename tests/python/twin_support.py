"""Helpers of the twin tests: a twin running in a thread of its own, free ports, users and a
client certificate."""

from __future__ import annotations

import asyncio
import socket
import threading
from pathlib import Path
from typing import Any

from contactroll.twin.config import parse_twin_config
from contactroll.twin.run import start_twin
from contactroll.twin.security import TrustList
from contactroll.twin.users import hash_password

PASSWORDS = {"alice": "alice-secret", "victor": "victor-secret"}
ROLES = {"alice": "operator", "victor": "viewer"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def twin_config(state_dir: Path, hmi: bool = False, **opcua: Any):
    data = {
        "opcua": {"port": free_port(), **opcua},
        "hmi": {"port": free_port() if hmi else 0},
        "twin": {"state_dir": str(state_dir)},
        "users": {
            name: {"role": ROLES[name], "password_hash": hash_password(pw)}
            for name, pw in PASSWORDS.items()
        },
    }
    return parse_twin_config(data, state_dir)


def client_certificate(folder: Path, name: str = "client") -> tuple[Path, Path]:
    """A self-signed client certificate (DER; PEM beside it as ``NAME.cert.pem``) and its key
    (PEM), for the application URI ``urn:contactroll:test:NAME``."""
    from asyncua.crypto.cert_gen import (
        dump_private_key_as_pem,
        generate_private_key,
        generate_self_signed_app_certificate,
    )
    from cryptography import x509
    from cryptography.hazmat.primitives import serialization
    from cryptography.x509.oid import ExtendedKeyUsageOID

    uri = f"urn:contactroll:test:{name}"
    key = generate_private_key()
    cert = generate_self_signed_app_certificate(
        key,
        uri,
        {"commonName": name},
        [x509.UniformResourceIdentifier(uri), x509.DNSName("localhost")],
        extended=[ExtendedKeyUsageOID.CLIENT_AUTH],
        days=30,
    )
    folder.mkdir(parents=True, exist_ok=True)
    cert_path, key_path = folder / f"{name}.der", folder / f"{name}.pem"
    cert_path.write_bytes(cert.public_bytes(serialization.Encoding.DER))
    (folder / f"{name}.cert.pem").write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    key_path.write_bytes(dump_private_key_as_pem(key))
    return cert_path, key_path


class TwinThread:
    """A twin (pacer, OPC UA, HMI) served by an event loop in a thread of its own."""

    def __init__(self, core_config: dict, config) -> None:
        self.config = config
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.running = asyncio.run_coroutine_threadsafe(
            start_twin(core_config, config), self.loop
        ).result(timeout=60)

    def trust(self, cert: Path) -> None:
        TrustList(self.config.state_dir).trust(cert.read_bytes())

    @property
    def url(self) -> str:
        return self.running.opcua.url

    def stop(self) -> None:
        asyncio.run_coroutine_threadsafe(self.running.stop(), self.loop).result(timeout=30)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(timeout=10)


#: Values a load client subscribes to.
LOAD_VALUES = ("ContactForce", "Penetration", "Position", "NipForce.ActualValue")


async def subscribed_viewer(url: str, cert: Path, key: Path, on_change, ready, done) -> None:
    """An asyncua client logged in as the viewer over Basic256Sha256/SignAndEncrypt,
    subscribed to :data:`LOAD_VALUES` at 10 Hz; calls ``on_change()`` per notification,
    ``ready()`` once subscribed, and holds the session until ``await done()`` returns."""
    from asyncua import Client

    c = Client(url, timeout=60)
    c.application_uri = f"urn:contactroll:test:{Path(cert).stem}"
    c.set_user("victor")
    c.set_password(PASSWORDS["victor"])
    await c.set_security_string(f"Basic256Sha256,SignAndEncrypt,{cert},{key}")
    async with c:
        idx = await c.get_namespace_index("urn:contactroll")
        nodes = [c.get_node(f"ns={idx};s=ContactRollDrive.{p}") for p in LOAD_VALUES]

        class Count:
            def datachange_notification(self, node, val, data):
                on_change()

        sub = await c.create_subscription(100, Count())
        await sub.subscribe_data_change(nodes)
        ready()
        await done()
