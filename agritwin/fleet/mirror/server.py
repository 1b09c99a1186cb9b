"""The mirror's server: one port for the page, its API, the robots' link and the browsers' live feed.

| path | token | what |
|---|---|---|
| `/`, `/static/…` | no | the page (plain HTML/JS/CSS shipped with the package; it holds no data) |
| `GET /api/state` | yes | the whole state as JSON (`MirrorState.snapshot` + server counters) |
| `GET /api/frame/<robot>.jpg` | yes | the robot's latest camera frame (rows drawn by the robot) |
| `GET /api/camera/<robot>.jpg` | yes | the twin's camera view of that robot (rendered here, rows drawn) |
| WebSocket `/robot` | yes | a robot: Hello first, then Telemetry, work and frame messages (`protocol`) |
| WebSocket `/ws` | yes | a browser: a snapshot, then batches of updates |

The token comes as `Authorization: Bearer T` or `?token=T` (a browser cannot set headers on a WebSocket);
a missing or wrong one gets HTTP 401 and is counted. A malformed robot message is refused and counted; after
`max_bad_messages` on one connection it is closed; other clients never notice. Binds to loopback unless told.

Acks: every robot message taken (and every repeat of one, whose first ack may have been lost) is answered with the
fleet protocol's Ack, so a robot's RobotLinkAgent empties its outbox here as it does at the central unit. The
mirror sends a robot nothing else, so its acks carry `sync_seq = -1` ("nothing sent to you"): an agent's sync
target only ever rises (`max`), and -1 leaves it where its central unit put it, where any other value could leave
an agent waiting forever for messages that never come. `sent_s` is the mirror's clock. A robot too far behind in
reading its acks (`robot_buffer_limit_bytes`) is skipped (counted): it sends again and is acked then.

One connection per robot: a hello naming a robot that already has a connection takes the robot over (a robot back
after a network drop must not wait for its dead connection to time out); the older connection is closed with
`CLOSE_REPLACED` and its reason, and counted (`robots_replaced`); what still arrives on it is not taken.

Browser updates: every accepted robot message marks its robot changed; changes are sent at most
`batch_interval_s` later, coalesced into one batch for all browsers (encoded once). A batch lists every message
it covers (robot, seq, stamp), so a browser can tell it has missed nothing; every `status_interval_s` a batch
refreshes all robots (link ages move on without messages). A browser further behind than
`browser_buffer_limit_bytes` is disconnected (counted): the page reconnects and starts again from a snapshot.
"""

from __future__ import annotations

import asyncio
import json
import re
import threading
import time
from dataclasses import dataclass, replace
from http import HTTPStatus
from importlib import resources
from typing import Optional
from urllib.parse import urlsplit

from websockets.asyncio.server import broadcast, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Response

from agritwin.errors import AgritwinError, ProtocolError, bounded_reason
from agritwin.fleet.messages import MAX_MESSAGE_BYTES, Ack, Hello, encode as encode_fleet
from agritwin.fleet.mirror.protocol import CLOSE_REPLACED, decode
from agritwin.fleet.mirror.state import MirrorState
from agritwin.fleet.ws_transport import token_matches
from agritwin.types import Pose2D

STATIC_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
                ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml"}
# Nothing is fetched from elsewhere: the page must work on a farm with no internet.
CSP = ("default-src 'self'; img-src 'self' data:; connect-src 'self' ws: wss:; style-src 'self'; "
       "script-src 'self'; frame-ancestors 'none'")
IMAGE_PATH = re.compile(r"^/api/(frame|camera)/([A-Za-z0-9_.-]{1,64})\.jpg$")
CLOSE_POLICY = 1008  # RFC 6455: policy violation
CLOSE_TRY_LATER = 1013
# The mirror sends robots no missions: "the last message sent to you" is none (see the module docstring).
NOTHING_SENT_SEQ = -1
CLOSE_POLL_S = 0.05  # how often close() looks whether the connections' tasks have ended


@dataclass(frozen=True)
class ServerParams:
    host: str = "127.0.0.1"  # loopback unless deliberately exposed
    port: int = 8765  # 0: any free port (see .port after start)
    batch_interval_s: float = 0.02
    status_interval_s: float = 1.0
    max_bad_messages: int = 20
    browser_buffer_limit_bytes: int = 4 << 20
    robot_buffer_limit_bytes: int = 1 << 20  # unread acks to one robot beyond which its next acks are skipped
    max_rejection_log: int = 100
    start_timeout_s: float = 10.0
    stop_timeout_s: float = 5.0

    def __post_init__(self) -> None:
        for name in ("batch_interval_s", "status_interval_s"):
            if not getattr(self, name) > 0:
                raise AgritwinError(f"mirror: {name} must be > 0, got {getattr(self, name)}")
        if not 0 <= self.port <= 65535:
            raise AgritwinError(f"mirror: port must be in 0..65535, got {self.port}")


