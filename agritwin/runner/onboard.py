"""One robot's on-board side in a simulated run, joined to the world either directly or through its HAL.

Without a `hal:` in the scenario the loop gets the rendered frame and the wheel-odometry pose directly and its
commands go straight to the wheel motors. With one, the on-board side sees the world only through the HAL
devices — camera, IMU, GPS, drive — and steers on the EKF's pose (wheel odometry + gyro + GPS); the world feeds
the simulated devices the true state every physics step. The scenario's `transport` says whether the devices'
bytes go through the real drivers (`wire`) or their values are handed over (`direct`).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Callable, Optional

from agritwin.estimation.ekf import initial_state
from agritwin.estimation.estimator import PoseEstimator
from agritwin.hal.config import HalConfig
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_direct import open_sim_hal
from agritwin.robot.control import Command
from agritwin.robot.loop import OnboardLoop
from agritwin.robot.sprayer import NozzleParams, ScheduleParams, SpotSprayer, SprayController
from agritwin.robot.weed_tracker import TrackerParams, WeedTracker
from agritwin.types import Frame, Pose2D

# Poses kept to place a frame taken up to this many control ticks ago (a camera frame is at most 1/15 s old).
POSE_HISTORY_TICKS = 8
# The estimator starts from the mission's start pose, known to about this much (a robot placed by hand).
START_POSITION_SIGMA_M = 0.05
START_YAW_SIGMA_RAD = math.radians(2.0)
START_GYRO_BIAS_SIGMA_RADPS = math.radians(1.0)


class OnboardHarness:
    def __init__(self, loop: OnboardLoop, robot, start_pose: Pose2D, *, frame_source: Callable[[], Optional[Frame]],
                 clock: Callable[[], float], hal_config: Optional[HalConfig] = None, transport: str = "direct",
                 rng=None, spraying: bool = False, camera=None) -> None:
        self.loop = loop
        self.robot = robot
        self.frame_source = frame_source
        self.hal = None
        self.estimator = None
        self.last_imu = None
        self.last_fix = None
        self._last_distance_m = robot.wheel_odometry().distance_m
        self._last_speed_mps = 0.0
        self._stopped = True
        self._poses: deque[tuple[float, Pose2D]] = deque(maxlen=POSE_HISTORY_TICKS)
        self.spray: Optional[SprayController] = None
        self._drawn = 0
        if spraying:
            sprayer = SpotSprayer(NozzleParams(), ScheduleParams(), dict(robot.tanks.levels_l()))
            self.spray = SprayController(tracker=WeedTracker(camera, TrackerParams()), sprayer=sprayer)
        if hal_config is not None:
            self.hal = open_sim_hal(hal_config, transport=transport, rng=rng, clock=clock,
                                    on_drive_mps=self._drive_wheels, frame_source=frame_source,
                                    max_wheel_speed_mps=robot.params.max_wheel_speed_mps)
            state = initial_state(start_pose.x_m, start_pose.y_m, start_pose.yaw_rad,
                                  position_sigma_m=START_POSITION_SIGMA_M, yaw_sigma_rad=START_YAW_SIGMA_RAD,
                                  bias_sigma_radps=START_GYRO_BIAS_SIGMA_RADPS)
            origin = hal_config.origin_wgs84.origin() if hal_config.origin_wgs84 is not None else None
            self.estimator = PoseEstimator(state, origin=origin)

    def _drive_wheels(self, left_mps: float, right_mps: float) -> None:
        track = self.robot.params.effective_track_m
        self.robot.set_velocity_command((left_mps + right_mps) / 2.0, (right_mps - left_mps) / track)

    def world_step(self, t_s: float, dt_s: float) -> None:
        """World side, every physics step: the simulated devices get the true state."""
        if self.hal is None:
            return
        pose, vel = self.robot.pose(), self.robot.velocity()
        accel = (vel.forward_mps - self._last_speed_mps) / dt_s
        self._last_speed_mps = vel.forward_mps
        self.hal.feed(TruthState(stamp_s=t_s, x_m=pose.x_m, y_m=pose.y_m, yaw_rad=pose.yaw_rad,
                                 speed_mps=vel.forward_mps, yaw_rate_radps=vel.yaw_rate_radps, accel_fwd_mps2=accel))

    def estimated_pose(self) -> Pose2D:
        if self.estimator is None:
            return self.robot.wheel_odometry().pose
        s = self.estimator.state
        return Pose2D(s.x_m, s.y_m, s.yaw_rad)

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

    def _spray_step(self, t_s: float, frame: Optional[Frame], cmd: Command) -> None:
        """Weeds of the frame → tracks → valve commands; the physical tanks give what the sprayer has used."""
        if self.spray is None:
            return
        pose = self.estimated_pose()
        self._poses.append((t_s, pose))
        on_row = cmd.mode in ("row", "exit")
        if frame is not None and on_row:
            self.spray.step(t_s, frame.rgb, self._frame_pose(frame.stamp_s), pose, cmd.speed_mps,
                            frame_stamp_s=frame.stamp_s)
        log = self.spray.sprayer.log
        for interval in log[self._drawn:]:
            self.robot.tanks.draw(interval.tank, interval.litres)
        self._drawn = len(log)

    def control_step(self, t_s: float, dt_s: float) -> Command:
        """On-board side, at the control rate."""
        if self.hal is None:
            frame = self.frame_source()
            cmd = self.loop.step(t_s, frame, self.robot.wheel_odometry().pose)
            self.robot.set_velocity_command(cmd.speed_mps, cmd.yaw_rate_radps)
            self._spray_step(t_s, frame, cmd)
            return cmd
        frame = self.hal.camera.read()
        # Wheel encoders are not on the board protocol yet: the distance driven comes from the simulated wheels.
        distance = self.robot.wheel_odometry().distance_m
        # last_imu / last_fix: what the HAL gave this tick, kept for observers (a recording), never read back here.
        self.last_imu = self.hal.imu.read()
        self.estimator.step(dt_s=dt_s, distance_m=distance - self._last_distance_m, imu=self.last_imu,
                            stationary=self._stopped)
        self._last_distance_m = distance
        if self.hal.gps is not None:
            self.last_fix = self.hal.gps.read()
            self.estimator.gps(self.last_fix)
        cmd = self.loop.step(t_s, frame, self.estimated_pose())
        half = self.robot.params.effective_track_m / 2.0
        self.hal.drive.command(cmd.speed_mps - cmd.yaw_rate_radps * half, cmd.speed_mps + cmd.yaw_rate_radps * half)
        self._stopped = cmd.speed_mps == 0.0 and cmd.yaw_rate_radps == 0.0
        self._spray_step(t_s, frame, cmd)
        return cmd

    def close(self) -> None:
        if self.hal is not None:
            self.hal.close()
