"""Property-based fuzzing of every input boundary (issue 19), with hypothesis: scenario and field documents, NMEA
sentences, board frames, fleet and mirror messages. Each target's property: a clear error of the layer's type
(ScenarioError, ProtocolError) or a valid result, never another exception. Bounded (max_examples, deadline) so all
of them together stay within ~40 s on a quiet machine; a failure found is fixed and kept below as an @example."""

import copy
import json
import math
import struct
from datetime import timedelta
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from agritwin.errors import ProtocolError, ScenarioError
from agritwin.fleet.central import CentralUnit
from agritwin.fleet.messages import RowSpec, decode as decode_fleet, encode as encode_fleet
from agritwin.fleet.mirror.field_layout import FieldLayout, RowLine
from agritwin.fleet.mirror.protocol import decode as decode_mirror
from agritwin.fleet.mirror.state import MirrorState
from agritwin.hal.nmea import Gga, Rmc, Vtg, encode as encode_nmea, parse_sentence
from agritwin.hal.protocol import PAYLOAD_SIZES, FrameDecoder, MsgType, encode_frame
from agritwin.scenario import load_field_spec, load_scenario
from agritwin.yaml_reader import parse_yaml_text

FUZZ = settings(max_examples=60, deadline=timedelta(seconds=5), derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
FIELD_PATH = Path("assets/fields/demo-6rows.yaml").resolve()

def _scenario(name):
    doc = yaml.safe_load(Path("scenarios", name).read_text())
    doc["field"]["file"] = str(FIELD_PATH)
    return doc


# Three shapes of scenario: one robot; a robot with a HAL (imu + gps); a fleet with outages and failures.
SCENARIOS = [_scenario(n) for n in ("quickstart.yaml", "gnss-ekf.yaml", "fleet-dropout.yaml")]
SCENARIO = SCENARIOS[0]
FIELD = yaml.safe_load(FIELD_PATH.read_text())

# Values a careless or hostile file can hold at any key.
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-10**30, max_value=10**30), st.integers(),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=30),
    st.sampled_from([0, -1, 1e308, -0.0, "", "nan", ".inf", 2**63, 2**64]),
)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                                             max_size=4), max_leaves=12)


