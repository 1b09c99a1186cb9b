"""The central unit: statuses, exactly-once telemetry, hand-over of a lost robot's rows, refusal of bad input;
and the acceptance runs with fake robots over a 30 %-loss link with a 120 s outage."""

import numpy as np
import pytest

from agritwin.errors import ProtocolError
from agritwin.fleet.central import CentralParams, CentralUnit, rows_from_plan
from agritwin.fleet.fleet_metrics import fleet_metrics
from agritwin.fleet.fleet_sim import FleetSimParams, simulate_fleet
from agritwin.fleet.link import LinkParams
from agritwin.fleet.messages import Ack, Assignment, Hello, RowSpec
from agritwin.fleet.robot_link import RobotLinkParams

ROBOTS = ("r1", "r2", "r3")
ROWS_PER_ROBOT = 4
ROW_M = 20.0
OUTAGE_S = (50.0, 170.0)  # 120 s, from the middle of r2's second row


def _assignments():
    out, rid = {}, 0
    for robot in ROBOTS:
        out[robot] = []
        for i in range(ROWS_PER_ROBOT):
            v = 0.75 * rid
            ends = ((0.0, v), (ROW_M, v))
            out[robot].append(RowSpec(rid, ends if i % 2 == 0 else ends[::-1]))
            rid += 1
    return out


def _links(outage=True):
    base = dict(latency_s=0.2, jitter_s=0.1, loss=0.3)
    links = {r: LinkParams(**base) for r in ROBOTS}
    if outage:
        links["r2"] = LinkParams(**base, outages_s=(OUTAGE_S,))
    return links


def _run(*, lost_after_s, policy="hold", dies=None, seed=1):
    params = FleetSimParams(central=CentralParams(lost_after_s=lost_after_s),
                            robot=RobotLinkParams(offline_policy=policy))
    return simulate_fleet(_assignments(), links=_links(), duration_s=1200.0, rng=np.random.default_rng(seed),
                          params=params, dies_at_s=dies)


def _check_exactly_once(run):
    for robot_id, robot in run.robots.items():
        rec = run.central.robots[robot_id]
        seqs = [t.seq for t in rec.telemetry]
        assert len(seqs) == len(set(seqs))  # no duplicate reached the records
        alive = robot.dies_at_s is None
        sent = robot.agent._next_seq
        if alive:
            assert robot.agent.unacked == 0
            assert rec.seen_seqs == set(range(sent))  # every message, hello and telemetry, exactly once
        else:
            assert rec.seen_seqs <= set(range(sent))


def _check_one_robot_per_row(run):
    starts = {}
    for span in run.spans:
        starts.setdefault(span.row_id, []).append(span.robot_id)
    assert all(len(v) == 1 for v in starts.values()), starts
    assert sorted(starts) == sorted(run.central.rows)
    assert all(len(v) == 1 for v in run.central.completed_by.values())


@pytest.mark.parametrize("policy", ["hold", "continue_released"])
def test_outage_ridden_out_exactly_once_and_point_4_decisions(policy):
    run = _run(lost_after_s=180.0, policy=policy)
    _check_exactly_once(run)
    _check_one_robot_per_row(run)
    c = run.central
    assert sum(rec.duplicates for rec in c.robots.values()) > 0  # retransmissions happened and were filtered
    t_work = max(sp.end_s for sp in run.spans)  # afterwards the robots stop reporting and go stale
    kinds = [(e.robot_id, e.detail) for e in c.events if e.kind == "status" and e.t_s < t_work]
    assert kinds == [("r2", "stale"), ("r2", "online")]
    decisions = run.robots["r2"].agent.decisions
    # For offline_after_s (10 s) after the outage begins, its last ack keeps the robot online.
    offline_from = OUTAGE_S[0] + c.params.offline_after_s
    in_outage = [d for d in decisions if offline_from < d.t_s < OUTAGE_S[1]]
    r2 = run.robots["r2"]
    started_in_outage = [s.row_id for s in r2.spans if offline_from < s.start_s < OUTAGE_S[1]]
    if policy == "hold":
        assert [d.action for d in in_outage] == ["hold"] and started_in_outage == []
    else:
        assert started_in_outage == [6]  # the row released in advance, none other
        assert any(d.reason == "released" for d in in_outage)
    m = fleet_metrics(c, links=run.links)
    assert m["rows"] == {"total": 12, "completed": 12, "covered_twice": 0, "reassigned": 0}
    assert m["messages"]["lost"] == 0 and m["messages"]["duplicated"] > 0
    assert m["link"]["uplink"]["lost"] > 0


