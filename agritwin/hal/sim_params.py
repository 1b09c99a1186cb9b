"""Validated `sim` device specs (config.py) → the simulated devices' parameter dataclasses."""

from __future__ import annotations

from .config import SimGpsSpec, SimImuSpec
from .sim_gps import SimGpsParams
from .sim_imu import Adxl345Params, Itg3200Params, SimImuParams


def sim_imu_params(spec: SimImuSpec | None) -> SimImuParams:
    if spec is None:
        return SimImuParams()
    return SimImuParams(
        gyro=Itg3200Params(bias_dps=spec.gyro_bias_dps, noise_density_dps_per_rthz=spec.gyro_noise_density_dps_per_rthz),
        accel=Adxl345Params(bias_mg=spec.accel_bias_mg, noise_density_ug_per_rthz=spec.accel_noise_density_ug_per_rthz),
        datasheet_errors=spec.datasheet_errors)


def sim_gps_params(spec: SimGpsSpec) -> SimGpsParams:
    return SimGpsParams(rate_hz=spec.rate_hz, horizontal_noise_m=spec.horizontal_noise_m,
                        vertical_noise_m=spec.vertical_noise_m, fix_quality=spec.fix_quality,
                        satellites=spec.satellites, hdop=spec.hdop, outages_s=tuple(spec.outages_s), talker=spec.talker)
