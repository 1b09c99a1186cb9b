"""The network transport: WebSocket (RFC 6455, the `websockets` library) over TCP, with a shared token.

Same interface as the in-process transport (`send(msg, now)`, `poll(now)`, `rejected`). Each side runs an asyncio
loop in a background thread; the caller's thread only queues and drains, so the central unit and the robot code
stay synchronous and clock-free. The server checks `Authorization: Bearer TOKEN` (or `?token=TOKEN`) at the
handshake and answers 401 otherwise; a connection's first message must be a Hello from a known robot, which binds
the connection to that robot id, and later messages naming another robot are refused. Every refusal is counted
(`rejected_auth`, `rejected`), none closes the server. What cannot be delivered (no connection yet) is dropped:
the protocol above retransmits.

A robot's client may lose its connection and open a new one (`connections` counts them); the server binds each new
connection by its first message, so the client lets nothing but a Hello out on a new connection until one has gone
(the rest is dropped, counted in `held_back`, and retransmitted by the protocol). `RobotSocketLink` is a robot's
endpoint on a client for its link agent: a fresh Hello first on every connection.
"""

from __future__ import annotations

import asyncio
import hmac
import os
import queue
import secrets
import threading
from dataclasses import dataclass
from http import HTTPStatus
from typing import Iterable, Optional
from urllib.parse import parse_qs, urlsplit

from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.exceptions import ConnectionClosed, InvalidStatus, InvalidURI

from agritwin.errors import ProtocolError, bounded_reason
from agritwin.fleet.messages import MAX_MESSAGE_BYTES, Hello, Message, decode, encode
from agritwin.fleet.transport import MAX_REJECTION_LOG

# Close code for a connection taken over by a newer one of the same robot (4000–4999 are for applications).
CLOSE_REPLACED = 4000
CLOSE_POLICY = 1008  # RFC 6455: policy violation (too many malformed messages)
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
TOKEN_BYTES = 16
# Shorter tokens can be guessed online at a few thousand tries a second; the generated ones have 22 characters.
MIN_TOKEN_CHARS = 16


def resolve_token(given: Optional[str], env_var: str) -> tuple[str, bool]:
    """The token a server uses: the one given, else the environment's, else a new random one (True: made here,
    so the caller prints it)."""
    token = given or os.environ.get(env_var)
    return (token, False) if token else (secrets.token_urlsafe(TOKEN_BYTES), True)


def weak_token_warning(token: str) -> Optional[str]:
    """A warning line for a token given by a person that is too short to resist guessing, else None."""
    if len(token) < MIN_TOKEN_CHARS:
        return (f"agritwin: warning: the token has {len(token)} characters; use at least {MIN_TOKEN_CHARS} "
                "(or leave it out to get a random one)")
    return None


def token_matches(request, token: bytes) -> bool:
    """The handshake's token (`Authorization: Bearer T`, else `?token=T`, for a browser's WebSocket that cannot set
    headers) against ours, compared in constant time. An empty token never matches."""
    header = request.headers.get("Authorization", "")
    given = header[len("Bearer "):] if header.startswith("Bearer ") else ""
    if not given:
        given = parse_qs(urlsplit(request.path).query).get("token", [""])[0]
    return bool(given) and hmac.compare_digest(given.encode(), token)


@dataclass(frozen=True)
class WsParams:
    host: str = "127.0.0.1"  # loopback unless deliberately exposed
    port: int = 0  # 0: any free port (see .url after start)
    start_timeout_s: float = 5.0
    stop_timeout_s: float = 5.0
    reconnect_delay_s: float = 0.5
    max_bad_messages: int = 20  # malformed or misaddressed messages on one connection before it is closed


class _Loop:
    """An asyncio loop in a daemon thread, started and stopped from the caller's thread."""

    def __init__(self) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.rejected = 0
        self.rejections: list[str] = []
        self._inbox: "queue.Queue[Message]" = queue.Queue()
        self._tasks: set = set()

    def _reject(self, reason: str) -> None:
        self.rejected += 1
        if len(self.rejections) < MAX_REJECTION_LOG:
            self.rejections.append(bounded_reason(reason))

    def _spawn(self, coro) -> None:
        task = self.loop.create_task(coro)
        self._tasks.add(task)  # a reference, so the task is not collected before it ends
        task.add_done_callback(self._tasks.discard)

    def poll(self, now: float) -> list[Message]:
        out = []
        while True:
            try:
                out.append(self._inbox.get_nowait())
            except queue.Empty:
                return out

    def _stop_loop(self, timeout_s: float) -> None:
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(timeout_s)
        if not self.thread.is_alive():
            self.loop.close()


