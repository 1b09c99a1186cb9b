"""The mirror under a careless or hostile client (issue 19): only GET and HEAD, HEAD without a body, rejection
reasons bounded in size and number, short tokens warned about, a chosen token never printed."""

import asyncio
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from websockets.asyncio.client import connect

from agritwin.errors import REASON_CHARS
from agritwin.fleet.mirror.protocol import encode
from agritwin.fleet.messages import Hello
from agritwin.fleet.mirror.server import ServerParams

from .conftest import TOKEN, run, state


def raw_http(srv, method, path="/api/state"):
    with socket.create_connection(("127.0.0.1", srv.port), timeout=10) as s:
        s.sendall(f"{method} {path} HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {TOKEN}\r\n\r\n".encode())
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), head.decode(), body


@pytest.mark.parametrize("method", ["POST", "PUT", "DELETE", "TRACE", "FOO"])
def test_other_methods_get_405(server, method):
    status, head, body = raw_http(server, method)
    assert status == 405 and "Allow: GET, HEAD" in head and b"not allowed" in body
    assert raw_http(server, method, "/robot")[0] == 405


def test_head_has_the_headers_of_get_and_no_body(server):
    # The page, not /api/state: the state's ages change between two requests, and so may its length by a byte.
    status, head, body = raw_http(server, "GET", "/")
    h_status, h_head, h_body = raw_http(server, "HEAD", "/")
    assert status == h_status == 200 and h_body == b"" and len(body) > 100
    assert f"Content-Length: {len(body)}" in h_head
    s_status, s_head, s_body = raw_http(server, "HEAD")
    assert s_status == 200 and s_body == b"" and "Content-Length: " in s_head


def test_rejection_reasons_are_bounded_in_size_and_number(server):
    big = "x" * (1 << 19)

    async def main():
        async with connect(f"ws://127.0.0.1:{server.port}/robot?token={TOKEN}", max_size=None) as ws:
            await ws.send(encode(Hello("r1", 0, 0.0, -1)))
            for k in range(ServerParams().max_bad_messages - 1):
                await ws.send('{"v": 1, "type": "%s", "robot_id": "r1"}' % big)
            for _ in range(300):  # until the server has read them all (a loaded machine parses slowly)
                if server.rejected_messages >= ServerParams().max_bad_messages - 1:
                    break
                await asyncio.sleep(0.05)

    before = len(str(state(server)))
    run(main())
    snap = state(server)
    reasons = snap["server"]["rejections"]
    assert len(server.rejections) == ServerParams().max_bad_messages - 1 and len(reasons) == 10  # the newest
    assert all(len(r) <= REASON_CHARS for r in server.rejections)
    assert len(str(snap)) < before + 20 * REASON_CHARS + 2000  # not 19 × 512 kB


def _start_mirror(tmp_path, *args):
    env = {k: v for k, v in os.environ.items() if k != "AGRITWIN_MIRROR_TOKEN"}
    env["PYTHONPATH"] = str(Path.cwd())
    return subprocess.Popen([sys.executable, "-m", "agritwin.cli", "mirror", "--port", "0", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)


def _stop(proc):
    proc.send_signal(signal.SIGTERM)
    try:
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    return out, err


def test_a_short_token_is_warned_about_and_a_chosen_token_never_printed(tmp_path):
    proc = _start_mirror(tmp_path, "--token", "abc")
    first = proc.stdout.readline()
    out, err = _stop(proc)
    assert "?token=TOKEN" in first and "abc" not in first + out
    assert "the token has 3 characters; use at least 16" in err


def test_a_generated_token_is_printed_once_to_be_used(tmp_path):
    proc = _start_mirror(tmp_path)
    first = proc.stdout.readline()
    out = proc.stdout.readline() + proc.stdout.readline()  # (read here: readline buffers ahead of communicate)
    err = _stop(proc)[1]
    token = first.split("?token=")[1].split()[0]
    assert len(token) >= 16 and f"token: {token} (generated" in out and "warning" not in err
