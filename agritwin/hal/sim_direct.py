"""Simulated devices handed to the on-board code in one of two ways (the scenario's `transport`):

- `wire`: the simulated board and receiver print the real bytes (board frames, NMEA) into loopback ports that the
  real drivers read, exactly as on the robot (`resolve.open_hal`);
- `direct`: the same sensor models (the same noise, bias, quantisation to counts, outages), their values handed
  over as samples without encoding and parsing.
- `firmware`: the board is the real sketch running in simavr (`sim_firmware`), the real drivers on its pty.
Running a scenario both ways shows what the wire path itself does to the closed loop.
"""

from __future__ import annotations

from typing import Callable, Literal, Optional

import numpy as np

from agritwin.errors import DeviceError
from agritwin.types import Frame

from .board import imu_sample
from .config import HalConfig, SimDriveSpec, SimEncoderSpec, SimSpec
from .protocol import ENCODER_EVERY_IMU, IMU_RATE_HZ
from .resolve import Hal, SourceCamera, open_hal
from .samples import EncoderSample, GpsFix, ImuSample, TruthState
from .sim_encoders import SimEncoderParams, encoder_counts
from .sim_gps import SECONDS_PER_DAY, SimGps
from .sim_imu import DeviceErrors, SimImuParams, imu_counts
from .sim_params import sim_gps_params, sim_imu_params

Transport = Literal["direct", "wire", "firmware"]
PERMILLE = 1000.0
MS_PER_S = 1000.0


class DirectImu:
    """The simulated IMU's 100 Hz samples, quantised to counts as on the board, without the board frames."""

    def __init__(self, params: SimImuParams, *, rng: np.random.Generator) -> None:
        self.params, self.rng = params, rng
        self._next_tick, self._seq = 0, 0
        self._queue: list[ImuSample] = []
        self.errors = DeviceErrors(params, rng) if params.datasheet_errors else None

    def feed(self, truth: TruthState) -> None:
        period_s = 1.0 / self.params.rate_hz
        while self._next_tick * period_s <= truth.stamp_s:
            t_s = self._next_tick * period_s
            counts = imu_counts(truth, params=self.params, rng=self.rng, errors=self.errors)
            self._queue.append(imu_sample(counts.tolist(), board_time_us=int(round(t_s * 1e6)), stamp_s=truth.stamp_s,
                                          seq=self._seq))
            self._next_tick += 1
            self._seq += 1

    def read(self) -> list[ImuSample]:
        out, self._queue = self._queue, []
        return out

    def close(self) -> None:
        pass


class DirectEncoders:
    """The simulated encoders' 50 Hz counts (whole ticks, int32 wrapping as on the board), without ENCODER frames:
    sampled on the board's 100 Hz tick clock, after every second tick, as `SimBoard` sends them."""

    def __init__(self, params: SimEncoderParams, *, tick_rate_hz: float = IMU_RATE_HZ) -> None:
        self.params, self.tick_rate_hz = params, tick_rate_hz
        self._next_tick = 0
        self._queue: list[EncoderSample] = []

    def feed(self, truth: TruthState) -> None:
        period_s = 1.0 / self.tick_rate_hz
        while self._next_tick * period_s <= truth.stamp_s:
            tick = self._next_tick
            self._next_tick += 1
            if (tick + 1) % ENCODER_EVERY_IMU:
                continue
            left, right = encoder_counts(truth, params=self.params)
            self._queue.append(EncoderSample(stamp_s=truth.stamp_s, board_time_us=int(round(tick * period_s * 1e6)),
                                             left_ticks=left, right_ticks=right))

    def read(self) -> list[EncoderSample]:
        out, self._queue = self._queue, []
        return out

    def close(self) -> None:
        pass


class DirectGps:
    """The simulated receiver's fixes at its rate, as GpsFix values instead of NMEA sentences."""

    def __init__(self, sim: SimGps) -> None:
        self.sim = sim
        self._next_epoch = 0
        self._queue: list[GpsFix] = []

    def feed(self, truth: TruthState) -> None:
        p = self.sim.params
        period_s = 1.0 / p.rate_hz
        while self._next_epoch * period_s <= truth.stamp_s:
            t_s = self._next_epoch * period_s
            f = self.sim.fix(truth, t_s=t_s)
            if f is not None:
                self._queue.append(GpsFix(
                    stamp_s=truth.stamp_s, utc_time_s=(p.start_utc_s + t_s) % SECONDS_PER_DAY, lat_deg=f.lat_deg,
                    lon_deg=f.lon_deg, altitude_m=f.alt_m - p.geoid_separation_m, fix_quality=p.fix_quality,
                    satellites=p.satellites, hdop=p.hdop, speed_mps=f.speed_mps, course_deg=f.course_deg,
                    talker=p.talker))
            self._next_epoch += 1

    def read(self) -> list[GpsFix]:
        out, self._queue = self._queue, []
        return out

    def close(self) -> None:
        pass


