"""A quickstart recording read back with the mcap reader: images, ROS 2 schemas, poses against trajectory.csv."""

import csv
import math

import pytest

make_reader = pytest.importorskip("mcap.reader").make_reader
DecoderFactory = pytest.importorskip("mcap_ros2.decoder").DecoderFactory

from agritwin.cli import main
from agritwin.recording.ros2_msgs import datatypes, definition

CAMERA_FPS = 15.0  # scenarios/quickstart.yaml


def test_quickstart_recording_reads_back(tmp_path, capsys):
    rec = tmp_path / "run.mcap"
    assert main(["run", "quickstart", "--duration", "1.5", "--out", str(tmp_path / "out"), "--record", str(rec),
                 "--quiet"]) == 0
    assert "camera frames" in capsys.readouterr().out
    with (tmp_path / "out" / "trajectory.csv").open() as fh:
        traj = list(csv.DictReader(fh))
    by_topic: dict[str, list] = {}
    with rec.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count > 0
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg" and schema.name in datatypes()
            assert schema.data.decode() == definition(schema.name)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert channel.message_encoding == "cdr"
            by_topic.setdefault(channel.topic, []).append((schema.name, message.log_time, decoded))
    images = by_topic["/r1/camera/image/compressed"]
    # 15 fps against a 10 Hz loop: every control tick takes a new frame, and the recording has each one once.
    assert len(images) == len(traj)
    stamps = [d.header.stamp.sec + d.header.stamp.nanosec * 1e-9 for _, _, d in images]
    assert len(set(stamps)) == len(stamps)
    assert all(abs(s * CAMERA_FPS - round(s * CAMERA_FPS)) < 1e-6 for s in stamps)
    assert all(d.format == "jpeg" and bytes(d.data[:2]) == b"\xff\xd8" for _, _, d in images)
    truth = by_topic["/r1/pose_truth"]
    assert len(truth) == len(traj)
    for (_, log_time, d), row in zip(truth, traj):
        assert abs(log_time * 1e-9 - float(row["time_s"])) < 1e-6
        assert abs(d.pose.position.x - float(row["x_m"])) < 1e-5
        assert abs(d.pose.position.y - float(row["y_m"])) < 1e-5
        yaw = 2 * math.atan2(d.pose.orientation.z, d.pose.orientation.w)
        assert abs(math.remainder(yaw - float(row["yaw_rad"]), 2 * math.pi)) < 1e-5
    tf = by_topic["/tf"]
    assert tf[-1][2].transforms[0].child_frame_id == "r1/base_link"
    assert len(by_topic["/r1/cmd_vel"]) == len(traj) and len(by_topic["/r1/odom"]) == len(traj)
    planted = by_topic["/planted_rows"][0][2]
    assert len(planted.markers) == 6 and planted.markers[0].type == 4
    assert by_topic["/r1/rows_detected"][0][0] == "visualization_msgs/MarkerArray"
