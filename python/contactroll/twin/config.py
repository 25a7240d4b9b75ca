"""The twin's config file (TOML): ports, users, limits and the state folder.

```toml
[opcua]
host = "127.0.0.1"          # bind address; 127.0.0.1 unless configured
port = 4840
anonymous = "off"           # or "read-only"
max_message_size = 1048576  # bytes of one request or response
max_nodes_per_request = 1000

[hmi]
host = "127.0.0.1"
port = 8080                 # 0: no HMI

[twin]
state_dir = "twin-state"    # relative to this file; server certificate, trust list, audit log
batch = 0.002               # s of simulated time stepped per wall-clock deadline
lead = 0.05                 # s the simulated time may run ahead (one 20 Hz publishing period)
time_scale = 1.0            # simulated seconds per wall-clock second
winding_acceleration = 1.0  # winding-clock seconds per simulated second (the roll grows faster)
nip_force_max = 20000.0     # N, MaxValue of NipForce (default: the drives' peak force)
damping_constant_max = 1e6  # N·s/m, MaxValue of DampingConstant

[users.alice]
role = "operator"           # or "viewer"
password_hash = "scrypt$16384$8$1$..."   # `contactroll twin hash`
```
Every problem is a :class:`TwinConfigError` with one line naming the field.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .users import ROLES, check_hash_format

__all__ = ["TwinConfig", "TwinConfigError", "load_twin_config", "UserEntry"]


class TwinConfigError(ValueError):
    """A bad twin config: ``str()`` is one line naming the field."""


@dataclass(frozen=True)
class UserEntry:
    name: str
    role: str
    password_hash: str


@dataclass
class TwinConfig:
    opcua_host: str = "127.0.0.1"
    opcua_port: int = 4840
    anonymous: str = "off"
    max_message_size: int = 1024 * 1024
    max_nodes_per_request: int = 1000
    hmi_host: str = "127.0.0.1"
    hmi_port: int = 8080
    state_dir: Path = Path("twin-state")
    batch: float = 0.002
    lead: float = 0.05
    time_scale: float = 1.0
    winding_acceleration: float = 1.0
    nip_force_max: float | None = None
    damping_constant_max: float = 1e6
    users: dict[str, UserEntry] = field(default_factory=dict)


_SECTIONS = {
    "opcua": {"host", "port", "anonymous", "max_message_size", "max_nodes_per_request"},
    "hmi": {"host", "port"},
    "twin": {
        "state_dir",
        "batch",
        "lead",
        "time_scale",
        "winding_acceleration",
        "nip_force_max",
        "damping_constant_max",
    },
    "users": None,
}


def _number(where: str, value: Any, lo: float, hi: float, integer: bool = False) -> float:
    ok_type = isinstance(value, int) if integer else isinstance(value, int | float)
    if isinstance(value, bool) or not ok_type or not math.isfinite(value) or not lo <= value <= hi:
        kind = "an integer" if integer else "a number"
        raise TwinConfigError(f"{where}: {value!r} is not {kind} in the allowed range [{lo}, {hi}]")
    return value


def _string(where: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise TwinConfigError(f"{where}: {value!r} is not a non-empty string")
    return value


def parse_twin_config(data: dict[str, Any], base: Path) -> TwinConfig:
    """A validated config from the parsed TOML ``data``; relative paths against ``base``."""
    for key, value in data.items():
        if key not in _SECTIONS:
            raise TwinConfigError(f"{key}: unknown section (allowed: {', '.join(_SECTIONS)})")
        if not isinstance(value, dict):
            raise TwinConfigError(f"{key}: must be a table")
        allowed = _SECTIONS[key]
        for k in value if allowed is not None else ():
            if k not in allowed:
                raise TwinConfigError(
                    f"{key}.{k}: unknown key (allowed: {', '.join(sorted(allowed))})"
                )
    c = TwinConfig()
    o, h, t = data.get("opcua", {}), data.get("hmi", {}), data.get("twin", {})
    c.opcua_host = _string("opcua.host", o.get("host", c.opcua_host))
    c.opcua_port = int(_number("opcua.port", o.get("port", c.opcua_port), 0, 65535, True))
    c.anonymous = o.get("anonymous", c.anonymous)
    if c.anonymous not in ("off", "read-only"):
        raise TwinConfigError(f"opcua.anonymous: {c.anonymous!r} is not 'off' or 'read-only'")
    c.max_message_size = int(
        _number(
            "opcua.max_message_size",
            o.get("max_message_size", c.max_message_size),
            8192,
            16 * 1024 * 1024,
            True,
        )
    )
    c.max_nodes_per_request = int(
        _number(
            "opcua.max_nodes_per_request",
            o.get("max_nodes_per_request", c.max_nodes_per_request),
            1,
            10000,
            True,
        )
    )
    c.hmi_host = _string("hmi.host", h.get("host", c.hmi_host))
    c.hmi_port = int(_number("hmi.port", h.get("port", c.hmi_port), 0, 65535, True))
    state = Path(_string("twin.state_dir", t.get("state_dir", str(c.state_dir)))).expanduser()
    c.state_dir = state if state.is_absolute() else base / state
    c.batch = _number("twin.batch", t.get("batch", c.batch), 1e-4, 0.1)
    c.lead = _number("twin.lead", t.get("lead", c.lead), 0.0, 1.0)
    c.time_scale = _number("twin.time_scale", t.get("time_scale", c.time_scale), 0.01, 100.0)
    c.winding_acceleration = _number(
        "twin.winding_acceleration", t.get("winding_acceleration", 1.0), 0.01, 1000.0
    )
    if "nip_force_max" in t:
        c.nip_force_max = _number("twin.nip_force_max", t["nip_force_max"], 1.0, 1e7)
    c.damping_constant_max = _number(
        "twin.damping_constant_max",
        t.get("damping_constant_max", c.damping_constant_max),
        1.0,
        1e9,
    )
    for name, entry in data.get("users", {}).items():
        where = f"users.{name}"
        if not isinstance(entry, dict):
            raise TwinConfigError(f"{where}: must be a table with role and password_hash")
        unknown = set(entry) - {"role", "password_hash"}
        if unknown:
            raise TwinConfigError(
                f"{where}.{sorted(unknown)[0]}: unknown key (allowed: password_hash, role)"
            )
        role = entry.get("role")
        if role not in ROLES:
            raise TwinConfigError(f"{where}.role: {role!r} is not one of {', '.join(ROLES)}")
        if "password_hash" not in entry:
            raise TwinConfigError(f"{where}.password_hash: missing (a user needs a password hash)")
        why = check_hash_format(entry["password_hash"])
        if why:
            raise TwinConfigError(f"{where}.password_hash: {why}")
        c.users[name] = UserEntry(name, role, entry["password_hash"])
    return c


def load_twin_config(path: Path | None) -> TwinConfig:
    """The config of ``path`` (None: the defaults, state folder ``./twin-state``)."""
    if path is None:
        return parse_twin_config({}, Path.cwd())
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TwinConfigError(f"--config: {path} does not exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TwinConfigError(f"{path}: not valid TOML: {exc}") from None
    return parse_twin_config(data, path.resolve().parent)
