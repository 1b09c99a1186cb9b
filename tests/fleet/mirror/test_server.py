"""The live server on loopback: the page, the API, the token, robots and browsers over WebSocket."""

import asyncio
import json

import pytest
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed, InvalidStatus

from agritwin.fleet.messages import Assignment, Hello, encode as encode_fleet
from agritwin.fleet.mirror.protocol import CameraFrame, encode
from agritwin.fleet.mirror.server import ServerParams

from .conftest import TOKEN, get, run, state
from .test_protocol_state import jpeg, telemetry

AUTH = {"Authorization": f"Bearer {TOKEN}"}


def ws_url(srv, path, token=TOKEN):
    return f"ws://127.0.0.1:{srv.port}{path}" + (f"?token={token}" if token else "")


def test_the_page_is_public_but_every_piece_of_data_needs_the_token(server):
    status, body = get(server.url)
    assert status == 200 and b"/static/app.js" in body
    assert get(server.url + "static/app.js")[0] == 200 and get(server.url + "static/style.css")[0] == 200
    assert get(server.url + "api/state")[0] == 401
    assert get(server.url + "api/state", {"Authorization": "Bearer wrong"})[0] == 401
    assert get(server.url + "api/state?token=wrong")[0] == 401
    assert get(server.url + "api/frame/r1.jpg")[0] == 401
    assert server.rejected_auth == 4
    assert get(server.url + f"api/state?token={TOKEN}")[0] == 200
    snap = state(server)
    assert snap["field"]["name"] == "test" and len(snap["field"]["rows"]) == 4
    assert snap["server"]["rejected_auth"] == 4
    assert get(server.url + "etc/passwd")[0] == 404
    assert get(server.url + "static/../server.py")[0] == 404


def test_websockets_without_the_right_token_get_401_and_are_counted(server):
    async def attempt(path, **kw):
        with pytest.raises(InvalidStatus) as info:
            async with connect(ws_url(server, path, **kw)):
                pass
        return info.value.response.status_code

    async def main():
        return [await attempt("/robot", token=None), await attempt("/ws", token="nope"),
                await attempt("/robot", token="s3cret-tokeN")]

    assert run(main()) == [401, 401, 401]
    assert server.rejected_auth == 3


def test_bad_clients_are_refused_while_a_good_robot_reaches_the_browser(server):
    n_good = 30

    async def browser(got: list, ready: asyncio.Event, done: asyncio.Event):
        async with connect(ws_url(server, "/ws")) as ws:
            first = json.loads(await ws.recv())
            assert first["type"] == "snapshot"
            ready.set()
            while not done.is_set() or len(got) < n_good + 1:
                msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
                got += [tuple(m[:2]) for m in msg["messages"]]

    async def good_robot():
        async with connect(ws_url(server, "/robot"), additional_headers=AUTH) as ws:
            await ws.send(encode(Hello("good", 0, 0.0, -1)))
            for k in range(1, n_good + 1):
                await ws.send(encode(telemetry("good", seq=k, x=0.1 * k)))
                await asyncio.sleep(0.01)

    async def bad_robot():
        async with connect(ws_url(server, "/robot")) as ws:
            await ws.send("{not json")
            await ws.send(encode(telemetry("bad", seq=1)))  # before its hello
            await ws.send(encode(Hello("bad", 0, 0.0, -1)))
            await ws.send(encode(telemetry("good", seq=99)))  # in another robot's name
            await ws.send(encode_fleet(Assignment("bad", 1, (), (), 0.5, 3.0, 10.0, 1.0)))
            await ws.send(b"\xff\xfe binary junk")
            await ws.send(json.dumps({"v": 1, "type": "frame", "robot_id": "bad", "seq": 2, "stamp_s": 0.0,
                                      "jpeg_b64": "AAAA"}))
            await ws.send(encode(telemetry("bad", seq=3, x=5.0, row=9)))  # a row this field does not have
            await ws.send(encode(telemetry("bad", seq=4, x=5.0)))  # a good one after all that: taken

    async def intruder():
        with pytest.raises(InvalidStatus):
            async with connect(ws_url(server, "/robot", token="guess")):
                pass

    async def main():
        got, ready, done = [], asyncio.Event(), asyncio.Event()
        b = asyncio.create_task(browser(got, ready, done))
        await ready.wait()
        await asyncio.gather(good_robot(), bad_robot(), intruder())
        done.set()
        await b
        return got

    got = run(main())
    good = [seq for rid, seq in got if rid == "good"]
    assert good == list(range(0, n_good + 1))  # the hello and every telemetry, once, in order
    assert server.rejected_messages == 7 and server.rejected_auth == 1
    snap = state(server)
    assert snap["robots"]["good"]["pose"]["x_m"] == pytest.approx(0.1 * n_good)
    assert snap["robots"]["bad"]["pose"]["x_m"] == 5.0
    assert "robot_id" in " ".join(snap["server"]["rejections"])
    assert "row_id: row 9 is not in the field 'test' (rows 0..3)" in snap["server"]["rejections"]


