"""The mirror acks robots as the central unit does, applies each message once, and gives a robot's id to its newest
connection: a RobotLinkAgent over a steady and over a flaky link, repeats, and two connections of one robot."""

import asyncio
import json
import time
from collections import Counter

import pytest
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

from agritwin.fleet.messages import Ack, Hello, SprayEvent, decode as decode_fleet, encode as encode_fleet
from agritwin.fleet.mirror.client import ClientParams, MirrorClient
from agritwin.fleet.mirror.protocol import CLOSE_REPLACED, encode
from agritwin.fleet.robot_link import RobotLinkAgent, RobotLinkParams
from agritwin.fleet.ws_transport import WebSocketClient
from flaky_tcp import FlakyLink  # tests/fleet/flaky_tcp.py

from .conftest import TOKEN, run, state
from .test_protocol_state import telemetry

AUTH = {"Authorization": f"Bearer {TOKEN}"}
TICK_S = 0.02


def robot_url(port: int) -> str:
    return f"ws://127.0.0.1:{port}/robot"


def wait_for(condition, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def test_every_message_is_acked_like_the_central_units_and_a_repeat_is_applied_once(server):
    async def main():
        async with connect(robot_url(server.port), additional_headers=AUTH) as ws:
            sent = [encode(Hello("r1", 0, 0.0, -1)), encode(telemetry("r1", seq=1, x=1.0)),
                    encode(telemetry("r1", seq=1, x=1.0)),  # a retransmission: its first ack was lost
                    encode(telemetry("r1", seq=2, x=9.0, row=9)),  # refused (no such row): no ack
                    encode(telemetry("r1", seq=3, x=3.0))]
            for text in sent:
                await ws.send(text)
            return [decode_fleet(await asyncio.wait_for(ws.recv(), 5)) for _ in range(4)]

    acks = run(main())
    assert all(isinstance(a, Ack) and a.robot_id == "r1" and a.sync_seq == -1 for a in acks)
    assert [a.seq for a in acks] == [0, 1, 1, 3]
    rec = server.state.robots["r1"]
    assert rec.messages == 2 and rec.duplicates == 1
    snap = state(server)
    assert snap["robots"]["r1"]["pose"]["x_m"] == 3.0 and snap["server"]["acks_sent"] == 4


def test_a_robot_link_agent_on_the_fleet_transport_empties_its_outbox(server):
    """The robot's own link code and the fleet's WebSocket client, pointed at the mirror instead of a central unit."""
    agent = RobotLinkAgent("agribot-7")
    link = WebSocketClient(robot_url(server.port), token=TOKEN)
    n = 30
    try:
        assert link.wait_connected(5.0)
        agent.hello(0.0)
        for k in range(n):
            now = k * TICK_S
            agent.queue_telemetry(now, x_m=0.1 * k, y_m=0.0, heading_rad=0.0, mode="idle")
            for msg in agent.outgoing(now):
                link.send(msg, now)
            for msg in link.poll(now):
                agent.receive(msg, now)
            time.sleep(TICK_S)
        t = n * TICK_S

        def drained() -> bool:
            for msg in link.poll(t):
                agent.receive(msg, t)
            return agent.unacked == 0

        assert wait_for(drained)
    finally:
        link.close()
    rec = server.state.robots["agribot-7"]
    assert rec.messages == n and rec.duplicates == 0 and link.rejected == 0
    assert agent.in_sync and not agent.online(t)  # the mirror's acks give it no mission and no sync target


def test_over_a_link_that_fails_and_reconnects_every_message_counts_once_and_the_outbox_empties(server):
    n = 80  # telemetry messages, one spray shot in each
    agent = RobotLinkAgent("agribot-7", params=RobotLinkParams(retransmit_after_s=0.15))
    phases = ((0.4, "acks lost", {"down"}), (0.8, "messages lost too", {"down", "up"}), (1.1, "cut", None))
    reconnect_s = 0.1
    feed: list = []
    queued: list = []  # seqs of the telemetry messages
    hellos: list = []

    async def browser(done: asyncio.Event, ready: asyncio.Event):
        async with connect(f"ws://127.0.0.1:{server.port}/ws?token={TOKEN}") as ws:
            await ws.recv()
            ready.set()
            while not done.is_set():
                try:
                    batch = json.loads(await asyncio.wait_for(ws.recv(), 0.2))
                except asyncio.TimeoutError:
                    continue
                feed.extend((rid, seq) for rid, seq, _ in batch["messages"])

    async def robot_control(clock):
        """The robot's own loop: a telemetry message every tick, whatever the link does."""
        for k in range(n):
            queued.append(agent.queue_telemetry(clock(), x_m=0.01 * k, y_m=0.0, heading_rad=0.0, mode="idle",
                                  spray_events=(SprayEvent(clock(), 0.01 * k, 0.0, "broad", 0.001),)).seq)
            await asyncio.sleep(TICK_S)

    async def robot_link(url: str, clock, stop: asyncio.Event):
        async def read(ws):
            async for raw in ws:
                agent.receive(decode_fleet(raw), clock())

        while not stop.is_set():
            try:
                async with connect(url, additional_headers=AUTH, open_timeout=2) as ws:
                    hello = agent.hello(clock())  # every connection opens with a fresh hello
                    hellos.append(hello.seq)
                    await ws.send(encode_fleet(hello))
                    reader = asyncio.create_task(read(ws))
                    while not stop.is_set() and not reader.done():
                        for msg in agent.outgoing(clock()):
                            await ws.send(encode_fleet(msg))
                        await asyncio.sleep(TICK_S)
                    reader.cancel()
            except (OSError, ConnectionClosed):
                pass
            await asyncio.sleep(reconnect_s)

    async def main():
        flaky = FlakyLink(server.port)
        port = await flaky.start()
        t0 = asyncio.get_running_loop().time()
        clock = lambda: asyncio.get_running_loop().time() - t0  # noqa: E731
        stop, done, ready = asyncio.Event(), asyncio.Event(), asyncio.Event()
        watching = asyncio.create_task(browser(done, ready))
        await ready.wait()
        link = asyncio.create_task(robot_link(robot_url(port), clock, stop))
        control = asyncio.create_task(robot_control(clock))
        for at_s, _, dead in phases:
            await asyncio.sleep(max(at_s - clock(), 0.0))
            if dead is None:
                flaky.cut()
            else:
                flaky.dead = set(dead)
        await control
        deadline = clock() + 10.0
        while agent.unacked and clock() < deadline:
            await asyncio.sleep(TICK_S)
        stop.set()
        await link
        await asyncio.sleep(0.1)  # the last batch
        done.set()
        await watching
        await flaky.close()
        return flaky.connections

    connections = run(main())
    assert connections >= 2  # the link really was cut and the robot came back
    assert agent.unacked == 0
    rec = server.state.robots["agribot-7"]
    assert rec.messages == n and server.state.telemetry_accepted == n
    assert rec.duplicates >= 1  # acks were lost: messages the mirror had came again, and were not taken again
    assert rec.weeds_sprayed["broad"] == n  # a late message's spray shot counts, a repeated one's does not
    assert state(server)["robots"]["agribot-7"]["pose"]["x_m"] == pytest.approx(0.01 * (n - 1))
    counts = Counter(seq for rid, seq in feed if rid == "agribot-7")
    assert max(counts.values()) == 1  # the browsers were told of each message once
    assert set(counts) == set(queued) | set(hellos)  # every one of them


def test_a_newer_connection_of_a_robot_takes_over_and_the_older_is_closed_with_its_reason(server):
    async def main():
        async with connect(robot_url(server.port), additional_headers=AUTH) as old:
            await old.send(encode(Hello("r1", 0, 0.0, -1)))
            await old.send(encode(telemetry("r1", seq=1, x=1.0)))
            await old.recv(), await old.recv()
            # The robot is back after a network drop; its older connection does not look dead yet.
            async with connect(robot_url(server.port), additional_headers=AUTH) as new:
                await new.send(encode(Hello("r1", 2, 0.5, -1)))
                with pytest.raises(ConnectionClosed) as closed:
                    await asyncio.wait_for(old.recv(), 5)
                await new.send(encode(telemetry("r1", seq=3, x=2.0)))
                acks = [decode_fleet(await asyncio.wait_for(new.recv(), 5)).seq for _ in range(2)]
                await asyncio.sleep(0.2)  # the older connection's handler has ended
                during = state(server)
        return closed.value.rcvd, acks, during

    close, acks, during = run(main())
    assert close.code == CLOSE_REPLACED and close.reason == "replaced by a newer connection of robot 'r1'"
    assert acks == [2, 3]
    assert during["server"]["robots_replaced"] == 1 and during["server"]["robots_connected"] == ["r1"]
    # The older connection's end does not sign off the robot that is on its newer one.
    assert during["robots"]["r1"]["connected"] and during["robots"]["r1"]["pose"]["x_m"] == 2.0
    assert during["robots"]["r1"]["messages"] == 2
    assert wait_for(lambda: state(server)["server"]["robots_connected"] == [])
    assert not state(server)["robots"]["r1"]["connected"]


def test_a_mirror_client_whose_robot_id_is_taken_stops_instead_of_taking_it_back():
    """Two robots set up with one id: the newer keeps it, the older gives up with one warning (no tug of war)."""
    from agritwin.fleet.mirror.server import MirrorServer, ServerParams
    from agritwin.fleet.mirror.state import MirrorState

    from .conftest import small_layout

    srv = MirrorServer(MirrorState(small_layout()), token=TOKEN, params=ServerParams(port=0)).start()
    fast = ClientParams(reconnect_delay_s=0.05, max_reconnect_delay_s=0.05, close_timeout_s=1.0)
    url = f"http://127.0.0.1:{srv.port}"
    warnings_first: list = []
    first = MirrorClient(url, token=TOKEN, robot_ids=["r1"], params=fast, warn=warnings_first.append)
    second = None
    try:
        first.send(telemetry("r1", x=1.0))
        assert wait_for(lambda: first.acked == 2)  # its hello and its telemetry
        second = MirrorClient(url, token=TOKEN, robot_ids=["r1"], params=fast, warn=lambda _: None)
        second.send(telemetry("r1", x=2.0))
        assert wait_for(lambda: first.replaced == ["r1"] and second.acked == 2)
        first.send(telemetry("r1", x=3.0))  # goes nowhere: that robot has stopped streaming
        time.sleep(0.3)  # several of its reconnect delays
        assert srv.robots_replaced == 1 and second.connected() == ["r1"] and first.connected() == []
        assert srv.state.robots["r1"].telemetry.x_m == 2.0
        assert len(warnings_first) == 1 and "replaced by a newer connection of robot 'r1'" in warnings_first[0]
    finally:
        first.close()
        if second is not None:
            second.close()
        srv.close()
