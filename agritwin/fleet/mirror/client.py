"""The robot side of the mirror's link: one WebSocket per robot to `/robot`, in a background asyncio thread.

`send(msg)` never blocks and never raises: the message is queued for its robot (numbered when it goes out, so the
robot's sequence only grows across reconnects) and written by the connection's task. While the mirror is down or
slow a robot keeps its newest `queue_messages` messages and drops older ones (counted): the mirror shows live state,
and what a robot has done so far is in every telemetry message (completed rows are cumulative). The client
reconnects with back-off; a refused token stops it. Either is reported once, as one warning line: a run never
fails because its mirror is away.

The mirror acks every message (the fleet protocol's Ack); the client reads them (`acked` counts them) so they
never pile up unread, but does not send again what was not acked: its robots' state is in their next message.
When the mirror closes a connection because a newer one of the same robot took over (`CLOSE_REPLACED`: two
robots configured with one id, or a second run of the same robots), that robot's connection stops, with one
warning, instead of taking the id back and forth.
"""

from __future__ import annotations

import asyncio
import sys
import threading
from collections import deque
from dataclasses import dataclass, replace
from typing import Callable, Iterable, Optional
from urllib.parse import urlsplit, urlunsplit

from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed, InvalidHandshake, InvalidStatus, InvalidURI

from agritwin.errors import AgritwinError, ProtocolError
from agritwin.fleet.messages import MAX_MESSAGE_BYTES, Ack, Hello, decode as decode_fleet
from agritwin.fleet.mirror.protocol import CLOSE_REPLACED, RobotMessage, encode


@dataclass(frozen=True)
class ClientParams:
    queue_messages: int = 256
    reconnect_delay_s: float = 0.5
    max_reconnect_delay_s: float = 5.0
    open_timeout_s: float = 5.0
    close_timeout_s: float = 3.0  # at close, what is queued gets this long to go out


def robot_url(url: str) -> str:
    """`http://host:port` (what the user types, the page's address) → `ws://host:port/robot`."""
    parts = urlsplit(url)
    scheme = {"http": "ws", "https": "wss", "ws": "ws", "wss": "wss"}.get(parts.scheme)
    if scheme is None or not parts.hostname:
        raise AgritwinError(f"--mirror: expected http://HOST:PORT, got {url!r}")
    return urlunsplit((scheme, parts.netloc, "/robot", "", ""))


def _stderr_warning(text: str) -> None:
    print(f"agritwin: warning: {text}", file=sys.stderr, flush=True)