def _static_files() -> dict[str, tuple[bytes, str]]:
    root = resources.files("agritwin.fleet.mirror") / "static"
    files = {}
    for entry in root.iterdir():
        suffix = "." + entry.name.rsplit(".", 1)[-1]
        if entry.is_file() and suffix in STATIC_TYPES:
            files["/static/" + entry.name] = (entry.read_bytes(), STATIC_TYPES[suffix])
    files["/"] = files["/static/index.html"]
    return files


def _response(status: HTTPStatus, body: bytes, content_type: str) -> Response:
    headers = Headers([("Content-Type", content_type), ("Content-Length", str(len(body))),
                       ("Cache-Control", "no-store"), ("X-Content-Type-Options", "nosniff"),
                       ("Content-Security-Policy", CSP), ("Connection", "close")])
    return Response(status.value, status.phrase, headers, body)


def _text(status: HTTPStatus, text: str) -> Response:
    return _response(status, (text + "\n").encode(), "text/plain; charset=utf-8")


class MirrorServer:
    """Runs in its own thread with its own asyncio loop: `start()`, then `close()`."""

    def __init__(self, state: MirrorState, *, token: str, params: ServerParams = ServerParams(), twin=None,
                 clock=time.monotonic) -> None:
        if not token:
            raise ProtocolError("token: an empty token would let anyone in")
        self.state = state
        self.params = params
        self.twin = twin
        self.clock = clock
        self._token = token.encode()
        self._static = _static_files()
        self.port: Optional[int] = None
        self.rejected_auth = 0
        self.rejected_messages = 0
        self.rejections: list[str] = []
        self.browsers_dropped = 0
        self.robots_replaced = 0
        self.acks_sent = 0
        self.acks_skipped = 0
        self.batches_sent = 0
        self.replay: Optional[dict] = None
        self._robots: dict = {}
        self._browsers: set = set()
        self._dirty: set[str] = set()
        self._pending: list[list] = []
        self._flush_handle = None
        self._last_rows = None
        self._last_alerts = None
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._thread: Optional[threading.Thread] = None
        self._stop: Optional[asyncio.Event] = None
        self._tasks: set = set()

    # ---- life cycle ---------------------------------------------------------------------------------------------
    @property
    def url(self) -> str:
        return f"http://{self.params.host}:{self.port}/"

    def start(self) -> "MirrorServer":
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="mirror", daemon=True)
        self._thread.start()
        try:
            self.port = asyncio.run_coroutine_threadsafe(self._open(), self._loop).result(self.params.start_timeout_s)
        except OSError as exc:
            self._stop_loop()
            raise AgritwinError(f"mirror: cannot listen on {self.params.host}:{self.params.port}: "
                                f"{exc.strerror or exc}") from None
        return self

    async def _open(self) -> int:
        self._stop = asyncio.Event()
        ready: asyncio.Future = self._loop.create_future()

        async def run() -> None:
            try:
                async with serve(self._connection, self.params.host, self.params.port,
                                 process_request=self._http, max_size=MAX_MESSAGE_BYTES, compression=None) as srv:
                    ready.set_result(srv.sockets[0].getsockname()[1])
                    status = self._loop.create_task(self._status_ticks())
                    await self._stop.wait()
                    status.cancel()
            except OSError as exc:
                if not ready.done():
                    ready.set_exception(exc)

        self._spawn(run())
        return await ready

    def _spawn(self, coro) -> asyncio.Task:
        task = self._loop.create_task(coro)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    def close(self) -> None:
        if self._loop is None or self._loop.is_closed():
            return
        if self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
            for _ in range(int(self.params.stop_timeout_s / CLOSE_POLL_S)):
                if not self._tasks:
                    break
                time.sleep(CLOSE_POLL_S)
        self._stop_loop()
        if self.twin is not None:
            self.twin.close()

    def _stop_loop(self) -> None:
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(self.params.stop_timeout_s)
        if not self._thread.is_alive():
            self._loop.close()

    # ---- HTTP ---------------------------------------------------------------------------------------------------
    def _authorized(self, request) -> bool:
        if token_matches(request, self._token):
            return True
        self.rejected_auth += 1
        return False

    async def _http(self, connection, request):
        """GET everything; HEAD the same without a body; any other method 405 (nothing here changes state)."""
        path = urlsplit(request.path).path
        websocket = path in ("/robot", "/ws")
        allowed = ("GET",) if websocket else ("GET", "HEAD")
        if request.method not in allowed:
            response = _text(HTTPStatus.METHOD_NOT_ALLOWED, f"method {request.method[:16]} not allowed here")
            response.headers["Allow"] = ", ".join(allowed)
            return response
        response = await self._http_get(request, path)
        if request.method == "HEAD" and response is not None:
            # Same status and headers (Content-Length included, as HTTP wants), no body.
            response = Response(response.status_code, response.reason_phrase, response.headers, b"")
        return response

    async def _http_get(self, request, path: str):
        if path in self._static:
            body, kind = self._static[path]
            return _response(HTTPStatus.OK, body, kind)
        if path not in ("/robot", "/ws", "/api/state") and not IMAGE_PATH.match(path):
            return _text(HTTPStatus.NOT_FOUND, f"no such page: {path}")
        if not self._authorized(request):
            return _text(HTTPStatus.UNAUTHORIZED, "a valid token is required")
        if path in ("/robot", "/ws"):
            return None  # go on with the WebSocket handshake
        if path == "/api/state":
            body = json.dumps(self.snapshot(), separators=(",", ":")).encode()
            return _response(HTTPStatus.OK, body, "application/json")
        kind, robot_id = IMAGE_PATH.match(path).groups()
        rec = self.state.robots.get(robot_id)
        if rec is None:
            return _text(HTTPStatus.NOT_FOUND, f"no robot {robot_id!r}")
        if kind == "frame":
            if rec.frame is None:
                return _text(HTTPStatus.NOT_FOUND, f"robot {robot_id!r} has sent no camera frame yet")
            return _response(HTTPStatus.OK, rec.frame.jpeg, "image/jpeg")
        return await self._twin_view(robot_id)

    async def _twin_view(self, robot_id: str) -> Response:
        if self.twin is None:
            return _text(HTTPStatus.SERVICE_UNAVAILABLE,
                         "the mirror has no field to render: start it with --field or --scenario")
        poses = {rid: Pose2D(r.telemetry.x_m, r.telemetry.y_m, r.telemetry.heading_rad)
                 for rid, r in self.state.robots.items() if r.telemetry is not None}
        if robot_id not in poses:
            return _text(HTTPStatus.NOT_FOUND, f"robot {robot_id!r} has reported no pose yet")
        jpeg = await self._loop.run_in_executor(self.twin.executor, self.twin.view_jpeg, robot_id, poses)
        return _response(HTTPStatus.OK, jpeg, "image/jpeg")

    # ---- WebSocket ----------------------------------------------------------------------------------------------
    async def _connection(self, ws) -> None:
        if urlsplit(ws.request.path).path == "/robot":
            await self._robot(ws)
        else:
            await self._browser(ws)

    def _reject(self, reason: str) -> None:
        self.rejected_messages += 1
        if len(self.rejections) < self.params.max_rejection_log:
            # Bounded: a reason may quote the sender's input, and the log is in every browser's snapshot.
            self.rejections.append(bounded_reason(reason))

    async def _robot(self, ws) -> None:
        robot_id, bad = None, 0
        try:
            async for raw in ws:
                if robot_id is not None and self._robots.get(robot_id) is not ws:
                    return  # taken over by a newer connection of this robot
                try:
                    msg = decode(raw)
                    self.state.check(msg)
                    if robot_id is None and not isinstance(msg, Hello):
                        raise ProtocolError("type: a robot's first message must be a hello")
                    if robot_id is not None and msg.robot_id != robot_id:
                        raise ProtocolError(f"robot_id: {msg.robot_id!r} on the connection of {robot_id!r}")
                except ProtocolError as exc:
                    self._reject(str(exc))
                    bad += 1
                    if bad >= self.params.max_bad_messages:
                        await ws.close(CLOSE_POLICY, "too many malformed messages")
                        return
                    continue
                opens = robot_id is None
                if opens:
                    robot_id = msg.robot_id
                    self._bind(robot_id, ws)
                self.accept(msg, opens_connection=opens)
                self._ack(ws, msg)
        except ConnectionClosed:
            pass
        finally:
            if robot_id is not None and self._robots.get(robot_id) is ws:
                del self._robots[robot_id]
                self.state.set_connected(robot_id, False)
                self._changed(robot_id)

    def _bind(self, robot_id: str, ws) -> None:
        older = self._robots.get(robot_id)
        self._robots[robot_id] = ws
        self.state.set_connected(robot_id, True)
        if older is not None:
            self.robots_replaced += 1
            self._spawn(older.close(CLOSE_REPLACED, f"replaced by a newer connection of robot {robot_id!r}"))

    def _ack(self, ws, msg) -> None:
        # Written without waiting: a robot slow to read its acks must not hold up reading its messages.
        if ws.transport is None or ws.transport.get_write_buffer_size() > self.params.robot_buffer_limit_bytes:
            self.acks_skipped += 1
            return
        broadcast([ws], encode_fleet(Ack(robot_id=msg.robot_id, seq=msg.seq, sent_s=self.clock(),
                                         sync_seq=NOTHING_SENT_SEQ)))
        self.acks_sent += 1

    def accept(self, msg, *, opens_connection: bool = False) -> None:
        """A validated robot message (from a connection or a replay), on the server's loop; `opens_connection`:
        the hello that bound a new connection (MirrorState.apply)."""
        if self.state.apply(msg, self.clock(), opens_connection=opens_connection):
            self._pending.append([msg.robot_id, msg.seq, msg.stamp_s])
            self._changed(msg.robot_id)

    def _changed(self, robot_id: str) -> None:
        self._dirty.add(robot_id)
        if self._flush_handle is None:
            self._flush_handle = self._loop.call_later(self.params.batch_interval_s, self._flush)

    async def _browser(self, ws) -> None:
        # Sent synchronously and joined at once: no batch can fall between the snapshot and the first batch.
        broadcast([ws], json.dumps({"type": "snapshot", **self.snapshot()}, separators=(",", ":")))
        self._browsers.add(ws)
        try:
            async for _ in ws:
                pass  # browsers only listen
        except ConnectionClosed:
            pass
        finally:
            self._browsers.discard(ws)

    def _flush(self, *, everyone: bool = False) -> None:
        self._flush_handle = None
        now = self.clock()
        robots = sorted(self.state.robots) if everyone else sorted(self._dirty)
        rows, alerts = self.state.row_status(), self.state.alerts(now)
        batch = {"type": "batch", "server": self._counters(now), "messages": self._pending,
                 "robots": {rid: self.state.robot_view(rid, now) for rid in robots},
                 "totals": self.state.totals(now, rows)}
        if rows != self._last_rows:
            batch["rows"] = self._last_rows = rows
        if alerts != self._last_alerts or everyone:
            batch["alerts"] = self._last_alerts = alerts
        self._pending, self._dirty = [], set()
        limit = self.params.browser_buffer_limit_bytes
        for ws in list(self._browsers):
            if ws.transport is None or ws.transport.get_write_buffer_size() > limit:
                self._browsers.discard(ws)
                self.browsers_dropped += 1
                self._spawn(ws.close(CLOSE_TRY_LATER, "too far behind: reconnect"))
        broadcast(self._browsers, json.dumps(batch, separators=(",", ":")))
        self.batches_sent += 1

    async def _status_ticks(self) -> None:
        while True:
            await asyncio.sleep(self.params.status_interval_s)
            if self._flush_handle is not None:
                self._flush_handle.cancel()
            self._flush(everyone=True)

    # ---- replay -------------------------------------------------------------------------------------------------
    def start_replay(self, timeline: list, *, speed: float, name: str) -> None:
        """Play (time, message) pairs into the state at `speed` × their recorded pace (replay.replay_messages)."""
        if not timeline or not speed > 0:
            raise AgritwinError("replay: needs at least one sample and a speed > 0")
        self.replay = {"file": name, "t_s": 0.0, "duration_s": timeline[-1][0] - timeline[0][0], "done": False}
        asyncio.run_coroutine_threadsafe(_start(self._spawn, self._play(timeline, speed)), self._loop).result(
            self.params.start_timeout_s)

    async def _play(self, timeline: list, speed: float) -> None:
        t0, start = timeline[0][0], self.clock()
        robots = sorted({m.robot_id for _, m in timeline})
        seq = dict.fromkeys(robots, 0)
        for rid in robots:
            self.state.set_connected(rid, True)
        for t, msg in timeline:
            delay = start + (t - t0) / speed - self.clock()
            if delay > 0:
                await asyncio.sleep(delay)
            self.accept(replace(msg, seq=seq[msg.robot_id]))
            seq[msg.robot_id] += 1
            self.replay["t_s"] = t - t0
        self.replay["done"] = True
        for rid in robots:
            self.state.set_connected(rid, False)
            self._changed(rid)

    # ---- state --------------------------------------------------------------------------------------------------
    def _counters(self, now: float) -> dict:
        return {"now_s": round(now, 3), "robots_connected": sorted(self._robots), "browsers": len(self._browsers),
                "rejected_auth": self.rejected_auth, "rejected_messages": self.rejected_messages,
                "browsers_dropped": self.browsers_dropped, "robots_replaced": self.robots_replaced,
                "acks_sent": self.acks_sent, "acks_skipped": self.acks_skipped,
                "telemetry_accepted": self.state.telemetry_accepted,
                "twin": self.twin is not None, "replay": self.replay}

    def snapshot(self) -> dict:
        now = self.clock()
        return {"server": {**self._counters(now), "rejections": self.rejections[-10:]}, **self.state.snapshot(now)}


async def _start(spawn, coro) -> None:
    spawn(coro)
