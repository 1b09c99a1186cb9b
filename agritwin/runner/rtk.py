"""What a fleet robot reports of its position: an RTK-grade GNSS fix fused with its own odometry.

Truth → per-epoch noise → latency → outages (no new fix) → the robot's report: the newest fix it has, carried to
now by its own pose estimate's motion since the fix was taken (the fix is late by the latency, and during an outage
it ages). With the report goes a bound on its error: the fix's noise bound plus an odometry drift share of the
distance driven since the fix. Headland traffic is cleared on these reports and bounds, never on the truth.
Pure numpy, no simulation objects: the runner feeds it the true pose (the world's) and the robot's estimate.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Optional

import numpy as np

from agritwin.errors import ProtocolError
from agritwin.types import Pose2D


@dataclass(frozen=True)
class RtkParams:
    """An RTK-fixed receiver on a field robot. noise_sd_m: per axis, per epoch (1.4 cm measured on a vehicle
    tracking a line with RTK, Carballido et al. 2014; 2 cm is a receiver datasheet's "1 cm + 1 ppm" with multipath
    margin). latency_s: fix time to report time (solution + serial at 10 Hz). Outages (lost RTK fix near trees or a
    shed): one every outage_interval_s on average (exponential), each outage_min_s..outage_max_s long.
    bound_sigmas: the error bound given with a fix, in noise standard deviations (3: beyond it about 1 % of fixes
    in 2-D). odometry_drift_fraction: the estimate's drift per metre driven, bounding the report carried from
    an old fix (wheel odometry with gyro: about 2 %)."""

    rate_hz: float = 10.0
    noise_sd_m: float = 0.02
    latency_s: float = 0.1
    outage_interval_s: float = 120.0
    outage_min_s: float = 2.0
    outage_max_s: float = 10.0
    bound_sigmas: float = 3.0
    odometry_drift_fraction: float = 0.02

    def __post_init__(self) -> None:
        if not (self.rate_hz > 0 and self.noise_sd_m >= 0 and self.latency_s >= 0 and self.outage_interval_s > 0
                and 0 <= self.outage_min_s <= self.outage_max_s and self.bound_sigmas >= 0
                and self.odometry_drift_fraction >= 0):
            raise ProtocolError(f"rtk: invalid parameters {self}")

    @property
    def fix_bound_m(self) -> float:
        return self.bound_sigmas * self.noise_sd_m


@dataclass(frozen=True)
class PositionReport:
    """Where the robot says it is (local metres), the bound on that error, and how old the fix under it is."""

    x_m: float
    y_m: float
    yaw_rad: float
    error_bound_m: float
    fix_age_s: float


class RtkReporter:
    """One robot's fixes and reports, stepped at the control rate in time order."""

    def __init__(self, params: RtkParams, *, rng: np.random.Generator, duration_s: float = 3600.0) -> None:
        self.params = params
        self._rng = rng
        self.outages_s = self._draw_outages(duration_s)
        self._next_epoch_s = 0.0
        self._in_flight: deque[tuple[float, np.ndarray]] = deque()  # (fix time, noisy xy), delivered after latency
        self._fix: Optional[tuple[float, np.ndarray]] = None
        self._estimates: deque[tuple[float, Pose2D]] = deque()
        self._driven_since_fix_m = 0.0

    def _draw_outages(self, duration_s: float) -> tuple[tuple[float, float], ...]:
        p, out, t = self.params, [], 0.0
        while True:
            t += float(self._rng.exponential(p.outage_interval_s))
            if t >= duration_s:
                return tuple(out)
            length = float(self._rng.uniform(p.outage_min_s, p.outage_max_s))
            out.append((t, t + length))
            t += length

    def in_outage(self, t_s: float) -> bool:
        return any(a <= t_s < b for a, b in self.outages_s)

    def step(self, now_s: float, truth: Pose2D, estimate: Pose2D) -> PositionReport:
        """The receiver samples the truth at its epochs; the report fuses the newest delivered fix with the
        estimate's motion since that fix's time."""
        p = self.params
        while now_s >= self._next_epoch_s - 1e-9:
            if not self.in_outage(self._next_epoch_s):
                noisy = np.array([truth.x_m, truth.y_m]) + self._rng.normal(0.0, p.noise_sd_m, 2)
                self._in_flight.append((self._next_epoch_s, noisy))
            self._next_epoch_s += 1.0 / p.rate_hz
        if self._estimates:
            last = self._estimates[-1][1]
            self._driven_since_fix_m += math.hypot(estimate.x_m - last.x_m, estimate.y_m - last.y_m)
        self._estimates.append((now_s, estimate))
        while self._in_flight and self._in_flight[0][0] + p.latency_s <= now_s + 1e-9:
            self._fix = self._in_flight.popleft()
            self._driven_since_fix_m = self._distance_since(self._fix[0])
        oldest_needed = self._fix[0] if self._fix is not None else now_s
        while len(self._estimates) > 2 and self._estimates[1][0] <= oldest_needed:
            self._estimates.popleft()
        if self._fix is None:
            # No fix yet: the robot knows where it was put (its start pose) and its odometry since.
            return PositionReport(estimate.x_m, estimate.y_m, estimate.yaw_rad,
                                  p.fix_bound_m + p.odometry_drift_fraction * self._driven_since_fix_m, math.inf)
        stamp, xy = self._fix
        then = self._estimate_at(stamp)
        # Translation only: a single RTK antenna gives no heading; the robot's own heading is kept.
        where = xy + (estimate.x_m - then.x_m, estimate.y_m - then.y_m)
        bound = p.fix_bound_m + p.odometry_drift_fraction * self._driven_since_fix_m
        return PositionReport(float(where[0]), float(where[1]), estimate.yaw_rad, bound, now_s - stamp)

    def _estimate_at(self, t_s: float) -> Pose2D:
        """The estimate at the control tick nearest before t_s (ticks are 0.1 s apart at most)."""
        best = self._estimates[0][1]
        for t, pose in self._estimates:
            if t > t_s + 1e-9:
                break
            best = pose
        return best

    def _distance_since(self, t_s: float) -> float:
        pts = [pose for t, pose in self._estimates if t >= t_s - 1e-9]
        return float(sum(math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) for a, b in zip(pts, pts[1:])))