def test_a_flood_of_malformed_messages_closes_that_connection_only(server):
    limit = ServerParams().max_bad_messages

    async def main():
        async with connect(ws_url(server, "/robot")) as calm:
            await calm.send(encode(Hello("calm", 0, 0.0, -1)))
            async with connect(ws_url(server, "/robot")) as noisy:
                with pytest.raises(ConnectionClosed) as info:
                    for _ in range(limit + 5):
                        await noisy.send("garbage")
                        await asyncio.sleep(0.005)
                    await noisy.recv()
                assert info.value.rcvd.code == 1008
            await calm.send(encode(telemetry("calm", seq=1, x=2.0)))
            await asyncio.sleep(0.2)

    run(main())
    assert server.rejected_messages == limit
    assert state(server)["robots"]["calm"]["pose"]["x_m"] == 2.0


def test_a_short_load_reaches_every_browser_without_loss(server):
    robots, browsers, rate_hz, duration_s = 5, 3, 20.0, 2.0
    n = int(rate_hz * duration_s)

    async def browser(got: set, ready: asyncio.Event, done: asyncio.Event):
        async with connect(ws_url(server, "/ws")) as ws:
            await ws.recv()
            ready.set()
            while not (done.is_set() and len(got) == robots * (n + 1)):
                msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
                got.update(tuple(m[:2]) for m in msg["messages"])

    async def robot(rid: str):
        async with connect(ws_url(server, "/robot")) as ws:
            await ws.send(encode(Hello(rid, 0, 0.0, -1)))
            for k in range(1, n + 1):
                await ws.send(encode(telemetry(rid, seq=k, t=k / rate_hz)))
                await asyncio.sleep(1.0 / rate_hz)

    async def main():
        seen = [set() for _ in range(browsers)]
        readies = [asyncio.Event() for _ in range(browsers)]
        done = asyncio.Event()
        tasks = [asyncio.create_task(browser(s, r, done)) for s, r in zip(seen, readies)]
        for r in readies:
            await r.wait()
        await asyncio.gather(*(robot(f"r{i}") for i in range(robots)))
        done.set()
        await asyncio.gather(*tasks)
        return seen

    expected = {(f"r{i}", k) for i in range(robots) for k in range(n + 1)}
    for got in run(main()):
        assert got == expected


def test_frames_are_served_as_sent_and_the_twin_needs_a_field(server):
    picture = jpeg()

    async def main():
        async with connect(ws_url(server, "/robot")) as ws:
            await ws.send(encode(Hello("r1", 0, 0.0, -1)))
            await ws.send(encode(telemetry("r1", seq=1)))
            await ws.send(encode(CameraFrame("r1", 2, 0.0, picture)))
            await asyncio.sleep(0.2)

    run(main())
    status, body = get(server.url + f"api/frame/r1.jpg?token={TOKEN}")
    assert status == 200 and body == picture
    assert state(server)["robots"]["r1"]["frame_seq"] == 1
    assert get(server.url + f"api/frame/r9.jpg?token={TOKEN}")[0] == 404
    status, body = get(server.url + f"api/camera/r1.jpg?token={TOKEN}")
    assert status == 503 and b"--field" in body
