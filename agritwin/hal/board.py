"""The host side of the Arduino board protocol: IMU and GPS pass-through in, drive and spray commands out.

One `ArduinoBoard` owns the port; `BoardImu`, `BoardEncoders`, `BoardGps`, `BoardDrive` and `BoardSprayer` are the interface views
the on-board code holds. Any view's read() polls the port once and files what arrived into every view's queue.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, Optional

from .nmea_stream import NmeaStream
from .port import ReconnectingPort
from .protocol import (DRIVE_FULL_SCALE_PERMILLE, DRIVE_STRUCT, IMU_STRUCT, decode_encoder, SPRAY_MAX_MS, STATUS_GPS_SEEN,
                       STATUS_IMU_OK, STATUS_STRUCT, STATUS_WATCHDOG, FrameDecoder, MsgType, Sequencer,
                       encode_frame, encode_spray)
from .samples import BoardStatus, EncoderSample, GpsFix, ImuSample

STANDARD_GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True)
class ImuScale:
    """Raw counts → SI. Defaults: ITG-3200 (14.375 LSB per °/s; temperature 280 LSB/°C, −13200 at 35 °C) and
    ADXL345 in full-resolution mode (3.9 mg per LSB)."""

    gyro_lsb_per_dps: float = 14.375
    accel_g_per_lsb: float = 0.0039
    temp_lsb_per_c: float = 280.0
    temp_offset_lsb: float = -13200.0
    temp_offset_c: float = 35.0


@dataclass(frozen=True)
class DriveParams:
    # Wheel speed at full PWM: commands are scaled by it into ‰ of full PWM.
    max_wheel_speed_mps: float = 1.0


# A queue that the host does not drain in this many samples is dropped from its old end (a stalled consumer must
# not grow memory without bound): 10 s of IMU at 100 Hz.
QUEUE_LIMIT = 1000


def imu_sample(counts, *, board_time_us: int, stamp_s: float, seq: int, scale: ImuScale = ImuScale()) -> ImuSample:
    """Raw counts (gx, gy, gz, ax, ay, az, temp) → an ImuSample in SI units."""
    gx, gy, gz, ax, ay, az, temp = counts
    g = math.radians(1.0) / scale.gyro_lsb_per_dps
    a = scale.accel_g_per_lsb * STANDARD_GRAVITY_MPS2
    return ImuSample(stamp_s=stamp_s, board_time_us=board_time_us, gyro_radps=(gx * g, gy * g, gz * g),
                     accel_mps2=(ax * a, ay * a, az * a),
                     temperature_c=scale.temp_offset_c + (temp - scale.temp_offset_lsb) / scale.temp_lsb_per_c, seq=seq)


class ArduinoBoard:
    def __init__(self, port: ReconnectingPort, *, clock: Callable[[], float], scale: ImuScale = ImuScale()) -> None:
        self.port = port
        self.scale = scale
        self.decoder = FrameDecoder()
        self.nmea = NmeaStream()
        self.status: Optional[BoardStatus] = None
        self.imu_queue: deque[ImuSample] = deque(maxlen=QUEUE_LIMIT)
        self.gps_queue: deque[GpsFix] = deque(maxlen=QUEUE_LIMIT)
        self.encoder_queue: deque[EncoderSample] = deque(maxlen=QUEUE_LIMIT)
        self._clock = clock
        self._tx = Sequencer()
        self._reconnects_seen = 0

    def poll(self) -> None:
        while True:
            data = self.port.read()
            if self.port.reconnects != self._reconnects_seen:
                # A re-plugged board restarted: partial frames and sequence numbers from before mean nothing.
                self._reconnects_seen = self.port.reconnects
                self.decoder.reset()
            now = self._clock()
            for frame in self.decoder.feed(data):
                self._dispatch(frame.msg_type, frame.seq, frame.payload, now)
            # Read again only after a full chunk: a board streaming at 100 Hz must not keep poll() forever.
            if len(data) < self.port.params.read_chunk_bytes:
                return

    def _dispatch(self, msg_type: int, seq: int, payload: bytes, now: float) -> None:
        handler = _HANDLERS.get(msg_type)
        if handler is not None:     # types from a newer board are skipped, not fatal
            handler(self, seq, payload, now)

    def _on_imu(self, seq: int, payload: bytes, now: float) -> None:
        t_us, *counts = IMU_STRUCT.unpack(payload)
        self.imu_queue.append(imu_sample(counts, board_time_us=t_us, stamp_s=now, seq=seq, scale=self.scale))

    def _on_encoder(self, seq: int, payload: bytes, now: float) -> None:
        t_us, left, right = decode_encoder(payload)
        self.encoder_queue.append(EncoderSample(stamp_s=now, board_time_us=t_us, left_ticks=left, right_ticks=right))

    def _on_gps(self, seq: int, payload: bytes, now: float) -> None:
        self.gps_queue.extend(self.nmea.feed(payload, stamp_s=now))

    def _on_status(self, seq: int, payload: bytes, now: float) -> None:
        up, flags, bad, left, right = STATUS_STRUCT.unpack(payload)
        self.status = BoardStatus(stamp_s=now, uptime_ms=up, imu_ok=bool(flags & STATUS_IMU_OK),
                                  gps_seen=bool(flags & STATUS_GPS_SEEN), watchdog_stopped=bool(flags & STATUS_WATCHDOG),
                                  rx_bad_frames=bad, left_permille=left, right_permille=right)

    def send(self, msg_type: MsgType, payload: bytes) -> bool:
        return self.port.write(encode_frame(msg_type, self._tx.next(), payload))

    def close(self) -> None:
        self.port.close()


_HANDLERS = {MsgType.IMU: ArduinoBoard._on_imu, MsgType.GPS_NMEA: ArduinoBoard._on_gps,
             MsgType.STATUS: ArduinoBoard._on_status, MsgType.ENCODER: ArduinoBoard._on_encoder}


class BoardImu:
    def __init__(self, board: ArduinoBoard) -> None:
        self.board = board

    def read(self) -> list[ImuSample]:
        self.board.poll()
        out = list(self.board.imu_queue)
        self.board.imu_queue.clear()
        return out

    def close(self) -> None:
        self.board.close()


class BoardEncoders:
    def __init__(self, board: ArduinoBoard) -> None:
        self.board = board

    def read(self) -> list[EncoderSample]:
        self.board.poll()
        out = list(self.board.encoder_queue)
        self.board.encoder_queue.clear()
        return out

    def close(self) -> None:
        self.board.close()


class BoardGps:
    def __init__(self, board: ArduinoBoard) -> None:
        self.board = board

    @property
    def stats(self):
        return self.board.nmea.stats

    def read(self) -> list[GpsFix]:
        self.board.poll()
        out = list(self.board.gps_queue)
        self.board.gps_queue.clear()
        return out

    def close(self) -> None:
        self.board.close()


def _permille(speed_mps: float, max_mps: float) -> int:
    value = round(speed_mps / max_mps * DRIVE_FULL_SCALE_PERMILLE)
    return max(-DRIVE_FULL_SCALE_PERMILLE, min(DRIVE_FULL_SCALE_PERMILLE, value))


class BoardDrive:
    def __init__(self, board: ArduinoBoard, params: DriveParams = DriveParams()) -> None:
        self.board = board
        self.params = params

    def command(self, left_mps: float, right_mps: float) -> None:
        m = self.params.max_wheel_speed_mps
        self.board.send(MsgType.DRIVE, DRIVE_STRUCT.pack(_permille(left_mps, m), _permille(right_mps, m)))

    def close(self) -> None:
        self.board.close()


class BoardSprayer:
    def __init__(self, board: ArduinoBoard) -> None:
        self.board = board

    def spray(self, valve_mask: int, *, duration_s: float) -> None:
        """Open the valves of valve_mask (up to 32) for duration_s (clipped to the frame's 0..65.535 s); valves
        not in the mask keep their state. A mask beyond 32 bits raises ProtocolError (never truncated: a cut
        mask would open other valves than asked)."""
        ms = max(0, min(SPRAY_MAX_MS, round(duration_s * 1000.0)))
        self.board.send(MsgType.SPRAY, encode_spray(valve_mask, ms))

    def close(self) -> None:
        self.board.close()
