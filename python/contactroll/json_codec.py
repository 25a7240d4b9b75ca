"""The one JSON encoding of every file contactroll writes (docs/scenario-format.md, "Files
contactroll writes"): JSON has no inf, so ±inf travel as ±1e300 (which the core reads as inf)
and NaN as null."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["JSON_INF", "json_safe", "json_text", "from_json_safe", "plain_lists"]

#: Infinity in every JSON file contactroll writes (JSON has no inf): the core reads values of
#: magnitude >= 1e300 as inf, and so does :func:`from_json_safe`.
JSON_INF = 1e300


def plain_lists(x: Any) -> Any:
    """``x`` with every tuple a list (the TOML/JSON shape of a tree)."""
    if isinstance(x, dict):
        return {k: plain_lists(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain_lists(v) for v in x]
    return x


def json_safe(x: Any) -> Any:
    """A tree made safe for JSON, the one encoding of every file contactroll writes
    (docs/scenario-format.md, "Files contactroll writes"): ±inf as ±:data:`JSON_INF` (1e300,
    which the core reads as inf), NaN as ``null``; NumPy scalars and arrays as plain numbers
    and lists; keys as strings."""
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if hasattr(x, "tolist") and callable(x.tolist):  # NumPy arrays and scalars
        x = x.tolist()
        if isinstance(x, list):
            return json_safe(x)
    if isinstance(x, float):
        if math.isnan(x):
            return None
        if math.isinf(x):
            return JSON_INF if x > 0 else -JSON_INF
    return x


def json_text(x: Any) -> str:
    """``x`` as the JSON text contactroll writes: :func:`json_safe`, indented, one newline."""
    import json

    return json.dumps(json_safe(x), indent=2, allow_nan=False) + "\n"


def from_json_safe(x: Any) -> Any:
    """Inverse of :func:`json_safe`: values of magnitude >= 1e300 become ±inf."""
    if isinstance(x, dict):
        return {k: from_json_safe(v) for k, v in x.items()}
    if isinstance(x, list):
        return [from_json_safe(v) for v in x]
    if isinstance(x, float) and abs(x) >= JSON_INF:
        return math.copysign(math.inf, x)
    return x
