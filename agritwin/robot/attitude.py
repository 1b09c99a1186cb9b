"""Roll and pitch on board: a complementary filter of the gyro (fast) and the accelerometer's gravity (slow),
with the gyro biases estimated from the difference (Mahony's explicit complementary filter, in Euler angles).

The accelerometer measures gravity plus the body's own acceleration; the robot knows its forward acceleration
and its centripetal acceleration from its wheel speed and yaw rate, and removes them before taking the tilt. The
accelerometer is trusted less when the measured specific force is far from 1 g (a bump, a jolt). Pure Python over
`ImuSample`s; nothing here knows of the simulation.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Iterable, Optional

from agritwin.hal.samples import ImuSample

STANDARD_GRAVITY_MPS2 = 9.80665
BOARD_CLOCK_MODULO_US = 2 ** 32


@dataclass(frozen=True)
class AttitudeParams:
    """time_constant_s: below it the gyro is trusted, above it the accelerometer. bias_time_constant_s: how slowly
    the gyro bias estimate follows the residual. accel_offset_mps2: the accelerometer's calibrated zero-g offsets
    (from the device's calibration; subtracted). jolt_tolerance_mps2: specific-force magnitudes farther than this
    from 1 g get no accelerometer correction. max_sample_gap_s: a longer gap (a dropout) is not integrated."""

    time_constant_s: float = 3.0
    bias_time_constant_s: float = 20.0
    accel_offset_mps2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    jolt_tolerance_mps2: float = 0.5
    max_sample_gap_s: float = 0.1
    # Per sample while standing still: the share of the gyro reading taken into its bias (0.02: about 0.5 s at 100 Hz).
    stationary_bias_gain: float = 0.02
    # The ground the robot stands on, as the slow part of its attitude (a slope, a side slope): the camera's
    # attitude relative to the ground is the estimate minus this low-pass. 2 s is a metre at 0.5 m/s.
    ground_time_constant_s: float = 2.0
    history_samples: int = 64                    # per-sample relative attitudes kept to place camera frames


@dataclass(frozen=True)
class Attitude:
    roll_rad: float
    pitch_rad: float


class AttitudeEstimator:
    def __init__(self, params: AttitudeParams = AttitudeParams()) -> None:
        self.params = params
        self.roll_rad = 0.0
        self.pitch_rad = 0.0
        self.gyro_bias_radps = [0.0, 0.0, 0.0]
        self._last_us: Optional[int] = None
        self._initialised = False
        self.ground_roll_rad = 0.0
        self.ground_pitch_rad = 0.0
        self._history: deque[tuple[float, float, float]] = deque(maxlen=params.history_samples)

    def relative_at(self, stamp_s: float) -> Optional[tuple[float, float]]:
        """(roll, pitch) relative to the ground at the sample nearest `stamp_s` (host clock); None before any."""
        if not self._history:
            return None
        _, roll, pitch = min(self._history, key=lambda h: abs(h[0] - stamp_s))
        return roll, pitch

    @property
    def attitude(self) -> Attitude:
        return Attitude(self.roll_rad, self.pitch_rad)

    def _tilt(self, accel: tuple[float, float, float], *, forward_accel_mps2: float,
              centripetal_mps2: float) -> tuple[float, float, float]:
        off = self.params.accel_offset_mps2
        fx = accel[0] - off[0] - forward_accel_mps2
        fy = accel[1] - off[1] - centripetal_mps2
        fz = accel[2] - off[2]
        roll = math.atan2(fy, fz)
        pitch = math.atan2(-fx, math.hypot(fy, fz))
        return roll, pitch, math.sqrt(fx * fx + fy * fy + fz * fz)

    def update(self, samples: Iterable[ImuSample], *, forward_accel_mps2: float = 0.0,
               centripetal_mps2: float = 0.0, stationary: bool = False) -> Attitude:
        """Integrate the samples (oldest first). forward_accel_mps2 / centripetal_mps2: the body's own
        acceleration along x and y as the robot knows it from its drive (removed from the accelerometer).
        stationary: the robot stands still (its wheels are stopped), so the gyro reads its own bias."""
        p = self.params
        for s in samples:
            if stationary and self._initialised:
                k_still = min(1.0, p.stationary_bias_gain)
                self.gyro_bias_radps = [b + k_still * (g - b) for b, g in zip(self.gyro_bias_radps, s.gyro_radps)]
            roll_a, pitch_a, norm = self._tilt(s.accel_mps2, forward_accel_mps2=forward_accel_mps2,
                                               centripetal_mps2=centripetal_mps2)
            if not self._initialised:
                # Not on a jolt, nor on the zeros a board sends before its accelerometer's first conversion
                # (found through the firmware in simavr): from there the filter takes several time constants.
                if abs(norm - STANDARD_GRAVITY_MPS2) > p.jolt_tolerance_mps2:
                    continue
                self.roll_rad, self.pitch_rad = roll_a, pitch_a
                self.ground_roll_rad, self.ground_pitch_rad = roll_a, pitch_a
                self._initialised = True
                self._last_us = s.board_time_us
                continue
            dt = ((s.board_time_us - self._last_us) % BOARD_CLOCK_MODULO_US) / 1e6
            self._last_us = s.board_time_us
            if dt <= 0.0 or dt > p.max_sample_gap_s:
                continue
            wx, wy, wz = (g - b for g, b in zip(s.gyro_radps, self.gyro_bias_radps))
            r, q = self.roll_rad, self.pitch_rad
            # Euler-angle kinematics (ZYX): body rates to roll and pitch rates.
            roll_dot = wx + math.sin(r) * math.tan(q) * wy + math.cos(r) * math.tan(q) * wz
            pitch_dot = math.cos(r) * wy - math.sin(r) * wz
            self.roll_rad = r + roll_dot * dt
            self.pitch_rad = q + pitch_dot * dt
            if abs(norm - STANDARD_GRAVITY_MPS2) <= p.jolt_tolerance_mps2:
                self._correct(roll_a, pitch_a, dt)
            k_ground = dt / p.ground_time_constant_s
            self.ground_roll_rad += k_ground * (self.roll_rad - self.ground_roll_rad)
            self.ground_pitch_rad += k_ground * (self.pitch_rad - self.ground_pitch_rad)
            self._history.append((s.stamp_s, self.roll_rad - self.ground_roll_rad, self.pitch_rad - self.ground_pitch_rad))
        return self.attitude

    def _correct(self, roll_a: float, pitch_a: float, dt: float) -> None:
        """Pull the gyro-propagated attitude towards the accelerometer's, and the gyro bias with it."""
        p = self.params
        e_roll = math.remainder(roll_a - self.roll_rad, math.tau)
        e_pitch = pitch_a - self.pitch_rad
        k = dt / p.time_constant_s
        self.roll_rad += k * e_roll
        self.pitch_rad += k * e_pitch
        # A residual that persists is gyro bias: the roll error integrates into the x bias, pitch into y
        # (through the current attitude, so it stays right when the body is tilted).
        ki = dt / (p.time_constant_s * p.bias_time_constant_s)
        cr, sr = math.cos(self.roll_rad), math.sin(self.roll_rad)
        self.gyro_bias_radps[0] -= ki * e_roll
        self.gyro_bias_radps[1] -= ki * e_pitch * cr
        self.gyro_bias_radps[2] += ki * e_pitch * sr
