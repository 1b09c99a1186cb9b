"""Recordings of a weedy run and a fleet run read back with the mcap reader: the weed markers (class and tank) and
the fleet messages the robots sent and received."""

import json
from pathlib import Path

import pytest

make_reader = pytest.importorskip("mcap.reader").make_reader
DecoderFactory = pytest.importorskip("mcap_ros2.decoder").DecoderFactory

from agritwin.fleet.messages import decode
from agritwin.recording.mcap_recorder import CYLINDER, DELETEALL, TANK_COLOURS, McapRecorder
from agritwin.recording.ros2_msgs import definition
from agritwin.resources import scenario_path
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

TANK_NAMESPACES = {"broad", "narrow", "broad+narrow"}
LAYOUT = Path(__file__).resolve().parents[2] / "examples" / "foxglove" / "agritwin-r1.json"


def _layout_topics() -> set[str]:
    """Every topic the Foxglove layout shows (3D panel topics, the image, plot paths, raw messages)."""
    panels = json.loads(LAYOUT.read_text())["configById"]
    topics = set()
    for pid, cfg in panels.items():
        topics |= set(cfg.get("topics", {}))
        topics |= {cfg[k] for k in ("topicPath",) if k in cfg}
        topics |= {cfg.get("imageMode", {}).get("imageTopic")} - {None}
        topics |= {p["value"].split(".")[0] for p in cfg.get("paths", [])}
    return topics


def _record(tmp_path, name: str, duration_s: float, **changes) -> dict[str, list]:
    scenario, field = load_scenario(scenario_path(name))
    if changes:
        scenario = scenario.model_copy(update=changes)
    recorder = McapRecorder(tmp_path / "run.mcap")
    try:
        run_scenario(scenario, field, duration_s=duration_s, observer=recorder)
    finally:
        recorder.close()
    by_topic: dict[str, list] = {}
    with (tmp_path / "run.mcap").open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema in reader.get_summary().schemas.values():
            assert schema.data.decode() == definition(schema.name)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            by_topic.setdefault(channel.topic, []).append((schema.name, message.log_time, decoded))
    return by_topic


def test_weedy_run_records_planted_and_detected_weeds_by_tank(tmp_path):
    topics = _record(tmp_path, "spot-spray", 1.5)
    planted = topics["/planted_weeds"]
    assert len(planted) == 1
    weeds = planted[0][2].markers
    assert weeds and {m.ns for m in weeds} == {"broad", "narrow"}
    assert all(m.type == CYLINDER and m.scale.x > 0 for m in weeds)
    broad = next(m for m in weeds if m.ns == "broad")
    assert (broad.color.r, broad.color.g, broad.color.b) == pytest.approx(TANK_COLOURS["broad"][:3])
    detected = topics["/r1/weeds_detected"]
    assert detected[0][0] == "visualization_msgs/MarkerArray"
    tracks = [m for _, _, d in detected for m in d.markers[1:]]
    # Each message replaces the previous set of tracks.
    assert all(d.markers[0].action == DELETEALL for _, _, d in detected)
    assert tracks and all(m.type == CYLINDER and m.ns in TANK_NAMESPACES for m in tracks)
    assert all(m.text.split(" ")[0] in ("broad", "narrow") for m in tracks)
    fleet_topics = {t for t in _layout_topics() if "/fleet/" in t}
    assert fleet_topics and _layout_topics() - fleet_topics <= set(topics)
    # Tracks seen twice are confirmed (opaque) and handed to the sprayer; the last frames hold some.
    assert any(m.color.a == pytest.approx(TANK_COLOURS["broad"][3]) for m in detected[-1][2].markers[1:])


def test_fleet_run_records_each_robots_messages_as_on_the_wire(tmp_path):
    scenario, _ = load_scenario(scenario_path("fleet-four"))
    topics = _record(tmp_path, "fleet-four", 1.2, render_workers=0, robots=scenario.robots[:2])
    for rid in ("r1", "r2"):
        sent = topics[f"/{rid}/fleet/sent"]
        received = topics[f"/{rid}/fleet/received"]
        assert sent[0][0] == "agritwin_msgs/FleetMessage"
        first = sent[0][2]
        assert first.type == "hello" and first.seq == 0 and first.header.frame_id == rid
        # The central unit's mission (an Assignment) arrives after the link's latency, and the robot acknowledges it.
        kinds_in = [d.type for _, _, d in received]
        assert "mission" in kinds_in and "ack" in kinds_in
        assert "ack" in [d.type for _, _, d in sent]
        for _, log_time, d in sent + received:
            msg = decode(d.json)
            assert msg.robot_id == rid and d.seq == msg.seq and json.loads(d.json)["type"] == d.type
            assert log_time == d.header.stamp.sec * 1_000_000_000 + d.header.stamp.nanosec
        times = [t for _, t, _ in received]
        assert times == sorted(times) and times[0] > 0
        # These robots dead-reckon on a gyro through their HAL: every IMU sample is recorded once, in order.
        imu = [d.header.stamp.sec + d.header.stamp.nanosec * 1e-9 for _, _, d in topics[f"/{rid}/imu"]]
        assert len(imu) > 10 and imu == sorted(set(imu))
    assert {t for t in _layout_topics() if "/fleet/" in t} <= set(topics)
