"""The central unit trusts nothing it can check (issue 19): rows completed only by the robot they were given to,
sequence numbers bounded, times from the run's start, huge numbers refused as malformed."""

import json

import pytest

from agritwin.errors import ProtocolError
from agritwin.fleet.central import CentralUnit
from agritwin.fleet.fleet_metrics import fleet_metrics
from agritwin.fleet.messages import MAX_SEQ, Hello, RowSpec, Telemetry, decode, encode


def _telemetry(robot_id, seq, stamp_s, completed):
    return Telemetry(robot_id=robot_id, seq=seq, stamp_s=stamp_s, x_m=0.0, y_m=0.0, heading_rad=0.0, row_id=None,
                     progress_pct=0.0, mode="hold", tank_broad_l=1.0, tank_narrow_l=1.0, battery_pct=100.0,
                     completed_rows=tuple(completed), spray_events=())


def _central(start_s=0.0):
    rows = {"r1": [RowSpec(0, ((0, 0), (10, 0))), RowSpec(1, ((10, 0.75), (0, 0.75)))],
            "r2": [RowSpec(2, ((0, 1.5), (10, 1.5)))]}
    c = CentralUnit(rows, speed_mps=0.5, headland_width_m=3.0)
    c.start(start_s)
    return c


def test_a_robot_cannot_complete_rows_it_was_never_given():
    c = _central()
    c.receive(_telemetry("r2", 0, 1.0, [0, 1, 2, 99]), 1.0)
    assert c.completed_by == {2: ["r2"]}
    assert c.robots["r1"].order == [0, 1]  # nothing revoked from their owner
    m = fleet_metrics(c)
    assert m["rows"]["completed"] == 1 and m["coverage_fraction"] < 0.34 and m["makespan_s"] is None
    assert c.rejected == 3
    assert "r2 reported row 0 done, never assigned to it" in c.rejections[0]
    assert "not a row of this field" in c.rejections[2]
    c.receive(_telemetry("r2", 1, 2.0, [0, 1, 2, 99]), 2.0)  # cumulative: the same forgery is counted once
    assert c.rejected == 3


def test_a_sequence_number_far_ahead_is_refused_and_counts_stay_sane():
    c = _central()
    c.receive(_telemetry("r1", 0, 1.0, []), 1.0)
    c.receive(_telemetry("r1", 10**15, 2.0, [0]), 2.0)
    assert c.rejected == 1 and "jumped from 0 to" in c.rejections[0]
    assert 0 not in c.completed_by  # the refused message is not acted on
    c.receive(_telemetry("r1", 1, 3.0, []), 3.0)
    assert fleet_metrics(c)["messages"]["sent"] == 2
    with pytest.raises(ProtocolError, match=r"seq: must be in \[0, 9007199254740991\]"):
        decode(json.dumps({"v": 1, "type": "hello", "robot_id": "r1", "seq": 10**30, "stamp_s": 0.0,
                           "applied_seq": -1}))
    assert decode(encode(Hello("r1", MAX_SEQ, 0.0, -1))).seq == MAX_SEQ


def test_makespan_is_counted_from_the_start_not_the_epoch():
    t0 = 1_766_000_000.0  # a network run: the central unit's clock is the wall clock
    c = _central(start_s=t0)
    c.receive(_telemetry("r1", 0, t0 + 30.0, [0, 1]), t0 + 30.2)
    c.receive(_telemetry("r2", 0, t0 + 1e9, [2]), t0 + 41.0)  # a robot clock far ahead: no later than arrival
    assert fleet_metrics(c)["makespan_s"] == 41.0


@pytest.mark.parametrize("field, value", [("x_m", 10**400), ("stamp_s", -10**400), ("battery_pct", 10**30)])
def test_huge_integers_in_float_fields_are_malformed_messages(field, value):
    body = json.loads(encode(_telemetry("r1", 0, 1.0, [])))
    body[field] = value
    text = json.dumps(body)
    with pytest.raises(ProtocolError, match=field) as info:
        decode(text)
    assert len(str(info.value)) < 120
