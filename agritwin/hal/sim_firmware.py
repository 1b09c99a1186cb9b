"""`transport: firmware`: a simulated robot's board is the real sketch running in simavr (`FirmwareBoard`).

The world side is `feed(truth)`, as for the Python `SimBoard`: the truth becomes what the chips physically sense
(the same bias and white noise as the Python IMU model, not quantised: the chips' register models quantise),
the wheel encoders' cumulative ticks (counted from the wheels' true rotation, slip included, as `sim_encoders`
counts them for the other transports), and the GPS receiver's NMEA bytes onto the board's Serial1; the harness
then runs the AVR up to the truth's time and the wheel PWM it reads back is handed to the world's `on_drive`.
The robot side is the usual host driver (`ArduinoBoard` and its views) on the harness's pseudo-terminal.
"""

from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np

from .board import (ArduinoBoard, BoardDrive, BoardEncoders, BoardGps, BoardImu, BoardSprayer,
                    DriveParams)
from .protocol import SPRAY_MAX_MS
from .firmware_board import FirmwareBoard, FirmwareParams, SensorInput
from .port import ReconnectingPort
from .samples import TruthState
from .sim_encoders import SimEncoderParams, encoder_counts
from .sim_gps import SimGps
from .sim_imu import DeviceErrors, SimImuParams, true_rate_dps, true_specific_force_g

# The harness is stepped once this much world time has gathered. 0: at every physics step, in lockstep with the
# world's 240 Hz (4.2 ms): the chips' input is the truth of the step, and a DRIVE frame written at a control tick
# reaches the wheels one physics step later (the order of the world loop; about a USB serial link's latency). At
# 10 ms (every third step, 80 Hz) a quarter of the board's IMU samples read the input of the step before and a
# DRIVE frame waited up to 12.5 ms: cheaper, but a board that answers later than the real one.
FIRMWARE_STEP_S = 0.0


def sensed(truth: TruthState, *, params: SimImuParams, rng: np.random.Generator,
           errors: Optional[DeviceErrors] = None) -> SensorInput:
    """What the ITG-3200 and ADXL345 physically sense: the true motion in three axes (on terrain the body's rates
    and its specific force with gravity, on a flat field yaw rate, forward and centripetal acceleration and 1 g up)
    plus each chip's bias and white noise of its datasheet density over its bandwidth, as `sim_imu.imu_counts`
    draws them (with the device's own sensitivity errors and wandering gyro bias when it has them)."""
    g, a = params.gyro, params.accel
    rate = true_rate_dps(truth)
    force = true_specific_force_g(truth)
    if errors is not None:
        rate = rate * errors.gyro_scale + errors.gyro_drift_dps
        force = force * errors.accel_scale
    rate = rate + np.asarray(g.bias_dps) + rng.normal(0.0, g.noise_std_dps, 3)
    force = force + np.asarray(a.bias_mg) * 1e-3 + rng.normal(0.0, 1.0, 3) * a.noise_std_g
    return SensorInput(rate_dps=tuple(float(x) for x in rate), specific_force_g=tuple(float(x) for x in force),
                       temperature_c=params.temperature_c)


class FirmwareSimBoard:
    def __init__(self, board: FirmwareBoard, *, imu: SimImuParams, rng: np.random.Generator,
                 gps: Optional[SimGps] = None, encoders: SimEncoderParams = SimEncoderParams(),
                 on_drive: Optional[Callable[[int, int], None]] = None,
                 on_spray_s: Optional[Callable[[int, float], None]] = None, step_s: Optional[float] = None) -> None:
        self.board = board
        self.imu = imu
        self.rng = rng
        self.gps = gps
        self.encoders = encoders
        self.on_drive = on_drive
        self.on_spray_s = on_spray_s
        self.step_s = FIRMWARE_STEP_S if step_s is None else step_s
        self._t_s = 0.0
        self.errors = DeviceErrors(imu, rng) if imu.datasheet_errors else None
        self._error_ticks = 0
        self._drive = (0, 0)
        self._valves = 0

    def feed(self, truth: TruthState) -> None:
        dt_s = truth.stamp_s - self._t_s
        if dt_s <= 0.0 or dt_s < self.step_s - 1e-9:
            return
        if self.gps is not None:
            self.board.send_gps(self.gps.feed(truth))
        # The encoders count the wheels' own rotation, as the world rolled them (with the skid-steer slip), not the
        # body's motion: a count made up from speed and yaw rate through the nominal track would be exactly the
        # odometry model the robot dead-reckons with, and the board's odometry better than any real robot's.
        left, right = encoder_counts(truth, params=self.encoders)
        self._step_errors(truth.stamp_s)
        pins = self.board.step(dt_s, sensed(truth, params=self.imu, rng=self.rng, errors=self.errors),
                               left_ticks=left, right_ticks=right)
        self._t_s = truth.stamp_s
        drive = (pins.left_permille, pins.right_permille)
        if drive != self._drive:
            self._drive = drive
            if self.on_drive is not None:
                self.on_drive(*drive)
        if pins.valve_mask != self._valves:
            self._valves_changed(pins.valve_mask)

    def _step_errors(self, t_s: float) -> None:
        # The wandering gyro bias moves once per 100 Hz sample, as in `sim_imu`, however often the harness steps.
        if self.errors is None:
            return
        ticks = math.floor(t_s * self.imu.rate_hz + 1e-9)
        while self._error_ticks < ticks:
            self.errors.step(self.rng)
            self._error_ticks += 1

    def _valves_changed(self, mask: int) -> None:
        # The world's valves follow the board's valve pins: a pin that rises opens its valve until it falls (the
        # longest opening a SPRAY frame can ask for, closed early by the falling pin).
        opened, closed = mask & ~self._valves, self._valves & ~mask
        self._valves = mask
        if self.on_spray_s is None:
            return
        if opened:
            self.on_spray_s(opened, SPRAY_MAX_MS / 1000.0)
        if closed:
            self.on_spray_s(closed, 0.0)

    def close(self) -> None:
        self.board.close()


def open_firmware_hal(*, imu: SimImuParams, gps: Optional[SimGps], rng: np.random.Generator,
                      clock: Callable[[], float], on_drive: Callable[[int, int], None],
                      on_spray_s: Callable[[int, float], None], max_wheel_speed_mps: float,
                      encoders: SimEncoderParams = SimEncoderParams(), params: FirmwareParams = FirmwareParams()):
    """(sim_feed, devices, closers) for a robot whose board runs the firmware: the world feeds sim_feed, the
    on-board code holds the host driver's views (devices: imu, gps, encoders, drive, sprayer)."""
    board = FirmwareBoard(params)
    sim = FirmwareSimBoard(board, imu=imu, rng=rng, gps=gps, encoders=encoders, on_drive=on_drive,
                           on_spray_s=on_spray_s)
    host = ArduinoBoard(ReconnectingPort(board.open_port, name=f"firmware:{board.pty_path}"), clock=clock)
    devices = {"imu": BoardImu(host), "gps": BoardGps(host) if gps is not None else None,
               "encoders": BoardEncoders(host), "drive": BoardDrive(host, DriveParams(max_wheel_speed_mps)),
               "sprayer": BoardSprayer(host)}
    return sim, devices, [host, sim]


__all__ = ["FirmwareSimBoard", "open_firmware_hal", "sensed"]