def test_outage_longer_than_lost_after_hands_rows_over_without_double_work():
    run = _run(lost_after_s=60.0)
    _check_exactly_once(run)
    _check_one_robot_per_row(run)
    c = run.central
    moved = {e.row_id: e.robot_id for e in c.events if e.kind == "reassign"}
    assert moved and all(r != "r2" for r in moved.values())
    t_work = max(sp.end_s for sp in run.spans)
    statuses = [e.detail for e in c.events if e.kind == "status" and e.robot_id == "r2" and e.t_s < t_work]
    assert statuses == ["stale", "lost", "online"]
    # The returning robot learnt of the hand-over before it could start those rows.
    assert all(r not in run.robots["r2"].agent.order for r in moved)
    assert any((d.reason or "").startswith("out of sync") for d in run.robots["r2"].agent.decisions)
    # Every hand-over waited until the silent robot could no longer be on the row.
    for e in c.events:
        if e.kind == "revoke":
            assert e.t_s >= OUTAGE_S[0] + 60.0


def test_row_a_silent_robot_was_on_waits_for_its_late_report():
    """Without rows released in advance (the runner's setting for holding robots) the row r2 was on when its link
    dropped is handed over last, only to a robot with nothing left to do: r2 finished it meanwhile, and its report,
    arriving after the outage, comes first. The rows r2 had not begun go to the others."""
    params = FleetSimParams(central=CentralParams(lost_after_s=60.0, release_ahead_rows=0),
                            robot=RobotLinkParams(offline_policy="hold"))
    run = simulate_fleet(_assignments(), links=_links(), duration_s=1200.0, rng=np.random.default_rng(1),
                         params=params)
    _check_exactly_once(run)
    _check_one_robot_per_row(run)
    events = run.central.events
    in_progress = 5  # r2's second row, turned into when the outage starts
    assert not [e for e in events if e.kind == "reassign" and e.row_id == in_progress]
    assert run.central.completed_by[in_progress] == ["r2"]
    assert sorted(e.row_id for e in events if e.kind == "reassign") == [6, 7]


def _telemetry(robot_id, seq, stamp_s, completed):
    from agritwin.fleet.messages import Telemetry
    return Telemetry(robot_id=robot_id, seq=seq, stamp_s=stamp_s, x_m=0.0, y_m=0.0, heading_rad=0.0, row_id=None,
                     progress_pct=0.0, mode="hold", tank_broad_l=1.0, tank_narrow_l=1.0, battery_pct=100.0,
                     completed_rows=tuple(completed), spray_events=())


def test_late_report_takes_a_handed_over_row_back_from_its_taker():
    c = CentralUnit(_assignments(), speed_mps=0.5, headland_width_m=3.0,
                    params=CentralParams(stale_after_s=5.0, lost_after_s=20.0, release_ahead_rows=0))
    c.start(0.0)
    for robot in ("r1", "r3"):
        c.receive(_telemetry(robot, 0, 1.0, c.robots[robot].order), 1.0)  # done with their own rows: idle takers
    c.receive(_telemetry("r2", 0, 1.0, [4]), 1.0)  # r2 reports its first row, then goes silent on row 5
    for t in np.arange(2.0, 200.0, 1.0):
        for robot in ("r1", "r3"):
            # Each taker works off what it is given at once, except row 5 (not begun when r2's report comes).
            done = [r for r in c.robots[robot].order if r != 5]
            c.receive(_telemetry(robot, int(t), t, done), t)
        c.step(t)
    handed = [e for e in c.events if e.kind == "reassign"]
    assert sorted(e.row_id for e in handed) == [5, 6, 7]
    taker = next(e.robot_id for e in handed if e.row_id == 5)
    assert 5 in c.robots[taker].order
    c.receive(_telemetry("r2", 1, 60.0, [4, 5]), 200.0)  # the late report: r2 had finished row 5
    assert 5 not in c.robots[taker].order and c.completed_by[5] == ["r2"]
    revoke = [e for e in c.events if e.kind == "revoke" and e.detail == "done by r2"]
    assert [(e.robot_id, e.row_id) for e in revoke] == [(taker, 5)]
    queued = [m for m, _ in c.robots[taker].unacked.values() if getattr(m, "revoke", ()) == (5,)]
    assert queued  # the taker is told


