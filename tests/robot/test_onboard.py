"""The on-board robot against a HAL of plain Python devices (no simulation): encoders → odometry, one mixing to
wheel speeds, sprays out through hal.sprayer at their open time, one FramePerception per frame."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from agritwin.camera_model import CameraModel
from agritwin.hal.interfaces import ManualClock
from agritwin.hal.protocol import wrap_int32
from agritwin.hal.samples import EncoderSample
from agritwin.robot import frame_perception
from agritwin.robot.mission import Mission, RowLeg
from agritwin.robot.odometry import DriveGeometry, WheelOdometer, wheel_speeds
from agritwin.robot.onboard import OnboardParams, OnboardRobot
from agritwin.robot.sprayer import SprayCommand
from agritwin.types import Frame, Pose2D

GEOMETRY = DriveGeometry(wheel_radius_m=0.15, effective_track_m=0.8, max_wheel_speed_mps=1.0)


def test_odometer_integrates_counts_across_the_int32_wrap():
    per_tick = GEOMETRY.metres_per_tick
    odo = WheelOdometer(GEOMETRY, Pose2D(0.0, 0.0, 0.0))
    start = 2 ** 31 - 100   # the counters wrap half-way through
    samples = [EncoderSample(k * 0.02, 0, wrap_int32(start + 10 * k), wrap_int32(start + 10 * k)) for k in range(21)]
    assert odo.update(samples) == pytest.approx(200 * per_tick)
    assert odo.pose.x_m == pytest.approx(200 * per_tick) and odo.pose.y_m == pytest.approx(0.0)
    # Right side only: a left turn by the differential over the effective track.
    odo.update([EncoderSample(1.0, 0, wrap_int32(start + 200), wrap_int32(start + 300))])
    assert odo.pose.yaw_rad == pytest.approx(100 * per_tick / 0.8)


def test_mixing_keeps_curvature_when_a_wheel_would_exceed_its_limit():
    assert wheel_speeds(0.5, 0.5, geometry=GEOMETRY) == pytest.approx((0.3, 0.7))
    left, right = wheel_speeds(1.0, 1.0, geometry=GEOMETRY)
    assert right == pytest.approx(1.0) and left / right == pytest.approx(0.6 / 1.4)


class _Camera:
    def __init__(self, clock):
        self.clock, self.n = clock, 0
        rgb = np.zeros((120, 160, 3), np.uint8)
        rgb[:, 70:90, 1] = 200          # one green stripe down the middle
        self.rgb = rgb

    def read(self):
        return Frame(rgb=self.rgb, stamp_s=self.clock.now_s())

    def close(self):
        pass


def _hal(clock, drives, sprays, ticks):
    class Encoders:
        def read(self):
            out = [EncoderSample(clock.now_s(), 0, ticks[0], ticks[1])]
            return out

        def close(self):
            pass

    return SimpleNamespace(camera=_Camera(clock), encoders=Encoders(), imu=None, gps=None,
                           drive=SimpleNamespace(command=lambda l, r: drives.append((l, r))),
                           sprayer=SimpleNamespace(spray=lambda m, *, duration_s: sprays.append((clock.now_s(), m, duration_s))),
                           close=lambda: None)


def test_onboard_robot_drives_sprays_and_perceives_once_per_frame(monkeypatch):
    calls = []
    real = frame_perception.detect_rows
    monkeypatch.setattr(frame_perception, "detect_rows", lambda rgb: calls.append(1) or real(rgb))
    clock, drives, sprays, ticks = ManualClock(0.0), [], [], [0, 0]
    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    mission = Mission("r1", (RowLeg(0, line),), speed_mps=0.5, headland_width_m=3.0)
    params = OnboardParams(camera=CameraModel(width_px=160, height_px=120), drive=GEOMETRY,
                           start_pose=Pose2D(0.0, 0.0, 0.0), spraying=True,
                           tank_levels_l=(("broad", 1.0), ("narrow", 1.0)))
    robot = OnboardRobot(_hal(clock, drives, sprays, ticks), clock, mission, params=params)
    per_tick = GEOMETRY.metres_per_tick
    for k in range(5):
        clock.set(k * 0.1)
        ticks[0] = ticks[1] = int(0.05 * k / per_tick)
        cmd = robot.step(0.1)
        assert drives[-1] == pytest.approx(wheel_speeds(cmd.speed_mps, cmd.yaw_rate_radps, geometry=GEOMETRY))
    assert len(calls) == 5          # one detect_rows per frame, loop and sprayer together
    assert robot.estimated_pose().x_m == pytest.approx(int(0.2 / per_tick) * per_tick)
    # A valve command waits for its open time, then goes out through hal.sprayer for what is left of it.
    robot._pending = [SprayCommand(valve=3, section=1, tank="narrow", open_s=0.45, close_s=0.6)]
    clock.set(0.44)
    robot.service_sprayer()
    assert sprays == []
    clock.set(0.46)
    robot.service_sprayer()
    assert sprays == [(0.46, 1 << 3, pytest.approx(0.14))] and robot._pending == []


def test_a_hal_without_encoders_or_drive_is_one_device_error():
    from agritwin.errors import DeviceError

    clock = ManualClock(0.0)
    hal = _hal(clock, [], [], [0, 0])
    hal.encoders = None
    mission = Mission("r1", (RowLeg(0, np.array([[0.0, 0.0], [5.0, 0.0]])),), speed_mps=0.5, headland_width_m=3.0)
    params = OnboardParams(camera=CameraModel(), drive=GEOMETRY, start_pose=Pose2D(0.0, 0.0, 0.0))
    with pytest.raises(DeviceError, match="robot r1: the HAL has no encoders"):
        OnboardRobot(hal, clock, mission, params=params)


def test_the_camera_is_read_only_on_ticks_that_use_a_frame():
    """A dispatched robot waits for its first row: no frame read (a simulated camera renders nothing); once
    released it reads one frame a tick, shared by the loop and the sprayer."""
    clock, drives, sprays, ticks = ManualClock(0.0), [], [], [0, 0]
    hal = _hal(clock, drives, sprays, ticks)
    reads = []
    real_read = hal.camera.read
    hal.camera.read = lambda: reads.append(clock.now_s()) or real_read()
    line = np.array([[0.0, 0.0], [10.0, 0.0]])
    mission = Mission("r1", (RowLeg(0, line),), speed_mps=0.5, headland_width_m=3.0)
    params = OnboardParams(camera=CameraModel(width_px=160, height_px=120), drive=GEOMETRY,
                           start_pose=Pose2D(0.0, 0.0, 0.0), spraying=True, dispatched=True,
                           tank_levels_l=(("broad", 1.0), ("narrow", 1.0)))
    robot = OnboardRobot(hal, clock, mission, params=params)
    for k in range(3):
        clock.set(k * 0.1)
        assert robot.step(0.1).mode == "wait"
    assert reads == []
    robot.loop.release(mission.legs[0])
    for k in range(3, 6):
        clock.set(k * 0.1)
        assert robot.step(0.1).mode == "row"
    assert reads == pytest.approx([0.3, 0.4, 0.5])
