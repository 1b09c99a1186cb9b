"""The endpoints' journal of the messages they sent and received, as a recorder reads it tick by tick."""

import numpy as np

from agritwin.fleet import transport
from agritwin.fleet.link import DuplexLink, LinkParams
from agritwin.fleet.messages import Hello, decode
from agritwin.fleet.transport import CentralEndpoint, RobotEndpoint


def _pair(loss: float = 0.0):
    link = DuplexLink.create(LinkParams(latency_s=0.1, jitter_s=0.0, loss=loss), np.random.default_rng(3))
    return RobotEndpoint("r1", link), CentralEndpoint({"r1": link})


def test_sent_and_received_messages_are_journaled_with_their_wire_bytes():
    robot, central = _pair()
    hello = Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1)
    robot.send(hello, 0.0)
    assert central.poll(0.05) == [] and central.journaled == 0
    assert central.poll(0.2) == [hello]
    (sent,), (got,) = robot.traffic_since(0), central.traffic_since(0)
    assert (sent.stamp_s, sent.direction, decode(sent.wire)) == (0.0, "sent", hello)
    assert (got.stamp_s, got.direction, got.wire) == (0.2, "received", sent.wire)
    assert robot.traffic_since(robot.journaled) == []


def test_a_lost_message_is_sent_but_never_received_and_garbage_is_not_journaled():
    robot, central = _pair(loss=0.999)
    robot.send(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1), 0.0)
    assert central.poll(1.0) == [] and central.journaled == 0 and robot.journaled == 1
    robot, central = _pair()
    robot.link.uplink.send("not json", 0.0)
    assert central.poll(1.0) == [] and central.rejected == 1 and central.journaled == 0


def test_the_journal_is_bounded_and_a_reader_gets_only_what_is_still_held(monkeypatch):
    monkeypatch.setattr(transport, "JOURNAL_LENGTH", 3)
    robot, _ = _pair()
    for k in range(5):
        robot.send(Hello(robot_id="r1", seq=k, stamp_s=float(k), applied_seq=-1), float(k))
    assert robot.journaled == 5
    assert [decode(t.wire).seq for t in robot.traffic_since(1)] == [2, 3, 4]
    assert [decode(t.wire).seq for t in robot.traffic_since(3)] == [3, 4]
