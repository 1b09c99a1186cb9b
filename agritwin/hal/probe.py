"""Open every device of a config and report what each one delivers. Nothing is commanded: the drive and the
sprayer are only opened (a probe must never move the robot or spray). Simulated devices are fed a robot standing
still at the origin."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from .config import load_hal_config
from .resolve import open_hal
from .samples import TruthState

POLL_S = 0.01


def probe(path: Path | str, *, seconds: float, clock: Callable[[], float] = time.monotonic,
          open_port=None) -> Iterator[str]:
    config = load_hal_config(path)
    kwargs = {} if open_port is None else {"open_port": open_port}
    hal = open_hal(config, rng=np.random.default_rng(0), clock=clock, **kwargs)
    try:
        yield f"{path}: opened {', '.join(f'{k} ({s.driver})' for k, s in config.devices.items()) or 'no devices'}"
        imu, fixes, frames, counts = [], [], [], []
        start = clock()
        while clock() - start < seconds:
            hal.feed(TruthState(stamp_s=clock() - start, x_m=0.0, y_m=0.0, yaw_rad=0.0))
            imu += hal.imu.read() if hal.imu is not None else []
            fixes += hal.gps.read() if hal.gps is not None else []
            counts += hal.encoders.read() if hal.encoders is not None else []
            frame = hal.camera.read() if hal.camera is not None else None
            if frame is not None:
                frames.append(frame)
            time.sleep(POLL_S)
        elapsed = max(clock() - start, POLL_S)
        if hal.imu is not None:
            yield _imu_line(imu, elapsed)
        if hal.gps is not None:
            yield _gps_line(fixes, elapsed, hal.gps)
        if hal.encoders is not None:
            last = f", last left {counts[-1].left_ticks} right {counts[-1].right_ticks}" if counts else ""
            yield f"encoders: {len(counts)} readings in {elapsed:.1f} s ({len(counts) / elapsed:.0f} Hz){last}"
        if hal.camera is not None:
            shape = f", {frames[-1].rgb.shape[1]}×{frames[-1].rgb.shape[0]} px" if frames else ""
            yield f"camera: {len(frames)} frames in {elapsed:.1f} s ({len(frames) / elapsed:.1f} fps){shape}"
        for kind in ("drive", "sprayer"):
            if getattr(hal, kind) is not None:
                port = getattr(hal, kind).board.port
                yield f"{kind}: {'connected' if port.connected else 'not connected'} on {port.name} (nothing sent)"
    finally:
        hal.close()


def _imu_line(samples, elapsed: float) -> str:
    if not samples:
        return f"imu: no samples in {elapsed:.1f} s"
    gyro = np.degrees(np.array([s.gyro_radps for s in samples])).mean(axis=0)
    accel = np.array([s.accel_mps2 for s in samples]).mean(axis=0)
    return (f"imu: {len(samples)} samples in {elapsed:.1f} s ({len(samples) / elapsed:.0f} Hz), mean gyro "
            f"[{', '.join(f'{v:+.2f}' for v in gyro)}] °/s, mean accel [{', '.join(f'{v:+.2f}' for v in accel)}] m/s² "
            f"(|a| = {math.sqrt(float(accel @ accel)):.2f})")


def _gps_line(fixes, elapsed: float, gps) -> str:
    st = gps.stats
    counts = f"{st.good} good / {st.rejected} rejected sentences"
    if not fixes:
        return f"gps: no fix in {elapsed:.1f} s ({counts})"
    f = fixes[-1]
    return (f"gps: {len(fixes)} fixes in {elapsed:.1f} s, last {f.lat_deg:.7f} {f.lon_deg:.7f} quality {f.fix_quality}, "
            f"{f.satellites} satellites, hdop {f.hdop} ({counts})")
