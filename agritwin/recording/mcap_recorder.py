"""`agritwin run … --record run.mcap`: a run as an MCAP file in ROS 2 encoding (CDR), for Foxglove and `ros2 bag`.

An observer of `run_scenario`, called at every control tick. Times are simulated time (log time = stamp, from 0 s).
Frames: `map` is the field frame (x along the rows, metres), `<robot>/base_link` the robot's true pose (tf),
`<robot>/camera` the camera. Per robot (`/<robot>/…`):
  camera/image/compressed  sensor_msgs/CompressedImage  every frame the on-board loop rendered (JPEG)
  cmd_vel                  geometry_msgs/Twist          the drive command of the tick
  odom                     nav_msgs/Odometry            wheel odometry (map frame)
  pose_estimate            geometry_msgs/PoseStamped    the pose the on-board code steers on (EKF with a HAL)
  pose_truth               geometry_msgs/PoseStamped    the true pose (trajectory.csv's x_m, y_m, yaw_rad)
  imu, gps/fix             sensor_msgs/Imu, NavSatFix   the HAL's samples (robots with a `hal:` only)
  rows_detected            visualization_msgs/MarkerArray  the row the navigation unit reported (base_link)
  sprays                   visualization_msgs/MarkerArray  each spray's ground footprint, coloured by tank
  weeds_detected           visualization_msgs/MarkerArray  the robot's weed tracks at each frame (map frame, where
                                                           the robot believes they are), namespace = tank(s)
  fleet/sent, fleet/received  agritwin_msgs/FleetMessage   fleet runs: every protocol message the robot sent
                                                           (retransmissions too) and received, JSON as on the wire
and `/tf` (map → every robot), `/planted_rows` and `/planted_weeds` (the truth, once at the start, map frame).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import cv2

from agritwin.errors import ScenarioError
from agritwin.recording.ros2_msgs import definition

JPEG_QUALITY = 85
DETECTED_ROW_SPAN_M = (-0.5, 2.0)  # drawn along the reported row, behind and ahead of the robot
ROW_LINE_WIDTH_M = 0.03
# The tanks are named for the weed class they treat (robot/sprayer.py NozzleParams.tanks, weed_tracker.KINDS).
TANK_COLOURS = {"broad": (1.0, 0.3, 0.1, 0.7), "narrow": (0.2, 0.4, 1.0, 0.7)}
OTHER_TANK_COLOUR = (0.8, 0.8, 0.1, 0.7)
MIXED_TRACK_COLOUR = (0.8, 0.2, 0.9, 0.7)  # a track given both herbicides
UNCONFIRMED_ALPHA = 0.3  # a track not yet handed to the sprayer (too few hits) is drawn faint
WEED_MARKER_HEIGHT_M = 0.02
PLANTED_WEED_KINDS = {1: "broad", 2: "narrow"}  # sim.field KIND_BROAD, KIND_NARROW
NS_PER_S = 1_000_000_000


def _stamp(t: float) -> dict:
    ns = int(round(t * NS_PER_S))
    return {"sec": ns // NS_PER_S, "nanosec": ns % NS_PER_S}


def _header(t: float, frame: str) -> dict:
    return {"stamp": _stamp(t), "frame_id": frame}


def _quat(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def _pose(x: float, y: float, yaw: float, z: float = 0.0) -> dict:
    return {"position": {"x": x, "y": y, "z": z}, "orientation": _quat(yaw)}


def _vec(x=0.0, y=0.0, z=0.0) -> dict:
    return {"x": float(x), "y": float(y), "z": float(z)}


def _colour(rgba) -> dict:
    return dict(zip("rgba", (float(c) for c in rgba)))


def _marker(t: float, frame: str, ns: str, mid: int, kind: int, *, points=(), pose=None, scale=(0.03, 0.03, 0.03),
            colour=(0.2, 0.9, 0.2, 1.0)) -> dict:
    return {
        "header": _header(t, frame), "ns": ns, "id": mid, "type": kind, "action": 0,
        "pose": pose or _pose(0.0, 0.0, 0.0), "scale": _vec(*scale), "color": _colour(colour),
        "lifetime": {"sec": 0, "nanosec": 0}, "frame_locked": False,
        "points": [_vec(*p) for p in points], "colors": [], "texture_resource": "",
        "texture": {"header": _header(0.0, ""), "format": "", "data": b""}, "uv_coordinates": [], "text": "",
        "mesh_resource": "", "mesh_file": {"filename": "", "data": b""}, "mesh_use_embedded_materials": False,
    }


LINE_STRIP, CUBE, CYLINDER = 4, 1, 3
DELETEALL = 3
_T, _X, _Y, _YAW, _OFFSET, _HEADING, _SPEED, _YAW_RATE = 0, 2, 3, 4, 5, 6, 8, 9


class McapRecorder:
    """Call as the run's observer; `close()` finishes the file (its index) — without it the file is unreadable."""

    def __init__(self, path: Path) -> None:
        try:
            from mcap_ros2.writer import Writer
        except ImportError:
            raise ScenarioError("--record: the mcap packages are not installed (pip install 'agritwin[record]')") from None
        try:
            self._fh = open(path, "wb")
        except OSError as exc:
            raise ScenarioError(f"--record {path}: cannot write ({exc.strerror})") from None
        self.path = Path(path)
        self._writer = Writer(self._fh)
        self._schemas: dict[str, object] = {}
        self._last_frame: dict[str, float] = {}
        self._sprays_done: dict[str, int] = {}
        self._imu_done: dict[str, float] = {}
        self._fix_done: dict[str, float] = {}
        self._weeds_shown: dict[str, int] = {}  # how many tracks the last weeds_detected message held
        self._traffic_seen: dict[str, int] = {}
        self._started = False
        self.images = 0
        self.fleet_messages = 0

    def _write(self, topic: str, datatype: str, msg: dict, t: float) -> None:
        schema = self._schemas.get(datatype)
        if schema is None:
            schema = self._schemas[datatype] = self._writer.register_msgdef(datatype, definition(datatype))
        ns = int(round(t * NS_PER_S))
        self._writer.write_message(topic, schema, msg, log_time=ns, publish_time=ns)

    def __call__(self, t: float, view) -> None:
        if not self._started:
            self._planted_rows(t, view.field)
            self._started = True
        transforms = []
        for rid, rec in view.records.items():
            if not rec.samples or rec.samples[-1][_T] != round(t, 4):
                continue  # a robot that broke down (fleet runs) records nothing more
            s = rec.samples[-1]
            harness = view.harnesses[rid]
            base = f"{rid}/base_link"
            transforms.append({"header": _header(t, "map"), "child_frame_id": base,
                               "transform": {"translation": _vec(s[_X], s[_Y]), "rotation": _quat(s[_YAW])}})
            self._write(f"/{rid}/pose_truth", "geometry_msgs/PoseStamped",
                        {"header": _header(t, "map"), "pose": _pose(s[_X], s[_Y], s[_YAW])}, t)
            est = harness.estimated_pose()
            self._write(f"/{rid}/pose_estimate", "geometry_msgs/PoseStamped",
                        {"header": _header(t, "map"), "pose": _pose(est.x_m, est.y_m, est.yaw_rad)}, t)
            odo = harness.robot.wheel_odometry().pose
            self._write(f"/{rid}/odom", "nav_msgs/Odometry", {
                "header": _header(t, "map"), "child_frame_id": base,
                "pose": {"pose": _pose(odo.x_m, odo.y_m, odo.yaw_rad), "covariance": [0.0] * 36},
                "twist": {"twist": {"linear": _vec(s[_SPEED]), "angular": _vec(z=s[_YAW_RATE])},
                          "covariance": [0.0] * 36}}, t)
            self._write(f"/{rid}/cmd_vel", "geometry_msgs/Twist",
                        {"linear": _vec(s[_SPEED]), "angular": _vec(z=s[_YAW_RATE])}, t)
            if self._frame(rid, view.frames.get(rid)):
                self._weed_tracks(t, rid, harness)
            if s[_OFFSET] is not None:
                self._detected_row(t, rid, s[_OFFSET], s[_HEADING])
            self._hal_samples(rid, harness)
            self._sprays(t, rid, harness)
        if view.fleet is not None:
            self._fleet_traffic(view.fleet)
        if transforms:
            self._write("/tf", "tf2_msgs/TFMessage", {"transforms": transforms}, t)

    def _planted_rows(self, t: float, field) -> None:
        markers = [_marker(t, "map", "planted_rows", row.index, LINE_STRIP,
                           points=[(float(x), float(y), 0.0) for x, y in row.centerline],
                           scale=(ROW_LINE_WIDTH_M, 0, 0)) for row in field.rows]
        self._write("/planted_rows", "visualization_msgs/MarkerArray", {"markers": markers}, t)
        p = field.plants
        weeds = [_marker(t, "map", PLANTED_WEED_KINDS[int(k)], i, CYLINDER,
                         pose=_pose(float(p.xy[i, 0]), float(p.xy[i, 1]), 0.0, WEED_MARKER_HEIGHT_M / 2),
                         scale=(2 * float(p.radius_m[i]), 2 * float(p.radius_m[i]), WEED_MARKER_HEIGHT_M),
                         colour=TANK_COLOURS[PLANTED_WEED_KINDS[int(k)]])
                 for i, k in enumerate(p.kind) if int(k) in PLANTED_WEED_KINDS]
        if weeds:
            self._write("/planted_weeds", "visualization_msgs/MarkerArray", {"markers": weeds}, t)

    def _frame(self, rid: str, frame) -> bool:
        """Record the robot's newest frame if it is new; True when it was."""
        if frame is None or self._last_frame.get(rid) == frame.stamp_s:
            return False
        self._last_frame[rid] = frame.stamp_s
        ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR),
                                [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if ok:
            self._write(f"/{rid}/camera/image/compressed", "sensor_msgs/CompressedImage",
                        {"header": _header(frame.stamp_s, f"{rid}/camera"), "format": "jpeg", "data": jpeg.tobytes()},
                        frame.stamp_s)
            self.images += 1
        return True

    def _weed_tracks(self, t: float, rid: str, harness) -> None:
        """The weed tracks after the robot's tracker took this frame, replacing the previous set (DELETEALL first):
        namespace and colour by the tank(s) the sprayer would use, faint until confirmed."""
        if harness.spray is None:
            return
        tracker = harness.spray.tracker
        tracks = tracker.tracks
        if not tracks and not self._weeds_shown.get(rid):
            return
        markers = [{**_marker(t, "map", "", 0, 0), "action": DELETEALL}]
        for tr in tracks:
            tanks = tr.kinds
            colour = TANK_COLOURS.get(tanks[0], OTHER_TANK_COLOUR) if len(tanks) == 1 else MIXED_TRACK_COLOUR
            if tr.hits < tracker.params.min_hits:
                colour = colour[:3] + (UNCONFIRMED_ALPHA,)
            d = 2 * tr.radius_m
            markers.append({**_marker(t, "map", "+".join(tanks), tr.id, CYLINDER,
                                      pose=_pose(float(tr.xy[0]), float(tr.xy[1]), 0.0, WEED_MARKER_HEIGHT_M / 2),
                                      scale=(d, d, WEED_MARKER_HEIGHT_M), colour=colour),
                            "text": f"{tr.kind} ({tr.hits} hits)"})
        self._weeds_shown[rid] = len(tracks)
        self._write(f"/{rid}/weeds_detected", "visualization_msgs/MarkerArray", {"markers": markers}, t)

    def _fleet_traffic(self, fleet) -> None:
        """Every message each robot's endpoint sent or received since the last tick, at the time it did."""
        for rid, endpoint in fleet.endpoints.items():
            seen = self._traffic_seen.get(rid, 0)
            for tr in endpoint.traffic_since(seen):
                body = json.loads(tr.wire)
                self._write(f"/{rid}/fleet/{tr.direction}", "agritwin_msgs/FleetMessage",
                            {"header": _header(tr.stamp_s, rid), "type": str(body.get("type", "")),
                             "seq": int(body.get("seq", -1)), "json": tr.wire}, tr.stamp_s)
                self.fleet_messages += 1
            self._traffic_seen[rid] = endpoint.journaled

    def _detected_row(self, t: float, rid: str, offset: float, heading: float) -> None:
        # The row passes through (0, offset) in the robot's frame, pointing `heading` to the left of its x axis.
        pts = [(s * math.cos(heading), offset + s * math.sin(heading), 0.0) for s in DETECTED_ROW_SPAN_M]
        self._write(f"/{rid}/rows_detected", "visualization_msgs/MarkerArray", {"markers": [
            _marker(t, f"{rid}/base_link", "rows_detected", 0, LINE_STRIP, points=pts, scale=(ROW_LINE_WIDTH_M, 0, 0),
                    colour=(1.0, 0.9, 0.0, 1.0))]}, t)

    def _hal_samples(self, rid: str, harness) -> None:
        """The IMU samples and GPS fixes the HAL gave the robot this tick (a list each: every sample since the last
        read), each at its own stamp."""
        for imu in getattr(harness, "last_imu", None) or ():
            if imu.stamp_s <= self._imu_done.get(rid, -math.inf):
                continue
            self._imu_done[rid] = imu.stamp_s
            unknown = [-1.0] + [0.0] * 8  # no orientation estimate (REP 145)
            self._write(f"/{rid}/imu", "sensor_msgs/Imu", {
                "header": _header(imu.stamp_s, f"{rid}/base_link"), "orientation": _quat(0.0),
                "orientation_covariance": unknown, "angular_velocity": _vec(*imu.gyro_radps),
                "angular_velocity_covariance": [0.0] * 9, "linear_acceleration": _vec(*imu.accel_mps2),
                "linear_acceleration_covariance": [0.0] * 9}, imu.stamp_s)
        for fix in getattr(harness, "last_fix", None) or ():
            if fix.stamp_s <= self._fix_done.get(rid, -math.inf):
                continue
            self._fix_done[rid] = fix.stamp_s
            self._write(f"/{rid}/gps/fix", "sensor_msgs/NavSatFix", {
                "header": _header(fix.stamp_s, f"{rid}/gps"),
                "status": {"status": 2 if fix.fix_quality in (4, 5) else (0 if fix.fix_quality > 0 else -1),
                           "service": 1},
                "latitude": fix.lat_deg, "longitude": fix.lon_deg, "altitude": fix.altitude_m or 0.0,
                "position_covariance": [0.0] * 9, "position_covariance_type": 0}, fix.stamp_s)

    def _sprays(self, t: float, rid: str, harness) -> None:
        if harness.spray is None:
            return
        log = harness.spray.sprayer.log
        done = self._sprays_done.get(rid, 0)
        markers = []
        for k, iv in enumerate(log[done:], start=done):
            x0, x1, y0, y1 = iv.footprint_robot
            p = iv.pose_at_start
            c, s_ = math.cos(p.yaw_rad), math.sin(p.yaw_rad)
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            markers.append(_marker(t, "map", "sprays", k, CUBE,
                                   pose=_pose(p.x_m + c * cx - s_ * cy, p.y_m + s_ * cx + c * cy, p.yaw_rad, 0.005),
                                   scale=(abs(x1 - x0), abs(y1 - y0), 0.01),
                                   colour=TANK_COLOURS.get(iv.tank, OTHER_TANK_COLOUR)))
        self._sprays_done[rid] = len(log)
        if markers:
            self._write(f"/{rid}/sprays", "visualization_msgs/MarkerArray", {"markers": markers}, t)

    def close(self) -> None:
        if self._fh.closed:
            return
        self._writer.finish()
        self._fh.close()
