"""The fleet over the network (issue 6): `agritwin central` and `agritwin robot` in their own processes, with a
wrong token and malformed messages thrown at the central unit on the way."""

import json
import signal
import subprocess
import sys

import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from agritwin.fleet.messages import Hello, encode

FIELD = "assets/fields/demo-6rows.yaml"  # 6 rows of 20 m
TOKEN = "net-run-token-0123456"
TIMEOUT_S = 90


def agritwin(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "agritwin.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def start_central(tmp_path, *extra):
    out = tmp_path / "fleet.json"
    proc = agritwin("central", FIELD, "--robots", "2", "--port", "0", "--token", TOKEN, "--speed", "10",
                    "--timeout", str(TIMEOUT_S), "--out", str(out), *extra)
    first = proc.stdout.readline()
    assert first.startswith("central unit: ws://"), first + proc.stderr.read()
    return proc, first.split()[2], out


@pytest.fixture
def central(tmp_path):
    proc, url, out = start_central(tmp_path)
    yield proc, url, out
    if proc.poll() is None:
        proc.kill()
    proc.wait()


def robot(url, rid, *extra):
    return agritwin("robot", url, "--id", rid, "--token", TOKEN, "--speed", "10", "--turn-s", "0.5", *extra)


def test_robots_in_their_own_processes_do_the_field_and_bad_clients_are_counted(central):
    proc, url, out = central
    # A wrong token is refused at the handshake; an authenticated connection sending junk is refused message by
    # message; neither stops the central unit.
    with pytest.raises(InvalidStatus):
        connect(url, additional_headers={"Authorization": "Bearer wrong"}, open_timeout=10).close()
    with connect(url, additional_headers={"Authorization": f"Bearer {TOKEN}"}, open_timeout=10) as ws:
        ws.send("{not json")
        ws.send(encode(Hello(robot_id="r9", seq=0, stamp_s=0.0, applied_seq=-1)))  # no such robot
    bad = agritwin("robot", url, "--id", "r1", "--token", "wrong")
    assert bad.wait(TIMEOUT_S) == 2
    assert bad.stderr.read().strip().endswith("handshake refused: HTTP 401 (a wrong token?)")
    robots = [robot(url, rid) for rid in ("r1", "r2")]
    for p in robots:
        assert p.wait(TIMEOUT_S) == 0, p.stderr.read()
    assert proc.wait(TIMEOUT_S) == 0, proc.stderr.read()
    r1 = robots[0].stdout.read()
    assert "r1: start row 0 (online)" in r1 and "r1: 3 rows done (0, 1, 2)" in r1
    metrics = json.loads(out.read_text())
    assert metrics["rows"] == {"total": 6, "completed": 6, "covered_twice": 0, "reassigned": 0}
    assert metrics["messages"]["lost"] == 0 and metrics["messages"]["delivered"] > 10
    assert metrics["rejected"] == 2 and metrics["rejected_auth"] == 2
    assert "rows 6/6 done" in proc.stdout.read()


def test_a_robot_that_never_joins_is_lost_and_the_other_does_its_rows(tmp_path):
    proc, url, out = start_central(tmp_path, "--lost-after", "2")
    try:
        r1 = robot(url, "r1")
        assert r1.wait(TIMEOUT_S) == 0, r1.stderr.read()
        assert proc.wait(TIMEOUT_S) == 0, proc.stderr.read()
    finally:
        proc.kill()
    assert "r1: 6 rows done" in r1.stdout.read()
    metrics = json.loads(out.read_text())
    assert metrics["rows"] == {"total": 6, "completed": 6, "covered_twice": 0, "reassigned": 3}
    assert metrics["robots"]["r2"]["status"] == "lost" and metrics["messages"]["lost"] == 0


def test_an_unknown_robot_id_gets_no_mission_and_says_so(central):
    _, url, _ = central
    p = robot(url, "r7", "--join-timeout", "2")
    assert p.wait(TIMEOUT_S) == 2
    err = p.stderr.read()
    assert err.count("\n") == 1 and "no mission (is the robot id one the central unit knows?) after 2 s" in err


def test_robot_without_a_token_or_with_a_bad_url_says_so_in_one_line():
    for args in (["ws://127.0.0.1:1/", "--id", "r1"], ["http://x", "--id", "r1", "--token", "t"],
                 ["ws://h:notaport/", "--id", "r1", "--token", "t"]):
        p = agritwin("robot", *args, env={"PATH": "/usr/bin:/bin"})
        assert p.wait(TIMEOUT_S) == 2
        err = p.stderr.read()
        assert err.count("\n") == 1 and err.startswith("agritwin: error: ")


def test_ctrl_c_still_reports_and_writes_what_the_central_unit_has(tmp_path):
    proc, url, out = start_central(tmp_path)
    try:
        r1 = robot(url, "r1")
        while "complete row" not in proc.stdout.readline():  # r1 has reported a row done
            pass
        proc.send_signal(signal.SIGINT)
        assert proc.wait(TIMEOUT_S) == 130
    finally:
        proc.kill()
        r1.kill()
    assert proc.stderr.read() == "agritwin: interrupted\n"
    metrics = json.loads(out.read_text())
    assert metrics["interrupted"] is True and metrics["rows"]["total"] == 6
    assert 1 <= metrics["rows"]["completed"] < 6
