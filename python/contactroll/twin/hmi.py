"""The twin's web HMI: FastAPI with a websocket, served by ``contactroll twin`` beside OPC UA.

Login with the twin's users (the same password hashes and roles); a session is a random
token in an HttpOnly, SameSite=Strict cookie. One broadcaster reads the core's latest values
and the rows recorded since its last read at ``rate`` Hz (10–20) and sends the same JSON to
every browser; writes and commands go through the twin's one path (validated, audited as
``via: hmi``). The chart library (uPlot) is installed from npm by the build into ``web/`` and
served from here, never from a CDN.
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import secrets
import socket
import time
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response

from .twin import AlarmWatch, Twin, drive_fault, drive_state
from .users import User, Users

__all__ = ["HmiServer", "WEB", "TREND_COLUMNS"]

_log = logging.getLogger("contactroll.twin.hmi")
WEB = Path(__file__).with_name("web")
UPLOT = WEB / "node_modules" / "uplot" / "dist"
#: Recorded columns sent for the trends (SI), decimated to ``trend_rate`` points a second.
TREND_COLUMNS = ("t", "delta", "f_nip", "f_set", "f_mot", "f_d", "x_cw")
SESSION_SECONDS = 8 * 3600
COOKIE = "contactroll_session"


def winding_progress(core_config: dict[str, Any], radius: float) -> float | None:
    """Fraction of the winding done, (R² − R_core²)/(R_final² − R_core²); None without a
    final diameter in the scenario."""
    w = core_config["winding"]
    final = w.get("final_diameter")
    if not final:
        return None
    rc2, rf2 = w["core_radius"] ** 2, (final / 2) ** 2
    return min(1.0, max(0.0, (radius**2 - rc2) / (rf2 - rc2))) if rf2 > rc2 else None


def _finite(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


class HmiServer:
    """The HMI of a :class:`Twin` on ``host:port``."""

    def __init__(
        self,
        twin: Twin,
        users: Users,
        pacer: Any = None,
        host: str = "127.0.0.1",
        port: int = 8080,
        rate: float = 20.0,
        trend_rate: float = 100.0,
    ) -> None:
        self.twin, self.users, self.pacer = twin, users, pacer
        self.host, self.port, self.rate = host, port, rate
        self.every = max(1, round(1.0 / (trend_rate * twin.sample_time * twin.record_every)))
        self.sessions: dict[str, tuple[User, float]] = {}
        self.clients: set[Any] = set()
        self.alarms: list[dict[str, Any]] = []
        self.alarm_watch = AlarmWatch()
        self.sent = 0
        self._server: Any = None
        self._tasks: list[asyncio.Task[Any]] = []
        self._cursor = 0
        self.app = self._make_app()
        twin.listeners.append(self._on_event)

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def _watch_alarms(self, snap: dict[str, Any]) -> None:
        """Raised and cleared alarms into the list of events shown."""
        for alarm in self.alarm_watch.update(snap):
            self.alarms.append({"t": time.time(), "message": alarm["message"], "alarm": True})
        del self.alarms[:-50]

    def _on_event(self, event: dict[str, Any]) -> None:
        if event["kind"] == "parameter_change":
            self.alarms.append(
                {
                    "t": time.time(),
                    "message": f"{event['node']}: {event['old']} → {event['new']}"
                    f" by {event['user']}",
                }
            )
            del self.alarms[:-50]

    def user_of(self, token: str | None) -> User | None:
        entry = self.sessions.get(token or "")
        if entry is None or entry[1] < time.monotonic():
            return None
        return entry[0]

    def _make_app(self) -> Any:
        app = FastAPI(docs_url=None, redoc_url=None, openapi_url=None)
        hmi = self

        def page(name: str) -> HTMLResponse:
            return HTMLResponse(
                (WEB / name).read_text(encoding="utf-8"), headers={"Cache-Control": "no-store"}
            )

        @app.get("/")
        async def index(request: Request) -> Response:
            if hmi.user_of(request.cookies.get(COOKIE)) is None:
                return page("login.html")
            return page("index.html")

        @app.get("/static/{name}")
        async def static(name: str) -> Response:
            files = {
                "hmi.js": WEB / "hmi.js",
                "hmi.css": WEB / "hmi.css",
                "uPlot.iife.min.js": UPLOT / "uPlot.iife.min.js",
                "uPlot.min.css": UPLOT / "uPlot.min.css",
            }
            path = files.get(name)
            if path is None or not path.is_file():
                return Response(
                    f"{name}: not found (uPlot is installed by `make twin-deps`)", status_code=404
                )
            return FileResponse(path)

        @app.post("/api/login")
        async def login(request: Request) -> Response:
            try:
                body = await request.json()
                name, password = body.get("username"), body.get("password")
            except Exception:
                return JSONResponse({"error": "send JSON {username, password}"}, 400)
            if not isinstance(name, str) or not isinstance(password, str) or not name:
                return JSONResponse({"error": "username and password required"}, 400)
            user = await asyncio.to_thread(hmi.users.login, name, password)
            if user is None:
                _log.warning("HMI login refused for %r", name)
                return JSONResponse({"error": "wrong username or password"}, 401)
            token = secrets.token_urlsafe(32)
            now = time.monotonic()
            for old in [k for k, (_, until) in hmi.sessions.items() if until < now]:
                del hmi.sessions[old]
            hmi.sessions[token] = (user, time.monotonic() + SESSION_SECONDS)
            response = JSONResponse({"user": user.label, "role": user.role})
            response.set_cookie(
                COOKIE, token, httponly=True, samesite="strict", max_age=SESSION_SECONDS
            )
            return response

        @app.post("/api/logout")
        async def logout(request: Request) -> Response:
            hmi.sessions.pop(request.cookies.get(COOKIE, ""), None)
            response = JSONResponse({})
            response.delete_cookie(COOKIE)
            return response

        async def _authorised(request: Request) -> tuple[User | None, dict | None, Response | None]:
            user = hmi.user_of(request.cookies.get(COOKIE))
            if user is None:
                return None, None, JSONResponse({"error": "log in first"}, 401)
            if request.headers.get("content-type", "").split(";")[0] != "application/json":
                return None, None, JSONResponse({"error": "send application/json"}, 415)
            try:
                body = await request.json()
            except Exception:
                return None, None, JSONResponse({"error": "malformed JSON"}, 400)
            if not isinstance(body, dict):
                return None, None, JSONResponse({"error": "send a JSON object"}, 400)
            return user, body, None

        @app.post("/api/write")
        async def write(request: Request) -> Response:
            user, body, refused = await _authorised(request)
            if refused is not None:
                return refused
            node = body.get("node")
            if not isinstance(node, str):
                return JSONResponse({"status": "BadNodeIdInvalid", "message": "node: missing"}, 400)
            outcome = hmi.twin.write(node, body.get("value"), user, "hmi")
            return JSONResponse(
                {"status": outcome.status, "message": outcome.message}, 200 if outcome.good else 400
            )

        @app.post("/api/command")
        async def command(request: Request) -> Response:
            user, body, refused = await _authorised(request)
            if refused is not None:
                return refused
            outcome = hmi.twin.command(str(body.get("name")), user, "hmi")
            return JSONResponse(
                {"status": outcome.status, "message": outcome.message}, 200 if outcome.good else 400
            )

        @app.get("/api/me")
        async def me(request: Request) -> Response:
            user = hmi.user_of(request.cookies.get(COOKIE))
            if user is None:
                return JSONResponse({"error": "log in first"}, 401)
            return JSONResponse(
                {
                    "user": user.label,
                    "role": user.role,
                    "limits": {
                        k: {f: _finite(x) for f, x in vars(v).items()}
                        for k, v in hmi.twin.limits.items()
                    },
                }
            )

        @app.websocket("/ws")
        async def ws(websocket: WebSocket) -> None:
            if hmi.user_of(websocket.cookies.get(COOKIE)) is None:
                await websocket.close(code=4401)
                return
            await websocket.accept()
            hmi.clients.add(websocket)
            try:
                while True:
                    await websocket.receive_text()  # the browser sends nothing; wait for close
            except WebSocketDisconnect:
                pass
            finally:
                hmi.clients.discard(websocket)

        return app

    def message(self) -> str:
        """The JSON every browser gets this tick: latest values, new trend points, alarms."""
        snap = self.twin.snapshot()
        self._watch_alarms(snap)
        fault, reaction = drive_fault(snap)
        cols, self._cursor = self.twin.sim.rows_since(self._cursor)
        every = self.every
        trend = {k: [_finite(float(x)) for x in cols[k][::every]] for k in TREND_COLUMNS}
        pacing = self.pacer.stats() if self.pacer is not None else {}
        values = {k: _finite(v) for k, v in snap.items() if not isinstance(v, list)}
        return json.dumps(
            {
                "values": values,
                "motor_forces": snap["motor_forces"],
                "error_codes": snap["error_codes"],
                "state": drive_state(snap),
                "fault": fault,
                "reaction": reaction,
                "alarms": [a["message"] for a in self.alarm_watch.raised.values()],
                # Per second; None: a step (inf).
                "ramps": {k: _finite(v) for k, v in self.twin.ramps().items()},
                "diameter": 2 * snap["radius"],
                "progress": winding_progress(self.twin.core_config, snap["radius"]),
                "trend": trend,
                "pacing": {
                    k: pacing.get(k)
                    for k in ("missed_deadlines", "missed_samples", "lateness_p99_ms", "batches")
                },
                "events": self.alarms[-10:],
            },
            allow_nan=False,
        )

    async def _broadcast(self) -> None:
        period = 1.0 / self.rate
        while True:
            started = time.monotonic()
            try:
                if self.clients:
                    text = self.message()
                    for ws in list(self.clients):
                        try:
                            await asyncio.wait_for(ws.send_text(text), timeout=period * 4)
                        except Exception:  # a slow or gone browser is dropped, not waited for
                            self.clients.discard(ws)
                    self.sent += 1
                else:
                    self._watch_alarms(self.twin.snapshot())
                    self._cursor = self.twin.sim.rows_since(self._cursor)[1]
            except asyncio.CancelledError:
                raise
            except Exception:
                _log.exception("HMI broadcast failed")
            await asyncio.sleep(max(0.0, period - (time.monotonic() - started)))

    async def start(self) -> None:
        import uvicorn

        sock = socket.socket(socket.AF_INET6 if ":" in self.host else socket.AF_INET)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((self.host, self.port))  # a port in use fails here, as an OSError
        except OSError:
            sock.close()
            raise
        self.port = sock.getsockname()[1]
        config = uvicorn.Config(self.app, log_level="warning", lifespan="off")
        self._server = uvicorn.Server(config)
        self._tasks.append(asyncio.create_task(self._server.serve(sockets=[sock])))
        for _ in range(200):
            if self._server.started:
                break
            await asyncio.sleep(0.02)
        self._tasks.append(asyncio.create_task(self._broadcast()))

    async def stop(self) -> None:
        if self._server is not None:
            self._server.should_exit = True
        for task in self._tasks[1:]:
            task.cancel()
        for task in self._tasks:
            try:
                await asyncio.wait_for(task, 10)
            except (TimeoutError, asyncio.CancelledError):
                pass