class WebSocketServer(_Loop):
    """The central unit's side: one connection per robot."""

    def __init__(self, *, token: str, robot_ids: Iterable[str], params: WsParams = WsParams()):
        if not token:
            raise ProtocolError("token: an empty token would let anyone in")
        super().__init__()
        self.params = params
        self.rejected_auth = 0
        self.replaced = 0  # connections closed because a newer one of the same robot id opened
        self._token = token
        self._robot_ids = frozenset(robot_ids)
        self._conns: dict = {}
        self._stop: Optional[asyncio.Event] = None
        started = asyncio.run_coroutine_threadsafe(self._open(), self.loop)
        try:
            self.port = started.result(params.start_timeout_s)
        except Exception:
            self._stop_loop(params.stop_timeout_s)
            raise

    @property
    def url(self) -> str:
        return f"ws://{self.params.host}:{self.port}/"

    async def _open(self) -> int:
        self._stop = asyncio.Event()
        ready: asyncio.Future = self.loop.create_future()

        async def run() -> None:
            try:
                server_cm = serve(self._handle, self.params.host, self.params.port, process_request=self._authorize,
                                  max_size=MAX_MESSAGE_BYTES)
                server = await server_cm.__aenter__()
            except (OSError, OverflowError) as exc:  # port taken, out of range, unknown host: the caller says so
                ready.set_exception(exc)
                return
            try:
                ready.set_result(server.sockets[0].getsockname()[1])
                await self._stop.wait()
            finally:
                await server_cm.__aexit__(None, None, None)

        self._spawn(run())
        return await ready

    def _authorize(self, connection, request):
        if token_matches(request, self._token.encode()):
            return None
        self.rejected_auth += 1
        return connection.respond(HTTPStatus.UNAUTHORIZED, "a valid token is required\n")

    async def _handle(self, ws) -> None:
        robot_id = None
        bad = 0

        async def refuse(reason: str) -> bool:
            """Count a refused message; True once the connection has sent too many and has been closed."""
            nonlocal bad
            self._reject(reason)
            bad += 1
            if bad >= self.params.max_bad_messages:
                await ws.close(CLOSE_POLICY, "too many malformed messages")
                return True
            return False

        try:
            async for raw in ws:
                try:
                    msg = decode(raw)
                except ProtocolError as exc:
                    if await refuse(str(exc)):
                        break
                    continue
                if robot_id is None:
                    if not isinstance(msg, Hello) or msg.robot_id not in self._robot_ids:
                        if await refuse("robot_id: a connection must open with a Hello from a known robot"):
                            break
                        continue
                    robot_id = msg.robot_id
                    old = self._conns.get(robot_id)
                    self._conns[robot_id] = ws
                    if old is not None and old is not ws:
                        # A robot that reconnects after a network drop must not be locked out by its dead
                        # socket: the newest connection of a robot id wins, the older one is closed.
                        self.replaced += 1
                        self._spawn(old.close(code=CLOSE_REPLACED,
                                              reason=f"replaced by a newer connection of robot {robot_id!r}"))
                elif msg.robot_id != robot_id:
                    if await refuse(f"robot_id: {msg.robot_id!r} on the connection of {robot_id!r}"):
                        break
                    continue
                if self._conns.get(robot_id) is not ws:
                    continue  # replaced: what still arrives on the older connection is not this robot's any more
                self._inbox.put(msg)
        except ConnectionClosed:
            pass
        finally:
            if robot_id is not None and self._conns.get(robot_id) is ws:
                del self._conns[robot_id]

    def send(self, msg: Message, now: float) -> None:
        text = encode(msg)
        self.loop.call_soon_threadsafe(self._send_now, msg.robot_id, text)

    def _send_now(self, robot_id: str, text: str) -> None:
        ws = self._conns.get(robot_id)
        if ws is not None:
            self._spawn(_send_quietly(ws, text))

    @property
    def connected(self) -> list[str]:
        return sorted(self._conns)

    def close(self) -> None:
        if self.loop.is_closed():
            return
        if self._stop is not None:
            asyncio.run_coroutine_threadsafe(_set(self._stop), self.loop).result(self.params.stop_timeout_s)
            asyncio.run_coroutine_threadsafe(_drain(self._tasks), self.loop).result(self.params.stop_timeout_s)
        self._stop_loop(self.params.stop_timeout_s)


