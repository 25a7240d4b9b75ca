"""The report's figures drawn beside the run (``contactroll simulate``).

Importing matplotlib and drawing the figures is most of what ``make run`` waits for (0.3 s and
0.4 s against 0.05 s of simulation). :func:`start_drawer`, called once the scenario is loaded,
forks a drawer process that imports the figure code while the command runs the simulation,
builds the summary and writes the result files. Handed the result (pickled through a pipe:
10 MB, 30 ms for the default scenario) and the folder being written (:meth:`Drawer.draw`), it
draws the figures in two processes, itself and a fork of itself (the machine's two CPUs),
alternating down the list; each writes its PNGs into the folder. The command writes
``report.html`` when both are done, so the report is complete when the command returns, as
before. Where ``os.fork`` is missing or the drawer fails,
:func:`~contactroll.report.html.write_report` draws in the command's own process.

The drawer and its fork are a process group of their own: Ctrl-C reaches the command only,
which ends them (:meth:`Drawer.close`) before it removes what it had written.
"""

from __future__ import annotations

import json
import os
import pickle
import signal
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..result import Result

__all__ = ["Drawer", "DrawerError", "start_drawer"]


class DrawerError(RuntimeError):
    """The drawer gave no figures (it failed or ended); they are then drawn in process."""


def start_drawer() -> Drawer | None:
    """A drawer process importing the figure code from now on; None where ``os.fork`` is
    missing or fails."""
    if not hasattr(os, "fork"):
        return None
    import numpy  # noqa: F401 - the command needs it next: imported once, shared by the fork

    try:
        return Drawer()
    except OSError:
        return None


class Drawer:
    """A forked process that draws a result's figures on request (once)."""

    def __init__(self) -> None:
        request_r, request_w = os.pipe()
        reply_r, reply_w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the drawer: never returns
            code = 1
            try:
                os.close(request_w)
                os.close(reply_r)
                code = _serve(request_r, reply_w)
            finally:
                os._exit(code)
        os.close(request_r)
        os.close(reply_w)
        try:
            os.setpgid(pid, pid)  # also done by the drawer: whichever runs first
        except OSError:
            pass  # it has already done so (or ended)
        self._pid: int | None = pid
        self._request: int | None = request_w
        self._reply: int | None = reply_r

    def draw(self, directory: Path, result: Result) -> list[tuple[str, str, bool]]:
        """Draw the report's figures of ``result`` into ``directory``; ``(file, title,
        drawn)`` of each in page order (a figure that does not apply is not drawn).

        Raises
        ------
        DrawerError
            If the drawer failed, or was already used or closed.
        """
        if self._request is None or self._reply is None:
            raise DrawerError("the drawer was used or closed")
        try:
            with os.fdopen(self._request, "wb") as fh:
                self._request = None
                pickle.dump((str(directory), result), fh, protocol=pickle.HIGHEST_PROTOCOL)
            with os.fdopen(self._reply, encoding="utf-8") as fh:
                self._reply = None
                reply = fh.read()
            self._wait()
        except BrokenPipeError:  # the drawer ended before reading
            self.close()
            raise DrawerError("the drawer ended before it was handed the result") from None
        except BaseException:  # Ctrl-C, say: end the drawers before the folder is removed
            self.close()
            raise
        try:
            answer = json.loads(reply)
        except ValueError:
            raise DrawerError("the drawer ended without an answer") from None
        if "error" in answer:
            raise DrawerError(answer["error"])
        return [(str(n), str(t), bool(ok)) for n, t, ok in answer["figures"]]

    def close(self) -> None:
        """End the drawer and its fork if they still run (unused, or interrupted)."""
        for fd in (self._request, self._reply):
            if fd is not None:
                os.close(fd)
        self._request = self._reply = None
        if self._pid is not None:
            try:
                os.killpg(self._pid, signal.SIGKILL)
            except OSError:
                pass  # the group is gone already
            self._wait()

    def _wait(self) -> None:
        if self._pid is not None:
            try:
                os.waitpid(self._pid, 0)
            except ChildProcessError:
                pass
            self._pid = None


def _serve(request_fd: int, reply_fd: int) -> int:
    """The drawer: import the figure code, wait for the result, draw its figures, answer."""
    try:
        os.setpgid(0, 0)
    except OSError:
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the command handles Ctrl-C and ends us
    from . import figures, state, winding  # noqa: F401 - matplotlib and the figure code, now
    from .html import figure_specs

    with os.fdopen(request_fd, "rb") as fh:
        try:
            directory, result = pickle.load(fh)
        except EOFError:  # the command ended without a report
            return 0
    try:
        answer = {"figures": _draw_in_two(result, Path(directory), figure_specs(result))}
    except Exception as exc:  # noqa: BLE001 - the command draws in process and says why
        answer = {"error": _one_line(exc)}
    with os.fdopen(reply_fd, "w", encoding="utf-8") as fh:
        fh.write(json.dumps(answer))
    return 0


def _draw_in_two(result, directory: Path, specs) -> list[tuple[str, str, bool]]:
    """Draw ``specs`` into ``directory``: every other one in a fork of this process."""
    from .html import draw_figures

    share, mine = specs[1::2], specs[0::2]
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            os.close(read_fd)
            try:
                answer = {"figures": draw_figures(result, directory, share)}
            except Exception as exc:  # noqa: BLE001 - reported by the drawer
                answer = {"error": _one_line(exc)}
            with os.fdopen(write_fd, "w", encoding="utf-8") as fh:
                fh.write(json.dumps(answer))
            code = 0
        finally:
            os._exit(code)
    os.close(write_fd)
    try:
        drawn = draw_figures(result, directory, mine)
    finally:
        with os.fdopen(read_fd, encoding="utf-8") as fh:
            reply = fh.read()
        os.waitpid(pid, 0)
    other = json.loads(reply) if reply else {"error": "the drawer's fork ended without answer"}
    if "error" in other:
        raise RuntimeError(other["error"])
    by_name = {n: (n, t, ok) for n, t, ok in drawn + [tuple(x) for x in other["figures"]]}
    return [by_name[name] for name, _, _ in specs]


def _one_line(exc: Exception) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())
