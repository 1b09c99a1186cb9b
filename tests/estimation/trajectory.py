"""A synthetic drive through the simulated sensors (real wire formats, real parsers) into the estimator."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.estimation.ekf import initial_state
from agritwin.estimation.estimator import PoseEstimator
from agritwin.model.geodesy import GeoOrigin
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_devices import SimNmeaGps, make_sim_board, sim_board_views
from agritwin.hal.sim_gps import SimGps, SimGpsParams

ORIGIN = GeoOrigin(47.3977, 8.5456, 410.0)
WORLD_DT_S = 0.01
LOOP_EVERY = 5                # the on-board loop at 20 Hz
SPEED_MPS = 0.5
STANDSTILL_S = 3.0


def profile(t: float) -> tuple[float, float]:
    """(speed, yaw rate) of the drive: standstill, straight, a headland-like turn, a gently weaving row."""
    if t < STANDSTILL_S:
        return 0.0, 0.0
    if 25.0 <= t < 33.0:
        return SPEED_MPS, 0.3
    return SPEED_MPS, 0.05 * math.sin(0.3 * t)


@dataclass
class Run:
    t_s: np.ndarray
    truth_xy: np.ndarray
    est_xy: np.ndarray
    estimator: PoseEstimator


def drive(*, duration_s: float, outages_s=(), seed: int = 0, odom_scale_error: float = 0.015) -> Run:
    rng = np.random.default_rng(seed)
    clock = [0.0]
    board = make_sim_board(rng=rng.spawn(1)[0])
    _, imu, _, _, _ = sim_board_views(board, clock=lambda: clock[0])
    gps = SimNmeaGps(SimGps(SimGpsParams(rate_hz=5.0, horizontal_noise_m=0.5, outages_s=tuple(outages_s)),
                            origin=ORIGIN, rng=rng.spawn(1)[0]), clock=lambda: clock[0])
    odo_rng = rng.spawn(1)[0]
    x = y = 0.0
    yaw = 0.3
    est = PoseEstimator(initial_state(0.0, 0.0, yaw + math.radians(3), position_sigma_m=0.5,
                                      yaw_sigma_rad=math.radians(10), bias_sigma_radps=math.radians(2)), origin=ORIGIN)
    odo_m = 0.0
    ts, truth, out = [], [], []
    steps = int(round(duration_s / WORLD_DT_S))
    v_prev = 0.0
    for k in range(1, steps + 1):
        t = k * WORLD_DT_S
        v, w = profile(t)
        x += v * WORLD_DT_S * math.cos(yaw + 0.5 * w * WORLD_DT_S)
        y += v * WORLD_DT_S * math.sin(yaw + 0.5 * w * WORLD_DT_S)
        yaw += w * WORLD_DT_S
        odo_m += v * WORLD_DT_S * (1.0 + odom_scale_error) + odo_rng.normal(0.0, 0.01 * v * WORLD_DT_S)
        truth_now = TruthState(stamp_s=t, x_m=x, y_m=y, yaw_rad=yaw, speed_mps=v, yaw_rate_radps=w,
                               accel_fwd_mps2=(v - v_prev) / WORLD_DT_S)
        v_prev = v
        board.feed(truth_now)
        gps.feed(truth_now)
        if k % LOOP_EVERY:
            continue
        clock[0] = t
        est.step(dt_s=LOOP_EVERY * WORLD_DT_S, distance_m=odo_m, imu=imu.read(), stationary=v == 0.0)
        odo_m = 0.0
        est.gps(gps.driver.read())
        ts.append(t)
        truth.append((x, y))
        out.append((est.state.x_m, est.state.y_m))
    return Run(np.array(ts), np.array(truth), np.array(out), est)