class WebSocketClient(_Loop):
    """A robot's side: connects (and reconnects) to the server with the token; a 401 stops it (`error`)."""

    def __init__(self, url: str, *, token: str, params: WsParams = WsParams()):
        super().__init__()
        self.url, self.params = url, params
        self.error: Optional[str] = None
        self.connections = 0  # connections opened so far (a new one needs a Hello first)
        self.held_back = 0  # messages dropped because the connection had not been opened with a Hello yet
        self._greeted = False
        self._ws = None
        self._connected = threading.Event()
        self._closing = False
        self._headers = {"Authorization": f"Bearer {token}"}
        asyncio.run_coroutine_threadsafe(_start(self._spawn, self._run()), self.loop).result(params.start_timeout_s)

    def wait_connected(self, timeout_s: float) -> bool:
        return self._connected.wait(timeout_s)

    @property
    def connected(self) -> bool:
        return self._ws is not None

    async def _run(self) -> None:
        while not self._closing:
            try:
                async with connect(self.url, additional_headers=self._headers, max_size=MAX_MESSAGE_BYTES,
                                   open_timeout=self.params.start_timeout_s) as ws:
                    self._ws, self._greeted = ws, False
                    self.connections += 1
                    self._connected.set()
                    try:
                        async for raw in ws:
                            try:
                                self._inbox.put(decode(raw))
                            except ProtocolError as exc:
                                self._reject(str(exc))
                    except ConnectionClosed:
                        pass  # the close code says why (below)
                if ws.close_code == CLOSE_REPLACED and not self._closing:
                    # Our own reconnects replace a dead socket we no longer read; a close on the live one means
                    # another process took this robot id. Taking it back would only start a tug of war.
                    self.error = f"another robot connected with the same id ({ws.close_reason or 'replaced'})"
                    self._connected.set()
                    return
            except InvalidStatus as exc:
                self.error = f"handshake refused: HTTP {exc.response.status_code}"
                self._connected.set()  # wake a waiter: there is an answer, a refusal
                return
            except (InvalidURI, ValueError) as exc:  # no retry can mend the address
                self.error = f"bad address: {exc}"
                self._connected.set()
                return
            except (OSError, ConnectionClosed, asyncio.TimeoutError):
                pass
            finally:
                self._ws = None
            if not self._closing:
                await asyncio.sleep(self.params.reconnect_delay_s)

    def send(self, msg: Message, now: float) -> None:
        text = encode(msg)
        self.loop.call_soon_threadsafe(self._send_now, text, isinstance(msg, Hello))

    def _send_now(self, text: str, hello: bool) -> None:
        if self._ws is None:
            return
        if not (hello or self._greeted):
            self.held_back += 1  # the server would refuse it on a connection not yet bound by a Hello
            return
        self._greeted = True
        self._spawn(_send_quietly(self._ws, text))

    def close(self) -> None:
        if self.loop.is_closed():
            return
        self._closing = True

        async def shut() -> None:
            if self._ws is not None:
                await self._ws.close()
            for task in list(self._tasks):
                task.cancel()  # a connection attempt or a reconnect pause ends now, not at its timeout
            await _drain(self._tasks)

        asyncio.run_coroutine_threadsafe(shut(), self.loop).result(self.params.stop_timeout_s)
        self._stop_loop(self.params.stop_timeout_s)


async def _send_quietly(ws, payload) -> None:
    try:
        await ws.send(payload)
    except ConnectionClosed:
        pass  # the connection went away; the protocol's retransmission covers the message


async def _set(event: asyncio.Event) -> None:
    event.set()


async def _start(spawn, coro) -> None:
    spawn(coro)


async def _drain(tasks: set) -> None:
    current = asyncio.current_task()
    pending = [t for t in tasks if t is not current]
    if pending:
        await asyncio.wait(pending)


class RobotSocketLink:
    """A robot's endpoint on a `WebSocketClient`, for its link agent (`RobotLinkAgent`): the in-process endpoint's
    `poll(now)` / `send(msg, now)`, and every new connection opened with a fresh Hello from the agent (which puts
    Hellos ahead of its buffered messages)."""

    def __init__(self, agent, client: WebSocketClient) -> None:
        self.agent, self.client = agent, client
        self._greeted_connection = 0

    @property
    def rejected(self) -> int:
        return self.client.rejected

    def poll(self, now: float) -> list[Message]:
        if self.client.connections > self._greeted_connection:
            self._greeted_connection = self.client.connections
            self.agent.hello(now)
        return self.client.poll(now)

    def send(self, msg: Message, now: float) -> None:
        self.client.send(msg, now)
