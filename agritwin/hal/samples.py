"""Typed samples the HAL hands to the on-board code, and the truth the simulated devices are fed. Units in names."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional


@dataclass(frozen=True)
class ImuSample:
    """One IMU reading in the board's body frame (x forward, y left, z up), already scaled to SI units.

    stamp_s is the host clock when the frame was parsed; board_time_us the board's own clock (wraps at 2^32 µs).
    """

    stamp_s: float
    board_time_us: int
    gyro_radps: tuple[float, float, float]
    accel_mps2: tuple[float, float, float]
    temperature_c: float
    seq: int


@dataclass(frozen=True)
class GpsFix:
    """One position fix assembled from an NMEA epoch (GGA, plus RMC/VTG for speed, course and date when known)."""

    stamp_s: float
    utc_time_s: float            # seconds since 00:00 UTC of the fix
    lat_deg: float
    lon_deg: float
    altitude_m: Optional[float]  # above mean sea level
    fix_quality: int             # GGA: 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float, 6 dead reckoning …
    satellites: Optional[int]
    hdop: Optional[float]
    speed_mps: Optional[float] = None
    course_deg: Optional[float] = None
    utc_date: Optional[str] = None  # YYYY-MM-DD from RMC
    talker: str = "GP"


@dataclass(frozen=True)
class EncoderSample:
    """Both wheel encoders' cumulative counts (int32, wrapping; forward positive) at one board tick.

    stamp_s is the host clock when the frame was parsed; board_time_us the board's own clock (wraps at 2^32 µs).
    """

    stamp_s: float
    board_time_us: int
    left_ticks: int
    right_ticks: int


@dataclass(frozen=True)
class BoardStatus:
    """The board's 1 Hz STATUS message (docs/arduino-protocol.md)."""

    stamp_s: float
    uptime_ms: int
    imu_ok: bool
    gps_seen: bool
    watchdog_stopped: bool
    rx_bad_frames: int
    left_permille: int
    right_permille: int


@dataclass(frozen=True)
class TruthState:
    """What the world knows about a robot at one instant; the simulated sensors corrupt and encode it.

    On a flat field roll and pitch are zero, so the IMU sees gravity on +z. accel_fwd_mps2 is the rate of change
    of speed_mps along the heading; the lateral (centripetal) acceleration follows from speed × yaw rate. On
    terrain the world also gives the body's attitude, its angular rate and its specific force in the body frame
    (x forward, y left, z up; gravity included, +9.81 on z when level and still): then the IMU measures those.
    """

    stamp_s: float
    x_m: float                   # local ENU east
    y_m: float                   # local ENU north
    yaw_rad: float               # counter-clockwise from east
    speed_mps: float = 0.0
    yaw_rate_radps: float = 0.0
    accel_fwd_mps2: float = 0.0
    up_m: float = 0.0
    # Distance each side's wheels have rolled since the start (forward positive): what their encoders count.
    left_wheel_m: float = 0.0
    right_wheel_m: float = 0.0
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    body_rate_radps: Optional[tuple[float, float, float]] = None
    specific_force_mps2: Optional[tuple[float, float, float]] = None
