"""Wheel odometry from the encoders' cumulative counts: distance rolled per side and the pose dead-reckoned.

Pure bookkeeping over `EncoderSample`s (int32 counts that wrap); the first sample only sets the reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Optional

from agritwin.hal.protocol import ENCODER_TICKS_PER_REV, tick_delta
from agritwin.hal.samples import EncoderSample
from agritwin.types import Pose2D


@dataclass(frozen=True)
class DriveGeometry:
    """What the robot knows of its own drive: wheel radius and encoder resolution (distance per count), the
    effective track of its skid steering (wider than the wheels' track: they slip sideways in a turn), and the
    wheel speed at full PWM (commands are scaled together below it, keeping their curvature)."""

    wheel_radius_m: float
    effective_track_m: float
    max_wheel_speed_mps: float
    encoder_ticks_per_rev: int = ENCODER_TICKS_PER_REV

    @property
    def metres_per_tick(self) -> float:
        return 2.0 * math.pi * self.wheel_radius_m / self.encoder_ticks_per_rev


def wheel_speeds(speed_mps: float, yaw_rate_radps: float, *, geometry: DriveGeometry) -> tuple[float, float]:
    """Skid-steer mixing (left, right rim speeds); both scaled down together when one exceeds the limit."""
    half = geometry.effective_track_m / 2.0
    left, right = speed_mps - yaw_rate_radps * half, speed_mps + yaw_rate_radps * half
    peak = max(abs(left), abs(right))
    if peak > geometry.max_wheel_speed_mps:
        scale = geometry.max_wheel_speed_mps / peak
        left, right = left * scale, right * scale
    return left, right


class WheelOdometer:
    def __init__(self, geometry: DriveGeometry, start: Pose2D) -> None:
        self.geometry = geometry
        self.pose = start
        self.distance_m = 0.0       # along the robot's centre, forward positive
        self._last: Optional[EncoderSample] = None

    def update(self, samples: Iterable[EncoderSample]) -> float:
        """Integrate the samples (oldest first); returns the centre distance they add."""
        added = 0.0
        per_tick = self.geometry.metres_per_tick
        for s in samples:
            last, self._last = self._last, s
            if last is None:
                continue
            d_left = tick_delta(s.left_ticks, last.left_ticks) * per_tick
            d_right = tick_delta(s.right_ticks, last.right_ticks) * per_tick
            d_centre = (d_left + d_right) / 2.0
            d_yaw = (d_right - d_left) / self.geometry.effective_track_m
            # Midpoint heading: unbiased for steady turns at the encoders' 50 Hz.
            heading = self.pose.yaw_rad + d_yaw / 2.0
            self.pose = Pose2D(self.pose.x_m + d_centre * math.cos(heading),
                               self.pose.y_m + d_centre * math.sin(heading),
                               math.remainder(self.pose.yaw_rad + d_yaw, math.tau))
            added += d_centre
        self.distance_m += added
        return added
