"""The mirror's messages and its state model (pure: no sockets)."""

import base64
import json

import cv2
import numpy as np
import pytest

from agritwin.errors import ProtocolError
from agritwin.fleet.messages import Assignment, Hello, SprayEvent, Telemetry, encode as encode_fleet
from agritwin.fleet.mirror.field_layout import FieldLayout, RowLine
from agritwin.fleet.mirror.protocol import CameraFrame, WorkReport, decode, encode
from agritwin.fleet.mirror.state import MirrorState, StateParams


def jpeg() -> bytes:
    ok, buf = cv2.imencode(".jpg", np.full((8, 8, 3), 120, np.uint8))
    assert ok
    return buf.tobytes()


def telemetry(rid="r1", seq=1, t=0.0, x=0.0, y=0.0, row=0, pct=0.0, mode="row", broad=10.0, narrow=10.0,
              completed=(), sprays=()) -> Telemetry:
    return Telemetry(robot_id=rid, seq=seq, stamp_s=t, x_m=x, y_m=y, heading_rad=0.0, row_id=row, progress_pct=pct,
                     mode=mode, tank_broad_l=broad, tank_narrow_l=narrow, battery_pct=100.0,
                     completed_rows=tuple(completed), spray_events=tuple(sprays))


def work(rid="r1", seq=2, rows=(0, 1), damaged=0, used=0.0, blanket=0.0) -> WorkReport:
    return WorkReport(robot_id=rid, seq=seq, stamp_s=0.0, source="sim", plants_damaged=damaged, rows_assigned=rows,
                      herbicide_used_l=used, herbicide_blanket_l=blanket)


def layout(n_rows=3, length=10.0, spacing=0.75) -> FieldLayout:
    rows = tuple(RowLine(i, np.array([[0.0, i * spacing], [length, i * spacing]]), length) for i in range(n_rows))
    return FieldLayout("test", np.array([[-2, -2], [12, -2], [12, 4], [-2, 4]], float), rows, spacing)


# ---- protocol -----------------------------------------------------------------------------------------------------
def test_every_message_round_trips():
    for msg in (Hello("r1", 0, 0.0, -1), telemetry(), work(), CameraFrame("r1", 3, 1.5, jpeg())):
        assert decode(encode(msg)) == msg


@pytest.mark.parametrize("mutate, field", [
    (lambda o: o.update(jpeg_b64="not base64!"), "jpeg_b64"),
    (lambda o: o.update(jpeg_b64=base64.b64encode(b"GIF89a....").decode()), "jpeg_b64"),
    (lambda o: o.pop("jpeg_b64"), "jpeg_b64"),
    (lambda o: o.update(extra=1), "extra"),
    (lambda o: o.update(v=2), "v"),
    (lambda o: o.update(seq=-1), "seq"),
    (lambda o: o.update(robot_id="a b"), "robot_id"),
])
def test_a_malformed_frame_is_refused_naming_the_field(mutate, field):
    obj = json.loads(encode(CameraFrame("r1", 3, 1.5, jpeg())))
    mutate(obj)
    with pytest.raises(ProtocolError, match=field):
        decode(json.dumps(obj))


@pytest.mark.parametrize("raw, field", [
    ("{", "JSON"), ("[1, 2]", "message"), ('{"v": 1, "type": "work"}', "robot_id"),
    ('{"v": 1, "type": "nonsense"}', "type"),
    (json.dumps({**json.loads(encode(work())), "source": "alien"}), "source"),
    (json.dumps({**json.loads(encode(work())), "plants_damaged": 1.5}), "plants_damaged"),
    (json.dumps({**json.loads(encode(telemetry())), "x_m": "far"}), "x_m"),
])
def test_malformed_messages_are_refused(raw, field):
    with pytest.raises(ProtocolError, match=field):
        decode(raw)


def test_the_mirror_takes_no_missions():
    mission = Assignment("r1", 0, (), (), 0.5, 3.0, 10.0, 1.0)
    with pytest.raises(ProtocolError, match="Assignment"):
        decode(encode_fleet(mission))


# ---- state --------------------------------------------------------------------------------------------------------
def test_rows_turn_from_waiting_to_in_progress_to_done():
    s = MirrorState(layout())
    assert [r["status"] for r in s.row_status()] == ["waiting"] * 3
    s.apply(telemetry(seq=1, row=0, pct=40.0), now=0.0)
    assert [r["status"] for r in s.row_status()] == ["in_progress", "waiting", "waiting"]
    assert s.row_status()[0]["robot"] == "r1"
    s.apply(telemetry(seq=2, row=None, mode="turn", completed=(0,)), now=1.0)
    assert [r["status"] for r in s.row_status()] == ["done", "waiting", "waiting"]
    totals = s.totals(1.0)
    assert totals["rows_done"] == 1 and totals["area_covered_m2"] == pytest.approx(10.0 * 0.75)
    assert totals["area_total_m2"] == pytest.approx(30 * 0.75)


