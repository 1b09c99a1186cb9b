"""One on-board robot: a HAL, a clock and a mission (plus its own configuration), nothing else.

Every control tick it reads the camera, the wheel encoders, the IMU and the GPS through the HAL, estimates its
pose (EKF on encoders + gyro + GPS when it has an IMU; encoder dead reckoning when it has none), runs the
mission loop, mixes the command once into wheel speeds for `hal.drive`, and schedules sprays. Valve commands go
out through `hal.sprayer` when they are due: `service_sprayer()` is the robot's spray timer, called as often as
the host can (a real robot runs it on its own timer; the simulation calls it every physics step).

The same object runs in the twin and on hardware: the simulation connects only as HAL backends.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Optional

from agritwin.camera_model import CameraModel
from agritwin.errors import DeviceError
from agritwin.estimation.ekf import initial_state
from agritwin.estimation.estimator import PoseEstimator, mean_yaw_rate
from agritwin.model.geodesy import GeoOrigin
from agritwin.hal.interfaces import Clock
from agritwin.robot.attitude import AttitudeEstimator, AttitudeParams
from agritwin.robot.control import Command, ControlParams
from agritwin.robot.frame_perception import FramePerception
from agritwin.robot.loop import VISION_MODES, OnboardLoop
from agritwin.robot.mission import Mission
from agritwin.robot.odometry import DriveGeometry, WheelOdometer, wheel_speeds
from agritwin.robot.sprayer import NozzleParams, ScheduleParams, SprayCommand, SpotSprayer, SprayController
from agritwin.robot.weed_tracker import TrackerParams, WeedTracker
from agritwin.types import Frame, Pose2D

# Poses kept to place a frame taken up to this many control ticks ago (a camera frame is at most 1/15 s old).
POSE_HISTORY_TICKS = 8
# The estimator starts from the mission's start pose, known to about this much (a robot placed by hand).
START_POSITION_SIGMA_M = 0.05
START_YAW_SIGMA_RAD = math.radians(2.0)
START_GYRO_BIAS_SIGMA_RADPS = math.radians(1.0)
# Loop modes in which the robot is over its row and sprays.
SPRAY_MODES = ("row", "exit")
# Modes in which a tick usually reads the camera: the loop's and the sprayer's. A runner rendering frames ahead of
# the tick does so only for robots in these modes (a turn's last tick, which enters row, reads one too: that frame
# is rendered when it is read).
FRAME_MODES = tuple(dict.fromkeys(VISION_MODES + SPRAY_MODES))


@dataclass(frozen=True)
class OnboardParams:
    """The robot's own configuration: what a real robot reads from its config file at start-up."""

    camera: CameraModel
    drive: DriveGeometry
    start_pose: Pose2D
    control: ControlParams = field(default_factory=ControlParams)
    origin: Optional[GeoOrigin] = None           # the field's WGS84 origin (needed with a GPS)
    spraying: bool = False
    tank_levels_l: tuple[tuple[str, float], ...] = ()
    nozzle: NozzleParams = field(default_factory=NozzleParams)
    dispatched: bool = False                     # rows released one at a time by the central unit
    turn_zone_m: Optional[float] = None
    attitude: AttitudeParams = field(default_factory=AttitudeParams)   # the IMU's calibration and filter


