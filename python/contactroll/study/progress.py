"""The progress line of a study on stderr: cases done / failed of the total and the ETA,
redrawn in place on a terminal, a line per tenth of the study otherwise (a log)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


def _duration(s: float) -> str:
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


class Progress:
    """Counts finished cases; ``already`` were finished by an earlier run (not in the ETA)."""

    def __init__(self, total: int, already: int = 0, stream: TextIO | None = None) -> None:
        self.total, self.already = total, already
        self.done = self.failed = self.lost = 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.started = time.perf_counter()
        self._drawn = 0.0
        self._tenth = -1

    def line(self) -> str:
        """``120/1000 done, 2 failed, ETA 1m20s``."""
        finished = self.already + self.done
        new = self.done
        elapsed = time.perf_counter() - self.started
        left = self.total - finished
        eta = _duration(elapsed / new * left) if new and left else ("-" if left else "0s")
        lost = f", {self.lost} lost" if self.lost else ""
        return f"{finished}/{self.total} done, {self.failed} failed{lost}, ETA {eta}"

    def case(self, status: str) -> None:
        """One case finished with ``status`` (``ok``, ``failed`` or ``lost``)."""
        if status == "lost":
            self.lost += 1
        else:
            self.done += 1
            self.failed += status == "failed"
        self._draw()

    def _draw(self, final: bool = False) -> None:
        now = time.perf_counter()
        if self.tty:
            if final or now - self._drawn > 0.2:
                bar = int(30 * (self.already + self.done) / max(self.total, 1))
                text = f"\rstudy [{'#' * bar}{' ' * (30 - bar)}] {self.line()}"
                self.stream.write(text + ("\n" if final else ""))
                self.stream.flush()
                self._drawn = now
            return
        tenth = int(10 * (self.already + self.done) / max(self.total, 1))
        if tenth > self._tenth or (final and self._tenth < 0):
            self._tenth = tenth
            self.stream.write(f"study: {self.line()}\n")
            self.stream.flush()

    def close(self) -> None:
        self._draw(final=True)