def test_each_message_counts_once_a_late_one_does_not_move_the_robot_back():
    s = MirrorState(layout())
    broad = SprayEvent(0.0, 1.0, 0.0, "broad", 0.001)
    assert s.apply(telemetry(seq=5, x=1.0, sprays=[broad]), now=0.0)
    assert not s.apply(telemetry(seq=5, x=2.0, sprays=[broad]), now=0.1)  # a retransmission
    assert s.apply(telemetry(seq=4, x=3.0, sprays=[broad], completed=(2,)), now=0.2)  # late: sent again after 5
    assert not s.apply(telemetry(seq=4, x=3.0, sprays=[broad], completed=(2,)), now=0.3)
    view = s.robot_view("r1", 0.3)
    assert view["pose"]["x_m"] == 1.0  # the newest pose stays
    assert view["weeds_sprayed"]["broad"] == 2 and view["completed_rows"] == [2]  # the late one's news counts
    assert view["messages"] == 2 and s.robots["r1"].duplicates == 2 and view["last_seq"] == 5


def test_a_hello_opening_a_connection_continues_or_restarts_the_sequence():
    s = MirrorState(layout())
    s.apply(Hello("r1", 0, 0.0, -1), now=0.0, opens_connection=True)
    s.apply(telemetry(seq=1, x=1.0), now=0.0)
    s.apply(telemetry(seq=3, x=3.0), now=0.1)  # 2 was lost with the connection
    assert s.apply(Hello("r1", 4, 0.2, -1), now=0.2, opens_connection=True)  # a reconnect: the same session
    assert not s.apply(telemetry(seq=1, x=1.0), now=0.3)  # retransmitted, already applied
    assert s.apply(telemetry(seq=2, x=2.0), now=0.3)  # retransmitted, never arrived: taken now
    assert s.robot_view("r1", 0.3)["pose"]["x_m"] == 3.0
    assert not s.apply(Hello("r1", 0, 0.0, -1), now=0.4)  # an old hello sent again on the connection
    assert s.apply(Hello("r1", 0, 0.0, -1), now=0.5, opens_connection=True)  # the robot restarted its numbering
    assert s.apply(telemetry(seq=1, x=4.0), now=0.6)
    assert s.robot_view("r1", 0.6)["pose"]["x_m"] == 4.0 and s.robots["r1"].messages == 4


def test_sequence_numbers_above_a_gap_that_never_fills_are_bounded():
    window = 64
    s = MirrorState(layout(), params=StateParams(dedup_window_messages=window))
    s.apply(Hello("r1", 0, 0.0, -1), now=0.0, opens_connection=True)
    for seq in range(2, 10 * window):  # seq 1 never comes
        assert s.apply(telemetry(seq=seq, x=0.01 * seq), now=0.0)
    rec = s.robots["r1"]
    assert len(rec.seen) <= window and rec.seen_below > 1
    assert not s.apply(telemetry(seq=10 * window - 1), now=0.0)
    assert not s.apply(telemetry(seq=1), now=0.0)  # far behind the newest: taken as seen


def test_link_status_follows_the_central_units_thresholds():
    p = StateParams(stale_after_s=5.0, lost_after_s=60.0)
    s = MirrorState(layout(), params=p)
    s.apply(telemetry(), now=100.0)
    assert s.robot_view("r1", 104.0)["link"] == {"status": "online", "age_s": 4.0}
    assert s.robot_view("r1", 106.0)["link"]["status"] == "stale"
    assert s.robot_view("r1", 161.0)["link"]["status"] == "lost"
    kinds = {(a["kind"], a["level"]) for a in s.alerts(161.0)}
    assert ("link", "alarm") in kinds


def test_weeds_are_counted_by_tank_and_herbicide_saved_against_the_band():
    s = MirrorState(layout())
    sprays = [SprayEvent(0.1, 1.0, 0.1, "broad", 0.001), SprayEvent(0.2, 1.2, 0.1, "narrow", 0.001),
              SprayEvent(0.3, 1.4, -0.1, "broad", 0.002)]
    s.apply(telemetry(seq=1, sprays=sprays[:2]), now=0.0)
    s.apply(telemetry(seq=2, sprays=sprays[2:]), now=0.1)
    s.apply(telemetry(seq=2, sprays=sprays), now=0.2)  # a duplicate: not counted again
    s.apply(work(seq=3, used=0.004, blanket=0.05), now=0.3)
    view = s.robot_view("r1", 0.3)
    assert view["weeds_sprayed"] == {"broad": 2, "narrow": 1}
    totals = s.totals(0.3)
    assert totals["herbicide_used_l"] == pytest.approx(0.004)
    assert totals["herbicide_saved_l"] == pytest.approx(0.046)


