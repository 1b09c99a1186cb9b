"""Roll and pitch through the board: a tilted, rolling body's three-axis rates and specific force (gravity
included) reach the ITG-3200 and ADXL345 models of the firmware harness, and the on-board attitude filter follows
them through the real sketch as it does through the direct backend."""

import math

import numpy as np
import pytest

from agritwin.hal.firmware_board import FirmwareBoard
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_direct import DirectImu
from agritwin.hal.sim_firmware import open_firmware_hal
from agritwin.hal.sim_imu import Adxl345Params, Itg3200Params, SimImuParams
from agritwin.robot.attitude import AttitudeEstimator

PHYSICS_DT_S = 1.0 / 240.0
DURATION_S = 2.0                            # the board boots in 0.5 s, then 3/4 of a roll period
PITCH_RAD = math.radians(-6.0)              # standing nose-down on a slope
ROLL_AMPLITUDE_RAD = math.radians(8.0)      # rocking side to side over ridges, 0.5 Hz
ROLL_RATE_HZ = 0.5
GRAVITY_MPS2 = 9.80665
# Biases off: the filter's bias estimate is not what this checks; the white noise and quantisation stay.
IMU = SimImuParams(gyro=Itg3200Params(bias_dps=(0.0, 0.0, 0.0)), accel=Adxl345Params(bias_mg=(0.0, 0.0, 0.0)))


def truth_at(t_s: float) -> TruthState:
    """A body standing still in yaw and position, pitched and rocking in roll: body rate (roll rate, 0, 0) (ZYX
    Euler with constant pitch and yaw) and specific force g·(−sin θ, sin φ cos θ, cos φ cos θ)."""
    w = 2.0 * math.pi * ROLL_RATE_HZ
    roll = ROLL_AMPLITUDE_RAD * math.sin(w * t_s)
    roll_rate = ROLL_AMPLITUDE_RAD * w * math.cos(w * t_s)
    force = (-GRAVITY_MPS2 * math.sin(PITCH_RAD), GRAVITY_MPS2 * math.sin(roll) * math.cos(PITCH_RAD),
             GRAVITY_MPS2 * math.cos(roll) * math.cos(PITCH_RAD))
    return TruthState(stamp_s=t_s, x_m=0.0, y_m=0.0, yaw_rad=0.0, roll_rad=roll, pitch_rad=PITCH_RAD,
                      body_rate_radps=(roll_rate, 0.0, 0.0), specific_force_mps2=force)


@pytest.fixture(scope="module")
def tracked(firmware_built):
    """(truth, firmware-path estimate, direct-path estimate) of (roll, pitch) at every 10th physics step."""
    t = [0.0]
    sim, devices, closers = open_firmware_hal(
        imu=IMU, gps=None, rng=np.random.default_rng(3), clock=lambda: t[0], on_drive=lambda left, right: None,
        on_spray_s=lambda mask, duration_s: None, max_wheel_speed_mps=1.0)
    assert isinstance(sim.board, FirmwareBoard)
    direct = DirectImu(IMU, rng=np.random.default_rng(4))
    through_board, through_direct = AttitudeEstimator(), AttitudeEstimator()
    rows = []
    try:
        for step in range(1, round(DURATION_S / PHYSICS_DT_S) + 1):
            t[0] = step * PHYSICS_DT_S
            truth = truth_at(t[0])
            sim.feed(truth)
            direct.feed(truth)
            a = through_board.update(devices["imu"].read())
            b = through_direct.update(direct.read())
            if step % 10 == 0 and t[0] > 0.5:          # after the board's boot and the sensors' set-up
                rows.append(((truth.roll_rad, truth.pitch_rad), (a.roll_rad, a.pitch_rad), (b.roll_rad, b.pitch_rad)))
    finally:
        for c in closers:
            c.close()
    return np.array(rows)


def test_roll_and_pitch_through_the_board_follow_the_truth_as_the_direct_backend(tracked):
    truth, board, direct = tracked[:, 0], tracked[:, 1], tracked[:, 2]
    assert len(tracked) >= 30
    assert np.ptp(truth[:, 0]) > math.radians(15.0)                 # the roll did swing
    assert np.max(np.abs(board - truth)) < math.radians(1.0)
    assert np.max(np.abs(board - direct)) < math.radians(0.5)