class MirrorClient:
    def __init__(self, url: str, *, token: str, robot_ids: Iterable[str], params: ClientParams = ClientParams(),
                 warn: Callable[[str], None] = _stderr_warning) -> None:
        if not token:
            raise AgritwinError("--token: the mirror needs its token (or set AGRITWIN_MIRROR_TOKEN)")
        self.url = robot_url(url)
        self.params = params
        self._warn = warn
        self._headers = {"Authorization": f"Bearer {token}"}
        self.robot_ids = tuple(robot_ids)
        self.sent = 0
        self.dropped = 0
        self.acked = 0
        self.replaced: list[str] = []  # robots whose connection a newer one took over
        self.error: Optional[str] = None
        self._warned = False
        self._seq = {rid: 0 for rid in self.robot_ids}
        self._stamp = {rid: 0.0 for rid in self.robot_ids}
        self._queues: dict[str, deque] = {rid: deque() for rid in self.robot_ids}
        self._connected: dict[str, bool] = {rid: False for rid in self.robot_ids}
        self._closing = False
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="mirror-client", daemon=True)
        self._thread.start()
        self._wake: dict[str, asyncio.Event] = {}
        self._tasks: list[asyncio.Task] = []
        asyncio.run_coroutine_threadsafe(self._start(), self._loop).result(params.open_timeout_s)

    async def _start(self) -> None:
        for rid in self.robot_ids:
            self._wake[rid] = asyncio.Event()
            self._tasks.append(self._loop.create_task(self._robot(rid)))

    def numbered(self, robot_id: str) -> int:
        """How many messages of this robot have been numbered for sending (hellos included): seqs 0 … n-1."""
        return self._seq[robot_id]

    def connected(self) -> list[str]:
        return sorted(r for r, c in self._connected.items() if c)

    # ---- caller's thread ----------------------------------------------------------------------------------------
    def send(self, msg: RobotMessage) -> None:
        if self._closing or self.error is not None or msg.robot_id not in self._queues:
            return
        self._loop.call_soon_threadsafe(self._enqueue, msg)

    def close(self) -> None:
        """Give what is queued `close_timeout_s` to go out, then stop."""
        if self._loop.is_closed():
            return

        async def shut() -> None:
            self._closing = True
            for rid, task in zip(self.robot_ids, self._tasks):
                if self._connected[rid]:
                    self._wake[rid].set()
                else:
                    task.cancel()  # nothing can go out: do not wait for a reconnection
                    self.dropped += len(self._queues[rid])
            done, pending = await asyncio.wait(self._tasks, timeout=self.params.close_timeout_s)
            for task in pending:
                task.cancel()
            if pending:
                await asyncio.wait(pending)

        try:
            asyncio.run_coroutine_threadsafe(shut(), self._loop).result(self.params.close_timeout_s * 2)
        finally:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(self.params.close_timeout_s)
            if not self._thread.is_alive():
                self._loop.close()

    # ---- the client's loop --------------------------------------------------------------------------------------
    def _enqueue(self, msg: RobotMessage) -> None:
        q = self._queues[msg.robot_id]
        if len(q) >= self.params.queue_messages:
            q.popleft()
            self.dropped += 1
        q.append(msg)
        self._wake[msg.robot_id].set()

    def _warn_once(self, text: str) -> None:
        if not self._warned:
            self._warned = True
            self._warn(text)

    def _next(self, rid: str) -> int:
        self._seq[rid] += 1
        return self._seq[rid] - 1

    async def _read_acks(self, ws, rid: str) -> None:
        try:
            async for raw in ws:
                try:
                    msg = decode_fleet(raw)
                except ProtocolError:
                    continue  # the mirror sends only acks: anything else is not for us
                if isinstance(msg, Ack) and msg.robot_id == rid:
                    self.acked += 1
        except ConnectionClosed:
            pass
        finally:
            self._wake[rid].set()  # the writer looks at the connection again

    async def _robot(self, rid: str) -> None:
        delay = self.params.reconnect_delay_s
        q, wake = self._queues[rid], self._wake[rid]
        while True:
            try:
                async with connect(self.url, additional_headers=self._headers, max_size=MAX_MESSAGE_BYTES,
                                   open_timeout=self.params.open_timeout_s, compression=None) as ws:
                    delay = self.params.reconnect_delay_s
                    reader = self._loop.create_task(self._read_acks(ws, rid))
                    try:
                        await self._write(ws, rid, q, wake, reader)
                    finally:
                        reader.cancel()
                    if self._closing:
                        return
                    if ws.close_code == CLOSE_REPLACED:
                        self.replaced.append(rid)
                        self._warn(f"mirror: {ws.close_reason}; robot {rid} stops streaming to it")
                        self.dropped += len(q)
                        q.clear()
                        return
            except InvalidStatus as exc:
                self.error = f"the mirror at {self.url} refused the connection: HTTP {exc.response.status_code}"
                self._warn_once(f"{self.error}; the run goes on without it")
                return
            except (OSError, ConnectionClosed, InvalidHandshake, InvalidURI, asyncio.TimeoutError) as exc:
                reason = str(exc) or type(exc).__name__
                self._warn_once(f"mirror {self.url}: {reason}; the run goes on without it (retrying)")
            finally:
                self._connected[rid] = False
            if self._closing:
                self.dropped += len(q)
                q.clear()
                return
            await asyncio.sleep(delay)
            delay = min(delay * 2, self.params.max_reconnect_delay_s)

    async def _write(self, ws, rid: str, q: deque, wake: asyncio.Event, reader: asyncio.Task) -> None:
        """Send the robot's queue as it fills; returns when closing, or when the connection has closed."""
        await ws.send(encode(Hello(robot_id=rid, seq=self._next(rid), stamp_s=self._stamp[rid], applied_seq=-1)))
        self._connected[rid] = True
        while True:
            while q:
                msg = q[0]
                try:
                    text = encode(replace(msg, seq=self._next(rid)))
                except ProtocolError as exc:
                    q.popleft()
                    self.dropped += 1
                    self._warn_once(f"mirror: a message could not be sent ({exc})")
                    continue
                await ws.send(text)
                # Taken off the queue once written: a connection lost mid-send leaves it for the next.
                if q and q[0] is msg:
                    q.popleft()
                self._stamp[rid] = msg.stamp_s
                self.sent += 1
            if self._closing or reader.done():
                return
            wake.clear()
            await wake.wait()
