"""Users, roles and the audit log of the twin.

Passwords are stored as scrypt hashes (``scrypt$N$r$p$salt$hash``, salt and hash in hex);
roles are enforced by contactroll itself: an ``operator`` may write and call methods, a
``viewer`` may only read. Every accepted or refused write goes to the audit log, one JSON
object a line: ``time, user, via, node, old, new, result``.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import hmac
import json
import os
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["ROLES", "User", "Users", "hash_password", "verify_password", "AuditLog", "ANONYMOUS"]

ROLES = ("operator", "viewer")
_N, _R, _P = 2**14, 8, 1


@dataclass(frozen=True)
class User:
    """A logged-in user (``name`` None: anonymous)."""

    name: str | None
    role: str

    @property
    def may_write(self) -> bool:
        return self.role == "operator"

    @property
    def label(self) -> str:
        return self.name or "anonymous"


ANONYMOUS = User(None, "viewer")


def hash_password(password: str, salt: bytes | None = None) -> str:
    """The stored form of ``password``: ``scrypt$N$r$p$salt$hash``."""
    salt = os.urandom(16) if salt is None else salt
    digest = hashlib.scrypt(password.encode(), salt=salt, n=_N, r=_R, p=_P, dklen=32)
    return f"scrypt${_N}${_R}${_P}${salt.hex()}${digest.hex()}"


def check_hash_format(stored: str) -> str | None:
    """Why ``stored`` is not a password hash of this module, or None."""
    parts = stored.split("$") if isinstance(stored, str) else []
    if len(parts) != 6 or parts[0] != "scrypt":
        return "not a scrypt$N$r$p$salt$hash string (make one with `contactroll twin hash`)"
    try:
        n, r, p = (int(x) for x in parts[1:4])
        bytes.fromhex(parts[4])
        bytes.fromhex(parts[5])
    except ValueError:
        return "its N, r, p are not integers or its salt/hash are not hex"
    if not (2 <= n <= 2**20 and 1 <= r <= 32 and 1 <= p <= 16):
        return "its cost N, r, p are outside [2, 2^20], [1, 32], [1, 16]"
    return None


def verify_password(password: str, stored: str) -> bool:
    """Whether ``password`` matches the stored hash (constant-time comparison)."""
    if check_hash_format(stored) is not None or not isinstance(password, str):
        return False
    _, n, r, p, salt, digest = stored.split("$")
    got = hashlib.scrypt(
        password.encode(), salt=bytes.fromhex(salt), n=int(n), r=int(r), p=int(p), dklen=32
    )
    return hmac.compare_digest(got, bytes.fromhex(digest))


def _plain(value: Any) -> Any:
    """A JSON-safe form of a written value (NaN/inf and odd types as strings)."""
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float):
        return value if value == value and abs(value) != float("inf") else repr(value)
    return repr(value)


class AuditLog:
    """Append-only JSON-lines log; each line is written and flushed whole under a lock."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()

    def write(
        self, user: User, via: str, node: str, old: Any, new: Any, result: str
    ) -> dict[str, Any]:
        entry = {
            "time": _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds"),
            "user": user.label,
            "role": user.role,
            "via": via,
            "node": node,
            "old": _plain(old),
            "new": _plain(new),
            "result": result,
        }
        line = json.dumps(entry, allow_nan=False) + "\n"
        with self._lock, open(self.path, "a", encoding="utf-8") as f:
            f.write(line)
            f.flush()
        return entry

    def entries(self) -> list[dict[str, Any]]:
        if not self.path.exists():
            return []
        return [json.loads(x) for x in self.path.read_text(encoding="utf-8").splitlines() if x]


class Users:
    """The configured users (name → role, password hash) and the anonymous policy."""

    def __init__(self, entries: dict[str, Any], anonymous_read_only: bool = False) -> None:
        self.entries = entries
        self.anonymous_read_only = anonymous_read_only

    def login(self, name: str | None, password: str | None) -> User | None:
        """The user for these credentials, or None (refused)."""
        if name is None and password is None:
            return ANONYMOUS if self.anonymous_read_only else None
        entry = self.entries.get(name) if isinstance(name, str) else None
        if entry is None or not verify_password(password or "", entry.password_hash):
            return None
        return User(name, entry.role)

    def of(self, name: str | None) -> User:
        """The user of a logged-in session's name (anonymous: a viewer)."""
        entry = self.entries.get(name) if name else None
        return User(name, entry.role) if entry else ANONYMOUS
