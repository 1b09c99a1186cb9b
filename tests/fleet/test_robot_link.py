"""The robot's protocol state machine: dropout decisions, sync, exactly-once application, outbox and acks."""

import pytest

from agritwin.errors import ProtocolError
from agritwin.fleet.messages import Ack, Assignment, Reassign, Release, RowSpec, Telemetry
from agritwin.fleet.robot_link import RobotLinkAgent, RobotLinkParams


def _row(i):
    return RowSpec(row_id=i, waypoints=((0.0, 0.75 * i), (20.0, 0.75 * i)))


MISSION = Assignment(robot_id="r1", seq=0, rows=(_row(1), _row(2), _row(3)), released=(Release(2, 100.0),),
                  speed_mps=0.5, headland_width_m=3.0, offline_after_s=10.0, telemetry_rate_hz=1.0)


def _agent(policy="hold", t_ack=0.0):
    a = RobotLinkAgent("r1", params=RobotLinkParams(offline_policy=policy))
    a.receive(MISSION, 0.0)
    a.receive(Ack(robot_id="r1", seq=0, sent_s=t_ack, sync_seq=0), t_ack)
    return a


def test_no_mission_holds():
    a = RobotLinkAgent("r1")
    assert a.next_action(0.0).action == "hold" and not a.may_start(1, 0.0)


def test_online_starts_in_order_then_done():
    a = _agent()
    for row in (1, 2, 3):
        d = a.next_action(1.0)
        assert (d.action, d.row_id) == ("start", row)
        a.start_row(row, 1.0)
        a.complete_row(row)
    assert a.next_action(1.0).action == "done"
    assert a.completed == [1, 2, 3]


def test_offline_hold_policy_finishes_the_row_then_holds():
    a = _agent("hold")
    a.start_row(1, 5.0)
    a.complete_row(1)  # the row it had is finished even though the link is gone
    d = a.next_action(10.5)
    assert (d.action, d.row_id, d.reason) == ("hold", 2, "offline: holding at the headland")
    with pytest.raises(ProtocolError, match="may not start"):
        a.start_row(2, 10.5)
    a.receive(Ack(robot_id="r1", seq=1, sent_s=130.0, sync_seq=0), 130.2)  # the link returns
    assert a.next_action(130.2).action == "start"


def test_offline_continue_policy_uses_released_rows_until_start_by():
    a = _agent("continue_released")
    a.start_row(1, 1.0)
    a.complete_row(1)
    assert a.next_action(50.0).row_id == 2 and a.next_action(50.0).reason == "released"
    assert a.why_not(3, 50.0) == "offline: not released in advance"
    assert a.why_not(2, 100.1) == "offline: release expired"


def test_revoked_row_is_never_started_and_sync_gates_a_returning_robot():
    a = _agent()
    # Back online: the ack says the central unit has sent up to seq 2; seq 2 (revoke 3) arrives before seq 1.
    a.receive(Ack(robot_id="r1", seq=2, sent_s=200.0, sync_seq=2), 200.1)
    assert a.why_not(2, 200.1).startswith("out of sync")
    a.receive(Reassign(robot_id="r1", seq=2, add=(), revoke=(3,), released=()), 200.2)
    assert not a.in_sync and a.applied_seq == 0
    a.receive(Reassign(robot_id="r1", seq=1, add=(_row(9),), revoke=(2,), released=(Release(9, 300.0),)), 200.3)
    assert a.in_sync and a.applied_seq == 2
    assert a.order == [1, 9] and a.released == {9: 300.0}
    assert a.why_not(2, 200.3) == "not assigned to this robot" and not a.may_start(3, 200.3)
    # Duplicates are acknowledged again but not applied again.
    a.receive(Reassign(robot_id="r1", seq=1, add=(_row(9),), revoke=(2,), released=()), 200.4)
    assert a.order == [1, 9]
    acks = [m for m in a.outgoing(200.4) if isinstance(m, Ack)]
    assert [m.seq for m in acks] == [0, 2, 1, 1]


def test_outbox_retransmits_until_acked_in_bursts():
    a = RobotLinkAgent("r1", params=RobotLinkParams(retransmit_after_s=2.0, max_burst_messages=3))
    a.receive(MISSION, 0.0)
    a.outgoing(0.0)  # the mission's ack
    for k in range(5):
        a.queue_telemetry(float(k), x_m=0.0, y_m=0.0, heading_rad=0.0, mode="hold")
    assert [m.seq for m in a.outgoing(5.0)] == [0, 1, 2]
    assert [m.seq for m in a.outgoing(5.1)] == [3, 4]
    assert a.outgoing(6.0) == []
    a.receive(Ack(robot_id="r1", seq=1, sent_s=6.5, sync_seq=0), 6.5)
    assert [m.seq for m in a.outgoing(7.0)] == [0, 2]
    assert [m.seq for m in a.outgoing(7.1)] == [3, 4]
    assert a.unacked == 4


def test_telemetry_progress_and_completed_rows():
    a = _agent()
    a.start_row(1, 1.0)
    a.complete_row(1)
    a.start_row(2, 2.0)
    t = a.queue_telemetry(3.0, x_m=1.0, y_m=2.0, heading_rad=0.5, mode="row", row_progress_m=10.0)
    assert isinstance(t, Telemetry) and t.row_id == 2 and t.completed_rows == (1,)
    assert t.progress_pct == pytest.approx(100.0 * 30.0 / 60.0)


def test_messages_for_another_robot_are_refused():
    a = _agent()
    with pytest.raises(ProtocolError, match="^robot_id:"):
        a.receive(Ack(robot_id="r2", seq=0, sent_s=0.0, sync_seq=0), 0.0)
    with pytest.raises(ProtocolError, match="^offline_policy:"):
        RobotLinkParams(offline_policy="wander")
