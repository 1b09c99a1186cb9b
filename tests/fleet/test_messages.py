"""Messages: round trips, and every malformed input raises ProtocolError naming the field (never anything else)."""

import json

import numpy as np
import pytest

from agritwin.errors import ProtocolError
from agritwin.fleet.messages import (Ack, Assignment, Hello, Reassign, Release, RowSpec, SprayEvent, Telemetry,
                                     decode, encode)

ROW = RowSpec(row_id=3, waypoints=((0.0, 0.75), (20.0, 0.75)))
MESSAGES = [
    Hello(robot_id="r1", seq=0, stamp_s=0.0, applied_seq=-1),
    Telemetry(robot_id="r1", seq=7, stamp_s=12.5, x_m=1.5, y_m=-2.0, heading_rad=0.1, row_id=3, progress_pct=42.0,
              mode="row", tank_broad_l=9.5, tank_narrow_l=8.0, battery_pct=77.0, completed_rows=(1, 2),
              spray_events=(SprayEvent(stamp_s=12.0, x_m=1.4, y_m=-2.0, tank="broad", volume_l=0.002),)),
    Assignment(robot_id="r1", seq=0, rows=(ROW,), released=(Release(3, 120.0),), speed_mps=0.5, headland_width_m=3.0,
            offline_after_s=10.0, telemetry_rate_hz=1.0),
    Reassign(robot_id="r2", seq=4, add=(ROW,), revoke=(5, 6), released=()),
    Ack(robot_id="r1", seq=7, sent_s=12.6, sync_seq=0),
]


@pytest.mark.parametrize("msg", MESSAGES, ids=lambda m: type(m).__name__)
def test_round_trip(msg):
    text = encode(msg)
    assert json.loads(text)["v"] == 1
    assert decode(text) == msg
    assert decode(text.encode()) == msg


def test_row_length():
    assert ROW.length_m == pytest.approx(20.0)


def _tele(**changes):
    d = json.loads(encode(MESSAGES[1]))
    d.update(changes)
    return json.dumps(d)


@pytest.mark.parametrize("text, field", [
    ("{", "message"), ("[1]", "message"), ('{"type": "ack"}', "v"), ('{"v": 2, "type": "ack"}', "v"),
    ('{"v": true, "type": "ack"}', "v"), ('{"v": 1, "type": "bogus"}', "type"),
    (_tele(seq=-1), "seq"), (_tele(seq=1.5), "seq"), (_tele(seq=True), "seq"), (_tele(mode="fly"), "mode"),
    (_tele(robot_id=""), "robot_id"), (_tele(robot_id="a b"), "robot_id"), (_tele(progress_pct=101), "progress_pct"),
    (_tele(x_m="1"), "x_m"), (_tele(row_id="3"), "row_id"), (_tele(completed_rows=[1, "2"]), "completed_rows[1]"),
    (_tele(spray_events=[{"stamp_s": 1}]), "spray_events[0].x_m"), (_tele(extra=1), "extra"),
    (_tele(spray_events=[{"stamp_s": 1, "x_m": 0, "y_m": 0, "tank": "oil", "volume_l": 1}]), "spray_events[0].tank"),
    ('{"v": 1, "type": "telemetry", "x_m": NaN}', "message"),
    (_tele(battery_pct=1).replace('"battery_pct": 1', '"battery_pct": 1e400'), "battery_pct"),
])
def test_malformed_names_the_field(text, field):
    with pytest.raises(ProtocolError) as info:
        decode(text)
    assert str(info.value).startswith(field + ":"), str(info.value)


def test_missing_field_and_bad_waypoints():
    d = json.loads(encode(MESSAGES[2]))
    del d["speed_mps"]
    with pytest.raises(ProtocolError, match="^speed_mps: missing"):
        decode(json.dumps(d))
    d = json.loads(encode(MESSAGES[2]))
    d["rows"][0]["waypoints"] = [[0, 0]]
    with pytest.raises(ProtocolError, match=r"^rows\[0\].waypoints: needs at least 2"):
        decode(json.dumps(d))


def test_oversized_and_non_text():
    with pytest.raises(ProtocolError, match="^message: .* over the limit"):
        decode("x" * (1 << 21))
    with pytest.raises(ProtocolError, match="^message: expected text"):
        decode(12)
    with pytest.raises(ProtocolError, match="^message: not valid JSON"):
        decode("[" * 100000)


def test_encode_refuses_what_decode_would():
    bad = Ack(robot_id="r1", seq=-3, sent_s=0.0, sync_seq=0)
    with pytest.raises(ProtocolError, match="^seq:"):
        encode(bad)


def test_fuzzed_input_only_raises_protocol_error():
    rng = np.random.default_rng(0)
    valid = [encode(m).encode() for m in MESSAGES]
    for _ in range(2000):
        raw = bytearray(valid[rng.integers(len(valid))])
        for _ in range(rng.integers(1, 6)):
            op = rng.integers(3)
            pos = int(rng.integers(len(raw)))
            if op == 0:
                raw[pos] = int(rng.integers(256))
            elif op == 1:
                del raw[pos]
            else:
                raw.insert(pos, int(rng.integers(32, 127)))
        try:
            decode(bytes(raw))
        except ProtocolError:
            pass


def test_telemetry_error_bound_is_optional_on_the_wire():
    """A report's error bound (issue 17) goes through; a sender that predates it leaves it out (None), and a
    negative bound is refused."""
    bounded = Telemetry(**{**MESSAGES[1].__dict__, "error_bound_m": 0.07})
    assert decode(encode(bounded)).error_bound_m == 0.07
    d = json.loads(encode(MESSAGES[1]))
    del d["error_bound_m"]
    assert decode(json.dumps(d)).error_bound_m is None
    with pytest.raises(ProtocolError, match="^error_bound_m:"):
        decode(_tele(error_bound_m=-0.1))