def test_time_left_from_each_robots_own_rate_of_progress():
    s = MirrorState(layout(n_rows=3, length=10.0))
    s.apply(work("r1", seq=1, rows=(0, 1)), now=0.0)
    s.apply(telemetry("r1", seq=2, t=0.0, row=0, pct=0.0), now=0.0)
    assert s.totals(0.0)["time_left_s"] is None  # no rate measured yet
    s.apply(telemetry("r1", seq=3, t=10.0, row=0, pct=50.0), now=10.0)
    # 5 m in 10 s, 15 m of its two rows left
    assert s.robot_view("r1", 10.0)["time_left_s"] == pytest.approx(30.0)
    s.apply(work("r2", seq=1, rows=(2,)), now=10.0)
    s.apply(telemetry("r2", seq=2, t=0.0, row=2, pct=0.0), now=10.0)
    s.apply(telemetry("r2", seq=3, t=10.0, row=2, pct=10.0), now=10.0)
    # r2: 1 m in 10 s, 9 m left -> 90 s; the fleet is done when its slowest robot is
    assert s.totals(10.0)["time_left_s"] == pytest.approx(90.0)


def test_alerts_for_an_empty_tank_a_stuck_robot_and_crop_damage():
    s = MirrorState(layout())
    s.apply(telemetry(seq=1, t=0.0, x=2.0, broad=0.0), now=0.0)
    s.apply(work(seq=2, damaged=3), now=0.0)
    got = {(a["kind"], a["text"]) for a in s.alerts(0.0)}
    assert ("tank", "broad-leaf herbicide tank empty") in got
    assert ("damage", "3 crop plants damaged") in got
    assert not any(k == "stuck" for k, _ in got)
    s.apply(telemetry(seq=3, t=20.0, x=2.01), now=0.5)  # driving a row, but it has not got anywhere in 20 s
    assert any(a["kind"] == "stuck" for a in s.alerts(0.5))
    s.apply(telemetry(seq=4, t=21.0, x=2.5), now=0.6)  # it moves again
    assert not any(a["kind"] == "stuck" for a in s.alerts(0.6))
    s.apply(telemetry(seq=5, t=22.0, x=2.5, mode="lost", row=1), now=0.7)
    # The farmer's page numbers rows from 1, as the map does: row id 1 is "row 2".
    assert any(a["kind"] == "stuck" and a["text"].startswith("stopped in row 2:") for a in s.alerts(0.7))


def test_a_robot_that_signed_off_when_done_raises_no_link_alert():
    s = MirrorState(layout())
    s.set_connected("r1", True)
    s.apply(telemetry(seq=1, mode="done", row=None), now=0.0)
    s.set_connected("r1", False)
    assert s.robot_view("r1", 100.0)["link"]["status"] == "lost"
    assert not [a for a in s.alerts(100.0) if a["kind"] == "link"]
    s.apply(telemetry("r2", seq=1, mode="hold", row=None), now=0.0)  # waiting, then silent: that is news
    assert [a for a in s.alerts(100.0) if a["robot_id"] == "r2" and a["kind"] == "link"]


def test_snapshot_is_json_and_thins_long_rows():
    line = np.stack([np.linspace(0, 50, 1001), np.zeros(1001)], axis=1)
    lay = FieldLayout("f", np.array([[0, -1], [50, -1], [50, 1], [0, 1]], float), (RowLine(0, line, 50.0),), 0.75)
    s = MirrorState(lay)
    s.apply(telemetry(), now=0.0)
    snap = json.loads(json.dumps(s.snapshot(0.0)))
    pts = snap["field"]["rows"][0]["line"]
    assert len(pts) <= 61 and pts[0] == [0.0, 0.0] and pts[-1] == [50.0, 0.0]
    assert set(snap) == {"field", "robots", "rows", "totals", "alerts"}


def test_a_message_naming_rows_the_field_does_not_have_is_refused():
    s = MirrorState(layout(n_rows=3))
    s.check(telemetry(row=2, completed=(0, 1)))  # all in the field
    for msg, field in ((telemetry(row=3), "row_id"), (telemetry(row=None, completed=(0, 7)), "completed_rows"),
                       (work(rows=(1, 5)), "rows_assigned")):
        with pytest.raises(ProtocolError, match=rf"^{field}: row \d is not in the field 'test' \(rows 0\.\.2\)"):
            s.check(msg)
    MirrorState(None).check(telemetry(row=40))  # without a field there is nothing to check against


def test_a_robot_off_the_link_is_not_online_and_unassigned_rows_are_counted():
    s = MirrorState(layout(n_rows=4))
    for rid, row in (("r1", 0), ("r2", 1)):
        s.set_connected(rid, True)
        s.apply(telemetry(rid, seq=1, row=row), now=0.0)
        s.apply(work(rid, seq=2, rows=(row,)), now=0.0)
    assert s.totals(1.0)["robots_online"] == 2
    s.set_connected("r2", False)  # it closed its connection a moment ago
    totals = s.totals(1.0)
    assert totals["robots_online"] == 1 and totals["robots"] == 2
    assert totals["rows_unassigned"] == 2  # rows 2 and 3: no robot has them, "time left" does not count them


def test_the_field_tells_the_page_the_robots_size():
    from agritwin.fleet.mirror.field_layout import robot_outline_m
    from agritwin.sim.robot_urdf import AgribotGeometry

    g = AgribotGeometry()
    assert robot_outline_m(g) == pytest.approx((g.wheelbase_m + 2 * g.wheel_radius_m, g.track_width_m + g.wheel_width_m))
    assert layout().as_dict()["robot_m"] == pytest.approx({"length": 0.8, "width": 0.83})
