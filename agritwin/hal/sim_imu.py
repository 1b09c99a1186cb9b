"""A simulated ITG-3200 gyro + ADXL345 accelerometer that emits the board's IMU frames (docs/arduino-protocol.md).

Truth (flat field: gravity on +z, yaw rate on z, forward and centripetal acceleration; on terrain the body's
three rates and its specific force) → bias and white noise of the datasheet density over the sensor bandwidth
→ quantised to raw counts, clipped to the range → IMU frames. With `datasheet_errors` each device also has its
own sensitivity error per axis (drawn once, ±6 %: ITG-3200 "sensitivity scale factor tolerance", ADXL345
sensitivity deviation taken the same) and a slowly wandering gyro bias (bias instability, first-order
Gauss-Markov). Pure numpy; the world calls feed(truth) every step, sample times are the board's 100 Hz clock.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

import numpy as np

from .board import STANDARD_GRAVITY_MPS2
from .protocol import IMU_RATE_HZ, IMU_STRUCT, MsgType, Sequencer, encode_frame
from .samples import TruthState

MICRO = 1e6
UINT32_MODULO = 2 ** 32


@dataclass(frozen=True)
class Itg3200Params:
    lsb_per_dps: float = 14.375
    range_dps: float = 2000.0
    noise_density_dps_per_rthz: float = 0.03   # datasheet rate noise spectral density
    bandwidth_hz: float = 42.0                 # DLPF_CFG = 3 (the sketch's setting)
    bias_dps: tuple[float, float, float] = (0.5, -0.3, 0.8)
    temp_lsb_per_c: float = 280.0
    temp_offset_lsb: float = -13200.0          # reading at temp_offset_c
    temp_offset_c: float = 35.0

    @property
    def noise_std_dps(self) -> float:
        return self.noise_density_dps_per_rthz * math.sqrt(self.bandwidth_hz)


@dataclass(frozen=True)
class Adxl345Params:
    g_per_lsb: float = 0.0039                  # full-resolution mode
    range_g: float = 16.0
    full_resolution_counts: int = 4096         # 13-bit signed at ±16 g
    noise_density_ug_per_rthz: tuple[float, float, float] = (290.0, 290.0, 430.0)
    bandwidth_hz: float = 50.0                 # half the 100 Hz output data rate
    bias_mg: tuple[float, float, float] = (20.0, -15.0, 30.0)

    @property
    def noise_std_g(self) -> np.ndarray:
        return np.asarray(self.noise_density_ug_per_rthz) * 1e-6 * math.sqrt(self.bandwidth_hz)


@dataclass(frozen=True)
class DatasheetErrorParams:
    """Per-device errors beyond bias and white noise (drawn when SimImuParams.datasheet_errors)."""

    sensitivity_tolerance: float = 0.06          # ± fraction, uniform, per axis, gyro and accelerometer
    gyro_bias_instability_dps: float = 0.02      # steady-state sd of the wandering part of the gyro bias
    gyro_bias_correlation_s: float = 100.0


@dataclass(frozen=True)
class SimImuParams:
    rate_hz: float = IMU_RATE_HZ
    temperature_c: float = 25.0
    gyro: Itg3200Params = field(default_factory=Itg3200Params)
    accel: Adxl345Params = field(default_factory=Adxl345Params)
    datasheet_errors: bool = False
    errors: DatasheetErrorParams = field(default_factory=DatasheetErrorParams)


class DeviceErrors:
    """One device's own errors: sensitivity scale per axis (fixed) and the gyro bias's wandering part (a
    Gauss-Markov process stepped once per sample)."""

    def __init__(self, params: SimImuParams, rng: np.random.Generator) -> None:
        e = params.errors
        self.gyro_scale = 1.0 + rng.uniform(-e.sensitivity_tolerance, e.sensitivity_tolerance, 3)
        self.accel_scale = 1.0 + rng.uniform(-e.sensitivity_tolerance, e.sensitivity_tolerance, 3)
        self.gyro_drift_dps = rng.normal(0.0, e.gyro_bias_instability_dps, 3)
        period_s = 1.0 / params.rate_hz
        self._decay = math.exp(-period_s / e.gyro_bias_correlation_s)
        self._drive_dps = e.gyro_bias_instability_dps * math.sqrt(1.0 - self._decay ** 2)

    def step(self, rng: np.random.Generator) -> None:
        self.gyro_drift_dps = self._decay * self.gyro_drift_dps + rng.normal(0.0, self._drive_dps, 3)


def true_rate_dps(truth: TruthState) -> np.ndarray:
    if truth.body_rate_radps is not None:
        return np.degrees(np.asarray(truth.body_rate_radps, dtype=float))
    return np.array([0.0, 0.0, math.degrees(truth.yaw_rate_radps)])


def true_specific_force_g(truth: TruthState) -> np.ndarray:
    if truth.specific_force_mps2 is not None:
        return np.asarray(truth.specific_force_mps2, dtype=float) / STANDARD_GRAVITY_MPS2
    return np.array([truth.accel_fwd_mps2, truth.speed_mps * truth.yaw_rate_radps,
                     STANDARD_GRAVITY_MPS2]) / STANDARD_GRAVITY_MPS2


def imu_counts(truth: TruthState, *, params: SimImuParams, rng: np.random.Generator,
               errors: DeviceErrors | None = None) -> np.ndarray:
    """Raw int16 counts (gyro x y z, accel x y z, temperature) of one sample of the true motion."""
    g, a = params.gyro, params.accel
    rate_dps = true_rate_dps(truth)
    specific_force_g = true_specific_force_g(truth)
    if errors is not None:
        errors.step(rng)
        rate_dps = rate_dps * errors.gyro_scale + errors.gyro_drift_dps
        specific_force_g = specific_force_g * errors.accel_scale
    rate_dps = rate_dps + np.asarray(g.bias_dps) + rng.normal(0.0, g.noise_std_dps, 3)
    gyro = np.clip(np.round(rate_dps * g.lsb_per_dps), -g.range_dps * g.lsb_per_dps, g.range_dps * g.lsb_per_dps)
    specific_force_g = specific_force_g + np.asarray(a.bias_mg) * 1e-3 + rng.normal(0.0, 1.0, 3) * a.noise_std_g
    accel = np.clip(np.round(specific_force_g / a.g_per_lsb), -a.full_resolution_counts, a.full_resolution_counts - 1)
    temp = round(g.temp_offset_lsb + (params.temperature_c - g.temp_offset_c) * g.temp_lsb_per_c)
    return np.concatenate([gyro, accel, [temp]]).astype(np.int16)


class SimImu:
    """Produces IMU frames for every 100 Hz board tick up to the truth's time (zero-order hold between feeds)."""

    def __init__(self, params: SimImuParams = SimImuParams(), *, rng: np.random.Generator,
                 sequencer: Sequencer | None = None) -> None:
        self.params = params
        self.rng = rng
        self.seq = sequencer or Sequencer()
        self._next_tick = 0
        self.errors = DeviceErrors(params, rng) if params.datasheet_errors else None

    @property
    def next_tick(self) -> int:
        """The index of the next 100 Hz tick to be sent (= ticks sent so far)."""
        return self._next_tick

    def feed(self, truth: TruthState) -> bytes:
        out = bytearray()
        period_s = 1.0 / self.params.rate_hz
        while self._next_tick * period_s <= truth.stamp_s:
            t_s = self._next_tick * period_s
            counts = imu_counts(truth, params=self.params, rng=self.rng, errors=self.errors)
            t_us = int(round(t_s * MICRO)) % UINT32_MODULO
            out += encode_frame(MsgType.IMU, self.seq.next(), IMU_STRUCT.pack(t_us, *(int(c) for c in counts)))
            self._next_tick += 1
        return bytes(out)


def unpack_counts(payload: bytes) -> tuple[int, ...]:
    """(board µs, gx, gy, gz, ax, ay, az, temp) of an IMU frame payload."""
    return struct.unpack(IMU_STRUCT.format, payload)
