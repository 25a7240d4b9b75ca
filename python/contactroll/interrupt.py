"""Ctrl-C in the ``contactroll`` command: one line, exit code 130, nothing half-written.

The script's entry point installs :func:`install` before it imports anything heavy. The first
SIGINT raises :class:`Interrupted` (a ``BaseException``, so neither ``except Exception`` nor
typer's own KeyboardInterrupt handling swallows it) and ignores further ones, so that the
result writer's clean-up (``contactroll.result_dir``) runs to its end. A SIGINT during the
native run is noticed at the core's next progress call (``py.check_signals()`` in the
bindings). Only the script installs the handler: a library user's Ctrl-C stays theirs.
"""

from __future__ import annotations

import signal
import sys
from typing import Any

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it
MESSAGE = "interrupted; nothing written"


class Interrupted(BaseException):
    """The user pressed Ctrl-C (SIGINT) while the ``contactroll`` command ran."""


def _on_sigint(signum: int, frame: Any) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise Interrupted


def install() -> None:
    """Turn SIGINT into :class:`Interrupted` in this process (the command line only)."""
    signal.signal(signal.SIGINT, _on_sigint)


def interrupted() -> int:
    """Say so in one line on stderr; the exit code."""
    print(MESSAGE, file=sys.stderr, flush=True)
    return EXIT_INTERRUPTED