def key_paths(doc, prefix=()):
    """Every (path) into a nested dict/list document."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from key_paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from key_paths(v, prefix + (i,))


def mutate(doc, path, value):
    doc = copy.deepcopy(doc)
    if not path:
        return value
    target = doc
    for p in path[:-1]:
        target = target[p]
    target[path[-1]] = value
    return doc


SCENARIO_PATHS = [(k, p) for k, doc in enumerate(SCENARIOS) for p in key_paths(doc) if p]
FIELD_PATHS = [p for p in key_paths(FIELD) if p]


def dump(doc) -> str:
    try:
        return yaml.safe_dump(doc, allow_unicode=True)
    except yaml.YAMLError:  # e.g. a key hypothesis made unrepresentable: write its repr instead
        return repr(doc)


@FUZZ
@given(where=st.sampled_from(SCENARIO_PATHS), value=values,
       extra=st.none() | st.tuples(st.text(max_size=8), values))
@example(where=(0, ("seed",)), value=-5, extra=None)
@example(where=(0, ("duration_s",)), value=float("nan"), extra=None)
@example(where=(0, ("robots", 0, "speed_mps")), value=10**400, extra=None)
@example(where=(0, ("seed",)), value=7, extra=("control", {"rate_hz": 0}))
@example(where=(0, ("seed",)), value=7, extra=("control", {"turn_path_step_m": 0}))
@example(where=(0, ("seed",)), value=7, extra=("control", {"max_yaw_rate_radps": float("nan")}))
@example(where=(0, ("seed",)), value=7, extra=("control", {"rate_hz": 1e300}))
@example(where=(1, ("robots", 0, "hal", "gps", "rate_hz")), value=float("inf"), extra=None)
# Found by this test: a list as a HAL driver name was hashed (TypeError), keys of mixed types were sorted.
@example(where=(1, ("robots", 0, "hal", "imu", "driver")), value=[], extra=None)
@example(where=(1, ("robots", 0, "hal")), value={1: {"driver": "sim"}, "x": None}, extra=None)
@example(where=(2, ("fleet", "outages_s", "r2")), value=[[float("nan"), 1.0]], extra=None)
def test_scenario_documents(tmp_path_factory, where, value, extra):
    k, path = where
    doc = mutate(SCENARIOS[k], path, value)
    if extra is not None and isinstance(doc, dict):
        doc[extra[0]] = extra[1]
    f = tmp_path_factory.mktemp("s") / "s.yaml"
    f.write_text(dump(doc))
    try:
        scenario, field = load_scenario(f)
    except ScenarioError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 600
        return
    assert scenario.seed >= 0 and math.isfinite(scenario.duration_s) and field.rows.count >= 1


@FUZZ
@given(path=st.sampled_from(FIELD_PATHS), value=values)
@example(path=("rows", "count"), value=1000)
@example(path=("rows", "length_m"), value=2000.0)
@example(path=("rows", "direction_deg"), value=float("inf"))
@example(path=("perimeter",), value=[[0, 0], [1e300, 0], [0, 1e300]])
def test_field_documents(tmp_path_factory, path, value):
    f = tmp_path_factory.mktemp("f") / "f.yaml"
    f.write_text(dump(mutate(FIELD, path, value)))
    try:
        spec = load_field_spec(f)
    except ScenarioError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 600
        return
    assert all(math.isfinite(c) for p in spec.perimeter for c in p)


@FUZZ
@given(text=st.text(max_size=300) | st.from_regex(r"[\[\]{}&*!:\-, a-z0-9\n<>|'\"%@`#]{0,200}", fullmatch=True))
@example(text="\x1f")  # found by this test: yaml's ReaderError escaped (agritwin.yaml_reader)
@example(text="a: &a [1]\nb: [*a, *a]\n")
@example(text="{? [1]: 2}")
@example(text="!!python/object:os.system ls")
@example(text="a: !!binary AAAA\nb: !!timestamp 2001-12-14\n")
def test_yaml_text(text):
    try:
        parse_yaml_text(text)
    except ScenarioError as exc:
        assert "\n" not in str(exc)


nmea_field = st.one_of(st.text(alphabet="0123456789.-+eEnaifNSEW ", max_size=12), st.sampled_from(
    ["", "nan", "inf", "-5", "99", "9958.800", "18039.0", "4761.0", "310224", "999999", "1e400"]))


@FUZZ
@given(kind=st.sampled_from(["GPGGA", "GNRMC", "GPVTG", "GPGSV", "PUBX", "GP", "GPGGAX"]),
       fields=st.lists(nmea_field, min_size=0, max_size=14))
@example(kind="GPGGA", fields=["120001.00", "9958.800", "N", "00832.736", "E", "1", "08", "0.9", "410.0"])
@example(kind="GPGGA", fields=["120001.00", "4723.862", "N", "00832.736", "E", "1", "-5", "nan", "inf"])
@example(kind="GNRMC", fields=["120001.00", "A", "4723.862", "N", "00832.736", "E", "0.5", "90", "310224"])
def test_nmea_sentences(kind, fields):
    body = ",".join([kind, *fields])
    line = encode_nmea(body).decode().rstrip("\r\n") if body.isascii() else "$" + body
    try:
        s = parse_sentence(line)
    except ProtocolError:
        return
    if isinstance(s, (Gga, Rmc)):
        assert s.lat_deg is None or -90 <= s.lat_deg <= 90
        assert s.lon_deg is None or -180 <= s.lon_deg <= 180
    if isinstance(s, Gga):
        assert s.satellites is None or s.satellites >= 0
        assert s.hdop is None or math.isfinite(s.hdop)
        assert s.altitude_m is None or math.isfinite(s.altitude_m)
    if isinstance(s, (Rmc, Vtg)):
        assert s.speed_mps is None or math.isfinite(s.speed_mps)


@FUZZ
@given(chunks=st.lists(st.one_of(
    st.binary(max_size=40),
    st.builds(lambda t, q, p: encode_frame(t, q, p), st.sampled_from([int(m) for m in MsgType] + [0x7F]),
              st.integers(0, 255), st.binary(max_size=64)),
    st.builds(lambda t, q: encode_frame(t, q, bytes(PAYLOAD_SIZES[t])), st.sampled_from(list(PAYLOAD_SIZES)),
              st.integers(0, 255))), max_size=12))
def test_board_frames(chunks):
    from agritwin.hal.board import ArduinoBoard

    class Port:
        reconnects = 0

        class params:
            read_chunk_bytes = 1 << 16

        def __init__(self, data):
            self.data = data

        def read(self):
            data, self.data = self.data, b""
            return data

        def close(self):
            pass

    board = ArduinoBoard(Port(b"".join(chunks)), clock=lambda: 0.0)
    board.poll()  # never raises: a frame is taken, skipped (unknown type) or counted as bad
    st_ = board.decoder.stats
    assert min(st_.good, st_.bad_crc, st_.bad_length, st_.noise_bytes, st_.lost, st_.duplicates) >= 0
    assert all(math.isfinite(v) for s in board.imu_queue for v in (*s.gyro_radps, *s.accel_mps2))


TELEMETRY = json.loads(encode_fleet(decode_fleet(json.dumps({
    "v": 1, "type": "telemetry", "robot_id": "r1", "seq": 3, "stamp_s": 1.0, "x_m": 1.0, "y_m": 2.0,
    "heading_rad": 0.1, "row_id": 0, "progress_pct": 10.0, "mode": "row", "tank_broad_l": 1.0,
    "tank_narrow_l": 1.0, "battery_pct": 90.0, "completed_rows": [0], "spray_events": [
        {"stamp_s": 1.0, "x_m": 1.0, "y_m": 2.0, "tank": "broad", "volume_l": 0.001}]}))))
json_values = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-10**400, max_value=10**400) | st.floats(allow_nan=False)
    | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8)
MESSAGE_PATHS = [p for p in key_paths(TELEMETRY) if p]


def _central():
    c = CentralUnit({"r1": [RowSpec(0, ((0, 0), (10, 0)))], "r2": [RowSpec(1, ((0, 1), (10, 1)))]},
                    speed_mps=0.5, headland_width_m=3.0)
    c.start(0.0)
    return c


@FUZZ
@given(path=st.sampled_from(MESSAGE_PATHS), value=json_values, raw=st.none() | st.binary(max_size=60))
@example(path=("x_m",), value=10**400, raw=None)
@example(path=("seq",), value=10**30, raw=None)
@example(path=("completed_rows",), value=[1, 2, 99], raw=None)
@example(path=("type",), value="x" * 5000, raw=None)
def test_fleet_messages(path, value, raw):
    data = raw if raw is not None else json.dumps(mutate(TELEMETRY, path, value))
    try:
        msg = decode_fleet(data)
    except ProtocolError as exc:
        assert len(str(exc)) < 300
        return
    assert decode_fleet(encode_fleet(msg)) == msg  # a valid message survives a round trip
    c = _central()
    c.receive(msg, 1.0)
    c.step(2.0)
    assert all(rid == c.owner[row] or row in c.robots[rid].assigned_ever
               for row, rids in c.completed_by.items() for rid in rids)


def _layout():
    rows = tuple(RowLine(i, np.array([[0.0, i * 0.75], [10.0, i * 0.75]]), 10.0) for i in range(4))
    return FieldLayout("fuzz", np.array([[-2, -2], [12, -2], [12, 5], [-2, 5]], float), rows, 0.75)


WORK = {"v": 1, "type": "work", "robot_id": "r1", "seq": 1, "stamp_s": 1.0, "source": "sim", "plants_damaged": 0,
        "rows_assigned": [0, 1], "herbicide_used_l": 0.1, "herbicide_blanket_l": 1.0}
MIRROR_DOCS = [TELEMETRY, WORK]


@FUZZ
@given(which=st.sampled_from([0, 1]), data=st.data(), value=json_values)
@example(which=0, data=None, value=10**400)
def test_mirror_messages(which, data, value):
    doc = MIRROR_DOCS[which]
    paths = [p for p in key_paths(doc) if p]
    path = paths[0] if data is None else data.draw(st.sampled_from(paths))
    state = MirrorState(_layout())
    try:
        msg = decode_mirror(json.dumps(mutate(doc, path, value)))
        state.check(msg)
    except ProtocolError:
        return
    state.apply(msg, 1.0)
    json.dumps(state.snapshot(2.0), allow_nan=False)  # what every browser gets stays strict JSON


def test_fuzz_targets_use_bounded_settings():
    assert FUZZ.max_examples <= 100 and FUZZ.deadline is not None
    assert struct.calcsize("<I") == 4
