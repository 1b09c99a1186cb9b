"""Simulated backends: the simulated devices write real bytes into an in-memory port read by the real drivers.

The world-facing side is `feed(truth)` (call it every world step with the robot's TruthState); the robot-facing
side is the usual interface (read/command/spray), implemented by the same driver classes that read serial ports.
"""

from __future__ import annotations

import time
from typing import Callable, Optional

import numpy as np

from .board import ArduinoBoard, BoardDrive, BoardGps, BoardImu, BoardSprayer, DriveParams
from agritwin.model.geodesy import GeoOrigin
from .gps_serial import NmeaGps
from .port import ReconnectingPort
from .protocol import (DRIVE_STRUCT, ENCODER_EVERY_IMU, STATUS_GPS_SEEN, STATUS_IMU_OK, STATUS_STRUCT,
                       STATUS_WATCHDOG, FrameDecoder, MsgType, Sequencer, decode_spray, encode_encoder, encode_frame)
from .samples import TruthState
from .sim_encoders import SimEncoderParams, encoder_counts
from .sim_gps import SimGps, SimGpsParams
from .sim_imu import SimImu, SimImuParams

# The simulated UART carries at most one NMEA sentence per GPS_NMEA frame, like the sketch's line buffer.
NMEA_CHUNK_BYTES = 82
STATUS_PERIOD_S = 1.0
WATCHDOG_S = 0.5          # the sketch's WATCHDOG_MS: motors stop without a DRIVE frame for this long
MS_PER_S = 1000.0


class LoopbackPort:
    """Two in-memory byte queues with the pyserial surface the drivers use (read never blocks)."""

    def __init__(self) -> None:
        self.to_host = bytearray()
        self.to_device = bytearray()

    @property
    def in_waiting(self) -> int:
        return len(self.to_host)

    def read(self, size: int) -> bytes:
        data = bytes(self.to_host[:size])
        del self.to_host[:size]
        return data

    def write(self, data: bytes) -> int:
        self.to_device += data
        return len(data)

    def close(self) -> None:
        pass


class SimBoard:
    """The board side in Python, as the sketch: IMU frames, ENCODER frames (after every second IMU frame, when the
    board has encoders), GPS pass-through and 1 Hz STATUS out; DRIVE/SPRAY frames
    applied to the world's hooks `on_drive(left_permille, right_permille)` and `on_spray(valve_mask, open_ms)`;
    the same 500 ms drive watchdog."""

    def __init__(self, *, imu: SimImu, gps: Optional[SimGps] = None, encoders: Optional[SimEncoderParams] = None,
                 on_drive: Optional[Callable[[int, int], None]] = None,
                 on_spray: Optional[Callable[[int, int], None]] = None) -> None:
        self.imu = imu
        self.gps = gps
        self.encoders = encoders
        self.on_drive = on_drive
        self.on_spray = on_spray
        self.line = LoopbackPort()
        self.seq = imu.seq
        self.rx = FrameDecoder()
        self.drive_permille = (0, 0)
        self.watchdog_stopped = True
        self._last_drive_s = 0.0
        self._next_status_s = 0.0

    def feed(self, truth: TruthState) -> None:
        first_tick = self.imu.next_tick
        self.line.to_host += self.imu.feed(truth)
        if self.encoders is not None:
            # The board samples its counters right after the IMU read of every second tick (a feed spans one
            # physics step, so at most one IMU tick: the counts are the truth of this step).
            left, right = encoder_counts(truth, params=self.encoders)
            for tick in range(first_tick, self.imu.next_tick):
                if (tick + 1) % ENCODER_EVERY_IMU == 0:
                    t_us = int(round(tick * (1.0 / self.imu.params.rate_hz) * 1e6))
                    self.line.to_host += encode_frame(MsgType.ENCODER, self.seq.next(), encode_encoder(t_us, left, right))
        if self.gps is not None:
            nmea = self.gps.feed(truth)
            for i in range(0, len(nmea), NMEA_CHUNK_BYTES):
                self.line.to_host += encode_frame(MsgType.GPS_NMEA, self.seq.next(), nmea[i:i + NMEA_CHUNK_BYTES])
        self._apply_commands(truth.stamp_s)
        if truth.stamp_s >= self._next_status_s:
            self._next_status_s += STATUS_PERIOD_S
            flags = STATUS_IMU_OK | (STATUS_GPS_SEEN if self.gps is not None else 0) | \
                (STATUS_WATCHDOG if self.watchdog_stopped else 0)
            payload = STATUS_STRUCT.pack(int(truth.stamp_s * MS_PER_S), flags, self.rx.stats.rejected, *self.drive_permille)
            self.line.to_host += encode_frame(MsgType.STATUS, self.seq.next(), payload)

    def _apply_commands(self, now_s: float) -> None:
        frames = self.rx.feed(bytes(self.line.to_device))
        self.line.to_device.clear()
        for f in frames:
            if f.msg_type == MsgType.DRIVE:
                self._last_drive_s, self.watchdog_stopped = now_s, False
                self._drive(*DRIVE_STRUCT.unpack(f.payload))
            elif f.msg_type == MsgType.SPRAY and self.on_spray is not None:
                self.on_spray(*decode_spray(f.payload))
        if not self.watchdog_stopped and now_s - self._last_drive_s > WATCHDOG_S:
            self.watchdog_stopped = True
            self._drive(0, 0)

    def _drive(self, left: int, right: int) -> None:
        self.drive_permille = (left, right)
        if self.on_drive is not None:
            self.on_drive(left, right)


class SimNmeaGps:
    """A standalone simulated NMEA receiver read by the real NmeaGps driver."""

    def __init__(self, sim: SimGps, *, clock: Callable[[], float]) -> None:
        self.sim = sim
        self.line = LoopbackPort()
        self.driver = NmeaGps(ReconnectingPort(lambda: self.line, name="sim:gps"), clock=clock)

    def feed(self, truth: TruthState) -> None:
        self.line.to_host += self.sim.feed(truth)


def sim_board_views(board: SimBoard, *, clock: Callable[[], float] = time.monotonic,
                    drive: DriveParams = DriveParams()):
    """The host driver on the simulated board's line: (ArduinoBoard, BoardImu, BoardGps, BoardDrive, BoardSprayer);
    `BoardEncoders(host)` reads its ENCODER frames."""
    host = ArduinoBoard(ReconnectingPort(lambda: board.line, name="sim:board"), clock=clock)
    return host, BoardImu(host), BoardGps(host), BoardDrive(host, drive), BoardSprayer(host)


def make_sim_board(*, rng: np.random.Generator, imu: SimImuParams = SimImuParams(),
                   gps: Optional[SimGpsParams] = None, origin: Optional[GeoOrigin] = None,
                   encoders: Optional[SimEncoderParams] = None, **hooks) -> SimBoard:
    seq = Sequencer()
    sim_gps = SimGps(gps, origin=origin, rng=rng.spawn(1)[0]) if gps is not None else None
    return SimBoard(imu=SimImu(imu, rng=rng.spawn(1)[0], sequencer=seq), gps=sim_gps, encoders=encoders, **hooks)
