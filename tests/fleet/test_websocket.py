"""The WebSocket transport on loopback: token at the handshake, Hello binding, malformed input refused and counted."""

import asyncio
import threading
import time

import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect as sync_connect

from agritwin.fleet.central import CentralUnit
from agritwin.fleet.messages import Ack, Hello, RowSpec, Telemetry, decode, encode
from agritwin.fleet.robot_link import RobotLinkAgent, RobotLinkParams
from agritwin.fleet.ws_transport import RobotSocketLink, WebSocketClient, WebSocketServer, WsParams
from flaky_tcp import FlakyLink  # tests/fleet/flaky_tcp.py

TOKEN = "s3cret-token"
TIMEOUT_S = 5.0  # every wait below is bounded by this


def _wait_for(pred, timeout_s=TIMEOUT_S):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = pred()
        if value:
            return value
        time.sleep(0.01)
    return pred()


def _telemetry(robot_id="r1", seq=1):
    return Telemetry(robot_id=robot_id, seq=seq, stamp_s=1.0, x_m=0.0, y_m=0.0, heading_rad=0.0, row_id=None,
                     progress_pct=0.0, mode="hold", tank_broad_l=1.0, tank_narrow_l=1.0, battery_pct=90.0,
                     completed_rows=(), spray_events=())


@pytest.fixture
def server():
    srv = WebSocketServer(token=TOKEN, robot_ids=["r1", "r2"], params=WsParams(host="127.0.0.1"))
    yield srv
    srv.close()


def test_round_trip_hello_telemetry_ack(server):
    client = WebSocketClient(server.url, token=TOKEN)
    try:
        assert client.wait_connected(TIMEOUT_S) and client.error is None
        client.send(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1), 0.0)
        client.send(_telemetry(), 0.0)
        got = []
        _wait_for(lambda: got.extend(server.poll(0.0)) or len(got) >= 2)
        assert [type(m) for m in got] == [Hello, Telemetry] and got[1] == _telemetry()
        assert server.connected == ["r1"]
        server.send(Ack(robot_id="r1", seq=1, sent_s=2.0, sync_seq=0), 2.0)
        back = []
        _wait_for(lambda: back.extend(client.poll(2.0)) or back)
        assert back == [Ack(robot_id="r1", seq=1, sent_s=2.0, sync_seq=0)]
    finally:
        client.close()
    assert server.rejected == 0 and server.rejected_auth == 0


def test_bad_or_missing_token_gets_401_and_is_counted(server):
    client = WebSocketClient(server.url, token="wrong")
    try:
        assert client.wait_connected(TIMEOUT_S)
        assert client.error == "handshake refused: HTTP 401"
    finally:
        client.close()
    with pytest.raises(InvalidStatus):
        sync_connect(server.url, open_timeout=TIMEOUT_S).close()
    # The query form of the token is accepted.
    with sync_connect(server.url + f"?token={TOKEN}", open_timeout=TIMEOUT_S) as ws:
        ws.send(encode(Hello(robot_id="r2", seq=0, stamp_s=0.0, applied_seq=-1)))
        assert isinstance(_wait_for(lambda: server.poll(0.0))[0], Hello)
    assert server.rejected_auth == 2


def test_malformed_and_spoofed_messages_are_refused_and_counted(server):
    bad = ["not json", b"\xff\xfe", "[]", '{"v": 2, "type": "hello"}', '{"v": 1, "type": "telemetry"}',
           encode(_telemetry()).replace('"mode":"hold"', '"mode":"fly"')]
    with sync_connect(server.url, additional_headers={"Authorization": f"Bearer {TOKEN}"},
                      open_timeout=TIMEOUT_S) as ws:
        for payload in bad:
            ws.send(payload)
        ws.send(encode(_telemetry()))  # before Hello: refused
        ws.send(encode(Hello(robot_id="r9", seq=0, stamp_s=0.0, applied_seq=-1)))  # unknown robot
        ws.send(encode(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1)))
        ws.send(encode(_telemetry(robot_id="r2")))  # another robot's id on r1's connection
        ws.send(encode(_telemetry(robot_id="r1", seq=1)))
        got = []
        _wait_for(lambda: got.extend(server.poll(0.0)) or len(got) >= 2)
    assert [type(m) for m in got] == [Hello, Telemetry]
    assert _wait_for(lambda: server.rejected == len(bad) + 3)
    assert any(r.startswith("mode:") for r in server.rejections)
    # The server still serves after all that.
    client = WebSocketClient(server.url, token=TOKEN)
    try:
        assert client.wait_connected(TIMEOUT_S) and client.error is None
    finally:
        client.close()


def test_close_is_clean_and_idempotent():
    srv = WebSocketServer(token=TOKEN, robot_ids=["r1"])
    client = WebSocketClient(srv.url, token=TOKEN)
    assert client.wait_connected(TIMEOUT_S)
    client.close()
    srv.close()
    srv.close()
    assert not srv.thread.is_alive() and not client.thread.is_alive()
    assert decode(encode(_telemetry())) == _telemetry()


