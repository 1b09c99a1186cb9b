"""A pose EKF for a skid-steer robot on a flat field: state (x_m, y_m, yaw_rad, gyro_bias_radps).

Prediction: wheel odometry gives the distance driven (skid-steer wheels slip sideways in turns, so their yaw is
not trusted), the gyro gives the yaw rate, corrected by the estimated bias. Corrections: GPS positions (local ENU
metres, gated by Mahalanobis distance so one multipath jump does not pull the estimate), and at standstill the
gyro reading itself, which is then pure bias (a zero-angular-rate update).

Pure functions on a frozen state; `PoseEstimator` (agritwin.estimation.estimator) wires them to HAL samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agritwin.model.angles import wrap_angle

X, Y, YAW, BIAS = range(4)
STATE_SIZE = 4
HALF = 0.5   # the midpoint heading of a step: exact for constant yaw rate to second order


@dataclass(frozen=True)
class EkfParams:
    odom_scale_sigma: float = 0.02                    # distance error as a fraction of the distance driven (1σ)
    odom_floor_sigma_m: float = 0.0005                # per step, however short
    lateral_slip_sigma: float = 0.01                  # sideways slip as a fraction of the distance driven
    gyro_noise_radps_per_rthz: float = math.radians(0.03)  # ITG-3200 rate noise density
    gyro_bias_walk_radps_per_rts: float = math.radians(0.002)
    gps_sigma_m: float = 0.5
    gps_gate_chi2: float = 13.8                       # 2 degrees of freedom, p = 0.999
    stationary_gyro_sigma_radps: float = math.radians(0.2)  # one averaged standstill reading


@dataclass(frozen=True)
class EkfState:
    mean: np.ndarray   # (4,)
    cov: np.ndarray    # (4, 4)

    @property
    def x_m(self) -> float:
        return float(self.mean[X])

    @property
    def y_m(self) -> float:
        return float(self.mean[Y])

    @property
    def yaw_rad(self) -> float:
        return float(self.mean[YAW])

    @property
    def gyro_bias_radps(self) -> float:
        return float(self.mean[BIAS])


def initial_state(x_m: float, y_m: float, yaw_rad: float, *, position_sigma_m: float, yaw_sigma_rad: float,
                  bias_sigma_radps: float, gyro_bias_radps: float = 0.0) -> EkfState:
    return EkfState(mean=np.array([x_m, y_m, yaw_rad, gyro_bias_radps], float),
                    cov=np.diag([position_sigma_m ** 2, position_sigma_m ** 2, yaw_sigma_rad ** 2, bias_sigma_radps ** 2]))


def ekf_predict(state: EkfState, *, distance_m: float, yaw_rate_radps: float, dt_s: float, params: EkfParams) -> EkfState:
    """Advance by one step: distance from odometry, measured (biased) yaw rate from the gyro, over dt_s."""
    x, y, yaw, bias = state.mean
    rate = yaw_rate_radps - bias
    mid = yaw + HALF * rate * dt_s
    c, s = math.cos(mid), math.sin(mid)
    mean = np.array([x + distance_m * c, y + distance_m * s, wrap_angle(yaw + rate * dt_s), bias])
    f = np.eye(STATE_SIZE)
    f[X, YAW], f[Y, YAW] = -distance_m * s, distance_m * c
    f[X, BIAS], f[Y, BIAS] = HALF * dt_s * distance_m * s, -HALF * dt_s * distance_m * c
    f[YAW, BIAS] = -dt_s
    # Noise inputs: distance along the heading, slip across it, the gyro's white noise, the bias random walk.
    g = np.zeros((STATE_SIZE, 4))
    g[X, 0], g[Y, 0] = c, s
    g[X, 1], g[Y, 1] = -s, c
    g[X, 2], g[Y, 2], g[YAW, 2] = -distance_m * s * HALF * dt_s, distance_m * c * HALF * dt_s, dt_s
    g[BIAS, 3] = 1.0
    d = abs(distance_m)
    q = np.diag([(params.odom_scale_sigma * d) ** 2 + params.odom_floor_sigma_m ** 2,
                 (params.lateral_slip_sigma * d) ** 2,
                 params.gyro_noise_radps_per_rthz ** 2 / dt_s if dt_s > 0 else 0.0,
                 params.gyro_bias_walk_radps_per_rts ** 2 * dt_s])
    cov = f @ state.cov @ f.T + g @ q @ g.T
    return EkfState(mean=mean, cov=HALF * (cov + cov.T))


def _update(state: EkfState, h: np.ndarray, innovation: np.ndarray, r: np.ndarray, gate_chi2: float | None):
    s = h @ state.cov @ h.T + r
    s_inv = np.linalg.inv(s)
    d2 = float(innovation @ s_inv @ innovation)
    if gate_chi2 is not None and d2 > gate_chi2:
        return state, False
    k = state.cov @ h.T @ s_inv
    mean = state.mean + k @ innovation
    mean[YAW] = wrap_angle(mean[YAW])
    i_kh = np.eye(STATE_SIZE) - k @ h
    cov = i_kh @ state.cov @ i_kh.T + k @ r @ k.T   # Joseph form: stays symmetric positive definite
    return EkfState(mean=mean, cov=cov), True


def ekf_update_position(state: EkfState, *, east_m: float, north_m: float, params: EkfParams,
                        sigma_m: float | None = None) -> tuple[EkfState, bool]:
    """Correct with a GPS position in local metres. Returns (state, accepted) — gated outliers leave it unchanged."""
    h = np.zeros((2, STATE_SIZE))
    h[0, X] = h[1, Y] = 1.0
    sigma = params.gps_sigma_m if sigma_m is None else sigma_m
    innovation = np.array([east_m - state.mean[X], north_m - state.mean[Y]])
    return _update(state, h, innovation, np.eye(2) * sigma ** 2, params.gps_gate_chi2)


def ekf_update_stationary(state: EkfState, *, yaw_rate_radps: float, params: EkfParams,
                          sigma_radps: float | None = None) -> EkfState:
    """At standstill the gyro's reading is its bias: correct the bias (and nothing moves)."""
    h = np.zeros((1, STATE_SIZE))
    h[0, BIAS] = 1.0
    sigma = params.stationary_gyro_sigma_radps if sigma_radps is None else sigma_radps
    new, _ = _update(state, h, np.array([yaw_rate_radps - state.mean[BIAS]]), np.array([[sigma ** 2]]), None)
    return new
