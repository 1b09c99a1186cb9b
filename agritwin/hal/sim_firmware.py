"""`transport: firmware`: a simulated robot's board is the real sketch running in simavr (`FirmwareBoard`).

The world side is `feed(truth)`, as for the Python `SimBoard`: the truth becomes what the chips physically sense
(the same bias and white noise as the Python IMU model, not quantised: the chips' register models quantise),
the wheel encoders' cumulative ticks, and the GPS receiver's NMEA bytes onto the board's Serial1; the harness
then runs the AVR up to the truth's time and the wheel PWM it reads back is handed to the world's `on_drive`.
The robot side is the usual host driver (`ArduinoBoard` and its views) on the harness's pseudo-terminal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from agritwin.types import Frame

from .board import STANDARD_GRAVITY_MPS2, ArduinoBoard, BoardDrive, BoardGps, BoardImu, DriveParams
from .firmware_board import FirmwareBoard, FirmwareParams, SensorInput
from .port import ReconnectingPort
from .samples import TruthState
from .sim_gps import SimGps
from .sim_imu import SimImuParams

ENCODER_TICKS_PER_REV = 1024      # protocol v3: a 256-line encoder read x4
# The harness is stepped once this much world time has gathered (each step is a round trip through two processes
# and a pty, which costs more than the physics step): the board's 100 Hz IMU period, so every IMU sample still sees
# fresh truth; a DRIVE frame waits at most this long before the board reads it (a USB serial link's latency).
FIRMWARE_STEP_S = 0.01


@dataclass(frozen=True)
class EncoderParams:
    """Wheel geometry for the encoder ticks (the simulated agribot's defaults: agritwin.sim.robot.RobotParams)."""

    wheel_radius_m: float = 0.15
    # Skid steering: the wheels turn as if the track were 0.75 m x 1.07 (RobotParams.effective_track_m).
    effective_track_m: float = 0.8025
    ticks_per_rev: int = ENCODER_TICKS_PER_REV


def sensed(truth: TruthState, *, params: SimImuParams, rng: np.random.Generator) -> SensorInput:
    """What the ITG-3200 and ADXL345 physically sense: the true motion (flat field) plus each chip's bias and white
    noise of its datasheet density over its bandwidth, as `sim_imu.imu_counts` draws them."""
    g, a = params.gyro, params.accel
    rate = np.array([0.0, 0.0, math.degrees(truth.yaw_rate_radps)]) + np.asarray(g.bias_dps) + \
        rng.normal(0.0, g.noise_std_dps, 3)
    force = np.array([truth.accel_fwd_mps2, truth.speed_mps * truth.yaw_rate_radps,
                      STANDARD_GRAVITY_MPS2]) / STANDARD_GRAVITY_MPS2
    force = force + np.asarray(a.bias_mg) * 1e-3 + rng.normal(0.0, 1.0, 3) * a.noise_std_g
    return SensorInput(rate_dps=tuple(float(x) for x in rate), specific_force_g=tuple(float(x) for x in force),
                       temperature_c=params.temperature_c)


class FirmwareSimBoard:
    def __init__(self, board: FirmwareBoard, *, imu: SimImuParams, rng: np.random.Generator,
                 gps: Optional[SimGps] = None, encoders: EncoderParams = EncoderParams(),
                 on_drive: Optional[Callable[[int, int], None]] = None, step_s: float = FIRMWARE_STEP_S) -> None:
        self.board = board
        self.imu = imu
        self.rng = rng
        self.gps = gps
        self.encoders = encoders
        self.on_drive = on_drive
        self.step_s = step_s
        self._t_s = 0.0
        self._t_wheels_s = 0.0
        self._wheel_m = [0.0, 0.0]
        self._drive = (0, 0)

    def feed(self, truth: TruthState) -> None:
        dt_s = truth.stamp_s - self._t_wheels_s
        if dt_s <= 0:
            return
        half = self.encoders.effective_track_m / 2.0
        for i, side in enumerate((-1.0, 1.0)):
            self._wheel_m[i] += (truth.speed_mps + side * truth.yaw_rate_radps * half) * dt_s
        self._t_wheels_s = truth.stamp_s
        dt_s = truth.stamp_s - self._t_s
        if dt_s < self.step_s - 1e-9:
            return
        per_m = self.encoders.ticks_per_rev / (2.0 * math.pi * self.encoders.wheel_radius_m)
        if self.gps is not None:
            self.board.send_gps(self.gps.feed(truth))
        pins = self.board.step(dt_s, sensed(truth, params=self.imu, rng=self.rng),
                               left_ticks=round(self._wheel_m[0] * per_m), right_ticks=round(self._wheel_m[1] * per_m))
        self._t_s = truth.stamp_s
        drive = (pins.left_permille, pins.right_permille)
        if drive != self._drive:
            self._drive = drive
            if self.on_drive is not None:
                self.on_drive(*drive)

    def close(self) -> None:
        self.board.close()


def open_firmware_hal(*, imu: SimImuParams, gps: Optional[SimGps], rng: np.random.Generator,
                      clock: Callable[[], float], on_drive: Callable[[int, int], None],
                      max_wheel_speed_mps: float, params: FirmwareParams = FirmwareParams()):
    """(sim_feed, imu, gps, drive, closers) for a robot whose board runs the firmware: the world feeds sim_feed, the
    on-board code holds the host driver's views."""
    board = FirmwareBoard(params)
    sim = FirmwareSimBoard(board, imu=imu, rng=rng, gps=gps, on_drive=on_drive)
    host = ArduinoBoard(ReconnectingPort(board.open_port, name=f"firmware:{board.pty_path}"), clock=clock)
    gps_view = BoardGps(host) if gps is not None else None
    return sim, BoardImu(host), gps_view, BoardDrive(host, DriveParams(max_wheel_speed_mps)), [host, sim]


__all__ = ["EncoderParams", "FirmwareSimBoard", "open_firmware_hal", "sensed"]