class DirectDrive:
    def __init__(self, on_drive_mps: Callable[[float, float], None]) -> None:
        self.on_drive_mps = on_drive_mps

    def command(self, left_mps: float, right_mps: float) -> None:
        self.on_drive_mps(left_mps, right_mps)

    def close(self) -> None:
        pass


class DirectSprayer:
    def __init__(self, on_spray_s: Callable[[int, float], None]) -> None:
        self.on_spray_s = on_spray_s

    def spray(self, valve_mask: int, *, duration_s: float) -> None:
        self.on_spray_s(valve_mask, max(0.0, float(duration_s)))

    def close(self) -> None:
        pass


def open_sim_hal(config: HalConfig, *, transport: Transport, rng: np.random.Generator, clock: Callable[[], float],
                 on_drive_mps: Callable[[float, float], None], on_spray_s: Callable[[int, float], None],
                 frame_source: Callable[[], Optional[Frame]], max_wheel_speed_mps: float,
                 wheel_radius_m: float) -> Hal:
    """A robot's HAL in simulation: camera, wheel encoders, drive and sprayer from the world; IMU and GPS simulated
    when configured (without an IMU the robot dead-reckons on its encoders, without a GPS on gyro + encoders)."""
    for kind in ("imu", "gps"):
        spec = config.spec(kind)
        if spec is not None and spec.driver != "sim":
            raise DeviceError(f"hal.{kind}: a simulated robot needs {{driver: sim}} here")
    has_gps = config.spec("gps") is not None
    has_imu = config.spec("imu") is not None
    if has_gps and config.origin_wgs84 is None:
        raise DeviceError("hal.origin_wgs84: missing required key (the simulated GPS needs the field's WGS84 origin)")
    encoders = SimEncoderSpec(driver="sim", wheel_radius_m=wheel_radius_m)
    if transport == "wire":
        devices = {**config.devices, "camera": SimSpec(driver="sim"), "encoders": encoders, "sprayer": SimSpec(driver="sim"),
                   "drive": SimDriveSpec(driver="sim", max_wheel_speed_mps=max_wheel_speed_mps)}
        wired = config.model_copy(update={"devices": devices})
        scale = max_wheel_speed_mps / PERMILLE
        return open_hal(wired, rng=rng, clock=clock, frame_source=frame_source,
                        on_drive=lambda left, right: on_drive_mps(left * scale, right * scale),
                        on_spray=lambda mask, open_ms: on_spray_s(mask, open_ms / MS_PER_S))
    imu_rng, gps_rng = rng.spawn(2)
    if transport == "firmware":
        from .sim_firmware import open_firmware_hal   # starts a process: only when asked for

        scale = max_wheel_speed_mps / PERMILLE
        gps = (SimGps(sim_gps_params(config.spec("gps")), origin=config.origin_wgs84.origin(), rng=gps_rng)
               if has_gps else None)
        feed, devices, closers = open_firmware_hal(
            imu=sim_imu_params(config.spec("imu")), gps=gps, rng=imu_rng, clock=clock,
            on_drive=lambda left, right: on_drive_mps(left * scale, right * scale), on_spray_s=on_spray_s,
            encoders=SimEncoderParams(wheel_radius_m=wheel_radius_m, ticks_per_rev=encoders.ticks_per_rev),
            max_wheel_speed_mps=max_wheel_speed_mps)
        return Hal(camera=SourceCamera(frame_source), sim_feeds=[feed], closers=closers, **devices)
    imu = DirectImu(sim_imu_params(config.spec("imu")), rng=imu_rng) if has_imu else None
    gps = (DirectGps(SimGps(sim_gps_params(config.spec("gps")), origin=config.origin_wgs84.origin(), rng=gps_rng))
           if has_gps else None)
    enc = DirectEncoders(SimEncoderParams(wheel_radius_m=wheel_radius_m, ticks_per_rev=encoders.ticks_per_rev))
    return Hal(imu=imu, gps=gps, encoders=enc, camera=SourceCamera(frame_source), drive=DirectDrive(on_drive_mps),
               sprayer=DirectSprayer(on_spray_s), sim_feeds=[d for d in (imu, gps, enc) if d is not None])
