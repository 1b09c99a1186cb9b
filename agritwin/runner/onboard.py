"""One robot in a simulated run: the world side of its HAL, joined to an on-board `OnboardRobot`.

The on-board robot (agritwin.robot.onboard) sees the world only through its HAL devices — camera, wheel encoders,
IMU and GPS when the scenario has them, drive and sprayer — and never holds a simulation object. This harness is
the world's half: every physics step it feeds the simulated devices the robot's true state (pose, speed, the
distance each side's wheels rolled), drives the wheel motors with the wheel speeds the drive device received and
draws from the tanks what the valves the sprayer device opened have sprayed. The scenario's `transport` says
whether the devices' bytes go through the real drivers (`wire`) or their values are handed over (`direct`).
"""

from __future__ import annotations

from typing import Callable, Optional

from agritwin.hal.config import HalConfig
from agritwin.hal.interfaces import ManualClock
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_direct import open_sim_hal
from agritwin.hal.board import STANDARD_GRAVITY_MPS2
from agritwin.robot.attitude import AttitudeParams
from agritwin.robot.control import Command, ControlParams
from agritwin.robot.mission import Mission
from agritwin.robot.odometry import DriveGeometry
from agritwin.robot.onboard import OnboardParams, OnboardRobot
from agritwin.robot.sprayer import NozzleParams
from agritwin.sim.spray_valves import SprayValves, ValveParams
from agritwin.types import Frame, Pose2D


def drive_geometry(robot) -> DriveGeometry:
    """The simulated robot's drive as its on-board config states it (nominal wheel radius, fitted track)."""
    p = robot.params
    return DriveGeometry(wheel_radius_m=p.wheel_radius_m, effective_track_m=p.effective_track_m,
                         max_wheel_speed_mps=p.max_wheel_speed_mps)


def imu_calibration(spec) -> AttitudeParams:
    """The on-board attitude filter with the simulated IMU's zero-g offsets as its bench calibration would find
    them (the configured ones; the drawn ±6 % sensitivity errors stay uncalibrated)."""
    if spec is None:
        return AttitudeParams()
    return AttitudeParams(accel_offset_mps2=tuple(b * 1e-3 * STANDARD_GRAVITY_MPS2 for b in spec.accel_bias_mg))


class OnboardHarness:
    def __init__(self, robot, mission: Mission, start_pose: Pose2D, *, frame_source: Callable[[], Optional[Frame]],
                 clock: ManualClock, camera, hal_config: Optional[HalConfig] = None, transport: str = "direct",
                 rng=None, spraying: bool = False, control: ControlParams = ControlParams(),
                 dispatched: bool = False, turn_zone_m: Optional[float] = None) -> None:
        self.robot = robot
        self.clock = clock
        self._last_speed_mps = 0.0
        self._last_t_s = clock.now_s()
        nozzle = NozzleParams()
        self.valves = SprayValves(ValveParams(flow_lpm=nozzle.flow_lpm, open_latency_s=nozzle.open_latency_s,
                                              close_latency_s=nozzle.close_latency_s, tanks=nozzle.tanks), robot.tanks)
        config = hal_config if hal_config is not None else HalConfig()
        self.hal = open_sim_hal(config, transport=transport, rng=rng, clock=clock.now_s,
                                on_drive_mps=robot.set_wheel_speeds,
                                on_spray_s=lambda mask, duration_s: self.valves.command(clock.now_s(), mask, duration_s),
                                frame_source=frame_source, max_wheel_speed_mps=robot.params.max_wheel_speed_mps,
                                wheel_radius_m=robot.params.wheel_radius_m)
        origin = config.origin_wgs84.origin() if config.origin_wgs84 is not None else None
        params = OnboardParams(camera=camera, drive=drive_geometry(robot), start_pose=start_pose, control=control,
                               origin=origin, spraying=spraying, tank_levels_l=tuple(robot.tanks.levels_l().items()),
                               nozzle=nozzle, dispatched=dispatched, turn_zone_m=turn_zone_m,
                               attitude=imu_calibration(config.spec("imu")))
        self.onboard = OnboardRobot(self.hal, clock, mission, params=params)

    @property
    def loop(self):
        return self.onboard.loop

    @property
    def spray(self):
        return self.onboard.spray

    @property
    def last_imu(self):
        return self.onboard.last_imu

    @property
    def last_fix(self):
        return self.onboard.last_fix

    def world_step(self, t_s: float, dt_s: float) -> None:
        """World side, every physics step: the valves spray, the simulated devices get the true state, and the
        robot's spray timer runs."""
        self.valves.step(self._last_t_s, t_s)
        self._last_t_s = t_s
        pose = self.robot.pose()
        vel, wheels = self.robot.velocity(yaw_rad=pose.yaw_rad), self.robot.wheel_odometry()
        accel = (vel.forward_mps - self._last_speed_mps) / dt_s
        self._last_speed_mps = vel.forward_mps
        self.onboard.service_sprayer()
        motion = self.robot.motion  # on terrain: what the body's IMU feels in 3-D (agritwin.sim.imu_truth)
        tilt = {} if motion is None else {
            "roll_rad": motion.roll_rad, "pitch_rad": motion.pitch_rad, "body_rate_radps": motion.body_rate_radps,
            "specific_force_mps2": motion.specific_force_mps2}
        self.hal.feed(TruthState(stamp_s=t_s, x_m=pose.x_m, y_m=pose.y_m, yaw_rad=pose.yaw_rad,
                                 speed_mps=vel.forward_mps, yaw_rate_radps=vel.yaw_rate_radps, accel_fwd_mps2=accel,
                                 left_wheel_m=wheels.left_distance_m, right_wheel_m=wheels.right_distance_m, **tilt))

    def estimated_pose(self) -> Pose2D:
        return self.onboard.estimated_pose()

    def control_step(self, t_s: float, dt_s: float) -> Command:
        """On-board side, at the control rate."""
        return self.onboard.step(dt_s)

    def close(self) -> None:
        self.onboard.close()