class OnboardRobot:
    def __init__(self, hal, clock: Clock, mission: Mission, *, params: OnboardParams) -> None:
        missing = [k for k in ("camera", "encoders", "drive") if getattr(hal, k) is None]
        if missing:
            raise DeviceError(f"robot {mission.robot_id}: the HAL has no {', '.join(missing)}")
        self.hal = hal
        self.clock = clock
        self.mission = mission
        self.params = params
        p = params
        self.loop = OnboardLoop(mission, p.camera, p.start_pose, params=p.control, guidance_fn=self._guidance,
                                dispatched=p.dispatched, turn_zone_m=p.turn_zone_m)
        self.odometer = WheelOdometer(p.drive, p.start_pose)
        self.estimator: Optional[PoseEstimator] = None
        if hal.imu is not None:
            state = initial_state(p.start_pose.x_m, p.start_pose.y_m, p.start_pose.yaw_rad,
                                  position_sigma_m=START_POSITION_SIGMA_M, yaw_sigma_rad=START_YAW_SIGMA_RAD,
                                  bias_sigma_radps=START_GYRO_BIAS_SIGMA_RADPS)
            self.estimator = PoseEstimator(state, origin=p.origin)
        # Roll and pitch from the IMU, for the attitude-aided ground projection (ControlParams).
        self.attitude: Optional[AttitudeEstimator] = None
        if hal.imu is not None and p.control.attitude_aided_projection:
            self.attitude = AttitudeEstimator(p.attitude)
        self._last_speed_mps = 0.0
        if hal.gps is not None and (self.estimator is None or p.origin is None):
            raise DeviceError(f"robot {mission.robot_id}: a GPS needs an IMU and the field's WGS84 origin")
        self.spray: Optional[SprayController] = None
        if p.spraying:
            if hal.sprayer is None:
                raise DeviceError(f"robot {mission.robot_id}: spraying without a sprayer in the HAL")
            sprayer = SpotSprayer(p.nozzle, ScheduleParams(), dict(p.tank_levels_l))
            self.spray = SprayController(tracker=WeedTracker(p.camera, TrackerParams()), sprayer=sprayer)
        self._pending: list[SprayCommand] = []
        self._stopped = True
        self._poses: deque[tuple[float, Pose2D]] = deque(maxlen=POSE_HISTORY_TICKS)
        # The newest frame's perception, made once and shared by the loop, the sprayer and the mirror feed.
        self.perception: Optional[FramePerception] = None
        self.last_imu = None
        self.last_fix = None

    def estimated_pose(self) -> Pose2D:
        if self.estimator is None:
            return self.odometer.pose
        s = self.estimator.state
        return Pose2D(s.x_m, s.y_m, s.yaw_rad)

    def step(self, dt_s: float) -> Command:
        """One control tick: sensors → pose → mission loop → wheel speeds, and the sprays it schedules."""
        t_s = self.clock.now_s()
        hal = self.hal
        # The camera is read only if this tick looks at a frame (the loop in row/lost, the sprayer in row/exit):
        # a robot that waits, turns, parks or is done reads none, and a simulated camera renders none.
        frame = _ReadOnce(hal.camera.read)
        distance_m = self.odometer.update(hal.encoders.read())
        if self.estimator is not None:
            # last_imu / last_fix: what the HAL gave this tick, kept for observers (a recording), never read back.
            self.last_imu = hal.imu.read()
            self.estimator.step(dt_s=dt_s, distance_m=distance_m, imu=self.last_imu, stationary=self._stopped)
            if self.attitude is not None:
                speed = distance_m / dt_s if dt_s > 0 else 0.0
                accel = (speed - self._last_speed_mps) / dt_s if dt_s > 0 else 0.0
                self._last_speed_mps = speed
                rate = mean_yaw_rate(self.last_imu) or 0.0
                self.attitude.update(self.last_imu, forward_accel_mps2=accel, centripetal_mps2=speed * rate,
                                     stationary=self._stopped)
            if hal.gps is not None:
                self.last_fix = hal.gps.read()
                self.estimator.gps(self.last_fix)
        cmd = self.loop.step(t_s, frame, self.estimated_pose())
        left, right = wheel_speeds(cmd.speed_mps, cmd.yaw_rate_radps, geometry=self.params.drive)
        hal.drive.command(left, right)
        self._stopped = cmd.speed_mps == 0.0 and cmd.yaw_rate_radps == 0.0
        self._spray_step(t_s, frame, cmd)
        return cmd

    def perceive(self, frame: Frame) -> FramePerception:
        """The frame's perception, made on first use."""
        if self.perception is None or self.perception.stamp_s != frame.stamp_s:
            attitude = None if self.attitude is None else self.attitude.relative_at(frame.stamp_s)
            self.perception = FramePerception(frame, self.params.camera, attitude_rad=attitude)
        return self.perception

    def _guidance(self, frame: Frame, camera, *, prior=None):
        return self.perceive(frame).guidance(prior=prior)

    def stop(self) -> None:
        """Wheels to zero (a robot that has broken down, or is told to stand)."""
        self.hal.drive.command(0.0, 0.0)
        self._stopped = True

    # --- spraying ---------------------------------------------------------------------------------------------

    def _spray_step(self, t_s: float, read: "_ReadOnce", cmd: Command) -> None:
        """Weeds of the frame → tracks → valve commands, held until due."""
        if self.spray is None:
            return
        pose = self.estimated_pose()
        self._poses.append((t_s, pose))
        frame = read() if cmd.mode in SPRAY_MODES else None
        if frame is not None:
            due = self.spray.step(t_s, frame.rgb, self._frame_pose(frame.stamp_s), pose, cmd.speed_mps,
                                  frame_stamp_s=frame.stamp_s, perception=self.perceive(frame))
            self._pending.extend(due)
            self._pending.sort(key=lambda c: c.open_s)
        self.service_sprayer()

    def service_sprayer(self) -> None:
        """The spray timer: every valve command whose open time has come goes out through hal.sprayer now, for
        what is left of its interval."""
        if not self._pending:
            return
        now = self.clock.now_s()
        while self._pending and self._pending[0].open_s <= now:
            c = self._pending.pop(0)
            if c.close_s > now:
                self.hal.sprayer.spray(c.valve_mask, duration_s=c.close_s - now)

    def _frame_pose(self, stamp_s: float) -> Pose2D:
        """The (estimated) pose at the frame's time, interpolated between the control ticks around it: the camera
        (15 fps) and the loop (10 Hz) do not tick together, and the tick before a frame can be 1/15 s older (3 cm
        at 0.5 m/s, which would place every weed of that frame 3 cm behind)."""
        if not self._poses:
            return self.estimated_pose()
        before = after = None
        for t, pose in self._poses:
            if t <= stamp_s + 1e-9:
                before = (t, pose)
            elif after is None:
                after = (t, pose)
        if before is None:
            return self._poses[0][1]
        if after is None or after[0] - before[0] <= 0:
            return before[1]
        (t0, p0), (t1, p1) = before, after
        f = (stamp_s - t0) / (t1 - t0)
        dyaw = math.atan2(math.sin(p1.yaw_rad - p0.yaw_rad), math.cos(p1.yaw_rad - p0.yaw_rad))
        return Pose2D(p0.x_m + f * (p1.x_m - p0.x_m), p0.y_m + f * (p1.y_m - p0.y_m), p0.yaw_rad + f * dyaw)

    def close(self) -> None:
        self.hal.close()


class _ReadOnce:
    """A tick's camera read, made on first call and shared by whoever asks for the frame during that tick."""

    def __init__(self, read: Callable[[], Optional[Frame]]) -> None:
        self._read = read
        self._done = False
        self._frame: Optional[Frame] = None

    def __call__(self) -> Optional[Frame]:
        if not self._done:
            self._frame, self._done = self._read(), True
        return self._frame