def test_robot_that_never_returns_is_lost_and_others_finish_its_rows():
    run = _run(lost_after_s=60.0, dies={"r2": 50.0})
    _check_exactly_once(run)
    _check_one_robot_per_row(run)
    c = run.central
    assert c.robots["r2"].status == "lost"
    assert all(c.completed_by[r] != ["r2"] for r in (5, 6, 7))
    m = fleet_metrics(c)
    assert m["rows"]["completed"] == m["rows"]["total"] == 12 and m["rows"]["reassigned"] == 3
    assert m["robots"]["r2"]["status"] == "lost"
    # Per robot: r2's three rows handed over, and taken over by the others.
    assert m["robots"]["r2"]["rows_handed_over"] == 3 and m["robots"]["r2"]["rows_taken_over"] == 0
    assert sum(m["robots"][r]["rows_taken_over"] for r in ("r1", "r3")) == 3


def test_deterministic_from_the_seed():
    a, b = _run(lost_after_s=60.0, seed=3), _run(lost_after_s=60.0, seed=3)
    assert a.spans == b.spans and a.central.events == b.central.events


def test_bad_input_on_the_link_is_counted_never_raised():
    clean = {r: LinkParams(latency_s=0.2, jitter_s=0.0, loss=0.0) for r in ROBOTS}
    run = simulate_fleet(_assignments(), links=clean, duration_s=5.0, rng=np.random.default_rng(0))
    endpoint = run.central_endpoint
    bad = ("{", b"\x00\xff", '{"v": 1, "type": "ack", "robot_id": "r1"}', "[]", "x" * (1 << 21))
    for payload in bad:
        endpoint.links["r1"].uplink.send(payload, 10.0)
    endpoint.links["r1"].uplink.send(
        '{"v":1,"type":"hello","robot_id":"r1","seq":99,"stamp_s":10.0,"applied_seq":0}', 10.0)
    got = endpoint.poll(11.0)
    assert [m.seq for m in got] == [99]
    assert endpoint.rejected == len(bad) and endpoint.rejections[2].startswith("seq: missing")
    run.central.receive(got[0], 11.0)  # the central unit carries on with the good one
    assert 99 in run.central.robots["r1"].seen_seqs
    assert fleet_metrics(run.central, transport_rejected=endpoint.rejected)["rejected"] == len(bad)


def test_central_refuses_unknown_robots_and_wrong_direction():
    c = CentralUnit(_assignments(), speed_mps=0.5, headland_width_m=3.0)
    c.start(0.0)
    c.receive(Hello(robot_id="r9", seq=0, stamp_s=0.0, applied_seq=-1), 1.0)
    c.receive(Assignment(robot_id="r1", seq=0, rows=(), released=(), speed_mps=1.0, headland_width_m=1.0,
                      offline_after_s=1.0, telemetry_rate_hz=1.0), 1.0)
    assert c.rejected == 2 and c.rejections[0].startswith("robot_id:") and c.rejections[1].startswith("type:")
    out = c.step(1.0)
    assert sorted(m.robot_id for m in out if isinstance(m, Assignment)) == list(ROBOTS)


def test_statuses_and_acks_carry_sync():
    c = CentralUnit(_assignments(), speed_mps=0.5, headland_width_m=3.0,
                    params=CentralParams(stale_after_s=5.0, lost_after_s=20.0))
    c.start(0.0)
    c.receive(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1), 1.0)
    c.receive(Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1), 1.5)
    acks = [m for m in c.step(1.5) if isinstance(m, Ack)]
    assert acks == [Ack("r1", 0, 1.0, 0), Ack("r1", 0, 1.5, 0)] and c.robots["r1"].duplicates == 1
    assert c.status("r1", 6.0) == "online" and c.status("r1", 6.6) == "stale" and c.status("r1", 21.6) == "lost"
    assert c.status("r2", 5.0) == "online" and c.status("r2", 20.5) == "lost"  # never heard: from the start


def test_assignments_validated():
    specs = _assignments()
    specs["r2"] = specs["r2"] + [specs["r1"][0]]
    with pytest.raises(ProtocolError, match="row 0 given to both"):
        CentralUnit(specs, speed_mps=0.5, headland_width_m=3.0)
    with pytest.raises(ProtocolError, match="stale_after_s < lost_after_s"):
        CentralParams(stale_after_s=10.0, lost_after_s=5.0)


def test_rows_from_plan_dict():
    plan = {"robots_plan": [{"robot": "r1", "waypoints": [
        {"row": 4, "kind": "entry", "xy": [0.0, 1.0]}, {"row": 4, "kind": "exit", "xy": [20.0, 1.0]},
        {"row": 5, "kind": "entry", "xy": [20.0, 1.75]}, {"row": 5, "kind": "exit", "xy": [0.0, 1.75]}]},
        {"robot": "r2", "waypoints": []}]}
    rows = rows_from_plan(plan)
    assert [r.row_id for r in rows["r1"]] == [4, 5] and rows["r1"][1].waypoints == ((20.0, 1.75), (0.0, 1.75))
    assert rows["r2"] == []
