"""Simulated wheel encoders: the distance each side's wheels rolled → cumulative quadrature counts, as the board
counts them (whole ticks, int32 wrapping). The board reports them at 50 Hz, after every second IMU tick."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .protocol import ENCODER_TICKS_PER_REV, wrap_int32
from .samples import TruthState


@dataclass(frozen=True)
class SimEncoderParams:
    wheel_radius_m: float = 0.15
    ticks_per_rev: int = ENCODER_TICKS_PER_REV

    @property
    def metres_per_tick(self) -> float:
        return 2.0 * math.pi * self.wheel_radius_m / self.ticks_per_rev


def encoder_counts(truth: TruthState, *, params: SimEncoderParams) -> tuple[int, int]:
    """(left, right) counts for the wheels' rolled distances: floor, as a counter only counts whole edges."""
    per_tick = params.metres_per_tick
    return (wrap_int32(math.floor(truth.left_wheel_m / per_tick)),
            wrap_int32(math.floor(truth.right_wheel_m / per_tick)))


def sim_encoder_params(spec) -> SimEncoderParams:
    """Params from a validated `encoders: {driver: sim}` spec (None → defaults)."""
    if spec is None:
        return SimEncoderParams()
    return SimEncoderParams(wheel_radius_m=spec.wheel_radius_m, ticks_per_rev=spec.ticks_per_rev)
