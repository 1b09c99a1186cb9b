"""HAL samples → EKF: the glue the on-board loop calls (GPS fixes to local metres, gyro averaged per step)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from agritwin.model.geodesy import GeoOrigin, geodetic_to_enu
from agritwin.hal.samples import GpsFix, ImuSample

from .ekf import EkfParams, EkfState, ekf_predict, ekf_update_position, ekf_update_stationary

GYRO_Z = 2


@dataclass(frozen=True)
class EstimatorParams:
    ekf: EkfParams = EkfParams()
    # Below this distance per step with no commanded motion the robot counts as standing still.
    standstill_distance_m: float = 1e-4
    # HDOP of the receiver when gps_sigma_m was measured; other HDOPs scale the GPS noise.
    reference_hdop: float = 0.9


def mean_yaw_rate(samples: Sequence[ImuSample]) -> float | None:
    if not samples:
        return None
    return float(np.mean([s.gyro_radps[GYRO_Z] for s in samples]))


class PoseEstimator:
    def __init__(self, state: EkfState, *, origin: Optional[GeoOrigin], params: EstimatorParams = EstimatorParams()) -> None:
        self.state = state
        self.origin = origin
        self.params = params
        self.gps_accepted = 0
        self.gps_rejected = 0
        self._last_rate = 0.0

    def step(self, *, dt_s: float, distance_m: float, imu: Sequence[ImuSample], stationary: bool = False) -> EkfState:
        """One loop step: the odometry distance since the previous step and the IMU samples that arrived."""
        rate = mean_yaw_rate(imu)
        if rate is not None:
            self._last_rate = rate
        self.state = ekf_predict(self.state, distance_m=distance_m, yaw_rate_radps=self._last_rate, dt_s=dt_s,
                                 params=self.params.ekf)
        if stationary and abs(distance_m) < self.params.standstill_distance_m and rate is not None:
            self.state = ekf_update_stationary(self.state, yaw_rate_radps=rate, params=self.params.ekf)
        return self.state

    def gps(self, fixes: Sequence[GpsFix]) -> EkfState:
        for fix in fixes:
            # 2-D: the fix is taken at the origin's height (GGA gives height above the geoid, not the ellipsoid).
            e, n, _ = geodetic_to_enu(fix.lat_deg, fix.lon_deg, self.origin.alt_m, origin=self.origin)
            sigma = self.params.ekf.gps_sigma_m
            if fix.hdop is not None:
                sigma *= fix.hdop / self.params.reference_hdop
            self.state, ok = ekf_update_position(self.state, east_m=float(e), north_m=float(n),
                                                 params=self.params.ekf, sigma_m=sigma)
            self.gps_accepted += ok
            self.gps_rejected += not ok
        return self.state