def test_newer_connection_of_a_robot_replaces_the_older(server):
    """A robot that reconnects (its old socket not yet dead) takes over; the old connection is closed and counted,
    and what still arrives on it is dropped."""
    headers = {"Authorization": f"Bearer {TOKEN}"}
    with sync_connect(server.url, additional_headers=headers, open_timeout=TIMEOUT_S) as old, \
            sync_connect(server.url, additional_headers=headers, open_timeout=TIMEOUT_S) as new:
        old.send(encode(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1)))
        got = []
        _wait_for(lambda: got.extend(server.poll(0.0)) or got)
        new.send(encode(Hello(robot_id="r1", seq=5, stamp_s=1.0, applied_seq=-1)))
        _wait_for(lambda: server.replaced == 1)
        assert server.replaced == 1
        with pytest.raises(Exception):
            old.recv(timeout=TIMEOUT_S)  # closed by the server
        assert old.close_code == 4000 and "replaced" in (old.close_reason or "")
        new.send(encode(_telemetry(seq=6)))
        _wait_for(lambda: got.extend(server.poll(1.0)) or len(got) >= 3)
        assert [m.seq for m in got] == [0, 5, 6] and server.connected == ["r1"]
        server.send(Ack(robot_id="r1", seq=6, sent_s=2.0, sync_seq=0), 2.0)
        assert decode(new.recv(timeout=TIMEOUT_S)) == Ack(robot_id="r1", seq=6, sent_s=2.0, sync_seq=0)
    assert server.rejected == 0


class LoopThread:
    """An asyncio loop in a thread, for the relay."""

    def __init__(self):
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()

    def call(self, coro_or_fn):
        if asyncio.iscoroutine(coro_or_fn):
            return asyncio.run_coroutine_threadsafe(coro_or_fn, self.loop).result(TIMEOUT_S)
        done = threading.Event()
        self.loop.call_soon_threadsafe(lambda: (coro_or_fn(), done.set()))
        done.wait(TIMEOUT_S)

    def stop(self):
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(TIMEOUT_S)


def test_a_robot_that_reconnects_opens_its_new_connection_with_a_hello_and_loses_nothing():
    """The central unit on the WebSocket server, a robot's link agent on the client, through a relay cut twice:
    each new connection opens with a fresh Hello (nothing refused), and the central unit ends with every telemetry
    message exactly once while the robot's outbox empties."""
    row = RowSpec(0, ((0.0, 0.0), (10.0, 0.0)))
    central = CentralUnit({"r1": [row]}, speed_mps=0.5, headland_width_m=3.0)
    server = WebSocketServer(token=TOKEN, robot_ids=["r1"])
    relay, io = FlakyLink(server.port), LoopThread()
    relay_port = io.call(relay.start())
    agent = RobotLinkAgent("r1", params=RobotLinkParams(retransmit_after_s=0.2))
    client = WebSocketClient(f"ws://127.0.0.1:{relay_port}/", token=TOKEN, params=WsParams(reconnect_delay_s=0.05))
    robot = RobotSocketLink(agent, client)
    queued, tick_s = [], 0.02
    try:
        assert client.wait_connected(TIMEOUT_S)
        central.start(0.0)
        for k in range(150):
            now = k * tick_s
            if k in (50, 100):
                io.call(relay.cut)
            queued.append(agent.queue_telemetry(now, x_m=0.01 * k, y_m=0.0, heading_rad=0.0, mode="hold").seq)
            _exchange(agent, robot, now)
            for msg in server.poll(now):
                central.receive(msg, now)
            for msg in central.step(now):
                server.send(msg, now)
            time.sleep(tick_s)

        clock = iter(range(150, 10**6))

        def drained():
            now = next(clock) * tick_s  # time goes on: what is not acked is sent again
            _exchange(agent, robot, now)
            for msg in server.poll(now):
                central.receive(msg, now)
            for msg in central.step(now):
                server.send(msg, now)
            return agent.unacked == 0 and not central.robots["r1"].unacked

        assert _wait_for(drained, timeout_s=15.0)
    finally:
        client.close()
        io.call(relay.close())
        io.stop()
        server.close()
    assert client.connections >= 3 and relay.connections == client.connections
    assert server.rejected == 0, server.rejections  # no connection opened with anything but a Hello
    rec = central.robots["r1"]
    # Every one, once (those lost in a cut arrive later, retransmitted).
    assert len(rec.telemetry) == len(queued) and sorted(m.seq for m in rec.telemetry) == queued
    assert agent.mission is not None and robot.rejected == 0


def _exchange(agent, endpoint, now):
    for msg in endpoint.poll(now):
        agent.receive(msg, now)
    for msg in agent.outgoing(now):
        endpoint.send(msg, now)


def test_a_flood_of_malformed_messages_closes_the_connection(server):
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    limit = WsParams().max_bad_messages
    with connect(server.url, additional_headers={"Authorization": f"Bearer {TOKEN}"}, open_timeout=10) as ws:
        with pytest.raises(ConnectionClosed) as info:
            for _ in range(limit + 5):
                ws.send("{not json")
            ws.recv(timeout=10)
    assert info.value.rcvd.code == 1008
    assert _wait_for(lambda: server.rejected == limit)


def test_a_second_robot_with_the_same_id_stops_the_first_with_a_clear_error(server):
    first = WebSocketClient(server.url, token=TOKEN)
    second = WebSocketClient(server.url, token=TOKEN)
    try:
        assert first.wait_connected(TIMEOUT_S)
        first.send(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1), 0.0)
        assert _wait_for(lambda: server.connected == ["r1"])
        assert second.wait_connected(TIMEOUT_S)
        second.send(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1), 0.0)
        assert _wait_for(lambda: first.error is not None)
        assert "another robot connected with the same id" in first.error
        assert second.error is None and server.replaced == 1
    finally:
        first.close()
        second.close()
